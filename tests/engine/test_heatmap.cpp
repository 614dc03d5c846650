// Tests of heatmap.h: KLD / SIM / NSS (raw formulas and the r1 / locate protocols) and OpenCV-style
// bilinear resizing. Expected values: docs/reference/affordance-r1.md section 7 formulas,
// evaluated by hand below (e = 1e-12 is negligible at the stated tolerances).
#include "aff/heatmap.h"

#include <cmath>
#include <string>
#include <vector>

#include "check.h"

namespace {

aff::heatmap hm(int w, int h, std::vector<double> v) {
    aff::heatmap m;
    m.width = w;
    m.height = h;
    m.values = std::move(v);
    return m;
}

void check_map(const aff::heatmap& got, int w, int h, const std::vector<double>& expect, double tol) {
    CHECK_EQ(got.width, w);
    CHECK_EQ(got.height, h);
    REQUIRE(got.values.size() == expect.size());
    for (size_t i = 0; i < expect.size(); ++i) CHECK_NEAR(got.values[i], expect[i], tol);
}

}  // namespace

TEST(heatmap_raw_hand_example) {
    // P = [0, 1, 2, 1], G = [0, 0, 1, 3] (2 x 2, row-major).
    // p = P / 4 = [0, .25, .5, .25]; g = G / 4 = [0, 0, .25, .75].
    // KLD = sum g log(g / (p + e) + e): zero-g terms vanish;
    //     = .25 log(.25 / .5) + .75 log(.75 / .25) = -.25 log 2 + .75 log 3
    //     = -0.17328679514 + 0.82395921650 = 0.65067242136.
    // SIM = min(0,0) + min(.25,0) + min(.5,.25) + min(.25,.75) = 0.5.
    // NSS: mean(P) = 1, population std = sqrt((1 + 0 + 1 + 0) / 4) = sqrt(.5);
    //     z = [-1.41421, 0, 1.41421, 0]; min-max G = [0, 0, 1/3, 1] > 0.1 -> F = [0, 0, 1, 1];
    //     NSS = (1.41421 + 0) / 2 = 0.70710678.
    auto r = aff::heat_metrics_raw(hm(2, 2, {0, 1, 2, 1}), hm(2, 2, {0, 0, 1, 3}), 1e-12);
    REQUIRE(r);
    CHECK_NEAR(r->kld, 0.75 * std::log(3.0) - 0.25 * std::log(2.0), 1e-9);
    CHECK_NEAR(r->kld, 0.65067242136, 1e-9);
    CHECK_NEAR(r->sim, 0.5, 1e-9);
    CHECK_NEAR(r->nss, std::sqrt(0.5), 1e-9);
}

TEST(heatmap_raw_scale_invariance_of_pred) {
    // p and g are normalised, so scaling P by 10 changes neither KLD nor SIM; z-scores are scale free.
    auto a = aff::heat_metrics_raw(hm(2, 2, {0, 1, 2, 1}), hm(2, 2, {0, 0, 1, 3}), 1e-12);
    auto b = aff::heat_metrics_raw(hm(2, 2, {0, 10, 20, 10}), hm(2, 2, {0, 0, 1, 3}), 1e-12);
    REQUIRE(a && b);
    CHECK_NEAR(a->kld, b->kld, 1e-9);
    CHECK_NEAR(a->sim, b->sim, 1e-9);
    CHECK_NEAR(a->nss, b->nss, 1e-9);
}

TEST(heatmap_raw_constant_prediction) {
    // P = [2, 2, 2, 2] -> p = .25 each; G = [0, 0, 1, 3] -> g = [0, 0, .25, .75].
    // KLD = .25 log 1 + .75 log 3 = 0.82395921650; SIM = .25 + .25 = 0.5.
    // std(P) = 0: with s = 1e-12, z = 0 / 1e-12 = 0 -> NSS 0; with s = 0, z = 0 / 0 -> NaN.
    auto r = aff::heat_metrics_raw(hm(2, 2, {2, 2, 2, 2}), hm(2, 2, {0, 0, 1, 3}), 1e-12);
    REQUIRE(r);
    CHECK_NEAR(r->kld, 0.75 * std::log(3.0), 1e-9);
    CHECK_NEAR(r->sim, 0.5, 1e-9);
    CHECK_NEAR(r->nss, 0.0, 1e-12);
    auto n = aff::heat_metrics_raw(hm(2, 2, {2, 2, 2, 2}), hm(2, 2, {0, 0, 1, 3}), 0.0);
    REQUIRE(n);
    CHECK(std::isnan(n->nss));
}

TEST(heatmap_raw_identical_maps) {
    const std::vector<double> v = {0, 3, 1, 4, 1, 5, 9, 2, 6, 5, 3, 5, 8, 9, 7};
    auto r = aff::heat_metrics_raw(hm(5, 3, v), hm(5, 3, v), 1e-12);
    REQUIRE(r);
    CHECK_NEAR(r->sim, 1.0, 1e-9);
    CHECK_NEAR(r->kld, 0.0, 1e-9);
    CHECK(r->nss > 0.0);
}

TEST(heatmap_raw_size_mismatch) {
    auto a = aff::heat_metrics_raw(hm(2, 2, {0, 1, 2, 1}), hm(3, 3, std::vector<double>(9, 1.0)), 1e-12);
    REQUIRE(!a);
    CHECK_EQ(a.error().code, aff::errc::size_mismatch);
    // Same number of values, different shape: still a mismatch.
    auto b = aff::heat_metrics_raw(hm(2, 2, {0, 1, 2, 1}), hm(4, 1, {0, 1, 2, 1}), 1e-12);
    REQUIRE(!b);
    CHECK_EQ(b.error().code, aff::errc::size_mismatch);
    auto c = aff::heat_metrics_compute(hm(2, 2, {0, 1, 1, 0}), hm(1, 4, {0, 255, 255, 51}), aff::heat_protocol::r1);
    REQUIRE(!c);
    CHECK_EQ(c.error().code, aff::errc::size_mismatch);
}

TEST(heatmap_r1_protocol_hand_example) {
    // r1: P is the binary mask as is, G in 0..255 as is, s = 1e-12.
    // P = [0, 1, 1, 0] -> p = [0, .5, .5, 0]; G = [0, 255, 255, 51], sum 561 ->
    // g = [0, 5/11, 5/11, 1/11].
    // KLD = 2 * (5/11) log((5/11) / .5) + (1/11) log((1/11) / (0 + 1e-12))
    //     = (10/11) log(10/11) + (1/11) log(1e11 / 1.1)
    //     = -0.08664561800 + 2.29392053119 = 2.20727491319.
    // SIM = min(.5, 5/11) * 2 + min(0, 1/11) = 10/11.
    // NSS: z(P) = [-1, 1, 1, -1] (mean .5, std .5); min-max G = [0, 1, 1, .2] -> F = [0, 1, 1, 1];
    //     NSS = (1 + 1 - 1) / 3 = 1/3.
    auto r = aff::heat_metrics_compute(hm(2, 2, {0, 1, 1, 0}), hm(2, 2, {0, 255, 255, 51}), aff::heat_protocol::r1);
    REQUIRE(r);
    CHECK_NEAR(r->kld, (10.0 / 11.0) * std::log(10.0 / 11.0) + std::log(1e11 / 1.1) / 11.0, 1e-8);
    CHECK_NEAR(r->kld, 2.20727491319, 1e-8);
    CHECK_NEAR(r->sim, 10.0 / 11.0, 1e-9);
    CHECK_NEAR(r->nss, 1.0 / 3.0, 1e-9);
    // r1 is the raw formulas with s = 1e-12 on the unmodified maps.
    auto raw = aff::heat_metrics_raw(hm(2, 2, {0, 1, 1, 0}), hm(2, 2, {0, 255, 255, 51}), 1e-12);
    REQUIRE(raw);
    CHECK_NEAR(r->kld, raw->kld, 1e-12);
    CHECK_NEAR(r->sim, raw->sim, 1e-12);
    CHECK_NEAR(r->nss, raw->nss, 1e-12);
}

TEST(heatmap_locate_constant_prediction_nan_nss) {
    // locate: the prediction is min-max normalised ((P - min) / (max - min + 1e-12)) = 0 everywhere,
    // its std is 0 and s = 0, so the z-score is 0/0: NSS is NaN, as in LOCATE.
    aff::heatmap pred = hm(4, 4, std::vector<double>(16, 0.5));
    aff::heatmap gt = hm(4, 4, {0, 0, 0, 0, 0, 255, 255, 0, 0, 255, 255, 0, 0, 0, 0, 0});
    auto r = aff::heat_metrics_compute(pred, gt, aff::heat_protocol::locate);
    REQUIRE(r);
    CHECK(std::isnan(r->nss));
    // Under r1 (s = 1e-12) the same constant map gives NSS 0, not NaN.
    auto q = aff::heat_metrics_compute(pred, gt, aff::heat_protocol::r1);
    REQUIRE(q);
    CHECK(!std::isnan(q->nss));
    CHECK_NEAR(q->nss, 0.0, 1e-12);
}

TEST(heatmap_locate_at_224) {
    // Maps already 224 x 224 are not changed by the resize. P: left half 0, right half 10 ->
    // min-max gives 0 / ~1; G: the same halves with 0 / 255 -> G / 255 = 0 / 1.
    // p == g up to e, so KLD ~ 0 (about -2.5e-8 from the e in p + e), SIM ~ 1;
    // z(P) = -1 / +1 (mean .5, std .5), F = right half -> NSS = 1.
    std::vector<double> pv(224 * 224), gv(224 * 224);
    for (int y = 0; y < 224; ++y)
        for (int x = 0; x < 224; ++x) {
            pv[size_t(y) * 224 + size_t(x)] = x < 112 ? 0.0 : 10.0;
            gv[size_t(y) * 224 + size_t(x)] = x < 112 ? 0.0 : 255.0;
        }
    auto r = aff::heat_metrics_compute(hm(224, 224, pv), hm(224, 224, gv), aff::heat_protocol::locate);
    REQUIRE(r);
    CHECK_NEAR(r->kld, 0.0, 1e-6);
    CHECK_NEAR(r->sim, 1.0, 1e-6);
    CHECK_NEAR(r->nss, 1.0, 1e-9);
    // r1 on the same maps: unnormalised P gives the same p, so the same KLD and SIM.
    auto q = aff::heat_metrics_compute(hm(224, 224, pv), hm(224, 224, gv), aff::heat_protocol::r1);
    REQUIRE(q);
    CHECK_NEAR(q->sim, 1.0, 1e-6);
    CHECK_NEAR(q->nss, 1.0, 1e-9);
}

TEST(heatmap_locate_resizes_then_normalises) {
    // 8 x 8 inputs whose extremes fill whole half-planes, so the bilinear upscale to 224 keeps the
    // extreme values exactly: locate == raw(minmax(resize(P)), resize(G) / 255, s = 0).
    std::vector<double> pv(64), gv(64);
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x) {
            pv[size_t(y) * 8 + size_t(x)] = x < 4 ? 1.0 : 4.0;
            gv[size_t(y) * 8 + size_t(x)] = y < 5 ? 0.0 : 255.0;
        }
    aff::heatmap p224 = aff::heatmap_resize_bilinear(hm(8, 8, pv), 224, 224);
    aff::heatmap g224 = aff::heatmap_resize_bilinear(hm(8, 8, gv), 224, 224);
    REQUIRE(p224.values.size() == size_t(224 * 224));
    for (double& v : p224.values) v = (v - 1.0) / (3.0 + 1e-12);
    for (double& v : g224.values) v /= 255.0;
    auto expect = aff::heat_metrics_raw(p224, g224, 0.0);
    auto got = aff::heat_metrics_compute(hm(8, 8, pv), hm(8, 8, gv), aff::heat_protocol::locate);
    REQUIRE(expect && got);
    CHECK_NEAR(got->kld, expect->kld, 1e-9);
    CHECK_NEAR(got->sim, expect->sim, 1e-9);
    CHECK_NEAR(got->nss, expect->nss, 1e-9);
    // and the two protocols really differ here (r1 keeps 8 x 8 and the unnormalised P)
    auto r1 = aff::heat_metrics_compute(hm(8, 8, pv), hm(8, 8, gv), aff::heat_protocol::r1);
    REQUIRE(r1);
    CHECK(std::fabs(r1->kld - got->kld) > 1e-6);
}

TEST(heatmap_resize_bilinear_opencv_upscale) {
    // cv2.resize([[0,1],[2,3]], (4,4), interpolation=INTER_LINEAR): src = (dst + 0.5) * 0.5 - 0.5,
    // i.e. -0.25, 0.25, 0.75, 1.25 clamped to [0, 1].
    aff::heatmap r = aff::heatmap_resize_bilinear(hm(2, 2, {0, 1, 2, 3}), 4, 4);
    check_map(r, 4, 4,
              {0, 0.25, 0.75, 1,  //
               0.5, 0.75, 1.25, 1.5,  //
               1.5, 1.75, 2.25, 2.5,  //
               2, 2.25, 2.75, 3},
              1e-12);
    // 3 x 1 -> 6 x 1: src x = -0.25, 0.25, 0.75, 1.25, 1.75, 2.25 (clamped) over [0, 10, 20].
    aff::heatmap s = aff::heatmap_resize_bilinear(hm(3, 1, {0, 10, 20}), 6, 1);
    check_map(s, 6, 1, {0, 2.5, 7.5, 12.5, 17.5, 20}, 1e-12);
}

TEST(heatmap_resize_bilinear_opencv_downscale_and_identity) {
    // 4 x 4 of v = x + 4y -> 2 x 2: src = (d + 0.5) * 2 - 0.5 = 0.5, 2.5 -> the mean of each 2x2 block:
    // (0+1+4+5)/4 = 2.5, (2+3+6+7)/4 = 4.5, (8+9+12+13)/4 = 10.5, (10+11+14+15)/4 = 12.5.
    std::vector<double> v(16);
    for (int i = 0; i < 16; ++i) v[size_t(i)] = i;
    check_map(aff::heatmap_resize_bilinear(hm(4, 4, v), 2, 2), 2, 2, {2.5, 4.5, 10.5, 12.5}, 1e-12);
    check_map(aff::heatmap_resize_bilinear(hm(4, 4, v), 4, 4), 4, 4, v, 0.0);
    // Non-uniform: 2 x 1 -> 2 x 3 (height only): rows are copies.
    check_map(aff::heatmap_resize_bilinear(hm(2, 1, {1, 5}), 2, 3), 2, 3, {1, 5, 1, 5, 1, 5}, 1e-12);
}

TEST(heatmap_from_mask_values) {
    aff::mask m(3, 2);
    m.span().set(0, 0, 255);
    m.span().set(2, 1, 5);
    aff::heatmap h = aff::heatmap_from_mask(m.view());
    check_map(h, 3, 2, {1, 0, 0, 0, 0, 1}, 0.0);
    CHECK_EQ(h.at(2, 1), 1.0);
    CHECK_EQ(h.at(1, 1), 0.0);
}

TEST(heatmap_protocol_names) {
    CHECK_EQ(std::string(aff::heat_protocol_name(aff::heat_protocol::r1)), std::string("r1"));
    CHECK_EQ(std::string(aff::heat_protocol_name(aff::heat_protocol::locate)), std::string("locate"));
    auto a = aff::heat_protocol_from_name("r1");
    REQUIRE(a);
    CHECK(a.value() == aff::heat_protocol::r1);
    auto b = aff::heat_protocol_from_name("locate");
    REQUIRE(b);
    CHECK(b.value() == aff::heat_protocol::locate);
    CHECK(!aff::heat_protocol_from_name("LOCATE"));
    CHECK(!aff::heat_protocol_from_name(""));
    CHECK(!aff::heat_protocol_from_name("agd20k"));
}

AFF_TEST_MAIN()
