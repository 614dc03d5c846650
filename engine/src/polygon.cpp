#include "aff/polygon.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

// Every step below follows pycocotools' rleFrPoly (ref: cocoapi common/maskApi.c) arithmetic for
// arithmetic, in double precision and in the same order of operations, so that the boundaries land on
// the same pixels. This file is compiled with -ffp-contract=off (engine/CMakeLists.txt): a fused
// multiply-add would round `ys + s * t + 0.5` differently from the reference.

namespace aff {

namespace {

constexpr double kScale = 5.0;  // ref: maskApi.c rleFrPoly, "upsample" by 5

// "[i]", built by appending (g++ 12 warns falsely (-Wrestrict) on "[" + std::string).
std::string bracket(size_t i) {
    std::string s(1, '[');
    s += std::to_string(i);
    s += ']';
    return s;
}

status check_size(int height, int width) {
    if (height <= 0 || width <= 0)
        return make_error(errc::invalid_argument, "the mask size must be positive, got [height, width] = [" +
                                                      std::to_string(height) + ", " + std::to_string(width) + "]");
    if (uint64_t(height) * uint64_t(width) > uint64_t(UINT32_MAX))
        return make_error(errc::invalid_argument, "the mask is too large for COCO RLE (height * width >= 2^32)");
    return ok();
}

// Collects the y-boundaries of the downsampled outline while the edges are walked. pycocotools stores
// the whole fine-grid walk (u, v) and then looks at consecutive pairs; only consecutive pairs matter,
// so the walk is streamed here and never stored.
class boundary_walk {
public:
    boundary_walk(int height, int width) : h_(height), w_(width) {}

    void visit(int u, int v) {
        if (have_prev_ && u != pu_) {
            // A change of the fine x: the column whose centre lies between the two fine samples, if any.
            double xd = double(u < pu_ ? u : u - 1);
            xd = (xd + 0.5) / kScale - 0.5;
            if (std::floor(xd) == xd && xd >= 0 && xd <= double(w_ - 1)) {
                double yd = double(v < pv_ ? v : pv_);
                yd = (yd + 0.5) / kScale - 0.5;
                if (yd < 0)
                    yd = 0;
                else if (yd > double(h_))
                    yd = double(h_);
                yd = std::ceil(yd);
                // Column-major position of the boundary: x * H + y (y may equal H: the column's end).
                pos_.push_back(uint32_t(int64_t(xd) * h_ + int64_t(yd)));
            }
        }
        pu_ = u;
        pv_ = v;
        have_prev_ = true;
    }

    rle finish() {
        const uint32_t n = uint32_t(uint64_t(h_) * uint64_t(w_));
        pos_.push_back(n);
        std::sort(pos_.begin(), pos_.end());
        // Differences of the sorted positions; a zero difference (two boundaries at one place) cancels:
        // the run that follows it is added to the run before it (as maskApi.c does).
        uint32_t prev = 0;
        for (uint32_t& p : pos_) {
            const uint32_t t = p;
            p -= prev;
            prev = t;
        }
        rle r;
        r.height = h_;
        r.width = w_;
        r.counts.reserve(pos_.size());
        size_t j = 0;
        r.counts.push_back(pos_[j++]);
        while (j < pos_.size()) {
            if (pos_[j] > 0) {
                r.counts.push_back(pos_[j++]);
            } else {
                ++j;
                if (j < pos_.size()) r.counts.back() += pos_[j++];
            }
        }
        return r;
    }

private:
    int h_, w_;
    bool have_prev_ = false;
    int pu_ = 0, pv_ = 0;
    std::vector<uint32_t> pos_;
};

// Walks one edge (xs, ys) -> (xe, ye) of the fine grid, visiting every sample from start to end.
void walk_edge(boundary_walk& walk, int xs, int ys, int xe, int ye) {
    const int dx = std::abs(xe - xs), dy = std::abs(ys - ye);
    if (dx == 0 && dy == 0) {
        // A repeated vertex. The reference computes 0/0 for the slope here and so an undefined row; the
        // row is never read because the fine x does not change on either side of this sample.
        walk.visit(xs, ys);
        return;
    }
    // Walk from the lower end of the longer axis so that rounding does not depend on the direction;
    // `t` counts from that end, the samples are still visited from the edge's start.
    const bool flip = (dx >= dy && xs > xe) || (dx < dy && ys > ye);
    if (flip) {
        std::swap(xs, xe);
        std::swap(ys, ye);
    }
    if (dx >= dy) {
        const double s = double(ye - ys) / dx;
        for (int d = 0; d <= dx; ++d) {
            const int t = flip ? dx - d : d;
            walk.visit(t + xs, int(ys + s * t + 0.5));
        }
    } else {
        const double s = double(xe - xs) / dy;
        for (int d = 0; d <= dy; ++d) {
            const int t = flip ? dy - d : d;
            walk.visit(int(xs + s * t + 0.5), t + ys);
        }
    }
}

}  // namespace

result<rle> rle_from_polygon(const std::vector<double>& xy, int height, int width) {
    if (status s = check_size(height, width); !s) return s.error();
    if (xy.size() % 2 != 0)
        return make_error(errc::invalid_argument, "a polygon needs an even number of coordinates x0, y0, x1, y1, ..., got " +
                                                      std::to_string(xy.size()));
    if (xy.size() < 6)
        return make_error(errc::invalid_argument, "a polygon needs at least 3 points (6 numbers), got " +
                                                      std::to_string(xy.size()) + " number(s)");
    for (size_t i = 0; i < xy.size(); ++i)
        if (!std::isfinite(xy[i]) || std::fabs(xy[i]) > polygon_coord_limit)
            return make_error(errc::invalid_argument,
                              "polygon coordinate " + std::to_string(i) + " is " + std::to_string(xy[i]) +
                                  ": coordinates must be finite and within +-1e6 pixels",
                              bracket(i));
    const size_t k = xy.size() / 2;
    std::vector<int> x(k + 1), y(k + 1);
    for (size_t j = 0; j < k; ++j) {
        x[j] = int(kScale * xy[2 * j] + 0.5);  // C truncation toward zero, as the reference's (int) cast
        y[j] = int(kScale * xy[2 * j + 1] + 0.5);
    }
    x[k] = x[0];
    y[k] = y[0];
    boundary_walk walk(height, width);
    for (size_t j = 0; j < k; ++j) walk_edge(walk, x[j], y[j], x[j + 1], y[j + 1]);
    return walk.finish();
}

result<rle> rle_from_polygons(const std::vector<std::vector<double>>& polygons, int height, int width) {
    if (status s = check_size(height, width); !s) return s.error();
    if (polygons.empty()) return make_error(errc::invalid_argument, "an object needs at least one polygon, got an empty list");
    std::vector<rle> parts;
    parts.reserve(polygons.size());
    for (size_t i = 0; i < polygons.size(); ++i) {
        result<rle> r = rle_from_polygon(polygons[i], height, width);
        if (!r) {
            error e = r.error();
            e.message = "polygon " + std::to_string(i) + ": " + e.message;
            e.field = bracket(i) + e.field;
            return e;
        }
        parts.push_back(std::move(r.value()));
    }
    // pycocotools merge() returns a single part unchanged; the union otherwise.
    if (parts.size() == 1) return std::move(parts[0]);
    return rle_merge(parts);
}

result<rle> rle_from_bbox(const coco_bbox& b, int height, int width) {
    const double xs = b.x, xe = xs + b.w, ys = b.y, ye = ys + b.h;  // ref: maskApi.c rleFrBbox
    result<rle> r = rle_from_polygon({xs, ys, xs, ye, xe, ye, xe, ys}, height, width);
    if (!r) {
        error e = r.error();
        e.field.clear();
        e.message = "box [x, y, w, h]: " + e.message;
        return e;
    }
    return r;
}

}  // namespace aff
