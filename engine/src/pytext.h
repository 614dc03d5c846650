// Private: Python str semantics the reference reward depends on, on UTF-8 bytes.
//  - py_space_len: length in bytes of the whitespace character at `i` (str.isspace() / regex \s for
//    str patterns: \t \n \v \f \r \x1c-\x1f space \x85 \xa0 \u1680 \u2000-\u200a \u2028 \u2029
//    \u202f \u205f \u3000), or 0.
//  - py_strip: str.strip() with no arguments.
//  - py_len: len() of a str = code points.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace aff::detail {

inline size_t py_space_len(std::string_view s, size_t i) {
    const auto c = uint8_t(s[i]);
    if (c == ' ' || (c >= 0x09 && c <= 0x0d) || (c >= 0x1c && c <= 0x1f)) return 1;
    if (c < 0x80) return 0;
    if (c == 0xc2 && i + 1 < s.size()) {
        const auto d = uint8_t(s[i + 1]);
        return (d == 0x85 || d == 0xa0) ? 2 : 0;
    }
    if (i + 2 < s.size()) {
        const auto d = uint8_t(s[i + 1]), e = uint8_t(s[i + 2]);
        if (c == 0xe1 && d == 0x9a && e == 0x80) return 3;                      // U+1680
        if (c == 0xe2 && d == 0x80 && (e <= 0x8a || e == 0xa8 || e == 0xa9 || e == 0xaf)) return 3;  // U+2000-200A, 2028, 2029, 202F
        if (c == 0xe2 && d == 0x81 && e == 0x9f) return 3;                      // U+205F
        if (c == 0xe3 && d == 0x80 && e == 0x80) return 3;                      // U+3000
    }
    return 0;
}

// Whitespace ending exactly at byte `end` (exclusive): its length, or 0.
inline size_t py_space_len_before(std::string_view s, size_t end) {
    if (end == 0) return 0;
    if (py_space_len(s, end - 1) == 1) return 1;
    if (end >= 2 && py_space_len(s, end - 2) == 2) return 2;
    if (end >= 3 && py_space_len(s, end - 3) == 3) return 3;
    return 0;
}

inline std::string_view py_strip(std::string_view s) {
    size_t b = 0, e = s.size();
    while (b < e) {
        size_t n = py_space_len(s, b);
        if (!n) break;
        b += n;
    }
    while (e > b) {
        size_t n = py_space_len_before(s.substr(0, e), e);
        if (!n) break;
        e -= n;
    }
    return s.substr(b, e - b);
}

inline size_t py_len(std::string_view s) {
    size_t n = 0;
    for (unsigned char c : s) n += (c & 0xc0) != 0x80;
    return n;
}

}  // namespace aff::detail
