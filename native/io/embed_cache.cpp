// embed_cache.cpp - the embedding cache files and their keys (embed_cache.h; format: docs/formats.md).
#include "io/embed_cache.h"

#include <algorithm>
#include <cassert>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include "io/files.h"

namespace aff::native {

// ---- XXH64 ----------------------------------------------------------------------------------------
// ref: the XXH64 algorithm specification (github.com/Cyan4973/xxHash doc/xxhash_spec.md): the five
// primes, the 32-byte stripe of four lanes, the merge and the avalanche, implemented from the text.

namespace {

constexpr uint64_t P1 = 0x9E3779B185EBCA87ULL;
constexpr uint64_t P2 = 0xC2B2AE3D27D4EB4FULL;
constexpr uint64_t P3 = 0x165667B19E3779F9ULL;
constexpr uint64_t P4 = 0x85EBCA77C2B2AE63ULL;
constexpr uint64_t P5 = 0x27D4EB2F165667C5ULL;
constexpr uint64_t kSecondSeed = 0x9E3779B97F4A7C15ULL;

inline uint64_t rotl(uint64_t x, int r) {
    return (x << r) | (x >> (64 - r));
}
inline uint64_t read64(const unsigned char* p) {
    uint64_t v = 0;
    for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
    return v;
}
inline uint32_t read32(const unsigned char* p) {
    return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}
inline uint64_t xround(uint64_t acc, uint64_t lane) {
    acc += lane * P2;
    acc = rotl(acc, 31);
    return acc * P1;
}
inline uint64_t merge(uint64_t acc, uint64_t v) {
    acc ^= xround(0, v);
    return acc * P1 + P4;
}

std::string hex64(uint64_t v) {
    char s[17];
    std::snprintf(s, sizeof s, "%016llx", static_cast<unsigned long long>(v));
    return s;
}

}  // namespace

xxh64_stream::xxh64_stream(uint64_t seed) : seed_(seed) {
    v_[0] = seed + P1 + P2;
    v_[1] = seed + P2;
    v_[2] = seed;
    v_[3] = seed - P1;
}

void xxh64_stream::update(const void* data, size_t size) {
    const unsigned char* p = static_cast<const unsigned char*>(data);
    total_ += size;
    if (used_ > 0) {
        const size_t take = std::min(size, size_t(32) - used_);
        std::memcpy(buf_ + used_, p, take);
        used_ += take;
        p += take;
        size -= take;
        if (used_ < 32) return;
        for (int i = 0; i < 4; ++i) v_[i] = xround(v_[i], read64(buf_ + 8 * i));
        used_ = 0;
    }
    while (size >= 32) {
        for (int i = 0; i < 4; ++i) v_[i] = xround(v_[i], read64(p + 8 * i));
        p += 32;
        size -= 32;
    }
    if (size > 0) {
        std::memcpy(buf_, p, size);
        used_ = size;
    }
}

uint64_t xxh64_stream::digest() const {
    uint64_t acc;
    if (total_ >= 32) {
        acc = rotl(v_[0], 1) + rotl(v_[1], 7) + rotl(v_[2], 12) + rotl(v_[3], 18);
        for (int i = 0; i < 4; ++i) acc = merge(acc, v_[i]);
    } else {
        acc = seed_ + P5;
    }
    acc += total_;
    const unsigned char* p = buf_;
    size_t left = used_;
    while (left >= 8) {
        acc ^= xround(0, read64(p));
        acc = rotl(acc, 27) * P1 + P4;
        p += 8;
        left -= 8;
    }
    if (left >= 4) {
        acc ^= uint64_t(read32(p)) * P1;
        acc = rotl(acc, 23) * P2 + P3;
        p += 4;
        left -= 4;
    }
    while (left > 0) {
        acc ^= uint64_t(*p) * P5;
        acc = rotl(acc, 11) * P1;
        ++p;
        --left;
    }
    acc ^= acc >> 33;
    acc *= P2;
    acc ^= acc >> 29;
    acc *= P3;
    acc ^= acc >> 32;
    return acc;
}

uint64_t xxh64(const void* data, size_t size, uint64_t seed) {
    xxh64_stream s(seed);
    s.update(data, size);
    return s.digest();
}

std::string hash128_hex(const void* data, size_t size) {
    return hex64(xxh64(data, size, 0)) + hex64(xxh64(data, size, kSecondSeed));
}

namespace {

void put_u32(std::string& out, uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(char((v >> (8 * i)) & 0xff));
}
void put_u64(std::string& out, uint64_t v) {
    for (int i = 0; i < 8; ++i) out.push_back(char((v >> (8 * i)) & 0xff));
}

}  // namespace

std::string embed_image_hash(const uint8_t* rgb, int width, int height) {
    std::string head = "aff-rgb8";
    put_u32(head, uint32_t(width));
    put_u32(head, uint32_t(height));
    xxh64_stream a(0), b(kSecondSeed);
    const size_t n = size_t(width > 0 ? width : 0) * size_t(height > 0 ? height : 0) * 3;
    for (xxh64_stream* s : {&a, &b}) {
        s->update(head.data(), head.size());
        if (rgb && n) s->update(rgb, n);
    }
    return hex64(a.digest()) + hex64(b.digest());
}

result<std::string> embed_model_hash(const std::string& encoder_path) {
    FILE* f = std::fopen(encoder_path.c_str(), "rb");
    if (!f) {
        error e = make_error(errc::io_error, std::string("cannot open the encoder model for reading: ") +
                                                 std::strerror(errno));
        e.file = encoder_path;
        return e;
    }
    xxh64_stream a(0), b(kSecondSeed);
    std::vector<unsigned char> buf(size_t(1) << 20);
    size_t n;
    while ((n = std::fread(buf.data(), 1, buf.size(), f)) > 0) {
        a.update(buf.data(), n);
        b.update(buf.data(), n);
    }
    const bool bad = std::ferror(f) != 0;
    std::fclose(f);
    if (bad) {
        error e = make_error(errc::io_error, "reading the encoder model failed");
        e.file = encoder_path;
        return e;
    }
    return hex64(a.digest()) + hex64(b.digest());
}

std::string embed_cache_file(const std::string& model_dir, const std::string& image_hash) {
    return path_join(model_dir, image_hash + ".emb");
}

int64_t shape_count(const std::vector<int64_t>& shape) {
    if (shape.empty()) return 0;
    int64_t n = 1;
    for (int64_t d : shape) n *= d;
    return n;
}

std::string shape_string(const std::vector<int64_t>& shape) {
    std::string s = "[";
    for (size_t i = 0; i < shape.size(); ++i) {
        if (i) s += ",";
        s += shape[i] < 0 ? std::string("?") : std::to_string(shape[i]);
    }
    return s + "]";
}

// ---- the file format (docs/formats.md "Embedding cache, version 1"), little-endian ------------------
//   magic "AFFEMB\0\n" (8 bytes), u32 version, u32 contract (1 sam, 2 sam2), u32 width, u32 height,
//   str model_hash, str image_hash, u32 tensor count, per tensor {str name, u32 rank, i64 dims[rank]},
//   u64 payload XXH64, then the float32 payload of every tensor in order.
//   str = u32 byte length + the bytes (no terminator).

namespace {

constexpr char kMagic[8] = {'A', 'F', 'F', 'E', 'M', 'B', '\0', '\n'};
constexpr uint32_t kMaxTensors = 16, kMaxRank = 8, kMaxString = 4096;

void put_str(std::string& out, const std::string& s) {
    put_u32(out, uint32_t(s.size()));
    out += s;
}

struct reader {
    std::string_view b;
    size_t pos = 0;
    bool u32(uint32_t& v) {
        if (b.size() - pos < 4) return false;
        v = read32(reinterpret_cast<const unsigned char*>(b.data() + pos));
        pos += 4;
        return true;
    }
    bool u64(uint64_t& v) {
        if (b.size() - pos < 8) return false;
        v = read64(reinterpret_cast<const unsigned char*>(b.data() + pos));
        pos += 8;
        return true;
    }
    bool str(std::string& s) {
        uint32_t n;
        if (!u32(n) || n > kMaxString || b.size() - pos < n) return false;
        s.assign(b.data() + pos, n);
        pos += n;
        return true;
    }
};

error corrupt(const std::string& what, const char* field) {
    return make_error(errc::parse_error,
                      "not a valid embedding cache file (" + what + "); delete it and it will be recomputed",
                      field);
}

}  // namespace

std::string embed_serialize(const sam_embedding& e) {
    std::string out(kMagic, sizeof kMagic);
    put_u32(out, embed_format_version);
    put_u32(out, e.contract == sam_contract::sam1 ? 1u : 2u);
    put_u32(out, uint32_t(e.image.width));
    put_u32(out, uint32_t(e.image.height));
    put_str(out, e.model_hash);
    put_str(out, e.image_hash);
    put_u32(out, uint32_t(e.tensors.size()));
    size_t payload = 0;
    for (const sam_embedding_tensor& t : e.tensors) {
        assert(int64_t(t.data.size()) == shape_count(t.shape));
        put_str(out, t.name);
        put_u32(out, uint32_t(t.shape.size()));
        for (int64_t d : t.shape) put_u64(out, uint64_t(d));
        payload += t.data.size() * sizeof(float);
    }
    xxh64_stream h(0);
    for (const sam_embedding_tensor& t : e.tensors) h.update(t.data.data(), t.data.size() * sizeof(float));
    put_u64(out, h.digest());
    static_assert(sizeof(float) == 4);
    const size_t start = out.size();
    out.resize(start + payload);
    char* dst = out.data() + start;
    for (const sam_embedding_tensor& t : e.tensors) {
        // The host is little-endian (x86-64, wasm); the format is little-endian.
        std::memcpy(dst, t.data.data(), t.data.size() * sizeof(float));
        dst += t.data.size() * sizeof(float);
    }
    return out;
}

result<sam_embedding> embed_parse(std::string_view bytes) {
    if (bytes.size() < sizeof kMagic || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
        return corrupt("bad magic: expected \"AFFEMB\"", "magic");
    reader r{bytes, sizeof kMagic};
    uint32_t version, contract, w, h, count;
    if (!r.u32(version)) return corrupt("truncated header", "version");
    if (version > embed_format_version)
        return make_error(errc::unsupported,
                          "embedding cache version " + std::to_string(version) +
                              " was written by a newer "
                              "affordance (this one reads version " +
                              std::to_string(embed_format_version) +
                              "): update, or use another --cache folder",
                          "version");
    if (version == 0) return corrupt("version 0", "version");
    if (!r.u32(contract) || !r.u32(w) || !r.u32(h)) return corrupt("truncated header", "contract");
    if (contract != 1 && contract != 2)
        return corrupt("unknown contract " + std::to_string(contract), "contract");
    if (w == 0 || h == 0 || w > (1u << 30) || h > (1u << 30)) return corrupt("bad image size", "image");
    sam_embedding e;
    e.contract = contract == 1 ? sam_contract::sam1 : sam_contract::sam2;
    e.image = {int(w), int(h)};
    if (!r.str(e.model_hash) || !r.str(e.image_hash)) return corrupt("truncated keys", "keys");
    if (!r.u32(count) || count == 0 || count > kMaxTensors) return corrupt("bad tensor count", "tensors");
    uint64_t payload = 0;
    for (uint32_t i = 0; i < count; ++i) {
        sam_embedding_tensor t;
        uint32_t rank;
        if (!r.str(t.name) || !r.u32(rank) || rank == 0 || rank > kMaxRank)
            return corrupt("bad tensor header", "tensors");
        for (uint32_t k = 0; k < rank; ++k) {
            uint64_t d;
            if (!r.u64(d) || d == 0 || d > (uint64_t(1) << 32)) return corrupt("bad tensor dims", "tensors");
            t.shape.push_back(int64_t(d));
        }
        const int64_t n = shape_count(t.shape);
        if (n <= 0 || n > (int64_t(1) << 32)) return corrupt("tensor too large", "tensors");
        payload += uint64_t(n) * 4;
        e.tensors.push_back(std::move(t));
    }
    uint64_t want_hash;
    if (!r.u64(want_hash)) return corrupt("truncated header", "payload_hash");
    if (uint64_t(bytes.size() - r.pos) != payload)
        return corrupt("the data holds " + std::to_string(bytes.size() - r.pos) + " bytes, the header says " +
                           std::to_string(payload),
                       "payload");
    const char* src = bytes.data() + r.pos;
    if (xxh64(src, size_t(payload)) != want_hash) return corrupt("checksum mismatch", "payload_hash");
    for (sam_embedding_tensor& t : e.tensors) {
        t.data.resize(size_t(shape_count(t.shape)));
        std::memcpy(t.data.data(), src, t.data.size() * sizeof(float));
        src += t.data.size() * sizeof(float);
    }
    return e;
}

result<sam_embedding> embed_read(const std::string& path) {
    result<std::string> bytes = file_read(path);
    if (!bytes) return bytes.error();
    result<sam_embedding> e = embed_parse(*bytes);
    if (!e) {
        error err = e.error();
        err.file = path;
        return err;
    }
    return e;
}

status embed_write(const std::string& path, const sam_embedding& e) {
    const size_t slash = path.find_last_of('/');
    if (slash != std::string::npos && slash > 0) {
        const std::string dir = path.substr(0, slash);
        if (!dir_exists(dir)) {
            status s = make_dirs(dir);
            if (!s) return s;
        }
    }
    return file_write_atomic(path, embed_serialize(e));
}

}  // namespace aff::native
