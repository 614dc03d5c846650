// files.h - file access for the native layer: whole-file reads, JSONL line iteration with line
// numbers, and atomic writes (write to a temporary, fsync, rename) so that a crash never leaves a
// half-written output in place of a good one.
#pragma once

#include <functional>
#include <string>
#include <string_view>

#include "aff/status.h"

namespace aff::native {

result<std::string> file_read(const std::string& path);
// Writes `data` to `path` atomically. The directory must exist.
status file_write_atomic(const std::string& path, std::string_view data);
bool file_exists(const std::string& path);
bool dir_exists(const std::string& path);
status make_dirs(const std::string& path);
std::string path_join(const std::string& dir, const std::string& rel);

// Calls fn(line_number (1-based), line) for every non-blank line; CRLF endings are accepted.
// Stops early when fn returns false.
void for_each_line(std::string_view text, const std::function<bool(int64_t, std::string_view)>& fn);

}  // namespace aff::native
