"""An independent, slow, obviously-correct reference for the CLI tests, written from the specs in
docs/reference (coco-rle.md, affordance-r1.md section 7): COCO RLE in numpy, the segmentation
metrics with numpy's own thresholds, and the AGD20K heat-map formulas. Never imports our code."""
import math

import numpy as np


def rle_encode(mask):
    """Row-major HxW array -> counts (column-major runs, zeros first)."""
    flat = (np.asarray(mask) != 0).astype(np.uint8).flatten(order="F")
    counts, cur, run = [], 0, 0
    for v in flat:
        if v != cur:
            counts.append(run)
            run, cur = 0, v
        run += 1
    counts.append(run)
    return counts


def counts_to_string(counts):
    out = []
    for i, x in enumerate(counts):
        if i > 2:
            x -= counts[i - 2]
        more = True
        while more:
            c = x & 0x1F
            x >>= 5
            more = (x != -1) if (c & 0x10) else (x != 0)
            if more:
                c |= 0x20
            out.append(chr(c + 48))
    return "".join(out)


def string_to_counts(s):
    counts, p = [], 0
    while p < len(s):
        x, k, more = 0, 0, True
        while more:
            c = ord(s[p]) - 48
            x |= (c & 0x1F) << (5 * k)
            more = bool(c & 0x20)
            p += 1
            k += 1
            if not more and (c & 0x10):
                x |= -1 << (5 * k)
        if len(counts) > 2:
            x += counts[-2]
        counts.append(x)
    return counts


def rle_decode(counts, h, w):
    vals = np.zeros(h * w, np.uint8)
    pos, v = 0, 0
    for c in counts:
        vals[pos:pos + c] = v
        pos += c
        v ^= 1
    return vals.reshape((h, w), order="F")


def rle_obj(mask):
    h, w = mask.shape
    return {"size": [h, w], "counts": counts_to_string(rle_encode(mask))}


def obj_to_mask(obj):
    h, w = obj["size"]
    c = obj["counts"]
    counts = string_to_counts(c) if isinstance(c, str) else list(c)
    return rle_decode(counts, h, w)


def metrics(pairs, rule="zero"):
    """pairs: list of (I, U). Returns gIoU, cIoU, P50, P50_95 as evaluation scripts compute them."""
    ious, si, su = [], 0, 0
    for i, u in pairs:
        if u == 0:
            if rule == "drop":
                continue
            ious.append(1.0 if rule == "one" else 0.0)
        else:
            ious.append(i / u)
        si += i
        su += u
    ious = np.array(ious)
    th = np.arange(0.5, 0.96, 0.05)
    return {
        "count": len(ious),
        "gIoU": float(np.mean(ious)),
        "cIoU": si / su if su else 0.0,
        "P50": float(np.mean(ious > 0.5)),
        "P50_95": float(np.mean([np.mean(ious > t) for t in th])),
    }


def heat_r1(pred, gt):
    """pred: binary mask, gt: 0..255 map; Affordance-R1 zero_shot.py formulas."""
    e = 1e-12
    p = pred.astype(np.float64)
    g = gt.astype(np.float64)
    m1, m2 = p / (p.sum() + e), g / (g.sum() + e)
    kld = np.sum(m2 * np.log(m2 / (m1 + e) + e))
    sim = np.sum(np.minimum(m1, m2))
    pp, gg = p / 255.0, g / 255.0
    smap = (pp - pp.mean()) / (pp.std() + 1e-12)
    fix = ((gg - gg.min()) / (gg.max() - gg.min() + 1e-12)) > 0.1
    nss = np.sum(smap * fix) / np.sum(fix + 1e-12)
    return float(kld), float(sim), float(nss)


def _trunc(v):
    """C's (int) cast of a double: truncation toward zero."""
    return int(v)


def poly_counts(xy, h, w):
    """One COCO polygon [x0, y0, x1, y1, ...] -> uncompressed counts, as pycocotools rasterises it
    (cocoapi common/maskApi.c, rleFrPoly, as pycocotools 2.0 ships it): every vertex is put on a 5x finer
    grid with (int)(5 v + 0.5); each edge is sampled one fine step at a time along its longer axis, from
    the edge's lower end (the samples are listed from its start), the other coordinate rounded the same
    way; wherever two consecutive samples change the fine x, the pixel column whose centre lies between
    them (if it is a column of the image) gets a boundary at row ceil(clamp((min v + 0.5) / 5 - 0.5, 0, h));
    the boundaries x * h + row (plus h * w) are sorted and differenced into runs, and a zero run merges
    the two runs around it. Vertices may lie anywhere: what falls outside the image is clipped by the
    column test and the row clamp. Plain Python integers and floats (IEEE doubles, no fused multiply-add)."""
    k = len(xy) // 2
    fx = [_trunc(5.0 * xy[2 * j] + 0.5) for j in range(k)]
    fy = [_trunc(5.0 * xy[2 * j + 1] + 0.5) for j in range(k)]
    fx.append(fx[0])
    fy.append(fy[0])
    us, vs = [], []
    for j in range(k):
        xs, ys, xe, ye = fx[j], fy[j], fx[j + 1], fy[j + 1]
        dx, dy = abs(xe - xs), abs(ys - ye)
        if dx == 0 and dy == 0:
            # A repeated vertex: maskApi.c divides 0 by 0 for the row; that row is never looked at,
            # since the fine x is the same on both sides of this sample.
            us.append(xs)
            vs.append(ys)
            continue
        flip = (dx >= dy and xs > xe) or (dx < dy and ys > ye)
        if flip:
            xs, xe, ys, ye = xe, xs, ye, ys
        if dx >= dy:
            s = (ye - ys) / dx
            for d in range(dx + 1):
                t = dx - d if flip else d
                us.append(t + xs)
                vs.append(_trunc(ys + s * t + 0.5))
        else:
            s = (xe - xs) / dy
            for d in range(dy + 1):
                t = dy - d if flip else d
                vs.append(t + ys)
                us.append(_trunc(xs + s * t + 0.5))
    bounds = []
    for j in range(1, len(us)):
        if us[j] == us[j - 1]:
            continue
        xd = float(us[j] if us[j] < us[j - 1] else us[j] - 1)
        xd = (xd + 0.5) / 5.0 - 0.5
        if math.floor(xd) != xd or xd < 0 or xd > w - 1:
            continue
        yd = float(vs[j] if vs[j] < vs[j - 1] else vs[j - 1])
        yd = (yd + 0.5) / 5.0 - 0.5
        yd = min(max(yd, 0.0), float(h))
        bounds.append(int(xd) * h + math.ceil(yd))
    bounds.append(h * w)
    bounds.sort()
    diffs, prev = [], 0
    for b in bounds:
        diffs.append(b - prev)
        prev = b
    counts, j = [diffs[0]], 1
    while j < len(diffs):
        if diffs[j] > 0:
            counts.append(diffs[j])
            j += 1
        else:
            j += 1
            if j < len(diffs):
                counts[-1] += diffs[j]
                j += 1
    return counts


def polys_mask(polys, h, w):
    """A COCO object of several polygons -> HxW bool mask: the union of their masks (pycocotools
    frPyObjects + merge)."""
    m = np.zeros((h, w), bool)
    for p in polys:
        m |= rle_decode(poly_counts(p, h, w), h, w).astype(bool)
    return m
