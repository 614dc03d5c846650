// heatmap.h - AGD20K heat-map metrics KLD, SIM, NSS under the two protocols in use.
//
// With p = P / (sum P + e), g = G / (sum G + e), e = 1e-12 (ref: affordance-r1.md section 7;
// Cross-View-AG / LOCATE utils/evaluation.py):
//   KLD = sum g * log(g / (p + e) + e);   SIM = sum min(p, g);
//   NSS = sum(z(P / 255) * F) / sum(F + 1e-12), z(x) = (x - mean) / (std + s), population std,
//         F = [min-max-normalised G / 255 (denominator + 1e-12) > 0.1] (both maps divided by 255
//         first, as the references do).
// Protocols (they give different numbers; name the one you cite):
//  - r1: Affordance-R1's zero_shot.py. P is the binary predicted mask at full resolution, G the GT
//        PNG in 0..255 at full resolution; s = 1e-12.
//  - locate: LOCATE's test.py. Both maps are resized to 224 x 224 (bilinear, OpenCV INTER_LINEAR
//        half-pixel sampling); P is resized first, then min-max normalised ((P - min) / (max - min + 1e-10)); G is divided by
//        255 before its resize; s = 0, so a constant prediction gives NaN NSS, as in the reference.
//        ref: LOCATE utils/util.py normalize_map, test.py (GT / 255 then cv2.resize to 224).
// Maps are row-major doubles. Averaging over samples is per image (the caller takes the mean).
#pragma once

#include <string_view>
#include <vector>

#include "aff/mask.h"
#include "aff/status.h"

namespace aff {

struct heatmap {
    int width = 0, height = 0;
    std::vector<double> values;  // row-major, width * height
    double at(int x, int y) const { return values[size_t(y) * width + x]; }
};

enum class heat_protocol { r1, locate };
const char* heat_protocol_name(heat_protocol p);  // "r1" | "locate"
result<heat_protocol> heat_protocol_from_name(std::string_view name);

struct heat_metrics {
    double kld = 0, sim = 0, nss = 0;
};

// A 0/1 heat map from a mask.
heatmap heatmap_from_mask(mask_view m);

// Bilinear resize with OpenCV's INTER_LINEAR sampling (src = (dst + 0.5) * scale - 0.5, clamped).
heatmap heatmap_resize_bilinear(const heatmap& src, int width, int height);

// The raw formulas (no resizing, no normalisation); sizes must agree (size_mismatch).
result<heat_metrics> heat_metrics_raw(const heatmap& pred, const heatmap& gt, double nss_std_eps);

// pred: the predicted map (a 0/1 mask for r1, any map for locate); gt: GT heat map in 0..255.
result<heat_metrics> heat_metrics_compute(const heatmap& pred, const heatmap& gt, heat_protocol protocol);

}  // namespace aff
