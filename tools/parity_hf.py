#!/usr/bin/env python3
"""Parity of `affordance model forward|generate` with Hugging Face transformers, for a GPU host.

    python3 tools/parity_hf.py --exe build/bin/affordance [--work /tmp/parity] [--device cuda]
                               [--skip-7b] [--no-hf] [--max-new-tokens 8] [--json-out parity.json]

Needs PyTorch, transformers (Qwen2_5_VLForConditionalGeneration: >= 4.49), numpy and Pillow; no network.
It writes random checkpoints with tools/gen_tiny_qwen.py (a tiny F32 one, tied and untied, and unless
--skip-7b a 7B-shaped BF16 one, ~16.6 GB on disk), writes test images of several sizes, and for each
checkpoint and image:
- runs `affordance model forward --model DIR --image IMG --prompt TEXT --out X.npy --ids-out X.json
  --device D --dtype fp32 (tiny) | bf16 (7B-shaped)`;
- feeds the same input ids, with the image through transformers' slow Qwen2VLImageProcessor (PIL BICUBIC,
  the processor Affordance-R1's transformers used), to Qwen2_5_VLForConditionalGeneration loaded from
  DIR with attn_implementation="eager" in the same dtype, and compares the logits of every position;
- for the tiny checkpoint, also compares tests/reasoner/qwen_ref.py (the NumPy reference the CPU tests
  use) with transformers, which checks that reference itself;
- checks that transformers' tokenizer (tokenizer.json of the checkpoint) gives the same ids for the
  chat-template text, and that greedy `affordance model generate --json` ids equal transformers'
  generate(do_sample=False).
It prints a table (max and mean |diff|, argmax agreement, greedy agreement) and writes a JSON summary.
Exit status: 0 when every tiny fp32 comparison is within 1e-4 and every greedy sequence agrees, 1 when
one is not, 2 when the environment is missing something (the message says what).

--no-hf runs only the affordance side and the NumPy reference (what a CPU machine without transformers
can check).
"""
import argparse
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(REPO, "tests", "reasoner"))

PROMPT = 'Please answer "what part of the mug can be held" with bboxs and points.'
SYSTEM = "You are a helpful assistant."
TINY_TOL = 1e-4
IMAGES = {"square224": (224, 224), "odd150x97": (150, 97), "small30x40": (30, 40), "large400x300": (400, 300),
          "square840": (840, 840)}
TINY_IMAGES = ["square224", "odd150x97", "small30x40", "large400x300"]
BIG_IMAGES = ["square840", "odd150x97"]


def die(msg, code=2):
    print(f"parity_hf: {msg}", file=sys.stderr)
    sys.exit(code)


def need_modules(no_hf):
    missing = []
    for m in ["numpy", "PIL"] + ([] if no_hf else ["torch", "transformers"]):
        try:
            __import__(m)
        except ImportError:
            missing.append(m)
    if missing:
        die(f"missing Python module(s): {', '.join(missing)}. This script runs on a host with PyTorch and "
            f"transformers (pip install torch transformers pillow numpy); pass --no-hf to check only the "
            f"affordance side against the NumPy reference")
    if not no_hf:
        import transformers
        v = transformers.__version__
        if not hasattr(transformers, "Qwen2_5_VLForConditionalGeneration"):
            die(f"transformers {v} has no Qwen2_5_VLForConditionalGeneration (it needs >= 4.49)")
        if v.startswith("4.55.0"):
            print(f"parity_hf: warning: transformers {v} has a known Qwen2.5-VL position-id regression in "
                  f"generate (huggingface/transformers#40154, fixed by PR #40490): greedy results may differ",
                  file=sys.stderr)


def write_image(path, w, h):
    import numpy as np
    from PIL import Image
    rng = np.random.default_rng(w * 1000 + h)
    yy, xx = np.mgrid[0:h, 0:w]
    base = np.stack([128 + 100 * np.sin(xx / 7.0), 128 + 100 * np.cos(yy / 5.0), (xx + yy) % 256], -1)
    Image.fromarray(np.clip(base + rng.normal(0, 20, base.shape), 0, 255).astype(np.uint8)).save(path)


def run_cli(exe, args, timeout=1800):
    try:
        p = subprocess.run([exe, *args], capture_output=True, text=True, timeout=timeout)
    except FileNotFoundError:
        die(f"{exe}: no such executable (build the CLI with -DAFF_TORCH=on, or pass --exe)")
    except subprocess.TimeoutExpired:
        return None, f"timed out after {timeout} s"
    if p.returncode != 0:
        return None, f"exit {p.returncode}: {(p.stderr or p.stdout).strip()[-1500:]}"
    return p, None


def chat_text(n_pad, with_image=True):
    """The Qwen2.5-VL chat template's rendering of one user turn (system default, image, then text),
    with the image pad already expanded to n_pad copies, as the processor does."""
    img = "<|vision_start|>" + "<|image_pad|>" * n_pad + "<|vision_end|>" if with_image else ""
    return (f"<|im_start|>system\n{SYSTEM}<|im_end|>\n<|im_start|>user\n{img}{PROMPT}<|im_end|>\n"
            f"<|im_start|>assistant\n")


class HF:
    def __init__(self, model_dir, dtype, device):
        import torch
        import transformers
        self.torch = torch
        td = {"fp32": torch.float32, "bf16": torch.bfloat16}[dtype]
        t0 = time.time()
        cls = transformers.Qwen2_5_VLForConditionalGeneration
        # transformers 5 names the argument dtype; 4.x torch_dtype (an unknown one would be ignored)
        key = "dtype" if int(transformers.__version__.split(".")[0]) >= 5 else "torch_dtype"
        self.model = cls.from_pretrained(model_dir, attn_implementation="eager", **{key: td}).to(device).eval()
        if self.model.dtype != td:
            raise RuntimeError(f"transformers loaded the model as {self.model.dtype}, not {td}")
        self.load_s = time.time() - t0
        try:
            self.proc = transformers.Qwen2VLImageProcessor.from_pretrained(model_dir)
        except Exception as e:  # noqa: BLE001: report and go on with the NumPy processor
            print(f"parity_hf: transformers' image processor failed to load ({e}); using the reference's",
                  file=sys.stderr)
            self.proc = None
        try:
            self.tok = transformers.AutoTokenizer.from_pretrained(model_dir)
        except Exception as e:  # noqa: BLE001
            print(f"parity_hf: transformers' tokenizer failed to load ({e}): ids not cross-checked",
                  file=sys.stderr)
            self.tok = None
        with open(os.path.join(model_dir, "preprocessor_config.json")) as f:
            self.pp = json.load(f)
        self.device = device
        self.dtype = td

    def pixels(self, image_path):
        from PIL import Image
        if self.proc is None:
            import qwen_ref
            pv, grid = qwen_ref.process_image(image_path, self.pp)
            return self.torch.from_numpy(pv), self.torch.tensor([list(grid)])
        out = self.proc(images=[Image.open(image_path).convert("RGB")], return_tensors="pt")
        return out["pixel_values"], out["image_grid_thw"]

    def forward(self, ids, image_path):
        torch = self.torch
        kw = {}
        if image_path:
            pv, grid = self.pixels(image_path)
            kw = {"pixel_values": pv.to(self.device, self.dtype), "image_grid_thw": grid.to(self.device)}
        x = torch.tensor([ids], device=self.device)
        with torch.no_grad():
            out = self.model(input_ids=x, attention_mask=torch.ones_like(x), use_cache=False, **kw)
        return out.logits[0].float().cpu().numpy()

    def generate(self, ids, image_path, n, eos):
        torch = self.torch
        kw = {}
        if image_path:
            pv, grid = self.pixels(image_path)
            kw = {"pixel_values": pv.to(self.device, self.dtype), "image_grid_thw": grid.to(self.device)}
        x = torch.tensor([ids], device=self.device)
        with torch.no_grad():
            out = self.model.generate(input_ids=x, attention_mask=torch.ones_like(x), do_sample=False,
                                      max_new_tokens=n, eos_token_id=eos, pad_token_id=eos[-1], **kw)
        return out[0, len(ids):].tolist()


def compare(a, b):
    import numpy as np
    d = np.abs(a.astype(np.float64) - b.astype(np.float64))
    return {"max_abs": float(d.max()), "mean_abs": float(d.mean()),
            "argmax_agree": float((a.argmax(-1) == b.argmax(-1)).mean())}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--exe", default=os.path.join(REPO, "build", "bin", "affordance"))
    ap.add_argument("--work", default="/tmp/affordance_parity")
    ap.add_argument("--device", default="cuda", help="for both affordance and transformers (cpu, cuda, cuda:N)")
    ap.add_argument("--skip-7b", action="store_true", help="only the tiny checkpoints")
    ap.add_argument("--no-hf", action="store_true", help="no transformers: affordance vs the NumPy reference only")
    ap.add_argument("--max-new-tokens", type=int, default=8)
    ap.add_argument("--json-out", default=None, help="summary JSON (default WORK/parity.json)")
    a = ap.parse_args(argv)
    need_modules(a.no_hf)
    import numpy as np
    import gen_tiny_qwen
    import qwen_ref

    if not os.path.exists(a.exe):
        die(f"{a.exe}: no such executable (build the CLI with -DAFF_TORCH=on, or pass --exe)")
    os.makedirs(os.path.join(a.work, "img"), exist_ok=True)
    imgs = {}
    for name, (w, h) in IMAGES.items():
        imgs[name] = os.path.join(a.work, "img", name + ".png")
        if not os.path.exists(imgs[name]):
            write_image(imgs[name], w, h)
    ckpts = [("tiny_tied", dict(seed=21), "fp32", TINY_IMAGES),
             ("tiny_untied", dict(seed=22, tie=False), "fp32", TINY_IMAGES)]
    if not a.skip_7b:
        ckpts.append(("shape7b", dict(seed=23, shape="7b"), "bf16", BIG_IMAGES))
    rows, ok = [], True
    for name, opts, dtype, img_names in ckpts:
        d = os.path.join(a.work, name)
        if not os.path.exists(os.path.join(d, "config.json")):
            t0 = time.time()
            print(f"parity_hf: writing {name} into {d} ...", file=sys.stderr)
            gen_tiny_qwen.generate(d, **opts)
            print(f"parity_hf:   {time.time() - t0:.0f} s", file=sys.stderr)
        hf = None
        if not a.no_hf:
            try:
                hf = HF(d, dtype, a.device)
            except Exception as e:  # noqa: BLE001: a load failure is a result to report
                rows.append({"checkpoint": name, "error": f"transformers could not load it: {e}"})
                ok = False
                continue
        ref = qwen_ref.Reference(d) if name.startswith("tiny") else None
        eos = ref.eos_ids() if ref else None
        for img in img_names + ([None] if name.startswith("tiny") else []):
            tag = img or "text"
            row = {"checkpoint": name, "dtype": dtype, "image": tag}
            out = os.path.join(a.work, f"{name}_{tag}.npy")
            ids_out = os.path.join(a.work, f"{name}_{tag}.ids.json")
            args = ["model", "forward", "--model", d, "--prompt", PROMPT, "--out", out, "--ids-out", ids_out,
                    "--device", a.device, "--dtype", dtype]
            if img:
                args += ["--image", imgs[img]]
            t0 = time.time()
            p, err = run_cli(a.exe, args)
            row["affordance_s"] = round(time.time() - t0, 2)
            if err:
                row["error"] = f"affordance model forward: {err}"
                rows.append(row)
                ok = False
                continue
            ours = np.load(out)
            ids = qwen_ref.read_ids(ids_out)
            row["tokens"] = len(ids)
            if ref is not None:
                want = ref.forward([ids], imgs[img] if img else None)[0][0]
                row["vs_numpy_ref"] = compare(ours, want)
                if dtype == "fp32" and row["vs_numpy_ref"]["max_abs"] > TINY_TOL:
                    ok = False
            if hf is not None:
                if hf.tok is not None:
                    n_pad = ids.count(json.load(open(os.path.join(d, "config.json"))).get("image_token_id", -1))
                    hf_ids = hf.tok(chat_text(n_pad, img is not None))["input_ids"]
                    row["ids_match_hf_tokenizer"] = hf_ids == ids
                theirs = hf.forward(ids, imgs[img] if img else None)
                row["vs_transformers"] = compare(ours, theirs)
                if ref is not None:
                    row["numpy_ref_vs_transformers"] = compare(want, theirs)
                if dtype == "fp32" and row["vs_transformers"]["max_abs"] > TINY_TOL:
                    ok = False
            # greedy tokens
            gargs = ["model", "generate", "--model", d, "--prompt", PROMPT, "--max-new-tokens",
                     str(a.max_new_tokens), "--json", "--device", a.device, "--dtype", dtype]
            if img:
                gargs += ["--image", imgs[img]]
            p, err = run_cli(a.exe, gargs)
            if err:
                row["generate_error"] = err
                ok = False
            else:
                lines = [l for l in p.stdout.splitlines() if l.strip().startswith("{")]
                got = json.loads(lines[-1])["ids"] if lines else None
                row["greedy_affordance"] = got
                if ref is not None:
                    row["greedy_numpy_ref"] = ref.generate(ids, imgs[img] if img else None, a.max_new_tokens)
                    row["greedy_agree_numpy_ref"] = got == row["greedy_numpy_ref"]
                    ok = ok and row["greedy_agree_numpy_ref"]
                if hf is not None:
                    e = sorted(eos) if eos else None
                    if e is None:
                        g = json.load(open(os.path.join(d, "generation_config.json")))["eos_token_id"]
                        e = g if isinstance(g, list) else [g]
                    row["greedy_transformers"] = hf.generate(ids, imgs[img] if img else None, a.max_new_tokens, e)
                    row["greedy_agree_transformers"] = got == row["greedy_transformers"]
                    if name.startswith("tiny"):
                        ok = ok and row["greedy_agree_transformers"]
            rows.append(row)
            print_row(row)
        if hf is not None:
            del hf
    summary = {"ok": ok, "device": a.device, "tolerance_fp32": TINY_TOL, "rows": rows,
               "transformers": None if a.no_hf else __import__("transformers").__version__,
               "torch": None if a.no_hf else __import__("torch").__version__}
    path = a.json_out or os.path.join(a.work, "parity.json")
    with open(path, "w") as f:
        json.dump(summary, f, indent=2)
    print(f"parity_hf: {'OK' if ok else 'MISMATCH'}; summary in {path}")
    sys.exit(0 if ok else 1)


def print_row(r):
    parts = [f"{r['checkpoint']:12s} {r['dtype']:5s} {r['image']:13s} {r.get('tokens', 0):5d} ids"]
    for k in ("vs_numpy_ref", "vs_transformers", "numpy_ref_vs_transformers"):
        if k in r:
            parts.append(f"{k} max {r[k]['max_abs']:.2e} mean {r[k]['mean_abs']:.2e} argmax {r[k]['argmax_agree']:.3f}")
    for k in ("ids_match_hf_tokenizer", "greedy_agree_numpy_ref", "greedy_agree_transformers"):
        if k in r:
            parts.append(f"{k} {r[k]}")
    print(" | ".join(parts))


if __name__ == "__main__":
    main()
