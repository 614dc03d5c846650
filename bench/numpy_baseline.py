#!/usr/bin/python3
"""numpy_baseline.py - the straightforward numpy evaluator that bench_eval is compared with.

A benchmark, never a test: it prints pairs/s and asserts no timing.

    /usr/bin/python3 bench/numpy_baseline.py                  # Debian's python3 + python3-numpy
    /usr/bin/python3 bench/numpy_baseline.py --pairs 200 --reps 3 --decoder both
    build/bin/bench_eval --numpy-pairs-per-s <the figure printed last>

It generates 1920x1080 GT/prediction pairs (rotated ellipses and rectangles; the prediction is the GT
shifted, scaled, with extra blobs, with an object missed, unrelated, identical or empty), stores both as
COCO compressed RLE strings, and then times, per pair: decode both strings to counts, expand each to a
mask with np.repeat, reshape in Fortran order (COCO RLE is column-major), and sum np.logical_and /
np.logical_or. gIoU and cIoU are computed at the end. No pycocotools: the COCO string codec is written
here from docs/reference/coco-rle.md, in two forms:
  numpy  (default, the headline figure): the string decoded with vectorised numpy (reduceat, cumsum);
  python: the per-character loop of maskApi.c's rleFrString, in pure Python (much slower).
The headline uses the faster of the two so the speed-up claimed for the C++ engine is not inflated.
"""

import argparse
import statistics
import sys
import time

import numpy as np

W, H = 1920, 1080
PIXELS = W * H


# --- COCO compressed RLE strings (ref: docs/reference/coco-rle.md, "Compressed string") -----------

def rle_to_string(cnts):
    """maskApi.c rleToString: 6-bit chars from ASCII 48, delta rule from index 3 on."""
    out = bytearray()
    for i in range(len(cnts)):
        x = int(cnts[i])
        if i > 2:
            x -= int(cnts[i - 2])
        more = True
        while more:
            c = x & 0x1F
            x >>= 5  # arithmetic shift, as on the signed 64-bit value
            more = (x != -1) if (c & 0x10) else (x != 0)
            if more:
                c |= 0x20
            out.append(c + 48)
    return bytes(out)


def _check_sum(cnts_sum, h, w):
    if cnts_sum != h * w:
        raise ValueError(f"invalid RLE: counts sum to {cnts_sum}, expected {h}*{w}")


def rle_from_string_python(s, h, w):
    """maskApi.c rleFrString, character by character. Accepts bytes or str."""
    if isinstance(s, str):
        s = s.encode("ascii")
    cnts = []
    p, n = 0, len(s)
    while p < n:
        x, k, more = 0, 0, True
        while more:
            if p >= n:
                raise ValueError("invalid RLE: string ends inside a count")
            c = s[p] - 48
            if c < 0 or c > 63:
                raise ValueError(f"invalid RLE: character {s[p]!r} at {p}")
            x |= (c & 0x1F) << (5 * k)
            more = c & 0x20
            p += 1
            k += 1
            if not more and (c & 0x10):
                x |= -1 << (5 * k)
        if len(cnts) > 2:
            x += cnts[-2]
        cnts.append(x)
    arr = np.array(cnts, dtype=np.int64)
    if arr.size and arr.min() < 0:
        raise ValueError("invalid RLE: negative count")
    _check_sum(int(arr.sum()), h, w)
    return arr


def rle_from_string_numpy(s, h, w):
    """The same decode, vectorised: group chars by terminator, reduceat the 5-bit digits, sign-extend,
    then undo the delta rule with one cumsum per parity (cnts[i] = x[i] + cnts[i-2] for i >= 3)."""
    if isinstance(s, str):
        s = s.encode("ascii")
    if not s:
        raise ValueError("invalid RLE: empty string")
    c = np.frombuffer(s, dtype=np.uint8).astype(np.int64) - 48
    if c.min() < 0 or c.max() > 63:
        raise ValueError("invalid RLE: character outside ASCII 48..111")
    last = (c & 0x20) == 0
    if not last[-1]:
        raise ValueError("invalid RLE: string ends inside a count")
    ends = np.flatnonzero(last)
    starts = np.empty_like(ends)
    starts[0] = 0
    starts[1:] = ends[:-1] + 1
    group = np.repeat(np.arange(ends.size), ends - starts + 1)
    digit = np.arange(c.size) - starts[group]
    x = np.add.reduceat((c & 0x1F) << (5 * digit), starts)
    neg = (c[ends] & 0x10) != 0
    x[neg] |= np.left_shift(np.int64(-1), 5 * (ends[neg] - starts[neg] + 1))
    cnts = x
    cnts[1::2] = np.cumsum(x[1::2])  # odd: cnts[3] = x[3] + cnts[1], ...
    cnts[2::2] = np.cumsum(x[2::2])  # even from 2: cnts[4] = x[4] + cnts[2], ... (cnts[0] unchanged)
    if cnts.min() < 0:
        raise ValueError("invalid RLE: negative count")
    _check_sum(int(cnts.sum()), h, w)
    return cnts


def mask_to_counts(m):
    """Column-major runs, zeros first (only to make the data; not timed)."""
    f = m.ravel(order="F").astype(np.int8)
    change = np.flatnonzero(np.diff(f)) + 1
    bounds = np.concatenate(([0], change, [f.size]))
    cnts = np.diff(bounds)
    if f[0]:
        cnts = np.concatenate(([0], cnts))
    return cnts


def self_check():
    # ref: docs/reference/coco-rle.md, test vectors.
    vectors = [([2, 3, 1, 1], b"231N"), ([0, 6, 1], b"061"), ([3, 2, 1, 2, 4], b"32103"),
               ([5, 2, 2, 2, 5], b"52203"), ([6], b"6"), ([0, 6], b"06"),
               ([1000000, 5, 70000, 3, 17], b"Pb`n05`[T2NQekM")]
    for cnts, s in vectors:
        assert rle_to_string(cnts) == s, (cnts, rle_to_string(cnts), s)
        total = sum(cnts)
        for dec in (rle_from_string_python, rle_from_string_numpy):
            got = dec(s, 1, total).tolist()
            assert got == cnts, (dec.__name__, s, got, cnts)
            got = dec(s.decode("ascii"), total, 1).tolist()  # str accepted too
            assert got == cnts
    m = np.array([[0, 1, 1, 0], [0, 1, 1, 0], [0, 0, 0, 0]], dtype=np.uint8)  # 3x4 row of the table
    assert mask_to_counts(m).tolist() == [3, 2, 1, 2, 4]


# --- synthetic pairs ------------------------------------------------------------------------------

def random_shape(rng, area):
    aspect = float(np.exp(rng.uniform(np.log(0.4), np.log(2.5))))
    kind = "ellipse" if rng.uniform() < 0.55 else "rect"
    if kind == "ellipse":
        a = np.sqrt(area * aspect / np.pi)
        b = area / (np.pi * a)
    else:
        a = np.sqrt(area * aspect) / 2
        b = area / (4 * a)
    return {"kind": kind, "cx": rng.uniform(0.12, 0.88) * W, "cy": rng.uniform(0.12, 0.88) * H,
            "a": a, "b": b, "theta": rng.uniform(0, np.pi)}


def draw(m, s):
    r = np.hypot(s["a"], s["b"])
    x0, x1 = max(0, int(s["cx"] - r)), min(W, int(s["cx"] + r) + 2)
    y0, y1 = max(0, int(s["cy"] - r)), min(H, int(s["cy"] + r) + 2)
    if x0 >= x1 or y0 >= y1:
        return
    ys, xs = np.ogrid[y0:y1, x0:x1]
    dx, dy = xs + 0.5 - s["cx"], ys + 0.5 - s["cy"]
    c, sn = np.cos(s["theta"]), np.sin(s["theta"])
    u, v = dx * c + dy * sn, -dx * sn + dy * c
    if s["kind"] == "ellipse":
        inside = (u / s["a"]) ** 2 + (v / s["b"]) ** 2 <= 1
    else:
        inside = (np.abs(u) <= s["a"]) & (np.abs(v) <= s["b"])
    m[y0:y1, x0:x1] |= inside


def random_objects(rng):
    u = rng.uniform()
    k = 1 if u < 0.5 else 2 if u < 0.8 else 3
    return [random_shape(rng, float(np.exp(rng.uniform(np.log(0.01), np.log(0.30 / k)))) * PIXELS)
            for _ in range(k)]


def make_pair(rng):
    gt = random_objects(rng)
    pred = [dict(s) for s in gt]
    u = rng.uniform()

    def shift(frac):
        for s in pred:
            d = 2 * np.sqrt(s["a"] * s["b"]) * frac
            s["cx"] += rng.uniform(-d, d)
            s["cy"] += rng.uniform(-d, d)

    def scale():
        for s in pred:
            k = rng.uniform(1.02, 1.45) if rng.uniform() < 0.6 else rng.uniform(0.6, 0.98)
            s["a"] *= k
            s["b"] *= k

    if u < 0.05:
        pass
    elif u < 0.25:
        shift(rng.uniform(0.02, 0.8))
    elif u < 0.45:
        scale()
        shift(0.03)
    elif u < 0.70:
        scale()
        shift(rng.uniform(0.02, 0.3))
        for _ in range(int(rng.integers(1, 4))):
            b = random_shape(rng, float(np.exp(rng.uniform(np.log(0.001), np.log(0.02)))) * PIXELS)
            b["kind"] = "ellipse"
            pred.append(b)
    elif u < 0.80:
        if len(pred) > 1:
            pred.pop(int(rng.integers(0, len(pred))))
        shift(0.1)
    elif u < 0.95:
        pred = random_objects(rng)
    else:
        pred = []
    masks = []
    for shapes in (gt, pred):
        m = np.zeros((H, W), dtype=bool)
        for s in shapes:
            draw(m, s)
        masks.append(m)
    return masks


# --- the evaluator being measured -------------------------------------------------------------------

def counts_to_mask(cnts):
    vals = np.zeros(cnts.size, dtype=np.uint8)
    vals[1::2] = 1
    return np.repeat(vals, cnts).reshape((H, W), order="F")


def evaluate(pairs, decode):
    inter, union = [], []
    for gt_s, pr_s in pairs:
        g = counts_to_mask(decode(gt_s, H, W))
        p = counts_to_mask(decode(pr_s, H, W))
        inter.append(int(np.logical_and(g, p).sum()))
        union.append(int(np.logical_or(g, p).sum()))
    i, u = np.array(inter, dtype=np.float64), np.array(union, dtype=np.float64)
    iou = np.divide(i, u, out=np.zeros_like(i), where=u > 0)  # empty-both rule "zero"
    return float(iou.mean()), float(i.sum() / u.sum()) if u.sum() else 0.0


def measure(reps, fn, n):
    rates = []
    for _ in range(reps):
        t0 = time.perf_counter()
        out = fn()
        rates.append(n / (time.perf_counter() - t0))
    return max(rates), statistics.median(rates), out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=200, help="synthetic pairs (default 200)")
    ap.add_argument("--seed", type=int, default=1, help="generator seed (default 1)")
    ap.add_argument("--reps", type=int, default=3, help="timed repetitions, best and median (default 3)")
    ap.add_argument("--decoder", choices=["numpy", "python", "both"], default="both",
                    help="string decoder(s) to time (default both)")
    args = ap.parse_args()
    if args.pairs < 1 or args.reps < 1:
        ap.error("--pairs and --reps must be >= 1")

    self_check()
    rng = np.random.default_rng(args.seed)
    t0 = time.perf_counter()
    pairs, chars = [], 0
    for _ in range(args.pairs):
        g, p = make_pair(rng)
        pair = (rle_to_string(mask_to_counts(g)), rle_to_string(mask_to_counts(p)))
        chars += len(pair[0]) + len(pair[1])
        pairs.append(pair)
    print(f"numpy_baseline: {args.pairs} pairs of {W}x{H} masks, seed {args.seed}, {args.reps} reps, "
          f"numpy {np.__version__}, python {sys.version.split()[0]}")
    print(f"generated in {time.perf_counter() - t0:.1f} s: {chars / (2 * args.pairs):.0f} string bytes per mask")

    # The two decoders must agree before either is timed.
    for s in (x for pr in pairs[:20] for x in pr):
        assert np.array_equal(rle_from_string_python(s, H, W), rle_from_string_numpy(s, H, W))

    decoders = {"numpy": rle_from_string_numpy, "python": rle_from_string_python}
    names = ["numpy", "python"] if args.decoder == "both" else [args.decoder]
    best = {}
    for name in names:
        dec = decoders[name]
        b, med, (giou, ciou) = measure(args.reps, lambda: evaluate(pairs, dec), args.pairs)
        best[name] = b
        # Where the time goes: the string decode alone, for the same pairs.
        db, _, _ = measure(1, lambda: [dec(s, H, W) for pr in pairs for s in pr], args.pairs)
        print(f"  decode={name:6s} {b:9.1f} pairs/s best {med:9.1f} pairs/s median  "
              f"({1e3 / b:.2f} ms/pair, of which string decode {1e3 / db:.2f} ms)  gIoU {giou:.6f} cIoU {ciou:.6f}")
    headline = max(best.values())
    print(f"numpy evaluator (decode strings + np.repeat + Fortran reshape + logical_and/or sums): "
          f"{headline:.1f} pairs/s")
    print(f"pass it on: build/bin/bench_eval --numpy-pairs-per-s {headline:.1f}")


if __name__ == "__main__":
    main()
