// Private: JSON parsing without exceptions, with byte positions, and typed field access that
// reports the field path. nlohmann is an implementation detail of the engine; no public header
// exposes it.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "aff/geometry.h"
#include "aff/status.h"

namespace aff::detail {

using json = nlohmann::json;
using ojson = nlohmann::ordered_json;

// Parses `text` into `out`; on failure the error has code parse_error and the byte column.
status json_parse(std::string_view text, json& out);

// Field access: each returns an error naming `path` when the field is absent (if required) or of
// the wrong type.
status get_string(const json& obj, const char* key, const std::string& path, std::string& out, bool required);
// Accepts a string or an integer (converted to its decimal text).
status get_id(const json& obj, const char* key, const std::string& path, std::string& out);
status get_int(const json& obj, const char* key, const std::string& path, int& out, bool required);
status number_array(const json& v, size_t n, const std::string& path, double* out);

inline std::string join_path(const std::string& base, const std::string& key) {
    return base.empty() ? key : base + "." + key;
}
inline std::string index_path(const std::string& base, size_t i) { return base + "[" + std::to_string(i) + "]"; }
const char* type_name(const json& v);

// Pixel coordinates are written as integers when they are integral (1 rather than 1.0).
template <class J>
J number(double v) {
    if (v == double(int64_t(v)) && v > -9e15 && v < 9e15) return J(int64_t(v));
    return J(v);
}

}  // namespace aff::detail
