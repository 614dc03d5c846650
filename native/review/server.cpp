// server.cpp - see server.h; the API is docs/review.md.
#include "review/server.h"

#include <httplib.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <thread>
#include <unordered_map>

#include "aff/eval.h"
#include "aff/image.h"
#include "aff/metrics.h"
#include "aff/response.h"
#include "aff/review.h"
#include "backends/ort_sam.h"
#include "backends/segmenters.h"
#include "io/dataset_io.h"
#include "io/embed_cache.h"
#include "io/files.h"
#include "review/export_run.h"
#include "review/journal.h"

namespace aff::native {

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using ojson = nlohmann::ordered_json;

constexpr int api_version = 1;
constexpr size_t max_post_bytes = size_t(256) << 20;  // a batch of decisions with full-size masks

int64_t now_ms() {
    return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
        .count();
}

template <class F>
void parallel_for(size_t n, F&& fn) {
    unsigned t = std::max(1u, std::thread::hardware_concurrency());
    t = unsigned(std::min<size_t>(t, std::max<size_t>(1, n / 64)));
    std::atomic<size_t> next{0};
    auto work = [&] {
        for (size_t i; (i = next.fetch_add(1)) < n;) fn(i);
    };
    std::vector<std::thread> pool;
    for (unsigned k = 1; k < t; ++k) pool.emplace_back(work);
    work();
    for (auto& th : pool) th.join();
}

std::string random_token() {
    std::random_device rd;  // /dev/urandom on Linux
    static const char hex[] = "0123456789abcdef";
    std::string t;
    for (int i = 0; i < 4; ++i) {  // 128 bits
        uint32_t v = rd();
        for (int k = 0; k < 4; ++k) {
            t += hex[(v >> (8 * k + 4)) & 15];
            t += hex[(v >> (8 * k)) & 15];
        }
    }
    return t;
}

bool same_secret(const std::string& a, const std::string& b) {  // constant time in the length of b
    unsigned char d = a.size() == b.size() ? 0 : 1;
    for (size_t i = 0; i < b.size(); ++i) d |= (unsigned char)(b[i] ^ (i < a.size() ? a[i] : 0));
    return d == 0;
}

std::string content_type_of(const std::string& path) {
    std::string ext = fs::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    static const std::unordered_map<std::string, std::string> types = {
        {".html", "text/html; charset=utf-8"}, {".htm", "text/html; charset=utf-8"},
        // Types cpp-httplib does not compress (it matches exact types): Debian's build would answer
        // Chromium's `br` with maximum-quality Brotli, seconds for a few MB on loopback.
        {".js", "application/javascript; charset=utf-8"}, {".mjs", "application/javascript; charset=utf-8"},
        {".wasm", "application/wasm"},          {".json", "application/json; charset=utf-8"},
        {".css", "text/css"},                   {".map", "application/json"},
        {".png", "image/png"},                  {".jpg", "image/jpeg"},
        {".jpeg", "image/jpeg"},                {".gif", "image/gif"},
        {".bmp", "image/bmp"},                  {".webp", "image/webp"},
        {".svg", "image/svg+xml"},              {".ico", "image/x-icon"},
        {".txt", "text/plain; charset=utf-8"},  {".onnx", "application/octet-stream"},
        {".data", "application/octet-stream"}, {".tga", "image/x-tga"},
        {".tif", "image/tiff"},                 {".tiff", "image/tiff"},
    };
    auto it = types.find(ext);
    return it == types.end() ? "application/octet-stream" : it->second;
}

// One prediction's review-relevant fields, from its line.
struct pred_info {
    std::string line;     // the line as it is in the file
    int items = 0;        // answer items (item_masks, else items, else the response's answer)
    std::string judge;    // the judge's verdict name or ""
    json judge_obj;       // null or the `judge` object
    json reward;          // null or {"total", "terms"}
    double reward_total = -1;
};

struct sample_info {
    std::string line;       // samples.jsonl line
    int pred = -1;          // index into the prediction set
    bool has_eval = false;  // IoU known (GT and prediction masks)
    sample_overlap ov;
    uint64_t gt_area = 0, pred_area = 0;
    double iou = -1;
    std::string problem;    // why the IoU is unknown when it is for a bad reason
};

ojson num_or_null(double v, bool known) { return known ? ojson(v) : ojson(nullptr); }

class server_impl final : public review_server {
public:
    review_options o;
    dataset ds;
    std::optional<prediction_set> ps;
    std::vector<pred_info> preds;
    std::vector<sample_info> info;
    std::string rows_body;  // GET /api/samples, built once
    std::unique_ptr<review_journal> journal;
    std::string web_dir;
    bool have_web = false;
    std::string token_, bind_host, shown_host;
    int port_ = 0;
    httplib::Server svr;

    // SAM
    std::optional<segmenter_spec> sam;
    std::string cache_dir;
    std::mutex enc_mu;
    std::unique_ptr<sam_encoder> encoder;

    std::mutex export_mu;

    // ---- loading -------------------------------------------------------------------------------------

    status load() {
        load_options lo;
        lo.skip_bad = o.skip_bad;
        result<dataset> d = dataset_load(o.data, lo);
        if (!d) return d.error();
        ds = std::move(*d);
        for (const error& e : ds.report.problems) std::fprintf(stderr, "skipped: %s\n", error_string(e).c_str());
        // The samples' own lines, for GET /api/sample (rewritten only when bad lines were skipped).
        {
            std::vector<std::string> lines;
            result<std::string> text = file_read(path_join(ds.dir, "samples.jsonl"));
            if (text) for_each_line(*text, [&](int64_t, std::string_view l) {
                    lines.emplace_back(l);
                    return true;
                });
            info.resize(ds.samples.size());
            const bool raw = lines.size() == ds.samples.size();
            for (size_t i = 0; i < ds.samples.size(); ++i)
                info[i].line = raw ? std::move(lines[i]) : sample_to_json(ds.samples[i]);
        }
        if (!o.pred.empty()) {
            result<prediction_set> p = predictions_load(o.pred, &ds, lo);
            if (!p) return p.error();
            ps = std::move(*p);
            for (const error& e : ps->report.problems) std::fprintf(stderr, "skipped: %s\n", error_string(e).c_str());
            result<std::string> text = file_read(o.pred);
            if (!text) return text.error();
            std::unordered_map<int64_t, std::string_view> by_line;
            for_each_line(*text, [&](int64_t n, std::string_view l) {
                by_line.emplace(n, l);
                return true;
            });
            preds.resize(ps->preds.size());
            parallel_for(preds.size(), [&](size_t k) { describe_prediction(k, by_line); });
            for (size_t k = 0; k < ps->preds.size(); ++k) {
                auto it = ds.index.find(ps->preds[k].id);
                if (it != ds.index.end()) info[it->second].pred = int(k);
            }
        }
        parallel_for(ds.samples.size(), [&](size_t i) { evaluate(i); });
        size_t bad = 0;
        for (size_t i = 0; i < info.size(); ++i)
            if (!info[i].problem.empty() && bad++ < 10)
                std::fprintf(stderr, "note: sample '%s': IoU unknown: %s\n", ds.samples[i].id.c_str(),
                             info[i].problem.c_str());
        if (bad > 10) std::fprintf(stderr, "note: %zu samples in all have an unknown IoU for a reason like these\n", bad);
        build_rows();
        return ok();
    }

    void describe_prediction(size_t k, const std::unordered_map<int64_t, std::string_view>& by_line) {
        const prediction& p = ps->preds[k];
        pred_info& pi = preds[k];
        auto it = by_line.find(ps->line_of[k]);
        if (it != by_line.end()) pi.line = std::string(it->second);
        else pi.line = prediction_to_json(p);
        json extra = p.extra_json.empty() ? json::object() : json::parse(p.extra_json, nullptr, false);
        if (!extra.is_object()) extra = json::object();
        if (auto m = extra.find("item_masks"); m != extra.end() && m->is_array()) pi.items = int(m->size());
        else if (!p.items.empty()) pi.items = int(p.items.size());
        else if (p.response) {
            response r = response_parse(*p.response);
            if (r.answer.state != block_state::none) pi.items = int(r.parsed.items.size());
        }
        if (auto j = extra.find("judge"); j != extra.end()) {
            if (j->is_object()) {
                pi.judge_obj = *j;
                if (auto v = j->find("verdict"); v != j->end() && v->is_string()) pi.judge = v->get<std::string>();
            } else if (j->is_string()) {
                pi.judge = j->get<std::string>();
                pi.judge_obj = {{"verdict", pi.judge}};
            }
        }
        if (auto r = extra.find("reward"); r != extra.end()) {
            if (r->is_object()) {
                if (auto t = r->find("total"); t != r->end() && t->is_number()) {
                    pi.reward_total = t->get<double>();
                    pi.reward = {{"total", *t}, {"terms", r->contains("terms") ? (*r)["terms"] : json::object()}};
                }
            } else if (r->is_number()) {
                pi.reward_total = r->get<double>();
                pi.reward = {{"total", *r}, {"terms", json::object()}};
            }
        }
    }

    void evaluate(size_t i) {
        const sample& s = ds.samples[i];
        sample_info& si = info[i];
        if (si.pred < 0 || s.gt_masks.empty()) return;  // nothing to compare: IoU unknown
        const prediction& p = ps->preds[size_t(si.pred)];
        if (!p.has_masks) return;  // responses only: run the segmenter first
        result<std::vector<rle>> gt = dataset_gt_parts(ds, s);
        if (!gt) {
            si.problem = error_string(gt.error());
            return;
        }
        result<sample_eval> ev = eval_sample(s, *gt, &p);
        if (!ev) {
            error e = ev.error();
            e.file = o.pred;
            e.line = ps->line_of[size_t(si.pred)];
            si.problem = error_string(e);
            return;
        }
        si.has_eval = true;
        si.ov = ev->overlap;
        si.gt_area = ev->gt_area;
        si.pred_area = ev->pred_area;
        si.iou = sample_iou(si.ov, empty_both_rule::zero);
    }

    void build_rows() {
        std::string out = "{\"rows\":[";
        for (size_t i = 0; i < ds.samples.size(); ++i) {
            const sample& s = ds.samples[i];
            const sample_info& si = info[i];
            const pred_info* pi = si.pred >= 0 ? &preds[size_t(si.pred)] : nullptr;
            ojson r;
            r["index"] = i;
            r["id"] = s.id;
            r["object"] = s.object;
            r["part"] = s.part;
            r["affordance"] = s.affordance;
            r["instruction"] = s.instruction;
            r["judge"] = pi ? pi->judge : std::string();
            r["iou"] = num_or_null(si.iou, si.has_eval);
            r["reward"] = num_or_null(pi ? pi->reward_total : -1, pi && pi->reward_total >= 0);
            r["items"] = pi ? pi->items : 0;
            r["width"] = s.width;
            r["height"] = s.height;
            r["has_prediction"] = pi != nullptr;
            r["has_gt"] = !s.gt_masks.empty();
            if (i) out += ',';
            out += r.dump(-1, ' ', false, json::error_handler_t::replace);
        }
        out += "]}";
        rows_body = std::move(out);
    }

    status setup_sam() {
        if (o.sam.empty()) return ok();
        result<segmenter_spec> spec = segmenter_spec_parse(o.sam);
        if (!spec) {
            error e = spec.error();
            e.field = "--sam";
            return e;
        }
        if (spec->kind == segmenter_kind::grabcut)
            return make_error(errc::invalid_argument,
                              "--sam takes a SAM model pair (sam2:ENCODER.onnx,DECODER.onnx or sam:ENCODER.onnx,DECODER.onnx); "
                              "GrabCut needs no model: the studio runs it without --sam",
                              "--sam");
        if (!ort_available())
            return make_error(errc::unsupported,
                              "this build has no ONNX Runtime: run tools/setup.sh (installs it into build/third_party), "
                              "reconfigure and rebuild; or leave --sam out (the studio then fixes masks with GrabCut)",
                              "--sam");
        for (const std::string* f : {&spec->encoder, &spec->decoder})
            if (!file_exists(*f)) {
                error e = make_error(errc::io_error, "model file not found (check the --sam paths)", "--sam");
                e.file = *f;
                return e;
            }
        sam = *spec;
        cache_dir = o.cache.empty() ? path_join(path_join(ds.dir, "review"), "cache") : o.cache;
        return ok();
    }

    // ---- helpers ---------------------------------------------------------------------------------------

    static void send_json(httplib::Response& res, const std::string& body, int status = 200) {
        res.status = status;
        res.set_content(body, "application/json; charset=utf-8");  // not compressed (see content_type_of)
    }
    static void send_error(httplib::Response& res, int status, errc code, const std::string& message,
                           const std::string& field = {}) {
        ojson e;
        e["code"] = errc_name(code);
        e["message"] = message;
        if (!field.empty()) e["field"] = field;
        ojson j;
        j["error"] = e;
        send_json(res, j.dump(-1, ' ', false, json::error_handler_t::replace), status);
    }
    static void send_error(httplib::Response& res, int status, const error& e) {
        send_error(res, status, e.code, error_string(e), e.field);
    }

    // The sample an ?id= names, or an error answer.
    const sample* find_sample(const httplib::Request& req, httplib::Response& res, size_t* index = nullptr) {
        if (!req.has_param("id")) {
            send_error(res, 400, errc::missing_field, "the query needs ?id=SAMPLE_ID", "id");
            return nullptr;
        }
        const std::string id = req.get_param_value("id");
        auto it = ds.index.find(id);
        if (it == ds.index.end()) {
            send_error(res, 404, errc::unknown_id, "no sample '" + id + "' in " + ds.dir, "id");
            return nullptr;
        }
        if (index) *index = it->second;
        return &ds.samples[it->second];
    }

    bool loopback_host(const std::string& h) const {
        const std::string p = ":" + std::to_string(port_);
        return h == "127.0.0.1" + p || h == "localhost" + p || h == "[::1]" + p;
    }

    // Token, Host and Origin checks (server.h "Security"). Returns true when the request may go on.
    bool admit(const httplib::Request& req, httplib::Response& res) {
        if (token_.empty()) {
            if (req.has_header("Host") && !loopback_host(req.get_header_value("Host"))) {
                send_error(res, 403, errc::invalid_argument,
                           "Host '" + req.get_header_value("Host") + "' is not this server: open " + url() +
                               " (requests through other host names are refused)");
                return false;
            }
            if (req.has_header("Origin")) {
                std::string origin = req.get_header_value("Origin");
                if (origin.rfind("http://", 0) != 0 || !loopback_host(origin.substr(7))) {
                    send_error(res, 403, errc::invalid_argument,
                               "cross-origin request from '" + origin + "' refused: the studio is served by " + url());
                    return false;
                }
            }
            return true;
        }
        std::string given;
        if (req.has_header("X-Affordance-Token")) given = req.get_header_value("X-Affordance-Token");
        else if (req.has_param("token")) given = req.get_param_value("token");
        else if (req.has_header("Cookie")) {
            const std::string c = req.get_header_value("Cookie");
            for (size_t pos = 0; pos < c.size();) {
                size_t end = c.find(';', pos);
                if (end == std::string::npos) end = c.size();
                std::string kv = c.substr(pos, end - pos);
                kv.erase(0, kv.find_first_not_of(' '));
                if (kv.rfind("aff_token=", 0) == 0) given = kv.substr(10);
                pos = end + 1;
            }
        }
        if (!same_secret(given, token_)) {
            send_error(res, 401, errc::invalid_argument,
                       given.empty() ? "this server needs its token: open the URL it printed (…/?token=…), or send the "
                                       "header X-Affordance-Token"
                                     : "wrong token: use the one `affordance review` printed with its URL");
            return false;
        }
        // A page opened with ?token= keeps it as a cookie for the files and requests it makes.
        if (req.has_param("token") && req.path.rfind("/api/", 0) != 0)
            res.set_header("Set-Cookie", "aff_token=" + token_ + "; Path=/; HttpOnly; SameSite=Strict");
        return true;
    }

    // ---- endpoints -------------------------------------------------------------------------------------

    void get_info(httplib::Response& res) {
        ojson j;
        j["format"] = "affordance-studio/review-api";
        j["version"] = api_version;
        j["dataset"] = o.data;
        j["samples"] = ds.samples.size();
        j["predictions"] = o.pred.empty() ? ojson(nullptr) : ojson(o.pred);
        j["predictions_count"] = preds.size();
        j["user"] = o.user;
        j["journal"] = journal->path();
        j["last_seq"] = journal->last_seq();
        if (sam) {
            ojson s;
            s["contract"] = sam->kind == segmenter_kind::sam1 ? "sam" : "sam2";
            s["decoder"] = "/api/model/decoder.onnx";
            s["encoder"] = fs::path(sam->encoder).filename().string();
            j["sam"] = s;
        } else {
            j["sam"] = nullptr;
        }
        j["token_required"] = !token_.empty();
        j["web"] = have_web ? ojson(web_dir) : ojson(nullptr);
        send_json(res, j.dump(-1, ' ', false, json::error_handler_t::replace));
    }

    void get_sample(const httplib::Request& req, httplib::Response& res) {
        size_t i = 0;
        const sample* s = find_sample(req, res, &i);
        if (!s) return;
        const sample_info& si = info[i];
        std::string body = "{\"sample\":" + si.line + ",\"gt\":";
        if (s->gt_masks.empty()) {
            body += "null";
        } else {
            result<rle> gt = dataset_gt_union(ds, *s);
            if (!gt) return send_error(res, 500, gt.error());
            body += rle_to_json(*gt);
        }
        const pred_info* pi = si.pred >= 0 ? &preds[size_t(si.pred)] : nullptr;
        body += ",\"prediction\":" + (pi ? pi->line : std::string("null"));
        body += ",\"eval\":";
        if (si.has_eval) {
            ojson e;
            e["iou"] = si.iou;
            e["intersection"] = si.ov.intersection;
            e["union"] = si.ov.union_;
            e["gt_area"] = si.gt_area;
            e["pred_area"] = si.pred_area;
            body += e.dump();
        } else {
            body += "null";
        }
        body += ",\"reward\":" + (pi && !pi->reward.is_null() ? pi->reward.dump(-1, ' ', false, json::error_handler_t::replace) : "null");
        body += ",\"judge\":" + (pi && !pi->judge_obj.is_null() ? pi->judge_obj.dump(-1, ' ', false, json::error_handler_t::replace) : "null");
        body += ",\"items\":" + std::to_string(pi ? pi->items : 0);
        body += ",\"problem\":" + (si.problem.empty() ? std::string("null") : json(si.problem).dump(-1, ' ', false, json::error_handler_t::replace));
        body += "}";
        send_json(res, body);
    }

    void get_image(const httplib::Request& req, httplib::Response& res) {
        const sample* s = find_sample(req, res);
        if (!s) return;
        const std::string path = path_join(ds.dir, s->image);
        result<std::string> bytes = file_read(path);
        if (!bytes) return send_error(res, 404, bytes.error());
        res.set_content(std::move(*bytes), content_type_of(path).c_str());
    }

    void send_file(httplib::Response& res, const std::string& path, const std::string& type) {
        result<std::string> bytes = file_read(path);
        if (!bytes) return send_error(res, 404, bytes.error());
        res.set_content(std::move(*bytes), type.c_str());
    }

    void get_embedding(const httplib::Request& req, httplib::Response& res) {
        if (!sam)
            return send_error(res, 404, errc::unsupported,
                              "no SAM model: start `affordance review` with --sam sam2:ENCODER.onnx,DECODER.onnx", "sam");
        const sample* s = find_sample(req, res);
        if (!s) return;
        const std::string path = path_join(ds.dir, s->image);
        result<std::string> bytes = file_read(path);
        if (!bytes) return send_error(res, 404, bytes.error());
        result<rgb_image> img =
            image_decode_rgb(reinterpret_cast<const uint8_t*>(bytes->data()), bytes->size(), o.max_pixels);
        bytes = std::string();
        if (!img) {
            error e = img.error();
            if (e.file.empty()) e.file = path;
            return send_error(res, 400, e);
        }
        const std::string image_hash = embed_image_hash(img->pixels.data(), img->width, img->height);
        const extent size{img->width, img->height};
        result<sam_embedding> emb = make_error(errc::io_error, "not computed");
        bool cached = false;
        {
            std::lock_guard<std::mutex> g(enc_mu);  // one encoder run at a time; a second asker finds the cache
            if (!encoder) {
                ort_sam_options so;
                so.threads = o.threads;
                so.max_pixels = o.max_pixels;
                result<std::unique_ptr<sam_encoder>> e = ort_sam_encoder_create(
                    sam->encoder, sam->kind == segmenter_kind::sam1 ? sam_contract::sam1 : sam_contract::sam2, so);
                if (!e) return send_error(res, 500, e.error());
                encoder = std::move(*e);
            }
            const std::string model_dir = path_join(cache_dir, encoder->model_hash());
            const std::string file = embed_cache_file(model_dir, image_hash);
            if (file_exists(file)) {
                emb = embed_read(file);
                status fits = emb ? encoder->check(*emb, size) : status(emb.error());
                if (fits && emb->image_hash != image_hash)
                    fits = make_error(errc::size_mismatch, "it belongs to another image (" + emb->image_hash + ")");
                if (fits) cached = true;
                else std::fprintf(stderr, "note: recomputing %s for %s: %s\n", file.c_str(), path.c_str(),
                                  fits.error().message.c_str());
            }
            if (!cached) {
                emb = encoder->encode(img->pixels.data(), img->width, img->height);
                if (!emb) {
                    error e = emb.error();
                    if (e.file.empty()) e.file = path;
                    return send_error(res, 500, e);
                }
                emb->image_hash = image_hash;
                status w = make_dirs(model_dir);
                if (w) w = embed_write(file, *emb);
                if (!w) std::fprintf(stderr, "warning: cannot cache the embedding: %s\n", error_string(w.error()).c_str());
            }
        }
        ojson meta;
        meta["contract"] = sam_contract_name(emb->contract);
        meta["image"] = {emb->image.width, emb->image.height};
        ojson tensors = ojson::array();
        size_t total = 0;
        for (const sam_embedding_tensor& t : emb->tensors) total += t.data.size() * sizeof(float);
        std::string body;
        body.reserve(total);
        for (const sam_embedding_tensor& t : emb->tensors) {
            ojson tj;
            tj["name"] = t.name;
            tj["shape"] = t.shape;
            tj["offset"] = body.size();
            tj["bytes"] = t.data.size() * sizeof(float);
            tensors.push_back(tj);
            // float32 little-endian: this host's order (x86-64 / aarch64 Linux)
            body.append(reinterpret_cast<const char*>(t.data.data()), t.data.size() * sizeof(float));
        }
        meta["tensors"] = tensors;
        meta["cached"] = cached;
        res.set_header("X-Affordance-Embedding", meta.dump());
        res.set_header("Cache-Control", "no-cache");
        res.set_content(std::move(body), "application/octet-stream");
    }

    void get_decisions(const httplib::Request& req, httplib::Response& res) {
        int64_t since = 0;
        if (req.has_param("since")) {
            const std::string v = req.get_param_value("since");
            char* end = nullptr;
            errno = 0;
            long long x = std::strtoll(v.c_str(), &end, 10);
            if (v.empty() || *end || errno) return send_error(res, 400, errc::invalid_argument,
                                                             "since must be an integer seq, not '" + v + "'", "since");
            since = x;
        }
        status r = journal->refresh();
        if (!r) return send_error(res, 500, r.error());
        std::vector<journal_line> lines = journal->since(since);
        int64_t last = journal->last_seq();
        std::string body = "{\"last_seq\":" + std::to_string(last) + ",\"decisions\":[";
        for (size_t i = 0; i < lines.size(); ++i) {
            if (i) body += ',';
            body += lines[i].text;
        }
        body += "]}";
        send_json(res, body);
    }

    // A posted decision, checked against the dataset. `where` prefixes field names ("decisions[2].").
    result<decision> check_decision(const json& j, const std::string& where, int64_t now) {
        auto bad = [&](errc c, const std::string& field, const std::string& msg) {
            return make_error(c, where + field + ": " + msg, where + field);
        };
        if (!j.is_object()) return make_error(errc::wrong_type, (where.empty() ? "the body" : where.substr(0, where.size() - 1)) + " must be a decision object", where.empty() ? "" : where.substr(0, where.size() - 1));
        auto id = j.find("id");
        if (id == j.end()) return bad(errc::missing_field, "id", "missing: the sample id the decision is about");
        std::string sid;
        if (id->is_string()) sid = id->get<std::string>();
        else if (id->is_number_integer()) sid = std::to_string(id->get<int64_t>());
        else return bad(errc::wrong_type, "id", "must be a string (the sample id)");
        auto si = ds.index.find(sid);
        if (si == ds.index.end()) return bad(errc::unknown_id, "id", "no sample '" + sid + "' in " + ds.dir);
        const sample& s = ds.samples[si->second];
        const int items = info[si->second].pred >= 0 ? preds[size_t(info[si->second].pred)].items : 0;
        int item = -1;
        if (auto it = j.find("item"); it != j.end() && !it->is_null()) {
            if (!it->is_number_integer()) return bad(errc::wrong_type, "item", "must be an integer (-1 the whole sample, k an answer item)");
            int64_t k = it->get<int64_t>();
            if (k < -1 || k >= items)
                return bad(errc::invalid_argument, "item",
                           std::to_string(k) + " is out of range: the prediction of '" + sid + "' has " +
                               std::to_string(items) + " answer item(s)" +
                               (items ? " (0.." + std::to_string(items - 1) + ")" : std::string()) +
                               "; -1 is the whole sample");
            item = int(k);
        }
        auto v = j.find("verdict");
        if (v == j.end()) return bad(errc::missing_field, "verdict", "missing: one of none, accept, reject, needs_fix");
        if (!v->is_string() || !verdict_parse(v->get<std::string>()))
            return bad(errc::invalid_argument, "verdict",
                       "must be one of none, accept, reject, needs_fix, not " + v->dump());
        for (const char* f : {"note", "mask_source", "user", "client"})
            if (auto it = j.find(f); it != j.end() && !it->is_null() && !it->is_string())
                return bad(errc::wrong_type, f, "must be a string");
        if (auto it = j.find("time_ms"); it != j.end() && !it->is_null() && !it->is_number_integer())
            return bad(errc::wrong_type, "time_ms", "must be an integer (milliseconds since the Unix epoch)");
        if (auto m = j.find("mask"); m != j.end() && !m->is_null()) {
            result<rle> r = rle_parse_json(m->dump());
            if (!r) return bad(r.error().code, "mask" + (r.error().field.empty() ? std::string() : "." + r.error().field),
                               r.error().message);
            if (r->height != s.height || r->width != s.width)
                return bad(errc::size_mismatch, "mask.size",
                           "[" + std::to_string(r->height) + ", " + std::to_string(r->width) +
                               "] is not the size of sample '" + sid + "' ([" + std::to_string(s.height) + ", " +
                               std::to_string(s.width) + "] = [H, W])");
        }
        json line = j;
        line.erase("seq");
        line["id"] = sid;
        line["item"] = item;
        if (!line.contains("user") || line["user"].is_null() || line["user"] == "") line["user"] = o.user;
        if (!line.contains("time_ms") || line["time_ms"].is_null()) line["time_ms"] = now;
        result<decision> d = decision_parse(line.dump(-1, ' ', false, json::error_handler_t::replace));
        if (!d) {
            error e = d.error();
            e.message = where + (e.field.empty() ? std::string() : e.field + ": ") + e.message;
            e.field = where + e.field;
            e.column = -1;
            return e;
        }
        d->seq = 0;
        return d;
    }

    void post_decisions(const httplib::Request& req, httplib::Response& res) {
        json body = json::parse(req.body, nullptr, false);
        if (body.is_discarded())
            return send_error(res, 400, errc::parse_error, "the body is not JSON: send one decision object or {\"decisions\": [...]}");
        std::vector<decision> ds_in;
        const int64_t now = now_ms();
        if (body.is_object() && body.contains("decisions")) {
            const json& list = body["decisions"];
            if (!list.is_array()) return send_error(res, 400, errc::wrong_type, "decisions: must be a list of decision objects", "decisions");
            for (size_t k = 0; k < list.size(); ++k) {
                result<decision> d = check_decision(list[k], "decisions[" + std::to_string(k) + "].", now);
                if (!d) return send_error(res, 400, d.error().code, d.error().message, d.error().field);
                ds_in.push_back(std::move(*d));
            }
        } else {
            result<decision> d = check_decision(body, "", now);
            if (!d) return send_error(res, 400, d.error().code, d.error().message, d.error().field);
            ds_in.push_back(std::move(*d));
        }
        status a = journal->append(ds_in);  // durable when it returns ok
        if (!a) return send_error(res, 500, a.error());
        ojson j;
        ojson seqs = ojson::array();
        for (const decision& d : ds_in) seqs.push_back(d.seq);
        j["seq"] = seqs;
        j["last_seq"] = ds_in.empty() ? journal->last_seq() : ds_in.back().seq;
        send_json(res, j.dump());
    }

    void post_export(const httplib::Request& req, httplib::Response& res) {
        json body = req.body.empty() ? json::object() : json::parse(req.body, nullptr, false);
        if (!body.is_object()) return send_error(res, 400, errc::parse_error, "the body must be a JSON object {\"format\", \"out\"}");
        auto f = body.find("format");
        if (f == body.end() || !f->is_string())
            return send_error(res, 400, errc::missing_field, "format: missing: one of coco, png, easyr1, reasonaff", "format");
        const std::string format = f->get<std::string>();
        if (format != "coco" && format != "png" && format != "easyr1" && format != "reasonaff")
            return send_error(res, 400, errc::invalid_argument, "format: must be one of coco, png, easyr1, reasonaff, not '" + format + "'", "format");
        std::string out = path_join(path_join(ds.dir, "review"), "export-" + format);
        if (auto p = body.find("out"); p != body.end() && !p->is_null()) {
            if (!p->is_string() || p->get<std::string>().empty())
                return send_error(res, 400, errc::wrong_type, "out: must be a folder path", "out");
            out = p->get<std::string>();
        }
        bool overwrite = true;  // the default folder is the studio's own: each export replaces the last
        if (body.contains("out")) overwrite = false;
        if (auto w = body.find("overwrite"); w != body.end()) {
            if (!w->is_boolean()) return send_error(res, 400, errc::wrong_type, "overwrite: must be true or false", "overwrite");
            overwrite = w->get<bool>();
        }
        std::lock_guard<std::mutex> g(export_mu);
        status r = journal->refresh();
        if (!r) return send_error(res, 500, r.error());
        // The export reads the journal FILE, as `affordance export` does (every acknowledged line is
        // fsynced; a line being appended meanwhile is a torn tail the reader ignores): the studio's
        // export and the CLI's are the same files, manifest included.
        export_request er;
        er.state = nullptr;
        er.overwrite = overwrite;
        er.data = o.data;
        er.pred = o.pred;
        er.out = out;
        er.format = format;
        er.journal = journal->path();
        result<std::string> report = export_run(er);
        if (!report) return send_error(res, report.error().code == errc::io_error ? 500 : 400, report.error());
        send_json(res, *report);
    }

    void get_static(const httplib::Request& req, httplib::Response& res) {
        std::string rel = req.path;
        if (rel.empty() || rel.back() == '/') rel += "index.html";
        if (!have_web) {
            if (rel == "/index.html") {
                res.set_header("Cache-Control", "no-store");
                std::string page =
                    "<!doctype html><meta charset=utf-8><title>Affordance Studio</title>"
                    "<h1>The studio's browser app is not built</h1>"
                    "<p>Looked for it in <code>" + web_dir + "</code>. Build it with <code>tools/build.sh wasm</code> "
                    "(or point <code>--web DIR</code> / <code>AFF_STUDIO_DIR</code> at a built bundle) and reload.</p>"
                    "<p>The review API is up: <a href=\"/api/info\">/api/info</a>.</p>";
                res.status = 200;
                return res.set_content(page, "text/html; charset=utf-8");
            }
            return send_error(res, 404, errc::io_error, "no studio files here: run tools/build.sh wasm");
        }
        // Refuse anything that could leave the folder.
        if (rel.find("..") != std::string::npos || rel.find('\0') != std::string::npos || rel.find('\\') != std::string::npos)
            return send_error(res, 404, errc::invalid_argument, "no such file: " + rel);
        const std::string path = web_dir + rel;
        if (!file_exists(path)) return send_error(res, 404, errc::io_error, "no such file in the studio bundle: " + rel);
        const std::string type = content_type_of(path);
        res.set_header("Cache-Control", type.rfind("text/html", 0) == 0 ? "no-store" : "no-cache");
        send_file(res, path, type);
    }

    template <class F>
    httplib::Server::Handler guard(F fn) {
        return [this, fn](const httplib::Request& req, httplib::Response& res) {
            try {
                fn(req, res);
            } catch (const std::exception& e) {
                send_error(res, 500, errc::invalid_argument, std::string("internal error: ") + e.what());
            }
        };
    }

    void routes() {
        svr.set_payload_max_length(max_post_bytes);
        // Headers and body go out in separate writes: without TCP_NODELAY, Nagle + the client's delayed ACK
        // add ~40 ms to every small answer.
        svr.set_tcp_nodelay(true);
        // SO_REUSEADDR only: httplib's default adds SO_REUSEPORT, which would let a second server share a
        // busy port (and split the requests between the two) instead of saying the port is taken.
        svr.set_socket_options([](socket_t sock) {
            int yes = 1;
            ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
        });
        // Cross-origin isolation lets the page use threads (SharedArrayBuffer) for ONNX Runtime Web.
        svr.set_default_headers({{"Cross-Origin-Opener-Policy", "same-origin"},
                                 {"Cross-Origin-Embedder-Policy", "require-corp"},
                                 {"X-Content-Type-Options", "nosniff"}});
        svr.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
            return admit(req, res) ? httplib::Server::HandlerResponse::Unhandled : httplib::Server::HandlerResponse::Handled;
        });
        svr.Get("/api/info", guard([this](const httplib::Request&, httplib::Response& res) { get_info(res); }));
        svr.Get("/api/samples", guard([this](const httplib::Request&, httplib::Response& res) { send_json(res, rows_body); }));
        svr.Get("/api/sample", guard([this](const httplib::Request& q, httplib::Response& r) { get_sample(q, r); }));
        svr.Get("/api/image", guard([this](const httplib::Request& q, httplib::Response& r) { get_image(q, r); }));
        svr.Get("/api/embedding", guard([this](const httplib::Request& q, httplib::Response& r) { get_embedding(q, r); }));
        svr.Get("/api/model/decoder.onnx", guard([this](const httplib::Request&, httplib::Response& r) {
                    if (!sam)
                        return send_error(r, 404, errc::unsupported,
                                          "no SAM model: start `affordance review` with --sam sam2:ENCODER.onnx,DECODER.onnx", "sam");
                    send_file(r, sam->decoder, "application/octet-stream");
                }));
        svr.Get("/api/decisions", guard([this](const httplib::Request& q, httplib::Response& r) { get_decisions(q, r); }));
        svr.Post("/api/decisions", guard([this](const httplib::Request& q, httplib::Response& r) { post_decisions(q, r); }));
        svr.Post("/api/export", guard([this](const httplib::Request& q, httplib::Response& r) { post_export(q, r); }));
        svr.Get("/api/.*", guard([](const httplib::Request& q, httplib::Response& r) {
                    send_error(r, 404, errc::invalid_argument, "no such endpoint: " + q.path + " (see docs/review.md)");
                }));
        svr.Post("/api/.*", guard([](const httplib::Request& q, httplib::Response& r) {
                     send_error(r, 404, errc::invalid_argument, "no such endpoint: POST " + q.path + " (see docs/review.md)");
                 }));
        svr.Get("/.*", guard([this](const httplib::Request& q, httplib::Response& r) { get_static(q, r); }));
    }

    // ---- review_server ---------------------------------------------------------------------------------

    result<int> bind() override {
        int p = o.port;
        if (p == 0) {
            p = svr.bind_to_any_port(bind_host);
            if (p < 0) return make_error(errc::io_error, "cannot listen on " + bind_host + " (any port)", "--host");
        } else if (!svr.bind_to_port(bind_host, p)) {
            return make_error(errc::io_error,
                              "cannot listen on " + bind_host + ":" + std::to_string(p) +
                                  " (in use by another program, or not an address of this machine): pass --port N, or "
                                  "--port 0 for a free one",
                              "--port");
        }
        port_ = p;
        return p;
    }
    bool run() override { return svr.listen_after_bind(); }
    void stop() override { svr.stop(); }
    std::string url() const override {
        std::string u = "http://" + shown_host + ":" + std::to_string(port_) + "/";
        if (!token_.empty()) u += "?token=" + token_;
        return u;
    }
    const std::string& token() const override { return token_; }
    int port() const override { return port_; }
};

}  // namespace

std::string review_default_web_dir() {
    if (const char* env = std::getenv("AFF_STUDIO_DIR"); env && *env) return env;
    std::error_code ec;
    fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (ec) return "wasm/studio";
    return (exe.parent_path() / ".." / "wasm" / "studio").lexically_normal().string();
}

result<std::unique_ptr<review_server>> review_server_create(const review_options& o) {
    auto s = std::make_unique<server_impl>();
    s->o = o;
    if (!o.host.empty()) {
        s->bind_host = o.host;
        s->token_ = o.token.empty() ? random_token() : o.token;
        s->shown_host = (o.host == "0.0.0.0" || o.host == "::") ? "127.0.0.1" : o.host;
    } else {
        s->bind_host = "127.0.0.1";
        s->shown_host = "127.0.0.1";
        s->token_ = o.token;
    }
    if (s->token_.find_first_of(" ;,\"\r\n") != std::string::npos)
        return make_error(errc::invalid_argument, "the token may not hold spaces, ';', ',' or quotes", "--token");
    status l = s->load();
    if (!l) return l.error();
    status sm = s->setup_sam();
    if (!sm) return sm.error();
    result<std::unique_ptr<review_journal>> j = review_journal_open(s->ds.dir);
    if (!j) return j.error();
    s->journal = std::move(*j);
    for (const error& e : s->journal->open_report().problems)
        std::fprintf(stderr, "warning: %s (line skipped; the journal is never rewritten)\n", error_string(e).c_str());
    {  // decisions for samples this dataset does not have (another dataset's journal copied in?)
        size_t unknown = 0;
        std::string example;
        s->journal->with_state([&](const review_state& st) {
            for (const auto& [id, r] : st.all())
                if (!s->ds.index.count(id) && unknown++ == 0) example = id;
        });
        if (unknown)
            std::fprintf(stderr,
                         "warning: %s: decisions for %zu sample id(s) the dataset does not have (e.g. '%s'): they are "
                         "kept in the journal but not shown, and export ignores them\n",
                         s->journal->path().c_str(), unknown, example.c_str());
    }
    s->web_dir = o.web.empty() ? review_default_web_dir() : o.web;
    while (s->web_dir.size() > 1 && s->web_dir.back() == '/') s->web_dir.pop_back();
    s->have_web = file_exists(s->web_dir + "/index.html");
    s->routes();
    return std::unique_ptr<review_server>(std::move(s));
}

}  // namespace aff::native
