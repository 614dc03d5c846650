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
#include <string>
#include <utility>
#include <vector>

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
    int label = -1;      // --label V (masks); -1: none
    std::string labels;  // --labels name=value,... (masks)
};

// --labels "grasp=1,contain=2" -> [("grasp", 1), ("contain", 2)]; "" and a message when malformed.
std::string parse_named_labels(const std::string& text, std::vector<std::pair<std::string, int>>& out) {
    size_t i = 0;
    while (i <= text.size()) {
        size_t j = text.find(',', i);
        if (j == std::string::npos) j = text.size();
        const std::string item = text.substr(i, j - i);
        const size_t eq = item.rfind('=');
        if (eq == std::string::npos || eq == 0 || eq + 1 >= item.size())
            return "--labels: '" + item + "' is not name=value (e.g. --labels grasp=1,contain=2)";
        const std::string name = item.substr(0, eq), value = item.substr(eq + 1);
        if (value.find_first_not_of("0123456789") != std::string::npos || value.size() > 5 ||
            std::stoi(value) > 65535)
            return "--labels: the value of '" + name + "' must be an integer 0..65535, got '" + value + "'";
        for (const auto& [n, v] : out)
            if (n == name) return "--labels: '" + name + "' is named twice";
        out.emplace_back(name, std::stoi(value));
        i = j + 1;
    }
    return "";
}

void print_error(const error& e) { std::fprintf(stderr, "error: %s\n", error_string(e).c_str()); }

// How the images were placed, in words, for the summary.
std::string images_line(const native::dataset_writer& w, bool no_images) {
    if (no_images)
        return "images: none (--no-images): eval works on this dataset; segment, review and validate need "
               "the images";
    std::string s = "images: ";
    auto part = [&](int64_t n, const char* what) {
        if (n == 0) return;
        if (s.size() > 8) s += ", ";
        s += std::to_string(n) + " " + what;
    };
    part(w.images_linked_relative(),
         "linked with relative links (move the source and the dataset together, or re-import with --copy)");
    part(w.images_linked(), "linked with absolute links");
    part(w.images_copied(), w.images_linked_relative() + w.images_linked() > 0
                                ? "copied (on another file system than the dataset)"
                                : "copied");
    if (s.size() == 8) s += "none placed";
    return s;
}

int run_import(const import_cli_options& o) {
    namespace fs = std::filesystem;
    native::import_options imp = o.imp;
    if (o.label >= 0) imp.mask_rule.labels = {o.label};
    if (!o.labels.empty()) {
        if (std::string why = parse_named_labels(o.labels, imp.named_labels); !why.empty()) {
            std::fprintf(stderr, "error: %s\n", why.c_str());
            return 2;
        }
    }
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
    for (const char* f : {"samples.jsonl", "dataset.json"})
        if (native::file_exists(native::path_join(o.out, f)) && !o.overwrite) {
            std::fprintf(
                stderr, "error: %s: already holds a dataset (%s); choose another --out or pass --overwrite\n",
                o.out.c_str(), f);
            return 1;
        }
    if (o.from != "masks" && (o.label >= 0 || !o.labels.empty() || imp.no_images)) {
        std::fprintf(stderr, "error: --label, --labels and --no-images are for --from masks\n");
        return 2;
    }
    if (imp.mask_rule.threshold > 0 && o.from != "masks" && o.from != "instructpart") {
        std::fprintf(stderr,
                     "error: --threshold is for the layouts that read mask images (masks, instructpart); "
                     "agd20k has --heatmap-threshold\n");
        return 2;
    }
    if (o.label >= 0 && !o.labels.empty()) {
        std::fprintf(stderr,
                     "error: give --label V (one value, one sample per row) or --labels name=value,... (one "
                     "sample per named value), not both\n");
        return 2;
    }
    if (imp.no_images && o.copy_images) {
        std::fprintf(stderr, "error: --no-images and --copy contradict each other (no image is placed)\n");
        return 2;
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
    wo.relative_links = true;
    wo.allow_no_image = imp.no_images;
    wo.progress = !o.quiet;
    if (status s = w.open(o.out, wo); !s) {
        print_error(s.error());
        w.discard();
        std::fprintf(stderr, "check that --out is a folder you can write to\n");
        return 1;
    }
    // Before converting anything: can we write there at all?
    {
        const std::string probe = native::path_join(o.out, ".affordance-import-probe");
        status s = native::file_write_atomic(probe, "");
        std::error_code ec;
        fs::remove(probe, ec);
        if (!s) {
            print_error(s.error());
            w.discard();
            std::fprintf(stderr, "error: %s: --out cannot be written to; choose a folder you can write to\n",
                         o.out.c_str());
            return 1;
        }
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
        w.discard();
        return 1;
    }
    if (std::string n = rep.masks_read.note(); !n.empty()) rep.notes.push_back(n);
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
        w.discard();
        if (!native::dir_exists(o.out))
            std::fprintf(stderr, "  (nothing was left behind: %s is removed again)\n", o.out.c_str());
        return 1;
    }
    if (status s = w.finish(); !s) {
        print_error(s.error());
        w.discard();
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
    nlohmann::ordered_json counters = nlohmann::ordered_json::object();
    for (const auto& [k, v] : rep.counters) counters[k] = v;
    r["counters"] = counters;
    nlohmann::ordered_json rules = nlohmann::ordered_json::object();
    for (const auto& [rule, e] : rep.masks_read.by_rule) rules[rule] = e.files;
    r["mask_files"] = rules;
    r["images"] = {{"linked_relative", w.images_linked_relative()},
                   {"linked_absolute", w.images_linked()},
                   {"copied", w.images_copied()}};
    if (status s = native::file_write_atomic(native::path_join(o.out, "import-report.json"), r.dump(2) + "\n"); !s) {
        print_error(s.error());
        return 1;
    }
    std::printf("imported %lld samples from %s (%s) into %s in %.2f s: %lld read, %lld skipped, %lld filtered\n",
                (long long)w.count(), imp.src.c_str(), o.from.c_str(), o.out.c_str(), seconds, (long long)rep.read,
                (long long)rep.skipped, (long long)rep.filtered);
    std::printf("%s\n", images_line(w, imp.no_images).c_str());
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
    c->add_flag(
        "--copy,--copy-images", o->copy_images,
        "Copy the images into OUT/images. Default: relative symbolic links when the source is on the same "
        "file system as OUT (moving both together keeps them working), copies otherwise; the summary says "
        "which");
    c->add_flag("--overwrite", o->overwrite, "Replace a dataset already in --out");
    c->add_option("--images", o->imp.images, "coco: the images folder (default: next to the JSON, then images/ beside it)");
    c->add_option("--mapping", o->imp.mapping,
                  "coco: JSON {\"category\": \"affordance\" | {\"affordance\", \"object\", \"part\", \"instruction\"} | null}");
    c->add_option("--instructions", o->imp.instructions, "masks: the CSV or JSONL of rows (default: SRC/instructions.{jsonl,csv})");
    c->add_option("--instruction-variant", o->imp.instruction_variant, "instructpart: which of the six instructions to use (0-5)")
        ->check(CLI::Range(0, 5));
    c->add_option("--heatmap-threshold", o->imp.heatmap_threshold, "agd20k: GT heat map >= threshold is the mask (0-255)")
        ->check(CLI::Range(0, 255));
    c->add_option(
         "--threshold", o->imp.mask_rule.threshold,
         "masks, instructpart: mask image files are foreground where grey >= T (1-255). Default: any "
         "non-zero value for PNG/BMP/GIF label images (> 0), grey >= 128 for JPEG (lossy: noise around "
         "the edges); the report says which rule read which files")
        ->check(CLI::Range(1, 255));
    c->add_option(
         "--label", o->label,
         "masks: a label map holding several values: foreground is value V only (8- or 16-bit grey PNG)")
        ->check(CLI::Range(0, 65535));
    c->add_option(
        "--labels", o->labels,
        "masks: name=value,... (e.g. grasp=1,contain=2): one sample per named value of each row's label "
        "map, id ID/NAME, affordance NAME; values absent from a map are counted, not written");
    c->add_flag("--no-images", o->imp.no_images,
                "masks: no image files (eval-only use): the size is the mask's, the sample's image is \"\"");
    c->add_flag("--umd-paper-sampling", o->imp.umd_paper_sampling, "umd: keep one frame in 30, as the paper's test split");
    c->add_flag("--quiet", o->quiet, "No progress on stderr");
    c->add_option("--list-problems", o->list, "How many skipped records to list on stderr (all go to OUT/import-report.json)");
    c->callback([o, &exit_code] { exit_code = run_import(*o); });
}

}  // namespace aff::cli
