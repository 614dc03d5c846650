// grabcut_region.cpp - see grabcut_region.h; the steps are those listed in native/backends/grabcut.h.
#include "grabcut/grabcut_region.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace aff {

namespace {
int clamp_int(long v, int lo, int hi) { return int(std::clamp<long>(v, lo, hi)); }
bool finite_box(const box& b) {
    return std::isfinite(b.x1) && std::isfinite(b.y1) && std::isfinite(b.x2) && std::isfinite(b.y2);
}
}  // namespace

result<grabcut_plan> grabcut_plan_make(int width, int height, const std::vector<point>& points,
                                       const std::vector<int>& labels, const std::optional<box>& req_box,
                                       const grabcut_options& opt) {
    if (width <= 0 || height <= 0)
        return make_error(errc::invalid_argument, "grabcut: the image size " + std::to_string(width) + "x" +
                                                      std::to_string(height) + " is not positive");
    if (labels.size() != points.size())
        return make_error(errc::invalid_argument, "grabcut: " + std::to_string(points.size()) + " points but " +
                                                      std::to_string(labels.size()) + " labels: give one label per point");
    for (size_t i = 0; i < points.size(); ++i) {
        if (labels[i] != 0 && labels[i] != 1)
            return make_error(errc::invalid_argument, "grabcut: point label " + std::to_string(labels[i]) +
                                                          " is neither 1 (positive) nor 0 (negative)");
        if (!std::isfinite(points[i].x) || !std::isfinite(points[i].y))
            return make_error(errc::invalid_argument, "grabcut: a point coordinate is not a finite number");
    }
    const extent img{width, height};
    grabcut_plan p;
    // 1. The box, clipped into the image (or a stand-in square around the first positive point).
    if (req_box) {
        box bb = *req_box;
        if (!finite_box(bb))
            return make_error(errc::invalid_argument, "grabcut: a box coordinate is not a finite number");
        if (bb.x1 > bb.x2 || bb.y1 > bb.y2)
            return make_error(errc::invalid_argument,
                              "grabcut: inverted box (x1 > x2 or y1 > y2): boxes are [x1, y1, x2, y2], inclusive");
        box_clip(bb, img);
        p.bx1 = clamp_int(std::lround(bb.x1), 0, width - 1);
        p.by1 = clamp_int(std::lround(bb.y1), 0, height - 1);
        p.bx2 = clamp_int(std::lround(bb.x2), 0, width - 1);
        p.by2 = clamp_int(std::lround(bb.y2), 0, height - 1);
    } else {
        auto it = std::find(labels.begin(), labels.end(), 1);
        if (it == labels.end())
            return make_error(errc::invalid_argument, "grabcut: needs a box or a positive point (label 1)");
        point q = points[size_t(it - labels.begin())];
        point_clip(q, img);
        const int half = std::max(16, std::min(width, height) / 4) / 2;
        const int px = int(std::lround(q.x)), py = int(std::lround(q.y));
        p.bx1 = std::max(0, px - half);
        p.by1 = std::max(0, py - half);
        p.bx2 = std::min(width - 1, px + half);
        p.by2 = std::min(height - 1, py + half);
        p.note = "no box: a square around the point stands in for it";
    }
    const int bw = p.bx2 - p.bx1 + 1, bh = p.by2 - p.by1 + 1;
    // 2. Tiny boxes.
    if (bw < opt.min_box_side || bh < opt.min_box_side) {
        p.box_is_mask = true;
        p.note = "box " + std::to_string(bw) + "x" + std::to_string(bh) + " px is smaller than " +
                 std::to_string(opt.min_box_side) + " px: the box is the mask";
        return p;
    }
    // The seeds: clipped points with their disc radius.
    p.radius = std::clamp(int(std::lround(opt.disc_frac * std::min(bw, bh))), opt.disc_min, opt.disc_max);
    for (size_t i = 0; i < points.size(); ++i) {
        point q = points[i];
        point_clip(q, img);
        p.seeds.push_back({clamp_int(std::lround(q.x), 0, width - 1), clamp_int(std::lround(q.y), 0, height - 1),
                           labels[i]});
    }
    // 3. The work region: the box, grown to hold the discs, plus a margin, clipped; downscaled to max_side.
    int x1 = p.bx1, y1 = p.by1, x2 = p.bx2, y2 = p.by2;
    for (const auto& sd : p.seeds) {
        x1 = std::min(x1, sd.x - p.radius);
        y1 = std::min(y1, sd.y - p.radius);
        x2 = std::max(x2, sd.x + p.radius);
        y2 = std::max(y2, sd.y + p.radius);
    }
    const int margin = std::max(opt.min_margin, int(std::lround(opt.margin_frac * std::max(bw, bh))));
    p.cx = std::max(0, x1 - margin);
    p.cy = std::max(0, y1 - margin);
    p.cw = std::min(width - 1, x2 + margin) - p.cx + 1;
    p.ch = std::min(height - 1, y2 + margin) - p.cy + 1;
    if (opt.max_side > 0 && std::max(p.cw, p.ch) > opt.max_side)
        p.s = double(opt.max_side) / double(std::max(p.cw, p.ch));
    p.sw = std::max(1, int(std::lround(p.cw * p.s)));
    p.sh = std::max(1, int(std::lround(p.ch * p.s)));
    return p;
}

std::vector<uint8_t> grabcut_box_in_region(const grabcut_plan& p) {
    std::vector<uint8_t> m(size_t(p.cw) * size_t(p.ch), 0);
    for (int y = std::max(p.by1, p.cy); y <= std::min(p.by2, p.cy + p.ch - 1); ++y)
        for (int x = std::max(p.bx1, p.cx); x <= std::min(p.bx2, p.cx + p.cw - 1); ++x)
            m[size_t(y - p.cy) * size_t(p.cw) + size_t(x - p.cx)] = 1;
    return m;
}

result<grabcut_work_mask> grabcut_run_work(const grabcut_plan& p, const uint8_t* work_rgb, const grabcut_options& opt) {
    grabcut_work_mask out;
    out.note = p.note;
    const int sw = p.sw, sh = p.sh, cw = p.cw, ch = p.ch;
    const double s = p.s;
    auto to_work_x = [&](double x) { return std::clamp(int(std::floor((x - p.cx) * s)), 0, sw - 1); };
    auto to_work_y = [&](double y) { return std::clamp(int(std::floor((y - p.cy) * s)), 0, sh - 1); };
    try {
        cv::Mat work(sh, sw, CV_8UC3, const_cast<uint8_t*>(work_rgb));
        // 4. The initial mask, as GC_INIT_WITH_RECT would build it, plus the seeds.
        cv::Mat gc(sh, sw, CV_8UC1, cv::Scalar(cv::GC_BGD));
        const int rx1 = to_work_x(p.bx1), ry1 = to_work_y(p.by1);
        const int rx2 = std::clamp(int(std::ceil((p.bx2 + 1 - p.cx) * s)) - 1, rx1, sw - 1);
        const int ry2 = std::clamp(int(std::ceil((p.by2 + 1 - p.cy) * s)) - 1, ry1, sh - 1);
        const cv::Rect rect(rx1, ry1, rx2 - rx1 + 1, ry2 - ry1 + 1);
        gc(rect).setTo(cv::Scalar(cv::GC_PR_FGD));
        // 5. No background outside the box: its outer ring becomes probable background.
        if (int64_t(sw) * sh - rect.area() < 25 && rect.width > 2 && rect.height > 2) {
            gc(rect).setTo(cv::Scalar(cv::GC_PR_BGD));
            gc(cv::Rect(rx1 + 1, ry1 + 1, rect.width - 2, rect.height - 2)).setTo(cv::Scalar(cv::GC_PR_FGD));
            out.note = "the box covers the whole work region: its outer ring is taken as probable background";
        }
        const int wr = std::max(1, int(std::lround(p.radius * s)));
        for (const auto& sd : p.seeds)
            cv::circle(gc, cv::Point(to_work_x(sd.x + 0.5), to_work_y(sd.y + 0.5)), wr,
                       cv::Scalar(sd.label == 1 ? cv::GC_FGD : cv::GC_BGD), cv::FILLED);
        // GrabCut's k-means needs at least 5 samples (its GMM component count) on each side.
        int64_t fg = 0, bg = 0;
        for (int y = 0; y < sh; ++y) {
            const uint8_t* r = gc.ptr<uint8_t>(y);
            for (int x = 0; x < sw; ++x) (r[x] == cv::GC_BGD || r[x] == cv::GC_PR_BGD ? bg : fg) += 1;
        }
        if (fg < 5 || bg < 5) {
            out.m = grabcut_box_in_region(p);
            out.box_fallback = true;
            out.note = "too few foreground or background pixels for GrabCut's colour models: the box is the mask";
            return out;
        }
        // 6-7. Deterministic GrabCut.
        cv::Mat bgd_model, fgd_model;
        cv::setRNGSeed(int(opt.seed & 0x7fffffff));
        cv::grabCut(work, gc, cv::Rect(), bgd_model, fgd_model, std::max(1, opt.iterations), cv::GC_INIT_WITH_MASK);
        cv::Mat fgm = (gc == cv::GC_FGD) | (gc == cv::GC_PR_FGD);  // 255 / 0
        if (s < 1.0) {
            cv::Mat up;
            cv::resize(fgm, up, cv::Size(cw, ch), 0, 0, cv::INTER_LINEAR);
            fgm = up;
        }
        // Foreground stays inside the box (and the positive discs), as at full resolution: scaling back
        // may otherwise spill a pixel past the box's edge.
        const int64_t r2 = int64_t(p.radius) * p.radius;
        out.m.assign(size_t(cw) * size_t(ch), 0);
        for (int y = 0; y < ch; ++y) {
            const uint8_t* r = fgm.ptr<uint8_t>(y);
            const int iy = p.cy + y;
            for (int x = 0; x < cw; ++x) {
                if (r[x] < 128) continue;
                const int ix = p.cx + x;
                bool keep = ix >= p.bx1 && ix <= p.bx2 && iy >= p.by1 && iy <= p.by2;
                for (size_t k = 0; !keep && k < p.seeds.size(); ++k) {
                    const auto& sd = p.seeds[k];
                    keep = sd.label == 1 && int64_t(ix - sd.x) * (ix - sd.x) + int64_t(iy - sd.y) * (iy - sd.y) <= r2;
                }
                out.m[size_t(y) * size_t(cw) + size_t(x)] = keep ? 1 : 0;
            }
        }
    } catch (const cv::Exception& e) {
        return make_error(errc::unsupported, std::string("grabcut: OpenCV failed: ") + e.what());
    }
    return out;
}

}  // namespace aff
