// Tests of sam.h and segmenter.h's seg_request_from_item: the 1024 frames, prompt encodings of both
// contracts, encoder tensors, bilinear resize, low-res logits -> mask, candidate selection.
// Expected values: docs/reference/sam-onnx.md and docs/reference/affordance-r1.md sections
// 1-2, computed by hand (the arithmetic is in the comments).
#include "aff/sam.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "aff/segmenter.h"
#include "check.h"

using aff::sam_contract;

namespace {

aff::sam_frame frame(sam_contract c, int w, int h) {
    return aff::sam_frame_make(c, {w, h});
}

// A 256 x 256 logit map: `in` on the cells [cx1, cx2) x [cy1, cy2), `out` elsewhere.
std::vector<float> low_res_block(int cx1, int cy1, int cx2, int cy2, float in = 8.0f, float out = -8.0f) {
    std::vector<float> l(256 * 256, out);
    for (int y = cy1; y < cy2; ++y)
        for (int x = cx1; x < cx2; ++x) l[size_t(y) * 256 + size_t(x)] = in;
    return l;
}

// The round trip the ONNX tests repeat through real models: an inclusive box in original pixels ->
// its continuous extent [x1, x2 + 1) x [y1, y2 + 1) in the frame -> low-res cells (frame / 4, rounded
// to the nearest cell edge) -> mask. Returns the mask's bbox through `got`, the largest distance of a
// frame edge from a cell edge (in cells) through `max_cell_error`, and whether the mask's middle row
// and middle column run exactly from edge to edge of that bbox (bilinear interpolation rounds the
// corners of a block: near a corner the logit is 8 (2ab - 1) with a, b the weights inside, so the
// corners are not the box's; the edges are).
bool round_trip(const aff::sam_frame& f, const aff::box& b, aff::box& got, double& max_cell_error,
                aff::mask* out = nullptr) {
    const aff::point tl = aff::sam_to_frame(f, {b.x1, b.y1});
    const aff::point br = aff::sam_to_frame(f, {b.x2 + 1, b.y2 + 1});
    const double e[4] = {tl.x / 4, tl.y / 4, br.x / 4, br.y / 4};
    int c[4];
    max_cell_error = 0;
    for (int i = 0; i < 4; ++i) {
        c[i] = int(std::lround(e[i]));
        max_cell_error = std::max(max_cell_error, std::fabs(e[i] - c[i]));
    }
    const std::vector<float> l = low_res_block(c[0], c[1], c[2], c[3]);
    aff::mask m = aff::sam_low_res_to_mask(f, l.data());
    if (!aff::mask_bbox(m.view(), got)) return false;
    const int my = int((got.y1 + got.y2) / 2), mx = int((got.x1 + got.x2) / 2);
    int row = 0, col = 0;
    for (int x = 0; x < m.width(); ++x) row += m.view().at(x, my);
    for (int y = 0; y < m.height(); ++y) col += m.view().at(mx, y);
    if (out) *out = std::move(m);
    return row == int(got.x2 - got.x1 + 1) && col == int(got.y2 - got.y1 + 1);
}

}  // namespace

// ---------------------------------------------------------------------------------------------------
// Frames

TEST(sam_contract_names) {
    CHECK_EQ(std::string(aff::sam_contract_name(sam_contract::sam1)), std::string("sam"));
    CHECK_EQ(std::string(aff::sam_contract_name(sam_contract::sam2)), std::string("sam2"));
    CHECK_EQ(aff::sam_frame_size, 1024);
    CHECK_EQ(aff::sam_low_res, 256);
}

TEST(sam_frame_sam1_landscape_portrait_square) {
    // 1920 x 1080: s = 1024 / 1920; neww = 1920 s = 1024, newh = 1080 s = 576 (+0.5, int).
    aff::sam_frame a = frame(sam_contract::sam1, 1920, 1080);
    CHECK(a.contract == sam_contract::sam1);
    CHECK(a.original == (aff::extent{1920, 1080}));
    CHECK(a.resized == (aff::extent{1024, 576}));
    // 1080 x 1920 (portrait): 576 x 1024.
    CHECK(frame(sam_contract::sam1, 1080, 1920).resized == (aff::extent{576, 1024}));
    // Square: 640 x 640 -> s = 1.6 -> 1024 x 1024; 1024 x 1024 stays.
    CHECK(frame(sam_contract::sam1, 640, 640).resized == (aff::extent{1024, 1024}));
    CHECK(frame(sam_contract::sam1, 1024, 1024).resized == (aff::extent{1024, 1024}));
    // 6000 x 4000: s = 1024 / 6000; 4000 s = 682.67 + 0.5 = 683.17 -> 683.
    CHECK(frame(sam_contract::sam1, 6000, 4000).resized == (aff::extent{1024, 683}));
}

TEST(sam_frame_sam1_odd_sizes) {
    // 333 x 500: s = 1024 / 500 = 2.048; 333 * 2.048 = 681.984 + 0.5 = 682.484 -> 682; 500 s = 1024.
    CHECK(frame(sam_contract::sam1, 333, 500).resized == (aff::extent{682, 1024}));
    // 3 x 7: s = 146.2857; 3 s = 438.857 + 0.5 = 439.357 -> 439.
    CHECK(frame(sam_contract::sam1, 3, 7).resized == (aff::extent{439, 1024}));
    // 1 x 1: s = 1024 -> 1024 x 1024 (upscaling).
    CHECK(frame(sam_contract::sam1, 1, 1).resized == (aff::extent{1024, 1024}));
    // Round half UP, not half-to-even: 5 x 2048 -> s = 0.5, 2.5 + 0.5 = 3.0 -> 3 (round() would give 2).
    CHECK(frame(sam_contract::sam1, 5, 2048).resized == (aff::extent{3, 1024}));
    // 1 x 2048 -> 0.5 + 0.5 = 1 -> 1.
    CHECK(frame(sam_contract::sam1, 1, 2048).resized == (aff::extent{1, 1024}));
    // 2047 x 1000: s = 1024/2047; 2047 s = 1024; 1000 s = 500.24 + 0.5 -> 500.
    CHECK(frame(sam_contract::sam1, 2047, 1000).resized == (aff::extent{1024, 500}));
}

TEST(sam_frame_sam2_is_stretched) {
    CHECK(frame(sam_contract::sam2, 1920, 1080).resized == (aff::extent{1024, 1024}));
    CHECK(frame(sam_contract::sam2, 333, 500).resized == (aff::extent{1024, 1024}));
    CHECK(frame(sam_contract::sam2, 1, 1).resized == (aff::extent{1024, 1024}));
    CHECK(frame(sam_contract::sam2, 6000, 4000).original == (aff::extent{6000, 4000}));
}

TEST(sam_frame_degenerate_extent) {
    aff::sam_frame f = frame(sam_contract::sam1, 0, 100);
    CHECK(f.resized == (aff::extent{0, 0}));
    CHECK(aff::sam_to_frame(f, {5, 5}) == (aff::point{0, 0}));
    CHECK(aff::sam_low_res_to_mask(f, nullptr).size() == (aff::extent{0, 0}));
    CHECK(aff::sam_encoder_tensor(f, nullptr, aff::sam_encoder_input::sam2_nchw).data.empty());
}

TEST(sam_to_frame_sam1) {
    // 1920 x 1080 -> 1024 x 576: x * 1024/1920, y * 576/1080 (both 8/15).
    aff::sam_frame f = frame(sam_contract::sam1, 1920, 1080);
    aff::point p = aff::sam_to_frame(f, {960, 540});
    CHECK_NEAR(p.x, 512.0, 1e-9);
    CHECK_NEAR(p.y, 288.0, 1e-9);
    p = aff::sam_to_frame(f, {1919, 1079});  // 1919 * 8/15 = 1023.4667, 1079 * 8/15 = 575.4667
    CHECK_NEAR(p.x, 15352.0 / 15.0, 1e-9);
    CHECK_NEAR(p.y, 8632.0 / 15.0, 1e-9);
    // 333 x 500 -> 682 x 1024: the per-axis ratio 682/333 = 2.048048..., not s = 2.048.
    aff::sam_frame g = frame(sam_contract::sam1, 333, 500);
    p = aff::sam_to_frame(g, {100, 250});
    CHECK_NEAR(p.x, 68200.0 / 333.0, 1e-9);  // 204.8048, where 100 * s would be 204.8
    CHECK(std::fabs(p.x - 204.8) > 1e-3);
    CHECK_NEAR(p.y, 512.0, 1e-9);  // 250 * 1024 / 500
    // Portrait 1080 x 1920 -> 576 x 1024: (540, 960) -> (288, 512).
    p = aff::sam_to_frame(frame(sam_contract::sam1, 1080, 1920), {540, 960});
    CHECK_NEAR(p.x, 288.0, 1e-9);
    CHECK_NEAR(p.y, 512.0, 1e-9);
}

TEST(sam_to_frame_sam2) {
    // x / W * 1024, y / H * 1024.
    aff::sam_frame f = frame(sam_contract::sam2, 1920, 1080);
    aff::point p = aff::sam_to_frame(f, {960, 540});
    CHECK_NEAR(p.x, 512.0, 1e-9);
    CHECK_NEAR(p.y, 512.0, 1e-9);
    p = aff::sam_to_frame(f, {100, 100});  // 100/1920*1024 = 53.333, 100/1080*1024 = 94.8148
    CHECK_NEAR(p.x, 160.0 / 3.0, 1e-9);
    CHECK_NEAR(p.y, 2560.0 / 27.0, 1e-9);
    p = aff::sam_to_frame(frame(sam_contract::sam2, 333, 500), {333, 125});  // 1024, 256
    CHECK_NEAR(p.x, 1024.0, 1e-9);
    CHECK_NEAR(p.y, 256.0, 1e-9);
}

TEST(sam_from_frame_inverts) {
    const sam_contract cs[2] = {sam_contract::sam1, sam_contract::sam2};
    const aff::extent sizes[4] = {{1920, 1080}, {1080, 1920}, {333, 500}, {7, 3}};
    for (sam_contract c : cs)
        for (aff::extent e : sizes) {
            aff::sam_frame f = aff::sam_frame_make(c, e);
            const aff::point p{e.width * 0.3 + 0.25, e.height * 0.7 - 0.5};
            const aff::point q = aff::sam_from_frame(f, aff::sam_to_frame(f, p));
            CHECK_NEAR(q.x, p.x, 1e-9);
            CHECK_NEAR(q.y, p.y, 1e-9);
        }
    // sam1 1920 x 1080: frame (512, 288) -> (960, 540).
    const aff::point o = aff::sam_from_frame(frame(sam_contract::sam1, 1920, 1080), {512, 288});
    CHECK_NEAR(o.x, 960.0, 1e-9);
    CHECK_NEAR(o.y, 540.0, 1e-9);
}

// ---------------------------------------------------------------------------------------------------
// Prompts

TEST(sam_prompt_defaults_per_contract) {
    aff::sam_prompt_options a = aff::sam_prompt_defaults(sam_contract::sam1);
    CHECK(a.padding == aff::sam_padding::when_no_box);
    CHECK(a.box_order == aff::sam_box_order::after_points);
    aff::sam_prompt_options b = aff::sam_prompt_defaults(sam_contract::sam2);
    CHECK(b.padding == aff::sam_padding::never);
    CHECK(b.box_order == aff::sam_box_order::before_points);
}

TEST(sam_prompt_sam1_point_only_pads) {
    // 1920 x 1080, factor 8/15 on both axes: (960, 540) -> (512, 288), then padding (0, 0, -1).
    aff::sam_frame f = frame(sam_contract::sam1, 1920, 1080);
    aff::sam_prompt_input in;
    in.points = {{960, 540}};
    in.labels = {1};
    auto r = aff::sam_prompt_encode(f, in, aff::sam_prompt_defaults(sam_contract::sam1));
    REQUIRE(r);
    CHECK_EQ(r->count(), 2);
    CHECK(r->coords == (std::vector<float>{512, 288, 0, 0}));
    CHECK(r->labels == (std::vector<float>{1, -1}));
}

TEST(sam_prompt_sam1_box_only_no_padding) {
    // Box (150, 75)-(450, 300) -> TL (80, 40) label 2, BR (240, 160) label 3; no padding with a box.
    aff::sam_frame f = frame(sam_contract::sam1, 1920, 1080);
    aff::sam_prompt_input in;
    in.box = aff::box{150, 75, 450, 300};
    auto r = aff::sam_prompt_encode(f, in, aff::sam_prompt_defaults(sam_contract::sam1));
    REQUIRE(r);
    CHECK(r->coords == (std::vector<float>{80, 40, 240, 160}));
    CHECK(r->labels == (std::vector<float>{2, 3}));
}

TEST(sam_prompt_sam1_points_then_box_with_negative) {
    // Clicks first (1 then 0), then the corners: (960,540)->(512,288); (1500,750)->(800,400).
    aff::sam_frame f = frame(sam_contract::sam1, 1920, 1080);
    aff::sam_prompt_input in;
    in.points = {{960, 540}, {1500, 750}};
    in.labels = {1, 0};
    in.box = aff::box{150, 75, 450, 300};
    auto r = aff::sam_prompt_encode(f, in, aff::sam_prompt_defaults(sam_contract::sam1));
    REQUIRE(r);
    CHECK_EQ(r->count(), 4);
    CHECK(r->coords == (std::vector<float>{512, 288, 800, 400, 80, 40, 240, 160}));
    CHECK(r->labels == (std::vector<float>{1, 0, 2, 3}));
    // Negative clicks alone: padding appended.
    in.box.reset();
    auto s = aff::sam_prompt_encode(f, in, aff::sam_prompt_defaults(sam_contract::sam1));
    REQUIRE(s);
    CHECK(s->coords == (std::vector<float>{512, 288, 800, 400, 0, 0}));
    CHECK(s->labels == (std::vector<float>{1, 0, -1}));
}

TEST(sam_prompt_sam2_box_first_no_padding) {
    // 1920 x 1080 stretched: x * 1024/1920, y * 1024/1080. (960, 540) -> (512, 512);
    // box (150, 270)-(450, 810) -> (80, 256)-(240, 768).
    aff::sam_frame f = frame(sam_contract::sam2, 1920, 1080);
    const aff::sam_prompt_options o = aff::sam_prompt_defaults(sam_contract::sam2);
    aff::sam_prompt_input in;
    in.points = {{960, 540}};
    in.labels = {1};
    auto a = aff::sam_prompt_encode(f, in, o);
    REQUIRE(a);
    CHECK(a->coords == (std::vector<float>{512, 512}));
    CHECK(a->labels == (std::vector<float>{1}));
    in.box = aff::box{150, 270, 450, 810};
    auto b = aff::sam_prompt_encode(f, in, o);
    REQUIRE(b);
    CHECK(b->coords == (std::vector<float>{80, 256, 240, 768, 512, 512}));
    CHECK(b->labels == (std::vector<float>{2, 3, 1}));
    aff::sam_prompt_input box_only;
    box_only.box = in.box;
    auto c = aff::sam_prompt_encode(f, box_only, o);
    REQUIRE(c);
    CHECK(c->labels == (std::vector<float>{2, 3}));
    // Negative click after a positive one: (0, 1080) -> (0, 1024).
    in.points.push_back({0, 1080});
    in.labels.push_back(0);
    auto d = aff::sam_prompt_encode(f, in, o);
    REQUIRE(d);
    CHECK(d->coords == (std::vector<float>{80, 256, 240, 768, 512, 512, 0, 1024}));
    CHECK(d->labels == (std::vector<float>{2, 3, 1, 0}));
}

TEST(sam_prompt_padding_and_order_overrides) {
    aff::sam_frame f = frame(sam_contract::sam1, 1920, 1080);
    aff::sam_prompt_input in;
    in.points = {{960, 540}};
    in.labels = {1};
    in.box = aff::box{150, 75, 450, 300};
    // always: padding even with a box, at the very end.
    auto a = aff::sam_prompt_encode(f, in, {aff::sam_padding::always, aff::sam_box_order::before_points});
    REQUIRE(a);
    CHECK(a->coords == (std::vector<float>{80, 40, 240, 160, 512, 288, 0, 0}));
    CHECK(a->labels == (std::vector<float>{2, 3, 1, -1}));
    // never: no padding even without a box.
    in.box.reset();
    auto b = aff::sam_prompt_encode(f, in, {aff::sam_padding::never, aff::sam_box_order::after_points});
    REQUIRE(b);
    CHECK(b->labels == (std::vector<float>{1}));
    // Empty prompt: sam1 gives the padding point alone, sam2 nothing (its graph pads).
    aff::sam_prompt_input none;
    auto c = aff::sam_prompt_encode(f, none, aff::sam_prompt_defaults(sam_contract::sam1));
    REQUIRE(c);
    CHECK(c->labels == (std::vector<float>{-1}));
    auto d = aff::sam_prompt_encode(frame(sam_contract::sam2, 10, 10), none,
                                    aff::sam_prompt_defaults(sam_contract::sam2));
    REQUIRE(d);
    CHECK_EQ(d->count(), 0);
    CHECK(d->coords.empty());
}

TEST(sam_prompt_bad_input_is_an_error) {
    aff::sam_frame f = frame(sam_contract::sam2, 100, 100);
    const aff::sam_prompt_options o = aff::sam_prompt_defaults(sam_contract::sam2);
    aff::sam_prompt_input in;
    in.points = {{1, 2}, {3, 4}};
    in.labels = {1};  // two points, one label
    auto a = aff::sam_prompt_encode(f, in, o);
    REQUIRE(!a);
    CHECK(a.error().code == aff::errc::invalid_argument);
    const int bad[4] = {2, 3, -1, 7};  // box / padding labels are not click labels
    for (int l : bad) {
        in.labels = {1, l};
        auto b = aff::sam_prompt_encode(f, in, o);
        REQUIRE(!b);
        CHECK(b.error().code == aff::errc::invalid_argument);
        CHECK_EQ(b.error().field, std::string("labels[1]"));
        CHECK(!b.error().message.empty());
    }
    in.labels = {0, 1};
    CHECK(aff::sam_prompt_encode(f, in, o).has_value());
    in.points[0].x = std::numeric_limits<double>::quiet_NaN();
    auto c = aff::sam_prompt_encode(f, in, o);
    REQUIRE(!c);
    CHECK(c.error().code == aff::errc::invalid_argument);
    aff::sam_prompt_input bx;
    bx.box = aff::box{0, 0, std::numeric_limits<double>::infinity(), 5};
    CHECK(!aff::sam_prompt_encode(f, bx, o).has_value());
}

// ---------------------------------------------------------------------------------------------------
// Bilinear resize and encoder tensors

TEST(sam_rgb_resize_2x2_to_4x4_as_opencv) {
    // One channel [[0, 1], [2, 3]] (all three channels equal). Scale 0.5: src = (d + 0.5) / 2 - 0.5 =
    // -0.25 (clamped to 0), 0.25, 0.75, 1.25 (upper neighbour clamped: 1). Rows as OpenCV gives:
    const uint8_t rgb[12] = {0, 0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3};
    const std::vector<float> out = aff::rgb_resize_bilinear(rgb, {2, 2}, {4, 4});
    REQUIRE(out.size() == 4 * 4 * 3);
    const float expect[16] = {0,    0.25f, 0.75f, 1,    0.5f, 0.75f, 1.25f, 1.5f,
                              1.5f, 1.75f, 2.25f, 2.5f, 2,    2.25f, 2.75f, 3};
    for (int i = 0; i < 16; ++i)
        for (int c = 0; c < 3; ++c) CHECK_NEAR(out[size_t(i) * 3 + c], expect[i], 1e-6);
}

TEST(sam_rgb_resize_down_no_antialias_and_identity) {
    // 3 x 1 -> 1 x 1: src = 0.5 * 3 - 0.5 = 1 -> exactly the middle pixel (an antialiased filter would
    // mix in its neighbours).
    const uint8_t a[9] = {0, 10, 20, 90, 100, 110, 200, 210, 220};
    std::vector<float> o = aff::rgb_resize_bilinear(a, {3, 1}, {1, 1});
    REQUIRE(o.size() == 3);
    CHECK_NEAR(o[0], 90, 1e-6);
    CHECK_NEAR(o[1], 100, 1e-6);
    CHECK_NEAR(o[2], 110, 1e-6);
    // 4 x 1 -> 2 x 1: src = 0.5, 2.5 -> means of pixel pairs (0+90)/2, (200+30)/2 on R.
    const uint8_t b[12] = {0, 0, 0, 90, 0, 0, 200, 0, 0, 30, 0, 0};
    o = aff::rgb_resize_bilinear(b, {4, 1}, {2, 1});
    REQUIRE(o.size() == 6);
    CHECK_NEAR(o[0], 45, 1e-6);
    CHECK_NEAR(o[3], 115, 1e-6);
    // Same size: the identity.
    o = aff::rgb_resize_bilinear(a, {3, 1}, {3, 1});
    REQUIRE(o.size() == 9);
    for (int i = 0; i < 9; ++i) CHECK_NEAR(o[size_t(i)], a[i], 1e-6);
    CHECK(aff::rgb_resize_bilinear(a, {3, 1}, {0, 5}).empty());
}

namespace {
// A 2 x 1 RGB image: pixel 0 = (255, 0, 128), pixel 1 = (0, 255, 64).
const uint8_t k2x1[6] = {255, 0, 128, 0, 255, 64};
}  // namespace

TEST(sam_encoder_sam1_hwc) {
    // 2 x 1: s = 512 -> resized 1024 x 512; shape [512, 1024, 3], floats 0..255.
    aff::sam_frame f = frame(sam_contract::sam1, 2, 1);
    aff::tensor t = aff::sam_encoder_tensor(f, k2x1, aff::sam_encoder_input::sam1_hwc);
    CHECK(t.shape == (std::vector<int64_t>{512, 1024, 3}));
    REQUIRE(t.data.size() == size_t(512) * 1024 * 3);
    auto at = [&](int y, int x, int c) { return t.data[(size_t(y) * 1024 + size_t(x)) * 3 + size_t(c)]; };
    // x: src = (x + 0.5) / 512 - 0.5. x = 0..255 clamp to pixel 0; x = 1023 -> 1.499 -> pixel 1.
    CHECK_NEAR(at(0, 0, 0), 255, 1e-4);
    CHECK_NEAR(at(511, 255, 2), 128, 1e-4);
    CHECK_NEAR(at(0, 1023, 1), 255, 1e-4);
    CHECK_NEAR(at(300, 1023, 2), 64, 1e-4);
    // x = 511: src = 0.4990234375 -> R = 255 * (1 - 0.4990234375) = 127.7490234375,
    // B = 128 - 64 * 0.4990234375 = 96.0625.  x = 512: src = 0.5009765625 -> R = 127.2509765625.
    CHECK_NEAR(at(7, 511, 0), 127.7490234375, 1e-4);
    CHECK_NEAR(at(7, 511, 2), 96.0625, 1e-4);
    CHECK_NEAR(at(7, 512, 0), 127.2509765625, 1e-4);
    // Vertical 1 -> 512: every row the same.
    CHECK_NEAR(at(511, 511, 0), 127.7490234375, 1e-4);
}

TEST(sam_encoder_sam1_nchw_normalised_and_padded) {
    aff::sam_frame f = frame(sam_contract::sam1, 2, 1);
    aff::tensor t = aff::sam_encoder_tensor(f, k2x1, aff::sam_encoder_input::sam1_nchw);
    CHECK(t.shape == (std::vector<int64_t>{1, 3, 1024, 1024}));
    REQUIRE(t.data.size() == size_t(3) * 1024 * 1024);
    auto at = [&](int c, int y, int x) { return t.data[(size_t(c) * 1024 + size_t(y)) * 1024 + size_t(x)]; };
    // Pixel 0 (255, 0, 128): (255 - 123.675) / 58.395 = 2.24891, (0 - 116.28) / 57.12 = -2.03571,
    // (128 - 103.53) / 57.375 = 0.42649.
    CHECK_NEAR(at(0, 0, 0), 131.325 / 58.395, 1e-5);
    CHECK_NEAR(at(1, 0, 0), -116.28 / 57.12, 1e-5);
    CHECK_NEAR(at(2, 511, 100), 24.47 / 57.375, 1e-5);
    // Pixel 1 (0, 255, 64) at x = 1023: -2.11790, 2.42857, -0.68889.
    CHECK_NEAR(at(0, 511, 1023), -123.675 / 58.395, 1e-5);
    CHECK_NEAR(at(1, 0, 1023), 138.72 / 57.12, 1e-5);
    CHECK_NEAR(at(2, 0, 1023), -39.53 / 57.375, 1e-5);
    // x = 511: R 127.7490234375 -> (127.7490234375 - 123.675) / 58.395 = 0.069767.
    CHECK_NEAR(at(0, 3, 511), 4.0740234375 / 58.395, 1e-5);
    // Rows 512..1023 are padding: exactly zero in every channel.
    bool zeros = true;
    for (int c = 0; c < 3; ++c)
        for (int y = 512; y < 1024; ++y)
            for (int x = 0; x < 1024; ++x) zeros = zeros && at(c, y, x) == 0.0f;
    CHECK(zeros);
    CHECK(at(0, 511, 0) != 0.0f);
}

TEST(sam_encoder_sam1_nchw_pads_right_for_portrait) {
    // 1 x 2 (portrait): resized 512 x 1024; columns 512..1023 are zero padding.
    const uint8_t img[6] = {255, 255, 255, 0, 0, 0};
    aff::tensor t =
        aff::sam_encoder_tensor(frame(sam_contract::sam1, 1, 2), img, aff::sam_encoder_input::sam1_nchw);
    REQUIRE(t.data.size() == size_t(3) * 1024 * 1024);
    auto at = [&](int c, int y, int x) { return t.data[(size_t(c) * 1024 + size_t(y)) * 1024 + size_t(x)]; };
    CHECK_NEAR(at(0, 0, 0), 131.325 / 58.395, 1e-5);       // white, top
    CHECK_NEAR(at(2, 1023, 511), -103.53 / 57.375, 1e-5);  // black, bottom
    CHECK_EQ(at(0, 0, 512), 0.0f);
    CHECK_EQ(at(2, 1023, 1023), 0.0f);
}

TEST(sam_encoder_sam2_nchw_stretched_imagenet) {
    aff::sam_frame f = frame(sam_contract::sam2, 2, 1);
    aff::tensor t = aff::sam_encoder_tensor(f, k2x1, aff::sam_encoder_input::sam2_nchw);
    CHECK(t.shape == (std::vector<int64_t>{1, 3, 1024, 1024}));
    REQUIRE(t.data.size() == size_t(3) * 1024 * 1024);
    auto at = [&](int c, int y, int x) { return t.data[(size_t(c) * 1024 + size_t(y)) * 1024 + size_t(x)]; };
    // Pixel 0: (1 - 0.485) / 0.229 = 2.24891; (0 - 0.456) / 0.224 = -2.03571;
    // (128/255 - 0.406) / 0.225 = (0.501961 - 0.406) / 0.225 = 0.426492.
    CHECK_NEAR(at(0, 0, 0), 0.515 / 0.229, 1e-5);
    CHECK_NEAR(at(1, 1023, 0), -0.456 / 0.224, 1e-5);
    CHECK_NEAR(at(2, 600, 255), (128.0 / 255.0 - 0.406) / 0.225, 1e-5);
    // Pixel 1 at x = 1023, every row (stretched, no padding): -2.11790, 2.42857, (64/255-0.406)/0.225.
    CHECK_NEAR(at(0, 1023, 1023), -0.485 / 0.229, 1e-5);
    CHECK_NEAR(at(1, 512, 1023), 0.544 / 0.224, 1e-5);
    CHECK_NEAR(at(2, 0, 1023), (64.0 / 255.0 - 0.406) / 0.225, 1e-5);
    // x = 512: R = 127.2509765625 / 255 = 0.499023 -> (0.499023 - 0.485) / 0.229 = 0.061237.
    CHECK_NEAR(at(0, 1000, 512), (127.2509765625 / 255.0 - 0.485) / 0.229, 1e-5);
}

// ---------------------------------------------------------------------------------------------------
// Candidate selection

TEST(sam_select_argmax_first_of_ties_and_index) {
    const float s[4] = {0.1f, 0.9f, 0.9f, 0.3f};
    CHECK_EQ(aff::sam_select(s, 4), 1);  // first of the tie
    const float eq[3] = {0.5f, 0.5f, 0.5f};
    CHECK_EQ(aff::sam_select(eq, 3), 0);
    const float neg[3] = {-3.0f, -1.0f, -2.0f};
    CHECK_EQ(aff::sam_select(neg, 3), 1);
    CHECK_EQ(aff::sam_select(s, 4, 3), 3);  // explicit index
    CHECK_EQ(aff::sam_select(s, 4, 0), 0);
    CHECK_EQ(aff::sam_select(s, 4, 9), 3);  // clamped
    CHECK_EQ(aff::sam_select(s, 1), 0);
    CHECK_EQ(aff::sam_select(s, 0), -1);  // nothing to keep
    // numpy.argmax: the first NaN counts as the maximum.
    const float n[3] = {0.2f, std::numeric_limits<float>::quiet_NaN(), 0.9f};
    CHECK_EQ(aff::sam_select(n, 3), 1);
}

// ---------------------------------------------------------------------------------------------------
// Logits -> masks

TEST(sam_logits_to_mask_strictly_positive) {
    const float l[6] = {0.0f, 0.5f, -0.5f, -0.0f, 1e-30f, std::numeric_limits<float>::quiet_NaN()};
    aff::mask m = aff::sam_logits_to_mask(l, 3, 2);
    REQUIRE(m.size() == (aff::extent{3, 2}));
    const uint8_t expect[6] = {0, 1, 0, 0, 1, 0};
    for (int i = 0; i < 6; ++i) CHECK_EQ(int(m.data()[i]), int(expect[i]));
}

TEST(sam_low_res_zero_logits_are_background) {
    const std::vector<float> zeros(256 * 256, 0.0f);
    const std::vector<float> ones(256 * 256, 1.0f);
    const sam_contract cs[2] = {sam_contract::sam1, sam_contract::sam2};
    for (sam_contract c : cs) {
        aff::sam_frame f = frame(c, 300, 200);
        aff::mask z = aff::sam_low_res_to_mask(f, zeros.data());
        REQUIRE(z.size() == (aff::extent{300, 200}));
        CHECK_EQ(aff::mask_area(z.view()), int64_t(0));
        CHECK_EQ(aff::mask_area(aff::sam_low_res_to_mask(f, ones.data()).view()), int64_t(300 * 200));
        // A block of exact zeros inside negative logits: still background everywhere.
        const std::vector<float> zb = low_res_block(50, 50, 100, 100, 0.0f, -1.0f);
        CHECK_EQ(aff::mask_area(aff::sam_low_res_to_mask(f, zb.data()).view()), int64_t(0));
    }
}

TEST(sam_low_res_round_trip_sam2_aligned) {
    // sam2 1920 x 1080: a low-res cell is 1920/256 = 7.5 by 1080/256 = 4.21875 original pixels.
    // Box x [75, 299] -> [75, 300) -> frame [40, 160) -> cells 10..39; y [135, 539] -> [135, 540) ->
    // frame [128, 512) -> cells 32..127. With +-8 the interpolated logit crosses 0 halfway between
    // cells 9 and 10, i.e. at original x = 10 * 7.5 = 75: pixel 74 (centre 74.5) out, 75 in; and at
    // 40 * 7.5 = 300: pixel 299 in. So the mask is exactly the box.
    aff::box got;
    double err = 1;
    aff::mask m;
    CHECK(round_trip(frame(sam_contract::sam2, 1920, 1080), {75, 135, 299, 539}, got, err, &m));
    CHECK_NEAR(err, 0, 1e-9);
    CHECK(got == (aff::box{75, 135, 299, 539}));
    // The corner: row 135 samples y = 135.5 * 256/1080 - 0.5 = 31.6185 (weight inside a = 0.6185);
    // columns 75, 76, 77 sample 9.5667, 9.7, 9.8333 (b = 0.5667, 0.7, 0.8333); ab = 0.35, 0.43, 0.515:
    // foreground from column 77 (ab > 0.5). By symmetry row 135 holds columns 77..297, 221 pixels.
    int row135 = 0;
    for (int x = 0; x < 1920; ++x) row135 += m.view().at(x, 135);
    CHECK_EQ(row135, 221);
    CHECK(!m.view().at(76, 135));
    CHECK(m.view().at(77, 135));
    CHECK(m.view().at(297, 135));
    CHECK(!m.view().at(298, 135));
    // Portrait 1080 x 1920: x [270, 674] -> [270, 675) -> frame [256, 640) -> cells 64..159;
    // y [300, 1199] -> [300, 1200) -> frame [160, 640) -> cells 40..159.
    CHECK(round_trip(frame(sam_contract::sam2, 1080, 1920), {270, 300, 674, 1199}, got, err));
    CHECK_NEAR(err, 0, 1e-9);
    CHECK(got == (aff::box{270, 300, 674, 1199}));
}

TEST(sam_low_res_round_trip_sam1_aligned) {
    // sam1 1920 x 1080 -> 1024 x 576 (factor 8/15). Box x [75, 299] -> frame [40, 160) -> cells
    // 10..39; y [150, 449] -> [150, 450) -> frame [80, 240) -> cells 20..59. First stage (256 -> 1024):
    // frame pixels 39 and 40 get -2 and +2 (0.625/0.375 blends of -8 and +8); the second stage (crop
    // 1024 x 576 -> 1920 x 1080) crosses 0 at frame 40 = original 75, and at frame 160 = original 300.
    aff::box got;
    double err = 1;
    CHECK(round_trip(frame(sam_contract::sam1, 1920, 1080), {75, 150, 299, 449}, got, err));
    CHECK_NEAR(err, 0, 1e-9);
    CHECK(got == (aff::box{75, 150, 299, 449}));
    // Portrait 1080 x 1920 -> 576 x 1024: x [30, 479] -> [30, 480) -> frame [16, 256) -> cells 4..63;
    // y [1500, 1874] -> [1500, 1875) -> frame [800, 1000) -> cells 200..249.
    CHECK(round_trip(frame(sam_contract::sam1, 1080, 1920), {30, 1500, 479, 1874}, got, err));
    CHECK_NEAR(err, 0, 1e-9);
    CHECK(got == (aff::box{30, 1500, 479, 1874}));
    // Touching the bottom-right corner of the image (the crop edge): x [1800, 1919] -> frame
    // [960, 1024) -> cells 240..255; y [975, 1079] -> [975, 1080) -> frame [520, 576) -> cells 130..143.
    // The last row 1079 samples frame row 575 only (the crop clamps): first stage at 575 is
    // 0.625 * 8 - 0.375 * 8 = +2 -> foreground.
    CHECK(round_trip(frame(sam_contract::sam1, 1920, 1080), {1800, 975, 1919, 1079}, got, err));
    CHECK(got == (aff::box{1800, 975, 1919, 1079}));
}

TEST(sam_low_res_round_trip_small_images_within_a_pixel) {
    // Where a low-res cell is under a pixel, any box survives within one pixel. 200 x 150: sam2 cells
    // 0.78 x 0.59 px; sam1 -> 1024 x 768 (150 * 5.12 = 768), cells 0.78 x 0.78 px.
    const sam_contract cs[2] = {sam_contract::sam1, sam_contract::sam2};
    const aff::box boxes[3] = {{37, 20, 121, 99}, {0, 0, 10, 149}, {150, 71, 199, 72}};
    const aff::extent sizes[2] = {{200, 150}, {150, 200}};
    for (sam_contract c : cs)
        for (aff::extent e : sizes)
            for (aff::box b : boxes) {
                if (b.x2 >= e.width || b.y2 >= e.height) continue;
                aff::box got;
                double err = 0;
                CHECK(round_trip(aff::sam_frame_make(c, e), b, got, err));
                CHECK_NEAR(got.x1, b.x1, 1.0);
                CHECK_NEAR(got.y1, b.y1, 1.0);
                CHECK_NEAR(got.x2, b.x2, 1.0);
                CHECK_NEAR(got.y2, b.y2, 1.0);
            }
    // One by hand, sam2 200 x 150, x [37, 121]: [37, 122) * 1.28 = [47.36, 156.16) -> cells 47..155;
    // back: [47 / 1.28, 156 / 1.28) = [36.72, 121.875) holds the centres of pixels 37..121.
    aff::box got;
    double err = 0;
    CHECK(round_trip(frame(sam_contract::sam2, 200, 150), {37, 20, 121, 99}, got, err));
    CHECK_EQ(got.x1, 37.0);
    CHECK_EQ(got.x2, 121.0);
}

TEST(sam_low_res_sam1_crops_the_padding) {
    // sam1 1920 x 1080: the image covers low-res rows 0..143 (576 / 4). Positive logits only in the
    // padding rows 144..255 must not leak into the mask: the last original row samples frame row 575,
    // a 0.625/0.375 blend of low-res rows 143 (-8) and 144 (+8) = -2. A sam2 frame (no padding) shows
    // them in the bottom rows.
    const std::vector<float> l = low_res_block(0, 144, 256, 256);
    CHECK_EQ(aff::mask_area(aff::sam_low_res_to_mask(frame(sam_contract::sam1, 1920, 1080), l.data()).view()),
             int64_t(0));
    CHECK(aff::mask_area(aff::sam_low_res_to_mask(frame(sam_contract::sam2, 1920, 1080), l.data()).view()) >
          0);
}

TEST(sam_low_res_ramp_thresholds) {
    // A ramp along x, logit = cell - 30.25 (negative up to cell 30, positive from 31). Bilinear keeps a
    // linear function linear away from the borders, so the threshold is analytic.
    std::vector<float> l(256 * 256);
    for (int y = 0; y < 256; ++y)
        for (int x = 0; x < 256; ++x) l[size_t(y) * 256 + size_t(x)] = float(x) - 30.25f;
    // sam2 1080 wide: low-res src = (j + 0.5) * 256 / 1080 - 0.5 > 30.25 <=> j + 0.5 > 129.7265625
    // <=> j >= 130 (centre 129.5 is below).
    aff::mask a = aff::sam_low_res_to_mask(frame(sam_contract::sam2, 1080, 1920), l.data());
    // sam1 1080 x 1920 -> 576 wide: frame src2 = (j + 0.5) * 576/1080 - 0.5; low-res (src2 + 0.5) / 4
    // - 0.5 = (j + 0.5) * 2/15 - 0.5 > 30.25 <=> j + 0.5 > 230.625 <=> j >= 231.
    aff::mask b = aff::sam_low_res_to_mask(frame(sam_contract::sam1, 1080, 1920), l.data());
    bool ok_a = true, ok_b = true;
    for (int y = 0; y < 1920; y += 37)
        for (int x = 0; x < 1080; ++x) {
            ok_a = ok_a && a.view().at(x, y) == (x >= 130);
            ok_b = ok_b && b.view().at(x, y) == (x >= 231);
        }
    CHECK(ok_a);
    CHECK(ok_b);
    CHECK_EQ(aff::mask_area(a.view()), int64_t(1920) * (1080 - 130));
    CHECK_EQ(aff::mask_area(b.view()), int64_t(1920) * (1080 - 231));
}

TEST(sam_low_res_downscale_small_original) {
    // Originals smaller than 256 downscale without antialiasing. sam2 64 x 64: src = (j + 0.5) * 4 - 0.5
    // = 4j + 1.5 -> blend of cells 4j+1 and 4j+2. Only cell column 6 positive (+8, else -8): output
    // column 1 blends cells 5 and 6 -> 0 (background, strictly); no column shows it. Cells 5..6
    // positive -> column 1 = +8.
    const std::vector<float> one = low_res_block(6, 0, 7, 256);
    CHECK_EQ(aff::mask_area(aff::sam_low_res_to_mask(frame(sam_contract::sam2, 64, 64), one.data()).view()),
             int64_t(0));
    const std::vector<float> two = low_res_block(5, 0, 7, 256);
    aff::mask m = aff::sam_low_res_to_mask(frame(sam_contract::sam2, 64, 64), two.data());
    CHECK_EQ(aff::mask_area(m.view()), int64_t(64));
    CHECK(m.view().at(1, 0));
    CHECK(m.view().at(1, 63));
}

namespace {
// Oracle: F.interpolate(mode="bilinear", align_corners=False) written out literally, one float image
// per stage (what the header's references do; too slow and memory-hungry for the engine).
std::vector<float> interp(const std::vector<float>& in, int iw, int ih, int ow, int oh) {
    std::vector<float> out(size_t(ow) * size_t(oh));
    for (int y = 0; y < oh; ++y) {
        float sy = std::max(0.0f, (float(y) + 0.5f) * (float(ih) / float(oh)) - 0.5f);
        int y0 = std::min(int(sy), ih - 1), y1 = std::min(y0 + 1, ih - 1);
        float ly = sy - float(y0);
        for (int x = 0; x < ow; ++x) {
            float sx = std::max(0.0f, (float(x) + 0.5f) * (float(iw) / float(ow)) - 0.5f);
            int x0 = std::min(int(sx), iw - 1), x1 = std::min(x0 + 1, iw - 1);
            float lx = sx - float(x0);
            auto v = [&](int yy, int xx) { return in[size_t(yy) * size_t(iw) + size_t(xx)]; };
            out[size_t(y) * size_t(ow) + size_t(x)] = (1 - ly) * ((1 - lx) * v(y0, x0) + lx * v(y0, x1)) +
                                                      ly * ((1 - lx) * v(y1, x0) + lx * v(y1, x1));
        }
    }
    return out;
}
// Compares the engine's mask with the oracle's logits; pixels whose oracle logit is within `eps` of 0
// may differ (float rounding). Returns the number of disagreements outside that band.
int64_t oracle_mismatches(const aff::sam_frame& f, const std::vector<float>& low, float eps) {
    std::vector<float> logits;
    const int w = f.original.width, h = f.original.height;
    if (f.contract == sam_contract::sam2) {
        logits = interp(low, 256, 256, w, h);
    } else {
        const std::vector<float> big = interp(low, 256, 256, 1024, 1024);
        std::vector<float> crop(size_t(f.resized.width) * size_t(f.resized.height));
        for (int y = 0; y < f.resized.height; ++y)
            for (int x = 0; x < f.resized.width; ++x)
                crop[size_t(y) * size_t(f.resized.width) + size_t(x)] = big[size_t(y) * 1024 + size_t(x)];
        logits = interp(crop, f.resized.width, f.resized.height, w, h);
    }
    const aff::mask m = aff::sam_low_res_to_mask(f, low.data());
    int64_t bad = 0;
    for (size_t i = 0; i < logits.size(); ++i)
        if (std::fabs(logits[i]) > eps && (logits[i] > 0) != (m.data()[i] != 0)) ++bad;
    return bad;
}
}  // namespace

TEST(sam_low_res_matches_two_pass_oracle) {
    // Random smooth-ish logits (a sum of a seeded random field and a ramp) through frames of several
    // shapes, up- and downscaling: the composed separable mapping equals the two literal passes.
    std::mt19937 gen(12345);
    std::vector<float> low(256 * 256);
    for (size_t i = 0; i < low.size(); ++i)
        low[i] = float(int(gen() % 2001) - 1000) / 100.0f + float(i % 256) / 64.0f - 2.0f;
    const aff::extent sizes[6] = {{1920, 1080}, {1080, 1920}, {333, 500},
                                  {97, 61},     {1024, 1024}, {4000, 700}};
    const sam_contract cs[2] = {sam_contract::sam1, sam_contract::sam2};
    for (sam_contract c : cs)
        for (aff::extent e : sizes)
            CHECK_EQ(oracle_mismatches(aff::sam_frame_make(c, e), low, 1e-3f), int64_t(0));
}

// ---------------------------------------------------------------------------------------------------
// seg_request_from_item

namespace {
aff::answer_item item(aff::box b, aff::point p) {
    aff::answer_item it;
    it.has_bbox = it.bbox_ok = true;
    it.has_point = it.point_ok = true;
    it.bbox = b;
    it.point = p;
    it.affordance = "hold";
    it.has_affordance = it.affordance_ok = true;
    return it;
}
}  // namespace

TEST(seg_request_from_item_model840) {
    // 1920 x 1080: fx = 1920/840 = 2.285714, fy = 1080/840 = 1.285714; int(v * f + 0.5):
    // 100 -> 229.07 -> 229; 200 -> 257.64 -> 257; 300 -> 686.21 -> 686; 400 -> 514.79 -> 514;
    // point 210 -> 480.5 -> 480; 420 -> 540.5 -> 540.
    bool clipped = true;
    auto r = aff::seg_request_from_item(item({100, 200, 300, 400}, {210, 420}), aff::coord_space::model840,
                                        {1920, 1080}, &clipped);
    REQUIRE(r);
    CHECK(!clipped);
    REQUIRE(r->box.has_value());
    CHECK(*r->box == (aff::box{229, 257, 686, 514}));
    REQUIRE(r->points.size() == 1);
    CHECK(r->points[0] == (aff::point{480, 540}));
    CHECK(r->labels == (std::vector<int>{1}));
    CHECK(r->prev_low_res == nullptr);
    CHECK_EQ(r->candidate, -1);
}

TEST(seg_request_from_item_clips_and_reports) {
    // Box past the edge: x2 850 * 2.285714 + 0.5 = 1943.36 -> 1943 -> 1919; y2 900 * 1.285714 + 0.5 =
    // 1157.64 -> 1157 -> 1079. x1 800 -> 1829.07 -> 1829; y1 700 -> 900.5 -> 900. Point (830, 830)
    // -> 1897.64 -> 1897, 1067.64 -> 1067 (inside).
    bool clipped = false;
    auto r = aff::seg_request_from_item(item({800, 700, 850, 900}, {830, 830}), aff::coord_space::model840,
                                        {1920, 1080}, &clipped);
    REQUIRE(r);
    CHECK(clipped);
    CHECK(*r->box == (aff::box{1829, 900, 1919, 1079}));
    CHECK(r->points[0] == (aff::point{1897, 1067}));
    // Only the point outside (original space, negative): clipped to 0.
    clipped = false;
    auto s = aff::seg_request_from_item(item({10, 10, 20, 20}, {-4, 15}), aff::coord_space::original,
                                        {100, 50}, &clipped);
    REQUIRE(s);
    CHECK(clipped);
    CHECK(s->points[0] == (aff::point{0, 15}));
    CHECK(*s->box == (aff::box{10, 10, 20, 20}));
    // The pointer may be null.
    CHECK(aff::seg_request_from_item(item({800, 700, 850, 900}, {830, 830}), aff::coord_space::model840,
                                     {1920, 1080})
              .has_value());
}

TEST(seg_request_from_item_original_space_unchanged) {
    bool clipped = true;
    auto r = aff::seg_request_from_item(item({10.5, 20, 30, 40}, {15, 25.25}), aff::coord_space::original,
                                        {640, 480}, &clipped);
    REQUIRE(r);
    CHECK(!clipped);
    CHECK(*r->box == (aff::box{10.5, 20, 30, 40}));
    CHECK(r->points[0] == (aff::point{15, 25.25}));
    CHECK(r->labels == (std::vector<int>{1}));
}

TEST(seg_request_from_item_invalid_items) {
    aff::answer_item a = item({1, 2, 3, 4}, {2, 3});
    a.bbox_ok = false;  // present but malformed
    bool clipped = true;
    CHECK(!aff::seg_request_from_item(a, aff::coord_space::model840, {100, 100}, &clipped).has_value());
    CHECK(!clipped);
    aff::answer_item b = item({1, 2, 3, 4}, {2, 3});
    b.point_ok = false;
    CHECK(!aff::seg_request_from_item(b, aff::coord_space::original, {100, 100}).has_value());
    aff::answer_item c;  // nothing at all
    CHECK(!aff::seg_request_from_item(c, aff::coord_space::original, {100, 100}).has_value());
}

AFF_TEST_MAIN()
