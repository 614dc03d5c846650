// bench_eval.cpp - throughput of the evaluator's hot paths on synthetic 1920x1080 mask pairs.
//
// A benchmark, never a test (CONTRIBUTING.md): it prints figures and asserts no timing. It does exit 1 when
// the engine returns wrong answers on its own synthetic data (a wrong engine's figures mean nothing).
//
//   cmake --build build --target bench_eval && build/bin/bench_eval
//   build/bin/bench_eval --pairs 1000 --seed 1 --reps 5 --numpy-pairs-per-s 230
//
// What it measures (single-threaded, std::chrono::steady_clock, best and median of R reps):
//  1. eval: per pair, parse the GT and prediction COMPRESSED RLE strings into reused buffers
//     (rle_from_string_into), rle_overlap, one sample_overlap each; seg_metrics_compute at the end.
//     This is an evaluator's inner loop minus JSON: pairs/s. Also the overlap alone on parsed counts.
//  2. codec: rle_encode_colmajor (pycocotools' Fortran layout: the fair match for maskApi.c's
//     rleEncode), rle_encode (row-major), rle_decode_colmajor, rle_decode (row-major), rle_to_string,
//     rle_from_string(_into), all in MB/s of MASK PIXELS (1 byte per pixel, 1920*1080 bytes a mask,
//     MB = 1e6 bytes) so they compare with the issue's pycocotools figure.
//  3. a summary against the issue's baselines: numpy decode+IoU ~260 pairs/s (target >= 100x), and
//     pycocotools maskApi.c encode/decode ~1.6 GB/s of mask pixels (target >= 4x); plus the figure of
//     bench/numpy_baseline.py on this machine when given with --numpy-pairs-per-s.
//
// The data: pair i is generated from (seed, i) alone, so --pairs changes how many, never which. A GT
// is 1-3 filled ellipses / rotated rectangles / star polygons, each 1-30% of the image (30% in all at
// most); the prediction is the GT shifted, dilated or eroded, with extra blobs, with an object missed,
// unrelated, identical or empty, so the IoUs spread over 0..1 (a histogram is printed).
#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "aff/dataset.h"
#include "aff/mask.h"
#include "aff/metrics.h"
#include "aff/rle.h"
#include "aff/status.h"

namespace {

constexpr int kWidth = 1920, kHeight = 1080;
constexpr size_t kPixels = size_t(kWidth) * size_t(kHeight);
constexpr double kPi = 3.14159265358979323846;

// Baselines stated by the issue (measured there, on this kind of machine).
constexpr double kIssueNumpyPairsPerS = 260.0;     // numpy decode + IoU per pair
constexpr double kIssueTargetSpeedup = 100.0;      // eval target: >= 100x numpy
constexpr double kPycocoMBPerS = 1600.0;           // pycocotools maskApi.c rleEncode / rleDecode
constexpr double kCodecTargetSpeedup = 4.0;        // codec target: >= 4x maskApi.c

// ---------------------------------------------------------------------------------------------
// Deterministic randomness: splitmix64 (the std distributions are not specified bit-for-bit).

struct rng {
    uint64_t state;
    explicit rng(uint64_t seed) : state(seed) {}
    uint64_t next() {
        uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
        return z ^ (z >> 31);
    }
    double uniform() { return double(next() >> 11) * 0x1.0p-53; }  // [0, 1)
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
    double log_uniform(double lo, double hi) { return std::exp(uniform(std::log(lo), std::log(hi))); }
    int integer(int lo, int hi) { return lo + int(next() % uint64_t(hi - lo + 1)); }  // inclusive
};

// ---------------------------------------------------------------------------------------------
// Shapes and a scanline rasteriser (pixel (x, y) is set when its centre (x+.5, y+.5) is inside).

struct vec2 {
    double x = 0, y = 0;
};

struct shape {
    bool is_ellipse = true;
    double cx = 0, cy = 0;
    double a = 0, b = 0, theta = 0;  // ellipse: semi-axes and rotation
    std::vector<vec2> verts;         // polygon: vertices relative to (cx, cy)

    void shift(double dx, double dy) { cx += dx, cy += dy; }
    void scale(double s) {
        a *= s, b *= s;
        for (vec2& v : verts) v.x *= s, v.y *= s;
    }
};

double polygon_area(const std::vector<vec2>& v) {
    double s = 0;
    for (size_t i = 0, j = v.size() - 1; i < v.size(); j = i++) s += v[j].x * v[i].y - v[i].x * v[j].y;
    return std::fabs(s) * 0.5;
}

// A shape of about `area` pixels centred somewhere in the image (parts may fall outside: clipped).
shape random_shape(rng& r, double area) {
    shape s;
    double aspect = r.log_uniform(0.4, 2.5);
    double theta = r.uniform(0.0, kPi);
    double kind = r.uniform();
    if (kind < 0.4) {
        s.is_ellipse = true;
        s.a = std::sqrt(area * aspect / kPi);
        s.b = area / (kPi * s.a);
        s.theta = theta;
    } else {
        s.is_ellipse = false;
        std::vector<vec2> v;
        if (kind < 0.65) {  // rotated rectangle
            v = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
        } else {  // star-shaped polygon (concave), 5-12 vertices
            int n = r.integer(5, 12);
            for (int i = 0; i < n; ++i) {
                double ang = (i + r.uniform(-0.3, 0.3)) * 2 * kPi / n;
                double rad = r.uniform(0.5, 1.0);
                v.push_back({rad * std::cos(ang), rad * std::sin(ang)});
            }
        }
        double sx = std::sqrt(aspect), sy = 1 / sx, c = std::cos(theta), sn = std::sin(theta);
        for (vec2& p : v) {
            double x = p.x * sx, y = p.y * sy;
            p = {x * c - y * sn, x * sn + y * c};
        }
        double k = std::sqrt(area / polygon_area(v));
        for (vec2& p : v) p.x *= k, p.y *= k;
        s.verts = std::move(v);
    }
    s.cx = r.uniform(0.12, 0.88) * kWidth;
    s.cy = r.uniform(0.12, 0.88) * kHeight;
    return s;
}

// Fill pixel centres x + 0.5 in [x0, x1] of row y.
inline void fill_span(uint8_t* row, double x0, double x1) {
    int xs = std::max(0, int(std::ceil(x0 - 0.5)));
    int xe = std::min(kWidth - 1, int(std::floor(x1 - 0.5)));
    if (xe >= xs) std::memset(row + xs, 1, size_t(xe - xs + 1));
}

// OR a shape into a row-major kWidth x kHeight mask (writes 1).
void draw(const shape& s, uint8_t* m, std::vector<double>& xs) {
    if (s.is_ellipse) {
        double c = std::cos(s.theta), sn = std::sin(s.theta);
        double ia = 1 / (s.a * s.a), ib = 1 / (s.b * s.b);
        // Quadratic in x' = x - cx at fixed dy: A x'^2 + B x' + C <= 0.
        double A = c * c * ia + sn * sn * ib;
        double half_h = std::sqrt(s.a * s.a * sn * sn + s.b * s.b * c * c);
        int y0 = std::max(0, int(std::floor(s.cy - half_h))), y1 = std::min(kHeight - 1, int(s.cy + half_h) + 1);
        for (int y = y0; y <= y1; ++y) {
            double dy = y + 0.5 - s.cy;
            double B = 2 * dy * c * sn * (ia - ib);
            double C = dy * dy * (sn * sn * ia + c * c * ib) - 1;
            double disc = B * B - 4 * A * C;
            if (disc < 0) continue;
            double q = std::sqrt(disc);
            fill_span(m + size_t(y) * kWidth, s.cx + (-B - q) / (2 * A), s.cx + (-B + q) / (2 * A));
        }
        return;
    }
    double ymin = 1e300, ymax = -1e300;
    for (const vec2& v : s.verts) ymin = std::min(ymin, v.y + s.cy), ymax = std::max(ymax, v.y + s.cy);
    int y0 = std::max(0, int(std::floor(ymin))), y1 = std::min(kHeight - 1, int(std::ceil(ymax)));
    size_t n = s.verts.size();
    for (int y = y0; y <= y1; ++y) {
        double yc = y + 0.5;
        xs.clear();
        for (size_t i = 0, j = n - 1; i < n; j = i++) {
            double ya = s.verts[j].y + s.cy, yb = s.verts[i].y + s.cy;
            if ((ya <= yc) == (yb <= yc)) continue;  // edge does not cross this scanline
            double xa = s.verts[j].x + s.cx, xb = s.verts[i].x + s.cx;
            xs.push_back(xa + (yc - ya) * (xb - xa) / (yb - ya));
        }
        std::sort(xs.begin(), xs.end());
        for (size_t k = 0; k + 1 < xs.size(); k += 2) fill_span(m + size_t(y) * kWidth, xs[k], xs[k + 1]);
    }
}

// ---------------------------------------------------------------------------------------------
// Pairs.

enum class pred_mode { identical, shift, scale, shift_scale_blobs, miss_object, unrelated, empty };

struct pair_shapes {
    std::vector<shape> gt, pred;
    pred_mode mode = pred_mode::identical;
};

std::vector<shape> random_objects(rng& r) {
    double u = r.uniform();
    int k = u < 0.5 ? 1 : u < 0.8 ? 2 : 3;
    std::vector<shape> out;
    for (int i = 0; i < k; ++i) out.push_back(random_shape(r, r.log_uniform(0.01, 0.30 / k) * kPixels));
    return out;
}

pair_shapes make_pair_shapes(uint64_t seed, uint64_t index) {
    rng r(seed * 0x2545f4914f6cdd1dULL + index * 0x9e3779b97f4a7c15ULL + 1);
    pair_shapes p;
    p.gt = random_objects(r);
    p.pred = p.gt;
    double u = r.uniform();
    auto size_of = [](const shape& s) {
        return s.is_ellipse ? 2 * std::sqrt(s.a * s.b) : std::sqrt(polygon_area(s.verts));
    };
    auto shift_all = [&](double frac) {
        for (shape& s : p.pred) {
            double d = size_of(s) * frac;
            s.shift(r.uniform(-d, d), r.uniform(-d, d));
        }
    };
    auto scale_all = [&] {
        for (shape& s : p.pred) s.scale(r.uniform() < 0.6 ? r.uniform(1.02, 1.45) : r.uniform(0.6, 0.98));
    };
    if (u < 0.05) {
        p.mode = pred_mode::identical;
    } else if (u < 0.25) {
        p.mode = pred_mode::shift;
        shift_all(r.uniform(0.02, 0.8));
    } else if (u < 0.45) {
        p.mode = pred_mode::scale;
        scale_all();
        shift_all(0.03);
    } else if (u < 0.70) {
        p.mode = pred_mode::shift_scale_blobs;
        scale_all();
        shift_all(r.uniform(0.02, 0.3));
        int blobs = r.integer(1, 3);
        for (int i = 0; i < blobs; ++i) {
            shape b = random_shape(r, r.log_uniform(0.001, 0.02) * kPixels);
            b.is_ellipse = true;  // blobs are ellipses
            if (b.a == 0) b.a = b.b = std::sqrt(0.005 * kPixels / kPi);
            p.pred.push_back(std::move(b));
        }
    } else if (u < 0.80) {
        p.mode = pred_mode::miss_object;
        if (p.pred.size() > 1) p.pred.erase(p.pred.begin() + r.integer(0, int(p.pred.size()) - 1));
        shift_all(0.1);
    } else if (u < 0.95) {
        p.mode = pred_mode::unrelated;
        p.pred = random_objects(r);
    } else {
        p.mode = pred_mode::empty;
        p.pred.clear();
    }
    return p;
}

void rasterise(const std::vector<shape>& shapes, uint8_t* m, std::vector<double>& xs) {
    std::memset(m, 0, kPixels);
    for (const shape& s : shapes) draw(s, m, xs);
}

void transpose_to_colmajor(const uint8_t* row_major, uint8_t* col_major) {
    // Blocked so neither side thrashes the cache; the benchmark's set-up only.
    constexpr int kBlock = 64;
    for (int y0 = 0; y0 < kHeight; y0 += kBlock)
        for (int x0 = 0; x0 < kWidth; x0 += kBlock)
            for (int x = x0; x < std::min(kWidth, x0 + kBlock); ++x)
                for (int y = y0; y < std::min(kHeight, y0 + kBlock); ++y)
                    col_major[size_t(x) * kHeight + y] = row_major[size_t(y) * kWidth + x];
}

// ---------------------------------------------------------------------------------------------
// Timing.

using clock_type = std::chrono::steady_clock;

double seconds_since(clock_type::time_point t0) {
    return std::chrono::duration<double>(clock_type::now() - t0).count();
}

// Keeps a value alive for the optimiser without costing anything at run time.
template <class T>
inline void keep(const T& v) {
    asm volatile("" : : "r"(&v) : "memory");
}

struct rate {
    double best = 0, median = 0;  // units per second
};

// Runs `pass` (one pass over the data, returns the units it processed) R times, each rep repeating
// passes until at least `min_rep_s` elapsed; one untimed warm-up pass first.
rate measure(int reps, double min_rep_s, const std::function<double()>& pass) {
    pass();
    std::vector<double> rates;
    for (int i = 0; i < reps; ++i) {
        double units = 0;
        auto t0 = clock_type::now();
        double t = 0;
        do {
            units += pass();
            t = seconds_since(t0);
        } while (t < min_rep_s);
        rates.push_back(units / t);
    }
    std::sort(rates.begin(), rates.end());
    rate out;
    out.best = rates.back();
    size_t n = rates.size();
    out.median = n % 2 ? rates[n / 2] : 0.5 * (rates[n / 2 - 1] + rates[n / 2]);
    return out;
}

// ---------------------------------------------------------------------------------------------
// Options.

struct options {
    int pairs = 1000;
    uint64_t seed = 1;
    int reps = 5;
    int pool_pairs = 16;             // pairs whose pixels the encode/decode figures cycle through
    double numpy_pairs_per_s = 0;    // bench/numpy_baseline.py's figure, 0 = not given
    std::string only;                // "", eval, overlap, encode, decode, string
    std::string write_dataset;       // write the pairs as a dataset folder + predictions, then exit
};

void usage(FILE* f) {
    std::fprintf(f,
                 "usage: bench_eval [--pairs N] [--seed S] [--reps R] [--pool P] [--numpy-pairs-per-s X]\n"
                 "                  [--only eval|overlap|encode|decode|string]\n"
                 "  --pairs N   synthetic 1920x1080 GT/prediction pairs (default 1000)\n"
                 "  --seed S    generator seed (default 1); pair i depends on (S, i) only\n"
                 "  --reps R    timed repetitions; best and median are printed (default 5)\n"
                 "  --pool P    pairs whose masks the encode/decode figures cycle through (default 16)\n"
                 "  --numpy-pairs-per-s X   bench/numpy_baseline.py's pairs/s, for the summary\n"
                 "  --only SECTION          run one section (for profiling under callgrind)\n"
                 "  --write-dataset DIR     write the pairs as DIR/samples.jsonl + DIR/pred.jsonl (format v1) and\n"
                 "                          exit, to time `affordance eval` end to end\n");
}

bool parse_options(int argc, char** argv, options& o) {
    for (int i = 1; i < argc; ++i) {
        std::string_view a = argv[i];
        auto value = [&](const char* name) -> const char* {
            if (i + 1 >= argc) {
                std::fprintf(stderr, "bench_eval: %s needs a value\n", name);
                return nullptr;
            }
            return argv[++i];
        };
        auto to_int = [](const char* v, long long lo, long long& out) {
            char* end = nullptr;
            out = std::strtoll(v, &end, 10);
            return end != v && *end == 0 && out >= lo;
        };
        long long n = 0;
        const char* v = nullptr;
        if (a == "--help" || a == "-h") {
            usage(stdout);
            std::exit(0);
        } else if (a == "--pairs" || a == "--seed" || a == "--reps" || a == "--pool") {
            if (!(v = value(argv[i]))) return false;
            if (!to_int(v, a == "--seed" ? 0 : 1, n)) {
                std::fprintf(stderr, "bench_eval: bad value '%s' for %s\n", v, std::string(a).c_str());
                return false;
            }
            if (a == "--pairs") o.pairs = int(n);
            if (a == "--seed") o.seed = uint64_t(n);
            if (a == "--reps") o.reps = int(n);
            if (a == "--pool") o.pool_pairs = int(n);
        } else if (a == "--numpy-pairs-per-s") {
            if (!(v = value("--numpy-pairs-per-s"))) return false;
            char* end = nullptr;
            o.numpy_pairs_per_s = std::strtod(v, &end);
            if (end == v || *end != 0 || !(o.numpy_pairs_per_s > 0)) {
                std::fprintf(stderr, "bench_eval: bad value '%s' for --numpy-pairs-per-s\n", v);
                return false;
            }
        } else if (a == "--write-dataset") {
            if (!(v = value("--write-dataset"))) return false;
            o.write_dataset = v;
        } else if (a == "--only") {
            if (!(v = value("--only"))) return false;
            o.only = v;
            if (o.only != "eval" && o.only != "overlap" && o.only != "encode" && o.only != "decode" &&
                o.only != "string") {
                std::fprintf(stderr, "bench_eval: unknown section '%s'\n", v);
                return false;
            }
        } else {
            std::fprintf(stderr, "bench_eval: unknown option '%s'\n", argv[i]);
            usage(stderr);
            return false;
        }
    }
    return true;
}

// ---------------------------------------------------------------------------------------------
// Sanity: the figures are only worth printing when the engine answers correctly on this data.

int g_failures = 0;

void fail(const char* what, int pair) {
    if (g_failures++ < 10) std::fprintf(stderr, "bench_eval: SANITY CHECK FAILED: %s (pair %d)\n", what, pair);
}

void check_pixels(int pair, const uint8_t* gt_rm, const uint8_t* pr_rm, const uint8_t* gt_cm,
                  const aff::rle& gt, const aff::rle& pr, const std::string& gt_str, std::vector<uint8_t>& tmp) {
    // overlap vs a pixel count
    uint64_t inter = 0, uni = 0;
    for (size_t i = 0; i < kPixels; ++i) {
        bool g = gt_rm[i] != 0, p = pr_rm[i] != 0;
        inter += g && p;
        uni += g || p;
    }
    aff::overlap o = aff::rle_overlap(gt, pr);
    if (o.intersection != inter || o.union_ != uni) fail("rle_overlap differs from the pixel count", pair);
    if (aff::rle_intersection_area(gt, pr) != inter) fail("rle_intersection_area differs", pair);
    // both encoders agree
    if (!(aff::rle_encode_colmajor(gt_cm, kHeight, kWidth) == gt)) fail("rle_encode_colmajor != rle_encode", pair);
    // decoders give the pixels back
    tmp.assign(kPixels, 7);
    if (!aff::rle_decode(gt, aff::mask_span(tmp.data(), kWidth, kHeight)) ||
        std::memcmp(tmp.data(), gt_rm, kPixels) != 0)
        fail("rle_decode does not give the mask back", pair);
    tmp.assign(kPixels, 7);
    aff::rle_decode_colmajor(gt, tmp.data());
    if (std::memcmp(tmp.data(), gt_cm, kPixels) != 0) fail("rle_decode_colmajor does not give the mask back", pair);
    // string round trip
    auto back = aff::rle_from_string(gt_str, kHeight, kWidth);
    if (!back || !(back.value() == gt)) fail("rle_from_string(rle_to_string(r)) != r", pair);
}

void check_reference_vector() {
    // ref: docs/reference/coco-rle.md, test vectors (the long-counts string exercises the delta rule).
    aff::rle r;
    r.height = 1;
    r.width = 1000000 + 5 + 70000 + 3 + 17;
    r.counts = {1000000, 5, 70000, 3, 17};
    if (aff::rle_to_string(r) != "Pb`n05`[T2NQekM") fail("rle_to_string of the reference vector", -1);
    auto back = aff::rle_from_string("Pb`n05`[T2NQekM", r.height, r.width);
    if (!back || !(back.value() == r)) fail("rle_from_string of the reference vector", -1);
    if (aff::rle_from_string("Pb`n05`[T2NQekM", r.height, r.width + 1)) fail("a bad counts sum was accepted", -1);
}

// ---------------------------------------------------------------------------------------------

double mbps(double pixels_per_s) { return pixels_per_s / 1e6; }

void print_rate_mbps(const char* name, const rate& r, const char* note = "") {
    std::printf("  %-34s %10.0f MB/s best  %10.0f MB/s median%s\n", name, mbps(r.best), mbps(r.median), note);
}

const char* verdict(double value, double target) { return value >= target ? "MET" : "NOT MET"; }

}  // namespace

int main(int argc, char** argv) {
    options opt;
    if (!parse_options(argc, argv, opt)) return 2;
    const bool all = opt.only.empty();
    const int n = opt.pairs;
    const int pool = std::min(opt.pool_pairs, n);

    std::printf("bench_eval: %d pairs of %dx%d masks, seed %" PRIu64 ", %d reps (best and median), single thread\n",
                n, kWidth, kHeight, opt.seed, opt.reps);

    // --- generate: masks -> RLE -> compressed strings (as an evaluator reads them) ----------------
    auto t_gen = clock_type::now();
    std::vector<std::string> gt_str(n), pr_str(n);
    std::vector<aff::rle> gt_rle(n), pr_rle(n);
    std::vector<uint8_t> pixels_pool_rm(size_t(2) * pool * kPixels), pixels_pool_cm(size_t(2) * pool * kPixels);
    {
        std::vector<uint8_t> gt_m(kPixels), pr_m(kPixels), tmp;
        std::vector<double> xs;
        int mode_count[7] = {};
        check_reference_vector();
        for (int i = 0; i < n; ++i) {
            pair_shapes ps = make_pair_shapes(opt.seed, uint64_t(i));
            ++mode_count[int(ps.mode)];
            rasterise(ps.gt, gt_m.data(), xs);
            rasterise(ps.pred, pr_m.data(), xs);
            gt_rle[i] = aff::rle_encode(aff::mask_view(gt_m.data(), kWidth, kHeight));
            pr_rle[i] = aff::rle_encode(aff::mask_view(pr_m.data(), kWidth, kHeight));
            gt_str[i] = aff::rle_to_string(gt_rle[i]);
            pr_str[i] = aff::rle_to_string(pr_rle[i]);
            if (i < pool) {
                uint8_t* rm = pixels_pool_rm.data() + size_t(2 * i) * kPixels;
                uint8_t* cm = pixels_pool_cm.data() + size_t(2 * i) * kPixels;
                std::memcpy(rm, gt_m.data(), kPixels);
                std::memcpy(rm + kPixels, pr_m.data(), kPixels);
                transpose_to_colmajor(rm, cm);
                transpose_to_colmajor(rm + kPixels, cm + kPixels);
                if (i < 8) check_pixels(i, rm, rm + kPixels, cm, gt_rle[i], pr_rle[i], gt_str[i], tmp);
            }
        }
        double gen_s = seconds_since(t_gen);
        size_t chars = 0, counts = 0;
        for (int i = 0; i < n; ++i) {
            chars += gt_str[i].size() + pr_str[i].size();
            counts += gt_rle[i].counts.size() + pr_rle[i].counts.size();
        }
        std::printf("generated in %.1f s: %.0f counts and %.0f string bytes per mask on average\n", gen_s,
                    double(counts) / (2.0 * n), double(chars) / (2.0 * n));
        std::printf("prediction modes: identical %d, shift %d, scale %d, shift+scale+blobs %d, missed object %d, "
                    "unrelated %d, empty %d\n",
                    mode_count[0], mode_count[1], mode_count[2], mode_count[3], mode_count[4], mode_count[5],
                    mode_count[6]);
        if (!opt.write_dataset.empty()) {
            // The pairs as a dataset folder + predictions file, for timing `affordance eval` end to end.
            std::string samples, preds;
            for (int i = 0; i < n; ++i) {
                aff::sample sm;
                sm.id = "pair" + std::to_string(i);
                sm.image = "images/" + sm.id + ".png";  // never read: eval reads masks only
                sm.width = kWidth;
                sm.height = kHeight;
                sm.gt_masks.push_back(aff::mask_ref{gt_rle[i], {}});
                samples += aff::sample_to_json(sm) + "\n";
                aff::prediction pd;
                pd.id = sm.id;
                pd.has_masks = true;
                pd.masks.push_back(pr_rle[i]);
                preds += aff::prediction_to_json(pd) + "\n";
            }
            auto put = [](const std::string& path, const std::string& text) {
                FILE* f = std::fopen(path.c_str(), "wb");
                bool ok = f && std::fwrite(text.data(), 1, text.size(), f) == text.size();
                if (f) ok = std::fclose(f) == 0 && ok;
                return ok;
            };
            if (!put(opt.write_dataset + "/samples.jsonl", samples) || !put(opt.write_dataset + "/pred.jsonl", preds)) {
                std::fprintf(stderr, "bench_eval: cannot write into %s (does the folder exist?)\n", opt.write_dataset.c_str());
                return 1;
            }
            std::printf("wrote %s/samples.jsonl (%.1f MB) and pred.jsonl (%.1f MB)\n", opt.write_dataset.c_str(),
                        samples.size() / 1e6, preds.size() / 1e6);
            return 0;
        }
        // IoU spread (from the engine, checked above on the first pairs).
        int hist[10] = {};
        for (int i = 0; i < n; ++i) {
            aff::overlap o = aff::rle_overlap(gt_rle[i], pr_rle[i]);
            double iou = o.union_ ? double(o.intersection) / double(o.union_) : 0.0;
            ++hist[std::min(9, int(iou * 10))];
        }
        std::printf("IoU histogram (0.1 bins):");
        for (int b = 0; b < 10; ++b) std::printf(" %d", hist[b]);
        std::printf("\n");
    }
    if (g_failures) {
        std::fprintf(stderr, "bench_eval: %d sanity check(s) failed; no figures printed\n", g_failures);
        return 1;
    }

    const int reps = opt.reps;
    const double min_rep_s = 0.1;  // each rep repeats passes for at least this long
    uint64_t sink = 0;  // checksum of every output, printed at the end

    // --- 1. eval throughput from compressed RLE ------------------------------------------------------
    rate eval{}, overlap_only{};
    if (all || opt.only == "eval") {
        aff::rle gbuf, pbuf;
        std::vector<aff::sample_overlap> samples;
        samples.reserve(size_t(n));
        int parse_errors = 0;
        aff::seg_metrics last{};
        eval = measure(reps, min_rep_s, [&] {
            samples.clear();
            for (int i = 0; i < n; ++i) {
                aff::sample_overlap s;
                bool ok_gt = bool(aff::rle_from_string_into(gt_str[i], kHeight, kWidth, gbuf));
                bool ok_pr = ok_gt && bool(aff::rle_from_string_into(pr_str[i], kHeight, kWidth, pbuf));
                if (ok_pr) {
                    aff::overlap o = aff::rle_overlap(gbuf, pbuf);
                    s.intersection = o.intersection;
                    s.union_ = o.union_;
                } else {
                    ++parse_errors;
                    s.missing = true;
                    s.union_ = ok_gt ? aff::rle_area(gbuf) : 0;
                }
                samples.push_back(s);
            }
            last = aff::seg_metrics_compute(samples);
            keep(last);
            return double(n);
        });
        sink += uint64_t(last.sum_intersection) + uint64_t(last.giou * 1e9);
        std::printf("\n[eval] parse 2 compressed strings + rle_overlap per pair, seg_metrics_compute per pass\n");
        std::printf("  %-34s %10.0f pairs/s best %10.0f pairs/s median  (%.2f us/pair)\n", "eval from strings",
                    eval.best, eval.median, 1e6 / eval.best);
        std::printf("  metrics: gIoU %.6f  cIoU %.6f  P@50 %.4f  P@50:95 %.4f  count %" PRId64
                    "  empty-both %" PRId64 "  parse errors %d\n",
                    last.giou, last.ciou, last.p50, last.p50_95, last.count, last.empty_both, parse_errors);
    }
    if (all || opt.only == "overlap") {
        overlap_only = measure(reps, min_rep_s, [&] {
            uint64_t acc = 0;
            for (int i = 0; i < n; ++i) {
                aff::overlap o = aff::rle_overlap(gt_rle[i], pr_rle[i]);
                acc += o.intersection ^ o.union_;
            }
            sink += acc;
            return double(n);
        });
        std::printf("  %-34s %10.0f pairs/s best %10.0f pairs/s median  (%.2f us/pair)\n",
                    "rle_overlap on parsed counts", overlap_only.best, overlap_only.median, 1e6 / overlap_only.best);
    }

    // --- 2. codec throughput in MB/s of mask pixels ---------------------------------------------------
    const int masks = 2 * pool;
    const double pool_pixels = double(masks) * double(kPixels);
    rate enc_cm{}, enc_rm{}, dec_cm{}, dec_rm{}, to_str{}, from_str{}, from_str_into{};
    if (all || opt.only == "encode" || opt.only == "decode") {
        std::printf("\n[codec] %d masks cycled (%.0f MB of pixels each layout), MB = 1e6 bytes of mask pixels\n",
                    masks, pool_pixels / 1e6);
    }
    if (all || opt.only == "encode") {
        enc_cm = measure(reps, min_rep_s, [&] {
            for (int m = 0; m < masks; ++m) {
                aff::rle r = aff::rle_encode_colmajor(pixels_pool_cm.data() + size_t(m) * kPixels, kHeight, kWidth);
                sink += r.counts.size() + r.counts[r.counts.size() / 2];
            }
            return pool_pixels;
        });
        enc_rm = measure(reps, min_rep_s, [&] {
            for (int m = 0; m < masks; ++m) {
                aff::rle r =
                    aff::rle_encode(aff::mask_view(pixels_pool_rm.data() + size_t(m) * kPixels, kWidth, kHeight));
                sink += r.counts.size() + r.counts[r.counts.size() / 2];
            }
            return pool_pixels;
        });
        print_rate_mbps("rle_encode_colmajor", enc_cm, "  (vs maskApi.c rleEncode)");
        print_rate_mbps("rle_encode (row-major)", enc_rm);
    }
    if (all || opt.only == "decode") {
        std::vector<aff::rle> pool_rle;
        for (int i = 0; i < pool; ++i) pool_rle.push_back(gt_rle[i]), pool_rle.push_back(pr_rle[i]);
        // Headline: each mask decodes into its own buffer (as pycocotools returns a new array), so the
        // writes stream through memory; then into one reused buffer that stays in cache, for reference.
        std::vector<uint8_t> outs(size_t(masks) * kPixels);
        auto decode_cm = [&](bool reuse) {
            for (int m = 0; m < masks; ++m) {
                uint8_t* out = outs.data() + (reuse ? 0 : size_t(m) * kPixels);
                aff::rle_decode_colmajor(pool_rle[size_t(m)], out);
                sink += out[kPixels / 2] + out[kPixels / 3];
                keep(out[0]);
            }
            return pool_pixels;
        };
        auto decode_rm = [&](bool reuse) {
            for (int m = 0; m < masks; ++m) {
                uint8_t* out = outs.data() + (reuse ? 0 : size_t(m) * kPixels);
                bool ok = bool(aff::rle_decode(pool_rle[size_t(m)], aff::mask_span(out, kWidth, kHeight)));
                sink += ok + out[kPixels / 2] + out[kPixels / 3];
                keep(out[0]);
            }
            return pool_pixels;
        };
        dec_cm = measure(reps, min_rep_s, [&] { return decode_cm(false); });
        dec_rm = measure(reps, min_rep_s, [&] { return decode_rm(false); });
        rate dec_cm_hot = measure(reps, min_rep_s, [&] { return decode_cm(true); });
        rate dec_rm_hot = measure(reps, min_rep_s, [&] { return decode_rm(true); });
        print_rate_mbps("rle_decode_colmajor", dec_cm, "  (vs maskApi.c rleDecode)");
        print_rate_mbps("rle_decode (row-major)", dec_rm);
        print_rate_mbps("rle_decode_colmajor, 1 buffer", dec_cm_hot, "  (output reused: stays in cache)");
        print_rate_mbps("rle_decode (row-major), 1 buffer", dec_rm_hot, "  (output reused: stays in cache)");
    }
    if (all || opt.only == "string") {
        size_t chars = 0;
        for (int i = 0; i < n; ++i) chars += gt_str[i].size() + pr_str[i].size();
        const double all_pixels = 2.0 * n * double(kPixels);
        const double mb_text_per_pass = double(chars) / 1e6;
        to_str = measure(reps, min_rep_s, [&] {
            for (int i = 0; i < n; ++i) {
                std::string s1 = aff::rle_to_string(gt_rle[i]);
                std::string s2 = aff::rle_to_string(pr_rle[i]);
                sink += s1.size() + s2.size() + uint8_t(s1[s1.size() / 2]);
            }
            return all_pixels;
        });
        from_str = measure(reps, min_rep_s, [&] {
            for (int i = 0; i < n; ++i) {
                auto a = aff::rle_from_string(gt_str[i], kHeight, kWidth);
                auto b = aff::rle_from_string(pr_str[i], kHeight, kWidth);
                sink += (a ? a->counts.size() : 0) + (b ? b->counts.size() : 0);
            }
            return all_pixels;
        });
        aff::rle buf;
        from_str_into = measure(reps, min_rep_s, [&] {
            for (int i = 0; i < n; ++i) {
                bool ok = bool(aff::rle_from_string_into(gt_str[i], kHeight, kWidth, buf));
                sink += ok + buf.counts.size();
                ok = bool(aff::rle_from_string_into(pr_str[i], kHeight, kWidth, buf));
                sink += ok + buf.counts.size();
            }
            return all_pixels;
        });
        std::printf("\n[strings] all %d RLEs; MB/s of mask pixels (and of RLE text, %.1f MB per pass)\n", 2 * n,
                    mb_text_per_pass);
        auto text_rate = [&](const rate& r) { return r.best / all_pixels * mb_text_per_pass; };
        char note[96];
        std::snprintf(note, sizeof note, "  (%.0f MB/s of text)", text_rate(to_str));
        print_rate_mbps("rle_to_string", to_str, note);
        std::snprintf(note, sizeof note, "  (%.0f MB/s of text)", text_rate(from_str));
        print_rate_mbps("rle_from_string", from_str, note);
        std::snprintf(note, sizeof note, "  (%.0f MB/s of text)", text_rate(from_str_into));
        print_rate_mbps("rle_from_string_into", from_str_into, note);
    }

    // --- 3. summary ------------------------------------------------------------------------------------
    if (all) {
        const double eval_target = kIssueNumpyPairsPerS * kIssueTargetSpeedup;
        const double codec_target = kPycocoMBPerS * kCodecTargetSpeedup;
        std::printf("\n== summary (best of %d reps, single thread) ==\n", reps);
        std::printf("eval from compressed RLE   %10.0f pairs/s  = %6.0fx the issue's numpy ~%.0f pairs/s "
                    "(target >= %.0fx, %.0f pairs/s): %s\n",
                    eval.best, eval.best / kIssueNumpyPairsPerS, kIssueNumpyPairsPerS, kIssueTargetSpeedup,
                    eval_target, verdict(eval.best, eval_target));
        if (opt.numpy_pairs_per_s > 0) {
            std::printf("                                              = %6.0fx numpy_baseline.py here, %.1f pairs/s "
                        "(target >= %.0fx): %s\n",
                        eval.best / opt.numpy_pairs_per_s, opt.numpy_pairs_per_s, kIssueTargetSpeedup,
                        verdict(eval.best / opt.numpy_pairs_per_s, kIssueTargetSpeedup));
        } else {
            std::printf("  (run bench/numpy_baseline.py and pass its pairs/s with --numpy-pairs-per-s)\n");
        }
        auto codec_line = [&](const char* name, const rate& r, bool fair) {
            double v = mbps(r.best);
            std::printf("%-26s %10.0f MB/s     = %6.2fx maskApi.c ~%.0f MB/s (target >= %.0fx, %.0f MB/s): %s%s\n",
                        name, v, v / kPycocoMBPerS, kPycocoMBPerS, kCodecTargetSpeedup, codec_target,
                        verdict(v, codec_target), fair ? "" : "  [row-major: informational]");
        };
        codec_line("rle_encode_colmajor", enc_cm, true);
        codec_line("rle_decode_colmajor", dec_cm, true);
        codec_line("rle_encode (row-major)", enc_rm, false);
        codec_line("rle_decode (row-major)", dec_rm, false);
    }
    std::printf("\nchecksum %" PRIu64 " (of all outputs; varies with the number of passes timed)\n", sink);
    return 0;
}
