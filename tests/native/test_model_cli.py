#!/usr/bin/env python3
"""`affordance model info|forward|generate` on tiny random checkpoints (tools/gen_tiny_qwen.py), as real
processes on real files: the generation machinery and the error paths. (Logit parity with the NumPy
transcription of transformers is tests/native/test_reasoner.py.)

    python3 tests/native/test_model_cli.py AFFORDANCE_EXE REPO_ROOT WORK_DIR

What must hold:
- `model info` reports what the files hold: the sizes of config.json, the parameter count summed here
  from the safetensors headers (read with struct + json, not with our reader), the special ids;
- KV-cache decoding gives the same tokens as recomputing the whole sequence at every step (greedy and
  seeded sampling, with an image);
- a batch of prompts of different lengths (left padded) gives the same tokens as each prompt alone;
- seeded sampling is reproducible, and another seed gives other tokens;
- a BF16 checkpoint runs in bf16 on the CPU: logits within BF16_MAX_ABS of the fp32 run of the same file;
- bad input gets exit 1 and a message naming the file and the field (never a crash): a missing shard, a
  tensor with the wrong shape or dtype, an unknown model_type, a tokenizer.json of another model type,
  an image that cannot be decoded, a prompt longer than the context.
Exits 77 (CTest: skipped) when the CLI was built without libtorch (after checking that `model info`
still works and `model forward` says how to enable it).
"""
import json
import os
import shutil
import struct
import subprocess
import sys

import numpy as np

EXE = os.path.abspath(sys.argv[1])
REPO = os.path.abspath(sys.argv[2])
WORK = os.path.abspath(sys.argv[3])
sys.path.insert(0, os.path.join(REPO, "tests", "native"))
from testlib import case, finish  # noqa: E402

PY = sys.executable
PROMPT = 'Please answer "what part of the mug can be held" with bboxs and points.'
# bf16 weights and activations (8 mantissa bits) vs the fp32 run of the same BF16 file: logits are O(1-3)
# on the tiny model; a few 2^-8 relative per op through 4 vision + 2 text layers stays well under this.
BF16_MAX_ABS = 0.25
os.makedirs(WORK, exist_ok=True)


def run(*args, check=None):
    p = subprocess.run([EXE, *args], capture_output=True, text=True)
    assert p.returncode >= 0, f"affordance {' '.join(args)} crashed (signal {-p.returncode}): {p.stderr[-1500:]}"
    if check is not None:
        assert p.returncode == check, (f"exit {p.returncode} (wanted {check}) for affordance {' '.join(args)}\n"
                                       f"stdout: {p.stdout[-1500:]}\nstderr: {p.stderr[-1500:]}")
    return p


def ckpt(name, *args):
    d = os.path.join(WORK, name)
    if not os.path.exists(os.path.join(d, "config.json")):
        p = subprocess.run([PY, os.path.join(REPO, "tools", "gen_tiny_qwen.py"), d, *args],
                           capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
    return d


def fresh_copy(src, name):
    d = os.path.join(WORK, name)
    shutil.rmtree(d, ignore_errors=True)
    shutil.copytree(src, d)
    return d


def image(name, w, h):
    from PIL import Image
    path = os.path.join(WORK, name + ".png")
    if not os.path.exists(path):
        rng = np.random.default_rng(w * 1000 + h)
        Image.fromarray(rng.integers(0, 256, (h, w, 3), dtype=np.uint8)).save(path)
    return path


def st_header(path):
    """The safetensors header, read with struct + json (the format: u64 length, JSON)."""
    with open(path, "rb") as f:
        n = struct.unpack("<Q", f.read(8))[0]
        return json.loads(f.read(n)), n


def st_rewrite_header(path, edit):
    """Applies edit(header dict) and writes the header back at the same length (space padded)."""
    h, n = st_header(path)
    edit(h)
    text = json.dumps(h, separators=(",", ":")).encode()
    assert len(text) <= n, "edited header grew"
    with open(path, "r+b") as f:
        f.seek(8)
        f.write(text + b" " * (n - len(text)))


def gen_json(*args):
    p = run("model", "generate", *args, "--json", check=0)
    rows = [json.loads(l) for l in p.stdout.splitlines() if l.strip().startswith("{")]
    assert rows, f"no JSON lines on stdout: {p.stdout!r}"
    return rows


TINY = ckpt("tiny", "--seed", "21")

# Without libtorch: info still works, forward says how to enable it, then skip.
p0 = subprocess.run([EXE, "model", "forward", "--model", TINY, "--prompt", "hi", "--out", os.path.join(WORK, "p.npy")],
                    capture_output=True, text=True)
if p0.returncode != 0 and "without libtorch" in p0.stderr:
    pi = subprocess.run([EXE, "model", "info", "--model", TINY], capture_output=True, text=True)
    assert pi.returncode == 0, pi.stderr
    assert "-DAFF_TORCH=on" in p0.stderr, p0.stderr
    print("SKIP: built without libtorch (model info works; forward says: " + p0.stderr.strip()[:200] + ")")
    sys.exit(77)


@case
def info_reports_the_files():
    cfg = json.load(open(os.path.join(TINY, "config.json")))
    h, _ = st_header(os.path.join(TINY, "model.safetensors"))
    params = sum(int(np.prod(v["shape"])) for k, v in h.items() if k != "__metadata__")
    j = json.loads(run("model", "info", "--model", TINY, "--json", check=0).stdout)
    assert j["model_type"] == "qwen2_5_vl"
    assert j["parameters"] == params, (j["parameters"], params)
    assert j["parameters_config"] == params, "config-implied count must equal the files' (tied tiny model)"
    assert j["text"]["vocab_size"] == cfg["vocab_size"] and j["text"]["num_hidden_layers"] == cfg["num_hidden_layers"]
    assert j["text"]["head_dim"] == cfg["hidden_size"] // cfg["num_attention_heads"]
    assert j["text"]["tie_word_embeddings"] is True
    assert j["vision"]["fullatt_block_indexes"] == cfg["vision_config"]["fullatt_block_indexes"]
    assert j["special_ids"]["image"] == cfg["image_token_id"]
    gen = json.load(open(os.path.join(TINY, "generation_config.json")))
    eos = gen["eos_token_id"] if isinstance(gen["eos_token_id"], list) else [gen["eos_token_id"]]
    assert j["special_ids"]["stop"] == eos
    assert j["disk_dtypes"] == "F32"
    text = run("model", "info", "--model", TINY, check=0).stdout
    assert f"{params} parameters" in text and "Qwen2_5_VLForConditionalGeneration" in text, text


@case
def kv_cache_equals_recompute():
    img = image("odd", 150, 97)
    for extra in [[], ["--temperature", "1.0", "--top-p", "0.9", "--seed", "5"]]:
        a = gen_json("--model", TINY, "--image", img, "--prompt", PROMPT, "--max-new-tokens", "12", *extra)[0]
        b = gen_json("--model", TINY, "--image", img, "--prompt", PROMPT, "--max-new-tokens", "12", "--no-kv-cache",
                     *extra)[0]
        assert a["ids"] == b["ids"], f"cached {a['ids']} vs recomputed {b['ids']} ({extra})"
        assert len(a["ids"]) >= 1


@case
def batched_equals_one_by_one():
    # three text-only prompts of different lengths, written as ids (the chat template's tokens + text ids)
    rows = [[579, 10, 20, 30, 580, 198, 579, 40, 41, 42, 43, 44, 45, 580, 579, 50],
            [579, 11, 580, 579, 51],
            [579, 12, 13, 14, 15, 16, 17, 580, 579, 52, 53]]
    path = os.path.join(WORK, "batch_ids.json")
    json.dump({"ids": rows}, open(path, "w"))
    for extra in [[], ["--temperature", "0.8", "--top-k", "20", "--seed", "9"]]:
        together = gen_json("--model", TINY, "--ids", path, "--max-new-tokens", "10", *extra)
        assert len(together) == 3
        for i, r in enumerate(rows):
            one = os.path.join(WORK, f"one_{i}.json")
            json.dump({"ids": r}, open(one, "w"))
            alone = gen_json("--model", TINY, "--ids", one, "--max-new-tokens", "10", *extra)[0]
            if extra:  # a row's sampler is seeded with seed + its row index
                seed = str(9 + i)
                alone = gen_json("--model", TINY, "--ids", one, "--max-new-tokens", "10", *extra[:-1], seed)[0]
            assert together[i]["ids"] == alone["ids"], f"row {i}: batched {together[i]['ids']} vs alone {alone['ids']}"


@case
def batched_with_an_image_and_copies():
    img = image("sq", 224, 224)
    rows = gen_json("--model", TINY, "--image", img, "--prompt", PROMPT, "--max-new-tokens", "6", "--batch-copies", "3")
    alone = gen_json("--model", TINY, "--image", img, "--prompt", PROMPT, "--max-new-tokens", "6")[0]
    assert all(r["ids"] == alone["ids"] for r in rows), (rows, alone)


@case
def seeded_sampling_is_reproducible():
    args = ["--model", TINY, "--prompt", PROMPT, "--max-new-tokens", "16", "--temperature", "2.0"]
    a = gen_json(*args, "--seed", "1")[0]["ids"]
    b = gen_json(*args, "--seed", "1")[0]["ids"]
    c = gen_json(*args, "--seed", "2")[0]["ids"]
    g = gen_json("--model", TINY, "--prompt", PROMPT, "--max-new-tokens", "16")[0]["ids"]
    assert a == b, (a, b)
    assert a != c, f"seeds 1 and 2 gave the same 16 tokens {a}"
    assert a != g or len(set(a)) > 1, "temperature 2 sampled exactly the greedy sequence"


@case
def bf16_runs_on_cpu():
    d = ckpt("bf16", "--seed", "22", "--dtype", "bf16", "--untied")
    img = image("odd", 150, 97)
    out32, out16 = os.path.join(WORK, "l32.npy"), os.path.join(WORK, "l16.npy")
    run("model", "forward", "--model", d, "--image", img, "--prompt", PROMPT, "--out", out32, check=0)
    run("model", "forward", "--model", d, "--image", img, "--prompt", PROMPT, "--out", out16, "--dtype", "bf16", check=0)
    a, b = np.load(out32), np.load(out16)
    assert a.shape == b.shape and b.dtype == np.float32
    diff = np.abs(a - b).max()
    assert 0 < diff <= BF16_MAX_ABS, f"bf16 vs fp32 max abs {diff} (bound {BF16_MAX_ABS})"
    print(f"     bf16 vs fp32 logits: max abs {diff:.3g}, mean {np.abs(a - b).mean():.3g}")
    ids = gen_json("--model", d, "--image", img, "--prompt", PROMPT, "--max-new-tokens", "4", "--dtype", "bf16")[0]["ids"]
    assert 1 <= len(ids) <= 4


def expect_error(args, *needles):
    p = run(*args, check=1)
    for n in needles:
        assert n in p.stderr, f"{n!r} not in the message: {p.stderr!r}"
    return p.stderr


def forward_args(d, img=None, prompt=PROMPT):
    a = ["model", "forward", "--model", d, "--prompt", prompt, "--out", os.path.join(WORK, "bad.npy")]
    return a + (["--image", img] if img else [])


@case
def missing_shard_is_named():
    d = fresh_copy(ckpt("sharded", "--seed", "23", "--shards", "3"), "bad_shard")
    ix = json.load(open(os.path.join(d, "model.safetensors.index.json")))
    victim = sorted(set(ix["weight_map"].values()))[1]
    os.remove(os.path.join(d, victim))
    expect_error(forward_args(d), victim, "missing")
    expect_error(["model", "info", "--model", d], victim, "missing")


@case
def wrong_shape_is_named():
    d = fresh_copy(TINY, "bad_shape")
    st_rewrite_header(os.path.join(d, "model.safetensors"),
                      lambda h: h["model.norm.weight"].__setitem__("shape", [8, 8]))
    expect_error(forward_args(d), "model.norm.weight", "shape [8, 8]", "[64]", "model.safetensors")


@case
def wrong_dtype_is_named():
    d = fresh_copy(TINY, "bad_dtype")
    st_rewrite_header(os.path.join(d, "model.safetensors"),
                      lambda h: h["model.norm.weight"].__setitem__("dtype", "I32"))
    expect_error(forward_args(d), "model.norm.weight", "I32", "model.safetensors")


@case
def overlapping_offsets_are_refused():
    d = fresh_copy(TINY, "bad_offsets")
    def edit(h):
        t = h["model.norm.weight"]
        a, b = t["data_offsets"]
        t["data_offsets"] = [a - 4, b - 4]
    st_rewrite_header(os.path.join(d, "model.safetensors"), edit)
    err = expect_error(["model", "info", "--model", d], "model.safetensors")
    assert "overlap" in err or "hole" in err or "tile" in err, err


@case
def unknown_model_type_is_refused():
    d = fresh_copy(TINY, "bad_type")
    cfg = json.load(open(os.path.join(d, "config.json")))
    cfg["model_type"] = "llama"
    json.dump(cfg, open(os.path.join(d, "config.json"), "w"))
    expect_error(forward_args(d), "config.json", "model_type", "llama")
    expect_error(["model", "info", "--model", d], "config.json", "model_type")


@case
def tokenizer_of_another_model_type_is_refused():
    d = fresh_copy(TINY, "bad_tok")
    tj = json.load(open(os.path.join(d, "tokenizer.json")))
    tj["model"]["type"] = "WordPiece"
    json.dump(tj, open(os.path.join(d, "tokenizer.json"), "w"))
    expect_error(forward_args(d), "tokenizer.json", "model.type")


@case
def undecodable_image_is_named():
    bad = os.path.join(WORK, "broken.png")
    with open(bad, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\nthis is not a png")
    expect_error(forward_args(TINY, bad), "broken.png")
    expect_error(["model", "generate", "--model", TINY, "--image", bad, "--prompt", PROMPT], "broken.png")


@case
def prompt_longer_than_the_context():
    d = fresh_copy(TINY, "short_ctx")
    cfg = json.load(open(os.path.join(d, "config.json")))
    cfg["max_position_embeddings"] = 40
    json.dump(cfg, open(os.path.join(d, "config.json"), "w"))
    expect_error(forward_args(d, image("sq", 224, 224)), "max_position_embeddings", "context", "config.json")
    # text fits, but not with the new tokens
    expect_error(["model", "generate", "--model", d, "--prompt", "hi", "--max-new-tokens", "100"],
                 "max_position_embeddings", "new tokens")


def small_dataset(name, n):
    """The bundled sample cut to its first n samples (images copied as they are)."""
    d = os.path.join(WORK, name)
    shutil.rmtree(d, ignore_errors=True)
    shutil.copytree(os.path.join(REPO, "assets", "sample"), d, ignore=shutil.ignore_patterns("review", "predictions.jsonl"))
    lines = open(os.path.join(d, "samples.jsonl")).read().splitlines()[:n]
    open(os.path.join(d, "samples.jsonl"), "w").write("\n".join(lines) + "\n")
    return d, [json.loads(l)["id"] for l in lines]


@case
def infer_with_the_local_model_writes_resumable_prediction_lines():
    data, ids = small_dataset("ds2", 2)
    out = os.path.join(WORK, "pred_local.jsonl")
    if os.path.exists(out):
        os.remove(out)
    p = run("infer", "--model", TINY, "--data", data, "--out", out, "--max-new-tokens", "5", "--batch", "2", check=0)
    assert "ETA" in p.stderr, p.stderr
    lines = [json.loads(l) for l in open(out)]
    assert [l["id"] for l in lines] == ids
    for l in lines:
        assert l["coords"] == "model840" and l["resize"] == "squash840" and l["source"] == "model", l
        assert l["prompt"].startswith("affordance-r1/eval@") and isinstance(l["response"], str)
        assert 1 <= l["usage"]["completion_tokens"] <= 5 and l["finish_reason"] in ("stop", "length")
        # the 840x840 squash, then the tiny checkpoint's processor (max_pixels 100352): smart_resize to 308x308
        # (beta = sqrt(705600 / 100352), floor(840 / beta / 28) * 28), grid 22x22, 121 image tokens + the text
        assert l["usage"]["prompt_tokens"] > 121 + 50, l["usage"]
    p = run("infer", "--model", TINY, "--data", data, "--out", out, "--max-new-tokens", "5", check=0)
    assert "0 new" in p.stderr and len(open(out).read().splitlines()) == 2, p.stderr
    # batch 2 and batch 1 give the same greedy answers
    out1 = os.path.join(WORK, "pred_local_b1.jsonl")
    if os.path.exists(out1):
        os.remove(out1)
    run("infer", "--model", TINY, "--data", data, "--out", out1, "--max-new-tokens", "5", "--batch", "1", check=0)
    assert [json.loads(l)["response"] for l in open(out1)] == [l["response"] for l in lines]


@case
def infer_model_that_is_not_a_checkpoint():
    data, _ = small_dataset("ds1", 1)
    p = run("infer", "--model", os.path.join(WORK, "no_such_dir"), "--data", data,
            "--out", os.path.join(WORK, "x.jsonl"))
    assert p.returncode != 0 and "config.json" in p.stderr, p.stderr


@case
def engine_takes_a_checkpoint_folder_as_its_reasoner():
    data, ids = small_dataset("ds_engine", 2)
    cfg = os.path.join(WORK, "engine_local.json")
    shutil.rmtree(os.path.join(WORK, "engine_local"), ignore_errors=True)
    json.dump({"format": "affordance-studio/engine", "version": 1, "work_dir": "engine_local",
               "infer": {"model": os.path.relpath(TINY, WORK), "max_tokens": 4, "batch": 2},
               "segment": {"segmenter": "grabcut", "threads": 1}, "judge": {"policy": "accept=7,reject=3"}},
              open(cfg, "w"))
    p = run("engine", "--data", data, "--config", cfg)
    assert p.returncode == 0, p.stderr[-1500:]
    pred = [json.loads(l) for l in open(os.path.join(WORK, "engine_local", "predictions.jsonl"))]
    assert [l["id"] for l in pred] == ids and all(l["source"] == "model" and l["coords"] == "model840" for l in pred)
    assert all(l["model"] == TINY for l in pred), [l["model"] for l in pred]
    summ = json.load(open(os.path.join(WORK, "engine_local", "summary.json")))
    assert [s["step"] for s in summ["steps"]][0] == "infer" and summ["infer"]["lines"] == 2, summ["infer"]


finish()
