// metrics.h - segmentation metrics of affordance grounding: gIoU, cIoU, P@50, P@50:95.
//
// Definitions (ref: docs/reference/affordance-r1.md section 7; Affordance-R1
// evaluation_scripts/calculate_iou.py):
//  - per sample I = |pred AND gt|, U = |pred OR gt| at original resolution, IoU = I / U;
//  - gIoU = mean of per-sample IoU; cIoU = sum I / sum U (0 when sum U = 0);
//  - P@50 = fraction with IoU > 0.5 (strict); P@50:95 = mean over the ten thresholds of
//    np.arange(0.5, 0.96, 0.05) of the fraction with IoU > t. The thresholds are reproduced to the
//    bit: numpy fills start + i * (arange[1] - arange[0]), so the third one is 0.6000000000000001.
//  - a sample missing from the predictions, or unparseable, counts as I = 0, U = |gt|, IoU 0 and is
//    counted under every rule below, also when its GT is empty: a missing prediction is never an
//    "empty prediction" (it is not dropped by `drop` and does not score 1 under `one`).
//  - a sample whose GT and (present) prediction are both empty (U = 0) follows an explicit rule:
//      zero (default): IoU 0, counted;  drop: excluded, as evaluation_aff_r1.py silently does;
//      one: IoU 1, counted, as the AGD20K zero-shot script does.
//    It adds nothing to cIoU's sums in any rule.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>
#include <vector>

#include "aff/status.h"

namespace aff {

enum class empty_both_rule { zero, drop, one };
const char* empty_both_name(empty_both_rule r);                     // "zero" | "drop" | "one"
result<empty_both_rule> empty_both_from_name(std::string_view name);

struct sample_overlap {
    uint64_t intersection = 0;
    uint64_t union_ = 0;
    bool missing = false;  // no prediction for this sample (I = 0, U = |gt| already filled in)
};

struct seg_metrics {
    int64_t count = 0;       // samples that count (after the empty-both rule)
    int64_t missing = 0;     // samples with no (usable) prediction, counted as IoU 0
    int64_t empty_both = 0;  // samples whose GT and present prediction were both empty (missing excluded)
    empty_both_rule rule = empty_both_rule::zero;
    double giou = 0, ciou = 0, p50 = 0, p50_95 = 0;  // fractions in 0..1
    uint64_t sum_intersection = 0, sum_union = 0;
};

// The ten P@50:95 thresholds, bit-identical to np.arange(0.5, 0.96, 0.05).
const std::array<double, 10>& p50_95_thresholds();

// IoU of one sample under a rule; for `drop` an empty-both sample returns 0 (callers skip it).
double sample_iou(const sample_overlap& s, empty_both_rule rule);

seg_metrics seg_metrics_compute(const std::vector<sample_overlap>& samples,
                                empty_both_rule rule = empty_both_rule::zero);

}  // namespace aff
