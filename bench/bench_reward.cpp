// bench_reward: single-threaded reward scoring rate, responses/s, per profile.
//
// The inputs are the six real Affordance-R1 outputs (tests/fixtures/affordance-r1-outputs, the question
// lines removed) and variants of them with other boxes, points and affordances (a realistic mix of
// well-formed and malformed output), each scored against a one- or two-item GT solution. The affordance
// term uses an in-memory word2vec table of 300-d vectors for the labels involved (the cosine is the same
// work as with the GoogleNews file; only the table is smaller).
//
//   build/bin/bench_reward [--n 200000] [--reps 5]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "aff/reward.h"
#include "aff/word_vectors.h"

#ifndef AFF_FIXTURES_DIR
#define AFF_FIXTURES_DIR "tests/fixtures"
#endif

namespace {

struct input {
    std::string response, solution, aff;
};

std::string read_file(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

// The response part of a fixture: from the first '<think>' to the end of the last '</answer>'.
std::string response_of(const std::string& text) {
    size_t a = text.find("<think>");
    size_t b = text.rfind("</answer>");
    if (a == std::string::npos || b == std::string::npos) return text;
    return text.substr(a, b + 9 - a);
}

uint64_t next(uint64_t& s) {
    s += 0x9e3779b97f4a7c15ULL;
    uint64_t z = s;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

}  // namespace

int main(int argc, char** argv) {
    int n = 200000, reps = 5;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!std::strcmp(argv[i], "--n")) n = std::atoi(argv[i + 1]);
        if (!std::strcmp(argv[i], "--reps")) reps = std::atoi(argv[i + 1]);
    }
    const char* names[] = {"chair", "hammer", "knife2", "knife3", "mug", "mug1"};
    std::vector<std::string> base;
    for (const char* nm : names) {
        std::string t = read_file(std::string(AFF_FIXTURES_DIR) + "/affordance-r1-outputs/" + nm + ".txt");
        if (t.empty()) {
            std::fprintf(stderr, "bench_reward: cannot read the fixtures under %s\n", AFF_FIXTURES_DIR);
            return 1;
        }
        base.push_back(response_of(t));
    }
    const char* affs[] = {"hold", "grasp", "sit", "cut", "pour", "open", "contain", "hang"};
    // A 300-d word2vec text table for the labels.
    std::string table = "8 300\n";
    uint64_t seed = 42;
    for (const char* a : affs) {
        table += a;
        for (int d = 0; d < 300; ++d) {
            char buf[32];
            std::snprintf(buf, sizeof buf, " %.5f", double(int64_t(next(seed) % 2001) - 1000) / 1000.0);
            table += buf;
        }
        table += '\n';
    }
    size_t pos = 0;
    aff::word_vectors_options vo;
    vo.binary = false;
    auto wv = aff::word_vectors::load(
        [&](char* buf, size_t size) -> int64_t {
            size_t k = std::min(size, table.size() - pos);
            std::memcpy(buf, table.data() + pos, k);
            pos += k;
            return int64_t(k);
        },
        vo);
    if (!wv) {
        std::fprintf(stderr, "bench_reward: %s\n", aff::error_string(wv.error()).c_str());
        return 1;
    }
    // Inputs: the real outputs with their boxes/points replaced, sometimes two items, sometimes a GT of two.
    std::vector<input> in;
    const int distinct = 4096;
    for (int i = 0; i < distinct; ++i) {
        std::string r = base[size_t(i) % base.size()];
        size_t a = r.find("<answer>"), b = r.find("</answer>");
        int x1 = int(next(seed) % 600), y1 = int(next(seed) % 600);
        int w = 20 + int(next(seed) % 200), h = 20 + int(next(seed) % 200);
        const char* aff = affs[next(seed) % 8];
        char item[256];
        std::snprintf(item, sizeof item, "{\"bbox_2d\": [%d,%d,%d,%d], \"point_2d\": [%d,%d], \"affordance\": \"%s\"}", x1, y1,
                      x1 + w, y1 + h, x1 + w / 2, y1 + h / 2, aff);
        std::string answer = std::string("[") + item + (i % 5 == 0 ? std::string(", ") + item : std::string()) + "]";
        if (a != std::string::npos && b != std::string::npos) r = r.substr(0, a + 8) + answer + r.substr(b);
        int gx = x1 + int(next(seed) % 21) - 10, gy = y1 + int(next(seed) % 21) - 10;
        char sol[256];
        std::snprintf(sol, sizeof sol, "[{\"bbox_2d\": [%d,%d,%d,%d], \"point_2d\": [%d,%d]}%s]", gx, gy, gx + w, gy + h,
                      gx + w / 2, gy + h / 2, i % 7 == 0 ? ", {\"bbox_2d\": [1,2,30,40], \"point_2d\": [10,20]}" : "");
        in.push_back({r, sol, affs[next(seed) % 8]});
    }
    size_t bytes = 0;
    for (const input& x : in) bytes += x.response.size();
    std::printf("bench_reward: %d scorings per rep over %d distinct inputs (mean response %zu bytes), %d reps, 1 thread\n", n,
                distinct, bytes / in.size(), reps);
    const aff::reward_profile profiles[] = {aff::reward_profile::reference, aff::reward_profile::default_profile,
                                            aff::reward_profile::vision_reasoner};
    for (aff::reward_profile p : profiles) {
        const aff::reward_config cfg = aff::reward_config_for(p);
        std::vector<double> rates;
        double check = 0;
        for (int rep = 0; rep < reps; ++rep) {
            auto t0 = std::chrono::steady_clock::now();
            for (int i = 0; i < n; ++i) {
                const input& x = in[size_t(i) % in.size()];
                check += aff::reward_score(x.response, x.solution, x.aff, p, cfg, wv->get()).total;
            }
            double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            rates.push_back(n / s);
        }
        std::sort(rates.begin(), rates.end());
        std::printf("  %-16s %10.0f responses/s best  %10.0f median  (%.2f us each; mean total %.3f)\n",
                    aff::reward_profile_name(p), rates.back(), rates[rates.size() / 2], 1e6 / rates.back(),
                    check / (double(n) * reps));
        if (p == aff::reward_profile::reference)
            std::printf("  %-16s %10.1fx the published Python reward's ~8,000 responses/s (target >= 50x, 400,000/s)\n", "",
                        rates.back() / 8000.0);
    }
    return 0;
}
