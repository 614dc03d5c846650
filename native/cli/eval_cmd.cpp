// `affordance eval`: gIoU, cIoU, P@50, P@50:95 (and KLD/SIM/NSS) of a predictions file against a
// dataset, exactly as docs/metrics.md states. The work is tasks/eval.h; this file parses and prints.
#include <cmath>
#include <cstdio>
#include <memory>

#include "aff/metrics.h"
#include "cli/cli.h"
#include "cli/commands.h"
#include "tasks/eval.h"

namespace aff::cli {

namespace {

constexpr int list_missing = 10;  // missing ids named in the note

void eval_print_table(const tasks::eval_options& o, const tasks::eval_report& r, FILE* table) {
    const seg_metrics& m = r.metrics;
    std::fprintf(table, "affordance eval: %s vs %s\n", o.pred.c_str(), o.data.c_str());
    // ref: docs/metrics.md: a missing prediction is IoU 0 and counted under every rule; the rule applies
    // only to samples whose GT and (present) prediction are both empty.
    std::fprintf(table,
                 "  samples %zu, counted %lld, missing %lld (IoU 0 under every rule), empty GT and empty "
                 "prediction %lld (rule: %s%s)\n",
                 r.samples, (long long)m.count, (long long)m.missing, (long long)m.empty_both,
                 empty_both_name(m.rule),
                 m.empty_both == 0                 ? ""
                 : m.rule == empty_both_rule::drop ? ", not counted"
                 : m.rule == empty_both_rule::one  ? ", IoU 1"
                                                   : ", IoU 0");
    std::fprintf(table, "  %-9s %8s %8s\n", "metric", "value", "percent");
    auto row = [&](const char* name, double v) {
        std::fprintf(table, "  %-9s %8.4f %7.2f%%\n", name, v, 100 * v);
    };
    row("gIoU", m.giou);
    row("cIoU", m.ciou);
    row("P@50", m.p50);
    row("P@50:95", m.p50_95);
    if (r.heat) {
        std::fprintf(table, "  heat-map metrics (%s protocol, %lld samples)\n", r.heat_protocol.c_str(),
                     (long long)r.heat_count);
        std::fprintf(table, "  %-9s %8.4f\n  %-9s %8.4f\n", "KLD", r.kld, "SIM", r.sim);
        if (std::isfinite(r.nss))
            std::fprintf(table, "  %-9s %8.4f\n", "NSS", r.nss);
        else
            std::fprintf(table, "  %-9s %8s (%lld constant predictions; finite mean %.4f)\n", "NSS", "nan",
                         (long long)r.nss_nan, r.nss_finite);
    }
    std::fflush(table);
}

int run_eval(const tasks::eval_options& o) {
    stderr_progress p;
    result<tasks::eval_report> r = tasks::eval_run(o, p);
    if (!r) return task_exit_code(p);
    eval_print_report(o, *r);
    if (status w = tasks::eval_write(o, *r); !w) {
        print_error(w.error());
        return 1;
    }
    return 0;
}

}  // namespace

// The table (stdout, or stderr when the JSON goes to stdout), the note on missing samples, and the
// JSON itself for --json -.
void eval_print_report(const tasks::eval_options& o, const tasks::eval_report& r) {
    const bool json_stdout = o.json_out == "-";
    eval_print_table(o, r, json_stdout ? stderr : stdout);
    const std::vector<std::string>& missing = r.missing_ids;
    if (!missing.empty()) {
        std::fprintf(stderr, "note: %zu sample(s) have no prediction and count as IoU 0:", missing.size());
        for (size_t i = 0; i < missing.size() && int(i) < list_missing; ++i)
            std::fprintf(stderr, " %s", missing[i].c_str());
        if (int(missing.size()) > list_missing) std::fprintf(stderr, " ...");
        std::fprintf(stderr, "\n");
    }
    if (json_stdout) {
        const std::string text = r.json.dump(2) + "\n";
        std::fwrite(text.data(), 1, text.size(), stdout);
    }
}

void eval_register(CLI::App& app, int& exit_code) {
    auto o = std::make_shared<tasks::eval_options>();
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
