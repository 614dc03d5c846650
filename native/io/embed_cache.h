// embed_cache.h - SAM / SAM 2 image embeddings on disk, so that the expensive encoder runs once per image
// and model (ref: docs/reference/sam-onnx.md "How the good tools run it").
//
//   CACHE/<model-hash>/<image-hash>.emb      (format: docs/formats.md "Embedding cache, version 1")
//
//   std::string dir = aff::native::path_join(cache, *aff::native::embed_model_hash("enc.onnx"));
//   std::string file = aff::native::embed_cache_file(dir, aff::native::embed_image_hash(rgb, w, h));
//   aff::result<aff::native::sam_embedding> e = aff::native::embed_read(file);   // or compute + embed_write
//
// Keys: the model hash covers the encoder file's bytes (the embedding depends on nothing else); the
// image hash covers the image size and its decoded 8-bit RGB pixels (so a file's re-encoding to the same
// pixels shares the entry). Both are 128-bit, written as 32 lowercase hex digits (two XXH64 passes with
// different seeds; ref: the XXH64 algorithm specification, Yann Collet). A cache key is not a security
// boundary: do not share a cache folder with people you do not trust.
//
// Files are written atomically (files.h) and read back with every field checked: a truncated,
// mis-sized or bit-flipped file is an error (parse_error), never a wrong embedding. A file written by a
// newer version is `unsupported`.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "aff/geometry.h"
#include "aff/sam.h"
#include "aff/status.h"

namespace aff::native {

inline constexpr uint32_t embed_format_version = 1;

struct sam_embedding_tensor {
    std::string name;            // the encoder output's name (= the decoder input it feeds)
    std::vector<int64_t> shape;  // all dims known (>= 1)
    std::vector<float> data;     // row-major, product(shape) values
};

struct sam_embedding {
    sam_contract contract = sam_contract::sam2;
    extent image;                        // the ORIGINAL image size it was computed for
    std::string model_hash, image_hash;  // the keys (32 hex digits each); "" when not known
    std::vector<sam_embedding_tensor> tensors;
};

// Product of the dims (0 for an empty shape).
int64_t shape_count(const std::vector<int64_t>& shape);
// "[1,256,64,64]"
std::string shape_string(const std::vector<int64_t>& shape);

// XXH64 of bytes (exposed for its test vectors), and a streaming form for files and compound keys.
uint64_t xxh64(const void* data, size_t size, uint64_t seed = 0);
class xxh64_stream {
public:
    explicit xxh64_stream(uint64_t seed = 0);
    void update(const void* data, size_t size);
    uint64_t digest() const;

private:
    uint64_t v_[4];
    uint64_t seed_, total_ = 0;
    unsigned char buf_[32];
    size_t used_ = 0;
};
// 128-bit content hash of bytes, 32 hex digits.
std::string hash128_hex(const void* data, size_t size);
// The image key: the width, the height and the RGB pixels (3 bytes a pixel, row-major).
std::string embed_image_hash(const uint8_t* rgb, int width, int height);
// The model key: the encoder file's bytes, read in chunks (io_error naming the file when unreadable).
result<std::string> embed_model_hash(const std::string& encoder_path);

// DIR/<image-hash>.emb, DIR being CACHE/<model-hash>.
std::string embed_cache_file(const std::string& model_dir, const std::string& image_hash);

std::string embed_serialize(const sam_embedding& e);
// parse_error (with `field` naming the part) for anything malformed, unsupported for a newer version.
result<sam_embedding> embed_parse(std::string_view bytes);

// Reads and parses; errors carry the file.
result<sam_embedding> embed_read(const std::string& path);
// Creates the folder if needed and writes atomically.
status embed_write(const std::string& path, const sam_embedding& e);

}  // namespace aff::native
