// `affordance import --from LAYOUT --src DIR --out DIR`: converts the datasets people already have
// (InstructPart, AGD20K, UMD, COCO instances, a folder of PNG masks) into a dataset folder (format v1,
// docs/formats.md "Importing"). Bad source records are reported and skipped; only an unusable --src
// or --out fails the run. Progress goes to stderr; samples.jsonl and dataset.json are written
// atomically at the end, with an import-report.json beside them.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "importers/importer.h"
#include "io/dataset_writer.h"
#include "io/files.h"

namespace aff::cli {

namespace {

struct import_cli_options {
    std::string from;
    native::import_options imp;
    std::string out;
    bool copy_images = false, overwrite = false, quiet = false;
    int list = 20;
};

void print_error(const error& e) { std::fprintf(stderr, "error: %s\n", error_string(e).c_str()); }

int run_import(const import_cli_options& o) {
    namespace fs = std::filesystem;
    const native::import_options& imp = o.imp;
    if (!native::file_exists(imp.src) && !native::dir_exists(imp.src)) {
        std::fprintf(stderr, "error: %s: --src not found (the %s dataset's folder%s)\n", imp.src.c_str(), o.from.c_str(),
                     o.from == "coco" ? ", or its instances JSON" : "");
        return 1;
    }
    if (!imp.mapping.empty() && !native::file_exists(imp.mapping)) {
        std::fprintf(stderr, "error: %s: --mapping file not found\n", imp.mapping.c_str());
        return 1;
    }
    if (!imp.instructions.empty() && !native::file_exists(imp.instructions)) {
        std::fprintf(stderr, "error: %s: --instructions file not found\n", imp.instructions.c_str());
        return 1;
    }
    if (!imp.images.empty() && !native::dir_exists(imp.images)) {
        std::fprintf(stderr, "error: %s: --images folder not found\n", imp.images.c_str());
        return 1;
    }
    if (native::file_exists(o.out)) {
        std::fprintf(stderr, "error: %s: --out is a file; name a folder (it is created if missing)\n", o.out.c_str());
        return 1;
    }
    if (native::file_exists(native::path_join(o.out, "samples.jsonl")) && !o.overwrite) {
        std::fprintf(stderr, "error: %s: already holds a dataset (samples.jsonl); choose another --out or pass --overwrite\n",
                     o.out.c_str());
        return 1;
    }

    native::dataset_writer w;
    native::writer_options wo;
    {
        std::error_code ec;
        fs::path abs = fs::absolute(imp.src, ec);
        wo.name = fs::path(o.out).lexically_normal().filename().string();
        if (wo.name.empty()) wo.name = fs::path(o.out).lexically_normal().parent_path().filename().string();
        wo.source = o.from + ": " + (ec ? imp.src : abs.lexically_normal().string());
    }
    wo.link_images = !o.copy_images;
    wo.progress = !o.quiet;
    if (status s = w.open(o.out, wo); !s) {
        print_error(s.error());
        std::fprintf(stderr, "check that --out is a folder you can write to\n");
        return 1;
    }
    if (!o.quiet) std::fprintf(stderr, "affordance import --from %s: %s -> %s\n", o.from.c_str(), imp.src.c_str(), o.out.c_str());

    const auto t0 = std::chrono::steady_clock::now();
    native::import_report rep;
    status st = ok();
    if (o.from == "coco") {
        st = native::import_coco(imp, w, rep);
    } else if (o.from == "masks") {
        st = native::import_masks(imp, w, rep);
    } else if (o.from == "instructpart") {
        st = native::import_instructpart(imp, w, rep);
    } else if (o.from == "agd20k") {
        st = native::import_agd20k(imp, w, rep);
    } else {
        st = native::import_umd(imp, w, rep);
    }
    if (!st) {
        print_error(st.error());
        return 1;
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    const size_t shown = std::min(rep.problems.size(), size_t(std::max(0, o.list)));
    for (size_t i = 0; i < shown; ++i) std::fprintf(stderr, "skipped: %s\n", rep.problems[i].c_str());
    if (rep.problems.size() > shown)
        std::fprintf(stderr, "skipped: ... and %zu more (all of them are in %s)\n", rep.problems.size() - shown,
                     native::path_join(o.out, "import-report.json").c_str());
    for (size_t i = 0; i < rep.notes.size() && i < size_t(std::max(0, o.list)); ++i)
        std::fprintf(stderr, "note: %s\n", rep.notes[i].c_str());

    if (w.count() == 0) {
        std::fprintf(stderr, "error: no sample could be imported from %s (%lld read, %lld skipped, %lld filtered)%s\n",
                     imp.src.c_str(), (long long)rep.read, (long long)rep.skipped, (long long)rep.filtered,
                     rep.filtered > 0 && !imp.split.empty() ? ": check --split" : ": see the problems above");
        return 1;
    }
    if (status s = w.finish(); !s) {
        print_error(s.error());
        return 1;
    }
    nlohmann::ordered_json r;
    r["format"] = "affordance-studio/import-report";
    r["version"] = 1;
    r["from"] = o.from;
    r["src"] = imp.src;
    r["read"] = rep.read;
    r["written"] = w.count();
    r["skipped"] = rep.skipped;
    r["filtered"] = rep.filtered;
    r["seconds"] = seconds;
    r["problems"] = rep.problems;
    r["notes"] = rep.notes;
    if (status s = native::file_write_atomic(native::path_join(o.out, "import-report.json"), r.dump(2) + "\n"); !s) {
        print_error(s.error());
        return 1;
    }
    std::printf("imported %lld samples from %s (%s) into %s in %.2f s: %lld read, %lld skipped, %lld filtered\n",
                (long long)w.count(), imp.src.c_str(), o.from.c_str(), o.out.c_str(), seconds, (long long)rep.read,
                (long long)rep.skipped, (long long)rep.filtered);
    return 0;
}

}  // namespace

void import_register(CLI::App& app, int& exit_code) {
    auto o = std::make_shared<import_cli_options>();
    CLI::App* c = app.add_subcommand("import", "Convert a dataset (InstructPart, AGD20K, UMD, COCO, PNG masks) into a dataset folder");
    c->add_option("--from", o->from, "Source layout: instructpart, agd20k, umd, coco, masks")
        ->required()
        ->check(CLI::IsMember({"instructpart", "agd20k", "umd", "coco", "masks"}));
    c->add_option("--src", o->imp.src, "Source folder (coco: the instances JSON, or its folder)")->required();
    c->add_option("--out", o->out, "Output dataset folder (created if missing)")->required();
    c->add_option("--split", o->imp.split,
                  "Keep only this split; records without one are labelled with it (coco, masks)");
    c->add_flag("--copy-images", o->copy_images, "Copy the images into OUT/images instead of linking them");
    c->add_flag("--overwrite", o->overwrite, "Replace a dataset already in --out");
    c->add_option("--images", o->imp.images, "coco: the images folder (default: next to the JSON, then images/ beside it)");
    c->add_option("--mapping", o->imp.mapping,
                  "coco: JSON {\"category\": \"affordance\" | {\"affordance\", \"object\", \"part\", \"instruction\"} | null}");
    c->add_option("--instructions", o->imp.instructions, "masks: the CSV or JSONL of rows (default: SRC/instructions.{jsonl,csv})");
    c->add_option("--instruction-variant", o->imp.instruction_variant, "instructpart: which of the six instructions to use (0-5)")
        ->check(CLI::Range(0, 5));
    c->add_option("--heatmap-threshold", o->imp.heatmap_threshold, "agd20k: GT heat map >= threshold is the mask (0-255)")
        ->check(CLI::Range(0, 255));
    c->add_flag("--umd-paper-sampling", o->imp.umd_paper_sampling, "umd: keep one frame in 30, as the paper's test split");
    c->add_flag("--quiet", o->quiet, "No progress on stderr");
    c->add_option("--list-problems", o->list, "How many skipped records to list on stderr (all go to OUT/import-report.json)");
    c->callback([o, &exit_code] { exit_code = run_import(*o); });
}

}  // namespace aff::cli
