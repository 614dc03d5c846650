#!/usr/bin/env python3
"""Write a random Qwen2.5-VL checkpoint in the Hugging Face hub layout, for tests and benchmarks.

    python3 tools/gen_tiny_qwen.py OUT_DIR [--seed 0] [--dtype f32|bf16|f16] [--untied] [--shards N]
                                   [--layout hub|new] [--config-layout flat|nested]
                                   [--min-pixels P] [--max-pixels P] [--vocab-size V]
    python3 tools/gen_tiny_qwen.py OUT_DIR --shape 7b       # 7B-shaped, bf16, 5 shards, ~16.6 GB (bench only)

Needs Debian's python3 and python3-numpy only (no torch, no transformers, no safetensors package).

OUT_DIR receives what a hub snapshot of Qwen/Qwen2.5-VL-*-Instruct holds:
- config.json: architectures ["Qwen2_5_VLForConditionalGeneration"], model_type "qwen2_5_vl", the text keys
  at the top level as the hub files have them (--config-layout nested: the text keys inside "text_config"
  as transformers >= 4.53 re-saves them, with rope_scaling {"mrope_section", "rope_type": "default",
  "type": "default"} and "in_channels" next to "in_chans"), and vision_config.
- model.safetensors (or --shards N: model-0000k-of-0000N.safetensors + model.safetensors.index.json) with
  the hub key names (visual.*, model.layers.*, model.embed_tokens.weight, lm_head.weight unless tied) or,
  with --layout new, the transformers >= 4.52 names (model.visual.*, model.language_model.*).
  The writer is our own, from the safetensors format spec (huggingface/safetensors README, "Format"):
  8-byte little-endian header length, a JSON header padded with spaces to a multiple of 8, then the
  little-endian C-order data, tensors laid out in key order without holes.
- tokenizer.json: a tiny byte-level BPE in the Qwen2 tokenizer.json format (NFC normalizer, the Qwen2
  Split regex + ByteLevel pre-tokenizer, ByteLevel decoder), its merges learned here by a small BPE
  trainer on English and JSON answer text; 256 byte tokens + 322 merges + the 22 Qwen2.5-VL added tokens
  = 600 tokens. tokenizer_config.json, preprocessor_config.json, generation_config.json.

Tiny shape (ref: the suggested test sizes of the team's reasoner notes, after transformers'
Qwen2_5_VLConfig key names): vision depth 4, hidden 64, 4 heads (head_dim 16), intermediate 96,
fullatt_block_indexes [1, 3], window_size 112, patch 14, merge 2, temporal patch 2, out_hidden_size 64;
text hidden 64, 2 layers, 4 heads, 2 kv heads (head_dim 16), intermediate 128, mrope_section [2, 3, 3],
rope_theta 1e6, rms_norm_eps 1e-6. The special ids are remapped into the tiny vocabulary: the added tokens
take ids 578..599 in Qwen2.5-VL's order; config vocab_size is 608 (8 untrained padding rows, as the real
checkpoints have more embedding rows than tokens).

Weights are seeded normals scaled so activations stay O(1) (linear layers std 0.6/sqrt(fan_in), biases
0.02, norms 1 + 0.1 N(0,1), embeddings 0.1): logits spread by about 1, so greedy tokens are not ties and
a 1e-4 logits tolerance is meaningful. BF16 is rounded from the float32 draw to nearest-even. The 7B
shape takes its values from pooled draws (class Pooled; --pooled) so that 8.3 B numbers are written in
about a minute; the tiny shape draws every value.

The module is also imported by tests (tests/native/test_reasoner.py) and tools/parity_hf.py: generate()
takes the same options as keyword arguments.
"""
import argparse
import json
import math
import os
import struct
import sys

import numpy as np

# ---------------------------------------------------------------------------------------------------------
# Shapes

# ref: Qwen/Qwen2.5-VL-7B-Instruct config.json (hub), values as the team's reasoner notes list them.
SHAPE_7B = dict(
    hidden_size=3584, intermediate_size=18944, num_hidden_layers=28, num_attention_heads=28,
    num_key_value_heads=4, vocab_size=152064, max_position_embeddings=128000, max_window_layers=28,
    sliding_window=32768, mrope_section=[16, 24, 24], rope_theta=1000000.0, rms_norm_eps=1e-6,
    vision=dict(depth=32, hidden_size=1280, intermediate_size=3420, num_heads=16, out_hidden_size=3584,
                fullatt_block_indexes=[7, 15, 23, 31]),
    first_added_id=151643, tie=False, shards=5)

TINY = dict(
    hidden_size=64, intermediate_size=128, num_hidden_layers=2, num_attention_heads=4, num_key_value_heads=2,
    vocab_size=608, max_position_embeddings=32768, max_window_layers=2, sliding_window=32768,
    mrope_section=[2, 3, 3], rope_theta=1000000.0, rms_norm_eps=1e-6,
    vision=dict(depth=4, hidden_size=64, intermediate_size=96, num_heads=4, out_hidden_size=64,
                fullatt_block_indexes=[1, 3]),
    first_added_id=None, tie=True, shards=1)

# ref: the 22 added tokens of Qwen2.5-VL's tokenizer.json, in id order; the first 14 are special.
ADDED_TOKENS = ["<|endoftext|>", "<|im_start|>", "<|im_end|>", "<|object_ref_start|>", "<|object_ref_end|>",
                "<|box_start|>", "<|box_end|>", "<|quad_start|>", "<|quad_end|>", "<|vision_start|>",
                "<|vision_end|>", "<|vision_pad|>", "<|image_pad|>", "<|video_pad|>", "<tool_call>",
                "</tool_call>", "<|fim_prefix|>", "<|fim_middle|>", "<|fim_suffix|>", "<|fim_pad|>",
                "<|repo_name|>", "<|file_sep|>"]
N_SPECIAL = 14
N_MERGES = 322  # 256 bytes + 322 merges + 22 added = 600 tokens

# ref: the Qwen2 pre-tokenizer Split pattern as it stands in Qwen2's tokenizer.json (written into the file).
QWEN2_SPLIT_REGEX = (r"(?i:'s|'t|'re|'ve|'m|'ll|'d)|[^\r\n\p{L}\p{N}]?\p{L}+|\p{N}| ?[^\s\p{L}\p{N}]+[\r\n]*|"
                     r"\s*[\r\n]+|\s+(?!\S)|\s+")

# ---------------------------------------------------------------------------------------------------------
# Byte-level BPE: the GPT-2 byte <-> unicode table and a small trainer


def bytes_to_unicode():
    """The GPT-2 byte-level alphabet as two parallel lists (bytes, their characters): printable bytes map
    to themselves, the rest to U+0100 upwards; list position k is the byte token's id k (ref: openai/gpt-2
    encoder.py's table, in the order the Qwen2 vocab gives ids 0..255)."""
    bs = list(range(ord("!"), ord("~") + 1)) + list(range(0xA1, 0xAC + 1)) + list(range(0xAE, 0xFF + 1))
    cs = bs[:]
    n = 0
    for b in range(256):
        if b not in bs:
            bs.append(b)
            cs.append(256 + n)
            n += 1
    return bs, [chr(c) for c in cs]


CORPUS = """\
Please answer "what part of the mug can be held" with bboxs and points.
Please answer "where would you grasp the knife to cut bread" with bboxs and points.
Please answer "which part of the cup can be used to pour water" with bboxs and points.
The handle of the mug is on the right side; a hand holds it by wrapping the fingers around the handle.
The blade of the knife cuts, the handle is held. The spout of the kettle pours, the lid opens.
The user wants to know which part of the object affords the action. I look at the image first.
The scissors have two loops for the fingers and two blades that cut paper along a line.
A chair is for sitting: the seat supports the body and the back supports the spine.
The bottle can be opened by twisting the cap, and the water can be poured from the opening.
First I find the object, then the part, then the box around the part and a point inside it.
Let me think again: the point should lie on the part itself, not on the background behind it.
The answer is a list of boxes and points in the coordinates of the 840 by 840 image.
You are a helpful assistant. Output the thinking process in <think> </think> and the final answer.
A door opens when the knob is turned; push the bar or pull the handle. Kick the ball with the foot.
Which region of the bicycle would you sit on? The saddle. Which region would you steer with? The bars.
Don't touch the hot pan's base; it's safe to lift it by the long handle. We'll check the result twice.
"""
ANSWERS = [
    '{"bbox_2d": [330, 120, 560, 410], "point_2d": [445, 265], "label": "handle"}',
    '[{"bbox_2d": [12, 300, 240, 512], "point_2d": [126, 406], "label": "blade"}]',
    '{"bbox_2d": [601, 77, 799, 190], "point_2d": [700, 133], "label": "spout"}',
    '[{"bbox_2d": [48, 51, 96, 99], "point_2d": [72, 75], "label": "cap"},'
    ' {"bbox_2d": [158, 264, 371, 480], "point_2d": [264, 372], "label": "seat"}]',
]


def training_corpus():
    text = CORPUS
    for a in ANSWERS:
        text += "<think>I need the part that is held.</think>\n<rethink>The box fits.</rethink>\n"
        text += "<answer>" + a + "</answer>\n"
    return text


def pretokenize_ascii(text):
    """Split the (ASCII) training text into words the way the Qwen2 Split regex would: contractions,
    an optional non-letter then letters, single digits, an optional space then punctuation (+ newlines),
    newline runs, and whitespace. Used for training only; the file carries the real regex. Python's re
    has no \\p{L}, and the training text is ASCII, so [A-Za-z] stands in for it."""
    import re
    pat = re.compile(r"'(?:[sS]|[tT]|[rR][eE]|[vV][eE]|[mM]|[lL][lL]|[dD])|[^\r\nA-Za-z0-9]?[A-Za-z]+|[0-9]|"
                     r" ?[^\sA-Za-z0-9]+[\r\n]*|\s*[\r\n]+|\s+(?!\S)|\s+")
    return pat.findall(text)


def bpe_train(text, n_merges):
    """Classic BPE training: count adjacent symbol pairs over the words, merge the most frequent pair
    (ties: the lexicographically smallest pair), repeat. Returns the merges as (left, right) strings in
    the byte-level alphabet. Deterministic."""
    bs, cs = bytes_to_unicode()
    byte_char = dict(zip(bs, cs))
    counts = {}
    for w in pretokenize_ascii(text):
        key = tuple(byte_char[b] for b in w.encode("utf-8"))
        counts[key] = counts.get(key, 0) + 1
    words = [[list(k), c] for k, c in sorted(counts.items())]
    merges = []
    while len(merges) < n_merges:
        pairs = {}
        for sym, c in words:
            for i in range(len(sym) - 1):
                p = (sym[i], sym[i + 1])
                pairs[p] = pairs.get(p, 0) + c
        if not pairs:
            sys.exit(f"gen_tiny_qwen: the training text only allows {len(merges)} merges (wanted {n_merges})")
        best = min(pairs.items(), key=lambda kv: (-kv[1], kv[0]))[0]
        merges.append(best)
        joined = best[0] + best[1]
        for entry in words:
            sym = entry[0]
            out, i = [], 0
            while i < len(sym):
                if i + 1 < len(sym) and sym[i] == best[0] and sym[i + 1] == best[1]:
                    out.append(joined)
                    i += 2
                else:
                    out.append(sym[i])
                    i += 1
            entry[0] = out
    return merges


def tokenizer_files(first_added_id=None):
    """tokenizer.json and tokenizer_config.json (as dicts) and the id of each added token."""
    _, cs = bytes_to_unicode()
    vocab = {cs[i]: i for i in range(256)}  # ids in the table's order, as in Qwen2's vocab
    merges = bpe_train(training_corpus(), N_MERGES)
    for a, b in merges:
        assert a in vocab and b in vocab, (a, b)
        assert a + b not in vocab, a + b
        vocab[a + b] = len(vocab)
    first = len(vocab) if first_added_id is None else first_added_id
    ids = {t: first + i for i, t in enumerate(ADDED_TOKENS)}
    added = [dict(id=ids[t], content=t, single_word=False, lstrip=False, rstrip=False, normalized=False,
                  special=i < N_SPECIAL) for i, t in enumerate(ADDED_TOKENS)]
    tok = {
        "version": "1.0",
        "truncation": None,
        "padding": None,
        "added_tokens": added,
        "normalizer": {"type": "NFC"},
        "pre_tokenizer": {"type": "Sequence", "pretokenizers": [
            {"type": "Split", "pattern": {"Regex": QWEN2_SPLIT_REGEX}, "behavior": "Isolated", "invert": False},
            {"type": "ByteLevel", "add_prefix_space": False, "trim_offsets": False, "use_regex": False}]},
        "post_processor": {"type": "ByteLevel", "add_prefix_space": False, "trim_offsets": False,
                           "use_regex": False},
        "decoder": {"type": "ByteLevel", "add_prefix_space": False, "trim_offsets": False, "use_regex": False},
        "model": {"type": "BPE", "dropout": None, "unk_token": None, "continuing_subword_prefix": "",
                  "end_of_word_suffix": "", "fuse_unk": False, "byte_fallback": False, "ignore_merges": False,
                  "vocab": vocab, "merges": [[a, b] for a, b in merges]},
    }
    cfg = {
        "add_bos_token": False,
        "add_prefix_space": False,
        "added_tokens_decoder": {str(a["id"]): {k: a[k] for k in ("content", "lstrip", "normalized", "rstrip",
                                                                    "single_word", "special")} for a in added},
        "additional_special_tokens": ADDED_TOKENS[1:N_SPECIAL],
        "bos_token": None,
        "clean_up_tokenization_spaces": False,
        "eos_token": "<|im_end|>",
        "errors": "replace",
        "model_max_length": 131072,
        "pad_token": "<|endoftext|>",
        "split_special_tokens": False,
        "tokenizer_class": "Qwen2Tokenizer",
        "unk_token": None,
    }
    return tok, cfg, ids, len(vocab) + len(ADDED_TOKENS)


# ---------------------------------------------------------------------------------------------------------
# config files


def config_json(shape, ids, tie, dtype, config_layout):
    v = shape["vision"]
    vision = {
        "depth": v["depth"], "hidden_act": "silu", "hidden_size": v["hidden_size"],
        "intermediate_size": v["intermediate_size"], "num_heads": v["num_heads"], "in_chans": 3,
        "out_hidden_size": v["out_hidden_size"], "patch_size": 14, "spatial_merge_size": 2,
        "spatial_patch_size": 14, "window_size": 112, "fullatt_block_indexes": v["fullatt_block_indexes"],
        "tokens_per_second": 2, "temporal_patch_size": 2,
    }
    text = {
        "attention_dropout": 0.0, "bos_token_id": ids["<|endoftext|>"], "eos_token_id": ids["<|im_end|>"],
        "hidden_act": "silu", "hidden_size": shape["hidden_size"], "initializer_range": 0.02,
        "intermediate_size": shape["intermediate_size"], "max_position_embeddings": shape["max_position_embeddings"],
        "max_window_layers": shape["max_window_layers"], "num_attention_heads": shape["num_attention_heads"],
        "num_hidden_layers": shape["num_hidden_layers"], "num_key_value_heads": shape["num_key_value_heads"],
        "rms_norm_eps": shape["rms_norm_eps"], "rope_theta": shape["rope_theta"],
        "sliding_window": shape["sliding_window"], "tie_word_embeddings": tie, "use_cache": True,
        "use_sliding_window": False, "vocab_size": shape["vocab_size"],
    }
    special = {
        "vision_start_token_id": ids["<|vision_start|>"], "vision_end_token_id": ids["<|vision_end|>"],
        "vision_token_id": ids["<|vision_pad|>"], "image_token_id": ids["<|image_pad|>"],
        "video_token_id": ids["<|video_pad|>"],
    }
    torch_dtype = {"f32": "float32", "bf16": "bfloat16", "f16": "float16"}[dtype]
    cfg = {"architectures": ["Qwen2_5_VLForConditionalGeneration"], "model_type": "qwen2_5_vl"}
    if config_layout == "flat":  # the hub files (transformers 4.41-era)
        cfg.update(text)
        cfg.update(special)
        cfg["rope_scaling"] = {"type": "mrope", "mrope_section": shape["mrope_section"]}
        cfg["vision_config"] = vision
        cfg["torch_dtype"] = torch_dtype
        cfg["transformers_version"] = "4.41.2"
    else:  # re-saved by transformers >= 4.53: text keys nested, the default rope type spelt out
        text = dict(text)
        text["model_type"] = "qwen2_5_vl_text"
        text["rope_scaling"] = {"mrope_section": shape["mrope_section"], "rope_type": "default", "type": "default"}
        text["torch_dtype"] = torch_dtype
        cfg.update(special)
        cfg["text_config"] = text
        cfg["tie_word_embeddings"] = tie
        vision = dict(vision)
        vision["in_channels"] = 3
        vision["model_type"] = "qwen2_5_vl"
        vision["initializer_range"] = 0.02
        cfg["vision_config"] = vision
        cfg["torch_dtype"] = torch_dtype
        cfg["transformers_version"] = "4.53.0"
    return cfg


def preprocessor_json(min_pixels, max_pixels):
    # ref: Qwen/Qwen2.5-VL-7B-Instruct preprocessor_config.json (hub): Qwen2VLImageProcessor, BICUBIC (3),
    # rescale 1/255, the CLIP mean/std; min/max pixels may be lowered for small tests.
    return {
        "min_pixels": min_pixels, "max_pixels": max_pixels,
        "size": {"shortest_edge": min_pixels, "longest_edge": max_pixels},
        "patch_size": 14, "temporal_patch_size": 2, "merge_size": 2,
        "image_mean": [0.48145466, 0.4578275, 0.40821073], "image_std": [0.26862954, 0.26130258, 0.27577711],
        "image_processor_type": "Qwen2VLImageProcessor", "processor_class": "Qwen2_5_VLProcessor",
        "do_convert_rgb": True, "do_normalize": True, "do_rescale": True, "do_resize": True,
        "rescale_factor": 0.00392156862745098, "resample": 3,
    }


def generation_json(ids):
    return {"bos_token_id": ids["<|endoftext|>"], "pad_token_id": ids["<|endoftext|>"], "do_sample": False,
            "eos_token_id": [ids["<|im_end|>"], ids["<|endoftext|>"]], "transformers_version": "4.41.2"}


# ---------------------------------------------------------------------------------------------------------
# Tensors: names, shapes, and how each is drawn


def tensor_specs(shape, tie, layout):
    """[(name, shape, kind)] in the hub naming (layout "hub") or transformers >= 4.52's (layout "new").
    kind: "w" linear/conv weight (std 0.6/sqrt(fan_in)), "b" bias, "n" norm weight, "e" embedding."""
    v = shape["vision"]
    hv, iv = v["hidden_size"], v["intermediate_size"]
    h, it = shape["hidden_size"], shape["intermediate_size"]
    hd = h // shape["num_attention_heads"]
    nq, nkv = shape["num_attention_heads"] * hd, shape["num_key_value_heads"] * hd
    vis = "visual." if layout == "hub" else "model.visual."
    lm = "model." if layout == "hub" else "model.language_model."
    specs = [(vis + "patch_embed.proj.weight", [hv, 3, 2, 14, 14], "w")]
    for j in range(v["depth"]):
        p = f"{vis}blocks.{j}."
        specs += [(p + "norm1.weight", [hv], "n"), (p + "norm2.weight", [hv], "n"),
                  (p + "attn.qkv.weight", [3 * hv, hv], "w"), (p + "attn.qkv.bias", [3 * hv], "b"),
                  (p + "attn.proj.weight", [hv, hv], "w"), (p + "attn.proj.bias", [hv], "b"),
                  (p + "mlp.gate_proj.weight", [iv, hv], "w"), (p + "mlp.gate_proj.bias", [iv], "b"),
                  (p + "mlp.up_proj.weight", [iv, hv], "w"), (p + "mlp.up_proj.bias", [iv], "b"),
                  (p + "mlp.down_proj.weight", [hv, iv], "w"), (p + "mlp.down_proj.bias", [hv], "b")]
    m = 4 * hv  # hidden_size * spatial_merge_size**2
    specs += [(vis + "merger.ln_q.weight", [hv], "n"), (vis + "merger.mlp.0.weight", [m, m], "w"),
              (vis + "merger.mlp.0.bias", [m], "b"), (vis + "merger.mlp.2.weight", [v["out_hidden_size"], m], "w"),
              (vis + "merger.mlp.2.bias", [v["out_hidden_size"]], "b")]
    specs.append((lm + "embed_tokens.weight", [shape["vocab_size"], h], "e"))
    for i in range(shape["num_hidden_layers"]):
        p = f"{lm}layers.{i}."
        specs += [(p + "input_layernorm.weight", [h], "n"),
                  (p + "self_attn.q_proj.weight", [nq, h], "w"), (p + "self_attn.q_proj.bias", [nq], "b"),
                  (p + "self_attn.k_proj.weight", [nkv, h], "w"), (p + "self_attn.k_proj.bias", [nkv], "b"),
                  (p + "self_attn.v_proj.weight", [nkv, h], "w"), (p + "self_attn.v_proj.bias", [nkv], "b"),
                  (p + "self_attn.o_proj.weight", [h, nq], "w"),
                  (p + "post_attention_layernorm.weight", [h], "n"),
                  (p + "mlp.gate_proj.weight", [it, h], "w"), (p + "mlp.up_proj.weight", [it, h], "w"),
                  (p + "mlp.down_proj.weight", [h, it], "w")]
    specs.append((lm + "norm.weight", [h], "n"))
    if not tie:
        specs.append(("lm_head.weight", [shape["vocab_size"], h], "e"))
    return specs


def draw(rng, shp, kind, count=None):
    """count elements (default: the whole tensor) of a tensor of shape shp, float32."""
    n = int(np.prod(shp)) if count is None else count
    if kind == "w":
        fan_in = int(np.prod(shp[1:]))
        return (rng.standard_normal(n, dtype=np.float32) * np.float32(0.6 / math.sqrt(fan_in)))
    if kind == "b":
        return rng.standard_normal(n, dtype=np.float32) * np.float32(0.02)
    if kind == "n":
        return np.float32(1.0) + rng.standard_normal(n, dtype=np.float32) * np.float32(0.1)
    if kind == "e":
        return rng.standard_normal(n, dtype=np.float32) * np.float32(0.1)
    raise ValueError(kind)


def f32_to_bf16_bits(x):
    """Round float32 to bfloat16, nearest-even, as uint16 bit patterns (finite inputs)."""
    u = np.ascontiguousarray(x, dtype=np.float32).view(np.uint32).astype(np.uint64)
    u = (u + 0x7FFF + ((u >> 16) & 1)) >> 16
    return u.astype(np.uint16)


# ---------------------------------------------------------------------------------------------------------
# safetensors writer (ours, from the format spec)

DTYPE_BYTES = {"F32": 4, "BF16": 2, "F16": 2}


def safetensors_header(entries, metadata=None):
    """entries: [(name, dtype, shape)] in file order. Returns (header bytes incl. the 8-byte length, the
    data offsets per name)."""
    h, off, offsets = {}, 0, {}
    for name, dt, shp in entries:
        nbytes = int(np.prod(shp)) * DTYPE_BYTES[dt]
        h[name] = {"dtype": dt, "shape": list(shp), "data_offsets": [off, off + nbytes]}
        offsets[name] = (off, off + nbytes)
        off += nbytes
    if metadata:
        h["__metadata__"] = metadata
    js = json.dumps(h, separators=(",", ":")).encode("utf-8")
    js += b" " * ((8 - len(js) % 8) % 8)
    return struct.pack("<Q", len(js)) + js, offsets, off


def encode(x32, dt):
    if dt == "F32":
        return np.ascontiguousarray(x32, dtype="<f4").tobytes()
    if dt == "F16":  # numpy's float16 cast rounds to nearest-even
        return np.ascontiguousarray(x32, dtype=np.float32).astype("<f2").tobytes()
    return f32_to_bf16_bits(x32).astype("<u2").tobytes()


POOL = 4194301  # a prime: pooled chunks never line up with a row length


class Pooled:
    """Fast random values for the 7B shape (8.3 B numbers would take ~20 minutes to draw one by one on a
    small CPU): per (kind, fan_in) one pool of POOL seeded normals, encoded once; every chunk is a slice
    of it at a seeded random offset. Same distribution per tensor, values repeat only at random shifts."""

    def __init__(self, rng, dt):
        self.rng, self.dt, self.pools = rng, dt, {}

    def pieces(self, shp, kind, count):
        """The encoded bytes of count values, as memoryviews into the pool (written without a copy)."""
        key = (kind, int(np.prod(shp[1:])) if kind == "w" else 0)
        if key not in self.pools:
            raw = np.frombuffer(encode(draw(self.rng, shp, kind, POOL), self.dt), np.uint8)
            self.pools[key] = np.concatenate([raw, raw])  # a slice may wrap once
        width = DTYPE_BYTES[self.dt]
        out, left = [], count
        while left > 0:
            c = min(left, POOL)
            start = int(self.rng.integers(POOL))
            out.append(memoryview(self.pools[key][start * width:(start + c) * width]))
            left -= c
        return out


def write_shards(out_dir, specs, rng, dt, n_shards, chunk_elems, log=None, pooled=False):
    """Draw each tensor in spec order (so the same seed gives the same values whatever the sharding) and
    write it, chunk by chunk, into its shard. Returns {name: file}."""
    sizes = [int(np.prod(s)) * DTYPE_BYTES[dt] for _, s, _ in specs]
    total = sum(sizes)
    # split into n_shards contiguous groups of about total/n bytes (a group holds at least one tensor)
    groups, cur, acc = [], [], 0
    for i, sz in enumerate(sizes):
        cur.append(i)
        acc += sz
        left_groups = n_shards - len(groups) - 1
        if left_groups > 0 and acc >= total * (len(groups) + 1) / n_shards and len(specs) - i - 1 >= left_groups:
            groups.append(cur)
            cur = []
    if cur:
        groups.append(cur)
    n = len(groups)
    if n != n_shards:
        sys.exit(f"gen_tiny_qwen: cannot split {len(specs)} tensors into {n_shards} shards")
    pool = Pooled(rng, dt) if pooled else None
    names = ["model.safetensors"] if n == 1 else [f"model-{k + 1:05d}-of-{n:05d}.safetensors" for k in range(n)]
    weight_map = {}
    for k, g in enumerate(groups):
        # within a file, tensors sorted by name (the Rust writer sorts by alignment, then name; all equal here)
        entries = sorted(((specs[i][0], dt, specs[i][1]) for i in g), key=lambda e: e[0])
        header, offsets, _ = safetensors_header(entries, {"format": "pt"})
        path = os.path.join(out_dir, names[k])
        with open(path, "wb") as f:
            f.write(header)
            base = f.tell()
            for i in g:  # draw in spec order, seek to the tensor's place in the sorted layout
                name, shp, kind = specs[i]
                f.seek(base + offsets[name][0])
                n_el = int(np.prod(shp))
                done = 0
                while done < n_el:
                    c = min(chunk_elems, n_el - done)
                    for piece in (pool.pieces(shp, kind, c) if pool else [encode(draw(rng, shp, kind, c), dt)]):
                        f.write(piece)
                    done += c
                weight_map[name] = names[k]
                if log:
                    log(name)
    if n > 1:
        with open(os.path.join(out_dir, "model.safetensors.index.json"), "w") as f:
            json.dump({"metadata": {"total_size": total}, "weight_map": dict(sorted(weight_map.items()))}, f, indent=2)
    return weight_map


# ---------------------------------------------------------------------------------------------------------


def generate(out_dir, seed=0, dtype="f32", tie=None, shards=None, layout="hub", config_layout="flat",
             shape="tiny", min_pixels=3136, max_pixels=100352, vocab_size=None, log=None, chunk_elems=1 << 24,
             pooled=None):
    """Write a checkpoint into out_dir (created). Returns a dict of facts (ids, sizes) for tests.
    pooled (default: True for the 7b shape): fast pooled random values (class Pooled) instead of drawing
    every value."""
    if dtype not in ("f32", "bf16", "f16"):
        raise ValueError(f"dtype must be f32, bf16 or f16, not {dtype!r}")
    if layout not in ("hub", "new"):
        raise ValueError(f"layout must be hub or new, not {layout!r}")
    if config_layout not in ("flat", "nested"):
        raise ValueError(f"config layout must be flat or nested, not {config_layout!r}")
    if shape not in ("tiny", "7b"):
        raise ValueError(f"shape must be tiny or 7b, not {shape!r}")
    s = dict(SHAPE_7B if shape == "7b" else TINY)
    tie = s["tie"] if tie is None else tie
    shards = s["shards"] if shards is None else shards
    tok, tok_cfg, ids, n_tokens = tokenizer_files(s["first_added_id"])
    if vocab_size is not None:
        s["vocab_size"] = vocab_size
    top_id = max(ids.values())
    if s["vocab_size"] <= top_id:
        raise ValueError(f"vocab_size {s['vocab_size']} must exceed the largest token id {top_id}")
    os.makedirs(out_dir, exist_ok=True)
    rng = np.random.default_rng(seed)
    specs = tensor_specs(s, tie, layout)
    pooled = (shape == "7b") if pooled is None else pooled
    wm = write_shards(out_dir, specs, rng, {"f32": "F32", "bf16": "BF16", "f16": "F16"}[dtype], shards, chunk_elems, log, pooled)
    files = {
        "config.json": config_json(s, ids, tie, dtype, config_layout),
        "tokenizer.json": tok,
        "tokenizer_config.json": tok_cfg,
        "preprocessor_config.json": preprocessor_json(min_pixels, max_pixels),
        "generation_config.json": generation_json(ids),
    }
    for name, obj in files.items():
        with open(os.path.join(out_dir, name), "w", encoding="utf-8") as f:
            json.dump(obj, f, indent=2, ensure_ascii=False)
            f.write("\n")
    n_params = sum(int(np.prod(sh)) for _, sh, _ in specs)
    return {"ids": ids, "n_tokens": n_tokens, "vocab_size": s["vocab_size"], "tensors": len(specs),
            "parameters": n_params, "files": sorted(set(wm.values()))}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out_dir")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--dtype", choices=["f32", "bf16", "f16"], default=None, help="default f32 (tiny), bf16 (7b)")
    ap.add_argument("--untied", action="store_true", help="write lm_head.weight (tie_word_embeddings false)")
    ap.add_argument("--tied", action="store_true", help="tie_word_embeddings true (the tiny default)")
    ap.add_argument("--shards", type=int, default=None, help="number of safetensors files (default 1; 7b: 5)")
    ap.add_argument("--layout", choices=["hub", "new"], default="hub",
                    help="tensor names: hub (visual.*, model.*) or new (transformers >= 4.52)")
    ap.add_argument("--config-layout", choices=["flat", "nested"], default="flat",
                    help="config.json: flat (hub) or nested text_config (transformers >= 4.53)")
    ap.add_argument("--shape", choices=["tiny", "7b"], default="tiny")
    ap.add_argument("--min-pixels", type=int, default=3136)
    ap.add_argument("--max-pixels", type=int, default=None, help="default 100352 (tiny), 12845056 (7b)")
    ap.add_argument("--vocab-size", type=int, default=None, help="embedding rows (default 608; 7b 152064)")
    ap.add_argument("--pooled", choices=["auto", "on", "off"], default="auto",
                    help="fast pooled random values (auto: on for --shape 7b only)")
    a = ap.parse_args(argv)
    if a.tied and a.untied:
        ap.error("--tied and --untied exclude each other")
    if a.shards is not None and a.shards < 1:
        ap.error("--shards must be at least 1")
    dtype = a.dtype or ("bf16" if a.shape == "7b" else "f32")
    max_pixels = a.max_pixels or (12845056 if a.shape == "7b" else 100352)
    tie = True if a.tied else (False if a.untied else None)
    log = (lambda n: print("  wrote", n, file=sys.stderr)) if a.shape == "7b" else None
    facts = generate(a.out_dir, seed=a.seed, dtype=dtype, tie=tie, shards=a.shards, layout=a.layout,
                     config_layout=a.config_layout, shape=a.shape, min_pixels=a.min_pixels,
                     max_pixels=max_pixels, vocab_size=a.vocab_size, log=log,
                     pooled=None if a.pooled == "auto" else a.pooled == "on")
    print(f"gen_tiny_qwen: {a.out_dir}: {facts['tensors']} tensors, {facts['parameters']} parameters, "
          f"{dtype}, {len(facts['files'])} file(s), vocab_size {facts['vocab_size']}")


if __name__ == "__main__":
    main()
