"""Regression tests of issue 11 ("what real data and a careless user broke"), the half about segment, eval,
mask, derive and the CLI's error handling: each case fails on the binary before the fix (the reason is
written beside it) and passes after. Expected values come from hand computation or numpy (coco_ref.py),
never from our own code.

usage: test_careless_inputs.py BUILD_BIN_DIR   (Debian's /usr/bin/python3 + python3-numpy)"""
import json
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile

import numpy as np

import coco_ref as ref
from testlib import case, finish, read_jsonl, write_png, write_png_rgb

AFF = os.path.join(sys.argv[1], "affordance")
tmp = tempfile.mkdtemp(prefix="aff-careless-")
U32 = 0xFFFFFFFF


def run(*args, check=None, limit_data=None):
    # limit_data caps the process's data (heap and anonymous mappings: RLIMIT_DATA), not its address space:
    # the CLI maps large shared libraries (libtorch, OpenCV) that an address-space cap would refuse to load.
    pre = None
    if limit_data:
        def pre():
            resource.setrlimit(resource.RLIMIT_DATA, (limit_data, limit_data))
    p = subprocess.run([AFF, *args], capture_output=True, text=True, preexec_fn=pre, timeout=300)
    if check is not None:
        assert p.returncode == check, f"exit {p.returncode} (wanted {check}) for {args}\nstdout: {p.stdout}\nstderr: {p.stderr}"
    return p


def write_jsonl(path, rows):
    with open(path, "w") as f:
        f.write("".join((r if isinstance(r, str) else json.dumps(r)) + "\n" for r in rows))
    return path


def dataset(name, samples, image=None):
    """A dataset folder: samples (dicts) and, when given, images/img.png (an RGB array)."""
    d = os.path.join(tmp, name)
    os.makedirs(os.path.join(d, "images"), exist_ok=True)
    if image is not None:
        write_png_rgb(os.path.join(d, "images", "img.png"), image)
    write_jsonl(os.path.join(d, "samples.jsonl"), samples)
    return d


def huge_counts(runs):
    """Uncompressed COCO counts for (length, value) runs, splitting runs longer than a 32-bit count with
    zero-length runs of the other value (hand construction: pycocotools' counts are 32-bit)."""
    out = []
    for n, fg in runs:
        if len(out) % 2 != (1 if fg else 0):
            out.append(0)
        while n > U32:
            out += [U32, 0]
            n -= U32
        out.append(n)
    return out


def answer(items):
    return "<think>t</think><rethink>r</rethink><answer>" + items + "</answer>"


def has_null(v):
    if v is None:
        return True
    if isinstance(v, dict):
        return any(has_null(x) for x in v.values())
    if isinstance(v, list):
        return any(has_null(x) for x in v)
    return False


# A drawn image: a red rectangle (the GT) on a dark background, 120 x 40.
W, H = 120, 40
rng = np.random.default_rng(5)
IMG = np.clip(rng.normal(40, 4, (H, W, 3)), 0, 255)
GT = np.zeros((H, W), bool)
GT[10:30, 70:110] = True
IMG[GT] = [200, 30, 30]
BASE = {"image": "images/img.png", "width": W, "height": H, "affordance": "hold"}
DS = dataset("ds", [{**BASE, "id": "a", "gt": {"masks": [ref.rle_obj(GT)]}},
                    {**BASE, "id": "b", "gt": {"masks": [ref.rle_obj(GT)]}}], IMG)


# --- bug 1: segment wrote null coordinates that eval then rejected -----------------------------------
# Before: json_number(inf) became null in `items`, and eval failed with "must be a number, found null".

@case
def bug1_segment_never_writes_null_and_eval_reads_its_output():
    # 1e999 overflows to inf when parsed; 1e308 * 120 / 840 is finite, but a 840 -> original mapping of
    # 1e308 on a wider image would overflow, so both kinds are here: a response and explicit items.
    resp = ('<think>t</think><rethink>r</rethink><answer>[{"bbox_2d": [1e999, 0, 1e999, 10], '
            '"point_2d": [5, 5], "affordance": "hold"}, {"bbox_2d": [490, 70, 770, 210], "point_2d": [630, 140], '
            '"affordance": "hold"}]</answer>')
    pred = write_jsonl(os.path.join(tmp, "b1.jsonl"), [
        {"id": "a", "coords": "model840", "response": resp},
        {"id": "b", "coords": "original", "response": answer('[{"bbox_2d": [1e999, -1e999, 5, 5], "point_2d": [2, 2]}]')}])
    out = os.path.join(tmp, "b1_out.jsonl")
    p = run("segment", "--data", DS, "--pred", pred, "--segmenter", "grabcut", "--out", out, check=0)
    assert "invalid (non-finite) 2" in p.stderr, p.stderr
    rows = {r["id"]: r for r in read_jsonl(out)}
    for r in rows.values():
        assert not has_null(r["items"]), r["items"]
        assert len(r["items"]) == len(r["item_masks"]) == len(r["scores"]) == len(r["clipped"]), r
    a0 = rows["a"]["items"][0]
    assert "bbox_2d" not in a0 and "inf" in a0["invalid"] and a0["point_2d"] == [1, 0], a0
    assert (ref.obj_to_mask(rows["a"]["item_masks"][0]) != 0).sum() == 0
    assert any("item 0: invalid" in n for n in rows["a"]["segment_notes"]), rows["a"]["segment_notes"]
    # the valid second item: 840 -> original, x' = int(x * 120 / 840 + 0.5), y' = int(y * 40 / 840 + 0.5)
    assert rows["a"]["items"][1]["bbox_2d"] == [70, 3, 110, 10], rows["a"]["items"][1]
    b0 = rows["b"]["items"][0]
    assert "bbox_2d" not in b0 and '"inf"' in b0["invalid"] and '"-inf"' in b0["invalid"], b0
    # every reader of segment's output takes it
    run("eval", "--data", DS, "--pred", out, check=0)
    run("segment", "--data", DS, "--pred", out, "--segmenter", "grabcut", "--out", os.path.join(tmp, "b1_again.jsonl"),
        check=0)
    # a finite answer that the 840 -> original mapping overflows: 1.7e308 * 1000 / 840 > DBL_MAX
    wide = dataset("wide", [{"id": "w", "image": "images/img.png", "width": 1000, "height": 8}],
                   np.full((8, 1000, 3), 90))
    pred = write_jsonl(os.path.join(tmp, "b1w.jsonl"), [{"id": "w", "coords": "model840", "response": answer(
        '[{"bbox_2d": [1.7e308, 0, 1.7e308, 400], "point_2d": [10, 10]}]')}])
    out = os.path.join(tmp, "b1w_out.jsonl")
    run("segment", "--data", wide, "--pred", pred, "--segmenter", "grabcut", "--out", out, check=0)
    w0 = read_jsonl(out)[0]["items"][0]
    assert "bbox_2d" not in w0 and "after mapping from the 840 space" in w0["invalid"], w0
    assert w0["point_2d"] == [12, 0], w0  # int(10 * 1000 / 840 + 0.5) = 12, int(10 * 8 / 840 + 0.5) = 0
    run("eval", "--data", wide, "--pred", out, check=0)


# --- bug 2: std::bad_alloc aborted mask to-png / mask info / derive on a valid RLE of a huge size -----
# Before: rle_to_mask(1e6 x 1e6) threw std::bad_alloc and the process aborted (exit 134).

BIG = 1000000
# a 3x3 square at columns 500000..500002, rows 10..12 of a 1e6 x 1e6 mask
SQ = []
pos = 0
for x in range(500000, 500003):
    SQ += [(x * BIG + 10 - pos, False), (3, True)]
    pos = x * BIG + 13
SQ.append((BIG * BIG - pos, False))
HUGE_SMALL_FG = {"size": [BIG, BIG], "counts": huge_counts(SQ)}
HUGE_FULL = {"size": [60000, 60000], "counts": huge_counts([(0, False), (60000 * 60000, True)])}


@case
def bug2_mask_to_png_refuses_a_huge_size_before_allocating():
    out = os.path.join(tmp, "huge.png")
    p = run("mask", "to-png", "--rle", json.dumps(HUGE_SMALL_FG), "--out", out, check=1)
    assert "[1000000, 1000000]" in p.stderr and "1000000000000 pixels" in p.stderr, p.stderr
    assert p.stderr.startswith("error:") and not os.path.exists(out), p.stderr
    p = run("mask", "to-png", "--rle", json.dumps(HUGE_FULL), "--out", out, check=1)
    assert "[60000, 60000]" in p.stderr, p.stderr


@case
def bug2_mask_info_on_huge_sizes():
    # the small foreground: computed from the runs and a 5x5 window, hand-expected values
    p = run("mask", "info", "--rle", json.dumps(HUGE_SMALL_FG), check=0)
    info = json.loads(p.stdout)
    assert info["area"] == 9 and info["box"] == [500000, 10, 500002, 12], info
    assert info["point"] == [500001, 11] and info["centroid"] == [500001, 11], info
    # a full 60000 x 60000 foreground: the window itself is too large -> an error naming the size
    rf = os.path.join(tmp, "full.json")
    with open(rf, "w") as f:
        json.dump(HUGE_FULL, f)
    p = run("mask", "info", "--rle", rf, check=1)
    assert "full.json" in p.stderr and "[60000, 60000]" in p.stderr and "pixels" in p.stderr, p.stderr


@case
def bug2_derive_names_the_sample_and_the_size():
    samples = [{"id": "huge", "image": "images/none.png", "width": BIG, "height": BIG,
                "gt": {"masks": [HUGE_SMALL_FG]}},
               {"id": "full", "image": "images/none.png", "width": 60000, "height": 60000,
                "gt": {"masks": [HUGE_FULL]}}]
    d = dataset("huge_ds", samples)
    before = open(os.path.join(d, "samples.jsonl")).read()
    p = run("derive", "--data", d, "--quiet", check=1)
    assert "sample 'full'" in p.stderr and "[60000, 60000]" in p.stderr, p.stderr
    rows = {r["id"]: r for r in read_jsonl(os.path.join(d, "samples.jsonl"))}
    assert rows["huge"]["gt"]["boxes"] == [[500000, 10, 500002, 12]], rows["huge"]["gt"]
    assert rows["huge"]["gt"]["points"] == [[500001, 11]], rows["huge"]["gt"]
    assert rows["full"]["gt"].get("boxes", []) == [], "a failed sample is left unchanged"
    assert json.loads(before.splitlines()[1]) == rows["full"] or "boxes" not in json.loads(before.splitlines()[1])["gt"]


@case
def bug2_judge_refuses_a_huge_mask_naming_the_sample():
    # the geometric judge decodes the mask: before, std::bad_alloc aborted it (exit 134)
    d = dataset("huge_judge", [{"id": "huge", "image": "images/none.png", "width": BIG, "height": BIG,
                                "gt": {"masks": [HUGE_SMALL_FG]}}])
    pred = write_jsonl(os.path.join(tmp, "huge_pred.jsonl"), [
        {"id": "huge", "masks": [HUGE_SMALL_FG], "items": [{"bbox_2d": [500000, 10, 500002, 12], "point_2d": [500001, 11]}]}])
    p = run("judge", "--data", d, "--pred", pred, "--out", os.path.join(tmp, "huge_judge.jsonl"), check=1)
    assert "sample 'huge'" in p.stderr and "[1000000, 1000000]" in p.stderr, p.stderr
    # eval never decodes: it scores the huge sample from the runs (IoU 1)
    j = json.loads(run("eval", "--data", d, "--pred", pred, "--json", "-", check=0).stdout)
    assert j["gIoU"] == 1.0 and j["sum_intersection"] == 9, j


@case
def bug2_uncaught_exceptions_become_an_error_line_and_exit_1():
    # the hidden debug command throws on purpose: the top-level handler must report it
    for what, words in [("bad_alloc", "ran out of memory"), ("runtime", "a deliberate test exception"),
                        ("other", "unknown internal error")]:
        p = run("debug-throw", what, check=1)
        assert p.stderr.startswith("error: affordance debug-throw") and words in p.stderr, (what, p.stderr)
    assert "debug-throw" not in run("--help").stdout
    # a real throwing path: a 16384 x 16384 mask (within the decode limit, 256 MiB) under a 192 MiB
    # data limit: std::bad_alloc inside `mask to-png` -> one error line, exit 1 (before: 134)
    side = 16384
    r = {"size": [side, side], "counts": huge_counts([(0, False), (side * side, True)])}
    p = run("mask", "to-png", "--rle", json.dumps(r), "--out", os.path.join(tmp, "m16k.png"), limit_data=192 << 20)
    assert p.returncode == 1, (p.returncode, p.stderr)
    assert "ran out of memory" in p.stderr and "mask to-png" in p.stderr, p.stderr


# --- bug 4: a missing prediction with an empty GT scored 1 under `one` and was dropped under `drop` ----
# Before: seg_metrics_compute treated (I, U) = (0, 0, missing) as an empty-both sample.

@case
def bug4_missing_prediction_is_iou_0_under_every_rule():
    empty = np.zeros((H, W), bool)
    d = dataset("b4", [{**BASE, "id": "a", "gt": {"masks": [ref.rle_obj(GT)]}},
                       {**BASE, "id": "e", "gt": {"masks": [ref.rle_obj(empty)]}}], IMG)
    pm = np.zeros((H, W), bool)
    pm[10:30, 80:110] = True  # I = 600, U = 800: IoU 0.75
    pred = write_jsonl(os.path.join(tmp, "b4.jsonl"), [{"id": "a", "masks": [ref.rle_obj(pm)]}])
    for rule in ["zero", "drop", "one"]:
        p = run("eval", "--data", d, "--pred", pred, "--json", "-", "--empty-both", rule, check=0)
        j = json.loads(p.stdout)
        assert (j["count"], j["missing"], j["empty_both"]) == (2, 1, 0), (rule, j)
        assert j["gIoU"] == 0.75 / 2, (rule, j["gIoU"])
        assert j["missing_ids"] == ["e"], j
        assert "missing 1 (IoU 0 under every rule)" in p.stderr and "counted 2" in p.stderr, p.stderr
    # a present, empty prediction on the empty GT still follows the rule
    pred2 = write_jsonl(os.path.join(tmp, "b4b.jsonl"), [{"id": "a", "masks": [ref.rle_obj(pm)]},
                                                        {"id": "e", "masks": [ref.rle_obj(empty)]}])
    j = json.loads(run("eval", "--data", d, "--pred", pred2, "--json", "-", "--empty-both", "one", check=0).stdout)
    assert (j["count"], j["missing"], j["empty_both"], j["gIoU"]) == (2, 0, 1, (0.75 + 1) / 2), j
    j = json.loads(run("eval", "--data", d, "--pred", pred2, "--json", "-", "--empty-both", "drop", check=0).stdout)
    assert (j["count"], j["gIoU"]) == (1, 0.75), j


# --- bug 5: eval --skip-bad did not count lines skipped for a size mismatch ---------------------------
# Before: such lines were reported but counted in predictions_read, not in skipped_lines.

@case
def bug5_skip_bad_counts_size_mismatch_lines():
    wrong = np.zeros((H + 1, W), bool)
    pred = write_jsonl(os.path.join(tmp, "b5.jsonl"), [
        {"id": "a", "masks": [ref.rle_obj(GT)]},
        {"id": "b", "masks": [ref.rle_obj(wrong)]},
        '{"id": "x", "masks": ['])
    p = run("eval", "--data", DS, "--pred", pred, "--json", "-", "--skip-bad", check=0)
    j = json.loads(p.stdout)
    assert j["skipped_lines"] == 2 and j["predictions_read"] == 1, j
    assert j["missing"] == 1 and j["missing_ids"] == ["b"], j
    assert j["gIoU"] == 0.5, j  # a: IoU 1, b: missing
    assert p.stderr.count("skipped:") == 2, p.stderr


# --- bug 6: boxes wholly outside the image were clipped onto the border and got masks -----------------
# Before: seg_request_from_item clipped [130, 5, 160, 20] to [119, 5, 119, 20], a 16-px strip.

@case
def bug6_box_with_no_pixel_inside_the_image_gets_no_mask():
    pred = write_jsonl(os.path.join(tmp, "b6.jsonl"), [
        {"id": "a", "coords": "original", "items": [
            {"bbox_2d": [130, 5, 160, 20], "point_2d": [140, 10]},     # right of the image
            {"bbox_2d": [-30, -20, -1, -1], "point_2d": [-5, -5]},     # above-left: would be the corner pixel
            {"bbox_2d": [70, 10, 109, 29], "point_2d": [90, 20]}]},    # inside
        # an 840-space answer read as original pixels (the wrong `coords`): off the 120 x 40 image
        {"id": "b", "coords": "original", "items": [{"bbox_2d": [490, 210, 770, 630], "point_2d": [630, 420]}]}])
    out = os.path.join(tmp, "b6_out.jsonl")
    p = run("segment", "--data", DS, "--pred", pred, "--segmenter", "grabcut", "--out", out, check=0)
    assert "box outside the image 3" in p.stderr and "coords" in p.stderr, p.stderr
    rows = {r["id"]: r for r in read_jsonl(out)}
    areas = [int((ref.obj_to_mask(m) != 0).sum()) for m in rows["a"]["item_masks"]]
    assert areas[0] == 0 and areas[1] == 0 and areas[2] > 0, areas
    assert rows["a"]["scores"][0]["chosen"] == -1 and rows["a"]["clipped"][:2] == [False, False], rows["a"]
    notes = rows["a"]["segment_notes"]
    assert any(n.startswith("item 0:") and "no pixel inside" in n and "coords" in n for n in notes), notes
    assert any(n.startswith("item 1:") and "no pixel inside" in n for n in notes), notes
    assert sum(int((ref.obj_to_mask(m) != 0).sum()) for m in rows["b"]["masks"]) == 0, "no mask from it"
    assert (ref.obj_to_mask(rows["b"]["item_masks"][0]) != 0).sum() == 0, rows["b"]
    assert rows["a"]["items"][0]["bbox_2d"] == [130, 5, 160, 20], "items keep their coordinates"
    run("eval", "--data", DS, "--pred", out, check=0)


# --- bug 9: gt_filter.iou was rounded to 6 decimals ---------------------------------------------------
# Before: round(iou * 1e6) / 1e6, so the written IoU was not the one compared with --min-iou.

@case
def bug9_gt_filter_iou_is_the_exact_double():
    # the GT is the red rectangle plus a dark column beside it (and a dark row), so no segmenter
    # reproduces it exactly and the IoU has many digits (about 800 / 861)
    gt = GT.copy()
    gt[10:31, 70:111] = True
    d = dataset("b9", [{**BASE, "id": "a", "gt": {"masks": [ref.rle_obj(gt)]}},
                       {**BASE, "id": "b", "gt": {"masks": [ref.rle_obj(gt)]}}], IMG)
    p = run("derive", "--data", d, "--filter-segmenter", "grabcut", "--min-iou", "0.5", "--quiet", "--threads", "1",
            check=0)
    rows = read_jsonl(os.path.join(d, "samples.jsonl"))
    assert len(rows) == 2, p.stderr
    # the same segmenter prompted with the same derived box and point, through `segment --gt-prompts`
    out = os.path.join(tmp, "b9_seg.jsonl")
    run("segment", "--data", d, "--gt-prompts", "--segmenter", "grabcut", "--out", out, "--threads", "1", check=0)
    seg = {r["id"]: r for r in read_jsonl(out)}
    for r in rows:
        m = ref.obj_to_mask(seg[r["id"]]["masks"][0]) != 0
        want = (m & gt).sum() / (m | gt).sum()  # numpy: I / U as a correctly rounded double
        got = r["gt_filter"]["iou"]
        assert got == float(want), (r["id"], got, float(want))
        assert round(want, 6) != want, "the case must need more than 6 decimals"
        assert got >= r["gt_filter"]["min_iou"], r["gt_filter"]
    # the text is the shortest round-trip form of that double (Python's repr is)
    line = open(os.path.join(d, "samples.jsonl")).readline()
    text = re.search(r'"iou":([-0-9.eE+]+)', line).group(1)
    assert float(text) == rows[0]["gt_filter"]["iou"] and len(text) <= len(repr(rows[0]["gt_filter"]["iou"])) + 1, text


# --- frictions ------------------------------------------------------------------------------------------

def padded_peak(m):
    """Brute force: the foreground pixel farthest from the nearest background pixel, pixels outside the
    image counted as background (a zero border); ties to the first in row-major order."""
    h, w = m.shape
    pad = np.zeros((h + 2, w + 2), bool)
    pad[1:-1, 1:-1] = m
    by, bx = np.nonzero(~pad)
    best, at = -1, None
    for y in range(h):
        for x in range(w):
            if m[y, x]:
                d = ((by - (y + 1)) ** 2 + (bx - (x + 1)) ** 2).min()
                if d > best:
                    best, at = d, [x, y]
    return at


@case
def derive_point_counts_outside_the_image_as_background():
    half = np.zeros((24, 30), bool)
    half[:, :15] = True  # the left half, touching three edges
    blob = np.zeros((24, 30), bool)
    blob[0:7, 20:30] = True  # top-right corner block
    samples = [{"id": "half", "image": "images/img.png", "width": 30, "height": 24, "gt": {"masks": [ref.rle_obj(half)]}},
               {"id": "corner", "image": "images/img.png", "width": 30, "height": 24, "gt": {"masks": [ref.rle_obj(blob)]}}]
    d = dataset("pt", samples)
    run("derive", "--data", d, "--quiet", check=0)
    rows = {r["id"]: r for r in read_jsonl(os.path.join(d, "samples.jsonl"))}
    assert rows["half"]["gt"]["points"] == [padded_peak(half)], (rows["half"]["gt"], padded_peak(half))
    assert rows["corner"]["gt"]["points"] == [padded_peak(blob)], (rows["corner"]["gt"], padded_peak(blob))
    assert rows["half"]["gt"]["points"][0][0] > 0, "not on the border"
    # the old rule, kept as an option: only in-image background counts -> the left edge, first row
    d2 = dataset("pt2", samples)
    run("derive", "--data", d2, "--point-border", "image-edge", "--quiet", check=0)
    rows2 = {r["id"]: r for r in read_jsonl(os.path.join(d2, "samples.jsonl"))}
    assert rows2["half"]["gt"]["points"] == [[0, 0]], rows2["half"]["gt"]
    h = run("derive", "--help", check=0).stdout
    assert "--point-border" in h and "outside the image count" in h, h
    # mask info uses the same rule
    png = os.path.join(tmp, "half.png")
    write_png(png, half.astype(np.uint8) * 255)
    assert json.loads(run("mask", "info", png, check=0).stdout)["point"] == padded_peak(half)


@case
def segment_gt_prompts_without_gt_boxes_says_run_derive():
    out = os.path.join(tmp, "gtp.jsonl")
    p = run("segment", "--data", DS, "--gt-prompts", "--segmenter", "grabcut", "--out", out, check=1)
    assert "no GT boxes or points" in p.stderr and "affordance derive" in p.stderr, p.stderr
    assert not os.path.exists(out) and not os.path.exists(out + ".partial")


@case
def folder_without_samples_jsonl_suggests_what_helps():
    d = os.path.join(tmp, "not_a_dataset")
    os.makedirs(d, exist_ok=True)
    pred = write_jsonl(os.path.join(tmp, "nd.jsonl"), [{"id": "a", "masks": [ref.rle_obj(GT)]}])
    for args in [("eval", "--data", d, "--pred", pred),
                 ("segment", "--data", d, "--pred", pred, "--segmenter", "grabcut", "--out", os.path.join(tmp, "nd_out.jsonl"))]:
        p = run(*args, check=1)
        assert "no samples.jsonl" in p.stderr and "affordance import" in p.stderr, p.stderr
        assert "--skip-bad" not in p.stderr, p.stderr


@case
def empty_dataset_or_predictions_is_an_error_unless_allowed():
    empty_ds = dataset("empty", [])
    none = write_jsonl(os.path.join(tmp, "none.jsonl"), [])
    p = run("eval", "--data", DS, "--pred", none, check=1)
    assert "no predictions" in p.stderr and "--allow-empty" in p.stderr, p.stderr
    p = run("eval", "--data", empty_ds, "--pred", none, check=1)
    assert "has no samples" in p.stderr, p.stderr
    p = run("eval", "--data", DS, "--pred", none, "--allow-empty", "--json", "-", check=0)
    assert "warning:" in p.stderr and json.loads(p.stdout)["missing"] == 2
    out = os.path.join(tmp, "empty_seg.jsonl")
    p = run("segment", "--data", DS, "--pred", none, "--segmenter", "grabcut", "--out", out, check=1)
    assert "--allow-empty" in p.stderr and not os.path.exists(out), p.stderr
    run("segment", "--data", DS, "--pred", none, "--segmenter", "grabcut", "--out", out, "--allow-empty", check=0)
    assert open(out).read() == ""


@case
def error_wording_of_sizes_counts_and_parse_errors():
    p = run("mask", "info", "--rle", '{"size": [2e9, 2e9], "counts": "0"}', check=1)
    assert "too large" in p.stderr and "not non-negative" not in p.stderr, p.stderr
    p = run("mask", "info", "--rle", '{"size": [2, 2], "counts": [18446744073709551615]}', check=1)
    assert "18446744073709551615" in p.stderr and "-1" not in p.stderr, p.stderr
    long_counts = "5" * 250
    p = run("mask", "info", "--rle", '{"size": [2, 2], "counts": "' + long_counts, check=1)
    assert long_counts[:41] not in p.stderr and "..." in p.stderr and "[parse_error]" in p.stderr, p.stderr
    assert len(p.stderr) < 250, p.stderr
    # a single run beyond 32 bits (70000 x 70000 in one run) is named, never silently truncated
    p = run("mask", "info", "--rle", json.dumps({"size": [70000, 70000], "counts": [70000 * 70000]}), check=1)
    assert "4294967295" in p.stderr, p.stderr


shutil.rmtree(tmp, ignore_errors=True)
finish()
