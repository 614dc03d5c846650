"""Regression tests of issue 11 (what real data and a careless user broke), the import half: the real
`affordance` binary on files written here. Expected values come from independent references, never from
our own code: COCO polygons from coco_ref.poly_counts (a Python transcription of pycocotools' rleFrPoly),
JPEG pixels from Pillow's decoder (libjpeg), PNG/label pixels from numpy (the files are written with zlib).

  - bug 3: one rule for every reader of mask images (> 0 for PNG, >= 128 for JPEG, --threshold, --label),
    stated in the output when a lossy file is read;
  - bug 7: InstructPart's instruction_variant is the variant the instruction really is;
  - bug 8: import checks --out first, and a failed import leaves nothing it created behind;
  - bug 10: COCO polygons with vertices outside the image are rasterised as pycocotools does;
  - frictions: --label / --labels / --no-images for --from masks, the --split test and UMD counters,
    relative image links (copies across file systems, --copy), and which one the summary says.

usage: test_import_fixes.py BUILD_BIN_DIR   (Debian's /usr/bin/python3 + python3-numpy + python3-pil)"""
import io
import json
import os
import shutil
import struct
import sys
import tempfile
import zlib

import numpy as np
from PIL import Image

import coco_ref as ref
from testlib import case, finish, png_chunk, read_jsonl, runner
from testlib import write_png as _write_png

AFF = os.path.join(sys.argv[1], "affordance")
run = runner(AFF)
tmp = tempfile.mkdtemp(prefix="aff-import-fixes-")


def write(path, data):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as f:
        f.write(data)


def write_png(path, a):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    _write_png(path, a)


def png_header_only(path, w, h):
    """A PNG signature + IHDR + IEND: the importers read only an image's header."""
    write(path, b"\x89PNG\r\n\x1a\n" + png_chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
          + png_chunk(b"IEND", b""))


def report(out):
    return json.load(open(os.path.join(out, "import-report.json")))


def mask_of(obj):
    return ref.obj_to_mask(obj).astype(bool)


def jpeg_mask(path, m, quality=75):
    """Writes the 0/255 mask `m` as a JPEG with Pillow and returns Pillow's decode of that file."""
    b = io.BytesIO()
    Image.fromarray((m * 255).astype(np.uint8)).save(b, "JPEG", quality=quality)
    write(path, b.getvalue())
    return np.asarray(Image.open(path).convert("L")).astype(np.int64)


# ------------------------------------------------------------------------------------ bug 10: COCO
W, H = 640, 480
COCO = os.path.join(tmp, "coco")
png_header_only(os.path.join(COCO, "images", "street.png"), W, H)
rng = np.random.default_rng(10)
POLYS = {
    101: [[600, 100, 640.5, 100, 640.5, 200, 600, 200]],               # the right edge at 640.5
    102: [[-5.3, -2.2, 50, -2.2, 50, 40.7, -5.3, 40.7]],               # negative coordinates
    103: [[-100, 240, 320, -50, 700, 500]],                            # over three borders
    104: [[10, 300, 60, 300, 60, 350], [630, 470, 660, 470, 660, 490, 630, 490]],  # inside + corner
    105: [[639.9, 479.9, 640.4, 479.9, 640.4, 480.4]],                 # a sliver across the corner
    106: [[700, 10, 800, 10, 800, 90]],                                # entirely outside: empty mask
}
for k in range(30):  # random polygons reaching 50 px past every border
    n = int(rng.integers(3, 9))
    xy = []
    for _ in range(n):
        xy += [round(float(rng.uniform(-50, W + 50)), 2), round(float(rng.uniform(-50, H + 50)), 2)]
    POLYS[200 + k] = [xy]
COCO_JSON = {"images": [{"id": 1, "file_name": "street.png", "width": W, "height": H}],
             "categories": [{"id": 1, "name": "grasp"}],
             "annotations": [{"id": a, "image_id": 1, "category_id": 1, "iscrowd": 0, "segmentation": p}
                             for a, p in POLYS.items()]}
write(os.path.join(COCO, "instances.json"), json.dumps(COCO_JSON).encode())


def outside(poly):
    return any((v < 0 or v > (W if i % 2 == 0 else H)) for i, v in enumerate(poly))


@case
def coco_polygons_outside_the_image_are_rasterised_as_pycocotools_does():
    out = os.path.join(tmp, "coco_out")
    p = run("import", "--from", "coco", "--src", os.path.join(COCO, "instances.json"), "--out", out, check=0)
    got = {s["id"]: s for s in read_jsonl(os.path.join(out, "samples.jsonl"))}
    kept = 0
    for a, polys in POLYS.items():
        want = ref.polys_mask(polys, H, W)
        sid = f"1_{a}"
        if not want.any():
            assert sid not in got, (sid, "an empty mask is not a sample")
            continue
        kept += 1
        assert sid in got, (sid, "pycocotools keeps this annotation", p.stderr[-2000:])
        m = got[sid]["gt"]["masks"][0]
        assert (mask_of(m) == want).all(), (sid, int(mask_of(m).sum()), int(want.sum()))
        if len(polys) == 1:
            assert ref.string_to_counts(m["counts"]) == ref.poly_counts(polys[0], H, W), sid
    assert len(got) == kept, (len(got), kept)
    # The clipped parts are there: 101 reaches column 639, 102 row 0 and column 0.
    assert mask_of(got["1_101"]["gt"]["masks"][0])[100:200, 639].all()
    assert mask_of(got["1_102"]["gt"]["masks"][0])[0, 0]
    rep = report(out)
    n_out = sum(outside(q) for polys in POLYS.values() for q in polys)
    assert dict(rep["counters"])["polygons_outside_image"] == n_out, (rep["counters"], n_out)
    notes = "\n".join(rep["notes"])
    assert f"{n_out} polygon(s)" in notes and "outside their image" in notes and "pycocotools" in notes, notes
    assert "annotation id 106" in "\n".join(rep["problems"]) and "outside" in "\n".join(rep["problems"])


# ------------------------------------------------------------------ bug 3: one rule for mask images
MASKS = os.path.join(tmp, "masks_src")
os.makedirs(MASKS)
yy, xx = np.mgrid[0:45, 0:61]
DISC = (yy - 21.3) ** 2 + (xx - 29.6) ** 2 <= 17.2 ** 2
write_png(os.path.join(MASKS, "cup.png"), np.full((45, 61), 90))
JPG = jpeg_mask(os.path.join(MASKS, "cup_mask.jpg"), DISC)
LABELS = np.zeros((45, 61), np.uint8)
LABELS[DISC] = 1
LABELS[5:15, 40:58] = 2
LABELS[30:40, 3:12] = 3
write_png(os.path.join(MASKS, "cup_labels.png"), LABELS)
LABELS2 = np.where(LABELS == 3, 0, LABELS)  # values 0, 1, 2 only
write_png(os.path.join(MASKS, "cup_labels2.png"), LABELS2)
GREY = (np.arange(45 * 61).reshape(45, 61) % 256).astype(np.uint8)
write_png(os.path.join(MASKS, "cup_grey.png"), GREY)


@case
def jpeg_fixture_premise():
    # Pillow's values stay far from 128 (so a +-1 difference between JPEG decoders cannot matter), and
    # the compression noise is real: "> 0" would count more pixels than ">= 128".
    assert not ((JPG >= 118) & (JPG <= 138)).any(), "the fixture must not have values near 128"
    assert int((JPG > 0).sum()) > int((JPG >= 128).sum()) + 20, (int((JPG > 0).sum()), int((JPG >= 128).sum()))


def masks_import(rows, out, *extra, check=0, src=MASKS):
    with open(os.path.join(src, "instructions.jsonl"), "w") as f:
        for r in rows:
            f.write(json.dumps(r) + "\n")
    return run("import", "--from", "masks", "--src", src, "--out", out, *extra, check=check)


@case
def masks_import_reads_jpeg_masks_at_128_and_says_so():
    out = os.path.join(tmp, "m_jpeg")
    p = masks_import([{"id": "cup", "image": "cup.png", "mask": "cup_mask.jpg", "instruction": "hold it"}], out)
    s = read_jsonl(os.path.join(out, "samples.jsonl"))[0]
    assert (mask_of(s["gt"]["masks"][0]) == (JPG >= 128)).all(), int(mask_of(s["gt"]["masks"][0]).sum())
    notes = "\n".join(report(out)["notes"])
    assert "JPEG (lossy)" in notes and ">= 128" in notes and "--threshold" in notes, notes
    assert "JPEG (lossy)" in p.stderr, p.stderr
    assert report(out)["mask_files"] == {"JPEG (lossy): foreground is grey >= 128": 1}, report(out)["mask_files"]


@case
def mask_info_and_to_rle_read_jpeg_at_128():
    path = os.path.join(MASKS, "cup_mask.jpg")
    want = JPG >= 128
    p = run("mask", "info", path, check=0)
    info = json.loads(p.stdout)
    assert info["area"] == int(want.sum()), (info["area"], int(want.sum()))
    ys, xs = np.nonzero(want)
    assert info["box"] == [int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max())], info["box"]
    assert "JPEG (lossy)" in p.stderr and ">= 128" in p.stderr, p.stderr
    p = run("mask", "to-rle", path, check=0)
    assert mask_of(json.loads(p.stdout)).tolist() == want.tolist()
    # A PNG is read as a label image (> 0), with no note; --threshold T is grey >= T.
    p = run("mask", "info", os.path.join(MASKS, "cup_grey.png"), check=0)
    assert json.loads(p.stdout)["area"] == int((GREY > 0).sum()) and "note" not in p.stderr, p.stderr
    p = run("mask", "info", "--threshold", "100", os.path.join(MASKS, "cup_grey.png"), check=0)
    assert json.loads(p.stdout)["area"] == int((GREY >= 100).sum())
    p = run("mask", "info", "--label", "2", os.path.join(MASKS, "cup_labels.png"), check=0)
    assert json.loads(p.stdout)["area"] == int((LABELS == 2).sum())
    p = run("mask", "info", "--label", "2", path, check=1)
    assert "lossy" in p.stderr and "cup_mask.jpg" in p.stderr, p.stderr


@case
def masks_import_threshold_flag():
    out = os.path.join(tmp, "m_thr")
    masks_import([{"id": "g", "image": "cup.png", "mask": "cup_grey.png"}], out, "--threshold", "200")
    s = read_jsonl(os.path.join(out, "samples.jsonl"))[0]
    assert (mask_of(s["gt"]["masks"][0]) == (GREY >= 200)).all()
    p = run("import", "--from", "coco", "--src", COCO, "--out", os.path.join(tmp, "x_thr"), "--threshold", "9", check=2)
    assert "--threshold" in p.stderr, p.stderr


# ----------------------------------------------------------- frictions: --label, --labels, --no-images
@case
def masks_import_label_picks_one_value():
    out = os.path.join(tmp, "m_label")
    masks_import([{"id": "cup", "image": "cup.png", "mask": "cup_labels.png"}], out, "--label", "3")
    s = read_jsonl(os.path.join(out, "samples.jsonl"))[0]
    assert (mask_of(s["gt"]["masks"][0]) == (LABELS == 3)).all()


@case
def masks_import_labels_one_sample_per_named_value():
    out = os.path.join(tmp, "m_labels")
    masks_import([{"id": "cup", "image": "cup.png", "mask": "cup_labels.png", "instruction": "use it"},
                  {"id": "cup2", "image": "cup.png", "mask": "cup_labels2.png"}],
                 out, "--labels", "grasp=1,contain=2,cut=9")
    got = {s["id"]: s for s in read_jsonl(os.path.join(out, "samples.jsonl"))}
    assert sorted(got) == ["cup/contain", "cup/grasp", "cup2/contain", "cup2/grasp"], sorted(got)
    assert (mask_of(got["cup/grasp"]["gt"]["masks"][0]) == (LABELS == 1)).all()
    assert (mask_of(got["cup/contain"]["gt"]["masks"][0]) == (LABELS == 2)).all()
    assert (mask_of(got["cup2/contain"]["gt"]["masks"][0]) == (LABELS2 == 2)).all()
    assert got["cup/grasp"]["affordance"] == "grasp" and got["cup/grasp"]["instruction"] == "use it"
    rep = report(out)
    assert dict(rep["counters"])["label_values_absent"] == 2, rep["counters"]  # cut=9 in both rows
    p = run("import", "--from", "masks", "--src", MASKS, "--out", os.path.join(tmp, "x_l"), "--labels", "grasp", check=2)
    assert "name=value" in p.stderr, p.stderr


@case
def masks_import_without_images_for_eval():
    out = os.path.join(tmp, "m_noimg")
    p = masks_import([{"id": "a", "mask": "cup_labels.png"}, {"id": "b", "image": "gone.png", "mask": "cup_grey.png"}],
                     out, "--no-images", "--label", "1")
    got = {s["id"]: s for s in read_jsonl(os.path.join(out, "samples.jsonl"))}
    assert sorted(got) == ["a", "b"], (sorted(got), p.stderr)
    assert (got["a"]["width"], got["a"]["height"]) == (61, 45) and got["a"]["image"] == ""
    assert got["b"]["image"] == "gone.png" and not os.path.exists(os.path.join(out, "images"))
    assert "--no-images" in p.stdout, p.stdout
    pred = os.path.join(tmp, "noimg_pred.jsonl")
    with open(pred, "w") as f:
        for s in got.values():
            f.write(json.dumps({"id": s["id"], "masks": s["gt"]["masks"]}) + "\n")
    p = run("eval", "--data", out, "--pred", pred, "--json", "-", check=0)
    assert json.loads(p.stdout)["gIoU"] == 1.0, p.stdout
    # A CSV without an image column.
    csv = os.path.join(tmp, "noimg.csv")
    with open(csv, "w") as f:
        f.write("id,mask,instruction\nc1,cup_labels.png,hold it\n")
    out = os.path.join(tmp, "m_noimg_csv")
    run("import", "--from", "masks", "--src", MASKS, "--instructions", csv, "--out", out, "--no-images",
        "--label", "2", check=0)
    s = read_jsonl(os.path.join(out, "samples.jsonl"))[0]
    assert s["id"] == "c1" and s["image"] == "" and (mask_of(s["gt"]["masks"][0]) == (LABELS == 2)).all(), s
    assert json.load(open(os.path.join(out, "dataset.json")))["images"] == "none"
    # Without --no-images, a missing image says how to go on.
    p = masks_import([{"id": "b", "image": "gone.png", "mask": "cup_grey.png"}], os.path.join(tmp, "x_ni"), check=1)
    assert "--no-images" in p.stderr, p.stderr


# ------------------------------------------------------------------------------ bug 8: --out first
@case
def import_refuses_a_dataset_folder_before_converting():
    out = os.path.join(tmp, "m_has_manifest")
    write(os.path.join(out, "dataset.json"), b'{"format": "affordance-studio/dataset", "keep": "me"}\n')
    p = masks_import([{"id": "cup", "image": "cup.png", "mask": "cup_labels.png"}], out, check=1)
    assert "already holds a dataset" in p.stderr and "--overwrite" in p.stderr, p.stderr
    assert sorted(os.listdir(out)) == ["dataset.json"], os.listdir(out)
    assert b'"keep": "me"' in open(os.path.join(out, "dataset.json"), "rb").read()


@case
def a_failed_import_leaves_nothing_it_created():
    # The only row's mask is empty -> nothing can be imported (exit 1).
    write_png(os.path.join(MASKS, "cup_empty.png"), np.zeros((45, 61)))
    rows = [{"id": "cup", "image": "cup.png", "mask": "cup_empty.png"}]
    # A new --out (two levels): removed again, with its new parent.
    out = os.path.join(tmp, "new_parent", "new_out")
    p = masks_import(rows, out, check=1)
    assert "no sample could be imported" in p.stderr, p.stderr
    assert not os.path.exists(out) and not os.path.exists(os.path.dirname(out)), os.listdir(tmp)
    # An existing folder with a file of the user's: the file stays, nothing else is left.
    out = os.path.join(tmp, "user_folder")
    write(os.path.join(out, "notes.txt"), b"mine")
    p = masks_import(rows + [{"id": "x", "image": "cup.png", "mask": "cup_empty.png"}], out, check=1)
    assert sorted(os.listdir(out)) == ["notes.txt"], os.listdir(out)
    # A COCO import whose every annotation is bad.
    bad = os.path.join(tmp, "coco_bad", "instances.json")
    write(bad, json.dumps({"images": [{"id": 1, "file_name": "street.png", "width": W, "height": H}],
                           "categories": [{"id": 1, "name": "x"}],
                           "annotations": [{"id": 1, "image_id": 2, "category_id": 1, "segmentation": [[1, 1, 5, 1, 5, 5]]}]}).encode())
    out = os.path.join(tmp, "coco_bad_out")
    run("import", "--from", "coco", "--src", bad, "--out", out, check=1)
    assert not os.path.exists(out)


# ------------------------------------------------------------------ frictions: relative links, --copy
@case
def images_are_relative_links_that_survive_moving_both():
    root = os.path.join(tmp, "move_me")
    src = os.path.join(root, "src")
    os.makedirs(src)
    for f in ["cup.png", "cup_labels.png"]:
        shutil.copy(os.path.join(MASKS, f), src)
    out = os.path.join(root, "ds")
    p = masks_import([{"id": "cup", "image": "cup.png", "mask": "cup_labels.png"}], out, src=src)
    link = os.path.join(out, "images", "cup.png")
    assert os.path.islink(link) and not os.path.isabs(os.readlink(link)), os.readlink(link)
    assert os.readlink(link) == os.path.join("..", "..", "src", "cup.png"), os.readlink(link)
    assert "relative links" in p.stdout, p.stdout
    assert report(out)["images"] == {"linked_relative": 1, "linked_absolute": 0, "copied": 0}, report(out)["images"]
    moved = os.path.join(tmp, "moved")
    os.rename(root, moved)
    assert os.path.samefile(os.path.join(moved, "ds", "images", "cup.png"), os.path.join(moved, "src", "cup.png"))
    p = run("validate", "--data", os.path.join(moved, "ds"), check=0)
    # --copy: a file, and the summary says so.
    out = os.path.join(tmp, "m_copy")
    p = masks_import([{"id": "cup", "image": "cup.png", "mask": "cup_labels.png"}], out, "--copy")
    f = os.path.join(out, "images", "cup.png")
    assert os.path.isfile(f) and not os.path.islink(f) and "copied" in p.stdout, p.stdout
    assert json.load(open(os.path.join(out, "dataset.json")))["images"] == "copied"


@case
def images_on_another_file_system_are_copied():
    shm = "/dev/shm"
    if not os.path.isdir(shm) or os.stat(shm).st_dev == os.stat(tmp).st_dev:
        print("     (skipped: no second file system here)")
        return
    src = tempfile.mkdtemp(prefix="aff-fs2-", dir=shm)
    try:
        for f in ["cup.png", "cup_labels.png"]:
            shutil.copy(os.path.join(MASKS, f), src)
        out = os.path.join(tmp, "m_other_fs")
        p = masks_import([{"id": "cup", "image": "cup.png", "mask": "cup_labels.png"}], out, src=src)
        f = os.path.join(out, "images", "cup.png")
        assert os.path.isfile(f) and not os.path.islink(f), os.listdir(os.path.join(out, "images"))
        assert "copied" in p.stdout, p.stdout
    finally:
        shutil.rmtree(src, ignore_errors=True)


# ---------------------------------------------------------------- InstructPart: bug 7, JPEG, --split
IP = os.path.join(tmp, "InstructPart")


def make_instructpart():
    d = os.path.join(IP, "train", "train200")
    write_png(os.path.join(d, "images", "pan_01.jpg"), np.full((45, 61), 40))
    write_png(os.path.join(d, "masks", "pan_01-pan-handle.png"), DISC.astype(np.uint8) * 255)
    write_png(os.path.join(d, "masks", "pan_01-pan-base.png"), LABELS == 2)
    write(os.path.join(d, "data_train.json"), json.dumps([{"image_path": "pan_01.jpg", "part_list": [
        {"object": "pan", "part": "handle", "affordance": "hold", "action": "lift",
         "instruction": "the only instruction"},  # one variant, a string
        {"object": "pan", "part": "base", "affordance": "support", "action": "heat",
         "instruction": [f"base {k}" for k in range(6)]}]}]).encode())
    d = os.path.join(IP, "test")
    write_png(os.path.join(d, "images", "cup_09.jpg"), np.full((45, 61), 40))
    os.makedirs(os.path.join(d, "masks"), exist_ok=True)
    shutil.copy(os.path.join(MASKS, "cup_mask.jpg"), os.path.join(d, "masks", "cup_09-cup-body.jpg"))
    write(os.path.join(d, "data_test.json"), json.dumps([{"image_path": "cup_09.jpg", "part_list": [
        {"object": "cup", "part": "body", "affordance": "contain", "action": "fill",
         "instruction": [f"cup {k}" for k in range(6)]}]}]).encode())


make_instructpart()


@case
def instructpart_variant_is_the_one_used():
    out = os.path.join(tmp, "ip_v3")
    run("import", "--from", "instructpart", "--src", IP, "--out", out, "--instruction-variant", "3", check=0)
    got = {s["id"]: s for s in read_jsonl(os.path.join(out, "samples.jsonl"))}
    h = got["pan_01-pan-handle/lift"]
    assert h["instruction"] == "the only instruction", h
    assert h["instruction_variant"] == 0 and h["instruction_variant_requested"] == 3, h
    b = got["pan_01-pan-base/heat"]
    assert b["instruction"] == "base 3" and b["instruction_variant"] == 3 and "instruction_variant_requested" not in b, b
    # The JPEG mask: grey >= 128 (Pillow's decode), and the report says the rule.
    c = got["cup_09-cup-body/fill"]
    assert (mask_of(c["gt"]["masks"][0]) == (JPG >= 128)).all()
    assert any("JPEG (lossy)" in n for n in report(out)["notes"]), report(out)["notes"]


@case
def instructpart_split_counts_what_it_left_out():
    out = os.path.join(tmp, "ip_test")
    p = run("import", "--from", "instructpart", "--src", IP, "--out", out, "--split", "test", check=0)
    rep = report(out)
    assert rep["written"] == 1 and rep["filtered"] == 2, rep  # the two train part entries
    assert "2 filtered" in p.stdout, p.stdout
    assert any("--split test left out 2 part entries" in n and "train 2" in n for n in rep["notes"]), rep["notes"]


# ----------------------------------------------------------------------------- UMD: frames, not values
def mat_element(t, data, e="<"):
    return struct.pack(e + "II", t, len(data)) + data + b"\0" * ((-len(data)) % 8)


def mat_v5(name, a):
    """A Level 5 MAT-file with one uint8 matrix, from MathWorks' MAT-File Format document."""
    hdr = b"MATLAB 5.0 MAT-file, test_import_fixes.py".ljust(116, b" ") + b"\0" * 8 + struct.pack("<H", 0x0100) + b"IM"
    h, w = a.shape
    body = (mat_element(6, struct.pack("<II", 9, 0)) + mat_element(5, struct.pack("<ii", h, w))
            + mat_element(1, name.encode()) + mat_element(2, np.asarray(a, np.uint8).tobytes(order="F")))
    return hdr + mat_element(14, body)


@case
def umd_note_counts_frames():
    umd = os.path.join(tmp, "UMD", "knife_01")
    for frame, extra in [(1, [9, 12]), (2, [9]), (3, [])]:
        lab = np.zeros((12, 16), np.uint8)
        lab[2:6, 3:9] = 1
        for k, v in enumerate(extra):
            lab[8 + k, 10:14] = v
        stem = f"knife_01_{frame:08d}"
        write(os.path.join(umd, stem + "_label.mat"), mat_v5("gt_label", lab))
        write_png(os.path.join(umd, stem + "_rgb.jpg"), np.zeros((12, 16)))
    out = os.path.join(tmp, "umd_out")
    run("import", "--from", "umd", "--src", os.path.dirname(umd), "--out", out, check=0)
    rep = report(out)
    notes = "\n".join(rep["notes"])
    assert "2 frame(s) hold label values above 7 (2 distinct: 9, 12" in notes, notes
    assert dict(rep["counters"])["frames_with_unknown_labels"] == 2, rep["counters"]


finish()
