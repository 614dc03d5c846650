// grpo.h - the arithmetic of GRPO as EasyR1 trains Affordance-R1, as plain functions on arrays.
//
// ref: docs/reference/affordance-r1.md section 5 (EasyR1 0.2.0.dev inside the Affordance-R1 repo).
//  - Group advantage: A_i = (r_i - mean_group) / (std_group + eps), eps = 1e-6, UNBIASED std (n - 1).
//    A group of one response gets mean 0 and std 1, as EasyR1 does, so A = r / (1 + eps) (r to 1e-6).
//    The advantage is broadcast to every response token.
//  - Policy loss per token: ratio = exp(logp - old_logp); loss = max(-A * ratio, -A * clip(ratio,
//    1 - clip_low, 1 + clip_high)); clip 0.2 both sides by default.
//  - KL (low_var_kl, "k3"): kl = ref_logp - logp; k3 = exp(kl) - kl - 1, clamped to [-10, 10].
//  - Entropy of a token's distribution from its logits: logsumexp(z) - sum softmax(z) * z.
//  - Aggregation: token-mean (masked mean over every token of the batch, EasyR1's default) or
//    seq-mean-token-mean (mean per sequence, then over sequences).
//  - Total: pg_loss - entropy_coef * entropy + kl_coef * kl; defaults 1e-3 and 5e-3 (section 5).
// Arrays are row-major [batch, tokens] with a 0/1 mask of valid response tokens.
//
// Conventions chosen here (EasyR1 leaves them to torch):
//  - masked mean = sum(x * mask) / sum(mask), and 0 when the mask is empty (sum(mask) == 0) instead of
//    torch's 0/0 = NaN. Mask values act as weights; a token whose mask is 0 is skipped outright, so
//    NaN or inf in padding never reaches a result or a gradient.
//  - seq-mean-token-mean: a sequence with no valid token is left out of the mean over sequences (it
//    adds nothing to the numerator or to the count) and its gradient is 0; when no sequence has a valid
//    token every aggregate is 0.
//  - clip_frac is always the token-level masked mean of (clipped loss > unclipped loss), whatever the
//    aggregation, as EasyR1's pg_clipfrac.
//  - The group mean is computed as r_0 + mean(r_i - r_0), so equal rewards give exactly 0 advantages.
//  - Gradient at the kinks (ratio exactly on a clip bound, k3 exactly on its clamp) is the unclipped
//    branch's; where the clipped branch is strictly taken, or k3 is strictly outside the clamp, it is 0.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "aff/status.h"

namespace aff {

// Advantages for responses grouped by consecutive runs of `group_size` (rewards.size() must be a
// multiple and group_size >= 1: invalid_argument otherwise). Empty rewards give an empty vector.
result<std::vector<double>> grpo_advantages(const std::vector<double>& rewards, int group_size, double eps = 1e-6);
// Advantages for responses grouped by a key (e.g. the prompt id); groups need not be contiguous.
// keys.size() must equal rewards.size() (asserted: a caller bug, not input).
std::vector<double> grpo_advantages_by_key(const std::vector<double>& rewards, const std::vector<std::string>& keys,
                                           double eps = 1e-6);

enum class loss_agg { token_mean, seq_mean_token_mean };

struct ppo_config {
    double clip_low = 0.2, clip_high = 0.2;
    double entropy_coef = 1e-3;
    double kl_coef = 5e-3;
    double kl_clamp = 10.0;
    loss_agg agg = loss_agg::token_mean;
};

struct ppo_terms {
    double pg_loss = 0;    // aggregated clipped policy loss
    double entropy = 0;    // aggregated entropy (when given)
    double kl = 0;         // aggregated k3 (when ref_logp is given)
    double total = 0;      // pg_loss - entropy_coef * entropy + kl_coef * kl
    double clip_frac = 0;  // fraction of valid tokens where the clipped branch was taken
};

// sum(x[i] * mask[i]) / sum(mask[i]) over n entries; 0 when sum(mask) == 0. Entries with mask 0 are
// skipped (their x may be NaN).
double grpo_masked_mean(const double* x, const double* mask, size_t n);

// k3 / low_var_kl for one token, clamped to [-clamp, clamp] (exp overflow gives +clamp).
double kl_low_var(double logp, double ref_logp, double clamp = 10.0);
// Entropy of softmax(logits) over `n` logits (stable: subtracts the max; accumulates in double).
// n must be > 0 (asserted). A -inf logit is a zero-probability entry and adds nothing; all -inf, +inf
// or NaN logits give NaN.
double entropy_from_logits(const float* logits, size_t n);

// The loss over a batch. logp/old_logp/ref_logp/entropy/mask are [batch * tokens]; advantages is
// [batch] (broadcast over tokens). ref_logp and entropy may be null. When grad_logp is not null it
// receives d total / d logp per token (entropy treated as a constant input), for checking against
// finite differences and for a trainer; every entry is written (0 for masked tokens). batch, tokens >= 0
// and the non-optional arrays non-null when batch * tokens > 0 (asserted).
ppo_terms ppo_loss(const double* logp, const double* old_logp, const double* ref_logp, const double* entropy,
                   const double* advantages, const double* mask, int batch, int tokens, const ppo_config& cfg,
                   double* grad_logp = nullptr);

}  // namespace aff
