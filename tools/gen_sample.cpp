// gen_sample.cpp - renders the bundled sample dataset (assets/sample) and a simulated predictions file.
//
//   gen_sample --out assets/sample
//
// Writes DIR/samples.jsonl, DIR/dataset.json, DIR/predictions.jsonl, DIR/images/*.png, DIR/masks/*.png.
// Twelve household objects are drawn procedurally (filled polygons, ellipses, rounded rectangles, rings,
// tubes; Lambert + Blinn shading; no anti-aliasing, so every pixel belongs to exactly one shape) on
// varied backgrounds and at varied sizes, so that the 840x840 model-space mapping is exercised
// (ref: docs/reference/affordance-r1.md section 2). While drawing, every pixel also records which
// part covers it; a part's GT mask is the set of pixels whose label is that part, so occlusion is exact.
// GT boxes and points follow the Seg-Zero recipe (section 3): aff::mask_bbox and aff::mask_point.
//
// The predictions imitate a real Affordance-R1 run: responses in the <think>/<rethink>/<answer> format
// with 840-space boxes and points (GT mapped with aff::box_original_to_model plus a seeded jitter), some
// malformed as the released model really writes them (tests/fixtures/affordance-r1-outputs), and a
// simulated SAM mask per sample in original pixels (the GT mask shifted, dilated, eroded, leaking into
// the rest of the object, the wrong part, or empty), tuned to a target IoU per sample.
//
// Deterministic: one fixed seed, a hand-written PRNG (std:: distributions differ between standard
// libraries), no clock, no external data. Running it twice gives byte-identical files.
#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <vector>

#include "aff/dataset.h"
#include "aff/geometry.h"
#include "aff/image.h"
#include "aff/mask.h"
#include "aff/rle.h"

namespace {

constexpr uint64_t kSeed = 0xAFF0'5A4D'2025'0001ULL;  // the one seed everything derives from
constexpr double kPi = 3.14159265358979323846;

// ------------------------------------------------------------------------------------------------
// Deterministic randomness.

struct rng {  // splitmix64
    uint64_t state;
    explicit rng(uint64_t seed) : state(seed) {}
    uint64_t next() {
        uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
        return z ^ (z >> 31);
    }
    double uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }   // [0, 1)
    int irange(int lo, int hi) { return lo + int(next() % uint64_t(hi - lo + 1)); }  // [lo, hi]
};

uint64_t fnv1a(const char* s) {
    uint64_t h = 0xcbf29ce484222325ULL;
    for (; *s; ++s) h = (h ^ uint8_t(*s)) * 0x100000001b3ULL;
    return h;
}

// A stable pseudo-random value in [0, 1) for an integer cell (tile tones, plank tones).
double hash01(int i, int j, uint64_t salt) {
    rng r(kSeed ^ salt ^ (uint64_t(uint32_t(i)) << 32) ^ uint64_t(uint32_t(j)) * 0x9E3779B1ULL);
    return r.uniform();
}

// ------------------------------------------------------------------------------------------------
// Colours, vectors, the canvas.

struct color {
    double r = 0, g = 0, b = 0;
};
color rgb8(int r, int g, int b) {
    return {r / 255.0, g / 255.0, b / 255.0};
}
color operator*(color c, double k) {
    return {c.r * k, c.g * k, c.b * k};
}
color operator+(color a, color b) {
    return {a.r + b.r, a.g + b.g, a.b + b.b};
}
color mix(color a, color b, double t) {
    return a * (1 - t) + b * t;
}

struct vec3 {
    double x = 0, y = 0, z = 0;
};
vec3 normalize(vec3 v) {
    double n = std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z);
    return n > 0 ? vec3{v.x / n, v.y / n, v.z / n} : vec3{0, 0, 1};
}
double dot(vec3 a, vec3 b) {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

// Light from the upper left, in front of the image plane (image axes: x right, y down, z to viewer).
const vec3 kLight = normalize({-0.5, -0.65, 0.75});

// Pixel labels: which shape covers a pixel. Parts that afford something get small ids; the rest of
// the main object is kObject; props around it (a cutting board, a napkin) are kProp.
constexpr uint8_t kBackground = 0;
constexpr uint8_t kObject = 10;
constexpr uint8_t kProp = 20;

uint8_t to8(double v) {
    return uint8_t(std::lround(std::clamp(v, 0.0, 1.0) * 255.0));
}

struct canvas {
    int w = 0, h = 0;
    std::vector<uint8_t> rgb;     // row-major, 3 bytes a pixel
    std::vector<uint8_t> labels;  // row-major, one label a pixel
    canvas(int width, int height)
        : w(width), h(height), rgb(size_t(width) * height * 3, 0), labels(size_t(width) * height, 0) {}
    void set(int x, int y, color c, uint8_t label) {
        size_t i = size_t(y) * w + x;
        rgb[3 * i] = to8(c.r);
        rgb[3 * i + 1] = to8(c.g);
        rgb[3 * i + 2] = to8(c.b);
        labels[i] = label;
    }
    void darken(int x, int y, double k) {
        size_t i = size_t(y) * w + x;
        for (int c = 0; c < 3; ++c) rgb[3 * i + c] = to8(rgb[3 * i + c] / 255.0 * k);
    }
    aff::mask part_mask(uint8_t label) const {
        aff::mask m(w, h);
        for (size_t i = 0; i < labels.size(); ++i) m.data()[i] = labels[i] == label ? 1 : 0;
        return m;
    }
    aff::mask object_mask() const {  // the main object, every part of it
        aff::mask m(w, h);
        for (size_t i = 0; i < labels.size(); ++i)
            m.data()[i] = labels[i] != kBackground && labels[i] <= kObject ? 1 : 0;
        return m;
    }
};

void fill_background(canvas& cv, const std::function<color(int, int)>& f) {
    for (int y = 0; y < cv.h; ++y)
        for (int x = 0; x < cv.w; ++x) cv.set(x, y, f(x, y), kBackground);
}

// ------------------------------------------------------------------------------------------------
// Shapes, in an object's local design units. A transform places the object (scale, rotation, offset).

struct xform {
    double tx = 0, ty = 0, s = 1, a = 0;  // pixel = t + s * R(a) * local
    void to_px(double lx, double ly, double& px, double& py) const {
        double c = std::cos(a), sn = std::sin(a);
        px = tx + s * (c * lx - sn * ly);
        py = ty + s * (sn * lx + c * ly);
    }
    void to_local(double px, double py, double& lx, double& ly) const {
        double c = std::cos(a), sn = std::sin(a), dx = px - tx, dy = py - ty;
        lx = (c * dx + sn * dy) / s;
        ly = (-sn * dx + c * dy) / s;
    }
};

struct shape {
    std::function<bool(double, double)> inside;
    double x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // local bounding box
};

shape rect(double x0, double y0, double x1, double y1) {
    return {[=](double x, double y) { return x >= x0 && x <= x1 && y >= y0 && y <= y1; }, x0, y0, x1, y1};
}
shape ellipse(double cx, double cy, double rx, double ry) {
    return {[=](double x, double y) {
                double u = (x - cx) / rx, v = (y - cy) / ry;
                return u * u + v * v <= 1.0;
            },
            cx - rx, cy - ry, cx + rx, cy + ry};
}
shape rrect(double cx, double cy, double hw, double hh, double r) {
    return {[=](double x, double y) {
                double qx = std::max(std::abs(x - cx) - (hw - r), 0.0);
                double qy = std::max(std::abs(y - cy) - (hh - r), 0.0);
                return std::abs(x - cx) <= hw && std::abs(y - cy) <= hh && qx * qx + qy * qy <= r * r;
            },
            cx - hw, cy - hh, cx + hw, cy + hh};
}
// A tube from (ax, ay) to (bx, by) whose radius goes from r0 to r1, with round ends.
shape tube(double ax, double ay, double bx, double by, double r0, double r1) {
    double rm = std::max(r0, r1);
    return {[=](double x, double y) {
                double dx = bx - ax, dy = by - ay;
                double t = std::clamp(((x - ax) * dx + (y - ay) * dy) / (dx * dx + dy * dy), 0.0, 1.0);
                double qx = ax + t * dx - x, qy = ay + t * dy - y, r = r0 + (r1 - r0) * t;
                return qx * qx + qy * qy <= r * r;
            },
            std::min(ax, bx) - rm, std::min(ay, by) - rm, std::max(ax, bx) + rm, std::max(ay, by) + rm};
}
struct pt {
    double x, y;
};
shape polygon(std::vector<pt> v) {  // even-odd rule, pixel centres
    double x0 = 1e30, y0 = 1e30, x1 = -1e30, y1 = -1e30;
    for (const pt& p : v) {
        x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
    }
    return {[v](double x, double y) {
                bool in = false;
                for (size_t i = 0, j = v.size() - 1; i < v.size(); j = i++) {
                    if ((v[i].y > y) != (v[j].y > y) &&
                        x < (v[j].x - v[i].x) * (y - v[i].y) / (v[j].y - v[i].y) + v[i].x)
                        in = !in;
                }
                return in;
            },
            x0, y0, x1, y1};
}
shape minus(shape a, shape b) {
    shape s = a;
    s.inside = [a, b](double x, double y) { return a.inside(x, y) && !b.inside(x, y); };
    return s;
}
shape intersect(shape a, shape b) {
    shape s{[a, b](double x, double y) { return a.inside(x, y) && b.inside(x, y); }, std::max(a.x0, b.x0),
            std::max(a.y0, b.y0), std::min(a.x1, b.x1), std::min(a.y1, b.y1)};
    return s;
}
shape unite(shape a, shape b) {
    shape s{[a, b](double x, double y) { return a.inside(x, y) || b.inside(x, y); }, std::min(a.x0, b.x0),
            std::min(a.y0, b.y0), std::max(a.x1, b.x1), std::max(a.y1, b.y1)};
    return s;
}
shape ring(double cx, double cy, double rxo, double ryo, double rxi, double ryi) {
    return minus(ellipse(cx, cy, rxo, ryo), ellipse(cx, cy, rxi, ryi));
}
// A solid of revolution seen from the side: |x - cx| <= w(y) for y in [y0, y1].
shape lathe(double cx, double y0, double y1, std::function<double(double)> w, double wmax) {
    return {[=](double x, double y) { return y >= y0 && y <= y1 && std::abs(x - cx) <= w(y); }, cx - wmax, y0,
            cx + wmax, y1};
}
// The same lying along x: |y - cy| <= w(x) for x in [x0, x1].
shape sweep_x(double cy, double x0, double x1, std::function<double(double)> w, double wmax) {
    return {[=](double x, double y) { return x >= x0 && x <= x1 && std::abs(y - cy) <= w(x); }, x0, cy - wmax,
            x1, cy + wmax};
}

// ------------------------------------------------------------------------------------------------
// Shading: a surface normal per local point, a material, an optional base-colour pattern.

using normal_fn = std::function<vec3(double, double)>;
using pattern_fn = std::function<color(double, double)>;

vec3 bulge(double u) {  // a unit normal leaning by u in [-1, 1] (a cylinder's cross-section)
    u = std::clamp(u * 0.94, -1.0, 1.0);
    return {u, 0, std::sqrt(1 - u * u)};
}
normal_fn flat(double tx = 0, double ty = 0) {
    vec3 n = normalize({tx, ty, 1});
    return [n](double, double) { return n; };
}
normal_fn cyl_x(double cy, double r) {  // a cylinder lying along local x
    return [=](double, double y) {
        vec3 b = bulge((y - cy) / r);
        return vec3{0, b.x, b.z};
    };
}
normal_fn cyl_y(double cx, double r) {  // a cylinder standing along local y
    return [=](double x, double) { return bulge((x - cx) / r); };
}
normal_fn lathe_n(double cx, std::function<double(double)> w) {
    return [=](double x, double y) { return bulge((x - cx) / std::max(w(y), 1e-6)); };
}
normal_fn sweep_n(double cy, std::function<double(double)> w) {
    return [=](double x, double y) {
        vec3 b = bulge((y - cy) / std::max(w(x), 1e-6));
        return vec3{0, b.x, b.z};
    };
}
normal_fn tube_n(double ax, double ay, double bx, double by, double r0, double r1) {
    return [=](double x, double y) {
        double dx = bx - ax, dy = by - ay;
        double t = std::clamp(((x - ax) * dx + (y - ay) * dy) / (dx * dx + dy * dy), 0.0, 1.0);
        double r = r0 + (r1 - r0) * t;
        double vx = (x - ax - t * dx) / r * 0.94, vy = (y - ay - t * dy) / r * 0.94;
        double d2 = std::min(vx * vx + vy * vy, 1.0);
        return normalize({vx, vy, std::sqrt(1 - d2)});
    };
}
// An ellipsoid cap; depth < 0 makes it concave (a spoon's bowl seen from above).
normal_fn dome(double cx, double cy, double rx, double ry, double depth = 1) {
    return [=](double x, double y) {
        double u = (x - cx) / rx * 0.94, v = (y - cy) / ry * 0.94;
        double d2 = std::min(u * u + v * v, 1.0);
        return normalize({depth * u, depth * v, std::sqrt(1 - d2)});
    };
}
// A torus-like ring (handles): the normal bends across the ring's thickness.
normal_fn ring_n(double cx, double cy, double rx, double ry, double half) {
    return [=](double x, double y) {
        double dx = (x - cx) / rx, dy = (y - cy) / ry, rho = std::sqrt(dx * dx + dy * dy);
        if (rho < 1e-9) return vec3{0, 0, 1};
        double u = std::clamp((rho - 1) * rx / half * 0.94, -1.0, 1.0);
        return normalize({u * dx / rho, u * dy / rho, std::sqrt(1 - u * u)});
    };
}

struct material {
    color base;
    double amb = 0.34, diff = 0.72, spec = 0.25, shine = 24;
};

void paint(canvas& cv, const xform& xf, const shape& sh, const normal_fn& nf, const material& m,
           uint8_t label, const pattern_fn& pat = {}) {
    double xs[4], ys[4];
    xf.to_px(sh.x0, sh.y0, xs[0], ys[0]);
    xf.to_px(sh.x1, sh.y0, xs[1], ys[1]);
    xf.to_px(sh.x0, sh.y1, xs[2], ys[2]);
    xf.to_px(sh.x1, sh.y1, xs[3], ys[3]);
    int px0 = std::max(0, int(std::floor(*std::min_element(xs, xs + 4))) - 1);
    int px1 = std::min(cv.w - 1, int(std::ceil(*std::max_element(xs, xs + 4))) + 1);
    int py0 = std::max(0, int(std::floor(*std::min_element(ys, ys + 4))) - 1);
    int py1 = std::min(cv.h - 1, int(std::ceil(*std::max_element(ys, ys + 4))) + 1);
    // The light and the half vector in the object's local frame.
    double c = std::cos(xf.a), sn = std::sin(xf.a);
    vec3 l{c * kLight.x + sn * kLight.y, -sn * kLight.x + c * kLight.y, kLight.z};
    vec3 hv = normalize({l.x, l.y, l.z + 1});
    for (int y = py0; y <= py1; ++y) {
        for (int x = px0; x <= px1; ++x) {
            double lx, ly;
            xf.to_local(x + 0.5, y + 0.5, lx, ly);
            if (!sh.inside(lx, ly)) continue;
            color base = pat ? pat(lx, ly) : m.base;
            vec3 n = nf(lx, ly);
            double d = std::max(0.0, dot(n, l));
            double s = m.spec * std::pow(std::max(0.0, dot(n, hv)), m.shine);
            color out = base * (m.amb + m.diff * d) + color{s, s, s};
            cv.set(x, y, out, label);
        }
    }
}

// A soft contact shadow on whatever is already drawn (labels unchanged).
void shadow(canvas& cv, const xform& xf, double cx, double cy, double rx, double ry, double strength) {
    shape e = ellipse(cx, cy, rx, ry);
    double xs[4], ys[4];
    xf.to_px(e.x0, e.y0, xs[0], ys[0]);
    xf.to_px(e.x1, e.y0, xs[1], ys[1]);
    xf.to_px(e.x0, e.y1, xs[2], ys[2]);
    xf.to_px(e.x1, e.y1, xs[3], ys[3]);
    int px0 = std::max(0, int(*std::min_element(xs, xs + 4)) - 1);
    int px1 = std::min(cv.w - 1, int(*std::max_element(xs, xs + 4)) + 1);
    int py0 = std::max(0, int(*std::min_element(ys, ys + 4)) - 1);
    int py1 = std::min(cv.h - 1, int(*std::max_element(ys, ys + 4)) + 1);
    for (int y = py0; y <= py1; ++y) {
        for (int x = px0; x <= px1; ++x) {
            double lx, ly;
            xf.to_local(x + 0.5, y + 0.5, lx, ly);
            double u = (lx - cx) / rx, v = (ly - cy) / ry, d2 = u * u + v * v;
            if (d2 < 1) cv.darken(x, y, 1 - strength * std::sqrt(1 - d2));
        }
    }
}

// The crisp shadow of a flat-lying object: its silhouette moved by (dx, dy) pixels, darkened by k.
void drop_shadow(canvas& cv, xform xf, const shape& sh, double dx, double dy, double k) {
    xf.tx += dx;
    xf.ty += dy;
    double xs[4], ys[4];
    xf.to_px(sh.x0, sh.y0, xs[0], ys[0]);
    xf.to_px(sh.x1, sh.y0, xs[1], ys[1]);
    xf.to_px(sh.x0, sh.y1, xs[2], ys[2]);
    xf.to_px(sh.x1, sh.y1, xs[3], ys[3]);
    int px0 = std::max(0, int(std::floor(*std::min_element(xs, xs + 4))) - 1);
    int px1 = std::min(cv.w - 1, int(std::ceil(*std::max_element(xs, xs + 4))) + 1);
    int py0 = std::max(0, int(std::floor(*std::min_element(ys, ys + 4))) - 1);
    int py1 = std::min(cv.h - 1, int(std::ceil(*std::max_element(ys, ys + 4))) + 1);
    for (int y = py0; y <= py1; ++y) {
        for (int x = px0; x <= px1; ++x) {
            double lx, ly;
            xf.to_local(x + 0.5, y + 0.5, lx, ly);
            if (sh.inside(lx, ly)) cv.darken(x, y, k);
        }
    }
}

// ------------------------------------------------------------------------------------------------
// Backgrounds. They vary along one axis or are piecewise constant (tiles, stripes), which keeps the
// PNGs small: the filters of a PNG encoder turn constant rows and runs into zeros.

color vgrad(int y, int y0, int y1, color top, color bottom) {
    double t = std::clamp(double(y - y0) / std::max(1, y1 - y0), 0.0, 1.0);
    return mix(top, bottom, t);
}
// Horizontal wooden planks from y0 down: tone per plank, grain along y, dark seams and staggered joints.
color planks(int x, int y, int y0, int plank_h, color wood, int joint_every, uint64_t salt) {
    int k = (y - y0) / plank_h, in = (y - y0) % plank_h;
    double tone = 0.88 + 0.2 * hash01(k, 0, salt);
    tone += 0.045 * std::sin(in * 0.55 + k * 1.7) + 0.025 * std::sin(in * 1.9 + k);
    if (in < 2) tone *= 0.62;
    int offset = int(hash01(k, 1, salt) * joint_every);
    if ((x + offset) % joint_every < 2) tone *= 0.66;
    return wood * tone;
}
// Tiles with grout; `brick` offsets every other row by half a tile; tone jitter per tile.
color tiles(int x, int y, int x0, int y0, int tw, int th, int grout, color a, color b, color grout_c,
            double jitter, bool brick, uint64_t salt) {
    int row = (y - y0) / th, yy = (y - y0) % th;
    int xs = x - x0 + (brick && (row & 1) ? tw / 2 : 0);
    int col = xs / tw, xx = xs % tw;
    if (yy < grout || xx < grout) return grout_c;
    color c = ((row + col) & 1) ? b : a;
    return c * (1 - jitter + 2 * jitter * hash01(row, col, salt));
}
color stripes_v(int x, int width, color a, color b) {
    return (x / width) & 1 ? b : a;
}
color gingham(int x, int y, int w, color c, color light) {
    int n = ((x / w) & 1) + ((y / w) & 1);
    return n == 0 ? light : n == 1 ? mix(light, c, 0.5) : c;
}

// ------------------------------------------------------------------------------------------------
// The scenes. Part labels are 1..9 (see each function); kObject is the rest of the object.

struct scene {
    const char* name;  // image file name without extension
    int w, h;
    void (*draw)(canvas&);
};

const material kSteel{rgb8(196, 200, 208), 0.30, 0.70, 0.65, 38};

// Mug: 1 = handle.
void draw_mug(canvas& cv) {
    int hy = int(cv.h * 0.46);
    fill_background(cv, [&](int x, int y) {
        if (y < hy - 12) return vgrad(y, 0, hy, rgb8(238, 226, 204), rgb8(214, 198, 172));
        if (y < hy) return rgb8(250, 248, 242);  // skirting
        return planks(x, y, hy, 34, rgb8(176, 122, 74), 410, 11);
    });
    xform xf{cv.w * 0.44, cv.h * 0.56, cv.h / 300.0, 0};
    shadow(cv, xf, 18, 78, 100, 17, 0.5);
    material mug{rgb8(34, 120, 140), 0.32, 0.72, 0.45, 30};
    auto w = [](double y) { return 60 - 4 * (y + 75) / 150; };
    pattern_fn bands = [&](double, double y) {
        return (y > 28 && y < 36) || (y > 44 && y < 48) ? rgb8(240, 236, 226) : mug.base;
    };
    paint(cv, xf, intersect(ring(58, -2, 44, 52, 28, 36), rect(40, -80, 140, 80)), ring_n(58, -2, 36, 44, 8),
          mug, 1);
    paint(cv, xf, ellipse(0, 75, 56, 12), lathe_n(0, [](double) { return 56.0; }), mug, kObject, bands);
    paint(cv, xf, lathe(0, -75, 75, w, 60), lathe_n(0, w), mug, kObject, bands);
    paint(cv, xf, ellipse(0, -75, 60, 13), flat(0, -0.4), mug, kObject);
    material inner{rgb8(236, 232, 222), 0.5, 0.5, 0.1, 10};
    paint(cv, xf, ellipse(0, -75, 56, 11), flat(0.3, 0.5), inner, kObject);
    material coffee{rgb8(92, 52, 26), 0.4, 0.6, 0.5, 60};
    paint(cv, xf, ellipse(0, -72, 52, 9), dome(-10, -74, 52, 9, 0.4), coffee, kObject);
}

// Knife on a cutting board: 1 = handle, 2 = blade.
void draw_knife(canvas& cv) {
    fill_background(cv, [&](int x, int y) {
        return tiles(x, y, -40, -20, 200, 200, 4, rgb8(206, 208, 204), rgb8(206, 208, 204),
                     rgb8(170, 170, 164), 0.04, false, 21);
    });
    xform board{cv.w * 0.5, cv.h * 0.53, 1, 0};
    double bw = cv.w * 0.43, bh = cv.h * 0.37;
    material wood{rgb8(206, 156, 100), 0.55, 0.45, 0.05, 8};
    drop_shadow(cv, board, rrect(0, 0, bw, bh, 28), 8, 11, 0.72);
    paint(cv, board, rrect(0, 0, bw, bh, 28), flat(0, -0.2), wood, kProp, [&](double, double y) {
        return wood.base * (0.95 + 0.05 * std::sin(y * 0.21) + 0.02 * std::sin(y * 1.3));
    });
    paint(cv, board, minus(rrect(0, 0, bw - 16, bh - 16, 20), rrect(0, 0, bw - 24, bh - 24, 14)),
          flat(0, 0.5), material{rgb8(170, 120, 70), 0.6, 0.4, 0.0, 8}, kProp);
    // A tomato in the corner of the board.
    xform tom{cv.w * 0.8, cv.h * 0.3, cv.h / 330.0, 0};
    drop_shadow(cv, tom, ellipse(0, 0, 40, 36), 7, 9, 0.7);
    paint(cv, tom, ellipse(0, 0, 40, 36), dome(0, 0, 40, 36),
          material{rgb8(214, 38, 30), 0.3, 0.75, 0.55, 40}, kProp);
    paint(cv, tom,
          polygon({{0, -44},
                   {6, -36},
                   {18, -40},
                   {9, -31},
                   {16, -24},
                   {4, -28},
                   {0, -20},
                   {-4, -28},
                   {-16, -24},
                   {-9, -31},
                   {-18, -40},
                   {-6, -36}}),
          flat(), material{rgb8(60, 130, 40), 0.5, 0.5, 0.1, 10}, kProp);

    xform xf{cv.w * 0.43, cv.h * 0.55, cv.h / 380.0, -0.35};
    shape blade_shape = polygon(
        {{10, -19}, {215, -19}, {245, -13}, {266, -3}, {280, 8}, {252, 15}, {205, 22}, {150, 24}, {10, 24}});
    drop_shadow(cv, xf, unite(unite(rrect(-78, 2, 72, 17, 15), rrect(2, 2, 9, 21, 3)), blade_shape), 6, 9,
                0.7);
    material handle{rgb8(44, 30, 24), 0.30, 0.72, 0.45, 30};
    paint(cv, xf, rrect(-78, 2, 72, 17, 15), cyl_x(2, 17), handle, 1);
    for (double rx : {-122.0, -84.0, -46.0})
        paint(cv, xf, ellipse(rx, 2, 4.5, 4.5), dome(rx, 2, 4.5, 4.5), kSteel, 1);
    paint(cv, xf, rrect(2, 2, 9, 21, 3), cyl_x(2, 21), kSteel, kObject);
    material blade = kSteel;
    blade.spec = 0.35;
    paint(
        cv, xf, blade_shape,
        [](double, double y) {
            return normalize({0, (y - 2) * 0.018, 1});
        },
        blade, 2, [&](double x, double y) { return y > 15 && x < 206 ? blade.base * 1.12 : blade.base; });
}

// Hammer on a workbench in front of a pegboard: 1 = handle, 2 = head.
void draw_hammer(canvas& cv) {
    int hy = int(cv.h * 0.34);
    fill_background(cv, [&](int x, int y) {
        if (y < hy) {
            int cx = x % 32, cy = y % 32;
            int dx = cx - 16, dy = cy - 16;
            if (dx * dx + dy * dy <= 16) return rgb8(70, 56, 40);
            return rgb8(196, 164, 120);
        }
        if (y < hy + 26) return rgb8(120, 84, 52);  // the bench's front edge
        return planks(x, y, hy + 26, 58, rgb8(190, 150, 100), 700, 31);
    });
    xform xf{cv.w * 0.47, cv.h * 0.62, cv.h / 440.0, -0.3};
    shape claw = polygon({{142, -28},
                          {188, -28},
                          {186, -62},
                          {176, -95},
                          {158, -118},
                          {136, -132},
                          {112, -136},
                          {104, -131},
                          {116, -122},
                          {130, -106},
                          {139, -84},
                          {143, -56}});
    drop_shadow(cv, xf,
                unite(unite(rrect(-32, 0, 183, 17.5, 15), claw),
                      unite(rrect(165, 12, 26, 42, 6), rrect(165, 66, 22, 16, 4))),
                8, 11, 0.68);
    material wood{rgb8(214, 170, 110), 0.32, 0.72, 0.35, 20};
    paint(cv, xf, rrect(-32, 0, 183, 15, 13), cyl_x(0, 15), wood, 1,
          [&](double x, double y) { return wood.base * (0.96 + 0.04 * std::sin(x * 0.08 + y * 0.4)); });
    material rubber{rgb8(36, 36, 40), 0.30, 0.72, 0.3, 16};
    paint(cv, xf, rrect(-158, 0, 58, 17.5, 15), cyl_x(0, 17.5), rubber, 1,
          [&](double x, double) { return std::fmod(x + 400, 13) < 3 ? rubber.base * 0.5 : rubber.base; });
    material head{rgb8(110, 114, 124), 0.30, 0.70, 0.6, 34};
    paint(
        cv, xf, claw, [](double x, double) { return bulge((x - 150) / 60); }, head, 2);
    paint(cv, xf, rrect(165, 12, 26, 42, 6), cyl_y(165, 26), head, 2);
    paint(cv, xf, rrect(165, 66, 22, 16, 4), cyl_y(165, 22), head, 2);
    paint(cv, xf, rect(141, 48, 189, 52), flat(0, 0.6), head, 2);
}

// Kettle in a kitchen: 1 = handle, 2 = spout.
void draw_kettle(canvas& cv) {
    int hy = int(cv.h * 0.66);
    fill_background(cv, [&](int x, int y) {
        if (y < hy)
            return tiles(x, y, 0, 0, 96, 44, 3, rgb8(236, 238, 234), rgb8(236, 238, 234), rgb8(176, 176, 170),
                         0.025, true, 41);
        if (y < hy + 14) return rgb8(104, 108, 114);
        return vgrad(y, hy + 14, cv.h, rgb8(150, 154, 160), rgb8(120, 124, 130));
    });
    xform xf{cv.w * 0.5, cv.h * 0.5, cv.h / 390.0, 0};
    shadow(cv, xf, 10, 114, 190, 22, 0.5);
    material red{rgb8(196, 40, 30), 0.30, 0.72, 0.6, 42};
    material black{rgb8(30, 30, 32), 0.32, 0.72, 0.45, 30};
    paint(cv, xf, intersect(ring(112, 8, 76, 84, 52, 62), rect(70, -120, 220, 120)),
          ring_n(112, 8, 64, 73, 12), black, 1);
    paint(cv, xf, polygon({{-100, -5}, {-122, 62}, {-170, 8}, {-212, -62}, {-196, -74}, {-150, -40}}),
          tube_n(-112, 30, -204, -68, 34, 9), red, 2);
    paint(cv, xf, intersect(ellipse(0, 20, 135, 112), rect(-140, -100, 140, 108)), dome(0, 20, 135, 112), red,
          kObject);
    paint(cv, xf, rrect(0, 108, 104, 8, 4), cyl_x(104, 8), material{rgb8(60, 60, 64), 0.4, 0.6, 0.5, 30},
          kObject);
    paint(cv, xf, ellipse(0, -80, 74, 20), dome(0, -80, 74, 20), red, kObject);
    paint(cv, xf, ellipse(0, -102, 18, 14), dome(0, -102, 18, 14), black, kObject);
}

// Scissors on a sheet of paper: 1 = left handle loop, 2 = right handle loop (two disjoint regions).
void draw_scissors(canvas& cv) {
    fill_background(cv, [&](int x, int y) {
        int k = x / 70;
        double tone = 0.9 + 0.16 * hash01(k, 0, 51) + 0.04 * std::sin((x % 70) * 0.5 + k);
        if (x % 70 < 2) tone *= 0.65;
        (void)y;
        return rgb8(120, 86, 60) * tone;
    });
    xform paper{cv.w * 0.52, cv.h * 0.5, 1, 0.1};
    drop_shadow(cv, paper, rrect(0, 0, cv.w * 0.36, cv.h * 0.38, 2), 5, 7, 0.7);
    paint(cv, paper, rrect(0, 0, cv.w * 0.36, cv.h * 0.38, 2), flat(),
          material{rgb8(246, 246, 240), 0.8, 0.2, 0, 4}, kProp, [&](double, double y) {
              return std::fmod(y + 1000, 26) < 1.5 ? rgb8(170, 200, 230) : rgb8(246, 246, 240);
          });
    xform xf{cv.w * 0.5, cv.h * 0.47, cv.h / 560.0, 0.12};
    drop_shadow(cv, xf,
                unite(unite(unite(tube(12, 40, -34, -245, 15, 2), tube(-12, 40, 34, -245, 15, 2)),
                            unite(tube(-4, 25, -42, 100, 9, 9), tube(4, 25, 42, 100, 9, 9))),
                      unite(ring(-52, 150, 40, 56, 25, 38), ring(52, 150, 40, 56, 25, 38))),
                6, 9, 0.72);
    paint(cv, xf, tube(12, 40, -34, -245, 15, 2), tube_n(12, 40, -34, -245, 15, 2), kSteel, kObject);
    paint(cv, xf, tube(-4, 25, -42, 100, 9, 9), tube_n(-4, 25, -42, 100, 9, 9), kSteel, kObject);
    paint(cv, xf, tube(4, 25, 42, 100, 9, 9), tube_n(4, 25, 42, 100, 9, 9), kSteel, kObject);
    paint(cv, xf, tube(-12, 40, 34, -245, 15, 2), tube_n(-12, 40, 34, -245, 15, 2), kSteel, kObject);
    paint(cv, xf, ellipse(0, 0, 9, 9), dome(0, 0, 9, 9), material{rgb8(150, 150, 158), 0.3, 0.7, 0.7, 40},
          kObject);
    material orange{rgb8(238, 112, 24), 0.32, 0.72, 0.4, 26};
    paint(cv, xf, ring(-52, 150, 40, 56, 25, 38), ring_n(-52, 150, 32.5, 47, 8), orange, 1);
    paint(cv, xf, ring(52, 150, 40, 56, 25, 38), ring_n(52, 150, 32.5, 47, 8), orange, 2);
}

// Cup on a gingham tablecloth: 1 = opening (the inside that holds the drink).
void draw_cup(canvas& cv) {
    int hy = int(cv.h * 0.42);
    fill_background(cv, [&](int x, int y) {
        if (y < hy) return vgrad(y, 0, hy, rgb8(200, 214, 226), rgb8(178, 194, 210));
        return gingham(x, y - hy, 22, rgb8(196, 52, 52), rgb8(248, 244, 240));
    });
    xform xf{cv.w * 0.5, cv.h * 0.52, cv.h / 250.0, 0};
    shadow(cv, xf, 12, 80, 70, 12, 0.5);
    material body{rgb8(242, 204, 84), 0.32, 0.72, 0.4, 30};
    auto w = [](double y) { return 62 - 16 * (y + 70) / 148; };
    pattern_fn band = [&](double, double y) { return y > -52 && y < -40 ? rgb8(250, 248, 240) : body.base; };
    paint(cv, xf, ellipse(0, 78, 46, 9), lathe_n(0, [](double) { return 46.0; }), body, kObject, band);
    paint(cv, xf, lathe(0, -70, 78, w, 62), lathe_n(0, w), body, kObject, band);
    paint(cv, xf, ellipse(0, -70, 62, 15), flat(0, -0.5), material{rgb8(250, 240, 200), 0.5, 0.6, 0.3, 20},
          kObject);
    material inside{rgb8(226, 186, 70), 0.5, 0.5, 0.1, 10};
    paint(cv, xf, ellipse(0, -70, 57, 12.5), flat(), inside, 1,
          [&](double, double y) { return inside.base * (1.05 - 0.5 * (y + 82.5) / 25); });
}

// Spoon on a napkin: 1 = handle.
void draw_spoon(canvas& cv) {
    fill_background(cv, [&](int x, int y) { return planks(x, y, -10, 76, rgb8(120, 76, 46), 900, 71); });
    xform nap{cv.w * 0.5, cv.h * 0.52, 1, 0};
    drop_shadow(cv, nap, rrect(0, 0, cv.w * 0.37, cv.h * 0.3, 6), 5, 7, 0.72);
    paint(cv, nap, rrect(0, 0, cv.w * 0.37, cv.h * 0.3, 6), flat(),
          material{rgb8(232, 236, 226), 0.75, 0.25, 0, 4}, kProp, [&](double x, double) {
              return std::fmod(x + 2000, 40) < 4 ? rgb8(120, 160, 130) : rgb8(232, 236, 226);
          });
    xform xf{cv.w * 0.53, cv.h * 0.5, cv.h / 400.0, 0.25};
    drop_shadow(cv, xf,
                unite(unite(tube(-200, 0, 62, 0, 14, 11), ellipse(-206, 0, 22, 16)), ellipse(122, 0, 72, 44)),
                7, 10, 0.7);
    material steel = kSteel;
    paint(cv, xf, tube(-200, 0, 40, 0, 14, 6), tube_n(-200, 0, 40, 0, 14, 6), steel, 1);
    paint(cv, xf, ellipse(-206, 0, 22, 16), dome(-206, 0, 22, 16), steel, 1);
    paint(cv, xf, tube(38, 0, 62, 0, 6, 11), tube_n(38, 0, 62, 0, 6, 11), steel, kObject);
    paint(cv, xf, ellipse(122, 0, 72, 44), dome(122, 0, 72, 44), steel, kObject);
    paint(cv, xf, ellipse(124, 0, 64, 37), dome(124, 0, 64, 37, -1), steel, kObject);
}

// Chair in a room: 1 = seat.
void draw_chair(canvas& cv) {
    int hy = int(cv.h * 0.62);
    fill_background(cv, [&](int x, int y) {
        if (y < hy) return stripes_v(x, 30, rgb8(220, 206, 176), rgb8(204, 186, 150));
        if (y < hy + 8) return rgb8(240, 236, 226);
        return tiles(x, y, 0, hy + 8, 60, 40, 0, rgb8(80, 80, 86), rgb8(196, 192, 184), rgb8(0, 0, 0), 0.0,
                     false, 81);
    });
    xform xf{cv.w * 0.5, cv.h * 0.5, cv.h / 560.0, 0};
    shadow(cv, xf, 0, 225, 140, 26, 0.45);
    material wood{rgb8(130, 78, 40), 0.32, 0.72, 0.3, 20};
    // Rear legs and the backrest stand behind the seat.
    for (double x : {-72.0, 102.0}) paint(cv, xf, rrect(x, 100, 7, 95, 3), cyl_y(x, 7), wood, kObject);
    paint(cv, xf, rrect(15, 150, 88, 4, 2), cyl_x(150, 4), wood, kObject);
    for (double x : {-73.0, 103.0}) paint(cv, xf, rrect(x, -130, 8, 115, 4), cyl_y(x, 8), wood, kObject);
    for (double x : {-30.0, 15.0, 60.0}) paint(cv, xf, rrect(x, -120, 7, 95, 2), cyl_y(x, 7), wood, kObject);
    paint(cv, xf, rrect(15, -225, 96, 18, 6), cyl_x(-225, 18), wood, kObject);
    paint(cv, xf, rrect(15, -40, 90, 7, 3), cyl_x(-40, 7), wood, kObject);
    // The seat: cushion on top, wooden front and side faces.
    material cushion{rgb8(168, 40, 44), 0.36, 0.7, 0.15, 12};
    paint(cv, xf, polygon({{-80, -20}, {110, -20}, {85, 40}, {-110, 40}}), flat(-0.1, -0.6), cushion, 1,
          [&](double x, double y) {
              return std::abs(x + 12 - (y + 20) * 0.1) < 1.5 || std::abs(y - 10) < 1 ? cushion.base * 0.8
                                                                                     : cushion.base;
          });
    paint(cv, xf, polygon({{-110, 40}, {85, 40}, {85, 58}, {-110, 58}}), flat(0, 0.3), wood, 1);
    paint(cv, xf, polygon({{85, 40}, {110, -20}, {110, -2}, {85, 58}}), flat(0.9, 0.1), wood, 1);
    for (double x : {-100.0, 76.0}) paint(cv, xf, rrect(x, 146, 8, 88, 3), cyl_y(x, 8), wood, kObject);
    paint(cv, xf, rrect(-12, 190, 84, 4, 2), cyl_x(190, 4), wood, kObject);
}

// Glass bottle with a screw cap: 1 = cap, 2 = neck.
double bottle_w(double y) {
    if (y < -120) return 19;
    if (y < -50) {
        double t = (y + 120) / 70;
        return 19 + 39 * t * t * (3 - 2 * t);
    }
    if (y < 195) return 58;
    double t = std::min((y - 195) / 10, 1.0);
    return 58 * std::sqrt(1 - t * t * 0.9);
}
void draw_bottle(canvas& cv) {
    int hy = int(cv.h * 0.7);
    fill_background(cv, [&](int x, int y) {
        (void)x;
        if (y < hy) return vgrad(y, 0, hy, rgb8(190, 214, 222), rgb8(164, 192, 204));
        if (y < hy + 10) return rgb8(228, 228, 224);
        return vgrad(y, hy + 10, cv.h, rgb8(242, 240, 236), rgb8(214, 212, 206));
    });
    xform xf{cv.w * 0.5, cv.h * 0.47, cv.h / 520.0, 0};
    shadow(cv, xf, 20, 204, 90, 14, 0.5);
    material glass{rgb8(40, 120, 70), 0.34, 0.72, 0.7, 44};
    paint(cv, xf, lathe(0, -118, 205, bottle_w, 58), lathe_n(0, bottle_w), glass, kObject);
    material paper{rgb8(244, 236, 210), 0.4, 0.65, 0.15, 12};
    paint(cv, xf,
          lathe(
              0, 10, 110, [](double) { return 58.5; }, 58.5),
          cyl_y(0, 58.5), paper, kObject, [&](double, double y) {
              return (y > 30 && y < 44)   ? rgb8(180, 40, 40)
                     : (y > 86 && y < 90) ? rgb8(60, 60, 60)
                                          : paper.base;
          });
    paint(cv, xf, lathe(0, -178, -118, bottle_w, 19), lathe_n(0, bottle_w), glass, 2);
    paint(cv, xf, rrect(0, -196, 23, 20, 4), cyl_y(0, 23), material{rgb8(200, 160, 40), 0.32, 0.72, 0.6, 36},
          1, [&](double x, double y) {
              color gold = rgb8(200, 160, 40);
              return std::fmod(x + 100, 5) < 1.5 && y > -206 ? gold * 0.7 : gold;
          });
}

// Frying pan with an egg: 1 = handle.
void draw_pan(canvas& cv) {
    fill_background(cv, [&](int x, int y) {
        return tiles(x, y, -30, -50, 300, 300, 3, rgb8(70, 74, 80), rgb8(62, 66, 72), rgb8(40, 42, 46), 0.03,
                     false, 101);
    });
    // A striped tea towel under the pan.
    xform towel{cv.w * 0.62, cv.h * 0.78, 1, 0};
    drop_shadow(cv, towel, rrect(0, 0, cv.w * 0.32, cv.h * 0.2, 4), 5, 7, 0.7);
    paint(cv, towel, rrect(0, 0, cv.w * 0.32, cv.h * 0.2, 4), flat(),
          material{rgb8(236, 232, 220), 0.7, 0.3, 0, 4}, kProp, [&](double, double y) {
              double m = std::fmod(y + 1000, 60);
              return m < 10 ? rgb8(50, 90, 160) : rgb8(236, 232, 220);
          });
    xform xf{cv.w * 0.32, cv.h * 0.5, cv.h / 560.0, -0.12};
    drop_shadow(cv, xf, unite(ellipse(0, 14, 185, 140), rrect(330, 0, 150, 19, 17)), 10, 14, 0.62);
    material dark{rgb8(52, 52, 56), 0.30, 0.72, 0.55, 30};
    material bakelite{rgb8(24, 22, 22), 0.30, 0.72, 0.5, 30};
    paint(cv, xf, minus(rrect(330, 0, 150, 19, 17), ellipse(445, 0, 14, 8)), cyl_x(0, 19), bakelite, 1);
    paint(cv, xf, ellipse(0, 14, 185, 140), dome(0, 14, 185, 140), dark, kObject);
    paint(cv, xf, ellipse(0, 0, 185, 140), flat(0, -0.3), dark, kObject);
    paint(cv, xf, ellipse(0, 6, 166, 123), dome(0, 6, 166, 123, -0.5),
          material{rgb8(40, 40, 44), 0.3, 0.7, 0.3, 16}, kObject);
    material white{rgb8(248, 246, 240), 0.45, 0.6, 0.25, 20};
    paint(cv, xf, unite(unite(ellipse(-20, 10, 62, 46), ellipse(18, 26, 46, 38)), ellipse(-42, 36, 40, 30)),
          dome(-10, 20, 90, 70, 0.3), white, kProp);
    paint(cv, xf, ellipse(-12, 18, 22, 19), dome(-12, 18, 22, 19),
          material{rgb8(250, 170, 20), 0.3, 0.72, 0.6, 40}, kProp);
    paint(cv, xf, rrect(196, 0, 18, 24, 6), cyl_x(0, 24), kSteel, kObject);
}

// Umbrella outdoors: 1 = handle.
void draw_umbrella(canvas& cv) {
    int hy = int(cv.h * 0.6);
    fill_background(cv, [&](int x, int y) {
        if (y < hy) return vgrad(y, 0, hy, rgb8(120, 140, 166), rgb8(186, 196, 206));
        return tiles(x, y, -20, hy, 80, 40, 2, rgb8(150, 146, 140), rgb8(150, 146, 140), rgb8(110, 106, 100),
                     0.05, true, 111);
    });
    for (auto [cx, cy, rx, ry] : {std::array<double, 4>{0.2, 0.12, 0.16, 0.05}, {0.75, 0.2, 0.2, 0.06}}) {
        paint(cv, xform{cv.w * cx, cv.h * cy, 1, 0}, ellipse(0, 0, cv.w * rx, cv.h * ry), flat(),
              material{rgb8(226, 230, 236), 0.9, 0.1, 0, 4}, kBackground);
    }
    xform xf{cv.w * 0.5, cv.h * 0.43, cv.h / 620.0, 0};
    // Eight panels between ribs at equal longitudes; the cloth sags between the rib tips.
    auto longitude = [](double x, double y) {
        double u = std::clamp(x / 210, -1.0, 1.0), v = std::min(y / 150, 0.0);
        return std::atan2(u, std::sqrt(std::max(0.0, 1 - u * u - v * v)));
    };
    shape canopy{[=](double x, double y) {
                     double u = x / 210, v = y / 150;
                     if (u * u + v * v > 1) return false;
                     return y <= 0 || y <= 13 * std::abs(std::sin(8 * longitude(x, 0)));
                 },
                 -210, -150, 210, 14};
    paint(cv, xf, tube(0, -150, 0, -178, 4, 3), tube_n(0, -150, 0, -178, 4, 3), kSteel, kObject);
    paint(cv, xf, rrect(0, 30, 4, 185, 2), cyl_y(0, 4), kSteel, kObject);
    material wood{rgb8(120, 66, 30), 0.32, 0.72, 0.4, 26};
    paint(cv, xf, rrect(0, 245, 13, 35, 8), cyl_y(0, 13), wood, 1);
    paint(cv, xf, intersect(ring(-34, 276, 47, 47, 21, 21), rect(-90, 270, 20, 330)),
          ring_n(-34, 276, 34, 34, 13), wood, 1);
    material cloth{rgb8(200, 30, 40), 0.36, 0.7, 0.3, 14};
    paint(cv, xf, canopy, dome(0, 0, 210, 150), cloth, kObject, [&](double x, double y) {
        int k = int(std::floor(longitude(x, y) / (kPi / 8) + 8));
        return k & 1 ? rgb8(246, 242, 232) : cloth.base;
    });
}

// Toothbrush on a bathroom counter: 1 = handle.
double brush_w(double x) {
    double w;
    if (x < -60)
        w = 22;
    else if (x < 60)
        w = 22 - 13 * (x + 60) / 120;
    else
        w = 9 + 2 * (x - 60) / 90;
    if (x < -285) w *= std::sqrt(std::max(0.0, 1 - std::pow((x + 285) / 15, 2)));
    return w;
}
void draw_toothbrush(canvas& cv) {
    int hy = int(cv.h * 0.5);
    fill_background(cv, [&](int x, int y) {
        if (y < hy)
            return tiles(x, y, 0, -10, 64, 64, 3, rgb8(120, 176, 206), rgb8(150, 196, 220),
                         rgb8(230, 234, 236), 0.03, false, 121);
        if (y < hy + 16) return rgb8(200, 204, 206);
        return vgrad(y, hy + 16, cv.h, rgb8(244, 244, 240), rgb8(224, 224, 220));
    });
    xform xf{cv.w * 0.48, cv.h * 0.68, cv.h / 520.0, -0.1};
    drop_shadow(cv, xf, unite(sweep_x(0, -300, 145, brush_w, 22), rrect(196, 0, 56, 13, 10)), 6, 10, 0.74);
    material plastic{rgb8(30, 100, 210), 0.32, 0.72, 0.55, 36};
    paint(cv, xf, sweep_x(0, -300, 145, brush_w, 22), sweep_n(0, brush_w), plastic, 1,
          [&](double x, double y) {
              double t = (x + 165) / 88;
              bool grip = std::abs(t) < 1 && std::abs(y) < 11 * std::sqrt(1 - t * t * t * t);
              return grip ? rgb8(120, 220, 200) : plastic.base;
          });
    paint(cv, xf, rrect(196, 0, 56, 13, 10), cyl_x(0, 13), plastic, kObject);
    material bristle{rgb8(246, 248, 250), 0.5, 0.55, 0.1, 8};
    paint(cv, xf, rrect(194, -32, 50, 20, 3), flat(0, -0.3), bristle, kObject, [&](double x, double) {
        double m = std::fmod(x + 1000, 10);
        if (m < 1.5) return rgb8(190, 200, 210);
        return int(std::floor((x + 1000) / 10)) % 3 == 0 ? rgb8(110, 190, 240) : bristle.base;
    });
}

const scene kScenes[] = {
    {"mug", 640, 480, draw_mug},           {"knife", 800, 600, draw_knife},
    {"hammer", 1024, 768, draw_hammer},    {"kettle", 1280, 720, draw_kettle},
    {"scissors", 480, 640, draw_scissors}, {"cup", 500, 375, draw_cup},
    {"spoon", 900, 600, draw_spoon},       {"chair", 480, 640, draw_chair},
    {"bottle", 600, 800, draw_bottle},     {"frying_pan", 1024, 768, draw_pan},
    {"umbrella", 480, 640, draw_umbrella}, {"toothbrush", 1280, 720, draw_toothbrush},
};

// ------------------------------------------------------------------------------------------------
// The samples and how their simulated predictions go wrong.

enum class sim {
    leak,          // the GT plus the object pixels within k px of it (SAM bleeding into the body)
    shift,         // the GT moved k px along `dir`
    dilate,        // the GT grown by a disk of radius k
    erode,         // the GT shrunk by a disk of radius k
    shift_dilate,  // moved k px and grown by k/3
    shift_erode,   // moved k px and shrunk by k/3
    wrong,         // another part altogether (label `wrong_label`)
    empty,         // nothing (the response has no answer)
    missing,       // no prediction line at all
};
enum class style { normal, no_think_close, no_rethink_close, truncated };

struct sample_spec {
    const char* id;
    const char* scene;
    std::vector<uint8_t> labels;  // one region per label; the target is their union
    const char* object;
    const char* part;
    const char* affordance;
    const char* instruction;
    bool png_mask;  // GT mask stored as masks/<id>.png instead of an inline RLE
    sim kind;
    double target_iou;  // the simulated mask's IoU is tuned to be as close as possible to this
    double dir_deg;     // direction of a shift
    int jitter;         // box/point perturbation amplitude in 840-space pixels
    style st;
    const char* pred_affordance;
    uint8_t wrong_label;
    const char* think;
    const char* rethink;
};

const std::vector<sample_spec>& specs() {
    static const std::vector<sample_spec> v = {
        // clang-format off
        {"mug_handle", "mug", {1}, "mug", "handle", "grasp",
         "I want to drink my hot coffee without burning my fingers. Where should I take hold of this mug?",
         false, sim::leak, 0.82, 0, 6, style::normal, "grasp", 0,
         "The question asks which part of the mug to grasp so that the hot coffee does not burn the "
         "fingers. The body of the mug holds the hot liquid, so touching it directly would be "
         "uncomfortable. The mug has a handle on its right side that is designed for gripping.",
         "The handle is separated from the hot body of the mug and is shaped so that the fingers can pass "
         "through it. Grasping the handle keeps the hand away from the heat while drinking, so the handle "
         "is the part to grasp."},
        {"knife_handle", "knife", {1}, "knife", "handle", "hold",
         "In order to control this knife safely while chopping vegetables, which part should I hold?",
         false, sim::shift, 0.75, 35, 12, style::no_think_close, "hold", 0,
         "The part of a knife that allows you to control it safely is the handle. The handle is designed to "
         "be held firmly, providing a secure grip away from the sharp edge.",
         "The handle of the knife is the dark part on the left with the rivets. It is designed to be be "
         "held securely and keeps the fingers away from the blade, so it is the part to hold."},
        {"knife_blade", "knife", {2}, "knife", "blade", "cut",
         "Which part of this knife actually slices through the tomato?",
         false, sim::erode, 0.86, 0, 4, style::normal, "cut", 0,
         "The question asks which part of the knife does the slicing. A knife has a handle for holding and "
         "a metal blade with a sharp edge. The blade is the part that is pressed into the food to cut it.",
         "The blade is the long metal part extending from the bolster to the tip. Its lower edge is "
         "sharpened, and it is the only part that can cut through the tomato, so the blade is the "
         "functional part for cutting."},
        {"hammer_handle", "hammer", {1}, "hammer", "handle", "hold",
         "When I want to drive a nail into the wall with this, where should my hand go?",
         false, sim::wrong, 0.0, 0, 6, style::normal, "hold", 2,
         "To use the hammer effectively, it is important to hold it in a way that allows for control and "
         "leverage. The head is the heavy metal part at the end of the hammer that strikes the nail.",
         "The head of the hammer is the part that delivers the force to the nail. Holding near the head "
         "gives precise control for small nails, so the head is the part to focus on."},
        {"kettle_handle", "kettle", {1}, "kettle", "handle", "hold",
         "How would I pour tea from this kettle without burning myself?",
         false, sim::dilate, 0.80, 0, 8, style::normal, "hold", 0,
         "The kettle is full of hot water, and its metal body becomes very hot. To pour safely, one should "
         "hold the part that is insulated from the heat. The black handle on the right side of the kettle "
         "serves this purpose.",
         "The handle is made of a heat-resistant material and is attached to the side of the body, away "
         "from the spout. Holding the handle allows the kettle to be tilted for pouring without touching "
         "the hot body."},
        {"kettle_spout", "kettle", {2}, "kettle", "spout", "pour",
         "Where will the hot water come out when I tip this kettle over my cup?",
         false, sim::shift_dilate, 0.66, 200, 15, style::no_rethink_close, "pour", 0,
         "The question asks where the water leaves the kettle when it is tipped. The kettle has a spout, a "
         "narrow tube on its left side that rises from the body. Water flows out of the spout when the "
         "kettle is tilted.",
         "The spout is the tube on the left of the kettle, and its opening at the tip directs the water "
         "into the cup. The spout is therefore the part that affords pouring"},
        {"scissors_handles", "scissors", {1, 2}, "scissors", "handle", "hold",
         "Where do my fingers go when I want to cut a sheet of paper with these?",
         false, sim::shift, 0.82, 300, 5, style::normal, "hold", 0,
         "The scissors have two blades at the top and two orange loops at the bottom. To cut paper, the "
         "thumb and fingers are inserted into the loops, which open and close the blades. Both loops are "
         "the handles.",
         "There are two handle loops, one for the thumb and one for the fingers, and both must be held to "
         "operate the scissors. The blades are sharp and are not meant to be touched. So the answer is the "
         "two handles."},
        {"cup_opening", "cup", {1}, "cup", "opening", "contain",
         "If I pour some juice for breakfast, which part of this cup will hold it?",
         false, sim::erode, 0.88, 0, 3, style::normal, "contain", 0,
         "The question asks where the juice would be held. A cup is a container whose inside is open at the "
         "top. The liquid is poured through the opening and is held inside the cup.",
         "The opening at the top of the cup leads to the hollow inside that contains the liquid. The outer "
         "wall and the base only support it, so the opening is the part that affords containing the juice."},
        {"spoon_handle", "spoon", {1}, "spoon", "handle", "hold",
         "I want to stir my soup. Which part of this should I hold?",
         false, sim::missing, 0.0, 0, 0, style::normal, "hold", 0,
         "",
         ""},
        {"chair_seat", "chair", {1}, "chair", "seat", "sit",
         "I'm tired after a long walk. Where can I rest on this?",
         true, sim::leak, 0.86, 0, 10, style::normal, "sit", 0,
         "The thinking process involves identifying the part of the object that is designed for sitting. In "
         "the image, the chair has a red cushioned seat that is intended for resting.",
         "The rethinking process confirms that the seat is the part of the chair that one would use for "
         "resting. The backrest and legs are not intended for sitting. Therefore, the seat is the correct "
         "part."},
        {"bottle_cap", "bottle", {1}, "bottle", "cap", "open",
         "What should I twist to get a drink out of this bottle?",
         false, sim::dilate, 0.74, 0, 4, style::normal, "open", 0,
         "The bottle is sealed, so it must be opened before drinking. The golden cap at the top of the "
         "bottle is a screw cap with ridges for gripping, and twisting it opens the bottle.",
         "The cap sits on the neck of the bottle and has ridges that help the fingers twist it. Removing "
         "the cap opens the bottle, so the cap is the part that affords opening."},
        {"bottle_neck", "bottle", {2}, "bottle", "neck", "hold",
         "Where is the easiest place to grip this bottle with one hand while pouring?",
         false, sim::shift_erode, 0.63, 90, 9, style::normal, "hold", 0,
         "The question asks where to grip the bottle for pouring. The body of the bottle is wide, while the "
         "neck is narrow and easy to wrap the hand around.",
         "The neck is the narrow part just below the cap. Gripping the neck gives good control while "
         "tilting the bottle, so the neck is the part to hold."},
        {"pan_handle", "frying_pan", {1}, "frying pan", "handle", "hold",
         "The pan has been on the stove for a while. Where can I safely pick it up?",
         false, sim::dilate, 0.90, 0, 7, style::normal, "grasp", 0,
         "The pan has been heated, so its metal body is hot. The long black handle on the right side is "
         "made of a material that stays cool and is meant for picking the pan up.",
         "The handle extends away from the hot pan and has a hole at its end for hanging. Grasping the "
         "handle lets one lift the pan safely."},
        {"umbrella_handle", "umbrella", {1}, "umbrella", "handle", "hold",
         "It's starting to rain. Which part of this should I hold while walking?",
         false, sim::shift, 0.76, 160, 6, style::normal, "hold", 0,
         "The umbrella protects from the rain with its canopy. To carry it while walking, one holds the "
         "curved wooden handle at the bottom of the shaft.",
         "The handle is the hooked wooden part at the lower end of the shaft, shaped for the hand. The "
         "canopy and the shaft are not meant to be held, so the handle is the answer."},
        {"toothbrush_handle", "toothbrush", {1}, "toothbrush", "handle", "hold",
         "Which part should I hold to brush my teeth?",
         false, sim::empty, 0.0, 0, 0, style::truncated, "hold", 0,
         "The part of the toothbrush that would be used to brush the teeth is the bristles. The handle is "
         "the part that allows the user to hold",
         "The handle is the part that allows the user to hold the toothbrush."},
        // clang-format on
    };
    return v;
}

// ------------------------------------------------------------------------------------------------
// Mask operations for the simulated predictions.

aff::mask mask_shift(const aff::mask& m, int dx, int dy) {
    aff::mask out(m.width(), m.height());
    for (int y = 0; y < m.height(); ++y) {
        int sy = y - dy;
        if (sy < 0 || sy >= m.height()) continue;
        for (int x = 0; x < m.width(); ++x) {
            int sx = x - dx;
            if (sx >= 0 && sx < m.width())
                out.data()[size_t(y) * m.width() + x] = m.view().at(sx, sy) ? 1 : 0;
        }
    }
    return out;
}
aff::mask mask_complement(const aff::mask& m) {
    aff::mask out(m.width(), m.height());
    for (size_t i = 0; i < size_t(m.width()) * m.height(); ++i) out.data()[i] = m.data()[i] ? 0 : 1;
    return out;
}
// Morphology by thresholding exact distance transforms (aff::mask_distance_sq): a disk of radius r.
struct morph {
    std::vector<double> inside_d2, outside_d2;  // to the nearest background / foreground pixel
    explicit morph(const aff::mask& m)
        : inside_d2(aff::mask_distance_sq(m.view())),
          outside_d2(aff::mask_distance_sq(mask_complement(m).view())) {}
    aff::mask dilate(const aff::mask& m, int r) const {
        aff::mask out(m.width(), m.height());
        for (size_t i = 0; i < outside_d2.size(); ++i)
            out.data()[i] = m.data()[i] || outside_d2[i] <= double(r) * r ? 1 : 0;
        return out;
    }
    aff::mask erode(const aff::mask& m, int r) const {
        aff::mask out(m.width(), m.height());
        for (size_t i = 0; i < inside_d2.size(); ++i)
            out.data()[i] = m.data()[i] && inside_d2[i] > double(r) * r ? 1 : 0;
        return out;
    }
};
double mask_iou(const aff::mask& a, const aff::mask& b) {
    int64_t i = 0, u = 0;
    for (size_t k = 0; k < size_t(a.width()) * a.height(); ++k) {
        bool x = a.data()[k] != 0, y = b.data()[k] != 0;
        i += x && y;
        u += x || y;
    }
    return u ? double(i) / double(u) : 0.0;
}

aff::mask simulate(const sample_spec& s, const aff::mask& gt, const canvas& cv) {
    if (s.kind == sim::empty) return aff::mask(gt.width(), gt.height());
    if (s.kind == sim::wrong) return cv.part_mask(s.wrong_label);
    morph mo(gt);
    aff::mask object = cv.object_mask();
    double rad = s.dir_deg * kPi / 180;
    auto candidate = [&](int k) {
        int dx = int(std::lround(k * std::cos(rad))), dy = int(std::lround(k * std::sin(rad)));
        int r = std::max(1, k / 3);
        switch (s.kind) {
            case sim::leak: {
                aff::mask m = mo.dilate(gt, k);
                for (size_t i = 0; i < size_t(m.width()) * m.height(); ++i)
                    m.data()[i] = gt.data()[i] || (m.data()[i] && object.data()[i]) ? 1 : 0;
                return m;
            }
            case sim::shift:
                return mask_shift(gt, dx, dy);
            case sim::dilate:
                return mo.dilate(gt, k);
            case sim::erode:
                return mo.erode(gt, k);
            case sim::shift_dilate:
                return mask_shift(mo.dilate(gt, r), dx, dy);
            case sim::shift_erode:
                return mask_shift(mo.erode(gt, r), dx, dy);
            default:
                return gt;
        }
    };
    aff::mask best = gt;
    double best_err = 2;
    for (int k = 1; k <= 60; ++k) {
        aff::mask m = candidate(k);
        double iou = mask_iou(m, gt), err = std::abs(iou - s.target_iou);
        if (err < best_err) best = std::move(m), best_err = err;
        if (iou < s.target_iou - 0.1) break;  // the IoU only falls from here
    }
    return best;
}

// ------------------------------------------------------------------------------------------------
// Responses in the Affordance-R1 format.

struct answer_item {
    int x1, y1, x2, y2, px, py;
    std::string affordance;
};

// The region's GT box and point in 840 space, perturbed by up to `j` px; the point stays in the box.
answer_item perturbed_item(const aff::box& b, const aff::point& p, aff::extent img, int j, rng& r,
                           const std::string& aff) {
    aff::box mb = aff::box_original_to_model(b, img);
    aff::point mp = aff::point_original_to_model(p, img);
    auto jit = [&](int amp) { return amp ? r.irange(-amp, amp) : 0; };
    answer_item it{};
    it.x1 = std::clamp(int(mb.x1) + jit(j), 0, 839);
    it.y1 = std::clamp(int(mb.y1) + jit(j), 0, 839);
    it.x2 = std::clamp(int(mb.x2) + jit(j), it.x1 + 2, 839);
    it.y2 = std::clamp(int(mb.y2) + jit(j), it.y1 + 2, 839);
    it.px = std::clamp(int(mp.x) + jit(j / 2), it.x1, it.x2);
    it.py = std::clamp(int(mp.y) + jit(j / 2), it.y1, it.y2);
    it.affordance = aff;
    return it;
}

std::string answer_json(const std::vector<answer_item>& items) {
    std::string s = "[";
    for (size_t i = 0; i < items.size(); ++i) {
        const answer_item& it = items[i];
        char buf[160];
        std::snprintf(buf, sizeof buf,
                      "%s{\"bbox_2d\": [%d,%d,%d,%d], \"point_2d\": [%d,%d], \"affordance\": \"%s\"}",
                      i ? ", " : "", it.x1, it.y1, it.x2, it.y2, it.px, it.py, it.affordance.c_str());
        s += buf;
    }
    return s + "]";
}

std::string make_response(const sample_spec& s, const std::vector<answer_item>& items) {
    std::string t = s.think, r = s.rethink, a = "<answer>" + answer_json(items) + "</answer>";
    switch (s.st) {
        case style::normal:  // as chair.txt / hammer.txt
            return "<think> " + t + "</think>\n\n<rethink> " + r + "</rethink>\n\n" + a;
        case style::no_think_close:  // as knife3.txt: </think> never written
            return "<think>\n" + t + "\n\n<rethink>\n" + r + "\n</rethink> \n\n" + a;
        case style::no_rethink_close:  // as mug1.txt: </rethink> never written
            return "<think>\n" + t + "\n</think> \n\n<rethink>\n" + r + "\n\n" + a;
        case style::truncated: {  // ran into the length limit repeating itself: no answer at all
            std::string out = "<think>\n" + t + "\n\n<rethink>\n";
            for (int i = 0; i < 6; ++i) out += r + " ";
            return out + "The handle is the part that allows the user to";
        }
    }
    return a;
}

// ------------------------------------------------------------------------------------------------
// Output.

bool write_file(const std::filesystem::path& path, const void* data, size_t size) {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    if (!f) return false;
    f.write(static_cast<const char*>(data), std::streamsize(size));
    return bool(f);
}
bool write_text(const std::filesystem::path& path, const std::string& text) {
    return write_file(path, text.data(), text.size());
}

int usage(FILE* to) {
    std::fprintf(
        to,
        "usage: gen_sample --out DIR\n"
        "Renders the sample dataset (DIR/samples.jsonl, DIR/dataset.json, DIR/images/*.png,\n"
        "DIR/masks/*.png) and simulated model predictions (DIR/predictions.jsonl). Deterministic.\n");
    return to == stderr ? 2 : 0;
}

}  // namespace

int main(int argc, char** argv) {
    std::filesystem::path out;
    for (int i = 1; i < argc; ++i) {
        std::string a = argv[i];
        if (a == "--out" && i + 1 < argc)
            out = argv[++i];
        else if (a == "-h" || a == "--help")
            return usage(stdout);
        else {
            std::fprintf(stderr, "gen_sample: unexpected argument '%s'\n", a.c_str());
            return usage(stderr);
        }
    }
    if (out.empty()) return usage(stderr);
    std::error_code ec;
    std::filesystem::create_directories(out / "images", ec);
    if (!ec) std::filesystem::create_directories(out / "masks", ec);
    if (ec) {
        std::fprintf(stderr, "gen_sample: cannot create %s: %s\n", out.string().c_str(),
                     ec.message().c_str());
        return 1;
    }
    bool ok = true;
    auto check = [&](bool written, const std::filesystem::path& p) {
        if (!written) std::fprintf(stderr, "gen_sample: cannot write %s\n", p.string().c_str());
        ok = ok && written;
    };

    // Render every scene once.
    std::vector<canvas> canvases;
    for (const scene& sc : kScenes) {
        canvas cv(sc.w, sc.h);
        sc.draw(cv);
        std::vector<uint8_t> png = aff::png_encode_rgb(cv.rgb.data(), cv.w, cv.h);
        std::filesystem::path p = out / "images" / (std::string(sc.name) + ".png");
        check(write_file(p, png.data(), png.size()), p);
        canvases.push_back(std::move(cv));
    }
    auto canvas_of = [&](const char* name) -> const canvas& {
        for (size_t i = 0; i < std::size(kScenes); ++i)
            if (std::strcmp(kScenes[i].name, name) == 0) return canvases[i];
        std::fprintf(stderr, "gen_sample: no scene '%s'\n", name);
        std::abort();
    };

    std::string samples_jsonl, predictions_jsonl;
    double iou_sum = 0;
    int n_pred = 0, n_samples = 0;
    std::printf("%-18s %-10s %-9s %-8s %9s %7s %s\n", "id", "object", "part", "afford", "size", "IoU", "sim");
    for (const sample_spec& s : specs()) {
        const canvas& cv = canvas_of(s.scene);
        aff::extent img{cv.w, cv.h};
        aff::sample smp;
        smp.id = s.id;
        smp.image = std::string("images/") + s.scene + ".png";
        smp.width = cv.w;
        smp.height = cv.h;
        smp.instruction = s.instruction;
        smp.object = s.object;
        smp.part = s.part;
        smp.affordance = s.affordance;
        smp.split = "test";
        aff::mask target(cv.w, cv.h);
        for (uint8_t label : s.labels) {
            aff::mask m = cv.part_mask(label);
            aff::box b;
            aff::point p;
            if (!aff::mask_bbox(m.view(), b) || !aff::mask_point(m.view(), p)) {
                std::fprintf(stderr, "gen_sample: %s: part %d is not visible\n", s.id, int(label));
                return 1;
            }
            smp.gt_boxes.push_back(b);
            smp.gt_points.push_back(p);
            aff::mask_ref ref;
            if (s.png_mask) {
                ref.png_path = std::string("masks/") + s.id + ".png";
                std::vector<uint8_t> png = aff::png_encode_mask(m.view());
                std::filesystem::path path = out / ref.png_path;
                check(write_file(path, png.data(), png.size()), path);
            } else {
                ref.inline_rle = aff::rle_encode(m.view());
            }
            smp.gt_masks.push_back(std::move(ref));
            auto st = aff::mask_union_into(target.span(), m.view());
            assert(st);
            (void)st;
        }
        samples_jsonl += aff::sample_to_json(smp) + "\n";
        ++n_samples;

        if (s.kind == sim::missing) {
            std::printf("%-18s %-10s %-9s %-8s %4dx%-4d %7s %s\n", s.id, s.object, s.part, s.affordance, cv.w,
                        cv.h, "-", "missing");
            continue;
        }
        rng r(kSeed ^ fnv1a(s.id));
        aff::mask pred = simulate(s, target, cv);
        std::vector<answer_item> items;
        if (s.kind == sim::wrong) {  // the model pointed at another part; SAM segmented that part
            aff::box b;
            aff::point p;
            bool any = aff::mask_bbox(pred.view(), b) && aff::mask_point(pred.view(), p);
            assert(any);
            (void)any;
            items.push_back(perturbed_item(b, p, img, s.jitter, r, s.pred_affordance));
        } else {
            for (size_t k = 0; k < s.labels.size(); ++k)
                items.push_back(
                    perturbed_item(smp.gt_boxes[k], smp.gt_points[k], img, s.jitter, r, s.pred_affordance));
        }
        aff::prediction pr;
        pr.id = s.id;
        pr.response = make_response(s, items);
        pr.coords = aff::coord_space::model840;
        pr.has_masks = true;
        pr.masks.push_back(aff::rle_encode(pred.view()));
        predictions_jsonl += aff::prediction_to_json(pr) + "\n";
        double iou = mask_iou(pred, target);
        iou_sum += iou;
        ++n_pred;
        static const char* kSimNames[] = {"leak",        "shift",      "dilate", "erode",  "shift+dilate",
                                          "shift+erode", "wrong part", "empty",  "missing"};
        std::printf("%-18s %-10s %-9s %-8s %4dx%-4d %7.4f %s\n", s.id, s.object, s.part, s.affordance, cv.w,
                    cv.h, iou, kSimNames[int(s.kind)]);
    }
    std::printf(
        "%d samples, %d predictions; mean IoU %.4f over the predictions, %.4f with the missing one as 0\n",
        n_samples, n_pred, iou_sum / n_pred, iou_sum / n_samples);

    const std::string manifest =
        "{\"format\": \"affordance-studio/dataset\", \"version\": 1, \"name\": \"sample\", "
        "\"generator\": \"tools/gen_sample.cpp\"}\n";
    check(write_text(out / "samples.jsonl", samples_jsonl), out / "samples.jsonl");
    check(write_text(out / "predictions.jsonl", predictions_jsonl), out / "predictions.jsonl");
    check(write_text(out / "dataset.json", manifest), out / "dataset.json");
    return ok ? 0 : 1;
}
