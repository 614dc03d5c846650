#!/usr/bin/env python3
"""Checks of the NumPy reference (qwen_ref.py) and the checkpoint generator (tools/gen_tiny_qwen.py)
against facts that do not come from either: closed forms written out by hand in this file (window
index vectors, M-RoPE positions, smart_resize cases, the patch flattening order), the window rule
checked by brute force, torch 1.13's own operators (Debian's python3-torch: conv3d, erf GELU, bfloat16
conversion) where torch is importable, and properties any correct decoder has (causality, left padding).

    python3 tests/reasoner/test_qwen_ref.py REPO_ROOT WORK_DIR
"""
import json
import os
import struct
import sys

import numpy as np

REPO = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", ".."))
WORK = os.path.abspath(sys.argv[2] if len(sys.argv) > 2 else "/tmp/test_qwen_ref")
sys.path.insert(0, os.path.join(REPO, "tests", "reasoner"))
sys.path.insert(0, os.path.join(REPO, "tests", "native"))
sys.path.insert(0, os.path.join(REPO, "tools"))
import gen_tiny_qwen as gen  # noqa: E402
import qwen_ref as q  # noqa: E402
from testlib import case, finish  # noqa: E402

try:
    import torch
except ImportError:
    torch = None

os.makedirs(WORK, exist_ok=True)


def window_index_by_hand(lh, lw, ws=4):
    """The window rule written out as loops: windows of ws x ws merged tokens, row-major over windows,
    row-major inside a window; windows past the grid are empty. Returns (index, sizes of all windows)."""
    nh, nw = lh // ws + 1, lw // ws + 1  # the padding always adds ws - n % ws (1..ws) rows/columns
    index, sizes = [], []
    for wy in range(nh):
        for wx in range(nw):
            n = 0
            for y in range(wy * ws, wy * ws + ws):
                for x in range(wx * ws, wx * ws + ws):
                    if y < lh and x < lw:
                        index.append(y * lw + x)
                        n += 1
            sizes.append(n)
    return index, sizes


@case
def window_index_840():
    # 840x840 -> grid 60x60 patches -> 30x30 merged; the vectors the team's notes list, by hand
    idx, cu = q.get_window_index([(1, 60, 60)], 112, 2, 14)
    assert idx[:20].tolist() == [0, 1, 2, 3, 30, 31, 32, 33, 60, 61, 62, 63, 90, 91, 92, 93, 4, 5, 6, 7], idx[:20]
    assert cu[:6] == [0, 64, 128, 192, 256, 320], cu[:6]
    assert cu[-2:] == [3584, 3600] and len(cu) == 65, (cu[-2:], len(cu))
    assert len(q.unique_consecutive(cu)) == 65  # no empty window: 30 % 4 = 2, pad 2
    hand, sizes = window_index_by_hand(30, 30)
    assert idx.tolist() == hand
    assert cu == [0] + np.cumsum(np.asarray(sizes) * 4).tolist()
    # window sizes in merged tokens: 7 full windows then a half one, per row of windows
    assert sizes[:9] == [16, 16, 16, 16, 16, 16, 16, 8, 16], sizes[:9]


@case
def window_index_448_empty_windows():
    # 448x448 -> 32x32 patches -> 16x16 merged: pad 4 (a whole empty window row and column): 5x5 = 25
    # windows, 9 empty; cu has 26 entries, 17 after unique_consecutive
    idx, cu = q.get_window_index([(1, 32, 32)], 112, 2, 14)
    assert len(cu) == 26, len(cu)
    sizes = np.diff(cu) // 4
    assert int((sizes == 0).sum()) == 9 and int((sizes == 16).sum()) == 16, sizes
    assert len(q.unique_consecutive(cu)) == 17
    assert sorted(idx.tolist()) == list(range(256))


@case
def window_index_odd_and_two_images():
    # odd merged grids (7x5, 1x1) and two images: offsets and cumulative counts continue
    idx, cu = q.get_window_index([(1, 14, 10), (1, 2, 2)], 112, 2, 14)
    hand1, s1 = window_index_by_hand(7, 5)
    hand2, s2 = window_index_by_hand(1, 1)
    assert idx.tolist() == hand1 + [35 + i for i in hand2], idx
    assert cu == [0] + np.cumsum(np.asarray(s1 + s2) * 4).tolist(), cu
    assert s1 == [16, 4, 12, 3] and s2 == [1], (s1, s2)


@case
def windows_confine_attention_to_8x8_patches():
    # brute force: after the reorder, every window-attention segment holds only patches of one 8x8-patch
    # block (= 112 px) of the image, and all of that block's patches
    for gh, gw in [(60, 60), (22, 14), (14, 10), (32, 32), (4, 36)]:
        idx, cu = q.get_window_index([(1, gh, gw)], 112, 2, 14)
        cu = q.unique_consecutive(cu)
        pos = q.rot_pos_ids([(1, gh, gw)], 2)  # (hpos, wpos) per patch in processor order
        pos = pos.reshape(-1, 4, 2)[idx].reshape(-1, 2)
        seen = set()
        for a, b in zip(cu[:-1], cu[1:]):
            blocks = {(int(h) // 8, int(w) // 8) for h, w in pos[a:b]}
            assert len(blocks) == 1, (gh, gw, a, b, blocks)
            blk = blocks.pop()
            assert blk not in seen
            seen.add(blk)
            want = min(8, gh - 8 * blk[0]) * min(8, gw - 8 * blk[1])
            assert b - a == want, (gh, gw, blk, b - a, want)


@case
def rot_pos_ids_merge_order():
    # rows of the processor come in 2x2 merge groups: (0,0),(0,1),(1,0),(1,1), then the next block right
    pos = q.rot_pos_ids([(1, 4, 6)], 2)
    want = []
    for hb in range(2):
        for wb in range(3):
            for hi in range(2):
                for wi in range(2):
                    want.append([2 * hb + hi, 2 * wb + wi])
    assert pos.tolist() == want, pos.tolist()


def rope_cfg():
    return {"image_token_id": 90, "video_token_id": 91, "vision_start_token_id": 87}, {"spatial_merge_size": 2}


@case
def rope_index_one_image_closed_form():
    cfg, vc = rope_cfg()
    for hh, ww in [(30, 30), (11, 7), (1, 1), (3, 8), (8, 3)]:
        s = 15  # 14 text tokens, then vision_start at 14: the image starts at index 15
        after = 6
        ids = [5] * 14 + [87] + [90] * (hh * ww) + [88] + [6] * after
        pos, delta = q.get_rope_index(np.asarray([ids]), [(1, 2 * hh, 2 * ww)], cfg, vc)
        assert pos[:, 0, :s].tolist() == [list(range(s))] * 3
        img = pos[:, 0, s:s + hh * ww]
        rr, cc = np.divmod(np.arange(hh * ww), ww)
        assert (img[0] == s).all() and (img[1] == s + rr).all() and (img[2] == s + cc).all()
        nxt = s + max(hh, ww)
        tail = pos[:, 0, s + hh * ww:]
        assert (tail == np.arange(nxt, nxt + after + 1)[None]).all(), (hh, ww, tail)
        assert int(delta[0]) == max(hh, ww) - hh * ww, (hh, ww, delta)


@case
def rope_index_text_only_and_left_padding():
    cfg, vc = rope_cfg()
    pos, d = q.get_rope_index(np.asarray([[4, 5, 6, 7]]), None, cfg, vc)
    assert pos.tolist() == [[[0, 1, 2, 3]]] * 3 and d.tolist() == [0]
    pos, d = q.get_rope_index(np.asarray([[0, 0, 6, 7], [4, 5, 6, 7]]), None, cfg, vc,
                              np.asarray([[0, 0, 1, 1], [1, 1, 1, 1]]))
    assert pos[0].tolist() == [[1, 1, 0, 1], [0, 1, 2, 3]] and d.tolist() == [-2, 0], (pos[0], d)
    # with an image and left padding: pads keep 1, the real tokens count from 0
    ids = [0, 0, 87, 90, 90, 90, 90, 88, 6]
    pos, d = q.get_rope_index(np.asarray([ids]), [(1, 4, 4)], cfg, vc, np.asarray([[0, 0] + [1] * 7]))
    assert pos[:, 0].tolist() == [[1, 1, 0, 1, 1, 1, 1, 3, 4], [1, 1, 0, 1, 1, 2, 2, 3, 4],
                                  [1, 1, 0, 1, 2, 1, 2, 3, 4]], pos[:, 0]
    assert d.tolist() == [5 - 9]


@case
def mrope_sections_pick_axes():
    # mrope_section [2,3,3] over 8 frequencies: k<2 from t, 2..4 from h, 5..7 from w, and k+8 the same
    cs = np.zeros((3, 1, 1, 16))
    for ax in range(3):
        cs[ax] = ax
    sel = q.mrope_select(cs, [2, 3, 3])[0, 0]
    assert sel.tolist() == [0, 0, 1, 1, 1, 2, 2, 2] * 2, sel


@case
def smart_resize_cases():
    mp = 12845056
    assert q.smart_resize(840, 840, 28, 3136, mp) == (840, 840)
    assert q.smart_resize(70, 70, 28, 3136, mp) == (56, 56)  # 2.5 rounds to 2 (half to even), not 3
    assert q.smart_resize(98, 98, 28, 3136, mp) == (112, 112)  # 3.5 -> 4
    # 30x40 rounds to 28x28 = 784 < 3136: beta = sqrt(3136/1200) = 1.6166; ceil(1.732) = 2, ceil(2.309) = 3
    assert q.smart_resize(30, 40, 28, 3136, mp) == (56, 84)
    # above max_pixels 100352: 400x300 -> beta = sqrt(120000/100352) = 1.0935; 300/1.0935/28 = 9.79 -> 252,
    # 400/1.0935/28 = 13.06 -> 364
    assert q.smart_resize(300, 400, 28, 3136, 100352) == (252, 364)
    try:
        q.smart_resize(20, 400, 28, 3136, mp)
        raise AssertionError("a side below the factor must be refused")
    except ValueError:
        pass


@case
def image_flattening_order():
    # a 56x84 image (no resize: both multiples of 28, within the pixel range) whose red channel encodes
    # the row and green the column; row r of pixel_values must be the patch at (hb, wb, hi, wi) in that
    # order, columns (c, t, py, px)
    from PIL import Image
    h, w = 56, 84
    img = np.zeros((h, w, 3), np.uint8)
    img[..., 0] = np.arange(h)[:, None]
    img[..., 1] = np.arange(w)[None, :]
    img[..., 2] = 7
    path = os.path.join(WORK, "grid.png")
    Image.fromarray(img).save(path)
    pp = {"min_pixels": 3136, "max_pixels": 100352, "patch_size": 14, "merge_size": 2, "temporal_patch_size": 2,
          "image_mean": [0.0, 0.0, 0.0], "image_std": [1.0, 1.0, 1.0], "rescale_factor": 1.0, "resample": 3}
    pv, grid = q.process_image(path, pp)
    assert grid == (1, 4, 6) and pv.shape == (24, 3 * 2 * 14 * 14), (grid, pv.shape)
    r = 0
    for hb in range(2):
        for wb in range(3):
            for hi in range(2):
                for wi in range(2):
                    y0, x0 = (2 * hb + hi) * 14, (2 * wb + wi) * 14
                    patch = pv[r].reshape(3, 2, 14, 14)
                    for t in range(2):
                        assert (patch[0, t] == np.arange(y0, y0 + 14)[:, None]).all(), (r, t)
                        assert (patch[1, t] == np.arange(x0, x0 + 14)[None, :]).all(), (r, t)
                        assert (patch[2, t] == 7).all()
                    r += 1


@case
def image_normalisation_and_resize_use_pil_bicubic():
    # the value of one pixel after resize + rescale + normalise, recomputed from PIL's own resize
    from PIL import Image
    rng = np.random.default_rng(3)
    img = rng.integers(0, 256, (45, 61, 3), dtype=np.uint8)
    path = os.path.join(WORK, "odd.png")
    Image.fromarray(img).save(path)
    pp = gen.preprocessor_json(3136, 100352)
    pv, grid = q.process_image(path, pp)
    # 45/28 = 1.6 -> 56, 61/28 = 2.18 -> 56: 56*56 = 3136, not below min_pixels
    assert grid == (1, 4, 4), grid
    big = np.asarray(Image.fromarray(img).resize((56, 56), Image.BICUBIC), np.float64)
    mean, std = np.float32(pp["image_mean"][1]), np.float32(pp["image_std"][1])
    want = (np.float32(big[0, 0, 1] / 255.0) - mean) / std
    assert pv[0].reshape(3, 2, 14, 14)[1, 0, 0, 0] == want


@case
def patch_embed_is_conv3d():
    if torch is None:
        print("     (python3-torch missing: skipped the conv3d cross-check)")
        return
    rng = np.random.default_rng(4)
    pv = rng.standard_normal((8, 3 * 2 * 14 * 14)).astype(np.float32)
    w = rng.standard_normal((5, 3, 2, 14, 14)).astype(np.float32)
    ours = pv.astype(np.float64) @ w.reshape(5, -1).astype(np.float64).T
    t = torch.nn.functional.conv3d(torch.from_numpy(pv).double().view(-1, 3, 2, 14, 14),
                                   torch.from_numpy(w).double(), stride=(2, 14, 14)).view(-1, 5).numpy()
    assert np.abs(ours - t).max() < 1e-10


@case
def gelu_and_norm_against_torch():
    if torch is None:
        print("     (python3-torch missing: skipped)")
        return
    x = np.linspace(-6, 6, 101)
    t = torch.nn.functional.gelu(torch.from_numpy(x)).numpy()
    assert np.abs(q.gelu_erf(x) - t).max() < 1e-12
    xx = np.random.default_rng(5).standard_normal((3, 16))
    w = np.random.default_rng(6).standard_normal(16)
    tt = torch.from_numpy(xx)
    ref = (torch.from_numpy(w) * (tt * torch.rsqrt(tt.pow(2).mean(-1, keepdim=True) + 1e-6))).numpy()
    assert np.abs(q.rms_norm(xx, w, 1e-6) - ref).max() < 1e-12


@case
def bf16_rounding_and_widening_against_torch():
    x = np.array([1.0, 1.00390625, 1.005859375, 1.0078125, -3.14159, 1e-20, 65504.0, 3.0e38], np.float32)
    x = np.concatenate([x, np.random.default_rng(7).standard_normal(10000).astype(np.float32)])
    bits = gen.f32_to_bf16_bits(x)
    # hand cases: 1 + 2^-8 is a tie between 1 and 1 + 2^-7 -> even (1.0); 1 + 1.5*2^-8 -> 1 + 2^-7
    assert bits[0] == 0x3F80 and bits[1] == 0x3F80 and bits[2] == 0x3F81 and bits[3] == 0x3F81, bits[:4]
    back = q._widen(bits.astype("<u2").tobytes(), "BF16", [len(x)])
    if torch is not None:
        t = torch.from_numpy(x).to(torch.bfloat16)
        assert (t.view(torch.int16).numpy().view(np.uint16) == bits).all()
        assert (t.float().numpy().astype(np.float64) == back).all()


@case
def f16_encoding_against_torch():
    x = np.random.default_rng(11).standard_normal(5000).astype(np.float32)
    back = q._widen(gen.encode(x, "F16"), "F16", [len(x)])
    assert np.abs(back - x).max() <= np.abs(x).max() * 2 ** -11 and (back != x).any()
    if torch is not None:
        assert (torch.from_numpy(x).half().double().numpy() == back).all()


def safetensors_entries(path):
    with open(path, "rb") as f:
        data = f.read()
    (n,) = struct.unpack("<Q", data[:8])
    assert n % 8 == 0, n
    head = json.loads(data[8:8 + n])
    ents = sorted((v["data_offsets"], k, v) for k, v in head.items() if k != "__metadata__")
    end = 0
    for (b, e), k, v in ents:  # offsets tile the buffer: no holes, no overlap
        assert b == end, (path, k, b, end)
        size = {"F32": 4, "BF16": 2}[v["dtype"]] * int(np.prod(v["shape"]))
        assert e - b == size, (k, e - b, size)
        end = e
    assert end == len(data) - 8 - n
    return head


@case
def generator_layouts():
    d1 = os.path.join(WORK, "gen_tied")
    facts = gen.generate(d1, seed=1)
    head = safetensors_entries(os.path.join(d1, "model.safetensors"))
    assert "lm_head.weight" not in head and head["visual.patch_embed.proj.weight"]["shape"] == [64, 3, 2, 14, 14]
    assert head["model.layers.0.self_attn.k_proj.weight"]["shape"] == [32, 64]
    assert head["visual.merger.mlp.0.weight"]["shape"] == [256, 256]
    assert head["visual.blocks.3.attn.qkv.weight"]["shape"] == [192, 64]
    cfg = json.load(open(os.path.join(d1, "config.json")))
    assert cfg["tie_word_embeddings"] is True and cfg["image_token_id"] == 590 and cfg["vocab_size"] == 608
    assert cfg["vision_config"]["fullatt_block_indexes"] == [1, 3]
    assert cfg["rope_scaling"] == {"type": "mrope", "mrope_section": [2, 3, 3]}
    assert facts["n_tokens"] == 600
    # sharded, BF16, untied, new names, nested config: the same values (BF16-rounded) under other names
    d2 = os.path.join(WORK, "gen_sharded")
    gen.generate(d2, seed=1, dtype="bf16", tie=False, shards=3, layout="new", config_layout="nested")
    index = json.load(open(os.path.join(d2, "model.safetensors.index.json")))
    files = sorted(set(index["weight_map"].values()))
    assert files == [f"model-0000{k}-of-00003.safetensors" for k in (1, 2, 3)], files
    total = 0
    for fn in files:
        h = safetensors_entries(os.path.join(d2, fn))
        for k, v in h.items():
            if k != "__metadata__":
                assert index["weight_map"][k] == fn
                total += v["data_offsets"][1] - v["data_offsets"][0]
    assert index["metadata"]["total_size"] == total
    assert "lm_head.weight" in index["weight_map"] and "model.language_model.layers.1.mlp.up_proj.weight" in index["weight_map"]
    assert "model.visual.blocks.0.attn.qkv.bias" in index["weight_map"]
    cfg2 = json.load(open(os.path.join(d2, "config.json")))
    assert cfg2["text_config"]["hidden_size"] == 64 and "hidden_size" not in cfg2
    assert cfg2["text_config"]["rope_scaling"]["mrope_section"] == [2, 3, 3]
    r1, r2 = q.Reference(d1), q.Reference(d2)
    a = r1.W["model.layers.1.self_attn.q_proj.weight"]
    b = r2.W["model.layers.1.self_attn.q_proj.weight"]
    assert np.abs(a - b).max() <= np.abs(a).max() * 2 ** -8 and not (a == b).all()


@case
def generator_tokenizer_file():
    d = os.path.join(WORK, "gen_tied")
    tok = json.load(open(os.path.join(d, "tokenizer.json")))
    vocab, merges = tok["model"]["vocab"], tok["model"]["merges"]
    assert len(vocab) == 578 and len(merges) == 322
    # the byte tokens: ids 0..255 in the GPT-2 order ("!" is 0, "Ġ" (the space byte) is 220)
    assert vocab["!"] == 0 and vocab["Ġ"] == 220 and vocab["Ċ"] == 198
    for i, (a, b) in enumerate(merges):  # merge i makes token 256 + i from two earlier tokens
        assert vocab[a + b] == 256 + i and vocab[a] < 256 + i and vocab[b] < 256 + i
    added = {t["content"]: t for t in tok["added_tokens"]}
    assert len(added) == 22 and added["<|image_pad|>"]["id"] == 590 and added["<|endoftext|>"]["id"] == 578
    assert added["<|im_end|>"]["special"] and not added["<tool_call>"]["special"]
    assert tok["pre_tokenizer"]["pretokenizers"][0]["pattern"]["Regex"].startswith("(?i:'s|'t|'re")
    gcfg = json.load(open(os.path.join(d, "generation_config.json")))
    assert gcfg["eos_token_id"] == [580, 578]


@case
def generator_streams_in_chunks_and_shards_keep_values():
    # the 7B mode writes tensors chunk by chunk: chunked drawing must give the same bytes, and the same
    # seed the same values whatever the sharding
    a, b, c = (os.path.join(WORK, n) for n in ("chunk_a", "chunk_b", "chunk_c"))
    gen.generate(a, seed=9, dtype="bf16")
    gen.generate(b, seed=9, dtype="bf16", chunk_elems=1000)
    gen.generate(c, seed=9, dtype="bf16", shards=2)
    with open(os.path.join(a, "model.safetensors"), "rb") as f1, open(os.path.join(b, "model.safetensors"), "rb") as f2:
        assert f1.read() == f2.read()
    wa, wc = q.Reference(a).W, q.Reference(c).W
    assert wa.keys() == wc.keys() and all((wa[k] == wc[k]).all() for k in wa)
    # pooled values (the 7B mode's fast path), on the tiny shape: valid files, the same spreads
    p = os.path.join(WORK, "chunk_pooled")
    gen.generate(p, seed=9, dtype="bf16", pooled=True)
    wp = q.Reference(p).W
    assert abs(wp["model.embed_tokens.weight"].std() / 0.1 - 1) < 0.1
    assert abs(wp["visual.patch_embed.proj.weight"].std() * np.sqrt(1176) / 0.6 - 1) < 0.1
    assert abs(wp["model.norm.weight"].mean() - 1) < 0.1
    # the 7B shape's tensor list (not written): 8.29 B parameters (ref: the team's notes, from the shapes)
    n = sum(int(np.prod(s)) for _, s, _ in gen.tensor_specs(gen.SHAPE_7B, False, "hub"))
    assert abs(n - 8.292e9) < 0.001e9, n


@case
def parity_script_without_transformers():
    import subprocess
    script = os.path.join(REPO, "tools", "parity_hf.py")
    try:
        import transformers  # noqa: F401
        have = True
    except ImportError:
        have = False
    if not have:
        p = subprocess.run([sys.executable, script, "--skip-7b"], capture_output=True, text=True)
        assert p.returncode == 2 and "transformers" in p.stderr and "--no-hf" in p.stderr, (p.returncode, p.stderr)
    p = subprocess.run([sys.executable, script, "--no-hf", "--exe", os.path.join(WORK, "no-such-exe")],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "no-such-exe" in p.stderr and "AFF_TORCH" in p.stderr, (p.returncode, p.stderr)
    sys.path.insert(0, os.path.join(REPO, "tools"))
    import parity_hf
    # the chat template's rendering of one user turn (ref: Qwen2.5-VL-Instruct chat_template.json)
    want = ("<|im_start|>system\nYou are a helpful assistant.<|im_end|>\n<|im_start|>user\n<|vision_start|>"
            "<|image_pad|><|image_pad|><|vision_end|>" + parity_hf.PROMPT + "<|im_end|>\n<|im_start|>assistant\n")
    assert parity_hf.chat_text(2) == want


@case
def bpe_encoder_hand_cases():
    path = os.path.join(WORK, "gen_tied", "tokenizer.json")
    vocab = json.load(open(path))["model"]["vocab"]
    # digits one at a time ('3' is byte 51, id 51 - 33 = 18, as in Qwen2's own vocabulary)
    assert q.bpe_encode_ascii("3333", path) == [18, 18, 18, 18]
    # merges 0..3 learned here are t+h, Ġ+th, i+n, Ġth+e: " the" is one token, "the" two ("th", "e")
    assert q.bpe_encode_ascii(" the", path) == [vocab["Ġthe"]]
    assert q.bpe_encode_ascii("the", path) == [vocab["th"], vocab["e"]]
    # added tokens split out first; "it" (no merge makes it) is i, t; the contraction 's is its own piece
    # (a learned token); "\n\n" is one newline-run piece with no merge: two Ċ (198)
    assert "it" not in vocab and "ĊĊ" not in vocab
    got = q.bpe_encode_ascii("<|im_start|>it's\n\n<|image_pad|>", path)
    assert got == [579, vocab["i"], vocab["t"], vocab["'s"], 198, 198, 590], got


@case
def bf16_emulation_rounds_and_stays_close():
    x = np.random.default_rng(10).standard_normal(1000)
    r = q.round_bf16(x)
    if torch is not None:
        assert (torch.from_numpy(x).float().to(torch.bfloat16).double().numpy() == r).all()
    assert np.abs(r - x).max() <= np.abs(x).max() * 2 ** -8 and (r != x).any()
    d = os.path.join(WORK, "gen_bf16")
    if not os.path.exists(os.path.join(d, "config.json")):
        gen.generate(d, seed=13, tie=False, dtype="bf16")
    ids = [579, 100, 200, 300, 400, 500, 580, 579, 60, 70]
    a = q.Reference(d).forward([ids])[0]
    b = q.Reference(d, emulate="bf16").forward([ids])[0]
    a2 = q.Reference(d).forward([ids])[0]  # the emulation does not leak into other references
    assert (a == a2).all()
    diff = np.abs(a - b)
    assert 1e-4 < diff.max() < 0.1, diff.max()  # active, and small against logits of spread ~1


def tiny_ref():
    d = os.path.join(WORK, "gen_untied")
    if not os.path.exists(os.path.join(d, "config.json")):
        gen.generate(d, seed=2, tie=False)
    return q.Reference(d)


@case
def decoder_is_causal_and_padding_is_masked():
    ref = tiny_ref()
    ids = [579, 100, 200, 300, 400, 500, 580]
    full, _, _ = ref.forward([ids])
    part, _, _ = ref.forward([ids[:4]])
    assert np.abs(full[0, :4] - part[0]).max() < 1e-12  # a prefix does not see what follows
    other, _, _ = ref.forward([ids[:4] + [7, 8, 9]])
    assert np.abs(full[0, 4:] - other[0, 4:]).max() > 1e-3  # ... and the later positions do depend on it
    padded, _, _ = ref.forward([[578, 578] + ids, [9] + ids + [9]], attention_mask=[[0, 0] + [1] * 7, [1] * 9])
    assert np.abs(padded[0, 2:] - full[0]).max() < 1e-10  # left padding changes nothing


@case
def image_forward_and_greedy_generation():
    from PIL import Image
    ref = tiny_ref()
    path = os.path.join(WORK, "rand.png")
    Image.fromarray(np.random.default_rng(8).integers(0, 256, (100, 130, 3), dtype=np.uint8)).save(path)
    feats, grid, _ = ref.image_features(path)
    assert grid == (1, 8, 10) and feats.shape == (20, 64)  # 100x130 -> 112x140
    ids = [579, 20, 30, 580, 579, 40, 587] + [590] * 20 + [588, 50, 580, 579, 60]
    logits, pos, delta = ref.forward([ids], path)
    assert int(delta[0]) == 5 - 20
    try:
        ref.forward([ids[:-8] + ids[-6:]], path)  # one image-pad fewer than the features
        raise AssertionError("a wrong image-pad count must be refused")
    except ValueError as e:
        assert "image-pad" in str(e)
    new = ref.generate(ids, path, 6)
    # greedy: the first new id is the argmax of the prompt's last logits; then the recomputation with
    # that id appended (at position L + delta on all axes) gives the next
    assert new[0] == int(np.argmax(logits[0, -1]))
    if len(new) > 1 and new[0] not in ref.eos_ids():
        x, grids = ref.embed(np.asarray([ids + [new[0]]]), path)
        p = np.concatenate([pos, np.full((3, 1, 1), len(ids) + int(delta[0]))], axis=2)
        l2 = q.text_forward(ref.W, ref.cfg, x, p, np.ones((1, len(ids) + 1), np.int64))
        assert new[1] == int(np.argmax(l2[0, -1]))
        assert np.abs(l2[0, :-1] - logits[0]).max() < 1e-10


finish()
