// importer.h - `affordance import --from LAYOUT`: converting the datasets people already have into our
// dataset format v1 (docs/formats.md). One function per layout; all write through a dataset_writer
// (io/dataset_writer.h) and fill an import_report. A bad source file is reported with its path and
// skipped, never fatal to the run; only an unusable --src or --out is an error.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "aff/image.h"
#include "aff/status.h"
#include "io/dataset_writer.h"
#include "io/mask_file.h"

namespace aff::native {

struct import_options {
    std::string src;                 // the source folder (or file, for coco: the instances JSON)
    std::string split;               // keep only this split ("" = all; layouts that have splits)
    std::string images;              // coco: the images folder ("" = next to the JSON, then src/images)
    std::string mapping;             // coco: a JSON file {"category name": "affordance"} ("" = category names)
    int instruction_variant = 0;     // instructpart: which of the six instructions is `instruction` (0-5)
    int heatmap_threshold = 128;     // agd20k: GT heat map >= threshold -> mask (0..255)
    bool umd_paper_sampling = false; // umd: keep one frame in 30 (index % 30 == 1) as the paper's test split
    std::string instructions;        // masks: the CSV or JSONL of instructions ("" = src/instructions.{jsonl,csv})
    // Addition: how mask image files become masks (aff/image.h: > 0 lossless, >= 128 lossy, or
    // --threshold T); masks, instructpart. `mask_rule.labels` is --label V (masks).
    mask_read_rule mask_rule;
    // masks: --labels name=value,...: every row becomes one sample per named value of its label map
    // (id "<id>/<name>", affordance <name>); values without a pixel in a row are left out and counted.
    std::vector<std::pair<std::string, int>> named_labels;
    bool no_images = false;  // masks: no image files; the size comes from the mask (eval-only)
};

struct import_report {
    int64_t read = 0, written = 0, skipped = 0;
    std::vector<std::string> problems;  // "path: what was wrong (skipped)"
    // Additions: records left out on purpose (--split, a coco mapping to null), not problems; and
    // notes on records that were kept but deserve a look ("path: what"), e.g. an empty mask.
    int64_t filtered = 0;
    std::vector<std::string> notes;
    // Addition: named counts for import-report.json "counters" (e.g. polygons_outside_image), in the
    // order they were first set; and the rules the mask image files were read with.
    std::vector<std::pair<std::string, int64_t>> counters;
    mask_file_tally masks_read;
    void count(const std::string& name, int64_t n) {
        for (auto& [k, v] : counters)
            if (k == name) {
                v += n;
                return;
            }
        counters.emplace_back(name, n);
    }
    void skip(const std::string& path, const std::string& why) {
        ++skipped;
        problems.push_back(path + ": " + why);
    }
};

status import_coco(const import_options& opt, dataset_writer& out, import_report& rep);
status import_masks(const import_options& opt, dataset_writer& out, import_report& rep);
status import_instructpart(const import_options& opt, dataset_writer& out, import_report& rep);
status import_agd20k(const import_options& opt, dataset_writer& out, import_report& rep);
status import_umd(const import_options& opt, dataset_writer& out, import_report& rep);

}  // namespace aff::native
