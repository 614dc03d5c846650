// image.h - decoding and encoding the image files masks travel in (PNG, and anything stb_image reads).
//
// Pure functions on bytes in memory (the engine never opens files). Heat maps keep their 0..255 grey
// levels (16-bit files are scaled to 0..255).
//
// Mask images: ONE rule for every command that reads a mask file (import, mask, validate, eval...):
//
//   aff::mask_read_info how;
//   aff::result<aff::mask> m = aff::image_decode_mask(bytes, n, {}, &how);   // the default rule
//   if (how.lossy) note(aff::mask_read_rule_text(how));  // "JPEG (lossy): foreground is grey >= 128"
//   aff::image_decode_mask(bytes, n, {.threshold = 200});  // grey >= 200, whatever the format
//   aff::image_decode_mask(bytes, n, {.labels = {3}});     // a label image: value 3 only
//
//  - The format is told by the bytes (signatures), never by the file name.
//  - Default (threshold 0): a LOSSLESS format (PNG, BMP, GIF, TGA, PNM, ...) is a label image, and any
//    non-zero value is foreground (> 0: 1, 255 and instance ids alike). A LOSSY format (JPEG) puts
//    compression noise around every edge, so its foreground is grey >= 128 (lossy_mask_threshold);
//    InstructPart's JPEG masks are read this way.
//  - threshold T in 1..255: foreground is grey >= T for every format (16-bit files: value >= 257 T,
//    the same level on the 16-bit scale).
//  - labels {V, ...}: foreground is a pixel whose value is one of them (0..255, or 0..65535 for 16-bit
//    files), for label maps holding several parts (1 = grasp, 2 = contain, ...). Needs a single-valued
//    pixel: grey, or colour with R = G = B; refused (invalid_argument) on lossy files, where noise
//    changes values, and on colour (palette) files, whose indices stb_image does not keep.
//  - Colour files are converted to grey first (stb_image: (77 R + 150 G + 29 B) >> 8), alpha ignored.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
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

// The container of an encoded image, from its first bytes.
enum class image_format { unknown, png, jpeg, bmp, gif, other };
image_format image_sniff(const uint8_t* bytes, size_t size);
const char* image_format_name(image_format f);  // "PNG", "JPEG", "BMP", "GIF", "image"
inline bool image_format_lossy(image_format f) {
    return f == image_format::jpeg;
}

// The midpoint of background 0 and foreground 255: JPEG noise stays far from it on both sides.
inline constexpr int lossy_mask_threshold = 128;

// How mask pixels become foreground (the manual above). Defaults: by format.
struct mask_read_rule {
    int threshold = 0;        // 0: by format (> 0 lossless, >= 128 lossy); 1..255: grey >= threshold
    std::vector<int> labels;  // non-empty: value in this list (threshold ignored)
    // Larger images (by their header) are refused (invalid_argument) before any pixel is decoded.
    int64_t max_pixels = int64_t(1) << 31;
};

// What a decode did, for the user's report.
struct mask_read_info {
    image_format format = image_format::unknown;
    bool lossy = false;
    bool sixteen_bit = false;
    int channels = 0;   // in the file
    int threshold = 0;  // the grey level applied (1 for "> 0"); 0 when labels were used
    std::vector<int> labels;
};
// "JPEG (lossy): foreground is grey >= 128", "PNG: foreground is any non-zero value (> 0)",
// "PNG: foreground is value 3".
std::string mask_read_rule_text(const mask_read_info& info);

// A mask image -> 0/1 under `rule` (the manual above); `info`, when given, says what was applied.
// Errors: parse_error (not an image, truncated), invalid_argument (a rule this file cannot take: a
// threshold outside 0..255, labels on a lossy or colour file; more pixels than rule.max_pixels).
result<mask> image_decode_mask(const uint8_t* bytes, size_t size, const mask_read_rule& rule = {},
                               mask_read_info* info = nullptr);
// Any format stb_image reads (PNG, JPEG, BMP, ...), converted to RGB; `max_pixels` > 0 refuses larger
// images (invalid_argument) before decoding them.
result<rgb_image> image_decode_rgb(const uint8_t* bytes, size_t size, int64_t max_pixels = 0);
result<heatmap> image_decode_heatmap(const uint8_t* bytes, size_t size);

// 8-bit grey PNG, foreground 255.
std::vector<uint8_t> png_encode_mask(mask_view m);
// 8-bit RGB (3 bytes/pixel, row-major) PNG.
std::vector<uint8_t> png_encode_rgb(const uint8_t* rgb, int width, int height);

}  // namespace aff
