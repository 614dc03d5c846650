// grabcut_crop.h - GrabCut on a cropped, downscaled work region: the browser's half of the studio's GrabCut
// fallback (host.h grabcut_request). It follows native/backends/grabcut.h step by step, split in two so
// that the image never enters the wasm heap:
//   1. grabcut_plan_make(req)     the box (clipped), the seeds, the work region (box + discs + margin,
//                                 clipped) and its downscaled size (long side <= max_side); no pixels.
//   2. the browser crops plan.cx.. x plan.cw x plan.ch from its ImageBitmap, scaled to plan.sw x plan.sh,
//      and hands over those RGB bytes (bridge.js grabcutCrop);
//   3. grabcut_run(plan, rgb)     the initial mask (GC_PR_FGD box, GC_BGD outside, seed discs GC_FGD /
//                                 GC_BGD), 5 rounds of cv::grabCut with a fixed RNG seed, the mask
//                                 scaled back to cw x ch and kept inside the box and the positive discs.
// The steps themselves are shared/grabcut/grabcut_region.h (the library aff_grabcut, which the native
// backend links too); this file only adapts the studio's request and result (options:
// aff::grabcut_options' defaults).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "grabcut/grabcut_region.h"
#include "studio/host.h"

namespace aff::web {

// The plan of shared/grabcut/grabcut_region.h (the same code runs natively), plus why it failed.
struct grabcut_plan : aff::grabcut_plan {
    std::string error;  // "" when the plan is good
};

grabcut_plan grabcut_plan_make(const studio::grabcut_request& req);

// rgb: plan.sw * plan.sh * 3 bytes. The result's region is the work region (cx, cy, cw, ch).
studio::grabcut_result grabcut_run(const grabcut_plan& plan, const uint8_t* rgb);

// The box as the mask (box_is_mask plans, or fallbacks): a region of the box's size, all ones.
studio::grabcut_result grabcut_box_result(const grabcut_plan& plan);

}  // namespace aff::web
