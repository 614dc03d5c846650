#!/usr/bin/env python3
"""`affordance model forward` and `affordance model generate` against the NumPy reference
(tests/reasoner/qwen_ref.py, a transcription of transformers' Qwen2.5-VL) on tiny random checkpoints
that tools/gen_tiny_qwen.py writes into WORK_DIR: F32 tied, F32 untied, BF16, sharded, and the
transformers >= 4.52 tensor names with the nested text_config.

    python3 tests/native/test_reasoner.py AFFORDANCE_EXE REPO_ROOT WORK_DIR

What must hold (issue 12, "Done means"):
- fp32 logits of every position within 1e-4 (max abs) of the reference, on images of several sizes:
  square with an empty padding window (224x224: merged grid 8x8), odd sizes whose merged grid does not
  fill a window (150x97 -> 140x84, merged 5x3), below min_pixels (30x40 -> 56x84), above max_pixels
  (400x300 -> 252x364 with max_pixels 100352), and a text-only prompt;
- the input ids the CLI writes have the chat template's structure, and exactly the image's merged-token
  count of <|image_pad|> between <|vision_start|> and <|vision_end|>;
- greedy `generate --json` ids equal the reference's greedy ids (which recompute the whole sequence each
  step, so this also checks the CLI's KV cache);
- a BF16 checkpoint run in fp32 within 1e-4 of the reference on the same (BF16-rounded) weights; run in
  bf16, within BF16_FACTOR (4) times the distance of an emulated bf16 run from float64 (see below).

Exits 77 (CTest: skipped) with a message when the CLI has no `model` command or was built without libtorch.
"""
import json
import os
import subprocess
import sys

import numpy as np

EXE = os.path.abspath(sys.argv[1])
REPO = os.path.abspath(sys.argv[2])
WORK = os.path.abspath(sys.argv[3])
sys.path.insert(0, os.path.join(REPO, "tests", "native"))
sys.path.insert(0, os.path.join(REPO, "tests", "reasoner"))
import qwen_ref as q  # noqa: E402
from testlib import case, finish  # noqa: E402

PY = sys.executable
FP32_TOL = 1e-4
# bf16 run against the float64 reference: the reference run with bfloat16 rounding wherever a bf16 run of
# transformers rounds (qwen_ref --emulate bf16) is measured first; the CLI may be at most BF16_FACTOR times
# as far (max and mean |diff|) from float64, and never beyond BF16_MAX_ABS. (On the 150x97 case the
# emulation is max 0.039, mean 0.0055 from float64, for logits of std 0.8.)
BF16_FACTOR = 4.0
BF16_MAX_ABS = 0.25
PROMPT = 'Please answer "what part of the mug can be held" with bboxs and points.'

os.makedirs(WORK, exist_ok=True)


def run(*args, check=0):
    p = subprocess.run([EXE, *args], capture_output=True, text=True)
    if check is not None:
        assert p.returncode == check, (f"exit {p.returncode} (wanted {check}) for affordance {' '.join(args)}\n"
                                       f"stdout: {p.stdout[-2000:]}\nstderr: {p.stderr[-2000:]}")
    return p


def skip_unless_model_commands():
    """`affordance model info` on a tiny checkpoint: exit 77 (skipped) when the CLI says it was built
    without libtorch or does not know the command; any other failure is a failure."""
    h = subprocess.run([EXE, "--help"], capture_output=True, text=True)
    if not any(l.split()[:1] == ["model"] for l in h.stdout.splitlines()):
        print("SKIP: this affordance has no `model` command (issue 12's reasoner is not in this build)")
        sys.exit(77)
    d = os.path.join(WORK, "probe")
    if not os.path.exists(os.path.join(d, "config.json")):
        subprocess.run([PY, os.path.join(REPO, "tools", "gen_tiny_qwen.py"), d], check=True, capture_output=True)
    p = subprocess.run([EXE, "model", "info", "--model", d, "--json"], capture_output=True, text=True)
    if p.returncode == 0:
        try:
            info = json.loads(p.stdout)
        except ValueError:
            info = {}
        if isinstance(info, dict) and "torch" in info and not info["torch"]:
            print("SKIP: this affordance was built without libtorch (model info says torch: null); install "
                  "libtorch-dev (tools/setup.sh) and configure with -DAFF_TORCH=on")
            sys.exit(77)
        return
    out = (p.stdout + p.stderr).strip()
    if "torch" in out.lower():
        print("SKIP: this affordance was built without libtorch (configure with -DAFF_TORCH=on): " + out[:400])
        sys.exit(77)
    if "unknown" in out.lower() or "usage" in out.lower():
        print("SKIP: this affordance has no `model` command: " + out[:400])
        sys.exit(77)
    print(f"FAIL: affordance model info exited {p.returncode}: {out[:2000]}")
    print("0 passed, 1 failed")
    sys.exit(1)


skip_unless_model_commands()

# ---------------------------------------------------------------------------------------------------------
# fixtures: checkpoints (by the generator's CLI, a real process) and images (PIL)

CKPTS = {
    "f32_tied": ["--seed", "11"],
    "f32_untied": ["--seed", "12", "--untied"],
    "bf16": ["--seed", "13", "--untied", "--dtype", "bf16"],
    "sharded": ["--seed", "14", "--shards", "3"],
    "new_layout": ["--seed", "15", "--untied", "--layout", "new", "--config-layout", "nested"],
}


def ckpt(name):
    d = os.path.join(WORK, name)
    if not os.path.exists(os.path.join(d, "config.json")):
        p = subprocess.run([PY, os.path.join(REPO, "tools", "gen_tiny_qwen.py"), d, *CKPTS[name]],
                           capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
    return d


IMAGES = {  # name: (width, height), and what smart_resize makes of it (min_pixels 3136, max_pixels 100352)
    "square224": (224, 224),  # 224x224 -> grid 16x16, merged 8x8: a whole empty padding window row/column
    "odd150x97": (150, 97),  # h 97, w 150 -> h 84, w 140: grid 6x10, merged 3x5, windows not filled
    "small30x40": (30, 40),  # h 40, w 30 round to 28x28 < min_pixels 3136 -> h 84, w 56
    "large400x300": (400, 300),  # above max_pixels: h 300, w 400 -> h 252, w 364, merged 9x13
}
GRIDS = {"square224": (1, 16, 16), "odd150x97": (1, 6, 10), "small30x40": (1, 6, 4), "large400x300": (1, 18, 26)}


def image(name):
    from PIL import Image
    path = os.path.join(WORK, name + ".png")
    if not os.path.exists(path):
        w, h = IMAGES[name]
        rng = np.random.default_rng(sum(name.encode()))
        # smooth structure plus noise, so resizing matters
        yy, xx = np.mgrid[0:h, 0:w]
        base = np.stack([128 + 100 * np.sin(xx / 7.0), 128 + 100 * np.cos(yy / 5.0), (xx + yy) % 256], -1)
        img = np.clip(base + rng.normal(0, 20, base.shape), 0, 255).astype(np.uint8)
        Image.fromarray(img).save(path)
    return path


REFS = {}


def ref(name):
    if name not in REFS:
        REFS[name] = q.Reference(ckpt(name))
    return REFS[name]


def forward(name, img, tag, dtype=None, prompt=PROMPT):
    out = os.path.join(WORK, f"{name}_{tag}.npy")
    ids_out = os.path.join(WORK, f"{name}_{tag}.ids.json")
    args = ["model", "forward", "--model", ckpt(name), "--prompt", prompt, "--out", out, "--ids-out", ids_out]
    if img:
        args += ["--image", image(img)]
    if dtype:
        args += ["--dtype", dtype]
    run(*args)
    logits = np.load(out)
    ids = q.read_ids(ids_out)
    return logits, ids, ids_out


def check_structure(r, ids, img, model_dir):
    """The ids: the chat template's structure, the image-pad count of the image's grid, and exactly the
    ids an independent BPE encoder (qwen_ref.bpe_encode_ascii) gives for the template's text."""
    cfg = r.cfg
    im_start = 579
    assert ids[0] == im_start, f"the ids must open with <|im_start|> ({im_start}): {ids[:5]}"
    assert ids.count(im_start) == 3, f"system, user and the generation prompt: {ids.count(im_start)} <|im_start|>"
    assert ids.count(580) == 2, "two <|im_end|> (system, user) before the generation prompt"
    n_pad = ids.count(cfg["image_token_id"])
    if img is None:
        assert n_pad == 0 and cfg["vision_start_token_id"] not in ids
        return
    t, h, w = GRIDS[img]
    s = ids.index(cfg["vision_start_token_id"])
    assert n_pad == t * h * w // 4, f"{n_pad} image pads for grid {GRIDS[img]} (want {t * h * w // 4})"
    assert ids[s + 1:s + 1 + n_pad] == [cfg["image_token_id"]] * n_pad
    assert ids[s + 1 + n_pad] == cfg["vision_end_token_id"]
    _, grid, _ = r.image_features(image(img))
    assert tuple(grid) == GRIDS[img], (grid, GRIDS[img])


def check_ids(r, ids, img, model_dir):
    check_structure(r, ids, img, model_dir)
    n_pad = ids.count(r.cfg["image_token_id"]) if img else None
    want = q.bpe_encode_ascii(q.chat_prompt(PROMPT, n_pad), os.path.join(model_dir, "tokenizer.json"))
    assert ids == want, f"the CLI's ids differ from the chat template + BPE:\n got  {ids}\n want {want}"


def compare(name, img, dtype=None, tol=FP32_TOL, mean_tol=None):
    logits, ids, _ = forward(name, img, img or "text", dtype)
    r = ref(name)
    check_ids(r, ids, img, ckpt(name))
    want = r.forward([ids], image(img) if img else None)[0][0]
    assert logits.dtype == np.float32 and logits.shape == want.shape, (logits.dtype, logits.shape, want.shape)
    diff = np.abs(logits.astype(np.float64) - want)
    at = np.unravel_index(int(np.argmax(diff)), diff.shape)
    if callable(tol):  # a tolerance computed from the reference and the ids
        tol, mean_tol = tol(r, ids, want)
    assert diff.max() <= tol, (f"{name} {img} {dtype or ''}: max |logits - reference| = {diff.max():.3g} at "
                               f"position {at[0]} id {at[1]} (tolerance {tol:.3g}); mean {diff.mean():.3g}")
    if mean_tol is not None:
        assert diff.mean() <= mean_tol, f"{name} {img} {dtype}: mean |diff| {diff.mean():.3g} > {mean_tol:.3g}"
    print(f"     {name} {img or 'text-only'} {dtype or 'fp32'}: {len(ids)} ids, max abs diff {diff.max():.2e}")
    return diff


def test_inputs(name, img, tag):
    """The CLI's test-only inputs: the reference's ids (--ids) and pixel values (--pixels, --grid)."""
    r = ref(name)
    args, n_pad = [], None
    if img:
        _, grid, pv = r.image_features(image(img))
        n_pad = grid[0] * grid[1] * grid[2] // 4
        pix = os.path.join(WORK, f"{name}_{tag}_pixels.npy")
        np.save(pix, pv)
        args += ["--pixels", pix, "--grid", ",".join(map(str, grid))]
    ids = q.bpe_encode_ascii(q.chat_prompt(PROMPT, n_pad), os.path.join(ckpt(name), "tokenizer.json"))
    ids_path = os.path.join(WORK, f"{name}_{tag}_in.json")
    with open(ids_path, "w") as f:
        json.dump({"ids": ids}, f)
    return ["--ids", ids_path] + args, ids


@case
def cli_forward_and_generate_on_reference_inputs():
    # the commands themselves (.npy and JSON outputs, greedy stop) on the reference's own ids and pixel
    # values, i.e. without the C++ tokenizer and image processor
    name, img = "f32_untied", "odd150x97"
    extra, ids = test_inputs(name, img, "testin")
    out = os.path.join(WORK, "testin.npy")
    run("model", "forward", "--model", ckpt(name), "--out", out, *extra)
    got = np.load(out)
    want = ref(name).forward([ids], image(img))[0][0]
    assert got.dtype == np.float32 and got.shape == want.shape, (got.dtype, got.shape, want.shape)
    assert np.abs(got - want).max() <= FP32_TOL, np.abs(got - want).max()
    p = run("model", "generate", "--model", ckpt(name), "--max-new-tokens", "8", "--json", *extra)
    got_ids = json.loads([l for l in p.stdout.splitlines() if l.strip().startswith("{")][-1])["ids"]
    assert got_ids == ref(name).generate(ids, image(img), 8), got_ids


@case
def f32_tied_images_of_several_sizes():
    for img in IMAGES:
        compare("f32_tied", img)


@case
def f32_untied_images_and_text_only():
    for img in ["odd150x97", "large400x300", None]:
        compare("f32_untied", img)


@case
def sharded_checkpoint():
    compare("sharded", "square224")


@case
def new_layout_nested_config():
    compare("new_layout", "odd150x97")
    compare("new_layout", None)


@case
def bf16_checkpoint_in_fp32():
    compare("bf16", "odd150x97", "fp32")


@case
def bf16_checkpoint_in_bf16():
    def bf16_tol(r, ids, want):
        em = q.Reference(ckpt("bf16"), emulate="bf16").forward([ids], image("odd150x97"))[0][0]
        d = np.abs(em - want)
        print(f"     bf16 emulation vs float64: max {d.max():.3g}, mean {d.mean():.3g}")
        assert d.max() < BF16_MAX_ABS / BF16_FACTOR, "the checkpoint's logits are too ill-conditioned for bf16"
        return BF16_FACTOR * d.max(), BF16_FACTOR * d.mean()

    compare("bf16", "odd150x97", "bf16", tol=bf16_tol)


@case
def reference_cli_agrees_with_the_module():
    # the reference's own CLI (a separate process), on the ids file the C++ wrote
    logits, ids, ids_path = forward("f32_untied", "small30x40", "refcli")
    out = os.path.join(WORK, "refcli_logits.npy")
    p = subprocess.run([PY, os.path.join(REPO, "tests", "reasoner", "qwen_ref.py"), "--model", ckpt("f32_untied"),
                        "--ids", ids_path, "--image", image("small30x40"), "--out", out], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    want = np.load(out)
    assert want.shape == logits.shape and np.abs(want - logits).max() <= FP32_TOL


def greedy(name, img, n=8):
    _, ids, _ = forward(name, img, "gen_prompt" + (img or ""))
    args = ["model", "generate", "--model", ckpt(name), "--prompt", PROMPT, "--max-new-tokens", str(n), "--json"]
    if img:
        args += ["--image", image(img)]
    p = run(*args)
    line = [l for l in p.stdout.splitlines() if l.strip().startswith("{")]
    assert line, f"no JSON on stdout: {p.stdout!r}"
    got = json.loads(line[-1])
    assert isinstance(got.get("ids"), list) and isinstance(got.get("text"), str), got
    want = ref(name).generate(ids, image(img) if img else None, n)
    assert got["ids"] == want, f"{name} {img}: generate gave {got['ids']}, the reference {want}"
    print(f"     {name} {img or 'text-only'}: greedy {want}")


@case
def greedy_generation_tied():
    greedy("f32_tied", "odd150x97")


@case
def greedy_generation_untied_and_text_only():
    greedy("f32_untied", "square224")
    greedy("f32_untied", None)


finish()
