// overlay.cpp - see aff/overlay.h.
#include "aff/overlay.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

namespace aff {

namespace {

// Source index under each target pixel centre, whole axis: floor((2t + 1) * n / (2 m)), exact.
void axis_map(int src, int dst, std::vector<int>& out) {
    out.resize(size_t(std::max(dst, 0)));
    for (int t = 0; t < dst; ++t)
        out[size_t(t)] = int((int64_t(2 * int64_t(t) + 1) * src) / (2 * int64_t(dst)));
}

// A region of the axis: floor(origin + (t + 0.5) * len / dst); -1 outside [0, src).
void axis_map_region(int src, double origin, double len, int dst, std::vector<int>& out) {
    out.resize(size_t(std::max(dst, 0)));
    const double step = len / double(dst);
    for (int t = 0; t < dst; ++t) {
        const double s = std::floor(origin + (double(t) + 0.5) * step);
        out[size_t(t)] = s >= 0 && s < double(src) ? int(s) : -1;
    }
}

// Walks the runs once, column by column of the target. sx and sy are non-decreasing apart from -1
// entries (outside the source). Columns are decoded into a column-major block of up to 64 target
// columns (contiguous writes), which is then copied out row by row (the output is row-major).
void decode_mapped(const rle& r, const std::vector<int>& sx, const std::vector<int>& sy, mask_span out) {
    constexpr int block = 64;
    const int64_t h = r.height;
    const size_t th = size_t(out.height);
    std::vector<uint8_t> buf(size_t(block) * th);
    size_t run = 0;                                                 // current run index
    int64_t run_end = r.counts.empty() ? 0 : int64_t(r.counts[0]);  // one past its last position
    int prev_col = -2;
    for (int tx0 = 0; tx0 < out.width; tx0 += block) {
        const int nb = std::min(block, out.width - tx0);
        for (int b = 0; b < nb; ++b) {
            uint8_t* col = buf.data() + size_t(b) * th;
            const int c = sx[size_t(tx0 + b)];
            if (c < 0) {
                std::fill(col, col + th, uint8_t(0));
                prev_col = -2;
                continue;
            }
            if (c == prev_col && b > 0) {  // upscaling: the same source column again
                std::copy(col - th, col, col);
                continue;
            }
            if (c == prev_col) {  // the first column of a block repeats the last one of the previous block
                for (size_t ty = 0; ty < th; ++ty) col[ty] = out.row(int(ty))[tx0 - 1];
                continue;
            }
            prev_col = c;
            const int64_t base = int64_t(c) * h;
            for (size_t ty = 0; ty < th; ++ty) {
                const int y = sy[ty];
                if (y < 0) {
                    col[ty] = 0;
                    continue;
                }
                const int64_t pos = base + y;
                while (run_end <= pos && run + 1 < r.counts.size()) run_end += int64_t(r.counts[++run]);
                col[ty] = run_end > pos ? uint8_t(run & 1) : 0;
            }
        }
        for (size_t ty = 0; ty < th; ++ty) {
            uint8_t* o = out.row(int(ty)) + tx0;
            const uint8_t* src = buf.data() + ty;
            for (int b = 0; b < nb; ++b) o[b] = src[size_t(b) * th];
        }
    }
}

}  // namespace

status rle_decode_scaled(const rle& r, mask_span out) {
    if (out.width <= 0 || out.height <= 0) return ok();
    if (status s = rle_validate(r); !s) return s;
    if (r.width <= 0 || r.height <= 0) {
        for (int y = 0; y < out.height; ++y) std::fill(out.row(y), out.row(y) + out.width, uint8_t(0));
        return ok();
    }
    std::vector<int> sx, sy;
    axis_map(r.width, out.width, sx);
    axis_map(r.height, out.height, sy);
    decode_mapped(r, sx, sy, out);
    return ok();
}

status rle_decode_region(const rle& r, const view_rect& region, mask_span out) {
    if (!(region.w > 0) || !(region.h > 0))
        return make_error(errc::invalid_argument, "the view region must have a positive width and height");
    if (out.width <= 0 || out.height <= 0) return ok();
    if (status s = rle_validate(r); !s) return s;
    if (r.width <= 0 || r.height <= 0) {
        for (int y = 0; y < out.height; ++y) std::fill(out.row(y), out.row(y) + out.width, uint8_t(0));
        return ok();
    }
    std::vector<int> sx, sy;
    axis_map_region(r.width, region.x0, region.w, out.width, sx);
    axis_map_region(r.height, region.y0, region.h, out.height, sy);
    decode_mapped(r, sx, sy, out);
    return ok();
}

void mask_resample_nearest(mask_view src, mask_span dst) {
    if (dst.width <= 0 || dst.height <= 0) return;
    if (src.width <= 0 || src.height <= 0 || !src.data) {
        for (int y = 0; y < dst.height; ++y) std::fill(dst.row(y), dst.row(y) + dst.width, uint8_t(0));
        return;
    }
    std::vector<int> sx, sy;
    axis_map(src.width, dst.width, sx);
    axis_map(src.height, dst.height, sy);
    for (int ty = 0; ty < dst.height; ++ty) {
        const uint8_t* s = src.row(sy[size_t(ty)]);
        uint8_t* d = dst.row(ty);
        for (int tx = 0; tx < dst.width; ++tx) d[tx] = s[sx[size_t(tx)]] ? 1 : 0;
    }
}

// ---- overlay --------------------------------------------------------------------------------------

namespace {

bool size_ok(mask_view m, const rgba_span& out) {
    return !m.data || (m.width == out.width && m.height == out.height);
}

inline void put(uint8_t* p, rgb8 c, uint8_t a) {
    p[0] = c.r;
    p[1] = c.g;
    p[2] = c.b;
    p[3] = a;
}

}  // namespace

status overlay_build(mask_view pred, mask_view gt, const overlay_options& opt, rgba_span out) {
    if (!size_ok(pred, out) || !size_ok(gt, out))
        return make_error(errc::size_mismatch, "overlay masks must have the overlay's size (" +
                                                   std::to_string(out.width) + "x" +
                                                   std::to_string(out.height) + ")");
    const float op = std::clamp(opt.opacity, 0.0f, 1.0f);
    const uint8_t alpha = uint8_t(std::lround(op * 255.0f));
    const bool use_pred = pred.data && (opt.diff || opt.pred);
    const bool use_gt = gt.data && (opt.diff || opt.gt);
    const int w = out.width, h = out.height;
    // The colour of each (pred, gt) pair, index p | g << 1, as 4 bytes ready to copy.
    uint8_t table[4][4] = {};
    if (opt.diff) {
        put(table[1], overlay_fp_colour, alpha);
        put(table[2], overlay_fn_colour, alpha);
        put(table[3], overlay_tp_colour, alpha);
    } else {
        put(table[1], overlay_pred_colour, alpha);
        put(table[2], overlay_gt_colour, alpha);
        put(table[3], overlay_both_colour, alpha);
    }
    const bool outline = !opt.diff && opt.gt_outline;
    if (outline) std::memcpy(table[3], table[1], 4);  // the interior of the GT shows the prediction
    uint8_t edge_px[4];
    put(edge_px, overlay_gt_colour, 255);
    for (int y = 0; y < h; ++y) {
        const uint8_t* pr = use_pred ? pred.row(y) : nullptr;
        const uint8_t* gr = use_gt ? gt.row(y) : nullptr;
        uint8_t* o = out.pixel(0, y);
        if (!outline) {
            if (pr && gr) {
                for (int x = 0; x < w; ++x)
                    std::memcpy(o + 4 * x, table[(pr[x] != 0) | ((gr[x] != 0) << 1)], 4);
            } else if (pr) {
                for (int x = 0; x < w; ++x) std::memcpy(o + 4 * x, table[pr[x] != 0], 4);
            } else if (gr) {
                for (int x = 0; x < w; ++x) std::memcpy(o + 4 * x, table[(gr[x] != 0) << 1], 4);
            } else {
                std::memset(o, 0, size_t(w) * 4);
            }
            continue;
        }
        const uint8_t* gu = gr && y > 0 ? gt.row(y - 1) : nullptr;
        const uint8_t* gd = gr && y + 1 < h ? gt.row(y + 1) : nullptr;
        for (int x = 0; x < w; ++x) {
            const bool p = pr && pr[x];
            const bool g = gr && gr[x];
            const bool edge =
                g && (x == 0 || x + 1 == w || !gu || !gd || !gr[x - 1] || !gr[x + 1] || !gu[x] || !gd[x]);
            std::memcpy(o + 4 * x, edge ? edge_px : table[p ? 1 : 0], 4);
        }
    }
    return ok();
}

status overlay_diff_counts(mask_view pred, mask_view gt, diff_counts& out) {
    out = {};
    if (pred.data && gt.data && (pred.width != gt.width || pred.height != gt.height))
        return make_error(errc::size_mismatch, "the prediction and GT masks differ in size");
    const int w = pred.data ? pred.width : gt.width, h = pred.data ? pred.height : gt.height;
    for (int y = 0; y < h; ++y) {
        const uint8_t* pr = pred.data ? pred.row(y) : nullptr;
        const uint8_t* gr = gt.data ? gt.row(y) : nullptr;
        for (int x = 0; x < w; ++x) {
            const bool p = pr && pr[x], g = gr && gr[x];
            out.tp += p && g;
            out.fp += p && !g;
            out.fn += !p && g;
        }
    }
    return ok();
}

// ---- brush ----------------------------------------------------------------------------------------

namespace {

// Squared distance of (x, y) to the segment a-b.
inline double dist2_segment(double x, double y, point a, point b) {
    const double dx = b.x - a.x, dy = b.y - a.y;
    const double l2 = dx * dx + dy * dy;
    double t = 0;
    if (l2 > 0) t = std::clamp(((x - a.x) * dx + (y - a.y) * dy) / l2, 0.0, 1.0);
    const double ex = x - (a.x + t * dx), ey = y - (a.y + t * dy);
    return ex * ex + ey * ey;
}

// Widens [lo, hi] by the row section of a disc.
inline void disc_section(point c, double r, double y, double& lo, double& hi) {
    const double dy = y - c.y;
    if (std::fabs(dy) > r) return;
    const double half = std::sqrt(std::max(0.0, r * r - dy * dy));
    lo = std::min(lo, c.x - half);
    hi = std::max(hi, c.x + half);
}

// Intersects [lo, hi] with {x : lo_v <= k * x + m <= hi_v}.
inline void slab(double k, double m, double lo_v, double hi_v, double& lo, double& hi) {
    if (k == 0) {
        if (m < lo_v || m > hi_v) {
            lo = 1;
            hi = 0;
        }
        return;
    }
    double a = (lo_v - m) / k, b = (hi_v - m) / k;
    if (a > b) std::swap(a, b);
    lo = std::max(lo, a);
    hi = std::min(hi, b);
}

}  // namespace

paint_rect mask_paint_stroke(mask_span m, point a, point b, double radius, uint8_t value) {
    paint_rect pr;
    if (m.width <= 0 || m.height <= 0 || !m.data) return pr;
    if (!std::isfinite(a.x) || !std::isfinite(a.y) || !std::isfinite(b.x) || !std::isfinite(b.y) ||
        !std::isfinite(radius))
        return pr;
    const double r = std::max(radius, 0.5);
    const double r2 = r * r;
    const uint8_t v = value ? 1 : 0;
    const double ylo = std::min(a.y, b.y) - r, yhi = std::max(a.y, b.y) + r;
    const int y0 = std::max(0, int(std::ceil(ylo))), y1 = std::min(m.height - 1, int(std::floor(yhi)));
    const double dx = b.x - a.x, dy = b.y - a.y;
    const double len = std::sqrt(dx * dx + dy * dy);
    int bx1 = m.width, bx2 = -1, by1 = m.height, by2 = -1;
    for (int y = y0; y <= y1; ++y) {
        // The capsule is convex: its row section is one interval, the union of the sections of the two
        // end discs and the band. Computed in double, widened by a pixel, then every pixel is tested
        // exactly with the distance to the segment.
        double lo = 1e300, hi = -1e300;
        disc_section(a, r, double(y), lo, hi);
        disc_section(b, r, double(y), lo, hi);
        if (len > 0) {
            double blo = -1e300, bhi = 1e300;
            // projection along the segment in [0, len]: ((x - ax) dx + (y - ay) dy) / len
            slab(dx / len, ((double(y) - a.y) * dy - a.x * dx) / len, 0.0, len, blo, bhi);
            // perpendicular distance in [-r, r]: ((x - ax) dy - (y - ay) dx) / len
            slab(dy / len, (-(double(y) - a.y) * dx - a.x * dy) / len, -r, r, blo, bhi);
            if (blo <= bhi) {
                lo = std::min(lo, blo);
                hi = std::max(hi, bhi);
            }
        }
        if (lo > hi) continue;
        const int x0 = std::max(0, int(std::floor(lo)) - 1),
                  x1 = std::min(m.width - 1, int(std::ceil(hi)) + 1);
        uint8_t* row = m.row(y);
        for (int x = x0; x <= x1; ++x) {
            if (dist2_segment(double(x), double(y), a, b) > r2) continue;
            pr.changed += (row[x] != 0) != (v != 0);  // any non-zero byte is foreground (mask.h)
            row[x] = v;
            bx1 = std::min(bx1, x);
            bx2 = std::max(bx2, x);
            by1 = std::min(by1, y);
            by2 = std::max(by2, y);
        }
    }
    if (bx2 >= 0) {
        pr.x1 = bx1;
        pr.y1 = by1;
        pr.x2 = bx2;
        pr.y2 = by2;
    }
    return pr;
}

paint_rect mask_paint_disc(mask_span m, point centre, double radius, uint8_t value) {
    return mask_paint_stroke(m, centre, centre, radius, value);
}

paint_rect paint_rect_union(const paint_rect& a, const paint_rect& b) {
    if (a.empty()) {
        paint_rect r = b;
        r.changed += a.changed;
        return r;
    }
    if (b.empty()) {
        paint_rect r = a;
        r.changed += b.changed;
        return r;
    }
    paint_rect r;
    r.x1 = std::min(a.x1, b.x1);
    r.y1 = std::min(a.y1, b.y1);
    r.x2 = std::max(a.x2, b.x2);
    r.y2 = std::max(a.y2, b.y2);
    r.changed = a.changed + b.changed;
    return r;
}

}  // namespace aff
