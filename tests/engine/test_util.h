// test_util.h - helpers shared by the engine tests: a portable seeded PRNG and brute-force oracles.
//
// std::mt19937's output sequence is fixed by the standard, but the <random> distributions are not
// (libstdc++ and libc++ differ), so every range is derived here from the raw 32-bit outputs. The same
// seed therefore gives the same masks natively and under node as wasm.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "aff/mask.h"

namespace test_util {

struct rng {
    std::mt19937 gen;
    explicit rng(uint32_t seed) : gen(seed) {}
    uint32_t next() { return uint32_t(gen() & 0xffffffffu); }
    // An integer in [lo, hi] (modulo bias does not matter here).
    int range(int lo, int hi) { return lo + int(next() % uint32_t(hi - lo + 1)); }
    // True with probability per_mille / 1000.
    bool chance(uint32_t per_mille) { return next() % 1000u < per_mille; }
};

// A random w x h mask of one of several kinds: noise of random density, a few rectangles (long runs,
// runs crossing column boundaries), all zero, all one.
inline aff::mask random_mask(rng& r, int w, int h) {
    aff::mask m(w, h);
    aff::mask_span s = m.span();
    const int kind = r.range(0, 9);
    if (kind <= 3) {  // noise
        const uint32_t density = uint32_t(r.range(0, 1000));
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) s.set(x, y, r.chance(density) ? uint8_t(r.range(1, 255)) : 0);
    } else if (kind <= 7) {  // rectangles
        const int n = r.range(1, 4);
        for (int i = 0; i < n && w > 0 && h > 0; ++i) {
            const int x1 = r.range(0, w - 1), x2 = r.range(x1, w - 1);
            const int y1 = r.range(0, h - 1), y2 = r.range(y1, h - 1);
            for (int y = y1; y <= y2; ++y)
                for (int x = x1; x <= x2; ++x) s.set(x, y, 1);
        }
    } else if (kind == 9) {  // all one (kind 8 stays all zero)
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) s.set(x, y, 1);
    }
    return m;
}

// Column-major COCO runs computed the obvious way (zeros first; a 0-pixel mask gives [0], as
// maskApi.c rleEncode does). ref: docs/reference/coco-rle.md, Semantics.
inline std::vector<uint32_t> brute_counts(aff::mask_view m) {
    std::vector<uint32_t> counts;
    bool prev = false;
    uint32_t run = 0;
    for (int x = 0; x < m.width; ++x) {
        for (int y = 0; y < m.height; ++y) {
            const bool v = m.at(x, y);
            if (v != prev) {
                counts.push_back(run);
                run = 0;
                prev = v;
            }
            ++run;
        }
    }
    counts.push_back(run);
    return counts;
}

inline int64_t brute_area(aff::mask_view m) {
    int64_t n = 0;
    for (int y = 0; y < m.height; ++y)
        for (int x = 0; x < m.width; ++x) n += m.at(x, y) ? 1 : 0;
    return n;
}

inline bool same_pixels(aff::mask_view a, aff::mask_view b) {
    if (a.width != b.width || a.height != b.height) return false;
    for (int y = 0; y < a.height; ++y)
        for (int x = 0; x < a.width; ++x)
            if (a.at(x, y) != b.at(x, y)) return false;
    return true;
}

}  // namespace test_util
