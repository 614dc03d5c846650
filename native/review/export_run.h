// export_run.h - POST /api/export: the curated export (docs/formats.md "Curated export") of the dataset
// under review, with the server's replayed journal, in-process (io/export.h).
#pragma once

#include <string>

#include "aff/review.h"
#include "aff/status.h"

namespace aff::native {

struct export_request {
    std::string data, pred, out, format;  // format: coco | png | easyr1 | reasonaff
    std::string journal;                  // DATA/review/decisions.jsonl (named in the manifest)
    const review_state* state = nullptr;  // the decisions to curate with (not owned)
    bool overwrite = true;
};

// Runs the export; returns its report (OUT/export.json's text). Errors carry what the export said.
result<std::string> export_run(const export_request& r);

}  // namespace aff::native
