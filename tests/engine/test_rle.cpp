// Tests of rle.h: COCO RLE, byte-compatible with pycocotools (maskApi.c).
// Expected values: the test-vector table of docs/reference/coco-rle.md and brute force on
// decoded masks. Random masks come from a fixed-seed PRNG (test_util.h) so native and wasm agree.
#include "aff/rle.h"

#include <cstdint>
#include <string>
#include <vector>

#include "check.h"
#include "test_util.h"

namespace {

// A mask written as rows of '0'/'1' separated by '/', e.g. "0110/0110/0000" (3 rows of 4).
aff::mask mask_from_rows(const std::string& rows) {
    std::vector<std::string> lines(1);
    for (char c : rows) {
        if (c == '/') lines.emplace_back();
        else lines.back().push_back(c);
    }
    const int h = int(lines.size()), w = int(lines[0].size());
    aff::mask m(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) m.span().set(x, y, lines[size_t(y)][size_t(x)] == '1' ? 1 : 0);
    return m;
}

// The compressed string written straight from the spec (coco-rle.md, "Compressed string").
std::string spec_string(const std::vector<uint32_t>& cnts) {
    std::string s;
    for (size_t i = 0; i < cnts.size(); ++i) {
        int64_t x = cnts[i];
        if (i > 2) x -= int64_t(cnts[i - 2]);
        bool more = true;
        while (more) {
            int64_t c = x & 0x1f;
            x >>= 5;  // arithmetic shift (C++20)
            more = (c & 0x10) ? x != -1 : x != 0;
            if (more) c |= 0x20;
            s.push_back(char(c + 48));
        }
    }
    return s;
}

aff::rle make_rle(int h, int w, std::vector<uint32_t> counts) {
    aff::rle r;
    r.height = h;
    r.width = w;
    r.counts = std::move(counts);
    return r;
}

struct vector_row {
    const char* rows;  // row-major picture
    int h, w;
    std::vector<uint32_t> counts;
    const char* string;
    uint64_t area;
    double bx, by, bw, bh;
};

// ref: coco-rle.md, "Test vectors". The two 7x1 columns are written one pixel a row.
const std::vector<vector_row>& table() {
    static const std::vector<vector_row> rows = {
        {"0/0/1/1/1/0/1", 7, 1, {2, 3, 1, 1}, "231N", 4, 0, 2, 1, 5},
        {"1/1/1/1/1/1/0", 7, 1, {0, 6, 1}, "061", 6, 0, 0, 1, 6},
        {"0110/0110/0000", 3, 4, {3, 2, 1, 2, 4}, "32103", 4, 1, 0, 2, 2},
        {"0000/0110/0110/0000", 4, 4, {5, 2, 2, 2, 5}, "52203", 4, 1, 1, 2, 2},
        {"000/000", 2, 3, {6}, "6", 0, 0, 0, 0, 0},
        {"111/111", 2, 3, {0, 6}, "06", 6, 0, 0, 3, 2},
    };
    return rows;
}

}  // namespace

TEST(rle_table_encode) {
    for (const auto& row : table()) {
        aff::mask m = mask_from_rows(row.rows);
        REQUIRE(m.height() == row.h && m.width() == row.w);
        aff::rle r = aff::rle_encode(m.view());
        CHECK_EQ(r.height, row.h);
        CHECK_EQ(r.width, row.w);
        CHECK(r.counts == row.counts);
        CHECK_EQ(aff::rle_to_string(r), std::string(row.string));
    }
}

TEST(rle_table_decode) {
    for (const auto& row : table()) {
        auto r = aff::rle_from_string(row.string, row.h, row.w);
        REQUIRE(r);
        CHECK(r->counts == row.counts);
        CHECK_EQ(r->height, row.h);
        CHECK_EQ(r->width, row.w);
        aff::mask expect = mask_from_rows(row.rows);
        aff::mask got(row.w, row.h);
        REQUIRE(aff::rle_decode(r.value(), got.span()));
        CHECK(test_util::same_pixels(got.view(), expect.view()));
        // rle_decode writes 0/1 (rle.h)
        for (int y = 0; y < row.h; ++y)
            for (int x = 0; x < row.w; ++x) CHECK(got.view().row(y)[x] <= 1);
    }
}

TEST(rle_table_area_bbox) {
    for (const auto& row : table()) {
        aff::rle r = make_rle(row.h, row.w, row.counts);
        CHECK_EQ(aff::rle_area(r), row.area);
        aff::coco_bbox b = aff::rle_bbox(r);
        CHECK_EQ(b.x, row.bx);
        CHECK_EQ(b.y, row.by);
        CHECK_EQ(b.w, row.bw);
        CHECK_EQ(b.h, row.bh);
    }
}

// ref: coco-rle.md, last row: counts 1000000 5 70000 3 17 <-> "Pb`n05`[T2NQekM". The counts sum to
// 1070025 = 825 * 1297, a consistent size.
TEST(rle_table_long_counts) {
    const std::string expect = "Pb`n05`[T2NQekM";
    aff::rle r = make_rle(825, 1297, {1000000, 5, 70000, 3, 17});
    CHECK_EQ(aff::rle_to_string(r), expect);
    CHECK_EQ(spec_string(r.counts), expect);  // the in-test spec encoder agrees with the table
    auto back = aff::rle_from_string(expect, 825, 1297);
    REQUIRE(back);
    CHECK(back->counts == r.counts);
    CHECK_EQ(aff::rle_area(back.value()), uint64_t(8));
    // Same counts laid out as one row of 1070025 pixels.
    auto flat = aff::rle_from_string(expect, 1, 1070025);
    REQUIRE(flat);
    CHECK(flat->counts == r.counts);
    // Wrong size: the sum no longer matches.
    auto bad = aff::rle_from_string(expect, 825, 1296);
    REQUIRE(!bad);
    CHECK_EQ(bad.error().code, aff::errc::invalid_rle);
}

TEST(rle_roundtrip_random) {
    test_util::rng g(20240611u);
    int cases = 0;
    for (int h = 1; h <= 23; h += 2) {
        for (int w = 1; w <= 29; w += 3) {
            for (int rep = 0; rep < 3; ++rep, ++cases) {
                aff::mask m = test_util::random_mask(g, w, h);
                aff::rle r = aff::rle_encode(m.view());
                CHECK_EQ(r.height, h);
                CHECK_EQ(r.width, w);
                CHECK(r.counts == test_util::brute_counts(m.view()));
                CHECK(aff::rle_validate(r));
                CHECK_EQ(aff::rle_area(r), uint64_t(test_util::brute_area(m.view())));
                const std::string s = aff::rle_to_string(r);
                CHECK_EQ(s, spec_string(r.counts));
                for (char c : s) CHECK(c >= 48 && c <= 111);
                auto back = aff::rle_from_string(s, h, w);
                REQUIRE(back);
                CHECK(back.value() == r);
                aff::mask dec = aff::rle_to_mask(back.value());
                CHECK(test_util::same_pixels(dec.view(), m.view()));
            }
        }
    }
    CHECK(cases > 300);
}

TEST(rle_roundtrip_large_random) {
    // Bigger masks give counts >= 32 and deltas of both signs (multi-character numbers).
    test_util::rng g(7u);
    const int sizes[][2] = {{480, 640}, {97, 131}, {1, 5000}, {5000, 1}, {256, 256}};
    for (const auto& hw : sizes) {
        aff::mask m = test_util::random_mask(g, hw[1], hw[0]);
        // add a few long horizontal and vertical strokes so runs differ a lot in length
        for (int k = 0; k < 5; ++k) {
            const int y = g.range(0, hw[0] - 1), x = g.range(0, hw[1] - 1);
            for (int i = 0; i < hw[1]; ++i) m.span().set(i, y, 1);
            for (int j = 0; j < hw[0]; ++j) m.span().set(x, j, 0);
        }
        aff::rle r = aff::rle_encode(m.view());
        CHECK(r.counts == test_util::brute_counts(m.view()));
        const std::string s = aff::rle_to_string(r);
        CHECK_EQ(s, spec_string(r.counts));
        auto back = aff::rle_from_string(s, hw[0], hw[1]);
        REQUIRE(back);
        CHECK(back->counts == r.counts);
    }
}

TEST(rle_from_string_into_reuses_buffer) {
    aff::rle out;
    REQUIRE(aff::rle_from_string_into("52203", 4, 4, out));
    CHECK(out.counts == (std::vector<uint32_t>{5, 2, 2, 2, 5}));
    CHECK_EQ(out.height, 4);
    CHECK_EQ(out.width, 4);
    REQUIRE(aff::rle_from_string_into("231N", 7, 1, out));
    CHECK(out.counts == (std::vector<uint32_t>{2, 3, 1, 1}));
    CHECK_EQ(out.height, 7);
    CHECK_EQ(out.width, 1);
    aff::status bad = aff::rle_from_string_into("231N", 7, 2, out);
    REQUIRE(!bad);
    CHECK_EQ(bad.error().code, aff::errc::invalid_rle);
}

TEST(rle_edge_row_and_column) {
    // 1 x N: one row; column-major order equals row order.
    aff::mask row = mask_from_rows("0011101");
    aff::rle r = aff::rle_encode(row.view());
    CHECK_EQ(r.height, 1);
    CHECK_EQ(r.width, 7);
    CHECK(r.counts == (std::vector<uint32_t>{2, 3, 1, 1}));
    CHECK_EQ(aff::rle_to_string(r), std::string("231N"));
    // rle_bbox: every pixel is its own column (H = 1), so runs cross column boundaries; y range is
    // the full (1-pixel) height. x from 2 to 6 -> w 5.
    aff::coco_bbox b = aff::rle_bbox(r);
    CHECK_EQ(b.x, 2.0);
    CHECK_EQ(b.y, 0.0);
    CHECK_EQ(b.w, 5.0);
    CHECK_EQ(b.h, 1.0);
    // N x 1: one column.
    aff::mask col = mask_from_rows("1/1/0/0/1");
    aff::rle c = aff::rle_encode(col.view());
    CHECK(c.counts == (std::vector<uint32_t>{0, 2, 2, 1}));
    aff::coco_bbox cb = aff::rle_bbox(c);
    CHECK_EQ(cb.x, 0.0);
    CHECK_EQ(cb.y, 0.0);
    CHECK_EQ(cb.w, 1.0);
    CHECK_EQ(cb.h, 5.0);
}

TEST(rle_edge_empty_and_full) {
    for (int h : {1, 3, 8}) {
        for (int w : {1, 5}) {
            aff::mask zero(w, h, 0), full(w, h, 1);
            aff::rle rz = aff::rle_encode(zero.view());
            aff::rle rf = aff::rle_encode(full.view());
            const uint32_t n = uint32_t(h * w);
            CHECK(rz.counts == (std::vector<uint32_t>{n}));   // all zeros: single count [H*W]
            CHECK(rf.counts == (std::vector<uint32_t>{0, n}));  // first count may be 0
            CHECK(aff::rle_empty(h, w) == rz);
            CHECK_EQ(aff::rle_area(rz), uint64_t(0));
            CHECK_EQ(aff::rle_area(rf), uint64_t(n));
            aff::box bx{-7, -7, -7, -7};
            CHECK(!aff::rle_box(rz, bx));
            CHECK(aff::rle_box(rf, bx));
            CHECK(bx == (aff::box{0, 0, double(w - 1), double(h - 1)}));
            aff::coco_bbox bz = aff::rle_bbox(rz);
            CHECK(bz.x == 0 && bz.y == 0 && bz.w == 0 && bz.h == 0);
            aff::coco_bbox bf = aff::rle_bbox(rf);
            CHECK(bf.x == 0 && bf.y == 0 && bf.w == w && bf.h == h);
            CHECK_EQ(aff::rle_iou(rz, rz), 0.0);  // both empty -> 0 (pycocotools)
            CHECK_EQ(aff::rle_iou(rf, rf), 1.0);
            CHECK_EQ(aff::rle_iou(rz, rf), 0.0);
        }
    }
}

TEST(rle_edge_zero_size) {
    // 0 pixels: an all-zero mask is the single count [H*W] = [0] (maskApi.c rleEncode gives [0]).
    aff::mask none(0, 0);
    aff::rle r = aff::rle_encode(none.view());
    CHECK_EQ(r.height, 0);
    CHECK_EQ(r.width, 0);
    CHECK_EQ(aff::rle_area(r), uint64_t(0));
    CHECK(aff::rle_validate(r));
    CHECK(r.counts == (std::vector<uint32_t>{0}));
    CHECK_EQ(aff::rle_to_string(r), std::string("0"));
    auto back = aff::rle_from_string("0", 0, 0);
    REQUIRE(back);
    CHECK_EQ(aff::rle_area(back.value()), uint64_t(0));
    // 0 x N (height 0, width 5) and N x 0.
    aff::mask flat(5, 0);
    aff::rle rf = aff::rle_encode(flat.view());
    CHECK_EQ(rf.height, 0);
    CHECK_EQ(rf.width, 5);
    CHECK(aff::rle_validate(rf));
    CHECK_EQ(aff::rle_area(rf), uint64_t(0));
    aff::box b{1, 2, 3, 4};
    CHECK(!aff::rle_box(rf, b));
    CHECK(b == (aff::box{1, 2, 3, 4}));
    auto fz = aff::rle_from_string("0", 0, 5);
    REQUIRE(fz);
    auto nz = aff::rle_from_string("0", 5, 0);
    REQUIRE(nz);
    auto bad = aff::rle_from_string("1", 0, 5);  // sum 1 != 0
    REQUIRE(!bad);
    CHECK_EQ(bad.error().code, aff::errc::invalid_rle);
    aff::mask dec = aff::rle_to_mask(rf);
    CHECK_EQ(dec.width(), 5);
    CHECK_EQ(dec.height(), 0);
}

TEST(rle_invalid_sum) {
    auto a = aff::rle_from_string("231N", 7, 2);  // sum 7 != 14
    REQUIRE(!a);
    CHECK_EQ(a.error().code, aff::errc::invalid_rle);
    CHECK(!a.error().message.empty());
    auto b = aff::rle_from_string("231N", 3, 1);  // sum 7 != 3
    REQUIRE(!b);
    CHECK_EQ(b.error().code, aff::errc::invalid_rle);
    auto c = aff::rle_from_string("", 2, 2);  // no counts at all: sum 0 != 4
    REQUIRE(!c);
    CHECK_EQ(c.error().code, aff::errc::invalid_rle);
    auto d = aff::rle_from_counts({3, 2, 1, 2, 5}, 3, 4);  // sum 13 != 12
    REQUIRE(!d);
    CHECK_EQ(d.error().code, aff::errc::invalid_rle);
    aff::rle e = make_rle(3, 4, {3, 2, 1, 2, 3});  // sum 11 != 12
    aff::status v = aff::rle_validate(e);
    REQUIRE(!v);
    CHECK_EQ(v.error().code, aff::errc::invalid_rle);
    aff::rle neg_size = make_rle(-1, 4, {0});
    CHECK(!aff::rle_validate(neg_size));
}

TEST(rle_invalid_characters) {
    // The alphabet is ASCII 48..111 ('0'..'o'); anything else is rejected, wherever it sits.
    const char* bad[] = {"23 1N",  // space (32)
                         "231N\n", "/231N",  // '/' is 47
                         "231p",             // 'p' is 112
                         "231{", "23\x7f" "1N", "-231N", "231N\"", "2\xc3\xa9" "31N"};
    for (const char* s : bad) {
        auto r = aff::rle_from_string(s, 7, 1);
        CHECK(!r);
        if (!r) CHECK_EQ(r.error().code, aff::errc::invalid_rle);
    }
    // Characters just past the alphabet whose low bits would decode to counts that DO sum to H*W:
    // 'p' (112 - 48 = 64 = 0x40) reads as 0 with no continuation, so "3p" would be 3 0 (sum 3);
    // 'q' (65 = 0x41) reads as 1, so "2q" would be 2 1 (sum 3). Only the alphabet check rejects them.
    for (const char* s : {"3p", "2q"}) {
        auto r = aff::rle_from_string(s, 3, 1);
        CHECK(!r);
        if (!r) CHECK_EQ(r.error().code, aff::errc::invalid_rle);
    }
    // An embedded NUL is a bad character too.
    const std::string with_nul("23\0" "1N", 5);
    auto r = aff::rle_from_string(with_nul, 7, 1);
    CHECK(!r);
    if (!r) CHECK_EQ(r.error().code, aff::errc::invalid_rle);
}

TEST(rle_invalid_negative_counts) {
    // "231J" decodes to counts 2 3 1 -3 (the last delta is -6, plus cnts[1] = 3): the sum is 3, so a
    // 3x1 size would match, but a negative count is invalid.
    // (The spec's encoder maps counts 2 3 1 -3 to exactly "231J": 2, 3, 1 are single characters;
    // -3 - 3 = -6: c = -6 & 0x1f = 26, x >> 5 = -1, c & 0x10 set and x == -1 -> stop; 26 + 48 = 'J'.)
    auto r = aff::rle_from_string("231J", 3, 1);
    REQUIRE(!r);
    CHECK_EQ(r.error().code, aff::errc::invalid_rle);
    // Negative counts whose running sums never pass H*W, so only the sign check can catch them:
    // "1O3" is 1 -1 3 ('O' = 79: c = 31, sign bit set, x >> 5 == -1 -> -1), sum 3 = 3x1;
    // "22O1" is 2 2 -1 3 (index 3: delta 1 + cnts[1] = 2 -> 3), sum 6 = 6x1.
    auto d = aff::rle_from_string("1O3", 3, 1);
    REQUIRE(!d);
    CHECK_EQ(d.error().code, aff::errc::invalid_rle);
    auto e = aff::rle_from_string("22O1", 6, 1);
    REQUIRE(!e);
    CHECK_EQ(e.error().code, aff::errc::invalid_rle);
    // "N" is the single count -2.
    auto n = aff::rle_from_string("N", 1, 1);
    REQUIRE(!n);
    CHECK_EQ(n.error().code, aff::errc::invalid_rle);
    // Uncompressed counts with a negative entry (the sum 3 - 1 + 2 = 4 matches 2x2).
    auto c = aff::rle_from_counts({3, -1, 2}, 2, 2);
    REQUIRE(!c);
    CHECK_EQ(c.error().code, aff::errc::invalid_rle);
    auto ok = aff::rle_from_counts({1, 2, 1}, 2, 2);
    REQUIRE(ok);
    CHECK(ok->counts == (std::vector<uint32_t>{1, 2, 1}));
    CHECK_EQ(aff::rle_area(ok.value()), uint64_t(2));
}

TEST(rle_from_string_truncated_continuation) {
    // The last character 'P' (80 - 48 = 32) has the continuation bit 0x20 set: the number never
    // ends. Read as "2 then 0" the sum would match a 2x1 mask; the text is still malformed.
    auto r = aff::rle_from_string("2P", 2, 1);
    CHECK(!r);
    if (!r) CHECK_EQ(r.error().code, aff::errc::invalid_rle);
}

TEST(rle_from_counts_matches_string) {
    auto a = aff::rle_from_counts({5, 2, 2, 2, 5}, 4, 4);
    REQUIRE(a);
    auto b = aff::rle_from_string("52203", 4, 4);
    REQUIRE(b);
    CHECK(a.value() == b.value());
    auto big = aff::rle_from_counts({1000000, 5, 70000, 3, 17}, 825, 1297);
    REQUIRE(big);
    CHECK_EQ(aff::rle_to_string(big.value()), std::string("Pb`n05`[T2NQekM"));
}

TEST(rle_encode_colmajor_agrees) {
    test_util::rng g(99u);
    for (int i = 0; i < 60; ++i) {
        const int h = g.range(1, 30), w = g.range(1, 30);
        aff::mask m = test_util::random_mask(g, w, h);
        std::vector<uint8_t> col(size_t(h) * size_t(w));
        for (int x = 0; x < w; ++x)
            for (int y = 0; y < h; ++y) col[size_t(x) * size_t(h) + size_t(y)] = m.view().row(y)[x];
        aff::rle a = aff::rle_encode(m.view());
        aff::rle b = aff::rle_encode_colmajor(col.data(), h, w);
        CHECK(a == b);
        std::vector<uint8_t> dec(col.size(), 9);
        aff::rle_decode_colmajor(a, dec.data());
        for (size_t k = 0; k < col.size(); ++k) CHECK_EQ(int(dec[k]), col[k] ? 1 : 0);
    }
}

TEST(rle_encode_strided_view) {
    // A view into a wider buffer: bytes past `width` in each row must be ignored.
    std::vector<uint8_t> buf = {0, 1, 1, 0, 9, 9,  //
                                0, 1, 1, 0, 9, 9,  //
                                0, 0, 0, 0, 9, 9};
    aff::mask_view v(buf.data(), 4, 3, 6);
    aff::rle r = aff::rle_encode(v);
    CHECK(r.counts == (std::vector<uint32_t>{3, 2, 1, 2, 4}));
    // Decode into a strided span: padding untouched.
    std::vector<uint8_t> out(18, 7);
    aff::mask_span s(out.data(), 4, 3, 6);
    REQUIRE(aff::rle_decode(r, s));
    const std::vector<uint8_t> expect = {0, 1, 1, 0, 7, 7, 0, 1, 1, 0, 7, 7, 0, 0, 0, 0, 7, 7};
    CHECK(out == expect);
}

TEST(rle_decode_size_mismatch) {
    aff::rle r = make_rle(4, 4, {5, 2, 2, 2, 5});
    aff::mask wrong(3, 4);
    aff::status s = aff::rle_decode(r, wrong.span());
    REQUIRE(!s);
    CHECK_EQ(s.error().code, aff::errc::size_mismatch);
    // An RLE of height 3, width 4 needs a mask of width 4, height 3 (not 3 x 4).
    aff::mask swapped(3, 4), right(4, 3);
    CHECK(!aff::rle_decode(make_rle(3, 4, {3, 2, 1, 2, 4}), swapped.span()));
    CHECK(aff::rle_decode(make_rle(3, 4, {3, 2, 1, 2, 4}), right.span()));
}

TEST(rle_overlap_vs_brute_force) {
    test_util::rng g(12345u);
    for (int i = 0; i < 200; ++i) {
        const int h = g.range(1, 25), w = g.range(1, 25);
        aff::mask a = test_util::random_mask(g, w, h), b = test_util::random_mask(g, w, h);
        int64_t inter = 0, uni = 0;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                inter += (a.view().at(x, y) && b.view().at(x, y)) ? 1 : 0;
                uni += (a.view().at(x, y) || b.view().at(x, y)) ? 1 : 0;
            }
        aff::rle ra = aff::rle_encode(a.view()), rb = aff::rle_encode(b.view());
        CHECK_EQ(aff::rle_intersection_area(ra, rb), uint64_t(inter));
        aff::overlap o = aff::rle_overlap(ra, rb);
        CHECK_EQ(o.intersection, uint64_t(inter));
        CHECK_EQ(o.union_, uint64_t(uni));
        const double expect = uni == 0 ? 0.0 : double(inter) / double(uni);
        CHECK_NEAR(aff::rle_iou(ra, rb), expect, 1e-15);
        CHECK_NEAR(aff::rle_iou(rb, ra), expect, 1e-15);
    }
}

TEST(rle_iou_hand_cases) {
    // The 3x4 table mask (area 4) vs the same square shifted right by one (counts 6 2 1 2 1).
    auto a = aff::rle_encode(mask_from_rows("0110/0110/0000").view());
    auto b = aff::rle_encode(mask_from_rows("0011/0011/0000").view());
    // I = 2 (column 2, rows 0-1), U = 6 -> 1/3
    CHECK_NEAR(aff::rle_iou(a, b), 1.0 / 3.0, 1e-15);
    CHECK_EQ(aff::rle_intersection_area(a, b), uint64_t(2));
}

TEST(rle_iou_different_sizes) {
    aff::rle a = make_rle(3, 4, {3, 2, 1, 2, 4});
    aff::rle b = make_rle(4, 3, {3, 2, 1, 2, 4});  // same pixel count, transposed size
    CHECK_EQ(aff::rle_iou(a, b), -1.0);
    aff::rle c = make_rle(4, 4, {5, 2, 2, 2, 5});
    CHECK_EQ(aff::rle_iou(a, c), -1.0);
    CHECK_EQ(aff::rle_iou(c, a), -1.0);
}

TEST(rle_merge_vs_brute_force) {
    test_util::rng g(4242u);
    for (int i = 0; i < 80; ++i) {
        const int h = g.range(1, 20), w = g.range(1, 20);
        const int n = g.range(1, 4);
        std::vector<aff::mask> masks;
        std::vector<aff::rle> parts;
        for (int k = 0; k < n; ++k) {
            masks.push_back(test_util::random_mask(g, w, h));
            parts.push_back(aff::rle_encode(masks.back().view()));
        }
        aff::mask uni(w, h), inter(w, h);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                bool any = false, all = true;
                for (const auto& m : masks) {
                    any = any || m.view().at(x, y);
                    all = all && m.view().at(x, y);
                }
                uni.span().set(x, y, any ? 1 : 0);
                inter.span().set(x, y, all ? 1 : 0);
            }
        auto u = aff::rle_merge(parts, false);
        REQUIRE(u);
        CHECK(u.value() == aff::rle_encode(uni.view()));
        auto in = aff::rle_merge(parts, true);
        REQUIRE(in);
        CHECK(in.value() == aff::rle_encode(inter.view()));
    }
}

TEST(rle_merge_edge_cases) {
    auto none = aff::rle_merge({});
    REQUIRE(none);
    CHECK_EQ(none->height, 0);
    CHECK_EQ(none->width, 0);
    CHECK_EQ(aff::rle_area(none.value()), uint64_t(0));
    aff::rle one = make_rle(4, 4, {5, 2, 2, 2, 5});
    auto same = aff::rle_merge({one});
    REQUIRE(same);
    CHECK(same.value() == one);
    auto mixed = aff::rle_merge({one, make_rle(3, 4, {3, 2, 1, 2, 4})});
    REQUIRE(!mixed);
    CHECK_EQ(mixed.error().code, aff::errc::size_mismatch);
    // Disjoint halves: union is full, intersection empty.
    aff::rle left = make_rle(2, 2, {0, 2, 2}), right = make_rle(2, 2, {2, 2});
    auto u = aff::rle_merge({left, right});
    REQUIRE(u);
    CHECK(u->counts == (std::vector<uint32_t>{0, 4}));
    auto i = aff::rle_merge({left, right}, true);
    REQUIRE(i);
    CHECK(i->counts == (std::vector<uint32_t>{4}));
}

TEST(rle_box_vs_mask_bbox) {
    test_util::rng g(777u);
    for (int i = 0; i < 150; ++i) {
        const int h = g.range(1, 30), w = g.range(1, 30);
        aff::mask m = test_util::random_mask(g, w, h);
        aff::rle r = aff::rle_encode(m.view());
        aff::box from_mask{-1, -1, -1, -1}, from_rle{-2, -2, -2, -2};
        const bool a = aff::mask_bbox(m.view(), from_mask);
        const bool b = aff::rle_box(r, from_rle);
        CHECK_EQ(a, b);
        CHECK_EQ(b, test_util::brute_area(m.view()) > 0);
        if (a && b) CHECK(from_mask == from_rle);
        // pycocotools toBbox agrees on x and w always; on y/h exactly when no foreground run
        // crosses a column boundary, and then matches the tight box too.
        aff::coco_bbox cb = aff::rle_bbox(r);
        if (a) {
            CHECK_EQ(cb.x, from_mask.x1);
            CHECK_EQ(cb.w, from_mask.x2 - from_mask.x1 + 1);
        }
    }
}

TEST(rle_bbox_quirk_run_crossing_column) {
    // H = 5, W = 3. Foreground: column 0 rows 3-4 and column 1 row 0, one run of 3 pixels in
    // column-major order (indices 3, 4, 5): counts 3 3 9. The run crosses the column 0/1 boundary,
    // so pycocotools' toBbox sets the y range to the full height: [0, 0, 2, 5].
    aff::mask m = mask_from_rows("010/000/000/100/100");
    aff::rle r = aff::rle_encode(m.view());
    CHECK(r.counts == (std::vector<uint32_t>{3, 3, 9}));
    aff::coco_bbox b = aff::rle_bbox(r);
    CHECK_EQ(b.x, 0.0);
    CHECK_EQ(b.y, 0.0);
    CHECK_EQ(b.w, 2.0);
    CHECK_EQ(b.h, 5.0);
    // Contrast: the same columns, but the run ends at row 3 and a separate run starts at row 1 of
    // column 1 (no crossing): the y range is the tight one, rows 1..3.
    aff::mask n = mask_from_rows("000/010/000/100/000");
    aff::rle rn = aff::rle_encode(n.view());
    CHECK(rn.counts == (std::vector<uint32_t>{3, 1, 2, 1, 8}));
    aff::coco_bbox bn = aff::rle_bbox(rn);
    CHECK_EQ(bn.x, 0.0);
    CHECK_EQ(bn.y, 1.0);
    CHECK_EQ(bn.w, 2.0);
    CHECK_EQ(bn.h, 3.0);
    // A run spanning three columns in a 4-row mask: indices 2..9 -> x 0..2, full height.
    aff::rle long_run = make_rle(4, 4, {2, 8, 6});
    aff::coco_bbox bl = aff::rle_bbox(long_run);
    CHECK_EQ(bl.x, 0.0);
    CHECK_EQ(bl.y, 0.0);
    CHECK_EQ(bl.w, 3.0);
    CHECK_EQ(bl.h, 4.0);
}

AFF_TEST_MAIN()

namespace {
// The compressed string of 64-bit counts (the spec's rule, coco-rle.md), for counts beyond uint32.
std::string spec_string_wide(const std::vector<int64_t>& cnts) {
    std::string s;
    for (size_t i = 0; i < cnts.size(); ++i) {
        int64_t x = cnts[i];
        if (i > 2) x -= cnts[i - 2];
        bool more = true;
        while (more) {
            int64_t c = x & 0x1f;
            x >>= 5;
            more = (c & 0x10) ? x != -1 : x != 0;
            if (more) c |= 0x20;
            s.push_back(char(c + 48));
        }
    }
    return s;
}
// Appends a run of `n` pixels of value `fg` to counts that alternate zeros/ones, splitting runs longer
// than a 32-bit count with zero-length runs of the other value (hand construction for huge masks).
void push_run(std::vector<uint32_t>& c, uint64_t n, bool fg) {
    if (c.size() % 2 != (fg ? 1u : 0u)) c.push_back(0);
    while (n > 0xFFFFFFFFull) {
        c.push_back(0xFFFFFFFFu);
        c.push_back(0);
        n -= 0xFFFFFFFFull;
    }
    c.push_back(uint32_t(n));
}
}  // namespace

TEST(rle_decode_window_matches_full_decode) {
    // Random masks; windows inside, across the edges and wholly outside: every window pixel equals the
    // full decode's pixel, or 0 outside the mask.
    test_util::rng g(11);
    for (int t = 0; t < 40; ++t) {
        const int w = 1 + int(g.next() % 23), h = 1 + int(g.next() % 17);
        aff::mask m(w, h);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) m.span().set(x, y, g.next() % 3 == 0);
        const aff::rle r = aff::rle_encode(m.view());
        const int x0 = int(g.next() % uint64_t(w + 6)) - 3, y0 = int(g.next() % uint64_t(h + 6)) - 3;
        const int ww = 1 + int(g.next() % 12), wh = 1 + int(g.next() % 12);
        aff::mask win(ww, wh, 7);
        aff::rle_decode_window(r, x0, y0, win.span());
        for (int y = 0; y < wh; ++y)
            for (int x = 0; x < ww; ++x) {
                const int sx = x + x0, sy = y + y0;
                const int want = (sx >= 0 && sy >= 0 && sx < w && sy < h) ? m.view().at(sx, sy) : 0;
                REQUIRE(int(win.view().row(y)[x]) == want);
            }
    }
}

TEST(rle_point_padded_border_left_half) {
    // 4 rows x 6 columns, columns 0..2 foreground. Image-edge rule: only columns 3..5 are background,
    // distances per column 3, 2, 1: the peak is x = 0, first row -> (0, 0). Padded rule (outside is
    // background): distance min(x+1, 3-x, y+1, 4-y) -> 2 at x = 1, rows 1 and 2; row-major -> (1, 1).
    aff::mask m(6, 4);
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 3; ++x) m.span().set(x, y, 1);
    const aff::rle r = aff::rle_encode(m.view());
    auto pad = aff::rle_point(r);  // default: distance peak, padded border
    REQUIRE(pad && pad->has_value());
    CHECK_EQ((*pad)->x, 1.0);
    CHECK_EQ((*pad)->y, 1.0);
    auto edge = aff::rle_point(r, aff::point_method::distance_peak, aff::point_border::image_edge);
    REQUIRE(edge && edge->has_value());
    CHECK_EQ((*edge)->x, 0.0);
    CHECK_EQ((*edge)->y, 0.0);
    // centroid: mean x = 1, mean y = 1.5 -> rounded half up (1, 2), either border
    auto c = aff::rle_point(r, aff::point_method::centroid);
    REQUIRE(c && c->has_value());
    CHECK_EQ((*c)->x, 1.0);
    CHECK_EQ((*c)->y, 2.0);
    // empty mask: no point, no error
    auto e = aff::rle_point(aff::rle_empty(4, 6));
    REQUIRE(e);
    CHECK(!e->has_value());
}

TEST(rle_point_on_a_huge_mask_decodes_only_a_window) {
    // 1e6 x 1e6 (1e12 pixels, never decodable) with a 3x3 square at columns 500000..500002, rows
    // 10..12: the point is the square's centre (500001, 11), found from a 5x5 window.
    const uint64_t H = 1000000, W = 1000000;
    std::vector<uint32_t> c;
    uint64_t pos = 0;
    for (uint64_t x = 500000; x <= 500002; ++x) {
        push_run(c, x * H + 10 - pos, false);
        push_run(c, 3, true);
        pos = x * H + 13;
    }
    push_run(c, H * W - pos, false);
    aff::rle r;
    r.height = int(H);
    r.width = int(W);
    r.counts = c;
    REQUIRE(aff::rle_validate(r));
    CHECK_EQ(aff::rle_area(r), uint64_t(9));
    auto p = aff::rle_point(r);
    REQUIRE(p && p->has_value());
    CHECK_EQ((*p)->x, 500001.0);
    CHECK_EQ((*p)->y, 11.0);
    // the whole mask is refused before any allocation, naming the size
    aff::status st = aff::rle_check_decodable(r.height, r.width, "the mask");
    REQUIRE(!st);
    CHECK(st.error().code == aff::errc::unsupported);
    CHECK(st.error().message.find("[1000000, 1000000]") != std::string::npos);
    CHECK(st.error().message.find("1000000000000 pixels") != std::string::npos);
    CHECK(aff::rle_check_decodable(16384, 16384, "x"));
    CHECK(!aff::rle_check_decodable(16384, 16385, "x"));
    // a full-foreground huge mask: the window itself is too large -> an error, not an allocation
    std::vector<uint32_t> full;
    push_run(full, 0, false);
    push_run(full, 60000ull * 60000ull, true);
    aff::rle big;
    big.height = big.width = 60000;
    big.counts = full;
    REQUIRE(aff::rle_validate(big));
    auto q = aff::rle_point(big);
    REQUIRE(!q);
    CHECK(q.error().code == aff::errc::unsupported);
}

TEST(rle_counts_beyond_32_bits_are_refused) {
    // A single run > 2^32 - 1 cannot be stored (pycocotools' counts are 32-bit): a clear error, never a
    // silently truncated count. 70000 x 70000 = 4.9e9 pixels in one zero run.
    auto r = aff::rle_from_counts({int64_t(70000) * 70000}, 70000, 70000);
    REQUIRE(!r);
    CHECK(r.error().message.find("4294967295") != std::string::npos);
    // the same through the compressed string: one count of 4.9e9
    auto s = aff::rle_from_string(spec_string_wide({int64_t(70000) * 70000}), 70000, 70000);
    REQUIRE(!s);
    CHECK(s.error().message.find("4294967295") != std::string::npos);
}

TEST(rle_merge_and_empty_keep_runs_beyond_32_bits) {
    // A 1e6 x 1e6 mask with one foreground pixel at column 500000, row 10: its first zero run is
    // 5e11 + 10 pixels, more than a 32-bit count. merge (of one part, of two) and rle_empty must split such
    // runs with zero-length runs instead of truncating them: area, box and validity are kept.
    const uint64_t H = 1000000, W = 1000000;
    std::vector<uint32_t> c;
    push_run(c, 500000 * H + 10, false);
    push_run(c, 1, true);
    push_run(c, H * W - (500000 * H + 11), false);
    aff::rle r;
    r.height = int(H);
    r.width = int(W);
    r.counts = c;
    REQUIRE(aff::rle_validate(r));
    for (const auto& parts : {std::vector<aff::rle>{r}, std::vector<aff::rle>{r, r}}) {
        auto m = aff::rle_merge(parts);
        REQUIRE(m);
        CHECK(aff::rle_validate(*m));
        CHECK_EQ(aff::rle_area(*m), uint64_t(1));
        aff::box b;
        REQUIRE(aff::rle_box(*m, b));
        CHECK_EQ(b.x1, 500000.0);
        CHECK_EQ(b.y1, 10.0);
    }
    aff::rle e = aff::rle_empty(int(H), int(W));
    CHECK(aff::rle_validate(e));
    CHECK_EQ(aff::rle_area(e), uint64_t(0));
    CHECK_EQ(aff::rle_intersection_area(e, r), uint64_t(0));
}
