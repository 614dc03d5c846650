"""Integration tests of `affordance import --from instructpart|agd20k|umd`, `affordance derive` and
`affordance validate`: fixtures built here in the documented layouts (docs/formats.md, "Import layouts"),
the real binary, and expected values from numpy (masks decoded with coco_ref.py, boxes and points by
brute force, the 840 rule written out). UMD's .mat files are written three ways: by scipy.io.savemat
(an independent writer, compressed and not), and by hand with struct in both byte orders, plus a zlib
(real deflate) miCOMPRESSED one.

usage: test_importers.py BUILD_BIN_DIR   (Debian's /usr/bin/python3 + python3-numpy [+ python3-scipy])"""
import json
import os
import struct
import subprocess
import sys
import tempfile
import time
import zlib

import numpy as np

import coco_ref as ref

try:
    import scipy.io as sio
except ImportError:  # tools/setup.sh installs python3-scipy; without it the hand-written files still run
    sio = None

AFF = os.path.join(sys.argv[1], "affordance")
from testlib import case, results  # noqa: E402
TIMES = {}




def run(*args, check=None):
    p = subprocess.run([AFF, *args], capture_output=True, text=True)
    if check is not None:
        assert p.returncode == check, f"exit {p.returncode} (wanted {check}) for {args}\nstdout: {p.stdout}\nstderr: {p.stderr}"
    return p


def timed_import(label, *args):
    t = time.perf_counter()
    p = run("import", *args, check=0)
    TIMES[label] = time.perf_counter() - t
    return p


# ---------------------------------------------------------------------------------------------- files
def png_bytes(a):
    """8-bit grey (H x W) or RGB (H x W x 3) PNG, written from the PNG spec with zlib."""
    a = np.asarray(a, np.uint8)
    h, w = a.shape[:2]
    ctype = 2 if a.ndim == 3 else 0
    raw = b"".join(b"\x00" + a[y].tobytes() for y in range(h))

    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, ctype, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def write(path, data):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as f:
        f.write(data)


def write_png(path, a):
    write(path, png_bytes(a))


def write_bmp(path, m):
    """24-bit BMP (bottom-up rows padded to 4 bytes) of a grey mask."""
    h, w = m.shape
    row = (w * 3 + 3) // 4 * 4
    px = b"".join(np.repeat(m[y][:, None], 3, axis=1).astype(np.uint8).tobytes().ljust(row, b"\0")
                  for y in range(h - 1, -1, -1))
    hdr = struct.pack("<2sIHHI", b"BM", 54 + len(px), 0, 0, 54)
    info = struct.pack("<IiiHHIIiiII", 40, w, h, 1, 24, 0, len(px), 2835, 2835, 0, 0)
    write(path, hdr + info + px)


def image(h, w, seed):
    """A random RGB picture (the importers only read its header; PNG bytes even in .jpg files: stb
    reads the content, not the name)."""
    return np.random.default_rng(seed).integers(0, 256, (h, w, 3), dtype=np.uint8)


def blob(rng, h, w):
    yy, xx = np.mgrid[0:h, 0:w]
    m = np.zeros((h, w), bool)
    for _ in range(int(rng.integers(1, 4))):
        cy, cx = rng.uniform(0, h), rng.uniform(0, w)
        ry, rx = rng.uniform(2, h / 2.5), rng.uniform(2, w / 2.5)
        m |= ((yy - cy) / ry) ** 2 + ((xx - cx) / rx) ** 2 <= 1
    return m


def load_samples(d):
    return [json.loads(l) for l in open(os.path.join(d, "samples.jsonl")) if l.strip()]


def union_of(d, s):
    h, w = s["height"], s["width"]
    u = np.zeros((h, w), bool)
    for m in s["gt"]["masks"]:
        if isinstance(m, str):
            raise AssertionError("expected inline RLE")
        assert m["size"] == [h, w], (m["size"], h, w)
        u |= ref.obj_to_mask(m).astype(bool)
    return u


tmp = tempfile.mkdtemp(prefix="aff-import-test-")

# ---------------------------------------------------------------------------------------- InstructPart
IP = os.path.join(tmp, "InstructPart")


def instructions(obj, part):
    return [f"{obj} {part} variant {k}" for k in range(6)]


def make_instructpart():
    rng = np.random.default_rng(3)
    expect = {}
    # kettle_01 (40 x 30) in train200 and train600 (nested): handle has a mask, spout does not.
    kettle = {"image_path": "kettle_01.jpg", "part_list": [
        {"object": "electric kettle", "part": "handle", "affordance": "hold", "action": "pour",
         "instruction": instructions("electric kettle", "handle")},
        {"object": "electric kettle", "part": "spout", "affordance": "pour", "action": "pour",
         "instruction": instructions("electric kettle", "spout")}]}
    handle = blob(rng, 30, 40)
    knife = {"image_path": "knife_07.jpg", "part_list": [
        {"object": "knife", "part": "blade", "affordance": "cut", "action": "cut", "instruction": instructions("knife", "blade")}]}
    blade = blob(rng, 24, 36)
    mug = {"image_path": "mug_03.jpg", "part_list": [  # its image is missing
        {"object": "mug", "part": "handle", "affordance": "hold", "action": "drink", "instruction": instructions("mug", "handle")}]}
    for sub, entries in [("train200", [kettle]), ("train600", [kettle, knife, mug])]:
        d = os.path.join(IP, "train", sub)
        write_png(os.path.join(d, "images", "kettle_01.jpg"), image(30, 40, 1))
        write_png(os.path.join(d, "masks", "kettle_01-electric_kettle-handle.png"), handle.astype(np.uint8) * 255)
        if sub == "train600":
            write_png(os.path.join(d, "images", "knife_07.jpg"), image(24, 36, 2))
            write_bmp(os.path.join(d, "masks", "knife_07-knife-blade.bmp"), blade.astype(np.uint8) * 255)
        write(os.path.join(d, "data_train.json"), json.dumps(entries).encode())
    expect["kettle_01-electric_kettle-handle/pour"] = ("train", handle, "electric kettle", "handle", "hold")
    expect["knife_07-knife-blade/cut"] = ("train", blade, "knife", "blade", "cut")
    # test: scissors_02 (50 x 20): handle ok, blade mask of the wrong size, pivot mask not a PNG.
    d = os.path.join(IP, "test")
    sc = blob(rng, 20, 50)
    write_png(os.path.join(d, "images", "scissors_02.jpg"), image(20, 50, 3))
    write_png(os.path.join(d, "masks", "scissors_02-scissors-handle.png"), sc.astype(np.uint8) * 7)  # any non-zero
    write_png(os.path.join(d, "masks", "scissors_02-scissors-blade.png"), np.full((10, 10), 255, np.uint8))
    write(os.path.join(d, "masks", "scissors_02-scissors-pivot.png"), b"not a png at all")
    entries = [{"image_path": "scissors_02.jpg", "part_list": [
        {"object": "scissors", "part": p, "affordance": a, "action": "cut", "instruction": instructions("scissors", p)}
        for p, a in [("handle", "hold"), ("blade", "cut"), ("pivot", "rotate")]]}]
    write(os.path.join(d, "data_test.json"), json.dumps(entries).encode())
    expect["scissors_02-scissors-handle/cut"] = ("test", sc, "scissors", "handle", "hold")
    return expect


IP_EXPECT = make_instructpart()


@case
def instructpart_import():
    out = os.path.join(tmp, "ip_out")
    p = timed_import("instructpart", "--from", "instructpart", "--src", IP, "--out", out, "--instruction-variant", "2")
    samples = load_samples(out)
    got = {s["id"]: s for s in samples}
    assert sorted(got) == sorted(IP_EXPECT), sorted(got)
    for sid, (split, m, obj, part, aff) in IP_EXPECT.items():
        s = got[sid]
        assert (s["split"], s["object"], s["part"], s["affordance"]) == (split, obj, part, aff), s
        assert (s["height"], s["width"]) == m.shape, s
        assert s["instructions"] == instructions(obj, part), s
        assert s["instruction"] == f"{obj} {part} variant 2", s
        assert np.array_equal(union_of(out, s), m), sid
        assert os.path.isfile(os.path.join(out, s["image"])), s["image"]
    rep = json.load(open(os.path.join(out, "import-report.json")))
    assert rep["written"] == 3 and rep["skipped"] == 4 and rep["filtered"] == 2, rep
    probs = "\n".join(rep["problems"])
    t600 = os.path.join(IP, "train", "train600")
    assert os.path.join(t600, "masks", "kettle_01-electric_kettle-spout.png") in probs, probs
    assert "mask not found" in probs
    assert os.path.join(t600, "images", "mug_03.jpg") in probs and "image not found" in probs, probs
    assert "scissors_02-scissors-blade.png" in probs and "10x10" in probs, probs
    assert "scissors_02-scissors-pivot.png" in probs and "unreadable mask" in probs, probs
    notes = "\n".join(rep["notes"])
    assert "2 part entries repeat" in notes and "train200" in notes, notes
    assert "skipped:" in p.stderr and "mug_03.jpg" in p.stderr, p.stderr


@case
def instructpart_split_and_variant():
    out = os.path.join(tmp, "ip_test")
    run("import", "--from", "instructpart", "--src", IP, "--out", out, "--split", "test", check=0)
    samples = load_samples(out)
    assert [s["id"] for s in samples] == ["scissors_02-scissors-handle/cut"], samples
    assert samples[0]["instruction"] == "scissors handle variant 0"
    p = run("import", "--from", "instructpart", "--src", IP, "--out", os.path.join(tmp, "ip_bad"),
            "--instruction-variant", "6")
    assert p.returncode != 0 and "instruction-variant" in p.stderr, (p.returncode, p.stderr)


# ---------------------------------------------------------------------------------------------- AGD20K
AGD = os.path.join(tmp, "AGD20K", "Seen")


def heat(h, w, cy, cx, s):
    yy, xx = np.mgrid[0:h, 0:w]
    return np.round(255 * np.exp(-((yy - cy) ** 2 + (xx - cx) ** 2) / (2 * s * s))).astype(np.uint8)


def make_agd20k():
    expect = {}
    for action, obj, stem, (h, w), hm in [
            ("cut_with", "knife", "knife_000001", (24, 32), heat(24, 32, 10, 20, 4)),
            ("hold", "cup", "cup_000002", (20, 30), heat(20, 30, 5, 6, 3))]:
        write_png(os.path.join(AGD, "testset", "egocentric", action, obj, stem + ".jpg"), image(h, w, len(stem)))
        write_png(os.path.join(AGD, "testset", "GT", action, obj, stem + ".png"), hm)
        expect[f"testset/{action}/{obj}/{stem}"] = (action, obj, hm)
    # No GT: one test image, and the whole training split.
    write_png(os.path.join(AGD, "testset", "egocentric", "hold", "cup", "cup_000003.jpg"), image(20, 30, 9))
    write_png(os.path.join(AGD, "trainset", "egocentric", "hold", "cup", "cup_000010.jpg"), image(20, 30, 10))
    os.makedirs(os.path.join(AGD, "trainset", "exocentric", "hold", "cup"), exist_ok=True)
    return expect


AGD_EXPECT = make_agd20k()


@case
def agd20k_import():
    out = os.path.join(tmp, "agd_out")
    timed_import("agd20k", "--from", "agd20k", "--src", AGD, "--out", out)
    got = {s["id"]: s for s in load_samples(out)}
    assert sorted(got) == sorted(AGD_EXPECT), sorted(got)
    for sid, (action, obj, hm) in AGD_EXPECT.items():
        s = got[sid]
        assert s["instruction"] == f"What part of the {obj} should we interact with in order to {action} it?", s
        assert (s["affordance"], s["object"], s["split"]) == (action, obj, "test"), s
        assert np.array_equal(union_of(out, s), hm >= 128), sid
        hp = os.path.join(out, s["gt"]["heatmap"])
        src = os.path.join(AGD, "testset", "GT", action, obj, sid.split("/")[-1] + ".png")
        assert open(hp, "rb").read() == open(src, "rb").read(), hp
    rep = json.load(open(os.path.join(out, "import-report.json")))
    assert rep["written"] == 2 and rep["skipped"] == 2, rep
    probs = "\n".join(rep["problems"])
    assert "1 images have no GT heat map" in probs and "cup_000003.jpg" in probs, probs
    assert os.path.join(AGD, "trainset", "egocentric") in probs, probs
    # Another threshold gives another mask; the heat map is the same.
    out2 = os.path.join(tmp, "agd_out200")
    run("import", "--from", "agd20k", "--src", AGD, "--out", out2, "--heatmap-threshold", "200", check=0)
    for s in load_samples(out2):
        assert np.array_equal(union_of(out2, s), AGD_EXPECT[s["id"]][2] >= 200), s["id"]
        assert s["heatmap_threshold"] == 200


# ------------------------------------------------------------------------------------------------- UMD
UMD = os.path.join(tmp, "UMD", "part-affordance-dataset", "tools")


def mat_element(t, data, e):
    pad = (-len(data)) % 8
    return struct.pack(e + "II", t, len(data)) + data + b"\0" * pad


def mat_v5(name, a, e="<", compress=False):
    """A Level 5 MAT-file holding one uint8 matrix, from the MAT-File Format document."""
    hdr = b"MATLAB 5.0 MAT-file, written by test_importers.py".ljust(116, b" ") + b"\0" * 8
    hdr += struct.pack(e + "H", 0x0100) + (b"IM" if e == "<" else b"MI")
    h, w = a.shape
    body = (mat_element(6, struct.pack(e + "II", 9, 0), e)  # miUINT32 flags, class uint8 (9)
            + mat_element(5, struct.pack(e + "ii", h, w), e)  # miINT32 dimensions
            + mat_element(1, name.encode(), e)  # miINT8 name
            + mat_element(2, np.asarray(a, np.uint8).tobytes(order="F"), e))  # miUINT8 data, column-major
    el = mat_element(14, body, e)
    if compress:
        z = zlib.compress(el)
        el = struct.pack(e + "II", 15, len(z)) + z
    return hdr + el


def umd_label(rng, h, w, ids):
    lab = np.zeros((h, w), np.uint8)
    for k in ids:
        lab[blob(rng, h, w)] = k
    for k in ids:  # make sure every id survives the overlaps
        y, x = int(rng.integers(0, h)), int(rng.integers(0, w))
        lab[y, x] = k
    return lab


UMD_NAMES = {1: "grasp", 2: "cut", 3: "scoop", 4: "contain", 5: "pound", 6: "support", 7: "wrap-grasp"}


def make_umd():
    rng = np.random.default_rng(11)
    h, w = 24, 32  # H != W: a transposed reader fails
    labels = {}
    writers = {1: "hand_le", 4: "scipy_z", 7: "hand_be", 31: "hand_z", 61: "scipy"}
    for frame, how in writers.items():
        obj = "mug" if frame == 61 else "knife"
        nn = "02" if obj == "mug" else "01"
        ids = [4, 7] if obj == "mug" else [1, 2]
        lab = umd_label(rng, h, w, ids)
        stem = f"{obj}_{nn}_{frame:08d}"
        d = os.path.join(UMD, f"{obj}_{nn}")
        os.makedirs(d, exist_ok=True)
        path = os.path.join(d, stem + "_label.mat")
        if how.startswith("scipy") and sio is not None:
            sio.savemat(path, {"gt_label": lab}, do_compression=how == "scipy_z")
        else:
            write(path, mat_v5("gt_label", lab, ">" if how == "hand_be" else "<", compress=how in ("hand_z", "scipy_z")))
        write_png(os.path.join(d, stem + "_rgb.jpg"), image(h, w, frame))
        labels[stem] = (obj, lab, frame)
    d = os.path.join(UMD, "knife_01")
    write(os.path.join(d, "knife_01_00000001_label_rank.mat"), b"not read")  # not a label file
    good = mat_v5("gt_label", umd_label(rng, h, w, [1]))
    write(os.path.join(d, "knife_01_00000010_label.mat"), good[:200])  # truncated
    write_png(os.path.join(d, "knife_01_00000010_rgb.jpg"), image(h, w, 10))
    write(os.path.join(d, "knife_01_00000013_label.mat"), good)  # its image is missing
    return labels


UMD_LABELS = make_umd()


def check_umd(out, frames):
    got = {s["id"]: s for s in load_samples(out)}
    want = {}
    for stem, (obj, lab, frame) in UMD_LABELS.items():
        if frame not in frames:
            continue
        for k in np.unique(lab):
            if k:
                want[f"{stem}/{UMD_NAMES[int(k)]}"] = (obj, lab == k, int(k))
    assert sorted(got) == sorted(want), (sorted(got), sorted(want))
    for sid, (obj, m, k) in want.items():
        s = got[sid]
        aff = UMD_NAMES[k]
        assert s["instruction"] == f"What part of the {obj} should we interact with in order to {aff} it?", s
        assert (s["object"], s["affordance"], s["affordance_id"]) == (obj, aff, k), s
        assert (s["height"], s["width"]) == m.shape
        assert np.array_equal(union_of(out, s), m), sid
    return got


@case
def umd_import_all_frames():
    out = os.path.join(tmp, "umd_out")
    timed_import("umd", "--from", "umd", "--src", os.path.join(tmp, "UMD"), "--out", out)
    got = check_umd(out, {1, 4, 7, 31, 61})
    assert all(s["split"] == "" for s in got.values())
    rep = json.load(open(os.path.join(out, "import-report.json")))
    assert rep["written"] == 10 and rep["skipped"] == 2 and rep["read"] == 7, rep
    probs = "\n".join(rep["problems"])
    assert os.path.join(UMD, "knife_01", "knife_01_00000010_label.mat") in probs and "MAT-file byte" in probs, probs
    assert "knife_01_00000013_rgb.jpg" in probs and "image not found" in probs, probs
    assert "label_rank" not in probs


@case
def umd_paper_sampling():
    out = os.path.join(tmp, "umd_paper")
    run("import", "--from", "umd", "--src", os.path.join(tmp, "UMD"), "--out", out, "--umd-paper-sampling", check=0)
    got = check_umd(out, {1, 31, 61})
    assert all(s["split"] == "test" for s in got.values())
    rep = json.load(open(os.path.join(out, "import-report.json")))
    assert rep["written"] == 6 and rep["skipped"] == 0 and rep["filtered"] == 4, rep
    assert any("kept 3 of 7" in n for n in rep["notes"]), rep["notes"]


# ---------------------------------------------------------------------------------------------- derive
def edt_peak_image_edge(m):
    """Distance-transform peak by brute force: squared distance of every foreground pixel to every
    background pixel of the image, first maximum in row-major order (`--point-border image-edge`)."""
    fy, fx = np.nonzero(m)  # row-major order
    by, bx = np.nonzero(~m)
    if len(by) == 0:
        return int(fx[0]), int(fy[0])
    d = ((fy[:, None] - by[None, :]) ** 2 + (fx[:, None] - bx[None, :]) ** 2).min(axis=1)
    k = int(np.argmax(d))
    return int(fx[k]), int(fy[k])


def edt_peak(m):
    """The default rule (`--point-border background`): pixels outside the image are background, i.e. the
    brute force above on the mask with a one-pixel ring of background around it."""
    pad = np.zeros((m.shape[0] + 2, m.shape[1] + 2), bool)
    pad[1:-1, 1:-1] = m
    x, y = edt_peak_image_edge(pad)
    return x - 1, y - 1


def centroid(m):
    ys, xs = np.nonzero(m)
    return int(np.floor(xs.mean() + 0.5)), int(np.floor(ys.mean() + 0.5))


def to840(v, size):
    return int(v * 840 / size + 0.5)


def make_derive_set(root, n=14, seed=5):
    rng = np.random.default_rng(seed)
    samples, gts = [], {}
    for i in range(n):
        h, w = int(rng.integers(12, 50)), int(rng.integers(12, 70))
        sid = f"d{i:02d}"
        parts = [blob(rng, h, w)]
        if i == 1:
            parts = [np.ones((h, w), bool)]  # no background at all
        if i == 2:
            parts = [np.zeros((h, w), bool)]
            parts[0][h // 2, w // 3] = True  # one pixel
        if i == 3:
            parts = [np.zeros((h, w), bool)]  # empty GT
        if i == 4:
            parts.append(blob(rng, h, w))  # two parts: the union counts
        if i == 5:
            parts = [np.zeros((h, w), bool)]
            parts[0][:, : w // 2] = True  # touches three borders
        gt = []
        for k, p in enumerate(parts):
            if i == 6:
                name = f"masks/{sid}_{k}.png"
                write_png(os.path.join(root, name), p.astype(np.uint8) * 255)
                gt.append(name)
            else:
                gt.append(ref.rle_obj(p))
        write_png(os.path.join(root, "images", sid + ".png"), image(h, w, i))
        samples.append({"id": sid, "image": f"images/{sid}.png", "width": w, "height": h, "split": "test",
                        "gt": {"masks": gt}, "keep_me": {"a": i}})
        gts[sid] = np.logical_or.reduce(parts)
    write(os.path.join(root, "samples.jsonl"), "".join(json.dumps(s) + "\n" for s in samples).encode())
    return gts


def check_derived(d, gts, point_fn):
    got = {s["id"]: s for s in load_samples(d)}
    assert sorted(got) == sorted(gts)
    for sid, m in gts.items():
        s = got[sid]
        h, w = m.shape
        assert s["keep_me"] == {"a": int(sid[1:])}, s  # other fields survive
        if not m.any():
            assert s["gt"]["boxes"] == [] and s["gt"]["points"] == [], s
            assert s["gt_model840"] == {"boxes": [], "points": []}, s
            continue
        ys, xs = np.nonzero(m)
        box = [int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max())]
        pt = list(point_fn(m))
        assert s["gt"]["boxes"] == [box], (sid, s["gt"]["boxes"], box)
        assert s["gt"]["points"] == [pt], (sid, s["gt"]["points"], pt)
        mb = [to840(box[0], w), to840(box[1], h), to840(box[2], w), to840(box[3], h)]
        assert s["gt_model840"] == {"boxes": [mb], "points": [[to840(pt[0], w), to840(pt[1], h)]]}, (sid, s["gt_model840"])


DER = os.path.join(tmp, "derive")
DER_GT = make_derive_set(DER)


@case
def derive_peak_to_out_folder():
    out = os.path.join(tmp, "derive_out")
    p = run("derive", "--data", DER, "--out", out, "--quiet", check=0)
    check_derived(out, DER_GT, edt_peak)
    assert "empty GT 1" in p.stderr, p.stderr
    assert os.path.isfile(os.path.join(out, "masks", "d06_0.png"))  # PNG masks travel along
    run("validate", "--data", out, check=0)
    out2 = os.path.join(tmp, "derive_out_edge")
    run("derive", "--data", DER, "--out", out2, "--point-border", "image-edge", "--quiet", check=0)
    check_derived(out2, DER_GT, edt_peak_image_edge)


@case
def derive_centroid_in_place():
    import shutil
    d = os.path.join(tmp, "derive_inplace")
    shutil.copytree(DER, d)
    run("derive", "--data", d, "--point", "centroid", "--quiet", check=0)
    check_derived(d, DER_GT, centroid)
    p = run("derive", "--data", d, "--point", "middle")
    assert p.returncode == 2 and "centroid" in p.stderr, p.stderr


@case
def derive_segmenter_filter():
    """Seg-Zero's filter with GrabCut: a solid rectangle on a plain background is reproduced (kept);
    stripes on a uniform image cannot be (dropped, IoU < 0.6)."""
    root = os.path.join(tmp, "filter")
    h, w = 48, 60
    img = np.full((h, w, 3), 255, np.uint8)
    img[12:36, 15:41] = [200, 20, 20]
    solid = np.zeros((h, w), bool)
    solid[12:36, 15:41] = True
    write_png(os.path.join(root, "images", "solid.png"), img)
    write_png(os.path.join(root, "images", "grey.png"), np.full((h, w, 3), 128, np.uint8))
    stripes = np.zeros((h, w), bool)
    stripes[10:41, 10:51:2] = True
    lines = [{"id": "solid", "image": "images/solid.png", "width": w, "height": h, "gt": {"masks": [ref.rle_obj(solid)]}},
             {"id": "solid_again", "image": "images/solid.png", "width": w, "height": h,  # the image is reused
              "gt": {"masks": [ref.rle_obj(solid)]}},
             {"id": "stripes", "image": "images/grey.png", "width": w, "height": h, "gt": {"masks": [ref.rle_obj(stripes)]}}]
    write(os.path.join(root, "samples.jsonl"), "".join(json.dumps(l) + "\n" for l in lines).encode())
    out = os.path.join(tmp, "filter_out")
    p = run("derive", "--data", root, "--out", out, "--filter-segmenter", "grabcut", "--min-iou", "0.6", "--quiet",
            "--threads", "1")
    assert p.returncode == 0, p.stderr
    kept = load_samples(out)
    dropped = [json.loads(l) for l in open(os.path.join(out, "samples.dropped.jsonl"))]
    assert [s["id"] for s in kept] == ["solid", "solid_again"], (kept, p.stderr)
    assert kept[0]["gt_filter"] == kept[1]["gt_filter"], kept
    assert [s["id"] for s in dropped] == ["stripes"], dropped
    assert kept[0]["gt_filter"]["iou"] >= 0.6 and dropped[0]["gt_filter"]["iou"] < 0.6, (kept[0]["gt_filter"], dropped[0]["gt_filter"])
    assert kept[0]["gt_filter"]["segmenter"] == "grabcut"
    assert "dropped 1" in p.stderr and "'stripes'" in p.stderr, p.stderr


# -------------------------------------------------------------------------------------------- validate
def make_validate_set(root, kinds):
    good = np.zeros((10, 20), bool)
    good[2:6, 3:9] = True
    write_png(os.path.join(root, "images", "a.png"), image(10, 20, 1))
    base = {"image": "images/a.png", "width": 20, "height": 10}
    lines = [dict(base, id="good", gt={"masks": [ref.rle_obj(good)], "boxes": [[3, 2, 8, 5]], "points": [[5, 3]]})]
    if "missing_image" in kinds:
        lines.append(dict(base, id="noimg", image="images/absent.png", gt={"masks": [ref.rle_obj(good)]}))
    if "image_size" in kinds:
        lines.append(dict(base, id="badsize", width=30, gt={"masks": [ref.rle_obj(np.zeros((10, 30), bool) | True)]}))
    if "invalid_rle" in kinds:
        lines.append(dict(base, id="badrle", gt={"masks": [{"size": [10, 20], "counts": [5, 5]}]}))
    if "empty" in kinds:
        lines.append(dict(base, id="empty", gt={"masks": [ref.rle_obj(np.zeros((10, 20), bool))]}))
    if "duplicate" in kinds:
        lines.append(dict(base, id="good", gt={"masks": [ref.rle_obj(good)]}))
    if "box" in kinds:
        lines.append(dict(base, id="boxout", gt={"masks": [ref.rle_obj(good)], "boxes": [[0, 0, 100, 5]]}))
    if "point" in kinds:
        lines.append(dict(base, id="ptout", gt={"masks": [ref.rle_obj(good)], "points": [[-1, 3]]}))
    if "png" in kinds:
        write(os.path.join(root, "masks", "bad.png"), b"\x89PNG garbage")
        lines.append(dict(base, id="badpng", gt={"masks": ["masks/bad.png"]}))
    write(os.path.join(root, "samples.jsonl"), "".join(json.dumps(l) + "\n" for l in lines).encode())


@case
def validate_reports_every_problem():
    root = os.path.join(tmp, "val_all")
    make_validate_set(root, {"missing_image", "image_size", "invalid_rle", "empty", "duplicate", "box", "point", "png"})
    p = run("validate", "--data", root, check=1)
    out = p.stdout
    for title, who in [("missing images: 1", "'noimg'"), ("image size mismatches: 1", "'badsize'"),
                       ("invalid RLE masks: 1", "samples.jsonl:4"), ("empty GT masks: 1", "'empty'"),
                       ("duplicate ids: 1", "samples.jsonl:6 id 'good' is already on line 1"),
                       ("boxes outside the image (or inverted): 1", "'boxout'"),
                       ("points outside the image: 1", "'ptout'"), ("missing or unreadable PNG masks: 1", "'badpng'")]:
        assert title in out, (title, out)
        assert who in out, (who, out)
    assert "images/absent.png not found" in out and "is 20x10, the sample says 30x10" in out, out
    assert out.count("what to do:") == 8, out
    assert "7 error(s), 1 warning(s)" in out, out
    p = run("validate", "--data", root, "--json", "-", check=1)
    rep = json.loads(p.stdout)
    assert rep["errors"] == 7 and rep["warnings"] == 1, rep
    assert {k["kind"] for k in rep["problems"]} == {"missing_image", "image_size", "invalid_rle", "empty_mask",
                                                    "duplicate_id", "box_outside", "point_outside", "unreadable_mask"}


@case
def validate_warnings_only_and_clean():
    root = os.path.join(tmp, "val_warn")
    make_validate_set(root, {"empty"})
    p = run("validate", "--data", root, check=0)
    assert "warnings:" in p.stdout and "errors:" not in p.stdout and "'empty'" in p.stdout, p.stdout
    root = os.path.join(tmp, "val_clean")
    make_validate_set(root, set())
    p = run("validate", "--data", root, check=0)
    assert "no problems found" in p.stdout, p.stdout
    p = run("validate", "--data", os.path.join(tmp, "nothing-here"), check=1)
    assert "not found" in p.stderr, p.stderr


@case
def imports_validate_clean():
    for d in ["ip_out", "agd_out", "umd_out"]:
        p = run("validate", "--data", os.path.join(tmp, d))
        assert p.returncode == 0, (d, p.stdout, p.stderr)


for k, v in TIMES.items():
    print(f"time: import {k} fixture {v * 1000:.0f} ms")
print(f"{results['passed']} passed, {results['failed']} failed")
sys.exit(1 if results["failed"] else 0)
