"""Writes the seed corpus of fuzz_masks (tools/fuzz.sh masks) into the folder given: small mask files of
every kind the readers take, each prefixed with fuzz_masks' two selector bytes (reader, mode). Made with
Pillow and numpy (Debian python3-pil, python3-numpy) and the MAT-File Format document; nothing of ours.

usage: mask_seeds.py OUT_DIR"""
import io
import os
import struct
import sys
import zlib

import numpy as np
from PIL import Image

out = sys.argv[1]
os.makedirs(out, exist_ok=True)
yy, xx = np.mgrid[0:24, 0:32]
disc = ((yy - 11) ** 2 + (xx - 15) ** 2 <= 64)
labels = np.zeros((24, 32), np.uint8)
labels[disc] = 1
labels[2:8, 20:30] = 2
labels[15:22, 2:9] = 3


def put(name, reader, mode, data):
    with open(os.path.join(out, name), "wb") as f:
        f.write(bytes([reader, mode]) + data)


def img(a, fmt, **kw):
    b = io.BytesIO()
    Image.fromarray(a).save(b, fmt, **kw)
    return b.getvalue()


put("mask.png", 0, 1, img((disc * 255).astype(np.uint8), "PNG"))
put("labels.png", 0, 2, img(labels, "PNG"))
put("labels16.png", 0, 3, img((labels.astype(np.int32) * 300).astype(np.uint16), "PNG"))
pal = io.BytesIO()
Image.fromarray(labels).convert("P").save(pal, "PNG")
put("palette.png", 0, 1, pal.getvalue())
put("rgb.png", 0, 0, img(np.dstack([labels * 80] * 3).astype(np.uint8), "PNG"))
put("mask.jpg", 0, 200, img((disc * 255).astype(np.uint8), "JPEG", quality=75))
put("mask.bmp", 0, 1, img((disc * 255).astype(np.uint8), "BMP"))
put("mask.gif", 0, 1, img((disc * 255).astype(np.uint8), "GIF"))


def mat_element(t, data, e="<"):
    return struct.pack(e + "II", t, len(data)) + data + b"\0" * ((-len(data)) % 8)


def mat(name, a, compress):
    hdr = b"MATLAB 5.0 MAT-file, fuzz seed".ljust(116, b" ") + b"\0" * 8 + struct.pack("<H", 0x0100) + b"IM"
    h, w = a.shape
    body = (mat_element(6, struct.pack("<II", 9, 0)) + mat_element(5, struct.pack("<ii", h, w))
            + mat_element(1, name.encode()) + mat_element(2, a.astype(np.uint8).tobytes(order="F")))
    el = mat_element(14, body)
    if compress:
        z = zlib.compress(el)
        el = struct.pack("<II", 15, len(z)) + z
    return hdr + el


put("label.mat", 1, 0, mat("gt_label", labels, False))
put("label_z.mat", 1, 0, mat("gt_label", labels, True))
put("rle.json", 2, 0x34, b'{"size": [4, 5], "counts": "52203"}')
put("rle_list.json", 2, 0x12, b'{"size": [2, 3], "counts": [1, 2, 3]}')
put("rle_str", 2, 0x33, b"52203")
