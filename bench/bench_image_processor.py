"""The NumPy + Pillow transcription of transformers' Qwen2VLImageProcessor (tests/native/qwen_processor_ref.py)
timed on the same cases as bench_image_processor.cpp: best / median of R reps, process CPU ms per image. Debian's
python3 with python3-numpy and python3-pil. Figures only.

  /usr/bin/python3 bench/bench_image_processor.py [--reps R]
"""
import os
import sys
import time

import numpy as np
from PIL import Image

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "native"))
import qwen_processor_ref as ref  # noqa: E402

reps = int(sys.argv[sys.argv.index("--reps") + 1]) if "--reps" in sys.argv else 7
CASES = [("840x840 (unchanged, 7B config)", 840, 840, 12845056),
         ("1000x750 -> 1008x756 (7B config)", 1000, 750, 12845056),
         ("4000x3000 -> 4004x2996 (7B config)", 4000, 3000, 12845056),
         ("4000x3000 -> max_pixels 1003520", 4000, 3000, 1003520)]
print(f"bench_image_processor.py (NumPy {np.__version__}, Pillow {Image.__version__}): best / median of {reps} reps, CPU ms")
print(f"{'case':38s} {'resize':>12s} {'preprocess':>12s} {'(median)':>12s} {'patches':>10s}")
rng = np.random.RandomState(7)
for name, w, h, max_pixels in CASES:
    img = Image.fromarray(rng.randint(0, 256, size=(h, w, 3), dtype=np.uint8), "RGB")
    cfg = ref.config_from_dict({"min_pixels": 3136, "max_pixels": max_pixels})
    rh, rw = ref.smart_resize(h, w, 28, 3136, max_pixels)

    def timed(fn):
        fn()
        t = []
        for _ in range(reps):
            t0 = time.process_time()  # CPU time, as the C++ side (numpy and Pillow run one thread here)
            fn()
            t.append((time.process_time() - t0) * 1000)
        t.sort()
        return t[0], t[len(t) // 2]

    rz = timed(lambda: img.resize((rw, rh), Image.BICUBIC)) if (rw, rh) != (w, h) else None
    out = {}
    pp = timed(lambda: out.update(pv=ref.preprocess(img, cfg)[0]))
    print(f"{name:38s} {('-' if rz is None else f'{rz[0]:.2f}'):>12s} {pp[0]:12.2f} {pp[1]:12.2f} {out['pv'].shape[0]:10d}")
