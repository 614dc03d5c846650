// bench_vectors.cpp - loading a GoogleNews-sized word2vec binary and gensim-style similarity calls.
//
// A benchmark, never a test: it prints figures and asserts no timing. It exits 1 when the loader gives
// wrong answers on its own synthetic file (a word's vector differs from what was written).
//
//   cmake --build build --target bench_vectors && build/bin/bench_vectors
//   build/bin/bench_vectors --words 300000 --dir /var/tmp
//
// What it does:
//  1. writes a synthetic binary word2vec file of 3,000,000 x 300 float32 (3.6 GB, the size of
//     GoogleNews-vectors-negative300.bin) into --dir (/tmp); when the file system there has less than
//     8 GB free (statvfs) it writes 300,000 words instead, and says so. Words are unique, 6-20 bytes,
//     some phrases with '_' and capitals, like GoogleNews's; vectors are N(0, 0.1)-like values.
//  2. loads it with a `keep` set of 50 words (45 present, spread over the file, 5 absent): time and
//     peak RSS (/proc/self/status VmHWM, reset before each load through /proc/self/clear_refs when the
//     kernel allows it), and memory_bytes();
//  3. loads it whole: the same figures, from the page cache (warm) and, when posix_fadvise could drop
//     the file's cached pages first, from the disk (cold);
//  4. similarity calls per second: word2vec::similarity on random pairs of loaded words (two lookups
//     and the gensim cosine), cosine_gensim alone on vector pointers, and out-of-vocabulary lookups.
//  The file is deleted at the end (and on a failure).
#include <sys/stat.h>
#include <sys/statvfs.h>

#include <fcntl.h>
#include <unistd.h>
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <unordered_set>
#include <vector>

#include "aff/word_vectors.h"
#include "io/vectors_io.h"

namespace {

using clock_type = std::chrono::steady_clock;
double seconds_since(clock_type::time_point t0) {
    return std::chrono::duration<double>(clock_type::now() - t0).count();
}

struct rng {  // splitmix64
    uint64_t s;
    explicit rng(uint64_t seed) : s(seed) {}
    uint64_t next() {
        uint64_t z = (s += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
};

// Word i: deterministic, unique (the index in 5 base-26 letters at the end), GoogleNews-like shapes.
std::string word_of(uint64_t i) {
    rng r(i * 7919 + 17);
    const uint64_t h = r.next();
    std::string w;
    const int kind = int(h % 10);
    const int len = 1 + int((h >> 8) % 9);
    for (int k = 0; k < len; ++k) w += char('a' + (r.next() % 26));
    if (kind == 0) w[0] = char(w[0] - 'a' + 'A');  // Capitalised
    if (kind == 1 || kind == 2) {                  // phrase "New_York"
        w += '_';
        w += char('A' + (r.next() % 26));
        for (int k = 0; k < 4; ++k) w += char('a' + (r.next() % 26));
    }
    uint64_t x = i;  // 5 letters: 26^5 = 11.8 M indices, and equal words have equal indices
    for (int k = 0; k < 5; ++k, x /= 26) w += char('a' + x % 26);
    return w;
}

float value_of(rng& r) {
    // Sum of uniforms: roughly N(0, 0.1), as word2vec components are.
    const uint64_t u = r.next();
    const double a = double(u & 0xffff) / 65536.0, b = double((u >> 16) & 0xffff) / 65536.0,
                 c = double((u >> 32) & 0xffff) / 65536.0;
    return float((a + b + c - 1.5) * 0.2);
}

int64_t vm_kib(const char* key) {
    FILE* f = std::fopen("/proc/self/status", "r");
    if (!f) return -1;
    char line[256];
    int64_t v = -1;
    const size_t n = std::strlen(key);
    while (std::fgets(line, sizeof line, f))
        if (std::strncmp(line, key, n) == 0 && line[n] == ':') v = std::strtoll(line + n + 1, nullptr, 10);
    std::fclose(f);
    return v;
}

bool reset_peak() {  // "5" resets VmHWM to the current RSS (Linux >= 4.0)
    FILE* f = std::fopen("/proc/self/clear_refs", "w");
    if (!f) return false;
    const bool ok = std::fputs("5", f) >= 0;
    return std::fclose(f) == 0 && ok;
}

std::string mib(double bytes) {
    char b[32];
    std::snprintf(b, sizeof b, "%.1f MiB", bytes / 1048576.0);
    return b;
}

struct cleanup {
    std::string path;
    ~cleanup() {
        if (!path.empty()) ::unlink(path.c_str());
    }
};

}  // namespace

int main(int argc, char** argv) {
    std::string dir = "/tmp";
    int64_t words = -1;
    const int dim = 300;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--dir" && i + 1 < argc)
            dir = argv[++i];
        else if (a == "--words" && i + 1 < argc)
            words = std::strtoll(argv[++i], nullptr, 10);
        else {
            std::fprintf(stderr, "usage: bench_vectors [--dir DIR] [--words N]\n");
            return 2;
        }
    }
    struct statvfs vfs;
    if (::statvfs(dir.c_str(), &vfs) != 0) {
        std::fprintf(stderr, "bench_vectors: cannot statvfs %s: %s\n", dir.c_str(), std::strerror(errno));
        return 1;
    }
    const double free_gb = double(vfs.f_bavail) * double(vfs.f_frsize) / 1e9;
    if (words < 0) {
        words = free_gb >= 8.0 ? 3000000 : 300000;
        std::printf("free space in %s: %.1f GB -> %s file: %" PRId64 " x %d\n", dir.c_str(), free_gb,
                    words == 3000000 ? "full GoogleNews-sized" : "REDUCED (less than 8 GB free)", words, dim);
    } else {
        std::printf("free space in %s: %.1f GB; --words %" PRId64 " x %d\n", dir.c_str(), free_gb, words,
                    dim);
    }

    // 1. Write the file.
    cleanup file;
    file.path = dir + "/aff_bench_vectors_" + std::to_string(::getpid()) + ".bin";
    auto t0 = clock_type::now();
    {
        FILE* f = std::fopen(file.path.c_str(), "wb");
        if (!f) {
            std::fprintf(stderr, "bench_vectors: cannot create %s: %s\n", file.path.c_str(),
                         std::strerror(errno));
            return 1;
        }
        std::vector<char> out;
        out.reserve(size_t(8) << 20);
        const std::string header = std::to_string(words) + " " + std::to_string(dim) + "\n";
        out.insert(out.end(), header.begin(), header.end());
        std::vector<float> v(dim);
        for (int64_t i = 0; i < words; ++i) {
            const std::string w = word_of(uint64_t(i));
            rng r(uint64_t(i) + 1000003);
            for (int k = 0; k < dim; ++k) v[size_t(k)] = value_of(r);
            out.insert(out.end(), w.begin(), w.end());
            out.push_back(' ');
            const char* p = reinterpret_cast<const char*>(v.data());
            out.insert(out.end(), p, p + dim * 4);
            if (out.size() >= (size_t(8) << 20) - 4096) {
                if (std::fwrite(out.data(), 1, out.size(), f) != out.size()) {
                    std::fprintf(stderr, "bench_vectors: write failed: %s\n", std::strerror(errno));
                    std::fclose(f);
                    return 1;
                }
                out.clear();
            }
        }
        if (std::fwrite(out.data(), 1, out.size(), f) != out.size() || std::fclose(f) != 0) {
            std::fprintf(stderr, "bench_vectors: write failed: %s\n", std::strerror(errno));
            return 1;
        }
    }
    struct stat st;
    ::stat(file.path.c_str(), &st);
    const double file_bytes = double(st.st_size);
    std::printf("wrote %s: %.2f GB in %.1f s\n", file.path.c_str(), file_bytes / 1e9, seconds_since(t0));

    // The keep set: 45 words spread over the file (first, last, evenly between) + 5 absent ones.
    std::unordered_set<std::string> keep;
    std::vector<int64_t> kept_index;
    for (int k = 0; k < 45; ++k) {
        const int64_t i = k == 44 ? words - 1 : int64_t(double(k) * double(words) / 44.0);
        keep.insert(word_of(uint64_t(i)));
        kept_index.push_back(i);
    }
    for (int k = 0; k < 5; ++k) keep.insert("absent_word_" + std::to_string(k));

    auto check_word = [&](const aff::word_vectors& wv, int64_t i) {
        const float* got = wv.vector(word_of(uint64_t(i)));
        if (!got) return false;
        rng r(uint64_t(i) + 1000003);
        for (int k = 0; k < dim; ++k)
            if (got[k] != value_of(r)) return false;
        return true;
    };

    const int64_t base_rss = vm_kib("VmRSS");
    const bool can_reset = reset_peak();
    std::printf("baseline RSS %s; peak-RSS reset via /proc/self/clear_refs: %s\n",
                mib(double(base_rss) * 1024).c_str(),
                can_reset ? "yes" : "NO (the keep figures are measured first, the full ones include them)");

    // 2. keep = 50 words.
    {
        t0 = clock_type::now();
        auto r = aff::native::word_vectors_load_file(file.path, &keep);
        const double t = seconds_since(t0);
        if (!r) {
            std::fprintf(stderr, "bench_vectors: %s\n", aff::error_string(r.error()).c_str());
            return 1;
        }
        const aff::word_vectors& wv = *r.value();
        for (int64_t i : kept_index)
            if (!check_word(wv, i)) {
                std::fprintf(stderr, "bench_vectors: WRONG vector for kept word %" PRId64 "\n", i);
                return 1;
            }
        if (wv.size() != 45) {
            std::fprintf(stderr, "bench_vectors: WRONG: %zu words kept, 45 expected\n", wv.size());
            return 1;
        }
        std::printf(
            "\nload, keep 50 words (45 present): %.2f s (%.0f MB/s), %zu words, memory_bytes %s, "
            "peak RSS %s (+%s over the baseline)\n",
            t, file_bytes / 1e6 / t, wv.size(), mib(double(wv.memory_bytes())).c_str(),
            mib(double(vm_kib("VmHWM")) * 1024).c_str(),
            mib(double(vm_kib("VmHWM") - base_rss) * 1024).c_str());
    }

    // 3. Full loads: cold (file pages dropped first, when possible) then warm.
    for (int pass = 0; pass < 2; ++pass) {
        bool cold = false;
        if (pass == 0) {
            const int fd = ::open(file.path.c_str(), O_RDONLY);
            if (fd >= 0) {
                ::fdatasync(fd);
                cold = ::posix_fadvise(fd, 0, 0, POSIX_FADV_DONTNEED) == 0;
                ::close(fd);
            }
            if (!cold) continue;
        }
        reset_peak();
        const int64_t rss0 = vm_kib("VmRSS");
        t0 = clock_type::now();
        auto r = aff::native::word_vectors_load_file(file.path);
        const double t = seconds_since(t0);
        if (!r) {
            std::fprintf(stderr, "bench_vectors: %s\n", aff::error_string(r.error()).c_str());
            return 1;
        }
        const aff::word_vectors& wv = *r.value();
        const int64_t hwm = vm_kib("VmHWM");
        std::printf(
            "\nfull load (%s): %.2f s (%.0f MB/s), %zu words, memory_bytes %s (vectors %s), "
            "peak RSS %s (+%s over the %s before)\n",
            pass == 0 ? "cold: file pages dropped with posix_fadvise" : "warm: from the page cache", t,
            file_bytes / 1e6 / t, wv.size(), mib(double(wv.memory_bytes())).c_str(),
            mib(double(wv.size()) * dim * 4).c_str(), mib(double(hwm) * 1024).c_str(),
            mib(double(hwm - rss0) * 1024).c_str(), mib(double(rss0) * 1024).c_str());
        if (wv.size() != size_t(words)) {
            std::fprintf(stderr, "bench_vectors: WRONG: %zu words loaded, %" PRId64 " expected\n", wv.size(),
                         words);
            return 1;
        }
        rng pick(99);
        for (int k = 0; k < 1000; ++k) {
            const int64_t i = int64_t(pick.next() % uint64_t(words));
            if (!check_word(wv, i)) {
                std::fprintf(stderr, "bench_vectors: WRONG vector for word %" PRId64 "\n", i);
                return 1;
            }
        }
        if (pass == 0) continue;

        // 4. Similarity calls.
        const int npairs = 1 << 16;
        std::vector<std::string> a(npairs), b(npairs), oov(npairs);
        std::vector<const float*> va(npairs), vb(npairs);
        for (int k = 0; k < npairs; ++k) {
            a[size_t(k)] = word_of(pick.next() % uint64_t(words));
            b[size_t(k)] = word_of(pick.next() % uint64_t(words));
            oov[size_t(k)] = a[size_t(k)] + "_x";  // never a word: generated words end in [a-z]{1,}
            va[size_t(k)] = wv.vector(a[size_t(k)]);
            vb[size_t(k)] = wv.vector(b[size_t(k)]);
        }
        auto rate = [&](auto&& body) {
            double best = 0;
            for (int rep = 0; rep < 5; ++rep) {
                int64_t calls = 0;
                const auto s = clock_type::now();
                double el = 0;
                do {
                    body();
                    calls += npairs;
                    el = seconds_since(s);
                } while (el < 0.2);
                best = std::max(best, double(calls) / el);
            }
            return best;
        };
        double sink = 0;
        const double sim_rate = rate([&] {
            for (int k = 0; k < npairs; ++k) sink += wv.similarity(a[size_t(k)], b[size_t(k)]).value_or(0);
        });
        const double cos_rate = rate([&] {
            for (int k = 0; k < npairs; ++k) sink += aff::cosine_gensim(va[size_t(k)], vb[size_t(k)], dim);
        });
        const double oov_rate = rate([&] {
            for (int k = 0; k < npairs; ++k) sink += wv.similarity(oov[size_t(k)], b[size_t(k)]).value_or(0);
        });
        std::printf(
            "\nsimilarity (best of 5 x 0.2 s, %d random pairs of loaded words, single thread):\n"
            "  word_vectors::similarity (2 lookups + cosine): %.2f M calls/s (%.0f ns/call)\n"
            "  cosine_gensim on vector pointers (dim 300):    %.2f M calls/s (%.0f ns/call)\n"
            "  similarity with an OOV first word:             %.2f M calls/s (%.0f ns/call)\n"
            "(checksum %.6g)\n",
            npairs, sim_rate / 1e6, 1e9 / sim_rate, cos_rate / 1e6, 1e9 / cos_rate, oov_rate / 1e6,
            1e9 / oov_rate, sink);
    }
    std::printf("\ndeleting %s\n", file.path.c_str());
    return 0;
}
