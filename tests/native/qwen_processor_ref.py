"""A NumPy + Pillow transcription of Hugging Face transformers' Qwen2VLImageProcessor (the slow processor),
the reference `affordance preprocess` is checked against (test_image_processor.py) and timed against
(bench/bench_image_processor.py). Written from, and reviewed step by step against:
  transformers src/transformers/models/qwen2_vl/image_processing_qwen2_vl.py (smart_resize, __init__,
  preprocess, _preprocess; stored versions 009f6376 and 4c69039b) and src/transformers/image_transforms.py
  (resize: PIL Image.resize on the uint8 image; rescale: astype(float64) * scale then astype(float32);
  normalize: mean / std as arrays of the image dtype, (image - mean) / std).
Only the image path for one RGB image (no videos, no torch). Usable as a module or from the command line:
  qwen_processor_ref.py IMAGE [CONFIG.json] OUT.npy   -> writes pixel_values, prints grid and sizes as JSON
"""
import json
import math
import sys

import numpy as np
from PIL import Image

CLIP_MEAN = [0.48145466, 0.4578275, 0.40821073]  # image_utils.OPENAI_CLIP_MEAN
CLIP_STD = [0.26862954, 0.26130258, 0.27577711]  # image_utils.OPENAI_CLIP_STD


def smart_resize(height, width, factor=28, min_pixels=56 * 56, max_pixels=14 * 14 * 4 * 1280):
    """(h', w'): multiples of factor, pixel count in [min_pixels, max_pixels], aspect kept (Python round)."""
    if height < factor or width < factor:
        raise ValueError(f"height:{height} or width:{width} must be larger than factor:{factor}")
    if max(height, width) / min(height, width) > 200:
        raise ValueError(f"absolute aspect ratio must be smaller than 200, got {max(height, width) / min(height, width)}")
    h_bar = round(height / factor) * factor
    w_bar = round(width / factor) * factor
    if h_bar * w_bar > max_pixels:
        beta = math.sqrt((height * width) / max_pixels)
        h_bar = math.floor(height / beta / factor) * factor
        w_bar = math.floor(width / beta / factor) * factor
    elif h_bar * w_bar < min_pixels:
        beta = math.sqrt(min_pixels / (height * width))
        h_bar = math.ceil(height * beta / factor) * factor
        w_bar = math.ceil(width * beta / factor) * factor
    return h_bar, w_bar


def config_from_dict(d):
    """The processor's settings from a preprocessor_config.json dict: class defaults, then `size`
    (shortest_edge / longest_edge), then the top-level min_pixels / max_pixels."""
    c = {
        "do_resize": d.get("do_resize", True),
        "resample": d.get("resample", 3),  # PILImageResampling.BICUBIC
        "do_rescale": d.get("do_rescale", True),
        "rescale_factor": d.get("rescale_factor", 1 / 255),
        "do_normalize": d.get("do_normalize", True),
        "image_mean": d.get("image_mean") if d.get("image_mean") is not None else CLIP_MEAN,
        "image_std": d.get("image_std") if d.get("image_std") is not None else CLIP_STD,
        "patch_size": d.get("patch_size", 14),
        "temporal_patch_size": d.get("temporal_patch_size", 2),
        "merge_size": d.get("merge_size", 2),
        "min_pixels": 56 * 56,
        "max_pixels": 28 * 28 * 1280,
    }
    size = d.get("size")
    if size:
        c["min_pixels"] = size.get("shortest_edge", size.get("min_pixels"))
        c["max_pixels"] = size.get("longest_edge", size.get("max_pixels"))
    if d.get("min_pixels") is not None:
        c["min_pixels"] = d["min_pixels"]
    if d.get("max_pixels") is not None:
        c["max_pixels"] = d["max_pixels"]
    return c


def preprocess(image, cfg):
    """pixel_values [grid_t*grid_h*grid_w, C*T*P*P] float32, (grid_t, grid_h, grid_w), (h', w')."""
    image = image.convert("RGB")  # convert_to_rgb: PIL convert("RGB") (grey replicated, alpha dropped)
    arr = np.array(image)  # to_numpy_array: HWC uint8
    height, width = arr.shape[:2]
    rh, rw = height, width
    P, T, M = cfg["patch_size"], cfg["temporal_patch_size"], cfg["merge_size"]
    if cfg["do_resize"]:
        rh, rw = smart_resize(height, width, factor=P * M, min_pixels=cfg["min_pixels"], max_pixels=cfg["max_pixels"])
        # image_transforms.resize: a uint8 array goes to PIL unscaled; PIL takes (width, height).
        arr = np.array(Image.fromarray(arr).resize((rw, rh), resample=cfg["resample"]))
    x = arr
    if cfg["do_rescale"]:
        x = (x.astype(np.float64) * cfg["rescale_factor"]).astype(np.float32)
    if cfg["do_normalize"]:
        if not np.issubdtype(x.dtype, np.floating):
            x = x.astype(np.float32)
        mean = cfg["image_mean"] if isinstance(cfg["image_mean"], (list, tuple)) else [cfg["image_mean"]] * 3
        std = cfg["image_std"] if isinstance(cfg["image_std"], (list, tuple)) else [cfg["image_std"]] * 3
        x = (x - np.array(mean, dtype=x.dtype)) / np.array(std, dtype=x.dtype)
    x = x.transpose(2, 0, 1)  # to_channel_dimension_format(FIRST): CHW
    patches = x[np.newaxis]  # one frame
    if patches.shape[0] % T != 0:  # repeat the last frame up to the temporal patch size
        patches = np.concatenate([patches, np.repeat(patches[-1][np.newaxis], T - 1, axis=0)], axis=0)
    C = patches.shape[1]
    gt, gh, gw = patches.shape[0] // T, rh // P, rw // P
    patches = patches.reshape(gt, T, C, gh // M, M, P, gw // M, M, P)
    patches = patches.transpose(0, 3, 6, 4, 7, 2, 1, 5, 8)
    flat = patches.reshape(gt * gh * gw, C * T * P * P)
    return np.ascontiguousarray(flat, dtype=np.float32), (gt, gh, gw), (rh, rw)


if __name__ == "__main__":
    if len(sys.argv) not in (3, 4):
        sys.exit("usage: qwen_processor_ref.py IMAGE [CONFIG.json] OUT.npy")
    cfg = config_from_dict(json.load(open(sys.argv[2])) if len(sys.argv) == 4 else {})
    pv, grid, size = preprocess(Image.open(sys.argv[1]), cfg)
    np.save(sys.argv[-1], pv)
    print(json.dumps({"image_grid_thw": list(grid), "resized": {"width": size[1], "height": size[0]},
                      "rows": pv.shape[0], "cols": pv.shape[1]}))
