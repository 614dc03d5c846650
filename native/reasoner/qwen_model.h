// qwen_model.h - Qwen2.5-VL (vision tower + text decoder) on libtorch: load a Hugging Face checkpoint
// folder, run one forward pass (logits of every position), generate (batched, left padded, KV cache).
//
// This header is torch-free: only native/reasoner/qwen_model.cpp includes libtorch (one translation
// unit, so the rest of the build never pays for torch's headers). Built without libtorch
// (-DAFF_TORCH=off, or auto without a libtorch found), every call returns errc::unsupported with a
// message saying how to enable it (qwen_model_stub.cpp).
//
//   aff::reasoner::run_options ro;  ro.device = "cpu";  ro.dtype = "fp32";
//   auto m = aff::reasoner::qwen_model::load("ckpt/", ro);            // error names the file + tensor
//   aff::reasoner::prompt_input in;  in.ids = ...;  in.images = {...}; // ids hold the expanded image pads
//   auto logits = (*m)->forward_logits(in);                            // [seq, vocab] float32
//   auto out = (*m)->generate({in}, aff::reasoner::sample_options{});  // new tokens per prompt
//
// Conventions (ref: huggingface/transformers models/qwen2_5_vl/modeling_qwen2_5_vl.py):
// - `ids` are the chat-templated prompt with each <|image_pad|> already repeated grid_t*grid_h*grid_w /
//   merge^2 times (the processor's expansion); `images` in the order their pads appear.
// - image_tensor.pixel_values is the processor's [rows = grid_t*grid_h*grid_w, cols = C*T*P*P] float32
//   matrix (rows in merge-group order, columns (c, t, py, px)).
// - Stop ids: generation_config.json eos_token_id, else config.json's; finished rows of a batch are fed
//   the pad id (generation_config / config pad_token_id, else the first stop id) and their output ends
//   at (and includes) the stop token.
// - Sampling: temperature <= 0 is greedy (argmax, lowest index on ties). Otherwise logits / T, then
//   top-k, then top-p (HF's warper order), then one draw from a std::mt19937_64 seeded with seed + b
//   for batch row b (so a prompt's draw does not depend on the other rows).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "aff/qwen_config.h"
#include "aff/status.h"

namespace aff::reasoner {

struct run_options {
    std::string device = "cpu";  // cpu | cuda | cuda:N
    std::string dtype = "fp32";  // fp32 | bf16 | fp16 (the run dtype; weights are cast once at load)
    int threads = 0;             // intra-op threads; 0 = all cores
};

struct image_tensor {
    std::vector<float> pixel_values;  // rows x cols
    int64_t rows = 0, cols = 0;
    int64_t grid_t = 0, grid_h = 0, grid_w = 0;  // in patches
};

struct prompt_input {
    std::vector<int64_t> ids;
    std::vector<image_tensor> images;
};

struct sample_options {
    int max_new_tokens = 256;
    double temperature = 0.0;
    double top_p = 1.0;
    int64_t top_k = 0;  // 0 = off
    uint64_t seed = 0;
    std::vector<uint64_t> row_seeds;  // when given (one per batch row): row b's sampler seed, instead of seed + b
    bool use_cache = true;  // false: recompute the whole sequence at every step (tests prove cached == recomputed)
};

struct generation {
    std::vector<int64_t> ids;  // new tokens, the stop token included when one was produced
    bool stopped = false;      // a stop id ended it (else max_new_tokens did)
};

struct load_report {
    double seconds = 0;
    int64_t parameters = 0;       // elements loaded
    int64_t bytes_on_disk = 0;    // of the tensors used
    std::string disk_dtypes;      // e.g. "BF16" or "F32+BF16"
    std::vector<std::string> shards;
    std::vector<std::string> ignored;  // tensors in the files the model does not use
};

class qwen_model {
public:
    static result<std::unique_ptr<qwen_model>> load(const std::string& dir, const run_options& o);
    ~qwen_model();
    qwen_model(const qwen_model&) = delete;
    qwen_model& operator=(const qwen_model&) = delete;

    const qwen_config& config() const;
    const load_report& report() const;
    const std::vector<int64_t>& stop_ids() const;
    std::string device_name() const;

    // Logits of every position of one prompt, float32, row-major [ids.size(), vocab].
    result<std::vector<float>> forward_logits(const prompt_input& in);
    // New tokens for each prompt (a batch, left padded together).
    result<std::vector<generation>> generate(const std::vector<prompt_input>& batch, const sample_options& o);

    struct impl;

private:
    explicit qwen_model(std::unique_ptr<impl> p);
    std::unique_ptr<impl> p_;
};

bool torch_built();           // compiled with libtorch
std::string torch_version();  // "1.13.0" or "" without torch
// The message every model command prints when built without libtorch.
std::string torch_missing_message();

}  // namespace aff::reasoner
