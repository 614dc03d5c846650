// `affordance eval`: gIoU, cIoU, P@50, P@50:95 (and KLD/SIM/NSS) of a predictions file against a
// dataset, exactly as docs/metrics.md states.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <exception>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "aff/eval.h"
#include "aff/heatmap.h"
#include "aff/metrics.h"
#include "aff/rle.h"
#include "cli/commands.h"
#include "io/dataset_io.h"
#include "io/files.h"

namespace aff::cli {

namespace {

struct eval_options {
    std::string data, pred, json_out, per_sample_out, empty_both = "zero", heatmap;
    bool skip_bad = false, allow_empty = false;
    int threads = 0;
    int list_missing = 10;
};

struct sample_result {
    sample_overlap ov;
    uint64_t gt_area = 0, pred_area = 0;
    bool has_error = false;
    error err;
    bool heat_done = false;
    heat_metrics heat;
};

void print_error(const error& e) { std::fprintf(stderr, "error: %s\n", error_string(e).c_str()); }

// Parallel for over [0, n) with `threads` workers (0: hardware concurrency).
template <class F>
void parallel_for(size_t n, int threads, F&& fn) {
    unsigned t = threads > 0 ? unsigned(threads) : std::max(1u, std::thread::hardware_concurrency());
    t = unsigned(std::min<size_t>(t, std::max<size_t>(1, n / 16)));
    if (t <= 1) {
        for (size_t i = 0; i < n; ++i) fn(i);
        return;
    }
    std::atomic<size_t> next{0};
    std::exception_ptr first;  // an exception in a worker is rethrown here (main's handler reports it)
    std::mutex mu;
    std::vector<std::thread> pool;
    for (unsigned k = 0; k < t; ++k)
        pool.emplace_back([&] {
            try {
                for (size_t i; (i = next.fetch_add(1)) < n;) fn(i);
            } catch (...) {
                std::lock_guard<std::mutex> lk(mu);
                if (!first) first = std::current_exception();
                next = n;
            }
        });
    for (auto& th : pool) th.join();
    if (first) std::rethrow_exception(first);
}


int run_eval(const eval_options& o) {
    result<empty_both_rule> rule = empty_both_from_name(o.empty_both);
    if (!rule) {
        print_error(rule.error());
        return 2;
    }
    std::optional<heat_protocol> heat;
    if (!o.heatmap.empty()) {
        result<heat_protocol> hp = heat_protocol_from_name(o.heatmap);
        if (!hp) {
            print_error(hp.error());
            return 2;
        }
        heat = *hp;
    }
    native::load_options lo;
    lo.skip_bad = o.skip_bad;
    result<native::dataset> ds = native::dataset_load(o.data, lo);
    if (!ds) {
        print_error(ds.error());
        native::print_load_hint(ds.error());
        return 1;
    }
    result<native::prediction_set> ps = native::predictions_load(o.pred, &ds.value(), lo);
    if (!ps) {
        print_error(ps.error());
        native::print_load_hint(ps.error());
        return 1;
    }
    for (const error& e : ds->report.problems) std::fprintf(stderr, "skipped: %s\n", error_string(e).c_str());
    for (const error& e : ps->report.problems) std::fprintf(stderr, "skipped: %s\n", error_string(e).c_str());
    // An empty dataset or predictions file gives metrics that mean nothing (all 0): say so.
    if (ds->samples.empty() || ps->preds.empty()) {
        const bool no_samples = ds->samples.empty();
        std::fprintf(stderr, "%s: %s\n", o.allow_empty ? "warning" : "error",
                     no_samples
                         ? ("the dataset " + o.data + " has no samples: there is nothing to score").c_str()
                         : ("the predictions file " + o.pred + " has no predictions: every sample would " +
                            "count as missing (IoU 0)")
                               .c_str());
        if (!o.allow_empty) {
            std::fprintf(stderr, "check --data and --pred (pass --allow-empty to score it anyway)\n");
            return 1;
        }
    }

    const size_t n = ds->samples.size();
    std::vector<sample_result> res(n);
    std::atomic<int64_t> skipped_in_eval{0};  // lines --skip-bad left out here (size mismatch, ...)
    parallel_for(n, o.threads, [&](size_t i) {
        const sample& s = ds->samples[i];
        sample_result& r = res[i];
        result<std::vector<rle>> gt = native::dataset_gt_parts(*ds, s);
        if (!gt) {
            r.has_error = true;
            r.err = gt.error();
            return;
        }
        auto it = ps->index.find(s.id);
        const prediction* p = it != ps->index.end() ? &ps->preds[it->second] : nullptr;
        result<sample_eval> ev = eval_sample(s, *gt, p);
        if (!ev && p) {
            error e = ev.error();
            e.file = o.pred;
            e.line = ps->line_of[it->second];
            if (o.skip_bad) {  // report it, count the line as skipped and the sample as missing
                std::fprintf(stderr, "skipped: %s\n", error_string(e).c_str());
                ++skipped_in_eval;
                p = nullptr;
                ev = eval_sample(s, *gt, nullptr);
            } else {
                r.has_error = true;
                r.err = std::move(e);
                return;
            }
        }
        if (!ev) {
            r.has_error = true;
            r.err = ev.error();
            return;
        }
        r.ov = ev->overlap;
        r.gt_area = ev->gt_area;
        r.pred_area = ev->pred_area;
        if (heat) {
            if (status st =
                    rle_check_decodable(s.height, s.width, "sample '" + s.id + "' (heat maps decode it)");
                !st) {
                r.has_error = true;
                r.err = st.error();
                r.err.file = native::path_join(o.data, "samples.jsonl");
                return;
            }
            result<heatmap> g = native::dataset_gt_heatmap(*ds, s);
            if (!g) {
                r.has_error = true;
                r.err = g.error();
                return;
            }
            // a missing prediction is an all-zero map
            heatmap pm = heatmap_from_mask(rle_to_mask(ev->pred_union).view());
            result<heat_metrics> hm = heat_metrics_compute(pm, *g, *heat);
            if (hm) {
                r.heat = *hm;
                r.heat_done = true;
            }
        }
    });
    for (const sample_result& r : res)
        if (r.has_error) {
            print_error(r.err);
            return 1;
        }

    std::vector<sample_overlap> ovs;
    ovs.reserve(n);
    for (const sample_result& r : res) ovs.push_back(r.ov);
    seg_metrics m = seg_metrics_compute(ovs, *rule);

    // Missing samples, reported by id.
    std::vector<std::string> missing;
    for (size_t i = 0; i < n; ++i)
        if (res[i].ov.missing) missing.push_back(ds->samples[i].id);

    double kld = 0, sim = 0, nss = 0, nss_finite = 0;
    int64_t heat_n = 0, nss_nan = 0;
    if (heat) {
        for (const sample_result& r : res) {
            if (!r.heat_done) continue;
            ++heat_n;
            kld += r.heat.kld;
            sim += r.heat.sim;
            nss += r.heat.nss;
            if (std::isfinite(r.heat.nss)) nss_finite += r.heat.nss; else ++nss_nan;
        }
        if (heat_n) {
            kld /= double(heat_n);
            sim /= double(heat_n);
            nss /= double(heat_n);
        }
        if (heat_n - nss_nan > 0) nss_finite /= double(heat_n - nss_nan);
    }

    nlohmann::ordered_json j;
    j["format"] = "affordance-studio/eval";
    j["version"] = 1;
    j["dataset"] = o.data;
    j["predictions"] = o.pred;
    j["count"] = m.count;
    j["missing"] = m.missing;
    j["empty_both"] = m.empty_both;
    j["empty_both_rule"] = empty_both_name(m.rule);
    j["gIoU"] = m.giou;
    j["cIoU"] = m.ciou;
    j["P50"] = m.p50;
    j["P50_95"] = m.p50_95;
    j["sum_intersection"] = m.sum_intersection;
    j["sum_union"] = m.sum_union;
    j["samples"] = n;
    // predictions_read: the lines that were scored; skipped_lines: every line --skip-bad left out (bad
    // JSON, unknown or duplicate ids, and lines whose masks do not fit their sample).
    j["predictions_read"] = int64_t(ps->preds.size()) - skipped_in_eval.load();
    j["skipped_lines"] = ds->report.skipped + ps->report.skipped + skipped_in_eval.load();
    j["missing_ids"] = missing;
    if (heat) {
        nlohmann::ordered_json h;
        h["protocol"] = heat_protocol_name(*heat);
        h["count"] = heat_n;
        h["KLD"] = kld;
        h["SIM"] = sim;
        if (std::isfinite(nss)) h["NSS"] = nss; else h["NSS"] = nullptr;
        h["NSS_nan_samples"] = nss_nan;
        h["NSS_finite_mean"] = nss_finite;
        j["heatmap"] = h;
    }

    const bool json_stdout = o.json_out == "-";
    FILE* table = json_stdout ? stderr : stdout;
    std::fprintf(table, "affordance eval: %s vs %s\n", o.pred.c_str(), o.data.c_str());
    // ref: docs/metrics.md: a missing prediction is IoU 0 and counted under every rule; the rule applies
    // only to samples whose GT and (present) prediction are both empty.
    std::fprintf(table,
                 "  samples %zu, counted %lld, missing %lld (IoU 0 under every rule), empty GT and empty "
                 "prediction %lld (rule: %s%s)\n",
                 n, (long long)m.count, (long long)m.missing, (long long)m.empty_both,
                 empty_both_name(m.rule),
                 m.empty_both == 0                 ? ""
                 : m.rule == empty_both_rule::drop ? ", not counted"
                 : m.rule == empty_both_rule::one  ? ", IoU 1"
                                                   : ", IoU 0");
    std::fprintf(table, "  %-9s %8s %8s\n", "metric", "value", "percent");
    auto row = [&](const char* name, double v) { std::fprintf(table, "  %-9s %8.4f %7.2f%%\n", name, v, 100 * v); };
    row("gIoU", m.giou);
    row("cIoU", m.ciou);
    row("P@50", m.p50);
    row("P@50:95", m.p50_95);
    if (heat) {
        std::fprintf(table, "  heat-map metrics (%s protocol, %lld samples)\n", heat_protocol_name(*heat), (long long)heat_n);
        std::fprintf(table, "  %-9s %8.4f\n  %-9s %8.4f\n", "KLD", kld, "SIM", sim);
        if (std::isfinite(nss)) std::fprintf(table, "  %-9s %8.4f\n", "NSS", nss);
        else std::fprintf(table, "  %-9s %8s (%lld constant predictions; finite mean %.4f)\n", "NSS", "nan", (long long)nss_nan, nss_finite);
    }
    std::fflush(table);
    if (!missing.empty()) {
        std::fprintf(stderr, "note: %zu sample(s) have no prediction and count as IoU 0:", missing.size());
        for (size_t i = 0; i < missing.size() && int(i) < o.list_missing; ++i) std::fprintf(stderr, " %s", missing[i].c_str());
        if (int(missing.size()) > o.list_missing) std::fprintf(stderr, " ...");
        std::fprintf(stderr, "\n");
    }

    if (!o.json_out.empty()) {
        std::string text = j.dump(2) + "\n";
        if (json_stdout) {
            std::fwrite(text.data(), 1, text.size(), stdout);
        } else {
            status w = native::file_write_atomic(o.json_out, text);
            if (!w) {
                print_error(w.error());
                return 1;
            }
        }
    }
    if (!o.per_sample_out.empty()) {
        std::string out;
        for (size_t i = 0; i < n; ++i) {
            const sample_result& r = res[i];
            nlohmann::ordered_json l;
            l["id"] = ds->samples[i].id;
            l["intersection"] = r.ov.intersection;
            l["union"] = r.ov.union_;
            l["iou"] = sample_iou(r.ov, m.rule);
            l["gt_area"] = r.gt_area;
            l["pred_area"] = r.pred_area;
            l["missing"] = r.ov.missing;
            l["empty_both"] = r.ov.union_ == 0;
            if (r.heat_done) {
                l["kld"] = r.heat.kld;
                l["sim"] = r.heat.sim;
                if (std::isfinite(r.heat.nss)) l["nss"] = r.heat.nss; else l["nss"] = nullptr;
            }
            out += l.dump();
            out += '\n';
        }
        status w = native::file_write_atomic(o.per_sample_out, out);
        if (!w) {
            print_error(w.error());
            return 1;
        }
    }
    return 0;
}

}  // namespace

void eval_register(CLI::App& app, int& exit_code) {
    auto o = std::make_shared<eval_options>();
    CLI::App* c = app.add_subcommand("eval", "Score predictions against a dataset: gIoU, cIoU, P@50, P@50:95 (+ KLD, SIM, NSS)");
    c->add_option("--data", o->data, "Dataset folder (with samples.jsonl)")->required();
    c->add_option("--pred", o->pred, "Predictions JSONL (id, masks as COCO RLE)")->required();
    c->add_option("--json", o->json_out, "Write the metrics as JSON to this file, or '-' for stdout (the table then goes to stderr)");
    c->add_option("--per-sample", o->per_sample_out, "Write per-sample I, U, IoU as JSONL to this file");
    c->add_option("--empty-both", o->empty_both,
                  "Samples whose GT and prediction are both empty: zero (IoU 0, default), drop (as evaluation_aff_r1.py), one (as the AGD20K script)")
        ->check(CLI::IsMember({"zero", "drop", "one"}));
    c->add_option("--heatmap", o->heatmap, "Also compute KLD, SIM, NSS: r1 (Affordance-R1 zero_shot.py) or locate (LOCATE test.py)")
        ->check(CLI::IsMember({"r1", "locate"}));
    c->add_flag("--skip-bad", o->skip_bad, "Report bad lines and go on (they count as missing) instead of failing");
    c->add_flag("--allow-empty", o->allow_empty,
                "Score an empty dataset or predictions file with a warning (default: an error, exit 1)");
    c->add_option("--threads", o->threads, "Worker threads (default: all cores)");
    c->callback([o, &exit_code] { exit_code = run_eval(*o); });
}

}  // namespace aff::cli
