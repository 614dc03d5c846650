#!/usr/bin/env python3
"""The reasoner's inputs made by the C++ side against the NumPy reference (tests/reasoner/qwen_ref.py):
`affordance preprocess` (engine/ image processor) must give the reference's pixel values bit for bit and
its image_grid_thw, and `affordance tokenize --chat` (engine/ tokenizer + chat template), when present,
the reference's ids on a tiny checkpoint's tokenizer.json. The reference is a separate transcription of
transformers' processor (PIL BICUBIC, float64 rescale, float32 normalise, the patch flattening).

    python3 tests/native/test_reasoner_inputs.py AFFORDANCE_EXE REPO_ROOT WORK_DIR [TOKENIZER_PROBE]

With TOKENIZER_PROBE (tests/native/tokenizer_probe, the engine's tokenizer), also ~600 ASCII strings (the
chat prompts, answer JSON, random printable text with contractions, digits, whitespace runs) must encode
to the reference encoder's ids on the tiny tokenizer.json, whose merges differ from Qwen2's.

Exits 77 (skipped) when the CLI has no `preprocess` command.
"""
import json
import os
import subprocess
import sys

import numpy as np

EXE = os.path.abspath(sys.argv[1])
REPO = os.path.abspath(sys.argv[2])
WORK = os.path.abspath(sys.argv[3])
TOK_PROBE = os.path.abspath(sys.argv[4]) if len(sys.argv) > 4 else None
sys.path.insert(0, os.path.join(REPO, "tests", "native"))
sys.path.insert(0, os.path.join(REPO, "tests", "reasoner"))
sys.path.insert(0, os.path.join(REPO, "tools"))
import gen_tiny_qwen as gen  # noqa: E402
import qwen_ref as q  # noqa: E402
from testlib import case, finish  # noqa: E402

os.makedirs(WORK, exist_ok=True)
HELP = subprocess.run([EXE, "--help"], capture_output=True, text=True).stdout
COMMANDS = {l.split()[0] for l in HELP.splitlines() if l.startswith("  ") and l.split()}
if "preprocess" not in COMMANDS:
    print("SKIP: this affordance has no `preprocess` command (the image processor is not in this build)")
    sys.exit(77)

MODEL = os.path.join(WORK, "tiny")
if not os.path.exists(os.path.join(MODEL, "config.json")):
    gen.generate(MODEL, seed=41)
PP = json.load(open(os.path.join(MODEL, "preprocessor_config.json")))


def write_image(name, w, h, mode="RGB"):
    from PIL import Image
    path = os.path.join(WORK, name + ".png")
    yy, xx = np.mgrid[0:h, 0:w]
    base = np.stack([128 + 100 * np.sin(xx / 7.0), 128 + 100 * np.cos(yy / 5.0), (xx * 3 + yy) % 256], -1)
    noise = np.random.default_rng(w * 7 + h).normal(0, 25, base.shape)
    img = Image.fromarray(np.clip(base + noise, 0, 255).astype(np.uint8))
    if mode == "RGBA":  # a varying, partly transparent alpha: transformers' convert_to_rgb drops it
        alpha = ((xx * 5 + yy * 3) % 256).astype(np.uint8)
        img = Image.fromarray(np.dstack([np.asarray(img), alpha]), "RGBA")
    elif mode != "RGB":
        img = img.convert(mode)
    img.save(path)
    return path


def check(name, w, h, mode="RGB", want_grid=None):
    path = write_image(name, w, h, mode)
    out = os.path.join(WORK, name + ".npy")
    p = subprocess.run([EXE, "preprocess", "--image", path, "--model", MODEL, "--out", out, "--json"],
                       capture_output=True, text=True)
    assert p.returncode == 0, f"preprocess {name}: exit {p.returncode}: {p.stderr[-1500:]}"
    info = json.loads(p.stdout.strip().splitlines()[-1])
    pv, grid = q.process_image(path, PP)
    assert tuple(info["image_grid_thw"]) == tuple(grid), (info["image_grid_thw"], grid)
    if want_grid:
        assert tuple(grid) == want_grid, (grid, want_grid)
    got = np.load(out)
    assert got.dtype == np.float32 and got.shape == pv.shape, (got.dtype, got.shape, pv.shape)
    bad = got.view(np.uint32) != pv.view(np.uint32)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise AssertionError(f"{name}: {int(bad.sum())} of {bad.size} values differ; first at row {r} col {c}: "
                             f"{got[r, c]!r} vs reference {pv[r, c]!r}")
    print(f"     {name} ({w}x{h} {mode}) -> grid {tuple(grid)}: {pv.size} values bit-identical")


@case
def pixel_values_bit_identical():
    check("square224", 224, 224, want_grid=(1, 16, 16))  # no resize
    check("odd150x97", 150, 97, want_grid=(1, 6, 10))  # BICUBIC up/down to 84 x 140
    check("small30x40", 30, 40, want_grid=(1, 6, 4))  # below min_pixels: scaled up
    check("large400x300", 400, 300, want_grid=(1, 18, 26))  # above max_pixels: scaled down
    check("half70", 70, 98, want_grid=(1, 8, 4))  # 70/28 = 2.5 rounds to 2 (half to even), 98/28 = 3.5 to 4


@case
def grey_image_is_made_rgb():
    check("grey61x45", 61, 45, mode="L", want_grid=(1, 4, 4))


@case
def alpha_is_dropped():
    check("rgba84x56", 84, 56, mode="RGBA", want_grid=(1, 4, 6))


@case
def chat_ids_on_the_tiny_tokenizer():
    if "tokenize" not in COMMANDS:
        print("     (no `tokenize` command in this build: not checked)")
        return
    prompt = 'Please answer "what part of the mug can be held" with bboxs and points.'
    p = subprocess.run([EXE, "tokenize", "--model", MODEL, "--text", prompt, "--chat", "--json"],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    got = json.loads(p.stdout)["ids"]
    want = q.bpe_encode_ascii(q.chat_prompt(prompt, 1), os.path.join(MODEL, "tokenizer.json"))
    assert got == want, f"tokenize --chat: {got}\n reference: {want}"


def ascii_strings():
    rng = np.random.default_rng(42)
    out = [q.chat_prompt("What part of the cup can be held?", 4), q.chat_prompt("Text only, no image."),
           '<answer>[{"bbox_2d": [330, 120, 560, 410], "point_2d": [445, 265], "label": "handle"}]</answer>',
           "<think>It's the handle; we'll grasp it.</think>\n<rethink>I'm sure they've it right.</rethink>",
           "  leading spaces,\ttabs\tand trailing   ", "line one\n\n\nline two\r\nthree", "3333 12,34.5 -7e3",
           "DON'T SHOUT'S 'LL 'D", "a  b   c    d", "!!!???...,,,;;;", "x\n", "\n", " ", "<|im_end|><|im_start|>"]
    alphabet = list("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789") * 3 + \
        list(" " * 20 + "\n\t'\".,:;!?-_()[]{}<>/\\|@#$%^&*+=~`") + ["'s", "'t", "'re", "'ll", " the", "ing"]
    for _ in range(600):
        n = int(rng.integers(1, 40))
        out.append("".join(alphabet[int(i)] for i in rng.integers(0, len(alphabet), n)))
    return out


@case
def engine_tokenizer_on_the_tiny_vocabulary():
    if TOK_PROBE is None or not os.path.exists(TOK_PROBE):
        print("     (no tokenizer_probe given: not checked)")
        return
    strings = ascii_strings()
    path = os.path.join(WORK, "strings.jsonl")
    with open(path, "w") as f:
        for t in strings:
            f.write(json.dumps({"text": t}) + "\n")
    tj = os.path.join(MODEL, "tokenizer.json")
    p = subprocess.run([TOK_PROBE, tj, path], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr[-2000:]
    rows = [json.loads(l) for l in p.stdout.splitlines() if l.strip()]
    assert len(rows) == len(strings), (len(rows), len(strings))
    bad = []
    for t, r in zip(strings, rows):
        want = q.bpe_encode_ascii(t, tj)
        if r["ids"] != want:
            bad.append((t, r["ids"], want))
        elif r["decoded"] != t:
            bad.append((t, "decoded", r["decoded"]))
    assert not bad, f"{len(bad)} of {len(strings)} strings differ; first: {bad[0]!r}"
    print(f"     {len(strings)} strings: the engine's ids equal the reference encoder's; decode(encode(x)) == x")


finish()
