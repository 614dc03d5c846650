// `affordance derive`: GT boxes and points from GT masks (the recipe and its options are described in
// tasks/derive.cpp); this file parses the options, runs tasks/derive.h and prints the report.
#include <cstdio>
#include <memory>

#include "backends/segmenters.h"
#include "cli/cli.h"
#include "cli/commands.h"
#include "tasks/derive.h"

namespace aff::cli {

namespace {

int run_derive(const tasks::derive_options& o) {
    stderr_progress p;
    result<tasks::derive_report> rr = tasks::derive_run(o, p);
    if (!rr) return task_exit_code(p);
    const tasks::derive_report& r = *rr;
    std::fprintf(stderr, "affordance derive: %s -> %s (%s)\n", o.data.c_str(), r.out_dir.c_str(),
                 r.in_place ? "rewritten in place" : "new folder");
    std::fprintf(stderr,
                 "  samples %zu: boxes/points derived %lld (%s, %s), empty GT %lld, failed %lld, %.2f s\n",
                 r.samples, (long long)r.derived, r.method_text.c_str(),
                 o.per_mask ? "one per GT mask" : "one for the GT union", (long long)r.empty,
                 (long long)r.failed, r.seconds);
    if (r.filtered)
        std::fprintf(stderr, "  filter %s, IoU >= %g: kept %zu, dropped %lld (written to %s)\n",
                     r.segmenter.c_str(), o.min_iou, r.kept - size_t(r.failed), (long long)r.dropped,
                     r.dropped > 0 ? r.dropped_path.c_str() : "-");
    for (const std::string& x : r.drop_examples) std::fprintf(stderr, "  dropped %s\n", x.c_str());
    if (r.empty > 0 && !r.filtered)
        std::fprintf(
            stderr,
            "note: %lld sample(s) have an empty GT mask: no box or point (see `affordance validate`)\n",
            (long long)r.empty);
    if (r.failed > 0) {
        std::fprintf(stderr, "error: %lld sample(s) could not be derived and were left unchanged:\n",
                     (long long)r.failed);
        for (const std::string& x : r.fail_examples) std::fprintf(stderr, "  %s\n", x.c_str());
        std::fprintf(stderr, "fix them (run `affordance validate --data %s`) and run derive again\n",
                     o.data.c_str());
        return 1;
    }
    return 0;
}

}  // namespace

void derive_register(CLI::App& app, int& exit_code) {
    auto o = std::make_shared<tasks::derive_options>();
    CLI::App* c = app.add_subcommand("derive",
                                     "GT boxes and points from GT masks (Seg-Zero recipe), in original "
                                     "pixels and the 840 space; optional segmenter filter");
    c->add_option("--data", o->data, "Dataset folder (samples.jsonl)")->required();
    c->add_option(
        "--point", o->point,
        "Point rule: peak (default: the pixel farthest from the background, the centre of the largest "
        "inscribed circle; always inside the mask) or centroid (may lie outside the mask)");
    c->add_option("--point-border", o->border,
                  "How the peak treats the image edge: background (default: pixels outside the image count "
                  "as background, so a mask touching the edge gets its point away from the edge) or "
                  "image-edge (the old rule: only background pixels inside the image count; a left-half "
                  "mask gets a point on the edge, x = 0)")
        ->check(CLI::IsMember({"background", "image-edge"}));
    c->add_option(
        "--filter-segmenter", o->filter,
        std::string("Seg-Zero filter: keep a sample only if this segmenter, prompted with the box and point, "
                    "reproduces the GT (") +
            native::segmenter_spec_forms + ")");
    c->add_option("--min-iou", o->min_iou,
                  "Filter threshold: keep when IoU >= this (default 0.6, Seg-Zero's)");
    c->add_option("--out", o->out, "Write the result to this folder instead of rewriting --data in place");
    c->add_flag("--per-mask", o->per_mask,
                "One box and point per gt.masks entry instead of one for their union");
    c->add_flag("--copy-images", o->copy_images, "With --out: copy images instead of linking them");
    c->add_option("--threads", o->threads, "Worker threads (default: all cores; a SAM filter runs one)");
    c->add_flag("--quiet", o->quiet, "No progress lines");
    c->callback([o, &exit_code] { exit_code = run_derive(*o); });
}

}  // namespace aff::cli
