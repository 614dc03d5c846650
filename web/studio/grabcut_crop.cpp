// grabcut_crop.cpp - see grabcut_crop.h. The steps and numbers are those of native/backends/grabcut.cpp
// (ref: native/backends/grabcut.h, steps 1-7), on a work image the browser has already cropped.
#include "grabcut_crop.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace aff::web {

namespace {
// aff::native::grabcut_options' defaults.
constexpr int k_iterations = 5, k_min_box_side = 3, k_min_margin = 16, k_max_side = 512;
constexpr double k_margin_frac = 0.5, k_disc_frac = 0.1;
constexpr int k_disc_min = 2, k_disc_max = 12;
constexpr int k_seed = 0x5eed;

int clampi(long v, int lo, int hi) { return int(std::clamp<long>(v, lo, hi)); }
}  // namespace

grabcut_plan grabcut_plan_make(const studio::grabcut_request& req) {
    grabcut_plan p;
    const int W = req.width, H = req.height;
    if (W <= 0 || H <= 0) {
        p.error = "the image size is unknown (" + std::to_string(W) + "x" + std::to_string(H) + ")";
        return p;
    }
    if (req.labels.size() * 2 != req.points.size()) {
        p.error = std::to_string(req.points.size()) + " point coordinates for " + std::to_string(req.labels.size()) +
                  " labels (expected 2 per label)";
        return p;
    }
    for (double v : req.points)
        if (!std::isfinite(v)) {
            p.error = "a point coordinate is not a finite number";
            return p;
        }
    auto clip_x = [&](double x) { return clampi(std::lround(std::clamp(x, 0.0, double(W - 1))), 0, W - 1); };
    auto clip_y = [&](double y) { return clampi(std::lround(std::clamp(y, 0.0, double(H - 1))), 0, H - 1); };
    // 1. The box (or a square around the first positive point).
    if (req.has_box) {
        for (double v : req.box)
            if (!std::isfinite(v)) {
                p.error = "a box coordinate is not a finite number";
                return p;
            }
        p.bx1 = clip_x(std::min(req.box[0], req.box[2]));
        p.by1 = clip_y(std::min(req.box[1], req.box[3]));
        p.bx2 = clip_x(std::max(req.box[0], req.box[2]));
        p.by2 = clip_y(std::max(req.box[1], req.box[3]));
    } else {
        size_t k = 0;
        while (k < req.labels.size() && req.labels[k] != 1) ++k;
        if (k == req.labels.size()) {
            p.error = "GrabCut needs a box (drag) or a positive click";
            return p;
        }
        const int half = std::max(16, std::min(W, H) / 4) / 2;
        const int px = clip_x(req.points[2 * k]), py = clip_y(req.points[2 * k + 1]);
        p.bx1 = std::max(0, px - half);
        p.by1 = std::max(0, py - half);
        p.bx2 = std::min(W - 1, px + half);
        p.by2 = std::min(H - 1, py + half);
        p.note = "no box: a square around the point stands in for it";
    }
    const int bw = p.bx2 - p.bx1 + 1, bh = p.by2 - p.by1 + 1;
    // 2. Tiny boxes.
    if (bw < k_min_box_side || bh < k_min_box_side) {
        p.box_is_mask = true;
        p.note = "box " + std::to_string(bw) + "x" + std::to_string(bh) + " px is smaller than " +
                 std::to_string(k_min_box_side) + " px: the box is the mask";
        return p;
    }
    p.radius = std::clamp(int(std::lround(k_disc_frac * std::min(bw, bh))), k_disc_min, k_disc_max);
    for (size_t i = 0; i < req.labels.size(); ++i)
        p.seeds.push_back({clip_x(req.points[2 * i]), clip_y(req.points[2 * i + 1]), req.labels[i] == 1 ? 1 : 0});
    // 3. The work region: the box grown to hold the discs, plus a margin, clipped; downscaled to max_side.
    int x1 = p.bx1, y1 = p.by1, x2 = p.bx2, y2 = p.by2;
    for (const auto& s : p.seeds) {
        x1 = std::min(x1, s.x - p.radius);
        y1 = std::min(y1, s.y - p.radius);
        x2 = std::max(x2, s.x + p.radius);
        y2 = std::max(y2, s.y + p.radius);
    }
    const int margin = std::max(k_min_margin, int(std::lround(k_margin_frac * std::max(bw, bh))));
    x1 = std::max(0, x1 - margin);
    y1 = std::max(0, y1 - margin);
    x2 = std::min(W - 1, x2 + margin);
    y2 = std::min(H - 1, y2 + margin);
    p.cx = x1;
    p.cy = y1;
    p.cw = x2 - x1 + 1;
    p.ch = y2 - y1 + 1;
    if (std::max(p.cw, p.ch) > k_max_side) p.s = double(k_max_side) / double(std::max(p.cw, p.ch));
    p.sw = std::max(1, int(std::lround(p.cw * p.s)));
    p.sh = std::max(1, int(std::lround(p.ch * p.s)));
    return p;
}

studio::grabcut_result grabcut_box_result(const grabcut_plan& p) {
    studio::grabcut_result r;
    r.x0 = p.bx1;
    r.y0 = p.by1;
    r.w = p.bx2 - p.bx1 + 1;
    r.h = p.by2 - p.by1 + 1;
    r.mask.assign(size_t(r.w) * size_t(r.h), 1);
    r.note = p.note;
    return r;
}

studio::grabcut_result grabcut_run(const grabcut_plan& p, const uint8_t* rgb) {
    studio::grabcut_result out;
    if (!p.error.empty()) {
        out.error = p.error;
        return out;
    }
    if (p.box_is_mask) return grabcut_box_result(p);
    const int sw = p.sw, sh = p.sh, cw = p.cw, ch = p.ch;
    const double s = p.s;
    auto to_work_x = [&](double x) { return std::clamp(int(std::floor((x - p.cx) * s)), 0, sw - 1); };
    auto to_work_y = [&](double y) { return std::clamp(int(std::floor((y - p.cy) * s)), 0, sh - 1); };
    out.x0 = p.cx;
    out.y0 = p.cy;
    out.w = cw;
    out.h = ch;
    out.note = p.note;
    try {
        cv::Mat work(sh, sw, CV_8UC3, const_cast<uint8_t*>(rgb));
        // 4. The initial mask as GC_INIT_WITH_RECT would build it, plus the seeds.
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
        int64_t fg = 0, bg = 0;
        for (int y = 0; y < sh; ++y) {
            const uint8_t* r = gc.ptr<uint8_t>(y);
            for (int x = 0; x < sw; ++x) (r[x] == cv::GC_BGD || r[x] == cv::GC_PR_BGD ? bg : fg) += 1;
        }
        if (fg < 5 || bg < 5) {
            grabcut_plan q = p;
            q.note = "too few foreground or background pixels for GrabCut's colour models: the box is the mask";
            return grabcut_box_result(q);
        }
        // 6-7. Deterministic GrabCut.
        cv::Mat bgd_model, fgd_model;
        cv::setRNGSeed(k_seed);
        cv::grabCut(work, gc, cv::Rect(), bgd_model, fgd_model, k_iterations, cv::GC_INIT_WITH_MASK);
        cv::Mat fgm = (gc == cv::GC_FGD) | (gc == cv::GC_PR_FGD);  // 255 / 0
        if (s < 1.0) {
            cv::Mat up;
            cv::resize(fgm, up, cv::Size(cw, ch), 0, 0, cv::INTER_LINEAR);
            fgm = up;
        }
        const int64_t r2 = int64_t(p.radius) * p.radius;
        out.mask.assign(size_t(cw) * size_t(ch), 0);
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
                out.mask[size_t(y) * size_t(cw) + size_t(x)] = keep ? 1 : 0;
            }
        }
    } catch (const cv::Exception& e) {
        out = studio::grabcut_result();
        out.error = std::string("OpenCV failed: ") + e.what();
    }
    return out;
}

}  // namespace aff::web
