// fixture_host.h - a studio host (shared/studio/host.h) for the native tests: it answers the review API
// (docs/review.md) from the REAL files of assets/sample (samples.jsonl, predictions.jsonl) held in
// memory, keeps a journal in memory (seq 1, 2, 3...), hands out texture ids without GL (keeping the
// last RGBA upload per texture so tests can read overlay pixels), and runs an ANALYTIC SAM decoder:
// its logits are +8 inside the prompted box (or a 20-pixel square around the last positive point) and
// -8 outside, in the model's 1024 frame seen through the 256 x 256 low-res grid (frame pixel / 4), so
// aff::sam_low_res_to_mask gives back the prompted box in original pixels. Candidate k shrinks the
// region by 8k frame pixels on each side; scores are fixed (0.5, 0.9, 0.3) so candidate 1 is the best.
//
// Responses are delivered by poll(), in request order; callbacks queued while delivering wait for the
// next poll() (the host.h contract: never re-entrant).
#pragma once

#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "aff/dataset.h"
#include "aff/image.h"
#include "aff/response.h"
#include "aff/review.h"
#include "aff/rle.h"
#include "aff/sam.h"
#include "studio/host.h"
#include "studio/overlay_raster.h"

namespace fixture {

using json = nlohmann::json;

inline std::vector<std::string> read_lines(const std::string& path) {
    std::ifstream f(path);
    std::vector<std::string> out;
    std::string line;
    while (std::getline(f, line))
        if (!line.empty()) out.push_back(line);
    return out;
}

inline std::string query_value(const std::string& path, const std::string& key) {
    const size_t q = path.find('?');
    if (q == std::string::npos) return {};
    std::string rest = path.substr(q + 1);
    std::stringstream ss(rest);
    std::string kv;
    while (std::getline(ss, kv, '&')) {
        if (kv.rfind(key + "=", 0) == 0) {
            std::string v = kv.substr(key.size() + 1), out;
            for (size_t i = 0; i < v.size(); ++i) {
                if (v[i] == '%' && i + 2 < v.size()) {
                    out += char(std::stoi(v.substr(i + 1, 2), nullptr, 16));
                    i += 2;
                } else {
                    out += v[i];
                }
            }
            return out;
        }
    }
    return {};
}

class host : public aff::studio::host {
public:
    // The dataset: samples.jsonl lines as JSON, predictions by id.
    std::vector<json> samples;
    std::map<std::string, json> predictions;
    std::map<std::string, json> rewards;  // optional "reward" answers by id
    std::string sam_contract;             // "" = no SAM on the server (/api/info sam: null)
    std::string unavailable;              // the host's own sam_unavailable_reason()

    // The journal.
    std::vector<json> journal;
    int64_t last_seq = 0;
    int posts = 0, posts_invalid = 0;
    int fail_next_posts = 0;      // answer this many POST /api/decisions with a transport error
    int reject_next_posts = 0;    // ... with 400
    std::vector<std::string> post_bodies;

    // Textures and SAM.
    uint64_t next_tex = 1;
    std::map<uint64_t, std::vector<uint8_t>> uploads;
    std::map<uint64_t, std::pair<int, int>> upload_sizes;
    int frees = 0;
    std::vector<aff::studio::sam_decode_request> sam_requests;
    double clock_ms = 0;

    std::string dir;

    // A GT mask entry: an inline COCO RLE, or a PNG path relative to the dataset (decoded as the server does).
    aff::rle mask_entry(const json& m) const {
        if (!m.is_string()) return aff::rle_parse_json(m.dump()).value();
        std::ifstream f(dir + "/" + m.get<std::string>(), std::ios::binary);
        std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
        return aff::rle_encode(aff::image_decode_mask(bytes.data(), bytes.size()).value().view());
    }

    explicit host(const std::string& sample_dir) : dir(sample_dir) {
        for (const std::string& l : read_lines(sample_dir + "/samples.jsonl")) samples.push_back(json::parse(l));
        for (const std::string& l : read_lines(sample_dir + "/predictions.jsonl")) {
            json p = json::parse(l);
            predictions[p["id"].get<std::string>()] = p;
        }
    }

    // Appends a journal line as another tab / server would.
    int64_t append(aff::decision d) {
        d.seq = ++last_seq;
        journal.push_back(json::parse(aff::decision_to_json(d)));
        return d.seq;
    }

    // ---- host ----
    void http_get(const std::string& path, std::function<void(aff::studio::http_response)> done) override {
        gets.push_back(path);
        queue([this, path, done] { done(answer_get(path)); });
    }
    void http_post(const std::string& path, const std::string& body,
                   std::function<void(aff::studio::http_response)> done) override {
        queue([this, path, body, done] { done(answer_post(path, body)); });
    }
    void load_texture(const std::string& path, int max_side, std::function<void(aff::studio::texture)> done) override {
        queue([this, path, max_side, done] {
            aff::studio::texture t;
            const json* s = find_sample(query_value(path, "id"));
            if (!s) {
                t.error = "404 " + path;
            } else {
                t.id = next_tex++;
                t.image_width = (*s)["width"].get<int>();
                t.image_height = (*s)["height"].get<int>();
                aff::extent d = aff::studio::display_size({t.image_width, t.image_height}, max_side);
                t.width = d.width;
                t.height = d.height;
            }
            done(t);
        });
    }
    uint64_t upload_rgba(uint64_t tex, const uint8_t* rgba, int w, int h) override {
        if (!tex) tex = next_tex++;
        uploads[tex].assign(rgba, rgba + size_t(w) * size_t(h) * 4);
        upload_sizes[tex] = {w, h};
        return tex;
    }
    void free_texture(uint64_t tex) override {
        ++frees;
        uploads.erase(tex);
    }
    std::string sam_unavailable_reason() const override { return unavailable; }
    void sam_decode(const aff::studio::sam_decode_request& req,
                    std::function<void(aff::studio::sam_decode_result)> done) override {
        sam_requests.push_back(req);
        queue([req, done] { done(analytic_decode(req)); });
    }
    void poll() override {
        std::vector<std::function<void()>> now;
        now.swap(pending_);
        for (auto& f : now) f();
    }
    double now_ms() const override { return clock_ms; }
    void publish(const std::string& key, const std::string& json_text) override { published[key] = json_text; }

    std::map<std::string, std::string> published;
    std::vector<std::string> gets;
    size_t queued() const { return pending_.size(); }

    // The analytic decoder (see the header comment), in the 1024 frame.
    static aff::studio::sam_decode_result analytic_decode(const aff::studio::sam_decode_request& req) {
        aff::studio::sam_decode_result r;
        const int n = int(req.point_labels.size());
        double x1 = -1, y1 = -1, x2 = -1, y2 = -1;
        for (int i = 0; i < n; ++i) {
            const float l = req.point_labels[size_t(i)];
            const double x = req.point_coords[size_t(2 * i)], y = req.point_coords[size_t(2 * i + 1)];
            if (l == 2) x1 = x, y1 = y;
            if (l == 3) x2 = x, y2 = y;
        }
        if (x2 < 0) {  // no box: a 20-frame-pixel square around the last positive click
            for (int i = n - 1; i >= 0; --i)
                if (req.point_labels[size_t(i)] == 1) {
                    const double x = req.point_coords[size_t(2 * i)], y = req.point_coords[size_t(2 * i + 1)];
                    x1 = x - 10, y1 = y - 10, x2 = x + 10, y2 = y + 10;
                    break;
                }
        }
        const int C = 3, S = aff::sam_low_res;
        r.candidates = C;
        r.scores = {0.5f, 0.9f, 0.3f};
        r.low_res.assign(size_t(C) * S * S, -8.f);
        for (int c = 0; c < C; ++c) {
            const double m = 8.0 * c;
            for (int v = 0; v < S; ++v)
                for (int u = 0; u < S; ++u) {
                    const double fx = u * 4 + 2, fy = v * 4 + 2;  // the low-res cell's centre in the frame
                    if (x2 >= 0 && fx >= x1 + m && fx <= x2 + 1 - m && fy >= y1 + m && fy <= y2 + 1 - m)
                        r.low_res[size_t(c) * S * S + size_t(v) * S + size_t(u)] = 8.f;
                }
        }
        r.millis = 1.5;
        return r;
    }

    const json* find_sample(const std::string& id) const {
        for (const json& s : samples)
            if (s["id"] == id) return &s;
        return nullptr;
    }

private:
    std::vector<std::function<void()>> pending_;
    void queue(std::function<void()> f) { pending_.push_back(std::move(f)); }

    static aff::studio::http_response ok(const json& j) { return {200, j.dump(), ""}; }
    static aff::studio::http_response err(int status, const std::string& code, const std::string& msg) {
        return {status, json{{"error", {{"code", code}, {"message", msg}}}}.dump(), ""};
    }

    std::optional<aff::rle> gt_union(const json& s) const {
        std::vector<aff::rle> parts;
        if (s.contains("gt") && s["gt"].contains("masks"))
            for (const json& m : s["gt"]["masks"]) parts.push_back(mask_entry(m));
        if (parts.empty()) return std::nullopt;
        return aff::rle_merge(parts).value();
    }
    std::optional<aff::rle> pred_union(const std::string& id) const {
        auto it = predictions.find(id);
        if (it == predictions.end() || !it->second.contains("masks")) return std::nullopt;
        std::vector<aff::rle> parts;
        for (const json& m : it->second["masks"]) parts.push_back(aff::rle_parse_json(m.dump()).value());
        const json& s = *find_sample(id);
        if (parts.empty()) return aff::rle_empty(s["height"].get<int>(), s["width"].get<int>());
        return aff::rle_merge(parts).value();
    }
    int answer_items(const std::string& id) const {
        auto it = predictions.find(id);
        if (it == predictions.end()) return 0;
        if (it->second.contains("items")) return int(it->second["items"].size());
        if (!it->second.contains("response")) return 0;
        return int(aff::response_parse(it->second["response"].get<std::string>()).parsed.items.size());
    }

    aff::studio::http_response answer_get(const std::string& path) {
        const std::string route = path.substr(0, path.find('?'));
        if (route == "/api/info") {
            json sam = sam_contract.empty() ? json(nullptr)
                                            : json{{"contract", sam_contract}, {"decoder", "/api/model/decoder.onnx"},
                                                   {"encoder", "enc.onnx"}};
            return ok({{"format", "affordance-studio/review-api"}, {"version", 1}, {"dataset", "assets/sample"},
                       {"samples", samples.size()}, {"user", ""}, {"last_seq", last_seq}, {"sam", sam},
                       {"token_required", false}});
        }
        if (route == "/api/samples") {
            json rows = json::array();
            for (size_t i = 0; i < samples.size(); ++i) {
                const json& s = samples[i];
                const std::string id = s["id"];
                auto g = gt_union(s);
                auto p = pred_union(id);
                json iou = g && p ? json(aff::rle_iou(*g, *p)) : json(nullptr);
                json reward = rewards.count(id) ? rewards.at(id)["total"] : json(nullptr);
                rows.push_back({{"index", i}, {"id", id}, {"object", s.value("object", "")},
                                {"part", s.value("part", "")}, {"affordance", s.value("affordance", "")},
                                {"instruction", s.value("instruction", "")}, {"judge", s.value("judge", "")},
                                {"iou", iou}, {"reward", reward}, {"items", answer_items(id)},
                                {"width", s["width"]}, {"height", s["height"]}});
            }
            return ok({{"rows", rows}});
        }
        if (route == "/api/sample") {
            const std::string id = query_value(path, "id");
            const json* s = find_sample(id);
            if (!s) return err(404, "unknown_id", "no sample '" + id + "'");
            auto g = gt_union(*s);
            auto p = pred_union(id);
            json ev = nullptr;
            if (g && p) {
                aff::overlap o = aff::rle_overlap(*g, *p);
                ev = {{"iou", aff::rle_iou(*g, *p)}, {"intersection", o.intersection}, {"union", o.union_},
                      {"gt_area", aff::rle_area(*g)}, {"pred_area", aff::rle_area(*p)}};
            }
            auto pit = predictions.find(id);
            return ok({{"sample", *s},
                       {"gt", g ? json::parse(aff::rle_to_json(*g)) : json(nullptr)},
                       {"prediction", pit == predictions.end() ? json(nullptr) : pit->second},
                       {"eval", ev},
                       {"reward", rewards.count(id) ? rewards.at(id) : json(nullptr)}});
        }
        if (route == "/api/decisions") {
            const std::string since = query_value(path, "since");
            const int64_t from = since.empty() ? 0 : std::stoll(since);
            json lines = json::array();
            for (const json& l : journal)
                if (l["seq"].get<int64_t>() > from) lines.push_back(l);
            return ok({{"last_seq", last_seq}, {"decisions", lines}});
        }
        return err(404, "unknown_id", "no route " + path);
    }

    aff::studio::http_response answer_post(const std::string& path, const std::string& body) {
        if (path == "/api/export") {
            json b = json::parse(body, nullptr, false);
            return ok({{"format", b.value("format", "")}, {"kept", 1}, {"out", "review/export"}});
        }
        if (path != "/api/decisions") return err(404, "unknown_id", "no route " + path);
        ++posts;
        post_bodies.push_back(body);
        if (fail_next_posts > 0) {
            --fail_next_posts;
            return {0, "", "connection refused"};
        }
        if (reject_next_posts > 0) {
            --reject_next_posts;
            return err(400, "invalid_argument", "refused by the test");
        }
        json b = json::parse(body, nullptr, false);
        json list = b.is_object() && b.contains("decisions") ? b["decisions"] : json::array({b});
        json seqs = json::array();
        for (const json& d : list) {
            auto parsed = aff::decision_parse(d.dump());
            if (!parsed || d.contains("seq")) {
                ++posts_invalid;
                continue;
            }
            seqs.push_back(append(parsed.value()));
        }
        return ok({{"seq", seqs}, {"last_seq", last_seq}});
    }
};

}  // namespace fixture
