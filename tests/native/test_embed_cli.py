"""Integration test of `affordance embed` on the tiny SAM / SAM 2 encoders of tools/gen_test_models.py.

The cache files are read here with an independent reader of docs/formats.md "Embedding cache, version 1"
(struct + a pure-Python XXH64 written from its specification and checked on the spec's published
vectors), and the SAM 2 embedding is recomputed with numpy from the encoder's definition: pixels / 255,
ImageNet mean / std, average pooling by 16, feature k = pooled channel k % 3 times (1 + k / 256).

usage: test_embed_cli.py AFFORDANCE_BINARY MODELS_DIR SCRATCH_DIR   (Debian's /usr/bin/python3 + numpy)
"""
import json
import os
import shutil
import struct
import subprocess
import sys
import zlib

import numpy as np

M64 = (1 << 64) - 1
P1, P2, P3, P4, P5 = (0x9E3779B185EBCA87, 0xC2B2AE3D27D4EB4F, 0x165667B19E3779F9, 0x85EBCA77C2B2AE63,
                      0x27D4EB2F165667C5)
SECOND_SEED = 0x9E3779B97F4A7C15

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("  FAILED: " + what)


# ---- XXH64 (ref: the xxHash specification, doc/xxhash_spec.md) -------------------------------------

def _rotl(x, r):
    return ((x << r) | (x >> (64 - r))) & M64


def _round(acc, lane):
    acc = (acc + lane * P2) & M64
    return (_rotl(acc, 31) * P1) & M64


def xxh64(data, seed=0):
    n = len(data)
    p = 0
    if n >= 32:
        v = [(seed + P1 + P2) & M64, (seed + P2) & M64, seed, (seed - P1) & M64]
        stripes = n // 32
        lanes = struct.unpack_from("<%dQ" % (stripes * 4), data, 0)
        v1, v2, v3, v4 = v
        for i in range(0, stripes * 4, 4):
            v1 = _round(v1, lanes[i])
            v2 = _round(v2, lanes[i + 1])
            v3 = _round(v3, lanes[i + 2])
            v4 = _round(v4, lanes[i + 3])
        p = stripes * 32
        acc = (_rotl(v1, 1) + _rotl(v2, 7) + _rotl(v3, 12) + _rotl(v4, 18)) & M64
        for x in (v1, v2, v3, v4):
            acc ^= _round(0, x)
            acc = (acc * P1 + P4) & M64
    else:
        acc = (seed + P5) & M64
    acc = (acc + n) & M64
    while n - p >= 8:
        (lane,) = struct.unpack_from("<Q", data, p)
        acc ^= _round(0, lane)
        acc = (_rotl(acc, 27) * P1 + P4) & M64
        p += 8
    if n - p >= 4:
        (lane,) = struct.unpack_from("<I", data, p)
        acc ^= (lane * P1) & M64
        acc = (_rotl(acc, 23) * P2 + P3) & M64
        p += 4
    while p < n:
        acc ^= (data[p] * P5) & M64
        acc = (_rotl(acc, 11) * P1) & M64
        p += 1
    acc ^= acc >> 33
    acc = (acc * P2) & M64
    acc ^= acc >> 29
    acc = (acc * P3) & M64
    acc ^= acc >> 32
    return acc


def hash128(data):
    return "%016x%016x" % (xxh64(data, 0), xxh64(data, SECOND_SEED))


def image_hash(pixels):
    h, w, _ = pixels.shape
    return hash128(b"aff-rgb8" + struct.pack("<II", w, h) + pixels.tobytes())


# ---- files ----------------------------------------------------------------------------------------

def write_png(path, pixels):
    h, w, _ = pixels.shape
    raw = b"".join(b"\x00" + pixels[y].tobytes() for y in range(h))

    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) +
                chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))


def pattern(w, h, seed):
    y, x = np.mgrid[0:h, 0:w]
    img = np.stack([(x * 3 + seed) % 256, (y * 2 + 5 * seed) % 256, ((x + y) // 3 + seed) % 256], axis=-1)
    return img.astype(np.uint8)


def read_emb(path):
    """docs/formats.md: magic, u32 version, u32 contract, u32 width, u32 height, str model hash,
    str image hash, u32 count, per tensor (str name, u32 rank, i64 dims), u64 payload XXH64, payload."""
    b = open(path, "rb").read()
    assert b[:8] == b"AFFEMB\x00\n", b[:8]
    pos = 8
    version, contract, w, h = struct.unpack_from("<IIII", b, pos)
    pos += 16

    def string():
        nonlocal pos
        (n,) = struct.unpack_from("<I", b, pos)
        s = b[pos + 4:pos + 4 + n].decode()
        pos += 4 + n
        return s

    model_hash, img_hash = string(), string()
    (count,) = struct.unpack_from("<I", b, pos)
    pos += 4
    tensors = []
    for _ in range(count):
        name = string()
        (rank,) = struct.unpack_from("<I", b, pos)
        dims = struct.unpack_from("<%dq" % rank, b, pos + 4)
        pos += 4 + 8 * rank
        tensors.append((name, list(dims)))
    (payload_hash,) = struct.unpack_from("<Q", b, pos)
    pos += 8
    payload = b[pos:]
    out = {"version": version, "contract": contract, "size": (w, h), "model_hash": model_hash,
           "image_hash": img_hash, "tensors": [], "payload_ok": xxh64(payload) == payload_hash}
    at = 0
    for name, dims in tensors:
        n = int(np.prod(dims))
        out["tensors"].append((name, dims, np.frombuffer(payload, dtype="<f4", count=n, offset=at).reshape(dims)))
        at += 4 * n
    out["size_ok"] = at == len(payload)
    return out


def run(binary, *args):
    p = subprocess.run([binary, "embed", *args], capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


def main():
    binary, models, scratch = sys.argv[1], sys.argv[2], sys.argv[3]
    enc2 = os.path.join(models, "sam2_encoder.onnx")
    enc1 = os.path.join(models, "sam1_encoder.onnx")

    # The spec's published XXH64 values (seed 0): this reader's hash is right before it judges files.
    check(xxh64(b"") == 0xEF46DB3751D8E999, "xxh64('')")
    check(xxh64(b"a") == 0xD24EC4F1A98C6E5B, "xxh64('a')")
    check(xxh64(b"abc") == 0x44BC2CF5AD770999, "xxh64('abc')")

    shutil.rmtree(scratch, ignore_errors=True)
    data = os.path.join(scratch, "data")
    os.makedirs(os.path.join(data, "images"))
    a = pattern(1024, 1024, 1)
    b = pattern(300, 200, 2)
    big = pattern(1500, 1400, 3)
    write_png(os.path.join(data, "images", "a.png"), a)
    write_png(os.path.join(data, "images", "b.png"), b)
    write_png(os.path.join(data, "images", "big.png"), big)
    with open(os.path.join(data, "images", "bad.png"), "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n this is not really a PNG")
    samples = [("s1", "images/a.png", 1024, 1024), ("s2", "images/b.png", 300, 200),
               ("s3", "images/bad.png", 64, 64), ("s4", "images/a.png", 1024, 1024),
               ("s5", "images/big.png", 1500, 1400), ("s6", "images/missing.png", 10, 10)]
    with open(os.path.join(data, "samples.jsonl"), "w") as f:
        for sid, img, w, h in samples:
            f.write(json.dumps({"id": sid, "image": img, "width": w, "height": h}) + "\n")
    cache = os.path.join(scratch, "cache")
    common = ["--data", data, "--out", cache, "--max-pixels", "2000000", "--threads", "1"]

    # 1. First run: two images embedded, three reported by path and skipped (exit 1 at the end).
    rc, out, err = run(binary, "--encoder", enc2, *common)
    print(out + err)
    check(rc == 1, "first run exits 1 (some images skipped): %d" % rc)
    check("5 images: 2 computed" in out and "0 already cached, 3 skipped" in out, "first run summary: " + out)
    for name in ("bad.png", "big.png", "missing.png"):
        check(any(("skipped:" in line and name in line) for line in err.splitlines()), name + " reported by path")
    check("limit of 2000000" in err, "the too-large image says why")
    check("embed: 5/5 images" in err and "img/s" in err and "ETA" in err, "progress line n/N, rate, ETA")

    model_dir = os.path.join(cache, hash128(open(enc2, "rb").read()))
    check(os.path.isdir(model_dir), "cache folder named by the encoder's hash: " + model_dir)
    fa = os.path.join(model_dir, image_hash(a) + ".emb")
    fb = os.path.join(model_dir, image_hash(b) + ".emb")
    check(os.path.isfile(fa) and os.path.isfile(fb), "files named by the image hash")
    check(sorted(os.listdir(model_dir)) == sorted([os.path.basename(fa), os.path.basename(fb)]),
          "exactly the two embeddings, no temporaries: %s" % os.listdir(model_dir))
    if os.path.isfile(fa):
        e = read_emb(fa)
        check(e["version"] == 1 and e["contract"] == 2 and e["size"] == (1024, 1024), "a.emb header")
        check(e["model_hash"] == os.path.basename(model_dir) and e["image_hash"] == image_hash(a), "a.emb keys")
        check(e["payload_ok"] and e["size_ok"], "a.emb payload hash and size")
        names = [(n, d) for n, d, _ in e["tensors"]]
        check(names == [("high_res_feats_0", [1, 32, 256, 256]), ("high_res_feats_1", [1, 64, 128, 128]),
                        ("image_embed", [1, 256, 64, 64])], "a.emb tensors: %s" % names)
        # numpy: the SAM 2 preprocessing of a 1024 x 1024 image (no resize), then the encoder's pooling.
        x = a.astype(np.float64) / 255.0
        x = (x - np.array([0.485, 0.456, 0.406])) / np.array([0.229, 0.224, 0.225])
        x = x.transpose(2, 0, 1)
        for (name, dims, got), pool in zip(e["tensors"], (4, 8, 16)):
            k = dims[1]
            pooled = x.reshape(3, 1024 // pool, pool, 1024 // pool, pool).mean(axis=(2, 4))
            want = np.stack([pooled[c % 3] * (1 + c / k) for c in range(k)])[None]
            err_max = float(np.abs(got - want).max())
            check(err_max < 1e-4, "%s matches numpy (max error %g)" % (name, err_max))
    mtimes = {f: os.stat(f).st_mtime_ns for f in (fa, fb) if os.path.isfile(f)}

    # 2. Rerun: nothing recomputed, nothing rewritten.
    rc, out, err = run(binary, "--encoder", enc2, *common)
    check("0 computed" in out and "2 already cached" in out, "rerun skips what is done: " + out)
    check(all(os.stat(f).st_mtime_ns == t for f, t in mtimes.items()), "rerun rewrites nothing")

    # 3. A flipped payload byte and a truncated file are detected and recomputed.
    before = read_emb(fa)["tensors"][2][2].copy()
    raw = bytearray(open(fa, "rb").read())
    raw[-1000] ^= 0x20
    open(fa, "wb").write(bytes(raw))
    raw = open(fb, "rb").read()
    open(fb, "wb").write(raw[:len(raw) // 2])
    rc, out, err = run(binary, "--encoder", enc2, *common)
    check("2 computed (2 of them replaced a corrupt or mismatched file)" in out, "corrupt files recomputed: " + out)
    check(err.count("recomputing") == 2 and "checksum mismatch" in err, "corruption reported: " + err)
    ea, eb = read_emb(fa), read_emb(fb)
    check(ea["payload_ok"] and eb["payload_ok"] and eb["size_ok"], "recomputed files are whole")
    check(np.array_equal(ea["tensors"][2][2], before), "recomputed embedding equals the first one")

    # 4. The SAM encoder (contract read from its input name) into the same cache: its own folder; the
    #    image goes in resized to long side 1024 (300 x 200 -> 1024 x 683: int(200 * 1024/300 + 0.5)).
    rc, out, err = run(binary, "--encoder", enc1, *common)
    check("2 computed" in out, "sam1 run: " + out)
    d1 = os.path.join(cache, hash128(open(enc1, "rb").read()))
    e1 = read_emb(os.path.join(d1, image_hash(b) + ".emb"))
    check(e1["contract"] == 1 and e1["size"] == (300, 200), "sam1 header")
    name, dims, t = e1["tensors"][0]
    check(name == "image_embeddings" and dims == [1, 256, 64, 64], "sam1 tensor %s %s" % (name, dims))
    check(abs(t[0, 254, 0, 0] - 683 / 1024) < 1e-6 and abs(t[0, 255, 0, 0] - 1.0) < 1e-6,
          "the SAM encoder got a 683 x 1024 image: %g %g" % (t[0, 254, 0, 0], t[0, 255, 0, 0]))
    # Channel k < 254: the resized image's mean of channel k % 3, x (1 + k/256) / 255; bilinear
    # upsampling keeps a smooth image's mean to well within 1 %.
    for k in (0, 1, 2, 100):
        want = b[..., k % 3].mean() * (1 + k / 256) / 255
        check(abs(t[0, k, 3, 5] - want) < 0.01 * want, "sam1 channel %d: %g vs %g" % (k, t[0, k, 3, 5], want))

    # 5. Only good images: exit 0. Wrong contract for the encoder and a missing dataset: exit 1, said why.
    good = os.path.join(scratch, "good")
    os.makedirs(os.path.join(good, "images"))
    shutil.copy(os.path.join(data, "images", "b.png"), os.path.join(good, "images", "b.png"))
    with open(os.path.join(good, "samples.jsonl"), "w") as f:
        f.write(json.dumps({"id": "x", "image": "images/b.png", "width": 300, "height": 200}) + "\n")
    rc, out, err = run(binary, "--data", good, "--encoder", enc2, "--out", cache)
    check(rc == 0 and "1 already cached" in out, "all cached, exit 0: %d %s %s" % (rc, out, err))
    rc, out, err = run(binary, "--data", good, "--encoder", enc2, "--contract", "sam", "--out", cache)
    check(rc == 1 and "input_image" in err and "sam2_encoder.onnx" in err, "wrong contract: %d %s" % (rc, err))
    rc, out, err = run(binary, "--data", os.path.join(scratch, "nope"), "--encoder", enc2, "--out", cache)
    check(rc == 1 and "error" in err, "missing dataset: %d %s" % (rc, err))
    rc, out, err = run(binary, "--data", good, "--encoder", enc2, "--contract", "sam3", "--out", cache)
    check(rc == 2 and "sam3" in err, "unknown contract: %d %s" % (rc, err))

    print("%d failed" % len(failures))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
