// grabcut_region.h - the GrabCut steps of native/backends/grabcut.h split around the pixels, so that two
// hosts run the very same code: the native backend (native/backends/grabcut.cpp, which crops the image
// itself) and the browser studio (web/studio/grabcut_crop.cpp, where the browser crops its ImageBitmap and
// only the small work region enters the wasm heap). The library `aff_grabcut` (shared/CMakeLists.txt):
// OpenCV core + imgproc (Debian's natively, tools/build_opencv_wasm.sh's under Emscripten) and the
// engine's value types only: no files, no host, nothing of native/ or web/.
//
//   result<grabcut_plan> p = grabcut_plan_make(W, H, points, labels, box, opt);   // steps 1-3, no pixels
//   if (p->box_is_mask) -> the box is the mask (step 2)
//   work = the region (p->cx, p->cy, p->cw, p->ch) of the RGB image, resized to p->sw x p->sh
//          (INTER_AREA natively; the browser's drawImage in the studio)
//   result<grabcut_work_mask> m = grabcut_run_work(*p, work, opt);                 // steps 4-7
//   m->m is p->cw x p->ch (0/1), row-major, at (p->cx, p->cy) in the image.
// Coordinates: original pixels, boxes inclusive. Namespace aff (the steps are host-free).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "aff/geometry.h"
#include "aff/status.h"

namespace aff {

struct grabcut_options {
    int iterations = 5;               // cv::grabCut iterCount
    int min_box_side = 3;             // boxes narrower/shorter than this are returned as the mask
    int min_margin = 16;              // crop margin around the box, pixels ...
    double margin_frac = 0.5;         // ... or this fraction of the box's longer side, whichever is larger
    int max_side = 512;               // crops longer than this are downscaled for GrabCut (0: never)
    double disc_frac = 0.1;           // sure-foreground disc radius: this fraction of the box's shorter side,
    int disc_min = 2, disc_max = 12;  // clamped to [disc_min, disc_max] pixels
    uint64_t seed = 0x5eed;           // cv::setRNGSeed before each run
};

struct grabcut_plan {
    int bx1 = 0, by1 = 0, bx2 = 0, by2 = 0;  // the box, clipped, inclusive
    int cx = 0, cy = 0, cw = 0, ch = 0;      // the work region
    double s = 1.0;                          // work pixels per original pixel (<= 1)
    int sw = 0, sh = 0;                      // the work image's size
    int radius = 0;                          // seed disc radius
    struct seed {
        int x, y, label;  // label 1 positive, 0 negative
    };
    std::vector<seed> seeds;
    bool box_is_mask = false;  // step 2: a tiny box is its own mask (no pixels needed)
    std::string note;          // what a user should know ("no box: a square around the point ...")
};

// Steps 1-3. invalid_argument for labels other than 0/1, a count mismatch, non-finite or inverted boxes,
// and neither a box nor a positive point.
result<grabcut_plan> grabcut_plan_make(int width, int height, const std::vector<point>& points,
                                       const std::vector<int>& labels, const std::optional<box>& b,
                                       const grabcut_options& opt);

struct grabcut_work_mask {
    std::vector<uint8_t> m;    // cw x ch, 0/1
    bool box_fallback = false; // too few foreground/background pixels: m is the box
    std::string note;
};
// Steps 4-7 on `work_rgb` (sw x sh x 3 bytes). unsupported when OpenCV throws.
result<grabcut_work_mask> grabcut_run_work(const grabcut_plan& p, const uint8_t* work_rgb, const grabcut_options& opt);

// The box as a cw x ch work-region mask (steps 2 and the fallback).
std::vector<uint8_t> grabcut_box_in_region(const grabcut_plan& p);

}  // namespace aff
