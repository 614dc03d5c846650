// model.cpp - see model.h.
#include "tasks/model.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <set>

#include "aff/qwen_chat.h"
#include "aff/safetensors.h"
#include "aff/tokenizer.h"
#include "io/files.h"
#include "io/npy.h"
#include "tasks/preprocess.h"

namespace aff::tasks {

namespace {

using json = nlohmann::ordered_json;

error file_error(errc code, const std::string& file, std::string msg, std::string field = {}) {
    error e = make_error(code, std::move(msg), std::move(field));
    e.file = file;
    return e;
}

std::string dir_of(std::string d) {
    while (d.size() > 1 && d.back() == '/') d.pop_back();
    return d;
}

// Reads the first `n` bytes of a file.
result<std::string> read_prefix(const std::string& path, uint64_t n, uint64_t& size) {
    std::ifstream f(path, std::ios::binary | std::ios::ate);
    if (!f) return file_error(errc::io_error, path, "cannot open the file");
    size = uint64_t(f.tellg());
    f.seekg(0);
    std::string s(size_t(std::min<uint64_t>(n, size)), '\0');
    f.read(s.data(), std::streamsize(s.size()));
    if (!f) return file_error(errc::io_error, path, "cannot read the file");
    return s;
}

result<st_header> read_st_header(const std::string& path) {
    uint64_t size = 0;
    auto first = read_prefix(path, 8, size);
    if (!first) return first.error();
    auto n = st_header_length(*first, size, path);
    if (!n) return n.error();
    auto all = read_prefix(path, 8 + *n, size);
    if (!all) return all.error();
    return st_header_parse(*all, size, path);
}

result<std::vector<std::string>> shard_paths(const std::string& dir) {
    const std::string index = dir + "/model.safetensors.index.json";
    if (native::file_exists(index)) {
        auto text = native::file_read(index);
        if (!text) return text.error();
        auto ix = st_index_parse(*text, index);
        if (!ix) return ix.error();
        std::vector<std::string> out;
        for (const auto& s : ix->shards) {
            std::string p = dir + "/" + s;
            if (!native::file_exists(p))
                return file_error(errc::io_error, p, "shard named by " + index + " is missing: copy it into the model folder");
            out.push_back(p);
        }
        return out;
    }
    if (native::file_exists(dir + "/model.safetensors")) return std::vector<std::string>{dir + "/model.safetensors"};
    return file_error(errc::io_error, dir, "no model.safetensors.index.json and no model.safetensors: not a checkpoint folder");
}

result<qwen_config> read_config(const std::string& dir) {
    const std::string p = dir + "/config.json";
    auto text = native::file_read(p);
    if (!text) return file_error(errc::io_error, p, "cannot read config.json: is --model a Hugging Face checkpoint folder?");
    return qwen_config_parse(*text, p);
}

json ids_json(const std::vector<int64_t>& v) {
    json a = json::array();
    for (int64_t x : v) a.push_back(x);
    return a;
}

}  // namespace

// ------------------------------------------------------------------------------------------------ info

result<model_info_report> model_info(const model_info_options& o) {
    model_info_report r;
    r.dir = dir_of(o.model);
    auto c = read_config(r.dir);
    if (!c) return c.error();
    r.config = std::move(*c);
    const std::string gp = r.dir + "/generation_config.json";
    if (native::file_exists(gp)) {
        auto text = native::file_read(gp);
        if (!text) return text.error();
        auto g = qwen_generation_config_parse(*text, gp);
        if (!g) return g.error();
        r.generation = std::move(*g);
        r.has_generation_config = true;
    }
    auto shards = shard_paths(r.dir);
    if (!shards) return shards.error();
    r.shards = *shards;
    std::set<std::string> dtypes;
    bool new_layout = false;
    for (const auto& p : r.shards) {
        auto h = read_st_header(p);
        if (!h) return h.error();
        for (const auto& t : h->tensors) {
            ++r.tensors;
            r.parameters += t.numel();
            r.bytes += int64_t(t.end - t.begin);
            dtypes.insert(t.dtype_name);
            if (t.name.rfind("model.language_model.", 0) == 0 || t.name.rfind("model.visual.", 0) == 0) new_layout = true;
        }
    }
    for (const auto& d : dtypes) r.disk_dtypes += (r.disk_dtypes.empty() ? "" : "+") + d;
    r.key_layout = new_layout ? "transformers>=4.52 (model.language_model.*, model.visual.*)" : "hub (model.*, visual.*)";
    r.parameters_config = qwen_config_param_count(r.config);
    r.torch = reasoner::torch_built();
    r.torch_version = reasoner::torch_version();
    return r;
}

std::string model_info_json(const model_info_report& r) {
    const qwen_config& c = r.config;
    const qwen_vision_config& v = c.vision;
    json j;
    j["model"] = r.dir;
    j["model_type"] = c.model_type;
    j["architecture"] = c.architecture;
    j["torch_dtype"] = c.torch_dtype;
    j["disk_dtypes"] = r.disk_dtypes;
    j["key_layout"] = r.key_layout;
    j["shards"] = r.shards.size();
    j["tensors"] = r.tensors;
    j["parameters"] = r.parameters;
    j["parameters_config"] = r.parameters_config;
    j["bytes"] = r.bytes;
    j["text"] = {{"vocab_size", c.vocab_size},
                 {"hidden_size", c.hidden_size},
                 {"intermediate_size", c.intermediate_size},
                 {"num_hidden_layers", c.num_hidden_layers},
                 {"num_attention_heads", c.num_attention_heads},
                 {"num_key_value_heads", c.num_key_value_heads},
                 {"head_dim", c.head_dim},
                 {"max_position_embeddings", c.max_position_embeddings},
                 {"rope_theta", c.rope_theta},
                 {"rms_norm_eps", c.rms_norm_eps},
                 {"mrope_section", ids_json(c.mrope_section)},
                 {"tie_word_embeddings", c.tie_word_embeddings}};
    j["vision"] = {{"depth", v.depth},
                   {"hidden_size", v.hidden_size},
                   {"intermediate_size", v.intermediate_size},
                   {"num_heads", v.num_heads},
                   {"patch_size", v.patch_size},
                   {"temporal_patch_size", v.temporal_patch_size},
                   {"spatial_merge_size", v.spatial_merge_size},
                   {"window_size", v.window_size},
                   {"fullatt_block_indexes", ids_json(v.fullatt_block_indexes)},
                   {"out_hidden_size", v.out_hidden_size}};
    std::vector<int64_t> stops = r.has_generation_config && !r.generation.eos_token_ids.empty()
                                     ? r.generation.eos_token_ids
                                     : c.eos_token_ids;
    j["special_ids"] = {{"bos", c.bos_token_id},
                        {"pad", r.has_generation_config && r.generation.pad_token_id >= 0 ? r.generation.pad_token_id
                                                                                          : c.pad_token_id},
                        {"eos", ids_json(c.eos_token_ids)},
                        {"stop", ids_json(stops)},
                        {"image", c.image_token_id},
                        {"video", c.video_token_id},
                        {"vision_start", c.vision_start_token_id},
                        {"vision_end", c.vision_end_token_id}};
    j["torch"] = r.torch ? json(r.torch_version) : json(nullptr);
    return j.dump(2);
}

std::string model_info_text(const model_info_report& r) {
    const qwen_config& c = r.config;
    const qwen_vision_config& v = c.vision;
    char buf[2048];
    auto list = [](const std::vector<int64_t>& x) {
        std::string s;
        for (size_t i = 0; i < x.size(); ++i) s += (i ? "," : "") + std::to_string(x[i]);
        return s;
    };
    std::snprintf(buf, sizeof buf,
                  "%s: %s (%s)\n"
                  "  weights     %zu shard(s), %lld tensors, %lld parameters (config implies %lld), %.3f GB on disk, %s\n"
                  "  key layout  %s\n"
                  "  text        %lld layers, hidden %lld, intermediate %lld, heads %lld / kv %lld, head_dim %lld, "
                  "vocab %lld, context %lld, mrope_section [%s], rope_theta %g, %s embeddings\n"
                  "  vision      depth %lld, hidden %lld, intermediate %lld, heads %lld, patch %lld, merge %lld, "
                  "window %lld, full attention blocks [%s], out %lld\n"
                  "  special ids image %lld, vision_start %lld, vision_end %lld, eos [%s], pad %lld, bos %lld\n"
                  "  libtorch    %s\n",
                  r.dir.c_str(), c.architecture.empty() ? c.model_type.c_str() : c.architecture.c_str(),
                  c.torch_dtype.empty() ? "dtype not stated" : c.torch_dtype.c_str(), r.shards.size(),
                  (long long)r.tensors, (long long)r.parameters, (long long)r.parameters_config, double(r.bytes) / 1e9,
                  r.disk_dtypes.c_str(), r.key_layout.c_str(), (long long)c.num_hidden_layers,
                  (long long)c.hidden_size, (long long)c.intermediate_size, (long long)c.num_attention_heads,
                  (long long)c.num_key_value_heads, (long long)c.head_dim, (long long)c.vocab_size,
                  (long long)c.max_position_embeddings, list(c.mrope_section).c_str(), c.rope_theta,
                  c.tie_word_embeddings ? "tied" : "separate lm_head", (long long)v.depth, (long long)v.hidden_size,
                  (long long)v.intermediate_size, (long long)v.num_heads, (long long)v.patch_size,
                  (long long)v.spatial_merge_size, (long long)v.window_size, list(v.fullatt_block_indexes).c_str(),
                  (long long)v.out_hidden_size, (long long)c.image_token_id, (long long)c.vision_start_token_id,
                  (long long)c.vision_end_token_id, list(c.eos_token_ids).c_str(), (long long)c.pad_token_id,
                  (long long)c.bos_token_id,
                  r.torch ? r.torch_version.c_str() : "not built in (model forward/generate are off; see docs/reasoner.md)");
    return buf;
}

// ------------------------------------------------------------------------------------------------ prompt

result<tokenizer> model_load_tokenizer(const std::string& model_dir) {
    const std::string p = dir_of(model_dir) + "/tokenizer.json";
    auto text = native::file_read(p);
    if (!text) return file_error(errc::io_error, p, "cannot read the checkpoint's tokenizer.json");
    return tokenizer_load(*text, p);
}

result<prompt_build> model_build_prompt(const model_input_options& o, const qwen_config& cfg) {
    prompt_build b;
    std::vector<image_grid> grids;
    if (!o.pixels_in.empty()) {
        if (o.grid_thw.size() != 3)
            return make_error(errc::invalid_argument, "--pixels needs --grid T,H,W (in patches)", "grid");
        auto a = native::npy_read(o.pixels_in);
        if (!a) return a.error();
        if (a->descr != "<f4" || a->shape.size() != 2)
            return file_error(errc::unsupported, o.pixels_in, "pixel values must be float32 [patches, values]", "descr");
        reasoner::image_tensor im;
        im.rows = a->shape[0], im.cols = a->shape[1];
        im.pixel_values.assign(a->f32(), a->f32() + a->count());
        im.grid_t = o.grid_thw[0], im.grid_h = o.grid_thw[1], im.grid_w = o.grid_thw[2];
        b.grid_thw = o.grid_thw;
        grids.push_back({im.grid_t, im.grid_h, im.grid_w});
        b.input.images.push_back(std::move(im));
    } else if (!o.image.empty()) {
        auto pc = native::qwen_image_config_load_model(dir_of(o.model));
        if (!pc) return pc.error();
        auto rgb = native::rgb_image_load(o.image);
        if (!rgb) return rgb.error();
        auto pv = qwen_image_preprocess(*rgb, *pc);
        if (!pv) {
            error e = pv.error();
            if (e.file.empty()) e.file = o.image;
            return e;
        }
        if (pc->patch_size != cfg.vision.patch_size || pc->merge_size != cfg.vision.spatial_merge_size ||
            pc->temporal_patch_size != cfg.vision.temporal_patch_size)
            return file_error(errc::size_mismatch, dir_of(o.model) + "/preprocessor_config.json",
                              "patch_size / merge_size / temporal_patch_size disagree with config.json's vision_config",
                              "patch_size");
        reasoner::image_tensor im;
        im.rows = pv->rows, im.cols = pv->cols;
        im.grid_t = pv->grid_t, im.grid_h = pv->grid_h, im.grid_w = pv->grid_w;
        im.pixel_values = std::move(pv->data);
        b.grid_thw = {im.grid_t, im.grid_h, im.grid_w};
        grids.push_back({im.grid_t, im.grid_h, im.grid_w});
        b.input.images.push_back(std::move(im));
    }
    if (!o.ids_in.empty()) {
        auto text = native::file_read(o.ids_in);
        if (!text) return text.error();
        json j = json::parse(*text, nullptr, false);
        const json* a = &j;
        if (j.is_object() && j.contains("ids")) a = &j["ids"];
        if (!a->is_array()) return file_error(errc::wrong_type, o.ids_in, "must be {\"ids\": [...]} or a list of ids", "ids");
        if (!a->empty() && (*a)[0].is_array()) {
            for (size_t r = 0; r < a->size(); ++r) {
                std::vector<int64_t> row;
                if (!(*a)[r].is_array()) return file_error(errc::wrong_type, o.ids_in, "rows must be lists", "ids");
                for (const auto& x : (*a)[r]) {
                    if (!x.is_number_integer()) return file_error(errc::wrong_type, o.ids_in, "ids must be integers", "ids");
                    row.push_back(x.get<int64_t>());
                }
                b.batch_ids.push_back(std::move(row));
            }
            if (b.batch_ids.empty()) return file_error(errc::invalid_argument, o.ids_in, "no ids", "ids");
            b.input.ids = b.batch_ids[0];
            return b;
        }
        for (const auto& x : *a) {
            if (!x.is_number_integer()) return file_error(errc::wrong_type, o.ids_in, "ids must be integers", "ids");
            b.input.ids.push_back(x.get<int64_t>());
        }
        return b;
    }
    auto tok = model_load_tokenizer(o.model);
    if (!tok) return tok.error();
    std::vector<chat_item> items;
    if (!grids.empty()) items.push_back(chat_image());
    items.push_back(chat_text(o.prompt));
    auto ids = qwen_chat_encode(*tok, items, grids, cfg.vision.spatial_merge_size);
    if (!ids) {
        error e = ids.error();
        if (e.file.empty()) e.file = dir_of(o.model) + "/tokenizer.json";
        return e;
    }
    int32_t pad = tokenizer_token_id(*tok, "<|image_pad|>"), vs = tokenizer_token_id(*tok, "<|vision_start|>");
    if (!grids.empty() && (pad != cfg.image_token_id || vs != cfg.vision_start_token_id))
        return file_error(errc::size_mismatch, dir_of(o.model) + "/tokenizer.json",
                          "<|image_pad|> / <|vision_start|> ids (" + std::to_string(pad) + ", " + std::to_string(vs) +
                              ") differ from config.json's image_token_id / vision_start_token_id (" +
                              std::to_string(cfg.image_token_id) + ", " + std::to_string(cfg.vision_start_token_id) +
                              "): the tokenizer belongs to another model",
                          "added_tokens");
    b.input.ids.assign(ids->begin(), ids->end());
    return b;
}

// ------------------------------------------------------------------------------------------------ forward

result<model_forward_report> model_forward(const model_forward_options& o) {
    if (o.out.empty()) return make_error(errc::invalid_argument, "--out FILE.npy is required", "out");
    auto c = read_config(dir_of(o.model));
    if (!c) return c.error();
    auto pb = model_build_prompt(o, *c);
    if (!pb) return pb.error();
    model_forward_report r;
    r.ids = pb->input.ids;
    r.grid_thw = pb->grid_thw;
    if (!o.ids_out.empty()) {
        json j;
        j["ids"] = ids_json(r.ids);
        if (auto s = native::file_write_atomic(o.ids_out, j.dump() + "\n"); !s) return s.error();
    }
    reasoner::run_options ro;
    ro.device = o.device, ro.dtype = o.dtype, ro.threads = o.threads;
    auto t0 = std::chrono::steady_clock::now();
    auto m = reasoner::qwen_model::load(o.model, ro);
    if (!m) return m.error();
    auto t1 = std::chrono::steady_clock::now();
    auto logits = (*m)->forward_logits(pb->input);
    if (!logits) return logits.error();
    auto t2 = std::chrono::steady_clock::now();
    r.vocab = (*m)->config().vocab_size;
    r.load_s = std::chrono::duration<double>(t1 - t0).count();
    r.run_s = std::chrono::duration<double>(t2 - t1).count();
    if (auto s = native::npy_write_f32(o.out, logits->data(), {int64_t(r.ids.size()), r.vocab}); !s) return s.error();
    return r;
}

// ------------------------------------------------------------------------------------------------ generate

result<model_generate_report> model_generate(const model_generate_options& o) {
    auto c = read_config(dir_of(o.model));
    if (!c) return c.error();
    auto pb = model_build_prompt(o, *c);
    if (!pb) return pb.error();
    model_generate_report r;
    r.prompt_ids = pb->input.ids;
    reasoner::run_options ro;
    ro.device = o.device, ro.dtype = o.dtype, ro.threads = o.threads;
    auto t0 = std::chrono::steady_clock::now();
    auto m = reasoner::qwen_model::load(o.model, ro);
    if (!m) return m.error();
    auto t1 = std::chrono::steady_clock::now();
    std::vector<reasoner::prompt_input> batch(size_t(std::max(1, o.batch_copies)), pb->input);
    if (!pb->batch_ids.empty()) {
        batch.clear();
        for (const auto& row : pb->batch_ids) {
            batch.push_back(pb->input);
            batch.back().ids = row;
        }
    }
    auto g = (*m)->generate(batch, o.sample);
    if (!g) return g.error();
    auto t2 = std::chrono::steady_clock::now();
    r.outputs = std::move(*g);
    auto tok = model_load_tokenizer(o.model);
    for (const auto& g : r.outputs) {
        std::vector<int32_t> ids(g.ids.begin(), g.ids.end());
        r.texts.push_back(tok ? tokenizer_decode(*tok, ids, /*skip_special=*/true) : std::string());
    }
    r.load_s = std::chrono::duration<double>(t1 - t0).count();
    r.run_s = std::chrono::duration<double>(t2 - t1).count();
    return r;
}

}  // namespace aff::tasks
