// Tests of polygon.h: COCO polygons and boxes rasterised as pycocotools' maskApi.c rleFrPoly does.
//
// pycocotools is not installed here, so every expected value below is traced BY HAND through
// rleFrPoly's arithmetic (the derivation is written next to each case). The steps, for reference:
//   1. each vertex: X = (int)(5x + 0.5), Y = (int)(5y + 0.5) (truncation); the outline is closed.
//   2. each edge is walked on the 5x grid along its longer axis (dx >= dy: x steps, y = (int)(ys + s t
//      + 0.5) with s = (ye - ys) / dx; else y steps, x likewise), starting from the lower end of that
//      axis (the "flip"), the samples listed from the edge's start to its end.
//   3. for consecutive samples j-1, j with u[j] != u[j-1]: xd = (min-ish(u) + 0.5) / 5 - 0.5 where
//      min-ish = u[j] if u[j] < u[j-1] else u[j] - 1 (= u[j-1]); kept only when xd is an integer in
//      [0, W-1], i.e. when the crossing is from u = 5x + 2 to 5x + 3 (or back). Its row is
//      yd = ceil(clamp((min(v[j], v[j-1]) + 0.5) / 5 - 0.5, 0, H)).
//   4. the boundaries x * H + yd, plus H * W, are sorted; their differences are the counts (a zero
//      difference cancels: the next count is added to the previous one).
// Expected values therefore never come from running our own code.
#include "aff/polygon.h"

#include <cmath>
#include <cstdint>
#include <vector>

#include "check.h"
#include "test_util.h"

namespace {

std::vector<uint32_t> counts_of(const aff::result<aff::rle>& r) {
    if (!r) return {};
    return r->counts;
}

uint32_t area_of(const aff::result<aff::rle>& r) { return r ? uint32_t(aff::rle_area(*r)) : 0u; }

}  // namespace

// Axis-aligned square (0,0) (10,0) (10,10) (0,10) on 20 x 20.
// 5x grid: (0,0) (50,0) (50,50) (0,50).
//  edge 0 (0,0)->(50,0): dx = 50 >= dy = 0, no flip, s = 0: u = 0..50, v = 0. Rising u: min-ish =
//    u[j-1]; integer xd when u[j-1] = 2, 7, ..., 47 -> x = 0..9; yd = ceil((0.5)/5 - 0.5 = -0.4 -> 0) = 0.
//  edge 1 (50,0)->(50,50): u stays 50, no boundary.
//  edge 2 (50,50)->(0,50): flip (xs > xe); samples u = 50..0, v = 50. Falling u: min-ish = u[j] =
//    47, 42, ..., 2 -> x = 9..0; yd = ceil(50.5/5 - 0.5 = 9.6) = 10.
//  edge 3: u stays 0.
// Boundaries x*20 + {0, 10} for x = 0..9, then 400: 0 10 20 30 ... 190 400 -> counts 0, 19 x 10, 210.
// Area 10 x 10 = 100 (pixels 0..9 on both axes: their centres lie inside).
TEST(square_integer_corners) {
    auto r = aff::rle_from_polygon({0, 0, 10, 0, 10, 10, 0, 10}, 20, 20);
    REQUIRE(r);
    std::vector<uint32_t> want = {0};
    for (int i = 0; i < 19; ++i) want.push_back(10);
    want.push_back(210);
    CHECK_EQ(r->counts, want);
    CHECK_EQ(aff::rle_area(*r), 100u);
    CHECK_EQ(r->height, 20);
    CHECK_EQ(r->width, 20);
}

// Axis-aligned rectangle with fractional corners (binary-exact quarters, so no decimal rounding
// enters): (2.25,1.5) (7.75,1.5) (7.75,5.75) (2.25,5.75) on H = 10, W = 12.
// 5x grid: X = int(11.25 + .5) = 11, int(38.75 + .5) = 39; Y = int(7.5 + .5) = 8, int(28.75 + .5) = 29.
//  edge 0 (11,8)->(39,8): rising u 11..39; u[j-1] = 12, 17, 22, 27, 32, 37 -> x = 2..7;
//    yd = ceil(8.5/5 - 0.5 = 1.2) = 2.
//  edge 2 (39,29)->(11,29): falling; u[j] = 37, ..., 12 -> x = 7..2; yd = ceil(29.5/5 - 0.5 = 5.4) = 6.
// Columns 2..7 hold rows 2..5: boundaries x*10 + {2, 6}: 22 26 32 36 ... 72 76, then 120 ->
// counts 22, (4, 6) x 5, 4, 44; area 6 x 4 = 24.
TEST(rectangle_fractional_corners) {
    auto r = aff::rle_from_polygon({2.25, 1.5, 7.75, 1.5, 7.75, 5.75, 2.25, 5.75}, 10, 12);
    REQUIRE(r);
    CHECK_EQ(r->counts, (std::vector<uint32_t>{22, 4, 6, 4, 6, 4, 6, 4, 6, 4, 6, 4, 44}));
    CHECK_EQ(aff::rle_area(*r), 24u);
    // The same box through rleFrBbox: [x, y, w, h] = [2.25, 1.5, 5.5, 4.25] -> the polygon
    // (2.25,1.5) (2.25,5.75) (7.75,5.75) (7.75,1.5), the other orientation. Its horizontal edges are
    // (11,29)->(39,29) (rising u, yd 6) and (39,8)->(11,8) (falling u, yd 2): the same boundaries.
    auto b = aff::rle_from_bbox({2.25, 1.5, 5.5, 4.25}, 10, 12);
    REQUIRE(b);
    CHECK_EQ(b->counts, r->counts);
}

// Triangle (1,1) (9,1) (5,7) on 10 x 10; true area 8 * 6 / 2 = 24.
// 5x grid: (5,5) (45,5) (25,35).
//  edge 0 (5,5)->(45,5): rising u; u[j-1] = 7, 12, ..., 42 -> x = 1..8, yd = ceil(5.5/5 - .5 = 0.6) = 1.
//  edge 1 (45,5)->(25,35): dx = 20 < dy = 30, ys < ye: no flip; s = -20/30; v = 5 + d,
//    u = (int)(45 + s d + 0.5) = floor(45.5 - 2d/3): d = 0..30 gives 45 44 44 43 42 42 41 40 40 39 38
//    38 37 36 36 35 34 34 33 32 32 31 30 30 29 28 28 27 26 26 25. Falling u, min-ish = u[j]; the
//    integer xd are u = 42 (d = 4), 37 (d = 12), 32 (d = 19), 27 (d = 27) -> x = 8, 7, 6, 5, with
//    yd from v[j-1] = 4 + d: 8 -> ceil(1.2) = 2; 16 -> ceil(2.8) = 3; 23 -> ceil(4.2) = 5; 31 -> ceil(5.8) = 6.
//  edge 2 (25,35)->(5,5): dx < dy and ys > ye: flip to (5,5)->(25,35), s = 20/30, t = 30 - d;
//    v = 5 + t, u = floor(5.5 + 2t/3): t = 30..0 gives 25 24 24 23 22 22 21 20 20 19 18 18 17 16 16 15
//    14 14 13 12 12 11 10 10 9 8 8 7 6 6 5. Falling u; integer xd for the NEW value u[j] = 22 (t = 26),
//    17 (t = 18), 12 (t = 11), 7 (t = 3) -> x = 4, 3, 2, 1, with yd from min(v) = v[j] = 5 + t:
//    31 -> 6, 23 -> 5, 16 -> 3, 8 -> 2.
// Columns (toggles): x=1 {1,2}, 2 {1,3}, 3 {1,5}, 4 {1,6}, 5 {1,6}, 6 {1,5}, 7 {1,3}, 8 {1,2}
// -> rows 1, 2, 4, 5, 5, 4, 2, 1 = 24 pixels. Boundaries 11 12 21 23 31 35 41 46 51 56 61 65 71 73 81
// 82, then 100 -> counts 11 1 9 2 8 4 6 5 5 5 5 4 6 2 8 1 18.
TEST(triangle) {
    auto r = aff::rle_from_polygon({1, 1, 9, 1, 5, 7}, 10, 10);
    REQUIRE(r);
    CHECK_EQ(r->counts, (std::vector<uint32_t>{11, 1, 9, 2, 8, 4, 6, 5, 5, 5, 5, 4, 6, 2, 8, 1, 18}));
    CHECK_EQ(aff::rle_area(*r), 24u);
    // Reversed orientation: each edge is walked from the same lower end (the flip), so the same mask.
    CHECK_EQ(counts_of(aff::rle_from_polygon({5, 7, 9, 1, 1, 1}, 10, 10)), r->counts);
    // A repeated vertex (a degenerate edge; the reference divides 0 by 0 there) changes nothing, nor
    // does an explicitly closed outline (first vertex repeated at the end).
    CHECK_EQ(counts_of(aff::rle_from_polygon({1, 1, 9, 1, 9, 1, 5, 7}, 10, 10)), r->counts);
    CHECK_EQ(counts_of(aff::rle_from_polygon({1, 1, 9, 1, 5, 7, 1, 1}, 10, 10)), r->counts);
}

// A square rotated by 45 degrees: (5,1) (9,5) (5,9) (1,5) on 10 x 10, side 4 * sqrt(2), area 32.
// 5x grid: (25,5) (45,25) (25,45) (5,25); every edge has dx = dy = 20, so x steps (dx >= dy).
//  edge 0 (25,5)->(45,25): no flip, s = 1, u = 25 + d, v = 5 + d. Rising u, u[j-1] = 27, 32, 37, 42
//    -> x = 5..8, yd from v[j-1] = u[j-1] - 20 = 7, 12, 17, 22: (7.5)/5 - .5 = 1.0 exactly -> 1; 2; 3; 4.
//  edge 1 (45,25)->(25,45): flip (xs > xe) to (25,45)->(45,25), s = -1, t = 20 - d: u = 25 + t falls
//    45..25 while v = 45 - t rises. Falling u: u[j] = 42, 37, 32, 27 -> x = 8..5, yd from v[j-1] =
//    69 - u[j] = 27, 32, 37, 42 -> 5, 6, 7, 8.
//  edge 2 (25,45)->(5,25): flip to (5,25)->(25,45), s = 1: u = 5 + t and v = 25 + t both fall.
//    u[j] = 22, 17, 12, 7 -> x = 4..1, yd from v[j] = u[j] + 20 = 42, 37, 32, 27 -> 8, 7, 6, 5.
//  edge 3 (5,25)->(25,5): no flip, s = -1: u = 5 + d rises, v = 25 - d falls. u[j-1] = 7, 12, 17, 22
//    -> x = 1..4, yd from v[j] = 29 - u[j-1] = 22, 17, 12, 7 -> 4, 3, 2, 1.
// Columns: x=1 {4,5}, 2 {3,6}, 3 {2,7}, 4 {1,8}, 5 {1,8}, 6 {2,7}, 7 {3,6}, 8 {4,5} -> 1 3 5 7 7 5 3 1
// = 32. Boundaries 14 15 23 26 32 37 41 48 51 58 62 67 73 76 84 85, 100 ->
// counts 14 1 8 3 6 5 4 7 3 7 4 5 6 3 8 1 15.
TEST(rotated_square) {
    auto r = aff::rle_from_polygon({5, 1, 9, 5, 5, 9, 1, 5}, 10, 10);
    REQUIRE(r);
    CHECK_EQ(r->counts, (std::vector<uint32_t>{14, 1, 8, 3, 6, 5, 4, 7, 3, 7, 4, 5, 6, 3, 8, 1, 15}));
    CHECK_EQ(aff::rle_area(*r), 32u);
    // Starting the outline at another vertex walks the same edges: the same mask.
    CHECK_EQ(counts_of(aff::rle_from_polygon({9, 5, 5, 9, 1, 5, 5, 1}, 10, 10)), r->counts);
}

// Slanted edges with a half-pixel slope, where the rounding of the walked coordinate decides rows.
// Shallow: (0.5,0.5) (8.5,4.5) (0.5,4.5) on H = 6, W = 10; true area 8 * 4 / 2 = 16.
// 5x grid: X = int(2.5 + .5) = 3, int(42.5 + .5) = 43; Y = int(2.5 + .5) = 3, int(22.5 + .5) = 23.
//  edge 0 (3,3)->(43,23): dx = 40 >= dy = 20, no flip, s = 0.5: u = 3 + d, v = int(3 + 0.5 d + 0.5).
//    Rising u; integer xd where u[j-1] = 5x + 2, i.e. d = 5x - 1 for x = 1..8, with
//    v[j-1] = int(3 + (5x - 1) / 2 + 0.5) = 5, 8, 10, 13, 15, 18, 20, 23 -> yd = ceil((v + .5)/5 - .5)
//    = ceil(0.6, 1.2, 1.6, 2.2, 2.6, 3.2, 3.6, 4.2) = 1, 2, 2, 3, 3, 4, 4, 5.
//  edge 1 (43,23)->(3,23): flip; falling u, u[j] = 42, 37, ..., 7 -> x = 8..1, yd = ceil(4.2) = 5.
//  edge 2 (3,23)->(3,3): u stays 3.
// Columns 1..7 hold rows [1,5) [2,5) [2,5) [3,5) [3,5) [4,5) [4,5) = 4 3 3 2 2 1 1 = 16; column 8 has
// both boundaries at row 5: they cancel. Boundaries 7 11 14 17 20 23 27 29 33 35 40 41 46 47 53 53, 60
// -> differences 7 4 3 3 3 3 4 2 4 2 5 1 5 1 6 0 7; the 0 cancels: 6 + 7 -> 13.
TEST(shallow_half_slope_triangle) {
    auto r = aff::rle_from_polygon({0.5, 0.5, 8.5, 4.5, 0.5, 4.5}, 6, 10);
    REQUIRE(r);
    CHECK_EQ(r->counts, (std::vector<uint32_t>{7, 4, 3, 3, 3, 3, 4, 2, 4, 2, 5, 1, 5, 1, 13}));
    CHECK_EQ(aff::rle_area(*r), 16u);
}

// Steep: (0.5,0.75) (4.5,8.75) (4.5,0.75) on H = 10, W = 6; true area 4 * 8 / 2 = 16.
// 5x grid: X = 3, 23; Y = int(3.75 + .5) = 4, int(43.75 + .5) = 44.
//  edge 0 (3,4)->(23,44): dx = 20 < dy = 40, no flip, s = 0.5: v = 4 + d, u = int(3 + 0.5 d + 0.5)
//    = 3 + floor((d + 1) / 2), which rises at odd d = 2m - 1 from 2 + m to 3 + m. Integer xd for
//    u[j-1] = 2 + m = 5x + 2: m = 5x, x = 1..4, with v[j-1] = 4 + (d - 1) = 10x + 2 = 12, 22, 32, 42 ->
//    yd = (v + .5)/5 - .5 = 2.0, 4.0, 6.0, 8.0 exactly -> 2, 4, 6, 8.
//  edge 1 (23,44)->(23,4): u stays 23.
//  edge 2 (23,4)->(3,4): flip; falling u, u[j] = 22, 17, 12, 7 -> x = 4..1, yd = ceil(4.5/5 - .5 = 0.4) = 1.
// Columns 1..4 hold rows [1,2) [1,4) [1,6) [1,8) = 1 3 5 7 = 16. Boundaries 11 12 21 24 31 36 41 48, 60
// -> counts 11 1 9 3 7 5 5 7 12.
TEST(steep_half_slope_triangle) {
    auto r = aff::rle_from_polygon({0.5, 0.75, 4.5, 8.75, 4.5, 0.75}, 10, 6);
    REQUIRE(r);
    CHECK_EQ(r->counts, (std::vector<uint32_t>{11, 1, 9, 3, 7, 5, 5, 7, 12}));
    CHECK_EQ(aff::rle_area(*r), 16u);
}

// Clipping at the top-left: the square (-2,-2) (3,-2) (3,3) (-2,3) on 5 x 5.
// X = (int)(-10 + .5) = (int)(-9.5) = -9 (truncation toward zero), (int)(15.5) = 15.
//  edge 0 (-9,-9)->(15,-9): rising; integer xd for u[j-1] = -8 (xd -2), -3 (-1), 2, 7, 12 -> only
//    x = 0, 1, 2 are within [0, W-1]; yd = (-8.5)/5 - .5 = -2.2 -> clamped to 0.
//  edge 2 (15,15)->(-9,15): falling; x = 2, 1, 0; yd = ceil(15.5/5 - .5 = 2.6) = 3.
// Rows 0..2 of columns 0..2: boundaries 0 3 5 8 10 13, 25 -> counts 0 3 2 3 2 3 12; area 9.
TEST(clipped_top_left) {
    auto r = aff::rle_from_polygon({-2, -2, 3, -2, 3, 3, -2, 3}, 5, 5);
    REQUIRE(r);
    CHECK_EQ(r->counts, (std::vector<uint32_t>{0, 3, 2, 3, 2, 3, 12}));
    CHECK_EQ(aff::rle_area(*r), 9u);
}

// A vertex left of the image: (int)(5 * -0.2 + 0.5) = (int)(-0.5) = 0, not -1 (C truncates toward
// zero; floor would give -1). Triangle (-0.2,0) (1.6,8) (-0.2,8) on H = 10, W = 3; 5x grid (0,0) (8,40) (0,40).
//  edge 0 (0,0)->(8,40): dx = 8 < dy = 40, no flip, s = 0.2: v = d, u = int(0.2 d + 0.5). u goes 2 -> 3
//    at d = 13 (2.4 + .5 = 2.9 -> 2; 2.6 + .5 = 3.1 -> 3): x = 0, yd from v[j-1] = 12: ceil(12.5/5 - .5
//    = 2.0) = 2. u goes 7 -> 8 at d = 38 (7.9 -> 7, 8.1 -> 8): x = 1, yd from 37: ceil(7.0) = 7.
//  edge 1 (8,40)->(0,40): flip; falling u 7 -> x = 1, 2 -> x = 0; yd = ceil(40.5/5 - .5 = 7.6) = 8.
//  edge 2: u stays 0.
// Column 0 rows [2,8), column 1 row 7: boundaries 2 8 17 18, 30 -> counts 2 6 9 1 12, area 7. (With
// X = -1 the slope would be 9/40, the first crossing at d = 16, row 3, and the area 6.)
TEST(negative_vertex_truncates_toward_zero) {
    auto r = aff::rle_from_polygon({-0.2, 0, 1.6, 8, -0.2, 8}, 10, 3);
    REQUIRE(r);
    CHECK_EQ(r->counts, (std::vector<uint32_t>{2, 6, 9, 1, 12}));
    CHECK_EQ(aff::rle_area(*r), 7u);
}

// Clipping at the bottom: (1,1) (4,1) (4,9) (1,9) on 5 x 5. Y = 5 and 45.
//  top edge: x = 1, 2, 3 (u[j-1] = 7, 12, 17), yd = ceil(5.5/5 - .5 = 0.6) = 1.
//  bottom edge: yd = 45.5/5 - .5 = 8.6 > H -> H = 5.
// Boundaries x*5 + {1, 5}: 6 10 11 15 16 20, 25 -> counts 6 4 1 4 1 4 5; area 12.
TEST(clipped_bottom) {
    auto r = aff::rle_from_polygon({1, 1, 4, 1, 4, 9, 1, 9}, 5, 5);
    REQUIRE(r);
    CHECK_EQ(r->counts, (std::vector<uint32_t>{6, 4, 1, 4, 1, 4, 5}));
    CHECK_EQ(aff::rle_area(*r), 12u);
}

// A vertex half a pixel past the right border (640.5 on a 640-wide image, in small): (2,0) (4.5,0)
// (4.5,2) (2,2) on H = 2, W = 4 (issue 11: such polygons must be imported, as pycocotools keeps them).
// 5x grid: X = 10, (int)(22.5 + .5) = 23; Y = 0, 10.
//  edge 0 (10,0)->(23,0): rising u; integer xd for u[j-1] = 12, 17, 22 -> x = 2, 3, 4; x = 4 > W-1 = 3
//    is dropped (the clip); yd = ceil(clamp(0.5/5 - .5 = -0.4) = 0) = 0 -> boundaries 4, 6.
//  edge 2 (23,10)->(10,10): flip, falling u; min-ish u = 22, 17, 12 -> x = 4 (dropped), 3, 2;
//    yd = ceil(10.5/5 - .5 = 1.6) = 2 -> boundaries 8, 6.
// Sorted with H*W = 8: 4 6 6 8 8 -> differences 4 2 0 2 0; the zeros merge: counts 4 4 (columns 2, 3
// whole, the part beyond x = 4 clipped off); area 4.
TEST(vertex_past_the_right_border) {
    auto r = aff::rle_from_polygon({2, 0, 4.5, 0, 4.5, 2, 2, 2}, 2, 4);
    REQUIRE(r);
    CHECK_EQ(r->counts, (std::vector<uint32_t>{4, 4}));
    CHECK_EQ(aff::rle_area(*r), 4u);
}

// Several polygons make one object: their union. The two fractional rectangles of
// rectangle_fractional_corners (columns 2..7, rows 2..5) and its copy shifted right by 3 (columns
// 5..10, rows 2..5) overlap on columns 5..7: union columns 2..10, area 9 x 4 = 36, one run per column.
TEST(several_polygons_union) {
    std::vector<double> a = {2.25, 1.5, 7.75, 1.5, 7.75, 5.75, 2.25, 5.75};
    std::vector<double> b = {5.25, 1.5, 10.75, 1.5, 10.75, 5.75, 5.25, 5.75};
    CHECK_EQ(area_of(aff::rle_from_polygon(b, 10, 12)), 24u);
    auto u = aff::rle_from_polygons({a, b}, 10, 12);
    REQUIRE(u);
    CHECK_EQ(aff::rle_area(*u), 36u);
    std::vector<uint32_t> want = {22};
    for (int i = 0; i < 8; ++i) {
        want.push_back(4);
        want.push_back(6);
    }
    want.push_back(4);
    want.push_back(14);  // column 10 rows 6..9 (4) + column 11 (10)
    CHECK_EQ(u->counts, want);
    // One polygon: returned as rleFrPoly made it.
    auto one = aff::rle_from_polygons({a}, 10, 12);
    REQUIRE(one);
    CHECK_EQ(one->counts, (std::vector<uint32_t>{22, 4, 6, 4, 6, 4, 6, 4, 6, 4, 6, 4, 44}));
    // Disjoint triangles: areas add up (24 + 24; the second is the first moved down by 10 rows).
    auto two = aff::rle_from_polygons({{1, 1, 9, 1, 5, 7}, {1, 11, 9, 11, 5, 17}}, 20, 10);
    REQUIRE(two);
    CHECK_EQ(aff::rle_area(*two), 48u);
}

// Counts always sum to H * W, and the mask is a valid RLE, for arbitrary polygons (including
// self-intersecting ones and vertices far outside the image).
TEST(random_polygons_are_valid_rle) {
    test_util::rng g(20240611);
    for (int it = 0; it < 300; ++it) {
        const int h = g.range(1, 40), w = g.range(1, 40);
        const int k = g.range(3, 9);
        std::vector<double> xy;
        for (int i = 0; i < k; ++i) {
            xy.push_back((g.range(-200, 1000 * w + 200)) / 1000.0 - 0.1 * g.range(0, 2));
            xy.push_back((g.range(-200, 1000 * h + 200)) / 1000.0);
        }
        auto r = aff::rle_from_polygon(xy, h, w);
        REQUIRE(r);
        CHECK(aff::rle_validate(*r).has_value());
        for (size_t i = 1; i < r->counts.size(); ++i) CHECK(r->counts[i] > 0);  // canonical runs
    }
}

TEST(bad_input_is_reported) {
    auto odd = aff::rle_from_polygon({1, 1, 9, 1, 5}, 10, 10);
    REQUIRE(!odd);
    CHECK_EQ(odd.error().code, aff::errc::invalid_argument);
    CHECK(!aff::rle_from_polygon({1, 1, 9, 1}, 10, 10));  // 2 points: pycocotools would read a box
    CHECK(!aff::rle_from_polygon({}, 10, 10));
    auto nan = aff::rle_from_polygon({1, 1, 9, std::nan(""), 5, 7}, 10, 10);
    REQUIRE(!nan);
    CHECK_EQ(nan.error().field, std::string("[3]"));
    CHECK(!aff::rle_from_polygon({1, 1, 9, 1, 5, 2e6}, 10, 10));
    CHECK(!aff::rle_from_polygon({1, 1, 9, 1, 5, 7}, 0, 10));
    CHECK(!aff::rle_from_polygon({1, 1, 9, 1, 5, 7}, 70000, 70000));  // H * W >= 2^32
    CHECK(!aff::rle_from_polygons({}, 10, 10));
    auto second = aff::rle_from_polygons({{1, 1, 9, 1, 5, 7}, {1, 1, 2}}, 10, 10);
    REQUIRE(!second);
    CHECK_EQ(second.error().field, std::string("[1]"));
    CHECK(!aff::rle_from_bbox({0, 0, INFINITY, 3}, 10, 10));
}

// Entirely outside the image: an empty mask, not an error (pycocotools clips silently).
TEST(outside_is_empty) {
    auto r = aff::rle_from_polygon({20, 20, 30, 20, 25, 28}, 10, 10);
    REQUIRE(r);
    CHECK_EQ(r->counts, (std::vector<uint32_t>{100}));
    CHECK_EQ(aff::rle_area(*r), 0u);
}

AFF_TEST_MAIN()
