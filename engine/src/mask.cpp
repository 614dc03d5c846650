#include "aff/mask.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace aff {

int64_t mask_area(mask_view m) {
    int64_t n = 0;
    for (int y = 0; y < m.height; ++y) {
        const uint8_t* r = m.row(y);
        for (int x = 0; x < m.width; ++x) n += r[x] != 0;
    }
    return n;
}

bool mask_bbox(mask_view m, box& b) {
    int x1 = m.width, y1 = m.height, x2 = -1, y2 = -1;
    for (int y = 0; y < m.height; ++y) {
        const uint8_t* r = m.row(y);
        int first = -1, last = -1;
        for (int x = 0; x < m.width; ++x)
            if (r[x]) { first = x; break; }
        if (first < 0) continue;
        for (int x = m.width - 1; x >= first; --x)
            if (r[x]) { last = x; break; }
        x1 = std::min(x1, first);
        x2 = std::max(x2, last);
        if (y1 == m.height) y1 = y;
        y2 = y;
    }
    if (x2 < 0) return false;
    b = {double(x1), double(y1), double(x2), double(y2)};
    return true;
}

namespace {

// Squared distance transform of a sampled function in 1-D (Felzenszwalb & Huttenlocher 2012).
// f: n input values; d: n outputs; v, z: scratch of n and n+1.
void edt_1d(const double* f, double* d, int n, int* v, double* z) {
    auto cross = [&](int q, int p) {
        return ((f[q] + double(q) * q) - (f[p] + double(p) * p)) / (2.0 * q - 2.0 * p);
    };
    int k = 0;
    v[0] = 0;
    z[0] = -std::numeric_limits<double>::infinity();
    z[1] = std::numeric_limits<double>::infinity();
    for (int q = 1; q < n; ++q) {
        double s = cross(q, v[k]);
        while (s <= z[k]) {  // z[0] = -inf ends the loop at k = 0
            --k;
            s = cross(q, v[k]);
        }
        ++k;
        v[k] = q;
        z[k] = s;
        z[k + 1] = std::numeric_limits<double>::infinity();
    }
    k = 0;
    for (int q = 0; q < n; ++q) {
        while (z[k + 1] < q) ++k;
        double dq = double(q) - v[k];
        d[q] = dq * dq + f[v[k]];
    }
}

}  // namespace

std::vector<double> mask_distance_sq(mask_view m) {
    const int w = m.width, h = m.height;
    std::vector<double> out(size_t(w) * h, 0.0);
    if (w == 0 || h == 0) return out;
    // Pixels outside the image are not background: a foreground column with no background keeps
    // this "far" value, which stays far larger than any real squared distance.
    const double far = 1e20;
    const int n = std::max(w, h);
    std::vector<double> f(n), d(n), z(n + 1);
    std::vector<int> v(n);
    // Columns.
    for (int x = 0; x < w; ++x) {
        for (int y = 0; y < h; ++y) f[y] = m.at(x, y) ? far : 0.0;
        edt_1d(f.data(), d.data(), h, v.data(), z.data());
        for (int y = 0; y < h; ++y) out[size_t(y) * w + x] = d[y];
    }
    // Rows.
    for (int y = 0; y < h; ++y) {
        double* r = out.data() + size_t(y) * w;
        std::memcpy(f.data(), r, sizeof(double) * w);
        edt_1d(f.data(), d.data(), w, v.data(), z.data());
        for (int x = 0; x < w; ++x) r[x] = m.at(x, y) ? std::min(d[x], far) : 0.0;
    }
    return out;
}

bool mask_point(mask_view m, point& p, point_method method) {
    if (method == point_method::centroid) {
        double sx = 0, sy = 0;
        int64_t n = 0;
        for (int y = 0; y < m.height; ++y) {
            const uint8_t* r = m.row(y);
            for (int x = 0; x < m.width; ++x)
                if (r[x]) { sx += x; sy += y; ++n; }
        }
        if (n == 0) return false;
        p = {std::floor(sx / double(n) + 0.5), std::floor(sy / double(n) + 0.5)};
        return true;
    }
    std::vector<double> d = mask_distance_sq(m);
    double best = 0;
    int bx = -1, by = -1;
    for (int y = 0; y < m.height; ++y)
        for (int x = 0; x < m.width; ++x) {
            double v = d[size_t(y) * m.width + x];
            if (m.at(x, y) && (bx < 0 || v > best)) { best = v; bx = x; by = y; }
        }
    if (bx < 0) return false;
    p = {double(bx), double(by)};
    return true;
}

status mask_union_into(mask_span dst, mask_view src) {
    if (dst.width != src.width || dst.height != src.height)
        return make_error(errc::size_mismatch, "mask sizes differ: " + std::to_string(dst.width) + "x" +
                                                   std::to_string(dst.height) + " vs " +
                                                   std::to_string(src.width) + "x" + std::to_string(src.height));
    for (int y = 0; y < dst.height; ++y) {
        uint8_t* d = dst.row(y);
        const uint8_t* s = src.row(y);
        for (int x = 0; x < dst.width; ++x) d[x] = (d[x] || s[x]) ? 1 : 0;
    }
    return ok();
}

}  // namespace aff
