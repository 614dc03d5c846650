#include "aff/safetensors.h"

#include <algorithm>
#include <cstring>
#include <set>

#include "json_util.h"

namespace aff {

namespace {
struct dtype_row {
    const char* name;
    st_dtype dtype;
    size_t size;
};
// ref: huggingface/safetensors README "Format" (dtype strings).
const dtype_row k_dtypes[] = {
    {"BOOL", st_dtype::bool_, 1}, {"U8", st_dtype::u8, 1},   {"I8", st_dtype::i8, 1},
    {"I16", st_dtype::i16, 2},    {"U16", st_dtype::u16, 2}, {"F16", st_dtype::f16, 2},
    {"BF16", st_dtype::bf16, 2},  {"I32", st_dtype::i32, 4}, {"U32", st_dtype::u32, 4},
    {"F32", st_dtype::f32, 4},    {"F64", st_dtype::f64, 8}, {"I64", st_dtype::i64, 8},
    {"U64", st_dtype::u64, 8},    {"F8_E4M3", st_dtype::f8_e4m3, 1}, {"F8_E5M2", st_dtype::f8_e5m2, 1},
};
const char* k_other_dtypes[] = {"C64", "F8_E8M0", "F8_E4M3FNUZ", "F8_E5M2FNUZ", "F4", "F6_E2M3", "F6_E3M2"};

error st_error(errc code, const std::string& file, std::string message, std::string field = {}) {
    error e = make_error(code, std::move(message), std::move(field));
    e.file = file;
    return e;
}
}  // namespace

int64_t st_tensor::numel() const {
    int64_t n = 1;
    for (int64_t d : shape) n *= d;
    return n;
}

size_t st_dtype_size(st_dtype d) {
    for (const auto& r : k_dtypes)
        if (r.dtype == d) return r.size;
    return 0;
}

const char* st_dtype_string(st_dtype d) {
    for (const auto& r : k_dtypes)
        if (r.dtype == d) return r.name;
    return "?";
}

result<uint64_t> st_header_length(std::string_view first8, uint64_t file_size, const std::string& file) {
    if (first8.size() < 8 || file_size < 8)
        return st_error(errc::parse_error, file,
                        "not a safetensors file: shorter than the 8-byte header length (is the file truncated?)");
    uint64_t n = 0;
    for (int i = 7; i >= 0; --i) n = (n << 8) | uint8_t(first8[size_t(i)]);
    if (n > st_max_header_size)
        return st_error(errc::parse_error, file,
                        "header length " + std::to_string(n) + " exceeds the safetensors limit of " +
                            std::to_string(st_max_header_size) + " bytes: not a safetensors file, or corrupted");
    if (n > file_size - 8)
        return st_error(errc::parse_error, file,
                        "header length " + std::to_string(n) + " runs past the end of the file (" +
                            std::to_string(file_size) + " bytes): the file is truncated");
    return n;
}

result<st_header> st_header_parse(std::string_view bytes, uint64_t file_size, const std::string& file) {
    auto n = st_header_length(bytes, file_size, file);
    if (!n) return n.error();
    if (bytes.size() < 8 + *n)
        return st_error(errc::invalid_argument, file, "st_header_parse needs the first 8 + N bytes of the file");
    std::string_view text = bytes.substr(8, size_t(*n));
    if (text.empty() || text[0] != '{')
        return st_error(errc::parse_error, file, "the safetensors header must be a JSON object starting with '{'");
    detail::json j;
    if (auto s = detail::json_parse(text, j); !s) {
        error e = s.error();
        e.file = file;
        e.message = "safetensors header: " + e.message;
        return e;
    }
    if (!j.is_object()) return st_error(errc::wrong_type, file, "the safetensors header must be a JSON object");
    st_header h;
    h.file = file;
    h.header_size = *n;
    h.data_start = 8 + *n;
    h.data_size = file_size - h.data_start;
    for (auto it = j.begin(); it != j.end(); ++it) {
        const std::string& key = it.key();
        const auto& v = it.value();
        if (key == "__metadata__") {
            if (!v.is_object()) return st_error(errc::wrong_type, file, "must be an object of strings", key);
            for (auto m = v.begin(); m != v.end(); ++m) {
                if (!m.value().is_string())
                    return st_error(errc::wrong_type, file, "metadata values must be strings", key + "." + m.key());
                h.metadata[m.key()] = m.value().get<std::string>();
            }
            continue;
        }
        if (!v.is_object())
            return st_error(errc::wrong_type, file,
                            std::string("tensor entry must be an object, found ") + detail::type_name(v), key);
        st_tensor t;
        t.name = key;
        auto dt = v.find("dtype");
        if (dt == v.end() || !dt->is_string())
            return st_error(errc::missing_field, file, "tensor entry lacks a string 'dtype'", key + ".dtype");
        t.dtype_name = dt->get<std::string>();
        bool known = false;
        for (const auto& r : k_dtypes)
            if (t.dtype_name == r.name) t.dtype = r.dtype, known = true;
        bool other = false;
        for (const char* o : k_other_dtypes)
            if (t.dtype_name == o) other = true;
        if (!known && !other)
            return st_error(errc::wrong_type, file, "unknown dtype '" + t.dtype_name + "'", key + ".dtype");
        auto sh = v.find("shape");
        if (sh == v.end() || !sh->is_array())
            return st_error(errc::missing_field, file, "tensor entry lacks an array 'shape'", key + ".shape");
        for (const auto& d : *sh) {
            if (!d.is_number_integer() || d.get<int64_t>() < 0)
                return st_error(errc::wrong_type, file, "shape entries must be non-negative integers", key + ".shape");
            t.shape.push_back(d.get<int64_t>());
        }
        auto off = v.find("data_offsets");
        if (off == v.end() || !off->is_array() || off->size() != 2 || !(*off)[0].is_number_unsigned() ||
            !(*off)[1].is_number_unsigned())
            return st_error(errc::wrong_type, file, "data_offsets must be [begin, end] (non-negative integers)",
                            key + ".data_offsets");
        t.begin = (*off)[0].get<uint64_t>();
        t.end = (*off)[1].get<uint64_t>();
        if (t.end < t.begin)
            return st_error(errc::invalid_argument, file, "data_offsets end < begin", key + ".data_offsets");
        if (t.end > h.data_size)
            return st_error(errc::invalid_argument, file,
                            "data_offsets end " + std::to_string(t.end) + " is past the data buffer (" +
                                std::to_string(h.data_size) + " bytes): the file is truncated",
                            key + ".data_offsets");
        if (known) {
            uint64_t want = uint64_t(t.numel()) * st_dtype_size(t.dtype);
            if (want != t.end - t.begin)
                return st_error(errc::size_mismatch, file,
                                "holds " + std::to_string(t.end - t.begin) + " bytes but shape and dtype " +
                                    t.dtype_name + " need " + std::to_string(want),
                                key + ".data_offsets");
        }
        h.tensors.push_back(std::move(t));
    }
    // The offsets must tile the buffer: sorted by begin, each starts where the previous ended.
    std::vector<const st_tensor*> order;
    for (const auto& t : h.tensors) order.push_back(&t);
    std::sort(order.begin(), order.end(), [](const st_tensor* a, const st_tensor* b) {
        return a->begin != b->begin ? a->begin < b->begin : a->end < b->end;
    });
    uint64_t at = 0;
    for (const st_tensor* t : order) {
        if (t->begin != at)
            return st_error(errc::invalid_argument, file,
                            std::string(t->begin < at ? "overlaps the previous tensor" : "leaves a hole before it") +
                                " (begins at " + std::to_string(t->begin) + ", expected " + std::to_string(at) +
                                "): offsets must tile the buffer",
                            t->name + ".data_offsets");
        at = t->end;
    }
    if (at != h.data_size)
        return st_error(errc::invalid_argument, file,
                        "the tensors cover " + std::to_string(at) + " bytes of a " + std::to_string(h.data_size) +
                            "-byte buffer: trailing bytes the header does not name");
    std::vector<st_tensor> sorted;
    for (const st_tensor* t : order) sorted.push_back(*t);
    h.tensors = std::move(sorted);
    return h;
}

const st_tensor* st_find(const st_header& h, std::string_view name) {
    for (const auto& t : h.tensors)
        if (t.name == name) return &t;
    return nullptr;
}

result<st_index> st_index_parse(std::string_view json_text, const std::string& file) {
    detail::json j;
    if (auto s = detail::json_parse(json_text, j); !s) {
        error e = s.error();
        e.file = file;
        return e;
    }
    if (!j.is_object()) return st_error(errc::wrong_type, file, "the index must be a JSON object");
    st_index ix;
    ix.file = file;
    auto md = j.find("metadata");
    if (md != j.end() && md->is_object()) {
        auto ts = md->find("total_size");
        if (ts != md->end() && ts->is_number()) ix.total_size = ts->get<uint64_t>();
    }
    auto wm = j.find("weight_map");
    if (wm == j.end() || !wm->is_object())
        return st_error(errc::missing_field, file, "required object 'weight_map' is missing", "weight_map");
    std::set<std::string> shards;
    for (auto it = wm->begin(); it != wm->end(); ++it) {
        if (!it.value().is_string())
            return st_error(errc::wrong_type, file, "must name a shard file (a string)", "weight_map." + it.key());
        std::string shard = it.value().get<std::string>();
        if (shard.empty() || shard.find("..") != std::string::npos || shard[0] == '/')
            return st_error(errc::invalid_argument, file, "shard name '" + shard + "' must be a file in the model folder",
                            "weight_map." + it.key());
        ix.weight_map[it.key()] = shard;
        shards.insert(shard);
    }
    if (ix.weight_map.empty()) return st_error(errc::invalid_argument, file, "weight_map is empty", "weight_map");
    ix.shards.assign(shards.begin(), shards.end());
    return ix;
}

}  // namespace aff
