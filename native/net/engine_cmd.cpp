// engine_cmd.cpp - `affordance engine --data DIR --config engine.json`: the data engine loop of the
// Affordance-R1 paper's appendix ("Future work: Affordance Data Engine"): the reasoner proposes
// (infer, or recorded responses), the segmenter turns answers into masks, rewards and metrics are
// computed where GT exists, a judge (a VLM, or the geometric judge) filters, and what is left forms a
// review queue for the studio. docs/engine.md documents engine.json, the files and the summary.
//
// Every step writes one file in the work folder and that file is its checkpoint: infer and judge append
// per sample (a rerun skips what they hold), segment resumes from its .partial, and the cheap steps
// (score, queue, summary) are rewritten atomically from their inputs. A rerun after a kill or a failure
// therefore redoes only what was not finished.
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <unordered_map>

#include "aff/dataset.h"
#include "aff/geometry.h"
#include "aff/reward.h"
#include "cli/cli.h"
#include "cli/commands.h"
#include "io/dataset_io.h"
#include "io/files.h"
#include "net/infer_run.h"
#include "net/net_common.h"
#include "tasks/eval.h"
#include "tasks/segment.h"

namespace aff::net {

namespace {

namespace fs = std::filesystem;

struct engine_config {
    std::string work_dir = "engine-run";
    infer_options infer;
    std::string segmenter = "grabcut";
    int segment_threads = 0;
    std::string segment_cache;
    std::string reward_profile = "reference";
    std::string empty_both = "zero";
    judge_options judge;
    std::string queue = "queue.jsonl";
};

struct step_report {
    std::string name, status, out, note;
    size_t lines = 0;
    double seconds = 0;
};

std::string resolve(const std::string& base, const std::string& p) {
    if (p.empty() || fs::path(p).is_absolute()) return p;
    return (fs::path(base) / p).lexically_normal().string();
}

// Reads the server options of an "infer" or "judge" object.
std::optional<error> read_api(const ojson& j, api_options& a, const std::string& where) {
    auto str = [&](const char* k, std::string& v) -> std::optional<error> {
        if (!j.contains(k) || j[k].is_null()) return std::nullopt;
        if (!j[k].is_string()) return make_error(errc::wrong_type, "must be a string", where + "." + k);
        v = j[k].get<std::string>();
        return std::nullopt;
    };
    auto number = [&](const char* k, auto& v) -> std::optional<error> {
        if (!j.contains(k) || j[k].is_null()) return std::nullopt;
        if (!j[k].is_number()) return make_error(errc::wrong_type, "must be a number", where + "." + k);
        v = j[k].get<std::decay_t<decltype(v)>>();
        return std::nullopt;
    };
    for (auto e : {str("endpoint", a.endpoint), str("model", a.model), str("api_key_env", a.api_key_env),
                   number("concurrency", a.concurrency), number("timeout_s", a.timeout_s),
                   number("connect_timeout_s", a.connect_timeout_s), number("retries", a.retries),
                   number("backoff_s", a.backoff_s)})
        if (e) return e;
    return std::nullopt;
}

result<engine_config> config_load(const std::string& path) {
    result<std::string> text = native::file_read(path);
    if (!text) return text.error();
    ojson j = ojson::parse(*text, nullptr, false);
    auto bad = [&](error e) {
        e.file = path;
        return e;
    };
    if (j.is_discarded() || !j.is_object())
        return bad(make_error(errc::parse_error, "not a JSON object (docs/engine.md shows engine.json)"));
    if (j.value("format", std::string("affordance-studio/engine")) != "affordance-studio/engine")
        return bad(make_error(errc::invalid_argument, "'format' must be \"affordance-studio/engine\"", "format"));
    if (j.contains("version") && (!j["version"].is_number_integer() || j["version"].get<int>() > 1))
        return bad(make_error(errc::unsupported, "engine.json version " + j["version"].dump() +
                                                     " is newer than this build reads (1): update affordance",
                              "version"));
    static const char* known[] = {"format", "version", "work_dir", "infer", "segment", "reward", "eval", "judge", "queue"};
    for (auto it = j.begin(); it != j.end(); ++it)
        if (std::find_if(std::begin(known), std::end(known), [&](const char* k) { return it.key() == k; }) ==
            std::end(known))
            return bad(make_error(errc::invalid_argument,
                                  "unknown key '" + it.key() +
                                      "' (known: work_dir, infer, segment, reward, eval, judge, queue)",
                                  it.key()));
    engine_config c;
    const std::string base = fs::path(path).parent_path().string();
    try {
        c.work_dir = resolve(base, j.value("work_dir", c.work_dir));
        if (j.contains("infer")) {
            const ojson& i = j["infer"];
            if (!i.is_object()) return bad(make_error(errc::wrong_type, "must be an object", "infer"));
            if (auto e = read_api(i, c.infer.api, "infer")) return bad(*e);
            c.infer.recorded = resolve(base, i.value("recorded", std::string()));
            c.infer.prompt = i.value("prompt", c.infer.prompt);
            c.infer.resize = i.value("resize", c.infer.resize);
            c.infer.samples = i.value("samples", c.infer.samples);
            c.infer.temperature = i.value("temperature", c.infer.temperature);
            c.infer.max_tokens = i.value("max_tokens", c.infer.max_tokens);
            c.infer.seed = i.value("seed", c.infer.seed);
            // The local reasoner: "model" names a checkpoint folder (relative to engine.json) and no endpoint.
            if (c.infer.api.endpoint.empty() && c.infer.recorded.empty() && !c.infer.api.model.empty()) {
                std::string dir = resolve(base, c.infer.api.model);
                if (fs::exists(fs::path(dir) / "config.json")) c.infer.api.model = dir;
            }
            c.infer.device = i.value("device", c.infer.device);
            c.infer.dtype = i.value("dtype", c.infer.dtype);
            c.infer.batch = i.value("batch", c.infer.batch);
            c.infer.threads = i.value("threads", c.infer.threads);
        }
        if (j.contains("segment")) {
            const ojson& s = j["segment"];
            c.segmenter = s.value("segmenter", c.segmenter);
            c.segment_threads = s.value("threads", 0);
            c.segment_cache = resolve(base, s.value("cache", std::string()));
        }
        if (j.contains("reward")) c.reward_profile = j["reward"].value("profile", c.reward_profile);
        if (j.contains("eval")) c.empty_both = j["eval"].value("empty_both", c.empty_both);
        if (j.contains("judge")) {
            const ojson& g = j["judge"];
            if (!g.is_object()) return bad(make_error(errc::wrong_type, "must be an object", "judge"));
            if (auto e = read_api(g, c.judge.api, "judge")) return bad(*e);
            c.judge.policy = g.value("policy", std::string());
            c.judge.max_tokens = g.value("max_tokens", c.judge.max_tokens);
        }
        c.queue = j.value("queue", c.queue);
    } catch (const nlohmann::json::exception& e) {
        return bad(make_error(errc::wrong_type, std::string("a value has the wrong type: ") + e.what()));
    }
    return c;
}

double mtime(const std::string& p) {
    struct stat s;
    if (::stat(p.c_str(), &s) != 0) return -1;
    return double(s.st_mtim.tv_sec) + 1e-9 * double(s.st_mtim.tv_nsec);
}

// Parsed JSONL lines of a file (it must exist and be whole: written atomically by a finished step).
result<std::vector<ojson>> read_lines(const std::string& path) {
    result<std::string> text = native::file_read(path);
    if (!text) return text.error();
    std::vector<ojson> v;
    std::optional<error> bad;
    native::for_each_line(*text, [&](int64_t n, std::string_view l) {
        ojson j = ojson::parse(l, nullptr, false);
        if (j.is_discarded() || !j.is_object()) {
            bad = make_error(errc::parse_error, "not a JSON object line");
            bad->file = path;
            bad->line = n;
            return false;
        }
        v.push_back(std::move(j));
        return true;
    });
    if (bad) return *bad;
    return v;
}

std::string lines_text(const std::vector<ojson>& v) {
    std::string s;
    for (const ojson& j : v) s += j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
    return s;
}

using clock_type = std::chrono::steady_clock;
double since(clock_type::time_point t) { return std::chrono::duration<double>(clock_type::now() - t).count(); }

int run_engine(const std::string& data, const std::string& config_path, const std::string& work_override) {
    const auto t_all = clock_type::now();
    result<engine_config> cfg = config_load(config_path);
    if (!cfg) {
        print_error(cfg.error());
        return 2;
    }
    engine_config& c = *cfg;
    if (!work_override.empty()) c.work_dir = work_override;
    result<reward_profile> profile = reward_profile_from_name(c.reward_profile);
    if (!profile) {
        error e = profile.error();
        e.file = config_path;
        e.field = "reward.profile";
        print_error(e);
        return 2;
    }
    result<native::dataset> ds = native::dataset_load(data);
    if (!ds) {
        print_error(ds.error());
        return 1;
    }
    if (status st = native::make_dirs(c.work_dir); !st) {
        print_error(st.error());
        return 1;
    }
    const std::string W = c.work_dir;
    const std::string f_pred = native::path_join(W, "predictions.jsonl");
    const std::string f_seg = native::path_join(W, "segmented.jsonl");
    const std::string f_eval = native::path_join(W, "eval.json");
    const std::string f_per = native::path_join(W, "per_sample.jsonl");
    const std::string f_scored = native::path_join(W, "scored.jsonl");
    const std::string f_judge = native::path_join(W, "judge.jsonl");
    const std::string f_queue = resolve(W, c.queue);
    const std::string f_summary = native::path_join(W, "summary.json");
    std::vector<step_report> steps;
    ojson summary;
    summary["format"] = "affordance-studio/engine-summary";
    summary["version"] = 1;
    summary["dataset"] = data;
    summary["config"] = config_path;
    summary["work_dir"] = W;
    std::fprintf(stderr, "affordance engine: %s (%zu samples) -> %s\n", data.c_str(), ds->samples.size(), W.c_str());

    auto fail = [&](const std::string& step, const std::string& why) {
        std::fprintf(stderr, "engine: step '%s' did not finish: %s\nrerun the same command to resume from there\n",
                     step.c_str(), why.c_str());
        return 1;
    };

    // 1. infer (or recorded responses).
    {
        auto t = clock_type::now();
        infer_options io = c.infer;
        io.data = data;
        io.out = f_pred;
        std::fprintf(stderr, "engine: [1/6] infer\n");
        result<infer_summary> r = infer_run(io);
        if (infer_print(io, r) != 0) return fail("infer", r ? "requests failed" : error_string(r.error()));
        step_report s{"infer", r->written ? "ran" : "done before", f_pred,
                      io.recorded.empty() ? "model " + io.api.model : "recorded responses (" + io.recorded + ")"};
        s.lines = r->resumed + r->written;
        s.seconds = since(t);
        if (!r->missing.empty()) s.note += "; " + std::to_string(r->missing.size()) + " sample(s) without a response";
        steps.push_back(s);
        summary["infer"] = {{"source", io.recorded.empty() ? "model" : "recorded"},
                            {"model", io.api.model},
                            {"prompt", io.prompt},
                            {"lines", s.lines},
                            {"new", r->written},
                            {"missing", r->missing},
                            {"requests", r->http.attempts},
                            {"retries", r->http.retries}};
    }

    // 2. segment (the segment task in-process: its own resume, threads and progress).
    {
        auto t = clock_type::now();
        step_report s{"segment", "", f_seg, "segmenter " + c.segmenter};
        const double mp = mtime(f_pred), ms = mtime(f_seg);
        if (ms >= 0 && ms >= mp) {
            s.status = "done before";
        } else {
            std::fprintf(stderr, "engine: [2/6] segment (%s)\n", c.segmenter.c_str());
            tasks::segment_options so;
            so.data = data;
            so.pred = f_pred;
            so.spec = c.segmenter;
            so.out = f_seg;
            so.skip_bad = true;
            so.threads = std::max(0, c.segment_threads);
            so.cache = c.segment_cache;
            cli::stderr_progress sp;
            result<tasks::segment_report> sr = tasks::segment_run(so, sp);
            if (!sr) return fail("segment", "the segment task failed: " + sr.error().message);
            cli::segment_print_summary(so, *sr);
            s.status = "ran";
        }
        result<std::vector<ojson>> seg = read_lines(f_seg);
        if (!seg) {
            print_error(seg.error());
            return fail("segment", "its output cannot be read");
        }
        s.lines = seg->size();
        s.seconds = since(t);
        steps.push_back(s);
    }

    // 3. eval, where GT masks exist (the eval task in-process; cheap, always rerun).
    bool have_gt = false, have_gt_boxes = false;
    for (const sample& s : ds->samples) {
        have_gt |= !s.gt_masks.empty();
        have_gt_boxes |= !s.gt_boxes.empty() || !s.gt_points.empty();
    }
    std::unordered_map<std::string, double> iou;
    {
        auto t = clock_type::now();
        step_report s{"eval", "", f_eval, ""};
        if (!have_gt) {
            s.status = "no GT";
            s.out.clear();
            summary["metrics"] = nullptr;
        } else {
            std::fprintf(stderr, "engine: [3/6] eval\n");
            tasks::eval_options eo;
            eo.data = data;
            eo.pred = f_seg;
            eo.json_out = f_eval;
            eo.per_sample_out = f_per;
            eo.empty_both = c.empty_both;
            cli::stderr_progress ep;
            result<tasks::eval_report> er = tasks::eval_run(eo, ep);
            if (!er) return fail("eval", "the eval task failed: " + er.error().message);
            cli::eval_print_report(eo, *er);
            if (status w = tasks::eval_write(eo, *er); !w) {
                print_error(w.error());
                return fail("eval", "its output cannot be written");
            }
            s.status = "ran";
            result<std::string> et = native::file_read(f_eval);
            if (et) summary["metrics"] = ojson::parse(*et, nullptr, false);
            result<std::vector<ojson>> per = read_lines(f_per);
            if (per)
                for (const ojson& p : *per)
                    if (!p.value("missing", false)) iou[json_id(p)] = p.value("iou", 0.0);
            s.lines = per ? per->size() : 0;
        }
        s.seconds = since(t);
        steps.push_back(s);
    }

    // 4. score: segmented lines + reward (where GT boxes/points exist) + iou -> scored.jsonl.
    {
        auto t = clock_type::now();
        step_report s{"reward", "", f_scored, std::string("profile ") + reward_profile_name(*profile)};
        result<std::vector<ojson>> seg = read_lines(f_seg);
        if (!seg) {
            print_error(seg.error());
            return fail("reward", "segmented predictions cannot be read");
        }
        const reward_config rc = reward_config_for(*profile);
        double sum_total = 0;
        size_t n_reward = 0;
        for (ojson& line : *seg) {
            const std::string id = json_id(line);
            auto si = ds->index.find(id);
            if (si == ds->index.end()) continue;
            const sample& smp = ds->samples[si->second];
            if (auto it = iou.find(id); it != iou.end()) line["iou"] = it->second;
            if (smp.gt_boxes.empty() || !line.contains("response") || !line["response"].is_string()) continue;
            if (line.value("coords", std::string("model840")) != "model840") continue;  // reward is in 840 space
            // ref: affordance-r1.md section 2: the training GT is in the 840 space, mapped with the same rule.
            const extent img{smp.width, smp.height};
            ojson sol = ojson::array();
            for (size_t k = 0; k < smp.gt_boxes.size(); ++k) {
                box b = box_original_to_model(smp.gt_boxes[k], img);
                ojson item = {{"bbox_2d", {b.x1, b.y1, b.x2, b.y2}}};
                if (k < smp.gt_points.size()) {
                    point p = point_original_to_model(smp.gt_points[k], img);
                    item["point_2d"] = {p.x, p.y};
                }
                sol.push_back(item);
            }
            reward_breakdown r = reward_score(line["response"].get<std::string>(), sol.dump(), smp.affordance, *profile,
                                              rc, nullptr);
            line["reward"] = {{"total", r.total},
                              {"profile", reward_profile_name(*profile)},
                              {"terms",
                               {{"think_format", r.think_format},
                                {"answer_format", r.answer_format},
                                {"accuracy", r.accuracy},
                                {"non_repeat", r.non_repeat},
                                {"affordance", r.affordance},
                                {"box_num", r.box_num}}},
                              {"similarity", r.similarity}};
            sum_total += r.total;
            ++n_reward;
        }
        if (status st = write_atomic(f_scored, lines_text(*seg)); !st) {
            print_error(st.error());
            return fail("reward", "cannot write");
        }
        s.status = have_gt_boxes ? "ran" : "no GT";
        s.lines = n_reward;
        s.seconds = since(t);
        steps.push_back(s);
        summary["reward"] = {{"profile", reward_profile_name(*profile)},
                             {"count", n_reward},
                             {"mean_total", n_reward ? ojson(sum_total / double(n_reward)) : ojson(nullptr)}};
    }

    // 5. judge (in-process; resumable by id).
    judge_summary js;
    {
        auto t = clock_type::now();
        judge_options jo = c.judge;
        jo.data = data;
        jo.pred = f_scored;
        jo.out = f_judge;
        std::fprintf(stderr, "engine: [5/6] judge\n");
        result<judge_summary> r = judge_run(jo);
        if (judge_print(jo, r) != 0) return fail("judge", r ? "requests failed" : error_string(r.error()));
        js = *r;
        step_report s{"judge", r->written ? "ran" : "done before", f_judge, "judge " + r->judge_name};
        s.lines = r->resumed + r->written;
        s.seconds = since(t);
        steps.push_back(s);
        summary["judge"] = {{"judge", r->judge_name},
                            {"geometric", jo.api.endpoint.empty()},
                            {"accept", r->accepted},
                            {"reject", r->rejected},
                            {"human", r->human}};
    }

    // 6. the review queue: scored lines + the judge's fields, in dataset order.
    {
        auto t = clock_type::now();
        step_report s{"queue", "ran", f_queue, ""};
        result<std::vector<ojson>> scored = read_lines(f_scored);
        result<std::vector<ojson>> judged = read_lines(f_judge);
        if (!scored || !judged) {
            print_error(!scored ? scored.error() : judged.error());
            return fail("queue", "inputs cannot be read");
        }
        std::unordered_map<std::string, ojson> by_id;
        for (ojson& j : *judged) by_id[json_id(j)] = j["judge"];
        size_t human = 0;
        for (ojson& line : *scored) {
            auto it = by_id.find(json_id(line));
            if (it != by_id.end()) {
                line["judge"] = it->second;
                human += it->second.value("decision", std::string()) == "human";
            }
        }
        if (status st = write_atomic(f_queue, lines_text(*scored)); !st) {
            print_error(st.error());
            return fail("queue", "cannot write");
        }
        s.lines = scored->size();
        s.note = std::to_string(human) + " for a person";
        s.seconds = since(t);
        steps.push_back(s);
        summary["queue"] = f_queue;
    }

    // Summary.
    ojson st = ojson::array();
    for (const step_report& s : steps)
        st.push_back({{"step", s.name}, {"status", s.status}, {"lines", s.lines}, {"seconds", s.seconds},
                      {"out", s.out}, {"note", s.note}});
    summary["steps"] = st;
    summary["seconds"] = since(t_all);
    summary["review"] = "affordance review --data " + data + " --pred " + f_queue;
    if (status w = write_atomic(f_summary, summary.dump(2) + "\n"); !w) {
        print_error(w.error());
        return 1;
    }
    std::printf("affordance engine: %s -> %s\n", data.c_str(), W.c_str());
    std::printf("  %-8s %-12s %6s %8s  %s\n", "step", "status", "lines", "seconds", "output / note");
    for (const step_report& s : steps)
        std::printf("  %-8s %-12s %6zu %8.2f  %s%s%s\n", s.name.c_str(), s.status.c_str(), s.lines, s.seconds,
                    s.out.c_str(), s.out.empty() || s.note.empty() ? "" : "  ", s.note.c_str());
    std::printf("  judge %s: accept %zu, reject %zu, human %zu\n", js.judge_name.c_str(), js.accepted, js.rejected,
                js.human);
    if (summary.contains("metrics") && summary["metrics"].is_object()) {
        const ojson& m = summary["metrics"];
        std::printf("  metrics: gIoU %.4f, cIoU %.4f, P@50 %.4f, P@50:95 %.4f (%d samples, %d missing)\n",
                    m.value("gIoU", 0.0), m.value("cIoU", 0.0), m.value("P50", 0.0), m.value("P50_95", 0.0),
                    m.value("count", 0), m.value("missing", 0));
    }
    if (summary["reward"]["count"].get<size_t>() > 0)
        std::printf("  reward (%s): mean total %.3f over %zu responses\n", reward_profile_name(*profile),
                    summary["reward"]["mean_total"].get<double>(), summary["reward"]["count"].get<size_t>());
    std::printf("  summary: %s\n  review:  %s\n", f_summary.c_str(), summary["review"].get<std::string>().c_str());
    return 0;
}

}  // namespace

}  // namespace aff::net

namespace aff::cli {

void engine_register(CLI::App& app, int& exit_code) {
    struct opts {
        std::string data, config, work;
    };
    auto o = std::make_shared<opts>();
    CLI::App* c = app.add_subcommand(
        "engine", "The data engine loop: infer -> segment -> eval/reward -> judge -> a review queue (resumable)");
    c->add_option("--data", o->data, "Dataset folder")->required();
    c->add_option("--config", o->config, "engine.json (docs/engine.md)")->required();
    c->add_option("--work", o->work, "Work folder (overrides engine.json's work_dir)");
    c->callback([o, &exit_code] { exit_code = net::run_engine(o->data, o->config, o->work); });
}

}  // namespace aff::cli
