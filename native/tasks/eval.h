// eval.h - the eval task: gIoU, cIoU, P@50, P@50:95 (and KLD/SIM/NSS) of a predictions file against a
// dataset, exactly as docs/metrics.md states; `affordance eval` and the engine loop run it.
//
// Use:
//   tasks::eval_options o;  o.data = "data/sample";  o.pred = "pred.jsonl";
//   tasks::progress_capture p;
//   aff::result<tasks::eval_report> r = tasks::eval_run(o, p);     // computes; writes nothing
//   if (r) tasks::eval_write(o, *r);                                // o.json_out / o.per_sample_out
// Conventions: eval_run only reads; eval_write writes the files the options name (o.json_out "-" means
// stdout, which is the caller's to print: eval_write skips it). A failure has been emitted on `p`.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "aff/metrics.h"
#include "aff/status.h"
#include "tasks/progress.h"

namespace aff::tasks {

struct eval_options {
    std::string data, pred;
    std::string json_out;        // metrics JSON file ("-": stdout, printed by the caller)
    std::string per_sample_out;  // per-sample JSONL file
    std::string empty_both = "zero";
    std::string heatmap;  // "" (none), "r1" or "locate"
    bool skip_bad = false, allow_empty = false;
    int threads = 0;  // 0: all cores
};

struct eval_report {
    seg_metrics metrics;
    size_t samples = 0;
    std::vector<std::string> missing_ids;
    bool heat = false;
    std::string heat_protocol;
    int64_t heat_count = 0, nss_nan = 0;
    double kld = 0, sim = 0, nss = 0, nss_finite = 0;
    nlohmann::ordered_json json;  // the metrics file's object (format affordance-studio/eval v1)
    std::string per_sample;       // the per-sample JSONL text
};

result<eval_report> eval_run(const eval_options& o, progress& p);
status eval_write(const eval_options& o, const eval_report& r);

}  // namespace aff::tasks
