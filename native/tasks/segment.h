// segment.h - the segment task: runs a segmenter (GrabCut, SAM, SAM 2) on the answer items of a
// predictions file and writes the masks (docs/formats.md, "Segmented predictions"); `affordance
// segment` and the engine loop run it in-process.
//
// Use:
//   tasks::segment_options o;  o.data = "data/sample";  o.pred = "pred.jsonl";
//   o.spec = "grabcut";  o.out = "segmented.jsonl";
//   tasks::progress_capture p;
//   aff::result<tasks::segment_report> r = tasks::segment_run(o, p);
// Conventions: the output is written through OUT.partial (one fsync'ed line at a time, resumed by a
// rerun) and renamed to OUT at the end; a failure has been emitted on `p` (with what is kept where).
// Samples whose image fails are written as empty predictions with 'error' and counted in `failed`: a
// finished run with failed > 0 is the caller's to judge (the CLI exits 1 without --skip-bad).
#pragma once

#include <cstdint>
#include <string>

#include "aff/status.h"
#include "tasks/progress.h"

namespace aff::tasks {

struct segment_options {
    std::string data, pred, spec, cache, out;  // spec: backends/segmenters.h's segmenter_spec_forms
    int threads = 0;                           // GrabCut: workers (0: all cores); SAM: ORT threads
    bool skip_bad = false, gt_prompts = false, restart = false, quiet = false, cuda = false,
         allow_empty = false;
};

struct segment_report {
    size_t lines = 0;    // lines in OUT
    size_t resumed = 0;  // of which were already in OUT.partial
    std::string segmenter, prompts;
    unsigned workers = 1;
    double seconds = 0;
    int64_t items = 0, segmented = 0, clipped = 0, invalid = 0, off_image = 0, fallbacks = 0, no_answer = 0,
            failed = 0, skipped_lines = 0;
};

result<segment_report> segment_run(const segment_options& o, progress& p);

}  // namespace aff::tasks
