// parallel.h - parallel_for(n, threads, fn): fn(i) for every i in [0, n) on `threads` workers (0: all
// cores; fewer when n is small: one worker per 16 items at most). An exception thrown by fn stops the
// other workers and is rethrown on the calling thread, so the caller's handler reports it.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace aff::tasks {

template <class F>
void parallel_for(size_t n, int threads, F&& fn) {
    unsigned t = threads > 0 ? unsigned(threads) : std::max(1u, std::thread::hardware_concurrency());
    t = unsigned(std::min<size_t>(t, std::max<size_t>(1, n / 16)));
    if (t <= 1) {
        for (size_t i = 0; i < n; ++i) fn(i);
        return;
    }
    std::atomic<size_t> next{0};
    std::exception_ptr first;
    std::mutex mu;
    std::vector<std::thread> pool;
    for (unsigned k = 0; k < t; ++k)
        pool.emplace_back([&] {
            try {
                for (size_t i; (i = next.fetch_add(1)) < n;) fn(i);
            } catch (...) {
                std::lock_guard<std::mutex> lk(mu);
                if (!first) first = std::current_exception();
                next = n;
            }
        });
    for (auto& th : pool) th.join();
    if (first) std::rethrow_exception(first);
}

}  // namespace aff::tasks
