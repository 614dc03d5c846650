// bench_net - the HTTP client alone (native/net/http_client.h) against a chat-completions server:
// N requests of a fixed ~2 KB chat body, C in flight; prints requests/s and this process's CPU time
// (getrusage: user + system), so the client's cost per request is separate from the server's.
// bench/bench_net.py starts tests/native/openai_server.py and runs this and `affordance infer`.
//
//   bench_net URL [N=2000] [C=64]
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "net/http_client.h"
#include "net/net_common.h"

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: bench_net URL [N] [C]\n");
        return 2;
    }
    const std::string url = aff::net::chat_url(argv[1]);
    const size_t n = argc > 2 ? std::strtoul(argv[2], nullptr, 10) : 2000;
    const int c = argc > 3 ? std::atoi(argv[3]) : 64;
    std::string text(1800, 'x');
    const std::string body = "{\"model\":\"bench\",\"messages\":[{\"role\":\"user\",\"content\":[{\"type\":\"text\","
                             "\"text\":\"[[bench]] " + text + "\"}]}],\"temperature\":0,\"max_tokens\":16}";
    aff::net::http_options o;
    o.concurrency = c;
    o.progress = 0;
    aff::net::http_client client(o);
    rusage r0{}, r1{};
    getrusage(RUSAGE_SELF, &r0);
    const auto t0 = std::chrono::steady_clock::now();
    size_t ok = 0;
    aff::net::http_stats st = client.run(
        n, [&](size_t) { return aff::net::http_request{url, body, {}, {}}; },
        [&](size_t, const aff::net::http_outcome& r) {
            ok += r.ok;
            return true;
        },
        aff::net::chat_body_problem);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    getrusage(RUSAGE_SELF, &r1);
    auto secs = [](const timeval& a, const timeval& b) { return double(b.tv_sec - a.tv_sec) + 1e-6 * double(b.tv_usec - a.tv_usec); };
    const double cpu = secs(r0.ru_utime, r1.ru_utime) + secs(r0.ru_stime, r1.ru_stime);
    std::printf("{\"requests\": %zu, \"ok\": %zu, \"in_flight\": %d, \"wall_s\": %.3f, \"req_per_s\": %.1f, "
                "\"client_cpu_s\": %.3f, \"client_cpu_us_per_req\": %.1f, \"retries\": %zu}\n",
                n, ok, c, wall, double(n) / wall, cpu, 1e6 * cpu / double(n), st.retries);
    return ok == n ? 0 : 1;
}
