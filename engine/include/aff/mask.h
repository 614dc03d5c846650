// mask.h - binary masks: a read-only view, a mutable view, and an owning mask.
//
// Conventions:
//  - Row-major, one byte per pixel, `stride` bytes between rows (>= width). Any non-zero byte is
//    foreground. Functions that write masks write 0 or 1.
//  - Coordinates as in geometry.h (top-left origin, integer pixel addresses, inclusive boxes).
//  - Functions take views; `mask` owns its pixels and hands out views.
//  - COCO RLE (rle.h) is column-major; conversions live in rle.h.
//
//   aff::mask m(640, 480);                 // all zero
//   m.span().set(10, 20, 1);
//   aff::box b; bool any = aff::mask_bbox(m.view(), b);
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "aff/geometry.h"

namespace aff {

struct mask_view {
    const uint8_t* data = nullptr;
    int width = 0, height = 0;
    std::ptrdiff_t stride = 0;  // bytes between rows
    mask_view() = default;
    mask_view(const uint8_t* d, int w, int h, std::ptrdiff_t s = -1)
        : data(d), width(w), height(h), stride(s < 0 ? w : s) {}
    const uint8_t* row(int y) const { return data + y * stride; }
    bool at(int x, int y) const { return row(y)[x] != 0; }
    extent size() const { return {width, height}; }
};

struct mask_span {
    uint8_t* data = nullptr;
    int width = 0, height = 0;
    std::ptrdiff_t stride = 0;
    mask_span() = default;
    mask_span(uint8_t* d, int w, int h, std::ptrdiff_t s = -1)
        : data(d), width(w), height(h), stride(s < 0 ? w : s) {}
    uint8_t* row(int y) const { return data + y * stride; }
    void set(int x, int y, uint8_t v) const { row(y)[x] = v; }
    bool at(int x, int y) const { return row(y)[x] != 0; }
    operator mask_view() const { return {data, width, height, stride}; }  // NOLINT
    extent size() const { return {width, height}; }
};

class mask {
public:
    mask() = default;
    mask(int width, int height, uint8_t fill = 0)
        : width_(width), height_(height), pixels_(size_t(width) * size_t(height), fill) {}
    int width() const { return width_; }
    int height() const { return height_; }
    extent size() const { return {width_, height_}; }
    uint8_t* data() { return pixels_.data(); }
    const uint8_t* data() const { return pixels_.data(); }
    mask_view view() const { return {pixels_.data(), width_, height_, width_}; }
    mask_span span() { return {pixels_.data(), width_, height_, width_}; }
    operator mask_view() const { return view(); }  // NOLINT

private:
    int width_ = 0, height_ = 0;
    std::vector<uint8_t> pixels_;
};

// Number of foreground pixels.
int64_t mask_area(mask_view m);

// Tight inclusive bounding box of the foreground; false (and b untouched) when the mask is empty.
bool mask_bbox(mask_view m, box& b);

enum class point_method {
    distance_peak,  // default: the pixel farthest from the background (largest inscribed circle)
    centroid,       // the mean of foreground coordinates, rounded half up; may lie outside the mask
};

// A representative point of the foreground; false when the mask is empty.
// distance_peak: exact Euclidean distance transform (squared distances, Felzenszwalb-Huttenlocher),
// distance to the nearest BACKGROUND pixel inside the image; pixels outside the image do not count
// as background (as OpenCV's distanceTransform treats the border). Ties go to the first pixel in
// row-major order (as np.argmax / cv::minMaxLoc). ref: affordance-r1.md section 3 (Seg-Zero recipe).
bool mask_point(mask_view m, point& p, point_method method = point_method::distance_peak);

// dst |= src, pixel by pixel (sizes must agree: size_mismatch otherwise).
status mask_union_into(mask_span dst, mask_view src);

// Squared Euclidean distance of each foreground pixel to the nearest background pixel (0 on
// background); row-major, width*height entries. Exposed for tests and the point function.
std::vector<double> mask_distance_sq(mask_view m);

}  // namespace aff
