// infer_cmd.cpp - `affordance infer`: stage 1 against an OpenAI-compatible server (or recorded
// responses), one predictions line per sample (docs/engine.md, "affordance infer").
//
// Flow: load the dataset; open OUT (keeping its complete lines, dropping a torn tail) and skip the
// (id, sample) pairs it already holds; build each request on the client's prep threads (decode the
// image, prepare it as the reasoner saw it -- the 840x840 squash by default --, render the versioned
// prompt, base64 the image into a data URL); send with N in flight; append each answer as it arrives
// (fsync'ed). A request that fails after its retries writes nothing: a rerun tries it again.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <unordered_map>

#include "aff/chat.h"
#include "aff/dataset.h"
#include "aff/geometry.h"
#include "aff/image.h"
#include "aff/prompt.h"
#include "aff/qwen_chat.h"
#include "aff/response.h"
#include "aff/image_processor.h"
#include "cli/commands.h"
#include "io/dataset_io.h"
#include "io/files.h"
#include "net/infer_run.h"
#include "net/net_common.h"
#include "reasoner/qwen_model.h"
#include "tasks/model.h"
#include "tasks/preprocess.h"

namespace aff::net {

namespace {

ojson num(double v) {
    if (v == double(int64_t(v))) return ojson(int64_t(v));
    return ojson(v);
}

// The key of one unit of work in OUT.
std::string unit_key(const std::string& id, int k) { return id + "\x1f" + std::to_string(k); }

}  // namespace

bool infer_is_local(const infer_options& o) {
    return o.api.endpoint.empty() && o.recorded.empty() && !o.api.model.empty() &&
           native::file_exists(native::path_join(o.api.model, "config.json"));
}

result<infer_summary> infer_run(const infer_options& o) {
    infer_summary sum;
    const auto t0 = std::chrono::steady_clock::now();
    const bool recorded = !o.recorded.empty();
    const bool local = infer_is_local(o);
    sum.local = local;
    if (o.api.endpoint.empty() && !recorded && !local && !o.api.model.empty())
        return make_error(errc::invalid_argument,
                          "--model '" + o.api.model +
                              "' without --endpoint must be a checkpoint folder (config.json, *.safetensors) for the "
                              "local reasoner; it has no config.json");
    if (o.api.endpoint.empty() && !recorded && !local)
        return make_error(errc::invalid_argument,
                          "no model to ask: give --endpoint URL (an OpenAI-compatible server, e.g. "
                          "http://127.0.0.1:8000/v1), --model DIR (a Qwen2.5-VL checkpoint folder, run locally) or "
                          "--recorded FILE (a predictions file with responses to replay)");
    if (!o.api.endpoint.empty() && recorded)
        return make_error(errc::invalid_argument,
                          "give either --endpoint or --recorded, not both (--recorded replays a file without "
                          "asking any server)");
    if (!recorded && o.api.model.empty())
        return make_error(errc::invalid_argument, "--model is required with --endpoint (the name the server serves)");
    if (o.samples < 1) return make_error(errc::invalid_argument, "--samples must be at least 1");

    result<native::dataset> ds = native::dataset_load(o.data);
    if (!ds) return ds.error();

    result<const prompt_template*> tpl = prompt_find(o.prompt);
    if (!tpl) return tpl.error();
    const prompt_template& t = *tpl.value();
    const std::string prompt_key(t.key);

    reasoner_image_options ro;
    if (o.resize == "squash840" || o.resize == "squash") {
        ro.resize = reasoner_resize::squash;
    } else if (o.resize == "smart" || o.resize == "smart_resize") {
        ro.resize = reasoner_resize::smart_resize;
    } else {
        return make_error(errc::invalid_argument, "--resize must be squash840 or smart, not '" + o.resize + "'",
                          "resize");
    }
    const std::string resize_name = ro.resize == reasoner_resize::squash ? "squash840" : "smart";
    if (o.image_format == "png") {
        ro.encoding = image_encoding::png;
    } else if (o.image_format == "jpeg" || o.image_format == "jpg") {
        ro.encoding = image_encoding::jpeg;
        if (o.jpeg_quality < 1 || o.jpeg_quality > 100)
            return make_error(errc::invalid_argument, "--jpeg-quality must be 1..100", "jpeg_quality");
        ro.jpeg_quality = o.jpeg_quality;
    } else {
        return make_error(errc::invalid_argument, "--image-format must be png or jpeg, not '" + o.image_format + "'",
                          "image_format");
    }

    // OUT: what is done, and whether it was written by a compatible run.
    jsonl_appender out;
    std::vector<ojson> kept;
    bool torn = false;
    if (status st = out.open(o.out, &kept, &torn); !st) return st.error();
    std::set<std::string> done;
    for (size_t i = 0; i < kept.size(); ++i) {
        const ojson& j = kept[i];
        const std::string id = json_id(j);
        auto mismatch = [&](const std::string& what) {
            error e = make_error(errc::invalid_argument,
                                 "line " + std::to_string(i + 1) + " (sample '" + id + "') " + what +
                                     ": this file was written by another run; write to another --out, or delete it");
            e.file = o.out;
            return e;
        };
        if (!ds->index.count(id)) return mismatch("names a sample the dataset lacks");
        const std::string src = j.value("source", std::string("model"));
        if (recorded != (src == "recorded"))
            return mismatch(recorded ? "holds a model's answer, not a recorded one"
                                     : "holds a recorded response, not a model's answer");
        if (!recorded) {
            if (j.value("prompt", std::string()) != prompt_key)
                return mismatch("used prompt '" + j.value("prompt", std::string()) + "', not '" + prompt_key + "'");
            if (j.value("model", std::string()) != o.api.model)
                return mismatch("was answered by model '" + j.value("model", std::string()) + "', not '" +
                                o.api.model + "'");
            if (j.value("resize", std::string()) != resize_name)
                return mismatch("used --resize " + j.value("resize", std::string()) + ", not " + resize_name);
        }
        done.insert(unit_key(id, j.value("sample", 0)));
    }
    sum.resumed = done.size();
    if (torn) std::fprintf(stderr, "note: %s ended in a torn line (a killed run): it was dropped\n", o.out.c_str());
    if (!done.empty())
        std::fprintf(stderr, "resuming: %zu line(s) already in %s are kept\n", done.size(), o.out.c_str());

    // ---- replay --------------------------------------------------------------------------------
    if (recorded) {
        result<std::string> text = native::file_read(o.recorded);
        if (!text) return text.error();
        std::unordered_map<std::string, ojson> rec;
        std::optional<error> bad;
        native::for_each_line(*text, [&](int64_t n, std::string_view l) {
            ojson j = ojson::parse(l, nullptr, false);
            if (j.is_discarded() || !j.is_object()) {
                bad = make_error(errc::parse_error, "not a JSON object line");
                bad->file = o.recorded;
                bad->line = n;
                return false;
            }
            const std::string id = json_id(j);
            if (id.empty() || !j.contains("response") || !j["response"].is_string()) {
                bad = make_error(errc::missing_field, "a recorded line needs 'id' and a string 'response'", "response");
                bad->file = o.recorded;
                bad->line = n;
                return false;
            }
            rec.emplace(id, std::move(j));
            return true;
        });
        if (bad) return *bad;
        std::fprintf(stderr, "affordance infer: no server: replaying the recorded responses of %s\n",
                     o.recorded.c_str());
        if (o.samples > 1)
            std::fprintf(stderr, "note: --samples %d ignored: a recorded file holds one response per sample\n",
                         o.samples);
        for (const sample& s : ds->samples) {
            ++sum.total;
            if (done.count(unit_key(s.id, 0))) continue;
            auto it = rec.find(s.id);
            if (it == rec.end()) {
                sum.missing.push_back(s.id);
                continue;
            }
            const ojson& r = it->second;
            ojson line;
            line["id"] = s.id;
            line["response"] = r["response"];
            line["coords"] = r.value("coords", std::string("model840"));
            line["prompt"] = r.contains("prompt") && r["prompt"].is_string() ? r["prompt"] : ojson("unknown");
            if (r.contains("resize")) line["resize"] = r["resize"];
            if (r.contains("model")) line["model"] = r["model"];
            line["source"] = "recorded";
            line["recorded_from"] = o.recorded;
            if (status st = out.append(line); !st) return st.error();
            ++sum.written;
        }
        sum.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        return sum;
    }

    // ---- ask the server ------------------------------------------------------------------------
    struct unit {
        size_t sample;
        int k;
    };
    std::vector<unit> units;
    for (size_t i = 0; i < ds->samples.size(); ++i)
        for (int k = 0; k < o.samples; ++k) {
            ++sum.total;
            if (!done.count(unit_key(ds->samples[i].id, k))) units.push_back({i, k});
        }
    if (o.samples > 1 && o.temperature == 0)
        std::fprintf(stderr, "note: --samples %d at --temperature 0 asks for the same greedy answer %d times\n",
                     o.samples, o.samples);

    // The data URL of a prepared image, shared by the K units of a sample and by the samples of one image
    // (consecutive in most datasets): a small cache keyed by the image path and size.
    std::mutex cache_mu;
    std::map<std::string, std::pair<size_t, std::shared_ptr<const std::string>>> cache;  // key -> (use, url)
    size_t use = 0;
    auto image_url = [&](const sample& s, size_t) -> result<std::shared_ptr<const std::string>> {
        const std::string key = s.image + "\x1f" + std::to_string(s.width) + "x" + std::to_string(s.height);
        {
            std::lock_guard<std::mutex> lk(cache_mu);
            if (auto it = cache.find(key); it != cache.end()) {
                it->second.first = ++use;
                return it->second.second;
            }
        }
        const std::string path = native::path_join(ds->dir, s.image);
        result<std::string> bytes = native::file_read(path);
        if (!bytes) return bytes.error();
        result<rgb_image> im = image_decode_rgb(reinterpret_cast<const uint8_t*>(bytes->data()), bytes->size(),
                                                400'000'000);
        if (!im) {
            error e = im.error();
            e.file = path;
            return e;
        }
        if (im->width != s.width || im->height != s.height)
            return io_error(path, "the image is " + std::to_string(im->width) + "x" + std::to_string(im->height) +
                                      " but sample '" + s.id + "' says " + std::to_string(s.width) + "x" +
                                      std::to_string(s.height) + ": fix its width/height in samples.jsonl");
        result<reasoner_image> ri = reasoner_image_prepare(*im, ro);
        if (!ri) return ri.error();
        auto url = std::make_shared<const std::string>(data_url_make(ri->mime, ri->bytes));
        std::lock_guard<std::mutex> lk(cache_mu);
        cache[key] = {++use, url};
        if (cache.size() > 16)  // drop the least recently used
            cache.erase(std::min_element(cache.begin(), cache.end(), [](const auto& a, const auto& b) {
                return a.second.first < b.second.first;
            }));
        return url;
    };

    // One predictions line for unit i's answer (the fields every source shares).
    auto answer_line = [&](size_t i, const std::string& content) {
        const sample& s = ds->samples[units[i].sample];
        result<reasoner_image_plan> plan = reasoner_image_plan_make({s.width, s.height}, ro);
        ojson line;
        line["id"] = s.id;
        line["response"] = content;
        if (plan && plan->coords == "model840") {
            line["coords"] = "model840";
        } else if (plan) {
            // smart_resize: the answer is in the sent image's pixels (w' x h'), a space predictions v1 has no
            // name for; the items are written mapped to ORIGINAL pixels and `coords` describes them.
            line["coords"] = "original";
            line["answer_space"] = plan->coords;
            response rp = response_parse(content);
            ojson items = ojson::array();
            if (rp.answer.state != block_state::none && rp.parsed.json_ok)
                for (const answer_item& a : rp.parsed.items) {
                    ojson it = ojson::object();
                    if (a.bbox_ok) {
                        box b = box_model_to_original(a.bbox, plan->original, plan->answer_space);
                        it["bbox_2d"] = {num(b.x1), num(b.y1), num(b.x2), num(b.y2)};
                    }
                    if (a.point_ok) {
                        point p = point_model_to_original(a.point, plan->original, plan->answer_space);
                        it["point_2d"] = {num(p.x), num(p.y)};
                    }
                    if (a.affordance_ok) it["affordance"] = a.affordance;
                    items.push_back(it);
                }
            line["items"] = items;
            line["items_coords"] = "original";
        }
        line["prompt"] = prompt_key;
        line["resize"] = resize_name;
        line["image_format"] = image_encoding_name(ro.encoding);
        line["model"] = o.api.model;
        if (o.samples > 1) line["sample"] = units[i].k;
        line["temperature"] = o.temperature;
        return line;
    };

    if (local) {
        // ---- the local reasoner: the same prompt, the same prepared (840-squashed) image, generated here.
        reasoner::run_options rn;
        rn.device = o.device, rn.dtype = o.dtype, rn.threads = o.threads;
        if (o.batch < 1) return make_error(errc::invalid_argument, "--batch must be at least 1", "batch");
        std::fprintf(stderr, "affordance infer: loading %s (%s, %s)\n", o.api.model.c_str(), o.device.c_str(),
                     o.dtype.c_str());
        auto model = reasoner::qwen_model::load(o.api.model, rn);
        if (!model) return model.error();
        auto tok = tasks::model_load_tokenizer(o.api.model);
        if (!tok) return tok.error();
        auto icfg = native::qwen_image_config_load_model(o.api.model);
        if (!icfg) return icfg.error();
        const qwen_config& mc = (*model)->config();
        const auto g0 = std::chrono::steady_clock::now();
        size_t finished = 0;
        for (size_t b0 = 0; b0 < units.size(); b0 += size_t(o.batch)) {
            const size_t b1 = std::min(units.size(), b0 + size_t(o.batch));
            std::vector<reasoner::prompt_input> batch;
            std::vector<size_t> which;
            std::vector<uint64_t> seeds;
            for (size_t i = b0; i < b1; ++i) {
                const sample& s = ds->samples[units[i].sample];
                auto fail = [&](const error& e) { sum.failures.push_back("sample '" + s.id + "': " + error_string(e)); };
                prompt_vars v;
                v.instruction = s.instruction;
                if (v.instruction.empty() && !s.object.empty() && !s.affordance.empty())
                    v.instruction = prompt_agd20k_query(s.object, s.affordance);
                result<std::string> text = prompt_render(t, v);
                if (!text) { fail(text.error()); continue; }
                // The image exactly as the server path sends it (PNG of the prepared pixels), decoded back.
                result<std::shared_ptr<const std::string>> url = image_url(s, units[i].sample);
                if (!url) { fail(url.error()); continue; }
                result<data_url> du = data_url_parse(**url);
                if (!du) { fail(du.error()); continue; }
                result<rgb_image> im = image_decode_rgb(du->bytes.data(), du->bytes.size(), 400'000'000);
                if (!im) { fail(im.error()); continue; }
                result<qwen_pixel_values> pv = qwen_image_preprocess(*im, *icfg);
                if (!pv) { fail(pv.error()); continue; }
                reasoner::prompt_input in;
                reasoner::image_tensor it;
                it.rows = pv->rows, it.cols = pv->cols, it.grid_t = pv->grid_t, it.grid_h = pv->grid_h,
                it.grid_w = pv->grid_w;
                it.pixel_values = std::move(pv->data);
                auto ids = qwen_chat_encode(*tok, {chat_image(), chat_text(*text)}, {{it.grid_t, it.grid_h, it.grid_w}},
                                            mc.vision.spatial_merge_size, std::string(t.system));
                if (!ids) { fail(ids.error()); continue; }
                in.ids.assign(ids->begin(), ids->end());
                in.images.push_back(std::move(it));
                batch.push_back(std::move(in));
                which.push_back(i);
                seeds.push_back(uint64_t(o.seed >= 0 ? o.seed : 0) + uint64_t(units[i].k));
            }
            if (batch.empty()) continue;
            reasoner::sample_options so;
            so.max_new_tokens = o.max_tokens;
            so.temperature = o.temperature;
            so.row_seeds = seeds;
            const auto tb = std::chrono::steady_clock::now();
            auto gen = (*model)->generate(batch, so);
            if (!gen) return gen.error();
            const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - tb).count();
            for (size_t r = 0; r < which.size(); ++r) {
                const reasoner::generation& g = (*gen)[r];
                std::vector<int32_t> ids32(g.ids.begin(), g.ids.end());
                ojson line = answer_line(which[r], tokenizer_decode(*tok, ids32, /*skip_special=*/true));
                line["timing"] = {{"ms", int64_t(ms + 0.5)}, {"batch", which.size()}};
                line["usage"] = {{"prompt_tokens", batch[r].ids.size()},
                                 {"completion_tokens", g.ids.size()},
                                 {"total_tokens", batch[r].ids.size() + g.ids.size()}};
                line["finish_reason"] = g.stopped ? "stop" : "length";
                line["device"] = o.device;
                line["dtype"] = o.dtype;
                line["source"] = "model";
                if (status st = out.append(line); !st) return st.error();
                ++sum.written;
                sum.new_tokens += g.ids.size();
            }
            finished = b1;
            const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - g0).count();
            const double eta = el / double(finished) * double(units.size() - finished);
            std::fprintf(stderr, "infer: %zu/%zu answers (%.0f%%), %.2f s each, %.1f tokens/s, ETA %.0f s\n", finished,
                         units.size(), 100.0 * double(finished) / double(units.size()), el / double(finished),
                         el > 0 ? double(sum.new_tokens) / el : 0.0, eta);
        }
        sum.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        return sum;
    }

    const std::string url = chat_url(o.api.endpoint);
    http_client client(api_options_http(o.api, "infer"));
    auto build = [&](size_t i) -> http_request {
        http_request r;
        r.url = url;
        const sample& s = ds->samples[units[i].sample];
        prompt_vars v;
        v.instruction = s.instruction;
        if (v.instruction.empty() && !s.object.empty() && !s.affordance.empty())
            v.instruction = prompt_agd20k_query(s.object, s.affordance);  // AGD20K-style sample
        result<std::string> text = prompt_render(t, v);
        if (!text) {
            r.error = "sample '" + s.id + "': " + error_string(text.error());
            return r;
        }
        result<std::shared_ptr<const std::string>> img = image_url(s, units[i].sample);
        if (!img) {
            r.error = "sample '" + s.id + "': " + error_string(img.error());
            return r;
        }
        chat_request rq;
        rq.model = o.api.model;
        rq.system = std::string(t.system);
        rq.image_urls = {**img};
        rq.text = *text;
        rq.temperature = o.temperature;
        rq.max_tokens = o.max_tokens;
        if (o.seed >= 0) rq.seed = o.seed + units[i].k;
        result<std::string> body = chat_request_json(rq);
        if (!body) {
            r.error = "sample '" + s.id + "': " + error_string(body.error());
            return r;
        }
        r.body = std::move(*body);
        return r;
    };
    std::optional<error> fatal;
    auto on_done = [&](size_t i, const http_outcome& res) -> bool {
        const sample& s = ds->samples[units[i].sample];
        if (!res.ok) {
            sum.failures.push_back(s.id + (o.samples > 1 ? "#" + std::to_string(units[i].k) : "") + ": " + res.error);
            return true;
        }
        result<chat_response> cr = chat_response_parse(res.body);
        if (!cr || cr->choices.empty()) {  // cannot happen: the client's check passed
            sum.failures.push_back(s.id + ": unusable body");
            return true;
        }
        const chat_choice& c = cr->choices[0];
        ojson line = answer_line(i, c.content);
        if (!cr->model.empty() && cr->model != o.api.model) line["served_model"] = cr->model;
        line["timing"] = {{"ms", int64_t(res.ms + 0.5)}, {"attempts", res.attempts}};
        if (!res.retried.empty()) line["timing"]["retried"] = res.retried;
        if (cr->has_usage)
            line["usage"] = {{"prompt_tokens", cr->usage.prompt_tokens},
                             {"completion_tokens", cr->usage.completion_tokens},
                             {"total_tokens", cr->usage.total_tokens}};
        if (!c.finish_reason.empty()) line["finish_reason"] = c.finish_reason;
        if (!c.reasoning.empty()) line["reasoning_content"] = c.reasoning;
        line["source"] = "model";
        if (status st = out.append(line); !st) {
            fatal = st.error();
            return false;
        }
        ++sum.written;
        return true;
    };
    sum.http = client.run(units.size(), build, on_done, chat_body_problem);
    if (fatal) return *fatal;
    sum.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return sum;
}

std::string http_summary_text(const http_stats& h) {
    std::string s = std::to_string(h.attempts) + " attempts, " + std::to_string(h.retries) + " retries";
    std::string f;
    for (int k = 1; k < 9; ++k)
        if (h.faults[k]) f += (f.empty() ? "" : ", ") + std::string(http_fault_name(http_fault(k))) + " " +
                              std::to_string(h.faults[k]);
    if (!f.empty()) s += " (" + f + ")";
    return s;
}

int infer_print(const infer_options& o, const result<infer_summary>& r) {
    if (!r) {
        print_error(r.error());
        return r.error().code == errc::invalid_argument ? 2 : 1;
    }
    const infer_summary& s = *r;
    const double rate = s.wall_s > 0 ? double(s.http.done) / s.wall_s : 0;
    if (s.local) {
        std::fprintf(stderr,
                     "affordance infer: %zu/%zu line(s) in %s (%zu new, %zu kept from before); %zu failed; %.2f s; "
                     "local reasoner %s, %zu new tokens (%.1f tokens/s)\n",
                     s.resumed + s.written, s.total, o.out.c_str(), s.written, s.resumed, s.failures.size(), s.wall_s,
                     o.api.model.c_str(), s.new_tokens, s.wall_s > 0 ? double(s.new_tokens) / s.wall_s : 0.0);
        return report_failures(s.failures);
    }
    std::fprintf(stderr,
                 "affordance infer: %zu/%zu line(s) in %s (%zu new, %zu kept from before)%s; %zu failed; %.2f s, "
                 "%.1f req/s; %s\n",
                 s.resumed + s.written, s.total, o.out.c_str(), s.written, s.resumed,
                 o.recorded.empty() ? "" : " (recorded responses)", s.failures.size(), s.wall_s, rate,
                 o.recorded.empty() ? http_summary_text(s.http).c_str() : "no requests");
    if (!s.missing.empty()) {
        std::string ids;
        for (size_t i = 0; i < s.missing.size() && i < 10; ++i) ids += (i ? ", " : "") + s.missing[i];
        std::fprintf(stderr, "note: %zu sample(s) have no recorded response and are left out: %s%s\n",
                     s.missing.size(), ids.c_str(), s.missing.size() > 10 ? ", ..." : "");
    }
    return report_failures(s.failures);
}

}  // namespace aff::net

namespace aff::cli {

void infer_register(CLI::App& app, int& exit_code) {
    auto o = std::make_shared<net::infer_options>();
    CLI::App* c = app.add_subcommand(
        "infer", "Stage 1: ask an OpenAI-compatible server (or replay recorded responses) for each sample's answer");
    c->add_option("--data", o->data, "Dataset folder (samples.jsonl; images relative to it)")->required();
    c->add_option("--out", o->out, "Predictions JSONL to append to (a rerun skips the samples it holds)")->required();
    net::api_options_add(c, o->api, false);
    c->add_option("--samples", o->samples, "Answers per sample (K > 1 writes 'sample': 0..K-1)")->capture_default_str();
    c->add_option("--temperature", o->temperature, "Sampling temperature (0: greedy, as the reference)")
        ->capture_default_str();
    c->add_option("--max-tokens", o->max_tokens, "max_tokens per answer")->capture_default_str();
    c->add_option("--seed", o->seed, "Request seed (answer k gets seed+k; -1: none)")->capture_default_str();
    c->add_option("--prompt", o->prompt, "Prompt template id or id@version")->capture_default_str();
    c->add_option("--resize", o->resize,
                  "How the image is sent: squash840 (840x840, aspect ignored, as the reference) or smart "
                  "(Qwen2.5-VL smart_resize)")
        ->capture_default_str();
    c->add_option("--image-format", o->image_format,
                  "How the image is encoded in the request: png (lossless, the reference's pixels) or jpeg "
                  "(much faster to encode for photos; lossy)")
        ->capture_default_str();
    c->add_option("--jpeg-quality", o->jpeg_quality, "JPEG quality 1..100 (with --image-format jpeg)")
        ->capture_default_str();
    c->add_option("--device", o->device, "Local reasoner (--model DIR): cpu | cuda | cuda:N")->capture_default_str();
    c->add_option("--dtype", o->dtype, "Local reasoner: fp32 | bf16 | fp16")->capture_default_str();
    c->add_option("--batch", o->batch, "Local reasoner: prompts generated together")->capture_default_str();
    c->add_option("--threads", o->threads, "Local reasoner: CPU threads (0: all cores)")->capture_default_str();
    c->add_option("--max-new-tokens", o->max_tokens, "Same as --max-tokens");
    c->add_option("--recorded", o->recorded,
                  "Replay this predictions file's responses instead of asking a server (no --endpoint)");
    c->callback([o, &exit_code] { exit_code = net::infer_print(*o, net::infer_run(*o)); });
}

}  // namespace aff::cli
