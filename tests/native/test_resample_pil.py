"""engine/include/aff/resample.h against Pillow itself (Debian's python3-pil 9.4): random and structured
RGB images are written as PNG, Pillow's Image.resize gives the goldens at test time, resample_probe writes
ours; every pixel must be equal, for every filter, up and down, odd sizes, 1-pixel images and targets,
strong and mild ratios and large factors."""
import os
import subprocess
import sys
import tempfile

import numpy as np
from PIL import Image

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from testlib import case, finish  # noqa: E402

PROBE = sys.argv[1]
TMP = tempfile.mkdtemp(prefix="aff_resample_")
FILTERS = {"nearest": Image.NEAREST, "box": Image.BOX, "bilinear": Image.BILINEAR, "hamming": Image.HAMMING,
           "bicubic": Image.BICUBIC, "lanczos": Image.LANCZOS}
rng = np.random.RandomState(20261218)


def noise(w, h):
    return rng.randint(0, 256, size=(h, w, 3), dtype=np.uint8)


def structured(w, h):
    """Hard edges and saturated stripes: the negative lobes of bicubic / lanczos overshoot, so clip8 is hit."""
    y, x = np.mgrid[0:h, 0:w]
    a = np.zeros((h, w, 3), np.uint8)
    a[..., 0] = np.where((x // 3 + y // 2) % 2 == 0, 255, 0)
    a[..., 1] = (x * 255 // max(w - 1, 1)).astype(np.uint8)
    a[..., 2] = np.where(x % 7 == 0, 0, 255)
    return a


# (source w, h) -> (target w, h)
SIZES = [
    ((64, 64), (32, 32)),       # exact 2x down
    ((997, 613), (840, 840)),   # the 840 squash, mixed up/down
    ((640, 480), (840, 840)),   # up on both axes
    ((1, 1), (5, 7)),           # a 1-pixel image
    ((7, 5), (1, 1)),           # to one pixel
    ((1, 9), (3, 1)),
    ((3, 1), (1, 9)),
    ((100, 100), (99, 101)),    # mild ratios
    ((1000, 30), (10, 300)),    # strong down x, strong up y
    ((4000, 16), (3, 2)),       # a large reduction factor
    ((13, 17), (400, 600)),     # a large enlargement
    ((841, 839), (840, 840)),
    ((333, 517), (336, 504)),   # a smart_resize-like change
    ((2, 2), (1000, 3)),
    ((255, 129), (255, 64)),    # vertical only
    ((129, 255), (64, 255)),    # horizontal only
]


def write_inputs():
    spec = []
    golden = []
    for i, ((w, h), (tw, th)) in enumerate(SIZES):
        for kind, make in (("noise", noise), ("edges", structured)):
            arr = make(w, h)
            src = os.path.join(TMP, f"in_{i}_{kind}.png")
            Image.fromarray(arr, "RGB").save(src)
            for name, f in FILTERS.items():
                out = os.path.join(TMP, f"out_{i}_{kind}_{name}.png")
                spec.append(f"{src} {out} {tw} {th} {name}")
                want = np.asarray(Image.open(src).convert("RGB").resize((tw, th), f))
                golden.append((f"{w}x{h}->{tw}x{th} {kind} {name}", out, want))
    with open(os.path.join(TMP, "spec.txt"), "w") as fh:
        fh.write("\n".join(spec) + "\n")
    return golden


GOLDEN = write_inputs()
p = subprocess.run([PROBE, os.path.join(TMP, "spec.txt")], capture_output=True, text=True)
assert p.returncode == 0, p.stderr


def compare(filter_names):
    bad = []
    checked = 0
    for label, out, want in GOLDEN:
        if label.split()[-1] not in filter_names:
            continue
        got = np.asarray(Image.open(out).convert("RGB"))
        assert got.shape == want.shape, f"{label}: shape {got.shape} vs Pillow {want.shape}"
        diff = int(np.count_nonzero(got != want))
        checked += 1
        if diff:
            bad.append(f"{label}: {diff} values differ (max |d| {int(np.abs(got.astype(int) - want).max())})")
    assert checked > 0
    assert not bad, "; ".join(bad[:8])


@case
def bilinear_is_pixel_exact():
    compare({"bilinear"})


@case
def bicubic_is_pixel_exact():
    compare({"bicubic"})


@case
def box_hamming_lanczos_are_pixel_exact():
    compare({"box", "hamming", "lanczos"})


@case
def nearest_is_pixel_exact():
    compare({"nearest"})


@case
def structured_images_hit_the_clamp():
    # The golden itself must exercise clip8 (values that a float filter would push past 0 or 255), so the
    # comparison above covers the clamp.
    raw = []
    for label, out, want in GOLDEN:
        if "edges bicubic" in label:
            raw.append(want)
    assert any((w == 0).any() and (w == 255).any() for w in raw)


finish()
