// vectors_probe.cpp - a tiny driver of word_vectors_load_file for test_vectors.py.
//
//   vectors_probe [--format detect|binary|text] [--keep w1,w2,...] [--limit N] [--dump] FILE
//
// Loads FILE, prints "loaded <size> <dim> <file_count> <memory_bytes>", then with --dump one line per
// loaded row "<word>\t<the dim float32 bit patterns as 8-digit hex, space-separated>", then reads word
// pairs "a\tb" from stdin and prints for each "a\tb\t<similarity %.9g>" or "a\tb\toov". On a load error
// prints error_string to stderr and exits 1.
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <string>
#include <unordered_set>

#include "io/vectors_io.h"

int main(int argc, char** argv) {
    aff::native::vectors_format format = aff::native::vectors_format::detect;
    std::unordered_set<std::string> keep;
    bool use_keep = false, dump = false;
    int64_t limit = -1;
    std::string path;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--format" && i + 1 < argc) {
            const std::string f = argv[++i];
            format = f == "binary" ? aff::native::vectors_format::binary
                     : f == "text" ? aff::native::vectors_format::text
                                   : aff::native::vectors_format::detect;
        } else if (a == "--keep" && i + 1 < argc) {
            use_keep = true;
            std::string list = argv[++i];
            size_t b = 0;
            while (b <= list.size()) {
                size_t e = list.find(',', b);
                if (e == std::string::npos) e = list.size();
                if (e > b) keep.insert(list.substr(b, e - b));
                b = e + 1;
            }
        } else if (a == "--limit" && i + 1 < argc) {
            limit = std::strtoll(argv[++i], nullptr, 10);
        } else if (a == "--dump") {
            dump = true;
        } else {
            path = a;
        }
    }
    if (path.empty()) {
        std::fprintf(stderr, "usage: vectors_probe [--format F] [--keep a,b] [--limit N] [--dump] FILE\n");
        return 2;
    }
    auto r = aff::native::word_vectors_load_file(path, use_keep ? &keep : nullptr, limit, {}, format);
    if (!r) {
        std::fprintf(stderr, "%s\n", aff::error_string(r.error()).c_str());
        return 1;
    }
    const aff::word_vectors& wv = *r.value();
    std::printf("loaded %zu %d %" PRId64 " %zu\n", wv.size(), wv.dim(), wv.file_count(), wv.memory_bytes());
    if (dump) {
        for (size_t row = 0; row < wv.size(); ++row) {
            const std::string_view w = wv.word(row);
            const float* v = wv.vector(w);
            std::fwrite(w.data(), 1, w.size(), stdout);
            std::fputc('\t', stdout);
            for (int k = 0; k < wv.dim(); ++k) {
                uint32_t bits;
                std::memcpy(&bits, v + k, 4);
                std::printf(k ? " %08" PRIx32 : "%08" PRIx32, bits);
            }
            std::fputc('\n', stdout);
        }
    }
    std::string line;
    while (std::getline(std::cin, line)) {
        const size_t tab = line.find('\t');
        if (tab == std::string::npos) continue;
        const std::string a = line.substr(0, tab), b = line.substr(tab + 1);
        const std::optional<double> s = wv.similarity(a, b);
        if (s)
            std::printf("%s\t%s\t%.9g\n", a.c_str(), b.c_str(), *s);
        else
            std::printf("%s\t%s\toov\n", a.c_str(), b.c_str());
    }
    return 0;
}
