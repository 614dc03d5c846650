// dataset_writer.h - writing a dataset folder in format v1: samples.jsonl, dataset.json, and the images
// (linked by default, or copied). Used by the importers, derive, and export.
//
//   dataset_writer w;
//   if (auto s = w.open(out_dir, {.name = "instructpart", .link_images = true}); !s) ...;
//   w.add(sample, "/abs/path/of/source/image.jpg");   // sets sample.image to images/<unique name>
//   w.add_file(relative_path, bytes);                 // e.g. masks/<id>.png, heat maps
//   w.finish();                                       // writes samples.jsonl + dataset.json atomically
//
// Sample ids must be unique (add returns duplicate_id otherwise). Progress is printed to stderr every
// `progress_every` samples when enabled.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>
#include <unordered_set>

#include "aff/dataset.h"
#include "aff/status.h"

namespace aff::native {

struct writer_options {
    std::string name;             // dataset.json "name"
    std::string source;           // dataset.json "source" (e.g. "instructpart: /data/InstructPart")
    bool link_images = true;      // symlink images (false: copy)
    bool progress = true;
    int64_t progress_every = 1000;  // addition: samples between two progress lines on stderr
};

class dataset_writer {
public:
    status open(const std::string& dir, const writer_options& opt);
    // Adds a sample; `source_image` (absolute or relative to the working directory) is linked/copied to
    // images/<name> under the output folder and s.image set accordingly ("" = keep s.image as it is).
    status add(sample s, const std::string& source_image);
    status add_file(const std::string& relative_path, std::string_view bytes);
    status finish();
    int64_t count() const { return count_; }
    const std::string& dir() const { return dir_; }

private:
    std::string dir_;
    writer_options opt_;
    std::string lines_;
    std::unordered_set<std::string> ids_;
    std::unordered_map<std::string, std::string> image_names_;  // source path -> images/<name>
    std::unordered_set<std::string> used_names_;
    int64_t count_ = 0;
};

// Addition: puts `source` at `dest`, replacing whatever is there: a symbolic link to the source's
// canonical absolute path (`link`), or a copy. The folder of `dest` must exist. Used by the writer and
// by `affordance export`.
status file_link_or_copy(const std::string& source, const std::string& dest, bool link);

}  // namespace aff::native
