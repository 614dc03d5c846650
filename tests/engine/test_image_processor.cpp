// Tests of image_processor.h: smart_resize (hand-computed, the half-to-even trap, errors), the config
// reader (spellings, precedence, errors naming file and field), the rescale/normalise table against
// float32 bits numpy computed, and the patch flattening order against hand-derived positions.
// (Bit-exact equality with the NumPy + PIL transcription on real images:
// tests/native/test_image_processor.py.)
#include <cstdio>
#include <cstring>
#include <string>

#include "aff/image_processor.h"
#include "check.h"

namespace {

uint32_t bits(float f) {
    uint32_t b;
    std::memcpy(&b, &f, 4);
    return b;
}

aff::rgb_image solid(int w, int h, uint8_t v) {
    aff::rgb_image im;
    im.width = w;
    im.height = h;
    im.pixels.assign(size_t(w) * size_t(h) * 3, v);
    return im;
}

}  // namespace

TEST(smart_resize_hand_computed) {
    // 840 = 30 * 28 stays; 517 x 333 (h x w): round(18.46) = 18 -> 504, round(11.89) = 12 -> 336.
    auto a = aff::qwen_smart_resize(840, 840, 28, 3136, 12845056);
    CHECK(a.has_value() && a->width == 840 && a->height == 840);
    auto b = aff::qwen_smart_resize(517, 333, 28, 3136, 12845056);
    CHECK(b.has_value() && b->height == 504 && b->width == 336);
    // Above max_pixels: 1100 x 1500 with max 200704: beta = sqrt(1650000 / 200704) = 2.8672...,
    // floor(1100 / beta / 28) = 13 -> 364, floor(1500 / beta / 28) = 18 -> 504.
    auto c = aff::qwen_smart_resize(1100, 1500, 28, 3136, 200704);
    CHECK(c.has_value() && c->height == 364 && c->width == 504);
    // Below min_pixels: 40 x 30 -> 28 x 28 = 784 < 3136: beta = sqrt(3136 / 1200) = 1.6166,
    // ceil(40 * beta / 28) = 3 -> 84, ceil(30 * beta / 28) = 2 -> 56.
    auto d = aff::qwen_smart_resize(40, 30, 28, 3136, 12845056);
    CHECK(d.has_value() && d->height == 84 && d->width == 56);
    // Extreme but allowed aspect: 29 x 5000 (172:1) -> 28 x 5012.
    auto e = aff::qwen_smart_resize(29, 5000, 28, 3136, 12845056);
    CHECK(e.has_value() && e->height == 28 && e->width == 5012);
}

TEST(smart_resize_rounds_half_to_even) {
    // Python's round(2.5) == 2: h = 70 gives 56, not the 84 of std::round; round(3.5) == 4: 98 -> 112.
    auto a = aff::qwen_smart_resize(70, 98, 28, 3136, 12845056);
    CHECK(a.has_value());
    CHECK_EQ(a->height, 56);
    CHECK_EQ(a->width, 112);
    // 126 / 28 = 4.5 -> 4 (112); 182 / 28 = 6.5 -> 6 (168).
    auto b = aff::qwen_smart_resize(126, 182, 28, 3136, 12845056);
    CHECK(b.has_value() && b->height == 112 && b->width == 168);
}

TEST(smart_resize_errors) {
    auto small = aff::qwen_smart_resize(27, 300, 28, 3136, 12845056);
    CHECK(!small.has_value());
    CHECK(small.error().message.find("must be larger than factor:28") != std::string::npos);
    auto aspect = aff::qwen_smart_resize(28, 5629, 28, 3136, 12845056);  // 201.04 > 200
    CHECK(!aspect.has_value());
    CHECK(aspect.error().message.find("aspect ratio") != std::string::npos);
    CHECK(aff::qwen_smart_resize(28, 5600, 28, 3136, 12845056).has_value());  // exactly 200: allowed
    CHECK(!aff::qwen_smart_resize(100, 100, 0, 3136, 12845056).has_value());
    CHECK(!aff::qwen_smart_resize(100, 100, 28, 5000, 100).has_value());
}

TEST(config_defaults_and_hub_file) {
    auto d = aff::qwen_image_config_parse("{}", "p.json");
    CHECK(d.has_value());
    CHECK_EQ(d->min_pixels, int64_t(3136));
    CHECK_EQ(d->max_pixels, int64_t(1003520));  // 28 * 28 * 1280, the class default
    CHECK(d->resample == aff::resample_filter::bicubic);
    CHECK_EQ(d->factor(), 28);
    auto h = aff::qwen_image_config_parse(
        R"({"min_pixels": 3136, "max_pixels": 12845056, "patch_size": 14, "temporal_patch_size": 2,
            "merge_size": 2, "image_mean": [0.48145466, 0.4578275, 0.40821073],
            "image_std": [0.26862954, 0.26130258, 0.27577711],
            "image_processor_type": "Qwen2VLImageProcessor", "processor_class": "Qwen2_5_VLProcessor"})",
        "preprocessor_config.json");
    CHECK(h.has_value());
    CHECK_EQ(h->max_pixels, int64_t(12845056));
    CHECK_EQ(h->processor_type, std::string("Qwen2VLImageProcessor"));
}

TEST(config_size_spellings_and_precedence) {
    auto s =
        aff::qwen_image_config_parse(R"({"size": {"shortest_edge": 1000, "longest_edge": 50000}})", "a.json");
    CHECK(s.has_value() && s->min_pixels == 1000 && s->max_pixels == 50000);
    auto o = aff::qwen_image_config_parse(R"({"size": {"min_pixels": 2000, "max_pixels": 60000}})", "a.json");
    CHECK(o.has_value() && o->min_pixels == 2000 && o->max_pixels == 60000);
    // Top-level min_pixels / max_pixels override size.
    auto p = aff::qwen_image_config_parse(
        R"({"size": {"shortest_edge": 1000, "longest_edge": 50000}, "max_pixels": 70000.0})", "a.json");
    CHECK(p.has_value() && p->min_pixels == 1000 && p->max_pixels == 70000);
    auto m =
        aff::qwen_image_config_parse(R"({"image_mean": 0.5, "image_std": 0.25, "resample": 2})", "a.json");
    CHECK(m.has_value() && m->image_mean[2] == 0.5 && m->image_std[1] == 0.25);
    CHECK(m->resample == aff::resample_filter::bilinear);
}

TEST(config_errors_name_file_and_field) {
    struct bad {
        const char* text;
        const char* field;
    };
    for (const bad& b :
         {bad{R"({"image_std": [0.2, 0.0, 0.3]})", "image_std[1]"},
          bad{R"({"image_mean": [0.2, "x", 0.3]})", "image_mean[1]"},
          bad{R"({"image_mean": [0.2, 0.3]})", "image_mean"}, bad{R"({"resample": 7})", "resample"},
          bad{R"({"resample": "bicubic"})", "resample"}, bad{R"({"patch_size": 0})", "patch_size"},
          bad{R"({"merge_size": 2.5})", "merge_size"}, bad{R"({"do_resize": 1})", "do_resize"},
          bad{R"({"size": {"shortest_edge": 10}})", "size"},
          bad{R"({"size": {"shortest_edge": 3136, "longest_edge": "x"}})", "size.longest_edge"},
          bad{R"({"min_pixels": 0})", "min_pixels"},
          bad{R"({"min_pixels": 9000, "max_pixels": 100})", "max_pixels"}}) {
        auto r = aff::qwen_image_config_parse(b.text, "m/preprocessor_config.json");
        CHECK(!r.has_value());
        if (r.has_value()) continue;
        CHECK_EQ(r.error().field, std::string(b.field));
        CHECK_EQ(r.error().file, std::string("m/preprocessor_config.json"));
        CHECK(!r.error().message.empty());
    }
    auto j = aff::qwen_image_config_parse("{\"min_pixels\": 3136,\n \"max_pixels\": }", "x.json");
    CHECK(!j.has_value() && j.error().code == aff::errc::parse_error && j.error().file == "x.json");
    if (!j.has_value()) CHECK_EQ(j.error().line, int64_t(2));  // the '}' on line 2
    CHECK(!aff::qwen_image_config_parse("[1, 2]", "x.json").has_value());
}

TEST(value_table_matches_numpy_bits) {
    // numpy: ((np.float64(b) * (1/255)).astype(np.float32) - mean32) / std32, CLIP mean/std in float32.
    aff::qwen_image_config cfg;
    std::vector<float> t = aff::qwen_image_value_table(cfg);
    CHECK_EQ(bits(t[0 * 256 + 0]), 0xbfe568dcu);
    CHECK_EQ(bits(t[1 * 256 + 0]), 0xbfe044b8u);
    CHECK_EQ(bits(t[2 * 256 + 0]), 0xbfbd77d8u);
    CHECK_EQ(bits(t[0 * 256 + 1]), 0xbfe38a7fu);
    CHECK_EQ(bits(t[1 * 256 + 128]), 0x3e2cf36bu);
    CHECK_EQ(bits(t[2 * 256 + 128]), 0x3eae0dc4u);
    CHECK_EQ(bits(t[0 * 256 + 255]), 0x3ff71541u);
    CHECK_EQ(bits(t[2 * 256 + 255]), 0x40095660u);
    // The float64 rescale: 3 * (1/255) in float64 then float32 is 0x3c40c0c1; float32 arithmetic
    // (3.0f * float(1/255)) would give 0x3c40c0c2 (numpy).
    cfg.do_normalize = false;
    std::vector<float> r = aff::qwen_image_value_table(cfg);
    CHECK_EQ(bits(r[3]), 0x3c40c0c1u);
    CHECK_EQ(bits(r[1]), 0x3b808081u);
    CHECK_EQ(bits(r[255]), 0x3f800000u);
    cfg.do_rescale = false;
    const std::vector<float> raw = aff::qwen_image_value_table(cfg);
    CHECK_EQ(raw[200], 200.0f);
}

TEST(flatten_order_rows_t_hblock_wblock_hin_win_cols_c_t_py_px) {
    // A 56 x 84 image (W x H; no resize: 56 x 84 is a multiple of 28 and within the limits): grid 6 x 4
    // patches, 3 x 2 merge blocks. Raw values (no rescale / normalise) encode the pixel: R = x, G = y,
    // B = (x + y) % 7.
    aff::qwen_image_config cfg;
    cfg.do_rescale = false;
    cfg.do_normalize = false;
    aff::rgb_image im = solid(56, 84, 0);
    for (int y = 0; y < 84; ++y)
        for (int x = 0; x < 56; ++x) {
            uint8_t* p = im.pixels.data() + (size_t(y) * 56 + size_t(x)) * 3;
            p[0] = uint8_t(x);
            p[1] = uint8_t(y);
            p[2] = uint8_t((x + y) % 7);
        }
    auto pv = aff::qwen_image_preprocess(im, cfg);
    CHECK(pv.has_value());
    if (!pv) return;
    CHECK_EQ(pv->grid_t, 1);
    CHECK_EQ(pv->grid_h, 6);
    CHECK_EQ(pv->grid_w, 4);
    CHECK_EQ(pv->rows, int64_t(24));
    CHECK_EQ(pv->cols, int64_t(1176));
    CHECK_EQ(pv->tokens(), int64_t(6));
    CHECK(pv->resized == (aff::extent{56, 84}));
    auto at = [&](int64_t row, int64_t col) { return pv->data[size_t(row * pv->cols + col)]; };
    // Row 7 = merge block 1 (hb 0, wb 1), in-block index 3 (hi 1, wi 1): patch (ph 1, pw 3), its top-left
    // pixel (x 42, y 14). Column (c, t, py, px) = c * 392 + t * 196 + py * 14 + px.
    CHECK_EQ(at(7, 0), 42.0f);                                    // R at (42, 14)
    CHECK_EQ(at(7, 392), 14.0f);                                  // G at (42, 14)
    CHECK_EQ(at(7, 2 * 392 + 5 * 14 + 9), float((51 + 19) % 7));  // B at (42 + 9, 14 + 5)
    CHECK_EQ(at(7, 196 + 13), 55.0f);                             // frame 1 repeats frame 0: R at (55, 14)
    // Row 21 = block 5 (hb 2, wb 1), in-block 1 (hi 0, wi 1): patch (4, 3), top-left (42, 56).
    CHECK_EQ(at(21, 392 + 196 + 13 * 14), float(56 + 13));  // G, frame 1, py 13
    CHECK_EQ(at(21, 12), 54.0f);
    // Row 2 = block 0, in-block 2 (hi 1, wi 0): patch (1, 0), top-left (0, 14).
    CHECK_EQ(at(2, 392), 14.0f);
    CHECK_EQ(at(2, 3), 3.0f);
    // Every frame-1 column equals its frame-0 column.
    bool same = true;
    for (int64_t r = 0; r < pv->rows; ++r)
        for (int c = 0; c < 3; ++c)
            for (int k = 0; k < 196; ++k) same &= at(r, c * 392 + k) == at(r, c * 392 + 196 + k);
    CHECK(same);
}

TEST(preprocess_errors) {
    aff::qwen_image_config cfg;
    aff::rgb_image empty;
    CHECK(!aff::qwen_image_preprocess(empty, cfg).has_value());
    aff::rgb_image small = solid(20, 100, 9);
    auto s = aff::qwen_image_preprocess(small, cfg);
    CHECK(!s.has_value() && s.error().field == "image");
    cfg.do_resize = false;
    auto n = aff::qwen_image_preprocess(solid(60, 56, 1), cfg);
    CHECK(!n.has_value() && n.error().field == "do_resize");
    auto ok = aff::qwen_image_preprocess(solid(56, 56, 1), cfg);
    CHECK(ok.has_value() && ok->rows == 16);
}

TEST(uniform_image_resized_stays_uniform) {
    // 100 x 90 -> smart_resize 112 x 84 with bicubic: a uniform image stays uniform (weights sum to 1).
    aff::qwen_image_config cfg;
    cfg.do_normalize = false;
    auto pv = aff::qwen_image_preprocess(solid(100, 90, 77), cfg);
    CHECK(pv.has_value());
    if (!pv) return;
    CHECK(pv->resized == (aff::extent{112, 84}));
    bool uniform = true;
    for (float v : pv->data) uniform &= v == float(77.0 * (1.0 / 255.0));
    CHECK(uniform);
}

TEST(pixel_values_digests_match_the_numpy_transcription) {
    // FNV-1a 64 of the float32 pixel_values that tests/native/qwen_processor_ref.py (NumPy + Pillow,
    // transcribing transformers' Qwen2VLImageProcessor) computes on an LCG image, written by
    // tests/engine/gen_image_processor_digests.py; recomputed here natively and under wasm.
    struct digest_case {
        int w, h;
        const char* config;
        int rw, rh, gh, gw;
        uint64_t digest;
    };
    const digest_case cases[] = {
        {97, 61, "defaults", 84, 56, 4, 6, 0x2ee63ed70014a6d9ull},
        {30, 40, "hub_7b", 56, 84, 6, 4, 0xa4f7a24f7c4a911dull},
        {333, 210, "small_bilinear", 224, 140, 10, 16, 0xbde5e0ca6b3f17c9ull},
    };
    for (const digest_case& c : cases) {
        aff::qwen_image_config cfg;
        if (std::string(c.config) == "hub_7b") {
            cfg.min_pixels = 3136;
            cfg.max_pixels = 12845056;
        } else if (std::string(c.config) == "small_bilinear") {
            cfg.min_pixels = 3136;
            cfg.max_pixels = 40000;
            cfg.resample = aff::resample_filter::bilinear;
        }
        aff::rgb_image im = solid(c.w, c.h, 0);
        uint32_t s = 7;
        for (uint8_t& p : im.pixels) {
            s = s * 1664525u + 1013904223u;
            p = uint8_t(s >> 24);
        }
        auto pv = aff::qwen_image_preprocess(im, cfg);
        CHECK(pv.has_value());
        if (!pv) continue;
        CHECK(pv->resized == (aff::extent{c.rw, c.rh}));
        CHECK(pv->grid_h == c.gh && pv->grid_w == c.gw);
        uint64_t h = 0xcbf29ce484222325ull;
        for (float f : pv->data) {
            const uint32_t b = bits(f);
            for (int k = 0; k < 4; ++k) {  // little-endian bytes, as numpy's '<f4'
                h ^= (b >> (8 * k)) & 0xffu;
                h *= 0x100000001b3ull;
            }
        }
        if (h != c.digest)
            std::printf("  %dx%d %s: digest %016llx, reference %016llx\n", c.w, c.h, c.config,
                        (unsigned long long)h, (unsigned long long)c.digest);
        CHECK(h == c.digest);
    }
}

AFF_TEST_MAIN()
