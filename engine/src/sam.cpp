// sam.cpp - SAM / SAM 2 frames, prompt encoding, encoder tensors and mask post-processing (sam.h).
//
// ref: docs/reference/sam-onnx.md; facebookresearch/segment-anything (ResizeLongestSide,
// Sam.postprocess_masks, the ONNX export and web demo), facebookresearch/sam2 (SAM2Transforms,
// SAM2ImagePredictor), vietanhdev/samexporter. Facts only; no code copied.
//
// Choices documented here (the header is the spec; these fill its gaps):
//  - Degenerate extents (a side <= 0) give a frame with resized {0, 0}; the mappings then return (0, 0),
//    the encoder tensor is empty and the masks are 0 x 0. Callers check image sizes at load time.
//  - sam1 resized sides are at least 1: int(W * s + 0.5) is 0 only for aspect ratios beyond 2048:1,
//    where the reference itself fails (a resize to 0 pixels).
//  - sam_prompt_encode also rejects non-finite coordinates (NaN / inf would reach the graph).
//  - sam_select follows numpy.argmax: a NaN score counts as the maximum (the first NaN wins); count <= 0
//    gives -1 (nothing to keep).
//  - Resizes are plain bilinear with half-pixel centres (OpenCV INTER_LINEAR, torch align_corners=False),
//    clamped at the borders, with NO antialiasing, into floats (not rounded to 8 bits). The references
//    differ slightly when they DOWNSCALE: segment-anything's ResizeLongestSide resizes a PIL image
//    (torchvision resize -> PIL BILINEAR, whose filter widens with the scale factor, i.e. antialiased,
//    and rounds to uint8), and SAM2Transforms uses torchvision Resize on a tensor (antialias=True by
//    default in recent torchvision). Plain bilinear is what the ONNX demos (OpenCV, onnxruntime-web
//    canvases) do; the embeddings differ by a small amount, masks rarely by more than a pixel at edges.
//  - Mask post-processing composes the two bilinear stages of SAM 1 (256 -> 1024, crop, 1024 -> H x W)
//    into one separable mapping with at most 3 taps per axis; it computes in float with weights from
//    double, so it matches the reference's two float32 passes except for logits within rounding of 0.
#include "aff/sam.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <string>

namespace aff {

const char* sam_contract_name(sam_contract c) {
    return c == sam_contract::sam1 ? "sam" : "sam2";
}

namespace {

bool extent_ok(extent e) {
    return e.width > 0 && e.height > 0;
}

// ref: segment-anything ResizeLongestSide.get_preprocess_shape: scale = long / max(oldh, oldw);
// newh, neww = oldh * scale, oldw * scale; int(neww + 0.5), int(newh + 0.5).
extent sam1_resized(extent o) {
    const double scale = double(sam_frame_size) / double(std::max(o.width, o.height));
    const double newh = double(o.height) * scale, neww = double(o.width) * scale;
    return {std::max(1, int(neww + 0.5)), std::max(1, int(newh + 0.5))};
}

}  // namespace

sam_frame sam_frame_make(sam_contract c, extent original) {
    sam_frame f;
    f.contract = c;
    f.original = original;
    if (!extent_ok(original)) return f;  // resized stays {0, 0}
    f.resized = c == sam_contract::sam1 ? sam1_resized(original) : extent{sam_frame_size, sam_frame_size};
    return f;
}

point sam_to_frame(const sam_frame& f, point p) {
    if (!extent_ok(f.original) || !extent_ok(f.resized)) return {0, 0};
    const double w = f.original.width, h = f.original.height;
    if (f.contract == sam_contract::sam1) {
        // ref: ResizeLongestSide.apply_coords: coords[..., 0] * (new_w / old_w), coords[..., 1] * (new_h /
        // old_h).
        return {p.x * (double(f.resized.width) / w), p.y * (double(f.resized.height) / h)};
    }
    // ref: SAM2Transforms.transform_coords(normalize=True): coords / [W, H], then * resolution (1024).
    return {p.x / w * double(sam_frame_size), p.y / h * double(sam_frame_size)};
}

point sam_from_frame(const sam_frame& f, point p) {
    if (!extent_ok(f.original) || !extent_ok(f.resized)) return {0, 0};
    const double w = f.original.width, h = f.original.height;
    if (f.contract == sam_contract::sam1)
        return {p.x * (w / double(f.resized.width)), p.y * (h / double(f.resized.height))};
    return {p.x / double(sam_frame_size) * w, p.y / double(sam_frame_size) * h};
}

sam_prompt_options sam_prompt_defaults(sam_contract c) {
    sam_prompt_options o;
    if (c == sam_contract::sam1) {
        // ref: segment-anything ONNX export / web demo: clicks, then box corners; one (0,0,-1) point
        // only when there is no box.
        o.padding = sam_padding::when_no_box;
        o.box_order = sam_box_order::after_points;
    } else {
        // ref: samexporter SAM 2 decoder appends the padding point itself; SAM2ImagePredictor puts the
        // box corners before the clicks.
        o.padding = sam_padding::never;
        o.box_order = sam_box_order::before_points;
    }
    return o;
}

result<sam_prompt> sam_prompt_encode(const sam_frame& f, const sam_prompt_input& in,
                                     const sam_prompt_options& opt) {
    if (in.points.size() != in.labels.size())
        return make_error(errc::invalid_argument,
                          "the prompt has " + std::to_string(in.points.size()) + " points but " +
                              std::to_string(in.labels.size()) + " labels; give exactly one label per point",
                          "labels");
    for (size_t i = 0; i < in.labels.size(); ++i) {
        const int l = in.labels[i];
        if (l != 0 && l != 1)
            return make_error(errc::invalid_argument,
                              "point " + std::to_string(i) + " has label " + std::to_string(l) +
                                  "; clicks take 1 (positive) or 0 (negative); pass a box in `box`, "
                                  "the encoder adds its labels 2/3 and the padding -1 itself",
                              "labels[" + std::to_string(i) + "]");
        if (!std::isfinite(in.points[i].x) || !std::isfinite(in.points[i].y))
            return make_error(errc::invalid_argument,
                              "point " + std::to_string(i) +
                                  " has a non-finite coordinate; pass pixel "
                                  "coordinates of the original image",
                              "points[" + std::to_string(i) + "]");
    }
    if (in.box && !(std::isfinite(in.box->x1) && std::isfinite(in.box->y1) && std::isfinite(in.box->x2) &&
                    std::isfinite(in.box->y2)))
        return make_error(errc::invalid_argument,
                          "the box has a non-finite coordinate; pass pixel coordinates of the original image",
                          "box");

    sam_prompt out;
    const size_t n = in.points.size() + (in.box ? 2 : 0) + 1;
    out.coords.reserve(2 * n);
    out.labels.reserve(n);
    auto add = [&](point frame_pt, float label) {
        out.coords.push_back(float(frame_pt.x));
        out.coords.push_back(float(frame_pt.y));
        out.labels.push_back(label);
    };
    auto add_box = [&] {
        if (!in.box) return;
        // ref: ResizeLongestSide.apply_boxes / SAM2Transforms.transform_boxes: the box is two points.
        add(sam_to_frame(f, {in.box->x1, in.box->y1}), 2.0f);
        add(sam_to_frame(f, {in.box->x2, in.box->y2}), 3.0f);
    };
    if (opt.box_order == sam_box_order::before_points) add_box();
    for (size_t i = 0; i < in.points.size(); ++i) add(sam_to_frame(f, in.points[i]), float(in.labels[i]));
    if (opt.box_order == sam_box_order::after_points) add_box();
    const bool pad =
        opt.padding == sam_padding::always || (opt.padding == sam_padding::when_no_box && !in.box);
    if (pad) add({0, 0}, -1.0f);  // ref: the web demo's padding point (0, 0) label -1, in frame pixels
    return out;
}

// ---------------------------------------------------------------------------------------------------
// Bilinear sampling, half-pixel centres (ref: PyTorch upsample_bilinear2d with align_corners=False:
// src = (dst + 0.5) * in / out - 0.5, negative src clamped to 0, the upper neighbour clamped to in - 1;
// OpenCV INTER_LINEAR gives the same values).

namespace {

struct tap2 {
    int i0 = 0, i1 = 0;
    double l = 0;  // weight of i1; i0 gets 1 - l
};

tap2 bilinear_tap(int dst, int in, int out) {
    double src = (double(dst) + 0.5) * (double(in) / double(out)) - 0.5;
    if (src < 0) src = 0;
    tap2 t;
    t.i0 = std::min(int(src), in - 1);
    t.i1 = std::min(t.i0 + 1, in - 1);
    t.l = src - double(t.i0);
    if (t.i1 == t.i0) t.l = 0;  // both taps on the last sample: its value
    return t;
}

std::vector<tap2> bilinear_taps(int in, int out) {
    std::vector<tap2> t(static_cast<size_t>(std::max(out, 0)));
    for (int d = 0; d < out; ++d) t[size_t(d)] = bilinear_tap(d, in, out);
    return t;
}

// One output row of the RGB resize, interleaved floats (3 per pixel).
void resize_row(const uint8_t* rgb, extent from, const std::vector<tap2>& xt, const tap2& ty, float* out) {
    const uint8_t* r0 = rgb + size_t(ty.i0) * size_t(from.width) * 3;
    const uint8_t* r1 = rgb + size_t(ty.i1) * size_t(from.width) * 3;
    const double wy1 = ty.l, wy0 = 1.0 - ty.l;
    for (size_t x = 0; x < xt.size(); ++x) {
        const tap2& tx = xt[x];
        const double wx1 = tx.l, wx0 = 1.0 - tx.l;
        const size_t a = size_t(tx.i0) * 3, b = size_t(tx.i1) * 3;
        for (int c = 0; c < 3; ++c) {
            const double top = wx0 * r0[a + c] + wx1 * r0[b + c];
            const double bot = wx0 * r1[a + c] + wx1 * r1[b + c];
            out[x * 3 + c] = float(wy0 * top + wy1 * bot);
        }
    }
}

}  // namespace

std::vector<float> rgb_resize_bilinear(const uint8_t* rgb, extent from, extent to) {
    if (!rgb || !extent_ok(from) || !extent_ok(to)) return {};
    std::vector<float> out(size_t(to.width) * size_t(to.height) * 3);
    const std::vector<tap2> xt = bilinear_taps(from.width, to.width);
    for (int y = 0; y < to.height; ++y)
        resize_row(rgb, from, xt, bilinear_tap(y, from.height, to.height),
                   out.data() + size_t(y) * size_t(to.width) * 3);
    return out;
}

tensor sam_encoder_tensor(const sam_frame& f, const uint8_t* rgb, sam_encoder_input kind) {
    tensor t;
    if (!rgb || !extent_ok(f.original)) return t;
    const extent in = f.original;
    if (kind == sam_encoder_input::sam1_hwc) {
        // ref: samexporter SAM encoder `input_image`: HxWx3 float 0..255, long side 1024.
        const extent r = sam1_resized(in);
        t.shape = {r.height, r.width, 3};
        t.data = rgb_resize_bilinear(rgb, in, r);
        return t;
    }
    const int n = sam_frame_size;
    const size_t plane = size_t(n) * size_t(n);
    t.shape = {1, 3, n, n};
    t.data.assign(3 * plane, 0.0f);  // sam1: the padding is 0 AFTER normalisation (ref: Sam.preprocess)
    double mean[3], inv_std[3], unit;
    extent r;
    if (kind == sam_encoder_input::sam1_nchw) {
        // ref: segment-anything Sam.pixel_mean / pixel_std, in 0..255 units.
        const double m[3] = {123.675, 116.28, 103.53}, s[3] = {58.395, 57.12, 57.375};
        for (int c = 0; c < 3; ++c) mean[c] = m[c], inv_std[c] = 1.0 / s[c];
        unit = 1.0;
        r = sam1_resized(in);
    } else {
        // ref: SAM2Transforms: ToTensor (/255), Resize((1024, 1024)), Normalize(ImageNet mean, std).
        const double m[3] = {0.485, 0.456, 0.406}, s[3] = {0.229, 0.224, 0.225};
        for (int c = 0; c < 3; ++c) mean[c] = m[c], inv_std[c] = 1.0 / s[c];
        unit = 1.0 / 255.0;
        r = {n, n};
    }
    const std::vector<tap2> xt = bilinear_taps(in.width, r.width);
    std::vector<float> row(size_t(r.width) * 3);
    for (int y = 0; y < r.height; ++y) {
        resize_row(rgb, in, xt, bilinear_tap(y, in.height, r.height), row.data());
        for (int c = 0; c < 3; ++c) {
            float* dst = t.data.data() + size_t(c) * plane + size_t(y) * size_t(n);
            for (int x = 0; x < r.width; ++x)
                dst[x] = float((double(row[size_t(x) * 3 + c]) * unit - mean[c]) * inv_std[c]);
        }
    }
    return t;
}

int sam_select(const float* scores, int count, int index) {
    if (count <= 0) return -1;
    if (index >= 0) return std::min(index, count - 1);
    assert(scores);
    int best = 0;
    for (int i = 1; i < count; ++i) {
        if (std::isnan(scores[best])) break;  // numpy.argmax: the first NaN is the maximum
        if (std::isnan(scores[i]) || scores[i] > scores[best]) best = i;
    }
    return best;
}

// ---------------------------------------------------------------------------------------------------
// Low-res logits -> mask.

namespace {

// Up to three consecutive low-res samples base, base+1, base+2 with weights (base <= 253).
struct tap3 {
    int base = 0;
    float w[3] = {0, 0, 0};
};

constexpr int kLow = sam_low_res;

tap3 tap3_from(const int* idx, const double* wt, int n) {
    int lo = idx[0];
    for (int i = 1; i < n; ++i) lo = std::min(lo, idx[i]);
    tap3 t;
    t.base = std::min(lo, kLow - 3);
    double acc[3] = {0, 0, 0};
    for (int i = 0; i < n; ++i) {
        const int o = idx[i] - t.base;
        assert(o >= 0 && o < 3);
        acc[o] += wt[i];
    }
    for (int i = 0; i < 3; ++i) t.w[i] = float(acc[i]);
    return t;
}

// sam2: one bilinear stage 256 -> out.
std::vector<tap3> taps_direct(int out) {
    std::vector<tap3> t(static_cast<size_t>(out));
    for (int d = 0; d < out; ++d) {
        const tap2 a = bilinear_tap(d, kLow, out);
        const int idx[2] = {a.i0, a.i1};
        const double wt[2] = {1.0 - a.l, a.l};
        t[size_t(d)] = tap3_from(idx, wt, 2);
    }
    return t;
}

// sam1: 256 -> 1024 (whole frame), keep [0, crop), then crop -> out. Composed per axis: the second
// stage's two frame samples k0 <= k1 = k0 + {0,1} each blend two low-res samples, all within
// i0(k0) .. i0(k0) + 2 (consecutive frame samples move by a quarter of a low-res sample).
// ref: segment-anything Sam.postprocess_masks.
std::vector<tap3> taps_crop(int crop, int out) {
    std::vector<tap3> t(static_cast<size_t>(out));
    for (int d = 0; d < out; ++d) {
        const tap2 b = bilinear_tap(d, crop, out);
        const tap2 a0 = bilinear_tap(b.i0, kLow, sam_frame_size);
        const tap2 a1 = bilinear_tap(b.i1, kLow, sam_frame_size);
        const int idx[4] = {a0.i0, a0.i1, a1.i0, a1.i1};
        const double wt[4] = {(1.0 - b.l) * (1.0 - a0.l), (1.0 - b.l) * a0.l, b.l * (1.0 - a1.l), b.l * a1.l};
        t[size_t(d)] = tap3_from(idx, wt, 4);
    }
    return t;
}

}  // namespace

mask sam_low_res_to_mask(const sam_frame& f, const float* low_res) {
    const int w = f.original.width, h = f.original.height;
    if (!extent_ok(f.original)) return mask();
    assert(low_res);
    mask m(w, h);
    std::vector<tap3> xt, yt;
    if (f.contract == sam_contract::sam1) {
        const extent r = extent_ok(f.resized) ? f.resized : sam1_resized(f.original);
        xt = taps_crop(std::min(r.width, sam_frame_size), w);
        yt = taps_crop(std::min(r.height, sam_frame_size), h);
    } else {
        xt = taps_direct(w);
        yt = taps_direct(h);
    }
    // Separable: for each output row, blend its (up to) three low-res rows into a 256-float row, then
    // sample that row per output column. No full-size float buffer.
    float row[kLow];
    uint8_t* px = m.data();
    for (int y = 0; y < h; ++y) {
        const tap3& ty = yt[size_t(y)];
        const float* r0 = low_res + size_t(ty.base) * kLow;
        const float* r1 = r0 + kLow;
        const float* r2 = r1 + kLow;
        const float w0 = ty.w[0], w1 = ty.w[1], w2 = ty.w[2];
        for (int i = 0; i < kLow; ++i) row[i] = w0 * r0[i] + w1 * r1[i] + w2 * r2[i];
        uint8_t* dst = px + size_t(y) * size_t(w);
        const tap3* tx = xt.data();
        for (int x = 0; x < w; ++x) {
            const float* s = row + tx[x].base;
            const float v = tx[x].w[0] * s[0] + tx[x].w[1] * s[1] + tx[x].w[2] * s[2];
            dst[x] = v > 0.0f ? 1 : 0;
        }
    }
    return m;
}

mask sam_logits_to_mask(const float* logits, int width, int height) {
    if (width <= 0 || height <= 0) return mask();
    assert(logits);
    mask m(width, height);
    const size_t n = size_t(width) * size_t(height);
    uint8_t* px = m.data();
    for (size_t i = 0; i < n; ++i) px[i] = logits[i] > 0.0f ? 1 : 0;
    return m;
}

}  // namespace aff
