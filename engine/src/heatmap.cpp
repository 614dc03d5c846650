#include "aff/heatmap.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace aff {

const char* heat_protocol_name(heat_protocol p) { return p == heat_protocol::r1 ? "r1" : "locate"; }

result<heat_protocol> heat_protocol_from_name(std::string_view name) {
    if (name == "r1") return heat_protocol::r1;
    if (name == "locate") return heat_protocol::locate;
    return make_error(errc::invalid_argument, "unknown heat-map protocol '" + std::string(name) +
                                                  "': use r1 (Affordance-R1 zero_shot.py) or locate (LOCATE test.py)");
}

heatmap heatmap_from_mask(mask_view m) {
    heatmap h;
    h.width = m.width;
    h.height = m.height;
    h.values.resize(size_t(m.width) * m.height);
    for (int y = 0; y < m.height; ++y)
        for (int x = 0; x < m.width; ++x) h.values[size_t(y) * m.width + x] = m.at(x, y) ? 1.0 : 0.0;
    return h;
}

heatmap heatmap_resize_bilinear(const heatmap& src, int width, int height) {
    // OpenCV INTER_LINEAR: sx = (dx + 0.5) * (sw / dw) - 0.5, neighbours clamped to the border.
    heatmap dst;
    dst.width = width;
    dst.height = height;
    dst.values.assign(size_t(width) * height, 0.0);
    if (src.width == 0 || src.height == 0) return dst;
    const double scx = double(src.width) / width, scy = double(src.height) / height;
    for (int dy = 0; dy < height; ++dy) {
        double fy = (dy + 0.5) * scy - 0.5;
        int y0 = int(std::floor(fy));
        double wy = fy - y0;
        if (y0 < 0) { y0 = 0; wy = 0; }
        int y1 = std::min(y0 + 1, src.height - 1);
        if (y0 >= src.height - 1) { y0 = src.height - 1; y1 = y0; wy = 0; }
        for (int dx = 0; dx < width; ++dx) {
            double fx = (dx + 0.5) * scx - 0.5;
            int x0 = int(std::floor(fx));
            double wx = fx - x0;
            if (x0 < 0) { x0 = 0; wx = 0; }
            int x1 = std::min(x0 + 1, src.width - 1);
            if (x0 >= src.width - 1) { x0 = src.width - 1; x1 = x0; wx = 0; }
            double top = src.at(x0, y0) * (1 - wx) + src.at(x1, y0) * wx;
            double bot = src.at(x0, y1) * (1 - wx) + src.at(x1, y1) * wx;
            dst.values[size_t(dy) * width + dx] = top * (1 - wy) + bot * wy;
        }
    }
    return dst;
}

result<heat_metrics> heat_metrics_raw(const heatmap& pred, const heatmap& gt, double nss_std_eps) {
    if (pred.width != gt.width || pred.height != gt.height)
        return make_error(errc::size_mismatch, "prediction is " + std::to_string(pred.width) + "x" +
                                                   std::to_string(pred.height) + " but the GT heat map is " +
                                                   std::to_string(gt.width) + "x" + std::to_string(gt.height));
    const double e = 1e-12;
    const size_t n = pred.values.size();
    heat_metrics r;
    if (n == 0) return r;
    double sp = 0, sg = 0;
    for (size_t i = 0; i < n; ++i) { sp += pred.values[i]; sg += gt.values[i]; }
    const double dp = sp + e, dg = sg + e;
    double kld = 0, sim = 0;
    for (size_t i = 0; i < n; ++i) {
        double p = pred.values[i] / dp, g = gt.values[i] / dg;
        kld += g * std::log(g / (p + e) + e);
        sim += std::min(p, g);
    }
    r.kld = kld;
    r.sim = sim;
    // NSS, in the reference's order of operations: both maps / 255, population std.
    double mean = 0;
    for (size_t i = 0; i < n; ++i) mean += pred.values[i] / 255.0;
    mean /= double(n);
    double var = 0;
    for (size_t i = 0; i < n; ++i) {
        double d = pred.values[i] / 255.0 - mean;
        var += d * d;
    }
    const double sd = std::sqrt(var / double(n));
    double gmin = gt.values[0] / 255.0, gmax = gmin;
    for (size_t i = 0; i < n; ++i) {
        gmin = std::min(gmin, gt.values[i] / 255.0);
        gmax = std::max(gmax, gt.values[i] / 255.0);
    }
    double num = 0, den = 0;
    for (size_t i = 0; i < n; ++i) {
        double f = ((gt.values[i] / 255.0 - gmin) / (gmax - gmin + 1e-12)) > 0.1 ? 1.0 : 0.0;
        num += (pred.values[i] / 255.0 - mean) / (sd + nss_std_eps) * f;
        den += f + 1e-12;
    }
    r.nss = num / den;
    return r;
}

result<heat_metrics> heat_metrics_compute(const heatmap& pred, const heatmap& gt, heat_protocol protocol) {
    if (protocol == heat_protocol::r1) return heat_metrics_raw(pred, gt, 1e-12);
    // locate: ref LOCATE test.py / utils/util.py.
    heatmap p = heatmap_resize_bilinear(pred, 224, 224);
    double lo = p.values.empty() ? 0 : p.values[0], hi = lo;
    for (double v : p.values) { lo = std::min(lo, v); hi = std::max(hi, v); }
    for (double& v : p.values) v = (v - lo) / (hi - lo + 1e-10);
    heatmap g = gt;
    for (double& v : g.values) v /= 255.0;
    g = heatmap_resize_bilinear(g, 224, 224);
    return heat_metrics_raw(p, g, 0.0);
}

}  // namespace aff
