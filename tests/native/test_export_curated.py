"""Integration tests of the curated export (docs/formats.md "Curated export"): `affordance export` with a
review decisions journal (DIR/review/decisions.jsonl, or --decisions) writes only the samples the review
keeps, with the fixed masks in place of the predictions, in all four formats; and `import --from
coco|masks` of that export gives the curated masks back exactly.

The dataset, the predictions (with per-item masks, as `affordance segment` writes them) and the journal
are written here; every expected mask, box and point is computed here in numpy (coco_ref.py for the RLE,
a brute-force distance transform for the points), never by our code.

usage: test_export_curated.py BUILD_BIN_DIR   (Debian's /usr/bin/python3 + python3-numpy)"""
import json
import os
import shutil
import struct
import sys
import tempfile
import zlib

import numpy as np

import coco_ref as ref
from testlib import case, finish, read_jsonl, runner, write_png

AFF = os.path.join(sys.argv[1], "affordance")
tmp = tempfile.mkdtemp(prefix="aff-curated-test-")
run = runner(AFF)


def read_png_grey(path):
    """8-bit grey, non-interlaced PNG, filters 0-4, decoded with zlib alone."""
    b = open(path, "rb").read()
    assert b[:8] == b"\x89PNG\r\n\x1a\n", path
    pos, idat = 8, b""
    while pos < len(b):
        n, = struct.unpack(">I", b[pos:pos + 4])
        t, d = b[pos + 4:pos + 8], b[pos + 8:pos + 8 + n]
        if t == b"IHDR":
            w, h, depth, ctype, _, _, interlace = struct.unpack(">IIBBBBB", d)
            assert depth == 8 and ctype == 0 and interlace == 0
        elif t == b"IDAT":
            idat += d
        pos += 12 + n
    raw = zlib.decompress(idat)
    out = np.zeros((h, w), np.int64)
    prev = np.zeros(w, np.int64)
    for y in range(h):
        f = raw[y * (w + 1)]
        line = np.frombuffer(raw[y * (w + 1) + 1:(y + 1) * (w + 1)], np.uint8).astype(np.int64)
        cur = np.zeros(w, np.int64)
        for x in range(w):
            a = cur[x - 1] if x else 0
            c = prev[x - 1] if x else 0
            pred = [0, a, prev[x], (a + prev[x]) // 2, 0][f]
            if f == 4:
                pa, pb, pc = abs(prev[x] - c), abs(a - c), abs(a + prev[x] - 2 * c)
                pred = a if pa <= pb and pa <= pc else (prev[x] if pb <= pc else c)
            cur[x] = (line[x] + pred) & 0xFF
        out[y] = cur
        prev = cur
    return out


def rect(h, w, x1, y1, x2, y2):
    """An HxW mask with the inclusive box [x1, x2] x [y1, y2] set."""
    m = np.zeros((h, w), bool)
    m[y1:y2 + 1, x1:x2 + 1] = True
    return m


def mask_of(obj):
    return ref.obj_to_mask(obj).astype(bool)


def peak(m):
    """The foreground pixel farthest from the background (squared Euclidean distance to the nearest
    background pixel, the pixels outside the image counting as background: derive's default rule), ties to
    the first in row-major order: brute force."""
    pad = np.zeros((m.shape[0] + 2, m.shape[1] + 2), bool)
    pad[1:-1, 1:-1] = m
    bg = np.argwhere(~pad) - 1
    best, at = -1, None
    for y, x in np.argwhere(m):  # row-major order
        d = int(((bg - [y, x]) ** 2).sum(axis=1).min()) if len(bg) else 1 << 60
        if d > best:
            best, at = d, (int(x), int(y))
    return at


def tight_box(m):
    ys, xs = np.nonzero(m)
    return [int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max())]


def to840(v, size):
    return int(v * 840 / size + 0.5)


# ---------------------------------------------------------------------------------------------------
# The dataset: ten samples on two image sizes, GT inline; predictions with two answer items each
# (item_masks + their union in masks), except s_nopred (no line) and s_one (one item).
DS = os.path.join(tmp, "ds")
os.makedirs(os.path.join(DS, "images"))
H1, W1, H2, W2 = 24, 32, 16, 20
write_png(os.path.join(DS, "images", "a.png"), np.full((H1, W1), 90))
write_png(os.path.join(DS, "images", "b.png"), np.full((H2, W2), 160))

IDS = ["s_accept", "s_reject", "s_needfix", "s_itemfix", "s_samplefix", "s_undo", "s_itemreject", "s_undecided",
       "s_partial", "s_nopred"]
SIZE = {i: ((H1, W1) if k % 2 == 0 else (H2, W2)) for k, i in enumerate(IDS)}
rng = np.random.default_rng(7)
GT, ITEMS = {}, {}
samples = []
for k, sid in enumerate(IDS):
    h, w = SIZE[sid]
    GT[sid] = rect(h, w, 2 + k % 3, 3, w // 2 + k % 4, h - 4)
    # two items: a box on the left, one on the right (random extents)
    x1 = int(rng.integers(0, 4))
    ITEMS[sid] = [rect(h, w, x1, int(rng.integers(0, 4)), x1 + int(rng.integers(2, 6)), h - 1 - int(rng.integers(0, 4))),
                  rect(h, w, w - 8, int(rng.integers(1, 5)), w - 1 - int(rng.integers(0, 3)), h - 3)]
    samples.append({"id": sid, "image": "images/a.png" if (h, w) == (H1, W1) else "images/b.png", "width": w, "height": h,
                    "instruction": f"Where would you hold thing {k}?", "object": "thing", "part": f"part{k}",
                    "affordance": "grasp" if k % 2 == 0 else "cut", "split": "test",
                    "gt": {"masks": [ref.rle_obj(GT[sid])], "boxes": [tight_box(GT[sid])], "points": [[3, 4]]}})
with open(os.path.join(DS, "samples.jsonl"), "w") as f:
    for s in samples:
        f.write(json.dumps(s) + "\n")

PRED = os.path.join(tmp, "segmented.jsonl")
with open(PRED, "w") as f:
    for k, sid in enumerate(IDS):
        if sid == "s_nopred":
            continue
        items = ITEMS[sid]
        line = {"id": sid, "response": f"<think>reasoning {k}</think>\n<answer>[]</answer>", "coords": "original",
                "items": [{"bbox_2d": tight_box(m), "point_2d": list(peak(m))} for m in items],
                "items_coords": "original",
                "item_masks": [ref.rle_obj(m) for m in items],
                "masks": [ref.rle_obj(np.logical_or.reduce(items))], "segmenter": "test"}
        if k % 3 == 0:
            line["judge"] = {"verdict": "accept" if k % 2 == 0 else "reject", "reason": f"judge {k}"}
        f.write(json.dumps(line) + "\n")

# Fixed masks drawn by the "reviewer".
FIX_ITEM = rect(*SIZE["s_itemfix"], 10, 2, 14, 9)
FIX_SAMPLE = rect(*SIZE["s_samplefix"], 1, 1, 6, 20)
FIX_SAMPLE[5:8, 3:5] = False  # a hole: must survive every format
FIX_NF = rect(*SIZE["s_needfix"], 12, 2, 16, 9)


def d(seq, sid, verdict, item=-1, **kw):
    line = {"v": 1, "seq": seq, "id": sid, "item": item, "verdict": verdict, "note": kw.pop("note", ""),
            "mask_source": kw.pop("mask_source", ""), "user": kw.pop("user", "ana"), "time_ms": 1767225600000 + seq,
            "client": "tab-1"}
    if "mask" in kw:
        line["mask"] = ref.rle_obj(kw.pop("mask"))
    line.update(kw)
    return json.dumps(line)


JOURNAL_LINES = [
    d(1, "s_accept", "accept", note="good"),
    d(2, "s_reject", "reject", note="wrong part"),
    d(3, "s_needfix", "needs_fix", note="too big"),
    d(4, "s_itemfix", "accept", item=0),
    d(5, "s_itemfix", "accept", item=1, mask=FIX_ITEM, mask_source="sam2", extra_field={"clicks": 3}),
    d(6, "s_samplefix", "needs_fix", mask=FIX_SAMPLE, mask_source="brush", user="bo"),
    d(7, "s_undo", "accept"),
    d(8, "s_undo", "reject"),
    "this line is not JSON",  # line 9: reported, skipped
    d(9, "s_undo", "accept", note="undo"),  # the undo: a line restoring the earlier value
    d(10, "s_itemreject", "accept"),
    d(11, "s_itemreject", "reject", item=1, note="second box is the lid"),
    d(12, "s_partial", "accept", item=0),
    d(13, "no_such_sample", "accept"),
    d(14, "s_nopred", "accept"),
]
JOURNAL = "\n".join(JOURNAL_LINES) + "\n" + '{"v":1,"seq":15,"id":"s_reject","verdict":"acc'  # torn tail
os.makedirs(os.path.join(DS, "review"))
with open(os.path.join(DS, "review", "decisions.jsonl"), "w") as f:
    f.write(JOURNAL)

U = lambda sid: np.logical_or.reduce(ITEMS[sid])  # noqa: E731
# Expected curated masks, as parts (one per kept item) and their union.
EXPECT_PARTS = {
    "s_accept": ITEMS["s_accept"],
    "s_itemfix": [ITEMS["s_itemfix"][0], FIX_ITEM],
    "s_samplefix": [FIX_SAMPLE],
    "s_undo": ITEMS["s_undo"],
    "s_itemreject": [ITEMS["s_itemreject"][0]],
}
EXPECT = {k: np.logical_or.reduce(v) for k, v in EXPECT_PARTS.items()}
KEPT = [i for i in IDS if i in EXPECT]  # dataset order
LEFT_OUT = {"rejected": ["s_reject"], "needs_fix": ["s_needfix"], "undecided": ["s_undecided"], "partial": ["s_partial"],
            "no_prediction": ["s_nopred"]}

OUT = {fmt: os.path.join(tmp, "exp_" + fmt) for fmt in ["coco", "png", "easyr1", "reasonaff"]}
RUNS = {fmt: run("export", "--data", DS, "--pred", PRED, "--out", OUT[fmt], "--format", fmt) for fmt in OUT}


@case
def every_format_exports_the_curated_samples():
    for fmt, p in RUNS.items():
        assert p.returncode == 0, (fmt, p.stdout, p.stderr)
        assert "exported 5 of 10 samples" in p.stdout and "curated predictions" in p.stdout, (fmt, p.stdout)
        man = json.load(open(os.path.join(OUT[fmt], "export.json")))
        assert man["curated"] is True and man["decisions"] == os.path.join(DS, "review", "decisions.jsonl"), man
        assert man["kept"] == 5 and man["exported"] == 5 and man["not_exported"] == 5, man
        assert man["left_out"] == {k: len(v) for k, v in LEFT_OUT.items()}, man["left_out"]
        assert man["left_out_samples"] == LEFT_OUT, man["left_out_samples"]
        assert man["masks"] == "curated predictions"
        j = man["journal"]
        assert j == {"lines": 16, "applied": 14, "skipped": 1, "torn_tail": True, "last_seq": 14}, j
        probs = "\n".join(man["problems"])
        assert "decisions.jsonl:9" in probs, probs           # the bad middle line, by line number
        assert "incomplete" in probs, probs                   # the torn tail
        assert "no_such_sample" in probs, probs               # a decision for a sample the dataset lacks
        assert "s_nopred" in probs, probs
        side = read_jsonl(os.path.join(OUT[fmt], "export.jsonl"))
        assert [l["id"] for l in side] == KEPT, [l["id"] for l in side]


@case
def coco_holds_the_curated_masks():
    inst = json.load(open(os.path.join(OUT["coco"], "instances.json")))
    assert inst["info"]["masks"] == "curated predictions", inst["info"]
    anns = {a["sample_id"]: a for a in inst["annotations"]}
    assert sorted(anns) == sorted(KEPT)
    for sid, m in EXPECT.items():
        a = anns[sid]
        assert a["iscrowd"] == 0 and isinstance(a["segmentation"]["counts"], str)
        assert (mask_of(a["segmentation"]) == m).all(), sid
        assert a["area"] == int(m.sum()), sid
        assert "gt_boxes" not in a and "gt_points" not in a  # predicted / fixed masks: the GT boxes do not apply
    assert not mask_of(anns["s_samplefix"]["segmentation"])[5:8, 3:5].any(), "the hole is kept"


@case
def png_holds_the_curated_masks():
    rows = read_jsonl(os.path.join(OUT["png"], "instructions.jsonl"))
    assert [r["id"] for r in rows] == KEPT
    for r in rows:
        got = read_png_grey(os.path.join(OUT["png"], r["mask"]))
        assert set(np.unique(got)) <= {0, 255}
        assert ((got == 255) == EXPECT[r["id"]]).all(), r["id"]


@case
def easyr1_and_reasonaff_rows_in_840_space():
    e = read_jsonl(os.path.join(OUT["easyr1"], "train.jsonl"))
    ra = read_jsonl(os.path.join(OUT["reasonaff"], "reasonaff.jsonl"))
    assert [r["id"] for r in e] == KEPT and [r["id"] for r in ra] == KEPT
    for row, full in zip(e, ra):
        sid = row["id"]
        h, w = SIZE[sid]
        items = []
        want_boxes = []
        for part in EXPECT_PARTS[sid]:
            b = tight_box(part)
            px, py = peak(part)
            want_boxes.append(b)
            items.append({"bbox_2d": [to840(b[0], w), to840(b[1], h), to840(b[2], w), to840(b[3], h)],
                          "point_2d": [to840(px, w), to840(py, h)]})
        assert row["solution"] == json.dumps(items), (sid, row["solution"], json.dumps(items))
        assert row["problem"] == samples[IDS.index(sid)]["instruction"]
        assert row["aff_name"] == samples[IDS.index(sid)]["affordance"]
        assert full["solution"] == row["solution"] and full["bboxes"] == want_boxes, sid
        assert (mask_of(full["mask"]) == EXPECT[sid]).all() and full["img_height"] == h and full["img_width"] == w


@case
def sidecar_carries_instruction_trace_judge_and_decision():
    side = {l["id"]: l for l in read_jsonl(os.path.join(OUT["coco"], "export.jsonl"))}
    for sid, l in side.items():
        k = IDS.index(sid)
        assert l["instruction"] == f"Where would you hold thing {k}?"
        assert l["response"] == f"<think>reasoning {k}</think>\n<answer>[]</answer>"
        if k % 3 == 0:
            assert l["judge"] == {"verdict": "accept" if k % 2 == 0 else "reject", "reason": f"judge {k}"}, l
        else:
            assert "judge" not in l
        assert l["area"] == int(EXPECT[sid].sum())
    a = side["s_accept"]["decision"]
    assert a["verdict"] == "accept" and a["note"] == "good" and a["user"] == "ana" and a["seq"] == 1, a
    assert a["time_ms"] == 1767225600001 and a["status"] == "accepted" and a["kept_items"] == [0, 1], a
    assert a["items"] == [] and a["fixed_mask"] is False, a
    f = side["s_itemfix"]["decision"]
    assert f["verdict"] == "none" and f["status"] == "fixed" and f["fixed_mask"] is True and f["kept_items"] == [0, 1], f
    assert [(i["item"], i["verdict"], i["fixed"], i["mask_source"], i["seq"]) for i in f["items"]] == \
        [(0, "accept", False, "", 4), (1, "accept", True, "sam2", 5)], f["items"]
    s = side["s_samplefix"]["decision"]
    assert s["verdict"] == "needs_fix" and s["fixed"] is True and s["mask_source"] == "brush" and s["user"] == "bo", s
    assert s["kept_items"] == [-1] and s["status"] == "fixed"
    u = side["s_undo"]["decision"]
    assert u["verdict"] == "accept" and u["seq"] == 9 and u["note"] == "undo", u
    r = side["s_itemreject"]["decision"]
    assert r["kept_items"] == [0] and r["items"][0]["note"] == "second box is the lid", r


@case
def coco_export_round_trips_through_import():
    back = os.path.join(tmp, "rt_coco")
    run("import", "--from", "coco", "--src", os.path.join(OUT["coco"], "instances.json"), "--out", back, check=0)
    got = {s["id"]: s for s in read_jsonl(os.path.join(back, "samples.jsonl"))}
    assert sorted(got) == sorted(KEPT), sorted(got)
    for sid, m in EXPECT.items():
        g = got[sid]
        assert len(g["gt"]["masks"]) == 1 and (mask_of(g["gt"]["masks"][0]) == m).all(), sid
        src = samples[IDS.index(sid)]
        for k in ["instruction", "object", "part", "affordance", "split", "width", "height"]:
            assert g[k] == src[k], (sid, k)


@case
def png_export_round_trips_through_import():
    back = os.path.join(tmp, "rt_png")
    run("import", "--from", "masks", "--src", OUT["png"], "--out", back, check=0)
    got = {s["id"]: s for s in read_jsonl(os.path.join(back, "samples.jsonl"))}
    assert sorted(got) == sorted(KEPT)
    for sid, m in EXPECT.items():
        assert (mask_of(got[sid]["gt"]["masks"][0]) == m).all(), sid
        assert got[sid]["gt"]["masks"][0]["counts"] == ref.rle_obj(m)["counts"], sid


@case
def decisions_none_is_the_plain_export():
    out = os.path.join(tmp, "plain")
    p = run("export", "--data", DS, "--pred", PRED, "--out", out, "--format", "coco", "--decisions", "none", check=0)
    man = json.load(open(os.path.join(out, "export.json")))
    assert man["curated"] is False and man["decisions"] is None and man["exported"] == 9, man
    anns = {a["sample_id"]: a for a in json.load(open(os.path.join(out, "instances.json")))["annotations"]}
    assert sorted(anns) == sorted(i for i in IDS if i != "s_nopred")
    for sid, a in anns.items():
        assert (mask_of(a["segmentation"]) == U(sid)).all(), sid
    side = read_jsonl(os.path.join(out, "export.jsonl"))
    assert all("decision" not in l for l in side)
    assert "exported 9 of 10" in p.stdout


@case
def decisions_file_option():
    alt = os.path.join(tmp, "alt.jsonl")
    with open(alt, "w") as f:
        f.write(d(1, "s_reject", "accept") + "\n" + d(2, "s_needfix", "accept", item=0) + "\n" +
                d(3, "s_needfix", "needs_fix", item=1, mask=FIX_NF) + "\n")
    out = os.path.join(tmp, "alt_out")
    run("export", "--data", DS, "--pred", PRED, "--out", out, "--format", "png", "--decisions", alt, check=0)
    rows = read_jsonl(os.path.join(out, "instructions.jsonl"))
    assert [r["id"] for r in rows] == ["s_reject", "s_needfix"], rows
    want = {"s_reject": U("s_reject"), "s_needfix": ITEMS["s_needfix"][0] | FIX_NF}
    for r in rows:
        assert ((read_png_grey(os.path.join(out, r["mask"])) == 255) == want[r["id"]]).all(), r["id"]
    man = json.load(open(os.path.join(out, "export.json")))
    assert man["journal"]["torn_tail"] is False and man["left_out"]["undecided"] == 7, man["left_out"]
    p = run("export", "--data", DS, "--pred", PRED, "--out", os.path.join(tmp, "x"), "--format", "png",
            "--decisions", os.path.join(tmp, "missing.jsonl"), check=1)
    assert "missing.jsonl" in p.stderr and "--decisions none" in p.stderr, p.stderr


@case
def nothing_kept_is_an_error_that_says_what_to_do():
    ds2 = os.path.join(tmp, "ds2")
    shutil.copytree(DS, ds2, symlinks=True, ignore=shutil.ignore_patterns("review"))
    os.makedirs(os.path.join(ds2, "review"))
    with open(os.path.join(ds2, "review", "decisions.jsonl"), "w") as f:
        f.write(d(1, "s_accept", "reject") + "\n")
    p = run("export", "--data", ds2, "--pred", PRED, "--out", os.path.join(tmp, "none_out"), "--format", "coco", check=1)
    assert "nothing to export" in p.stderr and "--decisions none" in p.stderr and "rejected 1" in p.stderr, p.stderr


@case
def an_empty_default_journal_is_no_review_yet():
    """The studio creates DIR/review/decisions.jsonl when it opens a dataset: with no line in it the export
    is the plain one; an empty journal named with --decisions is curated (and keeps nothing)."""
    ds3 = os.path.join(tmp, "ds3")
    shutil.copytree(DS, ds3, symlinks=True, ignore=shutil.ignore_patterns("review"))
    os.makedirs(os.path.join(ds3, "review"))
    empty = os.path.join(ds3, "review", "decisions.jsonl")
    open(empty, "w").close()
    out = os.path.join(tmp, "empty_out")
    p = run("export", "--data", ds3, "--pred", PRED, "--out", out, "--format", "coco", check=0)
    man = json.load(open(os.path.join(out, "export.json")))
    assert man["curated"] is False and man["exported"] == 9, man
    assert "no decisions yet" in p.stderr, p.stderr
    p = run("export", "--data", ds3, "--pred", PRED, "--out", os.path.join(tmp, "empty_out2"), "--format", "coco",
            "--decisions", empty, check=1)
    assert "nothing to export" in p.stderr and "undecided 9" in p.stderr, p.stderr


@case
def gt_review_without_predictions():
    """No --pred: the GT is what was reviewed; only sample-level decisions count (item decisions are
    ignored), a sample-level fixed mask replaces the GT."""
    out = os.path.join(tmp, "gt_coco")
    p = run("export", "--data", DS, "--out", out, "--format", "coco", check=0)
    assert "curated ground truth" in p.stdout, p.stdout
    inst = json.load(open(os.path.join(out, "instances.json")))
    anns = {a["sample_id"]: a for a in inst["annotations"]}
    want = {"s_accept": GT["s_accept"], "s_samplefix": FIX_SAMPLE, "s_undo": GT["s_undo"],
            "s_itemreject": GT["s_itemreject"], "s_nopred": GT["s_nopred"]}
    assert sorted(anns) == sorted(want), sorted(anns)
    for sid, m in want.items():
        assert (mask_of(anns[sid]["segmentation"]) == m).all(), sid
    # the GT's own boxes travel with an unfixed GT mask, not with a fixed one
    assert anns["s_accept"]["gt_boxes"] == [tight_box(GT["s_accept"])] and "gt_boxes" not in anns["s_samplefix"]
    man = json.load(open(os.path.join(out, "export.json")))
    assert man["left_out"] == {"rejected": 1, "needs_fix": 1, "undecided": 3}, man["left_out"]
    assert man["left_out_samples"]["undecided"] == ["s_itemfix", "s_undecided", "s_partial"], man["left_out_samples"]


finish()
