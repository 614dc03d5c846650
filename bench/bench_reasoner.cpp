// bench_reasoner - the local reasoner's figures on CPU (printed, never asserted; bench/README.md):
//   bench_reasoner TINY_DIR [BIG_DIR] [--threads N]
// TINY_DIR: a tiny checkpoint (tools/gen_tiny_qwen.py DIR): prefill tokens/s of a 512-token text prompt,
// decode tokens/s at batch 1 and 8 (greedy, KV cache), and the vision tower + prefill of an image prompt.
// BIG_DIR: a 7B-shaped checkpoint (tools/gen_tiny_qwen.py DIR --shape 7b, bf16 on disk): load time and
// peak RSS against the tensors' bytes (loaded in bf16: one copy).
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <string>

#include "reasoner/qwen_model.h"

namespace {

using clk = std::chrono::steady_clock;
double since(clk::time_point t) { return std::chrono::duration<double>(clk::now() - t).count(); }

// VmHWM / VmRSS of this process in bytes.
long long proc_status(const char* key) {
    std::ifstream f("/proc/self/status");
    std::string line;
    while (std::getline(f, line))
        if (line.rfind(key, 0) == 0) return std::atoll(line.c_str() + std::strlen(key) + 1) * 1024LL;
    return -1;
}

std::vector<int64_t> random_ids(std::mt19937_64& rng, int64_t n, int64_t vocab, int64_t avoid_from) {
    std::vector<int64_t> ids;
    std::uniform_int_distribution<int64_t> d(0, std::min(vocab, avoid_from) - 1);
    for (int64_t i = 0; i < n; ++i) ids.push_back(d(rng));
    return ids;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: bench_reasoner TINY_DIR [BIG_DIR] [--threads N]\n");
        return 2;
    }
    if (!aff::reasoner::torch_built()) {
        std::fprintf(stderr, "bench_reasoner: %s\n", aff::reasoner::torch_missing_message().c_str());
        return 1;
    }
    std::string tiny = argv[1], big;
    int threads = 0;
    for (int i = 2; i < argc; ++i) {
        if (std::string(argv[i]) == "--threads" && i + 1 < argc) threads = std::atoi(argv[++i]);
        else big = argv[i];
    }
    aff::reasoner::run_options ro;
    ro.threads = threads;
    std::printf("bench_reasoner: libtorch %s, threads %s\n", aff::reasoner::torch_version().c_str(),
                threads ? std::to_string(threads).c_str() : "all cores");
    {
        auto t = clk::now();
        auto m = aff::reasoner::qwen_model::load(tiny, ro);
        if (!m) {
            std::fprintf(stderr, "%s\n", aff::error_string(m.error()).c_str());
            return 1;
        }
        std::printf("tiny: load %.3f s, %lld parameters\n", since(t), (long long)(*m)->report().parameters);
        const auto& c = (*m)->config();
        std::mt19937_64 rng(1);
        const int64_t first_special = c.vision_start_token_id < c.image_token_id ? c.vision_start_token_id : c.image_token_id;
        aff::reasoner::prompt_input p;
        p.ids = random_ids(rng, 512, c.vocab_size, first_special - 30);
        (void)(*m)->forward_logits(p);  // warm-up
        const int reps = 5;
        t = clk::now();
        for (int r = 0; r < reps; ++r) (void)(*m)->forward_logits(p);
        double s = since(t) / reps;
        std::printf("tiny: prefill 512 tokens (fp32, all logits): %.4f s, %.0f tokens/s\n", s, 512 / s);
        for (int B : {1, 8}) {
            std::vector<aff::reasoner::prompt_input> batch;
            for (int b = 0; b < B; ++b) {
                aff::reasoner::prompt_input q;
                q.ids = random_ids(rng, 16 + b, c.vocab_size, first_special - 30);
                batch.push_back(q);
            }
            aff::reasoner::sample_options so;
            so.max_new_tokens = 128;
            t = clk::now();
            auto g = (*m)->generate(batch, so);
            double gs = since(t);
            size_t n = 0;
            for (const auto& x : *g) n += x.ids.size();
            std::printf("tiny: generate batch %d, %zu new tokens in %.3f s: %.0f tokens/s (prefill included)\n", B, n, gs,
                        double(n) / gs);
        }
    }
    if (!big.empty()) {
        long long rss0 = proc_status("VmRSS:");
        ro.dtype = "bf16";
        auto t = clk::now();
        auto m = aff::reasoner::qwen_model::load(big, ro);
        if (!m) {
            std::fprintf(stderr, "%s\n", aff::error_string(m.error()).c_str());
            return 1;
        }
        double ls = since(t);
        long long hwm = proc_status("VmHWM:"), rss = proc_status("VmRSS:");
        double bytes = double((*m)->report().bytes_on_disk);
        std::printf("big: %lld parameters, %.2f GB of %s tensors in %zu shard(s)\n",
                    (long long)(*m)->report().parameters, bytes / 1e9, (*m)->report().disk_dtypes.c_str(),
                    (*m)->report().shards.size());
        std::printf("big: load (bf16) %.1f s, %.2f GB/s; RSS before %.2f GB, after %.2f GB, peak %.2f GB = %.3fx the weights\n",
                    ls, bytes / 1e9 / ls, double(rss0) / 1e9, double(rss) / 1e9, double(hwm) / 1e9, double(hwm) / bytes);
    }
    return 0;
}
