"""The round trip of issue 11's "Done means": every command that writes a file, run into every command that
reads it, on the bundled sample AND on adversarial inputs (huge coordinates, inf / NaN, empty answers and
masks, off-image boxes); each reader must accept what each writer wrote (exit 0, and the values it reads
back are the ones written).

  segment -> eval, judge (geometric judge, no server), export (coco, png, easyr1, reasonaff),
             review's /api/samples, segment (its own output as input)
  export coco -> import --from coco -> validate, derive, eval
  derive -> segment --gt-prompts -> eval

usage: test_roundtrip.py BUILD_BIN_DIR SOURCE_DIR   (Debian's /usr/bin/python3 + python3-numpy)"""
import http.client
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

import numpy as np

import coco_ref as ref
from testlib import case, finish, read_jsonl

AFF = os.path.join(sys.argv[1], "affordance")
SAMPLE = os.path.join(sys.argv[2], "assets", "sample")
tmp = tempfile.mkdtemp(prefix="aff-roundtrip-")


def run(*args, check=0):
    p = subprocess.run([AFF, *args], capture_output=True, text=True, timeout=300)
    assert check is None or p.returncode == check, \
        f"exit {p.returncode} (wanted {check}) for {' '.join(args)}\nstdout: {p.stdout[-2000:]}\nstderr: {p.stderr[-2000:]}"
    return p


def write_jsonl(path, rows):
    with open(path, "w") as f:
        f.write("".join((r if isinstance(r, str) else json.dumps(r)) + "\n" for r in rows))
    return path


def no_null(v, where):
    if v is None:
        raise AssertionError(f"a null number in {where}")
    if isinstance(v, dict):
        for k, x in v.items():
            no_null(x, f"{where}.{k}")
    if isinstance(v, list):
        for i, x in enumerate(v):
            no_null(x, f"{where}[{i}]")


DS = os.path.join(tmp, "sample")
shutil.copytree(SAMPLE, DS)
shutil.rmtree(os.path.join(DS, "review"), ignore_errors=True)
SAMPLES = read_jsonl(os.path.join(DS, "samples.jsonl"))
IDS = [s["id"] for s in SAMPLES]
SIZE = {s["id"]: (s["width"], s["height"]) for s in SAMPLES}


def answer(items):
    return "<think>t</think><rethink>r</rethink><answer>" + items + "</answer>"


# Adversarial predictions on the sample's ids, one kind of trouble per line (840-space responses, and
# explicit items in original pixels).
ADV = [
    {"id": IDS[0], "coords": "model840", "response": answer(
        '[{"bbox_2d": [1e999, 10, 1e999, 200], "point_2d": [5, 5], "affordance": "grasp"}]')},       # inf
    {"id": IDS[1], "coords": "model840", "response": answer(
        '[{"bbox_2d": [1e308, 1e308, 1.5e308, 1.7e308], "point_2d": [1e308, 1e308]}]')},              # overflows on mapping
    {"id": IDS[2], "coords": "model840", "response": answer(
        '[{"bbox_2d": [NaN, 1, 2, 3], "point_2d": [1, 1]}]')},                                          # NaN (not JSON)
    {"id": IDS[3], "coords": "model840", "response": answer("[]")},                                    # empty answer
    {"id": IDS[4], "coords": "original", "items": []},                                                  # no items
    {"id": IDS[5], "coords": "original", "items": [
        {"bbox_2d": [5000, 5000, 6000, 6000], "point_2d": [5500, 5500]},                               # off-image
        {"bbox_2d": [-50, -50, -2, -2], "point_2d": [-10, -10]}]},
    {"id": IDS[6], "coords": "original", "items": [
        {"bbox_2d": [-1e300, -1e300, 1e300, 1e300], "point_2d": [1e300, -1e300]}]},                    # huge, finite
    {"id": IDS[7], "coords": "model840", "response": "no answer block at all"},
    {"id": IDS[8], "coords": "original", "response": answer(
        '[{"bbox_2d": [-1e999, 0, 10, 10], "point_2d": [3, 3]}]')},                                    # -inf
    {"id": IDS[9], "coords": "original", "items": [{"bbox_2d": [30, 30, 10, 10], "point_2d": [20, 20]}]},  # inverted
]
ADV_PRED = write_jsonl(os.path.join(tmp, "adversarial.jsonl"), ADV)

INPUTS = {"sample": os.path.join(DS, "predictions.jsonl"), "adversarial": ADV_PRED}
SEG = {}


@case
def segment_writes_what_every_reader_reads():
    for name, pred in INPUTS.items():
        out = os.path.join(tmp, f"seg_{name}.jsonl")
        run("segment", "--data", DS, "--pred", pred, "--segmenter", "grabcut", "--out", out, "--quiet")
        SEG[name] = out  # the readers below take it even when a check here fails
        rows = read_jsonl(out)
        assert [r["id"] for r in rows] == [json.loads(l)["id"] for l in open(pred)], name
        for r in rows:
            no_null(r["items"], f"{name}:{r['id']}.items")
            w, h = SIZE[r["id"]]
            for m in r["masks"] + r["item_masks"]:
                assert m["size"] == [h, w], (name, r["id"], m["size"])
    # the adversarial lines: no mask at all from the broken items
    rows = {r["id"]: r for r in read_jsonl(SEG["adversarial"])}
    for k in [0, 1, 3, 4, 5, 7, 8, 9]:
        area = sum(int((ref.obj_to_mask(m) != 0).sum()) for m in rows[IDS[k]]["masks"])
        assert area == 0, (k, IDS[k], area, rows[IDS[k]].get("segment_notes"))
    assert "invalid" in rows[IDS[0]]["items"][0], rows[IDS[0]]["items"]
    # 1e308 in the 840 space maps to ~9.5e307 on a 640-wide image: finite, written as numbers, off the image
    assert rows[IDS[1]]["items"][0]["bbox_2d"][0] > 1e307, rows[IDS[1]]["items"]
    assert "invalid" in rows[IDS[8]]["items"][0], rows[IDS[8]]["items"]


@case
def eval_reads_segment_output():
    for name, out in SEG.items():
        j = json.loads(run("eval", "--data", DS, "--pred", out, "--json", "-").stdout)
        assert j["predictions_read"] == len(read_jsonl(out)) and j["skipped_lines"] == 0, (name, j)
        # numpy: the per-sample IoUs from the masks segment wrote
        per = os.path.join(tmp, f"per_{name}.jsonl")
        run("eval", "--data", DS, "--pred", out, "--per-sample", per)
        segm = {r["id"]: r for r in read_jsonl(out)}
        for r in read_jsonl(per):
            if r["missing"]:
                assert r["id"] not in segm
                continue
            masks = [ref.obj_to_mask(m) != 0 for m in segm[r["id"]]["masks"]]
            area = int(np.logical_or.reduce(masks).sum()) if masks else 0
            assert r["pred_area"] == area, (name, r)


@case
def judge_reads_segment_output():
    for name, out in SEG.items():
        jo = os.path.join(tmp, f"judge_{name}.jsonl")
        p = run("judge", "--data", DS, "--pred", out, "--out", jo)
        rows = read_jsonl(jo)
        assert len(rows) > 0, p.stderr
        for r in rows:
            no_null(r.get("verdict", {}), f"judge {name}")


@case
def export_reads_segment_output():
    for name, out in SEG.items():
        for fmt in ["coco", "png", "easyr1", "reasonaff"]:
            dst = os.path.join(tmp, f"exp_{name}_{fmt}")
            run("export", "--data", DS, "--pred", out, "--format", fmt, "--out", dst, "--quiet", "--no-images")
            assert os.path.exists(os.path.join(dst, "export.json")), (name, fmt)
        inst = json.load(open(os.path.join(tmp, f"exp_{name}_coco", "instances.json")))
        for a in inst["annotations"]:
            no_null(a, f"export coco {name}")


@case
def segment_reads_its_own_output():
    for name, out in SEG.items():
        again = os.path.join(tmp, f"seg2_{name}.jsonl")
        run("segment", "--data", DS, "--pred", out, "--segmenter", "grabcut", "--out", again, "--quiet")
        a, b = read_jsonl(out), read_jsonl(again)
        for x, y in zip(a, b):
            assert x["items"] == y["items"], (name, x["id"], x["items"], y["items"])
        # items are in original pixels now (items_coords): the same masks come back
        assert [r["masks"] for r in a] == [r["masks"] for r in b], name


@case
def review_server_reads_segment_output():
    for name, out in SEG.items():
        p = subprocess.Popen([AFF, "review", "--data", DS, "--pred", out, "--port", "0"], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
        try:
            line = p.stdout.readline()
            m = re.match(r"^affordance review: http://127\.0\.0\.1:(\d+)/", line)
            assert m, (line, p.stderr.read() if p.poll() is not None else "")
            c = http.client.HTTPConnection("127.0.0.1", int(m.group(1)), timeout=30)
            c.request("GET", "/api/samples")
            r = c.getresponse()
            body = r.read()
            assert r.status == 200, (name, r.status, body[:300])
            rows = json.loads(body)["rows"]
            assert len(rows) == len(SAMPLES), (name, len(rows))
        finally:
            p.terminate()
            p.wait(timeout=20)
            p.stdout.close()
            p.stderr.close()


IMP = os.path.join(tmp, "imported")


@case
def import_writes_what_validate_derive_eval_read():
    exp = os.path.join(tmp, "exp_gt")
    run("export", "--data", DS, "--format", "coco", "--out", exp, "--quiet", "--no-images")
    run("import", "--from", "coco", "--src", os.path.join(exp, "instances.json"), "--images", os.path.join(DS, "images"),
        "--out", IMP, "--quiet")
    run("validate", "--data", IMP)
    run("derive", "--data", IMP, "--quiet")
    imported = read_jsonl(os.path.join(IMP, "samples.jsonl"))
    assert imported and all(s["gt"]["boxes"] for s in imported)
    # eval of the GT itself as predictions: IoU 1 everywhere (numbers written by import, read by eval)
    gtp = write_jsonl(os.path.join(tmp, "gt_as_pred.jsonl"),
                      [{"id": s["id"], "masks": s["gt"]["masks"]} for s in imported])
    j = json.loads(run("eval", "--data", IMP, "--pred", gtp, "--json", "-").stdout)
    assert j["gIoU"] == 1.0 and j["count"] == len(imported), j


@case
def derive_writes_what_segment_gt_prompts_reads():
    out = os.path.join(tmp, "gtp.jsonl")
    run("segment", "--data", IMP, "--gt-prompts", "--segmenter", "grabcut", "--out", out, "--quiet")
    rows = {r["id"]: r for r in read_jsonl(out)}
    for s in read_jsonl(os.path.join(IMP, "samples.jsonl")):
        # the prompts are derive's boxes, as written (original pixels)
        assert [it["bbox_2d"] for it in rows[s["id"]]["items"]] == s["gt"]["boxes"], s["id"]
        assert [it["point_2d"] for it in rows[s["id"]]["items"]] == s["gt"]["points"], s["id"]
    j = json.loads(run("eval", "--data", IMP, "--pred", out, "--json", "-").stdout)
    assert j["count"] == len(rows) and j["gIoU"] > 0.5, j


@case
def adversarial_dataset_boxes_and_points_round_trip():
    # a dataset whose GT boxes/points lie off the image or are huge: validate reports, segment --gt-prompts
    # writes, eval reads
    d = os.path.join(tmp, "adv_ds")
    shutil.copytree(DS, d)
    rows = read_jsonl(os.path.join(d, "samples.jsonl"))
    w, h = rows[0]["width"], rows[0]["height"]
    rows[0]["gt"]["boxes"] = [[w + 10, h + 10, w + 50, h + 50]]
    rows[0]["gt"]["points"] = [[w + 20, h + 20]]
    rows[1]["gt"]["boxes"] = [[-1e300, -1e300, 1e300, 1e300]]
    rows[1]["gt"]["points"] = [[1e300, 1e300]]
    write_jsonl(os.path.join(d, "samples.jsonl"), rows)
    out = os.path.join(tmp, "adv_gtp.jsonl")
    run("segment", "--data", d, "--gt-prompts", "--segmenter", "grabcut", "--out", out, "--quiet")
    seg = {r["id"]: r for r in read_jsonl(out)}
    assert sum(int((ref.obj_to_mask(m) != 0).sum()) for m in seg[rows[0]["id"]]["masks"]) == 0
    for r in seg.values():
        no_null(r["items"], r["id"])
    run("eval", "--data", d, "--pred", out)
    run("judge", "--data", d, "--pred", out, "--out", os.path.join(tmp, "adv_judge.jsonl"))


shutil.rmtree(tmp, ignore_errors=True)
finish()
