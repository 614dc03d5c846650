#include "aff/status.h"

namespace aff {

const char* errc_name(errc code) {
    switch (code) {
        case errc::ok: return "ok";
        case errc::invalid_argument: return "invalid_argument";
        case errc::parse_error: return "parse_error";
        case errc::missing_field: return "missing_field";
        case errc::wrong_type: return "wrong_type";
        case errc::invalid_rle: return "invalid_rle";
        case errc::size_mismatch: return "size_mismatch";
        case errc::unknown_id: return "unknown_id";
        case errc::duplicate_id: return "duplicate_id";
        case errc::io_error: return "io_error";
        case errc::unsupported: return "unsupported";
    }
    return "unknown";
}

std::string error_string(const error& e) {
    std::string s;
    if (!e.file.empty()) s += e.file;
    if (e.line > 0) s += (s.empty() ? "line " : ":") + std::to_string(e.line);
    if (e.column >= 0) s += (s.empty() ? "column " : ":") + std::to_string(e.column + 1);
    if (!s.empty()) s += ": ";
    if (!e.field.empty()) s += "field '" + e.field + "': ";
    s += e.message;
    s += " [";
    s += errc_name(e.code);
    s += "]";
    return s;
}

}  // namespace aff
