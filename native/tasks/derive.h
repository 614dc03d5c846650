// derive.h - the derive task: GT boxes and points from a dataset's GT masks (one per GT union, or per
// mask), optionally filtered by how well a segmenter reproduces the mask from them; writes the dataset
// in place or as a new folder. `affordance derive` prints its report.
//
// Use:
//   tasks::derive_options o;  o.data = "data/sample";  o.out = "data/derived";
//   tasks::progress_capture p;
//   aff::result<tasks::derive_report> r = tasks::derive_run(o, p);
//   if (r && r->failed > 0) ...   // those samples were left unchanged; r->fail_examples says why
// Conventions: boxes are inclusive original pixels; the 840-space copies go to each sample's
// "gt_model840"; with a filter, samples whose IoU is under min_iou go to samples.dropped.jsonl.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "aff/status.h"
#include "tasks/progress.h"

namespace aff::tasks {

struct derive_options {
    std::string data;
    std::string point = "peak";         // "peak" (or "distance") or "centroid"
    std::string border = "background";  // or "image-edge"
    std::string filter;                 // a segmenter spec, "" for none
    std::string out;                    // "" or the data folder: in place
    double min_iou = 0.6;
    int threads = 0;  // 0: all cores
    bool per_mask = false, quiet = false, copy_images = false;
};

struct derive_report {
    size_t samples = 0, kept = 0;
    int64_t derived = 0, empty = 0, failed = 0, dropped = 0;
    bool in_place = true, filtered = false;
    std::string out_dir, dropped_path, segmenter, method_text;
    std::vector<std::string> fail_examples, drop_examples;  // the first 5 of each
    double seconds = 0;
};

result<derive_report> derive_run(const derive_options& o, progress& p);

}  // namespace aff::tasks
