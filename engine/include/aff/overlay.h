// overlay.h - what the review UI draws over an image, computed without decoding masks at full
// resolution: COCO RLE decoded straight to display size, the RGBA overlay of prediction / GT / their
// difference, and the brush / eraser that edits a full-size mask.
//
//   aff::mask pred(dw, dh), gt(dw, dh);                      // display size, e.g. 1500x1000 for 6000x4000
//   aff::rle_decode_scaled(pred_rle, pred.span());            // nearest: the source pixel under each centre
//   aff::rle_decode_scaled(gt_rle, gt.span());
//   std::vector<uint8_t> rgba(size_t(dw) * dh * 4);
//   aff::overlay_build(pred.view(), gt.view(), {}, aff::rgba_span(rgba.data(), dw, dh));
//   aff::paint_rect r = aff::mask_paint_stroke(full.span(), {10, 10}, {40, 12}, 4.0, 1);  // brush
//
// Conventions:
//  - Pixel coordinates as in geometry.h: pixel (x, y) has its centre at (x, y) in SOURCE pixel units for
//    the brush; boxes and paint_rect are inclusive.
//  - Nearest sampling (decode and resample): target pixel (tx, ty) of a W'xH' target shows the source
//    pixel under its centre: sx = floor((tx + 0.5) * W / W'), sy = floor((ty + 0.5) * H / H'), computed
//    in exact integer arithmetic as ((2 tx + 1) W) div (2 W'). For a region (x0, y0, w, h) of the source:
//    sx = floor(x0 + (tx + 0.5) * w / W'), in double; a source pixel outside the image reads 0.
//  - RGBA is 8 bits a channel, straight (not premultiplied) alpha, row-major, `stride` bytes a row.
//  - Colours are the Okabe-Ito palette (ref: Okabe & Ito 2008, "Color Universal Design"), chosen to stay
//    distinct under protanopia, deuteranopia and tritanopia:
//      prediction      sky blue        #56B4E9
//      ground truth    orange          #E69F00
//      both (layers)   blue            #0072B2   (pred and GT layers on, a pixel in both, GT filled)
//      true positive   bluish green    #009E73   (diff: prediction and GT)
//      false positive  vermillion      #D55E00   (diff: prediction only)
//      false negative  reddish purple  #CC79A7   (diff: GT only)
#pragma once

#include <cstddef>
#include <cstdint>

#include "aff/geometry.h"
#include "aff/image.h"
#include "aff/mask.h"
#include "aff/rle.h"
#include "aff/status.h"

namespace aff {

inline constexpr rgb8 overlay_pred_colour{0x56, 0xB4, 0xE9};
inline constexpr rgb8 overlay_gt_colour{0xE6, 0x9F, 0x00};
inline constexpr rgb8 overlay_both_colour{0x00, 0x72, 0xB2};
inline constexpr rgb8 overlay_tp_colour{0x00, 0x9E, 0x73};
inline constexpr rgb8 overlay_fp_colour{0xD5, 0x5E, 0x00};
inline constexpr rgb8 overlay_fn_colour{0xCC, 0x79, 0xA7};

// ---- decoding to display size ---------------------------------------------------------------------

// Decodes `r` into `out` (any size) with nearest sampling, walking the runs once: O(runs + W'*H'),
// memory O(W' + H'). Writes 0/1. An empty target is a no-op; a 0-area source writes zeros.
status rle_decode_scaled(const rle& r, mask_span out);

// The region [x0, x0 + w) x [y0, y0 + h) of the source (pixel edges, may extend past the image: the
// outside reads 0), scaled to `out`: the zoomed / panned view. invalid_argument when w or h <= 0.
struct view_rect {
    double x0 = 0, y0 = 0, w = 0, h = 0;
};
status rle_decode_region(const rle& r, const view_rect& region, mask_span out);

// A mask resampled with the same nearest rule (e.g. the mask being brushed, shown at display size).
void mask_resample_nearest(mask_view src, mask_span dst);

// ---- the RGBA overlay -----------------------------------------------------------------------------

struct overlay_options {
    bool pred = true;         // show the prediction layer
    bool gt = true;           // show the GT layer
    bool diff = false;        // show TP / FP / FN instead of the two layers (pred / gt toggles ignored)
    bool gt_outline = false;  // GT as its boundary only (a GT pixel with a 4-neighbour outside the GT
                              // or the image); outline pixels are opaque and drawn over the prediction
    float opacity = 0.5f;     // alpha of filled pixels, 0..1 (clamped); alpha = round(opacity * 255)
};

struct rgba_span {
    uint8_t* data = nullptr;
    int width = 0, height = 0;
    std::ptrdiff_t stride = 0;  // bytes between rows (>= 4 * width)
    rgba_span() = default;
    rgba_span(uint8_t* d, int w, int h, std::ptrdiff_t s = -1)
        : data(d), width(w), height(h), stride(s < 0 ? 4 * w : s) {}
    uint8_t* pixel(int x, int y) const { return data + y * stride + 4 * x; }
};

// Fills `out` (every pixel: transparent 0,0,0,0 where nothing is drawn). `pred` / `gt` must have out's
// size, or be empty (data == nullptr: no such layer, e.g. a sample without a prediction);
// size_mismatch otherwise. Filled pixels:
//   diff:       TP / FP / FN colours;
//   otherwise:  prediction only -> pred colour; GT only -> GT colour; both -> both colour (layers on);
//               with gt_outline, GT boundary pixels -> GT colour at alpha 255, over anything.
status overlay_build(mask_view pred, mask_view gt, const overlay_options& opt, rgba_span out);

// Pixel counts of the difference (for the UI's legend): TP, FP, FN at the masks' resolution.
struct diff_counts {
    int64_t tp = 0, fp = 0, fn = 0;
};
status overlay_diff_counts(mask_view pred, mask_view gt, diff_counts& out);

// ---- brush and eraser on a full-size mask ---------------------------------------------------------

// The pixels a paint call covered, inclusive; empty when nothing of the stroke lay inside the image.
// `changed` counts the pixels whose value actually changed (0 when painting over the same value).
struct paint_rect {
    int x1 = 0, y1 = 0, x2 = -1, y2 = -1;
    int64_t changed = 0;
    bool empty() const { return x2 < x1 || y2 < y1; }
};

// Sets to `value` (0 eraser, 1 brush) every pixel (x, y) within `radius` of `centre`:
// (x - cx)^2 + (y - cy)^2 <= radius^2, clipped to the mask. A radius below 0.5 is taken as 0.5 (a
// click always paints the pixel under it).
paint_rect mask_paint_disc(mask_span m, point centre, double radius, uint8_t value);
// The same for every pixel within `radius` of the segment a-b (a capsule: the discs at both ends and
// the band between), so that consecutive pointer positions paint a gap-free stroke.
paint_rect mask_paint_stroke(mask_span m, point a, point b, double radius, uint8_t value);
// The union of two rectangles (changed counts add up).
paint_rect paint_rect_union(const paint_rect& a, const paint_rect& b);

}  // namespace aff
