// Pillow's resampling, written from the algorithm of Pillow 9.4 src/libImaging/Resample.c and
// Geometry.c (see resample.h for the conventions). Compiled with -ffp-contract=off (engine/CMakeLists.txt):
// the filter polynomials must round exactly as Pillow's separate multiplies and adds do.
#include "aff/resample.h"

#include <cmath>
#include <cstring>
#include <string>

namespace aff {

namespace {

// ref: Pillow Resample.c PRECISION_BITS = 32 - 8 - 2.
constexpr int k_precision_bits = 32 - 8 - 2;
constexpr double k_pi = 3.14159265358979323846;  // M_PI

double filter_box(double x) {
    return (x > -0.5 && x <= 0.5) ? 1.0 : 0.0;
}

double filter_bilinear(double x) {
    if (x < 0.0) x = -x;
    return x < 1.0 ? 1.0 - x : 0.0;
}

double filter_hamming(double x) {
    if (x < 0.0) x = -x;
    if (x == 0.0) return 1.0;
    if (x >= 1.0) return 0.0;
    x = x * k_pi;
    return std::sin(x) / x * (0.54 + 0.46 * std::cos(x));
}

// Keys' cubic convolution with a = -0.5 (ref: Pillow Resample.c bicubic_filter).
double filter_bicubic(double x) {
    constexpr double a = -0.5;
    if (x < 0.0) x = -x;
    if (x < 1.0) return ((a + 2.0) * x - (a + 3.0)) * x * x + 1;
    if (x < 2.0) return (((x - 5) * x + 8) * x - 4) * a;
    return 0.0;
}

double sinc(double x) {
    if (x == 0.0) return 1.0;
    x = x * k_pi;
    return std::sin(x) / x;
}

double filter_lanczos(double x) {
    if (-3.0 <= x && x < 3.0) return sinc(x) * sinc(x / 3);
    return 0.0;
}

struct filter_def {
    double (*fn)(double);
    double support;
};

filter_def filter_of(resample_filter f) {
    switch (f) {
        case resample_filter::box:
            return {filter_box, 0.5};
        case resample_filter::bilinear:
            return {filter_bilinear, 1.0};
        case resample_filter::hamming:
            return {filter_hamming, 1.0};
        case resample_filter::bicubic:
            return {filter_bicubic, 2.0};
        case resample_filter::lanczos:
            return {filter_lanczos, 3.0};
        case resample_filter::nearest:
            break;
    }
    return {filter_bilinear, 1.0};
}

// The fixed-point taps of one axis: output pixel i reads count[i] inputs from first[i] with the
// weights at weights[i * ksize].
struct axis_taps {
    int ksize = 0;
    std::vector<int> first, count;
    std::vector<int32_t> weights;
};

axis_taps taps_make(int in_size, int out_size, const filter_def& fd) {
    axis_taps t;
    const double scale = double(in_size) / double(out_size);
    const double filterscale = scale < 1.0 ? 1.0 : scale;
    const double support = fd.support * filterscale;
    t.ksize = int(std::ceil(support)) * 2 + 1;
    t.first.resize(size_t(out_size));
    t.count.resize(size_t(out_size));
    t.weights.assign(size_t(out_size) * size_t(t.ksize), 0);
    std::vector<double> k(size_t(t.ksize));
    const double ss = 1.0 / filterscale;
    for (int xx = 0; xx < out_size; ++xx) {
        const double center = (xx + 0.5) * scale;
        int xmin = int(center - support + 0.5);  // C conversion: truncation toward zero
        if (xmin < 0) xmin = 0;
        int xmax = int(center + support + 0.5);
        if (xmax > in_size) xmax = in_size;
        xmax -= xmin;
        double ww = 0.0;
        for (int x = 0; x < xmax; ++x) {
            const double w = fd.fn((x + xmin - center + 0.5) * ss);
            k[size_t(x)] = w;
            ww += w;
        }
        int32_t* out = t.weights.data() + size_t(xx) * size_t(t.ksize);
        for (int x = 0; x < xmax; ++x) {
            const double w = ww != 0.0 ? k[size_t(x)] / ww : k[size_t(x)];
            const double f = w * double(1 << k_precision_bits);
            out[x] = w < 0 ? int32_t(-0.5 + f) : int32_t(0.5 + f);
        }
        t.first[size_t(xx)] = xmin;
        t.count[size_t(xx)] = xmax;
    }
    return t;
}

inline uint8_t clip8(int32_t v) {
    v >>= k_precision_bits;  // arithmetic shift: floor, as Pillow's lookup index
    return v < 0 ? uint8_t(0) : v > 255 ? uint8_t(255) : uint8_t(v);
}

constexpr int32_t k_half = int32_t(1) << (k_precision_bits - 1);

template <int C>
void pass_horizontal(const uint8_t* src, int iw, int rows, int ow, const axis_taps& t, uint8_t* dst) {
    for (int y = 0; y < rows; ++y) {
        const uint8_t* row = src + size_t(y) * size_t(iw) * C;
        uint8_t* out = dst + size_t(y) * size_t(ow) * C;
        for (int x = 0; x < ow; ++x) {
            const int32_t* k = t.weights.data() + size_t(x) * size_t(t.ksize);
            const uint8_t* p = row + size_t(t.first[size_t(x)]) * C;
            const int n = t.count[size_t(x)];
            int32_t s[C];
            for (int c = 0; c < C; ++c) s[c] = k_half;
            for (int i = 0; i < n; ++i)
                for (int c = 0; c < C; ++c) s[c] += int32_t(p[i * C + c]) * k[i];
            for (int c = 0; c < C; ++c) out[x * C + c] = clip8(s[c]);
        }
    }
}

void pass_vertical(const uint8_t* src, size_t row_bytes, int oh, const axis_taps& t, uint8_t* dst) {
    std::vector<int32_t> acc(row_bytes);
    for (int y = 0; y < oh; ++y) {
        const int32_t* k = t.weights.data() + size_t(y) * size_t(t.ksize);
        std::fill(acc.begin(), acc.end(), k_half);
        for (int i = 0; i < t.count[size_t(y)]; ++i) {
            const uint8_t* row = src + size_t(t.first[size_t(y)] + i) * row_bytes;
            const int32_t w = k[i];
            for (size_t j = 0; j < row_bytes; ++j) acc[j] += int32_t(row[j]) * w;
        }
        uint8_t* out = dst + size_t(y) * row_bytes;
        for (size_t j = 0; j < row_bytes; ++j) out[j] = clip8(acc[j]);
    }
}

void horizontal(const uint8_t* src, int iw, int rows, int ow, int channels, const axis_taps& t,
                uint8_t* dst) {
    switch (channels) {
        case 1:
            return pass_horizontal<1>(src, iw, rows, ow, t, dst);
        case 2:
            return pass_horizontal<2>(src, iw, rows, ow, t, dst);
        case 3:
            return pass_horizontal<3>(src, iw, rows, ow, t, dst);
        default:
            return pass_horizontal<4>(src, iw, rows, ow, t, dst);
    }
}

// ref: Pillow Geometry.c ImagingScaleAffine (what Image.resize(NEAREST) runs): positions accumulated
// by repeated addition from 0.5 * scale; a position outside the input leaves the pixel 0.
std::vector<uint8_t> resize_nearest(const uint8_t* px, int iw, int ih, int channels, extent to) {
    const int ow = to.width, oh = to.height;
    std::vector<uint8_t> out(size_t(ow) * size_t(oh) * size_t(channels), 0);
    const double ax = double(iw) / ow, ay = double(ih) / oh;
    std::vector<int> xin(size_t(ow), -1);
    double xo = 0.0 + ax * 0.5;
    for (int x = 0; x < ow; ++x) {
        const int xi = xo < 0.0 ? -1 : int(xo);
        if (xi >= 0 && xi < iw) xin[size_t(x)] = xi;
        xo += ax;
    }
    double yo = 0.0 + ay * 0.5;
    for (int y = 0; y < oh; ++y) {
        const int yi = yo < 0.0 ? -1 : int(yo);
        if (yi >= 0 && yi < ih) {
            const uint8_t* row = px + size_t(yi) * size_t(iw) * size_t(channels);
            uint8_t* dst = out.data() + size_t(y) * size_t(ow) * size_t(channels);
            for (int x = 0; x < ow; ++x)
                if (xin[size_t(x)] >= 0)
                    std::memcpy(dst + size_t(x) * size_t(channels),
                                row + size_t(xin[size_t(x)]) * size_t(channels), size_t(channels));
        }
        yo += ay;
    }
    return out;
}

}  // namespace

const char* resample_filter_name(resample_filter f) {
    switch (f) {
        case resample_filter::nearest:
            return "nearest";
        case resample_filter::lanczos:
            return "lanczos";
        case resample_filter::bilinear:
            return "bilinear";
        case resample_filter::bicubic:
            return "bicubic";
        case resample_filter::box:
            return "box";
        case resample_filter::hamming:
            return "hamming";
    }
    return "unknown";
}

result<resample_filter> resample_filter_from_pil(int value) {
    if (value < 0 || value > 5)
        return make_error(
            errc::invalid_argument,
            "resample filter " + std::to_string(value) +
                " is not one of Pillow's: 0 nearest, 1 lanczos, 2 bilinear, 3 bicubic, 4 box, 5 hamming",
            "resample");
    return resample_filter(value);
}

result<resample_filter> resample_filter_from_name(std::string_view name) {
    for (int v = 0; v <= 5; ++v)
        if (name == resample_filter_name(resample_filter(v))) return resample_filter(v);
    if (name == "antialias") return resample_filter::lanczos;
    return make_error(errc::invalid_argument,
                      "unknown resample filter '" + std::string(name) +
                          "'; use nearest, lanczos, bilinear, bicubic, box or hamming",
                      "resample");
}

std::vector<uint8_t> resample_u8(const uint8_t* pixels, int width, int height, int channels, extent to,
                                 resample_filter filter) {
    if (!pixels || width <= 0 || height <= 0 || to.width <= 0 || to.height <= 0 || channels < 1 ||
        channels > 4)
        return {};
    const size_t in_bytes = size_t(width) * size_t(height) * size_t(channels);
    if (width == to.width && height == to.height) return std::vector<uint8_t>(pixels, pixels + in_bytes);
    if (filter == resample_filter::nearest) return resize_nearest(pixels, width, height, channels, to);
    const filter_def fd = filter_of(filter);
    const int ow = to.width, oh = to.height;
    const uint8_t* src = pixels;
    std::vector<uint8_t> mid;
    if (ow != width) {
        const axis_taps t = taps_make(width, ow, fd);
        mid.resize(size_t(ow) * size_t(height) * size_t(channels));
        horizontal(pixels, width, height, ow, channels, t, mid.data());
        if (oh == height) return mid;
        src = mid.data();
    }
    const axis_taps t = taps_make(height, oh, fd);
    std::vector<uint8_t> out(size_t(ow) * size_t(oh) * size_t(channels));
    pass_vertical(src, size_t(ow) * size_t(channels), oh, t, out.data());
    return out;
}

rgb_image rgb_resize_pil(const rgb_image& img, extent to, resample_filter filter) {
    rgb_image out;
    if (img.width <= 0 || img.height <= 0 || to.width <= 0 || to.height <= 0 ||
        img.pixels.size() != size_t(img.width) * size_t(img.height) * 3)
        return out;
    out.pixels = resample_u8(img.pixels.data(), img.width, img.height, 3, to, filter);
    if (out.pixels.empty()) return out;
    out.width = to.width;
    out.height = to.height;
    return out;
}

}  // namespace aff
