// rewrite_cmd.cpp - `affordance rewrite`: the ReasonAff construction step (paper, "Prompt for generating
// reasoning-based instructions"; affordance-r1.md section 8): a VLM rewrites each direct instruction into
// an implicit one, given the image and optionally a human-object-interaction (HOI) image. A rewrite that
// names the object or the part leaks the answer: it is rejected and asked again (up to --leak-retries),
// and every rejected text is recorded.
//
// Output: a dataset folder copy. OUT/samples.jsonl keeps every field of each input line, with
// `instruction` replaced and `original_instruction` added; `rewrite` records model, prompt, attempts
// and the rejected texts. OUT/rewrite.jsonl is the append-only, fsync'ed log of finished samples (the
// checkpoint: a rerun skips them); OUT/samples.jsonl is written (atomically) once every sample is done.
// Images and PNG masks are hard-linked (copied across file systems) to the same relative paths.
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstring>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <set>
#include <unordered_map>

#include "aff/chat.h"
#include "aff/dataset.h"
#include "aff/prompt.h"
#include "cli/commands.h"
#include "io/dataset_io.h"
#include "io/files.h"
#include "net/infer_run.h"
#include "net/net_common.h"

namespace aff::net {

namespace {

namespace fs = std::filesystem;

struct rewrite_options {
    std::string data, out, hoi_field, prompt;
    api_options api;
    double temperature = 0.7;  // diversity is the point of the step
    int max_tokens = 256;
    int leak_retries = 2;
};

std::string lower(std::string s) {
    for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

bool is_word(char c) { return std::isalnum(static_cast<unsigned char>(c)) != 0; }

// Whether `text` contains `name` ('_' read as ' ') as whole words, also with a plural "s" / "es".
bool names(const std::string& text, std::string n) {
    const std::string t = lower(text);
    std::replace(n.begin(), n.end(), '_', ' ');
    n = lower(n);
    while (!n.empty() && n.back() == ' ') n.pop_back();
    if (n.size() < 2) return false;
    for (size_t p = t.find(n); p != std::string::npos; p = t.find(n, p + 1)) {
        if (p > 0 && is_word(t[p - 1])) continue;
        size_t e = p + n.size();
        if (e < t.size() && t[e] == 's') ++e;
        else if (e + 1 < t.size() && t[e] == 'e' && t[e + 1] == 's') e += 2;
        if (e >= t.size() || !is_word(t[e]) || p + n.size() >= t.size() || !is_word(t[p + n.size()])) return true;
    }
    return false;
}

// Why `text` leaks the answer ("names the part ('handle')"), or "" when it does not.
std::string leak_reason(const std::string& text, const sample& s) {
    std::string why;
    if (names(text, s.object)) why = "the object ('" + s.object + "')";
    if (names(text, s.part)) why += (why.empty() ? "" : " and ") + std::string("the part ('") + s.part + "')";
    return why.empty() ? why : "names " + why;
}

// The instruction from the VLM's reply: a JSON {"instruction": ...} when it wrote one, else the first
// non-empty line, trimmed of quotes and a "Instruction:" label.
std::string clean_reply(const std::string& reply) {
    ojson j = ojson::parse(reply, nullptr, false);
    if (j.is_object() && j.contains("instruction") && j["instruction"].is_string()) return j["instruction"];
    std::string s = reply;
    size_t b = s.find_first_not_of(" \t\r\n");
    if (b == std::string::npos) return {};
    s = s.substr(b);
    s = s.substr(0, s.find('\n'));
    while (!s.empty() && (s.back() == ' ' || s.back() == '\r')) s.pop_back();
    for (const char* label : {"Instruction:", "instruction:", "Rewritten instruction:"})
        if (s.rfind(label, 0) == 0) s = s.substr(std::strlen(label));
    b = s.find_first_not_of(" ");
    s = b == std::string::npos ? std::string() : s.substr(b);
    if (s.size() >= 2 && (s.front() == '"' || s.front() == '\'') && s.back() == s.front()) s = s.substr(1, s.size() - 2);
    return s;
}

std::string mime_of(const std::string& path, const std::string& bytes) {
    if (bytes.size() >= 3 && uint8_t(bytes[0]) == 0xFF && uint8_t(bytes[1]) == 0xD8) return "image/jpeg";
    if (bytes.size() >= 8 && bytes.compare(1, 3, "PNG") == 0) return "image/png";
    if (bytes.size() >= 12 && bytes.compare(8, 4, "WEBP") == 0) return "image/webp";
    const std::string ext = lower(fs::path(path).extension().string());
    return ext == ".jpg" || ext == ".jpeg" ? "image/jpeg" : "image/png";
}

// Links (or copies) DATA/rel to OUT/rel.
std::optional<error> link_into(const std::string& data, const std::string& out, const std::string& rel) {
    if (rel.empty()) return std::nullopt;
    const fs::path r(rel);
    if (r.is_absolute() || rel.find("..") != std::string::npos) return std::nullopt;  // referenced as is
    const fs::path src = fs::path(data) / r, dst = fs::path(out) / r;
    std::error_code ec;
    if (fs::exists(dst, ec)) return std::nullopt;
    fs::create_directories(dst.parent_path(), ec);
    fs::create_hard_link(src, dst, ec);
    if (ec) {
        ec.clear();
        fs::copy_file(src, dst, ec);
    }
    if (ec) return io_error(dst.string(), "cannot link or copy " + src.string() + ": " + ec.message());
    return std::nullopt;
}

int run_rewrite(const rewrite_options& o) {
    const auto t0 = std::chrono::steady_clock::now();
    if (o.api.model.empty()) {
        std::fprintf(stderr, "error: --model is required (the VLM that rewrites the instructions)\n");
        return 2;
    }
    if (fs::exists(o.out) && fs::equivalent(o.out, o.data)) {
        std::fprintf(stderr, "error: --out must be another folder than --data (the dataset is copied)\n");
        return 2;
    }
    // The template: --prompt, else the newest rewrite template.
    const prompt_template* tpl = nullptr;
    if (!o.prompt.empty()) {
        result<const prompt_template*> t = prompt_find(o.prompt);
        if (!t) {
            print_error(t.error());
            return 2;
        }
        tpl = *t;
    } else {
        for (const prompt_template& t : prompt_templates())
            if (t.kind == prompt_kind::rewrite) tpl = &t;
    }
    if (!tpl || tpl->kind != prompt_kind::rewrite) {
        std::fprintf(stderr, "error: no rewrite prompt template (--prompt names one of kind rewrite: %s)\n",
                     prompt_known_keys().c_str());
        return 2;
    }
    const std::string prompt_key(tpl->key);

    result<native::dataset> ds = native::dataset_load(o.data);
    if (!ds) {
        print_error(ds.error());
        return 1;
    }
    // The raw lines, to keep every field verbatim.
    const std::string samples_path = native::path_join(o.data, "samples.jsonl");
    result<std::string> raw = native::file_read(samples_path);
    if (!raw) {
        print_error(raw.error());
        return 1;
    }
    std::vector<ojson> lines;
    native::for_each_line(*raw, [&](int64_t, std::string_view l) {
        lines.push_back(ojson::parse(l, nullptr, false));
        return true;
    });
    if (lines.size() != ds->samples.size()) {
        std::fprintf(stderr, "error: %s: %zu lines but %zu samples loaded\n", samples_path.c_str(), lines.size(),
                     ds->samples.size());
        return 1;
    }
    if (status st = native::make_dirs(o.out); !st) {
        print_error(st.error());
        return 1;
    }

    jsonl_appender log;
    std::vector<ojson> kept;
    bool torn = false;
    const std::string log_path = native::path_join(o.out, "rewrite.jsonl");
    if (status st = log.open(log_path, &kept, &torn); !st) {
        print_error(st.error());
        return 1;
    }
    std::unordered_map<std::string, ojson> finished;
    for (ojson& j : kept) {
        const std::string id = json_id(j);  // before the move: ojson's operator= takes its argument by value
        finished[id] = std::move(j);
    }
    if (torn) std::fprintf(stderr, "note: %s ended in a torn line (a killed run): it was dropped\n", log_path.c_str());
    if (!finished.empty()) std::fprintf(stderr, "resuming: %zu sample(s) already rewritten\n", finished.size());

    struct job {
        size_t sample;
        std::vector<ojson> rejected;
        int attempts = 0;
    };
    std::vector<job> pending;
    for (size_t i = 0; i < ds->samples.size(); ++i) {
        const sample& s = ds->samples[i];
        if (finished.count(s.id)) continue;
        if (s.instruction.empty()) {  // nothing to rewrite: recorded as such
            ojson line = lines[i];
            line["rewrite"] = {{"status", "skipped"}, {"reason", "the sample has no instruction"}};
            if (status st = log.append(line); !st) {
                print_error(st.error());
                return 1;
            }
            finished[s.id] = line;
            continue;
        }
        pending.push_back({i, {}, 0});
    }

    const std::string url = chat_url(o.api.endpoint);
    http_client client(api_options_http(o.api, "rewrite"));
    size_t n_leaks = 0, n_failed = 0, n_gave_up = 0;
    http_stats total_http;
    std::vector<std::string> failures;
    for (int round = 0; round <= o.leak_retries && !pending.empty(); ++round) {
        std::vector<job> next;
        auto build = [&](size_t k) -> http_request {
            http_request r;
            r.url = url;
            const sample& s = ds->samples[pending[k].sample];
            prompt_vars v;
            v.instruction = s.instruction;
            v.object = s.object;
            v.part = s.part;
            v.affordance = s.affordance;
            result<std::string> text = prompt_render(*tpl, v);
            if (!text) {
                r.error = "sample '" + s.id + "': " + error_string(text.error());
                return r;
            }
            chat_request rq;
            rq.model = o.api.model;
            rq.system = std::string(tpl->system);
            const std::string path = native::path_join(ds->dir, s.image);
            result<std::string> bytes = native::file_read(path);
            if (!bytes) {
                r.error = "sample '" + s.id + "': " + error_string(bytes.error());
                return r;
            }
            rq.image_urls.push_back(data_url_make(mime_of(path, *bytes),
                                                  std::vector<uint8_t>(bytes->begin(), bytes->end())));
            if (!o.hoi_field.empty()) {
                const ojson& line = lines[pending[k].sample];
                if (line.contains(o.hoi_field) && line[o.hoi_field].is_string()) {
                    const std::string hp = native::path_join(ds->dir, line[o.hoi_field].get<std::string>());
                    result<std::string> hb = native::file_read(hp);
                    if (!hb) {
                        r.error = "sample '" + s.id + "': the HOI image (field '" + o.hoi_field +
                                  "'): " + error_string(hb.error());
                        return r;
                    }
                    rq.image_urls.push_back(
                        data_url_make(mime_of(hp, *hb), std::vector<uint8_t>(hb->begin(), hb->end())));
                }
            }
            rq.text = *text;
            rq.temperature = o.temperature;
            rq.max_tokens = o.max_tokens;
            result<std::string> body = chat_request_json(rq);
            if (!body) {
                r.error = "sample '" + s.id + "': " + error_string(body.error());
                return r;
            }
            r.body = std::move(*body);
            return r;
        };
        std::optional<error> fatal;
        auto on_done = [&](size_t k, const http_outcome& res) -> bool {
            job& jb = pending[k];
            const sample& s = ds->samples[jb.sample];
            ++jb.attempts;
            if (!res.ok) {
                ++n_failed;
                failures.push_back(s.id + ": " + res.error);
                return true;
            }
            result<chat_response> cr = chat_response_parse(res.body);
            const std::string text = cr && !cr->choices.empty() ? clean_reply(cr->choices[0].content) : std::string();
            const std::string leak = leak_reason(text, s);
            const bool empty = text.empty();
            if (!leak.empty() || empty) {
                ++n_leaks;
                jb.rejected.push_back({{"text", text}, {"why", empty ? std::string("empty reply") : leak}});
                if (round < o.leak_retries) {
                    next.push_back(jb);
                    return true;
                }
            }
            ojson line = lines[jb.sample];
            const bool accepted = leak.empty() && !empty;
            line["original_instruction"] = s.instruction;
            if (accepted) line["instruction"] = text;
            else ++n_gave_up;
            line["rewrite"] = {{"status", accepted ? "rewritten" : "leaked"},
                               {"model", o.api.model},
                               {"prompt", prompt_key},
                               {"attempts", jb.attempts},
                               {"rejected", jb.rejected}};
            if (!accepted) line["rewrite"]["reason"] = "every attempt named the object or part: the original is kept";
            if (!o.hoi_field.empty()) line["rewrite"]["hoi_image_field"] = o.hoi_field;
            if (status st = log.append(line); !st) {
                fatal = st.error();
                return false;
            }
            finished[s.id] = line;
            return true;
        };
        http_stats h = client.run(pending.size(), build, on_done, chat_body_problem);
        total_http.attempts += h.attempts;
        total_http.retries += h.retries;
        for (int f = 0; f < 9; ++f) total_http.faults[f] += h.faults[f];
        if (fatal) {
            print_error(*fatal);
            return 1;
        }
        pending = std::move(next);
    }

    // The dataset copy, once every sample is done.
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (finished.size() < ds->samples.size()) {
        for (size_t i = 0; i < failures.size() && i < 20; ++i) std::fprintf(stderr, "failed: %s\n", failures[i].c_str());
        std::fprintf(stderr,
                     "affordance rewrite: %zu/%zu samples done (%zu request(s) failed): rerun the same command to "
                     "retry the rest; %s is written when all are done\n",
                     finished.size(), ds->samples.size(), n_failed, native::path_join(o.out, "samples.jsonl").c_str());
        return 1;
    }
    std::string text;
    for (size_t i = 0; i < ds->samples.size(); ++i) {
        const sample& s = ds->samples[i];
        const ojson& line = finished[s.id];
        text += line.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
        if (auto e = link_into(o.data, o.out, s.image)) {
            print_error(*e);
            return 1;
        }
        for (const mask_ref& m : s.gt_masks)
            if (!m.inline_rle)
                if (auto e = link_into(o.data, o.out, m.png_path)) {
                    print_error(*e);
                    return 1;
                }
        if (!s.gt_heatmap.empty())
            if (auto e = link_into(o.data, o.out, s.gt_heatmap)) {
                print_error(*e);
                return 1;
            }
    }
    const std::string manifest = native::path_join(o.data, "dataset.json");
    if (native::file_exists(manifest)) {
        result<std::string> m = native::file_read(manifest);
        if (m) (void)write_atomic(native::path_join(o.out, "dataset.json"), *m);
    }
    if (status st = write_atomic(native::path_join(o.out, "samples.jsonl"), text); !st) {
        print_error(st.error());
        return 1;
    }
    size_t rewritten = 0;
    for (auto& kv : finished) rewritten += kv.second.contains("rewrite") &&
                                           kv.second["rewrite"].value("status", std::string()) == "rewritten";
    std::fprintf(stderr,
                 "affordance rewrite: %zu samples -> %s: %zu rewritten, %zu kept their original (every attempt "
                 "leaked), %zu leaking rewrite(s) rejected and asked again; %.2f s; %s\n",
                 ds->samples.size(), o.out.c_str(), rewritten, n_gave_up, n_leaks, secs,
                 http_summary_text(total_http).c_str());
    return 0;
}

}  // namespace

}  // namespace aff::net

namespace aff::cli {

void rewrite_register(CLI::App& app, int& exit_code) {
    auto o = std::make_shared<net::rewrite_options>();
    CLI::App* c = app.add_subcommand(
        "rewrite", "ReasonAff construction: a VLM rewrites direct instructions into implicit, non-leaking ones");
    c->add_option("--data", o->data, "Dataset folder to read")->required();
    c->add_option("--out", o->out, "Dataset folder to write (a copy with the new instructions)")->required();
    net::api_options_add(c, o->api, true);
    c->add_option("--hoi-image", o->hoi_field,
                  "Sample field holding a human-object-interaction image path (sent as a second image)");
    c->add_option("--prompt", o->prompt, "Rewrite prompt template id or id@version (default: the newest)");
    c->add_option("--temperature", o->temperature, "Sampling temperature")->capture_default_str();
    c->add_option("--max-tokens", o->max_tokens, "max_tokens per reply")->capture_default_str();
    c->add_option("--leak-retries", o->leak_retries,
                  "How many times a rewrite that names the object or part is asked again")
        ->capture_default_str();
    c->callback([o, &exit_code] { exit_code = net::run_rewrite(*o); });
}

}  // namespace aff::cli
