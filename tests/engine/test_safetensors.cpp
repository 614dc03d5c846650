// engine.safetensors: headers and shard indexes built here byte by byte (the format: u64 little-endian
// length, JSON, buffer; ref: huggingface/safetensors README "Format"); expected values by hand.
#include <cstring>
#include <string>

#include "aff/safetensors.h"
#include "check.h"

namespace {

// 8-byte little-endian length + header + `data_bytes` zero bytes.
std::string make_file(const std::string& header, size_t data_bytes) {
    std::string s(8, '\0');
    uint64_t n = header.size();
    for (int i = 0; i < 8; ++i) s[size_t(i)] = char((n >> (8 * i)) & 0xff);
    return s + header + std::string(data_bytes, '\0');
}

aff::result<aff::st_header> parse(const std::string& header, size_t data_bytes) {
    std::string f = make_file(header, data_bytes);
    return aff::st_header_parse(f, f.size(), "m.safetensors");
}

}  // namespace

TEST(parses_two_tensors_and_metadata) {
    // a: F32 [2, 3] = 24 bytes at [0, 24); b: BF16 [4] = 8 bytes at [24, 32); padded with spaces
    std::string h = R"({"b":{"dtype":"BF16","shape":[4],"data_offsets":[24,32]},)"
                    R"("a":{"dtype":"F32","shape":[2,3],"data_offsets":[0,24]},"__metadata__":{"format":"pt"}}    )";
    auto r = parse(h, 32);
    REQUIRE(r.has_value());
    CHECK_EQ(r->header_size, uint64_t(h.size()));
    CHECK_EQ(r->data_start, uint64_t(8 + h.size()));
    CHECK_EQ(r->tensors.size(), size_t(2));
    CHECK_EQ(r->tensors[0].name, std::string("a"));  // sorted by offset
    CHECK_EQ(r->tensors[0].numel(), int64_t(6));
    CHECK(r->tensors[1].dtype == aff::st_dtype::bf16);
    CHECK_EQ(r->metadata.at("format"), std::string("pt"));
    const aff::st_tensor* b = aff::st_find(*r, "b");
    REQUIRE(b != nullptr);
    CHECK_EQ(b->begin, uint64_t(24));
    CHECK_EQ(aff::st_dtype_size(aff::st_dtype::bf16), size_t(2));
}

TEST(zero_dim_and_empty_tensors) {
    // scalar F64: shape [] -> 1 element, 8 bytes; empty [0, 5] F32: 0 bytes
    auto r = parse(R"({"s":{"dtype":"F64","shape":[],"data_offsets":[0,8]},"e":{"dtype":"F32","shape":[0,5],"data_offsets":[8,8]}})", 8);
    REQUIRE(r.has_value());
    CHECK_EQ(aff::st_find(*r, "s")->numel(), int64_t(1));
    CHECK_EQ(aff::st_find(*r, "e")->numel(), int64_t(0));
}

TEST(size_must_match_shape_and_dtype) {
    auto r = parse(R"({"w":{"dtype":"F32","shape":[3],"data_offsets":[0,8]}})", 8);  // 3 x 4 = 12, not 8
    REQUIRE(!r.has_value());
    CHECK(r.error().code == aff::errc::size_mismatch);
    CHECK_EQ(r.error().file, std::string("m.safetensors"));
    CHECK_EQ(r.error().field, std::string("w.data_offsets"));
}

TEST(overlap_and_hole_are_refused) {
    auto o = parse(R"({"a":{"dtype":"U8","shape":[4],"data_offsets":[0,4]},"b":{"dtype":"U8","shape":[4],"data_offsets":[2,6]}})", 6);
    REQUIRE(!o.has_value());
    CHECK(o.error().message.find("overlaps") != std::string::npos);
    CHECK_EQ(o.error().field, std::string("b.data_offsets"));
    auto h = parse(R"({"a":{"dtype":"U8","shape":[4],"data_offsets":[0,4]},"b":{"dtype":"U8","shape":[2],"data_offsets":[6,8]}})", 8);
    REQUIRE(!h.has_value());
    CHECK(h.error().message.find("hole") != std::string::npos);
    auto t = parse(R"({"a":{"dtype":"U8","shape":[4],"data_offsets":[0,4]}})", 6);  // 2 trailing bytes
    REQUIRE(!t.has_value());
    CHECK(t.error().message.find("trailing") != std::string::npos);
}

TEST(truncated_and_oversized_headers) {
    auto past = parse(R"({"a":{"dtype":"U8","shape":[8],"data_offsets":[0,8]}})", 4);
    REQUIRE(!past.has_value());
    CHECK(past.error().message.find("truncated") != std::string::npos);
    std::string f(8, '\0');
    f[4] = 1;  // N = 2^32 > 100,000,000
    auto big = aff::st_header_length(f, uint64_t(1) << 40, "x.safetensors");
    REQUIRE(!big.has_value());
    CHECK(big.error().message.find("100000000") != std::string::npos);
    auto tiny = aff::st_header_length("abc", 3, "x.safetensors");
    CHECK(!tiny.has_value());
    auto notobj = parse("[1,2]", 0);
    CHECK(!notobj.has_value());
}

TEST(unknown_dtype_names_the_tensor) {
    auto r = parse(R"({"w":{"dtype":"F12","shape":[1],"data_offsets":[0,2]}})", 2);
    REQUIRE(!r.has_value());
    CHECK_EQ(r.error().field, std::string("w.dtype"));
}

TEST(index_lists_the_shards) {
    auto ix = aff::st_index_parse(R"({"metadata":{"total_size":96},"weight_map":{"a":"model-00002-of-00002.safetensors",)"
                                  R"("b":"model-00001-of-00002.safetensors","c":"model-00001-of-00002.safetensors"}})",
                                  "model.safetensors.index.json");
    REQUIRE(ix.has_value());
    CHECK_EQ(ix->total_size, uint64_t(96));
    CHECK_EQ(ix->shards.size(), size_t(2));
    CHECK_EQ(ix->shards[0], std::string("model-00001-of-00002.safetensors"));
    CHECK_EQ(ix->weight_map.at("a"), std::string("model-00002-of-00002.safetensors"));
    auto bad = aff::st_index_parse(R"({"weight_map":{"a":"../etc/passwd"}})", "i.json");
    REQUIRE(!bad.has_value());
    CHECK_EQ(bad.error().field, std::string("weight_map.a"));
    auto none = aff::st_index_parse(R"({"metadata":{}})", "i.json");
    REQUIRE(!none.has_value());
    CHECK_EQ(none.error().field, std::string("weight_map"));
}

AFF_TEST_MAIN()
