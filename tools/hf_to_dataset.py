#!/usr/bin/env python3
"""hf_to_dataset.py - convert ReasonAff (a Hugging Face `datasets` folder, as Affordance-R1 ships it) into
an Affordance Studio dataset folder, format v1 (docs/formats.md).

usage:
  python3 tools/hf_to_dataset.py --src path/to/ReasonAff --out data/reasonaff [--split train|test|all]
                                 [--image-format keep|png|jpeg] [--overwrite]

Runs wherever the `datasets` package is installed (pip install datasets); nothing else is needed beyond
numpy (Pillow only for --image-format png|jpeg). Each split becomes samples with `split` set; the output
folder holds images/, samples.jsonl and dataset.json.

Columns (ref: docs/reference/affordance-r1.md section 8):
  train: problem, image (stored at 840 x 840), solution (JSON string of [{bbox_2d, point_2d}] in the
         840 space), aff_name, part_name
  test:  id, image (original size), problem, mask (2-D), img_height, img_width, bboxes
Train boxes and points are mapped from the 840 space to the image's pixels with the reference rule
x' = int(x * W / 840 + 0.5) (per axis; identity for 840 x 840 images), clipped into the image (the
clipped ones are counted), and also kept as they are in `gt_model840`. Test masks become COCO RLE,
computed here in numpy (ref: docs/reference/coco-rle.md); the test `bboxes` column is kept verbatim
as `hf_bboxes` (its convention is not documented: run `affordance derive` for exact GT boxes and points).
Images are written byte for byte as stored (--image-format keep, the default) when the rows carry the
encoded bytes; decoded arrays are written as PNG.

The conversion core, convert_rows(), takes plain rows (dicts) and is tested without `datasets`
(tests/native/test_hf_converter.py).
"""
import argparse
import json
import os
import re
import struct
import sys
import zlib

import numpy as np

MODEL = 840  # the reasoner's input size (ref: affordance-r1.md section 2)
FORMAT = "affordance-studio/dataset"
VERSION = 1


# ------------------------------------------------------------------------------------------- COCO RLE
def rle_counts(mask):
    """Column-major runs of a 2-D mask, zeros first (pycocotools' layout); numpy, no Python loop."""
    flat = (np.asarray(mask) != 0).reshape(-1, order="F").astype(np.int8)
    if flat.size == 0:
        return [0]
    change = np.flatnonzero(np.diff(flat)) + 1
    bounds = np.concatenate(([0], change, [flat.size]))
    counts = np.diff(bounds).tolist()
    if flat[0] == 1:
        counts.insert(0, 0)
    return [int(c) for c in counts]


def rle_string(counts):
    """pycocotools' compressed counts string (coco-rle.md, "Compressed string")."""
    out = []
    for i, x in enumerate(counts):
        x = int(x)
        if i > 2:
            x -= int(counts[i - 2])
        more = True
        while more:
            c = x & 0x1F
            x >>= 5
            more = (x != -1) if (c & 0x10) else (x != 0)
            if more:
                c |= 0x20
            out.append(chr(c + 48))
    return "".join(out)


def rle_object(mask):
    m = np.asarray(mask)
    return {"size": [int(m.shape[0]), int(m.shape[1])], "counts": rle_string(rle_counts(m))}


# --------------------------------------------------------------------------------------- coordinates
def model_to_original(v, size, model=MODEL):
    """The reference rule: int(v * (size / model) + 0.5), int() truncating toward zero as Python does."""
    return int(v * (size / model) + 0.5)


def clip(v, hi):
    return min(max(v, 0), hi)


# -------------------------------------------------------------------------------------------- images
def png_encode(a):
    a = np.ascontiguousarray(np.asarray(a, np.uint8))
    if a.ndim == 3 and a.shape[2] == 4:
        ctype = 6
    elif a.ndim == 3:
        a, ctype = a[:, :, :3], 2
    else:
        ctype = 0
    h, w = a.shape[:2]
    raw = b"".join(b"\x00" + a[y].tobytes() for y in range(h))

    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, ctype, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))


def encoded_size(data):
    """(width, height, ext) of PNG or JPEG bytes from the header; None when neither."""
    if data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) >= 24:
        w, h = struct.unpack(">II", data[16:24])
        return w, h, ".png"
    if data[:2] == b"\xff\xd8":
        i = 2
        while i + 9 < len(data):
            if data[i] != 0xFF:
                i += 1
                continue
            marker = data[i + 1]
            if marker in (0xD8, 0x01) or 0xD0 <= marker <= 0xD7 or marker == 0xFF:
                i += 1 if marker == 0xFF else 2
                continue
            seg = struct.unpack(">H", data[i + 2:i + 4])[0]
            if 0xC0 <= marker <= 0xCF and marker not in (0xC4, 0xC8, 0xCC):
                h, w = struct.unpack(">HH", data[i + 5:i + 9])
                return w, h, ".jpg"
            i += 2 + seg
    return None


def image_bytes(img, image_format="keep"):
    """Encoded bytes, extension and (width, height) of an image cell: a dict {"bytes", "path"} (datasets
    with decode=False), raw bytes, a PIL image, or an array (H x W [x C])."""
    if isinstance(img, dict):
        data = img.get("bytes")
        if data is None and img.get("path"):
            with open(img["path"], "rb") as f:
                data = f.read()
        img = data
    if isinstance(img, (bytes, bytearray)):
        data = bytes(img)
        info = encoded_size(data)
        if info is None:
            raise ValueError("image bytes are neither PNG nor JPEG")
        w, h, ext = info
        if image_format == "keep" or ext == {"png": ".png", "jpeg": ".jpg"}[image_format]:
            return data, ext, (w, h)
        import io
        from PIL import Image  # only for re-encoding
        img = Image.open(io.BytesIO(data))
    if hasattr(img, "save") and hasattr(img, "size"):  # PIL
        import io
        fmt = (img.format or "PNG").upper() if image_format == "keep" else image_format.upper()
        fmt = "JPEG" if fmt in ("JPG", "JPEG") else "PNG"
        buf = io.BytesIO()
        im = img.convert("RGB") if fmt == "JPEG" and img.mode not in ("RGB", "L") else img
        im.save(buf, format=fmt, **({"quality": 95} if fmt == "JPEG" else {}))
        return buf.getvalue(), ".jpg" if fmt == "JPEG" else ".png", tuple(img.size)
    a = np.asarray(img)
    if a.ndim not in (2, 3) or a.size == 0:
        raise ValueError(f"image of shape {a.shape} is not H x W or H x W x C")
    if image_format == "jpeg":
        raise ValueError("--image-format jpeg needs encoded images or Pillow images")
    return png_encode(a), ".png", (int(a.shape[1]), int(a.shape[0]))


# ------------------------------------------------------------------------------------------ conversion
def safe_name(s):
    return re.sub(r"[^A-Za-z0-9._-]+", "_", s).strip("._") or "sample"


def parse_solution(sol):
    items = json.loads(sol) if isinstance(sol, str) else sol
    if isinstance(items, dict):
        items = [items]
    if not isinstance(items, list):
        raise ValueError("solution is not a list of {bbox_2d, point_2d}")
    return items


def row_kind(row):
    if "solution" in row:
        return "train"
    if "mask" in row:
        return "test"
    raise ValueError("a row needs `solution` (train) or `mask` (test)")


def convert_rows(rows, split, out_dir, image_format="keep", start=0, problems=None, seen_ids=None, stats=None):
    """Converts rows (dicts with the ReasonAff columns) into sample dicts, writing each image under
    out_dir/images/. Bad rows are reported in `problems` ("split row N: what") and skipped."""
    problems = [] if problems is None else problems
    seen_ids = set() if seen_ids is None else seen_ids
    stats = {} if stats is None else stats
    os.makedirs(os.path.join(out_dir, "images"), exist_ok=True)
    samples = []
    for n, row in enumerate(rows, start):
        where = f"{split} row {n}"
        try:
            kind = row_kind(row)
            sid = str(row["id"]) if row.get("id") is not None else f"{split}_{n:06d}"
            if sid in seen_ids:
                raise ValueError(f"id '{sid}' appears twice")
            data, ext, (w, h) = image_bytes(row["image"], image_format)
            s = {"id": sid, "image": "", "width": w, "height": h, "instruction": str(row.get("problem") or ""),
                 "object": "", "part": str(row.get("part_name") or ""), "affordance": str(row.get("aff_name") or ""),
                 "split": split, "gt": {"masks": [], "boxes": [], "points": []}}
            if kind == "train":
                boxes840, points840 = [], []
                for k, it in enumerate(parse_solution(row["solution"])):
                    b, p = it.get("bbox_2d"), it.get("point_2d")
                    if b is None or len(b) != 4:
                        raise ValueError(f"solution[{k}].bbox_2d is not [x1, y1, x2, y2]")
                    boxes840.append([float(v) for v in b])
                    if p is not None:
                        if len(p) != 2:
                            raise ValueError(f"solution[{k}].point_2d is not [x, y]")
                        points840.append([float(v) for v in p])
                for b in boxes840:
                    o = [model_to_original(b[0], w), model_to_original(b[1], h), model_to_original(b[2], w),
                         model_to_original(b[3], h)]
                    c = [clip(o[0], w - 1), clip(o[1], h - 1), clip(o[2], w - 1), clip(o[3], h - 1)]
                    stats["clipped"] = stats.get("clipped", 0) + (c != o)
                    s["gt"]["boxes"].append(c)
                for p in points840:
                    o = [model_to_original(p[0], w), model_to_original(p[1], h)]
                    c = [clip(o[0], w - 1), clip(o[1], h - 1)]
                    stats["clipped"] = stats.get("clipped", 0) + (c != o)
                    s["gt"]["points"].append(c)
                s["gt_model840"] = {"boxes": [[num(v) for v in b] for b in boxes840],
                                    "points": [[num(v) for v in p] for p in points840]}
            else:
                m = np.asarray(row["mask"])
                if m.ndim != 2:
                    raise ValueError(f"mask has shape {m.shape}, expected 2-D (H x W)")
                hh, ww = int(row.get("img_height", m.shape[0])), int(row.get("img_width", m.shape[1]))
                if m.shape != (hh, ww):
                    raise ValueError(f"mask is {m.shape[0]} x {m.shape[1]} but img_height x img_width is {hh} x {ww}")
                if (w, h) != (ww, hh):
                    raise ValueError(f"image is {w} x {h} but img_width x img_height is {ww} x {hh}")
                s["gt"]["masks"].append(rle_object(m))
                if row.get("bboxes") is not None:
                    s["hf_bboxes"] = to_plain(row["bboxes"])
            name = safe_name(sid) + ext
            with open(os.path.join(out_dir, "images", name), "wb") as f:
                f.write(data)
            s["image"] = "images/" + name
        except Exception as e:  # a bad row is reported and skipped, never fatal
            problems.append(f"{where}: {e} (skipped)")
            continue
        seen_ids.add(sid)
        samples.append(s)
    return samples, problems


def num(v):
    return int(v) if float(v).is_integer() else float(v)


def to_plain(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (list, tuple)):
        return [to_plain(x) for x in v]
    if isinstance(v, np.generic):
        return v.item()
    return v


def write_atomic(path, text):
    tmp = f"{path}.tmp-{os.getpid()}"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def write_dataset(out_dir, samples, name, source):
    write_atomic(os.path.join(out_dir, "samples.jsonl"), "".join(json.dumps(s) + "\n" for s in samples))
    manifest = {"format": FORMAT, "version": VERSION, "name": name, "source": source, "samples": len(samples),
                "images": "copied"}
    write_atomic(os.path.join(out_dir, "dataset.json"), json.dumps(manifest, indent=2) + "\n")


# ---------------------------------------------------------------------------------------------- main
def main(argv=None):
    ap = argparse.ArgumentParser(description="ReasonAff (Hugging Face datasets folder) -> Affordance Studio dataset v1")
    ap.add_argument("--src", required=True, help="the folder datasets.save_to_disk wrote (a DatasetDict or one split)")
    ap.add_argument("--out", required=True, help="output dataset folder (created)")
    ap.add_argument("--split", default="all", help="train, test or all (default)")
    ap.add_argument("--image-format", default="keep", choices=["keep", "png", "jpeg"])
    ap.add_argument("--overwrite", action="store_true", help="replace a dataset already in --out")
    a = ap.parse_args(argv)
    try:
        import datasets
    except ImportError:
        print("error: the `datasets` package is not installed here: pip install datasets (and numpy)", file=sys.stderr)
        return 2
    if os.path.exists(os.path.join(a.out, "samples.jsonl")) and not a.overwrite:
        print(f"error: {a.out} already holds a dataset; choose another --out or pass --overwrite", file=sys.stderr)
        return 2
    d = datasets.load_from_disk(a.src)
    parts = dict(d.items()) if hasattr(d, "items") else {None: d}
    os.makedirs(a.out, exist_ok=True)
    samples, problems, seen, stats = [], [], set(), {}
    for name, part in parts.items():
        cols = set(getattr(part, "column_names", []) or [])
        split = name or ("train" if "solution" in cols else "test")
        if a.split != "all" and split != a.split:
            continue
        try:  # keep the stored bytes: no decode, no re-encode
            part = part.cast_column("image", datasets.Image(decode=False))
        except Exception:
            pass
        n0 = len(samples)
        got, _ = convert_rows(part, split, a.out, a.image_format, problems=problems, seen_ids=seen, stats=stats)
        samples += got
        print(f"{split}: {len(samples) - n0} samples", file=sys.stderr)
    if not samples:
        print(f"error: no sample converted from {a.src}" + (f" (split {a.split})" if a.split != "all" else ""),
              file=sys.stderr)
        for p in problems[:20]:
            print("  " + p, file=sys.stderr)
        return 1
    write_dataset(a.out, samples, os.path.basename(os.path.normpath(a.src)), "hf: " + a.src)
    for p in problems[:20]:
        print("skipped: " + p, file=sys.stderr)
    if len(problems) > 20:
        print(f"skipped: ... and {len(problems) - 20} more", file=sys.stderr)
    if stats.get("clipped"):
        print(f"note: {stats['clipped']} boxes/points fell outside their image after mapping and were clipped",
              file=sys.stderr)
    print(f"wrote {len(samples)} samples to {a.out} ({len(problems)} rows skipped)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
