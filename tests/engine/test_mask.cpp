// Tests of mask.h: area, bbox, representative points (distance-transform peak, centroid), union,
// and the exact Euclidean distance transform. Expected values: hand computation and brute force.
// ref: docs/reference/affordance-r1.md section 3 (GT point = distance-transform peak).
#include "aff/mask.h"

#include <cstdint>
#include <limits>
#include <vector>

#include "check.h"
#include "test_util.h"

namespace {

aff::mask rect_mask(int w, int h, int x1, int y1, int x2, int y2) {
    aff::mask m(w, h);
    for (int y = y1; y <= y2; ++y)
        for (int x = x1; x <= x2; ++x) m.span().set(x, y, 1);
    return m;
}

// Squared distance to the nearest background pixel inside the image (0 on background).
std::vector<double> brute_distance_sq(aff::mask_view m) {
    std::vector<double> d(size_t(m.width) * size_t(m.height), 0.0);
    for (int y = 0; y < m.height; ++y)
        for (int x = 0; x < m.width; ++x) {
            if (!m.at(x, y)) continue;
            double best = std::numeric_limits<double>::infinity();
            for (int v = 0; v < m.height; ++v)
                for (int u = 0; u < m.width; ++u)
                    if (!m.at(u, v)) {
                        const double dd = double(u - x) * (u - x) + double(v - y) * (v - y);
                        if (dd < best) best = dd;
                    }
            d[size_t(y) * size_t(m.width) + size_t(x)] = best;
        }
    return d;
}

}  // namespace

TEST(mask_area_basic) {
    CHECK_EQ(aff::mask_area(aff::mask(5, 4).view()), int64_t(0));
    CHECK_EQ(aff::mask_area(aff::mask(5, 4, 1).view()), int64_t(20));
    CHECK_EQ(aff::mask_area(rect_mask(10, 8, 2, 1, 6, 5).view()), int64_t(25));
    // Any non-zero byte is foreground.
    aff::mask m(3, 1);
    m.span().set(0, 0, 255);
    m.span().set(2, 0, 7);
    CHECK_EQ(aff::mask_area(m.view()), int64_t(2));
    CHECK_EQ(aff::mask_area(aff::mask(0, 0).view()), int64_t(0));
}

TEST(mask_area_strided_view) {
    // 3 x 2 view over rows of 5 bytes; the 2 padding bytes per row are set and must be ignored.
    std::vector<uint8_t> buf = {1, 0, 1, 9, 9,  //
                                0, 0, 1, 9, 9};
    aff::mask_view v(buf.data(), 3, 2, 5);
    CHECK_EQ(aff::mask_area(v), int64_t(3));
    aff::box b;
    REQUIRE(aff::mask_bbox(v, b));
    CHECK(b == (aff::box{0, 0, 2, 1}));
}

TEST(mask_bbox_cases) {
    aff::box b{-1, -2, -3, -4};
    CHECK(!aff::mask_bbox(aff::mask(6, 6).view(), b));
    CHECK(b == (aff::box{-1, -2, -3, -4}));  // untouched when empty
    REQUIRE(aff::mask_bbox(rect_mask(10, 8, 2, 1, 6, 5).view(), b));
    CHECK(b == (aff::box{2, 1, 6, 5}));  // inclusive bounds
    aff::mask one(7, 9);
    one.span().set(6, 8, 1);
    REQUIRE(aff::mask_bbox(one.view(), b));
    CHECK(b == (aff::box{6, 8, 6, 8}));
    // Two separate pixels span the box between them.
    aff::mask two(10, 10);
    two.span().set(1, 7, 1);
    two.span().set(8, 2, 1);
    REQUIRE(aff::mask_bbox(two.view(), b));
    CHECK(b == (aff::box{1, 2, 8, 7}));
}

TEST(mask_bbox_random_vs_brute_force) {
    test_util::rng g(31337u);
    for (int i = 0; i < 100; ++i) {
        const int w = g.range(1, 25), h = g.range(1, 25);
        aff::mask m = test_util::random_mask(g, w, h);
        int x1 = w, y1 = h, x2 = -1, y2 = -1;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                if (m.view().at(x, y)) {
                    x1 = x < x1 ? x : x1;
                    y1 = y < y1 ? y : y1;
                    x2 = x > x2 ? x : x2;
                    y2 = y > y2 ? y : y2;
                }
        aff::box b;
        const bool any = aff::mask_bbox(m.view(), b);
        CHECK_EQ(any, x2 >= 0);
        if (any && x2 >= 0) CHECK(b == (aff::box{double(x1), double(y1), double(x2), double(y2)}));
    }
}

TEST(mask_point_peak_square_centre) {
    // 5x5 square x 2..6, y 1..5 in a 10 x 8 image. The centre (4, 3) is 3 px from the background
    // on all four sides (columns 1 and 7, rows 0 and 6); every other pixel is closer.
    aff::mask m = rect_mask(10, 8, 2, 1, 6, 5);
    aff::point p;
    REQUIRE(aff::mask_point(m.view(), p));  // default method: distance_peak
    CHECK(p == (aff::point{4, 3}));
    REQUIRE(aff::mask_point(m.view(), p, aff::point_method::distance_peak));
    CHECK(p == (aff::point{4, 3}));
    // The same square stored as 255: any non-zero byte is foreground.
    aff::mask m255 = rect_mask(10, 8, 2, 1, 6, 5);
    for (int y = 1; y <= 5; ++y)
        for (int x = 2; x <= 6; ++x) m255.span().set(x, y, 255);
    REQUIRE(aff::mask_point(m255.view(), p));
    CHECK(p == (aff::point{4, 3}));
    std::vector<double> d = aff::mask_distance_sq(m.view());
    REQUIRE(d.size() == size_t(80));
    CHECK(aff::mask_distance_sq(m255.view()) == d);
    CHECK_EQ(d[3 * 10 + 4], 9.0);
    CHECK_EQ(d[3 * 10 + 3], 4.0);  // (3,3): column 1 is 2 away
    CHECK_EQ(d[1 * 10 + 2], 1.0);  // the corner (2,1)
    CHECK_EQ(d[0], 0.0);           // background
}

TEST(mask_point_peak_ties_row_major) {
    // 7 wide x 5 tall rectangle x 2..8, y 1..5 in 11 x 7: (4,3), (5,3), (6,3) all have squared
    // distance 9 (rows 0 and 6 are 3 away): the first in row-major order wins.
    aff::point p;
    REQUIRE(aff::mask_point(rect_mask(11, 7, 2, 1, 8, 5).view(), p));
    CHECK(p == (aff::point{4, 3}));
    // 2x2 square x 3..4, y 2..3 in 8 x 6: all four pixels at distance 1 -> (3, 2).
    REQUIRE(aff::mask_point(rect_mask(8, 6, 3, 2, 4, 3).view(), p));
    CHECK(p == (aff::point{3, 2}));
    // A vertical bar x = 5, y 1..6 in 9 x 8: every pixel at distance 1 -> the top one.
    REQUIRE(aff::mask_point(rect_mask(9, 8, 5, 1, 5, 6).view(), p));
    CHECK(p == (aff::point{5, 1}));
}

TEST(mask_point_peak_border_is_not_background) {
    // Foreground x 0..3, y 1..3 in a 9 x 5 image: it touches the left border. Outside the image is
    // NOT background, so (0,2) is 2 from rows 0 and 4 (d^2 = 4), as are (1,2) and (2,2); (3,2) is 1
    // from column 4. Peak 4, first in row-major: (0, 2). (Were the outside background, (0,2) would
    // be 1 away and the answer (1, 2).)
    aff::mask m = rect_mask(9, 5, 0, 1, 3, 3);
    aff::point p;
    REQUIRE(aff::mask_point(m.view(), p));
    CHECK(p == (aff::point{0, 2}));
    std::vector<double> d = aff::mask_distance_sq(m.view());
    REQUIRE(d.size() == size_t(45));
    CHECK_EQ(d[2 * 9 + 0], 4.0);
    CHECK_EQ(d[2 * 9 + 1], 4.0);
    CHECK_EQ(d[2 * 9 + 2], 4.0);
    CHECK_EQ(d[2 * 9 + 3], 1.0);
    CHECK_EQ(d[1 * 9 + 0], 1.0);
    // Columns 0..3 of a 7 x 3 image, all rows: the only background is column 4 onwards, so the
    // distance is 4 - x: d^2 = 16, 9, 4, 1. The peak is column 0, first row: (0, 0).
    aff::mask half = rect_mask(7, 3, 0, 0, 3, 2);
    REQUIRE(aff::mask_point(half.view(), p));
    CHECK(p == (aff::point{0, 0}));
    std::vector<double> dh = aff::mask_distance_sq(half.view());
    REQUIRE(dh.size() == size_t(21));
    for (int y = 0; y < 3; ++y) {
        CHECK_EQ(dh[size_t(y) * 7 + 0], 16.0);
        CHECK_EQ(dh[size_t(y) * 7 + 1], 9.0);
        CHECK_EQ(dh[size_t(y) * 7 + 2], 4.0);
        CHECK_EQ(dh[size_t(y) * 7 + 3], 1.0);
        CHECK_EQ(dh[size_t(y) * 7 + 4], 0.0);
    }
}

TEST(mask_point_peak_inside_mask) {
    // An L shape: the peak is always a foreground pixel (unlike the centroid).
    aff::mask m(12, 12);
    for (int y = 0; y < 12; ++y)
        for (int x = 0; x < 12; ++x)
            if ((x >= 1 && x <= 3 && y >= 1 && y <= 10) || (y >= 8 && y <= 10 && x >= 1 && x <= 10))
                m.span().set(x, y, 1);
    aff::point p;
    REQUIRE(aff::mask_point(m.view(), p));
    CHECK(m.view().at(int(p.x), int(p.y)));
    CHECK(p.x == double(int(p.x)) && p.y == double(int(p.y)));  // integer pixel address
}

TEST(mask_point_empty) {
    aff::point p{-5, -5};
    CHECK(!aff::mask_point(aff::mask(4, 4).view(), p));
    CHECK(!aff::mask_point(aff::mask(4, 4).view(), p, aff::point_method::centroid));
}

TEST(mask_point_centroid) {
    aff::point p;
    // Pixels (0,0), (1,0), (3,1): mean x = 4/3 -> 1, mean y = 1/3 -> 0.
    aff::mask a(5, 3);
    a.span().set(0, 0, 1);
    a.span().set(1, 0, 1);
    a.span().set(3, 1, 1);
    REQUIRE(aff::mask_point(a.view(), p, aff::point_method::centroid));
    CHECK(p == (aff::point{1, 0}));
    // Any non-zero byte is foreground: the same pixels stored as 255 and 7 give the same point.
    aff::mask a2(5, 3);
    a2.span().set(0, 0, 255);
    a2.span().set(1, 0, 7);
    a2.span().set(3, 1, 128);
    REQUIRE(aff::mask_point(a2.view(), p, aff::point_method::centroid));
    CHECK(p == (aff::point{1, 0}));
    // Half up: (0,0), (1,0) -> x 0.5 -> 1; (2,1), (2,2) -> y 1.5 -> 2.
    aff::mask b(3, 3);
    b.span().set(0, 0, 1);
    b.span().set(1, 0, 1);
    REQUIRE(aff::mask_point(b.view(), p, aff::point_method::centroid));
    CHECK(p == (aff::point{1, 0}));
    aff::mask c(4, 4);
    c.span().set(2, 1, 1);
    c.span().set(2, 2, 1);
    REQUIRE(aff::mask_point(c.view(), p, aff::point_method::centroid));
    CHECK(p == (aff::point{2, 2}));
    // A ring (3x3 minus its centre): the centroid (1,1) lies outside the mask.
    aff::mask ring(3, 3, 1);
    ring.span().set(1, 1, 0);
    REQUIRE(aff::mask_point(ring.view(), p, aff::point_method::centroid));
    CHECK(p == (aff::point{1, 1}));
    // A filled rectangle x 2..7, y 1..4: mean (4.5, 2.5) -> (5, 3).
    REQUIRE(aff::mask_point(rect_mask(10, 8, 2, 1, 7, 4).view(), p, aff::point_method::centroid));
    CHECK(p == (aff::point{5, 3}));
}

TEST(mask_union_into_basic) {
    aff::mask dst(4, 3), src(4, 3);
    dst.span().set(0, 0, 1);
    src.span().set(0, 0, 1);
    src.span().set(3, 2, 7);  // any non-zero source byte is foreground; written as 1
    src.span().set(1, 1, 1);
    REQUIRE(aff::mask_union_into(dst.span(), src.view()));
    CHECK(dst.view().at(0, 0));
    CHECK(dst.view().at(1, 1));
    CHECK(dst.view().at(3, 2));
    CHECK_EQ(int(dst.view().row(2)[3]), 1);
    CHECK_EQ(int(dst.view().row(1)[1]), 1);
    CHECK_EQ(aff::mask_area(dst.view()), int64_t(3));
    // src untouched
    CHECK_EQ(int(src.view().row(2)[3]), 7);
    CHECK_EQ(aff::mask_area(src.view()), int64_t(3));
}

TEST(mask_union_into_size_mismatch) {
    aff::mask dst(4, 3), src(3, 4, 1);
    aff::status s = aff::mask_union_into(dst.span(), src.view());
    REQUIRE(!s);
    CHECK_EQ(s.error().code, aff::errc::size_mismatch);
    CHECK_EQ(aff::mask_area(dst.view()), int64_t(0));  // nothing written
    aff::mask wider(5, 3, 1);
    aff::status t = aff::mask_union_into(dst.span(), wider.view());
    REQUIRE(!t);
    CHECK_EQ(t.error().code, aff::errc::size_mismatch);
}

TEST(mask_union_into_random_strided) {
    test_util::rng g(5u);
    for (int i = 0; i < 40; ++i) {
        const int w = g.range(1, 20), h = g.range(1, 20), pad = g.range(0, 3);
        aff::mask a = test_util::random_mask(g, w, h), b = test_util::random_mask(g, w, h);
        // dst is a strided copy of a with padding bytes 0xEE that must stay untouched
        std::vector<uint8_t> buf(size_t(w + pad) * size_t(h), 0xEE);
        aff::mask_span dst(buf.data(), w, h, w + pad);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) dst.set(x, y, a.view().row(y)[x]);
        REQUIRE(aff::mask_union_into(dst, b.view()));
        for (int y = 0; y < h; ++y) {
            for (int x = 0; x < w; ++x) CHECK_EQ(dst.at(x, y), a.view().at(x, y) || b.view().at(x, y));
            for (int x = w; x < w + pad; ++x) CHECK_EQ(int(dst.row(y)[x]), 0xEE);
        }
    }
}

TEST(mask_distance_sq_vs_brute_force) {
    test_util::rng g(271828u);
    int checked = 0;
    for (int i = 0; i < 120; ++i) {
        const int w = g.range(1, 14), h = g.range(1, 14);
        aff::mask m = test_util::random_mask(g, w, h);
        // keep at least one background pixel (otherwise the distance is undefined)
        m.span().set(g.range(0, w - 1), g.range(0, h - 1), 0);
        std::vector<double> got = aff::mask_distance_sq(m.view());
        std::vector<double> expect = brute_distance_sq(m.view());
        REQUIRE(got.size() == expect.size());
        for (size_t k = 0; k < got.size(); ++k) CHECK_EQ(got[k], expect[k]);
        // the distance peak is the first maximum in row-major order
        size_t best = 0;
        for (size_t k = 1; k < expect.size(); ++k)
            if (expect[k] > expect[best]) best = k;
        aff::point p;
        if (expect[best] > 0) {
            REQUIRE(aff::mask_point(m.view(), p));
            CHECK(p == (aff::point{double(best % size_t(w)), double(best / size_t(w))}));
            ++checked;
        }
    }
    CHECK(checked > 50);
}

AFF_TEST_MAIN()
