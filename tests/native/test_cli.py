"""Integration tests of the `affordance` CLI: real files on disk, the real binary, and expected values
from the independent numpy reference in coco_ref.py.

usage: test_cli.py BUILD_BIN_DIR   (run with Debian's /usr/bin/python3 + python3-numpy)"""
import json
import os
import struct
import subprocess
import sys
import tempfile
import zlib

import numpy as np

import coco_ref as ref

AFF = os.path.join(sys.argv[1], "affordance")
from testlib import case, results  # noqa: E402




def run(*args, check=None):
    p = subprocess.run([AFF, *args], capture_output=True, text=True)
    if check is not None:
        assert p.returncode == check, f"exit {p.returncode} (wanted {check}) for {args}\nstdout: {p.stdout}\nstderr: {p.stderr}"
    return p


def write_png(path, a):
    a = np.asarray(a, np.uint8)
    h, w = a.shape
    raw = b"".join(b"\x00" + a[y].tobytes() for y in range(h))

    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0))
                + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def blob(rng, h, w):
    yy, xx = np.mgrid[0:h, 0:w]
    m = np.zeros((h, w), bool)
    for _ in range(rng.integers(1, 4)):
        cy, cx = rng.uniform(0, h), rng.uniform(0, w)
        ry, rx = rng.uniform(2, h / 2.5), rng.uniform(2, w / 2.5)
        m |= ((yy - cy) / ry) ** 2 + ((xx - cx) / rx) ** 2 <= 1
    return m


def make_dataset(root, n=40, seed=7):
    """A dataset with every shape of input: PNG and RLE GT, two-part GT, multi-mask predictions,
    uncompressed counts, a missing prediction, and a sample whose GT and prediction are both empty."""
    rng = np.random.default_rng(seed)
    os.makedirs(os.path.join(root, "masks"), exist_ok=True)
    samples, preds, expect = [], [], []
    for i in range(n):
        h, w = int(rng.integers(20, 120)), int(rng.integers(20, 160))
        sid = f"s{i:03d}"
        gt_parts = [blob(rng, h, w)]
        if i % 7 == 3:
            gt_parts.append(blob(rng, h, w))
        if i == 5:
            gt_parts = [np.zeros((h, w), bool)]
        gt_json = []
        for k, g in enumerate(gt_parts):
            if i % 5 == 0:
                name = f"masks/{sid}_{k}.png"
                write_png(os.path.join(root, name), g.astype(np.uint8) * 255)
                gt_json.append(name)
            else:
                gt_json.append(ref.rle_obj(g))
        samples.append({"id": sid, "image": f"images/{sid}.png", "width": w, "height": h,
                        "instruction": "where would you hold it?", "object": "thing", "part": "handle",
                        "affordance": "hold", "split": "test", "gt": {"masks": gt_json}})
        gt = np.logical_or.reduce(gt_parts)
        if i == 9:  # no prediction at all
            expect.append((0, int(gt.sum()), True, gt, np.zeros_like(gt)))
            continue
        if i == 5:
            pm = [np.zeros((h, w), bool)]
        else:
            shift = int(rng.integers(-6, 7))
            pm = [np.roll(gt, shift, axis=int(rng.integers(0, 2)))]
            if i % 4 == 1:
                pm.append(blob(rng, h, w))
        pred_masks = [ref.rle_obj(m) for m in pm]
        if i == 11:  # uncompressed counts
            pred_masks = [{"size": [h, w], "counts": ref.rle_encode(m)} for m in pm]
        preds.append({"id": sid, "coords": "original", "masks": pred_masks})
        p = np.logical_or.reduce(pm)
        expect.append((int((gt & p).sum()), int((gt | p).sum()), False, gt, p))
    with open(os.path.join(root, "samples.jsonl"), "w") as f:
        for s in samples:
            f.write(json.dumps(s) + "\n")
    with open(os.path.join(root, "pred.jsonl"), "w") as f:
        for p in preds:
            f.write(json.dumps(p) + "\n")
    return samples, preds, expect


tmp = tempfile.mkdtemp(prefix="aff-cli-test-")
DATA = os.path.join(tmp, "data")
SAMPLES, PREDS, EXPECT = make_dataset(DATA)
PRED = os.path.join(DATA, "pred.jsonl")


def eval_json(*extra, data=DATA, pred=PRED):
    p = run("eval", "--data", data, "--pred", pred, "--json", "-", *extra, check=0)
    return json.loads(p.stdout), p.stderr


@case
def eval_matches_numpy_reference_all_rules():
    pairs = [(i, u) for i, u, _, _, _ in EXPECT]
    for rule in ["zero", "drop", "one"]:
        got, _ = eval_json("--empty-both", rule)
        want = ref.metrics(pairs, rule)
        assert got["empty_both_rule"] == rule
        assert got["count"] == want["count"], (rule, got["count"], want["count"])
        for k in ["gIoU", "cIoU", "P50", "P50_95"]:
            assert abs(got[k] - want[k]) < 1e-12, (rule, k, got[k], want[k])
        assert got["missing"] == 1 and got["missing_ids"] == ["s009"], got["missing"]
        assert got["empty_both"] == 1


@case
def eval_table_on_stdout_names_the_rule():
    p = run("eval", "--data", DATA, "--pred", PRED, check=0)
    for word in ["gIoU", "cIoU", "P@50", "P@50:95", "rule: zero", "missing 1"]:
        assert word in p.stdout, (word, p.stdout)
    assert "s009" in p.stderr, p.stderr


@case
def per_sample_file_has_exact_i_and_u():
    out = os.path.join(tmp, "per.jsonl")
    run("eval", "--data", DATA, "--pred", PRED, "--per-sample", out, check=0)
    lines = [json.loads(l) for l in open(out)]
    assert len(lines) == len(EXPECT), len(lines)
    for l, (i, u, missing, gt, p) in zip(lines, EXPECT):
        assert (l["intersection"], l["union"], l["missing"]) == (i, u, missing), (l, i, u, missing)
        assert l["gt_area"] == int(gt.sum()) and l["pred_area"] == int(p.sum()), l


@case
def heatmap_r1_matches_reference_formulas():
    got, _ = eval_json("--heatmap", "r1")
    k = s = n = 0.0
    for i, u, missing, gt, p in EXPECT:
        a, b, c = ref.heat_r1(p.astype(np.uint8), gt.astype(np.float64) * 255)
        k, s, n = k + a, s + b, n + c
    cnt = len(EXPECT)
    h = got["heatmap"]
    assert h["protocol"] == "r1" and h["count"] == cnt, h
    assert abs(h["KLD"] - k / cnt) < 1e-9 * max(1, abs(k / cnt)), (h["KLD"], k / cnt)
    assert abs(h["SIM"] - s / cnt) < 1e-12, (h["SIM"], s / cnt)
    assert abs(h["NSS"] - n / cnt) < 1e-9, (h["NSS"], n / cnt)


@case
def heatmap_locate_runs_and_differs_from_r1():
    r1, _ = eval_json("--heatmap", "r1")
    lo, _ = eval_json("--heatmap", "locate")
    assert lo["heatmap"]["protocol"] == "locate"
    assert lo["heatmap"]["SIM"] != r1["heatmap"]["SIM"]
    # the missing and the empty predictions are constant maps: NaN NSS in LOCATE's protocol
    assert lo["heatmap"]["NSS_nan_samples"] >= 2, lo["heatmap"]


def bad_pred(lines, name):
    path = os.path.join(tmp, name)
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    return path


def good_line(k):
    return json.dumps(PREDS[k])


@case
def malformed_json_line_names_file_and_line():
    path = bad_pred([good_line(0), good_line(1), '{"id": "s002", "masks": [', good_line(3)], "bad1.jsonl")
    p = run("eval", "--data", DATA, "--pred", path, check=1)
    assert f"{path}:3:" in p.stderr and "[parse_error]" in p.stderr, p.stderr
    assert "--skip-bad" in p.stderr


@case
def rle_counts_not_summing_is_rejected_with_field():
    bad = dict(PREDS[1])
    h, w = bad["masks"][0]["size"]
    bad["masks"] = [{"size": [h, w], "counts": ref.counts_to_string([h * w - 3, 2])}]
    path = bad_pred([good_line(0), json.dumps(bad)], "bad2.jsonl")
    p = run("eval", "--data", DATA, "--pred", path, check=1)
    assert f"{path}:2:" in p.stderr and "[invalid_rle]" in p.stderr and "masks[0].counts" in p.stderr, p.stderr


@case
def size_mismatch_between_prediction_and_gt():
    bad = dict(PREDS[2])
    h, w = bad["masks"][0]["size"]
    bad["masks"] = [ref.rle_obj(np.zeros((h + 1, w), bool))]
    path = bad_pred([good_line(0), good_line(1), json.dumps(bad)], "bad3.jsonl")
    p = run("eval", "--data", DATA, "--pred", path, check=1)
    assert f"{path}:3:" in p.stderr and "[size_mismatch]" in p.stderr, p.stderr


@case
def unknown_and_duplicate_ids():
    unk = dict(PREDS[0])
    unk["id"] = "nope"
    path = bad_pred([good_line(0), json.dumps(unk)], "bad4.jsonl")
    p = run("eval", "--data", DATA, "--pred", path, check=1)
    assert f"{path}:2:" in p.stderr and "[unknown_id]" in p.stderr and "nope" in p.stderr, p.stderr
    path = bad_pred([good_line(0), good_line(1), good_line(0)], "bad5.jsonl")
    p = run("eval", "--data", DATA, "--pred", path, check=1)
    assert f"{path}:3:" in p.stderr and "[duplicate_id]" in p.stderr and "line 1" in p.stderr, p.stderr


@case
def skip_bad_reports_and_counts_as_missing():
    lines = [good_line(k) for k in range(len(PREDS))]
    lines[2] = '{"id": "s002", "masks": ['
    path = bad_pred(lines, "bad6.jsonl")
    got, err = eval_json("--skip-bad", pred=path)
    assert "skipped:" in err and ":3:" in err, err
    assert got["missing"] == 2 and got["skipped_lines"] == 1, got
    pairs = [(i, u) for i, u, _, _, _ in EXPECT]
    pairs[2] = (0, EXPECT[2][1])  # s002 now missing: I = 0, U = |gt|
    want = ref.metrics(pairs, "zero")
    assert abs(got["gIoU"] - want["gIoU"]) < 1e-12


@case
def failed_run_leaves_existing_output_untouched():
    out = os.path.join(tmp, "keep.json")
    with open(out, "w") as f:
        f.write("previous result\n")
    path = bad_pred(['{"id": oops}'], "bad7.jsonl")
    run("eval", "--data", DATA, "--pred", path, "--json", out, check=1)
    assert open(out).read() == "previous result\n"
    run("eval", "--data", DATA, "--pred", PRED, "--json", out, check=0)
    assert json.load(open(out))["format"] == "affordance-studio/eval"
    assert not [f for f in os.listdir(tmp) if ".tmp-" in f], os.listdir(tmp)


@case
def bad_dataset_line_and_missing_folder():
    d = os.path.join(tmp, "baddata")
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, "samples.jsonl"), "w") as f:
        f.write(json.dumps(SAMPLES[1]) + "\n" + json.dumps({**SAMPLES[2], "width": "wide"}) + "\n")
    p = run("eval", "--data", d, "--pred", PRED, check=1)
    assert "samples.jsonl:2:" in p.stderr and "'width'" in p.stderr and "[wrong_type]" in p.stderr, p.stderr
    p = run("eval", "--data", os.path.join(tmp, "nowhere"), "--pred", PRED, check=1)
    assert "nowhere" in p.stderr and "not found" in p.stderr, p.stderr
    p = run("eval", "--data", DATA, "--pred", PRED, "--empty-both", "maybe", check=2)


@case
def mask_to_rle_to_png_and_info():
    rng = np.random.default_rng(3)
    m = blob(rng, 37, 53)
    png = os.path.join(tmp, "m.png")
    write_png(png, m.astype(np.uint8) * 255)
    p = run("mask", "to-rle", png, check=0)
    obj = json.loads(p.stdout)
    assert obj == ref.rle_obj(m), (obj, ref.rle_obj(m))
    p = run("mask", "to-rle", "--uncompressed", png, check=0)
    assert json.loads(p.stdout)["counts"] == ref.rle_encode(m)
    back = os.path.join(tmp, "back.png")
    run("mask", "to-png", "--rle", json.dumps(obj), "--out", back, check=0)
    p = run("mask", "to-rle", back, check=0)
    assert json.loads(p.stdout) == obj
    info = json.loads(run("mask", "info", png, check=0).stdout)
    ys, xs = np.nonzero(m)
    assert info["area"] == int(m.sum())
    assert info["box"] == [int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max())], info
    px, py = info["point"]
    assert m[py, px], info  # the distance-transform peak lies inside the mask
    p = run("mask", "info", "--rle", '{"size": [2, 2], "counts": "5"}', check=1)
    assert "[invalid_rle]" in p.stderr, p.stderr
    p = run("mask", "to-rle", os.path.join(tmp, "absent.png"), check=1)
    assert "absent.png" in p.stderr


print(f"{results['passed']} passed, {results['failed']} failed")
sys.exit(1 if results["failed"] else 0)
