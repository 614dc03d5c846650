// image.h - decoding and encoding the image files masks travel in (PNG, and anything stb_image reads).
//
// Pure functions on bytes in memory (the engine never opens files). Masks decode to 0/1 with any
// non-zero grey level as foreground (multi-channel files are converted to grey first, alpha ignored);
// heat maps keep their 0..255 grey levels (16-bit files are scaled to 0..255).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "aff/heatmap.h"
#include "aff/mask.h"
#include "aff/status.h"

namespace aff {

// One 8-bit RGB colour (overlays, the judge's rendering).
struct rgb8 {
    uint8_t r = 0, g = 0, b = 0;
    friend bool operator==(const rgb8&, const rgb8&) = default;
};

// An 8-bit RGB image, row-major, 3 bytes per pixel.
struct rgb_image {
    int width = 0, height = 0;
    std::vector<uint8_t> pixels;
};

// Width and height of an encoded image without decoding its pixels.
result<extent> image_probe(const uint8_t* bytes, size_t size);

result<mask> image_decode_mask(const uint8_t* bytes, size_t size);
// Any format stb_image reads (PNG, JPEG, BMP, ...), converted to RGB; `max_pixels` > 0 refuses larger
// images (invalid_argument) before decoding them.
result<rgb_image> image_decode_rgb(const uint8_t* bytes, size_t size, int64_t max_pixels = 0);
result<heatmap> image_decode_heatmap(const uint8_t* bytes, size_t size);

// 8-bit grey PNG, foreground 255.
std::vector<uint8_t> png_encode_mask(mask_view m);
// 8-bit RGB (3 bytes/pixel, row-major) PNG.
std::vector<uint8_t> png_encode_rgb(const uint8_t* rgb, int width, int height);

}  // namespace aff
