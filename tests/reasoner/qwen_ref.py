#!/usr/bin/env python3
"""An independent NumPy reference of Qwen2.5-VL's forward pass, for the C++ parity tests.

    python3 tests/reasoner/qwen_ref.py --model DIR --ids ids.json [--image IMG] --out logits.npy
    python3 tests/reasoner/qwen_ref.py --model DIR --ids ids.json [--image IMG] --generate N [--gen-out g.json]

Needs Debian's python3 with python3-numpy and python3-pil only. It is a transcription, written for this
project and reviewed step by step against Hugging Face transformers' code (the class or function each
part follows is named in its docstring):
- src/transformers/models/qwen2_vl/image_processing_qwen2_vl.py (smart_resize, Qwen2VLImageProcessor.
  _preprocess), with transformers' image_transforms.convert_to_rgb / rescale / normalize / resize (PIL);
- src/transformers/models/qwen2_5_vl/modeling_qwen2_5_vl.py (stored version 00b676f8, v4.55-era):
  Qwen2_5_VisionPatchEmbed, Qwen2_5_VisionRotaryEmbedding, rot_pos_emb, get_window_index,
  Qwen2_5_VisionTransformerPretrainedModel.forward, Qwen2_5_VLVisionBlock / Qwen2_5_VLVisionAttention,
  Qwen2RMSNorm, Qwen2_5_VLMLP, Qwen2_5_VLPatchMerger, Qwen2_5_VLModel.get_rope_index and forward (the
  masked scatter of the image features, the decode-time rope deltas), Qwen2_5_VLRotaryEmbedding,
  apply_multimodal_rotary_pos_emb, Qwen2_5_VLAttention with eager_attention_forward, Qwen2MLP,
  Qwen2_5_VLDecoderLayer, Qwen2_5_VLTextModel, and the lm_head of Qwen2_5_VLForConditionalGeneration.

Precision: the image processor's output is float32 exactly as the HF processor computes it (float64
rescale, then float32 normalise). Everything after it runs in float64, from the checkpoint's values
(F32, or BF16/F16 widened exactly). Where HF computes a rotary angle in float32 (inv_freq and the
position x inv_freq product, both the vision and the text rotary), we round it to float32 the same way,
since at positions of a few hundred that rounding (~1e-5 rad) is what a float32 implementation sees; the
cos/sin of those angles are float64. A float32 implementation should agree with these logits to about
1e-5; the tests allow 1e-4.

The input ids come from a file (as `affordance model forward --ids-out` writes them: {"ids": [...]} or
a bare list; a list of lists is a left-padded batch whose padding is the pad id of generation_config.json
and whose rows are compared as a batch); the image-pad run must have exactly grid_t*grid_h*grid_w/4 ids.
Logits are written as float32 .npy, [sequence, vocab] (a batch: [batch, sequence, vocab]).

Also here: `--emulate bf16` (round where transformers' bf16 run rounds, to size the bf16 tolerance; not a
parity target), bpe_encode_ascii() and chat_prompt() (an independent encoder for the tiny checkpoints'
tokenizer.json on ASCII text, and the chat template's text, so tests know the ids the CLI must produce).
"""
import argparse
import json
import math
import os
import struct
import sys

import numpy as np

F64 = np.float64

# ---------------------------------------------------------------------------------------------------------
# Checkpoint reading (safetensors: 8-byte LE header length, JSON header, little-endian C-order data)


def _widen(raw, dtype, shape):
    if dtype == "F32":
        a = np.frombuffer(raw, dtype="<f4")
    elif dtype == "BF16":  # bfloat16 is the top half of a float32: widen by a 16-bit shift, exactly
        a = (np.frombuffer(raw, dtype="<u2").astype(np.uint32) << 16).view(np.float32)
    elif dtype == "F16":
        a = np.frombuffer(raw, dtype="<f2")
    elif dtype == "F64":
        a = np.frombuffer(raw, dtype="<f8")
    else:
        raise ValueError(f"unsupported tensor dtype {dtype}")
    return a.astype(F64).reshape(shape)


def read_safetensors(path):
    with open(path, "rb") as f:
        data = f.read()
    (n,) = struct.unpack("<Q", data[:8])
    header = json.loads(data[8:8 + n].decode("utf-8"))
    base = 8 + n
    out = {}
    for name, info in header.items():
        if name == "__metadata__":
            continue
        b, e = info["data_offsets"]
        out[name] = _widen(data[base + b:base + e], info["dtype"], info["shape"])
    return out


def normalise_name(name):
    """transformers >= 4.52 names -> hub names (ref: Qwen2_5_VLForConditionalGeneration.
    _checkpoint_conversion_mapping, read in reverse)."""
    if name.startswith("model.visual."):
        return name[len("model."):]
    if name.startswith("model.language_model."):
        return "model." + name[len("model.language_model."):]
    return name


def load_checkpoint(model_dir):
    """(config dict with the text keys at the top, vision config dict, weights {hub name: float64 array},
    preprocessor config, generation config)."""
    with open(os.path.join(model_dir, "config.json")) as f:
        cfg = json.load(f)
    text = dict(cfg)
    if "text_config" in cfg:  # transformers >= 4.53 nests the text keys
        text.update(cfg["text_config"])
    index = os.path.join(model_dir, "model.safetensors.index.json")
    weights = {}
    if os.path.exists(index):
        with open(index) as f:
            files = sorted(set(json.load(f)["weight_map"].values()))
    else:
        files = ["model.safetensors"]
    for fn in files:
        for k, v in read_safetensors(os.path.join(model_dir, fn)).items():
            weights[normalise_name(k)] = v
    with open(os.path.join(model_dir, "preprocessor_config.json")) as f:
        pp = json.load(f)
    gen = {}
    gp = os.path.join(model_dir, "generation_config.json")
    if os.path.exists(gp):
        with open(gp) as f:
            gen = json.load(f)
    return text, cfg["vision_config"], weights, pp, gen


# ---------------------------------------------------------------------------------------------------------
# Image processor (image_processing_qwen2_vl.py)


# One transcription of the processor serves every test: tests/native/qwen_processor_ref.py (checked bit for
# bit against `affordance preprocess` by test_image_processor.py, config spellings included).
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "native"))
import qwen_processor_ref as _processor_ref  # noqa: E402

smart_resize = _processor_ref.smart_resize


def process_image(path, pp):
    """Qwen2VLImageProcessor._preprocess for one still image (see qwen_processor_ref.preprocess).
    Returns (pixel_values float32 [N, C*T*P*P], (grid_t, grid_h, grid_w))."""
    from PIL import Image
    img = Image.open(path)
    img.load()
    pv, grid, _ = _processor_ref.preprocess(img, _processor_ref.config_from_dict(pp))
    return pv, grid


# ---------------------------------------------------------------------------------------------------------
# Shared pieces. rd() is where a bf16 run of transformers rounds a result to bfloat16 (each op's output in
# the activation dtype); in the default float64 mode it does nothing. The bf16 emulation only estimates
# how far a bf16 implementation may be from float64 (to state the bf16 tolerance); it is not a parity
# target, since the order of a bf16 matmul's accumulation is not specified.

_ROUND = [None]


def round_bf16(x):
    """float64 -> bfloat16 (nearest-even, through float32) -> float64."""
    u = np.ascontiguousarray(x, dtype=np.float32).view(np.uint32).astype(np.uint64)
    u = ((u + 0x7FFF + ((u >> 16) & 1)) >> 16) << 16
    return u.astype(np.uint32).view(np.float32).astype(F64)


def rd(x):
    return x if _ROUND[0] is None else _ROUND[0](x)


def rms_norm(x, w, eps):
    """Qwen2RMSNorm: x * rsqrt(mean(x^2) + eps) in float32, cast to the input dtype, times the weight."""
    return rd(w * rd(x / np.sqrt(np.mean(x * x, axis=-1, keepdims=True) + eps)))


def silu(x):
    return rd(x / (1.0 + np.exp(-x)))


def gelu_erf(x):
    """nn.GELU() (approximate='none'): x/2 (1 + erf(x/sqrt 2))."""
    erf = np.vectorize(math.erf, otypes=[F64])
    return rd(0.5 * x * (1.0 + erf(x / math.sqrt(2.0))))


def linear(x, w, b=None):
    y = x @ w.T
    return rd(y if b is None else y + b)


def rotate_half(x):
    h = x.shape[-1] // 2
    return np.concatenate([-x[..., h:], x[..., :h]], axis=-1)


def softmax(x):
    """softmax in float32 (dtype=torch.float32 in eager_attention_forward), cast to the query's dtype."""
    m = np.max(x, axis=-1, keepdims=True)
    e = np.exp(x - m)
    return rd(e / np.sum(e, axis=-1, keepdims=True))


def inv_freq_f32(dim, theta):
    """1 / theta^(arange(0, dim, 2) / dim), computed in float32 as torch does for the inv_freq buffers
    (Qwen2_5_VisionRotaryEmbedding; the default rope init of Qwen2_5_VLRotaryEmbedding)."""
    exps = np.arange(0, dim, 2, dtype=np.float32) / np.float32(dim)
    return (np.float32(1.0) / (np.float32(theta) ** exps)).astype(np.float32)


# ---------------------------------------------------------------------------------------------------------
# Vision tower (Qwen2_5_VisionTransformerPretrainedModel)


def rot_pos_ids(grid_thw, merge):
    """rot_pos_emb's position ids: per patch (hpos, wpos), in the (h/2, w/2, 2, 2) merge order, repeated
    over t. Returns int [N, 2]."""
    out = []
    for t, h, w in grid_thw:
        hpos = np.repeat(np.arange(h)[:, None], w, axis=1)
        hpos = hpos.reshape(h // merge, merge, w // merge, merge).transpose(0, 2, 1, 3).reshape(-1)
        wpos = np.repeat(np.arange(w)[None, :], h, axis=0)
        wpos = wpos.reshape(h // merge, merge, w // merge, merge).transpose(0, 2, 1, 3).reshape(-1)
        out.append(np.tile(np.stack([hpos, wpos], axis=-1), (t, 1)))
    return np.concatenate(out, axis=0)


def vision_rotary(grid_thw, merge, head_dim):
    """rot_pos_emb: Qwen2_5_VisionRotaryEmbedding(head_dim // 2) indexed by (hpos, wpos), flattened:
    [N, head_dim/2] angles, float32 as torch computes them (outer(seq, inv_freq) in float32)."""
    inv = inv_freq_f32(head_dim // 2, 10000.0)
    ids = rot_pos_ids(grid_thw, merge)
    max_grid = max(max(h, w) for _, h, w in grid_thw)
    table = (np.arange(max_grid, dtype=np.float32)[:, None] * inv[None, :]).astype(np.float32)
    return table[ids].reshape(ids.shape[0], -1)


def get_window_index(grid_thw, window_size, merge, patch):
    """get_window_index: merged tokens grouped into windows of (window_size / merge / patch)^2, the merged
    grid padded with -100 up to the next multiple (a whole empty window when it already is one), windows
    read row-major, pads dropped. Returns (window_index int array, cu_window_seqlens list, before
    unique_consecutive)."""
    ws = window_size // merge // patch
    window_index, cu, base = [], [0], 0
    for t, h, w in grid_thw:
        lh, lw = h // merge, w // merge
        index = np.arange(t * lh * lw).reshape(t, lh, lw)
        pad_h, pad_w = ws - lh % ws, ws - lw % ws
        nh, nw = (lh + pad_h) // ws, (lw + pad_w) // ws
        padded = np.full((t, lh + pad_h, lw + pad_w), -100, dtype=np.int64)
        padded[:, :lh, :lw] = index
        padded = padded.reshape(t, nh, ws, nw, ws).transpose(0, 1, 3, 2, 4).reshape(t, nh * nw, ws, ws)
        seqlens = (padded != -100).sum(axis=(2, 3)).reshape(-1)
        flat = padded.reshape(-1)
        window_index.append(flat[flat != -100] + base)
        cu.extend((np.cumsum(seqlens) * merge * merge + cu[-1]).tolist())
        base += t * lh * lw
    return np.concatenate(window_index), cu


def unique_consecutive(xs):
    out = []
    for x in xs:
        if not out or out[-1] != x:
            out.append(x)
    return out


def vision_attention(x, W, p, heads, cu, cos, sin):
    """Qwen2_5_VLVisionAttention with eager attention: fused qkv (bias), the 2-D rotary (q, k), attention
    within each [cu[i], cu[i+1]) segment, non-causal, scale head_dim^-0.5, then proj (bias)."""
    n, d = x.shape
    hd = d // heads
    qkv = linear(x, W[p + "qkv.weight"], W[p + "qkv.bias"]).reshape(n, 3, heads, hd).transpose(1, 0, 2, 3)
    q, k, v = qkv[0], qkv[1], qkv[2]  # [n, heads, hd]
    c, s = cos[:, None, :], sin[:, None, :]
    q = rd(q * c + rotate_half(q) * s)  # apply_rotary_pos_emb_vision: float32 math, cast back
    k = rd(k * c + rotate_half(k) * s)
    out = np.empty_like(q)
    for a, b in zip(cu[:-1], cu[1:]):
        qs, ks, vs = (t[a:b].transpose(1, 0, 2) for t in (q, k, v))  # [heads, len, hd]
        w = softmax(rd(rd(qs @ ks.transpose(0, 2, 1)) * hd ** -0.5))
        out[a:b] = rd(w @ vs).transpose(1, 0, 2)
    return linear(out.reshape(n, d), W[p + "proj.weight"], W[p + "proj.bias"])


def vision_forward(W, vc, pixel_values, grid_thw):
    """Qwen2_5_VisionTransformerPretrainedModel.forward: patch embed, window reorder (in merge units of
    4 rows), blocks (full attention per image on fullatt_block_indexes, window attention elsewhere),
    merger, un-permute. Returns [N/4, out_hidden]."""
    hv, heads = vc["hidden_size"], vc["num_heads"]
    merge, patch = vc.get("spatial_merge_size", 2), vc.get("patch_size", 14)
    unit = merge * merge
    hd = hv // heads
    # Qwen2_5_VisionPatchEmbed: Conv3d with kernel = stride = (T, P, P) over one patch = a matmul with the
    # flattened kernel (its (c, t, py, px) order is the processor's column order)
    wpe = W["visual.patch_embed.proj.weight"]
    x = rd(rd(pixel_values.astype(F64)) @ wpe.reshape(wpe.shape[0], -1).T)
    rot = vision_rotary(grid_thw, merge, hd)
    window_index, cu_window = get_window_index(grid_thw, vc.get("window_size", 112), merge, patch)
    cu_window = unique_consecutive(cu_window)
    n = x.shape[0]
    x = x.reshape(n // unit, unit, -1)[window_index].reshape(n, -1)
    rot = rot.reshape(n // unit, unit, -1)[window_index].reshape(n, -1)
    emb = np.concatenate([rot, rot], axis=-1).astype(F64)
    cos, sin = np.cos(emb), np.sin(emb)
    cu_full = [0]
    for t, h, w in grid_thw:
        for _ in range(t):
            cu_full.append(cu_full[-1] + h * w)
    full = set(vc.get("fullatt_block_indexes", []))
    for j in range(vc["depth"]):
        p = f"visual.blocks.{j}."
        cu = cu_full if j in full else cu_window
        x = rd(x + vision_attention(rms_norm(x, W[p + "norm1.weight"], 1e-6), W, p + "attn.", heads, cu, cos, sin))
        hn = rms_norm(x, W[p + "norm2.weight"], 1e-6)
        m = p + "mlp."
        x = rd(x + linear(rd(silu(linear(hn, W[m + "gate_proj.weight"], W[m + "gate_proj.bias"]))
                                 * linear(hn, W[m + "up_proj.weight"], W[m + "up_proj.bias"])),
                              W[m + "down_proj.weight"], W[m + "down_proj.bias"]))
    # Qwen2_5_VLPatchMerger: ln_q, 4 consecutive rows concatenated, Linear -> GELU(erf) -> Linear
    x = rms_norm(x, W["visual.merger.ln_q.weight"], 1e-6).reshape(n // unit, unit * hv)
    x = linear(gelu_erf(linear(x, W["visual.merger.mlp.0.weight"], W["visual.merger.mlp.0.bias"])),
               W["visual.merger.mlp.2.weight"], W["visual.merger.mlp.2.bias"])
    return x[np.argsort(window_index, kind="stable")]


# ---------------------------------------------------------------------------------------------------------
# Text decoder


def get_rope_index(ids, grid_thw, cfg, vc, attention_mask=None):
    """Qwen2_5_VLModel.get_rope_index for still images: per sequence, over the tokens whose mask is 1,
    text runs count up on all three axes; an image (t, h, w) after a text run gets t-axis 0 (images have
    second_per_grid_t 0), h-axis row, w-axis column (merged grid), all offset by the text's end; the next
    text starts at the maximum so far + 1. Masked positions keep 1. ids: int [B, L]. Returns
    (positions int [3, B, L], deltas int [B])."""
    ids = np.asarray(ids)
    B, L = ids.shape
    mask = np.ones_like(ids) if attention_mask is None else np.asarray(attention_mask)
    merge = vc.get("spatial_merge_size", 2)
    img_id, vid_id, vs_id = cfg["image_token_id"], cfg["video_token_id"], cfg["vision_start_token_id"]
    tps = vc.get("tokens_per_second", 2)
    if grid_thw is None or len(grid_thw) == 0:  # the text-only branch
        pos = np.cumsum(mask, axis=-1) - 1
        pos = np.where(mask == 0, 1, pos)
        pos3 = np.broadcast_to(pos[None], (3, B, L)).copy()
        deltas = pos.max(axis=-1) + 1 - L
        return pos3, deltas
    positions = np.ones((3, B, L), dtype=np.int64)
    deltas = []
    image_index = 0
    for i in range(B):
        toks = ids[i][mask[i] == 1].tolist()
        starts = [j for j, t in enumerate(toks) if t == vs_id]
        image_nums = sum(1 for j in starts if j + 1 < len(toks) and toks[j + 1] == img_id)
        video_nums = sum(1 for j in starts if j + 1 < len(toks) and toks[j + 1] == vid_id)
        if video_nums:
            raise ValueError("videos are not supported by this reference")
        parts, st = [], 0
        for _ in range(image_nums):
            ed = toks.index(img_id, st)
            t, h, w = grid_thw[image_index]
            image_index += 1
            lt, lh, lw = t, h // merge, w // merge
            text_len = ed - st
            st_idx = parts[-1].max() + 1 if parts else 0
            parts.append(np.broadcast_to(np.arange(text_len)[None], (3, text_len)) + st_idx)
            t_index = (np.repeat(np.arange(lt), lh * lw) * 0 * tps).astype(np.int64)  # second_per_grid_t = 0
            h_index = np.tile(np.repeat(np.arange(lh), lw), lt)
            w_index = np.tile(np.arange(lw), lt * lh)
            parts.append(np.stack([t_index, h_index, w_index]) + text_len + st_idx)
            st = ed + lt * lh * lw
        if st < len(toks):
            st_idx = parts[-1].max() + 1 if parts else 0
            text_len = len(toks) - st
            parts.append(np.broadcast_to(np.arange(text_len)[None], (3, text_len)) + st_idx)
        llm = np.concatenate(parts, axis=1)
        positions[:, i, mask[i] == 1] = llm
        deltas.append(int(llm.max()) + 1 - L)
    return positions, np.asarray(deltas, dtype=np.int64)


def text_rotary(positions, head_dim, theta):
    """Qwen2_5_VLRotaryEmbedding: angles inv_freq x position per axis in float32 (autocast off), then
    cat(freqs, freqs); returns float64 (cos, sin) [3, B, L, head_dim]."""
    inv = inv_freq_f32(head_dim, theta)
    freqs = (positions.astype(np.float32)[..., None] * inv).astype(np.float32)
    emb = np.concatenate([freqs, freqs], axis=-1).astype(F64)
    return np.cos(emb), np.sin(emb)


def mrope_select(cs, mrope_section):
    """apply_multimodal_rotary_pos_emb's selection: split the last dim by mrope_section * 2, chunk i
    from axis i % 3. [3, B, L, D] -> [B, L, D]."""
    sec = list(mrope_section) * 2
    chunks, a = [], 0
    for i, n in enumerate(sec):
        chunks.append(cs[i % 3, ..., a:a + n])
        a += n
    return np.concatenate(chunks, axis=-1)


def text_forward(W, cfg, embeds, positions, attention_mask):
    """Qwen2_5_VLTextModel.forward + lm_head, eager attention: embeds [B, L, H], positions [3, B, L],
    attention_mask [B, L] (1 = token). Causal mask plus key padding; rows of padding positions attend
    to nothing real and their logits are unspecified. Returns logits [B, L, V]."""
    B, L, H = embeds.shape
    nh, nkv = cfg["num_attention_heads"], cfg["num_key_value_heads"]
    hd = H // nh
    eps = cfg.get("rms_norm_eps", 1e-6)
    rs = cfg.get("rope_scaling") or {}
    section = rs.get("mrope_section")
    cos, sin = text_rotary(positions, hd, cfg.get("rope_theta", 10000.0))
    cos, sin = rd(mrope_select(cos, section)), rd(mrope_select(sin, section))  # [B, L, hd], activation dtype
    cos, sin = cos[:, None], sin[:, None]  # [B, 1, L, hd]
    causal = np.tril(np.ones((L, L), dtype=bool))
    allowed = causal[None] & (np.asarray(attention_mask)[:, None, :] == 1)  # [B, Lq, Lk]
    bias = np.where(allowed, 0.0, np.finfo(F64).min)[:, None]  # [B, 1, L, L], finite like HF's min value
    x = embeds.astype(F64)
    for i in range(cfg["num_hidden_layers"]):
        p = f"model.layers.{i}."
        hn = rms_norm(x, W[p + "input_layernorm.weight"], eps)
        a = p + "self_attn."
        q = linear(hn, W[a + "q_proj.weight"], W[a + "q_proj.bias"]).reshape(B, L, nh, hd).transpose(0, 2, 1, 3)
        k = linear(hn, W[a + "k_proj.weight"], W[a + "k_proj.bias"]).reshape(B, L, nkv, hd).transpose(0, 2, 1, 3)
        v = linear(hn, W[a + "v_proj.weight"], W[a + "v_proj.bias"]).reshape(B, L, nkv, hd).transpose(0, 2, 1, 3)
        q = rd(rd(q * cos) + rd(rotate_half(q) * sin))  # apply_multimodal_rotary_pos_emb: activation dtype
        k = rd(rd(k * cos) + rd(rotate_half(k) * sin))
        k = np.repeat(k, nh // nkv, axis=1)  # repeat_kv: kv head g serves query heads g*rep .. g*rep+rep-1
        v = np.repeat(v, nh // nkv, axis=1)
        w = softmax(rd(rd(q @ k.transpose(0, 1, 3, 2)) * hd ** -0.5) + bias)
        o = rd(w @ v).transpose(0, 2, 1, 3).reshape(B, L, nh * hd)
        x = rd(x + linear(o, W[a + "o_proj.weight"]))
        hn = rms_norm(x, W[p + "post_attention_layernorm.weight"], eps)
        m = p + "mlp."
        x = rd(x + linear(rd(silu(linear(hn, W[m + "gate_proj.weight"])) * linear(hn, W[m + "up_proj.weight"])),
                          W[m + "down_proj.weight"]))
    x = rms_norm(x, W["model.norm.weight"], eps)
    head = W.get("lm_head.weight")
    if head is None:
        if not cfg.get("tie_word_embeddings", False):
            raise ValueError("lm_head.weight is missing and tie_word_embeddings is false")
        head = W["model.embed_tokens.weight"]
    return rd(x @ head.T)


class Reference:
    """A loaded checkpoint. forward(ids, image) -> logits; generate(ids, image, n) -> new ids."""

    def __init__(self, model_dir, emulate=None):
        """emulate "bf16": round where a bf16 run rounds (weights must then be bf16 values: a BF16
        checkpoint, or they are rounded here), see rd()."""
        self.cfg, self.vc, self.W, self.pp, self.gen = load_checkpoint(model_dir)
        if emulate not in (None, "bf16"):
            raise ValueError(f"emulate: None or 'bf16', not {emulate!r}")
        self.round = round_bf16 if emulate == "bf16" else None
        if self.round is not None:
            self.W = {k: self.round(v) for k, v in self.W.items()}
        self._vis_cache = {}

    def __getattribute__(self, name):  # every public method runs with this reference's rounding
        attr = object.__getattribute__(self, name)
        if name in ("image_features", "embed", "forward", "generate") and callable(attr):
            def wrapped(*a, **k):
                prev = _ROUND[0]
                _ROUND[0] = object.__getattribute__(self, "round")
                try:
                    return attr(*a, **k)
                finally:
                    _ROUND[0] = prev
            return wrapped
        return attr

    def image_features(self, image_path):
        if image_path not in self._vis_cache:
            pv, grid = process_image(image_path, self.pp)
            self._vis_cache[image_path] = (vision_forward(self.W, self.vc, pv, [grid]), grid, pv)
        return self._vis_cache[image_path]

    def embed(self, ids, image_path):
        """Qwen2_5_VLModel.forward's input embedding: embed_tokens, then the image features scattered in
        order into the image-pad positions (their count must equal the features')."""
        ids = np.asarray(ids, dtype=np.int64)
        E = self.W["model.embed_tokens.weight"]
        if ids.min() < 0 or ids.max() >= E.shape[0]:
            raise ValueError(f"an id is outside the embedding's {E.shape[0]} rows")
        x = E[ids]
        grids = []
        n_pad = int((ids == self.cfg["image_token_id"]).sum())
        if image_path is not None:
            feats, grid, _ = self.image_features(image_path)
            per_row = feats.shape[0]
            if n_pad != per_row * ids.shape[0]:
                raise ValueError(f"the ids hold {n_pad} image-pad tokens but the image gives {per_row} features "
                                 f"per sequence (grid_thw {grid})")
            for b in range(ids.shape[0]):
                x[b, ids[b] == self.cfg["image_token_id"]] = feats
                grids.append(grid)
        elif n_pad:
            raise ValueError(f"the ids hold {n_pad} image-pad tokens but no --image was given")
        return x, grids

    def forward(self, ids, image_path=None, attention_mask=None):
        """Logits [B, L, V] of a (left-padded) batch with one image per row (the same image)."""
        ids = np.asarray(ids, dtype=np.int64)
        mask = np.ones_like(ids) if attention_mask is None else np.asarray(attention_mask)
        x, grids = self.embed(ids, image_path)
        pos, deltas = get_rope_index(ids, grids, self.cfg, self.vc, mask)
        return text_forward(self.W, self.cfg, x, pos, mask), pos, deltas

    def eos_ids(self):
        e = self.gen.get("eos_token_id", self.cfg.get("eos_token_id"))
        return set(e if isinstance(e, list) else [e])

    def generate(self, ids, image_path, n_new):
        """Greedy decoding of one sequence, recomputing the whole sequence each step. Positions: the
        prompt's from get_rope_index, each new token at cache_position + rope_delta on all three axes
        (Qwen2_5_VLModel.forward's decode branch). Stops after an eos id of generation_config.json
        (which is kept, as HF generate keeps it) or n_new tokens. Returns the new ids."""
        ids = list(map(int, ids))
        prompt = np.asarray([ids], dtype=np.int64)
        x0, grids = self.embed(prompt, image_path)
        pos0, deltas = get_rope_index(prompt, grids, self.cfg, self.vc)
        E = self.W["model.embed_tokens.weight"]
        new, x, pos = [], x0, pos0
        eos = self.eos_ids()
        for _ in range(n_new):
            logits = text_forward(self.W, self.cfg, x, pos, np.ones(x.shape[:2], dtype=np.int64))
            tok = int(np.argmax(logits[0, -1]))
            new.append(tok)
            if tok in eos:
                break
            L = x.shape[1]
            x = np.concatenate([x, E[[tok]][None]], axis=1)
            p = np.full((3, 1, 1), L + int(deltas[0]), dtype=np.int64)
            pos = np.concatenate([pos, p], axis=2)
        return new


# ---------------------------------------------------------------------------------------------------------
# A small BPE encoder for the tiny checkpoints' tokenizer.json (ASCII text only), to know what ids the
# CLI must produce for a prompt without using the C++ tokenizer


def _byte_chars():
    bs = list(range(ord("!"), ord("~") + 1)) + list(range(0xA1, 0xAD)) + list(range(0xAE, 0x100))
    cs, n = bs[:], 0
    for b in range(256):
        if b not in bs:
            bs.append(b)
            cs.append(256 + n)
            n += 1
    return {b: chr(c) for b, c in zip(bs, cs)}


def bpe_encode_ascii(text, tokenizer_json):
    """HF's encode for a Qwen2-style tokenizer.json on ASCII text: added tokens split out first (whole
    strings, longest first), then the Qwen2 split rule (for ASCII: \\p{L} = [A-Za-z], \\p{N} = [0-9]),
    the byte-level alphabet, and BPE merging the lowest-ranked adjacent pair until none applies."""
    import re
    if any(ord(ch) > 127 for ch in text):
        raise ValueError("bpe_encode_ascii takes ASCII text only")
    with open(tokenizer_json, encoding="utf-8") as f:
        tok = json.load(f)
    vocab = tok["model"]["vocab"]
    ranks = {}
    for i, m in enumerate(tok["model"]["merges"]):
        a, b = m if isinstance(m, list) else m.split(" ")
        ranks[(a, b)] = i
    added = {t["content"]: t["id"] for t in tok["added_tokens"]}
    split = re.compile(r"'(?:[sS]|[tT]|[rR][eE]|[vV][eE]|[mM]|[lL][lL]|[dD])|[^\r\nA-Za-z0-9]?[A-Za-z]+|[0-9]|"
                       r" ?[^\sA-Za-z0-9]+[\r\n]*|\s*[\r\n]+|\s+(?!\S)|\s+")
    byte_char = _byte_chars()
    alt = "|".join(re.escape(t) for t in sorted(added, key=len, reverse=True))
    ids = []
    for seg in re.split("(" + alt + ")", text):
        if not seg:
            continue
        if seg in added:
            ids.append(added[seg])
            continue
        for piece in split.findall(seg):
            sym = [byte_char[b] for b in piece.encode("utf-8")]
            while len(sym) > 1:
                best = min(range(len(sym) - 1), key=lambda i: ranks.get((sym[i], sym[i + 1]), 1 << 30))
                if (sym[best], sym[best + 1]) not in ranks:
                    break
                sym = sym[:best] + [sym[best] + sym[best + 1]] + sym[best + 2:]
            ids.extend(vocab[x] for x in sym)
    return ids


def chat_prompt(user_text, n_image_pad=None, system="You are a helpful assistant."):
    """The Qwen2.5-VL chat template's text for one user turn (list content: the image, then the text) and
    the generation prompt, the image pad expanded to n_image_pad copies (ref: chat_template.json of
    Qwen2.5-VL-Instruct; Qwen2_5_VLProcessor's expansion)."""
    img = "" if n_image_pad is None else "<|vision_start|>" + "<|image_pad|>" * n_image_pad + "<|vision_end|>"
    return (f"<|im_start|>system\n{system}<|im_end|>\n<|im_start|>user\n{img}{user_text}<|im_end|>\n"
            f"<|im_start|>assistant\n")


def read_ids(path):
    with open(path) as f:
        obj = json.load(f)
    if isinstance(obj, dict):
        for key in ("ids", "input_ids"):
            if key in obj:
                obj = obj[key]
                break
        else:
            raise ValueError(f"{path}: no 'ids' field")
    if not obj:
        raise ValueError(f"{path}: no ids")
    return obj


def write_npy(path, a):
    """float32 .npy, C order (numpy's own writer)."""
    np.save(path, np.ascontiguousarray(a, dtype=np.float32))


def main(argv=None):
    ap = argparse.ArgumentParser(description="NumPy reference of Qwen2.5-VL (logits, greedy ids)")
    ap.add_argument("--model", required=True)
    ap.add_argument("--ids", required=True, help='JSON: {"ids": [...]}, a list, or a list of lists (left-padded)')
    ap.add_argument("--image", default=None)
    ap.add_argument("--out", default=None, help="logits .npy (float32)")
    ap.add_argument("--generate", type=int, default=0, metavar="N", help="greedy new ids (one sequence)")
    ap.add_argument("--gen-out", default=None, help='write {"ids": [...]} of the new tokens here')
    ap.add_argument("--emulate", choices=["bf16"], default=None,
                    help="round where a bf16 run rounds (an estimate of bf16 error, not a parity target)")
    a = ap.parse_args(argv)
    ref = Reference(a.model, a.emulate)
    ids = read_ids(a.ids)
    batch = isinstance(ids[0], list)
    rows = ids if batch else [ids]
    if a.out:
        mask = None
        if batch:
            pad = ref.gen.get("pad_token_id", ref.cfg.get("pad_token_id"))
            mask = []
            for r in rows:  # left padding: the leading run of pad ids
                k = 0
                while k < len(r) and r[k] == pad:
                    k += 1
                mask.append([0] * k + [1] * (len(r) - k))
        logits, _, _ = ref.forward(rows, a.image, mask)
        write_npy(a.out, logits if batch else logits[0])
    if a.generate:
        if batch:
            sys.exit("qwen_ref: --generate takes one sequence")
        new = ref.generate(rows[0], a.image, a.generate)
        print(json.dumps({"ids": new}))
        if a.gen_out:
            with open(a.gen_out, "w") as f:
                json.dump({"ids": new}, f)


if __name__ == "__main__":
    main()
