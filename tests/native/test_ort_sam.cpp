// test_ort_sam.cpp - the ONNX Runtime SAM / SAM 2 backend (native/backends/ort_sam.h) and the embedding
// cache (native/io/embed_cache.h) on the tiny analytic models of tools/gen_test_models.py.
//
// The decoders are ANALYTIC (see gen_test_models.py): candidate c's logits ramp through 0 exactly on the
// rectangle [x1' - 4o, x2' + 1 + 4o] x [...] of the 1024 frame, o = the candidate's offset in low-res
// pixels (-2, 0, +2, +4), x' = the box corner's frame coordinate. Mapped back to original pixels
// (continuous coordinate x * s, s = the frame scale of the axis: SAM resized_w / W, SAM 2 1024 / W), a
// pixel P is in the mask when its centre P + 0.5 lies inside; the expected tight boxes below are computed
// from that by hand (expected_box), and must also equal the prompted box to within one pixel.
//
// usage: test_ort_sam [filter]    (models from AFF_SAM_MODELS_DIR, scratch files in AFF_TEST_TMP_DIR)
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "aff/image.h"
#include "aff/mask.h"
#include "aff/response.h"
#include "aff/segmenter.h"
#include "backends/ort_sam.h"
#include "check.h"
#include "io/embed_cache.h"
#include "io/files.h"

using aff::box;
using aff::extent;
using aff::sam_contract;
namespace fs = std::filesystem;

namespace {

const std::string kModels = AFF_SAM_MODELS_DIR;
const std::string kTmp = AFF_TEST_TMP_DIR;

std::string model(const char* name) {
    return kModels + "/" + name;
}

std::vector<uint8_t> test_image(int w, int h, int seed = 0) {
    std::vector<uint8_t> px(size_t(w) * size_t(h) * 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            uint8_t* p = &px[(size_t(y) * size_t(w) + size_t(x)) * 3];
            p[0] = uint8_t((x * 7 + seed * 31) & 255);
            p[1] = uint8_t((y * 5 + seed * 17) & 255);
            p[2] = uint8_t(((x + y) * 3 + seed) & 255);
        }
    return px;
}

std::unique_ptr<aff::image_segmenter> make(sam_contract c, const char* enc, const char* dec,
                                           aff::native::ort_sam_options opt = {}) {
    auto r = aff::native::ort_sam_create(c, model(enc), model(dec), opt);
    if (!r) {
        std::printf("  ort_sam_create(%s, %s): %s\n", enc, dec, aff::error_string(r.error()).c_str());
        return nullptr;
    }
    return std::move(*r);
}

// The frame scale per axis, by hand: SAM keeps the aspect ratio (long side 1024, sides rounded half
// up), SAM 2 stretches to 1024 x 1024 (ref: docs/reference/sam-onnx.md).
void frame_scale(sam_contract c, extent e, double& sx, double& sy) {
    if (c == sam_contract::sam2) {
        sx = 1024.0 / e.width;
        sy = 1024.0 / e.height;
        return;
    }
    const double s = 1024.0 / std::max(e.width, e.height);
    sx = double(int(e.width * s + 0.5)) / e.width;
    sy = double(int(e.height * s + 0.5)) / e.height;
}

// The analytic model's tight box for candidate offset `o` (low-res pixels) of prompt box b.
box expected_box(sam_contract c, extent e, const box& b, double o) {
    double sx, sy;
    frame_scale(c, e, sx, sy);
    auto first = [](double lo) { return std::floor(lo - 0.5) + 1; };  // smallest P with P + 0.5 > lo
    auto last = [](double hi) { return std::ceil(hi - 0.5) - 1; };    // largest P with P + 0.5 < hi
    box r;
    r.x1 = first(b.x1 - 4 * o / sx);
    r.y1 = first(b.y1 - 4 * o / sy);
    r.x2 = last(b.x2 + (1 + 4 * o) / sx);
    r.y2 = last(b.y2 + (1 + 4 * o) / sy);
    return r;
}

bool box_near(const box& a, const box& b, double tol) {
    return std::fabs(a.x1 - b.x1) <= tol && std::fabs(a.y1 - b.y1) <= tol && std::fabs(a.x2 - b.x2) <= tol &&
           std::fabs(a.y2 - b.y2) <= tol;
}

std::string box_text(const box& b) {
    char s[96];
    std::snprintf(s, sizeof s, "[%g,%g,%g,%g]", b.x1, b.y1, b.x2, b.y2);
    return s;
}

// An answer item in the 840 model space for an ORIGINAL box (and its centre as the point).
aff::answer_item item_for(const box& original, extent e) {
    aff::answer_item it;
    it.has_bbox = it.bbox_ok = true;
    it.has_point = it.point_ok = true;
    it.bbox = aff::box_original_to_model(original, e);
    it.point = aff::point_original_to_model(
        {std::floor((original.x1 + original.x2) / 2), std::floor((original.y1 + original.y2) / 2)}, e);
    return it;
}

struct pairing {
    sam_contract c;
    const char* enc;
    const char* dec;
    int candidates;
    int best;  // the analytic model's best-scoring candidate
};
const pairing kPairs[] = {
    {sam_contract::sam1, "sam1_encoder.onnx", "sam1_decoder.onnx", 4, 1},
    {sam_contract::sam1, "sam1_encoder.onnx", "sam1_decoder_lowres.onnx", 4, 1},
    {sam_contract::sam1, "sam1_encoder.onnx", "sam1_decoder_single.onnx", 1, 0},
    {sam_contract::sam2, "sam2_encoder.onnx", "sam2_decoder.onnx", 3, 1},
};

// Boxes (original pixels) whose coordinates survive original -> 840 -> original exactly, so that the
// only error left is the segmenter's: 1920 x 1080 -> multiples of 16 in x (1920/840 = 16/7) and of 9
// in y (1080/840 = 9/7); 480 x 640 -> any (both factors map back within half a pixel).
struct image_case {
    extent e;
    std::vector<box> boxes;
};
const image_case kImages[] = {
    {{1920, 1080}, {{320, 180, 1280, 900}, {96, 63, 400, 459}, {1600, 810, 1712, 954}}},
    {{480, 640}, {{100, 150, 379, 500}, {10, 20, 90, 120}, {300, 400, 470, 630}}},
};

}  // namespace

TEST(ort_is_available) {
    CHECK(aff::native::ort_available());
}

TEST(load_all_contracts) {
    for (const pairing& p : kPairs) {
        auto seg = make(p.c, p.enc, p.dec);
        REQUIRE(seg);
        CHECK_EQ(seg->name(), std::string(aff::sam_contract_name(p.c)) + ":" + p.enc);
        CHECK_EQ(aff::native::ort_sam_notes(*seg), std::string());
    }
    // The encoder alone, its contract read from the input name.
    auto e1 = aff::native::ort_sam_encoder_create(model("sam1_encoder.onnx"), std::nullopt, {});
    auto e2 = aff::native::ort_sam_encoder_create(model("sam2_encoder.onnx"), std::nullopt, {});
    REQUIRE(e1 && e2);
    CHECK((*e1)->contract() == sam_contract::sam1);
    CHECK((*e2)->contract() == sam_contract::sam2);
    CHECK_EQ((*e1)->model_hash().size(), size_t(32));
    CHECK((*e1)->model_hash() != (*e2)->model_hash());
}

// The whole round trip: original box -> 840 (box_original_to_model) -> answer item ->
// seg_request_from_item -> 1024 frame -> decoder -> mask of the original size -> tight box.
TEST(round_trip_box) {
    for (const pairing& p : kPairs) {
        auto seg = make(p.c, p.enc, p.dec);
        REQUIRE(seg);
        for (const image_case& ic : kImages) {
            const std::vector<uint8_t> img = test_image(ic.e.width, ic.e.height);
            REQUIRE(seg->set_image(img.data(), ic.e.width, ic.e.height, ""));
            for (const box& b : ic.boxes) {
                bool clipped = true;
                std::optional<aff::seg_request> req =
                    aff::seg_request_from_item(item_for(b, ic.e), aff::coord_space::model840, ic.e, &clipped);
                REQUIRE(req && req->box);
                CHECK(!clipped);
                CHECK_EQ(box_text(*req->box), box_text(b));  // precondition: the 840 round trip is exact
                aff::result<aff::seg_result> r = seg->segment(*req);
                if (!r) std::printf("  %s\n", aff::error_string(r.error()).c_str());
                REQUIRE(r);
                CHECK_EQ(r->m.width(), ic.e.width);
                CHECK_EQ(r->m.height(), ic.e.height);
                CHECK_EQ(int(r->scores.size()), p.candidates);
                CHECK_EQ(r->chosen, p.best);
                CHECK_EQ(r->low_res.size(), size_t(256 * 256));
                box got;
                REQUIRE(aff::mask_bbox(r->m.view(), got));
                const box want = expected_box(p.c, ic.e, b, 0);
                if (!box_near(got, b, 1) || !box_near(got, want, 0))
                    std::printf("  %s %s %dx%d: box %s -> mask %s (analytic %s)\n",
                                aff::sam_contract_name(p.c), p.dec, ic.e.width, ic.e.height,
                                box_text(b).c_str(), box_text(got).c_str(), box_text(want).c_str());
                CHECK(box_near(got, b, 1));     // the contract: within one pixel of the original box
                CHECK(box_near(got, want, 0));  // the analytic model, to the pixel
                // The mask is the box: everything inside the tight box is foreground except at the
                // corners, where the model's min() of the four edge ramps has a kink that bilinear
                // upsampling rounds off (a few pixels per corner, of the size of a low-res pixel).
                double sx, sy;
                frame_scale(p.c, ic.e, sx, sy);
                const double corner = 4 * (4 / sx) * (4 / sy);
                const int64_t missing = int64_t(aff::box_area_inclusive(got)) - aff::mask_area(r->m.view());
                CHECK(missing >= 0 && double(missing) <= corner);
            }
        }
    }
}

// Boxes that do NOT survive the 840 round trip exactly: the mask still matches the request's box
// (original pixels) to within a pixel.
TEST(round_trip_any_box) {
    const extent e{1920, 1080};
    const std::vector<uint8_t> img = test_image(e.width, e.height, 3);
    for (const pairing& p : kPairs) {
        auto seg = make(p.c, p.enc, p.dec);
        REQUIRE(seg);
        REQUIRE(seg->set_image(img.data(), e.width, e.height, ""));
        // Away from the border: within half a low-res pixel of it (about 4 original pixels here) the
        // upsampling clamps to the last low-res sample, and a box edge there snaps to the border, as
        // with the real models.
        for (const box& b : {box{333, 217, 1111, 777}, box{9, 12, 301, 199}, box{1500, 601, 1905, 1065}}) {
            std::optional<aff::seg_request> req =
                aff::seg_request_from_item(item_for(b, e), aff::coord_space::model840, e);
            REQUIRE(req && req->box);
            CHECK(box_near(*req->box, b, 1));
            aff::result<aff::seg_result> r = seg->segment(*req);
            REQUIRE(r);
            box got;
            REQUIRE(aff::mask_bbox(r->m.view(), got));
            CHECK(box_near(got, *req->box, 1));
            CHECK(box_near(got, expected_box(p.c, e, *req->box, 0), 0));
        }
    }
}

// SAM's full-resolution `masks` (postprocess inside the graph) and the engine's sam_low_res_to_mask
// on low_res_masks describe the same mask.
TEST(sam1_full_res_matches_low_res_path) {
    for (const image_case& ic : kImages) {
        auto full = make(sam_contract::sam1, "sam1_encoder.onnx", "sam1_decoder.onnx");
        auto low = make(sam_contract::sam1, "sam1_encoder.onnx", "sam1_decoder_lowres.onnx");
        REQUIRE(full && low);
        const std::vector<uint8_t> img = test_image(ic.e.width, ic.e.height, 5);
        REQUIRE(full->set_image(img.data(), ic.e.width, ic.e.height, ""));
        REQUIRE(low->set_image(img.data(), ic.e.width, ic.e.height, ""));
        aff::seg_request req;
        req.box = ic.boxes[0];
        for (int cand = 0; cand < 4; ++cand) {
            req.candidate = cand;
            auto a = full->segment(req);
            auto b = low->segment(req);
            REQUIRE(a && b);
            int64_t differ = 0;
            for (int64_t i = 0; i < int64_t(ic.e.area()); ++i) differ += a->m.data()[i] != b->m.data()[i];
            CHECK(differ <= 4);  // only logits within rounding of 0 may differ
            CHECK_EQ(a->low_res, b->low_res);
        }
    }
}

TEST(candidates_by_score_and_by_index) {
    const double offsets[2][4] = {{-2, 0, 2, 4}, {-2, 0, 2, 0}};
    for (const pairing& p : kPairs) {
        if (p.candidates == 1) continue;
        const int row = p.c == sam_contract::sam1 ? 0 : 1;
        auto seg = make(p.c, p.enc, p.dec);
        REQUIRE(seg);
        const image_case& ic = kImages[0];
        const std::vector<uint8_t> img = test_image(ic.e.width, ic.e.height);
        REQUIRE(seg->set_image(img.data(), ic.e.width, ic.e.height, ""));
        aff::seg_request req;
        req.box = ic.boxes[0];
        req.points = {{800, 540}};
        req.labels = {1};
        auto best = seg->segment(req);
        REQUIRE(best);
        // Scores: gen_test_models.py BASE_IOU plus 0.001 x the embedding mean (below 0.01 here).
        const double base[2][4] = {{0.50, 0.90, 0.70, 0.30}, {0.50, 0.90, 0.70, 0}};
        for (int c = 0; c < p.candidates; ++c) CHECK_NEAR(best->scores[size_t(c)], base[row][c], 0.01);
        CHECK_EQ(best->chosen, 1);
        int64_t prev_area = -1;
        for (int c = 0; c < p.candidates; ++c) {
            req.candidate = c;
            auto r = seg->segment(req);
            REQUIRE(r);
            CHECK_EQ(r->chosen, c);
            CHECK_EQ(r->scores, best->scores);
            box got;
            REQUIRE(aff::mask_bbox(r->m.view(), got));
            const box want = expected_box(p.c, ic.e, *req.box, offsets[row][c]);
            if (!box_near(got, want, 0))
                std::printf("  %s candidate %d: %s, analytic %s\n", p.dec, c, box_text(got).c_str(),
                            box_text(want).c_str());
            CHECK(box_near(got, want, 0));
            const int64_t area = aff::mask_area(r->m.view());
            CHECK(area > prev_area);  // shrunk < box < grown < grown more
            prev_area = area;
        }
        req.candidate = 99;  // clamped to the last candidate
        auto last = seg->segment(req);
        REQUIRE(last);
        CHECK_EQ(last->chosen, p.candidates - 1);
    }
}

// Refinement: the decoder adds has_mask_input * mask_input to its logits.
TEST(refinement_uses_prev_low_res) {
    for (const pairing& p : kPairs) {
        auto seg = make(p.c, p.enc, p.dec);
        REQUIRE(seg);
        const image_case& ic = kImages[1];  // 480 x 640
        const std::vector<uint8_t> img = test_image(ic.e.width, ic.e.height);
        REQUIRE(seg->set_image(img.data(), ic.e.width, ic.e.height, ""));
        aff::seg_request req;
        req.box = box{100, 150, 379, 500};
        auto first = seg->segment(req);
        REQUIRE(first);
        // Feeding back the kept logits doubles them (clip(L) + L; |L| <= 16, so SAM 2's +-32 clamp
        // does not bite): the same mask.
        std::vector<float> kept = first->low_res;
        req.prev_low_res = kept.data();
        auto again = seg->segment(req);
        REQUIRE(again);
        REQUIRE(again->low_res.size() == kept.size());
        double worst = 0;
        for (size_t i = 0; i < kept.size(); ++i)
            worst = std::max(worst, std::fabs(double(again->low_res[i]) - 2.0 * kept[i]));
        CHECK(worst < 1e-4);
        CHECK_EQ(aff::mask_area(again->m.view()), aff::mask_area(first->m.view()));
        // A crafted mask: +40 on the low-res block rows 16..47, cols 160..184 (above the box, inside
        // SAM's 768 x 1024 resized image) lifts the logits there from -16 to +24: the block joins the mask.
        std::vector<float> extra(256 * 256, 0.0f);
        for (int y = 16; y < 48; ++y)
            for (int x = 160; x < 185; ++x) extra[size_t(y) * 256 + size_t(x)] = 40.0f;
        req.prev_low_res = extra.data();
        auto grown = seg->segment(req);
        REQUIRE(grown);
        double sx, sy;
        frame_scale(p.c, ic.e, sx, sy);
        // Low-res pixel (172, 32), centre (172.5, 32.5) -> frame x4 -> original / s.
        const int cx = int(690 / sx), cy = int(130 / sy);
        CHECK(!first->m.view().at(cx, cy));
        CHECK(grown->m.view().at(cx, cy));
        CHECK(grown->m.view().at(240, 325));  // the box's centre stays in
        CHECK(aff::mask_area(grown->m.view()) > aff::mask_area(first->m.view()));
        CHECK_NEAR(grown->low_res[32 * 256 + 172], 24.0, 1e-4);
        // Without prev_low_res the block is gone again.
        req.prev_low_res = nullptr;
        auto plain = seg->segment(req);
        REQUIRE(plain);
        CHECK_EQ(plain->low_res, first->low_res);
    }
}

TEST(wrong_models_are_refused_with_the_input_named) {
    struct bad {
        sam_contract c;
        const char* enc;
        const char* dec;
        const char* culprit;            // the file the error must name
        std::vector<const char*> says;  // substrings the message must hold
    };
    const bad cases[] = {
        {sam_contract::sam1,
         "sam1_encoder.onnx",
         "sam1_decoder_misnamed.onnx",
         "sam1_decoder_misnamed.onnx",
         {"no input 'point_coords'", "coords [1,num_points,2]", "[1,N,2]"}},
        {sam_contract::sam2,
         "sam2_encoder.onnx",
         "sam2_decoder_misnamed.onnx",
         "sam2_decoder_misnamed.onnx",
         {"no input 'high_res_feats_0'", "high_res_feats0 [1,32,256,256]"}},
        {sam_contract::sam1,
         "sam1_encoder.onnx",
         "sam1_decoder_badshape.onnx",
         "sam1_decoder_badshape.onnx",
         {"input 'image_embeddings' has shape [1,256,32,32]", "expects [1,256,64,64]"}},
        {sam_contract::sam2,
         "sam2_encoder.onnx",
         "sam2_decoder_badshape.onnx",
         "sam2_decoder_badshape.onnx",
         {"input 'mask_input' has shape [num_labels,1,128,128]", "expects [B,1,256,256]"}},
        // Pairs mixed up: a SAM 2 decoder under the SAM contract, the encoder given as the decoder, a
        // SAM encoder under the SAM 2 contract.
        {sam_contract::sam1,
         "sam1_encoder.onnx",
         "sam2_decoder.onnx",
         "sam2_decoder.onnx",
         {"no input 'image_embeddings'"}},
        {sam_contract::sam2,
         "sam2_encoder.onnx",
         "sam2_encoder.onnx",
         "sam2_encoder.onnx",
         {"no input 'image_embed'"}},
        {sam_contract::sam2,
         "sam1_encoder.onnx",
         "sam2_decoder.onnx",
         "sam1_encoder.onnx",
         {"no input 'image'", "input_image [h,w,3]"}},
    };
    for (const bad& b : cases) {
        auto r = aff::native::ort_sam_create(b.c, model(b.enc), model(b.dec), {});
        REQUIRE(!r);
        const std::string msg = r.error().message;
        CHECK(r.error().code == aff::errc::unsupported);
        CHECK_EQ(r.error().file, model(b.culprit));
        bool all = true;
        for (const char* s : b.says) all = all && msg.find(s) != std::string::npos;
        if (!all) std::printf("  message: %s\n", msg.c_str());
        CHECK(all);
    }
    auto missing = aff::native::ort_sam_create(sam_contract::sam2, model("no_such_encoder.onnx"),
                                               model("sam2_decoder.onnx"), {});
    REQUIRE(!missing);
    CHECK(missing.error().code == aff::errc::io_error);
    CHECK(missing.error().file.find("no_such_encoder.onnx") != std::string::npos);
    // Not an ONNX file at all.
    fs::create_directories(kTmp);
    const std::string junk = kTmp + "/junk.onnx";
    REQUIRE(aff::native::file_write_atomic(junk, "this is not a protobuf"));
    auto garbage = aff::native::ort_sam_create(sam_contract::sam2, junk, model("sam2_decoder.onnx"), {});
    REQUIRE(!garbage);
    CHECK(garbage.error().file == junk);
    CHECK(garbage.error().message.find("ONNX Runtime cannot load") != std::string::npos);
}

TEST(bad_images_are_errors) {
    aff::native::ort_sam_options opt;
    opt.max_pixels = 1000;
    auto seg = make(sam_contract::sam2, "sam2_encoder.onnx", "sam2_decoder.onnx", opt);
    REQUIRE(seg);
    aff::seg_request req;
    req.box = box{1, 1, 10, 10};
    auto before = seg->segment(req);
    CHECK(!before);  // no image yet
    const std::vector<uint8_t> small = test_image(40, 25), big = test_image(40, 26);
    CHECK(seg->set_image(small.data(), 40, 25, ""));  // exactly 1000 pixels
    CHECK(seg->segment(req).has_value());
    aff::status s = seg->set_image(big.data(), 40, 26, "big.png");
    REQUIRE(!s);
    CHECK(s.error().code == aff::errc::invalid_argument);
    CHECK(s.error().message.find("1040 pixels, above the limit of 1000") != std::string::npos);
    CHECK(!seg->segment(req));  // the failed image is not segmented with the old embedding
    CHECK(!seg->set_image(nullptr, 0, 0, ""));
    // An undecodable file never reaches the segmenter: the decoder the callers use reports it.
    const char junk[] = "not an image";
    CHECK(!aff::image_decode_rgb(reinterpret_cast<const uint8_t*>(junk), sizeof junk));
    // Prompts the engine refuses come back as errors too.
    CHECK(seg->set_image(small.data(), 40, 25, ""));
    aff::seg_request none;
    CHECK(!seg->segment(none));
    aff::seg_request odd;
    odd.points = {{3, 3}};
    odd.labels = {2};
    CHECK(!seg->segment(odd));
}

// ---- the embedding cache --------------------------------------------------------------------------

TEST(xxh64_reference_vectors) {
    // ref: the XXH64 specification's published values (seed 0).
    CHECK_EQ(aff::native::xxh64("", 0), 0xEF46DB3751D8E999ULL);
    CHECK_EQ(aff::native::xxh64("a", 1), 0xD24EC4F1A98C6E5BULL);
    CHECK_EQ(aff::native::xxh64("abc", 3), 0x44BC2CF5AD770999ULL);
    // Streaming in odd pieces gives the one-shot value.
    std::string text;
    for (int i = 0; i < 1000; ++i) text += char('a' + i % 26);
    aff::native::xxh64_stream s(7);
    for (size_t at = 0, step = 1; at < text.size(); at += step, step = step % 37 + 3)
        s.update(text.data() + at, std::min(step, text.size() - at));
    CHECK_EQ(s.digest(), aff::native::xxh64(text.data(), text.size(), 7));
    CHECK(aff::native::xxh64(text.data(), text.size(), 7) != aff::native::xxh64(text.data(), text.size(), 8));
}

TEST(embed_file_round_trip_and_corruption) {
    aff::native::sam_embedding e;
    e.contract = sam_contract::sam2;
    e.image = {33, 21};
    e.model_hash = std::string(32, 'a');
    e.image_hash = std::string(32, 'b');
    e.tensors.push_back({"x", {1, 2, 3}, {1, 2, 3, 4, 5, 6}});
    e.tensors.push_back({"y", {2}, {-1.5f, 7.25f}});
    const std::string bytes = aff::native::embed_serialize(e);
    auto back = aff::native::embed_parse(bytes);
    REQUIRE(back);
    CHECK(back->contract == sam_contract::sam2);
    CHECK(back->image == e.image);
    CHECK_EQ(back->model_hash, e.model_hash);
    CHECK_EQ(back->tensors.size(), size_t(2));
    CHECK_EQ(back->tensors[0].shape, e.tensors[0].shape);
    CHECK_EQ(back->tensors[1].data, e.tensors[1].data);
    // Header layout (docs/formats.md): magic, version 1, contract 2, width 33 (little-endian).
    CHECK_EQ(bytes.substr(0, 6), std::string("AFFEMB"));
    CHECK_EQ(int(bytes[8]), 1);
    CHECK_EQ(int(bytes[12]), 2);
    CHECK_EQ(int(bytes[16]), 33);
    // Every truncation and every single flipped bit of the payload is caught.
    for (size_t n = 0; n < bytes.size(); ++n)
        CHECK(!aff::native::embed_parse(std::string_view(bytes.data(), n)));
    for (size_t i = bytes.size() - 32; i < bytes.size(); ++i) {
        std::string b = bytes;
        b[i] = char(b[i] ^ 0x10);
        auto r = aff::native::embed_parse(b);
        CHECK(!r);
        if (!r) CHECK(r.error().code == aff::errc::parse_error);
    }
    std::string newer = bytes;
    newer[8] = 2;
    auto nv = aff::native::embed_parse(newer);
    REQUIRE(!nv);
    CHECK(nv.error().code == aff::errc::unsupported);
}

TEST(segmenter_embedding_cache) {
    const std::string cache = kTmp + "/seg_cache";
    fs::remove_all(cache);
    aff::native::ort_sam_options opt;
    opt.cache_dir = cache;
    const extent e{640, 480};
    const std::vector<uint8_t> img = test_image(e.width, e.height, 9);
    aff::seg_request req;
    req.box = box{50, 60, 400, 300};
    auto model_hash = aff::native::embed_model_hash(model("sam2_encoder.onnx"));
    REQUIRE(model_hash);
    const std::string file = aff::native::embed_cache_file(
        cache + "/" + *model_hash, aff::native::embed_image_hash(img.data(), e.width, e.height));
    // The model hash is the hash of the file's bytes.
    auto model_bytes = aff::native::file_read(model("sam2_encoder.onnx"));
    REQUIRE(model_bytes);
    CHECK_EQ(*model_hash, aff::native::hash128_hex(model_bytes->data(), model_bytes->size()));

    auto plain = make(sam_contract::sam2, "sam2_encoder.onnx", "sam2_decoder.onnx");
    REQUIRE(plain);
    REQUIRE(plain->set_image(img.data(), e.width, e.height, ""));
    auto want = plain->segment(req);
    REQUIRE(want);

    {
        auto seg = make(sam_contract::sam2, "sam2_encoder.onnx", "sam2_decoder.onnx", opt);
        REQUIRE(seg);
        REQUIRE(seg->set_image(img.data(), e.width, e.height, ""));  // key "": no caching
        CHECK(!aff::native::file_exists(file));
        REQUIRE(seg->set_image(img.data(), e.width, e.height, "images/a.png"));
        CHECK(aff::native::file_exists(file));
        auto r = seg->segment(req);
        REQUIRE(r);
        CHECK_EQ(r->scores, want->scores);
    }
    auto stored = aff::native::embed_read(file);
    REQUIRE(stored);
    CHECK_EQ(stored->tensors.size(), size_t(3));
    CHECK_EQ(stored->tensors[2].name, std::string("image_embed"));
    CHECK(stored->image == e);

    // A hit: replace the stored embedding with a different (valid) one and see the decoder use it
    // (the scores carry 0.001 x the embedding mean).
    {
        aff::native::sam_embedding doctored = *stored;
        for (auto& t : doctored.tensors)
            for (float& v : t.data) v += 5.0f;
        REQUIRE(aff::native::embed_write(file, doctored));
        auto seg = make(sam_contract::sam2, "sam2_encoder.onnx", "sam2_decoder.onnx", opt);
        REQUIRE(seg);
        REQUIRE(seg->set_image(img.data(), e.width, e.height, "images/a.png"));
        auto r = seg->segment(req);
        REQUIRE(r);
        CHECK_NEAR(r->scores[1] - want->scores[1], 0.005, 1e-5);
        CHECK_EQ(aff::native::ort_sam_notes(*seg), std::string());
    }
    // A corrupt file is detected, recomputed and rewritten.
    {
        auto bytes = aff::native::file_read(file);
        REQUIRE(bytes);
        std::string b = *bytes;
        b[b.size() - 100] = char(b[b.size() - 100] ^ 0x55);
        REQUIRE(aff::native::file_write_atomic(file, b));
        auto seg = make(sam_contract::sam2, "sam2_encoder.onnx", "sam2_decoder.onnx", opt);
        REQUIRE(seg);
        REQUIRE(seg->set_image(img.data(), e.width, e.height, "images/a.png"));
        auto r = seg->segment(req);
        REQUIRE(r);
        CHECK_EQ(r->scores, want->scores);
        CHECK(aff::native::ort_sam_notes(*seg).find("unusable") != std::string::npos);
        auto fixed = aff::native::embed_read(file);
        REQUIRE(fixed);
        CHECK_EQ(fixed->tensors[2].data, stored->tensors[2].data);
    }
    // A SAM encoder never reads the SAM 2 entries (another model hash, another folder).
    {
        aff::native::ort_sam_options o1 = opt;
        auto seg = make(sam_contract::sam1, "sam1_encoder.onnx", "sam1_decoder.onnx", o1);
        REQUIRE(seg);
        REQUIRE(seg->set_image(img.data(), e.width, e.height, "images/a.png"));
        size_t folders = 0;
        for (const auto& d : fs::directory_iterator(cache)) folders += d.is_directory();
        CHECK_EQ(folders, size_t(2));
    }
}

TEST(cuda_request_without_provider_is_a_note) {
    aff::native::ort_sam_options opt;
    opt.cuda = true;
    auto seg = make(sam_contract::sam2, "sam2_encoder.onnx", "sam2_decoder.onnx", opt);
    REQUIRE(seg);
    const std::string notes = aff::native::ort_sam_notes(*seg);
    // The npm builds are CPU-only: com.github.asus4.onnxruntime lists no CUDA provider; onnxruntime-node
    // lists one but lacks its library, so appending it fails. Either way: one note, on one line, and
    // the CPU runs. (A working CUDA build gives no note.)
    if (!notes.empty()) {
        CHECK(notes.find("no CUDA provider") != std::string::npos ||
              notes.find("could not be enabled") != std::string::npos);
        CHECK_EQ(notes.find('\n'), notes.size() - 1);
    }
    const std::vector<uint8_t> img = test_image(64, 48);
    REQUIRE(seg->set_image(img.data(), 64, 48, ""));
    aff::seg_request req;
    req.box = box{10, 10, 40, 30};
    CHECK(seg->segment(req).has_value());
}

TEST(threads_option) {
    aff::native::ort_sam_options opt;
    opt.threads = 1;
    auto seg = make(sam_contract::sam1, "sam1_encoder.onnx", "sam1_decoder.onnx", opt);
    REQUIRE(seg);
    const std::vector<uint8_t> img = test_image(300, 200);
    REQUIRE(seg->set_image(img.data(), 300, 200, ""));
    aff::seg_request req;
    req.box = box{30, 40, 200, 150};
    auto r = seg->segment(req);
    REQUIRE(r);
    box got;
    REQUIRE(aff::mask_bbox(r->m.view(), got));
    CHECK(box_near(got, *req.box, 1));
}

AFF_TEST_MAIN()
