// export.h - `affordance export` as a function: a dataset (its GT, or a predictions file's masks) in
// the formats other tools read, and, when a review decisions journal exists, the CURATED dataset: only
// the samples aff::curate() keeps, with the fixed masks in place of the predictions.
// docs/formats.md "Exporting" and "Curated export" describe every file written.
//
//   aff::native::export_options o;
//   o.data = "ds"; o.pred = "ds/segmented.jsonl"; o.out = "ds/review/export-coco"; o.format = "coco";
//   auto r = aff::native::export_dataset(o);      // curated: ds/review/decisions.jsonl exists
//   if (!r) { ... r.error() ... } else { r->exported, r->left_out, r->manifest_json }
//
// The review server calls it in-process (quiet, and `state` set to its replayed journal).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "aff/review.h"
#include "aff/status.h"

namespace aff::native {

inline constexpr int export_format_version = 1;

struct export_options {
    std::string data;    // dataset folder (samples.jsonl)
    std::string pred;    // predictions file ("" : export / review the GT)
    std::string out;     // output folder (created if missing; never the dataset folder)
    std::string format;  // coco | png | easyr1 | reasonaff
    // The review decisions: "" = DATA/review/decisions.jsonl when it exists (else a plain export);
    // "none" = ignore any journal; anything else = this journal file (it must exist).
    std::string decisions;
    // In-process: curate with this replayed state instead of reading a journal (`decisions` then only
    // names it in the manifest). Not owned; must outlive the call.
    const aff::review_state* state = nullptr;
    bool copy_images = false;  // copy the images into OUT/images instead of linking them
    bool no_images = false;    // write no OUT/images
    bool overwrite = false;    // replace an export already in OUT
    bool skip_bad = false;     // report bad dataset / prediction lines and go on
    bool quiet = false;        // no progress on stderr
};

struct export_report {
    std::string main_file;    // OUT/<instances.json | instructions.jsonl | train.jsonl | reasonaff.jsonl>
    size_t samples = 0;       // in the dataset
    size_t exported = 0;      // written
    size_t not_exported = 0;  // samples - exported
    bool curated = false;     // a journal (or `state`) selected the samples
    std::string decisions;    // the journal used ("" none)
    std::map<std::string, size_t> left_out;  // reason -> samples (docs/formats.md "Curated export")
    std::vector<std::string> problems;       // every problem, as in export.json
    std::string manifest_json;               // OUT/export.json's text
};

// Writes the export. Errors (the dataset, the predictions or the journal cannot be read, OUT is not
// usable, nothing to export) name the file and say what to do; problems with single samples are
// reported in the result and never fatal.
result<export_report> export_dataset(const export_options& o);

}  // namespace aff::native
