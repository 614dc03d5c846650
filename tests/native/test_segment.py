"""Integration tests of `affordance segment` with the GrabCut backend: the bundled sample end to end
(responses in model840 space -> masks -> `affordance eval`), a small drawn fixture for clipping, tiny
boxes and whole-image boxes, bad input, resuming a killed run, and GrabCut's quality with GT prompts.

Expected values are computed here from the specs (the 840 -> original rule of
docs/reference/affordance-r1.md section 2, COCO RLE via coco_ref.py), never from our own code.

usage: test_segment.py BUILD_BIN_DIR SOURCE_DIR [SAM_MODELS_DIR]   (Debian's /usr/bin/python3 + python3-numpy)
SAM_MODELS_DIR: the tiny analytic SAM / SAM 2 models of tools/gen_test_models.py (builds with ONNX
Runtime); their decoders' best candidate is the prompt box, which checks the SAM path of the command."""
import json
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import time
import zlib

import numpy as np

import coco_ref as ref
from testlib import read_jsonl, write_png_rgb

AFF = os.path.join(sys.argv[1], "affordance")
SRC = sys.argv[2]
SAM_MODELS = sys.argv[3] if len(sys.argv) > 3 and sys.argv[3] else None
SAMPLE = os.path.join(SRC, "assets", "sample")
SAMPLE_PRED = os.path.join(SAMPLE, "predictions.jsonl")
# GrabCut prompted with the GT box and point of each sample of assets/sample: mean IoU measured
# 0.8186 (OpenCV 4.6, 5 iterations, margin 0.5 of the box's longer side, crops downscaled to 512 px).
# The floor sits a little below it.
GT_PROMPT_FLOOR = 0.78
results = {"passed": 0, "failed": 0}
timings = {}


def case(fn):
    try:
        t = time.time()
        fn()
        results["passed"] += 1
        print(f"ok   {fn.__name__} ({time.time() - t:.1f} s)")
    except AssertionError as e:
        results["failed"] += 1
        print(f"FAIL {fn.__name__}: {e}")
    return fn


def run(*args, check=None):
    p = subprocess.run([AFF, *args], capture_output=True, text=True)
    if check is not None:
        assert p.returncode == check, f"exit {p.returncode} (wanted {check}) for {args}\nstdout: {p.stdout}\nstderr: {p.stderr}"
    return p


# --- PNG: written by testlib.write_png_rgb (from the PNG spec, RFC 2083); read back here ---------------

def png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n", path
    w, h = struct.unpack(">II", head[16:24])
    return w, h


def read_png_grey(path):
    """8-bit, non-interlaced PNG (grey, grey+alpha, RGB, RGBA) -> HxW array of the first channel."""
    data = open(path, "rb").read()
    pos, idat, hdr = 8, b"", None
    while pos < len(data):
        n = struct.unpack(">I", data[pos:pos + 4])[0]
        t = data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + n]
        if t == b"IHDR":
            hdr = struct.unpack(">IIBBBBB", body)
        elif t == b"IDAT":
            idat += body
        pos += 12 + n
    w, h, depth, ctype, _, _, interlace = hdr
    assert depth == 8 and interlace == 0, hdr
    bpp = {0: 1, 2: 3, 4: 2, 6: 4}[ctype]
    raw = zlib.decompress(idat)
    stride = w * bpp
    out = np.zeros((h, stride), np.int32)
    prev = np.zeros(stride, np.int32)
    for y in range(h):
        f = raw[y * (stride + 1)]
        line = np.frombuffer(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)], np.uint8).astype(np.int32)
        if f == 0:
            cur = line.copy()
        elif f == 1:  # sub: a running sum per channel
            cur = (np.cumsum(line.reshape(w, bpp), axis=0) & 0xFF).reshape(-1)
        elif f == 2:  # up
            cur = (line + prev) & 0xFF
        else:  # average, Paeth: pixel by pixel
            cur = np.zeros(stride, np.int32)
            for x in range(stride):
                a = cur[x - bpp] if x >= bpp else 0
                b = prev[x]
                c = prev[x - bpp] if x >= bpp else 0
                if f == 3:
                    pr = (a + b) // 2
                else:
                    p = a + b - c
                    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                    pr = a if (pa <= pb and pa <= pc) else (b if pb <= pc else c)
                cur[x] = (line[x] + pr) & 0xFF
        out[y] = cur
        prev = cur
    return out[:, ::bpp].astype(np.uint8)


# --- the sample -------------------------------------------------------------------------------------

SAMPLES = {s["id"]: s for s in read_jsonl(os.path.join(SAMPLE, "samples.jsonl"))}
tmp = tempfile.mkdtemp(prefix="aff-segment-test-")
OUT = os.path.join(tmp, "out", "segmented.jsonl")  # the folder does not exist yet: segment makes it


GT_CACHE = {}


def gt_union(s):
    if s["id"] in GT_CACHE:
        return GT_CACHE[s["id"]]
    m = np.zeros((s["height"], s["width"]), bool)
    for g in s["gt"]["masks"]:
        if isinstance(g, str):
            m |= read_png_grey(os.path.join(SAMPLE, g)) != 0
        else:
            m |= ref.obj_to_mask(g) != 0
    GT_CACHE[s["id"]] = m
    return m


def to_original(v, size):
    """ref: affordance-r1.md section 2: x' = int(x * W / 840 + 0.5), separate factors per axis."""
    w, h = size
    return [int(c * (w if k % 2 == 0 else h) / 840 + 0.5) for k, c in enumerate(v)]


def answer_items(response):
    m = re.search(r"<answer>\s*(.*?)\s*</answer>", response, re.S)
    return json.loads(m.group(1)) if m else []


@case
def sample_segments_with_grabcut():
    t = time.time()
    p = run("segment", "--data", SAMPLE, "--pred", SAMPLE_PRED, "--segmenter", "grabcut", "--out", OUT, check=0)
    timings["sample"] = time.time() - t
    assert "14/14" in p.stderr and "ETA" in p.stderr, p.stderr  # progress on stderr
    assert os.path.exists(OUT) and not os.path.exists(OUT + ".partial")
    ins = read_jsonl(SAMPLE_PRED)
    outs = read_jsonl(OUT)
    assert [o["id"] for o in outs] == [i["id"] for i in ins], "one output line per input line, in input order"
    for i, o in zip(ins, outs):
        for k, v in i.items():
            if k != "masks":
                assert o[k] == v, (o["id"], k)  # the input line is kept
        s = SAMPLES[o["id"]]
        size = (s["width"], s["height"])
        assert o["segmenter"] == "grabcut" and o["prompts"] == "answer" and o["items_coords"] == "original", o["id"]
        n = len(o["items"])
        assert len(o["item_masks"]) == n and len(o["scores"]) == n and len(o["clipped"]) == n, o["id"]
        want = answer_items(i["response"])
        assert n == len(want), (o["id"], n, len(want))
        for got, w in zip(o["items"], want):  # items in ORIGINAL pixels, by the reference rule
            assert got["bbox_2d"] == to_original(w["bbox_2d"], size), (o["id"], got, w)
            assert got["point_2d"] == to_original(w["point_2d"], size), (o["id"], got, w)
            assert got["affordance"] == w["affordance"]
        for sc in o["scores"]:
            assert sc == {"candidates": [], "chosen": 0}, sc  # GrabCut: one candidate, no scores
        assert o["clipped"] == [False] * n, o["id"]  # the sample's answers all lie inside their images
        # masks: the union of item_masks, one RLE, the image's size
        if n == 0:
            assert o["masks"] == [] and o["item_masks"] == [], o["id"]
            assert any("no parseable answer" in note for note in o["segment_notes"]), o
            continue
        assert len(o["masks"]) == 1, o["id"]
        union = np.zeros((s["height"], s["width"]), bool)
        for m, it in zip(o["item_masks"], o["items"]):
            a = ref.obj_to_mask(m) != 0
            assert a.shape == (s["height"], s["width"])
            assert a.sum() > 0, (o["id"], "empty GrabCut mask")
            x1, y1, x2, y2 = it["bbox_2d"]
            ys, xs = np.nonzero(a)
            assert xs.min() >= x1 and xs.max() <= x2 and ys.min() >= y1 and ys.max() <= y2, (o["id"], "mask leaves its box")
            union |= a
        assert (ref.obj_to_mask(o["masks"][0]) != 0).tolist() == union.tolist(), o["id"]
    ids = [o["id"] for o in outs]
    assert [o["items"] for o in outs][ids.index("scissors_handles")].__len__() == 2


@case
def every_mask_has_the_image_size():
    for o in read_jsonl(OUT):
        s = SAMPLES[o["id"]]
        w, h = png_size(os.path.join(SAMPLE, s["image"]))
        assert (w, h) == (s["width"], s["height"])
        for m in o["masks"] + o["item_masks"]:
            assert m["size"] == [h, w], (o["id"], m["size"], (h, w))
            assert sum(ref.string_to_counts(m["counts"])) == h * w


@case
def eval_scores_the_output_directly():
    p = run("eval", "--data", SAMPLE, "--pred", OUT, check=0)
    for word in ["gIoU", "cIoU", "P@50", "P@50:95", "missing 1"]:
        assert word in p.stdout, (word, p.stdout)
    got = json.loads(run("eval", "--data", SAMPLE, "--pred", OUT, "--json", "-", check=0).stdout)
    outs = {o["id"]: o for o in read_jsonl(OUT)}
    pairs = []
    for sid, s in SAMPLES.items():
        g = gt_union(s)
        pm = ref.obj_to_mask(outs[sid]["masks"][0]) != 0 if sid in outs and outs[sid]["masks"] else np.zeros_like(g)
        pairs.append((int((g & pm).sum()), int((g | pm).sum())))
    want = ref.metrics(pairs)
    assert abs(got["gIoU"] - want["gIoU"]) < 1e-12 and abs(got["cIoU"] - want["cIoU"]) < 1e-12, (got, want)
    print(f"     sample, answer prompts: gIoU {got['gIoU']:.4f} cIoU {got['cIoU']:.4f}")


@case
def gt_prompts_mean_iou_above_floor():
    out = os.path.join(tmp, "gt.jsonl")
    t = time.time()
    run("segment", "--data", SAMPLE, "--gt-prompts", "--segmenter", "grabcut", "--out", out, check=0)
    timings["gt"] = time.time() - t
    outs = read_jsonl(out)
    assert [o["id"] for o in outs] == list(SAMPLES), "without --pred: every dataset sample, in order"
    ious = []
    for o in outs:
        s = SAMPLES[o["id"]]
        assert o["prompts"] == "gt"
        assert [it["bbox_2d"] for it in o["items"]] == s["gt"]["boxes"], o["id"]
        assert [it["point_2d"] for it in o["items"]] == s["gt"]["points"], o["id"]
        g = gt_union(s)
        pm = ref.obj_to_mask(o["masks"][0]) != 0
        ious.append((g & pm).sum() / (g | pm).sum())
    mean = float(np.mean(ious))
    print(f"     GrabCut with GT prompts: mean IoU {mean:.4f} (floor {GT_PROMPT_FLOOR}); "
          + " ".join(f"{sid}={v:.2f}" for sid, v in zip(SAMPLES, ious)))
    assert mean >= GT_PROMPT_FLOOR, (mean, GT_PROMPT_FLOOR)
    # with --pred, the lines are the predictions' but the prompts the GT's
    sub = os.path.join(tmp, "sub.jsonl")
    with open(sub, "w") as f:
        f.writelines(l for l in open(SAMPLE_PRED) if '"cup_opening"' in l or '"bottle_cap"' in l)
    out2 = os.path.join(tmp, "gt2.jsonl")
    run("segment", "--data", SAMPLE, "--pred", sub, "--gt-prompts", "--segmenter", "grabcut", "--out", out2, check=0)
    o2 = read_jsonl(out2)
    by_id = {o["id"]: o for o in outs}
    assert [o["id"] for o in o2] == ["cup_opening", "bottle_cap"], "with --pred: its lines"
    assert all(o["masks"] == by_id[o["id"]]["masks"] and o["prompts"] == "gt" for o in o2), "GT prompts give the same masks"


@case
def resume_after_a_killed_run():
    full = open(OUT).read().splitlines(keepends=True)
    out = os.path.join(tmp, "resumed.jsonl")
    with open(out + ".partial", "w") as f:  # 5 committed lines and a torn 6th, as a kill leaves it
        f.write("".join(full[:5]) + full[5][: len(full[5]) // 2])
    t = time.time()
    p = run("segment", "--data", SAMPLE, "--pred", SAMPLE_PRED, "--segmenter", "grabcut", "--out", out, "--threads", "1", check=0)
    timings["resume_9_lines_1_thread"] = time.time() - t
    assert "resuming: 5 of 14" in p.stderr, p.stderr
    assert open(out).read() == "".join(full), "resumed output (1 thread) differs from the full run (all cores)"
    assert not os.path.exists(out + ".partial")
    # a partial file from another run is refused, and discarded with --restart
    sub = os.path.join(tmp, "sub2.jsonl")
    with open(sub, "w") as f:
        f.writelines(l for l in open(SAMPLE_PRED) if '"cup_opening"' in l)
    other = json.loads([l for l in full if '"cup_opening"' in l][0])
    other["segmenter"] = "sam2:enc.onnx"
    with open(out + ".partial", "w") as f:
        f.write(json.dumps(other) + "\n")
    p = run("segment", "--data", SAMPLE, "--pred", sub, "--segmenter", "grabcut", "--out", out, check=1)
    assert out + ".partial" in p.stderr and "--restart" in p.stderr and "sam2:enc.onnx" in p.stderr, p.stderr
    other["segmenter"] = "grabcut"
    other["response"] = "an older response"
    with open(out + ".partial", "w") as f:
        f.write(json.dumps(other) + "\n")
    p = run("segment", "--data", SAMPLE, "--pred", sub, "--segmenter", "grabcut", "--out", out, check=1)
    assert "differs from its input line in field 'response'" in p.stderr, p.stderr
    run("segment", "--data", SAMPLE, "--pred", sub, "--segmenter", "grabcut", "--out", out, "--restart", check=0)
    assert read_jsonl(out)[0]["segmenter"] == "grabcut"
    assert read_jsonl(out)[0]["masks"] == json.loads([l for l in full if '"cup_opening"' in l][0])["masks"]


# --- a drawn fixture: clipping, tiny boxes, whole-image boxes, bad input ------------------------------

FIX = os.path.join(tmp, "fixture")
W, H = 96, 64
os.makedirs(os.path.join(FIX, "images"))
rng = np.random.default_rng(3)
img = np.clip(rng.normal(40, 4, (H, W, 3)), 0, 255)
yy, xx = np.mgrid[0:H, 0:W]
RED = (xx >= 60) & (yy >= 10) & (yy <= 40)  # touches the right edge
BLUE = (xx - 20) ** 2 + (yy - 45) ** 2 <= 100
img[RED] = [200, 30, 30]
img[BLUE] = [30, 40, 210]
write_png_rgb(os.path.join(FIX, "images", "fix.png"), img)
fix_samples = []
for sid, gt, image in [("edge", RED, "fix.png"), ("tiny", BLUE, "fix.png"), ("model", RED, "fix.png"),
                       ("whole", RED | BLUE, "fix.png"), ("noimg", RED, "absent.png")]:
    fix_samples.append({"id": sid, "image": f"images/{image}", "width": W, "height": H,
                        "gt": {"masks": [ref.rle_obj(gt)]}})
with open(os.path.join(FIX, "samples.jsonl"), "w") as f:
    f.write("".join(json.dumps(s) + "\n" for s in fix_samples))

FIX_LINES = {
    # box past the right edge (original pixels) and a box inside the image
    "edge": {"id": "edge", "coords": "original", "items": [
        {"bbox_2d": [55, 5, 120, 45], "point_2d": [75, 25], "affordance": "hold"},
        {"bbox_2d": [7, 32, 33, 58], "point_2d": [20, 45], "affordance": "press"}]},
    # a 2x2 box (returned as the mask) and an item without a box (not segmented)
    "tiny": {"id": "tiny", "coords": "original", "items": [
        {"bbox_2d": [2, 2, 3, 3], "point_2d": [2, 2], "affordance": "poke"},
        {"point_2d": [20, 45], "affordance": "press"}]},
    # a response in model840 space whose box runs past 840
    "model": {"id": "model", "coords": "model840", "response":
              '<think>t</think><rethink>r</rethink><answer>[{"bbox_2d": [560, 100, 900, 400], '
              '"point_2d": [700, 250], "affordance": "hold"}]</answer>'},
    # the whole image as the box: no background outside it
    "whole": {"id": "whole", "coords": "original", "items": [{"bbox_2d": [0, 0, W - 1, H - 1], "point_2d": [75, 25]}]},
    "noimg": {"id": "noimg", "coords": "original", "items": [{"bbox_2d": [55, 5, 95, 45], "point_2d": [75, 25]}]},
}


def fix_pred(name, lines):
    path = os.path.join(tmp, name)
    with open(path, "w") as f:
        f.write("".join((l if isinstance(l, str) else json.dumps(l)) + "\n" for l in lines))
    return path


def iou(a, b):
    return (a & b).sum() / (a | b).sum()


@case
def clipping_tiny_boxes_and_whole_image_box():
    pred = fix_pred("fix.jsonl", [FIX_LINES[k] for k in ["edge", "tiny", "model", "whole"]])
    out = os.path.join(tmp, "fix_out.jsonl")
    run("segment", "--data", FIX, "--pred", pred, "--segmenter", "grabcut", "--out", out, check=0)
    o = {l["id"]: l for l in read_jsonl(out)}
    for l in o.values():
        for m in l["masks"] + l["item_masks"]:
            assert m["size"] == [H, W], (l["id"], m["size"])
    # edge: the first box runs past x = 95 and is clipped; the second is not
    e = o["edge"]
    assert e["clipped"] == [True, False], e["clipped"]
    assert e["items"][0]["bbox_2d"] == [55, 5, 120, 45], "items keep the model's coordinates (unclipped)"
    assert any("item 0" in n and "clipped" in n for n in e["segment_notes"]), e.get("segment_notes")
    red = ref.obj_to_mask(e["item_masks"][0]) != 0
    blue = ref.obj_to_mask(e["item_masks"][1]) != 0
    assert iou(red, RED) > 0.9, iou(red, RED)
    assert iou(blue, BLUE) > 0.85, iou(blue, BLUE)
    assert (ref.obj_to_mask(e["masks"][0]) != 0).tolist() == (red | blue).tolist()
    # tiny: the 2x2 box is the mask; the item without a box gives an empty mask, chosen -1
    t = o["tiny"]
    tiny = ref.obj_to_mask(t["item_masks"][0]) != 0
    want = np.zeros((H, W), bool)
    want[2:4, 2:4] = True
    assert tiny.tolist() == want.tolist(), np.argwhere(tiny)
    assert any("smaller than 3 px" in n for n in t["segment_notes"]), t["segment_notes"]
    assert (ref.obj_to_mask(t["item_masks"][1]) != 0).sum() == 0
    assert t["scores"][1]["chosen"] == -1 and t["clipped"] == [False, False], t
    assert any("item 1" in n and "not segmented" in n for n in t["segment_notes"]), t["segment_notes"]
    assert (ref.obj_to_mask(t["masks"][0]) != 0).tolist() == want.tolist()
    # model: 840-space box mapped by the reference rule, x2 = int(900 * 96 / 840 + 0.5) = 103 > 95: clipped
    m = o["model"]
    assert m["items"][0]["bbox_2d"] == to_original([560, 100, 900, 400], (W, H)) == [64, 8, 103, 30], m["items"]
    assert m["items"][0]["point_2d"] == to_original([700, 250], (W, H)), m["items"]
    assert m["clipped"] == [True] and m["items_coords"] == "original" and m["coords"] == "model840"
    # whole: runs and stays inside the image; the red object (under the point) is found
    wm = ref.obj_to_mask(o["whole"]["masks"][0]) != 0
    assert wm[25, 75], "the sure-foreground point is in the mask"
    assert o["whole"]["clipped"] == [False]
    # re-segmenting the output reads its items as original pixels (items_coords) and gives the same masks
    out2 = os.path.join(tmp, "fix_out2.jsonl")
    run("segment", "--data", FIX, "--pred", out, "--segmenter", "grabcut", "--out", out2, check=0)
    o2 = {l["id"]: l for l in read_jsonl(out2)}
    for k in ["edge", "model"]:
        assert o2[k]["item_masks"] == o[k]["item_masks"] and o2[k]["items"] == o[k]["items"], k


@case
def bad_segmenter_specs():
    pred = fix_pred("spec.jsonl", [FIX_LINES["edge"]])
    out = os.path.join(tmp, "spec_out.jsonl")
    for spec, words in [("foo", ["foo", "grabcut", "sam2:"]), ("sam2:enc.onnx", ["comma"]), ("sam", ["encoder"]),
                        ("grabcut:5", ["no arguments"]), ("sam2:a,b,c", ["more than one comma"])]:
        p = run("segment", "--data", FIX, "--pred", pred, "--segmenter", spec, "--out", out, check=2)
        assert "--segmenter" in p.stderr, p.stderr
        for w in words:
            assert w in p.stderr, (spec, w, p.stderr)
    p = run("segment", "--data", FIX, "--pred", pred, "--segmenter", "sam2:/absent/enc.onnx,/absent/dec.onnx", "--out", out, check=1)
    assert "ONNX Runtime" in p.stderr or "/absent/enc.onnx" in p.stderr, p.stderr
    assert not os.path.exists(out)


@case
def missing_image_names_path_and_line():
    # An image the segmenter cannot take is reported with its path and the predictions line, and
    # skipped, never fatal: the run goes on, the sample is written as an empty prediction with `error`,
    # and the exit code is 1 (0 with --skip-bad).
    pred = fix_pred("missing.jsonl", [FIX_LINES["edge"], FIX_LINES["noimg"]])
    out = os.path.join(tmp, "missing_out.jsonl")
    p = run("segment", "--data", FIX, "--pred", pred, "--segmenter", "grabcut", "--out", out, "--restart", check=1)
    assert "absent.png" in p.stderr and f"{pred}:2" in p.stderr and "[io_error]" in p.stderr, p.stderr
    assert "--skip-bad" in p.stderr, p.stderr
    o = read_jsonl(out)
    assert [l["id"] for l in o] == ["edge", "noimg"], "the run went on past the failed image"
    assert len(o[0]["masks"]) == 1
    assert o[1]["masks"] == [] and o[1]["error"]["code"] == "io_error" and "absent.png" in o[1]["error"]["message"], o[1]
    p = run("segment", "--data", FIX, "--pred", pred, "--segmenter", "grabcut", "--out", out, "--skip-bad",
            "--restart", check=0)
    assert "absent.png" in p.stderr, p.stderr
    assert [l["id"] for l in read_jsonl(out)] == ["edge", "noimg"]
    # eval counts the failed sample as an empty prediction
    run("eval", "--data", FIX, "--pred", out, check=0)


@case
def malformed_and_unknown_lines_name_file_and_line():
    pred = fix_pred("malformed.jsonl", [FIX_LINES["edge"], '{"id": "tiny", "items": [', FIX_LINES["model"]])
    out = os.path.join(tmp, "malformed_out.jsonl")
    p = run("segment", "--data", FIX, "--pred", pred, "--segmenter", "grabcut", "--out", out, check=1)
    assert f"{pred}:2:" in p.stderr and "[parse_error]" in p.stderr and "--skip-bad" in p.stderr, p.stderr
    assert not os.path.exists(out) and not os.path.exists(out + ".partial"), "nothing is segmented before the input is checked"
    p = run("segment", "--data", FIX, "--pred", pred, "--segmenter", "grabcut", "--out", out, "--skip-bad", check=0)
    assert f"skipped: {pred}:2:" in p.stderr, p.stderr
    assert [l["id"] for l in read_jsonl(out)] == ["edge", "model"], "a malformed line is left out"
    bad_items = fix_pred("badfield.jsonl", [FIX_LINES["edge"], {"id": "tiny", "items": [{"bbox_2d": [1, 2, 3]}]}])
    p = run("segment", "--data", FIX, "--pred", bad_items, "--segmenter", "grabcut", "--out", out, check=1)
    assert f"{bad_items}:2" in p.stderr and "items[0].bbox_2d" in p.stderr, p.stderr
    unknown = fix_pred("unknown.jsonl", [{"id": "nope", "items": []}])
    p = run("segment", "--data", FIX, "--pred", unknown, "--segmenter", "grabcut", "--out", out, check=1)
    assert f"{unknown}:1" in p.stderr and "[unknown_id]" in p.stderr, p.stderr
    dup = fix_pred("dup.jsonl", [FIX_LINES["edge"], FIX_LINES["edge"]])
    p = run("segment", "--data", FIX, "--pred", dup, "--segmenter", "grabcut", "--out", out, check=1)
    assert f"{dup}:2" in p.stderr and "[duplicate_id]" in p.stderr, p.stderr


@case
def sam2_path_with_the_analytic_models():
    if not SAM_MODELS:
        print("     skipped: no SAM test models (a build without ONNX Runtime)")
        return
    enc, dec = os.path.join(SAM_MODELS, "sam2_encoder.onnx"), os.path.join(SAM_MODELS, "sam2_decoder.onnx")
    pred = fix_pred("sam.jsonl", [FIX_LINES["edge"], FIX_LINES["model"]])
    out = os.path.join(tmp, "sam_out.jsonl")
    cache = os.path.join(tmp, "sam_cache")
    run("segment", "--data", FIX, "--pred", pred, "--segmenter", f"sam2:{enc},{dec}", "--cache", cache, "--out", out, check=0)
    o = read_jsonl(out)
    assert o[0]["segmenter"] == "sam2:sam2_encoder.onnx", o[0]["segmenter"]
    for l in o:
        for it, m, sc, cl in zip(l["items"], l["item_masks"], l["scores"], l["clipped"]):
            # the analytic decoder's candidates score 0.5, 0.9, 0.7 (+ a tiny embedding term): 1 is kept
            assert len(sc["candidates"]) == 3 and sc["chosen"] == 1, sc
            x1, y1, x2, y2 = [max(0, min(v, lim)) for v, lim in zip(it["bbox_2d"], [W - 1, H - 1, W - 1, H - 1])]
            a = ref.obj_to_mask(m) != 0
            ys, xs = np.nonzero(a)
            got = [int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max())]
            assert all(abs(g - w) <= 1 for g, w in zip(got, [x1, y1, x2, y2])), (l["id"], got, [x1, y1, x2, y2])
    assert [l["clipped"] for l in o] == [[True, False], [True]]
    assert os.path.isdir(cache) and os.listdir(cache), "--cache keeps the image embedding"


shutil.rmtree(tmp, ignore_errors=True)
print("timings: " + ", ".join(f"{k} {v:.2f} s" for k, v in timings.items()))
print(f"{results['passed']} passed, {results['failed']} failed")
sys.exit(1 if results["failed"] else 0)
