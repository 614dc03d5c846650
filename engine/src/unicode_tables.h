// Private: the Unicode data of the tokenizer (general categories L and N, White_Space, canonical
// combining classes, canonical decompositions), generated into unicode_tables.cpp by
// tools/gen_unicode_tables.py from Python's unicodedata (the version is in k_unicode_version).
// unicode.cpp turns these into fast lookups.
#pragma once

#include <cstddef>
#include <cstdint>

namespace aff::detail {

// A run starts at `first` and lasts until the next run's first; `value` holds for the whole run.
struct unicode_run {
    uint32_t first;
    uint8_t value;
};
// One canonical decomposition cp -> first [second]; second == 0 for singletons. composes == 1 when
// NFC recomposes first + second into cp (a primary composite, not excluded).
struct unicode_decomp {
    uint32_t cp;
    uint32_t first;
    uint32_t second;
    uint8_t composes;
};

// Flags of k_class_runs.
constexpr uint8_t k_uc_letter = 1;        // \p{L}
constexpr uint8_t k_uc_number = 2;        // \p{N}
constexpr uint8_t k_uc_space = 4;         // \s (White_Space)
constexpr uint8_t k_uc_nfc_unstable = 8;  // NFC may change text holding it

extern const char* const k_unicode_version;
extern const unicode_run k_class_runs[];
extern const size_t k_class_runs_size;
extern const unicode_run k_ccc_runs[];
extern const size_t k_ccc_runs_size;
extern const unicode_decomp k_decomp[];  // sorted by cp
extern const size_t k_decomp_size;

}  // namespace aff::detail
