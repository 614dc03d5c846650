// word_vectors.h - word2vec vectors (text and binary formats) and gensim's cosine.
//
// Formats (as gensim's load_word2vec_format reads them): a header line "<count> <dim>", then one word
// per entry: text format "word v1 v2 ... vd\n"; binary format "word " followed by dim little-endian
// float32 values (and an optional '\n'). The GoogleNews 300-d binary holds 3,000,000 words (3.6 GB):
// it is streamed in fixed-size chunks, never held as text, and a `keep` filter lets a caller load only
// the words it needs (the CLI collects them from its input first: memory then grows with the words
// used, not with the file).
//
// Similarity is computed as gensim's KeyedVectors.similarity = dot(unitvec(v1), unitvec(v2)) on the
// float32 vectors. ref: gensim 4.2 matutils.unitvec: its blas_nrm2/blas_scal are the float64 BLAS
// routines (dnrm2/dscal, picked by a float64 template array), so each unit vector is
// float32(double(x_i) * (1.0 / ||x||_2)) with the norm in float64; a zero (or NaN) norm leaves the
// vector as it is. The dot product of the two float32 unit vectors is accumulated in float64 and
// rounded to float32 (numpy calls BLAS sdot: Debian's reference BLAS sums in float32, OpenBLAS in
// float32 SIMD lanes, so the last float32 bit can differ: |diff| <= 1e-6, a threshold decision
// differs only within that of 0.8).
//
// Entries (gensim's reader): words are raw bytes (UTF-8 expected, case-sensitive, not validated);
// binary words run up to the first space with leading '\n's dropped; a text line is right-stripped of
// ASCII whitespace and split on single spaces, each value parsed as a float64 and rounded to float32
// (as numpy's float32(str) does). A repeated word keeps its first vector. Storage: one contiguous
// float32 block (rows in file order) plus a compact open-addressing index over one string of words.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "aff/similarity.h"
#include "aff/status.h"

namespace aff {

// Pulls bytes: fills up to `size` bytes into `buf`, returns how many (0 at the end), or -1 on error.
using byte_reader = std::function<int64_t(char* buf, size_t size)>;

struct word_vectors_options {
    bool binary = true;                         // the format (the CLI detects it from the file)
    const std::unordered_set<std::string>* keep = nullptr;  // load only these words (null: all)
    int64_t limit = -1;  // read only this many entries (-1: all); as gensim's `if limit:`, 0 also means all
    std::function<void(int64_t done, int64_t total)> progress;  // called now and then
};

class word_vectors final : public word_similarity {
public:
    int dim() const { return dim_; }
    int64_t file_count() const { return file_count_; }  // entries the header announced
    size_t size() const { return rows_; }               // words loaded
    // Bytes held: the vector block, the words, the index (allocated capacity, not just used).
    size_t memory_bytes() const;
    // The float32 vector of a word, or nullptr.
    const float* vector(std::string_view word) const;
    std::optional<double> similarity(std::string_view a, std::string_view b) const override;
    bool contains(std::string_view word) const override { return vector(word) != nullptr; }
    const char* name() const override { return "word2vec"; }

    // Loads from a reader; errors name the entry number and what was wrong.
    static result<std::unique_ptr<word_vectors>> load(const byte_reader& read, const word_vectors_options& opt);

    // The word of row r (rows are in file order), r < size().
    std::string_view word(size_t r) const;

private:
    struct free_deleter {
        void operator()(float* p) const;
    };
    int dim_ = 0;
    int64_t file_count_ = 0;
    // size() * dim_ values; malloc'd so that an impossible reservation fails as an error (no exception)
    // and the unused tail of a reservation is given back with realloc. Unit rows are computed on demand.
    std::unique_ptr<float[], free_deleter> data_;
    size_t rows_ = 0, capacity_rows_ = 0;
    std::string words_;                 // every loaded word, concatenated
    std::vector<uint64_t> word_end_;    // row r's word is words_[word_end_[r-1] (0 for r = 0), word_end_[r])
    std::vector<uint32_t> slots_;       // open addressing, linear probing: row + 1, 0 = empty; size 2^k
    std::vector<double> inv_norm_;      // 1 / L2 norm of each row (float64), computed once after loading
    size_t find_row(std::string_view word) const;  // row or SIZE_MAX
    void grow_slots(size_t min_rows);
    void insert_row(std::string_view word, size_t row);
    friend struct word_vectors_loader;
};

// Guesses a word2vec file's format from its first bytes (the header line and at least the start of
// the first entry): false (text) when the first entry's bytes after its word, up to the end of its
// line, are all characters of decimal numbers (digits, + - . e E, "inf"/"nan" letters, spaces, \t \r)
// with at least one digit; true (binary) otherwise. A binary vector's 4 * dim raw bytes pass that test
// only by chance (for dim = 1 about 1 in 5,000): callers let users override the guess.
bool word_vectors_detect_binary(std::string_view head);

// gensim's cosine of two float32 vectors (see the header comment).
float cosine_gensim(const float* a, const float* b, int dim);

}  // namespace aff
