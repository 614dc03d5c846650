// test_overlay.cpp - the studio's display-size rasteriser (shared/studio/overlay_raster.h) against the
// engine's independent nearest decode (aff::rle_decode_scaled), on the real masks of assets/sample;
// and a 6000 x 4000 sample through the session: overlays at most max_texture_side, TP/FP/FN colours.
#include <fstream>

#include "aff/overlay.h"
#include "check.h"
#include "fixture_host.h"
#include "studio/overlay_raster.h"
#include "studio/session.h"

using namespace aff::studio;
using fixture::json;

namespace {

std::vector<aff::rle> sample_masks() {
    fixture::host h(AFF_SAMPLE_DIR);
    std::vector<aff::rle> out;
    for (const json& s : h.samples)
        for (const json& m : s["gt"]["masks"]) out.push_back(h.mask_entry(m));
    for (const auto& [id, p] : h.predictions)
        for (const json& m : p["masks"]) out.push_back(h.mask_entry(m));
    return out;
}

// A w x h rectangle at (x0, y0) in a W x H image, built from column-major counts by hand.
aff::rle rect(int W, int H, int x0, int y0, int w, int h) {
    std::vector<int64_t> counts;
    int64_t zeros = int64_t(x0) * H + y0;
    for (int c = 0; c < w; ++c) {
        counts.push_back(zeros);
        counts.push_back(h);
        zeros = H - h;
    }
    counts.push_back(int64_t(W - x0 - w) * H + (H - y0 - h));
    return aff::rle_from_counts(counts, H, W).value();
}

}  // namespace

TEST(display_size_keeps_the_aspect_and_never_upscales) {
    CHECK(display_size({6000, 4000}, 4096) == (aff::extent{4096, 2731}));  // 4000 * 4096 / 6000 = 2730.67
    CHECK(display_size({640, 480}, 4096) == (aff::extent{640, 480}));
    CHECK(display_size({480, 640}, 320) == (aff::extent{240, 320}));
    CHECK(display_size({5000, 3}, 1000) == (aff::extent{1000, 1}));
}

TEST(raster_matches_the_engine_nearest_decode_on_the_sample_masks) {
    const auto masks = sample_masks();
    CHECK(masks.size() >= 15);
    for (const aff::rle& r : masks) {
        for (int side : {97, 333, 4096}) {
            const display_grid g = display_grid_make(r.size(), side);
            std::vector<uint8_t> labels(g.pixels(), 0);
            CHECK(raster_rle(g, r, label_gt, labels.data()));
            aff::mask ref(g.tw, g.th);
            CHECK(aff::rle_decode_scaled(r, ref.span()).has_value());
            size_t diff = 0, fg = 0;
            for (size_t i = 0; i < g.pixels(); ++i) {
                diff += (labels[i] == label_gt) != (ref.data()[i] != 0);
                fg += labels[i] != 0;
            }
            CHECK_EQ(diff, size_t(0));
            if (side == 4096 && aff::rle_area(r) > 0) CHECK(fg > 0);
        }
        // The full-size raster of a mask equals its decode.
        const display_grid g = display_grid_make(r.size(), 1 << 20);
        aff::mask full = aff::rle_to_mask(r);
        std::vector<uint8_t> a(g.pixels(), 0), b(g.pixels(), 0);
        raster_rle(g, r, label_pred, a.data());
        raster_mask(g, full.view(), label_pred, b.data());
        CHECK(a == b);
    }
}

TEST(raster_refuses_a_mask_of_another_size) {
    const display_grid g = display_grid_make({10, 10}, 100);
    std::vector<uint8_t> labels(g.pixels(), 0);
    CHECK(!raster_rle(g, aff::rle_empty(10, 11), label_pred, labels.data()));
}

TEST(colorize_in_place_gives_the_engine_colours) {
    // labels in the tail of the RGBA buffer: pred only, gt only, both, none, edit.
    const uint8_t ls[5] = {label_pred, label_gt, label_pred | label_gt, 0, label_edit};
    std::vector<uint8_t> rgba(20, 0);
    std::copy(ls, ls + 5, rgba.begin() + 15);
    overlay_colorize(rgba.data() + 15, 5, {true, true, false}, rgba.data());
    CHECK_EQ(int(rgba[0]), int(aff::overlay_pred_colour.r));
    CHECK_EQ(int(rgba[2]), int(aff::overlay_pred_colour.b));
    CHECK_EQ(int(rgba[4]), int(aff::overlay_gt_colour.r));
    CHECK_EQ(int(rgba[8]), int(aff::overlay_both_colour.r));
    CHECK_EQ(int(rgba[10]), int(aff::overlay_both_colour.b));
    CHECK_EQ(int(rgba[15]), 0);  // alpha 0 where nothing is drawn
    CHECK_EQ(int(rgba[16]), int(colour_edit.r));
    std::vector<uint8_t> d(20, 0);
    std::copy(ls, ls + 5, d.begin() + 15);
    overlay_colorize(d.data() + 15, 5, {false, false, true}, d.data());
    CHECK_EQ(int(d[0]), int(aff::overlay_fp_colour.r));
    CHECK_EQ(int(d[4]), int(aff::overlay_fn_colour.r));
    CHECK_EQ(int(d[8]), int(aff::overlay_tp_colour.r));
}

TEST(a_6000x4000_sample_gets_display_size_overlays_with_the_difference_view) {
    fixture::host h(AFF_SAMPLE_DIR);
    const int W = 6000, H = 4000;
    const aff::rle gt = rect(W, H, 1000, 500, 2000, 1000);    // x 1000..2999, y 500..1499
    const aff::rle pred = rect(W, H, 2000, 1000, 2000, 1000);  // x 2000..3999, y 1000..1999
    json s = h.samples[0];
    s["id"] = "big";
    s["width"] = W;
    s["height"] = H;
    s["gt"] = {{"masks", json::array({json::parse(aff::rle_to_json(gt))})}};
    h.samples.insert(h.samples.begin(), s);
    h.predictions["big"] = {{"id", "big"}, {"masks", json::array({json::parse(aff::rle_to_json(pred))})}};
    session_options o;
    o.max_texture_side = 4096;
    session ss(h, o);
    for (int i = 0; i < 8; ++i) ss.update();
    CHECK_EQ(ss.current(), 0);
    CHECK(ss.overlay_size() == (aff::extent{4096, 2731}));
    CHECK(ss.image_texture().width == 4096 && ss.image_texture().height == 2731);
    ss.overlays().diff = true;
    ss.overlays_changed();
    ss.update();
    const uint64_t tex = ss.overlay_texture();
    CHECK(h.uploads.count(tex) == 1);
    if (!h.uploads.count(tex)) return;
    CHECK(h.upload_sizes[tex] == std::make_pair(4096, 2731));
    const std::vector<uint8_t>& px = h.uploads[tex];
    auto at = [&](double x, double y) {  // the display pixel showing original (x, y)
        const int tx = int(x * 4096 / W), ty = int(y * 2731 / H);
        return px.data() + (size_t(ty) * 4096 + size_t(tx)) * 4;
    };
    CHECK_EQ(int(at(2500, 1200)[0]), int(aff::overlay_tp_colour.r));  // both
    CHECK_EQ(int(at(1500, 700)[0]), int(aff::overlay_fn_colour.r));   // GT only
    CHECK_EQ(int(at(3500, 1800)[0]), int(aff::overlay_fp_colour.r));  // prediction only
    CHECK_EQ(int(at(5000, 3500)[3]), 0);                                // neither
    CHECK_EQ(json::parse(ss.state_json())["current"]["mask_area"].get<int64_t>(), int64_t(2000) * 1000);
}

AFF_TEST_MAIN()
