// safetensors.h - the header of a .safetensors file and a sharded model.safetensors.index.json, parsed
// from bytes (no file access here: the native layer reads or maps the file and hands over the bytes).
//
// ref: huggingface/safetensors README "Format" and safetensors/src/tensor.rs (the validator). A file is
// 8 bytes of little-endian u64 N, then N bytes of UTF-8 JSON (starting with '{', possibly right-padded
// with spaces), then the raw buffer. Each tensor entry names a dtype, a shape and [begin, end) byte
// offsets relative to the buffer; together the entries must tile the buffer exactly (no hole, no
// overlap) and each entry's byte count must equal its element count times the dtype size.
//
//   aff::result<aff::st_header> h = aff::st_header_parse(first_bytes, file_size, "model.safetensors");
//   if (!h) report(h.error());                       // error names the file and the tensor (field)
//   const aff::st_tensor* t = aff::st_find(*h, "model.norm.weight");
//   // the tensor's bytes are at file offset h->data_start + t->begin, t->end - t->begin bytes long
//
//   aff::result<aff::st_index> ix = aff::st_index_parse(json_text, "model.safetensors.index.json");
//   // ix->weight_map: tensor name -> shard file name; ix->shards: the distinct shard names, sorted
//
// Conventions: shapes are int64 (a 0-d tensor has an empty shape, one element); `header_bytes` is how
// many leading bytes st_header_parse needs (8 + N), st_header_length reads N from the first 8 bytes.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "aff/status.h"

namespace aff {

enum class st_dtype { bool_, u8, i8, i16, u16, f16, bf16, i32, u32, f32, f64, i64, u64, f8_e4m3, f8_e5m2, other };

struct st_tensor {
    std::string name;
    st_dtype dtype = st_dtype::other;
    std::string dtype_name;       // as written in the file ("BF16")
    std::vector<int64_t> shape;
    uint64_t begin = 0, end = 0;  // byte offsets relative to the data buffer, end exclusive
    int64_t numel() const;
};

struct st_header {
    std::string file;                               // for messages
    uint64_t header_size = 0;                       // N
    uint64_t data_start = 0;                        // 8 + N: file offset of the buffer
    uint64_t data_size = 0;                         // file size - data_start
    std::vector<st_tensor> tensors;                 // in file order of offsets
    std::map<std::string, std::string> metadata;    // "__metadata__"
};

struct st_index {
    std::string file;
    uint64_t total_size = 0;                        // metadata.total_size (0 when absent)
    std::map<std::string, std::string> weight_map;  // tensor -> shard file (relative to the index's folder)
    std::vector<std::string> shards;                // distinct shard names, sorted
};

// ref: safetensors/src/tensor.rs MAX_HEADER_SIZE.
inline constexpr uint64_t st_max_header_size = 100000000;

// Size in bytes of one element; 0 for dtypes this reader does not size (sub-byte F4/F6 and unknown).
size_t st_dtype_size(st_dtype d);
const char* st_dtype_string(st_dtype d);  // "BF16", ...

// Reads N from the first 8 bytes (needs at least 8 bytes) and checks it against the limit and the
// file size.
result<uint64_t> st_header_length(std::string_view first8, uint64_t file_size, const std::string& file);
// Parses the header. `bytes` holds at least the first 8 + N bytes of the file; `file_size` is the whole
// file's size (to check the offsets against the buffer).
result<st_header> st_header_parse(std::string_view bytes, uint64_t file_size, const std::string& file);
const st_tensor* st_find(const st_header& h, std::string_view name);

result<st_index> st_index_parse(std::string_view json_text, const std::string& file);

}  // namespace aff
