// segmenter.h - the interface segmentation backends implement (ONNX Runtime SAM/SAM 2 and GrabCut in
// native/, ONNX Runtime Web in web/), and the mapping of a reasoner's answer to segmenter prompts.
//
//   seg->set_image(rgb, w, h, key);             // the expensive part (the encoder), once per image
//   for each answer item: seg->segment(req)     // cheap (the decoder), once per prompt
//
// Requests are in ORIGINAL pixels; results are masks of the original size, plus (for SAM) the
// candidates' scores and the kept candidate's 256 x 256 low-res logits for refinement.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "aff/dataset.h"
#include "aff/geometry.h"
#include "aff/mask.h"
#include "aff/response.h"
#include "aff/status.h"

namespace aff {

struct seg_request {
    std::vector<point> points;     // original pixels
    std::vector<int> labels;       // 1 positive, 0 negative
    std::optional<aff::box> box;   // original pixels, inclusive
    const float* prev_low_res = nullptr;  // 256 x 256 logits of an earlier result, to refine
    int candidate = -1;            // -1: the best-scoring candidate; else that index
};

struct seg_result {
    mask m;                        // original size, 0/1
    std::vector<float> scores;     // the candidates' predicted IoUs (empty for GrabCut)
    int chosen = 0;
    std::vector<float> low_res;    // the kept candidate's logits, 256 x 256 (empty for GrabCut)
};

class image_segmenter {
public:
    virtual ~image_segmenter() = default;
    virtual std::string name() const = 0;  // "sam2:<encoder file>", "grabcut", ... written into outputs
    // Prepares an image (8-bit RGB, row-major). `key` identifies it for caches ("" = none).
    virtual status set_image(const uint8_t* rgb, int width, int height, std::string_view key) = 0;
    virtual result<seg_result> segment(const seg_request& req) = 0;
};

// One answer item as a segmenter prompt in original pixels: the item's point (label 1) and box, as
// Affordance-R1's evaluation prompts SAM 2. Coordinates in `space` (model840 or original) are mapped
// to original pixels with the reference rule, then clipped into the image; `clipped` says whether
// clipping moved anything. Items without a valid box or point give nullopt.
std::optional<seg_request> seg_request_from_item(const answer_item& item, coord_space space, extent image,
                                                 bool* clipped = nullptr);

}  // namespace aff
