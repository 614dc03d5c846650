// status.h - errors at the engine's IO and parse boundaries.
//
// The engine never throws across its API (wasm aborts on throw unless built with -fexceptions).
// Functions that can fail on bad input return `result<T>`: either a value or an `error` that carries
// a stable code, a message, and a position (file, 1-based line, 0-based byte column, field name).
// Bugs (broken invariants) are asserts, which stay on in every build.
//
//   aff::result<aff::rle> r = aff::rle_from_string(text, h, w);
//   if (!r) { std::fprintf(stderr, "%s\n", aff::error_string(r.error()).c_str()); return 1; }
//   aff::rle mask = std::move(r.value());
#pragma once

#include <cassert>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>

namespace aff {

// Stable error codes: their names appear in messages and JSON reports; never renumber.
enum class errc : int {
    ok = 0,
    invalid_argument = 1,  // a caller-supplied value is out of range
    parse_error = 2,       // text is not valid JSON (or not the expected syntax)
    missing_field = 3,     // a required JSON field is absent
    wrong_type = 4,        // a JSON field has the wrong type or shape
    invalid_rle = 5,       // RLE counts do not sum to H*W, bad characters, negative counts...
    size_mismatch = 6,     // two masks/maps that must agree in size do not
    unknown_id = 7,        // a prediction names a sample id the dataset lacks
    duplicate_id = 8,      // an id appears twice
    io_error = 9,          // a file could not be read or written (native layer)
    unsupported = 10,      // valid input this version does not handle
};

const char* errc_name(errc code);  // "invalid_rle", ...

struct error {
    errc code = errc::ok;
    std::string message;  // what was wrong and what to do
    std::string file;     // file the input came from ("" when unknown)
    int64_t line = 0;     // 1-based line (JSONL line) or 0 when not applicable
    int64_t column = -1;  // 0-based byte offset within the line/text, -1 when unknown
    std::string field;    // JSON path of the offending field, e.g. "gt.masks[1].counts"
};

// "file:line:col: field 'x': message [code]" with absent parts left out; the column is printed
// 1-based (editors' convention) and "line N" stands alone when there is no file.
std::string error_string(const error& e);

inline error make_error(errc code, std::string message, std::string field = {}) {
    error e;
    e.code = code;
    e.message = std::move(message);
    e.field = std::move(field);
    return e;
}

// A value or an error. Minimal on purpose: has_value / operator bool / value() / error().
template <class T>
class result {
public:
    result(T value) : value_(std::move(value)) {}          // NOLINT: implicit by design
    result(aff::error err) : error_(std::move(err)) { assert(error_.code != errc::ok); }  // NOLINT
    bool has_value() const { return value_.has_value(); }
    explicit operator bool() const { return has_value(); }
    T& value() { assert(has_value()); return *value_; }
    const T& value() const { assert(has_value()); return *value_; }
    T* operator->() { return &value(); }
    const T* operator->() const { return &value(); }
    T& operator*() { return value(); }
    const T& operator*() const { return value(); }
    const aff::error& error() const { assert(!has_value()); return error_; }
    aff::error& error() { assert(!has_value()); return error_; }

private:
    std::optional<T> value_;
    aff::error error_;
};

// For operations that produce no value.
struct ok_t {};
using status = result<ok_t>;
inline status ok() { return ok_t{}; }

}  // namespace aff
