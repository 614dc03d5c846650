// test_similarity.cpp - word2vec readers and gensim's cosine (word_vectors.h), WordNet Wu-Palmer
// (wordnet.h), the exact backend (similarity.h).
//
// Vector files are built in memory, byte by byte, from values chosen here. The WordNet cases use a
// toy database written below (hand-derived numbers) and Debian's real /usr/share/wordnet files
// (wordnet-base; read with fopen: under wasm the test is linked with -sNODERAWFS=1, so node reads the
// host's files). Expected values are hand derivations; the real-data ones were also compared with
// NLTK 3.8 reading the same files (see the comments).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <unordered_set>
#include <vector>

#include "aff/similarity.h"
#include "aff/word_vectors.h"
#include "aff/wordnet.h"
#include "check.h"

namespace {

// ---------------------------------------------------------------------------------------------
// In-memory word2vec files.

void put_float(std::string& s, float f) {
    char b[4];
    std::memcpy(b, &f, 4);  // the engine requires a little-endian host, as the file format does
    s.append(b, 4);
}

struct entry {
    std::string word;
    std::vector<float> v;
};

std::string make_binary(const std::vector<entry>& es, int dim, int64_t count = -1, bool newline = false) {
    std::string s = std::to_string(count < 0 ? int64_t(es.size()) : count) + " " + std::to_string(dim) + "\n";
    for (const entry& e : es) {
        s += e.word + " ";
        for (float f : e.v) put_float(s, f);
        if (newline) s += "\n";  // the original word2vec.c writes a '\n' after each vector
    }
    return s;
}

// Hands out `text` in pieces of `step` bytes (1 tests every chunk boundary).
aff::byte_reader reader_of(const std::string& text, size_t step = 1 << 30) {
    auto pos = std::make_shared<size_t>(0);
    return [&text, pos, step](char* buf, size_t size) -> int64_t {
        const size_t n = std::min({size, step, text.size() - *pos});
        std::memcpy(buf, text.data() + *pos, n);
        *pos += n;
        return int64_t(n);
    };
}

aff::result<std::unique_ptr<aff::word_vectors>> load(const std::string& text, bool binary,
                                                     size_t step = 1 << 30,
                                                     const std::unordered_set<std::string>* keep = nullptr,
                                                     int64_t limit = -1) {
    aff::word_vectors_options opt;
    opt.binary = binary;
    opt.keep = keep;
    opt.limit = limit;
    return aff::word_vectors::load(reader_of(text, step), opt);
}

bool same_bits(const float* v, const std::vector<float>& want) {
    if (!v) return false;
    return std::memcmp(v, want.data(), want.size() * sizeof(float)) == 0;
}

const std::vector<entry> kEntries = {
    {"hold", {3.0f, 4.0f, 0.0f}},
    {"Hold", {4.0f, 3.0f, 0.0f}},
    {"cut_with", {1.0f, 1.0f, 0.0f}},
    {"\xc3\xbc\x62\x65r", {-0.5f, 0.25f, 1e-30f}},     // "über": 2-byte UTF-8
    {"\xe6\x9d\xaf\xe5\xad\x90", {0.0f, 0.0f, 0.0f}},  // a CJK word, 3-byte UTF-8, the zero vector
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// cosine_gensim: hand computations in float32 / float64.

TEST(cosine_three_four) {
    // unitvec([3,4]): norm 5 (float64), 1/5 = 0.2 (float64); components float32(3 * 0.2) =
    // 0.60000002384185791015625 (= 10066330 / 2^24, the float32 nearest 0.6) and float32(4 * 0.2) =
    // 0.800000011920928955078125 (= 13421773 / 2^24). The other vector is the same, swapped. Dot in
    // float64 (exact products): 2 * 10066330 * 13421773 / 2^48 = 0.96000005245208740234375 -> float32:
    // 0.96000005245 * 2^24 = 16106128.24 -> 16106128 / 2^24 = 0.96000003814697265625.
    const float a[2] = {3, 4}, b[2] = {4, 3};
    CHECK_EQ(aff::cosine_gensim(a, b, 2), 0.96000003814697265625f);
    CHECK_EQ(aff::cosine_gensim(b, a, 2), 0.96000003814697265625f);
    // float64 cosine would be 24/25 = 0.96 exactly; float32(0.96) = 0.959999978542327880859375 differs.
    CHECK(aff::cosine_gensim(a, b, 2) != 0.96f);
    // unitvec([3,4]) . unitvec([3,4]) = (10066330^2 + 13421773^2) / 2^48 = (2^48 + 13421773) / 2^48:
    // above 1 by less than half a float32 ulp (2^-24 = 16777216 / 2^48): rounds to exactly 1.
    CHECK_EQ(aff::cosine_gensim(a, a, 2), 1.0f);
}

TEST(cosine_ones_self_not_one) {
    // unitvec([1,1]): 1/sqrt(2) in float64 = 0.70710678118654746 -> float32 0.707106769084930419921875
    // (= 11863283 / 2^24). Dot: 2 * 11863283^2 / 2^48 = 0.99999996577145822, between the float32 values
    // 1 - 2^-24 = 0.999999940395355224609375 (2.54e-8 away) and 1 (3.42e-8 away): rounds to the former.
    // gensim's similarity of a word with itself is not always exactly 1.
    const float a[2] = {1, 1};
    CHECK_EQ(aff::cosine_gensim(a, a, 2), 0.999999940395355224609375f);
}

TEST(cosine_zero_and_orthogonal) {
    // A zero norm fails unitvec's `veclen > 0` test: the vector stays zero and the dot is 0.
    const float z[3] = {0, 0, 0}, a[3] = {1, 2, 3}, b[3] = {-2, 1, 0};
    CHECK_EQ(aff::cosine_gensim(z, a, 3), 0.0f);
    CHECK_EQ(aff::cosine_gensim(z, z, 3), 0.0f);
    CHECK_EQ(aff::cosine_gensim(a, b, 3), 0.0f);  // the products' signs cancel exactly: -2/n*1/m + 2/n*1/m
    // Opposite vectors: -(cosine of a with itself).
    const float na[3] = {-1, -2, -3};
    CHECK_EQ(aff::cosine_gensim(a, na, 3), -aff::cosine_gensim(a, a, 3));
    // Scale invariance holds only approximately in float32; the value stays within 1e-6 of 1.
    const float a2[3] = {10, 20, 30};
    CHECK_NEAR(aff::cosine_gensim(a, a2, 3), 1.0, 1e-6);
}

// ---------------------------------------------------------------------------------------------
// Readers.

TEST(binary_reads_words_and_vectors) {
    const std::string file = make_binary(kEntries, 3);
    for (size_t step : {size_t(1), size_t(3), size_t(7), size_t(1) << 30}) {
        auto r = load(file, true, step);
        REQUIRE(r.has_value());
        const aff::word_vectors& wv = *r.value();
        CHECK_EQ(wv.dim(), 3);
        CHECK_EQ(wv.file_count(), int64_t(5));
        CHECK_EQ(wv.size(), size_t(5));
        for (size_t i = 0; i < kEntries.size(); ++i) {
            CHECK(same_bits(wv.vector(kEntries[i].word), kEntries[i].v));
            CHECK_EQ(std::string(wv.word(i)), kEntries[i].word);
        }
        CHECK(wv.vector("HOLD") == nullptr);  // case-sensitive bytes
        CHECK(!wv.contains("cut"));
        CHECK(wv.contains("cut_with"));
        CHECK_EQ(std::string(wv.name()), std::string("word2vec"));
    }
}

TEST(binary_newline_after_vector_and_leading_newlines) {
    // word2vec.c writes "\n" after each vector; gensim strips leading '\n's from the next word.
    std::string file = make_binary(kEntries, 3, -1, true);
    auto r = load(file, true, 5);
    REQUIRE(r.has_value());
    CHECK_EQ(r.value()->size(), size_t(5));
    CHECK(same_bits(r.value()->vector("Hold"), kEntries[1].v));
    CHECK(r.value()->vector("\nHold") == nullptr);
    // Two newlines before a word: both stripped.
    std::string two = "2 1\na ";
    put_float(two, 1.5f);
    two += "\n\nb ";
    put_float(two, -2.0f);
    auto r2 = load(two, true);
    REQUIRE(r2.has_value());
    CHECK(same_bits(r2.value()->vector("b"), {-2.0f}));
}

TEST(similarity_through_the_table) {
    auto r = load(make_binary(kEntries, 3), true);
    REQUIRE(r.has_value());
    const aff::word_vectors& wv = *r.value();
    // hold = [3,4,0], Hold = [4,3,0]: as cosine_three_four (the zero third components add 0).
    CHECK_EQ(wv.similarity("hold", "Hold").value_or(-9), double(0.96000003814697265625f));
    CHECK_EQ(wv.similarity("cut_with", "cut_with").value_or(-9), double(0.999999940395355224609375f));
    CHECK_EQ(wv.similarity("\xe6\x9d\xaf\xe5\xad\x90", "hold").value_or(-9), 0.0);  // the zero vector
    CHECK(!wv.similarity("hold", "grasp").has_value());                             // OOV: nullopt
    CHECK(!wv.similarity("HOLD", "hold").has_value());
    CHECK(!wv.similarity("", "hold").has_value());
}

TEST(text_reads_like_numpy_float32) {
    // Values are parsed as float64 and rounded to float32: "0.1" -> 0.100000001490116119384765625.
    const std::string file =
        "3 3\n"
        "hold 3 4 0\n"
        "Hold 4.0 3e0 -0\n"
        "tiny 0.1 1e-50 -1e39\n";
    for (size_t step : {size_t(1), size_t(2), size_t(1) << 30}) {
        auto r = load(file, false, step);
        REQUIRE(r.has_value());
        const aff::word_vectors& wv = *r.value();
        CHECK_EQ(wv.size(), size_t(3));
        CHECK(same_bits(wv.vector("hold"), {3, 4, 0}));
        CHECK(same_bits(wv.vector("Hold"), {4, 3, -0.0f}));
        const float* t = wv.vector("tiny");
        REQUIRE(t != nullptr);
        CHECK_EQ(t[0], 0.100000001490116119384765625f);
        CHECK_EQ(t[1], 0.0f);                 // underflows to 0 in float32
        CHECK(std::isinf(t[2]) && t[2] < 0);  // overflows: float32(-1e39) = -inf
    }
}

TEST(text_python_float_forms) {
    // float("+1.5") = 1.5, float("1e400") = inf, float("-1e-400") = -0.0, float("-Infinity") = -inf,
    // float(".5") = 0.5; "0x10" (hexadecimal) and "1.5.2" are not numbers.
    auto r = load("1 5\nw +1.5 1e400 -1e-400 -Infinity .5\n", false);
    REQUIRE(r.has_value());
    const float* v = r.value()->vector("w");
    REQUIRE(v != nullptr);
    CHECK_EQ(v[0], 1.5f);
    CHECK(std::isinf(v[1]) && v[1] > 0);
    CHECK(v[2] == 0.0f && std::signbit(v[2]));
    CHECK(std::isinf(v[3]) && v[3] < 0);
    CHECK_EQ(v[4], 0.5f);
    CHECK(!load("1 1\nw 0x10\n", false).has_value());
    CHECK(!load("1 1\nw 1.5.2\n", false).has_value());
    CHECK(!load("1 1\nw +-1\n", false).has_value());
    CHECK(!load("1 1\nw nan(1)x\n", false).has_value());
}

TEST(text_trailing_space_crlf_and_no_final_newline) {
    // rstrip() removes trailing whitespace (spaces, "\r"); the last line may lack its '\n'.
    const std::string file = "2 2\r\na 1 2 \r\nb 0.5 0.25";
    auto r = load(file, false, 3);
    REQUIRE(r.has_value());
    CHECK(same_bits(r.value()->vector("a"), {1, 2}));
    CHECK(same_bits(r.value()->vector("b"), {0.5f, 0.25f}));
}

TEST(same_vectors_from_both_formats) {
    std::string text = std::to_string(kEntries.size()) + " 3\n";
    text += "hold 3 4 0\nHold 4 3 0\ncut_with 1 1 0\n\xc3\xbc\x62\x65r -0.5 0.25 1e-30\n";
    text += "\xe6\x9d\xaf\xe5\xad\x90 0 0 0\n";
    auto b = load(make_binary(kEntries, 3), true);
    auto t = load(text, false);
    REQUIRE(b.has_value() && t.has_value());
    for (const entry& e : kEntries) {
        const float* vb = b.value()->vector(e.word);
        const float* vt = t.value()->vector(e.word);
        REQUIRE(vb && vt);
        CHECK(std::memcmp(vb, vt, 12) == 0);
    }
}

TEST(keep_and_limit) {
    const std::unordered_set<std::string> keep = {"Hold", "cut_with", "absent"};
    auto r = load(make_binary(kEntries, 3), true, 4, &keep);
    REQUIRE(r.has_value());
    const aff::word_vectors& wv = *r.value();
    CHECK_EQ(wv.size(), size_t(2));
    CHECK_EQ(wv.file_count(), int64_t(5));
    CHECK(wv.vector("hold") == nullptr);
    CHECK(same_bits(wv.vector("Hold"), kEntries[1].v));
    CHECK(same_bits(wv.vector("cut_with"), kEntries[2].v));
    CHECK_EQ(std::string(wv.word(0)), std::string("Hold"));
    auto all = load(make_binary(kEntries, 3), true);
    REQUIRE(all.has_value());
    CHECK(wv.memory_bytes() < all.value()->memory_bytes());
    // The vectors alone are 5 * 3 * 4 bytes; memory_bytes counts them and the index.
    CHECK(all.value()->memory_bytes() >= 5 * 3 * 4);

    // limit: the first N entries only (a file with a damaged tail then loads).
    std::string damaged = make_binary(kEntries, 3);
    damaged.resize(damaged.size() - 5);
    auto l = load(damaged, true, 1 << 30, nullptr, 2);
    REQUIRE(l.has_value());
    CHECK_EQ(l.value()->size(), size_t(2));
    CHECK(l.value()->contains("Hold") && !l.value()->contains("cut_with"));
    // limit 0 is gensim's "no limit" (`if limit:`).
    auto l0 = load(make_binary(kEntries, 3), true, 1 << 30, nullptr, 0);
    REQUIRE(l0.has_value());
    CHECK_EQ(l0.value()->size(), size_t(5));
    // keep and text
    auto kt = load("3 1\nHold 1\nx 2\ncut_with 3\n", false, 1 << 30, &keep);
    REQUIRE(kt.has_value());
    CHECK_EQ(kt.value()->size(), size_t(2));
    CHECK(same_bits(kt.value()->vector("cut_with"), {3}));
}

TEST(repeated_word_keeps_the_first) {
    auto r = load("3 1\na 1\na 2\nb 3\n", false);
    REQUIRE(r.has_value());
    CHECK_EQ(r.value()->size(), size_t(2));
    CHECK(same_bits(r.value()->vector("a"), {1}));
    CHECK(same_bits(r.value()->vector("b"), {3}));
}

TEST(many_words_index) {
    // 5000 words through the open-addressing index (growth, probing), 1-d vectors = their number.
    std::string file = "5000 1\n";
    for (int i = 0; i < 5000; ++i) {
        file += 'w';
        file += std::to_string(i);
        file += ' ';
        put_float(file, float(i));
    }
    auto r = load(file, true, 4096);
    REQUIRE(r.has_value());
    const aff::word_vectors& wv = *r.value();
    CHECK_EQ(wv.size(), size_t(5000));
    int bad = 0;
    for (int i = 0; i < 5000; ++i) {
        std::string w = "w";
        w += std::to_string(i);
        const float* v = wv.vector(w);
        if (!v || *v != float(i)) ++bad;
    }
    CHECK_EQ(bad, 0);
    CHECK(wv.vector("w5000") == nullptr);
}

TEST(errors_name_the_entry) {
    // Truncated binary: inside the 3rd entry's vector.
    std::string b = make_binary(kEntries, 3);
    // "5 3\n" (4 bytes), "hold " + 12, "Hold " + 12, then "cut_with " and 6 of its 12 vector bytes.
    std::string cut = b.substr(0, 4 + (5 + 12) + (5 + 12) + 9 + 6);
    auto r = load(cut, true, 3);
    REQUIRE(!r.has_value());
    CHECK_EQ(r.error().code, aff::errc::parse_error);
    CHECK(r.error().message.find("entry 3 of 5") != std::string::npos);
    CHECK(r.error().message.find("truncated") != std::string::npos);
    // The header promises more entries than there are.
    auto r2 = load(make_binary(kEntries, 3, 7), true);
    REQUIRE(!r2.has_value());
    CHECK(r2.error().message.find("entry 6 of 7") != std::string::npos);
    // Bad headers.
    for (const char* h : {"", "abc def\n", "3\n", "3 2 1\n", "-1 3\n", "3 0\n", "3 x\n"}) {
        auto rh = load(h, true);
        REQUIRE(!rh.has_value());
        CHECK_EQ(rh.error().code, aff::errc::parse_error);
        CHECK(rh.error().message.find("header") != std::string::npos);
    }
    // Text: wrong number of values on line 3 (entry 2), and a bad number on line 2 (entry 1).
    auto rt = load("2 3\na 1 2 3\nb 1 2\n", false);
    REQUIRE(!rt.has_value());
    CHECK_EQ(rt.error().line, int64_t(3));
    CHECK(rt.error().message.find("entry 2 of 2") != std::string::npos);
    CHECK(rt.error().message.find("2 values") != std::string::npos);
    auto rn = load("2 2\na 1 x2\nb 1 2\n", false);
    REQUIRE(!rn.has_value());
    CHECK_EQ(rn.error().line, int64_t(2));
    CHECK(rn.error().message.find("x2") != std::string::npos);
    auto rd = load("1 2\na 1  2\n", false);  // a double space is an empty value, as in split(" ")
    CHECK(!rd.has_value());
    auto re = load("3 1\na 1\n", false);  // text file shorter than its count
    REQUIRE(!re.has_value());
    CHECK(re.error().message.find("entry 2 of 3") != std::string::npos);
    // A reader that fails.
    aff::word_vectors_options opt;
    auto rf = aff::word_vectors::load([](char*, size_t) -> int64_t { return -1; }, opt);
    REQUIRE(!rf.has_value());
    CHECK_EQ(rf.error().code, aff::errc::io_error);
    // An impossible reservation is an error, not a crash.
    auto big = load("4000000000000000 300\n", true);
    REQUIRE(!big.has_value());
    CHECK_EQ(big.error().code, aff::errc::unsupported);
}

TEST(format_detection) {
    CHECK(aff::word_vectors_detect_binary(make_binary(kEntries, 3)));
    CHECK(!aff::word_vectors_detect_binary("2 3\nhold 0.1 -2.5e-3 nan\nx 1 2 3\n"));
    CHECK(!aff::word_vectors_detect_binary("2 3\nhold 0.1 -2.5e-3"));  // cut inside the first line
    CHECK(aff::word_vectors_detect_binary("2 3\n"));                   // nothing to decide by
    // A binary vector of 0.5f = 00 00 00 3f: NUL bytes are no text.
    std::string half = "1 1\nx ";
    put_float(half, 0.5f);
    CHECK(aff::word_vectors_detect_binary(half));
}

// ---------------------------------------------------------------------------------------------
// WordNet: a toy database (wndb(5WN) syntax), every number derived by hand.
//
// Verbs:  rest (1, a root) <- sit (2) <- perch/roost (3);  cut (4, another root).
// Nouns:  entity (10, the root) <- object (20) <- city (30) <-@i Paris (40);  object <- cup (50);
//         object <- cut (70);  idea (60, a second root: no common ancestor with the others);
//         w01..w11 (80, w_cnt 0b in hex) <- object.

namespace {
const char* kToyDataVerb =
    "  1 This software and database is provided ... (license lines begin with two spaces)\n"
    "  2 \n"
    "00000001 29 v 01 rest 0 000 | a verb root\n"
    "00000002 35 v 01 sit 0 001 @ 00000001 v 0000 | sit: rest\n"
    "00000003 38 v 02 perch 0 roost a 002 @ 00000002 v 0000 + 00000040 n 0101 01 + 02 00 | perch: sit\n"
    "00000004 35 v 01 cut 0 000 | another root\n";
const char* kToyIndexVerb =
    "  1 license\n"
    "cut v 1 0 1 0 00000004  \n"
    "perch v 1 1 @ 1 0 00000003  \n"
    "rest v 1 0 1 0 00000001  \n"
    "roost v 1 1 @ 1 0 00000003  \n"
    "sit v 1 1 @ 1 0 00000002  \n";
const char* kToyDataNoun =
    "  1 license\n"
    "00000010 03 n 01 entity 0 000 | the root\n"
    "00000020 03 n 01 object 0 001 @ 00000010 n 0000 | \n"
    "00000030 15 n 01 city 0 001 @ 00000020 n 0000 | \n"
    "00000040 15 n 01 Paris 0 002 @i 00000030 n 0000 ~ 00000010 n 0000 | an instance ('~' is no hypernym)\n"
    "00000050 06 n 01 cup 0 001 @ 00000020 n 0000 | \n"
    "00000060 09 n 01 idea 0 000 | a second root\n"
    "00000070 04 n 01 cut 0 001 @ 00000020 n 0000 | \n"
    "00000080 04 n 0b w01 0 w02 0 w03 0 w04 0 w05 0 w06 0 w07 0 w08 0 w09 0 w10 0 w11 0 001 @ 00000020 n "
    "0000 | \n";
const char* kToyIndexNoun =
    "  1 license\n"
    "city n 1 1 @ 1 0 00000030  \n"
    "cup n 1 1 @ 1 0 00000050  \n"
    "cut n 1 1 @ 1 0 00000070  \n"
    "entity n 1 1 ~ 1 0 00000010  \n"
    "idea n 1 0 1 0 00000060  \n"
    "object n 1 2 @ ~ 1 0 00000020  \n"
    "paris n 1 1 @i 1 0 00000040  \n"
    "w11 n 1 1 @ 1 0 00000080  \n";

std::unique_ptr<aff::wordnet> toy() {
    auto r = aff::wordnet::load(kToyIndexVerb, kToyDataVerb, kToyIndexNoun, kToyDataNoun);
    if (!r) {
        std::printf("  toy WordNet did not load: %s\n", aff::error_string(r.error()).c_str());
        return nullptr;
    }
    return std::move(r.value());
}
}  // namespace

TEST(wordnet_toy_parses) {
    auto wn = toy();
    REQUIRE(wn != nullptr);
    CHECK_EQ(wn->synset_count(), size_t(4 + 8));
    CHECK_EQ(std::string(wn->name()), std::string("wordnet"));
    const std::vector<std::string> perch = wn->sense_names("perch", 0), roost = wn->sense_names("roost", 0),
                                   paris = wn->sense_names("paris", 1);
    REQUIRE(perch.size() == 1 && roost.size() == 1 && paris.size() == 1);
    CHECK_EQ(perch[0], std::string("perch.v.01"));
    CHECK_EQ(roost[0], std::string("perch.v.01"));  // a synset is named by its first lemma
    CHECK_EQ(paris[0], std::string("paris.n.01"));  // lower-cased
    CHECK(wn->sense_names("perch", 1).empty());
}

TEST(wordnet_toy_verbs) {
    auto wn = toy();
    REQUIRE(wn != nullptr);
    // sit -> perch: ancestors(sit) = {sit 0, rest 1, *ROOT* 2}; ancestors(perch) = {perch 0, sit 1,
    // rest 2, *ROOT* 3}. Common {sit, rest, *ROOT*}, min_depth 1, 0, 0: the LCS is sit. D = max_depth(sit)
    // + 1 = 2; len(sit) = 0, len(perch) = 1: 2*2 / (0 + 1 + 2*2) = 4/5. Both orders (the LCS is the
    // same).
    CHECK_EQ(wn->synset_similarity("sit.v.01", "perch.v.01").value_or(-1), 0.8);
    CHECK_EQ(wn->synset_similarity("perch.v.01", "sit.v.01").value_or(-1), 0.8);
    // rest -> sit: common {rest, *ROOT*}, both min_depth 0. rest is s1 and among them: LCS rest,
    // D = 1, len 0 and 1: 2 / 3. sit -> rest: s1 = sit is not among them; by name "*ROOT*" <
    // "rest.v.01": LCS *ROOT*, D = 1, len(sit) = d(sit, *ROOT*) = 2, len(rest) = 1: 2 / (2 + 1 + 2) = 2/5.
    CHECK_EQ(wn->synset_similarity("rest.v.01", "sit.v.01").value_or(-1), 2.0 / 3.0);
    CHECK_EQ(wn->synset_similarity("sit.v.01", "rest.v.01").value_or(-1), 0.4);
    CHECK_EQ(wn->similarity("sit", "rest").value_or(-1), 2.0 / 3.0);  // words: both orders, maximum
    CHECK_EQ(wn->similarity("rest", "sit").value_or(-1), 2.0 / 3.0);
    // cut -> perch: common {*ROOT*}; D = 1; len(cut) = 0 + 1, len(perch) = 3: 2 / (1 + 3 + 2) = 1/3.
    CHECK_EQ(wn->synset_similarity("cut.v.01", "perch.v.01").value_or(-1), 1.0 / 3.0);
    // perch and roost share their synset: 1.
    CHECK_EQ(wn->similarity("perch", "roost").value_or(-1), 1.0);
    // Verbs first: cut (verb and noun) vs sit (verb only) compare as verbs: common {*ROOT*}, len 1
    // and 2: 2 / (1 + 2 + 2) = 0.4.
    CHECK_EQ(wn->similarity("cut", "sit").value_or(-1), 0.4);
}

TEST(wordnet_toy_nouns) {
    auto wn = toy();
    REQUIRE(wn != nullptr);
    // Paris (instance of city) vs cup: ancestors(Paris) = {Paris 0, city 1, object 2, entity 3},
    // ancestors(cup) = {cup 0, object 1, entity 2}; common {object, entity}: LCS object (min_depth 1),
    // D = 2; len 2 and 1: 4 / (2 + 1 + 4) = 4/7. No simulated root for nouns.
    CHECK_EQ(wn->similarity("Paris", "cup").value_or(-1), 4.0 / 7.0);
    // cut (verb + noun) vs cup (noun only): nouns: LCS object, D = 2, len 1 and 1: 4/6.
    CHECK_EQ(wn->similarity("cut", "cup").value_or(-1), 4.0 / 6.0);
    // idea shares no ancestor with cup (NLTK: None): known words, nothing comparable: 0.
    CHECK_EQ(wn->similarity("idea", "cup").value_or(-1), 0.0);
    // A verb-only word vs a noun-only word: 0.
    CHECK_EQ(wn->similarity("perch", "cup").value_or(-1), 0.0);
    // w11 is reached through a hex w_cnt (0b = 11 words): w11 vs cup: LCS object, D = 2: 4/6.
    CHECK_EQ(wn->similarity("w11", "cup").value_or(-1), 4.0 / 6.0);
}

TEST(wordnet_toy_lookup) {
    auto wn = toy();
    REQUIRE(wn != nullptr);
    CHECK(wn->contains("sit"));
    CHECK(wn->contains("SIT"));       // lower-cased
    CHECK(wn->contains("cut_with"));  // first-word fallback
    CHECK(wn->contains("Sit On"));    // "sit_on" -> "sit"
    CHECK(!wn->contains("stand"));
    CHECK(!wn->contains("_sit"));
    CHECK(!wn->similarity("stand", "sit").has_value());
    CHECK_EQ(wn->similarity("sit_with", "perch").value_or(-1), 0.8);
    CHECK_EQ(wn->similarity("Sit", "sit").value_or(-1), 1.0);
}

TEST(wordnet_parse_errors) {
    auto bad_ptr =
        aff::wordnet::load(kToyIndexVerb,
                           "00000001 29 v 01 rest 0 000 | ok\n"
                           "00000002 35 v 01 sit 0 002 @ 00000001 v 0000 | two pointers announced\n",
                           kToyIndexNoun, kToyDataNoun);
    REQUIRE(!bad_ptr.has_value());
    CHECK_EQ(bad_ptr.error().file, std::string("data.verb"));
    CHECK_EQ(bad_ptr.error().line, int64_t(2));
    auto missing =
        aff::wordnet::load("sit v 1 0 1 0 00000099  \n", kToyDataVerb, kToyIndexNoun, kToyDataNoun);
    REQUIRE(!missing.has_value());
    CHECK_EQ(missing.error().file, std::string("index.verb"));
    CHECK_EQ(missing.error().line, int64_t(1));
    CHECK(missing.error().message.find("00000099") != std::string::npos ||
          missing.error().message.find("99") != std::string::npos);
    auto swapped = aff::wordnet::load(kToyIndexNoun, kToyDataNoun, kToyIndexVerb, kToyDataVerb);
    REQUIRE(!swapped.has_value());
    CHECK(swapped.error().message.find("swapped") != std::string::npos);
    auto empty = aff::wordnet::load("", "", "", "");
    CHECK(!empty.has_value());
}

// ---------------------------------------------------------------------------------------------
// WordNet 3.0 as Debian installs it.

namespace {
bool read_file(const std::string& path, std::string& out) {
    FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) return false;
    char buf[1 << 16];
    size_t n;
    out.clear();
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) out.append(buf, n);
    std::fclose(f);
    return true;
}

const aff::wordnet* real_wordnet() {
    static std::unique_ptr<aff::wordnet> wn;
    static bool tried = false;
    if (tried) return wn.get();
    tried = true;
    std::string text[4];
    const char* names[4] = {"index.verb", "data.verb", "index.noun", "data.noun"};
    for (int i = 0; i < 4; ++i) {
        const std::string p = std::string("/usr/share/wordnet/") + names[i];
        if (!read_file(p, text[i])) {
            std::printf("  cannot read %s: install Debian's wordnet-base (run tools/setup.sh)\n", p.c_str());
            return nullptr;
        }
    }
    auto r = aff::wordnet::load(text[0], text[1], text[2], text[3]);
    if (!r) {
        std::printf("  /usr/share/wordnet did not load: %s\n", aff::error_string(r.error()).c_str());
        return nullptr;
    }
    wn = std::move(r.value());
    return wn.get();
}
}  // namespace

TEST(wordnet_real_files) {
    const aff::wordnet* wn = real_wordnet();
    REQUIRE(wn != nullptr);
    // data.verb has 13767 synsets, data.noun 82115 (wc -l minus the 29 license lines of each).
    CHECK_EQ(wn->synset_count(), size_t(13767 + 82115));
    // index.verb "hold v 36 ..." lists 36 senses; the 2nd is 01216688 "hold take_hold" (no '@': a root).
    const auto hold = wn->sense_names("hold", 0);
    REQUIRE(hold.size() == 36);
    CHECK_EQ(hold[0], std::string("keep.v.01"));  // 02681795 "keep maintain hold"
    CHECK_EQ(hold[1], std::string("hold.v.02"));
}

TEST(wordnet_real_hold_hold) {
    const aff::wordnet* wn = real_wordnet();
    REQUIRE(wn != nullptr);
    // keep.v.01 (02681795) has no hypernym. With itself: common {keep.v.01, *ROOT*}, both min_depth 0;
    // s1 is among them: LCS keep.v.01, D = 1, len 0 and 0: 2/2 = 1.
    CHECK_EQ(wn->synset_similarity("keep.v.01", "keep.v.01").value_or(-1), 1.0);
    CHECK_EQ(wn->similarity("hold", "hold").value_or(-1), 1.0);
    CHECK_EQ(wn->similarity("Hold", "hold").value_or(-1), 1.0);
}

TEST(wordnet_real_grasp_hold) {
    const aff::wordnet* wn = real_wordnet();
    REQUIRE(wn != nullptr);
    // data.verb:
    //   01216688 35 v 02 hold 0 take_hold 0 009 + 00812526 n ... (no '@': hold.v.02 is a root)
    //   01216022 35 v 02 grasp 0 hold_on 0 006 @ 01216688 v 0000 ...   grasp.v.01 -> hold.v.02
    // hold.v.02 -> grasp.v.01: common {hold.v.02, *ROOT*}, both min_depth 0; s1 = hold.v.02 is among
    // them: LCS hold.v.02, D = 0 + 1 = 1, len 0 and 1: 2 / (0 + 1 + 2) = 2/3.
    // grasp.v.01 -> hold.v.02: s1 not among them; "*ROOT*" sorts first: LCS *ROOT*, D = 1,
    // len(grasp.v.01) = d(grasp, *ROOT*) = 1 + 1 = 2, len(hold.v.02) = 0 + 1 = 1: 2 / (2 + 1 + 2) = 2/5.
    CHECK_EQ(wn->synset_similarity("hold.v.02", "grasp.v.01").value_or(-1), 2.0 / 3.0);
    CHECK_EQ(wn->synset_similarity("grasp.v.01", "hold.v.02").value_or(-1), 0.4);
    // Words: the maximum over 2 x 36 verb sense pairs, both orders, is that pair's 2/3 (NLTK 3.8 on the
    // same files agrees), but nouns count too (wordnet.h): both list clasp.n.02 (00812526), a shared
    // synset, so the word similarity is 1.
    CHECK_EQ(wn->synset_similarity("clasp.n.02", "clasp.n.02").value_or(-1), 1.0);
    CHECK_EQ(wn->similarity("grasp", "hold").value_or(-1), 1.0);
    CHECK_EQ(wn->similarity("hold", "grasp").value_or(-1), 1.0);
}

TEST(wordnet_real_cut_sit) {
    const aff::wordnet* wn = real_wordnet();
    REQUIRE(wn != nullptr);
    // cut.v.04 (01610852, 4th of index.verb's cut senses) and sit.v.01 (01543141 "sit sit_down") have
    // no '@' pointer: two roots. Common {*ROOT*}: D = 1, len = (0 + 1) each: 2 / (1 + 1 + 2) = 1/2.
    // Deeper senses only lower it (NLTK 3.8: next best ignore.v.01 / sit.v.04, 4/9), so the word
    // similarity is 1/2: far below the 0.8 threshold.
    CHECK_EQ(wn->synset_similarity("cut.v.04", "sit.v.01").value_or(-1), 0.5);
    CHECK_EQ(wn->similarity("cut", "sit").value_or(-1), 0.5);
    CHECK_EQ(wn->similarity("cut_with", "sit").value_or(-1), 0.5);  // "cut_with" is not a lemma: "cut"
}

TEST(wordnet_real_apple_banana) {
    const aff::wordnet* wn = real_wordnet();
    REQUIRE(wn != nullptr);
    // Nouns only (neither is in index.verb). data.noun:
    //   07739125 apple   @ 07705931 (edible_fruit) @ 13138842 (pome)
    //   07753592 banana  @ 07705931 (edible_fruit)
    //   07705931 edible_fruit @ 13134947 (fruit) @ 07705711 (produce)
    //   13138842 pome @ 13134947 (fruit)
    //   fruit 13134947 -> reproductive_structure 11675842 -> plant_organ 13087625 -> plant_part 13086908
    //     -> natural_object 00019128 -> whole 00003553 -> object 00002684 -> physical_entity 00001930
    //     -> entity 00001740: min_depth = max_depth(fruit) = 8.
    //   produce 07705711 -> food 07555863 -> solid 15046900 -> matter 00020827 -> physical_entity:
    //     min_depth(edible_fruit) = 1 + min(8, 5) = 6.
    // Common ancestors of apple.n.01 and banana.n.02: edible_fruit (min_depth 6), fruit (8), and above.
    // The LCS is the one with the largest MIN depth (NLTK's use_min_depth): fruit.n.01, not
    // edible_fruit. D = 8 + 1 = 9; len(apple) = 2 (via edible_fruit or pome), len(banana) = 2:
    // 18 / (2 + 2 + 18) = 9/11.
    CHECK_EQ(wn->synset_similarity("apple.n.01", "banana.n.02").value_or(-1), 18.0 / 22.0);
    CHECK_EQ(wn->similarity("apple", "banana").value_or(-1), 18.0 / 22.0);  // NLTK: the best pair too
    CHECK(!wn->similarity("held", "hold").has_value());  // no morphology: "held" is in neither index
    CHECK(!wn->contains("xyzzy"));
}

TEST(exact_backend) {
    aff::exact_similarity ex;
    CHECK_EQ(ex.similarity("hold", "hold").value_or(-1), 1.0);
    CHECK_EQ(ex.similarity("hold", "Hold").value_or(-1), 0.0);
    CHECK(ex.contains("anything"));
    CHECK_EQ(std::string(ex.name()), std::string("exact"));
}

AFF_TEST_MAIN()
