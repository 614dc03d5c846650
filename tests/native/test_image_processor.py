"""`affordance preprocess` (the Qwen2.5-VL image processor) against qwen_processor_ref.py, the NumPy + Pillow
transcription of transformers' Qwen2VLImageProcessor: pixel_values equal to the last float bit, the same
image_grid_thw and resized size, on a square 840x840 image, odd sizes whose merged grid does not fill a 4x4
window, an image below min_pixels (upscaled), above max_pixels (downscaled), an extreme aspect ratio and
the half-to-even trap; several config spellings; errors that name the file and the field."""
import json
import os
import subprocess
import sys
import tempfile

import numpy as np
from PIL import Image

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import qwen_processor_ref as ref  # noqa: E402
from testlib import case, finish  # noqa: E402

EXE = sys.argv[1]
TMP = tempfile.mkdtemp(prefix="aff_imgproc_")
rng = np.random.RandomState(12)

CONFIGS = {
    # Qwen2.5-VL-7B-Instruct's preprocessor_config.json (the hub file's fields and values).
    "qwen25vl_7b": {"min_pixels": 3136, "max_pixels": 12845056, "patch_size": 14, "temporal_patch_size": 2,
                    "merge_size": 2, "image_mean": ref.CLIP_MEAN, "image_std": ref.CLIP_STD,
                    "image_processor_type": "Qwen2VLImageProcessor", "processor_class": "Qwen2_5_VLProcessor"},
    # The newer spelling, a small max_pixels so that ordinary images are downscaled.
    "size_small_max": {"size": {"shortest_edge": 3136, "longest_edge": 200704}, "resample": 3,
                       "rescale_factor": 0.00392156862745098, "do_rescale": True, "do_normalize": True},
    # Another filter, no normalisation, a big min_pixels (upscaling).
    "bilinear_plain": {"resample": 2, "do_normalize": False, "min_pixels": 401408, "max_pixels": 1003520},
}


def path(name):
    return os.path.join(TMP, name)


for name, c in CONFIGS.items():
    with open(path(name + ".json"), "w") as f:
        json.dump(c, f)


def image(name, w, h):
    a = rng.randint(0, 256, size=(h, w, 3), dtype=np.uint8)
    # A smooth part too, so that resampling is not only averaging noise.
    y, x = np.mgrid[0:h, 0:w]
    a[: h // 2, :, 1] = (x[: h // 2] * 7 + y[: h // 2] * 3) % 256
    p = path(name + ".png")
    Image.fromarray(a, "RGB").save(p)
    return p


def run(*args):
    return subprocess.run([EXE, "preprocess", *args], capture_output=True, text=True)


def check_equal(img, config_name, expect_resized=None, expect_grid=None):
    out = path(f"pv_{os.path.basename(img)}_{config_name}.npy")
    grid_out = out.replace(".npy", "_grid.npy")
    args = ["--image", img, "--out", out, "--grid-out", grid_out, "--json"]
    cfg = ref.config_from_dict({})
    if config_name:
        args += ["--config", path(config_name + ".json")]
        cfg = ref.config_from_dict(json.load(open(path(config_name + ".json"))))
    p = run(*args)
    assert p.returncode == 0, p.stderr
    info = json.loads(p.stdout)
    want, grid, (rh, rw) = ref.preprocess(Image.open(img), cfg)
    got = np.load(out)
    assert got.dtype == np.float32 and got.shape == want.shape, (got.shape, want.shape)
    nbad = int(np.count_nonzero(got.view(np.uint32) != want.view(np.uint32)))
    assert nbad == 0, f"{nbad} of {want.size} values differ (max |d| {float(np.abs(got - want).max())})"
    assert info["image_grid_thw"] == list(grid), (info["image_grid_thw"], grid)
    assert np.load(grid_out).tolist() == [list(grid)]
    assert info["resized"] == {"width": rw, "height": rh}, info["resized"]
    assert info["tokens"] == grid[0] * grid[1] * grid[2] // (cfg["merge_size"] ** 2)
    assert info["pixel_values"]["rows"] == want.shape[0] and info["pixel_values"]["cols"] == want.shape[1]
    if expect_resized:
        assert (rw, rh) == expect_resized, (rw, rh)
    if expect_grid:
        assert list(grid) == expect_grid, grid
    return info


@case
def square_840_is_unchanged_and_exact():
    # 840 = 30 * 28: no resampling; grid (1, 60, 60), 3600 patches, 900 tokens.
    info = check_equal(image("sq840", 840, 840), "qwen25vl_7b", (840, 840), [1, 60, 60])
    assert info["tokens"] == 900 and info["pixel_values"]["cols"] == 1176


@case
def odd_merged_grid_not_filling_a_window():
    # 308 x 420 is already a multiple of 28: grid 22 x 30 patches, merged 11 x 15 (not multiples of the
    # 4 x 4 merged window); 333 x 517 is resized (round(517/28) = 18 -> 504, round(333/28) = 12 -> 336).
    check_equal(image("odd308", 420, 308), "qwen25vl_7b", (420, 308), [1, 22, 30])
    check_equal(image("odd333", 333, 517), "qwen25vl_7b", (336, 504), [1, 36, 24])


@case
def half_to_even_trap():
    # 98 x 70: 70 / 28 = 2.5 rounds to 2 (56, not 84); 98 / 28 = 3.5 rounds to 4 (112).
    check_equal(image("trap", 98, 70), "qwen25vl_7b", (112, 56), [1, 4, 8])


@case
def below_min_pixels_is_upscaled():
    # 30 x 40 = 1200 < 3136: beta = sqrt(3136 / 1200), h' = ceil(40 * beta / 28) * 28 = 84, w' = 56.
    check_equal(image("tiny", 30, 40), "qwen25vl_7b", (56, 84), [1, 6, 4])
    # A big min_pixels, bilinear, no normalisation: values are x / 255 in float32.
    info = check_equal(image("mid", 200, 150), "bilinear_plain")
    assert info["resample"] == "bilinear" and info["resized"]["width"] * info["resized"]["height"] >= 401408


@case
def above_max_pixels_is_downscaled():
    # 1500 x 1100 > 200704: beta = sqrt(1650000 / 200704), floor(1100 / beta / 28) * 28 = 364, 504.
    check_equal(image("big", 1500, 1100), "size_small_max", (504, 364), [1, 26, 36])


@case
def extreme_aspect_ratio():
    # 5000 x 29 (ratio 172 < 200): h' = 28, w' = round(5000 / 28) * 28 = 5012.
    check_equal(image("strip", 5000, 29), "qwen25vl_7b", (5012, 28), [1, 2, 358])


@case
def class_defaults_without_a_config():
    # No --config: Qwen2VLImageProcessor's own defaults (max_pixels 28*28*1280 = 1003520).
    info = check_equal(image("defaults", 1300, 1000), "")
    assert info["config"] is None and info["max_pixels"] == 1003520


@case
def model_folder_and_resized_png():
    d = path("model")
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, "preprocessor_config.json"), "w") as f:
        json.dump(CONFIGS["qwen25vl_7b"], f)
    img = image("m", 333, 517)
    p = run("--image", img, "--model", d, "--resized-out", path("resized.png"))
    assert p.returncode == 0, p.stderr
    assert "grid_thw      1 36 24" in p.stdout and "504" in p.stdout, p.stdout
    want = np.asarray(Image.open(img).resize((336, 504), Image.BICUBIC))
    assert np.array_equal(np.asarray(Image.open(path("resized.png"))), want)


@case
def grey_palette_and_alpha_inputs():
    # Mode L and P PNGs: transformers converts them with PIL's convert("RGB"); our decoder expands them
    # the same way (grey replicated, palette looked up), so the values still agree bit for bit.
    a = rng.randint(0, 256, size=(90, 130), dtype=np.uint8)
    Image.fromarray(a, "L").save(path("grey.png"))
    check_equal(path("grey.png"), "qwen25vl_7b", (140, 84))
    Image.fromarray(rng.randint(0, 256, size=(90, 130, 3), dtype=np.uint8), "RGB").quantize(64).save(path("pal.png"))
    assert Image.open(path("pal.png")).mode == "P"
    check_equal(path("pal.png"), "qwen25vl_7b", (140, 84))
    # RGBA and LA: convert("RGB") drops alpha (transformers' convert_to_rgb); so does our decoder.
    rgba = rng.randint(0, 256, size=(90, 130, 4), dtype=np.uint8)
    Image.fromarray(rgba, "RGBA").save(path("rgba.png"))
    check_equal(path("rgba.png"), "qwen25vl_7b", (140, 84))
    Image.fromarray(rgba[..., :2].copy(), "LA").save(path("la.png"))
    assert Image.open(path("la.png")).mode == "LA"
    check_equal(path("la.png"), "qwen25vl_7b", (140, 84))


def expect_error(args, *needles):
    p = run(*args)
    assert p.returncode == 1, f"exit {p.returncode}: {p.stdout} {p.stderr}"
    for n in needles:
        assert n in p.stderr, f"{n!r} not in {p.stderr!r}"


@case
def image_errors_name_the_file():
    expect_error(["--image", image("aspect", 5700, 28)], "aspect ratio must be smaller than 200", "aspect.png")
    expect_error(["--image", image("small", 100, 20)], "must be larger than factor:28", "small.png")
    junk = path("junk.png")
    with open(junk, "wb") as f:
        f.write(b"\x89PNG not really")
    expect_error(["--image", junk], "junk.png", "cannot decode")
    expect_error(["--image", path("missing.png")], "missing.png")


@case
def config_errors_name_the_file_and_field():
    img = image("c", 56, 56)
    bad = {
        "std0": ({"image_std": [0.2, 0, 0.3]}, "image_std[1]"),
        "resample9": ({"resample": 9}, "resample"),
        "nolongest": ({"size": {"shortest_edge": 3136}}, "size"),
        "minmax": ({"min_pixels": 5000, "max_pixels": 100}, "max_pixels"),
        "patchstr": ({"patch_size": "14"}, "patch_size"),
        "mean2": ({"image_mean": [0.5, 0.5]}, "image_mean"),
    }
    for name, (c, field) in bad.items():
        with open(path(name + ".json"), "w") as f:
            json.dump(c, f)
        expect_error(["--image", img, "--config", path(name + ".json")], name + ".json", f"field '{field}'")
    with open(path("broken.json"), "w") as f:
        f.write('{"min_pixels": 3136,\n "max_pixels": }')
    expect_error(["--image", img, "--config", path("broken.json")], "broken.json:2")
    os.makedirs(path("emptymodel"), exist_ok=True)
    expect_error(["--image", img, "--model", path("emptymodel")], "preprocessor_config.json", "--config")


@case
def a_failed_write_keeps_the_previous_file():
    img = image("keep", 56, 56)
    out = path("keep.npy")
    assert run("--image", img, "--out", out).returncode == 0
    before = open(out, "rb").read()
    p = run("--image", img, "--out", path("no_dir/x.npy"))
    assert p.returncode == 1 and "no_dir" in p.stderr
    assert open(out, "rb").read() == before


finish()
