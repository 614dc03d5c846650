// dataset_io.h - loading dataset folders and predictions files (format v1, docs/formats.md) from
// disk, with errors that name the file, the line and the field.
#pragma once

#include <string>
#include <unordered_map>
#include <vector>

#include "aff/dataset.h"
#include "aff/heatmap.h"
#include "aff/rle.h"

namespace aff::native {

struct load_options {
    bool skip_bad = false;  // report bad lines and go on instead of failing
};

struct load_report {
    int64_t lines = 0, loaded = 0, skipped = 0;
    std::vector<error> problems;  // the skipped lines' errors (skip_bad only)
};

struct dataset {
    std::string dir;
    std::vector<sample> samples;
    std::unordered_map<std::string, size_t> index;  // id -> position in samples
    load_report report;
};

// Reads DIR/samples.jsonl (and checks DIR/dataset.json's version when present). A folder without
// samples.jsonl is an io_error that says what would make one.
result<dataset> dataset_load(const std::string& dir, const load_options& opt = {});

// After a failed dataset_load / predictions_load: prints (stderr) what would help. For a bad line:
// fix it or pass --skip-bad; for a missing file or folder nothing more (the error already says it).
void print_load_hint(const error& e);

// A sample's GT masks as RLE (PNG files, relative to the dataset folder, decoded and size-checked).
result<std::vector<rle>> dataset_gt_parts(const dataset& ds, const sample& s);
// The union of a sample's GT masks (inline RLE or PNG files relative to the dataset folder), sized
// to the sample. An empty mask when the sample lists none.
result<rle> dataset_gt_union(const dataset& ds, const sample& s);
// The GT heat map (0..255): the sample's gt.heatmap PNG, else its GT mask union scaled to 255.
result<heatmap> dataset_gt_heatmap(const dataset& ds, const sample& s);

struct prediction_set {
    std::string path;
    std::vector<prediction> preds;
    std::vector<int64_t> line_of;  // line number of each prediction
    std::unordered_map<std::string, size_t> index;
    load_report report;
};

// Reads a predictions JSONL file. With `ds`, ids the dataset lacks are errors (unknown_id).
// Duplicate ids are errors (duplicate_id); with skip_bad the first one is kept.
result<prediction_set> predictions_load(const std::string& path, const dataset* ds, const load_options& opt = {});

}  // namespace aff::native
