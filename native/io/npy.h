// npy.h - NumPy .npy files (format version 1.0): write float32 / int64 arrays in C order, read them
// back (also float64, int32, uint8), so that numpy.load() reads exactly the values we computed.
//
//   std::vector<float> v = ...;                          // rows * cols values, row-major
//   aff::status s = aff::native::npy_write_f32("logits.npy", v.data(), {rows, cols});
//   aff::result<aff::native::npy_array> a = aff::native::npy_read("ref.npy");
//   if (a && a->descr == "<f4") { const float* p = a->f32(); ... }
//
// Conventions:
//  - little-endian data ('<f4', '<i8'), C order (fortran_order False), the header padded with spaces
//    and ended by '\n' so that magic + header is a multiple of 64 bytes, as numpy >= 1.14 writes it.
//    ref: numpy/lib/format.py (the NPY format description, version 1.0).
//  - Writes are atomic (a temporary next to the target, fsync, rename): a failed write never leaves
//    a truncated file in place of a previous good one. The data is streamed from the caller's buffer
//    (no copy of a large logits array).
//  - shape {} is a 0-d array (one value); a 0 in the shape is an empty array.
//  - Reading accepts versions 1.0, 2.0 and 3.0, C order only; errors name the file and what is wrong.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "aff/status.h"

namespace aff::native {

// The header (magic, version, length, dict, padding) for an array of `descr` ("<f4", "<i8") and shape.
std::string npy_header(const std::string& descr, const std::vector<int64_t>& shape);

status npy_write_f32(const std::string& path, const float* data, const std::vector<int64_t>& shape);
status npy_write_i64(const std::string& path, const int64_t* data, const std::vector<int64_t>& shape);

struct npy_array {
    std::string descr;           // "<f4", "<f8", "<i8", "<i4", "|u1"
    std::vector<int64_t> shape;  // C order
    std::vector<uint8_t> bytes;  // the raw little-endian data
    int64_t count() const;       // product of the shape (1 for 0-d)
    const float* f32() const { return reinterpret_cast<const float*>(bytes.data()); }
    const double* f64() const { return reinterpret_cast<const double*>(bytes.data()); }
    const int64_t* i64() const { return reinterpret_cast<const int64_t*>(bytes.data()); }
};

// Reads a .npy file. Errors (io_error, parse_error, unsupported) name the file and the problem.
result<npy_array> npy_read(const std::string& path);

}  // namespace aff::native
