// MATLAB Level 5 MAT-file reader (see matfile.h). ref: MathWorks, "MAT-File Format" (Level 5 MAT-files:
// header, data element tags, small data element format, miMATRIX subelements, miCOMPRESSED).
#include "aff/matfile.h"

#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>

#include <stb/stb_image.h>

namespace aff {

namespace {

// Data types of data element tags (MAT-File Format, table 1-1).
constexpr uint32_t mi_int8 = 1, mi_uint8 = 2, mi_int16 = 3, mi_uint16 = 4, mi_int32 = 5, mi_uint32 = 6,
                   mi_single = 7, mi_double = 9, mi_int64 = 12, mi_uint64 = 13, mi_matrix = 14,
                   mi_compressed = 15, mi_utf8 = 16;

constexpr size_t header_size = 128;

// Storage size of a numeric data type, 0 when the type is not numeric.
size_t mi_size(uint32_t type) {
    switch (type) {
        case mi_int8:
        case mi_uint8:
            return 1;
        case mi_int16:
        case mi_uint16:
            return 2;
        case mi_int32:
        case mi_uint32:
        case mi_single:
            return 4;
        case mi_double:
        case mi_int64:
        case mi_uint64:
            return 8;
        default:
            return 0;
    }
}

std::string mi_name(uint32_t type) {
    static const char* names[] = {
        "",         "miINT8",       "miUINT8",  "miINT16",       "miUINT16",      "miINT32", "miUINT32",
        "miSINGLE", "(reserved 8)", "miDOUBLE", "(reserved 10)", "(reserved 11)", "miINT64", "miUINT64",
        "miMATRIX", "miCOMPRESSED", "miUTF8",   "miUTF16",       "miUTF32"};
    if (type >= 1 && type <= 18) return names[type];
    return "type " + std::to_string(type);
}

// One buffer being parsed: the file itself, or the bytes inflated from a miCOMPRESSED element.
struct reader {
    const uint8_t* data = nullptr;
    size_t size = 0;
    bool big_endian = false;
    std::string
        where;  // "" for the file; " within the data inflated from the miCOMPRESSED element at byte N"

    uint16_t u16(size_t off) const {
        const uint8_t* p = data + off;
        return big_endian ? uint16_t(p[0] << 8 | p[1]) : uint16_t(p[1] << 8 | p[0]);
    }
    uint32_t u32(size_t off) const {
        const uint8_t* p = data + off;
        return big_endian ? uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | p[3]
                          : uint32_t(p[3]) << 24 | uint32_t(p[2]) << 16 | uint32_t(p[1]) << 8 | p[0];
    }
    uint64_t u64(size_t off) const {
        const uint64_t a = u32(off), b = u32(off + 4);
        return big_endian ? a << 32 | b : b << 32 | a;
    }
    error fail(size_t off, const std::string& what, errc code = errc::parse_error) const {
        return make_error(code, "MAT-file byte " + std::to_string(off) + where + ": " + what);
    }
};

struct tag {
    uint32_t type = 0;
    uint32_t nbytes = 0;
    size_t at = 0;    // offset of the tag
    size_t data = 0;  // offset of the data
    size_t next = 0;  // offset of the next element (after padding)
    bool small = false;
};

// Reads the tag at `off`; the element (data and padding) must end by `end`.
status read_tag(const reader& r, size_t off, size_t end, tag& t) {
    if (off + 8 > end)
        return r.fail(off, "truncated data element tag: 8 bytes needed, " + std::to_string(end - off) +
                               " left (is the file complete?)");
    t.at = off;
    const uint32_t w = r.u32(off);
    if (w >> 16) {  // small data element format: [byte count:16][type:16], data in the next 4 bytes
        t.small = true;
        t.type = w & 0xffffu;
        t.nbytes = w >> 16;
        if (t.nbytes > 4)
            return r.fail(off, "small data element declares " + std::to_string(t.nbytes) +
                                   " bytes; at most 4 fit (corrupt file?)");
        t.data = off + 4;
        t.next = off + 8;
        return ok();
    }
    t.small = false;
    t.type = w;
    t.nbytes = r.u32(off + 4);
    t.data = off + 8;
    if (uint64_t(t.data) + t.nbytes > end)
        return r.fail(off, mi_name(t.type) + " element declares " + std::to_string(t.nbytes) +
                               " bytes but only " + std::to_string(end - t.data) +
                               " remain (the file is truncated or corrupt)");
    // Elements are padded to 8 bytes, except miCOMPRESSED (its byte count is the zlib stream's).
    // The padding is relative to the element (a compressed element may leave the next one unaligned).
    uint64_t next =
        uint64_t(t.data) + (t.type == mi_compressed ? t.nbytes : (uint64_t(t.nbytes) + 7) & ~uint64_t(7));
    t.next = size_t(next > end ? end : next);  // a missing final padding is tolerated
    return ok();
}

uint32_t adler32(const uint8_t* p, size_t n) {
    uint32_t a = 1, b = 0;
    while (n > 0) {
        size_t k = n < 5552 ? n : 5552;  // the largest block that cannot overflow before the modulo
        n -= k;
        while (k--) {
            a += *p++;
            b += a;
        }
        a %= 65521u;
        b %= 65521u;
    }
    return b << 16 | a;
}

double read_value(const reader& r, uint32_t type, size_t off) {
    switch (type) {
        case mi_int8:
            return double(int8_t(r.data[off]));
        case mi_uint8:
            return double(r.data[off]);
        case mi_int16:
            return double(int16_t(r.u16(off)));
        case mi_uint16:
            return double(r.u16(off));
        case mi_int32:
            return double(int32_t(r.u32(off)));
        case mi_uint32:
            return double(r.u32(off));
        case mi_single: {
            const uint32_t bits = r.u32(off);
            float f;
            std::memcpy(&f, &bits, 4);
            return double(f);
        }
        case mi_double: {
            const uint64_t bits = r.u64(off);
            double d;
            std::memcpy(&d, &bits, 8);
            return d;
        }
        case mi_int64:
            return double(int64_t(r.u64(off)));
        case mi_uint64:
            return double(r.u64(off));
        default:
            return 0;
    }
}

bool numeric_class(mat_class c) {
    return c >= mat_class::float64 && c <= mat_class::uint32;
}

struct parser {
    const mat_parse_options& opt;
    mat_file& out;

    status matrix(const reader& r, const tag& el, size_t file_offset) {
        if (el.nbytes == 0) return ok();  // an empty placeholder element
        const size_t end = el.data + el.nbytes;
        tag flags, dims, name;
        if (auto s = read_tag(r, el.data, end, flags); !s) return s;
        if (flags.type != mi_uint32 || flags.nbytes != 8)
            return r.fail(flags.at, "miMATRIX array flags must be a miUINT32 element of 8 bytes, found " +
                                        mi_name(flags.type) + " of " + std::to_string(flags.nbytes) +
                                        " bytes");
        const uint32_t fw = r.u32(flags.data);
        mat_array a;
        a.offset = file_offset;
        a.cls = mat_class(fw & 0xffu);
        const uint32_t bits = (fw >> 8) & 0xffu;
        const bool complex = bits & 0x08u;
        a.global = bits & 0x04u;
        a.logical = bits & 0x02u;
        if (auto s = read_tag(r, flags.next, end, dims); !s) return s;
        if (dims.type != mi_int32 || dims.nbytes % 4 != 0 || dims.nbytes < 8)
            return r.fail(dims.at,
                          "miMATRIX dimensions must be a miINT32 element of at least 2 values, found " +
                              mi_name(dims.type) + " of " + std::to_string(dims.nbytes) + " bytes");
        int64_t numel = 1;
        bool too_many = false;
        for (uint32_t k = 0; k < dims.nbytes / 4; ++k) {
            const int32_t d = int32_t(r.u32(dims.data + 4 * k));
            if (d < 0) return r.fail(dims.data + 4 * k, "negative array dimension " + std::to_string(d));
            a.dims.push_back(d);
            if (d != 0 && numel > (int64_t(1) << 50) / d)
                too_many = true;
            else
                numel *= d;
        }
        if (auto s = read_tag(r, dims.next, end, name); !s) return s;
        if (name.type != mi_int8 && name.type != mi_uint8 && name.type != mi_utf8)
            return r.fail(name.at,
                          "miMATRIX array name must be a miINT8 element, found " + mi_name(name.type));
        a.name.assign(reinterpret_cast<const char*>(r.data + name.data), name.nbytes);

        auto skip = [&](const std::string& why) {
            out.skipped.push_back({a.name, why, file_offset});
            return ok();
        };
        if (!numeric_class(a.cls)) {
            switch (a.cls) {
                case mat_class::cell:
                    return skip("cell arrays are not supported");
                case mat_class::structure:
                    return skip("struct arrays are not supported");
                case mat_class::object:
                    return skip("objects are not supported");
                case mat_class::character:
                    return skip("char arrays are not supported");
                case mat_class::sparse:
                    return skip("sparse arrays are not supported");
                case mat_class::int64:
                case mat_class::uint64:
                    return skip(std::string(mat_class_name(a.cls)) + " arrays are not supported");
                default:
                    return r.fail(flags.data, "unknown array class " + std::to_string(fw & 0xffu));
            }
        }
        if (complex) return skip("complex arrays are not supported (only real numeric data)");
        if (!opt.only.empty() && a.name != opt.only) return skip("not requested");
        if (too_many || numel > opt.max_elements)
            return r.fail(dims.data,
                          "array '" + a.name + "' has more than " + std::to_string(opt.max_elements) +
                              " elements; refusing to load it",
                          errc::invalid_argument);
        tag real;
        if (auto s = read_tag(r, name.next, end, real); !s) return s;
        const size_t es = mi_size(real.type);
        if (es == 0)
            return r.fail(real.at,
                          "the real part of '" + a.name + "' has non-numeric type " + mi_name(real.type));
        if (real.nbytes % es != 0 || int64_t(real.nbytes / es) != numel)
            return r.fail(real.at, "the real part of '" + a.name + "' holds " + std::to_string(real.nbytes) +
                                       " bytes of " + mi_name(real.type) + " but its dimensions need " +
                                       std::to_string(numel) + " values (corrupt file?)");
        a.real.resize(size_t(numel));
        for (int64_t i = 0; i < numel; ++i)
            a.real[size_t(i)] = read_value(r, real.type, real.data + size_t(i) * es);
        out.arrays.push_back(std::move(a));
        return ok();
    }

    status compressed(const reader& r, const tag& el, int depth) {
        if (depth > 1) return r.fail(el.at, "a miCOMPRESSED element nested in another one");
        if (el.nbytes < 6)
            return r.fail(el.at, "miCOMPRESSED element of " + std::to_string(el.nbytes) +
                                     " bytes is too short for a zlib stream");
        if (el.nbytes > uint32_t(INT_MAX))
            return r.fail(el.at, "miCOMPRESSED element too large", errc::unsupported);
        const int n = int(el.nbytes);
        int guess = n < (1 << 24) ? n * 4 : n;
        if (guess < 1024) guess = 1024;
        int outlen = 0;
        char* inflated = stbi_zlib_decode_malloc_guesssize_headerflag(
            reinterpret_cast<const char*>(r.data + el.data), n, guess, &outlen, 1);
        if (!inflated) {
            const char* why = stbi_failure_reason();
            return r.fail(el.at, std::string("cannot inflate the miCOMPRESSED element (") +
                                     std::to_string(n) + " bytes): " + (why ? why : "corrupt zlib stream") +
                                     " (file truncated or corrupt?)");
        }
        const uint8_t* z = r.data + el.data;
        const uint32_t want =
            uint32_t(z[n - 4]) << 24 | uint32_t(z[n - 3]) << 16 | uint32_t(z[n - 2]) << 8 | z[n - 1];
        const uint32_t got = adler32(reinterpret_cast<const uint8_t*>(inflated), size_t(outlen));
        if (want != got) {
            stbi_image_free(inflated);
            return r.fail(
                el.at,
                "the miCOMPRESSED element's adler-32 checksum does not match its data (corrupt file?)");
        }
        reader in;
        in.data = reinterpret_cast<const uint8_t*>(inflated);
        in.size = size_t(outlen);
        in.big_endian = r.big_endian;
        in.where = " within the data inflated from the miCOMPRESSED element at byte " + std::to_string(el.at);
        status s = elements(in, 0, depth + 1, el.at);
        stbi_image_free(inflated);
        return s;
    }

    // Walks the elements of `r` from `off`. `file_offset`: the element offset reported for arrays
    // found in inflated data (the compressed element's offset in the file).
    status elements(const reader& r, size_t off, int depth, size_t file_offset) {
        while (off < r.size) {
            if (r.size - off < 8) {
                bool zeros = true;
                for (size_t k = off; k < r.size; ++k) zeros = zeros && r.data[k] == 0;
                if (zeros) break;  // trailing padding
            }
            tag t;
            if (auto s = read_tag(r, off, r.size, t); !s) return s;
            const size_t at = depth == 0 ? t.at : file_offset;
            if (t.type == mi_matrix) {
                if (auto s = matrix(r, t, at); !s) return s;
            } else if (t.type == mi_compressed) {
                if (auto s = compressed(r, t, depth); !s) return s;
            } else {
                out.skipped.push_back({"", "top-level " + mi_name(t.type) + " element ignored", at});
            }
            if (t.next <= off) return r.fail(off, "element does not advance (corrupt file?)");
            off = t.next;
        }
        return ok();
    }
};

}  // namespace

const char* mat_class_name(mat_class c) {
    switch (c) {
        case mat_class::cell:
            return "cell";
        case mat_class::structure:
            return "struct";
        case mat_class::object:
            return "object";
        case mat_class::character:
            return "char";
        case mat_class::sparse:
            return "sparse";
        case mat_class::float64:
            return "double";
        case mat_class::float32:
            return "single";
        case mat_class::int8:
            return "int8";
        case mat_class::uint8:
            return "uint8";
        case mat_class::int16:
            return "int16";
        case mat_class::uint16:
            return "uint16";
        case mat_class::int32:
            return "int32";
        case mat_class::uint32:
            return "uint32";
        case mat_class::int64:
            return "int64";
        case mat_class::uint64:
            return "uint64";
        default:
            return "unknown class";
    }
}

int64_t mat_array::numel() const {
    if (dims.empty()) return 0;
    int64_t n = 1;
    for (int64_t d : dims) n *= d;
    return n;
}

int64_t mat_array::cols() const {
    if (dims.size() < 2) return dims.empty() ? 0 : 1;
    int64_t n = 1;
    for (size_t k = 1; k < dims.size(); ++k) n *= dims[k];
    return n;
}

const mat_array* mat_file::find(std::string_view name) const {
    for (const mat_array& a : arrays)
        if (a.name == name) return &a;
    return nullptr;
}

result<mat_file> mat_parse(const uint8_t* bytes, size_t size, const mat_parse_options& opt) {
    reader r;
    r.data = bytes;
    r.size = size;
    if (size < header_size)
        return r.fail(0, "a Level 5 MAT-file starts with a 128-byte header; this file has " +
                             std::to_string(size) + " bytes (truncated, or not a MAT-file)");
    mat_file f;
    size_t text_end = 116;
    while (text_end > 0 && (bytes[text_end - 1] == ' ' || bytes[text_end - 1] == 0)) --text_end;
    f.description.assign(reinterpret_cast<const char*>(bytes), text_end);
    if (bytes[126] == 'I' && bytes[127] == 'M') {
        r.big_endian = false;
    } else if (bytes[126] == 'M' && bytes[127] == 'I') {
        r.big_endian = true;
    } else {
        return r.fail(126,
                      "the endian indicator is not 'IM' or 'MI': not a Level 5 MAT-file (a Level 4 file, "
                      "or another format?)");
    }
    f.big_endian = r.big_endian;
    f.version = r.u16(124);
    if (f.version == 0x0200 || f.description.find("MATLAB 7.3") != std::string::npos)
        return r.fail(124,
                      "this is a MATLAB 7.3 MAT-file (HDF5), which this reader does not handle: save it with "
                      "save(..., '-v7') or read it with h5py",
                      errc::unsupported);
    if (f.version != 0x0100) {
        char v[8];
        std::snprintf(v, sizeof v, "%04x", unsigned(f.version));
        return r.fail(124, std::string("unknown MAT-file version 0x") + v + " (expected 0x0100, Level 5)",
                      errc::unsupported);
    }
    parser p{opt, f};
    if (auto s = p.elements(r, header_size, 0, 0); !s) return s.error();
    return f;
}

status mat_to_u8(const mat_array& a, std::vector<uint8_t>& out) {
    out.resize(a.real.size());
    for (size_t i = 0; i < a.real.size(); ++i) {
        const double v = a.real[i];
        if (!(v >= 0 && v <= 255) || v != std::floor(v)) {
            const int64_t rows = a.rows() > 0 ? a.rows() : 1;
            return make_error(errc::invalid_argument,
                              "array '" + a.name + "' holds " + std::to_string(v) + " at (row " +
                                  std::to_string(int64_t(i) % rows + 1) + ", column " +
                                  std::to_string(int64_t(i) / rows + 1) +
                                  "), which is not an integer in 0..255 (expected a label image)");
        }
        out[i] = uint8_t(v);
    }
    return ok();
}

}  // namespace aff
