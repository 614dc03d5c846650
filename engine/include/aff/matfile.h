// matfile.h - a reader for MATLAB Level 5 MAT-files (the `.mat` files MATLAB writes with -v6 / -v7,
// and scipy.io.savemat), enough for label images such as UMD's `gt_label`.
//
// What it reads (ref: MathWorks, "MAT-File Format", Level 5): the 128-byte header (text, subsystem
// offset, version 0x0100, endian indicator "IM" little / "MI" big endian), then top-level data
// elements: miMATRIX (array flags, dimensions, name, real part) and miCOMPRESSED (a zlib stream holding
// one element, inflated with stb_image's zlib decoder; its adler-32 is checked). Tags in the small data
// element format (byte count in the upper 16 bits, data in the tag's last 4 bytes) are accepted
// everywhere. Numeric classes double, single, int8, uint8, int16, uint16, int32, uint32 are decoded,
// whatever numeric storage type the data element uses (MATLAB stores a double array as miUINT8 when
// its values fit). Variables of other kinds (cell, struct, object, char, sparse, int64/uint64,
// complex) are listed in `skipped` with the reason; they never fail the file. Version 7.3 files are
// HDF5 and are refused (unsupported) with a note to save with -v7.
//
// Conventions: `dims` is MATLAB's order (rows first); `real` is COLUMN-MAJOR as MATLAB stores it:
// element (r, c) of a 2-D array is real[r + c * dims[0]]. A rows x cols label image is therefore the
// image's H x W in exactly COCO RLE's flattening order (rle_encode_colmajor takes it as is).
// Errors (parse_error, unsupported) name the byte offset in the file where the problem is; inside a
// compressed element, the offset within the inflated bytes and the element's offset in the file.
//
//   auto f = aff::mat_parse(bytes.data(), bytes.size());
//   if (!f) ...;                                     // f.error(): "byte 136: ..."
//   const aff::mat_array* a = f->find("gt_label");
//   std::vector<uint8_t> labels;                     // column-major, H x W
//   if (auto s = aff::mat_to_u8(*a, labels); !s) ...; // values must be integers in 0..255
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "aff/status.h"

namespace aff {

// mxClassID values of the array flags (MAT-File Format, table 1-3).
enum class mat_class : uint8_t {
    unknown = 0,
    cell = 1,
    structure = 2,
    object = 3,
    character = 4,
    sparse = 5,
    float64 = 6,  // double
    float32 = 7,  // single
    int8 = 8,
    uint8 = 9,
    int16 = 10,
    uint16 = 11,
    int32 = 12,
    uint32 = 13,
    int64 = 14,
    uint64 = 15,
};
const char* mat_class_name(mat_class c);  // "double", "uint8", ... ("class 42" style for others)

struct mat_array {
    std::string name;
    mat_class cls = mat_class::unknown;
    bool logical = false, global = false;
    std::vector<int64_t> dims;  // MATLAB order: rows, columns, pages...
    std::vector<double> real;   // column-major, numel() values
    size_t offset = 0;          // byte offset of the element's tag in the file
    int64_t numel() const;
    int64_t rows() const { return dims.empty() ? 0 : dims[0]; }
    int64_t cols() const;  // product of dims[1..] (a 2-D view of N-D arrays)
    double at(int64_t r, int64_t c) const { return real[size_t(r + c * rows())]; }
};

struct mat_skipped {
    std::string name;    // "" when the name could not be read
    std::string reason;  // "struct arrays are not supported", ...
    size_t offset = 0;
};

struct mat_file {
    std::string description;  // the header text, trailing spaces/NULs trimmed
    bool big_endian = false;
    uint16_t version = 0;  // 0x0100
    std::vector<mat_array> arrays;
    std::vector<mat_skipped> skipped;
    const mat_array* find(std::string_view name) const;  // nullptr when absent
};

struct mat_parse_options {
    // Non-empty: decode only the variable of this name (others are still walked and listed in
    // `skipped` as "not requested"); saves time and memory on files with big unrelated variables.
    std::string only;
    // Refuse arrays with more elements than this (invalid_argument) before allocating them.
    int64_t max_elements = int64_t(1) << 31;
};

result<mat_file> mat_parse(const uint8_t* bytes, size_t size, const mat_parse_options& opt = {});

// A numeric array as bytes, in the array's own (column-major) order. Every value must be an integer
// in 0..255 (invalid_argument naming the first offender otherwise).
status mat_to_u8(const mat_array& a, std::vector<uint8_t>& out);

}  // namespace aff
