#include "aff/geometry.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace aff {

double box_area_inclusive(const box& b) {
    double w = b.x2 - b.x1 + 1, h = b.y2 - b.y1 + 1;
    return (w > 0 && h > 0) ? w * h : 0.0;
}

double box_iou_inclusive(const box& a, const box& b) {
    // ref: affordance-r1.md section 4, the "+1" inclusive convention of aff_r1.py.
    double iw = std::max(0.0, std::min(a.x2, b.x2) - std::max(a.x1, b.x1) + 1);
    double ih = std::max(0.0, std::min(a.y2, b.y2) - std::max(a.y1, b.y1) + 1);
    double inter = iw * ih;
    double uni = (a.x2 - a.x1 + 1) * (a.y2 - a.y1 + 1) + (b.x2 - b.x1 + 1) * (b.y2 - b.y1 + 1) - inter;
    return uni > 0 ? inter / uni : 0.0;
}

namespace {
// Python int(v * factor + 0.5): the factor is computed first (W / 840), int() truncates toward 0.
double scale_round(double v, double factor) { return std::trunc(v * factor + 0.5); }
}  // namespace

point point_model_to_original(point p, extent original, extent model) {
    double fx = double(original.width) / model.width, fy = double(original.height) / model.height;
    return {scale_round(p.x, fx), scale_round(p.y, fy)};
}

box box_model_to_original(const box& b, extent original, extent model) {
    double fx = double(original.width) / model.width, fy = double(original.height) / model.height;
    return {scale_round(b.x1, fx), scale_round(b.y1, fy), scale_round(b.x2, fx), scale_round(b.y2, fy)};
}

point point_original_to_model(point p, extent original, extent model) {
    double fx = double(model.width) / original.width, fy = double(model.height) / original.height;
    return {scale_round(p.x, fx), scale_round(p.y, fy)};
}

box box_original_to_model(const box& b, extent original, extent model) {
    double fx = double(model.width) / original.width, fy = double(model.height) / original.height;
    return {scale_round(b.x1, fx), scale_round(b.y1, fy), scale_round(b.x2, fx), scale_round(b.y2, fy)};
}

namespace {
bool clamp_to(double& v, double hi) {
    double c = std::clamp(v, 0.0, std::max(0.0, hi));
    bool moved = c != v;
    v = c;
    return moved;
}
}  // namespace

bool point_clip(point& p, extent e) {
    bool a = clamp_to(p.x, e.width - 1.0);
    bool b = clamp_to(p.y, e.height - 1.0);
    return a || b;
}

bool box_clip(box& b, extent e) {
    bool m = false;
    m |= clamp_to(b.x1, e.width - 1.0);
    m |= clamp_to(b.y1, e.height - 1.0);
    m |= clamp_to(b.x2, e.width - 1.0);
    m |= clamp_to(b.y2, e.height - 1.0);
    return m;
}

result<extent> smart_resize(extent original, const smart_resize_params& prm) {
    // ref: qwen_vl_utils.vision_process.smart_resize (Qwen2.5-VL).
    const double h = original.height, w = original.width, f = prm.factor;
    if (original.width <= 0 || original.height <= 0 || prm.factor <= 0)
        return make_error(errc::invalid_argument, "smart_resize needs positive sizes, got " +
                                                      std::to_string(original.width) + "x" +
                                                      std::to_string(original.height));
    if (std::max(h, w) / std::min(h, w) > 200)
        return make_error(errc::invalid_argument,
                          "absolute aspect ratio must be smaller than 200, got " +
                              std::to_string(std::max(h, w) / std::min(h, w)));
    // Python round() is half-to-even: std::nearbyint in the default rounding mode.
    double h_bar = std::max(f, std::nearbyint(h / f) * f);
    double w_bar = std::max(f, std::nearbyint(w / f) * f);
    if (h_bar * w_bar > double(prm.max_pixels)) {
        double beta = std::sqrt((h * w) / double(prm.max_pixels));
        h_bar = std::max(f, std::floor(h / beta / f) * f);
        w_bar = std::max(f, std::floor(w / beta / f) * f);
    } else if (h_bar * w_bar < double(prm.min_pixels)) {
        double beta = std::sqrt(double(prm.min_pixels) / (h * w));
        h_bar = std::ceil(h * beta / f) * f;
        w_bar = std::ceil(w * beta / f) * f;
    }
    return extent{int(w_bar), int(h_bar)};
}

}  // namespace aff
