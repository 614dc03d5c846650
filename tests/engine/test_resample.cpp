// Tests of resample.h on hand-computed vectors (Pillow's algorithm worked by hand: filter weights,
// normalisation, 22-bit fixed point, clip8). Pixel-exact equality with Pillow itself on real images of
// many sizes: tests/native/test_resample_pil.py; here also digests of Pillow's output for every filter.
#include <cstdio>

#include "aff/resample.h"
#include "check.h"

namespace {

aff::rgb_image row_image(const std::vector<int>& v) {
    aff::rgb_image im;
    im.width = int(v.size());
    im.height = 1;
    for (int x : v)
        for (int c = 0; c < 3; ++c) im.pixels.push_back(uint8_t(x));
    return im;
}

std::vector<int> red(const aff::rgb_image& im) {
    std::vector<int> r;
    for (size_t i = 0; i < im.pixels.size(); i += 3) r.push_back(im.pixels[i]);
    return r;
}

}  // namespace

TEST(bicubic_downscale_by_two_hand_computed) {
    // 4 -> 2: scale 2, support 2 * 2 = 4. Output 0 (center 1.0) takes x = 0..3 at arguments
    // (x - 0.5) / 2 = -0.25, 0.25, 0.75, 1.25: Keys a = -0.5 gives 0.8671875, 0.8671875, 0.2265625,
    // -0.0703125 (sum 1.890625). Row [0, 70, 140, 210]: 77.65625 / 1.890625 = 41.07 -> 41.
    // Output 1 (center 3.0): weights mirrored: 319.375 / 1.890625 = 168.93 -> 169.
    aff::rgb_image out =
        aff::rgb_resize_pil(row_image({0, 70, 140, 210}), {2, 1}, aff::resample_filter::bicubic);
    CHECK_EQ(out.width, 2);
    CHECK(red(out) == (std::vector<int>{41, 169}));
}

TEST(bicubic_upscale_overshoots_and_clips) {
    // 2 -> 4: scale 0.5, support 2. Centers 0.25, 0.75, 1.25, 1.75 over [0, 255]:
    // out0 = 255 * -0.0703125 / 0.796875 = -22.5 -> 0; out1 = 255 * 0.2265625 / 1.09375 = 52.8 -> 53;
    // out2 = 255 * 0.8671875 / 1.09375 = 202.2 -> 202; out3 = 255 * 0.8671875 / 0.796875 = 277.5 -> 255.
    aff::rgb_image out = aff::rgb_resize_pil(row_image({0, 255}), {4, 1}, aff::resample_filter::bicubic);
    CHECK(red(out) == (std::vector<int>{0, 53, 202, 255}));
    // The same along a column (the vertical pass).
    aff::rgb_image col;
    col.width = 1;
    col.height = 2;
    col.pixels = {0, 0, 0, 255, 255, 255};
    aff::rgb_image c = aff::rgb_resize_pil(col, {1, 4}, aff::resample_filter::bicubic);
    CHECK(c.height == 4 && c.pixels[3] == 53 && c.pixels[6] == 202 && c.pixels[9] == 255);
}

TEST(box_and_bilinear_downscale) {
    // BOX 4 -> 2: support 0.5 * 2 = 1, each output averages two inputs: (0 + 70) / 2 = 35, 175.
    aff::rgb_image b = aff::rgb_resize_pil(row_image({0, 70, 140, 210}), {2, 1}, aff::resample_filter::box);
    CHECK(red(b) == (std::vector<int>{35, 175}));
    // BILINEAR 4 -> 2: triangle weights 3/7, 3/7, 1/7: (3 * 70 + 140) / 7 = 50; (70 + 3 * 140 + 3 * 210) / 7
    // = 160.
    aff::rgb_image l =
        aff::rgb_resize_pil(row_image({0, 70, 140, 210}), {2, 1}, aff::resample_filter::bilinear);
    CHECK(red(l) == (std::vector<int>{50, 160}));
}

TEST(nearest_follows_pillows_affine_scale) {
    // 5 -> 2: step 2.5 from 1.25: sources 1 and 3. 2 -> 5: step 0.4 from 0.2: 0, 0, 1, 1, 1.
    aff::rgb_image a =
        aff::rgb_resize_pil(row_image({10, 20, 30, 40, 50}), {2, 1}, aff::resample_filter::nearest);
    CHECK(red(a) == (std::vector<int>{20, 40}));
    aff::rgb_image b = aff::rgb_resize_pil(row_image({10, 20}), {5, 1}, aff::resample_filter::nearest);
    CHECK(red(b) == (std::vector<int>{10, 10, 20, 20, 20}));
}

TEST(channels_and_edge_cases) {
    // One channel and four channels give the same per-channel result as RGB.
    const uint8_t grey[4] = {0, 70, 140, 210};
    std::vector<uint8_t> g = aff::resample_u8(grey, 4, 1, 1, {2, 1}, aff::resample_filter::bicubic);
    CHECK(g == (std::vector<uint8_t>{41, 169}));
    const uint8_t rgba[8] = {0, 255, 0, 255, 255, 0, 255, 0};
    std::vector<uint8_t> q = aff::resample_u8(rgba, 2, 1, 4, {4, 1}, aff::resample_filter::bicubic);
    CHECK(q.size() == 16 && q[0] == 0 && q[4] == 53 && q[1] == 255 && q[5] == 202);
    // Same size: a copy; empty target or bad channels: empty.
    aff::rgb_image im = row_image({1, 2, 3});
    CHECK(aff::rgb_resize_pil(im, {3, 1}, aff::resample_filter::lanczos).pixels == im.pixels);
    CHECK(aff::rgb_resize_pil(im, {0, 1}, aff::resample_filter::bicubic).pixels.empty());
    CHECK(aff::resample_u8(grey, 4, 1, 5, {2, 1}, aff::resample_filter::box).empty());
    // A uniform image stays uniform under every filter, up and down (weights are normalised).
    aff::rgb_image u;
    u.width = 37;
    u.height = 23;
    u.pixels.assign(size_t(37 * 23 * 3), 201);
    for (int f = 0; f <= 5; ++f) {
        for (aff::extent to : {aff::extent{5, 3}, aff::extent{111, 70}}) {
            aff::rgb_image r = aff::rgb_resize_pil(u, to, aff::resample_filter(f));
            bool uniform = r.width == to.width && r.height == to.height;
            for (uint8_t v : r.pixels) uniform &= v == 201;
            CHECK(uniform);
        }
    }
}

TEST(filter_names_and_numbers) {
    CHECK(aff::resample_filter_from_pil(3).value() == aff::resample_filter::bicubic);
    CHECK(aff::resample_filter_from_pil(2).value() == aff::resample_filter::bilinear);
    CHECK(aff::resample_filter_from_pil(1).value() == aff::resample_filter::lanczos);
    CHECK(!aff::resample_filter_from_pil(6).has_value());
    CHECK(!aff::resample_filter_from_pil(-1).has_value());
    CHECK(aff::resample_filter_from_name("hamming").value() == aff::resample_filter::hamming);
    CHECK(aff::resample_filter_from_name("antialias").value() == aff::resample_filter::lanczos);
    auto bad = aff::resample_filter_from_name("cubic");
    CHECK(!bad.has_value() && bad.error().message.find("bicubic") != std::string::npos);
    CHECK_EQ(std::string(aff::resample_filter_name(aff::resample_filter::box)), std::string("box"));
}

TEST(pillow_digests_every_filter) {
    // FNV-1a 64 digests of Pillow 9.4's Image.resize output on an LCG image, written by
    // tests/engine/gen_resample_digests.py (Pillow is the reference; the image and the hash are
    // recomputed here). Runs natively and under wasm: HAMMING / LANCZOS use sin/cos of the host's libm.
    struct digest_case {
        int w, h, tw, th;
        aff::resample_filter f;
        uint64_t digest;
    };
    const digest_case cases[] = {
        {97, 61, 40, 50, aff::resample_filter::nearest, 0x7d7b166c03a03cafull},
        {97, 61, 40, 50, aff::resample_filter::box, 0x623cef1f113218f5ull},
        {97, 61, 40, 50, aff::resample_filter::bilinear, 0xf2c28a220e9e0992ull},
        {97, 61, 40, 50, aff::resample_filter::hamming, 0xbf2f8ffc8d2c1d18ull},
        {97, 61, 40, 50, aff::resample_filter::bicubic, 0x644325299615c737ull},
        {97, 61, 40, 50, aff::resample_filter::lanczos, 0xe741852eee909048ull},
        {40, 50, 97, 61, aff::resample_filter::nearest, 0xe7fbdf3dd712a382ull},
        {40, 50, 97, 61, aff::resample_filter::box, 0x1b6bfe03d271f1a9ull},
        {40, 50, 97, 61, aff::resample_filter::bilinear, 0x81f3718c33a6b8c2ull},
        {40, 50, 97, 61, aff::resample_filter::hamming, 0x631d1048d90f7f1eull},
        {40, 50, 97, 61, aff::resample_filter::bicubic, 0xf99c417dcee3cdd2ull},
        {40, 50, 97, 61, aff::resample_filter::lanczos, 0x29fd770571bbde8aull},
        {300, 7, 13, 29, aff::resample_filter::nearest, 0x40c92e72e5e600e2ull},
        {300, 7, 13, 29, aff::resample_filter::box, 0x37a32fb9c039bdf4ull},
        {300, 7, 13, 29, aff::resample_filter::bilinear, 0xe799c863d99f1d13ull},
        {300, 7, 13, 29, aff::resample_filter::hamming, 0x754623fa6ed94775ull},
        {300, 7, 13, 29, aff::resample_filter::bicubic, 0x41dff3d2313ecd92ull},
        {300, 7, 13, 29, aff::resample_filter::lanczos, 0x58bd1c3300bf741dull},
    };
    for (const digest_case& c : cases) {
        aff::rgb_image im;
        im.width = c.w;
        im.height = c.h;
        im.pixels.resize(size_t(c.w) * size_t(c.h) * 3);
        uint32_t s = 7;
        for (uint8_t& p : im.pixels) {
            s = s * 1664525u + 1013904223u;
            p = uint8_t(s >> 24);
        }
        aff::rgb_image r = aff::rgb_resize_pil(im, {c.tw, c.th}, c.f);
        uint64_t h = 0xcbf29ce484222325ull;
        for (uint8_t b : r.pixels) {
            h ^= b;
            h *= 0x100000001b3ull;
        }
        if (h != c.digest)
            std::printf("  %dx%d -> %dx%d %s: digest %016llx, Pillow %016llx\n", c.w, c.h, c.tw, c.th,
                        aff::resample_filter_name(c.f), (unsigned long long)h, (unsigned long long)c.digest);
        CHECK(h == c.digest);
    }
}

AFF_TEST_MAIN()
