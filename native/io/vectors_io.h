// vectors_io.h - the similarity backends' data, read from disk (native only): word2vec files (text
// or binary, detected) and Debian's WordNet 3.0 database (wordnet-base, /usr/share/wordnet).
//
//   auto wv = aff::native::word_vectors_load_file("GoogleNews-vectors-negative300.bin", &keep);
//   if (!wv) { std::fprintf(stderr, "%s\n", aff::error_string(wv.error()).c_str()); return 1; }
//   std::optional<double> s = (*wv)->similarity("hold", "grasp");
//
// Errors carry the path in error.file; word2vec errors name the entry ("entry 12 of 3000000") and,
// for text files, the line.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <unordered_set>

#include "aff/status.h"
#include "aff/word_vectors.h"
#include "aff/wordnet.h"

namespace aff::native {

enum class vectors_format {
    detect,  // word_vectors_detect_binary on the file's first 4 MiB (the header is ASCII in both)
    binary,
    text,
};

// Reads a word2vec file in 4 MiB chunks (never whole). `keep`: store only these words (null: all);
// `limit`: read only the first entries (-1 or 0: all, as gensim's limit); `progress(done, total)` is
// called now and then with entry counts. A file that cannot be opened or read is io_error; a bad
// header, a truncated file or a damaged entry is parse_error.
result<std::unique_ptr<word_vectors>> word_vectors_load_file(
    const std::string& path, const std::unordered_set<std::string>* keep = nullptr, int64_t limit = -1,
    const std::function<void(int64_t done, int64_t total)>& progress = {},
    vectors_format format = vectors_format::detect);

// The folder Debian's wordnet-base installs the database into.
inline constexpr const char* kWordnetDefaultDir = "/usr/share/wordnet";

// Reads DIR/{index,data}.{verb,noun}; a missing file is io_error saying to install wordnet-base.
result<std::unique_ptr<wordnet>> wordnet_load_dir(const std::string& dir);
// wordnet_load_dir(kWordnetDefaultDir).
result<std::unique_ptr<wordnet>> wordnet_load_default();

}  // namespace aff::native
