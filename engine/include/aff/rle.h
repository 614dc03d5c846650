// rle.h - COCO run-length encoding, byte-for-byte compatible with pycocotools (maskApi.c).
//
// Conventions (ref: docs/reference/coco-rle.md):
//  - The mask is flattened COLUMN-MAJOR (y fastest). Runs alternate, starting with ZEROS; the first
//    count may be 0. Odd-indexed counts are foreground. Counts sum to height * width.
//  - `size` in COCO JSON is [height, width].
//  - The compressed string uses the LEB128-like 6-bit alphabet ASCII 48..111 with the delta rule for
//    counts from index 3 on.
//  - All queries (area, bbox, intersection, IoU, merge) run on the counts without decoding.
//
//   aff::rle r = aff::rle_encode(mask.view());
//   std::string s = aff::rle_to_string(r);             // "52203" for a 4x4 centre square
//   auto back = aff::rle_from_string(s, 4, 4);          // validates the counts sum
//   double iou = aff::rle_iou(r, back.value());
//
// Sizes: a valid RLE may describe a mask far larger than memory (1e6 x 1e6 is a few hundred bytes of
// counts). Everything here except decoding works on the counts; callers that decode check the size
// against rle_decode_max_pixels first (rle_check_decodable), and rle_point decodes only a window
// around the foreground.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "aff/mask.h"
#include "aff/status.h"

namespace aff {

struct rle {
    int height = 0, width = 0;
    std::vector<uint32_t> counts;  // column-major runs, zeros first
    extent size() const { return {width, height}; }
    friend bool operator==(const rle&, const rle&) = default;
};

// Encode a row-major mask (any non-zero byte is foreground).
rle rle_encode(mask_view m);
// Encode a column-major buffer of height*width bytes (pycocotools' input layout: Fortran order).
rle rle_encode_colmajor(const uint8_t* data, int height, int width);

// Decode into a row-major mask of the RLE's size (size_mismatch when `out` differs). Writes 0/1.
status rle_decode(const rle& r, mask_span out);
// Decode into a column-major buffer of height*width bytes (0/1).
void rle_decode_colmajor(const rle& r, uint8_t* out);
// Convenience: decode into a new owning mask.
mask rle_to_mask(const rle& r);

// The most pixels a command decodes at once: 2^28 (16384 x 16384), 256 MiB as a mask and about 2 GiB
// more for a distance transform. Larger masks are refused with a clear error, never a crash.
inline constexpr int64_t rle_decode_max_pixels = int64_t(1) << 28;
// ok when a height x width mask can be decoded (height * width <= max_pixels); otherwise an
// `unsupported` error that names the size and the limit (`what` says what was to be decoded).
status rle_check_decodable(int64_t height, int64_t width, const std::string& what,
                           int64_t max_pixels = rle_decode_max_pixels);
// Decodes the window [x0, x0 + out.width) x [y0, y0 + out.height) of `r` into `out` (row-major, 0/1),
// without decoding the rest; window pixels outside the RLE's extent (negative x0, ...) are 0.
// Cost: O(runs + window area).
void rle_decode_window(const rle& r, int x0, int y0, mask_span out);

// How the distance-transform peak treats the image edge.
enum class point_border {
    background,  // default: pixels outside the image count as background (a padded border), so a
                 // mask touching the edge gets its point away from the edge
    image_edge,  // only background pixels inside the image count (mask_point's rule): a left-half
                 // mask gets its point on the edge, x = 0
};
// The representative point of an RLE mask (mask_point's methods and tie rule), computed on the
// mask's tight box grown by one pixel: that ring is background (or outside the image), so the result
// equals the point of the whole mask under `border`. nullopt when the mask is empty; an `unsupported`
// error when that window exceeds max_pixels.
result<std::optional<point>> rle_point(const rle& r, point_method method = point_method::distance_peak,
                                       point_border border = point_border::background,
                                       int64_t max_pixels = rle_decode_max_pixels);

// The compressed counts string (pycocotools rleToString).
std::string rle_to_string(const rle& r);
// Parse a compressed counts string; validates characters and that the counts sum to height*width.
result<rle> rle_from_string(std::string_view counts, int height, int width);
// Parse into an existing buffer (no allocation once `out` has capacity); same checks.
status rle_from_string_into(std::string_view counts, int height, int width, rle& out);
// From uncompressed counts (COCO "counts": [..]); validates non-negative counts and their sum.
result<rle> rle_from_counts(const std::vector<int64_t>& counts, int height, int width);

// Checks the invariants: sizes >= 0, counts sum to height*width.
status rle_validate(const rle& r);

// An all-zero RLE of the given size.
rle rle_empty(int height, int width);

// Foreground pixel count (sum of odd-indexed counts).
uint64_t rle_area(const rle& r);

// pycocotools toBbox: [x, y, w, h]. Quirk reproduced: a foreground run that crosses a column
// boundary makes the y range the full height. All zeros for an empty mask.
struct coco_bbox {
    double x = 0, y = 0, w = 0, h = 0;
};
coco_bbox rle_bbox(const rle& r);
// Tight inclusive box [xmin, ymin, xmax, ymax] (no quirk); false when empty.
bool rle_box(const rle& r, box& b);

// |a AND b| computed on runs; sizes must agree (asserted: check with rle.size() first).
uint64_t rle_intersection_area(const rle& a, const rle& b);
// Intersection and union areas at once.
struct overlap {
    uint64_t intersection = 0, union_ = 0;
};
overlap rle_overlap(const rle& a, const rle& b);
// IoU as pycocotools iou() with iscrowd 0: I/U, 0 when both are empty, -1 when sizes differ.
double rle_iou(const rle& a, const rle& b);

// Union (or intersection) of several RLEs of one size (pycocotools merge). Empty input -> 0x0 RLE.
result<rle> rle_merge(const std::vector<rle>& parts, bool intersect = false);

}  // namespace aff
