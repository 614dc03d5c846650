// model.cpp - see model.h.
#include "tasks/model.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <set>

#include "aff/safetensors.h"
#include "io/files.h"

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

// A float32 .npy reader for the test-only --pixels input: a C-order '<f4' 2-D array.
result<std::vector<float>> npy_read_f32(const std::string& path, int64_t& rows, int64_t& cols) {
    auto data = native::file_read(path);
    if (!data) return data.error();
    const std::string& s = *data;
    if (s.size() < 10 || s.compare(0, 6, "\x93NUMPY") != 0) return file_error(errc::parse_error, path, "not a .npy file");
    int major = uint8_t(s[6]);
    size_t hl = major == 1 ? size_t(uint8_t(s[8])) | size_t(uint8_t(s[9])) << 8
                           : size_t(uint8_t(s[8])) | size_t(uint8_t(s[9])) << 8 | size_t(uint8_t(s[10])) << 16 |
                                 size_t(uint8_t(s[11])) << 24;
    size_t start = (major == 1 ? 10 : 12) + hl;
    std::string hdr = s.substr(major == 1 ? 10 : 12, hl);
    if (hdr.find("'<f4'") == std::string::npos || hdr.find("'fortran_order': False") == std::string::npos)
        return file_error(errc::unsupported, path, "pixel values must be a C-order float32 ('<f4') array", "descr");
    auto sh = hdr.find("'shape': (");
    if (sh == std::string::npos) return file_error(errc::parse_error, path, "no shape in the .npy header", "shape");
    if (std::sscanf(hdr.c_str() + sh + 10, "%ld, %ld", &rows, &cols) != 2)
        return file_error(errc::parse_error, path, "pixel values must be 2-D [patches, values]", "shape");
    if (s.size() - start != size_t(rows * cols) * 4)
        return file_error(errc::size_mismatch, path, "the data does not match the shape");
    std::vector<float> out(size_t(rows * cols));
    std::memcpy(out.data(), s.data() + start, out.size() * 4);
    return out;
}

}  // namespace

status npy_write_f32(const std::string& path, const float* data, int64_t rows, int64_t cols) {
    std::string hdr = "{'descr': '<f4', 'fortran_order': False, 'shape': (" + std::to_string(rows) + ", " +
                      std::to_string(cols) + "), }";
    size_t total = 10 + hdr.size() + 1;
    hdr.append((64 - total % 64) % 64, ' ');
    hdr += '\n';
    std::string out = "\x93NUMPY";
    out += char(1);
    out += char(0);
    out += char(hdr.size() & 0xff);
    out += char(hdr.size() >> 8);
    out += hdr;
    out.append(reinterpret_cast<const char*>(data), size_t(rows * cols) * sizeof(float));
    return native::file_write_atomic(path, out);
}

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

result<prompt_build> model_build_prompt(const model_input_options& o, const qwen_config& cfg) {
    prompt_build b;
    const qwen_vision_config& v = cfg.vision;
    if (!o.pixels_in.empty()) {
        if (o.grid_thw.size() != 3)
            return make_error(errc::invalid_argument, "--pixels needs --grid T,H,W (in patches)", "grid");
        reasoner::image_tensor im;
        auto px = npy_read_f32(o.pixels_in, im.rows, im.cols);
        if (!px) return px.error();
        im.pixel_values = std::move(*px);
        im.grid_t = o.grid_thw[0], im.grid_h = o.grid_thw[1], im.grid_w = o.grid_thw[2];
        b.grid_thw = o.grid_thw;
        b.input.images.push_back(std::move(im));
    } else if (!o.image.empty()) {
        return make_error(errc::unsupported, "--image needs the image processor (engine/include/aff/image_processor.h)");
    }
    if (!o.ids_in.empty()) {
        auto text = native::file_read(o.ids_in);
        if (!text) return text.error();
        json j = json::parse(*text, nullptr, false);
        const json* a = &j;
        if (j.is_object() && j.contains("ids")) a = &j["ids"];
        if (!a->is_array()) return file_error(errc::wrong_type, o.ids_in, "must be {\"ids\": [...]} or a list of ids", "ids");
        for (const auto& x : *a) {
            if (!x.is_number_integer()) return file_error(errc::wrong_type, o.ids_in, "ids must be integers", "ids");
            b.input.ids.push_back(x.get<int64_t>());
        }
        return b;
    }
    (void)v;
    return make_error(errc::unsupported, "--prompt needs the tokenizer (engine/include/aff/tokenizer.h); pass --ids FILE");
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
    if (auto s = npy_write_f32(o.out, logits->data(), int64_t(r.ids.size()), r.vocab); !s) return s.error();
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
    auto g = (*m)->generate(batch, o.sample);
    if (!g) return g.error();
    auto t2 = std::chrono::steady_clock::now();
    r.outputs = std::move(*g);
    for (size_t i = 0; i < r.outputs.size(); ++i) r.texts.push_back("");
    r.load_s = std::chrono::duration<double>(t1 - t0).count();
    r.run_s = std::chrono::duration<double>(t2 - t1).count();
    return r;
}

}  // namespace aff::tasks
