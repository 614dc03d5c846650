// `affordance segment`: runs a segmenter (GrabCut, SAM, SAM 2) on the answer items of a predictions
// file and writes the masks (docs/formats.md, "Segmented predictions"), so that `affordance eval`
// scores the result directly. The work is tasks/segment.h; this file parses, runs it and prints the
// summary.
#include <cstdio>
#include <memory>
#include <string>

#include "backends/segmenters.h"
#include "cli/cli.h"
#include "cli/commands.h"
#include "tasks/segment.h"

namespace aff::cli {

namespace {

int run_segment(const tasks::segment_options& o) {
    stderr_progress p;
    result<tasks::segment_report> r = tasks::segment_run(o, p);
    if (!r) return task_exit_code(p);
    segment_print_summary(o, *r);
    if (r->failed > 0 && !o.skip_bad) {
        std::fprintf(stderr,
                     "segment: %lld sample(s) failed and were written as empty predictions with 'error' "
                     "(pass --skip-bad to accept that and exit 0)\n",
                     (long long)r->failed);
        return 1;
    }
    return 0;
}

}  // namespace

void segment_print_summary(const tasks::segment_options& o, const tasks::segment_report& r) {
    std::fprintf(
        stderr,
        "affordance segment: %zu lines -> %s (segmenter %s, prompts %s, %u worker%s) in %.2f s\n"
        "  items %lld, segmented %lld, clipped %lld, invalid (non-finite) %lld, box outside the image "
        "%lld, backend fallbacks %lld; no parseable answer %lld; failed samples %lld; "
        "skipped input lines %lld%s\n",
        r.lines, o.out.c_str(), r.segmenter.c_str(), r.prompts.c_str(), r.workers, r.workers == 1 ? "" : "s",
        r.seconds, (long long)r.items, (long long)r.segmented, (long long)r.clipped, (long long)r.invalid,
        (long long)r.off_image, (long long)r.fallbacks, (long long)r.no_answer, (long long)r.failed,
        (long long)r.skipped_lines,
        r.resumed ? (" (resumed after " + std::to_string(r.resumed) + ")").c_str() : "");
    if (r.invalid > 0)
        std::fprintf(
            stderr,
            "note: %lld item(s) have a non-finite coordinate: written with 'invalid' (why) instead of "
            "the numbers, and an empty mask (see segment_notes)\n",
            (long long)r.invalid);
    if (r.off_image > 0)
        std::fprintf(
            stderr,
            "note: %lld item box(es) have no pixel inside their image and got an empty mask: this is "
            "what wrong coordinates look like (840-space boxes read as original pixels, or the "
            "reverse): check the lines' 'coords' / 'items_coords'\n",
            (long long)r.off_image);
}

void segment_register(CLI::App& app, int& exit_code) {
    auto o = std::make_shared<tasks::segment_options>();
    CLI::App* c = app.add_subcommand(
        "segment",
        "Segment the answer items of a predictions file (GrabCut, SAM, SAM 2) into masks that eval scores");
    c->add_option("--data", o->data, "Dataset folder (with samples.jsonl; images are relative to it)")
        ->required();
    c->add_option("--pred", o->pred,
                  "Predictions JSONL: id plus items or a response (format v1); optional with --gt-prompts");
    c->add_option("--segmenter", o->spec, std::string("Backend: ") + native::segmenter_spec_forms)
        ->required();
    c->add_option("--cache", o->cache, "SAM: folder for cached image embeddings");
    c->add_option("--out", o->out,
                  "JSONL to write: each line plus items, item_masks, masks, scores, segmenter, clipped")
        ->required();
    c->add_option("--threads", o->threads,
                  "GrabCut: worker threads (default: all cores); SAM: ONNX Runtime threads");
    c->add_flag("--skip-bad", o->skip_bad,
                "Report bad input lines and leave them out (default: stop at the first); samples whose image "
                "fails are always written as empty predictions with 'error', and this flag makes that exit 0");
    c->add_flag("--gt-prompts", o->gt_prompts,
                "Prompt with the dataset's GT boxes and points instead of the predictions (checks the "
                "segmenter; without --pred: every sample)");
    c->add_flag("--restart", o->restart,
                "Discard OUT.partial left by an unfinished run instead of resuming from it");
    c->add_flag("--cuda", o->cuda, "SAM: use ONNX Runtime's CUDA execution provider when it has one");
    c->add_flag("--quiet", o->quiet, "No progress lines");
    c->add_flag(
        "--allow-empty", o->allow_empty,
        "Accept an empty dataset or predictions file (write an empty output; default: an error, exit 1)");
    c->callback([o, &exit_code] { exit_code = run_segment(*o); });
}

}  // namespace aff::cli
