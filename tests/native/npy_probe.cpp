// npy_probe - drives native/io/npy.h for test_npy.py.
//   npy_probe write DIR   writes the arrays test_npy.py expects (values from closed formulas it repeats)
//   npy_probe read FILE   prints {"descr","shape","bits":[...]} (float32 as uint32 bits, int64 as ints)
//   npy_probe bad PATH    tries to write into PATH (a missing folder) and prints the error
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "io/npy.h"

namespace {

// The value formulas test_npy.py repeats: float32 bit patterns spread over every class (NaNs, infs,
// denormals, -0) and int64 values up to the limits.
uint32_t f32_bits(uint64_t i) {
    return uint32_t((i * 2654435761ULL + 12345ULL) & 0xffffffffULL);
}
int64_t i64_value(uint64_t i) {
    return int64_t(i * 0x9E3779B97F4A7C15ULL);
}

std::vector<float> f32_values(int64_t n) {
    std::vector<float> v(static_cast<size_t>(n));
    for (int64_t i = 0; i < n; ++i) {
        uint32_t b = f32_bits(uint64_t(i));
        std::memcpy(&v[size_t(i)], &b, 4);
    }
    return v;
}

int fail(const aff::status& s) {
    std::fprintf(stderr, "%s\n", aff::error_string(s.error()).c_str());
    return 1;
}

}  // namespace

int main(int argc, char** argv) {
    using namespace aff::native;
    if (argc != 3) {
        std::fprintf(stderr, "usage: npy_probe write DIR | read FILE | bad PATH\n");
        return 2;
    }
    const std::string cmd = argv[1], arg = argv[2];
    if (cmd == "write") {
        struct shaped {
            const char* name;
            std::vector<int64_t> shape;
        };
        for (const shaped& s :
             {shaped{"f32_2d", {7, 13}}, shaped{"f32_1d", {5}}, shaped{"f32_0d", {}},
              shaped{"f32_3d", {2, 3, 4}}, shaped{"f32_empty", {0, 4}}, shaped{"f32_wide", {3, 70000}}}) {
            int64_t n = 1;
            for (int64_t d : s.shape) n *= d;
            std::vector<float> v = f32_values(n);
            aff::status st = npy_write_f32(arg + "/" + s.name + ".npy", v.data(), s.shape);
            if (!st) return fail(st);
        }
        std::vector<int64_t> iv(6 * 5);
        for (size_t i = 0; i < iv.size(); ++i) iv[i] = i64_value(i);
        iv[0] = INT64_MIN;
        iv[1] = INT64_MAX;
        aff::status st = npy_write_i64(arg + "/i64_2d.npy", iv.data(), {6, 5});
        if (!st) return fail(st);
        int64_t thw[3] = {1, 60, 60};
        st = npy_write_i64(arg + "/i64_1d.npy", thw, {3});
        if (!st) return fail(st);
        return 0;
    }
    if (cmd == "read") {
        aff::result<npy_array> a = npy_read(arg);
        if (!a) {
            std::fprintf(stderr, "%s\n", aff::error_string(a.error()).c_str());
            return 1;
        }
        std::printf("{\"descr\": \"%s\", \"shape\": [", a->descr.c_str());
        for (size_t i = 0; i < a->shape.size(); ++i) std::printf("%s%" PRId64, i ? ", " : "", a->shape[i]);
        std::printf("], \"bits\": [");
        const int64_t n = a->count();
        for (int64_t i = 0; i < n; ++i) {
            if (a->descr == "<f4") {
                uint32_t b;
                std::memcpy(&b, a->bytes.data() + 4 * i, 4);
                std::printf("%s%u", i ? ", " : "", b);
            } else if (a->descr == "<i8") {
                std::printf("%s%" PRId64, i ? ", " : "", a->i64()[i]);
            }
        }
        std::printf("]}\n");
        return 0;
    }
    if (cmd == "bad") {
        float x = 1.0f;
        aff::status st = npy_write_f32(arg, &x, {1});
        if (st) return 0;
        std::printf("%s\n", aff::error_string(st.error()).c_str());
        return 1;
    }
    return 2;
}
