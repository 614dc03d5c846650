// word_vectors.cpp - streaming word2vec readers (text and binary) and gensim's cosine.
//
// ref: gensim 4.2 models/keyedvectors.py _load_word2vec_format, _word2vec_read_binary,
// _add_bytes_to_kv, _word2vec_read_text, _word2vec_line_to_vector; matutils.unitvec. Behaviour only,
// no code: the header "<count> <dim>" (split on whitespace, two integers), `limit` caps the count
// (`if limit:`, so 0 means no limit), entries are read until `count` have been processed (a shorter
// file is an error, anything after them is ignored), a repeated word keeps its first vector.
#include "aff/word_vectors.h"

#include <version>
#if defined(__cpp_lib_to_chars) && __cpp_lib_to_chars >= 201611L
#include <charconv>
#define AFF_HAVE_FROM_CHARS_DOUBLE 1
#endif

#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>

namespace aff {

namespace {

constexpr size_t kChunk = size_t(4) << 20;      // read size: 4 MiB
constexpr size_t kMaxHeader = 4096;             // a header line longer than this is not a header
constexpr size_t kMaxWord = size_t(1) << 16;    // a binary word longer than this: not word2vec binary
constexpr size_t kMaxLine = size_t(256) << 20;  // a text line longer than this: not word2vec text
constexpr int64_t kMaxDim = int64_t(1) << 24;   // sanity bound on the header's dimension
constexpr int64_t kProgressEvery = 1 << 16;     // entries between progress callbacks
constexpr size_t npos = std::numeric_limits<size_t>::max();

static_assert(std::endian::native == std::endian::little,
              "word2vec binary vectors are little-endian float32; add a byte swap for this target");
static_assert(sizeof(float) == 4 && std::numeric_limits<float>::is_iec559, "float must be IEEE binary32");

uint64_t hash_word(std::string_view w) {
    // std::hash mixed by a Fibonacci multiply so that the high bits (used for the slot) are good.
    return uint64_t(std::hash<std::string_view>{}(w)) * 0x9E3779B97F4A7C15ull;
}

bool is_py_space(char c) {  // bytes.rstrip()/split() whitespace: ASCII space, \t \n \v \f \r
    return c == ' ' || c == '\t' || c == '\n' || c == '\v' || c == '\f' || c == '\r';
}

// Python's float() of a token rounded to float32 the way numpy's float32(str) does (via float64).
// Accepts decimal numbers, inf, infinity and nan (any case), with a sign; not hexadecimal. The whole
// token must be consumed. std::from_chars where the library has it for double (libstdc++; locale-free),
// else strtod (libc++ 13 under Emscripten, whose C locale is fixed): both round correctly.
bool parse_value(const char* b, const char* e, float& out) {
    while (b < e && is_py_space(*b)) ++b;  // float() ignores surrounding whitespace (\t ...)
    while (e > b && is_py_space(e[-1])) --e;
    if (b == e) return false;
    for (const char* p = b; p < e; ++p)
        if (*p == 'x' || *p == 'X' || *p == 'p' || *p == 'P') return false;
    double d = 0;
#if defined(AFF_HAVE_FROM_CHARS_DOUBLE)
    const char* p = b;
    if (*p == '+') {
        ++p;
        if (p == e || *p == '-' || *p == '+') return false;
    }
    const std::from_chars_result fr = std::from_chars(p, e, d);
    if (fr.ec == std::errc::result_out_of_range) {
        // Overflow or underflow (from_chars leaves d alone): strtod gives +-inf or (+-)0 as float() does.
        const std::string t(b, e);
        d = std::strtod(t.c_str(), nullptr);
    } else if (fr.ec != std::errc()) {
        return false;
    }
    if (fr.ptr != e) return false;
#else
    // The token is followed by a byte that stops strtod (whitespace or the NUL sentinel).
    char* end = nullptr;
    d = std::strtod(b, &end);
    if (end != e) return false;
#endif
    // float32 rounding of a float64: out-of-range magnitudes become +-inf (numpy's cast), never UB.
    constexpr double kFltOverflow = 0x1.ffffffp+127;  // FLT_MAX + half an ulp: rounds to inf
    if (std::isnan(d))
        out = std::numeric_limits<float>::quiet_NaN();
    else if (d >= kFltOverflow)
        out = std::numeric_limits<float>::infinity();
    else if (d <= -kFltOverflow)
        out = -std::numeric_limits<float>::infinity();
    else
        out = float(d);
    return true;
}

// Parses Python's int() of a header field: optional sign, decimal digits.
bool parse_int(std::string_view t, int64_t& out) {
    size_t i = 0;
    bool neg = false;
    if (i < t.size() && (t[i] == '+' || t[i] == '-')) neg = t[i++] == '-';
    if (i == t.size()) return false;
    int64_t v = 0;
    for (; i < t.size(); ++i) {
        if (t[i] < '0' || t[i] > '9') return false;
        if (v > (std::numeric_limits<int64_t>::max() - 9) / 10) return false;
        v = v * 10 + (t[i] - '0');
    }
    out = neg ? -v : v;
    return true;
}

// A snippet of file bytes fit for a message: at most `max` bytes, control bytes and bytes that are
// not valid UTF-8 written as \xNN.
std::string shown(std::string_view s, size_t max = 40) {
    std::string out;
    const bool cut = s.size() > max;
    s = s.substr(0, max);
    for (size_t i = 0; i < s.size();) {
        const auto c = static_cast<unsigned char>(s[i]);
        size_t len = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xe ? 3 : (c >> 3) == 0x1e ? 4 : 0;
        bool ok = len > 0 && i + len <= s.size();
        for (size_t k = 1; ok && k < len; ++k) ok = (static_cast<unsigned char>(s[i + k]) >> 6) == 0x2;
        if (ok && len == 1 && (c < 0x20 || c == 0x7f)) ok = false;
        if (!ok) {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\x%02x", c);
            out += buf;
            ++i;
        } else {
            out.append(s.data() + i, len);
            i += len;
        }
    }
    if (cut) out += "...";
    return out;
}

std::string gib(uint64_t bytes) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f GiB", double(bytes) / double(uint64_t(1) << 30));
    return buf;
}

}  // namespace

void word_vectors::free_deleter::operator()(float* p) const {
    std::free(p);
}

std::string_view word_vectors::word(size_t r) const {
    assert(r < rows_);
    const size_t b = r == 0 ? 0 : size_t(word_end_[r - 1]);
    return std::string_view(words_).substr(b, size_t(word_end_[r]) - b);
}

size_t word_vectors::find_row(std::string_view w) const {
    if (slots_.empty()) return npos;
    const size_t mask = slots_.size() - 1;
    const int shift = 64 - std::countr_zero(slots_.size());
    size_t i = shift >= 64 ? 0 : size_t(hash_word(w) >> shift) & mask;
    for (;;) {
        const uint32_t s = slots_[i];
        if (s == 0) return npos;
        if (word(s - 1) == w) return s - 1;
        i = (i + 1) & mask;
    }
}

void word_vectors::insert_row(std::string_view w, size_t row) {
    const size_t mask = slots_.size() - 1;
    const int shift = 64 - std::countr_zero(slots_.size());
    size_t i = shift >= 64 ? 0 : size_t(hash_word(w) >> shift) & mask;
    while (slots_[i] != 0) i = (i + 1) & mask;
    slots_[i] = uint32_t(row + 1);
}

void word_vectors::grow_slots(size_t min_rows) {
    // Load factor at most 1/2.
    size_t n = 16;
    while (n / 2 < min_rows) n *= 2;
    if (n <= slots_.size()) return;
    slots_.assign(n, 0);
    for (size_t r = 0; r < rows_; ++r) insert_row(word(r), r);
}

const float* word_vectors::vector(std::string_view w) const {
    const size_t r = find_row(w);
    return r == npos ? nullptr : data_.get() + r * size_t(dim_);
}

size_t word_vectors::memory_bytes() const {
    return sizeof(*this) + capacity_rows_ * size_t(dim_) * sizeof(float) + words_.capacity() +
           word_end_.capacity() * sizeof(uint64_t) + slots_.capacity() * sizeof(uint32_t) +
           inv_norm_.capacity() * sizeof(double);
}

namespace {
double inverse_norm(const float* v, int dim);
float unit_dot(const float* a, double ia, const float* b, double ib, int dim);
}  // namespace

std::optional<double> word_vectors::similarity(std::string_view a, std::string_view b) const {
    const size_t ra = find_row(a), rb = find_row(b);
    if (ra == npos || rb == npos) return std::nullopt;
    const float* va = data_.get() + ra * size_t(dim_);
    const float* vb = data_.get() + rb * size_t(dim_);
    if (inv_norm_.size() == rows_) return double(unit_dot(va, inv_norm_[ra], vb, inv_norm_[rb], dim_));
    return double(cosine_gensim(va, vb, dim_));
}

namespace {

// 1 / ||v||_2 with the norm in float64 (gensim's dnrm2), or 1 when the norm is not > 0 (unitvec then
// returns the vector unchanged, and float32(double(x) * 1.0) == x).
double inverse_norm(const float* v, int dim) {
    double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
    int i = 0;
    for (; i + 4 <= dim; i += 4) {
        s0 += double(v[i]) * double(v[i]);
        s1 += double(v[i + 1]) * double(v[i + 1]);
        s2 += double(v[i + 2]) * double(v[i + 2]);
        s3 += double(v[i + 3]) * double(v[i + 3]);
    }
    for (; i < dim; ++i) s0 += double(v[i]) * double(v[i]);
    const double norm = std::sqrt((s0 + s1) + (s2 + s3));
    return norm > 0.0 ? 1.0 / norm : 1.0;
}

}  // namespace

float cosine_gensim(const float* a, const float* b, int dim) {
    assert(dim >= 0);
#if defined(__GNUC__) || defined(__clang__)
    // Two rows of a multi-GB table are usually not cached: ask for all their cache lines at once, so
    // that the misses overlap instead of costing one memory latency each (a no-op under wasm).
    for (int i = 0; i < dim; i += 16) {
        __builtin_prefetch(a + i);
        __builtin_prefetch(b + i);
    }
#endif
    return unit_dot(a, inverse_norm(a, dim), b, inverse_norm(b, dim), dim);
}

namespace {

float unit_dot(const float* a, double ia, const float* b, double ib, int dim) {
    // Unit components: float32(double(x) * inv) (dscal in float64, then .astype(float32)). Products of
    // two float32 values are exact in float64; four partial sums in a fixed order, so the result is
    // the same natively and in wasm.
    auto u = [](float x, double inv) { return double(float(double(x) * inv)); };
    double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
    int i = 0;
    for (; i + 4 <= dim; i += 4) {
        s0 += u(a[i], ia) * u(b[i], ib);
        s1 += u(a[i + 1], ia) * u(b[i + 1], ib);
        s2 += u(a[i + 2], ia) * u(b[i + 2], ib);
        s3 += u(a[i + 3], ia) * u(b[i + 3], ib);
    }
    for (; i < dim; ++i) s0 += u(a[i], ia) * u(b[i], ib);
    return float((s0 + s1) + (s2 + s3));
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// The loader: a refillable window over the reader's bytes.

struct word_vectors_loader {
    const byte_reader& read;
    const word_vectors_options& opt;
    std::vector<char> buf;  // buf[begin, end) holds unread bytes; buf[end] is a NUL sentinel
    size_t begin = 0, end = 0;
    uint64_t offset = 0;  // file offset of buf[begin]
    bool eof = false, failed = false;
    std::string scratch;  // reused for `keep` lookups

    word_vectors_loader(const byte_reader& r, const word_vectors_options& o) : read(r), opt(o) {
        buf.resize(kChunk + 1);
        buf[0] = 0;
    }

    size_t avail() const { return end - begin; }

    // Reads until at least `need` bytes are available or the input ends; false on a reader error.
    bool fill(size_t need) {
        while (avail() < need && !eof) {
            if (begin > 0) {  // move the unread tail (less than one entry) to the front
                std::memmove(buf.data(), buf.data() + begin, avail());
                end -= begin;
                begin = 0;
            }
            if (buf.size() < need + 1)
                buf.resize(std::max(need, 2 * (buf.size() - 1)) + 1);  // a larger entry
            const size_t room = buf.size() - 1 - end;
            const int64_t n = read(buf.data() + end, std::min(room, kChunk));
            if (n < 0 || size_t(n) > room) {
                failed = true;
                return false;
            }
            if (n == 0) eof = true;
            end += size_t(n);
            buf[end] = 0;
        }
        return true;
    }

    void consume(size_t n) {
        begin += n;
        offset += n;
    }

    // Finds byte c at or after begin + from, reading more as needed, at most `max` bytes from begin.
    // Returns the position relative to begin, or npos (input ended, limit hit, or reader error).
    size_t find(char c, size_t from, size_t max) {
        size_t scanned = from;
        for (;;) {
            const char* p =
                static_cast<const char*>(std::memchr(buf.data() + begin + scanned, c, avail() - scanned));
            if (p) return size_t(p - (buf.data() + begin));
            scanned = avail();
            if (eof || scanned >= max) return npos;
            if (!fill(avail() + 1)) return npos;
        }
    }
};

result<std::unique_ptr<word_vectors>> word_vectors::load(const byte_reader& read,
                                                         const word_vectors_options& opt) {
    word_vectors_loader in(read, opt);
    auto reader_failed = [&](const std::string& where) {
        return make_error(errc::io_error, "reading failed " + where + ": check the file and the disk");
    };

    // Header.
    const size_t nl = in.find('\n', 0, kMaxHeader);
    if (in.failed) return reader_failed("in the header");
    size_t header_len = nl == npos ? in.avail() : nl;
    if (nl == npos && (!in.eof || header_len == 0 || header_len > kMaxHeader)) {
        return make_error(errc::parse_error,
                          header_len == 0 ? "the file is empty: expected a word2vec header \"<count> <dim>\""
                                          : "no header line \"<count> <dim>\" within the first 4096 bytes: "
                                            "not a word2vec file");
    }
    std::string_view header(in.buf.data() + in.begin, header_len);
    std::vector<std::string_view> fields;
    for (size_t i = 0; i < header.size();) {
        while (i < header.size() && is_py_space(header[i])) ++i;
        size_t j = i;
        while (j < header.size() && !is_py_space(header[j])) ++j;
        if (j > i) fields.push_back(header.substr(i, j - i));
        i = j;
    }
    int64_t count = 0, dim = 0;
    if (fields.size() != 2 || !parse_int(fields[0], count) || !parse_int(fields[1], dim) || count < 0 ||
        dim < 1 || dim > kMaxDim) {
        error e =
            make_error(errc::parse_error,
                       "bad header \"" + shown(header, 80) +
                           "\": expected \"<count> <dim>\" (two integers, count >= 0, 1 <= dim <= 16777216): "
                           "not a word2vec file, or a file without a header");
        e.line = 1;
        return e;
    }
    in.consume(nl == npos ? header_len : header_len + 1);

    int64_t total = count;
    if (opt.limit > 0) total = std::min(total, opt.limit);

    auto wv = std::make_unique<word_vectors>();
    wv->dim_ = int(dim);
    wv->file_count_ = count;

    // One contiguous block, reserved once: every entry (or at most every kept word).
    uint64_t reserve_rows = uint64_t(total);
    if (opt.keep) reserve_rows = std::min<uint64_t>(reserve_rows, opt.keep->size());
    const uint64_t row_bytes = uint64_t(dim) * sizeof(float);
    if (reserve_rows > 0) {
        const uint64_t bytes = reserve_rows * row_bytes;
        void* p = nullptr;
        if (bytes / row_bytes == reserve_rows && bytes <= uint64_t(std::numeric_limits<size_t>::max()) &&
            reserve_rows < uint64_t(std::numeric_limits<uint32_t>::max()))
            p = std::malloc(size_t(bytes));
        if (!p) {
            error e = make_error(errc::unsupported,
                                 "the header announces " + std::to_string(total) + " x " +
                                     std::to_string(dim) + " vectors (" + gib(bytes) +
                                     "), more memory than can be allocated here: load only the words needed "
                                     "(keep) or fewer entries (limit)");
            e.line = 1;
            return e;
        }
        wv->data_.reset(static_cast<float*>(p));
        wv->capacity_rows_ = size_t(reserve_rows);
        wv->grow_slots(size_t(reserve_rows));
        wv->word_end_.reserve(size_t(reserve_rows));
        if (!opt.keep) wv->words_.reserve(size_t(std::min<uint64_t>(reserve_rows * 12, uint64_t(1) << 30)));
    }

    auto keep_word = [&](std::string_view w) {
        if (!opt.keep) return true;
        in.scratch.assign(w.data(), w.size());
        return opt.keep->count(in.scratch) != 0;
    };
    auto add = [&](std::string_view w, const char* raw, const float* vals) {
        if (!keep_word(w) || wv->find_row(w) != npos) return;  // not wanted, or a repeat: first one wins
        assert(wv->rows_ < wv->capacity_rows_);
        float* dst = wv->data_.get() + wv->rows_ * size_t(dim);
        if (raw)
            std::memcpy(dst, raw, size_t(row_bytes));
        else
            std::memcpy(dst, vals, size_t(row_bytes));
        wv->words_.append(w.data(), w.size());
        wv->word_end_.push_back(wv->words_.size());
        wv->insert_row(w, wv->rows_);
        ++wv->rows_;
    };
    auto entry_where = [&](int64_t e) {
        return "entry " + std::to_string(e + 1) + " of " + std::to_string(total);
    };
    auto truncated = [&](int64_t e, const std::string& what) {
        error err = make_error(errc::parse_error,
                               entry_where(e) + " (byte offset " + std::to_string(in.offset) + "): " + what +
                                   ": the file is truncated, or its header count (" + std::to_string(count) +
                                   ") is wrong; get a complete copy of the file");
        return err;
    };

    std::vector<float> vals;
    if (!opt.binary) vals.resize(size_t(dim));
    for (int64_t e = 0; e < total; ++e) {
        if (opt.progress && e % kProgressEvery == 0) opt.progress(e, total);
        if (opt.binary) {
            const size_t sp = in.find(' ', 0, kMaxWord);
            if (in.failed) return reader_failed("in " + entry_where(e));
            if (sp == npos) {
                if (in.eof && in.avail() <= kMaxWord)
                    return truncated(e, in.avail() == 0 ? "the file ends before the entry"
                                                        : "the file ends inside the entry's word");
                error err = make_error(errc::parse_error,
                                       entry_where(e) + " (byte offset " + std::to_string(in.offset) +
                                           "): no space within " + std::to_string(kMaxWord) +
                                           " bytes, so no word: this is not a word2vec binary file (if it is "
                                           "text, say so)");
                return err;
            }
            const size_t need = sp + 1 + size_t(row_bytes);
            if (!in.fill(need)) return reader_failed("in " + entry_where(e));
            if (in.avail() < need)
                return truncated(e, "the file ends inside the entry's vector (" + std::to_string(row_bytes) +
                                        " bytes expected, " + std::to_string(in.avail() - sp - 1) + " left)");
            std::string_view w(in.buf.data() + in.begin, sp);
            while (!w.empty() && w.front() == '\n') w.remove_prefix(1);
            add(w, in.buf.data() + in.begin + sp + 1, nullptr);
            in.consume(need);
        } else {
            size_t eol = in.find('\n', 0, kMaxLine);
            if (in.failed) return reader_failed("in " + entry_where(e));
            size_t line_len = eol;
            if (eol == npos) {
                if (!in.eof) {
                    error err = make_error(errc::parse_error, entry_where(e) + ": a line longer than " +
                                                                  std::to_string(kMaxLine >> 20) +
                                                                  " MiB: this is not a word2vec text file");
                    err.line = e + 2;
                    return err;
                }
                if (in.avail() == 0) {
                    error err = truncated(e, "the file ends before the entry");
                    err.line = e + 2;
                    return err;
                }
                line_len = in.avail();  // the last line, without '\n'
            }
            const char* lb = in.buf.data() + in.begin;
            const char* le = lb + line_len;
            while (le > lb && is_py_space(le[-1])) --le;
            const char* sp = static_cast<const char*>(std::memchr(lb, ' ', size_t(le - lb)));
            std::string_view w(lb, size_t((sp ? sp : le) - lb));
            int64_t n = 0;
            bool bad = false;
            size_t bad_col = 0;
            if (sp) {
                for (const char* p = sp + 1;;) {
                    const char* q = static_cast<const char*>(std::memchr(p, ' ', size_t(le - p)));
                    const char* te = q ? q : le;
                    if (n < dim && !bad) {
                        if (!parse_value(p, te, vals[size_t(n)])) {
                            bad = true;
                            bad_col = size_t(p - lb);
                        }
                    }
                    ++n;
                    if (!q) break;
                    p = q + 1;
                }
            }
            if (n != dim) {
                error err = make_error(errc::parse_error,
                                       entry_where(e) + " (word \"" + shown(w) + "\"): " + std::to_string(n) +
                                           " values, the header says " + std::to_string(dim) +
                                           ": a damaged line, or not a word2vec text file (if it is binary, "
                                           "say so)");
                err.line = e + 2;
                return err;
            }
            if (bad) {
                const char* te = lb + bad_col;
                while (te < le && *te != ' ') ++te;
                error err =
                    make_error(errc::parse_error,
                               entry_where(e) + " (word \"" + shown(w) + "\"): value \"" +
                                   shown(std::string_view(lb + bad_col, size_t(te - (lb + bad_col)))) +
                                   "\" is not a number: a damaged line, or not a word2vec text file "
                                   "(if it is binary, say so)");
                err.line = e + 2;
                err.column = int64_t(bad_col);
                return err;
            }
            add(w, nullptr, vals.data());
            in.consume(eol == npos ? line_len : line_len + 1);
        }
    }
    if (opt.progress) opt.progress(total, total);

    // Give back what the reservation did not use (keep filters, repeated words).
    if (wv->rows_ < wv->capacity_rows_) {
        if (wv->rows_ == 0) {
            wv->data_.reset();
            wv->capacity_rows_ = 0;
        } else if (void* p = std::realloc(wv->data_.get(), wv->rows_ * size_t(row_bytes))) {
            (void)wv->data_.release();
            wv->data_.reset(static_cast<float*>(p));
            wv->capacity_rows_ = wv->rows_;
        }
        std::vector<uint32_t>().swap(wv->slots_);
        wv->grow_slots(wv->rows_);
    }
    wv->words_.shrink_to_fit();
    wv->word_end_.shrink_to_fit();
    // Each row's 1 / norm, once: similarity() is then a single pass over the two rows.
    wv->inv_norm_.resize(wv->rows_);
    for (size_t r = 0; r < wv->rows_; ++r) wv->inv_norm_[r] = inverse_norm(wv->data_.get() + r * size_t(wv->dim_), wv->dim_);
    return wv;
}

bool word_vectors_detect_binary(std::string_view head) {
    const size_t nl = head.find('\n');
    if (nl == std::string_view::npos) return true;
    std::string_view rest = head.substr(nl + 1);
    const size_t sp = rest.find(' ');
    if (sp == std::string_view::npos) return true;
    bool digit = false;
    for (size_t i = sp + 1; i < rest.size() && rest[i] != '\n'; ++i) {
        const char c = rest[i];
        if (c >= '0' && c <= '9') {
            digit = true;
            continue;
        }
        if (std::strchr("+-.eE \t\rinfatyINFATY", c) == nullptr || c == 0) return true;
    }
    return !digit;
}

}  // namespace aff
