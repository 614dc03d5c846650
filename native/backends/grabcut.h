// grabcut.h - a weight-free image_segmenter (engine/include/aff/segmenter.h): OpenCV's GrabCut
// (cv::grabCut, Rother et al. 2004) seeded by the answer item's box and point. No model files, CPU
// only; a baseline and a fallback when no SAM export is at hand.
//
//   auto seg = aff::native::grabcut_create();          // name() == "grabcut"
//   seg->set_image(rgb, w, h, "");                     // keeps a copy of the image (cheap)
//   aff::result<aff::seg_result> r = seg->segment(req);  // req in ORIGINAL pixels
//
// What one segment() call does (all coordinates original pixels, boxes inclusive):
//  1. The box is clipped into the image. Without a box, a square of side max(16, min(W, H) / 4)
//     centred on the first positive point stands in for it.
//  2. Tiny boxes: when the box is narrower or shorter than `min_box_side` (3) pixels, GrabCut has
//     nothing to model; the box itself is returned as the mask and last_note() says so.
//  3. The work region is the box (grown to hold the points' discs) plus a margin of
//     max(min_margin, margin_frac * max(box w, box h)) pixels on each side, clipped to the image; GrabCut
//     runs on that crop only and the result is pasted back into an all-zero mask of the image's size
//     (images much larger than the box cost no more than the crop). Crops with a side longer than
//     `max_side` (512) are downscaled (INTER_AREA) for GrabCut and the mask is scaled back (bilinear,
//     threshold at half), then kept inside the box and the positive discs as at full resolution.
//  4. The initial mask is what GC_INIT_WITH_RECT builds (outside the box GC_BGD, inside GC_PR_FGD),
//     built by hand and passed with GC_INIT_WITH_MASK, because OpenCV's rect initialisation overwrites
//     the mask and would drop the seeds: each positive point and a disc of radius
//     clamp(disc_frac * min(box w, box h), disc_min, disc_max) around it become GC_FGD (sure
//     foreground); negative points (label 0) the same as GC_BGD.
//  5. A box that touches the image border has no background beyond that edge; GrabCut takes its
//     background model from the crop's other sides. A box that covers the whole crop (e.g. the whole
//     image) leaves no background at all: its one-pixel outer ring is then marked GC_PR_BGD.
//  6. `iterations` (5) rounds of cv::grabCut; foreground = GC_FGD or GC_PR_FGD.
//  7. Deterministic: cv::setRNGSeed(seed) right before each cv::grabCut call (GrabCut's GMMs are
//     initialised with k-means, which draws from OpenCV's per-thread RNG), so the same image and
//     prompt always give the same mask, on any thread.
// The image is used in the channel order given (RGB); GrabCut's colour models do not depend on it.
// seg_result.scores is empty and chosen 0 (one candidate); prev_low_res is ignored; a request for
// candidate > 0 is invalid_argument.
#pragma once

#include <memory>
#include <string>

#include "aff/segmenter.h"
#include "grabcut/grabcut_region.h"  // aff_grabcut (shared/grabcut): grabcut_options, the steps shared with the browser studio

namespace aff::native {


class grabcut_segmenter final : public image_segmenter {
  public:
    explicit grabcut_segmenter(const grabcut_options& opt = {});
    ~grabcut_segmenter() override;
    std::string name() const override { return "grabcut"; }
    status set_image(const uint8_t* rgb, int width, int height, std::string_view key) override;
    result<seg_result> segment(const seg_request& req) override;
    // What the last segment() call did that a user should know ("box smaller than 3 px: the box is
    // the mask"), "" when nothing.
    const std::string& last_note() const { return note_; }
    const grabcut_options& options() const { return opt_; }

  private:
    grabcut_options opt_;
    std::vector<uint8_t> rgb_;
    int width_ = 0, height_ = 0;
    std::string note_;
};

std::unique_ptr<grabcut_segmenter> grabcut_create(const grabcut_options& opt = {});

}  // namespace aff::native
