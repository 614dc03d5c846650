#include "io/dataset_writer.h"

#include <sys/stat.h>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "io/files.h"

namespace aff::native {

namespace fs = std::filesystem;

namespace {

error fs_error(errc code, const std::string& path, const std::string& what, const std::error_code& ec) {
    error e = make_error(code, what + ": " + ec.message());
    e.file = path;
    return e;
}

// "mug.png", taken -> "mug-2.png", "mug-3.png", ...
std::string unique_name(const std::string& name, const std::unordered_set<std::string>& used) {
    if (!used.count(name)) return name;
    const fs::path p(name);
    const std::string stem = p.stem().string(), ext = p.extension().string();
    for (int k = 2;; ++k) {
        std::string c = stem + "-" + std::to_string(k) + ext;
        if (!used.count(c)) return c;
    }
}

}  // namespace

status file_link_or_copy(const std::string& source, const std::string& dest, bool link) {
    return file_place(source, dest, link, false, nullptr);
}

status file_place(const std::string& source, const std::string& dest, bool link, bool relative, placed* how) {
    std::error_code ec;
    if (!fs::is_regular_file(source, ec)) {
        error e = make_error(errc::io_error, "image not found (or not a regular file)");
        e.file = source;
        return e;
    }
    // Resolve the source before touching `dest`: the source may be a link that passes through it.
    const fs::path target = fs::canonical(source, ec);
    if (ec) return fs_error(errc::io_error, source, "cannot resolve the image path", ec);
    // Already in place (an output folder that is the source folder): nothing to do, and above all
    // nothing to remove.
    if (!fs::is_symlink(dest, ec) && fs::exists(dest, ec) && fs::equivalent(target, dest, ec)) return ok();
    // Remove what is there first: copying onto a symlink would write through it into its target.
    fs::remove(dest, ec);
    if (ec) return fs_error(errc::io_error, dest, "cannot replace the existing file", ec);
    fs::path link_to = target;
    if (link && relative) {
        // The link is resolved from the folder that holds it, so relative to that folder's real path.
        const fs::path folder = fs::weakly_canonical(fs::absolute(dest, ec).parent_path(), ec);
        struct stat a {
        }, b{};
        const bool same_fs =
            !ec && ::stat(target.c_str(), &a) == 0 && ::stat(folder.c_str(), &b) == 0 && a.st_dev == b.st_dev;
        if (!same_fs) {
            link = false;  // another file system: copy
        } else {
            link_to = target.lexically_relative(folder);
            if (link_to.empty()) link_to = target;
        }
    }
    if (link) {
        fs::create_symlink(link_to, dest, ec);
        if (ec)
            return fs_error(errc::io_error, dest,
                            "cannot create the link (pass --copy on file systems without links)", ec);
        if (how) *how = link_to.is_relative() ? placed::linked_relative : placed::linked;
    } else {
        fs::copy_file(target, dest, fs::copy_options::overwrite_existing, ec);
        if (ec) return fs_error(errc::io_error, dest, "cannot copy the image from " + source, ec);
        if (how) *how = placed::copied;
    }
    return ok();
}

status dataset_writer::open(const std::string& dir, const writer_options& opt) {
    dir_ = dir;
    opt_ = opt;
    lines_.clear();
    ids_.clear();
    image_names_.clear();
    used_names_.clear();
    count_ = 0;
    linked_ = linked_relative_ = copied_ = 0;
    created_.clear();
    {
        // Remember which folders of the path do not exist yet: discard() removes them (if empty).
        std::error_code ec;
        std::vector<std::string> missing;
        for (fs::path p = fs::absolute(dir, ec).lexically_normal(); !p.empty() && !fs::exists(p, ec);
             p = p.parent_path()) {
            missing.push_back(p.string());
            if (p == p.parent_path()) break;
        }
        created_.assign(missing.rbegin(), missing.rend());
    }
    if (status s = make_dirs(dir); !s) return s;
    if (!dir_exists(dir)) {
        error e = make_error(errc::io_error, "the output folder could not be created");
        e.file = dir;
        return e;
    }
    return ok();
}

status dataset_writer::add(sample s, const std::string& source_image) {
    if (s.id.empty()) return make_error(errc::invalid_argument, "a sample needs a non-empty id", "id");
    if (ids_.count(s.id))
        return make_error(errc::duplicate_id, "sample id '" + s.id + "' was already written: ids must be unique", "id");
    if (!source_image.empty()) {
        std::error_code ec;
        fs::path abs = fs::absolute(source_image, ec);
        const std::string key = ec ? source_image : abs.lexically_normal().string();
        auto it = image_names_.find(key);
        if (it != image_names_.end()) {
            s.image = it->second;
        } else {
            const std::string images_dir = path_join(dir_, "images");
            if (used_names_.empty()) {
                if (!dir_exists(images_dir))
                    created_.push_back(fs::absolute(images_dir, ec).lexically_normal().string());
                if (status st = make_dirs(images_dir); !st) return st;
            }
            const std::string name = unique_name(fs::path(source_image).filename().string(), used_names_);
            const std::string dest = path_join(images_dir, name);
            const bool existed = fs::exists(fs::symlink_status(dest, ec));
            placed how = placed::linked;
            if (status st = file_place(source_image, dest, opt_.link_images, opt_.relative_links, &how); !st)
                return st;
            if (!existed) created_.push_back(fs::absolute(dest, ec).lexically_normal().string());
            (how == placed::copied ? copied_ : how == placed::linked_relative ? linked_relative_ : linked_)++;
            used_names_.insert(name);
            s.image = "images/" + name;
            image_names_.emplace(key, s.image);
        }
    }
    if (s.image.empty() && !opt_.allow_no_image)
        return make_error(errc::missing_field, "sample '" + s.id + "' has no image", "image");
    ids_.insert(s.id);
    lines_ += sample_to_json(s);
    lines_ += '\n';
    ++count_;
    if (opt_.progress && opt_.progress_every > 0 && count_ % opt_.progress_every == 0) {
        std::fprintf(stderr, "  %lld samples\n", (long long)count_);
        std::fflush(stderr);
    }
    return ok();
}

status dataset_writer::add_file(const std::string& relative_path, std::string_view bytes) {
    const std::string path = path_join(dir_, relative_path);
    const std::string parent = fs::path(path).parent_path().string();
    std::error_code ec;
    if (!parent.empty() && !dir_exists(parent)) {
        std::vector<std::string> missing;
        for (fs::path p = fs::absolute(parent, ec).lexically_normal(); !p.empty() && !fs::exists(p, ec);
             p = p.parent_path()) {
            missing.push_back(p.string());
            if (p == p.parent_path()) break;
        }
        created_.insert(created_.end(), missing.rbegin(), missing.rend());
        if (status s = make_dirs(parent); !s) return s;
    }
    const bool existed = fs::exists(fs::symlink_status(path, ec));
    if (status s = file_write_atomic(path, bytes); !s) return s;
    if (!existed) created_.push_back(fs::absolute(path, ec).lexically_normal().string());
    return ok();
}

void dataset_writer::discard() {
    std::error_code ec;
    // Newest first: the images, then images/, then the folders open() made.
    for (auto it = created_.rbegin(); it != created_.rend(); ++it) {
        const fs::path p(*it);
        if (fs::is_directory(fs::symlink_status(p, ec))) {
            if (fs::is_empty(p, ec) && !ec) fs::remove(p, ec);
        } else {
            fs::remove(p, ec);
        }
    }
    created_.clear();
}

status dataset_writer::finish() {
    if (status s = file_write_atomic(path_join(dir_, "samples.jsonl"), lines_); !s) return s;
    nlohmann::ordered_json m;
    m["format"] = "affordance-studio/dataset";
    m["version"] = dataset_format_version;
    m["name"] = opt_.name;
    m["source"] = opt_.source;
    m["samples"] = count_;
    if (count_ > 0 && linked_ + linked_relative_ + copied_ == 0 && opt_.allow_no_image)
        m["images"] = "none";
    else
        m["images"] = copied_ > 0 && linked_ + linked_relative_ > 0 ? "mixed"
                      : copied_ > 0 || !opt_.link_images            ? "copied"
                                                                    : "linked";
    if (linked_relative_ > 0) m["links"] = linked_ > 0 ? "relative and absolute" : "relative";
    if (status s = file_write_atomic(path_join(dir_, "dataset.json"), m.dump(2) + "\n"); !s) return s;
    if (opt_.progress) {
        std::fprintf(stderr, "  wrote %lld samples to %s\n", (long long)count_, path_join(dir_, "samples.jsonl").c_str());
        std::fflush(stderr);
    }
    return ok();
}

}  // namespace aff::native
