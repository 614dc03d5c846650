// segmenter.cpp - an answer item as a segmenter prompt (segmenter.h).
//
// ref: docs/reference/affordance-r1.md sections 1-2: each answer item becomes one SAM 2 call with
// the item's point (label 1) and box on the original image; model-space coordinates map back with
// x' = int(x * W / 840 + 0.5) per axis (geometry.h). The reference does not clip; we clip into the
// image and report it.
#include "aff/segmenter.h"

namespace aff {

std::optional<seg_request> seg_request_from_item(const answer_item& item, coord_space space, extent image,
                                                 bool* clipped) {
    if (clipped) *clipped = false;
    if (!item.bbox_ok || !item.point_ok) return std::nullopt;
    box b = item.bbox;
    point p = item.point;
    if (space == coord_space::model840) {
        b = box_model_to_original(b, image);
        p = point_model_to_original(p, image);
    }
    const bool moved_box = box_clip(b, image);
    const bool moved_point = point_clip(p, image);
    if (clipped) *clipped = moved_box || moved_point;
    seg_request req;
    req.points.push_back(p);
    req.labels.push_back(1);
    req.box = b;
    return req;
}

}  // namespace aff
