// Private: UTF-8 decoding, character classes and NFC over the generated tables (unicode_tables.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "unicode_tables.h"

namespace aff::detail {

// A byte that does not start a valid UTF-8 sequence decodes to k_invalid_cp with length 1.
constexpr uint32_t k_invalid_cp = 0xFFFFFFFFu;

// Decodes the code point at text[i]; `len` gets its byte length (1..4). Overlong forms, surrogates
// and values above U+10FFFF are invalid.
uint32_t utf8_next(std::string_view text, size_t i, size_t& len);
void utf8_append(std::string& out, uint32_t cp);

// Flags of k_class_runs (k_uc_letter, ...); 0 for k_invalid_cp.
uint8_t unicode_flags(uint32_t cp);
uint8_t unicode_ccc(uint32_t cp);

// NFC of `text`; bytes that are not valid UTF-8 stay where they are and block composition.
std::string unicode_nfc(std::string_view text);
// True when text holds no NFC-unstable character (then NFC leaves it unchanged).
bool unicode_nfc_quick(std::string_view text);

// UTF-8 of `bytes` with U+FFFD for each maximal invalid subsequence (Unicode's recommended practice,
// as Python's errors="replace" and Rust's from_utf8_lossy do).
std::string utf8_lossy(std::string_view bytes);

}  // namespace aff::detail
