#include "aff/qwen_config.h"

#include "json_util.h"

namespace aff {

namespace {
using detail::json;

error cfg_error(errc code, const std::string& file, std::string message, std::string field) {
    error e = make_error(code, std::move(message), std::move(field));
    e.file = file;
    return e;
}

// Looks `key` up in the first object that has it: text_config first, then the top level.
const json* lookup(const json* a, const json* b, const char* key) {
    for (const json* o : {a, b}) {
        if (!o || !o->is_object()) continue;
        auto it = o->find(key);
        if (it != o->end() && !it->is_null()) return &*it;
    }
    return nullptr;
}

struct reader {
    const std::string& file;
    const json* first;
    const json* second;
    std::string prefix;  // "vision_config." for vision fields
    error err;
    bool failed = false;

    std::string path(const char* key) const { return prefix + key; }
    void fail(errc c, std::string msg, const char* key) {
        if (failed) return;
        failed = true;
        err = cfg_error(c, file, std::move(msg), path(key));
    }
    void integer(const char* key, int64_t& out, bool required, int64_t min = 1) {
        const json* v = lookup(first, second, key);
        if (!v) {
            if (required) fail(errc::missing_field, std::string("required field '") + key + "' is missing", key);
            return;
        }
        if (!v->is_number_integer()) {
            fail(errc::wrong_type, std::string("must be an integer, found ") + detail::type_name(*v), key);
            return;
        }
        out = v->get<int64_t>();
        if (out < min) fail(errc::invalid_argument, "must be >= " + std::to_string(min), key);
    }
    void number(const char* key, double& out) {
        const json* v = lookup(first, second, key);
        if (!v) return;
        if (!v->is_number()) {
            fail(errc::wrong_type, std::string("must be a number, found ") + detail::type_name(*v), key);
            return;
        }
        out = v->get<double>();
    }
    void boolean(const char* key, bool& out) {
        const json* v = lookup(first, second, key);
        if (!v) return;
        if (!v->is_boolean()) {
            fail(errc::wrong_type, std::string("must be true or false, found ") + detail::type_name(*v), key);
            return;
        }
        out = v->get<bool>();
    }
    void string(const char* key, std::string& out) {
        const json* v = lookup(first, second, key);
        if (!v) return;
        if (!v->is_string()) {
            fail(errc::wrong_type, std::string("must be a string, found ") + detail::type_name(*v), key);
            return;
        }
        out = v->get<std::string>();
    }
    void int_list(const json& v, const char* key, std::vector<int64_t>& out) {
        out.clear();
        if (v.is_number_integer()) {
            out.push_back(v.get<int64_t>());
            return;
        }
        if (!v.is_array()) {
            fail(errc::wrong_type, std::string("must be an integer or a list of integers, found ") + detail::type_name(v), key);
            return;
        }
        for (const auto& x : v) {
            if (!x.is_number_integer()) {
                fail(errc::wrong_type, "must hold integers only", key);
                return;
            }
            out.push_back(x.get<int64_t>());
        }
    }
    void ids(const char* key, std::vector<int64_t>& out) {
        const json* v = lookup(first, second, key);
        if (v) int_list(*v, key, out);
    }
};
}  // namespace

result<qwen_config> qwen_config_parse(std::string_view json_text, const std::string& file) {
    json j;
    if (auto s = detail::json_parse(json_text, j); !s) {
        error e = s.error();
        e.file = file;
        return e;
    }
    if (!j.is_object()) return cfg_error(errc::wrong_type, file, "config.json must be a JSON object", "");
    qwen_config c;
    c.file = file;
    const json* text = nullptr;
    if (auto it = j.find("text_config"); it != j.end() && it->is_object()) text = &*it;
    reader r{file, text, &j, "", {}, false};
    // model_type: the top level names the model (the nested text_config says "qwen2_5_vl_text").
    if (auto it = j.find("model_type"); it == j.end() || !it->is_string())
        return cfg_error(errc::missing_field, file, "required string field 'model_type' is missing", "model_type");
    c.model_type = j["model_type"].get<std::string>();
    if (c.model_type != "qwen2_5_vl")
        return cfg_error(errc::unsupported, file,
                         "model_type '" + c.model_type +
                             "' is not supported: this reasoner runs Qwen2.5-VL checkpoints (model_type \"qwen2_5_vl\")",
                         "model_type");
    if (auto it = j.find("architectures"); it != j.end() && it->is_array() && !it->empty() && (*it)[0].is_string())
        c.architecture = (*it)[0].get<std::string>();
    r.string("torch_dtype", c.torch_dtype);
    if (c.torch_dtype.empty()) r.string("dtype", c.torch_dtype);
    r.integer("vocab_size", c.vocab_size, true);
    r.integer("hidden_size", c.hidden_size, true);
    r.integer("intermediate_size", c.intermediate_size, true);
    r.integer("num_hidden_layers", c.num_hidden_layers, true);
    r.integer("num_attention_heads", c.num_attention_heads, true);
    c.num_key_value_heads = c.num_attention_heads;
    r.integer("num_key_value_heads", c.num_key_value_heads, false);
    r.integer("max_position_embeddings", c.max_position_embeddings, false);
    r.number("rms_norm_eps", c.rms_norm_eps);
    r.number("rope_theta", c.rope_theta);
    r.boolean("tie_word_embeddings", c.tie_word_embeddings);
    r.string("hidden_act", c.hidden_act);
    r.integer("bos_token_id", c.bos_token_id, false, 0);
    r.integer("pad_token_id", c.pad_token_id, false, 0);
    r.ids("eos_token_id", c.eos_token_ids);
    r.integer("image_token_id", c.image_token_id, true, 0);
    r.integer("video_token_id", c.video_token_id, false, 0);
    r.integer("vision_start_token_id", c.vision_start_token_id, true, 0);
    r.integer("vision_end_token_id", c.vision_end_token_id, false, 0);
    if (r.failed) return r.err;
    if (c.num_attention_heads > 0) c.head_dim = c.hidden_size / c.num_attention_heads;
    r.integer("head_dim", c.head_dim, false);
    if (r.failed) return r.err;
    if (c.hidden_size % c.num_attention_heads != 0 && !lookup(text, &j, "head_dim"))
        return cfg_error(errc::invalid_argument, file, "hidden_size is not a multiple of num_attention_heads",
                         "num_attention_heads");
    if (c.num_attention_heads % c.num_key_value_heads != 0)
        return cfg_error(errc::invalid_argument, file,
                         "num_attention_heads must be a multiple of num_key_value_heads (GQA groups)",
                         "num_key_value_heads");
    if (c.head_dim % 2 != 0) return cfg_error(errc::invalid_argument, file, "head_dim must be even (rotary)", "head_dim");
    // rope_scaling: {"type": "mrope", "mrope_section": [...]} or {"rope_type": "default", "mrope_section": [...]}.
    const json* rs = lookup(text, &j, "rope_scaling");
    if (!rs) rs = lookup(text, &j, "rope_parameters");  // transformers 5 spelling
    if (!rs || !rs->is_object())
        return cfg_error(errc::missing_field, file, "rope_scaling with an 'mrope_section' is required (multimodal RoPE)",
                         "rope_scaling");
    if (auto it = rs->find("mrope_section"); it == rs->end())
        return cfg_error(errc::missing_field, file, "required field 'mrope_section' is missing", "rope_scaling.mrope_section");
    r.int_list((*rs)["mrope_section"], "rope_scaling.mrope_section", c.mrope_section);
    if (auto it = rs->find("rope_theta"); it != rs->end() && it->is_number()) c.rope_theta = it->get<double>();
    if (r.failed) return r.err;
    int64_t sum = 0;
    for (int64_t s : c.mrope_section) sum += s;
    if (c.mrope_section.size() != 3 || sum * 2 != c.head_dim)
        return cfg_error(errc::invalid_argument, file,
                         "mrope_section must hold 3 numbers summing to head_dim / 2 = " + std::to_string(c.head_dim / 2),
                         "rope_scaling.mrope_section");
    if (c.image_token_id >= c.vocab_size || c.vision_start_token_id >= c.vocab_size)
        return cfg_error(errc::invalid_argument, file, "token id outside the vocabulary (vocab_size " +
                                                           std::to_string(c.vocab_size) + ")",
                         "image_token_id");

    auto vit = j.find("vision_config");
    if (vit == j.end() || !vit->is_object())
        return cfg_error(errc::missing_field, file, "required object 'vision_config' is missing", "vision_config");
    reader v{file, &*vit, nullptr, "vision_config.", {}, false};
    qwen_vision_config& vc = c.vision;
    v.integer("depth", vc.depth, true);
    v.integer("hidden_size", vc.hidden_size, true);
    v.integer("intermediate_size", vc.intermediate_size, true);
    v.integer("num_heads", vc.num_heads, true);
    if (lookup(&*vit, nullptr, "in_chans"))
        v.integer("in_chans", vc.in_channels, true);
    else
        v.integer("in_channels", vc.in_channels, false);
    v.integer("patch_size", vc.patch_size, false);
    v.integer("temporal_patch_size", vc.temporal_patch_size, false);
    v.integer("spatial_merge_size", vc.spatial_merge_size, false);
    v.integer("window_size", vc.window_size, false);
    v.integer("out_hidden_size", vc.out_hidden_size, true);
    v.number("tokens_per_second", vc.tokens_per_second);
    v.string("hidden_act", vc.hidden_act);
    if (const json* f = lookup(&*vit, nullptr, "fullatt_block_indexes")) v.int_list(*f, "fullatt_block_indexes", vc.fullatt_block_indexes);
    if (v.failed) return v.err;
    if (vc.hidden_size % vc.num_heads != 0 || (vc.head_dim() % 4) != 0)
        return cfg_error(errc::invalid_argument, file, "hidden_size / num_heads must be a multiple of 4 (2-D rotary)",
                         "vision_config.num_heads");
    if (vc.out_hidden_size != c.hidden_size)
        return cfg_error(errc::invalid_argument, file,
                         "out_hidden_size " + std::to_string(vc.out_hidden_size) + " must equal the text hidden_size " +
                             std::to_string(c.hidden_size),
                         "vision_config.out_hidden_size");
    for (int64_t b : vc.fullatt_block_indexes)
        if (b < 0 || b >= vc.depth)
            return cfg_error(errc::invalid_argument, file, "block index " + std::to_string(b) + " outside depth",
                             "vision_config.fullatt_block_indexes");
    int64_t unit = vc.spatial_merge_size * vc.patch_size;
    if (vc.window_size % unit != 0)
        return cfg_error(errc::invalid_argument, file, "window_size must be a multiple of spatial_merge_size * patch_size",
                         "vision_config.window_size");
    return c;
}

result<qwen_generation_config> qwen_generation_config_parse(std::string_view json_text, const std::string& file) {
    json j;
    if (auto s = detail::json_parse(json_text, j); !s) {
        error e = s.error();
        e.file = file;
        return e;
    }
    if (!j.is_object()) return cfg_error(errc::wrong_type, file, "generation_config.json must be a JSON object", "");
    qwen_generation_config g;
    reader r{file, &j, nullptr, "", {}, false};
    r.ids("eos_token_id", g.eos_token_ids);
    r.integer("bos_token_id", g.bos_token_id, false, 0);
    r.integer("pad_token_id", g.pad_token_id, false, 0);
    r.boolean("do_sample", g.do_sample);
    r.number("temperature", g.temperature);
    r.number("top_p", g.top_p);
    r.integer("top_k", g.top_k, false, 0);
    r.number("repetition_penalty", g.repetition_penalty);
    if (r.failed) return r.err;
    return g;
}

int64_t qwen_config_param_count(const qwen_config& c) {
    const qwen_vision_config& v = c.vision;
    int64_t vd = v.hidden_size, vi = v.intermediate_size;
    int64_t patch = vd * v.in_channels * v.temporal_patch_size * v.patch_size * v.patch_size;
    int64_t block = 2 * vd + (3 * vd * vd + 3 * vd) + (vd * vd + vd) + 2 * (vi * vd + vi) + (vd * vi + vd);
    int64_t m = vd * v.spatial_merge_size * v.spatial_merge_size;
    int64_t merger = vd + (m * m + m) + (v.out_hidden_size * m + v.out_hidden_size);
    int64_t h = c.hidden_size, hd = c.head_dim, nh = c.num_attention_heads, kv = c.num_key_value_heads;
    int64_t attn = (nh * hd * h + nh * hd) + 2 * (kv * hd * h + kv * hd) + h * nh * hd;
    int64_t layer = 2 * h + attn + 3 * h * c.intermediate_size;
    int64_t text = c.vocab_size * h + c.num_hidden_layers * layer + h + (c.tie_word_embeddings ? 0 : c.vocab_size * h);
    return patch + v.depth * block + merger + text;
}

}  // namespace aff
