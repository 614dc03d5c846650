"""Writes the Pillow digests test_resample.cpp checks (run by hand; the output is pasted into the test):
a deterministic LCG image (s = s * 1664525 + 1013904223 mod 2^32, byte = s >> 24, seed 7, RGB row-major)
resized by Pillow (Debian's python3-pil 9.4) with each filter, each result hashed with FNV-1a 64.
The engine test recomputes the image and the hash, so it checks Pillow parity natively and under wasm.

  /usr/bin/python3 tests/engine/gen_resample_digests.py
"""
import numpy as np
from PIL import Image


def lcg_image(w, h, seed=7):
    s = seed
    out = bytearray(w * h * 3)
    for i in range(len(out)):
        s = (s * 1664525 + 1013904223) & 0xFFFFFFFF
        out[i] = s >> 24
    return Image.frombytes("RGB", (w, h), bytes(out))


def fnv1a64(data):
    h = 0xCBF29CE484222325
    for b in data:
        h ^= b
        h = (h * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


if __name__ == "__main__":
    FILTERS = [("nearest", Image.NEAREST), ("box", Image.BOX), ("bilinear", Image.BILINEAR),
               ("hamming", Image.HAMMING), ("bicubic", Image.BICUBIC), ("lanczos", Image.LANCZOS)]
    for (w, h), (tw, th) in [((97, 61), (40, 50)), ((40, 50), (97, 61)), ((300, 7), (13, 29))]:
        src = lcg_image(w, h)
        for name, f in FILTERS:
            d = fnv1a64(np.asarray(src.resize((tw, th), f)).tobytes())
            print(f"    {{{w}, {h}, {tw}, {th}, aff::resample_filter::{name}, 0x{d:016x}ull}},")
