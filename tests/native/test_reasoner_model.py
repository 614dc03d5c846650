#!/usr/bin/env python3
"""The libtorch model (native/reasoner/qwen_model, through reasoner_probe) against the NumPy reference
(tests/reasoner/qwen_ref.py), on input ids and pixel values that the reference itself makes (its chat
template text + BPE encoder, its transcription of the HF image processor). This checks the model apart
from the C++ tokenizer and image processor; test_reasoner.py checks the whole `affordance model` CLI.

    python3 tests/native/test_reasoner_model.py REASONER_PROBE REPO_ROOT WORK_DIR

- fp32 logits of every position within 1e-4 of the reference: F32 tied / untied / 3 shards / new tensor
  names + nested config, on images whose merged grids are 8x8 (a whole empty padding window), 3x5 and 3x2
  (windows not filled), 9x13 (above max_pixels), 1x1 (the smallest: 28x28 pixels, min_pixels lowered), and
  text only;
- greedy ids with the KV cache and without it equal the reference's greedy ids (which recompute);
- an F16 checkpoint in fp32 within 1e-4; a BF16 checkpoint in fp32 within 1e-4; in bf16 within 4x the distance of the reference's bf16 emulation
  from float64 (the same rule as test_reasoner.py).
"""
import json
import os
import subprocess
import sys

import numpy as np

PROBE = os.path.abspath(sys.argv[1])
REPO = os.path.abspath(sys.argv[2])
WORK = os.path.abspath(sys.argv[3])
sys.path.insert(0, os.path.join(REPO, "tests", "native"))
sys.path.insert(0, os.path.join(REPO, "tests", "reasoner"))
sys.path.insert(0, os.path.join(REPO, "tools"))
import gen_tiny_qwen as gen  # noqa: E402
import qwen_ref as q  # noqa: E402
from testlib import case, finish  # noqa: E402

FP32_TOL = 1e-4
BF16_FACTOR = 4.0
PROMPT = 'Please answer "what part of the mug can be held" with bboxs and points.'
os.makedirs(WORK, exist_ok=True)

CKPTS = {
    "f32_tied": dict(seed=31),
    "f32_untied": dict(seed=32, tie=False),
    "bf16": dict(seed=33, tie=False, dtype="bf16"),
    "f16": dict(seed=37, tie=False, dtype="f16"),
    "sharded": dict(seed=34, shards=3),
    "new_layout": dict(seed=35, tie=False, layout="new", config_layout="nested"),
    "min28": dict(seed=36, min_pixels=784),  # lets a 28x28 image stay 28x28: grid 2x2, one merged token
}
# name: (width, height) -> merged grid with max_pixels 100352
IMAGES = {"square224": (224, 224), "odd150x97": (150, 97), "small30x40": (30, 40), "large400x300": (400, 300),
          "tiny28": (28, 28)}
REFS = {}


def ckpt(name):
    d = os.path.join(WORK, name)
    if not os.path.exists(os.path.join(d, "config.json")):
        gen.generate(d, **CKPTS[name])
    return d


def ref(name):
    if name not in REFS:
        REFS[name] = q.Reference(ckpt(name))
    return REFS[name]


def image(name):
    from PIL import Image
    path = os.path.join(WORK, name + ".png")
    if not os.path.exists(path):
        w, h = IMAGES[name]
        yy, xx = np.mgrid[0:h, 0:w]
        base = np.stack([128 + 100 * np.sin(xx / 7.0), 128 + 100 * np.cos(yy / 5.0), (xx + yy) % 256], -1)
        noise = np.random.default_rng(sum(name.encode())).normal(0, 20, base.shape)
        Image.fromarray(np.clip(base + noise, 0, 255).astype(np.uint8)).save(path)
    return path


def inputs(name, img, tag):
    """The probe's input file: the reference's ids for the chat template, and its pixel values."""
    r = ref(name)
    spec = {}
    n_pad = None
    if img:
        _, grid, pv = r.image_features(image(img))
        n_pad = grid[0] * grid[1] * grid[2] // 4
        pix = os.path.join(WORK, f"{name}_{tag}_pixels.npy")
        np.save(pix, pv)
        spec["images"] = [{"pixels": pix, "grid": list(grid)}]
    spec["ids"] = q.bpe_encode_ascii(q.chat_prompt(PROMPT, n_pad), os.path.join(ckpt(name), "tokenizer.json"))
    path = os.path.join(WORK, f"{name}_{tag}.json")
    with open(path, "w") as f:
        json.dump(spec, f)
    return path, spec["ids"]


def probe(*args):
    p = subprocess.run([PROBE, *args], capture_output=True, text=True)
    assert p.returncode == 0, f"reasoner_probe {' '.join(args)}: exit {p.returncode}\n{p.stderr[-3000:]}"
    return p.stdout


def compare(name, img, dtype="fp32", tol=FP32_TOL):
    tag = (img or "text") + "_" + dtype
    path, ids = inputs(name, img, tag)
    out = os.path.join(WORK, f"{name}_{tag}_logits.npy")
    probe("forward", ckpt(name), path, out, "--dtype", dtype)
    got = np.load(out).astype(np.float64)
    r = ref(name)
    want = r.forward([ids], image(img) if img else None)[0][0]
    assert got.shape == want.shape, (got.shape, want.shape)
    diff = np.abs(got - want)
    mean_tol = None
    if dtype == "bf16":
        em = q.Reference(ckpt(name), emulate="bf16").forward([ids], image(img) if img else None)[0][0]
        e = np.abs(em - want)
        tol, mean_tol = BF16_FACTOR * e.max(), BF16_FACTOR * e.mean()
        print(f"     bf16 emulation vs float64: max {e.max():.3g}, mean {e.mean():.3g}")
    at = np.unravel_index(int(np.argmax(diff)), diff.shape)
    print(f"     {name} {img or 'text-only'} {dtype}: {len(ids)} ids, max abs diff {diff.max():.2e}, "
          f"mean {diff.mean():.2e}")
    assert diff.max() <= tol, (f"{name} {img} {dtype}: max |logits - reference| {diff.max():.3g} at position "
                               f"{at[0]} (of {len(ids)}) id {at[1]}; tolerance {tol:.3g}")
    if mean_tol is not None:
        assert diff.mean() <= mean_tol, f"mean |diff| {diff.mean():.3g} > {mean_tol:.3g}"


@case
def f32_tied_images():
    for img in ["square224", "odd150x97", "small30x40", "large400x300"]:
        compare("f32_tied", img)


@case
def f32_untied_image_and_text_only():
    compare("f32_untied", "odd150x97")
    compare("f32_untied", None)


@case
def one_merged_token_image():
    compare("min28", "tiny28")


@case
def sharded_and_new_layout():
    compare("sharded", "square224")
    compare("new_layout", "large400x300")


@case
def f16_checkpoint_in_fp32():
    compare("f16", "small30x40", "fp32")


@case
def bf16_checkpoint_fp32_and_bf16():
    compare("bf16", "odd150x97", "fp32")
    compare("bf16", "odd150x97", "bf16")


def greedy(name, img, n=10):
    path, ids = inputs(name, img, "gen")
    want = ref(name).generate(ids, image(img) if img else None, n)
    for extra in ([], ["--no-cache"]):
        got = json.loads(probe("generate", ckpt(name), path, str(n), *extra).strip().splitlines()[-1])
        assert got["ids"] == want, f"{name} {img} {extra}: model {got['ids']}, reference {want}"
        stop = want[-1] in ref(name).eos_ids()
        assert got["stopped"] == stop, (got, stop)
    print(f"     {name} {img or 'text-only'}: greedy {want}")


@case
def greedy_cached_and_recomputed():
    greedy("f32_untied", "square224")
    greedy("f32_tied", "odd150x97")
    greedy("new_layout", None)


finish()
