// sam.h - prompting SAM and SAM 2 exported as ONNX: the prompt encoding, the encoder's input, and the
// decoder's post-processing, as pure functions (the ONNX Runtime backends live in native/ and web/).
//
// ref: docs/reference/sam-onnx.md (facebookresearch/segment-anything export and web demo,
// facebookresearch/sam2, vietanhdev/samexporter).
//
// Frames. Prompts and masks move between ORIGINAL pixels (W x H) and the model's 1024 FRAME:
//  - sam1: the image is resized so its long side is 1024, keeping the aspect ratio:
//          s = 1024 / max(H, W); resized = (int(W * s + 0.5), int(H * s + 0.5)); x' = x * resized_w / W,
//          y' = y * resized_h / H; the encoder pads bottom/right to 1024 x 1024.
//  - sam2: the image is STRETCHED to 1024 x 1024 (aspect ratio not kept): x' = x * 1024 / W,
//          y' = y * 1024 / H.
// Coordinates are passed as pixel coordinates; the graphs add the +0.5 pixel-centre shift themselves.
//
// Labels: 1 positive click, 0 negative click, 2 box top-left, 3 box bottom-right, -1 padding.
//  - sam1 (official decoder export): clicks first, then the box corners; ONE padding point (0, 0, -1)
//    only when there is no box.
//  - sam2 (samexporter decoder): box corners first, then clicks (the reference predictor's order); no
//    padding point (the graph appends it).
//
// Low-resolution logits are 256 x 256 per candidate. Thresholding is at logit 0 (> 0 is foreground).
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "aff/geometry.h"
#include "aff/mask.h"
#include "aff/status.h"

namespace aff {

enum class sam_contract { sam1, sam2 };
const char* sam_contract_name(sam_contract c);  // "sam" | "sam2"

inline constexpr int sam_frame_size = 1024;
inline constexpr int sam_low_res = 256;

struct sam_frame {
    sam_contract contract = sam_contract::sam2;
    extent original;  // W x H of the image
    extent resized;   // the image inside the 1024 frame (sam1: long side 1024; sam2: 1024 x 1024)
};

sam_frame sam_frame_make(sam_contract c, extent original);
point sam_to_frame(const sam_frame& f, point original_px);
point sam_from_frame(const sam_frame& f, point frame_px);

// A prompt in ORIGINAL pixels: clicks with labels 1/0, and an optional box (inclusive corners).
struct sam_prompt_input {
    std::vector<point> points;
    std::vector<int> labels;  // one per point: 1 positive, 0 negative
    std::optional<aff::box> box;
};

enum class sam_padding { when_no_box, never, always };
enum class sam_box_order { after_points, before_points };
struct sam_prompt_options {
    sam_padding padding = sam_padding::when_no_box;
    sam_box_order box_order = sam_box_order::after_points;
};
// The contract's defaults (see the header comment).
sam_prompt_options sam_prompt_defaults(sam_contract c);

// The decoder's point_coords [1, N, 2] (frame pixels) and point_labels [1, N].
struct sam_prompt {
    std::vector<float> coords;  // N * 2
    std::vector<float> labels;  // N
    int count() const { return int(labels.size()); }
};
// invalid_argument when points and labels differ in length or a label is not 0/1.
result<sam_prompt> sam_prompt_encode(const sam_frame& f, const sam_prompt_input& in, const sam_prompt_options& opt);

// Encoder inputs. `rgb` is 8-bit RGB, row-major, 3 bytes per pixel, W x H = f.original.
enum class sam_encoder_input {
    sam1_hwc,     // samexporter SAM encoder `input_image`: float [h, w, 3] in 0..255, resized to long side
                  // 1024 (bilinear); the graph normalises and pads
    sam1_nchw,    // a SAM encoder without preprocessing: float [1, 3, 1024, 1024], mean/std of 0..255 units
                  // (123.675, 116.28, 103.53) / (58.395, 57.12, 57.375), zero-padded bottom/right
    sam2_nchw,    // SAM 2 encoder `image`: float [1, 3, 1024, 1024], stretched, /255 then ImageNet mean
                  // (0.485, 0.456, 0.406) / std (0.229, 0.224, 0.225)
};
struct tensor {
    std::vector<int64_t> shape;
    std::vector<float> data;
};
tensor sam_encoder_tensor(const sam_frame& f, const uint8_t* rgb, sam_encoder_input kind);

// Bilinear resize of an 8-bit RGB image (half-pixel centres, as OpenCV INTER_LINEAR / PyTorch
// align_corners=False), into floats 0..255.
std::vector<float> rgb_resize_bilinear(const uint8_t* rgb, extent from, extent to);

// The candidate to keep: the highest score (first of ties), or `index` when >= 0 (clamped).
int sam_select(const float* scores, int count, int index = -1);

// Low-res logits (256 x 256, row-major) -> a mask of the original size, thresholded at 0.
//  - sam2: bilinear 256 -> (H, W) directly (F.interpolate, align_corners=False), as SAM2ImagePredictor.
//  - sam1: bilinear 256 -> 1024, crop to the resized image, bilinear to (H, W), as postprocess_masks.
mask sam_low_res_to_mask(const sam_frame& f, const float* low_res);
// Full-resolution logits (H x W) -> mask, thresholded at 0.
mask sam_logits_to_mask(const float* logits, int width, int height);

}  // namespace aff
