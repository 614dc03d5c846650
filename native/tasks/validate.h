// validate.h - the validate task: checks a dataset folder (format v1, docs/formats.md) and groups what
// it finds by kind, each with every place it occurs and what to do; `affordance validate` prints it.
//
// Use:
//   tasks::validate_options o;  o.data = "data/sample";
//   tasks::progress_capture p;
//   aff::result<tasks::validate_report> r = tasks::validate_run(o, p);
//   if (r && r->errors == 0) ...   // usable for eval/derive
// Conventions: errors are what eval/derive cannot use (bad lines, duplicate ids, missing or mis-sized
// images, masks, heat maps, boxes and points outside the image); warnings are usable data (empty GT
// masks, samples without GT). A task failure (no folder, no samples.jsonl, a newer format) is not a
// problem list: it is emitted on `p` and returned.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "aff/status.h"
#include "tasks/progress.h"

namespace aff::tasks {

struct validate_options {
    std::string data;
    int examples = 5;  // places per kind in the JSON report
    int threads = 0;   // 0: all cores
};

// One kind of problem: every place it occurs ("samples.jsonl:12 'id': ..."), in input order.
struct validate_group {
    std::string key, title, todo;
    bool error = true;  // false: a warning
    std::vector<std::string> where;
};

struct validate_report {
    int64_t lines = 0;
    size_t samples = 0;  // parsed
    int64_t errors = 0, warnings = 0;
    std::vector<validate_group> groups;  // the errors' kinds, then the warnings', in a fixed order
    nlohmann::ordered_json json;         // the report file's object (format affordance-studio/validate v1)
};

result<validate_report> validate_run(const validate_options& o, progress& p);

}  // namespace aff::tasks
