#include "aff/eval.h"

#include <string>

namespace aff {

result<sample_eval> eval_sample(const sample& s, const std::vector<rle>& gt_parts, const prediction* pred) {
    sample_eval r;
    rle gt;
    for (size_t k = 0; k < gt_parts.size(); ++k)
        if (gt_parts[k].height != s.height || gt_parts[k].width != s.width)
            return make_error(errc::size_mismatch,
                              "GT mask " + std::to_string(k) + " is [" + std::to_string(gt_parts[k].height) + ", " +
                                  std::to_string(gt_parts[k].width) + "] but sample '" + s.id + "' is [" +
                                  std::to_string(s.height) + ", " + std::to_string(s.width) + "]",
                              "gt.masks[" + std::to_string(k) + "]");
    if (gt_parts.empty()) {
        gt = rle_empty(s.height, s.width);
    } else if (gt_parts.size() == 1) {
        gt = gt_parts[0];
    } else {
        result<rle> u = rle_merge(gt_parts);
        if (!u) return u.error();
        gt = std::move(u.value());
    }
    r.gt_area = rle_area(gt);
    if (!pred) {
        r.overlap.missing = true;
        r.overlap.intersection = 0;
        r.overlap.union_ = r.gt_area;
        r.pred_union = rle_empty(s.height, s.width);
        return r;
    }
    if (!pred->has_masks)
        return make_error(errc::missing_field,
                          "prediction '" + s.id + "' has no masks (run `affordance segment` on the responses first)", "masks");
    for (size_t k = 0; k < pred->masks.size(); ++k)
        if (pred->masks[k].height != s.height || pred->masks[k].width != s.width)
            return make_error(errc::size_mismatch,
                              "mask is [" + std::to_string(pred->masks[k].height) + ", " +
                                  std::to_string(pred->masks[k].width) + "] but sample '" + s.id +
                                  "' is [height, width] = [" + std::to_string(s.height) + ", " + std::to_string(s.width) +
                                  "]",
                              "masks[" + std::to_string(k) + "].size");
    if (pred->masks.empty()) {
        r.pred_union = rle_empty(s.height, s.width);
    } else if (pred->masks.size() == 1) {
        r.pred_union = pred->masks[0];
    } else {
        result<rle> u = rle_merge(pred->masks);
        if (!u) return u.error();
        r.pred_union = std::move(u.value());
    }
    overlap o = rle_overlap(gt, r.pred_union);
    r.overlap.intersection = o.intersection;
    r.overlap.union_ = o.union_;
    r.pred_area = rle_area(r.pred_union);
    return r;
}

}  // namespace aff
