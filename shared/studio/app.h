// app.h - the review studio's UI (Dear ImGui), the same code in the browser (web/studio) and in the
// native window (native/review). It draws one frame per call and talks to the world only through host
// (host.h): the review server's JSON API (docs/review.md), textures and SAM's decoder.
//
//   aff::studio::app a(host, options);
//   each frame: <platform NewFrame>; ImGui::NewFrame(); a.frame(); ImGui::Render(); <platform draw>
//
// Keys (listed in the help overlay, H or ?): D / Right next sample, A / Left previous, N next undecided,
// I cycle the selection (whole sample -> item 0 -> item 1 ... -> whole sample), Y accept, X reject,
// F needs-fix (the selection), Ctrl+Z / Ctrl+Shift+Z undo / redo (the last decision; in the SAM tool the
// last click), S the SAM tool (left click positive, right or Shift+click negative, drag a box), B brush,
// E eraser, 1-3 choose a SAM candidate, Enter save the fixed mask (an accept with that mask), Esc clear the
// clicks / leave the tool, G / P / V toggle GT / prediction / difference overlays, 0 fit, +/- zoom,
// / focus the search box.
#pragma once

#include <memory>
#include <string>

#include "studio/host.h"

namespace aff::studio {

struct app_options {
    std::string user;       // written into decisions ("" = the server's --user)
    std::string client;     // this tab / window's id, written into decisions
    int max_texture_side = 4096;  // images are shown downscaled to at most this (large images stay small)
};

class app {
public:
    app(host& h, app_options opt);
    ~app();
    app(const app&) = delete;
    app& operator=(const app&) = delete;

    void frame();  // draws the whole UI for this frame (call between ImGui::NewFrame and ImGui::Render)

    // The state for tests and benchmarks, as JSON (also published each frame via host::publish("state")):
    // {"ready": bool, "samples": N, "filtered": n, "decided": k, "error": "",
    //  "current": {"index", "id", "status", "sample_verdict", "selection": -1|k,
    //              "items": [{"verdict", "note", "fixed": bool}], "mask_area": <pixels of the mask shown as
    //              the prediction, fixed masks applied>, "has_gt", "iou"},
    //  "view": {"image_screen": [x0, y0, x1, y1] (where the whole image is drawn, in ImGui display
    //           coordinates = CSS pixels in the browser), "image_size": [W, H], "zoom"},
    //  "tool": "view" | "sam" | "brush" | "eraser",
    //  "sam": {"available", "reason", "clicks", "busy", "candidates": [scores], "chosen", "edit_area",
    //          "last_error", "decode_ms"},
    //  "journal": {"last_seq", "pending", "failed"},
    //  "overlay": {"pred", "gt", "diff", "opacity"},
    //  "frame_ms": {"last", "mean", "p95", "max", "count"}, "help": bool}
    // Also (added, shared/studio/session.cpp): current.{"position" (in the filtered list, -1 when filtered
    // out), "sample_note", "sample_fixed", "loading", "detail_error", "note" (the note field)}, each item's
    // {"box" [x1, y1, x2, y2] | null, "point" [x, y] | null, "affordance"} in original pixels; view.{"canvas"
    // [x, y, w, h], "texture_size" [w, h], "texture_error", "overlay_size" [w, h]}; sam.{"contract" "sam" |
    // "sam2" | null, "steps", "seeded", "seed_item", "box" [x1, y1, x2, y2] | null, "points" [[x, y,
    // label]...] (original pixels), "editing", "edit_source", "brush_radius"}; journal.{"error", "undo",
    // "redo"}; "export": {"busy", "report", "error"}; sam.{"backend" "sam" | "sam2" | "grabcut" | null (what
    // the SAM tool runs: GrabCut when the server has no SAM model and the host has GrabCut; then
    // "candidates" is [], "chosen" 0 and "decode_ms" the GrabCut time), "note" (GrabCut's note or "")}.
    std::string state_json() const;

private:
    struct impl;
    std::unique_ptr<impl> p_;
};

}  // namespace aff::studio
