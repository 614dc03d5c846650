"""Tests of tools/hf_to_dataset.py (ReasonAff / Hugging Face `datasets` -> dataset format v1) without the
`datasets` package: its conversion core on a tiny list of fake rows, and main() with a stand-in
`datasets` module. Expected values: the RLE test vectors of coco-rle.md, coco_ref.py's independent
encoder/decoder, and the 840 -> original rule int(x * W / 840 + 0.5) worked by hand. When the CLI's
folder is given, `affordance validate` and `affordance derive` run on the converted folder.

usage: test_hf_converter.py TOOLS_DIR [BUILD_BIN_DIR]"""
import importlib.util
import json
import os
import subprocess
import sys
import tempfile
import types

import numpy as np

import coco_ref as ref

spec = importlib.util.spec_from_file_location("hf_to_dataset", os.path.join(sys.argv[1], "hf_to_dataset.py"))
hf = importlib.util.module_from_spec(spec)
spec.loader.exec_module(hf)
AFF = os.path.join(sys.argv[2], "affordance") if len(sys.argv) > 2 else None
from testlib import case, results  # noqa: E402
tmp = tempfile.mkdtemp(prefix="aff-hf-test-")




def rows_to_mask(rows):
    return np.array([[c == "1" for c in r] for r in rows.split("/")])


@case
def rle_matches_spec_vectors():
    for rows, counts, string in [("0/0/1/1/1/0/1", [2, 3, 1, 1], "231N"), ("1/1/1/1/1/1/0", [0, 6, 1], "061"),
                                 ("0110/0110/0000", [3, 2, 1, 2, 4], "32103"),
                                 ("0000/0110/0110/0000", [5, 2, 2, 2, 5], "52203"), ("000/000", [6], "6"),
                                 ("111/111", [0, 6], "06")]:
        m = rows_to_mask(rows)
        assert hf.rle_counts(m) == counts, (rows, hf.rle_counts(m))
        assert hf.rle_string(counts) == string, (rows, hf.rle_string(counts))
    assert hf.rle_string([1000000, 5, 70000, 3, 17]) == "Pb`n05`[T2NQekM"
    rng = np.random.default_rng(1)
    for _ in range(50):
        h, w = int(rng.integers(1, 30)), int(rng.integers(1, 30))
        m = rng.random((h, w)) < rng.random()
        assert hf.rle_counts(m) == ref.rle_encode(m)
        assert hf.rle_object(m) == ref.rle_obj(m)


def train_row(img, solution, aff="hold", part="handle"):
    return {"problem": "Where would you hold this to pour?", "image": img, "solution": solution, "aff_name": aff,
            "part_name": part}


@case
def train_rows_map_840_to_original():
    out = os.path.join(tmp, "train")
    small = np.zeros((210, 420, 3), np.uint8)  # W 420, H 210: factors 0.5 and 0.25
    full = np.zeros((840, 840, 3), np.uint8)
    sol = json.dumps([{"bbox_2d": [100, 200, 500, 700], "point_2d": [300, 420]},
                      {"bbox_2d": [0, 0, 839, 839], "point_2d": [839, 1]}])
    rows = [train_row(small, sol),
            train_row({"bytes": hf.png_encode(full), "path": None}, [{"bbox_2d": [10, 20, 30, 40], "point_2d": [15, 25]}]),
            train_row(small, "not json"),
            train_row(small, json.dumps([{"point_2d": [1, 2]}]))]
    samples, problems = hf.convert_rows(rows, "train", out)
    assert [s["id"] for s in samples] == ["train_000000", "train_000001"], samples
    s = samples[0]
    assert (s["width"], s["height"], s["affordance"], s["part"], s["split"]) == (420, 210, "hold", "handle", "train")
    # x: int(100 * 420/840 + .5) = 50, int(500 * .5 + .5) = 250; y: int(200 * .25 + .5) = 50, int(700 * .25 + .5) = 175
    # (175.5 truncates); the second box maps to [0, 0, int(419.5 + .5) = 420 -> clipped 419, int(209.75 + .5) = 210 -> 209].
    assert s["gt"]["boxes"] == [[50, 50, 250, 175], [0, 0, 419, 209]], s["gt"]["boxes"]
    assert s["gt"]["points"] == [[150, 105], [419, 0]], s["gt"]["points"]  # 105.5 -> 105; 839 -> 420 -> 419; 0.75 -> 0
    assert s["gt_model840"] == {"boxes": [[100, 200, 500, 700], [0, 0, 839, 839]], "points": [[300, 420], [839, 1]]}
    assert s["gt"]["masks"] == [] and s["instruction"] == "Where would you hold this to pour?"
    t = samples[1]  # 840 x 840: identity
    assert t["gt"]["boxes"] == [[10, 20, 30, 40]] and t["gt"]["points"] == [[15, 25]], t
    assert open(os.path.join(out, t["image"]), "rb").read() == hf.png_encode(full)  # bytes kept as stored
    assert len(problems) == 2 and "train row 2" in problems[0] and "train row 3" in problems[1], problems
    assert "bbox_2d" in problems[1]
    with open(os.path.join(out, s["image"]), "rb") as f:
        assert hf.encoded_size(f.read()) == (420, 210, ".png")


@case
def test_rows_mask_to_rle():
    out = os.path.join(tmp, "test")
    rng = np.random.default_rng(2)
    m1 = rng.random((20, 30)) < 0.3
    m2 = np.zeros((12, 16), np.uint8)
    m2[3:7, 4:12] = 255
    rows = [{"id": 17, "image": np.zeros((20, 30, 3), np.uint8), "problem": "Cut here?", "mask": m1.astype(int).tolist(),
             "img_height": 20, "img_width": 30, "bboxes": [[1, 2, 3, 4]]},
            {"id": "b", "image": np.zeros((12, 16), np.uint8), "problem": "p", "mask": m2, "img_height": 12, "img_width": 16,
             "bboxes": np.array([[4, 3, 11, 6]])},
            {"id": "bad", "image": np.zeros((12, 16), np.uint8), "problem": "p", "mask": m2, "img_height": 16, "img_width": 12,
             "bboxes": []},
            {"id": 17, "image": np.zeros((20, 30, 3), np.uint8), "problem": "again", "mask": m1, "img_height": 20,
             "img_width": 30}]
    samples, problems = hf.convert_rows(rows, "test", out)
    assert [s["id"] for s in samples] == ["17", "b"], samples
    assert np.array_equal(ref.obj_to_mask(samples[0]["gt"]["masks"][0]).astype(bool), m1)
    assert np.array_equal(ref.obj_to_mask(samples[1]["gt"]["masks"][0]).astype(bool), m2 != 0)
    assert samples[0]["hf_bboxes"] == [[1, 2, 3, 4]] and samples[1]["hf_bboxes"] == [[4, 3, 11, 6]]
    assert samples[0]["gt"]["boxes"] == [] and samples[0]["split"] == "test"
    assert len(problems) == 2 and "test row 2" in problems[0] and "test row 3" in problems[1], problems
    assert "appears twice" in problems[1]
    hf.write_dataset(out, samples, "t", "test")
    if AFF:
        p = subprocess.run([AFF, "validate", "--data", out], capture_output=True, text=True)
        assert p.returncode == 0, p.stdout + p.stderr
        p = subprocess.run([AFF, "derive", "--data", out, "--quiet"], capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
        got = [json.loads(l) for l in open(os.path.join(out, "samples.jsonl"))]
        ys, xs = np.nonzero(m2)
        assert got[1]["gt"]["boxes"] == [[int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max())]], got[1]


class FakeDataset:
    def __init__(self, rows):
        self.rows = rows
        self.column_names = list(rows[0].keys())

    def cast_column(self, name, feature):
        assert name == "image" and feature.decode is False
        return self

    def __iter__(self):
        return iter(self.rows)


@case
def main_with_a_stand_in_datasets_module():
    img = {"bytes": hf.png_encode(np.zeros((840, 840), np.uint8)), "path": None}
    train = FakeDataset([train_row(img, json.dumps([{"bbox_2d": [1, 2, 3, 4], "point_2d": [2, 3]}]))])
    test = FakeDataset([{"id": "t0", "image": {"bytes": hf.png_encode(np.zeros((5, 6), np.uint8)), "path": None},
                         "problem": "q", "mask": np.eye(5, 6, dtype=np.uint8), "img_height": 5, "img_width": 6, "bboxes": None}])
    fake = types.ModuleType("datasets")
    fake.load_from_disk = lambda path: {"train": train, "test": test}
    fake.Image = lambda decode=True: types.SimpleNamespace(decode=decode)
    sys.modules["datasets"] = fake
    try:
        out = os.path.join(tmp, "main")
        assert hf.main(["--src", "/nowhere/ReasonAff", "--out", out]) == 0
        samples = [json.loads(l) for l in open(os.path.join(out, "samples.jsonl"))]
        assert [(s["id"], s["split"]) for s in samples] == [("train_000000", "train"), ("t0", "test")], samples
        man = json.load(open(os.path.join(out, "dataset.json")))
        assert man["format"] == "affordance-studio/dataset" and man["version"] == 1 and man["samples"] == 2, man
        assert hf.main(["--src", "/nowhere/ReasonAff", "--out", out]) == 2  # refuses to overwrite
        out2 = os.path.join(tmp, "main_test_only")
        assert hf.main(["--src", "/nowhere/ReasonAff", "--out", out2, "--split", "test"]) == 0
        assert [json.loads(l)["id"] for l in open(os.path.join(out2, "samples.jsonl"))] == ["t0"]
        if AFF:
            p = subprocess.run([AFF, "validate", "--data", out], capture_output=True, text=True)
            assert p.returncode == 0, p.stdout + p.stderr
    finally:
        del sys.modules["datasets"]


print(f"{results['passed']} passed, {results['failed']} failed")
sys.exit(1 if results["failed"] else 0)
