// Tests of grpo.h: group advantages, the clipped policy loss and its two aggregations, low_var_kl,
// entropy from logits, and the analytic gradient against central finite differences.
// Expected values: hand arithmetic (written out next to each case) on the formulas of
// docs/reference/affordance-r1.md section 5 and EasyR1 0.2.0.dev verl/trainer/core_algos.py.
#include "aff/grpo.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "check.h"

namespace {

const double kEps = 1e-6;
const double kTol = 1e-12;

// splitmix64 with doubles built from the raw bits: the same sequence natively and under node as wasm
// (no <random> distributions, whose outputs differ between standard libraries).
struct splitmix {
    uint64_t s;
    explicit splitmix(uint64_t seed) : s(seed) {}
    uint64_t next() {
        uint64_t z = (s += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return z ^ (z >> 31);
    }
    double uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }  // [0, 1), 53 bits
    double range(double lo, double hi) { return lo + (hi - lo) * uniform(); }
    int pick(int n) { return int(next() % uint64_t(n)); }
};

// A hand-built batch: rows are sequences, logp = old + log(ratio), ref = logp + d (so kl = d).
struct batch_data {
    int batch = 0, tokens = 0;
    std::vector<double> logp, old_logp, ref_logp, entropy, mask, adv;
};

void push_token(batch_data& bd, double old, double ratio, double d, double ent, double m) {
    const double lp = old + std::log(ratio);
    bd.old_logp.push_back(old);
    bd.logp.push_back(lp);
    bd.ref_logp.push_back(lp + d);
    bd.entropy.push_back(ent);
    bd.mask.push_back(m);
}

// Two sequences of three tokens, old_logp = -0.3 everywhere.
//  seq 0: A = +1, ratios (1.1, 1.5, 0.5), mask (1, 1, 1), kl d = (0, ln 2, -1), entropy (1, 2, 3)
//  seq 1: A = -2, ratios (0.5, 1.5, 100), mask (1, 1, 0), kl d = (3, 0.5, 7), entropy (4, 5, 99)
// Per valid token, clip 0.2 both sides (bounds 0.8 and 1.2); loss = max(-A r, -A clip(r)):
//  s0t0: r 1.1 inside:      -1.1 vs -1.1 -> -1.1, not clipped
//  s0t1: r 1.5 > 1.2, A>0:  -1.5 vs -1.2 -> -1.2, CLIPPED (upper side)
//  s0t2: r 0.5 < 0.8, A>0:  -0.5 vs -0.8 -> -0.5, not clipped
//  s1t0: r 0.5 < 0.8, A<0:   1.0 vs  1.6 ->  1.6, CLIPPED (lower side)
//  s1t1: r 1.5 > 1.2, A<0:   3.0 vs  2.4 ->  3.0, not clipped
//  s1t2: masked; r = 100 would add max(200, 2.4) = 200 if it leaked in.
// k3 = exp(d) - d - 1: s0: 0, 1 - ln 2 = 0.30685281944005, e^-1 = 0.36787944117144;
//                      s1: e^3 - 4 = 16.0855... -> clamped 10, e^0.5 - 1.5 = 0.14872127070013.
batch_data hand_batch() {
    batch_data bd;
    bd.batch = 2;
    bd.tokens = 3;
    push_token(bd, -0.3, 1.1, 0.0, 1, 1);
    push_token(bd, -0.3, 1.5, std::log(2.0), 2, 1);
    push_token(bd, -0.3, 0.5, -1.0, 3, 1);
    push_token(bd, -0.3, 0.5, 3.0, 4, 1);
    push_token(bd, -0.3, 1.5, 0.5, 5, 1);
    push_token(bd, -0.3, 100.0, 7.0, 99, 0);
    bd.adv = {1.0, -2.0};
    return bd;
}

aff::ppo_terms run(const batch_data& bd, const aff::ppo_config& cfg, double* grad = nullptr) {
    return aff::ppo_loss(bd.logp.data(), bd.old_logp.data(), bd.ref_logp.data(), bd.entropy.data(), bd.adv.data(),
                         bd.mask.data(), bd.batch, bd.tokens, cfg, grad);
}

const double k_ln2 = std::log(2.0);
const double k3_s0t1 = 1.0 - k_ln2;                // d = ln 2
const double k3_s0t2 = std::exp(-1.0);             // d = -1: e^-1 + 1 - 1
const double k3_s1t1 = std::exp(0.5) - 1.5;        // d = 0.5
const double k3_s1t0 = 10.0;                       // d = 3: e^3 - 4 = 16.0855 > 10, clamped

}  // namespace

// ---------------------------------------------------------------------------------------------
// Advantages

TEST(grpo_advantages_one_group_of_four) {
    // rewards (1, 2, 3, 4): mean 2.5, deviations (-1.5, -0.5, 0.5, 1.5), sum of squares 5,
    // unbiased variance 5/3, std sqrt(5/3) = 1.2909944487358056;
    // A = dev / (1.2909944487358056 + 1e-6) = (-1.16189410386292, -0.38729803462097, +..., +...).
    auto r = aff::grpo_advantages({1, 2, 3, 4}, 4);
    REQUIRE(r.has_value());
    REQUIRE(r->size() == 4);
    const double sd = std::sqrt(5.0 / 3.0);
    CHECK_NEAR((*r)[0], -1.5 / (sd + kEps), kTol);
    CHECK_NEAR((*r)[1], -0.5 / (sd + kEps), kTol);
    CHECK_NEAR((*r)[2], 0.5 / (sd + kEps), kTol);
    CHECK_NEAR((*r)[3], 1.5 / (sd + kEps), kTol);
    CHECK_NEAR((*r)[0], -1.1618941038629222, 1e-12);
    CHECK_NEAR((*r)[1], -0.3872980346209741, 1e-12);
    // Not the biased std sqrt(5/4) = 1.118: that would give -1.3416 for the first.
    CHECK(std::fabs((*r)[0] + 1.5 / std::sqrt(1.25)) > 0.1);
}

TEST(grpo_advantages_consecutive_groups) {
    // groups of 2: (0, 1), (5, 5), (2, 8)
    //  (0, 1): mean 0.5, dev -/+0.5, std sqrt(0.5 / 1) = 0.70710678; A = -/+0.5 / (0.70710678 + 1e-6)
    //          = -/+0.70710578118796
    //  (5, 5): dev 0, std 0 -> A = 0 / 1e-6 = 0
    //  (2, 8): mean 5, dev -/+3, std sqrt(18 / 1) = 4.24264069; A = -/+3 / (4.24264069 + 1e-6)
    //          = -/+0.70710661451992
    auto r = aff::grpo_advantages({0, 1, 5, 5, 2, 8}, 2);
    REQUIRE(r.has_value());
    REQUIRE(r->size() == 6);
    CHECK_NEAR((*r)[0], -0.5 / (std::sqrt(0.5) + kEps), kTol);
    CHECK_NEAR((*r)[1], 0.5 / (std::sqrt(0.5) + kEps), kTol);
    CHECK_NEAR((*r)[0], -0.7071057811879616, 1e-12);
    CHECK_EQ((*r)[2], 0.0);
    CHECK_EQ((*r)[3], 0.0);
    CHECK_NEAR((*r)[4], -3.0 / (std::sqrt(18.0) + kEps), kTol);
    CHECK_NEAR((*r)[5], 3.0 / (std::sqrt(18.0) + kEps), kTol);
    CHECK_NEAR((*r)[5], 0.7071066145199202, 1e-12);
}

TEST(grpo_advantages_custom_eps) {
    // (1, 3) with eps 0.5: mean 2, std sqrt(2) = 1.41421356; A = -/+1 / (1.41421356 + 0.5)
    auto r = aff::grpo_advantages({1, 3}, 2, 0.5);
    REQUIRE(r.has_value());
    CHECK_NEAR((*r)[0], -1.0 / (std::sqrt(2.0) + 0.5), kTol);
    CHECK_NEAR((*r)[1], 1.0 / (std::sqrt(2.0) + 0.5), kTol);
}

TEST(grpo_advantages_group_of_one) {
    // EasyR1: a group with one score gets mean 0 and std 1, so A = (r - 0) / (1 + 1e-6).
    auto r = aff::grpo_advantages({3, -2, 0, 7.5}, 1);
    REQUIRE(r.has_value());
    REQUIRE(r->size() == 4);
    CHECK_NEAR((*r)[0], 3.0 / (1.0 + kEps), kTol);
    CHECK_NEAR((*r)[1], -2.0 / (1.0 + kEps), kTol);
    CHECK_EQ((*r)[2], 0.0);
    CHECK_NEAR((*r)[3], 7.4999925000075, 1e-12);  // 7.5 / 1.000001
    // Not normalised to zero as a one-element mean/std would do.
    CHECK((*r)[0] > 2.9);
}

TEST(grpo_advantages_bad_group_size) {
    auto r5 = aff::grpo_advantages({1, 2, 3, 4, 5}, 2);  // 5 is not a multiple of 2
    REQUIRE(!r5.has_value());
    CHECK(r5.error().code == aff::errc::invalid_argument);
    CHECK(r5.error().message.find("5 rewards") != std::string::npos);
    CHECK(r5.error().message.find("multiple") != std::string::npos);
    auto r7 = aff::grpo_advantages({1, 2, 3, 4, 5, 6, 7}, 8);  // fewer than one group
    REQUIRE(!r7.has_value());
    CHECK(r7.error().code == aff::errc::invalid_argument);
    auto z = aff::grpo_advantages({1, 2}, 0);
    REQUIRE(!z.has_value());
    CHECK(z.error().code == aff::errc::invalid_argument);
    CHECK_EQ(z.error().field, std::string("group_size"));
    auto neg = aff::grpo_advantages({1, 2}, -2);
    REQUIRE(!neg.has_value());
    CHECK(neg.error().code == aff::errc::invalid_argument);
    // Empty rewards are a multiple of any group size.
    auto e = aff::grpo_advantages({}, 8);
    REQUIRE(e.has_value());
    CHECK(e->empty());
}

TEST(grpo_advantages_all_equal_is_zero) {
    // std 0: (r - mean) / (0 + 1e-6) with r == mean must be exactly 0, also for values like 0.1 whose
    // plain sum / n is not exactly 0.1 (0.1 * 3 = 0.30000000000000004).
    auto r = aff::grpo_advantages({0.1, 0.1, 0.1, 0.7, 0.7, 0.7, 10, 10, 10}, 3);
    REQUIRE(r.has_value());
    for (double a : *r) CHECK_EQ(a, 0.0);
    auto k = aff::grpo_advantages_by_key({0.3, 0.3, 0.3, 0.3}, {"p", "p", "p", "p"});
    REQUIRE(k.size() == 4);
    for (double a : k) CHECK_EQ(a, 0.0);
}

TEST(grpo_advantages_by_key_non_contiguous) {
    // keys  a   b   a   c   b   a
    // r     1  10   3   7  20   5
    //  a = (1, 3, 5): mean 3, dev (-2, 0, 2), var (4 + 0 + 4) / 2 = 4, std 2; A = (-2, 0, 2) / 2.000001
    //  b = (10, 20): mean 15, dev -/+5, std sqrt(50) = 7.0710678; A = -/+5 / 7.0710688 = -/+0.70710668
    //  c = (7): group of one, A = 7 / 1.000001 = 6.999993
    const std::vector<std::string> keys = {"a", "b", "a", "c", "b", "a"};
    auto r = aff::grpo_advantages_by_key({1, 10, 3, 7, 20, 5}, keys);
    REQUIRE(r.size() == 6);
    CHECK_NEAR(r[0], -2.0 / (2.0 + kEps), kTol);
    CHECK_EQ(r[2], 0.0);
    CHECK_NEAR(r[5], 2.0 / (2.0 + kEps), kTol);
    CHECK_NEAR(r[1], -5.0 / (std::sqrt(50.0) + kEps), kTol);
    CHECK_NEAR(r[4], 5.0 / (std::sqrt(50.0) + kEps), kTol);
    CHECK_NEAR(r[4], 0.7071066811865616, 1e-12);
    CHECK_NEAR(r[3], 7.0 / (1.0 + kEps), kTol);
    CHECK_NEAR(r[3], 6.9999930000070005, 1e-12);
    // Empty input.
    CHECK(aff::grpo_advantages_by_key({}, {}).empty());
}

// ---------------------------------------------------------------------------------------------
// Masked mean

TEST(grpo_masked_mean_values_and_empty) {
    // (1 + 3 + 4) / 3 = 8/3; the NaN sits under a 0 and is skipped.
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double x[4] = {1, nan, 3, 4};
    const double m[4] = {1, 0, 1, 1};
    CHECK_NEAR(aff::grpo_masked_mean(x, m, 4), 8.0 / 3.0, kTol);
    // Weights: (2 * 1 + 1 * 4) / 3 = 2.
    const double w[4] = {2, 0, 0, 1};
    CHECK_NEAR(aff::grpo_masked_mean(x, w, 4), 2.0, kTol);
    // Empty mask: defined as 0 (torch would give 0/0 = NaN).
    const double z[4] = {0, 0, 0, 0};
    CHECK_EQ(aff::grpo_masked_mean(x, z, 4), 0.0);
    CHECK_EQ(aff::grpo_masked_mean(nullptr, nullptr, 0), 0.0);
}

// ---------------------------------------------------------------------------------------------
// Policy loss

TEST(ppo_loss_token_mean_by_hand) {
    const batch_data bd = hand_batch();
    aff::ppo_config cfg;  // clip 0.2/0.2, entropy 1e-3, kl 5e-3, clamp 10, token-mean
    std::vector<double> grad(6, 123.0);
    const aff::ppo_terms t = run(bd, cfg, grad.data());
    // pg = (-1.1 - 1.2 - 0.5 + 1.6 + 3.0) / 5 = 1.8 / 5 = 0.36
    CHECK_NEAR(t.pg_loss, 0.36, kTol);
    // clipped tokens s0t1 and s1t0 of 5 valid
    CHECK_NEAR(t.clip_frac, 0.4, kTol);
    // entropy (1 + 2 + 3 + 4 + 5) / 5 = 3 (the 99 is masked)
    CHECK_NEAR(t.entropy, 3.0, kTol);
    // kl (0 + 0.30685 + 0.36788 + 10 + 0.14872) / 5 = 2.164690706262325
    CHECK_NEAR(t.kl, (0 + k3_s0t1 + k3_s0t2 + k3_s1t0 + k3_s1t1) / 5, kTol);
    CHECK_NEAR(t.kl, 2.164690706262325, 1e-12);
    // total = 0.36 - 1e-3 * 3 + 5e-3 * 2.164690706262325 = 0.36782345353131163
    CHECK_NEAR(t.total, 0.36782345353131163, 1e-12);
    // d total / d logp, weight 1/5 per valid token:
    //  unclipped: -A r; clipped: 0; kl inside the clamp: kl_coef * (1 - exp(d)); clamped: 0.
    CHECK_NEAR(grad[0], (-1.0 * 1.1 + 5e-3 * (1 - 1)) / 5, kTol);                  // -0.22
    CHECK_NEAR(grad[1], (0.0 + 5e-3 * (1 - 2)) / 5, kTol);                         // -0.001
    CHECK_NEAR(grad[2], (-1.0 * 0.5 + 5e-3 * (1 - std::exp(-1.0))) / 5, kTol);     // -0.0993679
    CHECK_EQ(grad[3], 0.0);                                                        // clipped, clamped
    CHECK_NEAR(grad[4], (2.0 * 1.5 + 5e-3 * (1 - std::exp(0.5))) / 5, kTol);       // 0.5993513
    CHECK_EQ(grad[5], 0.0);                                                        // masked
}

TEST(ppo_loss_seq_mean_token_mean_by_hand) {
    const batch_data bd = hand_batch();
    aff::ppo_config cfg;
    cfg.agg = aff::loss_agg::seq_mean_token_mean;
    std::vector<double> grad(6, 123.0);
    const aff::ppo_terms t = run(bd, cfg, grad.data());
    // seq 0 mean (-1.1 - 1.2 - 0.5) / 3 = -0.93333; seq 1 mean (1.6 + 3.0) / 2 = 2.3;
    // pg = (-2.8/3 + 2.3) / 2 = 4.1 / 6 = 0.683333
    CHECK_NEAR(t.pg_loss, 4.1 / 6.0, kTol);
    // clip_frac stays token-level: 2 of 5
    CHECK_NEAR(t.clip_frac, 0.4, kTol);
    // entropy (6/3 + 9/2) / 2 = 3.25
    CHECK_NEAR(t.entropy, 3.25, kTol);
    // kl ((0 + 0.30685 + 0.36788) / 3 + (10 + 0.14872) / 2) / 2 = 2.649635694443615
    CHECK_NEAR(t.kl, ((0 + k3_s0t1 + k3_s0t2) / 3 + (k3_s1t0 + k3_s1t1) / 2) / 2, kTol);
    CHECK_NEAR(t.kl, 2.649635694443615, 1e-12);
    CHECK_NEAR(t.total, 4.1 / 6.0 - 1e-3 * 3.25 + 5e-3 * 2.649635694443615, 1e-12);
    // weights: seq 0 token 1/(3 * 2) = 1/6, seq 1 token 1/(2 * 2) = 1/4
    CHECK_NEAR(grad[0], -1.1 / 6, kTol);
    CHECK_NEAR(grad[1], 5e-3 * (1 - 2) / 6, kTol);
    CHECK_NEAR(grad[2], (-0.5 + 5e-3 * (1 - std::exp(-1.0))) / 6, kTol);
    CHECK_EQ(grad[3], 0.0);
    CHECK_NEAR(grad[4], (3.0 + 5e-3 * (1 - std::exp(0.5))) / 4, kTol);
    CHECK_EQ(grad[5], 0.0);
}

TEST(ppo_loss_empty_sequence_is_left_out) {
    // The hand batch plus a third sequence with no valid token (A = 5, ratio 3 everywhere: it would
    // move every aggregate if it counted). seq-mean-token-mean leaves it out of the mean over
    // sequences, so every figure equals the two-sequence one; token-mean is unaffected by definition.
    batch_data bd = hand_batch();
    for (int k = 0; k < 3; ++k) push_token(bd, -0.3, 3.0, 1.0, 50, 0);
    bd.adv.push_back(5.0);
    bd.batch = 3;
    for (aff::loss_agg agg : {aff::loss_agg::seq_mean_token_mean, aff::loss_agg::token_mean}) {
        aff::ppo_config cfg;
        cfg.agg = agg;
        std::vector<double> grad(9, 123.0);
        const aff::ppo_terms t = run(bd, cfg, grad.data());
        const bool seq = agg == aff::loss_agg::seq_mean_token_mean;
        CHECK_NEAR(t.pg_loss, seq ? 4.1 / 6.0 : 0.36, kTol);  // not (sum) / 3 sequences
        CHECK_NEAR(t.entropy, seq ? 3.25 : 3.0, kTol);
        CHECK_NEAR(t.kl, seq ? 2.649635694443615 : 2.164690706262325, 1e-12);
        CHECK_NEAR(t.clip_frac, 0.4, kTol);
        CHECK(std::isfinite(t.total));
        for (int i = 6; i < 9; ++i) CHECK_EQ(grad[size_t(i)], 0.0);
        CHECK_NEAR(grad[0], -1.1 / (seq ? 6 : 5), kTol);
    }
}

TEST(ppo_loss_no_valid_token_is_zero) {
    // Every mask entry 0: all aggregates are defined as 0 (not 0/0), the gradient is all 0.
    batch_data bd = hand_batch();
    for (double& m : bd.mask) m = 0;
    for (aff::loss_agg agg : {aff::loss_agg::token_mean, aff::loss_agg::seq_mean_token_mean}) {
        aff::ppo_config cfg;
        cfg.agg = agg;
        std::vector<double> grad(6, 123.0);
        const aff::ppo_terms t = run(bd, cfg, grad.data());
        CHECK_EQ(t.pg_loss, 0.0);
        CHECK_EQ(t.entropy, 0.0);
        CHECK_EQ(t.kl, 0.0);
        CHECK_EQ(t.total, 0.0);
        CHECK_EQ(t.clip_frac, 0.0);
        for (double g : grad) CHECK_EQ(g, 0.0);
    }
    // An empty batch too (and the grad pointer may then be anything writable).
    const aff::ppo_terms e =
        aff::ppo_loss(nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, 0, 16, aff::ppo_config{});
    CHECK_EQ(e.total, 0.0);
}

TEST(ppo_loss_nan_padding_does_not_leak) {
    // NaN/inf in masked positions (as padding may hold) are skipped, not multiplied by 0.
    batch_data bd = hand_batch();
    const double nan = std::numeric_limits<double>::quiet_NaN();
    bd.logp[5] = nan;
    bd.ref_logp[5] = std::numeric_limits<double>::infinity();
    bd.entropy[5] = nan;
    std::vector<double> grad(6, 123.0);
    const aff::ppo_terms t = run(bd, aff::ppo_config{}, grad.data());
    CHECK_NEAR(t.total, 0.36782345353131163, 1e-12);
    CHECK_EQ(grad[5], 0.0);
}

TEST(ppo_loss_clip_sides_and_asymmetric_bounds) {
    // One sequence, two tokens, ratios (1.25, 0.7), no ref / entropy (their terms are 0).
    batch_data bd;
    bd.batch = 1;
    bd.tokens = 2;
    push_token(bd, -1.0, 1.25, 0, 0, 1);
    push_token(bd, -1.0, 0.7, 0, 0, 1);
    auto pg = [&](double A, double clip_low, double clip_high, double& clip_frac) {
        aff::ppo_config cfg;
        cfg.clip_low = clip_low;
        cfg.clip_high = clip_high;
        const double adv = A;
        const aff::ppo_terms t = aff::ppo_loss(bd.logp.data(), bd.old_logp.data(), nullptr, nullptr, &adv,
                                               bd.mask.data(), 1, 2, cfg);
        CHECK_EQ(t.kl, 0.0);
        CHECK_EQ(t.entropy, 0.0);
        CHECK_NEAR(t.total, t.pg_loss, 0.0);
        clip_frac = t.clip_frac;
        return t.pg_loss;
    };
    double cf = -1;
    // A = +1, bounds (0.8, 1.2): r 1.25 -> max(-1.25, -1.2) = -1.2 clipped; r 0.7 -> max(-0.7, -0.8) = -0.7.
    CHECK_NEAR(pg(1, 0.2, 0.2, cf), (-1.2 - 0.7) / 2, kTol);
    CHECK_NEAR(cf, 0.5, kTol);
    // A = +1, clip_high 0.28 (bound 1.28): 1.25 is inside -> (-1.25 - 0.7) / 2, nothing clipped.
    CHECK_NEAR(pg(1, 0.2, 0.28, cf), (-1.25 - 0.7) / 2, kTol);
    CHECK_EQ(cf, 0.0);
    // A = -1, bounds (0.8, 1.28): r 0.7 -> max(0.7, 0.8) = 0.8 clipped; r 1.25 -> 1.25.
    CHECK_NEAR(pg(-1, 0.2, 0.28, cf), (1.25 + 0.8) / 2, kTol);
    CHECK_NEAR(cf, 0.5, kTol);
    // A = -1, bounds (0.6, 1.2): r 0.7 inside -> 0.7; r 1.25 -> max(1.25, 1.2) = 1.25 (not clipped).
    CHECK_NEAR(pg(-1, 0.4, 0.2, cf), (1.25 + 0.7) / 2, kTol);
    CHECK_EQ(cf, 0.0);
    // A = 0: both branches 0.
    CHECK_EQ(pg(0, 0.2, 0.2, cf), 0.0);
    CHECK_EQ(cf, 0.0);
}

// ---------------------------------------------------------------------------------------------
// KL and entropy

TEST(kl_low_var_values_and_clamp) {
    // kl = ref - logp; k3 = exp(kl) - kl - 1.
    CHECK_EQ(aff::kl_low_var(-1.0, -1.0), 0.0);
    CHECK_NEAR(aff::kl_low_var(-1.0, -1.0 + k_ln2), 1.0 - k_ln2, kTol);   // 2 - ln 2 - 1 = 0.30685
    CHECK_NEAR(aff::kl_low_var(0.0, -1.0), std::exp(-1.0), kTol);         // e^-1 + 1 - 1 = 0.36788
    CHECK_NEAR(aff::kl_low_var(-1.0, 0.0), std::exp(1.0) - 2.0, kTol);    // argument order: e - 2 = 0.71828
    // Clamp at 10: kl = 3 gives e^3 - 4 = 16.0855369; kl = -12 gives e^-12 + 11 = 11.0000061.
    CHECK_EQ(aff::kl_low_var(0.0, 3.0), 10.0);
    CHECK_NEAR(aff::kl_low_var(0.0, 3.0, 20.0), 16.085536923187668, 1e-12);
    CHECK_EQ(aff::kl_low_var(0.0, -12.0), 10.0);
    CHECK_NEAR(aff::kl_low_var(0.0, -12.0, 20.0), 11.000006144212353, 1e-12);
    CHECK_EQ(aff::kl_low_var(-1.0, -1.0 + k_ln2, 0.1), 0.1);
    // exp overflow and huge negative kl are clamped, not inf.
    CHECK_EQ(aff::kl_low_var(0.0, 1000.0), 10.0);
    CHECK_EQ(aff::kl_low_var(0.0, -1e6), 10.0);
    // Tiny kl: k3 = kl^2/2 + kl^3/6 + ... = 5e-17 for kl = 1e-8 (exp(kl) - 1 - kl would cancel to noise).
    CHECK_NEAR(aff::kl_low_var(0.0, 1e-8), 5e-17, 5e-17 * 1e-6);
}

TEST(entropy_from_logits_hand_values) {
    // Uniform over n: log n.
    const std::vector<float> z4(4, 0.0f), z1(1, 0.0f), z1000(1000, 0.0f);
    CHECK_NEAR(aff::entropy_from_logits(z4.data(), 4), std::log(4.0), kTol);
    CHECK_EQ(aff::entropy_from_logits(z1.data(), 1), 0.0);
    CHECK_NEAR(aff::entropy_from_logits(z1000.data(), 1000), std::log(1000.0), 1e-12);
    // (0, 1): p = (1, e) / (1 + e); H = log(1 + e) - e / (1 + e) = 0.5822031088882179.
    const float a[2] = {0.0f, 1.0f};
    const double e = std::exp(1.0);
    CHECK_NEAR(aff::entropy_from_logits(a, 2), std::log(1 + e) - e / (1 + e), kTol);
    CHECK_NEAR(aff::entropy_from_logits(a, 2), 0.5822031088882179, 1e-12);
    // (0, 0, 1): H = log(2 + e) - e / (2 + e).
    const float b[3] = {0.0f, 0.0f, 1.0f};
    CHECK_NEAR(aff::entropy_from_logits(b, 3), std::log(2 + e) - e / (2 + e), kTol);
    // A -inf logit has probability 0: (0, 0, -inf) is uniform over two, log 2.
    const float c[3] = {0.0f, -std::numeric_limits<float>::infinity(), 0.0f};
    CHECK_NEAR(aff::entropy_from_logits(c, 3), k_ln2, kTol);
}

TEST(entropy_from_logits_huge_logits) {
    // exp(1e4) overflows double; the max is subtracted first.
    const std::vector<float> big(8, 1e4f);
    CHECK_NEAR(aff::entropy_from_logits(big.data(), 8), std::log(8.0), kTol);
    const float shifted[2] = {1e4f, 10001.0f};  // same distribution as (0, 1)
    const double e = std::exp(1.0);
    CHECK_NEAR(aff::entropy_from_logits(shifted, 2), std::log(1 + e) - e / (1 + e), kTol);
    // One dominant logit: the others have probability e^-1e4 = 0, so H = 0 (finite, not NaN).
    const float dom[4] = {1e4f, 0.0f, 0.0f, -1e4f};
    const double h = aff::entropy_from_logits(dom, 4);
    CHECK(std::isfinite(h));
    CHECK_NEAR(h, 0.0, kTol);
    const float neg[3] = {-1e4f, -1e4f, -1e4f};
    CHECK_NEAR(aff::entropy_from_logits(neg, 3), std::log(3.0), kTol);
}

// ---------------------------------------------------------------------------------------------
// Gradient vs central finite differences

namespace {

// A random batch away from every kink: log ratio at least 0.02 from log 0.8 and log 1.2, and
// kl = ref - logp either in [-2, 2] (k3 <= 4.39, inside the clamp) or well outside it ([3.5, 5]:
// k3 >= 28.6; [-14, -12]: k3 >= 11). One sequence (index 2) has no valid token.
batch_data random_batch(splitmix& rng, int batch, int tokens, int* n_clipped, int* n_clamped) {
    batch_data bd;
    bd.batch = batch;
    bd.tokens = tokens;
    const double lo = std::log(0.8), hi = std::log(1.2), gap = 0.02;
    *n_clipped = 0;
    *n_clamped = 0;
    for (int b = 0; b < batch; ++b) {
        const double A = rng.range(-2.0, 2.0);
        bd.adv.push_back(A);
        for (int t = 0; t < tokens; ++t) {
            const double old = rng.range(-3.0, -0.1);
            double u = 0;
            const int side = rng.pick(3);
            if (side == 0) u = rng.range(lo + gap, hi - gap);
            if (side == 1) u = rng.range(hi + gap, 0.6);
            if (side == 2) u = rng.range(-0.7, lo - gap);
            double d = 0;
            const int kind = rng.pick(4);
            if (kind <= 1) d = rng.range(-2.0, 2.0);
            if (kind == 2) d = rng.range(3.5, 5.0);
            if (kind == 3) d = rng.range(-14.0, -12.0);
            const double m = (b == 2 || rng.pick(4) == 0) ? 0.0 : 1.0;
            const double lp = old + u;
            bd.old_logp.push_back(old);
            bd.logp.push_back(lp);
            bd.ref_logp.push_back(lp + d);
            bd.entropy.push_back(rng.range(0.0, 5.0));
            bd.mask.push_back(m);
            if (m != 0 && side != 0 && ((side == 1) == (A > 0))) ++*n_clipped;
            if (m != 0 && kind >= 2) ++*n_clamped;
        }
    }
    return bd;
}

void check_gradient(aff::loss_agg agg, double entropy_coef, double kl_coef, uint64_t seed) {
    splitmix rng(seed);
    int n_clipped = 0, n_clamped = 0;
    const batch_data bd = random_batch(rng, 5, 7, &n_clipped, &n_clamped);
    // The sample exercises both pg branches and both kl regimes.
    CHECK(n_clipped > 0);
    CHECK(n_clamped > 0);
    aff::ppo_config cfg;
    cfg.agg = agg;
    cfg.entropy_coef = entropy_coef;
    cfg.kl_coef = kl_coef;
    const size_t n = bd.logp.size();
    std::vector<double> grad(n, 123.0);
    const aff::ppo_terms t = run(bd, cfg, grad.data());
    CHECK(t.kl > 0);
    CHECK(t.entropy > 0);
    CHECK(t.clip_frac > 0);
    const double h = 1e-6;
    int nonzero = 0;
    for (size_t i = 0; i < n; ++i) {
        batch_data p = bd, q = bd;
        p.logp[i] += h;
        q.logp[i] -= h;
        const double fd = (run(p, cfg).total - run(q, cfg).total) / (2 * h);
        // 1e-6 relative, on a scale of at least 1e-2 (a zero gradient must give |fd| <= 1e-8).
        const double tol = 1e-6 * std::fmax(std::fabs(grad[i]), 1e-2);
        if (!(std::fabs(fd - grad[i]) <= tol))
            std::printf("  token %zu: analytic %.17g, finite difference %.17g\n", i, grad[i], fd);
        CHECK_NEAR(grad[i], fd, tol);
        if (bd.mask[i] == 0) CHECK_EQ(grad[i], 0.0);
        if (grad[i] != 0) ++nonzero;
    }
    CHECK(nonzero > int(n) / 3);
}

}  // namespace

TEST(ppo_loss_gradient_token_mean) {
    check_gradient(aff::loss_agg::token_mean, 1e-3, 5e-3, 20240601);
    check_gradient(aff::loss_agg::token_mean, 0.1, 0.5, 7);  // larger kl / entropy terms
}

TEST(ppo_loss_gradient_seq_mean_token_mean) {
    check_gradient(aff::loss_agg::seq_mean_token_mean, 1e-3, 5e-3, 20240601);
    check_gradient(aff::loss_agg::seq_mean_token_mean, 0.1, 0.5, 7);
}

AFF_TEST_MAIN()
