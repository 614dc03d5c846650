#include "aff/grpo.h"

#include <cassert>
#include <cmath>
#include <unordered_map>

namespace aff {

namespace {

// Writes the advantages of one group (the responses at `idx`) into `out`.
// ref: EasyR1 0.2.0.dev verl/trainer/core_algos.py compute_grpo_outcome_advantage: a group of one gets
// mean 0 and std 1; otherwise torch.mean and torch.std (unbiased); A = (score - mean) / (std + eps).
void group_advantages(const std::vector<double>& rewards, const std::vector<size_t>& idx, double eps,
                      std::vector<double>& out) {
    const size_t n = idx.size();
    if (n == 0) return;
    if (n == 1) {
        out[idx[0]] = (rewards[idx[0]] - 0.0) / (1.0 + eps);
        return;
    }
    // Mean as r0 + mean(r - r0): the same value mathematically, and exactly r0 when all rewards are
    // equal, so such a group gets exact zeros instead of rounding noise divided by eps.
    const double r0 = rewards[idx[0]];
    double shift_sum = 0;
    for (size_t i : idx) shift_sum += rewards[i] - r0;
    const double mean = r0 + shift_sum / double(n);
    double sq = 0;
    for (size_t i : idx) {
        const double d = rewards[i] - mean;
        sq += d * d;
    }
    const double std_unbiased = std::sqrt(sq / double(n - 1));
    for (size_t i : idx) out[i] = (rewards[i] - mean) / (std_unbiased + eps);
}

}  // namespace

result<std::vector<double>> grpo_advantages(const std::vector<double>& rewards, int group_size, double eps) {
    if (group_size < 1)
        return make_error(errc::invalid_argument,
                          "GRPO group size is " + std::to_string(group_size) +
                              ": it must be at least 1 (the number of responses sampled per prompt, e.g. 8)",
                          "group_size");
    const size_t g = size_t(group_size);
    if (rewards.size() % g != 0)
        return make_error(errc::invalid_argument,
                          std::to_string(rewards.size()) + " rewards do not split into groups of " +
                              std::to_string(group_size) +
                              ": pass a multiple of the group size (prompts x responses per prompt), or use "
                              "grpo_advantages_by_key for uneven groups",
                          "rewards");
    std::vector<double> out(rewards.size(), 0.0);
    std::vector<size_t> idx(g);
    for (size_t start = 0; start < rewards.size(); start += g) {
        for (size_t k = 0; k < g; ++k) idx[k] = start + k;
        group_advantages(rewards, idx, eps, out);
    }
    return out;
}

std::vector<double> grpo_advantages_by_key(const std::vector<double>& rewards, const std::vector<std::string>& keys,
                                           double eps) {
    assert(keys.size() == rewards.size() && "grpo_advantages_by_key: one key per reward");
    // Groups in order of first appearance; members in index order (the order EasyR1 appends them).
    std::unordered_map<std::string, size_t> group_of;
    std::vector<std::vector<size_t>> groups;
    for (size_t i = 0; i < rewards.size(); ++i) {
        auto [it, inserted] = group_of.try_emplace(keys[i], groups.size());
        if (inserted) groups.emplace_back();
        groups[it->second].push_back(i);
    }
    std::vector<double> out(rewards.size(), 0.0);
    for (const auto& idx : groups) group_advantages(rewards, idx, eps, out);
    return out;
}

double grpo_masked_mean(const double* x, const double* mask, size_t n) {
    if (n == 0) return 0.0;
    assert(x && mask);
    double num = 0, den = 0;
    for (size_t i = 0; i < n; ++i) {
        if (mask[i] == 0) continue;
        num += x[i] * mask[i];
        den += mask[i];
    }
    return den == 0 ? 0.0 : num / den;
}

double kl_low_var(double logp, double ref_logp, double clamp) {
    assert(clamp >= 0);
    // ref: EasyR1 0.2.0.dev core_algos.py low_var_kl: kl = ref - logp; kld = exp(kl) - kl - 1, clamped to
    // [-10, 10]. expm1(kl) - kl is the same quantity without the cancellation of exp(kl) - 1 near kl = 0.
    const double kl = ref_logp - logp;
    const double k3 = std::expm1(kl) - kl;
    if (k3 > clamp) return clamp;  // also exp overflow (+inf)
    if (k3 < -clamp) return -clamp;
    return k3;  // NaN stays NaN
}

double entropy_from_logits(const float* logits, size_t n) {
    assert(logits && n > 0);
    // H = logsumexp(z) - sum softmax(z) * z. With d = z - max and s = sum exp(d), and since the
    // probabilities sum to 1, H = log(s) - sum exp(d) * d / s: no exp overflow, no large-number cancellation.
    double m = double(logits[0]);
    for (size_t i = 1; i < n; ++i)
        if (double(logits[i]) > m) m = double(logits[i]);
    double s = 0, sd = 0;
    for (size_t i = 0; i < n; ++i) {
        const double d = double(logits[i]) - m;
        const double e = std::exp(d);
        if (e == 0) continue;  // a -inf (or hugely negative) logit: probability 0 adds 0 (not 0 * -inf)
        s += e;
        sd += e * d;
    }
    return std::log(s) - sd / s;
}

ppo_terms ppo_loss(const double* logp, const double* old_logp, const double* ref_logp, const double* entropy,
                   const double* advantages, const double* mask, int batch, int tokens, const ppo_config& cfg,
                   double* grad_logp) {
    assert(batch >= 0 && tokens >= 0);
    const size_t B = size_t(batch), T = size_t(tokens), n = B * T;
    ppo_terms out;
    if (grad_logp)
        for (size_t i = 0; i < n; ++i) grad_logp[i] = 0.0;
    if (n == 0) return out;
    assert(logp && old_logp && advantages && mask);

    // Mask sums: per sequence and over the batch.
    std::vector<double> seq_mask(B, 0.0);
    double mask_total = 0;
    size_t nonempty = 0;
    for (size_t b = 0; b < B; ++b) {
        for (size_t t = 0; t < T; ++t)
            if (mask[b * T + t] != 0) seq_mask[b] += mask[b * T + t];
        mask_total += seq_mask[b];
        if (seq_mask[b] > 0) ++nonempty;
    }
    if (mask_total == 0 || nonempty == 0) return out;  // no valid token: every aggregate is 0

    const bool seq_mean = cfg.agg == loss_agg::seq_mean_token_mean;
    const double lo = 1.0 - cfg.clip_low, hi = 1.0 + cfg.clip_high;
    double pg_sum = 0, ent_sum = 0, kl_sum = 0, clip_sum = 0;  // aggregated (see below)
    for (size_t b = 0; b < B; ++b) {
        if (!(seq_mask[b] > 0)) continue;
        const double A = advantages[b];
        // Weight of a token of this sequence in the aggregate, per unit of mask.
        const double w = seq_mean ? 1.0 / (seq_mask[b] * double(nonempty)) : 1.0 / mask_total;
        double spg = 0, sent = 0, skl = 0;  // sums of x * mask within the sequence
        for (size_t t = 0; t < T; ++t) {
            const size_t i = b * T + t;
            const double m = mask[i];
            if (m == 0) continue;
            // ref: EasyR1 0.2.0.dev core_algos.py compute_policy_loss: ratio = exp(logp - old_logp);
            // pg_losses = -A * ratio; pg_losses2 = -A * clamp(ratio, 1 - clip_low, 1 + clip_high);
            // loss = max(pg_losses, pg_losses2); clipfrac counts pg_losses2 > pg_losses.
            const double ratio = std::exp(logp[i] - old_logp[i]);
            const double clipped_ratio = ratio < lo ? lo : (ratio > hi ? hi : ratio);
            const double pg1 = -A * ratio, pg2 = -A * clipped_ratio;
            const bool clipped = pg2 > pg1;
            spg += (clipped ? pg2 : pg1) * m;
            if (clipped) clip_sum += m;
            // d pg / d logp: -A * ratio on the unclipped branch; the clipped ratio is a constant bound.
            double g = clipped ? 0.0 : -A * ratio;
            if (entropy) sent += entropy[i] * m;
            if (ref_logp) {
                const double k3 = kl_low_var(logp[i], ref_logp[i], cfg.kl_clamp);
                skl += k3 * m;
                // d k3 / d logp = 1 - exp(ref - logp) inside the clamp, 0 strictly outside it.
                const double kl = ref_logp[i] - logp[i];
                const double raw = std::expm1(kl) - kl;
                if (!(raw > cfg.kl_clamp) && !(raw < -cfg.kl_clamp)) g += cfg.kl_coef * -std::expm1(kl);
            }
            if (grad_logp) grad_logp[i] = w * m * g;
        }
        if (seq_mean) {
            pg_sum += spg / seq_mask[b];
            ent_sum += sent / seq_mask[b];
            kl_sum += skl / seq_mask[b];
        } else {
            pg_sum += spg;
            ent_sum += sent;
            kl_sum += skl;
        }
    }
    const double den = seq_mean ? double(nonempty) : mask_total;
    out.pg_loss = pg_sum / den;
    out.entropy = entropy ? ent_sum / den : 0.0;
    out.kl = ref_logp ? kl_sum / den : 0.0;
    out.total = out.pg_loss - cfg.entropy_coef * out.entropy + cfg.kl_coef * out.kl;
    out.clip_frac = clip_sum / mask_total;
    return out;
}

}  // namespace aff
