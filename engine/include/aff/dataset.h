// dataset.h - the dataset and predictions formats, version 1 (docs/formats.md).
//
// A dataset is a folder holding `samples.jsonl` (one sample a line) and the image files; an optional
// `dataset.json` manifest names the format and version. A predictions file is JSONL, one prediction
// a line, possibly covering a subset of the samples.
//
// This header parses and writes single lines; it never touches the filesystem. Errors carry the
// 0-based byte column and the field path; the caller (native/ or web/) adds the file and line.
//
// Coordinates: dataset boxes and points are ORIGINAL pixels (inclusive boxes, geometry.h). A
// prediction's `coords` says which space its boxes/points use: "original" or "model840".
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "aff/geometry.h"
#include "aff/rle.h"
#include "aff/status.h"

namespace aff {

inline constexpr int dataset_format_version = 1;
inline constexpr int predictions_format_version = 1;

// A GT mask reference: an inline COCO RLE, or a PNG path relative to the dataset folder.
struct mask_ref {
    std::optional<rle> inline_rle;
    std::string png_path;  // used when inline_rle is empty
};

struct sample {
    std::string id;
    std::string image;  // path relative to the dataset folder
    int width = 0, height = 0;
    std::string instruction, object, part, affordance, split;
    std::vector<mask_ref> gt_masks;  // the target is their union
    std::vector<box> gt_boxes;       // original pixels, inclusive
    std::vector<point> gt_points;    // original pixels
    std::string gt_heatmap;          // optional PNG path (0..255) for KLD/SIM/NSS
    std::string extra_json;          // other top-level fields, kept verbatim as a JSON object ("" if none)
};

enum class coord_space { original, model840 };
const char* coord_space_name(coord_space c);

struct prediction_item {  // one answer item, when the predictions carry them
    std::optional<aff::box> bbox;
    std::optional<aff::point> point;
    std::string affordance;
};

struct prediction {
    std::string id;
    std::optional<std::string> response;  // raw model text
    coord_space coords = coord_space::original;
    bool has_masks = false;  // false: the line carries no `masks` (e.g. responses only)
    std::vector<rle> masks;  // the union is the prediction
    std::vector<prediction_item> items;
    std::string extra_json;
};

// Parse one line. The masks of a prediction are validated (counts sum to H*W).
result<sample> sample_parse(std::string_view line);
result<prediction> prediction_parse(std::string_view line);

// One-line JSON (no trailing newline), fields in a stable order.
std::string sample_to_json(const sample& s);
std::string prediction_to_json(const prediction& p);

// COCO RLE object <-> JSON text: {"size": [H, W], "counts": "..."}; counts may be a compressed
// string or a list of ints on input.
std::string rle_to_json(const rle& r);
result<rle> rle_parse_json(std::string_view text);

}  // namespace aff
