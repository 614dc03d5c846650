// geometry.h - points, boxes, extents and the coordinate spaces of the pipeline.
//
// Conventions (stated once, used everywhere):
//  - Origin at the top-left pixel; x grows right, y grows down; units are pixels.
//  - A pixel (i, j) is addressed by integer coordinates x = i, y = j (not its centre).
//  - `box` is INCLUSIVE on both ends: [x1, x2] x [y1, y2] covers (x2 - x1 + 1) * (y2 - y1 + 1) pixels.
//    This is the convention of the Affordance-R1 reward (+1 areas) and of Seg-Zero's GT boxes
//    (ref: docs/reference/affordance-r1.md sections 3 and 4).
//  - Three spaces appear in the pipeline: ORIGINAL image pixels (W x H); the reasoner's MODEL space
//    (840 x 840 by default: the image is squashed ignoring aspect ratio); SAM's 1024 frame (sam.h).
//
//   aff::extent img{1920, 1080};
//   aff::point p = aff::point_model_to_original({420, 420}, img);   // -> (960, 540)
#pragma once

#include <cstdint>

#include "aff/status.h"

namespace aff {

struct point {
    double x = 0, y = 0;
    friend bool operator==(const point&, const point&) = default;
};

struct box {  // inclusive bounds, see header comment
    double x1 = 0, y1 = 0, x2 = 0, y2 = 0;
    friend bool operator==(const box&, const box&) = default;
};

struct extent {
    int width = 0, height = 0;
    friend bool operator==(const extent&, const extent&) = default;
    int64_t area() const { return int64_t(width) * height; }
};

// The reasoner's input size used by Affordance-R1 (ref: affordance-r1.md section 2).
inline constexpr extent model840{840, 840};

// Pixels covered by an inclusive box ((x2-x1+1)*(y2-y1+1)), 0 when inverted.
double box_area_inclusive(const box& b);
// IoU of two inclusive boxes with the "+1" convention of the reference reward.
double box_iou_inclusive(const box& a, const box& b);

// Model space -> original pixels, the reference rule: x' = int(x * (W / Mw) + 0.5), per axis,
// int() truncating toward zero as Python does. No clipping (see box_clip / point_clip).
// ref: Affordance-R1 evaluation_scripts/evaluation_aff_r1.py, x_factor = W / 840.
point point_model_to_original(point p, extent original, extent model = model840);
box box_model_to_original(const box& b, extent original, extent model = model840);
// Original pixels -> model space, the same rule with the inverse factor (training data recipe).
point point_original_to_model(point p, extent original, extent model = model840);
box box_original_to_model(const box& b, extent original, extent model = model840);

// Clip into [0, W-1] x [0, H-1]; returns true when anything moved.
bool point_clip(point& p, extent e);
bool box_clip(box& b, extent e);

// Qwen2.5-VL's smart_resize: both sides multiples of `factor`, pixel count within
// [min_pixels, max_pixels], aspect ratio kept as closely as possible. Python round() is
// half-to-even and is reproduced. Fails (invalid_argument) when the aspect ratio exceeds 200 or a
// side is not positive. ref: qwen_vl_utils.smart_resize (factor 28, min 56*56, max 28*28*16384).
struct smart_resize_params {
    int factor = 28;
    int64_t min_pixels = 56 * 56;
    int64_t max_pixels = 28LL * 28 * 16384;
};
result<extent> smart_resize(extent original, const smart_resize_params& params = {});

}  // namespace aff
