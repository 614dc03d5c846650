// Tests of geometry.h: inclusive boxes, the model840 <-> original transforms, clipping, smart_resize.
// Expected values: docs/reference/affordance-r1.md sections 2 and 4, and hand computation.
#include "aff/geometry.h"

#include "check.h"

TEST(geometry_model840_constant) {
    CHECK(aff::model840 == (aff::extent{840, 840}));
    CHECK_EQ(aff::extent({1920, 1080}).area(), int64_t(2073600));
    CHECK_EQ(aff::extent({100000, 100000}).area(), int64_t(10000000000));  // no int overflow
}

TEST(geometry_model_to_original_basic) {
    // Header example: 420 * (1920 / 840) = 960, 420 * (1080 / 840) = 540.
    aff::point p = aff::point_model_to_original({420, 420}, {1920, 1080});
    CHECK_EQ(p.x, 960.0);
    CHECK_EQ(p.y, 540.0);
    // 640 x 480: 100 * 0.76190476 + 0.5 = 76.69 -> 76; 200 * 0.57142857 + 0.5 = 114.79 -> 114.
    aff::point q = aff::point_model_to_original({100, 200}, {640, 480});
    CHECK_EQ(q.x, 76.0);
    CHECK_EQ(q.y, 114.0);
    // Results are whole pixels even for fractional model coordinates: 10.7 * 2 + 0.5 = 21.9 -> 21.
    aff::point r = aff::point_model_to_original({10.7, 0.2}, {1680, 1680});
    CHECK_EQ(r.x, 21.0);
    CHECK_EQ(r.y, 0.0);  // 0.4 + 0.5 = 0.9 -> 0
}

TEST(geometry_model_to_original_half_up_and_separate_axes) {
    // W = 420 -> x factor exactly 0.5; H = 1680 -> y factor exactly 2.0 (separate factors per axis).
    // x = 3: 1.5 + 0.5 = 2.0 -> 2.  y = 1.25: 2.5 + 0.5 = 3.0 -> 3.
    aff::point a = aff::point_model_to_original({3, 1.25}, {420, 1680});
    CHECK_EQ(a.x, 2.0);
    CHECK_EQ(a.y, 3.0);
    // x = 5: 2.5 + 0.5 = 3 -> 3 (half UP; Python's round(2.5) would give 2). y = 0.75: 1.5+0.5 -> 2.
    aff::point b = aff::point_model_to_original({5, 0.75}, {420, 1680});
    CHECK_EQ(b.x, 3.0);
    CHECK_EQ(b.y, 2.0);
}

TEST(geometry_model_to_original_negative_truncates_toward_zero) {
    // Factor 0.5 on both axes (420 x 420). int() truncates toward zero, as Python's int().
    // x = -3: -1.5 + 0.5 = -1.0 -> -1.   y = -2: -1.0 + 0.5 = -0.5 -> 0 (floor would give -1).
    aff::point a = aff::point_model_to_original({-3, -2}, {420, 420});
    CHECK_EQ(a.x, -1.0);
    CHECK_EQ(a.y, 0.0);
    // x = -2.2: -1.1 + 0.5 = -0.6 -> 0.   y = -5: -2.5 + 0.5 = -2.0 -> -2.
    aff::point b = aff::point_model_to_original({-2.2, -5}, {420, 420});
    CHECK_EQ(b.x, 0.0);
    CHECK_EQ(b.y, -2.0);
    // x = -7: -3.5 + 0.5 = -3 -> -3.   y = -6.4: -3.2 + 0.5 = -2.7 -> -2 (floor: -3).
    aff::point c = aff::point_model_to_original({-7, -6.4}, {420, 420});
    CHECK_EQ(c.x, -3.0);
    CHECK_EQ(c.y, -2.0);
}

TEST(geometry_model_to_original_no_clipping) {
    // Beyond the model frame maps beyond the image: 900 * 0.5 + 0.5 = 450.5 -> 450 (W is 420).
    aff::point p = aff::point_model_to_original({900, 1000}, {420, 420});
    CHECK_EQ(p.x, 450.0);
    CHECK_EQ(p.y, 500.0);
}

TEST(geometry_model_other_extent) {
    // A model frame of 500 x 250 onto 1000 x 500: factor 2 on both axes. 10 * 2 + 0.5 -> 20.
    aff::point p = aff::point_model_to_original({10, 10}, {1000, 500}, {500, 250});
    CHECK_EQ(p.x, 20.0);
    CHECK_EQ(p.y, 20.0);
    // Back: factor 0.5. 21 * 0.5 + 0.5 = 11 -> 11; 20 * 0.5 + 0.5 = 10.5 -> 10.
    aff::point q = aff::point_original_to_model({21, 20}, {1000, 500}, {500, 250});
    CHECK_EQ(q.x, 11.0);
    CHECK_EQ(q.y, 10.0);
}

TEST(geometry_original_to_model) {
    // Inverse factors 840 / W: W = 1680 -> 0.5, H = 420 -> 2.0.
    // x = 3: 1.5 + 0.5 -> 2.  y = 100: 200.5 -> 200.
    aff::point a = aff::point_original_to_model({3, 100}, {1680, 420});
    CHECK_EQ(a.x, 2.0);
    CHECK_EQ(a.y, 200.0);
    // x = 1: 0.5 + 0.5 = 1 -> 1.  y = 0.25: 0.5 + 0.5 = 1 -> 1.
    aff::point b = aff::point_original_to_model({1, 0.25}, {1680, 420});
    CHECK_EQ(b.x, 1.0);
    CHECK_EQ(b.y, 1.0);
    // 1920 x 1080: 960 * 0.4375 = 420 -> 420; 540 * 0.7777.. = 420 (+0.5 -> 420).
    aff::point c = aff::point_original_to_model({960, 540}, {1920, 1080});
    CHECK_EQ(c.x, 420.0);
    CHECK_EQ(c.y, 420.0);
    // Negative: x = -3 (factor 0.5): -1.5 + 0.5 = -1 -> -1; y = -0.5 (factor 2): -1 + 0.5 = -0.5 -> 0.
    aff::point d = aff::point_original_to_model({-3, -0.5}, {1680, 420});
    CHECK_EQ(d.x, -1.0);
    CHECK_EQ(d.y, 0.0);
}

TEST(geometry_box_transforms) {
    // {420 wide, 1680 tall}: x factor 0.5, y factor 2.
    // x1 = 100 * 0.5 + 0.5 = 50.5 -> 50; y1 = 200 * 2 + 0.5 -> 400; x2 = 150.5 -> 150; y2 -> 800.
    aff::box b = aff::box_model_to_original({100, 200, 300, 400}, {420, 1680});
    CHECK(b == (aff::box{50, 400, 150, 800}));
    // Back (840 / 420 = 2 on x, 840 / 1680 = 0.5 on y): 100.5 -> 100, 200.5 -> 200, 300, 400.
    aff::box m = aff::box_original_to_model({50, 400, 150, 800}, {420, 1680});
    CHECK(m == (aff::box{100, 200, 300, 400}));
    // Each corner follows the point rule, including truncation of negatives.
    aff::box n = aff::box_model_to_original({-3, -2, 5, 3}, {420, 420});
    CHECK(n == (aff::box{-1, 0, 3, 2}));
}

TEST(geometry_point_clip) {
    const aff::extent e{640, 480};
    aff::point a{-1, 480};
    CHECK(aff::point_clip(a, e));
    CHECK(a == (aff::point{0, 479}));
    aff::point b{10.5, 20};
    CHECK(!aff::point_clip(b, e));
    CHECK(b == (aff::point{10.5, 20}));
    aff::point c{639.5, 0};  // beyond W - 1 = 639
    CHECK(aff::point_clip(c, e));
    CHECK(c == (aff::point{639, 0}));
    aff::point d{639, 479};  // the last pixel is inside
    CHECK(!aff::point_clip(d, e));
    CHECK(d == (aff::point{639, 479}));
    aff::point f{0, -0.25};
    CHECK(aff::point_clip(f, e));
    CHECK(f == (aff::point{0, 0}));
}

TEST(geometry_box_clip) {
    const aff::extent e{640, 480};
    aff::box a{-5, 3, 700, 500};
    CHECK(aff::box_clip(a, e));
    CHECK(a == (aff::box{0, 3, 639, 479}));
    aff::box b{0, 0, 639, 479};
    CHECK(!aff::box_clip(b, e));
    CHECK(b == (aff::box{0, 0, 639, 479}));
    aff::box c{10.5, 20.25, 30, 40};
    CHECK(!aff::box_clip(c, e));
    CHECK(c == (aff::box{10.5, 20.25, 30, 40}));
    aff::box d{700, 10, 800, 20};  // entirely to the right: both x collapse onto 639
    CHECK(aff::box_clip(d, e));
    CHECK(d == (aff::box{639, 10, 639, 20}));
    aff::box f{1, 2, 3, 480};  // only y2 moves
    CHECK(aff::box_clip(f, e));
    CHECK(f == (aff::box{1, 2, 3, 479}));
}

TEST(geometry_box_area_inclusive) {
    CHECK_EQ(aff::box_area_inclusive({100, 100, 200, 200}), 10201.0);  // 101 * 101
    CHECK_EQ(aff::box_area_inclusive({5, 5, 5, 5}), 1.0);               // a single pixel
    CHECK_EQ(aff::box_area_inclusive({0, 0, 9, 4}), 50.0);              // 10 * 5
    CHECK_EQ(aff::box_area_inclusive({10, 0, 5, 4}), 0.0);              // inverted x
    CHECK_EQ(aff::box_area_inclusive({0, 10, 4, 5}), 0.0);              // inverted y
}

TEST(geometry_box_iou_inclusive_reference_example) {
    // ref: affordance-r1.md section 4 worked example: pred [105,105,205,205] vs GT [100,100,200,200].
    // inter = (200 - 105 + 1)^2 = 96^2 = 9216; each area = 101^2 = 10201;
    // union = 2 * 10201 - 9216 = 11186; IoU = 9216 / 11186 = 0.823887...
    const double iou = aff::box_iou_inclusive({105, 105, 205, 205}, {100, 100, 200, 200});
    CHECK_NEAR(iou, 9216.0 / 11186.0, 1e-12);
    CHECK_NEAR(iou, 0.824, 5e-4);
    CHECK(iou > 0.65);  // passes the reward's IoU threshold
    CHECK_NEAR(aff::box_iou_inclusive({100, 100, 200, 200}, {105, 105, 205, 205}), iou, 1e-15);
}

TEST(geometry_box_iou_inclusive_cases) {
    CHECK_EQ(aff::box_iou_inclusive({0, 0, 10, 10}, {0, 0, 10, 10}), 1.0);
    CHECK_EQ(aff::box_iou_inclusive({0, 0, 10, 10}, {20, 20, 30, 30}), 0.0);
    // Sharing one corner pixel: inter 1 * 1 = 1, union 121 + 121 - 1 = 241.
    CHECK_NEAR(aff::box_iou_inclusive({0, 0, 10, 10}, {10, 10, 20, 20}), 1.0 / 241.0, 1e-15);
    // Adjacent, not overlapping (x2 = 10, next x1 = 11): 0.
    CHECK_EQ(aff::box_iou_inclusive({0, 0, 10, 10}, {11, 0, 20, 10}), 0.0);
    // Nested: [0,0,9,9] (100 px) contains [0,0,4,4] (25 px): 25 / 100.
    CHECK_NEAR(aff::box_iou_inclusive({0, 0, 9, 9}, {0, 0, 4, 4}), 0.25, 1e-15);
}

TEST(geometry_smart_resize_840_unchanged) {
    auto r = aff::smart_resize({840, 840});
    REQUIRE(r);
    CHECK(r.value() == (aff::extent{840, 840}));  // 840 = 30 * 28, 705600 pixels in range
}

TEST(geometry_smart_resize_hand_computed) {
    // qwen_vl_utils.smart_resize(height, width): h_bar = max(28, round(h / 28) * 28), same for w,
    // Python round() half-to-even; then scale if outside [min_pixels, max_pixels].
    //
    // 1920 wide x 1080 tall: 1080 / 28 = 38.571 -> 39 -> 1092; 1920 / 28 = 68.571 -> 69 -> 1932;
    // 1092 * 1932 = 2,109,744 pixels, within [3136, 12,845,056] -> 1932 x 1092.
    auto hd = aff::smart_resize({1920, 1080});
    REQUIRE(hd);
    CHECK(hd.value() == (aff::extent{1932, 1092}));
    // 70 wide x 98 tall: 70 / 28 = 2.5 -> round-half-even 2 -> 56 (half-up would give 84);
    // 98 / 28 = 3.5 -> 4 -> 112. 56 * 112 = 6272 >= 3136 -> 56 x 112.
    auto a = aff::smart_resize({70, 98});
    REQUIRE(a);
    CHECK(a.value() == (aff::extent{56, 112}));
    // 98 wide x 70 tall (the transpose): w 3.5 -> 4 -> 112; h 2.5 -> 2 -> 56 -> 112 x 56.
    auto t = aff::smart_resize({98, 70});
    REQUIRE(t);
    CHECK(t.value() == (aff::extent{112, 56}));
    // 630 wide x 658 tall: 630 / 28 = 22.5 -> 22 (even) -> 616; 658 / 28 = 23.5 -> 24 (even) -> 672.
    auto b = aff::smart_resize({630, 658});
    REQUIRE(b);
    CHECK(b.value() == (aff::extent{616, 672}));
    // 3000 wide x 4000 tall: 3000 / 28 = 107.14 -> 107 -> 2996; 4000 / 28 = 142.86 -> 143 -> 4004;
    // 2996 * 4004 = 11,995,984 <= 12,845,056: kept -> 2996 x 4004.
    auto c = aff::smart_resize({3000, 4000});
    REQUIRE(c);
    CHECK(c.value() == (aff::extent{2996, 4004}));
    // 200 wide x 1 tall: ratio exactly 200 is allowed (the check is > 200).
    // h: round(1 / 28) = 0 -> max(28, 0) = 28; w: round(7.14) = 7 -> 196; 28 * 196 = 5488 -> ok.
    auto d = aff::smart_resize({200, 1});
    REQUIRE(d);
    CHECK(d.value() == (aff::extent{196, 28}));
}

TEST(geometry_smart_resize_too_large) {
    // 8000 wide x 6000 tall: rounded 8008 x 5992 = 47,983,936 > 12,845,056, so
    // beta = sqrt(6000 * 8000 / 12845056) = sqrt(3.736848..) = 1.9330924;
    // h = floor(6000 / 1.9330924 / 28) * 28 = floor(110.851) * 28 = 3080;
    // w = floor(8000 / 1.9330924 / 28) * 28 = floor(147.802) * 28 = 4116.
    auto r = aff::smart_resize({8000, 6000});
    REQUIRE(r);
    CHECK(r.value() == (aff::extent{4116, 3080}));
    CHECK(r->area() <= 28LL * 28 * 16384);
    CHECK(r->width % 28 == 0 && r->height % 28 == 0);
    // Custom max_pixels = 840 * 840 = 705600, 1100 wide x 900 tall: rounded 1092 x 896 = 978,432
    // > 705600; beta = sqrt(990000 / 705600) = 1.1845089;
    // w = floor(1100 / 1.1845089 / 28) = floor(33.166) = 33 -> 924; h = floor(27.136) = 27 -> 756.
    aff::smart_resize_params small;
    small.max_pixels = 840LL * 840;
    auto s = aff::smart_resize({1100, 900}, small);
    REQUIRE(s);
    CHECK(s.value() == (aff::extent{924, 756}));
    CHECK(s->area() <= small.max_pixels);
}

TEST(geometry_smart_resize_too_small) {
    // 20 wide x 30 tall: rounded max(28, 28) x max(28, 28) = 784 < 3136, so
    // beta = sqrt(3136 / 600) = 2.2861904; h = ceil(30 * 2.2861904 / 28) * 28 = ceil(2.449) * 28 = 84;
    // w = ceil(20 * 2.2861904 / 28) * 28 = ceil(1.633) * 28 = 56.
    auto r = aff::smart_resize({20, 30});
    REQUIRE(r);
    CHECK(r.value() == (aff::extent{56, 84}));
    CHECK(r->area() >= 56 * 56);
    // 14 x 14: round(0.5) = 0 (half-even) -> max(28, 0) = 28; 28 * 28 = 784 < 3136;
    // beta = sqrt(3136 / 196) = 4 exactly; 14 * 4 / 28 = 2 -> 56.
    auto t = aff::smart_resize({14, 14});
    REQUIRE(t);
    CHECK(t.value() == (aff::extent{56, 56}));
    // 1 x 1: beta = 56; ceil(56 / 28) * 28 = 56.
    auto u = aff::smart_resize({1, 1});
    REQUIRE(u);
    CHECK(u.value() == (aff::extent{56, 56}));
}

TEST(geometry_smart_resize_errors) {
    auto wide = aff::smart_resize({201, 1});  // aspect ratio 201 > 200
    REQUIRE(!wide);
    CHECK_EQ(wide.error().code, aff::errc::invalid_argument);
    CHECK(!wide.error().message.empty());
    auto tall = aff::smart_resize({10, 2500});  // 250 > 200
    REQUIRE(!tall);
    CHECK_EQ(tall.error().code, aff::errc::invalid_argument);
    auto zero = aff::smart_resize({0, 100});
    REQUIRE(!zero);
    CHECK_EQ(zero.error().code, aff::errc::invalid_argument);
    auto neg = aff::smart_resize({100, -5});
    REQUIRE(!neg);
    CHECK_EQ(neg.error().code, aff::errc::invalid_argument);
}

AFF_TEST_MAIN()
