// eval.h - evaluating one sample's prediction against its ground truth, the semantics shared by the
// CLI (native/) and the browser (web/): union of GT parts, union of predicted masks, size checks,
// and the missing-prediction rule (I = 0, U = |gt|). Metrics over samples are in metrics.h.
#pragma once

#include <vector>

#include "aff/dataset.h"
#include "aff/metrics.h"
#include "aff/rle.h"

namespace aff {

struct sample_eval {
    sample_overlap overlap;
    uint64_t gt_area = 0, pred_area = 0;
    rle pred_union;  // the prediction's union (empty RLE when missing)
};

// gt_parts: the sample's GT masks as RLE (PNG masks already decoded by the caller), each of the
// sample's size. pred: the sample's prediction, or nullptr when it has none (counts as missing).
// Errors: size_mismatch (field "masks[k].size"), missing_field when the prediction has no masks.
result<sample_eval> eval_sample(const sample& s, const std::vector<rle>& gt_parts, const prediction* pred);

}  // namespace aff
