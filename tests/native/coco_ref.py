"""An independent, slow, obviously-correct reference for the CLI tests, written from the specs in
docs/reference (coco-rle.md, affordance-r1.md section 7): COCO RLE in numpy, the segmentation
metrics with numpy's own thresholds, and the AGD20K heat-map formulas. Never imports our code."""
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
