// GrabCut as an image_segmenter; the steps are listed in grabcut.h.
#include "backends/grabcut.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace aff::native {

namespace {

bool finite_box(const box& b) {
    return std::isfinite(b.x1) && std::isfinite(b.y1) && std::isfinite(b.x2) && std::isfinite(b.y2);
}

int clamp_int(long v, int lo, int hi) {
    return int(std::clamp<long>(v, lo, hi));
}

struct int_box {
    int x1 = 0, y1 = 0, x2 = 0, y2 = 0;
    int w() const { return x2 - x1 + 1; }
    int h() const { return y2 - y1 + 1; }
};

void fill_box(mask& m, const int_box& b) {
    for (int y = b.y1; y <= b.y2; ++y)
        std::memset(m.data() + size_t(y) * size_t(m.width()) + size_t(b.x1), 1, size_t(b.w()));
}

}  // namespace

grabcut_segmenter::grabcut_segmenter(const grabcut_options& opt) : opt_(opt) {}
grabcut_segmenter::~grabcut_segmenter() = default;

status grabcut_segmenter::set_image(const uint8_t* rgb, int width, int height, std::string_view /*key*/) {
    if (!rgb || width <= 0 || height <= 0)
        return make_error(errc::invalid_argument,
                          "grabcut: set_image needs an RGB image with a positive width and height");
    rgb_.assign(rgb, rgb + size_t(width) * size_t(height) * 3);
    width_ = width;
    height_ = height;
    return ok();
}

result<seg_result> grabcut_segmenter::segment(const seg_request& req) {
    note_.clear();
    if (rgb_.empty())
        return make_error(errc::invalid_argument,
                          "grabcut: segment() before set_image(): set an image first");
    if (req.candidate > 0)
        return make_error(errc::invalid_argument, "grabcut: has one candidate (index 0); candidate " +
                                                      std::to_string(req.candidate) + " was asked for");
    if (req.labels.size() != req.points.size())
        return make_error(errc::invalid_argument, "grabcut: " + std::to_string(req.points.size()) +
                                                      " points but " + std::to_string(req.labels.size()) +
                                                      " labels: give one label per point");
    for (size_t i = 0; i < req.points.size(); ++i) {
        if (req.labels[i] != 0 && req.labels[i] != 1)
            return make_error(errc::invalid_argument, "grabcut: point label " +
                                                          std::to_string(req.labels[i]) +
                                                          " is neither 1 (positive) nor 0 (negative)");
        if (!std::isfinite(req.points[i].x) || !std::isfinite(req.points[i].y))
            return make_error(errc::invalid_argument, "grabcut: a point coordinate is not a finite number");
    }
    const extent img{width_, height_};

    // 1. The box, clipped into the image (or a stand-in square around the first positive point).
    int_box b;
    if (req.box) {
        box bb = *req.box;
        if (!finite_box(bb))
            return make_error(errc::invalid_argument, "grabcut: a box coordinate is not a finite number");
        if (bb.x1 > bb.x2 || bb.y1 > bb.y2)
            return make_error(
                errc::invalid_argument,
                "grabcut: inverted box (x1 > x2 or y1 > y2): boxes are [x1, y1, x2, y2], inclusive");
        box_clip(bb, img);
        b = {clamp_int(std::lround(bb.x1), 0, width_ - 1), clamp_int(std::lround(bb.y1), 0, height_ - 1),
             clamp_int(std::lround(bb.x2), 0, width_ - 1), clamp_int(std::lround(bb.y2), 0, height_ - 1)};
    } else {
        auto it = std::find(req.labels.begin(), req.labels.end(), 1);
        if (it == req.labels.end())
            return make_error(errc::invalid_argument, "grabcut: needs a box or a positive point (label 1)");
        point p = req.points[size_t(it - req.labels.begin())];
        point_clip(p, img);
        const int half = std::max(16, std::min(width_, height_) / 4) / 2;
        const int px = int(std::lround(p.x)), py = int(std::lround(p.y));
        b = {std::max(0, px - half), std::max(0, py - half), std::min(width_ - 1, px + half),
             std::min(height_ - 1, py + half)};
        note_ = "no box: a square around the point stands in for it";
    }

    seg_result out;
    out.m = mask(width_, height_);
    out.chosen = 0;

    // 2. Tiny boxes.
    if (b.w() < opt_.min_box_side || b.h() < opt_.min_box_side) {
        fill_box(out.m, b);
        note_ = "box " + std::to_string(b.w()) + "x" + std::to_string(b.h()) + " px is smaller than " +
                std::to_string(opt_.min_box_side) + " px: the box is the mask";
        return out;
    }

    // The seeds: clipped points with their disc radius.
    const int radius =
        std::clamp(int(std::lround(opt_.disc_frac * std::min(b.w(), b.h()))), opt_.disc_min, opt_.disc_max);
    struct seed {
        int x, y, label;
    };
    std::vector<seed> seeds;
    for (size_t i = 0; i < req.points.size(); ++i) {
        point p = req.points[i];
        point_clip(p, img);
        seeds.push_back({clamp_int(std::lround(p.x), 0, width_ - 1),
                         clamp_int(std::lround(p.y), 0, height_ - 1), req.labels[i]});
    }

    // 3. The work region: the box, grown to hold the discs, plus a margin.
    int_box c = b;
    for (const seed& s : seeds) {
        c.x1 = std::min(c.x1, s.x - radius);
        c.y1 = std::min(c.y1, s.y - radius);
        c.x2 = std::max(c.x2, s.x + radius);
        c.y2 = std::max(c.y2, s.y + radius);
    }
    const int margin = std::max(opt_.min_margin, int(std::lround(opt_.margin_frac * std::max(b.w(), b.h()))));
    c = {std::max(0, c.x1 - margin), std::max(0, c.y1 - margin), std::min(width_ - 1, c.x2 + margin),
         std::min(height_ - 1, c.y2 + margin)};
    const int cw = c.w(), ch = c.h();
    double s = 1.0;
    if (opt_.max_side > 0 && std::max(cw, ch) > opt_.max_side)
        s = double(opt_.max_side) / double(std::max(cw, ch));
    const int sw = std::max(1, int(std::lround(cw * s))), sh = std::max(1, int(std::lround(ch * s)));
    auto to_work_x = [&](double x) { return std::clamp(int(std::floor((x - c.x1) * s)), 0, sw - 1); };
    auto to_work_y = [&](double y) { return std::clamp(int(std::floor((y - c.y1) * s)), 0, sh - 1); };

    try {
        cv::Mat full(height_, width_, CV_8UC3, rgb_.data());
        cv::Mat work;
        if (s < 1.0)
            cv::resize(full(cv::Rect(c.x1, c.y1, cw, ch)), work, cv::Size(sw, sh), 0, 0, cv::INTER_AREA);
        else
            work = full(cv::Rect(c.x1, c.y1, cw, ch)).clone();

        // 4. The initial mask, as GC_INIT_WITH_RECT would build it, plus the seeds.
        cv::Mat gc(sh, sw, CV_8UC1, cv::Scalar(cv::GC_BGD));
        const int rx1 = to_work_x(b.x1), ry1 = to_work_y(b.y1);
        const int rx2 = std::clamp(int(std::ceil((b.x2 + 1 - c.x1) * s)) - 1, rx1, sw - 1);
        const int ry2 = std::clamp(int(std::ceil((b.y2 + 1 - c.y1) * s)) - 1, ry1, sh - 1);
        const cv::Rect rect(rx1, ry1, rx2 - rx1 + 1, ry2 - ry1 + 1);
        gc(rect).setTo(cv::Scalar(cv::GC_PR_FGD));
        // 5. No background outside the box: its outer ring becomes probable background.
        if (int64_t(sw) * sh - rect.area() < 25 && rect.width > 2 && rect.height > 2) {
            gc(rect).setTo(cv::Scalar(cv::GC_PR_BGD));
            gc(cv::Rect(rx1 + 1, ry1 + 1, rect.width - 2, rect.height - 2)).setTo(cv::Scalar(cv::GC_PR_FGD));
            note_ = "the box covers the whole work region: its outer ring is taken as probable background";
        }
        const int wr = std::max(1, int(std::lround(radius * s)));
        for (const seed& sd : seeds)
            cv::circle(gc, cv::Point(to_work_x(sd.x + 0.5), to_work_y(sd.y + 0.5)), wr,
                       cv::Scalar(sd.label == 1 ? cv::GC_FGD : cv::GC_BGD), cv::FILLED);

        // GrabCut's k-means needs at least 5 samples (its GMM component count) on each side.
        int64_t fg = 0, bg = 0;
        for (int y = 0; y < sh; ++y) {
            const uint8_t* r = gc.ptr<uint8_t>(y);
            for (int x = 0; x < sw; ++x) (r[x] == cv::GC_BGD || r[x] == cv::GC_PR_BGD ? bg : fg) += 1;
        }
        if (fg < 5 || bg < 5) {
            fill_box(out.m, b);
            note_ =
                "too few foreground or background pixels for GrabCut's colour models: the box is the mask";
            return out;
        }

        // 6-7. Deterministic GrabCut.
        cv::Mat bgd_model, fgd_model;
        cv::setRNGSeed(int(opt_.seed & 0x7fffffff));
        cv::grabCut(work, gc, cv::Rect(), bgd_model, fgd_model, std::max(1, opt_.iterations),
                    cv::GC_INIT_WITH_MASK);

        cv::Mat fgm = (gc == cv::GC_FGD) | (gc == cv::GC_PR_FGD);  // 255 / 0
        if (s < 1.0) {
            cv::Mat up;
            cv::resize(fgm, up, cv::Size(cw, ch), 0, 0, cv::INTER_LINEAR);
            fgm = up;
        }
        // Paste back. Foreground stays inside the box (and the positive discs), as at full resolution:
        // scaling back may otherwise spill a pixel past the box's edge.
        const int64_t r2 = int64_t(radius) * radius;
        auto in_disc = [&](int x, int y) {
            for (const seed& sd : seeds)
                if (sd.label == 1 && int64_t(x - sd.x) * (x - sd.x) + int64_t(y - sd.y) * (y - sd.y) <= r2)
                    return true;
            return false;
        };
        for (int y = 0; y < ch; ++y) {
            const uint8_t* r = fgm.ptr<uint8_t>(y);
            const int iy = c.y1 + y;
            uint8_t* o = out.m.data() + size_t(iy) * size_t(width_) + size_t(c.x1);
            for (int x = 0; x < cw; ++x) {
                if (r[x] < 128) continue;
                const int ix = c.x1 + x;
                const bool in_box = ix >= b.x1 && ix <= b.x2 && iy >= b.y1 && iy <= b.y2;
                o[x] = in_box || in_disc(ix, iy) ? 1 : 0;
            }
        }
    } catch (const cv::Exception& e) {
        return make_error(errc::unsupported, std::string("grabcut: OpenCV failed: ") + e.what());
    }
    return out;
}

std::unique_ptr<grabcut_segmenter> grabcut_create(const grabcut_options& opt) {
    return std::make_unique<grabcut_segmenter>(opt);
}

}  // namespace aff::native
