// Tests of metrics.h: gIoU, cIoU, P@50, P@50:95 and the empty-both rules.
// Expected values: docs/reference/affordance-r1.md section 7 ("Check" line) and hand arithmetic.
#include "aff/metrics.h"

#include <string>
#include <vector>

#include "check.h"

namespace {

aff::sample_overlap so(uint64_t i, uint64_t u, bool missing = false) {
    aff::sample_overlap s;
    s.intersection = i;
    s.union_ = u;
    s.missing = missing;
    return s;
}

// ref: affordance-r1.md section 7: (I,U) = (50,100), (0,40), (90,100), (0,0).
std::vector<aff::sample_overlap> worked_example() { return {so(50, 100), so(0, 40), so(90, 100), so(0, 0)}; }

}  // namespace

TEST(metrics_thresholds_bit_exact) {
    // np.arange(0.5, 0.96, 0.05) as numpy prints it (repr round-trips, so == on these literals).
    const double expect[10] = {0.5,
                               0.55,
                               0.6000000000000001,
                               0.6500000000000001,
                               0.7000000000000002,
                               0.7500000000000002,
                               0.8000000000000003,
                               0.8500000000000003,
                               0.9000000000000004,
                               0.9500000000000004};
    const auto& t = aff::p50_95_thresholds();
    REQUIRE(t.size() == 10);
    for (size_t i = 0; i < 10; ++i) CHECK_EQ(t[i], expect[i]);
    CHECK(t[2] != 0.6);  // not the naive 0.5 + 2 * 0.05
}

TEST(metrics_worked_example_rule_zero) {
    // IoUs 0.5, 0, 0.9, 0 (empty-both counted as 0).
    // gIoU = 1.4 / 4 = 0.35; cIoU = 140 / 240 = 0.58333; P@50: only 0.9 > 0.5 -> 1/4.
    // P@50:95: 0.9 beats the 8 thresholds 0.5 .. 0.8500000000000003 (not 0.9000000000000004),
    // 0.5 beats none (strict): (8 * 1/4 + 2 * 0) / 10 = 0.2.
    aff::seg_metrics m = aff::seg_metrics_compute(worked_example());
    CHECK_EQ(m.count, int64_t(4));
    CHECK_EQ(m.empty_both, int64_t(1));
    CHECK_EQ(m.missing, int64_t(0));
    CHECK(m.rule == aff::empty_both_rule::zero);
    CHECK_NEAR(m.giou, 0.35, 1e-12);
    CHECK_NEAR(m.ciou, 140.0 / 240.0, 1e-12);
    CHECK_NEAR(m.ciou, 0.5833, 1e-4);
    CHECK_NEAR(m.p50, 0.25, 1e-12);
    CHECK_NEAR(m.p50_95, 0.20, 1e-12);
    CHECK_EQ(m.sum_intersection, uint64_t(140));
    CHECK_EQ(m.sum_union, uint64_t(240));
    // zero is the default rule
    aff::seg_metrics e = aff::seg_metrics_compute(worked_example(), aff::empty_both_rule::zero);
    CHECK_EQ(e.giou, m.giou);
    CHECK_EQ(e.p50_95, m.p50_95);
}

TEST(metrics_worked_example_rule_drop) {
    // The (0,0) sample is excluded: IoUs 0.5, 0, 0.9 over 3 samples.
    // gIoU = 1.4 / 3; cIoU unchanged 140 / 240; P@50 = 1/3; P@50:95 = 8 * (1/3) / 10 = 0.26667.
    aff::seg_metrics m = aff::seg_metrics_compute(worked_example(), aff::empty_both_rule::drop);
    CHECK_EQ(m.count, int64_t(3));
    CHECK_EQ(m.empty_both, int64_t(1));
    CHECK(m.rule == aff::empty_both_rule::drop);
    CHECK_NEAR(m.giou, 1.4 / 3.0, 1e-12);
    CHECK_NEAR(m.ciou, 140.0 / 240.0, 1e-12);
    CHECK_NEAR(m.p50, 1.0 / 3.0, 1e-12);
    CHECK_NEAR(m.p50_95, 0.8 / 3.0, 1e-12);
    CHECK_EQ(m.sum_intersection, uint64_t(140));
    CHECK_EQ(m.sum_union, uint64_t(240));
}

TEST(metrics_worked_example_rule_one) {
    // The (0,0) sample counts as IoU 1: IoUs 0.5, 0, 0.9, 1.
    // gIoU = 2.4 / 4 = 0.6; cIoU 140 / 240 (adds nothing to the sums); P@50 = 2/4 = 0.5;
    // P@50:95: IoU 1 beats all 10, 0.9 beats 8: (10 + 8) / (4 * 10) = 0.45.
    aff::seg_metrics m = aff::seg_metrics_compute(worked_example(), aff::empty_both_rule::one);
    CHECK_EQ(m.count, int64_t(4));
    CHECK_EQ(m.empty_both, int64_t(1));
    CHECK(m.rule == aff::empty_both_rule::one);
    CHECK_NEAR(m.giou, 0.6, 1e-12);
    CHECK_NEAR(m.ciou, 140.0 / 240.0, 1e-12);
    CHECK_NEAR(m.p50, 0.5, 1e-12);
    CHECK_NEAR(m.p50_95, 0.45, 1e-12);
    CHECK_EQ(m.sum_union, uint64_t(240));
}

TEST(metrics_iou_exactly_point_six) {
    // I = 3, U = 5: IoU = 0.6 (the double 0.59999999999999998) does not beat 0.6000000000000001.
    // It beats only 0.5 and 0.55: P@50:95 = 2/10 = 0.2; P@50 = 1.
    const double iou = aff::sample_iou(so(3, 5), aff::empty_both_rule::zero);
    CHECK_EQ(iou, 3.0 / 5.0);
    CHECK(!(iou > aff::p50_95_thresholds()[2]));
    CHECK(iou > aff::p50_95_thresholds()[1]);
    aff::seg_metrics m = aff::seg_metrics_compute({so(3, 5)});
    CHECK_EQ(m.count, int64_t(1));
    CHECK_NEAR(m.giou, 0.6, 1e-15);
    CHECK_NEAR(m.p50, 1.0, 1e-15);
    CHECK_NEAR(m.p50_95, 0.2, 1e-12);
}

TEST(metrics_strict_thresholds) {
    // IoU exactly 0.5 does not pass P@50 (strict >); 1.0 passes all ten.
    aff::seg_metrics half = aff::seg_metrics_compute({so(1, 2)});
    CHECK_EQ(half.p50, 0.0);
    CHECK_EQ(half.p50_95, 0.0);
    aff::seg_metrics full = aff::seg_metrics_compute({so(7, 7)});
    CHECK_NEAR(full.p50, 1.0, 1e-15);
    CHECK_NEAR(full.p50_95, 1.0, 1e-12);
    CHECK_NEAR(full.giou, 1.0, 1e-15);
    // IoU 0.96 beats all ten thresholds (the last is 0.9500000000000004).
    aff::seg_metrics high = aff::seg_metrics_compute({so(96, 100)});
    CHECK_NEAR(high.p50_95, 1.0, 1e-12);
    // IoU 0.95 (19/20 = 0.94999999999999996) beats nine.
    aff::seg_metrics p95 = aff::seg_metrics_compute({so(19, 20)});
    CHECK_NEAR(p95.p50_95, 0.9, 1e-12);
}

TEST(metrics_sample_iou_rules) {
    CHECK_EQ(aff::sample_iou(so(50, 100), aff::empty_both_rule::zero), 0.5);
    CHECK_EQ(aff::sample_iou(so(50, 100), aff::empty_both_rule::one), 0.5);
    CHECK_EQ(aff::sample_iou(so(0, 40), aff::empty_both_rule::one), 0.0);
    CHECK_EQ(aff::sample_iou(so(0, 0), aff::empty_both_rule::zero), 0.0);
    CHECK_EQ(aff::sample_iou(so(0, 0), aff::empty_both_rule::one), 1.0);
    CHECK_EQ(aff::sample_iou(so(0, 0), aff::empty_both_rule::drop), 0.0);
}

TEST(metrics_missing_counted) {
    // A missing prediction comes in as I = 0, U = |gt| with missing = true: it counts as IoU 0.
    // IoUs 0.5, 0 (missing, |gt| = 40), 0 (missing, |gt| = 60): gIoU = 0.5 / 3;
    // cIoU = 50 / (100 + 40 + 60) = 0.25.
    aff::seg_metrics m = aff::seg_metrics_compute({so(50, 100), so(0, 40, true), so(0, 60, true)});
    CHECK_EQ(m.count, int64_t(3));
    CHECK_EQ(m.missing, int64_t(2));
    CHECK_EQ(m.empty_both, int64_t(0));
    CHECK_NEAR(m.giou, 0.5 / 3.0, 1e-12);
    CHECK_NEAR(m.ciou, 0.25, 1e-12);
    CHECK_EQ(m.sum_union, uint64_t(200));
    CHECK_NEAR(m.p50, 0.0, 1e-15);
    // Missing counting does not depend on the empty-both rule.
    aff::seg_metrics d = aff::seg_metrics_compute({so(50, 100), so(0, 40, true), so(0, 60, true)},
                                                  aff::empty_both_rule::drop);
    CHECK_EQ(d.missing, int64_t(2));
    CHECK_EQ(d.count, int64_t(3));
}

TEST(metrics_all_empty_both) {
    // Every sample has U = 0: cIoU is 0 (sum U = 0) under every rule.
    const std::vector<aff::sample_overlap> s = {so(0, 0), so(0, 0)};
    aff::seg_metrics z = aff::seg_metrics_compute(s, aff::empty_both_rule::zero);
    CHECK_EQ(z.count, int64_t(2));
    CHECK_EQ(z.empty_both, int64_t(2));
    CHECK_EQ(z.ciou, 0.0);
    CHECK_EQ(z.giou, 0.0);
    CHECK_EQ(z.p50, 0.0);
    aff::seg_metrics o = aff::seg_metrics_compute(s, aff::empty_both_rule::one);
    CHECK_EQ(o.count, int64_t(2));
    CHECK_EQ(o.ciou, 0.0);
    CHECK_NEAR(o.giou, 1.0, 1e-15);
    CHECK_NEAR(o.p50, 1.0, 1e-15);
    CHECK_NEAR(o.p50_95, 1.0, 1e-12);
    aff::seg_metrics d = aff::seg_metrics_compute(s, aff::empty_both_rule::drop);
    CHECK_EQ(d.count, int64_t(0));
    CHECK_EQ(d.empty_both, int64_t(2));
    CHECK_EQ(d.ciou, 0.0);
}

TEST(metrics_rule_names) {
    CHECK_EQ(std::string(aff::empty_both_name(aff::empty_both_rule::zero)), std::string("zero"));
    CHECK_EQ(std::string(aff::empty_both_name(aff::empty_both_rule::drop)), std::string("drop"));
    CHECK_EQ(std::string(aff::empty_both_name(aff::empty_both_rule::one)), std::string("one"));
    for (auto r : {aff::empty_both_rule::zero, aff::empty_both_rule::drop, aff::empty_both_rule::one}) {
        auto back = aff::empty_both_from_name(aff::empty_both_name(r));
        REQUIRE(back);
        CHECK(back.value() == r);
    }
    for (const char* bad : {"", "Zero", "ONE", "skip", "1", "zero "}) {
        auto r = aff::empty_both_from_name(bad);
        CHECK(!r);
        if (!r) {
            CHECK(r.error().code != aff::errc::ok);
            CHECK(!r.error().message.empty());
        }
    }
}

AFF_TEST_MAIN()

TEST(metrics_missing_with_empty_gt_is_iou_zero_under_every_rule) {
    // Issue 11 bug 4: a sample with an empty GT and NO prediction comes in as (0, 0, missing). It is a
    // missing prediction under every rule: IoU 0, counted, and not an empty-both sample. Before the fix
    // `one` scored it 1 and `drop` dropped it while the summary said "missing 1 (IoU 0)".
    // Samples: (50, 100) and the missing (0, 0): gIoU = (0.5 + 0) / 2 = 0.25 for all three rules.
    const std::vector<aff::sample_overlap> s = {so(50, 100), so(0, 0, true)};
    for (aff::empty_both_rule rule :
         {aff::empty_both_rule::zero, aff::empty_both_rule::drop, aff::empty_both_rule::one}) {
        aff::seg_metrics m = aff::seg_metrics_compute(s, rule);
        CHECK_EQ(m.count, int64_t(2));
        CHECK_EQ(m.missing, int64_t(1));
        CHECK_EQ(m.empty_both, int64_t(0));
        CHECK_NEAR(m.giou, 0.25, 1e-15);
        CHECK_NEAR(m.ciou, 0.5, 1e-15);  // 50 / (100 + 0)
        CHECK_EQ(m.p50, 0.0);            // 0.5 is not > 0.5, and the missing one is 0
        CHECK_EQ(aff::sample_iou(so(0, 0, true), rule), 0.0);
    }
    // A present empty prediction on an empty GT still follows the rule.
    CHECK_EQ(aff::sample_iou(so(0, 0, false), aff::empty_both_rule::one), 1.0);
}
