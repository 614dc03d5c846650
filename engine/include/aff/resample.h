// resample.h - Pillow's Image.resize() on 8-bit images, pixel for pixel.
//
// The reasoner sees images resized by Pillow twice over: the Affordance-R1 scripts squash every image
// to 840x840 with Image.BILINEAR, and Hugging Face's Qwen2-VL image processor resizes to its
// smart_resize size with Image.BICUBIC. To give the model the same pixels, this is a port (written from
// the algorithm, not the code) of Pillow's resampling: ref: Pillow 9.4 src/libImaging/Resample.c
// (convolution filters) and src/libImaging/Geometry.c (NEAREST, an affine scale); the facts in our words:
// ref: docs/reference/qwen2vl-image-processor.md "Pillow's resampling".
//
//   aff::rgb_image small = aff::rgb_resize_pil(img, {448, 336}, aff::resample_filter::bicubic);
//   std::vector<uint8_t> g = aff::resample_u8(grey.data(), w, h, 1, {w / 2, h / 2},
//                                             aff::resample_filter::box);   // 1..4 channels
//   aff::result<aff::resample_filter> f = aff::resample_filter_from_pil(3);  // config "resample": 3
//
// Conventions (what makes it pixel-exact):
//  - Convolution filters (BOX, BILINEAR, HAMMING, BICUBIC, LANCZOS) are separable: a horizontal pass
//    (only when the width changes) into an 8-bit intermediate, then a vertical pass (only when the
//    height changes). Output pixel i of an axis is centred on (i + 0.5) * in/out in input pixels.
//  - Antialiasing: when shrinking, the filter's support is multiplied by the reduction factor in/out
//    (and its argument divided by it); when enlarging the support stays as defined.
//  - Per output pixel, the weights are normalised to sum 1 in double, then turned into int32 fixed
//    point with 22 fractional bits (PRECISION_BITS = 32 - 8 - 2), rounded half away from zero; the
//    accumulator starts at 2^21 (so the final shift rounds), and the result is shifted right by 22
//    and clamped to 0..255 (clip8).
//  - NEAREST is Pillow's affine scale: source x = int(x0 + k * in/out) with x0 = 0.5 * in/out and the
//    position accumulated by repeated addition, as Pillow does.
//  - Same size: a copy (Pillow returns a copy). Empty input or target: an empty result.
//  - BILINEAR and BICUBIC use + - * / only and are bit-identical on every IEEE-754 host (the file is
//    compiled without floating-point contraction); HAMMING and LANCZOS call sin/cos, whose last bit
//    could differ between C libraries and move a weight by one unit in 2^22 (glibc and emscripten
//    3.1.6's libm both match Pillow on the test digests).
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

#include "aff/geometry.h"
#include "aff/image.h"
#include "aff/status.h"

namespace aff {

// Pillow's numbering (PIL.Image.Resampling), as preprocessor_config.json's "resample" stores it.
enum class resample_filter : int {
    nearest = 0,
    lanczos = 1,
    bilinear = 2,
    bicubic = 3,
    box = 4,
    hamming = 5
};

// "nearest", "lanczos", "bilinear", "bicubic", "box", "hamming".
const char* resample_filter_name(resample_filter f);
// 0..5 as above; anything else: invalid_argument naming the valid values.
result<resample_filter> resample_filter_from_pil(int value);
// The names above (case-sensitive, also "antialias" for lanczos as old Pillow spelled it).
result<resample_filter> resample_filter_from_name(std::string_view name);

// Interleaved 8-bit pixels, `channels` 1..4 per pixel, resized to `to`; width*height*channels bytes
// out, empty when the input or target is empty or `channels` is out of range.
std::vector<uint8_t> resample_u8(const uint8_t* pixels, int width, int height, int channels, extent to,
                                 resample_filter filter);

// The same on an rgb_image (empty when img.pixels does not hold width*height*3 bytes).
rgb_image rgb_resize_pil(const rgb_image& img, extent to, resample_filter filter);

}  // namespace aff
