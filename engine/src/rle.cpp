// COCO RLE. Speed notes: encoding scans 8 bytes at a time; row-major encoding works from the
// differences between consecutive rows (no transpose); row-major decoding writes only the run
// boundaries and finishes with a prefix-XOR down the columns; all queries walk foreground intervals.
#include "aff/rle.h"

#include <algorithm>
#include <cstdio>
#include <cstring>

namespace aff {

namespace {

inline uint64_t load64(const uint8_t* p) {
    uint64_t v;
    std::memcpy(&v, p, 8);
    return v;
}

constexpr uint64_t ones8 = 0x0101010101010101ULL;
constexpr uint64_t highs8 = 0x8080808080808080ULL;

// Bit mask with the high bit set in the lowest zero byte of v (and possibly in higher bytes: only
// the lowest flag is exact, which is all we use).
inline uint64_t zero_bytes(uint64_t v) { return (v - ones8) & ~v & highs8; }

// First index >= i (< n) whose byte is non-zero, or n.
size_t find_nonzero(const uint8_t* d, size_t i, size_t n) {
    while (i < n && (i & 7)) {
        if (d[i]) return i;
        ++i;
    }
    while (i + 32 <= n) {
        uint64_t a = load64(d + i), b = load64(d + i + 8), c = load64(d + i + 16), e = load64(d + i + 24);
        if (a | b | c | e) break;
        i += 32;
    }
    while (i + 8 <= n) {
        uint64_t a = load64(d + i);
        if (a) return i + (__builtin_ctzll(a) >> 3);
        i += 8;
    }
    while (i < n && !d[i]) ++i;
    return i;
}

// First index >= i (< n) whose byte is zero, or n.
size_t find_zero(const uint8_t* d, size_t i, size_t n) {
    while (i < n && (i & 7)) {
        if (!d[i]) return i;
        ++i;
    }
    while (i + 32 <= n) {
        uint64_t a = zero_bytes(load64(d + i)), b = zero_bytes(load64(d + i + 8)),
                 c = zero_bytes(load64(d + i + 16)), e = zero_bytes(load64(d + i + 24));
        if (a | b | c | e) break;
        i += 32;
    }
    while (i + 8 <= n) {
        uint64_t z = zero_bytes(load64(d + i));
        if (z) return i + (__builtin_ctzll(z) >> 3);
        i += 8;
    }
    while (i < n && d[i]) ++i;
    return i;
}

}  // namespace

rle rle_encode_colmajor(const uint8_t* data, int height, int width) {
    rle r;
    r.height = height;
    r.width = width;
    const size_t n = size_t(height) * size_t(width);
    size_t start = 0, i = 0;
    bool fg = false;
    while (i < n) {
        size_t j = fg ? find_zero(data, i, n) : find_nonzero(data, i, n);
        if (j >= n) break;
        r.counts.push_back(uint32_t(j - start));
        start = j;
        i = j;
        fg = !fg;
    }
    r.counts.push_back(uint32_t(n - start));
    return r;
}

rle rle_encode(mask_view m) {
    rle r;
    r.height = m.height;
    r.width = m.width;
    const int h = m.height, w = m.width;
    if (h == 0 || w == 0) {
        r.counts.push_back(0);
        return r;
    }
    // One pass over the rows: every (x, y >= 1) whose value differs from the pixel above, in row-major
    // order; then a stable counting sort by column gives them in column-major order.
    thread_local std::vector<uint32_t> offsets, ys, cx, cy;
    cx.clear();
    cy.clear();
    for (int y = 1; y < h; ++y) {
        const uint8_t* cur = m.row(y);
        const uint8_t* prev = m.row(y - 1);
        int x = 0;
        for (; x + 32 <= w; x += 32) {
            uint64_t d = (load64(cur + x) ^ load64(prev + x)) | (load64(cur + x + 8) ^ load64(prev + x + 8)) |
                         (load64(cur + x + 16) ^ load64(prev + x + 16)) | (load64(cur + x + 24) ^ load64(prev + x + 24));
            if (!d) continue;
            for (int k = x; k < x + 32; ++k)
                if ((cur[k] != 0) != (prev[k] != 0)) {
                    cx.push_back(uint32_t(k));
                    cy.push_back(uint32_t(y));
                }
        }
        for (; x < w; ++x)
            if ((cur[x] != 0) != (prev[x] != 0)) {
                cx.push_back(uint32_t(x));
                cy.push_back(uint32_t(y));
            }
    }
    offsets.assign(size_t(w) + 1, 0);
    for (uint32_t x : cx) ++offsets[size_t(x) + 1];
    for (int x = 0; x < w; ++x) offsets[size_t(x) + 1] += offsets[size_t(x)];
    ys.resize(cx.size());
    {
        thread_local std::vector<uint32_t> cursor;
        cursor.assign(offsets.begin(), offsets.end() - 1);
        for (size_t k = 0; k < cx.size(); ++k) ys[cursor[cx[k]]++] = cy[k];
    }
    // Pass 2: boundaries in column-major order become counts.
    const uint8_t* top = m.row(0);
    const uint8_t* bottom = m.row(h - 1);
    uint64_t last = 0;
    bool prev_val = false;  // the runs start with zeros
    r.counts.reserve(offsets[size_t(w)] + 2);
    for (int x = 0; x < w; ++x) {
        const uint64_t base = uint64_t(x) * uint64_t(h);
        bool t = top[x] != 0;
        if (t != prev_val) {
            r.counts.push_back(uint32_t(base - last));
            last = base;
        }
        for (uint32_t k = offsets[size_t(x)]; k < offsets[size_t(x) + 1]; ++k) {
            uint64_t b = base + ys[k];
            r.counts.push_back(uint32_t(b - last));
            last = b;
        }
        prev_val = bottom[x] != 0;
    }
    r.counts.push_back(uint32_t(uint64_t(h) * uint64_t(w) - last));
    return r;
}

void rle_decode_colmajor(const rle& r, uint8_t* out) {
    const size_t n = size_t(r.height) * size_t(r.width);
    size_t pos = 0;
    uint8_t v = 0;
    for (uint32_t c : r.counts) {
        size_t len = std::min<size_t>(c, n - pos);
        std::memset(out + pos, v, len);
        pos += len;
        v ^= 1;
    }
    if (pos < n) std::memset(out + pos, 0, n - pos);
}

status rle_decode(const rle& r, mask_span out) {
    if (out.width != r.width || out.height != r.height)
        return make_error(errc::size_mismatch, "RLE is " + std::to_string(r.width) + "x" + std::to_string(r.height) +
                                                   " but the output mask is " + std::to_string(out.width) + "x" +
                                                   std::to_string(out.height));
    const int h = r.height, w = r.width;
    if (h == 0 || w == 0) return ok();
    for (int y = 0; y < h; ++y) std::memset(out.row(y), 0, size_t(w));
    const uint64_t n = uint64_t(h) * uint64_t(w);
    // Toggles: row 0 holds each column's top value; a change inside a column at row y >= 1 flips
    // (y, x). A prefix-XOR down the columns then yields the mask.
    uint64_t pos = 0;
    bool fg = false;
    for (size_t i = 0; i < r.counts.size() && pos < n; ++i) {
        uint64_t end = std::min<uint64_t>(pos + r.counts[i], n);
        if (fg && end > pos) {
            // columns whose first pixel lies in [pos, end) start with 1
            for (uint64_t x = (pos + h - 1) / h; x * h < end; ++x) out.row(0)[x] = 1;
        }
        // the boundary at `end` (a change of value) when it is inside a column
        if (end < n && end > 0 && i + 1 < r.counts.size()) {
            uint64_t y = end % h;
            if (y != 0) out.row(int(y))[end / h] ^= 1;
        }
        pos = end;
        fg = !fg;
    }
    // Zero-length runs toggle twice at the same place, which cancels as it should.
    for (int y = 1; y < h; ++y) {
        uint8_t* cur = out.row(y);
        const uint8_t* prev = out.row(y - 1);
        int x = 0;
        for (; x + 8 <= w; x += 8) {
            uint64_t a = load64(cur + x) ^ load64(prev + x);
            std::memcpy(cur + x, &a, 8);
        }
        for (; x < w; ++x) cur[x] ^= prev[x];
    }
    return ok();
}

status rle_check_decodable(int64_t height, int64_t width, const std::string& what, int64_t max_pixels) {
    if (height >= 0 && width >= 0 && (height == 0 || width <= max_pixels / height)) return ok();
    const double px = double(height) * double(width);
    char count[32];
    std::snprintf(count, sizeof count, px < 1e15 ? "%.0f" : "%.3g", px);
    return make_error(
        errc::unsupported,
        what + " is [H, W] = [" + std::to_string(height) + ", " + std::to_string(width) + "], " + count +
            " pixels, more than the " + std::to_string(max_pixels) +
            " (16384 x 16384) this tool decodes at once: check that size, or crop the mask first",
        "size");
}

void rle_decode_window(const rle& r, int x0, int y0, mask_span out) {
    for (int y = 0; y < out.height; ++y) std::memset(out.row(y), 0, size_t(out.width));
    const int64_t h = r.height, w = r.width;
    if (h == 0 || w == 0 || out.width == 0 || out.height == 0) return;
    // the window's columns and rows inside the RLE's extent
    const int64_t cx0 = std::max<int64_t>(0, x0), cx1 = std::min<int64_t>(w, int64_t(x0) + out.width);
    const int64_t cy0 = std::max<int64_t>(0, y0), cy1 = std::min<int64_t>(h, int64_t(y0) + out.height);
    if (cx0 >= cx1 || cy0 >= cy1) return;
    const uint64_t lo = uint64_t(cx0 * h), hi = uint64_t(cx1 * h);  // linear range of those columns
    uint64_t pos = 0;
    for (size_t i = 0; i < r.counts.size() && pos < hi; ++i) {
        const uint64_t s = pos, e = pos + r.counts[i];
        pos = e;
        if (!(i & 1) || e <= lo || s >= e) continue;
        const uint64_t a = std::max(s, lo), b = std::min(e, hi);
        for (uint64_t x = a / uint64_t(h); x * uint64_t(h) < b; ++x) {
            const uint64_t col = x * uint64_t(h);
            const int64_t ya = std::max<int64_t>(int64_t(std::max(a, col) - col), cy0);
            const int64_t yb = std::min<int64_t>(int64_t(std::min(b, col + uint64_t(h)) - col), cy1);
            for (int64_t y = ya; y < yb; ++y) out.row(int(y - y0))[int64_t(x) - x0] = 1;
        }
    }
}

result<std::optional<point>> rle_point(const rle& r, point_method method, point_border border,
                                       int64_t max_pixels) {
    box b;
    if (!rle_box(r, b)) return std::optional<point>();
    int64_t x0 = int64_t(b.x1) - 1, y0 = int64_t(b.y1) - 1, x1 = int64_t(b.x2) + 1, y1 = int64_t(b.y2) + 1;
    if (border == point_border::image_edge) {  // the frame stops at the image edge
        x0 = std::max<int64_t>(0, x0);
        y0 = std::max<int64_t>(0, y0);
        x1 = std::min<int64_t>(r.width - 1, x1);
        y1 = std::min<int64_t>(r.height - 1, y1);
    }
    const int64_t ww = x1 - x0 + 1, wh = y1 - y0 + 1;
    if (status st = rle_check_decodable(wh, ww,
                                        "mask [" + std::to_string(r.height) + ", " + std::to_string(r.width) +
                                            "]: the window around its foreground",
                                        max_pixels);
        !st)
        return st.error();
    mask win{int(ww), int(wh)};
    rle_decode_window(r, int(x0), int(y0), win.span());
    point q;
    if (!mask_point(win.view(), q, method)) return std::optional<point>();
    return std::optional<point>(point{q.x + double(x0), q.y + double(y0)});
}

mask rle_to_mask(const rle& r) {
    mask m(r.width, r.height);
    status s = rle_decode(r, m.span());
    assert(s);
    (void)s;
    return m;
}

std::string rle_to_string(const rle& r) {
    // ref: cocoapi maskApi.c rleToString (coco-rle.md "Compressed string").
    std::string s;
    s.reserve(r.counts.size() * 3 + 1);
    const size_t m = r.counts.size();
    for (size_t i = 0; i < m; ++i) {
        int64_t x = int64_t(r.counts[i]);
        if (i > 2) x -= int64_t(r.counts[i - 2]);
        bool more = true;
        while (more) {
            int64_t c = x & 0x1f;
            x >>= 5;
            more = (c & 0x10) ? x != -1 : x != 0;
            if (more) c |= 0x20;
            s.push_back(char(c + 48));
        }
    }
    return s;
}

status rle_from_string_into(std::string_view str, int height, int width, rle& out) {
    out.height = height;
    out.width = width;
    out.counts.clear();
    if (height < 0 || width < 0)
        return make_error(errc::invalid_rle, "negative RLE size [" + std::to_string(height) + ", " +
                                                 std::to_string(width) + "]", "size");
    const int64_t n = int64_t(height) * int64_t(width);
    // At most one count per character: size once, write through a pointer, trim at the end.
    out.counts.resize(str.size() + 1);
    uint32_t* cnt = out.counts.data();
    size_t m = 0;
    int64_t sum = 0;
    const char* p = str.data();
    const char* end = p + str.size();
    auto fail = [&](std::string msg) {
        out.counts.clear();
        return make_error(errc::invalid_rle, std::move(msg), "counts");
    };
    while (p < end) {
        int64_t x = 0;
        int k = 0;
        int c = 0;
        const char* start = p;
        do {
            if (p >= end) return fail("counts string ends inside a number at byte " + std::to_string(start - str.data()));
            c = int(uint8_t(*p)) - 48;
            if (c < 0 || c > 63)
                return fail("character '" + std::string(1, *p) + "' at byte " + std::to_string(p - str.data()) +
                            " is outside the COCO RLE alphabet (ASCII 48..111)");
            if (k >= 12) return fail("count too long at byte " + std::to_string(start - str.data()));
            x |= int64_t(c & 0x1f) << (5 * k);
            ++p;
            ++k;
        } while (c & 0x20);
        if (c & 0x10) x |= int64_t(-1) * (int64_t(1) << (5 * k));  // sign-extend the last group
        if (m > 2) x += int64_t(cnt[m - 2]);
        if (x < 0 || x > n)
            return fail("count " + std::to_string(x) + " (run " + std::to_string(m) + ") is outside 0.." + std::to_string(n));
        if (x > int64_t(UINT32_MAX))  // ref: cocoapi maskApi.c stores counts as 32-bit uint
            return fail(
                "count " + std::to_string(x) + " (run " + std::to_string(m) +
                ") is larger than a COCO RLE run can be (4294967295): split it into runs of at most that, "
                "separated by zero-length runs");
        sum += x;
        if (sum > n)
            return fail("counts sum past H*W = " + std::to_string(n) + " at run " + std::to_string(m) +
                        "; is size [H, W] right?");
        cnt[m++] = uint32_t(x);
    }
    if (sum != n)
        return fail("counts sum to " + std::to_string(sum) + " but size [" + std::to_string(height) + ", " +
                    std::to_string(width) + "] needs H*W = " + std::to_string(n));
    out.counts.resize(m == 0 ? 1 : m);
    if (m == 0) out.counts[0] = 0;
    return ok();
}

result<rle> rle_from_string(std::string_view counts, int height, int width) {
    rle r;
    status s = rle_from_string_into(counts, height, width, r);
    if (!s) return s.error();
    return r;
}

result<rle> rle_from_counts(const std::vector<int64_t>& counts, int height, int width) {
    if (height < 0 || width < 0) return make_error(errc::invalid_rle, "negative RLE size", "size");
    const int64_t n = int64_t(height) * int64_t(width);
    rle r;
    r.height = height;
    r.width = width;
    int64_t sum = 0;
    for (size_t i = 0; i < counts.size(); ++i) {
        if (counts[i] < 0 || counts[i] > n)
            return make_error(errc::invalid_rle, "count " + std::to_string(counts[i]) + " at index " +
                                                     std::to_string(i) + " is outside 0.." + std::to_string(n),
                              "counts[" + std::to_string(i) + "]");
        if (counts[i] > int64_t(UINT32_MAX))  // ref: cocoapi maskApi.c stores counts as 32-bit uint
            return make_error(errc::invalid_rle,
                              "count " + std::to_string(counts[i]) + " at index " + std::to_string(i) +
                                  " is larger than a COCO RLE run can be (4294967295): split "
                                  "it into runs of at most that, separated by zero-length runs",
                              "counts[" + std::to_string(i) + "]");
        sum += counts[i];
        if (sum > n)
            return make_error(errc::invalid_rle,
                              "counts sum past H*W = " + std::to_string(n) + " at index " +
                                  std::to_string(i) + "; is size [H, W] right?",
                              "counts[" + std::to_string(i) + "]");
        r.counts.push_back(uint32_t(counts[i]));
    }
    if (sum != n)
        return make_error(errc::invalid_rle, "counts sum to " + std::to_string(sum) + " but size [" +
                                                 std::to_string(height) + ", " + std::to_string(width) +
                                                 "] needs H*W = " + std::to_string(n), "counts");
    if (r.counts.empty()) r.counts.push_back(0);
    return r;
}

status rle_validate(const rle& r) {
    if (r.height < 0 || r.width < 0) return make_error(errc::invalid_rle, "negative RLE size", "size");
    uint64_t sum = 0;
    for (uint32_t c : r.counts) sum += c;
    const uint64_t n = uint64_t(r.height) * uint64_t(r.width);
    if (sum != n)
        return make_error(errc::invalid_rle, "counts sum to " + std::to_string(sum) + " but H*W = " +
                                                 std::to_string(n), "counts");
    return ok();
}

rle rle_empty(int height, int width) {
    rle r;
    r.height = height;
    r.width = width;
    uint64_t n = uint64_t(height) * uint64_t(width);
    while (n > UINT32_MAX) {  // 32-bit counts: split with zero-length foreground runs
        r.counts.push_back(UINT32_MAX);
        r.counts.push_back(0);
        n -= UINT32_MAX;
    }
    r.counts.push_back(uint32_t(n));
    return r;
}

uint64_t rle_area(const rle& r) {
    uint64_t a = 0;
    const size_t m = r.counts.size();
    for (size_t i = 1; i < m; i += 2) a += r.counts[i];
    return a;
}

coco_bbox rle_bbox(const rle& r) {
    // ref: cocoapi maskApi.c rleToBbox, including its column-crossing quirk.
    const uint64_t h = uint64_t(r.height), w = uint64_t(r.width);
    size_t m = (r.counts.size() / 2) * 2;
    if (m == 0 || h == 0) return {};
    uint64_t xs = w, ys = h, xe = 0, ye = 0, xp = 0, cc = 0;
    for (size_t j = 0; j < m; ++j) {
        cc += r.counts[j];
        uint64_t t = cc - j % 2;
        uint64_t y = t % h, x = (t - y) / h;
        if (j % 2 == 0) {
            xp = x;
        } else if (xp < x) {
            ys = 0;
            ye = h - 1;
        }
        xs = std::min(xs, x);
        xe = std::max(xe, x);
        ys = std::min(ys, y);
        ye = std::max(ye, y);
    }
    return {double(xs), double(ys), double(xe - xs + 1), double(ye - ys + 1)};
}

bool rle_box(const rle& r, box& b) {
    const uint64_t h = uint64_t(r.height);
    uint64_t xs = UINT64_MAX, ys = UINT64_MAX, xe = 0, ye = 0, pos = 0;
    bool any = false;
    for (size_t i = 0; i < r.counts.size(); ++i) {
        uint64_t c = r.counts[i];
        if ((i & 1) && c > 0) {
            uint64_t s = pos, e = pos + c - 1;  // inclusive linear range
            uint64_t x0 = s / h, x1 = e / h;
            xs = std::min(xs, x0);
            xe = std::max(xe, x1);
            if (x0 == x1) {
                ys = std::min(ys, s % h);
                ye = std::max(ye, e % h);
            } else {
                ys = 0;
                ye = h - 1;
            }
            any = true;
        }
        pos += c;
    }
    if (!any) return false;
    b = {double(xs), double(ys), double(xe), double(ye)};
    return true;
}

namespace {

// Walks the foreground intervals [start, end) of an RLE in order.
struct fg_cursor {
    const uint32_t* c;
    size_t m, i;  // i: index of the current foreground count (odd)
    uint64_t start = 0, end = 0;
    explicit fg_cursor(const rle& r) : c(r.counts.data()), m(r.counts.size()), i(1) {
        if (m >= 2) {
            start = c[0];
            end = start + c[1];
        }
    }
    bool valid() const { return i < m; }
    void next() {
        i += 2;
        if (i < m) {
            start = end + c[i - 1];
            end = start + c[i];
        }
    }
};

}  // namespace

uint64_t rle_intersection_area(const rle& a, const rle& b) {
    assert(a.height == b.height && a.width == b.width);
    fg_cursor p(a), q(b);
    uint64_t inter = 0;
    while (p.valid() && q.valid()) {
        uint64_t lo = std::max(p.start, q.start), hi = std::min(p.end, q.end);
        if (hi > lo) inter += hi - lo;
        if (p.end < q.end)
            p.next();
        else
            q.next();
    }
    return inter;
}

overlap rle_overlap(const rle& a, const rle& b) {
    overlap o;
    o.intersection = rle_intersection_area(a, b);
    o.union_ = rle_area(a) + rle_area(b) - o.intersection;
    return o;
}

double rle_iou(const rle& a, const rle& b) {
    if (a.height != b.height || a.width != b.width) return -1.0;
    overlap o = rle_overlap(a, b);
    return o.union_ > 0 ? double(o.intersection) / double(o.union_) : 0.0;
}

namespace {

// Appends a run of n pixels (of the value the next index holds: zeros at even indices), split into runs of
// at most 2^32 - 1 with zero-length runs of the other value between them: counts are 32-bit, as in
// pycocotools, while a mask may hold far more pixels (a 1e6 x 1e6 mask is 1e12).
void push_run(std::vector<uint32_t>& c, uint64_t n) {
    while (n > UINT32_MAX) {
        c.push_back(UINT32_MAX);
        c.push_back(0);
        n -= UINT32_MAX;
    }
    c.push_back(uint32_t(n));
}

rle merge2(const rle& a, const rle& b, bool intersect) {
    rle out;
    out.height = a.height;
    out.width = a.width;
    const uint64_t n = uint64_t(a.height) * uint64_t(a.width);
    uint64_t last = 0;  // end of the last emitted foreground interval
    bool open = false;
    uint64_t cur_s = 0, cur_e = 0;
    auto emit = [&](uint64_t s, uint64_t e) {  // intervals arrive sorted by start
        if (e <= s) return;
        if (open && s <= cur_e) {
            cur_e = std::max(cur_e, e);
            return;
        }
        if (open) {
            push_run(out.counts, cur_s - last);
            push_run(out.counts, cur_e - cur_s);
            last = cur_e;
        }
        open = true;
        cur_s = s;
        cur_e = e;
    };
    fg_cursor p(a), q(b);
    if (intersect) {
        while (p.valid() && q.valid()) {
            emit(std::max(p.start, q.start), std::min(p.end, q.end));
            if (p.end < q.end) p.next(); else q.next();
        }
    } else {
        while (p.valid() || q.valid()) {
            if (q.valid() && (!p.valid() || q.start < p.start)) {
                emit(q.start, q.end);
                q.next();
            } else {
                emit(p.start, p.end);
                p.next();
            }
        }
    }
    if (open) {
        push_run(out.counts, cur_s - last);
        push_run(out.counts, cur_e - cur_s);
        last = cur_e;
    }
    push_run(out.counts, n - last);
    if (out.counts.size() > 1 && out.counts.back() == 0) out.counts.pop_back();
    return out;
}

}  // namespace

result<rle> rle_merge(const std::vector<rle>& parts, bool intersect) {
    if (parts.empty()) return rle_empty(0, 0);
    for (size_t i = 1; i < parts.size(); ++i)
        if (parts[i].height != parts[0].height || parts[i].width != parts[0].width)
            return make_error(errc::size_mismatch, "cannot merge RLEs of different sizes: [" +
                                                       std::to_string(parts[0].height) + ", " +
                                                       std::to_string(parts[0].width) + "] and [" +
                                                       std::to_string(parts[i].height) + ", " +
                                                       std::to_string(parts[i].width) + "] (part " +
                                                       std::to_string(i) + ")");
    if (parts.size() == 1) return merge2(parts[0], parts[0], false);
    rle acc = merge2(parts[0], parts[1], intersect);
    for (size_t i = 2; i < parts.size(); ++i) acc = merge2(acc, parts[i], intersect);
    return acc;
}

}  // namespace aff
