#!/usr/bin/python3
"""Tiny, deterministic SAM / SAM 2 ONNX models with the real input/output contracts, for the tests and
the benchmark of the ONNX Runtime backend (native/backends/ort_sam.cpp).

usage: /usr/bin/python3 tools/gen_test_models.py OUT_DIR      (Debian's python3 + python3-onnx)

Contracts: docs/reference/sam-onnx.md (segment-anything's official decoder export, samexporter's
SAM encoder and SAM 2 encoder/decoder). The graphs are built with onnx.helper, opset 17, and are a few
KB each. Running this twice writes byte-identical files.

Encoders (cheap functions of the image that a test can recompute with numpy):
  sam1_encoder.onnx   input_image [h, w, 3] (0..255, long side 1024) -> image_embeddings [1,256,64,64]:
                      channel k < 254 is mean(channel k % 3) * (1 + k/256) / 255 everywhere; channels
                      254 and 255 are h/1024 and w/1024 (so a test sees the resized size it was fed).
  sam2_encoder.onnx   image [1,3,1024,1024] -> high_res_feats_0 [1,32,256,256], high_res_feats_1
                      [1,64,128,128], image_embed [1,256,64,64]: average pooling by 4 / 8 / 16, then
                      feature k = pooled channel (k % 3) * (1 + k/K), K the channel count.

Decoders (ANALYTIC): the box is the pair of points labelled 2 (top-left) and 3 (bottom-right), in the
1024 frame. Its rectangle in continuous frame coordinates is [x1, x2 + 1] x [y1, y2 + 1] (the corner
pixels' centres, x + 0.5, widened by half a pixel), i.e. [x1/4, (x2+1)/4] x ... in the 256 low-res
grid. With d = the signed distance (low-res pixels, > 0 inside) of a low-res pixel centre (i + 0.5)
to the rectangle's nearest side (min over the four sides), candidate c's logits are
      clip(SLOPE * (d + OFFSET[c]), -K, K) + has_mask_input * mask_input
(sam2: then clipped to +-32 as samexporter's decoder). The ramp is linear within +-K/SLOPE = 4 low-res
pixels of every edge, so bilinear upsampling keeps the zero crossing exactly on the edge: the
thresholded mask is the box to within a pixel. OFFSET: candidate 1 = the box, 0 = shrunk by 2 low-res
pixels (8 frame pixels) on each side, 2 = grown by 2, 3 (sam1 only) = grown by 4. iou_predictions are
BASE_IOU[c] + 0.001 * (mean of the embedding inputs): candidate 1 always scores best.
  sam1_decoder.onnx          official export, C = 4: masks [1,4,H,W] (the low-res logits resized
                             256 -> 1024 bilinear, cropped to the resized image, resized to orig_im_size:
                             segment-anything's postprocess_masks), iou_predictions [1,4],
                             low_res_masks [1,4,256,256]
  sam1_decoder_single.onnx   --return-single-mask: C = 1 (the box)
  sam1_decoder_lowres.onnx   C = 4 without the `masks` output (callers upsample the low-res logits)
  sam2_decoder.onnx          samexporter: masks [B,3,256,256] (low-res logits), iou_predictions [B,3]
Deliberately wrong:
  sam1_decoder_misnamed.onnx point_coords is called `coords`
  sam1_decoder_badshape.onnx image_embeddings is [1,256,32,32]
  sam2_decoder_misnamed.onnx high_res_feats_0 is called `high_res_feats0`
  sam2_decoder_badshape.onnx mask_input is [B,1,128,128]
"""
import os
import sys

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

OPSET = 17
SLOPE = 4.0
K = 16.0
SAM2_CLAMP = 32.0
OFFSETS = {"sam1": [-2.0, 0.0, 2.0, 4.0], "sam1_single": [0.0], "sam2": [-2.0, 0.0, 2.0]}
BASE_IOU = {"sam1": [0.50, 0.90, 0.70, 0.30], "sam1_single": [0.90], "sam2": [0.50, 0.90, 0.70]}
EMBED_SCORE_WEIGHT = 1e-3
FLOAT = TensorProto.FLOAT


def sam1_encoder_weights():
    """[3, 254]: embedding channel k = mean(channel k % 3) * (1 + k/256) / 255."""
    w = np.zeros((3, 254), dtype=np.float32)
    for k in range(254):
        w[k % 3, k] = (1.0 + k / 256.0) / 255.0
    return w


def sam2_encoder_weights(channels):
    """[K, 3, 1, 1] 1x1 convolution: feature k = pooled channel (k % 3) * (1 + k/K)."""
    w = np.zeros((channels, 3, 1, 1), dtype=np.float32)
    for k in range(channels):
        w[k, k % 3, 0, 0] = 1.0 + k / channels
    return w


class Graph:
    def __init__(self, name):
        self.name = name
        self.nodes, self.inits, self.inputs, self.outputs = [], [], [], []
        self.n = 0

    def input(self, name, dims):
        self.inputs.append(helper.make_tensor_value_info(name, FLOAT, dims))
        return name

    def output(self, name, dims):
        self.outputs.append(helper.make_tensor_value_info(name, FLOAT, dims))

    def const(self, value, dtype=np.float32):
        self.n += 1
        name = "c%d" % self.n
        self.inits.append(numpy_helper.from_array(np.asarray(value, dtype=dtype), name))
        return name

    def op(self, op_type, inputs, out=None, **attrs):
        self.n += 1
        out = out or "t%d_%s" % (self.n, op_type.lower())
        self.nodes.append(helper.make_node(op_type, inputs, [out], name="n%d" % self.n, **attrs))
        return out

    def save(self, path):
        g = helper.make_graph(self.nodes, self.name, self.inputs, self.outputs, self.inits)
        m = helper.make_model(g, producer_name="affordance-studio gen_test_models.py",
                              opset_imports=[helper.make_opsetid("", OPSET)])
        m.ir_version = 8
        onnx.checker.check_model(m)
        data = m.SerializeToString()
        assert len(data) < 100_000, (path, len(data))
        with open(path, "wb") as f:
            f.write(data)


# ---- encoders ---------------------------------------------------------------------------------------

def sam1_encoder(path):
    g = Graph("sam1_encoder")
    x = g.input("input_image", ["h", "w", 3])
    m = g.op("ReduceMean", [x], axes=[0, 1], keepdims=0)               # [3]
    m = g.op("Reshape", [m, g.const([1, 3], np.int64)])                # [1,3]
    e = g.op("MatMul", [m, g.const(sam1_encoder_weights())])           # [1,254]
    hw = g.op("Slice", [g.op("Shape", [x]), g.const([0], np.int64), g.const([2], np.int64)])
    hw = g.op("Div", [g.op("Cast", [hw], to=FLOAT), g.const(1024.0)])
    hw = g.op("Reshape", [hw, g.const([1, 2], np.int64)])               # [1,2] = h/1024, w/1024
    e = g.op("Concat", [e, hw], axis=1)                                # [1,256]
    e = g.op("Reshape", [e, g.const([1, 256, 1, 1], np.int64)])
    g.op("Expand", [e, g.const([1, 256, 64, 64], np.int64)], out="image_embeddings")
    g.output("image_embeddings", [1, 256, 64, 64])
    g.save(path)


def sam2_encoder(path):
    g = Graph("sam2_encoder")
    x = g.input("image", [1, 3, 1024, 1024])
    p4 = g.op("AveragePool", [x], kernel_shape=[4, 4], strides=[4, 4])      # [1,3,256,256]
    p8 = g.op("AveragePool", [p4], kernel_shape=[2, 2], strides=[2, 2])     # [1,3,128,128]
    p16 = g.op("AveragePool", [p8], kernel_shape=[2, 2], strides=[2, 2])    # [1,3,64,64]
    g.op("Conv", [p4, g.const(sam2_encoder_weights(32))], out="high_res_feats_0")
    g.op("Conv", [p8, g.const(sam2_encoder_weights(64))], out="high_res_feats_1")
    g.op("Conv", [p16, g.const(sam2_encoder_weights(256))], out="image_embed")
    g.output("high_res_feats_0", [1, 32, 256, 256])
    g.output("high_res_feats_1", [1, 64, 128, 128])
    g.output("image_embed", [1, 256, 64, 64])
    g.save(path)


# ---- decoders ---------------------------------------------------------------------------------------

def box_logits(g, coords, labels, offsets):
    """[B, C, 256, 256] analytic logits of the box prompt (see the module docstring)."""
    i64 = np.int64

    def corner(label):
        sel = g.op("Cast", [g.op("Equal", [labels, g.const(float(label))])], to=FLOAT)   # [B,N]
        sel = g.op("Unsqueeze", [sel, g.const([2], i64)])                               # [B,N,1]
        c = g.op("ReduceSum", [g.op("Mul", [coords, sel]), g.const([1], i64)], keepdims=0)  # [B,2]
        x = g.op("Reshape", [g.op("Gather", [c, g.const(0, i64)], axis=1), g.const([-1, 1, 1, 1], i64)])
        y = g.op("Reshape", [g.op("Gather", [c, g.const(1, i64)], axis=1), g.const([-1, 1, 1, 1], i64)])
        return x, y

    x1, y1 = corner(2)
    x2, y2 = corner(3)
    quarter = g.const(0.25)
    one = g.const(1.0)
    left = g.op("Mul", [x1, quarter])
    top = g.op("Mul", [y1, quarter])
    right = g.op("Mul", [g.op("Add", [x2, one]), quarter])
    bottom = g.op("Mul", [g.op("Add", [y2, one]), quarter])
    centres = g.op("Range", [g.const(0.5), g.const(256.0), g.const(1.0)])             # 0.5 .. 255.5
    u = g.op("Reshape", [centres, g.const([1, 1, 1, 256], i64)])
    v = g.op("Reshape", [centres, g.const([1, 1, 256, 1], i64)])
    dx = g.op("Min", [g.op("Sub", [u, left]), g.op("Sub", [right, u])])               # [B,1,1,256]
    dy = g.op("Min", [g.op("Sub", [v, top]), g.op("Sub", [bottom, v])])               # [B,1,256,1]
    d = g.op("Min", [dx, dy])                                                          # [B,1,256,256]
    d = g.op("Add", [d, g.const(np.array(offsets, np.float32).reshape(1, -1, 1, 1))])  # [B,C,256,256]
    return g.op("Clip", [g.op("Mul", [d, g.const(SLOPE)]), g.const(-K), g.const(K)])


def scores(g, feature_inputs, labels, base):
    """[B, C]: base + 0.001 * mean of the embedding inputs (the sum of their means / their count)."""
    i64 = np.int64
    total = None
    for f in feature_inputs:
        m = g.op("ReduceMean", [f], keepdims=0)
        total = m if total is None else g.op("Add", [total, m])
    total = g.op("Mul", [total, g.const(EMBED_SCORE_WEIGHT / len(feature_inputs))])
    s = g.op("Add", [g.const(np.array([base], np.float32)), total])                   # [1,C]
    batch = g.op("Slice", [g.op("Shape", [labels]), g.const([0], i64), g.const([1], i64)])
    shape = g.op("Concat", [batch, g.const([len(base)], i64)], axis=0)
    return g.op("Expand", [s, shape], out="iou_predictions")


def add_mask_input(g, logits, mask_input, has_mask_input, mask_side):
    gated = g.op("Mul", [mask_input, has_mask_input])
    if mask_side != 256:  # the deliberately mis-shaped model: keep it loadable (no broadcast clash)
        gated = g.op("ReduceMean", [gated], keepdims=0)
    return g.op("Add", [logits, gated])


def sam1_decoder(path, variant="sam1", full_res=True, rename=None, embed_side=64):
    rename = rename or {}
    nm = lambda n: rename.get(n, n)  # noqa: E731
    g = Graph("sam1_decoder")
    emb = g.input(nm("image_embeddings"), [1, 256, embed_side, embed_side])
    coords = g.input(nm("point_coords"), [1, "num_points", 2])
    labels = g.input(nm("point_labels"), [1, "num_points"])
    mask_input = g.input(nm("mask_input"), [1, 1, 256, 256])
    has_mask = g.input(nm("has_mask_input"), [1])
    orig = g.input(nm("orig_im_size"), [2])
    c = len(OFFSETS[variant])
    low = add_mask_input(g, box_logits(g, coords, labels, OFFSETS[variant]), mask_input, has_mask, 256)
    if full_res:
        i64 = np.int64
        lead = g.op("Slice", [g.op("Shape", [low]), g.const([0], i64), g.const([2], i64)])   # [1, C]
        up = g.op("Resize", [low, "", "", g.op("Concat", [lead, g.const([1024, 1024], i64)], axis=0)],
                  mode="linear", coordinate_transformation_mode="half_pixel")
        h = g.op("Gather", [orig, g.const([0], i64)])
        w = g.op("Gather", [orig, g.const([1], i64)])
        s = g.op("Div", [g.const(1024.0), g.op("Max", [h, w])])
        half = g.const(0.5)
        newh = g.op("Floor", [g.op("Add", [g.op("Mul", [h, s]), half])])
        neww = g.op("Floor", [g.op("Add", [g.op("Mul", [w, s]), half])])
        ends = g.op("Cast", [g.op("Concat", [newh, neww], axis=0)], to=TensorProto.INT64)
        crop = g.op("Slice", [up, g.const([0, 0], i64), ends, g.const([2, 3], i64)])
        size = g.op("Concat", [lead, g.op("Cast", [orig], to=TensorProto.INT64)], axis=0)
        g.op("Resize", [crop, "", "", size], out="masks", mode="linear",
             coordinate_transformation_mode="half_pixel")
        g.output("masks", [1, c, "orig_h", "orig_w"])
    scores(g, [emb], labels, BASE_IOU[variant])
    g.output("iou_predictions", [1, c])
    g.op("Identity", [low], out="low_res_masks")
    g.output("low_res_masks", [1, c, 256, 256])
    g.save(path)


def sam2_decoder(path, rename=None, mask_side=256):
    rename = rename or {}
    nm = lambda n: rename.get(n, n)  # noqa: E731
    g = Graph("sam2_decoder")
    emb = g.input(nm("image_embed"), [1, 256, 64, 64])
    f0 = g.input(nm("high_res_feats_0"), [1, 32, 256, 256])
    f1 = g.input(nm("high_res_feats_1"), [1, 64, 128, 128])
    coords = g.input(nm("point_coords"), ["num_labels", "num_points", 2])
    labels = g.input(nm("point_labels"), ["num_labels", "num_points"])
    mask_input = g.input(nm("mask_input"), ["num_labels", 1, mask_side, mask_side])
    has_mask = g.input(nm("has_mask_input"), [1])
    low = add_mask_input(g, box_logits(g, coords, labels, OFFSETS["sam2"]), mask_input, has_mask, mask_side)
    g.op("Clip", [low, g.const(-SAM2_CLAMP), g.const(SAM2_CLAMP)], out="masks")
    g.output("masks", ["num_labels", 3, 256, 256])
    scores(g, [emb, f0, f1], labels, BASE_IOU["sam2"])
    g.output("iou_predictions", ["num_labels", 3])
    g.save(path)


def main(argv):
    if len(argv) != 2:
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    out = argv[1]
    os.makedirs(out, exist_ok=True)
    p = lambda n: os.path.join(out, n)  # noqa: E731
    sam1_encoder(p("sam1_encoder.onnx"))
    sam2_encoder(p("sam2_encoder.onnx"))
    sam1_decoder(p("sam1_decoder.onnx"))
    sam1_decoder(p("sam1_decoder_single.onnx"), variant="sam1_single")
    sam1_decoder(p("sam1_decoder_lowres.onnx"), full_res=False)
    sam2_decoder(p("sam2_decoder.onnx"))
    sam1_decoder(p("sam1_decoder_misnamed.onnx"), rename={"point_coords": "coords"})
    sam1_decoder(p("sam1_decoder_badshape.onnx"), embed_side=32)
    sam2_decoder(p("sam2_decoder_misnamed.onnx"), rename={"high_res_feats_0": "high_res_feats0"})
    sam2_decoder(p("sam2_decoder_badshape.onnx"), mask_side=128)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
