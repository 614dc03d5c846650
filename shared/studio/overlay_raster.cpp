// overlay_raster.cpp - see overlay_raster.h.
#include "studio/overlay_raster.h"

#include <algorithm>
#include <cmath>

namespace aff::studio {

extent display_size(extent original, int max_side) {
    int w = std::max(1, original.width), h = std::max(1, original.height);
    int long_side = std::max(w, h);
    if (max_side <= 0 || long_side <= max_side) return {w, h};
    double s = double(max_side) / double(long_side);
    return {std::max(1, std::min(max_side, int(w * s + 0.5))), std::max(1, std::min(max_side, int(h * s + 0.5)))};
}

display_grid display_grid_make(extent original, int max_side) {
    display_grid g;
    g.original = original;
    extent d = display_size(original, max_side);
    g.tw = d.width;
    g.th = d.height;
    const int W = std::max(0, original.width), H = std::max(0, original.height);
    g.src_x.resize(size_t(g.tw));
    g.src_y.resize(size_t(g.th));
    // ref: aff/overlay.h nearest rule, in exact integers.
    for (int tx = 0; tx < g.tw; ++tx)
        g.src_x[size_t(tx)] = std::min(W - 1, int((int64_t(2 * tx + 1) * W) / (2 * int64_t(g.tw))));
    for (int ty = 0; ty < g.th; ++ty)
        g.src_y[size_t(ty)] = std::min(H - 1, int((int64_t(2 * ty + 1) * H) / (2 * int64_t(g.th))));
    g.col_tx.assign(size_t(W), -1);
    for (int tx = 0; tx < g.tw; ++tx)
        if (g.src_x[size_t(tx)] >= 0) g.col_tx[size_t(g.src_x[size_t(tx)])] = tx;
    g.row_first.assign(size_t(H) + 1, g.th);
    int ty = 0;
    for (int y = 0; y <= H; ++y) {
        while (ty < g.th && g.src_y[size_t(ty)] < y) ++ty;
        g.row_first[size_t(y)] = ty;
    }
    return g;
}

bool raster_rle(const display_grid& g, const rle& r, uint8_t bit, uint8_t* labels) {
    if (r.width != g.original.width || r.height != g.original.height) return false;
    const int64_t H = r.height;
    if (H == 0 || r.width == 0) return true;
    int64_t pos = 0;
    for (size_t i = 0; i < r.counts.size(); ++i) {
        const int64_t n = r.counts[i];
        if ((i & 1) && n > 0) {
            int64_t end = pos + n;
            for (int64_t c = pos / H; c * H < end && c < r.width; ++c) {
                const int tx = g.col_tx[size_t(c)];
                if (tx < 0) continue;
                const int64_t y0 = std::max(pos, c * H) - c * H;
                const int64_t y1 = std::min(end, (c + 1) * H) - c * H;
                const int t0 = g.row_first[size_t(y0)], t1 = g.row_first[size_t(y1)];
                uint8_t* p = labels + size_t(t0) * size_t(g.tw) + size_t(tx);
                for (int ty = t0; ty < t1; ++ty, p += g.tw) *p |= bit;
            }
        }
        pos += n;
    }
    return true;
}

bool raster_mask(const display_grid& g, mask_view m, uint8_t bit, uint8_t* labels) {
    if (m.width != g.original.width || m.height != g.original.height) return false;
    for (int ty = 0; ty < g.th; ++ty) {
        const uint8_t* row = m.row(g.src_y[size_t(ty)]);
        uint8_t* out = labels + size_t(ty) * size_t(g.tw);
        for (int tx = 0; tx < g.tw; ++tx)
            if (row[g.src_x[size_t(tx)]]) out[tx] |= bit;
    }
    return true;
}

static inline void put(uint8_t* p, rgba8 c) {
    p[0] = c.r;
    p[1] = c.g;
    p[2] = c.b;
    p[3] = c.a;
}

void overlay_colorize(const uint8_t* labels, size_t count, overlay_modes m, uint8_t* rgba) {
    const rgba8 none{0, 0, 0, 0};
    for (size_t i = 0; i < count; ++i) {
        const uint8_t l = labels[i];
        uint8_t* p = rgba + 4 * i;
        if (l & label_edit) {
            put(p, colour_edit);
            continue;
        }
        const bool pr = (l & label_pred) != 0, gt = (l & label_gt) != 0;
        if (m.diff) {
            put(p, pr && gt ? colour_tp : pr ? colour_fp : gt ? colour_fn : none);
        } else {
            const bool sp = pr && m.pred, sg = gt && m.gt;
            put(p, sp && sg ? colour_both : sp ? colour_pred : sg ? colour_gt : none);
        }
    }
}

}  // namespace aff::studio
