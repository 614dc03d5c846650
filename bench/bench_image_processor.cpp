// bench_image_processor - the Qwen2.5-VL image processor's time per image (aff/image_processor.h), the
// resize alone (aff/resample.h) and the rest (rescale, normalise, flatten), on deterministic noise images;
// process CPU time, best and median of R reps after a warm-up.
// Figures only (bench/README.md); the NumPy + Pillow transcription is timed by bench_image_processor.py.
//
//   build/bin/bench_image_processor [--reps R]
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <vector>

#include "aff/image_processor.h"
#include "aff/resample.h"

namespace {

aff::rgb_image noise(int w, int h, uint32_t seed) {
    aff::rgb_image im;
    im.width = w;
    im.height = h;
    im.pixels.resize(size_t(w) * size_t(h) * 3);
    uint32_t s = seed;
    for (uint8_t& p : im.pixels) {
        s = s * 1664525u + 1013904223u;
        p = uint8_t(s >> 24);
    }
    return im;
}

template <class F>
std::pair<double, double> time_ms(int reps, F&& f) {
    f();  // warm-up
    std::vector<double> t;
    for (int r = 0; r < reps; ++r) {
        // Process CPU time (one thread): on a shared, loaded machine wall time mostly measures the others.
        const std::clock_t c0 = std::clock();
        f();
        t.push_back(1000.0 * double(std::clock() - c0) / CLOCKS_PER_SEC);
    }
    std::sort(t.begin(), t.end());
    return {t.front(), t[t.size() / 2]};
}

}  // namespace

int main(int argc, char** argv) {
    int reps = 7;
    for (int i = 1; i + 1 < argc; ++i)
        if (std::strcmp(argv[i], "--reps") == 0) reps = std::max(1, std::atoi(argv[i + 1]));
    struct bench_case {
        const char* name;
        int w, h;
        int64_t max_pixels;
    };
    const bench_case cases[] = {
        {"840x840 (unchanged, 7B config)", 840, 840, 12845056},
        {"1000x750 -> 1008x756 (7B config)", 1000, 750, 12845056},
        {"4000x3000 -> 4004x2996 (7B config)", 4000, 3000, 12845056},
        {"4000x3000 -> max_pixels 1003520", 4000, 3000, 1003520},
    };
    std::printf("bench_image_processor: best / median of %d reps, one thread, CPU ms per image\n", reps);
    std::printf("%-38s %12s %12s %12s %10s\n", "case", "resize", "preprocess", "(median)", "patches");
    for (const bench_case& c : cases) {
        aff::qwen_image_config cfg;
        cfg.min_pixels = 3136;
        cfg.max_pixels = c.max_pixels;
        const aff::rgb_image im = noise(c.w, c.h, 7);
        aff::result<aff::extent> to = aff::qwen_smart_resize(c.h, c.w, cfg);
        if (!to) return 1;
        size_t sink = 0;
        auto rz = time_ms(reps, [&] { sink += aff::rgb_resize_pil(im, *to, cfg.resample).pixels.size(); });
        int64_t rows = 0;
        auto pp = time_ms(reps, [&] {
            auto pv = aff::qwen_image_preprocess(im, cfg);
            rows = pv ? pv->rows : -1;
        });
        const bool same = to->width == c.w && to->height == c.h;
        char resize_ms[32] = "-";
        if (!same) std::snprintf(resize_ms, sizeof resize_ms, "%.2f", rz.first);
        std::printf("%-38s %12s %12.2f %12.2f %10lld\n", c.name, resize_ms, pp.first, pp.second,
                    (long long)rows);
        if (sink == 0 && !same) return 1;
    }
    return 0;
}
