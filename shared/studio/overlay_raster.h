// overlay_raster.h - what the studio draws over the image, computed at the DISPLAY texture size: masks
// rasterised straight from COCO RLE runs (no full-size decode), the TP/FP/FN difference view, and the
// edit mask shown at display size. Private to shared/studio. It follows aff/overlay.h (the engine's
// overlay: same sampling rule, same colours) but rasterises every layer into ONE 4-byte-a-pixel buffer
// (labels in its tail, colourised in place) instead of a mask per layer plus the RGBA image: the peak
// for a 4096 x 2731 display is 45 MB instead of 67 MB. The brush is the engine's (aff::mask_paint_*).
//
// Frames. ORIGINAL pixels are the image's own (W x H, top-left origin, pixel (x, y) covers
// [x, x+1) x [y, y+1)). The DISPLAY grid is tw x th (at most max_texture_side on its long side, never
// larger than the image). Display pixel (tx, ty) samples original pixel
//     x = floor((tx + 0.5) * W / tw) = ((2 tx + 1) W) div (2 tw),  y likewise       (aff/overlay.h's rule)
// so every display pixel shows exactly one original pixel and the sampling is monotonic.
//
// Labels. A display buffer holds one byte per display pixel, row-major; each mask ORs its bit in
// (label_pred, label_gt, label_edit). overlay_colorize() turns labels into RGBA8 (alpha 0 outside).
//
//   aff::studio::display_grid g = aff::studio::display_grid_make({6000, 4000}, 4096);  // 4096 x 2731
//   std::vector<uint8_t> labels(g.pixels());
//   aff::studio::raster_rle(g, pred, label_pred, labels.data());   // O(runs + painted pixels)
#pragma once

#include <cstdint>
#include <vector>

#include "aff/geometry.h"
#include "aff/mask.h"
#include "aff/overlay.h"
#include "aff/rle.h"

namespace aff::studio {

inline constexpr uint8_t label_pred = 1, label_gt = 2, label_edit = 4;

struct display_grid {
    extent original;     // W x H
    int tw = 0, th = 0;  // display size
    std::vector<int> src_x;      // tw entries: the original column each display column samples
    std::vector<int> src_y;      // th entries
    std::vector<int> col_tx;     // W entries: the display column sampling original column x, or -1
    std::vector<int> row_first;  // H + 1 entries: first display row whose src_y >= y
    size_t pixels() const { return size_t(tw) * size_t(th); }
};
// The display size for an image: scale s = min(1, max_side / max(W, H)), tw = max(1, int(W * s + 0.5)).
extent display_size(extent original, int max_side);
display_grid display_grid_make(extent original, int max_side);

// ORs `bit` into labels[ty * tw + tx] for every display pixel whose sampled original pixel is
// foreground in `r` (r must have the grid's original size; returns false and paints nothing otherwise).
bool raster_rle(const display_grid& g, const rle& r, uint8_t bit, uint8_t* labels);
// The same from a row-major mask of the original size.
bool raster_mask(const display_grid& g, mask_view m, uint8_t bit, uint8_t* labels);

// Colours: the engine's Okabe-Ito palette (aff/overlay.h), plus yellow for the mask being edited.
struct rgba8 {
    uint8_t r = 0, g = 0, b = 0, a = 0;
};
inline constexpr rgba8 rgba_of(rgb8 c) { return {c.r, c.g, c.b, 255}; }
inline constexpr rgba8 colour_pred = rgba_of(overlay_pred_colour);  // sky blue
inline constexpr rgba8 colour_gt = rgba_of(overlay_gt_colour);      // orange
inline constexpr rgba8 colour_both = rgba_of(overlay_both_colour);  // blue: both layers on a pixel
inline constexpr rgba8 colour_tp = rgba_of(overlay_tp_colour);      // bluish green: prediction and GT
inline constexpr rgba8 colour_fp = rgba_of(overlay_fp_colour);      // vermillion: prediction only
inline constexpr rgba8 colour_fn = rgba_of(overlay_fn_colour);      // reddish purple: GT only
inline constexpr rgba8 colour_edit{240, 228, 66, 255};               // yellow (Okabe-Ito): the edit mask

struct overlay_modes {
    bool pred = true, gt = false, diff = false;  // diff replaces pred/gt colours by TP/FP/FN
};
// RGBA8 (4 bytes per label) from labels; the edit bit is drawn on top of everything. `labels` may alias
// `rgba + 3 * count` (one buffer of 4 * count bytes: label i is read before pixel i is written).
void overlay_colorize(const uint8_t* labels, size_t count, overlay_modes m, uint8_t* rgba);

}  // namespace aff::studio
