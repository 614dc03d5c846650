// Tests of sam_contract.h: the SAM / SAM 2 encoder and decoder I/O table and its JSON. Expected names,
// shapes and roles are transcribed by hand from docs/reference/sam-onnx.md ("SAM (v1) decoder: the
// official export", "SAM (v1) encoder", "SAM 2 / 2.1"), not read from the table under test.
#include "aff/sam_contract.h"

#include <algorithm>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "check.h"

using aff::sam_contract;
using aff::sam_role;

namespace {

struct want_port {
    std::string name;
    std::string role;
    std::vector<int64_t> shape;
    bool required;
};

// The reference's tables, with the role each row's "what it holds" describes.
const std::vector<want_port> kSam1DecoderIn = {{"image_embeddings", "embedding", {1, 256, 64, 64}, true},
                                               {"point_coords", "points", {1, -1, 2}, true},
                                               {"point_labels", "labels", {1, -1}, true},
                                               {"mask_input", "prev_mask", {1, 1, 256, 256}, true},
                                               {"has_mask_input", "has_prev_mask", {1}, true},
                                               {"orig_im_size", "image_size", {2}, true}};
const std::vector<want_port> kSam1DecoderOut = {{"iou_predictions", "scores", {1, -1}, true},
                                                {"low_res_masks", "low_res", {1, -1, 256, 256}, true},
                                                {"masks", "full_res", {1, -1, -1, -1}, false}};
const std::vector<want_port> kSam2DecoderIn = {{"image_embed", "embedding", {1, 256, 64, 64}, true},
                                               {"high_res_feats_0", "embedding", {1, 32, 256, 256}, true},
                                               {"high_res_feats_1", "embedding", {1, 64, 128, 128}, true},
                                               {"point_coords", "points", {-1, -1, 2}, true},
                                               {"point_labels", "labels", {-1, -1}, true},
                                               {"mask_input", "prev_mask", {-1, 1, 256, 256}, true},
                                               {"has_mask_input", "has_prev_mask", {1}, true}};
const std::vector<want_port> kSam2DecoderOut = {{"masks", "low_res", {-1, -1, 256, 256}, true},
                                                {"iou_predictions", "scores", {-1, -1}, true}};
const std::vector<want_port> kSam1EncoderIn = {{"input_image", "image", {-1, -1, 3}, true}};
const std::vector<want_port> kSam1EncoderOut = {{"image_embeddings", "embedding", {1, 256, 64, 64}, true}};
const std::vector<want_port> kSam2EncoderIn = {{"image", "image", {1, 3, 1024, 1024}, true}};
const std::vector<want_port> kSam2EncoderOut = {{"high_res_feats_0", "embedding", {1, 32, 256, 256}, true},
                                                {"high_res_feats_1", "embedding", {1, 64, 128, 128}, true},
                                                {"image_embed", "embedding", {1, 256, 64, 64}, true}};

void check_ports(const std::vector<aff::sam_port>& have, const std::vector<want_port>& want) {
    CHECK_EQ(have.size(), want.size());
    for (size_t i = 0; i < have.size() && i < want.size(); ++i) {
        CHECK_EQ(std::string(have[i].name), want[i].name);
        CHECK_EQ(std::string(aff::sam_role_name(have[i].role)), want[i].role);
        CHECK(have[i].shape == want[i].shape);
        CHECK_EQ(have[i].required, want[i].required);
        CHECK_EQ(std::string(have[i].dtype), "float32");  // "Every input is float32"
        // dims spells the same rank
        const std::string dims = have[i].dims;
        CHECK_EQ(size_t(std::count(dims.begin(), dims.end(), ',')) + 1, want[i].shape.size());
    }
}

void check_json_ports(const nlohmann::json& have, const std::vector<want_port>& want) {
    CHECK(have.is_array());
    CHECK_EQ(have.size(), want.size());
    for (size_t i = 0; i < have.size() && i < want.size(); ++i) {
        CHECK_EQ(have[i].value("name", ""), want[i].name);
        CHECK_EQ(have[i].value("role", ""), want[i].role);
        CHECK(have[i]["shape"].get<std::vector<int64_t>>() == want[i].shape);
        CHECK_EQ(have[i].value("required", !want[i].required), want[i].required);
        CHECK_EQ(have[i].value("dtype", ""), "float32");
    }
}

}  // namespace

TEST(sam_contract_decoders_follow_the_reference) {
    check_ports(aff::sam_decoder_contract(sam_contract::sam1).inputs, kSam1DecoderIn);
    check_ports(aff::sam_decoder_contract(sam_contract::sam1).outputs, kSam1DecoderOut);
    check_ports(aff::sam_decoder_contract(sam_contract::sam2).inputs, kSam2DecoderIn);
    check_ports(aff::sam_decoder_contract(sam_contract::sam2).outputs, kSam2DecoderOut);
}

TEST(sam_contract_encoders_follow_the_reference) {
    check_ports(aff::sam_encoder_contract(sam_contract::sam1).inputs, kSam1EncoderIn);
    check_ports(aff::sam_encoder_contract(sam_contract::sam1).outputs, kSam1EncoderOut);
    check_ports(aff::sam_encoder_contract(sam_contract::sam2).inputs, kSam2EncoderIn);
    check_ports(aff::sam_encoder_contract(sam_contract::sam2).outputs, kSam2EncoderOut);
    // SAM 1 without preprocessing: input_image [1, 3, 1024, 1024] (sam.h sam1_nchw)
    const aff::sam_port& nchw = aff::sam1_encoder_nchw_input();
    CHECK_EQ(std::string(nchw.name), "input_image");
    CHECK(nchw.shape == (std::vector<int64_t>{1, 3, 1024, 1024}));
    // Each encoder output is a decoder input of the same name.
    for (sam_contract c : {sam_contract::sam1, sam_contract::sam2})
        for (const aff::sam_port& p : aff::sam_encoder_contract(c).outputs) {
            const aff::sam_port* d = aff::sam_port_named(aff::sam_decoder_contract(c).inputs, p.name);
            CHECK(d != nullptr);
            if (d) CHECK(d->shape == p.shape);
        }
}

TEST(sam_contract_lookups) {
    const auto& d1 = aff::sam_decoder_contract(sam_contract::sam1);
    const auto& d2 = aff::sam_decoder_contract(sam_contract::sam2);
    // Which output holds the 256 x 256 logits differs: SAM 1 low_res_masks, SAM 2 masks.
    CHECK_EQ(std::string(aff::sam_port_find(d1.outputs, sam_role::low_res)->name), "low_res_masks");
    CHECK_EQ(std::string(aff::sam_port_find(d2.outputs, sam_role::low_res)->name), "masks");
    CHECK_EQ(std::string(aff::sam_port_find(d1.outputs, sam_role::full_res)->name), "masks");
    CHECK(aff::sam_port_find(d2.outputs, sam_role::full_res) == nullptr);
    CHECK(aff::sam_port_find(d2.inputs, sam_role::image_size) == nullptr);  // no orig_im_size in SAM 2
    CHECK_EQ(aff::sam_port_named(d1.inputs, "orig_im_size")->role, sam_role::image_size);
    CHECK(aff::sam_port_named(d1.inputs, "image_embed") == nullptr);
    CHECK(aff::sam_port_named(d2.inputs, "") == nullptr);
    CHECK_EQ(std::string(d1.what), "SAM decoder");
    CHECK_EQ(std::string(d2.what), "SAM 2 decoder");
    // No role name is a tensor name (hosts that feed by role spell no graph name).
    for (sam_contract c : {sam_contract::sam1, sam_contract::sam2})
        for (const auto* t : {&aff::sam_decoder_contract(c), &aff::sam_encoder_contract(c)})
            for (const auto* ports : {&t->inputs, &t->outputs})
                for (const aff::sam_port& p : *ports)
                    for (const aff::sam_port& q : d1.inputs)
                        CHECK(std::string(aff::sam_role_name(p.role)) != q.name);
}

TEST(sam_contract_json_is_the_table) {
    const nlohmann::json j = nlohmann::json::parse(aff::sam_contract_json(), nullptr, false);
    CHECK(!j.is_discarded());
    if (j.is_discarded()) return;
    CHECK_EQ(j.value("format", ""), "affordance-sam-contract");
    CHECK_EQ(j.value("version", 0), 1);
    CHECK_EQ(j.value("low_res", 0), 256);
    CHECK_EQ(j["contracts"].size(), size_t(2));
    check_json_ports(j["contracts"]["sam"]["decoder"]["inputs"], kSam1DecoderIn);
    check_json_ports(j["contracts"]["sam"]["decoder"]["outputs"], kSam1DecoderOut);
    check_json_ports(j["contracts"]["sam2"]["decoder"]["inputs"], kSam2DecoderIn);
    check_json_ports(j["contracts"]["sam2"]["decoder"]["outputs"], kSam2DecoderOut);
    check_json_ports(j["contracts"]["sam"]["encoder"]["inputs"], kSam1EncoderIn);
    check_json_ports(j["contracts"]["sam2"]["encoder"]["outputs"], kSam2EncoderOut);
    CHECK_EQ(j["contracts"]["sam2"]["decoder"].value("what", ""), "SAM 2 decoder");
    CHECK_EQ(j["contracts"]["sam2"]["decoder"]["inputs"][3].value("dims", ""), "[B,N,2]");
}

AFF_TEST_MAIN()
