// engine.qwen_config: config.json in the hub layout (Qwen/Qwen2.5-VL-7B-Instruct's values, ref: its hub
// config.json) and in the nested layout transformers >= 4.53 writes; refusals name the file and field.
// Parameter counts: 8.292 B (7B) and 3.755 B (3B, tied), as computed from the published tensor shapes.
#include <string>

#include "aff/qwen_config.h"
#include "check.h"

namespace {

const char* k_vision_7b = R"("vision_config":{"depth":32,"hidden_act":"silu","hidden_size":1280,"intermediate_size":3420,
  "num_heads":16,"in_chans":3,"out_hidden_size":3584,"patch_size":14,"spatial_merge_size":2,"spatial_patch_size":14,
  "window_size":112,"fullatt_block_indexes":[7,15,23,31],"tokens_per_second":2,"temporal_patch_size":2})";

std::string hub_7b(const std::string& extra = "") {
    return std::string(R"({"architectures":["Qwen2_5_VLForConditionalGeneration"],"model_type":"qwen2_5_vl",
  "bos_token_id":151643,"eos_token_id":151645,"vision_start_token_id":151652,"vision_end_token_id":151653,
  "vision_token_id":151654,"image_token_id":151655,"video_token_id":151656,"hidden_act":"silu","hidden_size":3584,
  "initializer_range":0.02,"intermediate_size":18944,"max_position_embeddings":128000,"max_window_layers":28,
  "num_attention_heads":28,"num_hidden_layers":28,"num_key_value_heads":4,"rms_norm_eps":1e-06,"rope_theta":1000000.0,
  "sliding_window":32768,"tie_word_embeddings":false,"torch_dtype":"bfloat16","transformers_version":"4.41.2",
  "use_cache":true,"use_sliding_window":false,)") +
           k_vision_7b + R"(,"rope_scaling":{"type":"mrope","mrope_section":[16,24,24]},"vocab_size":152064)" +
           extra + "}";
}

}  // namespace

TEST(hub_7b_config) {
    auto c = aff::qwen_config_parse(hub_7b(), "7b/config.json");
    REQUIRE(c.has_value());
    CHECK_EQ(c->hidden_size, int64_t(3584));
    CHECK_EQ(c->head_dim, int64_t(128));
    CHECK_EQ(c->num_key_value_heads, int64_t(4));
    CHECK_EQ(c->vocab_size, int64_t(152064));
    CHECK_EQ(c->mrope_section.size(), size_t(3));
    CHECK_EQ(c->mrope_section[1], int64_t(24));
    CHECK(!c->tie_word_embeddings);
    CHECK_EQ(c->eos_token_ids.size(), size_t(1));
    CHECK_EQ(c->eos_token_ids[0], int64_t(151645));
    CHECK_EQ(c->image_token_id, int64_t(151655));
    CHECK_EQ(c->vision.depth, int64_t(32));
    CHECK_EQ(c->vision.head_dim(), int64_t(80));
    CHECK_EQ(c->vision.fullatt_block_indexes.size(), size_t(4));
    CHECK_EQ(c->vision.fullatt_block_indexes[3], int64_t(31));
    CHECK_EQ(c->architecture, std::string("Qwen2_5_VLForConditionalGeneration"));
    CHECK_NEAR(double(aff::qwen_config_param_count(*c)) / 1e9, 8.292, 0.0005);
}

TEST(the_3b_is_tied) {
    std::string s = R"({"model_type":"qwen2_5_vl","hidden_size":2048,"intermediate_size":11008,"num_hidden_layers":36,
      "num_attention_heads":16,"num_key_value_heads":2,"vocab_size":151936,"tie_word_embeddings":true,
      "image_token_id":151655,"vision_start_token_id":151652,"eos_token_id":151645,
      "rope_scaling":{"type":"mrope","mrope_section":[16,24,24]},
      "vision_config":{"depth":32,"hidden_size":1280,"intermediate_size":3420,"num_heads":16,"in_chans":3,
      "out_hidden_size":2048,"fullatt_block_indexes":[7,15,23,31]}})";
    auto c = aff::qwen_config_parse(s, "3b/config.json");
    REQUIRE(c.has_value());
    CHECK(c->tie_word_embeddings);
    CHECK_NEAR(double(aff::qwen_config_param_count(*c)) / 1e9, 3.755, 0.0005);
}

TEST(nested_text_config_and_new_spellings) {
    std::string s = R"({"model_type":"qwen2_5_vl","image_token_id":9,"vision_start_token_id":7,
      "text_config":{"model_type":"qwen2_5_vl_text","hidden_size":64,"intermediate_size":128,"num_hidden_layers":2,
      "num_attention_heads":4,"num_key_value_heads":2,"vocab_size":608,"eos_token_id":[580,578],
      "rope_scaling":{"mrope_section":[2,3,3],"rope_type":"default","type":"default"},"tie_word_embeddings":true},
      "vision_config":{"depth":4,"hidden_size":64,"intermediate_size":96,"num_heads":4,"in_channels":3,
      "out_hidden_size":64,"fullatt_block_indexes":[1,3]}})";
    auto c = aff::qwen_config_parse(s, "tiny/config.json");
    REQUIRE(c.has_value());
    CHECK_EQ(c->hidden_size, int64_t(64));
    CHECK_EQ(c->head_dim, int64_t(16));
    CHECK_EQ(c->eos_token_ids.size(), size_t(2));
    CHECK_EQ(c->eos_token_ids[1], int64_t(578));
    CHECK_EQ(c->mrope_section[0], int64_t(2));
    CHECK_EQ(c->vision.in_channels, int64_t(3));
    CHECK(c->tie_word_embeddings);
}

TEST(unknown_model_type_is_refused) {
    std::string s = hub_7b();
    s.replace(s.find("qwen2_5_vl"), 10, "llama");
    auto c = aff::qwen_config_parse(s, "m/config.json");
    REQUIRE(!c.has_value());
    CHECK(c.error().code == aff::errc::unsupported);
    CHECK_EQ(c.error().file, std::string("m/config.json"));
    CHECK_EQ(c.error().field, std::string("model_type"));
    CHECK(c.error().message.find("llama") != std::string::npos);
}

TEST(bad_fields_are_named) {
    auto a = aff::qwen_config_parse(hub_7b(R"(,"x":1)").replace(hub_7b().find("\"hidden_size\":3584"), 18,
                                                               "\"hidden_size\":\"big\""),
                                    "m/config.json");
    REQUIRE(!a.has_value());
    CHECK_EQ(a.error().field, std::string("hidden_size"));
    std::string s = hub_7b();
    s.replace(s.find("[16,24,24]"), 10, "[16,24,20]");  // sums to 60, head_dim / 2 is 64
    auto b = aff::qwen_config_parse(s, "m/config.json");
    REQUIRE(!b.has_value());
    CHECK_EQ(b.error().field, std::string("rope_scaling.mrope_section"));
    std::string v = hub_7b();
    v.replace(v.find("\"out_hidden_size\":3584"), 22, "\"out_hidden_size\":2048");
    auto d = aff::qwen_config_parse(v, "m/config.json");
    REQUIRE(!d.has_value());
    CHECK_EQ(d.error().field, std::string("vision_config.out_hidden_size"));
    auto e = aff::qwen_config_parse("{\"model_type\": ", "m/config.json");
    REQUIRE(!e.has_value());
    CHECK(e.error().code == aff::errc::parse_error);
    CHECK_EQ(e.error().file, std::string("m/config.json"));
}

TEST(generation_config) {
    auto g = aff::qwen_generation_config_parse(R"({"bos_token_id":151643,"pad_token_id":151643,"do_sample":true,
      "eos_token_id":[151645,151643],"repetition_penalty":1.05,"temperature":0.1,"top_p":0.001,"top_k":1})",
                                               "g.json");
    REQUIRE(g.has_value());
    CHECK_EQ(g->eos_token_ids.size(), size_t(2));
    CHECK_EQ(g->eos_token_ids[0], int64_t(151645));
    CHECK_EQ(g->pad_token_id, int64_t(151643));
    CHECK_EQ(g->top_k, int64_t(1));
    CHECK_NEAR(g->top_p, 0.001, 1e-12);
    auto bad = aff::qwen_generation_config_parse(R"({"eos_token_id":"x"})", "g.json");
    REQUIRE(!bad.has_value());
    CHECK_EQ(bad.error().field, std::string("eos_token_id"));
}

AFF_TEST_MAIN()
