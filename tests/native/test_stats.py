"""Integration tests of `affordance stats` on the bundled sample and on a dataset written here (two splits,
rewritten instructions carrying `original_instruction`, an empty instruction, non-ASCII words, CSV-hostile
words), plus --original. Every number is recomputed here with numpy from the documented rules
(docs/engine-prompts.md: ASCII lower-casing, words = runs of [a-z0-9'_-] or non-ASCII, '_- cut at both
ends; numpy's default percentile), never taken from our own output. The SVGs must parse as XML and hold
one violin and one box per series.

usage: test_stats.py BUILD_BIN_DIR SOURCE_DIR   (Debian's /usr/bin/python3 + python3-numpy)"""
import collections
import csv
import json
import os
import re
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

import numpy as np

from testlib import case, finish

AFF = os.path.join(sys.argv[1], "affordance")
SRC = sys.argv[2]
SAMPLE = os.path.join(SRC, "assets", "sample")
SVG = "{http://www.w3.org/2000/svg}"
TMP = tempfile.mkdtemp(prefix="aff_stats_")


def run(*args, check=0):
    p = subprocess.run([AFF, *args], capture_output=True, text=True)
    assert p.returncode == check, f"exit {p.returncode} (wanted {check}) for {args}\nstdout: {p.stdout}\nstderr: {p.stderr}"
    return p


def words(text):
    low = "".join(chr(ord(c) + 32) if "A" <= c <= "Z" else c for c in text)
    out = []
    for w in re.findall(r"[a-z0-9'_\-\u0080-\U0010ffff]+", low):
        w = w.strip("'_-")
        if w:
            out.append(w)
    return out


def expected_series(samples, key="instruction", name=lambda split: split, source="instruction"):
    groups = collections.OrderedDict()
    for s in samples:
        if key not in s:
            continue
        split = s.get("split") or "unsplit"
        groups.setdefault(split, []).append(len(words(s[key])))
    out = []
    for split in sorted(groups):
        lens = [n for n in groups[split] if n > 0]
        missing = sum(1 for n in groups[split] if n == 0)
        a = np.array(lens, dtype=float)
        out.append({
            "name": name(split), "source": source, "split": split, "count": len(lens), "missing": missing,
            "mean": a.mean(), "std": a.std(), "min": a.min(), "max": a.max(),
            "q1": np.percentile(a, 25), "median": np.median(a), "q3": np.percentile(a, 75)})
    return out


def expected_top(texts, stop, k):
    c = collections.Counter(w for t in texts for w in words(t) if w not in stop)
    ranked = sorted(c.items(), key=lambda kv: (-kv[1], kv[0]))
    return ranked[:k], sum(c.values())


def check_series(got, want):
    assert len(got) == len(want), f"{len(got)} series, expected {len(want)}: {[g['name'] for g in got]}"
    for g, w in zip(got, want):
        for k in ("name", "source", "split", "count", "missing"):
            assert g[k] == w[k], f"series {w['name']}: {k} {g[k]!r} != {w[k]!r}"
        for k in ("mean", "std", "min", "max", "q1", "median", "q3"):
            assert abs(g["length"][k] - w[k]) < 1e-9, f"series {w['name']}: {k} {g['length'][k]} != {w[k]}"


def check_svgs(out, series_names):
    root = ET.parse(os.path.join(out, "lengths.svg")).getroot()
    assert root.tag == SVG + "svg"
    groups = [g for g in root.iter(SVG + "g") if g.get("class") == "series"]
    assert [g.get("data-name") for g in groups] == series_names, [g.get("data-name") for g in groups]
    for g in groups:
        assert len([p for p in g.iter(SVG + "path") if p.get("class") == "violin"]) == 1
        assert len([r for r in g.iter(SVG + "rect") if r.get("class") == "box"]) == 1
    wroot = ET.parse(os.path.join(out, "words.svg")).getroot()
    assert wroot.tag == SVG + "svg"
    return wroot


def read(path):
    return [json.loads(l) for l in open(path) if l.strip()]


@case
def sample_dataset():
    out = os.path.join(TMP, "sample_out")
    run("stats", "--data", SAMPLE, "--out", out, "--top", "12")
    st = json.load(open(os.path.join(out, "stats.json")))
    assert st["format"] == "affordance-stats" and st["version"] == 1
    samples = read(os.path.join(SAMPLE, "samples.jsonl"))
    assert st["samples"] == len(samples) == 15
    want = expected_series(samples)
    check_series(st["series"], want)
    stop = set(st["stopword_list"])
    assert st["stopwords"] == "english@1" and "the" in stop and "hold" not in stop
    top, total = expected_top([s["instruction"] for s in samples], stop, 12)
    tw = st["top_words"]
    assert [t["source"] for t in tw] == ["instruction"]
    assert tw[0]["total"] == total, (tw[0]["total"], total)
    assert [(w["word"], w["count"]) for w in tw[0]["words"]] == top, (tw[0]["words"], top)
    rows = list(csv.DictReader(open(os.path.join(out, "words.csv"))))
    assert [(r["word"], int(r["count"])) for r in rows] == top
    assert all(abs(float(r["share"]) - int(r["count"]) / total) < 1e-6 for r in rows)
    assert [int(r["rank"]) for r in rows] == list(range(1, len(top) + 1))
    wroot = check_svgs(out, ["test"])
    bars = [r for r in wroot.iter(SVG + "rect") if r.get("class") == "bar"]
    assert len(bars) == len(top)


@case
def generated_dataset_with_originals():
    d = os.path.join(TMP, "gen")
    os.makedirs(d, exist_ok=True)
    rows = [
        ("a1", "train", "Grab the Mug's handle, please!", "Hold the mug by the handle."),
        ("a2", "train", "I'm thirsty; which part lets me lift this cup without spilling?", "Grasp the cup."),
        ("a3", "train", "Where should I hold it?", None),
        ("a4", "train", "Where can my hand go so the hot pan doesn't burn me, while I carry it to the table?",
         "Hold the pan handle"),
        ("b1", "test", "Where does the café-au-lait come out when I tip this kettle?", "Pour with the spout."),
        ("b2", "test", "   ", "Cut with the blade."),
        ("b3", "test", "Which part, \"exactly\", slices the bread -- the sharp edge?", "The blade, cut_with it"),
        ("c1", "", "Sit on this.", None),
    ]
    with open(os.path.join(d, "samples.jsonl"), "w") as f:
        for rid, split, ins, orig in rows:
            s = {"id": rid, "image": "images/x.png", "width": 8, "height": 6, "instruction": ins, "split": split}
            if orig is not None:
                s["original_instruction"] = orig
            f.write(json.dumps(s, ensure_ascii=False) + "\n")
    d2 = os.path.join(TMP, "gen_orig")
    os.makedirs(d2, exist_ok=True)
    with open(os.path.join(d2, "samples.jsonl"), "w") as f:
        for i, (split, ins) in enumerate([("train", "hold the handle"), ("train", "grasp the rim of the cup"),
                                          ("test", "pour")]):
            f.write(json.dumps({"id": f"o{i}", "image": "i.png", "width": 4, "height": 4, "instruction": ins,
                                "split": split}) + "\n")
    out = os.path.join(TMP, "gen_out")
    run("stats", "--data", d, "--out", out, "--original", d2, "--top", "50")
    st = json.load(open(os.path.join(out, "stats.json")))
    samples = read(os.path.join(d, "samples.jsonl"))
    osamples = read(os.path.join(d2, "samples.jsonl"))
    want = (expected_series(samples)
            + expected_series(samples, "original_instruction", lambda s: s + " (original)", "original_instruction")
            + expected_series(osamples, "instruction", lambda s: "original: " + s, "original_dataset"))
    check_series(st["series"], want)
    assert st["samples_with_original_instruction"] == 6
    assert [s["name"] for s in st["series"]][:3] == ["test", "train", "unsplit"]
    assert st["series"][0]["missing"] == 1  # b2's blank instruction
    stop = set(st["stopword_list"])
    for src, texts in (("instruction", [s["instruction"] for s in samples]),
                       ("original_instruction", [s["original_instruction"] for s in samples if "original_instruction" in s]),
                       ("original_dataset", [s["instruction"] for s in osamples])):
        top, total = expected_top(texts, stop, 50)
        got = [t for t in st["top_words"] if t["source"] == src]
        assert len(got) == 1, src
        assert [(w["word"], w["count"]) for w in got[0]["words"]] == top, (src, got[0]["words"], top)
        assert got[0]["total"] == total
    # Non-ASCII words stay whole; apostrophes inside words are kept, '_- at the edges are cut.
    allw = {w["word"] for t in st["top_words"] for w in t["words"]}
    assert "café-au-lait" in allw and "mug's" in allw and "cut_with" in allw and "--" not in allw
    # CSV: quoted fields parse back; one row per top word of each source.
    rows_csv = list(csv.DictReader(open(os.path.join(out, "words.csv"), encoding="utf-8")))
    assert len(rows_csv) == sum(len(t["words"]) for t in st["top_words"])
    names = [s["name"] for s in want]
    wroot = check_svgs(out, names)
    panels = [g for g in wroot.iter(SVG + "g") if g.get("class") == "words"]
    assert [p.get("data-source") for p in panels] == ["instruction", "original_instruction", "original_dataset"]

    # --keep-stopwords: the tables count every word.
    out2 = os.path.join(TMP, "gen_out_keep")
    run("stats", "--data", d, "--out", out2, "--keep-stopwords", "--top", "5")
    st2 = json.load(open(os.path.join(out2, "stats.json")))
    assert st2["stopwords"] == "kept" and st2["stopword_list"] == []
    top, total = expected_top([s["instruction"] for s in samples], set(), 5)
    got = st2["top_words"][0]
    assert [(w["word"], w["count"]) for w in got["words"]] == top and got["total"] == total, (got, top)


@case
def bad_input():
    p = run("stats", "--data", os.path.join(TMP, "nope"), "--out", os.path.join(TMP, "x"), check=1)
    assert "nope" in p.stderr, p.stderr
    p = run("stats", "--data", SAMPLE, "--out", os.path.join(TMP, "y"), "--top", "0", check=2)
    assert "--top" in p.stderr
    p = run("stats", "--data", SAMPLE, "--out", os.path.join(TMP, "z"), "--original", os.path.join(TMP, "gone"),
            check=1)
    assert "--original" in p.stderr


finish()
