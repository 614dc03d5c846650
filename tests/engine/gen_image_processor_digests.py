"""Writes the digests test_image_processor.cpp checks (run by hand; the output is pasted into the test):
an LCG RGB image (as in gen_resample_digests.py) through tests/native/qwen_processor_ref.py (the NumPy +
Pillow transcription of transformers' Qwen2VLImageProcessor), the float32 pixel_values hashed with FNV-1a
64 over their little-endian bytes, with the grid. The engine test recomputes image and hash, natively
and under wasm.

  /usr/bin/python3 tests/engine/gen_image_processor_digests.py
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "native"))
import qwen_processor_ref as ref  # noqa: E402
from gen_resample_digests import fnv1a64, lcg_image  # noqa: E402

CASES = [  # (w, h, config dict, name of the C++ config)
    (97, 61, {}, "defaults"),
    (30, 40, {"min_pixels": 3136, "max_pixels": 12845056}, "hub_7b"),
    (333, 210, {"size": {"shortest_edge": 3136, "longest_edge": 40000}, "resample": 2}, "small_bilinear"),
]
for w, h, d, name in CASES:
    pv, grid, (rh, rw) = ref.preprocess(lcg_image(w, h), ref.config_from_dict(d))
    print(f"    {{{w}, {h}, \"{name}\", {rw}, {rh}, {grid[1]}, {grid[2]}, 0x{fnv1a64(pv.astype('<f4').tobytes()):016x}ull}},")
