// sam_contract.h - the ONNX input/output contract of the SAM and SAM 2 encoders and decoders, declared
// once: tensor names, shapes, dtypes, and which tensor is which (its role). Every host reads it from here:
// the ONNX Runtime backend (native/backends/ort_sam.cpp) checks a model against it and feeds it, the
// native window (native/review/native_host.cpp) and the browser bridge (web/studio/bridge.js, through
// the JSON of sam_contract_json() that the wasm build writes as studio/sam_contract.json) feed the
// decoder by role.
//
// ref: docs/reference/sam-onnx.md (the official segment-anything decoder export, samexporter's SAM
// encoder and SAM 2 encoder/decoder).
//
//   const sam_io_contract& d = sam_decoder_contract(sam_contract::sam2);
//   for (const sam_port& p : d.inputs) ...              // p.name, p.role, p.shape (-1: any), p.dims
//   const sam_port* low = sam_port_find(d.outputs, sam_role::low_res);   // sam2: "masks"
//   const sam_port* p = sam_port_named(d.inputs, "point_coords");              // by the graph's name
//
// Conventions. Every tensor is float32; shapes use -1 for a size the graph leaves free (B batch, N
// points, C candidates, h / w the resized image); `dims` is how the contract writes the shape
// ("[B,N,2]"). Optional ports may be missing from a model (SAM's full-size `masks`). The SAM 1 and SAM 2
// decoders differ in: the embedding inputs (image_embeddings vs image_embed + high_res_feats_0/1),
// orig_im_size (SAM 1 only), which output holds the 256 x 256 logits (SAM 1 low_res_masks, SAM 2
// masks), SAM 1's optional full-size `masks`, and batch sizes (SAM 1 fixes B = 1). Prompt order and
// padding (sam.h) are not part of the I/O contract.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "aff/sam.h"

namespace aff {

// Which tensor is which, whatever the exporter named it.
enum class sam_role {
    image,          // encoder input: the preprocessed image (sam.h sam_encoder_input)
    embedding,      // encoder output = decoder input of the same name (image_embed, high_res_feats_0 ...)
    points,         // decoder input [.., N, 2]: prompt points in the 1024 frame (sam.h sam_prompt)
    labels,         // decoder input [.., N]: their labels
    prev_mask,      // decoder input [.., 1, 256, 256]: the previous low-res logits, zeros when none
    has_prev_mask,  // decoder input [1]: 1 when prev_mask holds logits, else 0
    image_size,     // decoder input [2]: the original (H, W) (SAM 1)
    scores,         // decoder output [.., C]: the predicted IoU of each candidate
    low_res,        // decoder output [.., C, 256, 256]: the logits to threshold, upsample and feed back
    full_res,       // decoder output [1, C, H, W]: logits at the original size (SAM 1, optional)
};
// "image", "embedding", "points", ...: deliberately none of them a tensor name, so that a host feeding by
// role spells no name of the graph.
const char* sam_role_name(sam_role r);

struct sam_port {
    const char* name;  // the graph's tensor name
    sam_role role;
    std::vector<int64_t> shape;  // -1: any size
    const char* dims;            // "[B,1,256,256]"
    bool required = true;
    const char* dtype = "float32";
};

struct sam_io_contract {
    const char* what;  // "SAM 2 decoder"
    const char* hint;  // what to do when a model does not fit
    std::vector<sam_port> inputs, outputs;
};

const sam_io_contract& sam_encoder_contract(sam_contract c);
const sam_io_contract& sam_decoder_contract(sam_contract c);
// SAM 1's other accepted encoder input: `input_image` [1, 3, 1024, 1024] without preprocessing (sam.h
// sam1_nchw), in place of the [h, w, 3] one.
const sam_port& sam1_encoder_nchw_input();

// The first port with that role / that name, nullptr when none.
const sam_port* sam_port_find(const std::vector<sam_port>& ports, sam_role r);
const sam_port* sam_port_named(const std::vector<sam_port>& ports, std::string_view name);

// The whole table as JSON (what the browser bridge reads):
//   {"format": "affordance-sam-contract", "version": 1, "low_res": 256,
//    "contracts": {"sam": {"encoder": {"what", "hint", "inputs": [port...], "outputs": [...]},
//                          "decoder": {...}},
//                  "sam2": {...}}}
//   port: {"name", "role", "shape": [1, -1, 2], "dims": "[1,N,2]", "dtype": "float32", "required": true}
// Keys are those of sam_contract_name() ("sam", "sam2"), as /api/info's sam.contract.
std::string sam_contract_json();

}  // namespace aff
