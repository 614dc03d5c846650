// Tests of overlay.h: RLE decoded straight to display size (against a full decode + nearest sampling
// done here), the RGBA overlay on hand-checked 2x2 / 3x3 cases, and the brush / eraser (hand-drawn
// discs and strokes, and a brute-force distance check on random strokes).
#include "aff/overlay.h"

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "check.h"
#include "test_util.h"

namespace {

aff::mask mask_from_rows(const std::string& rows) {
    std::vector<std::string> lines(1);
    for (char c : rows) {
        if (c == '/')
            lines.emplace_back();
        else
            lines.back().push_back(c);
    }
    const int h = int(lines.size()), w = int(lines[0].size());
    aff::mask m(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) m.span().set(x, y, lines[size_t(y)][size_t(x)] == '1' ? 1 : 0);
    return m;
}

std::string rows_of(aff::mask_view m) {
    std::string s;
    for (int y = 0; y < m.height; ++y) {
        if (y) s.push_back('/');
        for (int x = 0; x < m.width; ++x) s.push_back(m.at(x, y) ? '1' : '0');
    }
    return s;
}

// Full decode, then the pixel under each target centre: floor((t + 0.5) * n / m), here with doubles on
// exactly representable halves (n, m < 2^20), which equals the integer rule.
aff::mask reference_scaled(const aff::rle& r, int tw, int th) {
    aff::mask full = aff::rle_to_mask(r);
    aff::mask out(tw, th);
    for (int ty = 0; ty < th; ++ty)
        for (int tx = 0; tx < tw; ++tx) {
            const int sx = int(std::floor((tx + 0.5) * r.width / tw)),
                      sy = int(std::floor((ty + 0.5) * r.height / th));
            out.span().set(tx, ty, full.view().at(sx, sy) ? 1 : 0);
        }
    return out;
}

bool same(aff::mask_view a, aff::mask_view b) {
    if (a.width != b.width || a.height != b.height) return false;
    for (int y = 0; y < a.height; ++y)
        for (int x = 0; x < a.width; ++x)
            if (a.at(x, y) != b.at(x, y)) return false;
    return true;
}

struct px {
    uint8_t r, g, b, a;
};
px at(const std::vector<uint8_t>& rgba, int w, int x, int y) {
    const uint8_t* p = rgba.data() + (size_t(y) * size_t(w) + size_t(x)) * 4;
    return {p[0], p[1], p[2], p[3]};
}
bool is(px p, uint32_t hex, uint8_t a) {
    return p.r == ((hex >> 16) & 0xff) && p.g == ((hex >> 8) & 0xff) && p.b == (hex & 0xff) && p.a == a;
}

}  // namespace

TEST(okabe_ito_colours) {
    // ref: Okabe & Ito (2008), the eight-colour palette's sRGB values.
    CHECK(aff::overlay_pred_colour == (aff::rgb8{0x56, 0xB4, 0xE9}));
    CHECK(aff::overlay_gt_colour == (aff::rgb8{0xE6, 0x9F, 0x00}));
    CHECK(aff::overlay_both_colour == (aff::rgb8{0x00, 0x72, 0xB2}));
    CHECK(aff::overlay_tp_colour == (aff::rgb8{0x00, 0x9E, 0x73}));
    CHECK(aff::overlay_fp_colour == (aff::rgb8{0xD5, 0x5E, 0x00}));
    CHECK(aff::overlay_fn_colour == (aff::rgb8{0xCC, 0x79, 0xA7}));
}

TEST(scaled_decode_hand_cases) {
    // 4x4 with a 2x2 centre square (counts 5 2 2 2 5), halved: target (t) reads source floor((t+.5)*2) =
    // 1, 3.
    aff::rle sq = aff::rle_encode(mask_from_rows("0000/0110/0110/0000").view());
    aff::mask half(2, 2);
    REQUIRE(aff::rle_decode_scaled(sq, half.span()));
    CHECK_EQ(rows_of(half.view()), "10/00");
    // Doubled: target t reads floor((t + .5) / 2) = 0 0 1 1 2 2 3 3.
    aff::rle l = aff::rle_encode(mask_from_rows("10/01").view());
    aff::mask dbl(4, 4);
    REQUIRE(aff::rle_decode_scaled(l, dbl.span()));
    CHECK_EQ(rows_of(dbl.view()), "1100/1100/0011/0011");
    // 5 columns to 2: floor(1.25) = 1, floor(3.75) = 3.
    aff::rle row = aff::rle_encode(mask_from_rows("01010").view());
    aff::mask two(2, 1);
    REQUIRE(aff::rle_decode_scaled(row, two.span()));
    CHECK_EQ(rows_of(two.view()), "11");
    aff::rle row2 = aff::rle_encode(mask_from_rows("10101").view());
    REQUIRE(aff::rle_decode_scaled(row2, two.span()));
    CHECK_EQ(rows_of(two.view()), "00");
    // Invalid RLE is refused, a 0x0 RLE gives zeros, a 0-size target does nothing.
    aff::rle bad = sq;
    bad.counts.back() += 1;
    CHECK(!aff::rle_decode_scaled(bad, half.span()));
    aff::mask ones(3, 2, 1);
    REQUIRE(aff::rle_decode_scaled(aff::rle_empty(0, 0), ones.span()));
    CHECK_EQ(rows_of(ones.view()), "000/000");
    CHECK(aff::rle_decode_scaled(sq, aff::mask_span()));
}

TEST(scaled_decode_equals_full_decode_and_nearest) {
    test_util::rng g(20261205);
    int cases = 0;
    for (int it = 0; it < 300; ++it) {
        const int w = g.range(1, 60), h = g.range(1, 60);
        aff::mask m = test_util::random_mask(g, w, h);
        aff::rle r = aff::rle_encode(m.view());
        const int tw = g.range(1, 90), th = g.range(1, 90);
        aff::mask got(tw, th, 7);
        REQUIRE(aff::rle_decode_scaled(r, got.span()));
        aff::mask want = reference_scaled(r, tw, th);
        if (!same(got.view(), want.view())) std::printf("  mismatch %dx%d -> %dx%d\n", w, h, tw, th);
        CHECK(same(got.view(), want.view()));
        // Strided output (a sub-rectangle of a larger buffer) is written in place, nothing outside.
        std::vector<uint8_t> buf(size_t(tw + 3) * size_t(th), 9);
        REQUIRE(aff::rle_decode_scaled(r, aff::mask_span(buf.data(), tw, th, tw + 3)));
        bool ok = true;
        for (int y = 0; y < th; ++y)
            for (int x = 0; x < tw + 3; ++x) {
                const uint8_t v = buf[size_t(y) * size_t(tw + 3) + size_t(x)];
                ok = ok && (x < tw ? v == (want.view().at(x, y) ? 1 : 0) : v == 9);
            }
        CHECK(ok);
        // mask_resample_nearest follows the same rule.
        aff::mask res(tw, th);
        aff::mask_resample_nearest(m.view(), res.span());
        CHECK(same(res.view(), want.view()));
        ++cases;
    }
    CHECK_EQ(cases, 300);
    // A large, sparse source (the 6000x4000 case in miniature): a 1500x1000 view of a 6000x4000 box.
    aff::rle big;
    big.height = 4000;
    big.width = 6000;
    // One box: columns 1000..2999, rows 500..1499. Column-major: zeros up to (1000, 500), then per column
    // 1000 ones and 3000 zeros.
    big.counts.push_back(uint32_t(1000 * 4000 + 500));
    for (int c = 1000; c < 3000; ++c) {
        big.counts.push_back(1000);
        big.counts.push_back(c + 1 < 3000 ? 3000u : uint32_t(2500 + (6000 - 3000) * 4000));  // to the end
    }
    REQUIRE(aff::rle_validate(big));
    aff::mask view(1500, 1000);
    REQUIRE(aff::rle_decode_scaled(big, view.span()));
    aff::box b;
    REQUIRE(aff::mask_bbox(view.view(), b));
    // target x reads floor((x + .5) * 4): 1000 <= 4x + 2 <= 2999 -> x in [250, 749]; y likewise [125, 374].
    CHECK(b == (aff::box{250, 125, 749, 374}));
    CHECK_EQ(aff::mask_area(view.view()), int64_t(500) * 250);
}

TEST(region_decode) {
    // A 4x4 diagonal; the region x in [1, 3), y in [0, 2) at 2x2 is pixels (1..2, 0..1) one to one.
    aff::rle d = aff::rle_encode(mask_from_rows("1000/0100/0010/0001").view());
    aff::mask o(2, 2);
    REQUIRE(aff::rle_decode_region(d, {1, 0, 2, 2}, o.span()));
    CHECK_EQ(rows_of(o.view()), "00/10");
    // Zoomed 2x into (1..2, 1..2): each source pixel becomes 2x2.
    aff::mask z(4, 4);
    REQUIRE(aff::rle_decode_region(d, {1, 1, 2, 2}, z.span()));
    CHECK_EQ(rows_of(z.view()), "1100/1100/0011/0011");
    // Panned past the image: the outside reads 0 (source x = floor(x0 + t + .5)).
    REQUIRE(aff::rle_decode_region(d, {2, 2, 4, 4}, z.span()));
    CHECK_EQ(rows_of(z.view()), "1000/0100/0000/0000");
    REQUIRE(aff::rle_decode_region(d, {-2, -2, 4, 4}, z.span()));
    CHECK_EQ(rows_of(z.view()), "0000/0000/0010/0001");
    CHECK(!aff::rle_decode_region(d, {0, 0, 0, 4}, z.span()));
    // Random regions against the definition.
    test_util::rng g(77);
    for (int it = 0; it < 200; ++it) {
        const int w = g.range(1, 40), h = g.range(1, 40);
        aff::mask m = test_util::random_mask(g, w, h);
        aff::rle r = aff::rle_encode(m.view());
        const aff::view_rect v{double(g.range(-10, 40)) / 2, double(g.range(-10, 40)) / 2,
                               double(g.range(1, 80)) / 2, double(g.range(1, 80)) / 2};
        const int tw = g.range(1, 50), th = g.range(1, 50);
        aff::mask got(tw, th);
        REQUIRE(aff::rle_decode_region(r, v, got.span()));
        bool ok = true;
        for (int ty = 0; ty < th; ++ty)
            for (int tx = 0; tx < tw; ++tx) {
                const double sx = std::floor(v.x0 + (tx + 0.5) * v.w / tw),
                             sy = std::floor(v.y0 + (ty + 0.5) * v.h / th);
                const bool in = sx >= 0 && sy >= 0 && sx < w && sy < h && m.view().at(int(sx), int(sy));
                ok = ok && got.view().at(tx, ty) == in;
            }
        CHECK(ok);
    }
}

TEST(overlay_layers_pixel_exact) {
    // pred = left column, gt = top row on 2x2: (0,0) both, (0,1) pred only, (1,0) gt only, (1,1) neither.
    aff::mask pred = mask_from_rows("10/10"), gt = mask_from_rows("11/00");
    std::vector<uint8_t> rgba(16, 0xAB);
    aff::overlay_options o;  // pred + gt, opacity 0.5 -> alpha round(127.5) = 128
    REQUIRE(aff::overlay_build(pred.view(), gt.view(), o, aff::rgba_span(rgba.data(), 2, 2)));
    CHECK(is(at(rgba, 2, 0, 0), 0x0072B2, 128));
    CHECK(is(at(rgba, 2, 0, 1), 0x56B4E9, 128));
    CHECK(is(at(rgba, 2, 1, 0), 0xE69F00, 128));
    CHECK(is(at(rgba, 2, 1, 1), 0x000000, 0));
    // Layer toggles.
    o.gt = false;
    o.opacity = 1;
    REQUIRE(aff::overlay_build(pred.view(), gt.view(), o, aff::rgba_span(rgba.data(), 2, 2)));
    CHECK(is(at(rgba, 2, 0, 0), 0x56B4E9, 255));
    CHECK(is(at(rgba, 2, 0, 1), 0x56B4E9, 255));
    CHECK(is(at(rgba, 2, 1, 0), 0x000000, 0));
    o.gt = true;
    o.pred = false;
    o.opacity = 0.2f;  // round(51) = 51
    REQUIRE(aff::overlay_build(pred.view(), gt.view(), o, aff::rgba_span(rgba.data(), 2, 2)));
    CHECK(is(at(rgba, 2, 0, 0), 0xE69F00, 51));
    CHECK(is(at(rgba, 2, 1, 0), 0xE69F00, 51));
    CHECK(is(at(rgba, 2, 0, 1), 0x000000, 0));
    // Diff: TP / FP / FN, whatever the layer toggles say; opacity clamped to 0..1.
    o.diff = true;
    o.opacity = 7;
    REQUIRE(aff::overlay_build(pred.view(), gt.view(), o, aff::rgba_span(rgba.data(), 2, 2)));
    CHECK(is(at(rgba, 2, 0, 0), 0x009E73, 255));
    CHECK(is(at(rgba, 2, 0, 1), 0xD55E00, 255));
    CHECK(is(at(rgba, 2, 1, 0), 0xCC79A7, 255));
    CHECK(is(at(rgba, 2, 1, 1), 0x000000, 0));
    aff::diff_counts dc;
    REQUIRE(aff::overlay_diff_counts(pred.view(), gt.view(), dc));
    CHECK_EQ(dc.tp, 1);
    CHECK_EQ(dc.fp, 1);
    CHECK_EQ(dc.fn, 1);
    // No GT (a sample without one): every prediction pixel is a false positive in the diff.
    REQUIRE(aff::overlay_build(pred.view(), aff::mask_view(), o, aff::rgba_span(rgba.data(), 2, 2)));
    CHECK(is(at(rgba, 2, 0, 0), 0xD55E00, 255));
    CHECK(is(at(rgba, 2, 1, 0), 0x000000, 0));
    // Sizes must agree.
    aff::mask small(1, 1);
    CHECK(!aff::overlay_build(small.view(), gt.view(), o, aff::rgba_span(rgba.data(), 2, 2)));
    CHECK(!aff::overlay_diff_counts(small.view(), gt.view(), dc));
}

TEST(overlay_gt_outline_and_stride) {
    // GT is a 3x3 block inside 5x5 at (1..3, 1..3): its centre (2, 2) is interior, the rest is boundary.
    // pred covers row 2. Output rows have 3 padding pixels (stride 32 bytes) that must stay untouched.
    aff::mask gt = mask_from_rows("00000/01110/01110/01110/00000"),
              pred = mask_from_rows("00000/00000/11111/00000/00000");
    std::vector<uint8_t> rgba(size_t(32) * 5, 0xAB);
    aff::overlay_options o;
    o.gt_outline = true;
    o.opacity = 0.4f;  // round(102) = 102
    REQUIRE(aff::overlay_build(pred.view(), gt.view(), o, aff::rgba_span(rgba.data(), 5, 5, 32)));
    auto p = [&](int x, int y) {
        const uint8_t* q = rgba.data() + size_t(y) * 32 + size_t(x) * 4;
        return px{q[0], q[1], q[2], q[3]};
    };
    const char* want[5] = {".....", ".ooo.", "poPop", ".ooo.",
                           "....."};  // o outline, p pred, P pred under interior
    for (int y = 0; y < 5; ++y)
        for (int x = 0; x < 5; ++x) {
            const char c = want[y][x];
            const px v = p(x, y);
            if (c == 'o')
                CHECK(is(v, 0xE69F00, 255));
            else if (c == 'p' || c == 'P')
                CHECK(is(v, 0x56B4E9, 102));
            else
                CHECK(is(v, 0, 0));
        }
    bool pad = true;
    for (int y = 0; y < 5; ++y)
        for (int b = 20; b < 32; ++b) pad = pad && rgba[size_t(y) * 32 + size_t(b)] == 0xAB;
    CHECK(pad);
    // A GT touching the image border has its border pixels on the outline.
    aff::mask full = mask_from_rows("111/111/111");
    std::vector<uint8_t> t(36);
    o.opacity = 1;
    REQUIRE(aff::overlay_build(aff::mask_view(), full.view(), o, aff::rgba_span(t.data(), 3, 3)));
    CHECK(is(at(t, 3, 0, 0), 0xE69F00, 255));
    CHECK(is(at(t, 3, 2, 1), 0xE69F00, 255));
    CHECK(is(at(t, 3, 1, 1), 0, 0));
}

TEST(brush_discs_by_hand) {
    aff::mask m(5, 5);
    // radius 1 at (2, 2): d^2 <= 1 -> the plus shape.
    aff::paint_rect r = aff::mask_paint_disc(m.span(), {2, 2}, 1.0, 1);
    CHECK_EQ(rows_of(m.view()), "00000/00100/01110/00100/00000");
    CHECK_EQ(r.x1, 1);
    CHECK_EQ(r.y1, 1);
    CHECK_EQ(r.x2, 3);
    CHECK_EQ(r.y2, 3);
    CHECK_EQ(r.changed, 5);
    // Painting it again changes nothing but touches the same box.
    r = aff::mask_paint_disc(m.span(), {2, 2}, 1.0, 1);
    CHECK_EQ(r.changed, 0);
    CHECK(!r.empty());
    // radius 1.5: d^2 <= 2.25 -> the 3x3 block; erase it.
    r = aff::mask_paint_disc(m.span(), {2, 2}, 1.5, 0);
    CHECK_EQ(rows_of(m.view()), "00000/00000/00000/00000/00000");
    CHECK_EQ(r.changed, 5);
    // Clipped at the corner: radius 1 at (0, 0) -> (0,0), (1,0), (0,1).
    r = aff::mask_paint_disc(m.span(), {0, 0}, 1.0, 1);
    CHECK_EQ(rows_of(m.view()), "11000/10000/00000/00000/00000");
    CHECK(r.x1 == 0 && r.y1 == 0 && r.x2 == 1 && r.y2 == 1);
    // A tiny radius still paints the pixel under the pointer; a fractional centre (4, 3.5) with r 0.5
    // covers the two pixels at distance 0.5.
    r = aff::mask_paint_disc(m.span(), {4, 4}, 0.1, 1);
    CHECK_EQ(r.changed, 1);
    CHECK(m.view().at(4, 4));
    r = aff::mask_paint_disc(m.span(), {4, 2.5}, 0.5, 1);
    CHECK_EQ(r.changed, 2);
    CHECK(m.view().at(4, 2) && m.view().at(4, 3));
    // Wholly outside the image: nothing touched.
    r = aff::mask_paint_disc(m.span(), {20, 20}, 3, 1);
    CHECK(r.empty());
    CHECK_EQ(r.changed, 0);
    r = aff::mask_paint_disc(m.span(), {std::nan(""), 1}, 3, 1);
    CHECK(r.empty());
    // Foreground written as 255 by someone else counts as foreground (no change when brushing over it).
    aff::mask f(3, 3, 255);
    r = aff::mask_paint_disc(f.span(), {1, 1}, 1, 1);
    CHECK_EQ(r.changed, 0);
}

TEST(brush_strokes) {
    // A horizontal stroke (1, 2) -> (5, 2) radius 1 on 7x5: rows 1 and 3 have x 1..5 (the band), row 2
    // has x 0..6 (the end discs reach one pixel further).
    aff::mask m(7, 5);
    aff::paint_rect r = aff::mask_paint_stroke(m.span(), {1, 2}, {5, 2}, 1.0, 1);
    CHECK_EQ(rows_of(m.view()), "0000000/0111110/1111111/0111110/0000000");
    CHECK(r.x1 == 0 && r.y1 == 1 && r.x2 == 6 && r.y2 == 3);
    CHECK_EQ(r.changed, 17);
    // A diagonal stroke (0, 0) -> (4, 4), radius 0.75 on 5x5: a pixel's distance to the diagonal is
    // |x - y| / sqrt(2): 0 and 0.707 are inside, 1.414 is not -> the band |x - y| <= 1.
    aff::mask d(5, 5);
    aff::mask_paint_stroke(d.span(), {0, 0}, {4, 4}, 0.75, 1);
    CHECK_EQ(rows_of(d.view()), "11000/11100/01110/00111/00011");
    // Eraser along a vertical line.
    aff::mask e(3, 4, 1);
    r = aff::mask_paint_stroke(e.span(), {1, -5}, {1, 10}, 0.5, 0);
    CHECK_EQ(rows_of(e.view()), "101/101/101/101");
    CHECK(r.x1 == 1 && r.x2 == 1 && r.y1 == 0 && r.y2 == 3);
    // Union of two rects.
    aff::paint_rect a{1, 2, 3, 4, 5}, b{0, 3, 2, 9, 1}, z;
    aff::paint_rect u = aff::paint_rect_union(a, b);
    CHECK(u.x1 == 0 && u.y1 == 2 && u.x2 == 3 && u.y2 == 9 && u.changed == 6);
    u = aff::paint_rect_union(z, a);
    CHECK(u.x1 == 1 && u.y1 == 2 && u.x2 == 3 && u.y2 == 4 && u.changed == 5);
}

TEST(brush_strokes_match_the_distance_definition) {
    test_util::rng g(5150);
    for (int it = 0; it < 300; ++it) {
        const int w = g.range(1, 40), h = g.range(1, 40);
        // Endpoints on a quarter-pixel grid, partly outside; radii in quarters too (ties are exact).
        const aff::point a{g.range(-40, 200) / 4.0, g.range(-40, 200) / 4.0};
        const aff::point b = g.chance(200) ? a : aff::point{g.range(-40, 200) / 4.0, g.range(-40, 200) / 4.0};
        const double rad = g.range(0, 40) / 4.0;
        aff::mask before = test_util::random_mask(g, w, h);
        aff::mask m = before;
        const uint8_t val = uint8_t(g.range(0, 1));
        aff::paint_rect r = aff::mask_paint_stroke(m.span(), a, b, rad, val);
        // The definition: the distance from the pixel to the closest point of the segment, found by
        // minimising over the segment parameter in closed form per pixel.
        const double rr = std::max(rad, 0.5);
        int64_t changed = 0;
        int x1 = w, y1 = h, x2 = -1, y2 = -1;
        bool ok = true;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const double vx = b.x - a.x, vy = b.y - a.y, l = vx * vx + vy * vy;
                double t = l == 0 ? 0 : ((x - a.x) * vx + (y - a.y) * vy) / l;
                t = t < 0 ? 0 : t > 1 ? 1 : t;
                const double ex = a.x + t * vx - x, ey = a.y + t * vy - y;
                const bool inside = ex * ex + ey * ey <= rr * rr;
                const bool was = before.view().at(x, y);
                const bool now = m.view().at(x, y);
                if (inside) {
                    ok = ok && now == (val != 0);
                    changed += was != (val != 0);
                    x1 = std::min(x1, x);
                    x2 = std::max(x2, x);
                    y1 = std::min(y1, y);
                    y2 = std::max(y2, y);
                } else {
                    ok = ok && now == was && m.view().row(y)[x] == before.view().row(y)[x];
                }
            }
        CHECK(ok);
        CHECK_EQ(r.changed, changed);
        if (x2 < 0) {
            CHECK(r.empty());
        } else {
            CHECK(r.x1 == x1 && r.y1 == y1 && r.x2 == x2 && r.y2 == y2);
        }
    }
}

AFF_TEST_MAIN()
