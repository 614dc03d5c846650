// sam_contract.cpp - the table of sam_contract.h (ref: docs/reference/sam-onnx.md).
#include "aff/sam_contract.h"

#include <nlohmann/json.hpp>

namespace aff {

namespace {

const char* kHintSam1 =
    "use a SAM encoder exported by samexporter (input_image HxWx3) with the official segment-anything "
    "decoder export, and give the encoder first";
const char* kHintSam2 =
    "use a SAM 2 / 2.1 encoder/decoder pair exported by samexporter (vietanhdev/samexporter), and give the "
    "encoder first";

const sam_io_contract& sam1_encoder() {
    static const sam_io_contract c{
        "SAM encoder",
        kHintSam1,
        {{"input_image", sam_role::image, {-1, -1, 3}, "[h,w,3]"}},
        {{"image_embeddings", sam_role::embedding, {1, 256, 64, 64}, "[1,256,64,64]"}}};
    return c;
}

const sam_io_contract& sam2_encoder() {
    static const sam_io_contract c{
        "SAM 2 encoder",
        kHintSam2,
        {{"image", sam_role::image, {1, 3, 1024, 1024}, "[1,3,1024,1024]"}},
        {{"high_res_feats_0", sam_role::embedding, {1, 32, 256, 256}, "[1,32,256,256]"},
         {"high_res_feats_1", sam_role::embedding, {1, 64, 128, 128}, "[1,64,128,128]"},
         {"image_embed", sam_role::embedding, {1, 256, 64, 64}, "[1,256,64,64]"}}};
    return c;
}

const sam_io_contract& sam1_decoder() {
    static const sam_io_contract c{
        "SAM decoder",
        kHintSam1,
        {{"image_embeddings", sam_role::embedding, {1, 256, 64, 64}, "[1,256,64,64]"},
         {"point_coords", sam_role::points, {1, -1, 2}, "[1,N,2]"},
         {"point_labels", sam_role::labels, {1, -1}, "[1,N]"},
         {"mask_input", sam_role::prev_mask, {1, 1, 256, 256}, "[1,1,256,256]"},
         {"has_mask_input", sam_role::has_prev_mask, {1}, "[1]"},
         {"orig_im_size", sam_role::image_size, {2}, "[2]"}},
        {{"iou_predictions", sam_role::scores, {1, -1}, "[1,C]"},
         {"low_res_masks", sam_role::low_res, {1, -1, 256, 256}, "[1,C,256,256]"},
         {"masks", sam_role::full_res, {1, -1, -1, -1}, "[1,C,H,W]", false}}};
    return c;
}

const sam_io_contract& sam2_decoder() {
    static const sam_io_contract c{
        "SAM 2 decoder",
        kHintSam2,
        {{"image_embed", sam_role::embedding, {1, 256, 64, 64}, "[1,256,64,64]"},
         {"high_res_feats_0", sam_role::embedding, {1, 32, 256, 256}, "[1,32,256,256]"},
         {"high_res_feats_1", sam_role::embedding, {1, 64, 128, 128}, "[1,64,128,128]"},
         {"point_coords", sam_role::points, {-1, -1, 2}, "[B,N,2]"},
         {"point_labels", sam_role::labels, {-1, -1}, "[B,N]"},
         {"mask_input", sam_role::prev_mask, {-1, 1, 256, 256}, "[B,1,256,256]"},
         {"has_mask_input", sam_role::has_prev_mask, {1}, "[1]"}},
        {{"masks", sam_role::low_res, {-1, -1, 256, 256}, "[B,C,256,256]"},
         {"iou_predictions", sam_role::scores, {-1, -1}, "[B,C]"}}};
    return c;
}

nlohmann::json port_json(const sam_port& p) {
    return {{"name", p.name},   {"role", sam_role_name(p.role)}, {"shape", p.shape}, {"dims", p.dims},
            {"dtype", p.dtype}, {"required", p.required}};
}

nlohmann::json contract_json(const sam_io_contract& c) {
    nlohmann::json in = nlohmann::json::array(), out = nlohmann::json::array();
    for (const sam_port& p : c.inputs) in.push_back(port_json(p));
    for (const sam_port& p : c.outputs) out.push_back(port_json(p));
    return {{"what", c.what}, {"hint", c.hint}, {"inputs", in}, {"outputs", out}};
}

}  // namespace

const char* sam_role_name(sam_role r) {
    switch (r) {
        case sam_role::image:
            return "image";
        case sam_role::embedding:
            return "embedding";
        case sam_role::points:
            return "points";
        case sam_role::labels:
            return "labels";
        case sam_role::prev_mask:
            return "prev_mask";
        case sam_role::has_prev_mask:
            return "has_prev_mask";
        case sam_role::image_size:
            return "image_size";
        case sam_role::scores:
            return "scores";
        case sam_role::low_res:
            return "low_res";
        case sam_role::full_res:
            return "full_res";
    }
    return "?";
}

const sam_io_contract& sam_encoder_contract(sam_contract c) {
    return c == sam_contract::sam1 ? sam1_encoder() : sam2_encoder();
}

const sam_io_contract& sam_decoder_contract(sam_contract c) {
    return c == sam_contract::sam1 ? sam1_decoder() : sam2_decoder();
}

const sam_port& sam1_encoder_nchw_input() {
    static const sam_port p{"input_image", sam_role::image, {1, 3, 1024, 1024}, "[1,3,1024,1024]"};
    return p;
}

const sam_port* sam_port_find(const std::vector<sam_port>& ports, sam_role r) {
    for (const sam_port& p : ports)
        if (p.role == r) return &p;
    return nullptr;
}

const sam_port* sam_port_named(const std::vector<sam_port>& ports, std::string_view name) {
    for (const sam_port& p : ports)
        if (name == p.name) return &p;
    return nullptr;
}

std::string sam_contract_json() {
    nlohmann::json contracts = nlohmann::json::object();
    for (sam_contract c : {sam_contract::sam1, sam_contract::sam2})
        contracts[sam_contract_name(c)] = {{"encoder", contract_json(sam_encoder_contract(c))},
                                           {"decoder", contract_json(sam_decoder_contract(c))}};
    nlohmann::json j = {{"format", "affordance-sam-contract"},
                        {"version", 1},
                        {"low_res", sam_low_res},
                        {"contracts", contracts}};
    return j.dump(2) + "\n";
}

}  // namespace aff
