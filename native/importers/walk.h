// walk.h - small filesystem helpers shared by the layout importers (instructpart.cpp, agd20k.cpp,
// umd.cpp) and `affordance validate`: sorted directory listings (so imports are deterministic), path
// pieces, and reading an image's size from its header without decoding the pixels.
// Everything uses the error_code forms of std::filesystem: nothing here throws.
#pragma once

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "aff/geometry.h"
#include "aff/image.h"
#include "aff/status.h"

namespace aff::native::walk {

// Names (not paths) of the entries of `dir` that are folders (`want_dirs`) or regular files, sorted.
// An unreadable or absent folder gives an empty list.
inline std::vector<std::string> list(const std::string& dir, bool want_dirs) {
    std::vector<std::string> out;
    std::error_code ec;
    std::filesystem::directory_iterator it(dir, ec), end;
    for (; !ec && it != end; it.increment(ec)) {
        std::error_code e2;
        const bool is_dir = it->is_directory(e2);
        const bool is_file = it->is_regular_file(e2);
        if (want_dirs ? is_dir : is_file) out.push_back(it->path().filename().string());
    }
    std::sort(out.begin(), out.end());
    return out;
}

// Paths of the regular files under `root` (recursively, at most `max_depth` folders deep) whose file
// name satisfies `keep`, sorted. Symlinked folders are followed.
inline std::vector<std::string> files_under(const std::string& root,
                                            const std::function<bool(const std::string&)>& keep,
                                            int max_depth = 8) {
    std::vector<std::string> out;
    std::error_code ec;
    auto opts = std::filesystem::directory_options::follow_directory_symlink |
                std::filesystem::directory_options::skip_permission_denied;
    std::filesystem::recursive_directory_iterator it(root, opts, ec), end;
    for (; !ec && it != end; it.increment(ec)) {
        std::error_code e2;
        if (it->is_directory(e2)) {
            if (it.depth() >= max_depth) it.disable_recursion_pending();
            continue;
        }
        if (!it->is_regular_file(e2)) continue;
        const std::string name = it->path().filename().string();
        if (keep(name)) out.push_back(it->path().string());
    }
    std::sort(out.begin(), out.end());
    return out;
}

// Folders under `root` (root included, at most `max_depth` deep) named `name`, sorted.
inline std::vector<std::string> dirs_named(const std::string& root, const std::string& name,
                                           int max_depth = 4) {
    std::vector<std::string> out;
    std::error_code ec;
    if (std::filesystem::path(root).filename() == name) out.push_back(root);
    auto opts = std::filesystem::directory_options::follow_directory_symlink |
                std::filesystem::directory_options::skip_permission_denied;
    std::filesystem::recursive_directory_iterator it(root, opts, ec), end;
    for (; !ec && it != end; it.increment(ec)) {
        std::error_code e2;
        if (!it->is_directory(e2)) continue;
        if (it->path().filename() == name) {
            out.push_back(it->path().string());
            it.disable_recursion_pending();  // not inside a match
        } else if (it.depth() >= max_depth) {
            it.disable_recursion_pending();
        }
    }
    std::sort(out.begin(), out.end());
    return out;
}

inline std::string file_name(const std::string& path) {
    return std::filesystem::path(path).filename().string();
}
inline std::string parent(const std::string& path) {
    return std::filesystem::path(path).parent_path().string();
}
// The file name without its last extension ("a/b.c.jpg" -> "b.c").
inline std::string stem(const std::string& path) {
    return std::filesystem::path(path).stem().string();
}
inline std::string extension_lower(const std::string& path) {
    std::string e = std::filesystem::path(path).extension().string();
    for (char& c : e) c = char(std::tolower(static_cast<unsigned char>(c)));
    return e;
}
inline bool ends_with(const std::string& s, const std::string& tail) {
    return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}
inline bool is_image_name(const std::string& name) {
    const std::string e = extension_lower(name);
    return e == ".jpg" || e == ".jpeg" || e == ".png" || e == ".bmp";
}
inline std::string absolute(const std::string& path) {
    std::error_code ec;
    auto p = std::filesystem::absolute(path, ec);
    return ec ? path : p.lexically_normal().string();
}

// An image's width and height from its header (stb_image's info, no pixel decoding). Reads the first
// 256 KiB, and the whole file only when the header lies further in (JPEG with large EXIF blocks).
inline result<extent> probe_image_file(const std::string& path) {
    FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) {
        error e = make_error(errc::io_error, "cannot open the image");
        e.file = path;
        return e;
    }
    std::string head(size_t(256) << 10, '\0');
    size_t n = std::fread(head.data(), 1, head.size(), f);
    head.resize(n);
    result<extent> r = image_probe(reinterpret_cast<const uint8_t*>(head.data()), head.size());
    if (!r && n == (size_t(256) << 10)) {
        char buf[1 << 16];
        size_t k;
        while ((k = std::fread(buf, 1, sizeof buf, f)) > 0) head.append(buf, k);
        r = image_probe(reinterpret_cast<const uint8_t*>(head.data()), head.size());
    }
    std::fclose(f);
    if (!r) {
        error e = r.error();
        e.file = path;
        return e;
    }
    return r;
}

}  // namespace aff::native::walk
