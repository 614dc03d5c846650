// image_processor.h - Qwen2.5-VL's image processor (Hugging Face's Qwen2VLImageProcessor, the slow
// numpy/PIL one): an RGB image in, `pixel_values` [patches, 1176] and `image_grid_thw` out, the same
// floats transformers computes.
//
//   std::string file = "DIR/preprocessor_config.json";
//   aff::result<aff::qwen_image_config> cfg = aff::qwen_image_config_parse(text_of(file), file);
//   if (!cfg) { puts(aff::error_string(cfg.error()).c_str()); }       // names the file and the field
//   aff::result<aff::qwen_pixel_values> pv = aff::qwen_image_preprocess(rgb, *cfg);
//   // pv->data: pv->rows x pv->cols float32, row-major; pv->grid_t/grid_h/grid_w = image_grid_thw;
//   // pv->tokens() = the number of <|image_pad|> tokens the prompt needs (rows / merge_size^2);
//   // pv->resized = the size the image was resized to (the space the model's coordinates refer to).
//
// The steps (ref: transformers src/transformers/models/qwen2_vl/image_processing_qwen2_vl.py,
// Qwen2VLImageProcessor._preprocess, and image_transforms.py resize / rescale / normalize; the
// reference transcription is tests/native/qwen_processor_ref.py; the facts in our words:
// ref: docs/reference/qwen2vl-image-processor.md "The processor"):
//  1. size: qwen_smart_resize(height, width) with factor = patch_size * merge_size (28).
//  2. resize (do_resize): Pillow's Image.resize to that size with the configured filter (BICUBIC, 3,
//     by default; resample.h), skipped when the size is unchanged (Pillow returns a copy).
//  3. rescale (do_rescale): double(x) * rescale_factor, then rounded to float32 (numpy upcasts to
//     float64 first, then casts down).
//  4. normalise (do_normalize): (x - mean_c) / std_c in float32, mean and std rounded to float32 first.
//     Steps 3 and 4 depend only on (channel, byte): they are one 3 x 256 table.
//  5. flatten: the single image is repeated to temporal_patch_size frames; rows are ordered
//     (t, h-block, w-block, h-in-block, w-in-block), so every merge_size^2 consecutive rows form one
//     merge group; columns are ordered (channel, frame, py, px): 3 * 2 * 14 * 14 = 1176, the layout of
//     the patch-embedding Conv3d weight [embed, 3, 2, 14, 14]. grid = (1, H'/14, W'/14).
//
// Config (preprocessor_config.json): every field is optional and defaults to the class defaults of
// Qwen2VLImageProcessor (min_pixels 56*56, max_pixels 28*28*1280, patch 14, temporal 2, merge 2, CLIP
// mean/std, rescale 1/255, resample 3, all do_* true). Pixel limits: top-level "min_pixels" /
// "max_pixels" win; otherwise "size": {"shortest_edge", "longest_edge"} (newer files) or
// {"min_pixels", "max_pixels"} (files saved by older transformers). Unknown fields are ignored.
// Errors: parse_error (bad JSON: line and column), wrong_type / invalid_argument naming the file and
// the field (e.g. "preprocessor_config.json: field 'image_std[1]': must not be 0").
//
// Inputs are already RGB (do_convert_rgb is recorded, not applied: decode with image_decode_rgb). Pixel
// parity assumes the same decoded pixels: PNG decodes identically everywhere, JPEG decoders differ
// (stb_image vs libjpeg). Grey, palette and alpha images: image_decode_rgb expands grey and drops alpha,
// as transformers' convert_to_rgb (PIL's convert("RGB")) does.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "aff/geometry.h"
#include "aff/image.h"
#include "aff/resample.h"
#include "aff/status.h"

namespace aff {

// ref: transformers image_utils.py OPENAI_CLIP_MEAN / OPENAI_CLIP_STD (the CLIP normalisation).
inline constexpr std::array<double, 3> k_clip_mean{0.48145466, 0.4578275, 0.40821073};
inline constexpr std::array<double, 3> k_clip_std{0.26862954, 0.26130258, 0.27577711};

struct qwen_image_config {
    // ref: Qwen2VLImageProcessor.__init__ defaults.
    bool do_resize = true;
    bool do_rescale = true;
    bool do_normalize = true;
    bool do_convert_rgb = true;
    resample_filter resample = resample_filter::bicubic;
    double rescale_factor = 1.0 / 255.0;
    std::array<double, 3> image_mean = k_clip_mean;
    std::array<double, 3> image_std = k_clip_std;
    int64_t min_pixels = 56 * 56;
    int64_t max_pixels = 28 * 28 * 1280;
    int patch_size = 14;
    int temporal_patch_size = 2;
    int merge_size = 2;
    std::string processor_type;  // "image_processor_type" as written ("" when absent), for messages
    int factor() const { return patch_size * merge_size; }
};

// Parses preprocessor_config.json text; `file` names it in errors. Checks: positive sizes, 0 <
// min_pixels <= max_pixels, three (or one) finite means and non-zero stds, resample 0..5.
result<qwen_image_config> qwen_image_config_parse(std::string_view json, const std::string& file);

// transformers' smart_resize(height, width, factor, min_pixels, max_pixels):
//   h' = round(h / factor) * factor, w' likewise (Python round: half to even, so h = 70 gives 56);
//   if h' * w' > max_pixels: beta = sqrt(h * w / max_pixels), h' = floor(h / beta / factor) * factor ...;
//   elif h' * w' < min_pixels: beta = sqrt(min_pixels / (h * w)), h' = ceil(h * beta / factor) * factor ...
// Errors (invalid_argument): h or w < factor, max(h, w) / min(h, w) > 200, bad factor or limits.
// (geometry.h's smart_resize is qwen_vl_utils' variant: it clamps to >= factor instead of failing.)
result<extent> qwen_smart_resize(int height, int width, int factor, int64_t min_pixels, int64_t max_pixels);
result<extent> qwen_smart_resize(int height, int width, const qwen_image_config& cfg);

struct qwen_pixel_values {
    std::vector<float> data;                 // rows x cols, row-major
    int64_t rows = 0;                        // grid_t * grid_h * grid_w
    int64_t cols = 0;                        // 3 * temporal_patch_size * patch_size^2 (1176)
    int grid_t = 0, grid_h = 0, grid_w = 0;  // image_grid_thw, in patches
    int merge_size = 2;
    extent original;  // the input size
    extent resized;   // the size after smart_resize (== original when do_resize is false)
    // LLM tokens for this image: grid_t * grid_h * grid_w / merge_size^2.
    int64_t tokens() const { return rows / (int64_t(merge_size) * merge_size); }
};

// Steps 3-4 as a table: value[c * 256 + byte] (float32).
std::vector<float> qwen_image_value_table(const qwen_image_config& cfg);

// The whole pipeline. Errors (invalid_argument): an empty or inconsistent image, smart_resize's
// errors, and with do_resize false a size that is not a multiple of patch_size * merge_size.
result<qwen_pixel_values> qwen_image_preprocess(const rgb_image& img, const qwen_image_config& cfg = {});

}  // namespace aff
