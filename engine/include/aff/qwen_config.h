// qwen_config.h - a Qwen2.5-VL checkpoint's config.json and generation_config.json, parsed from text.
//
// Every size and token id the reasoner uses comes from here; nothing is hard-coded (a 7B, a 3B with tied
// embeddings and a tiny test model with a 600-token vocabulary all parse the same way).
// ref: huggingface/transformers src/transformers/models/qwen2_5_vl/configuration_qwen2_5_vl.py (field
// names and defaults) and the hub's Qwen/Qwen2.5-VL-7B-Instruct config.json layout.
//
//   aff::result<aff::qwen_config> c = aff::qwen_config_parse(text, "ckpt/config.json");
//   if (!c) report(c.error());     // names the file and the field, e.g. "model_type" or "vision_config.depth"
//   aff::result<aff::qwen_generation_config> g = aff::qwen_generation_config_parse(gtext, "ckpt/generation_config.json");
//
// Accepted layouts: the flat hub layout (text fields at the top level, "vision_config" beside them) and
// the nested one transformers >= 4.53 writes ("text_config" holding the text fields; top-level values
// are the fallback). rope_scaling as {"type": "mrope", "mrope_section": [...]} or with "rope_type";
// vision in_chans or in_channels. eos_token_id as an integer or a list. Only model_type "qwen2_5_vl" is
// accepted; anything else is refused naming the file and the field.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "aff/status.h"

namespace aff {

struct qwen_vision_config {
    int64_t depth = 0, hidden_size = 0, intermediate_size = 0, num_heads = 0;
    int64_t in_channels = 3, patch_size = 14, temporal_patch_size = 2, spatial_merge_size = 2;
    int64_t window_size = 112, out_hidden_size = 0;
    double tokens_per_second = 2;
    std::vector<int64_t> fullatt_block_indexes;
    std::string hidden_act = "silu";
    int64_t head_dim() const { return num_heads > 0 ? hidden_size / num_heads : 0; }
};

struct qwen_config {
    std::string file;
    std::string model_type;    // "qwen2_5_vl"
    std::string architecture;  // architectures[0] when present
    std::string torch_dtype;   // "bfloat16", "float32", ... ("" when absent)
    int64_t vocab_size = 0, hidden_size = 0, intermediate_size = 0, num_hidden_layers = 0;
    int64_t num_attention_heads = 0, num_key_value_heads = 0, head_dim = 0;
    int64_t max_position_embeddings = 0;
    double rms_norm_eps = 1e-6, rope_theta = 1000000.0;
    std::vector<int64_t> mrope_section;  // sums to head_dim / 2
    bool tie_word_embeddings = false;
    std::string hidden_act = "silu";
    int64_t bos_token_id = -1, pad_token_id = -1;
    std::vector<int64_t> eos_token_ids;
    int64_t image_token_id = -1, video_token_id = -1, vision_start_token_id = -1, vision_end_token_id = -1;
    qwen_vision_config vision;
};

struct qwen_generation_config {
    std::vector<int64_t> eos_token_ids;  // empty when absent
    int64_t bos_token_id = -1, pad_token_id = -1;
    bool do_sample = false;
    double temperature = 1.0, top_p = 1.0;
    int64_t top_k = 0;
    double repetition_penalty = 1.0;
};

result<qwen_config> qwen_config_parse(std::string_view json_text, const std::string& file);
result<qwen_generation_config> qwen_generation_config_parse(std::string_view json_text, const std::string& file);

// Parameter count the config implies (vision tower + merger + decoder + head; the head counts once
// when tied).
int64_t qwen_config_param_count(const qwen_config& c);

}  // namespace aff
