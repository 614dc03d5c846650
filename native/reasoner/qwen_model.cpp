// qwen_model.cpp - the only translation unit that includes libtorch. See qwen_model.h.
// ref: huggingface/transformers src/transformers/models/qwen2_5_vl/modeling_qwen2_5_vl.py (v4.55 era):
// Qwen2_5_VisionPatchEmbed, Qwen2_5_VisionRotaryEmbedding, get_window_index, Qwen2_5_VLVisionBlock,
// Qwen2_5_VLPatchMerger, Qwen2RMSNorm, Qwen2_5_VLRotaryEmbedding, apply_multimodal_rotary_pos_emb,
// get_rope_index, Qwen2_5_VLDecoderLayer. Written from those semantics; no code copied.
#include "reasoner/qwen_model.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <torch/torch.h>
#include <torch/version.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "aff/safetensors.h"

namespace aff::reasoner {

using torch::Tensor;
namespace idx = torch::indexing;

bool torch_built() { return true; }
std::string torch_version() {
    return std::to_string(TORCH_VERSION_MAJOR) + "." + std::to_string(TORCH_VERSION_MINOR) + "." +
           std::to_string(TORCH_VERSION_PATCH);
}
std::string torch_missing_message() { return ""; }

namespace {

error file_error(errc code, const std::string& file, std::string msg, std::string field = {}) {
    error e = make_error(code, std::move(msg), std::move(field));
    e.file = file;
    return e;
}

bool read_text(const std::string& path, std::string& out) {
    std::ifstream f(path, std::ios::binary);
    if (!f) return false;
    std::ostringstream ss;
    ss << f.rdbuf();
    out = ss.str();
    return true;
}

bool file_exists(const std::string& p) {
    struct stat st;
    return ::stat(p.c_str(), &st) == 0;
}

// One mapped shard: the mapping lives only while the weights are being built.
struct mapped_file {
    std::string path;
    int fd = -1;
    void* base = nullptr;
    size_t size = 0;
    st_header header;
    ~mapped_file() {
        if (base && base != MAP_FAILED) ::munmap(base, size);
        if (fd >= 0) ::close(fd);
    }
};

result<std::unique_ptr<mapped_file>> map_shard(const std::string& path, const std::string& named_by) {
    auto m = std::make_unique<mapped_file>();
    m->path = path;
    m->fd = ::open(path.c_str(), O_RDONLY);
    if (m->fd < 0)
        return file_error(errc::io_error, path,
                          named_by.empty() ? "cannot open the weights file: " + std::string(std::strerror(errno))
                                           : "shard named by " + named_by + " cannot be opened (" +
                                                 std::strerror(errno) + "): copy the missing shard into the folder");
    struct stat st;
    if (::fstat(m->fd, &st) != 0) return file_error(errc::io_error, path, "cannot stat the file");
    m->size = size_t(st.st_size);
    if (m->size < 8) return file_error(errc::parse_error, path, "not a safetensors file: fewer than 8 bytes");
    m->base = ::mmap(nullptr, m->size, PROT_READ, MAP_PRIVATE, m->fd, 0);
    if (m->base == MAP_FAILED) return file_error(errc::io_error, path, "mmap failed: " + std::string(std::strerror(errno)));
    std::string_view all(static_cast<const char*>(m->base), m->size);
    auto n = st_header_length(all, m->size, path);
    if (!n) return n.error();
    auto h = st_header_parse(all.substr(0, size_t(8 + *n)), m->size, path);
    if (!h) return h.error();
    m->header = std::move(*h);
    return m;
}

// Both key layouts to one: "visual.*" and "model.*" (the original hub names).
// ref: Qwen2_5_VLForConditionalGeneration._checkpoint_conversion_mapping (transformers >= 4.52).
std::string normalise_key(const std::string& k) {
    if (k.rfind("model.visual.", 0) == 0) return k.substr(6);
    if (k.rfind("model.language_model.", 0) == 0) return "model." + k.substr(21);
    return k;
}

torch::Dtype torch_dtype_of(st_dtype d) {
    switch (d) {
        case st_dtype::f32: return torch::kFloat32;
        case st_dtype::f16: return torch::kFloat16;
        case st_dtype::bf16: return torch::kBFloat16;
        default: return torch::kFloat32;
    }
}

struct linear_w {
    Tensor w, b;  // b undefined when no bias
    Tensor operator()(const Tensor& x) const { return b.defined() ? torch::linear(x, w, b) : torch::linear(x, w); }
};

struct vision_block {
    Tensor norm1, norm2;
    linear_w qkv, proj, gate, up, down;
};
struct text_layer {
    Tensor in_norm, post_norm;
    linear_w q, k, v, o, gate, up, down;
};

Tensor rms_norm(const Tensor& x, const Tensor& w, double eps) {
    // ref: Qwen2RMSNorm: fp32 statistics, cast back to the input dtype, then the weight multiply.
    Tensor h = x.to(torch::kFloat32);
    h = h * torch::rsqrt(h.pow(2).mean(-1, true) + eps);
    return w * h.to(x.scalar_type());
}

Tensor rotate_half(const Tensor& x) {
    int64_t d = x.size(-1) / 2;
    return torch::cat({-x.narrow(-1, d, d), x.narrow(-1, 0, d)}, -1);
}

Tensor activation(const std::string& name, const Tensor& x) {
    if (name == "silu") return torch::silu(x);
    if (name == "gelu") return torch::gelu(x);
    if (name == "gelu_pytorch_tanh") return torch::gelu(x, "tanh");
    if (name == "quick_gelu") return x * torch::sigmoid(1.702 * x);
    return torch::relu(x);
}

// Attention with a boolean "may attend" mask; softmax in fp32 then back (HF's eager path).
// q [B, H, Lq, D], k/v [B, H, Lk, D], allowed broadcastable to [B, H, Lq, Lk] (undefined = all).
Tensor attention(const Tensor& q, const Tensor& k, const Tensor& v, const Tensor& allowed, double scale) {
#if TORCH_VERSION_MAJOR >= 2
    // libtorch 2.x on CUDA: the fused kernel. Its default scale is head_dim^-0.5, the scale every caller
    // here passes; the boolean mask means "may attend" as ours does. The CPU keeps HF's eager numerics.
    if (q.is_cuda()) {
        if (allowed.defined()) return at::scaled_dot_product_attention(q, k, v, allowed);
        return at::scaled_dot_product_attention(q, k, v);
    }
#endif
    Tensor s = torch::matmul(q, k.transpose(-1, -2)) * scale;
    if (allowed.defined()) s = s.masked_fill(allowed.logical_not(), -std::numeric_limits<float>::infinity());
    Tensor p = torch::softmax(s, -1, torch::kFloat32).to(q.scalar_type());
    return torch::matmul(p, v);
}

}  // namespace

struct qwen_model::impl {
    qwen_config cfg;
    qwen_generation_config gen;
    load_report rep;
    std::vector<int64_t> stops;
    int64_t pad_id = 0;
    torch::Device device{torch::kCPU};
    torch::Dtype dtype = torch::kFloat32;

    // vision
    Tensor patch_w;  // [D, C*T*P*P]
    std::vector<vision_block> vblocks;
    Tensor merger_ln;
    linear_w merger0, merger2;
    // text
    Tensor embed;
    std::vector<text_layer> layers;
    Tensor final_norm, lm_head;

    // ---------------------------------------------------------------- loading
    status load(const std::string& dir);
    // ---------------------------------------------------------------- vision
    Tensor vision_forward(const std::vector<const image_tensor*>& images);
    // ---------------------------------------------------------------- text
    // Runs the decoder over x [B, L, H] with positions [3, B, L] and "may attend" [B, 1, L, Lk];
    // with a cache, keys/values are written at [start, start+L).
    struct kv_cache {
        std::vector<Tensor> k, v;  // per layer [B, nkv, Lmax, hd]
        int64_t len = 0;
    };
    Tensor decoder(Tensor x, const Tensor& pos, const Tensor& allowed, kv_cache* cache);
    Tensor embed_inputs(const Tensor& ids, const std::vector<const image_tensor*>& images);
    // ref: Qwen2_5_VLModel.get_rope_index: positions [3, B, L] (padding keeps 1) and per-row deltas.
    void rope_index(const std::vector<std::vector<int64_t>>& ids, const std::vector<std::vector<int64_t>>& mask,
                    const std::vector<const image_tensor*>& images, Tensor& pos, std::vector<int64_t>& deltas);
    status check_prompt(const prompt_input& in, int64_t extra, const std::string& what);
};

qwen_model::qwen_model(std::unique_ptr<impl> p) : p_(std::move(p)) {}
qwen_model::~qwen_model() = default;
const qwen_config& qwen_model::config() const { return p_->cfg; }
const load_report& qwen_model::report() const { return p_->rep; }
const std::vector<int64_t>& qwen_model::stop_ids() const { return p_->stops; }
std::string qwen_model::device_name() const { return p_->device.str(); }

status qwen_model::impl::load(const std::string& dir_in) {
    std::string dir = dir_in;
    while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
    const std::string cfg_path = dir + "/config.json";
    std::string text;
    if (!read_text(cfg_path, text))
        return file_error(errc::io_error, cfg_path, "cannot read config.json: is --model a Hugging Face checkpoint folder?");
    auto c = qwen_config_parse(text, cfg_path);
    if (!c) return c.error();
    cfg = std::move(*c);
    const std::string gen_path = dir + "/generation_config.json";
    if (read_text(gen_path, text)) {
        auto g = qwen_generation_config_parse(text, gen_path);
        if (!g) return g.error();
        gen = std::move(*g);
    }
    stops = !gen.eos_token_ids.empty() ? gen.eos_token_ids : cfg.eos_token_ids;
    pad_id = gen.pad_token_id >= 0 ? gen.pad_token_id : cfg.pad_token_id >= 0 ? cfg.pad_token_id
                                                        : !stops.empty()       ? stops[0]
                                                                               : 0;
    for (const std::string& act : {cfg.hidden_act, cfg.vision.hidden_act})
        if (act != "silu" && act != "gelu" && act != "gelu_pytorch_tanh" && act != "quick_gelu")
            return file_error(errc::unsupported, cfg_path, "activation '" + act + "' is not supported", "hidden_act");

    // The expected tensors and their shapes, from the config alone.
    std::map<std::string, std::vector<int64_t>> want;
    const auto& v = cfg.vision;
    int64_t vd = v.hidden_size, vi = v.intermediate_size;
    want["visual.patch_embed.proj.weight"] = {vd, v.in_channels, v.temporal_patch_size, v.patch_size, v.patch_size};
    for (int64_t j = 0; j < v.depth; ++j) {
        std::string p = "visual.blocks." + std::to_string(j) + ".";
        want[p + "norm1.weight"] = {vd};
        want[p + "norm2.weight"] = {vd};
        want[p + "attn.qkv.weight"] = {3 * vd, vd};
        want[p + "attn.qkv.bias"] = {3 * vd};
        want[p + "attn.proj.weight"] = {vd, vd};
        want[p + "attn.proj.bias"] = {vd};
        for (const char* m : {"gate_proj", "up_proj"}) {
            want[p + "mlp." + m + ".weight"] = {vi, vd};
            want[p + "mlp." + m + ".bias"] = {vi};
        }
        want[p + "mlp.down_proj.weight"] = {vd, vi};
        want[p + "mlp.down_proj.bias"] = {vd};
    }
    int64_t md = vd * v.spatial_merge_size * v.spatial_merge_size;
    want["visual.merger.ln_q.weight"] = {vd};
    want["visual.merger.mlp.0.weight"] = {md, md};
    want["visual.merger.mlp.0.bias"] = {md};
    want["visual.merger.mlp.2.weight"] = {v.out_hidden_size, md};
    want["visual.merger.mlp.2.bias"] = {v.out_hidden_size};
    int64_t h = cfg.hidden_size, hd = cfg.head_dim, nh = cfg.num_attention_heads, kv = cfg.num_key_value_heads;
    want["model.embed_tokens.weight"] = {cfg.vocab_size, h};
    for (int64_t i = 0; i < cfg.num_hidden_layers; ++i) {
        std::string p = "model.layers." + std::to_string(i) + ".";
        want[p + "input_layernorm.weight"] = {h};
        want[p + "post_attention_layernorm.weight"] = {h};
        want[p + "self_attn.q_proj.weight"] = {nh * hd, h};
        want[p + "self_attn.q_proj.bias"] = {nh * hd};
        want[p + "self_attn.k_proj.weight"] = {kv * hd, h};
        want[p + "self_attn.k_proj.bias"] = {kv * hd};
        want[p + "self_attn.v_proj.weight"] = {kv * hd, h};
        want[p + "self_attn.v_proj.bias"] = {kv * hd};
        want[p + "self_attn.o_proj.weight"] = {h, nh * hd};
        want[p + "mlp.gate_proj.weight"] = {cfg.intermediate_size, h};
        want[p + "mlp.up_proj.weight"] = {cfg.intermediate_size, h};
        want[p + "mlp.down_proj.weight"] = {h, cfg.intermediate_size};
    }
    want["model.norm.weight"] = {h};
    if (!cfg.tie_word_embeddings) want["lm_head.weight"] = {cfg.vocab_size, h};

    // Shards: the index when there is one, else model.safetensors.
    std::vector<std::pair<std::string, std::string>> shard_files;  // path, named by
    const std::string index_path = dir + "/model.safetensors.index.json";
    if (read_text(index_path, text)) {
        auto ix = st_index_parse(text, index_path);
        if (!ix) return ix.error();
        for (const auto& s : ix->shards) shard_files.push_back({dir + "/" + s, index_path});
    } else if (file_exists(dir + "/model.safetensors")) {
        shard_files.push_back({dir + "/model.safetensors", ""});
    } else {
        return file_error(errc::io_error, dir,
                          "no model.safetensors.index.json and no model.safetensors: not a safetensors checkpoint folder");
    }
    for (const auto& [path, by] : shard_files)
        if (!file_exists(path))
            return file_error(errc::io_error, path,
                              "shard named by " + by + " is missing: copy it into the model folder (or re-download)");

    auto t0 = std::chrono::steady_clock::now();
    std::map<std::string, Tensor> got;
    std::set<std::string> disk_dtypes;
    for (const auto& [path, by] : shard_files) {
        auto m = map_shard(path, by);
        if (!m) return m.error();
        rep.shards.push_back(path);
        const char* base = static_cast<const char*>((*m)->base) + (*m)->header.data_start;
        long page = ::sysconf(_SC_PAGESIZE);
        for (const st_tensor& t : (*m)->header.tensors) {
            std::string key = normalise_key(t.name);
            if (key == "lm_head.weight" && cfg.tie_word_embeddings) {
                rep.ignored.push_back(t.name + " (tied to the embedding)");
                continue;
            }
            auto w = want.find(key);
            if (w == want.end()) {
                rep.ignored.push_back(t.name);
                continue;
            }
            if (got.count(key))
                return file_error(errc::duplicate_id, path, "tensor appears twice across the shards", t.name);
            if (t.dtype != st_dtype::f32 && t.dtype != st_dtype::f16 && t.dtype != st_dtype::bf16)
                return file_error(errc::wrong_type, path,
                                  "dtype " + t.dtype_name + " is not supported: weights must be F32, F16 or BF16",
                                  t.name);
            if (t.shape != w->second) {
                auto show = [](const std::vector<int64_t>& s) {
                    std::string r = "[";
                    for (size_t i = 0; i < s.size(); ++i) r += (i ? ", " : "") + std::to_string(s[i]);
                    return r + "]";
                };
                return file_error(errc::size_mismatch, path,
                                  "shape " + show(t.shape) + " but config.json implies " + show(w->second) +
                                      ": the weights do not belong to this config",
                                  t.name);
            }
            disk_dtypes.insert(t.dtype_name);
            const char* ptr = base + t.begin;
            Tensor src = torch::from_blob(const_cast<char*>(ptr), t.shape,
                                          torch::TensorOptions().dtype(torch_dtype_of(t.dtype)));
            // One copy, straight into the run dtype on the run device; the mapped pages are then dropped
            // so the mapping never holds a second full copy of the model.
            Tensor dst = src.to(torch::TensorOptions().device(device).dtype(dtype), false, /*copy=*/true);
            uintptr_t a0 = reinterpret_cast<uintptr_t>(ptr) & ~uintptr_t(page - 1);
            uintptr_t a1 = reinterpret_cast<uintptr_t>(ptr) + (t.end - t.begin);
            if (a1 > a0) ::madvise(reinterpret_cast<void*>(a0), a1 - a0, MADV_DONTNEED);
            rep.parameters += dst.numel();
            rep.bytes_on_disk += int64_t(t.end - t.begin);
            got[key] = dst;
        }
    }
    for (const auto& [key, shape] : want)
        if (!got.count(key)) {
            std::string where = shard_files.size() == 1 ? shard_files[0].first : index_path;
            return file_error(errc::missing_field, where,
                              "tensor is missing (looked for it under both key layouts: 'model.*'/'visual.*' and "
                              "'model.language_model.*'/'model.visual.*')",
                              key);
        }
    for (const auto& d : disk_dtypes) rep.disk_dtypes += (rep.disk_dtypes.empty() ? "" : "+") + d;

    auto take = [&](const std::string& k) { return got.at(k); };
    auto lin = [&](const std::string& p, bool bias) {
        linear_w l;
        l.w = take(p + ".weight");
        if (bias) l.b = take(p + ".bias");
        return l;
    };
    patch_w = take("visual.patch_embed.proj.weight").reshape({vd, -1});
    for (int64_t j = 0; j < v.depth; ++j) {
        std::string p = "visual.blocks." + std::to_string(j) + ".";
        vision_block b;
        b.norm1 = take(p + "norm1.weight");
        b.norm2 = take(p + "norm2.weight");
        b.qkv = lin(p + "attn.qkv", true);
        b.proj = lin(p + "attn.proj", true);
        b.gate = lin(p + "mlp.gate_proj", true);
        b.up = lin(p + "mlp.up_proj", true);
        b.down = lin(p + "mlp.down_proj", true);
        vblocks.push_back(std::move(b));
    }
    merger_ln = take("visual.merger.ln_q.weight");
    merger0 = lin("visual.merger.mlp.0", true);
    merger2 = lin("visual.merger.mlp.2", true);
    embed = take("model.embed_tokens.weight");
    for (int64_t i = 0; i < cfg.num_hidden_layers; ++i) {
        std::string p = "model.layers." + std::to_string(i) + ".";
        text_layer l;
        l.in_norm = take(p + "input_layernorm.weight");
        l.post_norm = take(p + "post_attention_layernorm.weight");
        l.q = lin(p + "self_attn.q_proj", true);
        l.k = lin(p + "self_attn.k_proj", true);
        l.v = lin(p + "self_attn.v_proj", true);
        l.o = lin(p + "self_attn.o_proj", false);
        l.gate = lin(p + "mlp.gate_proj", false);
        l.up = lin(p + "mlp.up_proj", false);
        l.down = lin(p + "mlp.down_proj", false);
        layers.push_back(std::move(l));
    }
    final_norm = take("model.norm.weight");
    lm_head = cfg.tie_word_embeddings ? embed : take("lm_head.weight");
    got.clear();
    rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return ok();
}

// ---------------------------------------------------------------------------------------------- vision

Tensor qwen_model::impl::vision_forward(const std::vector<const image_tensor*>& images) {
    const auto& v = cfg.vision;
    const int64_t sms = v.spatial_merge_size, unit = sms * sms, vhd = v.head_dim();
    std::vector<Tensor> pix;
    std::vector<int64_t> hpos, wpos, window_index, cu_window{0}, cu_full{0};
    int64_t index_base = 0;
    // ref: get_window_index: the window in merged tokens is window_size / merge / patch.
    const int64_t win = v.window_size / sms / v.patch_size;
    for (const image_tensor* im : images) {
        pix.push_back(torch::from_blob(const_cast<float*>(im->pixel_values.data()), {im->rows, im->cols}, torch::kFloat32));
        const int64_t t = im->grid_t, gh = im->grid_h, gw = im->grid_w;
        // rot_pos_emb: (h, w) of every patch in merge order (h/m, w/m, m, m).
        for (int64_t tt = 0; tt < t; ++tt)
            for (int64_t bh = 0; bh < gh / sms; ++bh)
                for (int64_t bw = 0; bw < gw / sms; ++bw)
                    for (int64_t ih = 0; ih < sms; ++ih)
                        for (int64_t iw = 0; iw < sms; ++iw) {
                            hpos.push_back(bh * sms + ih);
                            wpos.push_back(bw * sms + iw);
                        }
        const int64_t lh = gh / sms, lw = gw / sms;
        const int64_t pad_h = win - lh % win, pad_w = win - lw % win;  // a whole empty window when divisible
        const int64_t nwh = (lh + pad_h) / win, nww = (lw + pad_w) / win;
        for (int64_t tt = 0; tt < t; ++tt)
            for (int64_t wy = 0; wy < nwh; ++wy)
                for (int64_t wx = 0; wx < nww; ++wx) {
                    int64_t count = 0;
                    for (int64_t y = wy * win; y < (wy + 1) * win; ++y)
                        for (int64_t x = wx * win; x < (wx + 1) * win; ++x)
                            if (y < lh && x < lw) {
                                window_index.push_back(index_base + tt * lh * lw + y * lw + x);
                                ++count;
                            }
                    int64_t next = cu_window.back() + count * unit;
                    if (next != cu_window.back()) cu_window.push_back(next);  // unique_consecutive
                }
        index_base += t * lh * lw;
        for (int64_t tt = 0; tt < t; ++tt) cu_full.push_back(cu_full.back() + gh * gw);
    }
    Tensor x = torch::cat(pix, 0).to(device).to(dtype);
    const int64_t n = x.size(0);
    x = torch::linear(x, patch_w);  // Conv3d with kernel == stride == the patch: one matmul
    // 2-D rotary in fp32: inv_freq over vhd/2 dims, h angles then w angles, duplicated (NeoX halves).
    const int64_t rdim = vhd / 2;
    Tensor inv = 1.0 / torch::pow(10000.0, torch::arange(0, rdim, 2, torch::kInt64).to(torch::kFloat32) / double(rdim));
    Tensor hp = torch::tensor(hpos, torch::kInt64).to(torch::kFloat32);
    Tensor wp = torch::tensor(wpos, torch::kInt64).to(torch::kFloat32);
    Tensor rot = torch::cat({torch::outer(hp, inv), torch::outer(wp, inv)}, 1);  // [n, vhd/2]
    Tensor widx = torch::tensor(window_index, torch::kInt64);
    x = x.view({n / unit, unit, -1}).index_select(0, widx.to(device)).view({n, -1});
    rot = rot.view({n / unit, unit, -1}).index_select(0, widx).view({n, -1});
    Tensor emb = torch::cat({rot, rot}, -1).to(device);
    Tensor cosv = emb.cos().unsqueeze(1), sinv = emb.sin().unsqueeze(1);  // [n, 1, vhd] fp32
    std::set<int64_t> full(v.fullatt_block_indexes.begin(), v.fullatt_block_indexes.end());
    const double scale = 1.0 / std::sqrt(double(vhd));
    for (size_t j = 0; j < vblocks.size(); ++j) {
        const vision_block& b = vblocks[j];
        const std::vector<int64_t>& cu = full.count(int64_t(j)) ? cu_full : cu_window;
        Tensor hs = rms_norm(x, b.norm1, 1e-6);  // ref: Qwen2_5_VLVisionBlock norm eps 1e-6
        Tensor qkv = b.qkv(hs).view({n, 3, v.num_heads, vhd}).permute({1, 0, 2, 3});
        Tensor q = qkv[0].to(torch::kFloat32), k = qkv[1].to(torch::kFloat32), val = qkv[2];
        q = (q * cosv + rotate_half(q) * sinv).to(dtype);
        k = (k * cosv + rotate_half(k) * sinv).to(dtype);
        std::vector<Tensor> outs;
        for (size_t s = 0; s + 1 < cu.size(); ++s) {
            int64_t a = cu[s], len = cu[s + 1] - cu[s];
            Tensor qs = q.narrow(0, a, len).transpose(0, 1).unsqueeze(0);  // [1, H, len, D]
            Tensor ks = k.narrow(0, a, len).transpose(0, 1).unsqueeze(0);
            Tensor vs = val.narrow(0, a, len).transpose(0, 1).unsqueeze(0);
            outs.push_back(attention(qs, ks, vs, Tensor(), scale).squeeze(0).transpose(0, 1).reshape({len, -1}));
        }
        x = x + b.proj(torch::cat(outs, 0));
        hs = rms_norm(x, b.norm2, 1e-6);
        x = x + b.down(activation(v.hidden_act, b.gate(hs)) * b.up(hs));
    }
    // Patch merger: RMSNorm, 2x2 groups concatenated, Linear -> exact GELU -> Linear.
    Tensor m = rms_norm(x, merger_ln, 1e-6).view({-1, v.hidden_size * unit});
    m = merger2(torch::gelu(merger0(m)));
    return m.index_select(0, torch::argsort(widx).to(device));
}

// ---------------------------------------------------------------------------------------------- text

Tensor qwen_model::impl::embed_inputs(const Tensor& ids, const std::vector<const image_tensor*>& images) {
    Tensor x = torch::embedding(embed, ids.to(device));
    if (!images.empty()) {
        Tensor feats = vision_forward(images).to(x.scalar_type());
        Tensor mask = (ids.to(device) == cfg.image_token_id).unsqueeze(-1).expand_as(x);
        x = x.masked_scatter(mask, feats);
    }
    return x;
}

void qwen_model::impl::rope_index(const std::vector<std::vector<int64_t>>& ids,
                                  const std::vector<std::vector<int64_t>>& mask,
                                  const std::vector<const image_tensor*>& images, Tensor& pos,
                                  std::vector<int64_t>& deltas) {
    const int64_t B = int64_t(ids.size()), L = int64_t(ids[0].size()), sms = cfg.vision.spatial_merge_size;
    pos = torch::ones({3, B, L}, torch::kInt64);
    auto acc = pos.accessor<int64_t, 3>();
    deltas.assign(size_t(B), 0);
    size_t image_i = 0;
    for (int64_t b = 0; b < B; ++b) {
        std::vector<int64_t> where, tok;
        for (int64_t l = 0; l < L; ++l)
            if (mask[size_t(b)][size_t(l)]) where.push_back(l), tok.push_back(ids[size_t(b)][size_t(l)]);
        std::vector<std::array<int64_t, 3>> p;
        p.reserve(tok.size());
        int64_t next = 0;  // max position so far + 1
        size_t i = 0;
        while (i < tok.size()) {
            bool image_start = tok[i] == cfg.image_token_id && i > 0 && tok[i - 1] == cfg.vision_start_token_id &&
                               image_i < images.size();
            if (!image_start) {
                p.push_back({next, next, next});
                ++next, ++i;
                continue;
            }
            const image_tensor* im = images[image_i++];
            int64_t gt = im->grid_t, gh = im->grid_h / sms, gw = im->grid_w / sms, mx = next;
            for (int64_t t = 0; t < gt; ++t)
                for (int64_t y = 0; y < gh; ++y)
                    for (int64_t x = 0; x < gw; ++x) {
                        // images: the t axis is 0 (second_per_grid_t = 0); h and w are row and column.
                        p.push_back({next, next + y, next + x});
                        mx = std::max({mx, next + y, next + x});
                    }
            i += size_t(gt * gh * gw);
            next = mx + 1;
        }
        int64_t mx = -1;
        for (size_t j = 0; j < p.size() && j < where.size(); ++j)
            for (int a = 0; a < 3; ++a) {
                acc[a][b][where[j]] = p[j][size_t(a)];
                mx = std::max(mx, p[j][size_t(a)]);
            }
        deltas[size_t(b)] = mx + 1 - L;
    }
}

Tensor qwen_model::impl::decoder(Tensor x, const Tensor& pos, const Tensor& allowed, kv_cache* cache) {
    const int64_t B = x.size(0), L = x.size(1), nh = cfg.num_attention_heads, kvh = cfg.num_key_value_heads,
                  hd = cfg.head_dim, group = nh / kvh;
    // M-RoPE: frequency k takes its position from axis t, h or w by mrope_section; angles in fp32, cos/sin
    // cast to the activation dtype (ref: Qwen2_5_VLRotaryEmbedding, apply_multimodal_rotary_pos_emb).
    Tensor inv = 1.0 / torch::pow(cfg.rope_theta, torch::arange(0, hd, 2, torch::kInt64).to(torch::kFloat32) / double(hd));
    std::vector<Tensor> parts;
    int64_t off = 0;
    for (int a = 0; a < 3; ++a) {
        int64_t n = cfg.mrope_section[size_t(a)];
        Tensor p = pos[a].to(torch::kFloat32).unsqueeze(-1);  // [B, L, 1]
        parts.push_back(p * inv.narrow(0, off, n));
        off += n;
    }
    Tensor ang = torch::cat(parts, -1);  // [B, L, hd/2]
    Tensor emb = torch::cat({ang, ang}, -1).to(device);
    Tensor cosv = emb.cos().to(dtype).unsqueeze(1), sinv = emb.sin().to(dtype).unsqueeze(1);  // [B, 1, L, hd]
    const double scale = 1.0 / std::sqrt(double(hd));
    const int64_t start = cache ? cache->len : 0;
    for (size_t li = 0; li < layers.size(); ++li) {
        const text_layer& l = layers[li];
        Tensor hs = rms_norm(x, l.in_norm, cfg.rms_norm_eps);
        Tensor q = l.q(hs).view({B, L, nh, hd}).transpose(1, 2);
        Tensor k = l.k(hs).view({B, L, kvh, hd}).transpose(1, 2);
        Tensor v = l.v(hs).view({B, L, kvh, hd}).transpose(1, 2);
        q = q * cosv + rotate_half(q) * sinv;
        k = k * cosv + rotate_half(k) * sinv;
        if (cache) {
            cache->k[li].narrow(2, start, L).copy_(k);
            cache->v[li].narrow(2, start, L).copy_(v);
            k = cache->k[li].narrow(2, 0, start + L);
            v = cache->v[li].narrow(2, 0, start + L);
        }
        if (group > 1) {
            k = k.repeat_interleave(group, 1);
            v = v.repeat_interleave(group, 1);
        }
        Tensor o = attention(q, k, v, allowed, scale).transpose(1, 2).reshape({B, L, nh * hd});
        x = x + l.o(o);
        hs = rms_norm(x, l.post_norm, cfg.rms_norm_eps);
        x = x + l.down(activation(cfg.hidden_act, l.gate(hs)) * l.up(hs));
    }
    if (cache) cache->len = start + L;
    return rms_norm(x, final_norm, cfg.rms_norm_eps);
}

status qwen_model::impl::check_prompt(const prompt_input& in, int64_t extra, const std::string& what) {
    if (in.ids.empty()) return make_error(errc::invalid_argument, what + ": the prompt has no tokens");
    const int64_t sms = cfg.vision.spatial_merge_size, cols = cfg.vision.in_channels * cfg.vision.temporal_patch_size *
                                                                  cfg.vision.patch_size * cfg.vision.patch_size;
    int64_t want = 0;
    for (const auto& im : in.images) {
        if (im.grid_h % sms || im.grid_w % sms || im.grid_t < 1 || im.rows != im.grid_t * im.grid_h * im.grid_w ||
            im.cols != cols || int64_t(im.pixel_values.size()) != im.rows * im.cols)
            return make_error(errc::size_mismatch, what + ": image patches do not match grid_thw and the vision config (" +
                                                       std::to_string(cols) + " values per patch)");
        want += im.rows / (sms * sms);
    }
    int64_t pads = 0;
    for (int64_t t : in.ids) {
        if (t < 0 || t >= cfg.vocab_size)
            return make_error(errc::invalid_argument, what + ": token id " + std::to_string(t) +
                                                          " is outside the vocabulary (vocab_size " +
                                                          std::to_string(cfg.vocab_size) + " in " + cfg.file + ")");
        pads += t == cfg.image_token_id;
    }
    if (pads != want)
        return make_error(errc::size_mismatch, what + ": the prompt has " + std::to_string(pads) +
                                                   " image tokens but the images give " + std::to_string(want) + " features");
    int64_t total = int64_t(in.ids.size()) + extra;
    if (cfg.max_position_embeddings > 0 && total > cfg.max_position_embeddings) {
        error e = make_error(errc::invalid_argument,
                             what + ": " + std::to_string(in.ids.size()) + " prompt tokens" +
                                 (extra ? " + " + std::to_string(extra) + " new tokens" : std::string()) +
                                 " exceed the model's context of " + std::to_string(cfg.max_position_embeddings) +
                                 " tokens: shorten the prompt, use a smaller image or fewer new tokens",
                             "max_position_embeddings");
        e.file = cfg.file;
        return e;
    }
    return ok();
}

// ---------------------------------------------------------------------------------------------- public

result<std::unique_ptr<qwen_model>> qwen_model::load(const std::string& dir, const run_options& o) {
    auto p = std::make_unique<impl>();
    if (o.dtype == "fp32" || o.dtype == "float32") p->dtype = torch::kFloat32;
    else if (o.dtype == "bf16" || o.dtype == "bfloat16") p->dtype = torch::kBFloat16;
    else if (o.dtype == "fp16" || o.dtype == "float16") p->dtype = torch::kFloat16;
    else return make_error(errc::invalid_argument, "--dtype must be fp32, bf16 or fp16 (got '" + o.dtype + "')", "dtype");
    try {
        if (o.device == "cpu") {
            p->device = torch::Device(torch::kCPU);
        } else if (o.device.rfind("cuda", 0) == 0) {
            if (!torch::cuda::is_available())
                return make_error(errc::unsupported,
                                  "--device " + o.device + ": this libtorch (" + torch_version() +
                                      ") sees no CUDA device; build against a CUDA PyTorch's libtorch (docs/reasoner.md)",
                                  "device");
            p->device = torch::Device(o.device);
        } else {
            return make_error(errc::invalid_argument, "--device must be cpu, cuda or cuda:N (got '" + o.device + "')", "device");
        }
        if (p->device.is_cpu() && p->dtype == torch::kFloat16)
            return make_error(errc::unsupported, "--dtype fp16 is not supported on the CPU: use fp32 or bf16", "dtype");
        at::set_num_threads(o.threads > 0 ? o.threads : int(std::max(1u, std::thread::hardware_concurrency())));
        torch::NoGradGuard ng;
        if (auto s = p->load(dir); !s) return s.error();
    } catch (const std::exception& e) {
        return make_error(errc::io_error, std::string("libtorch failed while loading: ") + e.what());
    }
    return std::unique_ptr<qwen_model>(new qwen_model(std::move(p)));
}

result<std::vector<float>> qwen_model::forward_logits(const prompt_input& in) {
    if (auto s = p_->check_prompt(in, 0, "model forward"); !s) return s.error();
    try {
        torch::NoGradGuard ng;
        std::vector<const image_tensor*> images;
        for (const auto& im : in.images) images.push_back(&im);
        const int64_t L = int64_t(in.ids.size());
        Tensor ids = torch::tensor(in.ids, torch::kInt64).view({1, L});
        Tensor pos;
        std::vector<int64_t> deltas;
        p_->rope_index({in.ids}, {std::vector<int64_t>(size_t(L), 1)}, images, pos, deltas);
        Tensor allowed = torch::ones({L, L}, torch::kBool).tril().to(p_->device).view({1, 1, L, L});
        Tensor hs = p_->decoder(p_->embed_inputs(ids, images), pos.to(p_->device), allowed, nullptr);
        Tensor logits = torch::linear(hs, p_->lm_head).to(torch::kCPU, torch::kFloat32).contiguous().view({L, -1});
        std::vector<float> out(size_t(logits.numel()));
        std::memcpy(out.data(), logits.data_ptr<float>(), out.size() * sizeof(float));
        return out;
    } catch (const std::exception& e) {
        return make_error(errc::io_error, std::string("libtorch failed in the forward pass: ") + e.what());
    }
}

namespace {
// HF warper order: temperature, top-k, top-p; then one draw.
int64_t pick_token(const Tensor& logits_row, const sample_options& o, std::mt19937_64& rng) {
    if (o.temperature <= 0) return logits_row.argmax().item<int64_t>();
    Tensor z = logits_row.to(torch::kFloat64) / o.temperature;
    const double ninf = -std::numeric_limits<double>::infinity();
    if (o.top_k > 0 && o.top_k < z.size(0)) {
        double kth = std::get<0>(z.topk(o.top_k)).index({o.top_k - 1}).item<double>();
        z = z.masked_fill(z < kth, ninf);
    }
    if (o.top_p < 1.0) {
        auto [sorted, order] = z.sort(0, /*descending=*/false);
        Tensor cum = sorted.softmax(0).cumsum(0);
        Tensor remove = cum <= (1.0 - o.top_p);
        remove.index_put_({-1}, false);  // keep at least one
        z = z.index_put({order.index({remove})}, torch::full({}, ninf, z.options()));
    }
    Tensor p = z.softmax(0).contiguous();
    const double* pp = p.data_ptr<double>();
    double u = std::uniform_real_distribution<double>(0.0, 1.0)(rng), acc = 0;
    int64_t last = 0;
    for (int64_t i = 0; i < p.size(0); ++i) {
        if (pp[i] <= 0) continue;
        last = i;
        acc += pp[i];
        if (u < acc) return i;
    }
    return last;
}
}  // namespace

result<std::vector<generation>> qwen_model::generate(const std::vector<prompt_input>& batch, const sample_options& o) {
    if (batch.empty()) return std::vector<generation>{};
    if (o.max_new_tokens < 1) return make_error(errc::invalid_argument, "--max-new-tokens must be at least 1", "max_new_tokens");
    for (size_t b = 0; b < batch.size(); ++b)
        if (auto s = p_->check_prompt(batch[b], o.max_new_tokens, "prompt " + std::to_string(b)); !s) return s.error();
    try {
        torch::NoGradGuard ng;
        impl& m = *p_;
        const int64_t B = int64_t(batch.size());
        int64_t Lp = 0;
        for (const auto& in : batch) Lp = std::max(Lp, int64_t(in.ids.size()));
        // Left padding: pads first, then the prompt.
        std::vector<std::vector<int64_t>> ids(static_cast<size_t>(B)), mask(static_cast<size_t>(B));
        std::vector<const image_tensor*> images;
        for (int64_t b = 0; b < B; ++b) {
            const auto& in = batch[size_t(b)];
            int64_t pad = Lp - int64_t(in.ids.size());
            ids[size_t(b)].assign(size_t(pad), m.pad_id);
            mask[size_t(b)].assign(size_t(pad), 0);
            ids[size_t(b)].insert(ids[size_t(b)].end(), in.ids.begin(), in.ids.end());
            mask[size_t(b)].insert(mask[size_t(b)].end(), in.ids.size(), 1);
            for (const auto& im : in.images) images.push_back(&im);
        }
        Tensor pos;
        std::vector<int64_t> deltas;
        m.rope_index(ids, mask, images, pos, deltas);
        const int64_t Lmax = Lp + o.max_new_tokens;
        std::vector<int64_t> flat_mask;
        std::vector<int64_t> flat_ids;
        for (int64_t b = 0; b < B; ++b) {
            flat_mask.insert(flat_mask.end(), mask[size_t(b)].begin(), mask[size_t(b)].end());
            flat_mask.insert(flat_mask.end(), size_t(o.max_new_tokens), 0);
            flat_ids.insert(flat_ids.end(), ids[size_t(b)].begin(), ids[size_t(b)].end());
        }
        Tensor mask_t = torch::tensor(flat_mask, torch::kInt64).view({B, Lmax}).to(torch::kBool);
        // allowed[b, q, j] = key j is not padding and j <= q; a padding query may see itself (no NaN rows).
        auto allowed_for = [&](int64_t q0, int64_t Lq, int64_t Lk) {
            Tensor keys = mask_t.narrow(1, 0, Lk).view({B, 1, 1, Lk});
            Tensor qi = torch::arange(q0, q0 + Lq, torch::kInt64).view({1, 1, Lq, 1});
            Tensor kj = torch::arange(0, Lk, torch::kInt64).view({1, 1, 1, Lk});
            return ((keys & (kj <= qi)) | (kj == qi)).to(m.device);
        };
        Tensor ids_t = torch::tensor(flat_ids, torch::kInt64).view({B, Lp});
        Tensor embeds = m.embed_inputs(ids_t, images);  // prompt embeddings (vision run once)

        impl::kv_cache cache;
        if (o.use_cache) {
            auto opt = torch::TensorOptions().device(m.device).dtype(m.dtype);
            for (size_t li = 0; li < m.layers.size(); ++li) {
                cache.k.push_back(torch::zeros({B, m.cfg.num_key_value_heads, Lmax, m.cfg.head_dim}, opt));
                cache.v.push_back(torch::zeros({B, m.cfg.num_key_value_heads, Lmax, m.cfg.head_dim}, opt));
            }
        }
        std::vector<std::mt19937_64> rngs;
        for (int64_t b = 0; b < B; ++b)
            rngs.emplace_back(size_t(b) < o.row_seeds.size() ? o.row_seeds[size_t(b)] : o.seed + uint64_t(b));
        std::vector<generation> out(static_cast<size_t>(B));
        std::vector<bool> done(static_cast<size_t>(B), false);
        std::set<int64_t> stop(m.stops.begin(), m.stops.end());
        std::vector<Tensor> new_embeds;  // recompute mode: the generated tokens' embeddings
        Tensor hs = m.decoder(embeds, pos.to(m.device), allowed_for(0, Lp, Lp), o.use_cache ? &cache : nullptr);
        Tensor last = torch::linear(hs.select(1, Lp - 1), m.lm_head).to(torch::kCPU, torch::kFloat32);
        for (int64_t step = 0; step < o.max_new_tokens; ++step) {
            Tensor next = torch::empty({B, 1}, torch::kInt64);
            for (int64_t b = 0; b < B; ++b) {
                int64_t t = m.pad_id;
                if (!done[size_t(b)]) {
                    t = pick_token(last[b], o, rngs[size_t(b)]);
                    out[size_t(b)].ids.push_back(t);
                    if (stop.count(t)) done[size_t(b)] = true, out[size_t(b)].stopped = true;
                }
                next[b][0] = t;
            }
            if (std::all_of(done.begin(), done.end(), [](bool d) { return d; }) || step + 1 == o.max_new_tokens) break;
            const int64_t cur = Lp + step;  // index of the token just chosen
            mask_t.narrow(1, cur, 1).fill_(true);
            // Decoding positions: cache position + the row's rope delta, the same on all three axes.
            Tensor npos = torch::empty({3, B, 1}, torch::kInt64);
            for (int64_t b = 0; b < B; ++b)
                for (int a = 0; a < 3; ++a) npos[a][b][0] = cur + deltas[size_t(b)];
            Tensor e = torch::embedding(m.embed, next.to(m.device));
            if (o.use_cache) {
                hs = m.decoder(e, npos.to(m.device), allowed_for(cur, 1, cur + 1), &cache);
                last = torch::linear(hs.select(1, 0), m.lm_head).to(torch::kCPU, torch::kFloat32);
            } else {
                new_embeds.push_back(e);
                pos = torch::cat({pos, npos}, 2);
                std::vector<Tensor> all{embeds};
                all.insert(all.end(), new_embeds.begin(), new_embeds.end());
                Tensor x = torch::cat(all, 1);
                hs = m.decoder(x, pos.to(m.device), allowed_for(0, cur + 1, cur + 1), nullptr);
                last = torch::linear(hs.select(1, cur), m.lm_head).to(torch::kCPU, torch::kFloat32);
            }
        }
        return out;
    } catch (const std::exception& e) {
        return make_error(errc::io_error, std::string("libtorch failed while generating: ") + e.what());
    }
}

}  // namespace aff::reasoner
