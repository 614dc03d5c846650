"""Integration tests of `affordance import` (coco, masks) and `affordance export` (coco, png, easyr1,
reasonaff): the real binary on fixtures this test writes in the documented layouts (docs/formats.md,
"Importing" and "Exporting"). Expected masks come from hand derivation (polygons: pycocotools'
rleFrPoly traced by hand, see below and tests/engine/test_polygon.cpp) or from the independent numpy
reference in coco_ref.py; never from our own code. Ends with a timed 10,000-annotation import.

usage: test_import_export.py BUILD_BIN_DIR   (Debian's /usr/bin/python3 + python3-numpy)"""
import json
import os
import shutil
import struct
import sys
import tempfile
import time
import zlib

import numpy as np

import coco_ref as ref
from testlib import png_chunk as chunk, read_jsonl, runner, write_png

AFF = os.path.join(sys.argv[1], "affordance")
run = runner(AFF)
HERE = os.path.dirname(os.path.abspath(__file__))
SAMPLE = os.path.join(HERE, "..", "..", "assets", "sample")
results = {"passed": 0, "failed": 0}


def case(fn):
    try:
        fn()
        results["passed"] += 1
        print(f"ok   {fn.__name__}", flush=True)
    except AssertionError as e:
        results["failed"] += 1
        print(f"FAIL {fn.__name__}: {e}", flush=True)
    return fn


def write_png_header_only(path, w, h):
    """A placeholder image: a PNG signature and IHDR (and IEND) but no pixels. The importers read only
    an image's header (aff::image_probe), so this is enough for them; nothing can decode it."""
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) + chunk(b"IEND", b""))


def read_png_grey(path):
    """Decodes an 8-bit greyscale, non-interlaced PNG (filters 0-4) with zlib alone."""
    b = open(path, "rb").read()
    assert b[:8] == b"\x89PNG\r\n\x1a\n", path
    pos, idat, w = 8, b"", 0
    while pos < len(b):
        n, = struct.unpack(">I", b[pos:pos + 4])
        t, d = b[pos + 4:pos + 8], b[pos + 8:pos + 8 + n]
        if t == b"IHDR":
            w, h, depth, ctype, _, _, interlace = struct.unpack(">IIBBBBB", d)
            assert depth == 8 and ctype == 0 and interlace == 0, (path, depth, ctype, interlace)
        elif t == b"IDAT":
            idat += d
        pos += 12 + n
    raw = zlib.decompress(idat)
    out = np.zeros((h, w), np.int64)
    prev = np.zeros(w, np.int64)
    for y in range(h):
        f, line = raw[y * (w + 1)], np.frombuffer(raw[y * (w + 1) + 1:(y + 1) * (w + 1)], np.uint8).astype(np.int64)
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


def mask_of(obj):
    return ref.obj_to_mask(obj).astype(bool)


def counts_of(obj):
    return ref.string_to_counts(obj["counts"])


tmp = tempfile.mkdtemp(prefix="aff-import-test-")

# ---------------------------------------------------------------------------------------------------
# Polygon expectations, traced by hand through pycocotools' rleFrPoly (maskApi.c): vertices scaled by 5
# and truncated with (int)(5v + .5); edges walked on that grid along their longer axis from their lower
# end; a column x gets a boundary where the walk steps between u = 5x+2 and 5x+3, at row
# ceil((min v + .5) / 5 - .5) clamped to [0, H]; boundaries x*H + row are sorted and differenced.
# The full step-by-step traces are in tests/engine/test_polygon.cpp; the results:
#  - triangle (1,1) (9,1) (5,7) on 10x10: columns 1..8 hold rows from 1 to below 2,3,5,6,6,5,3,2 ->
#    counts 11 1 9 2 8 4 6 5 5 5 5 4 6 2 8 1 18, area 24 (= 8*6/2).
#  - square rotated by 45 degrees (5,1) (9,5) (5,9) (1,5) on 10x10: column heights 1 3 5 7 7 5 3 1 ->
#    counts 14 1 8 3 6 5 4 7 3 7 4 5 6 3 8 1 15, area 32 (= (4 sqrt 2)^2).
#  - axis-aligned square (0,0)..(10,10) on 20x20: columns 0..9, rows 0..9 -> counts 0, 19 x 10, 210; area 100.
#  - rectangle (2.25,1.5)..(7.75,5.75) on H=10, W=12: X = int(11.75) = 11 .. int(39.25) = 39, Y = 8 .. 29;
#    columns 2..7, rows ceil(1.2) = 2 .. below ceil(5.4) = 6 -> area 24; with the same rectangle moved
#    right by 3 (columns 5..10) as a second polygon of the same object: union columns 2..10, area 36,
#    counts 22, (4, 6) x 8, 4, 14.
TRI = [11, 1, 9, 2, 8, 4, 6, 5, 5, 5, 5, 4, 6, 2, 8, 1, 18]
DIAMOND = [14, 1, 8, 3, 6, 5, 4, 7, 3, 7, 4, 5, 6, 3, 8, 1, 15]
SQUARE = [0] + [10] * 19 + [210]
TWO_RECTS = [22] + [4, 6] * 8 + [4, 14]

# A mask with a hole (a ring) and a second disjoint blob, 30 x 40: only RLE can carry it.
yy, xx = np.mgrid[0:30, 0:40]
r2 = (yy - 14) ** 2 + (xx - 15) ** 2
RING = ((r2 <= 100) & (r2 > 16)) | ((yy >= 3) & (yy <= 8) & (xx >= 32) & (xx <= 37))
# An iscrowd region as uncompressed counts: rows 20..27 of columns 2..9 (H = 30).
CROWD = np.zeros((30, 40), bool)
CROWD[20:28, 2:10] = True
CROWD_COUNTS = ref.rle_encode(CROWD)

COCO = os.path.join(tmp, "coco")
os.makedirs(os.path.join(COCO, "images"))
write_png(os.path.join(COCO, "images", "tri.png"), np.full((10, 10), 90))
write_png(os.path.join(COCO, "images", "diamond.png"), np.full((10, 10), 120))
write_png(os.path.join(COCO, "images", "rect.png"), np.full((10, 12), 60))
write_png(os.path.join(COCO, "images", "square.png"), np.full((20, 20), 30))
write_png(os.path.join(COCO, "images", "ring.png"), np.full((30, 40), 200))
write_png(os.path.join(COCO, "images", "liar.png"), np.full((30, 40), 10))  # the JSON says 50x50
COCO_JSON = {
    "info": {"description": "fixture"},
    "images": [
        {"id": 1, "file_name": "tri.png", "width": 10, "height": 10},
        {"id": 2, "file_name": "diamond.png", "width": 10, "height": 10},
        {"id": 3, "file_name": "rect.png", "width": 12, "height": 10},
        {"id": 4, "file_name": "square.png", "width": 20, "height": 20},
        {"id": 5, "file_name": "ring.png", "width": 40, "height": 30},
        {"id": 6, "file_name": "missing.png", "width": 40, "height": 30},
        {"id": 7, "file_name": "liar.png", "width": 50, "height": 50},
    ],
    "categories": [{"id": 1, "name": "grasp"}, {"id": 2, "name": "cut"}, {"id": 3, "name": "knife"},
                   {"id": 4, "name": "ignored"}],
    "annotations": [
        {"id": 11, "image_id": 1, "category_id": 1, "segmentation": [[1, 1, 9, 1, 5, 7]], "iscrowd": 0,
         "instruction": "Where would you hold it?"},
        {"id": 12, "image_id": 2, "category_id": 2, "segmentation": [[5, 1, 9, 5, 5, 9, 1, 5]], "iscrowd": 0,
         "attributes": {"instruction": "Which part cuts?"}},
        {"id": 13, "image_id": 3, "category_id": 3, "iscrowd": 0, "segmentation": [
            [2.25, 1.5, 7.75, 1.5, 7.75, 5.75, 2.25, 5.75], [5.25, 1.5, 10.75, 1.5, 10.75, 5.75, 5.25, 5.75]]},
        {"id": 14, "image_id": 4, "category_id": 1, "segmentation": [[0, 0, 10, 0, 10, 10, 0, 10]], "iscrowd": 0},
        {"id": 15, "image_id": 5, "category_id": 1, "segmentation": ref.rle_obj(RING), "iscrowd": 0},
        {"id": 16, "image_id": 5, "category_id": 2, "segmentation": {"size": [30, 40], "counts": CROWD_COUNTS},
         "iscrowd": 1},
        {"id": 17, "image_id": 4, "category_id": 4, "segmentation": [[1, 1, 5, 1, 5, 5]], "iscrowd": 0},
        # a vertex far outside the 10x10 image: pycocotools clips it, so it is imported (issue 11, bug 10)
        {"id": 24, "image_id": 1, "category_id": 1, "segmentation": [[1, 1, 100, 1, 5, 7]]},
        # bad ones, each reported with the file and its annotation id
        {"id": 21, "image_id": 99, "category_id": 1, "segmentation": [[1, 1, 9, 1, 5, 7]]},
        {"id": 22, "image_id": 5, "category_id": 1, "segmentation": {"size": [29, 40], "counts": "0"}},
        {"id": 23, "image_id": 1, "category_id": 1, "segmentation": [[1, 1, 9, 1]]},
        {"id": 25, "image_id": 1, "category_id": 42, "segmentation": [[1, 1, 9, 1, 5, 7]]},
        {"id": 26, "image_id": 6, "category_id": 1, "segmentation": [[1, 1, 9, 1, 5, 7]]},
        {"id": 27, "image_id": 7, "category_id": 1, "segmentation": [[1, 1, 9, 1, 5, 7]]},
        {"id": 28, "image_id": 5, "category_id": 1, "segmentation": {"size": [30, 40], "counts": [5, 3]}},
    ],
}
COCO_FILE = os.path.join(COCO, "instances.json")
with open(COCO_FILE, "w") as f:
    json.dump(COCO_JSON, f)
GOOD_IDS = ["1_11", "2_12", "3_13", "4_14", "5_15", "5_16", "4_17", "1_24"]
BAD_IDS = [21, 22, 23, 25, 26, 27, 28]


def import_coco(src, out, *extra, check=0):
    return run("import", "--from", "coco", "--src", src, "--out", out, *extra, check=check)


IMP1 = os.path.join(tmp, "imp1")
P_IMP1 = import_coco(COCO_FILE, IMP1)
S1 = {s["id"]: s for s in read_jsonl(os.path.join(IMP1, "samples.jsonl"))}


@case
def coco_polygons_match_pycocotools_hand_traces():
    for sid, want, area in [("1_11", TRI, 24), ("2_12", DIAMOND, 32), ("4_14", SQUARE, 100), ("3_13", TWO_RECTS, 36)]:
        m = S1[sid]["gt"]["masks"]
        assert len(m) == 1, (sid, m)
        assert counts_of(m[0]) == want, (sid, counts_of(m[0]), want)
        assert int(mask_of(m[0]).sum()) == area, (sid, int(mask_of(m[0]).sum()))
    # Annotation 24 reaches x = 100 on a 10-wide image: pycocotools' rleFrPoly (coco_ref.poly_counts)
    # clips it, and so must the import.
    assert "1_24" in S1, ("annotation 24 (a vertex at x = 100 on a 10-wide image) must be imported", sorted(S1))
    assert counts_of(S1["1_24"]["gt"]["masks"][0]) == ref.poly_counts([1, 1, 100, 1, 5, 7], 10, 10)
    assert S1["3_13"]["width"] == 12 and S1["3_13"]["height"] == 10
    assert S1["3_13"]["gt"]["masks"][0]["size"] == [10, 12]


@case
def coco_rle_with_hole_and_iscrowd_counts_are_kept_exactly():
    ring = S1["5_15"]["gt"]["masks"][0]
    assert ring == ref.rle_obj(RING), (ring, ref.rle_obj(RING))
    dec = mask_of(ring)
    assert not dec[14, 15] and dec[14, 22] and dec[5, 34], "the hole and the second blob must survive"
    crowd = S1["5_16"]["gt"]["masks"][0]
    assert crowd["counts"] == ref.counts_to_string(CROWD_COUNTS), crowd
    assert (mask_of(crowd) == CROWD).all()


@case
def coco_labels_ids_instruction_and_images():
    assert sorted(S1) == sorted(GOOD_IDS), sorted(S1)
    lines = read_jsonl(os.path.join(IMP1, "samples.jsonl"))
    assert [l["id"] for l in lines] == GOOD_IDS, "samples keep the annotations' order"
    assert S1["1_11"]["affordance"] == "grasp" and S1["1_11"]["object"] == "" and S1["1_11"]["part"] == ""
    assert S1["1_11"]["instruction"] == "Where would you hold it?"
    assert S1["2_12"]["instruction"] == "Which part cuts?"  # CVAT-style attributes
    assert S1["4_14"]["instruction"] == ""
    assert S1["3_13"]["affordance"] == "knife"  # unmapped: the category name is the label
    img = os.path.join(IMP1, S1["1_11"]["image"])
    assert S1["1_11"]["image"] == "images/tri.png", S1["1_11"]["image"]
    assert os.path.islink(img) and os.path.samefile(img, os.path.join(COCO, "images", "tri.png"))
    assert S1["5_15"]["image"] == S1["5_16"]["image"] == "images/ring.png"  # one image, linked once
    man = json.load(open(os.path.join(IMP1, "dataset.json")))
    assert man["format"] == "affordance-studio/dataset" and man["version"] == 1 and man["samples"] == len(GOOD_IDS)


@case
def coco_bad_annotations_are_reported_and_skipped():
    err = P_IMP1.stderr
    for a in BAD_IDS:
        assert f"annotation id {a} " in err, (a, err)
    assert "instances.json" in err
    for word in ["unknown image_id 99", "does not fit the image", "at least 3 points",
                 "unknown category_id 42", "missing.png", "50x50", "bad RLE"]:
        assert word in err, (word, err)
    rep = json.load(open(os.path.join(IMP1, "import-report.json")))
    assert rep["format"] == "affordance-studio/import-report" and rep["version"] == 1
    assert rep["read"] == len(GOOD_IDS) + len(BAD_IDS) and rep["skipped"] == len(BAD_IDS), rep
    assert rep["written"] == len(GOOD_IDS) and len(rep["problems"]) == len(BAD_IDS), rep
    assert "imported 8 samples" in P_IMP1.stdout, P_IMP1.stdout


@case
def coco_mapping_file_and_split():
    mapping = os.path.join(tmp, "mapping.json")
    with open(mapping, "w") as f:
        json.dump({"knife": "cut", "grasp": {"affordance": "hold", "object": "mug", "part": "handle"},
                   "ignored": None}, f)
    out = os.path.join(tmp, "imp_mapped")
    p = import_coco(COCO, out, "--mapping", mapping, "--split", "train")  # --src as the folder
    s = {x["id"]: x for x in read_jsonl(os.path.join(out, "samples.jsonl"))}
    assert "4_17" not in s, "a category mapped to null is left out"
    assert s["3_13"]["affordance"] == "cut" and s["3_13"]["object"] == "knife", s["3_13"]
    assert (s["1_11"]["affordance"], s["1_11"]["object"], s["1_11"]["part"]) == ("hold", "mug", "handle")
    assert s["2_12"]["affordance"] == "cut" and s["2_12"]["object"] == ""  # "cut" itself is unmapped
    assert all(x["split"] == "train" for x in s.values())
    rep = json.load(open(os.path.join(out, "import-report.json")))
    assert rep["filtered"] == 1, rep
    bad = os.path.join(tmp, "bad_mapping.json")
    with open(bad, "w") as f:
        json.dump({"knife": 3}, f)
    p = import_coco(COCO_FILE, os.path.join(tmp, "imp_badmap"), "--mapping", bad, check=1)
    assert "bad_mapping.json" in p.stderr and "knife" in p.stderr, p.stderr


@case
def coco_usage_errors():
    p = import_coco(os.path.join(tmp, "nowhere.json"), os.path.join(tmp, "x1"), check=1)
    assert "nowhere.json" in p.stderr and "not found" in p.stderr, p.stderr
    p = import_coco(COCO_FILE, IMP1, check=1)  # already a dataset there
    assert "--overwrite" in p.stderr, p.stderr
    import_coco(COCO_FILE, IMP1, "--overwrite", "--quiet")
    broken = os.path.join(tmp, "broken.json")
    with open(broken, "w") as f:
        f.write('{"images": [],\n "annotations": [1, 2,, 3]}')
    p = import_coco(broken, os.path.join(tmp, "x2"), check=1)
    assert "broken.json:2:" in p.stderr and "[parse_error]" in p.stderr, p.stderr
    run("import", "--from", "pascal", "--src", COCO, "--out", os.path.join(tmp, "x3"), check=2)


# ---------------------------------------------------------------------------------------------------
# Round trips.
EXP_COCO = os.path.join(tmp, "exp_coco")
P_EXP = run("export", "--data", IMP1, "--out", EXP_COCO, "--format", "coco", check=0)


@case
def export_coco_is_compressed_rle_iscrowd_0():
    inst = json.load(open(os.path.join(EXP_COCO, "instances.json")))
    assert inst["info"]["format"] == "affordance-studio/coco-export" and inst["info"]["version"] == 1
    anns = inst["annotations"]
    assert len(anns) == len(GOOD_IDS)
    assert all(a["iscrowd"] == 0 for a in anns)
    assert all(isinstance(a["segmentation"]["counts"], str) for a in anns)
    cats = {c["id"]: c["name"] for c in inst["categories"]}
    assert sorted(cats.values()) == ["cut", "grasp", "ignored", "knife"], cats  # one per affordance label
    assert len(inst["images"]) == 5, "one image entry per image"
    by_sid = {a["sample_id"]: a for a in anns}
    for sid, s in S1.items():
        a = by_sid[sid]
        assert a["segmentation"] == s["gt"]["masks"][0]
        m = mask_of(a["segmentation"])
        assert a["area"] == int(m.sum())
        ys, xs = np.nonzero(m)
        assert a["bbox"] == [int(xs.min()), int(ys.min()), int(xs.max() - xs.min() + 1), int(ys.max() - ys.min() + 1)] or \
            a["bbox"][3] == m.shape[0], (sid, a["bbox"])  # pycocotools toBbox's full-height quirk
        assert cats[a["category_id"]] == s["affordance"]
        # natural ids: "<image_id>_<ann_id>" survive
        assert f'{a["image_id"]}_{a["id"]}' == sid
    assert os.path.islink(os.path.join(EXP_COCO, "images", "tri.png"))
    side = read_jsonl(os.path.join(EXP_COCO, "export.jsonl"))
    assert [l["id"] for l in side] == GOOD_IDS
    assert side[0]["instruction"] == "Where would you hold it?" and side[0]["affordance"] == "grasp"


@case
def round_trip_coco_export_import_is_identical():
    back = os.path.join(tmp, "imp2")
    import_coco(os.path.join(EXP_COCO, "instances.json"), back)
    a = open(os.path.join(IMP1, "samples.jsonl")).read().splitlines()
    b = open(os.path.join(back, "samples.jsonl")).read().splitlines()
    assert a == b, "\n".join(x + "\n" + y for x, y in zip(a, b) if x != y)


@case
def round_trip_of_the_bundled_sample_through_coco():
    """Arbitrary sample ids and PNG-file GT: sequential COCO ids, sample_id carries the id back."""
    ds = read_jsonl(os.path.join(SAMPLE, "samples.jsonl"))
    out = os.path.join(tmp, "exp_sample")
    run("export", "--data", SAMPLE, "--out", out, "--format", "coco", check=0)
    man = json.load(open(os.path.join(out, "export.json")))
    assert man["coco_ids"] == "sequential", man
    back = os.path.join(tmp, "imp_sample")
    import_coco(os.path.join(out, "instances.json"), back)
    got = {s["id"]: s for s in read_jsonl(os.path.join(back, "samples.jsonl"))}
    n_empty = 0
    for s in ds:
        parts = []
        for m in s["gt"]["masks"]:
            parts.append(read_png_grey(os.path.join(SAMPLE, m)) != 0 if isinstance(m, str) else mask_of(m))
        union = np.logical_or.reduce(parts) if parts else np.zeros((s["height"], s["width"]), bool)
        if not union.any():
            n_empty += 1
            assert s["id"] not in got
            continue
        g = got[s["id"]]
        assert (mask_of(g["gt"]["masks"][0]) == union).all(), s["id"]
        for k in ["instruction", "object", "part", "affordance", "split", "width", "height"]:
            assert g[k] == s[k], (s["id"], k, g[k], s[k])
        assert os.path.samefile(os.path.join(back, g["image"]), os.path.join(SAMPLE, s["image"]))


EXP_PNG = os.path.join(tmp, "exp_png")


@case
def round_trip_png_export_masks_import():
    run("export", "--data", IMP1, "--out", EXP_PNG, "--format", "png", check=0)
    rows = read_jsonl(os.path.join(EXP_PNG, "instructions.jsonl"))
    assert [r["id"] for r in rows] == GOOD_IDS
    back = os.path.join(tmp, "imp_png")
    run("import", "--from", "masks", "--src", EXP_PNG, "--out", back, check=0)
    got = {s["id"]: s for s in read_jsonl(os.path.join(back, "samples.jsonl"))}
    assert sorted(got) == sorted(S1)
    for sid, s in S1.items():
        assert got[sid]["gt"]["masks"] == s["gt"]["masks"], sid
        for k in ["instruction", "object", "part", "affordance", "split", "width", "height", "image"]:
            assert got[sid][k] == s[k], (sid, k)


@case
def masks_import_csv_with_bad_rows():
    src = os.path.join(tmp, "masks_csv")
    os.makedirs(os.path.join(src, "m"))
    os.makedirs(os.path.join(src, "im"))
    write_png(os.path.join(src, "im", "a.png"), np.full((30, 40), 50))
    write_png(os.path.join(src, "m", "a.png"), RING.astype(np.uint8) * 255)
    write_png(os.path.join(src, "m", "small.png"), np.zeros((10, 10), np.uint8) + 255)
    with open(os.path.join(src, "m", "junk.png"), "wb") as f:
        f.write(b"this is not a png")
    csv = ("\ufeffid,image,mask,instruction,affordance,extra\r\n"
           'ring,im/a.png,m/a.png,"Hold it, gently; say ""please""\nthen lift",grasp,x\r\n'
           "nofile,im/none.png,m/a.png,x,grasp,x\r\n"
           "junk,im/a.png,m/junk.png,x,grasp,x\r\n"
           "small,im/a.png,m/small.png,x,grasp,x\r\n"
           "short,im/a.png\r\n"
           "ring,im/a.png,m/a.png,dup,grasp,x\r\n")
    with open(os.path.join(src, "instructions.csv"), "w", newline="") as f:
        f.write(csv)
    out = os.path.join(tmp, "imp_csv")
    p = run("import", "--from", "masks", "--src", src, "--out", out, check=0)
    got = read_jsonl(os.path.join(out, "samples.jsonl"))
    assert [g["id"] for g in got] == ["ring"], got
    assert got[0]["instruction"] == 'Hold it, gently; say "please"\nthen lift', got[0]["instruction"]
    assert got[0]["gt"]["masks"] == [ref.rle_obj(RING)] and got[0]["affordance"] == "grasp"
    err = p.stderr
    # CSV records start on lines 2, 4, 5, 6, 7, 8 (the quoted instruction spans lines 2-3)
    for where, word in [("instructions.csv:4: row 2", "none.png"), ("instructions.csv:5: row 3", "junk.png"),
                        ("instructions.csv:6: row 4", "10x10"), ("instructions.csv:7: row 5", "fields"),
                        ("instructions.csv:8: row 6", "already")]:
        assert where in err and word in err, (where, word, err)
    assert "'extra'" in err  # unknown column: a note
    rep = json.load(open(os.path.join(out, "import-report.json")))
    assert rep["skipped"] == 5 and rep["written"] == 1, rep
    with open(os.path.join(src, "instructions.csv"), "w") as f:
        f.write("id,image,instruction\nx,im/a.png,y\n")
    p = run("import", "--from", "masks", "--src", src, "--out", os.path.join(tmp, "imp_csv2"), check=1)
    assert "'mask'" in p.stderr and "instructions.csv:1" in p.stderr, p.stderr


@case
def masks_import_jsonl_copy_images_and_several_masks():
    src = os.path.join(tmp, "masks_jsonl")
    os.makedirs(src)
    write_png(os.path.join(src, "a.png"), np.full((30, 40), 77))
    write_png(os.path.join(src, "m1.png"), CROWD.astype(np.uint8))  # foreground 1, not 255: any non-zero
    write_png(os.path.join(src, "m2.png"), RING.astype(np.uint8) * 255)
    with open(os.path.join(src, "instructions.jsonl"), "w") as f:
        f.write(json.dumps({"id": 7, "image": "a.png", "mask": ["m1.png", "m2.png"], "instruction": "two parts",
                            "split": "val"}) + "\n\n")
        f.write(json.dumps({"id": "x", "image": "a.png", "mask": "m1.png", "instruction": "other split",
                            "split": "train"}) + "\n")
        f.write("{not json\n")
    out = os.path.join(tmp, "imp_jsonl")
    p = run("import", "--from", "masks", "--src", src, "--out", out, "--split", "val", "--copy-images", check=0)
    got = read_jsonl(os.path.join(out, "samples.jsonl"))
    assert [g["id"] for g in got] == ["7"], got
    assert got[0]["gt"]["masks"] == [ref.rle_obj(CROWD), ref.rle_obj(RING)] and got[0]["split"] == "val"
    img = os.path.join(out, got[0]["image"])
    assert not os.path.islink(img) and open(img, "rb").read() == open(os.path.join(src, "a.png"), "rb").read()
    assert "instructions.jsonl:4: row 3" in p.stderr and "not valid JSON" in p.stderr, p.stderr
    rep = json.load(open(os.path.join(out, "import-report.json")))
    assert (rep["read"], rep["written"], rep["skipped"], rep["filtered"]) == (3, 1, 1, 1), rep
    man = json.load(open(os.path.join(out, "dataset.json")))
    assert man["images"] == "copied"
    # nothing importable: exit 1, and --split is suggested
    p = run("import", "--from", "masks", "--src", src, "--out", os.path.join(tmp, "imp_none"), "--split", "test", check=1)
    assert "--split" in p.stderr, p.stderr


# ---------------------------------------------------------------------------------------------------
# EasyR1 / ReasonAff rows.
def dt_peak(m):
    """Brute-force distance-transform peak: the foreground pixel farthest from any background pixel, the
    pixels outside the image counting as background (derive's default rule, `--point-border background`),
    first in row-major order on ties. ref: affordance-r1.md section 3."""
    h, w = m.shape
    pad = np.zeros((h + 2, w + 2), bool)
    pad[1:-1, 1:-1] = m
    bg = np.argwhere(~pad) - 1
    best, arg = -1.0, None
    for y in range(h):
        for x in range(w):
            if not m[y, x]:
                continue
            d = np.min((bg[:, 0] - y) ** 2 + (bg[:, 1] - x) ** 2) if len(bg) else 1e30
            if d > best:
                best, arg = d, (x, y)
    return arg


def to840(v, size):
    return int(v * (840 / size) + 0.5)  # ref: affordance-r1.md section 2, the training data rule


@case
def export_easyr1_and_reasonaff_rows():
    out = os.path.join(tmp, "exp_r1")
    run("export", "--data", IMP1, "--out", out, "--format", "easyr1", check=0)
    rows = {r["id"]: r for r in read_jsonl(os.path.join(out, "train.jsonl"))}
    out2 = os.path.join(tmp, "exp_ra")
    run("export", "--data", IMP1, "--out", out2, "--format", "reasonaff", check=0)
    rows2 = {r["id"]: r for r in read_jsonl(os.path.join(out2, "reasonaff.jsonl"))}
    for sid, s in S1.items():
        r = rows[sid]
        assert r["problem"] == s["instruction"] and r["aff_name"] == s["affordance"] and r["part_name"] == s["part"]
        assert r["image"] == s["image"] and os.path.exists(os.path.join(out, r["image"]))
        sol = json.loads(r["solution"])
        m = mask_of(s["gt"]["masks"][0])
        ys, xs = np.nonzero(m)
        h, w = m.shape
        box = [to840(xs.min(), w), to840(ys.min(), h), to840(xs.max(), w), to840(ys.max(), h)]
        px, py = dt_peak(m)
        assert sol == [{"bbox_2d": box, "point_2d": [to840(px, w), to840(py, h)]}], (sid, sol, box, (px, py))
        assert r["solution"].startswith('[{"bbox_2d": [')  # Python json.dumps spacing
        q = rows2[sid]
        for k in ["problem", "image", "solution", "aff_name", "part_name"]:
            assert q[k] == r[k]
        assert q["mask"] == s["gt"]["masks"][0] and q["img_height"] == h and q["img_width"] == w
        assert q["bboxes"] == [[int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max())]]
    # GT boxes and points, when the dataset has them, are used as they are (then mapped to 840).
    d = os.path.join(tmp, "with_boxes")
    os.makedirs(d)
    shutil.copy(os.path.join(COCO, "images", "ring.png"), os.path.join(d, "ring.png"))
    line = {"id": "b1", "image": "ring.png", "width": 40, "height": 30, "instruction": "hold", "affordance": "grasp",
            "part": "rim", "gt": {"masks": [ref.rle_obj(RING)], "boxes": [[5, 4, 25, 24], [32, 3, 37, 8]],
                                  "points": [[15, 6], [34, 5]]}}
    with open(os.path.join(d, "samples.jsonl"), "w") as f:
        f.write(json.dumps(line) + "\n")
    out3 = os.path.join(tmp, "exp_boxes")
    run("export", "--data", d, "--out", out3, "--format", "easyr1", check=0)
    r = read_jsonl(os.path.join(out3, "train.jsonl"))[0]
    assert json.loads(r["solution"]) == [
        {"bbox_2d": [to840(5, 40), to840(4, 30), to840(25, 40), to840(24, 30)], "point_2d": [to840(15, 40), to840(6, 30)]},
        {"bbox_2d": [to840(32, 40), to840(3, 30), to840(37, 40), to840(8, 30)], "point_2d": [to840(34, 40), to840(5, 30)]}]
    assert r["image"] == "images/ring.png"


@case
def export_predictions_with_sidecar():
    pred = os.path.join(tmp, "pred.jsonl")
    rng = np.random.default_rng(5)
    pm = rng.random((10, 10)) < 0.4
    lines = [
        {"id": "1_11", "response": "<think>t</think><answer>[]</answer>", "masks": [ref.rle_obj(pm)],
         "judge": {"verdict": "ok", "score": 0.9}, "decision": "accept", "review_note": "fine", "other": 1},
        {"id": "2_12", "masks": [ref.rle_obj(pm), ref.rle_obj(np.eye(10, dtype=bool))], "verdict": "bad"},
        {"id": "4_14", "response": "no masks yet"},
    ]
    with open(pred, "w") as f:
        for l in lines:
            f.write(json.dumps(l) + "\n")
    out = os.path.join(tmp, "exp_pred")
    p = run("export", "--data", IMP1, "--pred", pred, "--out", out, "--format", "coco", check=0)
    inst = json.load(open(os.path.join(out, "instances.json")))
    by = {a["sample_id"]: a for a in inst["annotations"]}
    assert sorted(by) == ["1_11", "2_12"], sorted(by)
    assert by["1_11"]["segmentation"] == ref.rle_obj(pm)
    assert by["2_12"]["segmentation"] == ref.rle_obj(pm | np.eye(10, dtype=bool))  # the union
    assert "4_14" in p.stderr and "masks" in p.stderr and "3_13" in p.stderr, p.stderr
    side = {l["id"]: l for l in read_jsonl(os.path.join(out, "export.jsonl"))}
    assert side["1_11"]["response"] == lines[0]["response"]
    assert side["1_11"]["judge"] == {"verdict": "ok", "score": 0.9} and side["1_11"]["decision"] == "accept"
    assert side["1_11"]["review_note"] == "fine" and "other" not in side["1_11"]
    assert side["2_12"]["verdict"] == "bad" and "response" not in side["2_12"]
    assert side["1_11"]["instruction"] == "Where would you hold it?" and side["1_11"]["affordance"] == "grasp"
    man = json.load(open(os.path.join(out, "export.json")))
    assert man["exported"] == 2 and man["not_exported"] == len(GOOD_IDS) - 2, man
    p = run("export", "--data", IMP1, "--pred", pred, "--out", out, "--format", "coco", check=1)
    assert "--overwrite" in p.stderr


# ---------------------------------------------------------------------------------------------------
# 10,000 annotations on 1920x1080 images: the import's wall time is printed (never asserted).
def rect_counts(H, W, x0, x1, y0, y1):
    """Counts of the rectangle columns x0..x1, rows y0..y1 (inclusive), column-major, zeros first."""
    counts = [x0 * H + y0]
    hgt = y1 - y0 + 1
    for x in range(x0, x1 + 1):
        counts.append(hgt)
        counts.append(H - hgt if x < x1 else H - 1 - y1 + (W - 1 - x1) * H)
    return counts


@case
def import_10000_annotations_timed():
    H, W, n_images, per_image = 1080, 1920, 2000, 5
    src = os.path.join(tmp, "big")
    os.makedirs(os.path.join(src, "images"))
    rng = np.random.default_rng(11)
    images, anns = [], []
    for i in range(n_images):
        name = f"im{i:05d}.png"
        write_png_header_only(os.path.join(src, "images", name), W, H)
        images.append({"id": i + 1, "file_name": name, "width": W, "height": H})
        for k in range(per_image):
            x0 = int(rng.integers(0, W - 200)); x1 = x0 + int(rng.integers(5, 150))
            y0 = int(rng.integers(0, H - 300)); y1 = y0 + int(rng.integers(5, 250))
            c = rect_counts(H, W, x0, x1, y0, y1)
            anns.append({"id": len(anns) + 1, "image_id": i + 1, "category_id": 1 + k % 3, "iscrowd": 0,
                         "segmentation": {"size": [H, W], "counts": ref.counts_to_string(c)},
                         "instruction": f"where would you use object {i}?"})
    check = anns[1234]
    with open(os.path.join(src, "instances.json"), "w") as f:
        json.dump({"images": images, "annotations": anns,
                   "categories": [{"id": 1, "name": "grasp"}, {"id": 2, "name": "cut"}, {"id": 3, "name": "pour"}]}, f)
    out = os.path.join(tmp, "big_out")
    t0 = time.perf_counter()
    p = run("import", "--from", "coco", "--src", src, "--out", out, check=0)
    wall = time.perf_counter() - t0
    got = read_jsonl(os.path.join(out, "samples.jsonl"))
    assert len(got) == 10000, len(got)
    g = got[1234]
    assert g["id"] == f'{check["image_id"]}_{check["id"]}' and g["gt"]["masks"][0] == check["segmentation"]
    assert sum(counts_of(g["gt"]["masks"][0])) == H * W
    assert "10000 samples" in p.stderr and "1000 samples" in p.stderr, p.stderr  # progress on stderr
    print(f"     10,000-annotation COCO import (1920x1080, compressed RLE, 2,000 images): {wall:.2f} s wall; "
          f"the CLI says: {p.stdout.strip()}", flush=True)


print(f"{results['passed']} passed, {results['failed']} failed")
if results["failed"] == 0:
    shutil.rmtree(tmp, ignore_errors=True)
sys.exit(1 if results["failed"] else 0)
