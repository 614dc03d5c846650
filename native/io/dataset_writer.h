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
#include <vector>

#include "aff/dataset.h"
#include "aff/status.h"

namespace aff::native {

struct writer_options {
    std::string name;             // dataset.json "name"
    std::string source;           // dataset.json "source" (e.g. "instructpart: /data/InstructPart")
    bool link_images = true;      // symlink images (false: copy)
    // Addition (import): links are RELATIVE (images/x.jpg -> ../../src/x.jpg), so that the source and the
    // dataset can move together, and an image on another file system than the dataset is copied
    // instead of linked. Off: absolute links to the canonical path (derive, export).
    bool relative_links = false;
    bool allow_no_image = false;  // addition: a sample without an image ("image": "") is accepted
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
    // Addition: how the images were placed: absolute links, relative links, copies.
    int64_t images_linked() const { return linked_; }
    int64_t images_linked_relative() const { return linked_relative_; }
    int64_t images_copied() const { return copied_; }
    // Addition: undoes what this writer created in its folder (the images it placed, images/ and the folder
    // itself when open() created them and they are empty afterwards); files that were there before are
    // left alone. For a run that fails before finish().
    void discard();
    const std::string& dir() const { return dir_; }

private:
    std::string dir_;
    writer_options opt_;
    std::string lines_;
    std::unordered_set<std::string> ids_;
    std::unordered_map<std::string, std::string> image_names_;  // source path -> images/<name>
    std::unordered_set<std::string> used_names_;
    int64_t count_ = 0;
    int64_t linked_ = 0, linked_relative_ = 0, copied_ = 0;
    std::vector<std::string> created_;  // files and folders this writer created, in order
};

// Addition: puts `source` at `dest`, replacing whatever is there: a symbolic link to the source's
// canonical absolute path (`link`), or a copy. The folder of `dest` must exist. Used by the writer and
// by `affordance export`.
status file_link_or_copy(const std::string& source, const std::string& dest, bool link);

// Addition: how file_place put a file.
enum class placed { linked, linked_relative, copied };
// Like file_link_or_copy; with `relative` the link is relative to dest's folder, and a source on another
// file system than dest is copied (a link there would break when either side is remounted).
status file_place(const std::string& source, const std::string& dest, bool link, bool relative, placed* how);

}  // namespace aff::native
