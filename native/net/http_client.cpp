// http_client.cpp - libcurl multi on the calling thread; request bodies built on a small pool.
#include "net/http_client.h"

#include <curl/curl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <thread>
#include <unordered_set>

namespace aff::net {

namespace {

using clock_type = std::chrono::steady_clock;

std::once_flag g_curl_once;

void curl_init_once() {
    std::call_once(g_curl_once, [] { curl_global_init(CURL_GLOBAL_DEFAULT); });
}

bool iequals_prefix(const char* line, size_t n, const char* name) {
    const size_t k = std::strlen(name);
    if (n < k) return false;
    for (size_t i = 0; i < k; ++i)
        if (std::tolower(static_cast<unsigned char>(line[i])) != name[i]) return false;
    return true;
}

std::string trim(std::string s) {
    while (!s.empty() && (s.back() == '\r' || s.back() == '\n' || s.back() == ' ' || s.back() == '\t'))
        s.pop_back();
    size_t b = 0;
    while (b < s.size() && (s[b] == ' ' || s[b] == '\t')) ++b;
    return s.substr(b);
}

// One request's state across its attempts.
struct transfer {
    size_t index = 0;
    http_request req;
    CURL* easy = nullptr;
    curl_slist* headers = nullptr;
    std::string body, retry_after;
    char errbuf[CURL_ERROR_SIZE] = {};
    int attempts = 0;
    clock_type::time_point first_start;
    std::vector<std::string> retried;
};

size_t on_write(char* data, size_t size, size_t n, void* user) {
    static_cast<transfer*>(user)->body.append(data, size * n);
    return size * n;
}

size_t on_header(char* data, size_t size, size_t n, void* user) {
    transfer* t = static_cast<transfer*>(user);
    const size_t len = size * n;
    if (iequals_prefix(data, len, "retry-after:")) t->retry_after = trim(std::string(data + 12, len - 12));
    if (len >= 5 && std::memcmp(data, "HTTP/", 5) == 0) t->retry_after.clear();  // a new response
    return len;
}

bool retryable_status(long s) { return s == 408 || s == 409 || s == 425 || s == 429 || (s >= 500 && s <= 599); }

std::string short_body(const std::string& body) {
    std::string s = body.substr(0, 200);
    for (char& c : s)
        if (c == '\n' || c == '\r') c = ' ';
    return body.size() > 200 ? s + "..." : s;
}

}  // namespace

const char* http_fault_name(http_fault f) {
    switch (f) {
        case http_fault::none: return "none";
        case http_fault::connect: return "connection";
        case http_fault::timeout: return "timeout";
        case http_fault::truncated: return "truncated";
        case http_fault::status_429: return "429";
        case http_fault::status_5xx: return "5xx";
        case http_fault::status_other: return "http_error";
        case http_fault::bad_body: return "bad_body";
        case http_fault::build: return "build";
    }
    return "?";
}

std::string http_redact(std::string text, const std::string& secret) {
    if (secret.size() < 4) return text;
    for (size_t p = text.find(secret); p != std::string::npos; p = text.find(secret, p + 10))
        text.replace(p, secret.size(), "[redacted]");
    return text;
}

std::string http_api_key_from_env(const std::string& name) {
    if (name.empty()) return {};
    const char* v = std::getenv(name.c_str());
    return v ? std::string(v) : std::string();
}

std::string http_format_eta(double s) {
    char buf[64];
    if (!std::isfinite(s) || s < 0) return "?";
    if (s < 90)
        std::snprintf(buf, sizeof buf, "%.0f s", s);
    else if (s < 5400)
        std::snprintf(buf, sizeof buf, "%.0f min", s / 60);
    else
        std::snprintf(buf, sizeof buf, "%.1f h", s / 3600);
    return buf;
}

double http_retry_after_seconds(const std::string& value, double now_unix) {
    const std::string v = trim(value);
    if (v.empty()) return -1;
    if (std::all_of(v.begin(), v.end(), [](char c) { return c >= '0' && c <= '9'; }))
        return v.size() > 9 ? 1e9 : double(std::stoll(v));
    // An HTTP date; curl_getdate reads IMF-fixdate, RFC 850 and asctime forms.
    const time_t t = curl_getdate(v.c_str(), nullptr);
    if (t == time_t(-1)) return -1;
    return std::max(0.0, double(t) - now_unix);
}

http_client::http_client(http_options opt) : opt_(std::move(opt)) {
    curl_init_once();
    opt_.concurrency = std::max(1, opt_.concurrency);
    opt_.max_retries = std::max(0, opt_.max_retries);
}

http_client::~http_client() = default;

http_stats http_client::run(size_t n, const std::function<http_request(size_t)>& build,
                            const std::function<bool(size_t, const http_outcome&)>& on_done,
                            const std::function<std::string(const std::string&)>& check) {
    http_stats st;
    st.total = n;
    const auto t0 = clock_type::now();
    if (n == 0) return st;

    CURLM* multi = curl_multi_init();
    curl_multi_setopt(multi, CURLMOPT_MAX_HOST_CONNECTIONS, long(opt_.concurrency));
    curl_multi_setopt(multi, CURLMOPT_MAXCONNECTS, long(opt_.concurrency + 4));

    // ---- body preparation, ahead of the sends -------------------------------------------------
    const size_t window = size_t(opt_.concurrency) * 2 + 2;
    std::mutex mu;
    std::condition_variable cv;
    std::map<size_t, http_request> ready;
    size_t next_build = 0, send_cursor = 0;
    bool stop_prep = false;
    unsigned n_prep = opt_.prep_threads > 0 ? unsigned(opt_.prep_threads)
                                            : std::min(4u, std::max(1u, std::thread::hardware_concurrency()));
    n_prep = unsigned(std::min<size_t>(n_prep, n));
    std::vector<std::thread> prep;
    for (unsigned k = 0; k < n_prep; ++k) {
        prep.emplace_back([&] {
            for (;;) {
                size_t i;
                {
                    std::unique_lock<std::mutex> lk(mu);
                    cv.wait(lk, [&] { return stop_prep || (next_build < n && next_build < send_cursor + window); });
                    if (stop_prep) return;
                    i = next_build++;
                }
                http_request r = build(i);
                {
                    std::lock_guard<std::mutex> lk(mu);
                    ready.emplace(i, std::move(r));
                }
                curl_multi_wakeup(multi);
            }
        });
    }

    std::mt19937_64 rng(opt_.seed ? opt_.seed : uint64_t(clock_type::now().time_since_epoch().count()));
    std::uniform_real_distribution<double> jitter(0.5, 1.0);
    const std::string auth = opt_.api_key.empty() ? std::string() : "Authorization: Bearer " + opt_.api_key;

    std::vector<std::unique_ptr<transfer>> pool;  // idle transfers (their easy handles are reused)
    std::multimap<clock_type::time_point, std::unique_ptr<transfer>> waiting;  // retries, by due time
    size_t in_flight = 0;
    std::unordered_set<transfer*> attached;  // owned by the multi handle while in flight

    auto start_attempt = [&](std::unique_ptr<transfer> t) {
        if (!t->easy) t->easy = curl_easy_init();
        CURL* e = t->easy;
        curl_easy_reset(e);
        t->body.clear();
        t->retry_after.clear();
        t->errbuf[0] = 0;
        if (t->headers) {
            curl_slist_free_all(t->headers);
            t->headers = nullptr;
        }
        t->headers = curl_slist_append(t->headers, "Content-Type: application/json");
        t->headers = curl_slist_append(t->headers, "Expect:");  // no 100-continue round trip
        if (!auth.empty()) t->headers = curl_slist_append(t->headers, auth.c_str());
        for (const std::string& h : t->req.headers) t->headers = curl_slist_append(t->headers, h.c_str());
        curl_easy_setopt(e, CURLOPT_URL, t->req.url.c_str());
        curl_easy_setopt(e, CURLOPT_POST, 1L);
        curl_easy_setopt(e, CURLOPT_POSTFIELDS, t->req.body.data());
        curl_easy_setopt(e, CURLOPT_POSTFIELDSIZE_LARGE, curl_off_t(t->req.body.size()));
        curl_easy_setopt(e, CURLOPT_HTTPHEADER, t->headers);
        curl_easy_setopt(e, CURLOPT_WRITEFUNCTION, on_write);
        curl_easy_setopt(e, CURLOPT_WRITEDATA, t.get());
        curl_easy_setopt(e, CURLOPT_HEADERFUNCTION, on_header);
        curl_easy_setopt(e, CURLOPT_HEADERDATA, t.get());
        curl_easy_setopt(e, CURLOPT_ERRORBUFFER, t->errbuf);
        curl_easy_setopt(e, CURLOPT_NOSIGNAL, 1L);
        curl_easy_setopt(e, CURLOPT_CONNECTTIMEOUT_MS, long(opt_.connect_timeout_s * 1000));
        curl_easy_setopt(e, CURLOPT_TIMEOUT_MS, long(opt_.timeout_s * 1000));
        curl_easy_setopt(e, CURLOPT_PRIVATE, t.get());
        curl_easy_setopt(e, CURLOPT_ACCEPT_ENCODING, "");
        if (t->attempts == 0) t->first_start = clock_type::now();
        ++t->attempts;
        ++st.attempts;
        curl_multi_add_handle(multi, e);
        ++in_flight;
        attached.insert(t.get());
        t.release();  // owned by the multi handle until CURLMSG_DONE (recovered through CURLOPT_PRIVATE)
    };

    const bool tty = ::isatty(2) != 0;
    const bool show = opt_.progress == 1 || (opt_.progress < 0 && tty);
    auto last_print = clock_type::now();
    bool printed = false;
    auto progress = [&](bool final_line) {
        if (!show) return;
        const auto now = clock_type::now();
        if (!final_line && now - last_print < std::chrono::milliseconds(tty ? 200 : 2000)) return;
        last_print = now;
        const double secs = std::chrono::duration<double>(now - t0).count();
        const double rate = secs > 0 ? double(st.done) / secs : 0;
        const double eta = rate > 0 ? double(n - st.done) / rate : -1;
        std::fprintf(stderr, "%s%s: %zu/%zu (%.0f%%), %.1f/s, ETA %s, %zu in flight, %zu retries, %zu failed%s",
                     tty ? "\r" : "", opt_.label.c_str(), st.done, n, 100.0 * double(st.done) / double(n), rate,
                     http_format_eta(eta).c_str(), in_flight, st.retries, st.failed, tty && !final_line ? "\x1b[K" : "\n");
        std::fflush(stderr);
        printed = true;
    };

    auto finish = [&](std::unique_ptr<transfer> t, http_outcome out) -> bool {
        out.attempts = t->attempts;
        out.ms = std::chrono::duration<double, std::milli>(clock_type::now() - t->first_start).count();
        out.retried = std::move(t->retried);
        out.error = http_redact(out.error, opt_.api_key);
        ++st.done;
        (out.ok ? st.ok : st.failed)++;
        const bool go_on = on_done(t->index, out);
        t->retried.clear();
        pool.push_back(std::move(t));
        return go_on;
    };

    bool stopped = false;
    while (!stopped && st.done < n) {
        // 1. Start what may start: due retries first, then new requests whose bodies are ready.
        const auto now = clock_type::now();
        while (in_flight < size_t(opt_.concurrency) && !waiting.empty() && waiting.begin()->first <= now) {
            std::unique_ptr<transfer> t = std::move(waiting.begin()->second);
            waiting.erase(waiting.begin());
            start_attempt(std::move(t));
        }
        while (!stopped && in_flight + waiting.size() < size_t(opt_.concurrency) && send_cursor < n) {
            std::optional<http_request> r;
            {
                std::lock_guard<std::mutex> lk(mu);
                auto it = ready.find(send_cursor);
                if (it == ready.end()) break;
                r = std::move(it->second);
                ready.erase(it);
                ++send_cursor;
            }
            cv.notify_all();
            std::unique_ptr<transfer> t;
            if (!pool.empty()) {
                t = std::move(pool.back());
                pool.pop_back();
            } else {
                t = std::make_unique<transfer>();
            }
            t->index = send_cursor - 1;
            t->req = std::move(*r);
            t->attempts = 0;
            if (!t->req.error.empty()) {  // could not be built: final, never sent
                t->first_start = clock_type::now();
                http_outcome out;
                out.last_fault = http_fault::build;
                out.error = t->req.error;
                ++st.faults[int(http_fault::build)];
                if (!finish(std::move(t), std::move(out))) stopped = true;
                continue;
            }
            start_attempt(std::move(t));
        }
        if (stopped || st.done >= n) break;

        // 2. Wait for activity, a due retry, or a body from the prep threads.
        int wait_ms = 200;
        if (!waiting.empty()) {
            const auto due = waiting.begin()->first;
            wait_ms = int(std::clamp<int64_t>(
                std::chrono::duration_cast<std::chrono::milliseconds>(due - clock_type::now()).count() + 1, 0, 200));
        }
        int still = 0;
        curl_multi_perform(multi, &still);
        curl_multi_poll(multi, nullptr, 0, wait_ms, nullptr);
        curl_multi_perform(multi, &still);

        // 3. Finished attempts.
        int left = 0;
        while (CURLMsg* m = curl_multi_info_read(multi, &left)) {
            if (m->msg != CURLMSG_DONE) continue;
            CURL* e = m->easy_handle;
            const CURLcode rc = m->data.result;
            transfer* raw = nullptr;
            curl_easy_getinfo(e, CURLINFO_PRIVATE, reinterpret_cast<char**>(&raw));
            curl_multi_remove_handle(multi, e);
            --in_flight;
            attached.erase(raw);
            std::unique_ptr<transfer> t(raw);
            long status = 0;
            curl_easy_getinfo(e, CURLINFO_RESPONSE_CODE, &status);

            http_outcome out;
            out.status = status;
            http_fault fault = http_fault::none;
            std::string why;
            if (rc != CURLE_OK) {
                switch (rc) {
                    case CURLE_OPERATION_TIMEDOUT: fault = http_fault::timeout; break;
                    case CURLE_PARTIAL_FILE: fault = http_fault::truncated; break;
                    case CURLE_URL_MALFORMAT:
                    case CURLE_UNSUPPORTED_PROTOCOL: fault = http_fault::status_other; break;  // final
                    default: fault = http_fault::connect; break;
                }
                why = std::string(curl_easy_strerror(rc)) + (t->errbuf[0] ? std::string(": ") + t->errbuf : "");
                if (fault == http_fault::truncated) why = "the body was cut short (" + why + ")";
            } else if (status >= 200 && status < 300) {
                std::string bad = check ? check(t->body) : std::string();
                if (!bad.empty()) {
                    fault = http_fault::bad_body;
                    why = "unusable response body: " + bad;
                }
            } else {
                fault = status == 429 ? http_fault::status_429
                                      : (retryable_status(status) ? http_fault::status_5xx : http_fault::status_other);
                why = "HTTP " + std::to_string(status) + ": " + short_body(t->body);
            }
            out.last_fault = fault;
            if (fault != http_fault::none) ++st.faults[int(fault)];
            if (fault == http_fault::none) {
                out.ok = true;
                out.body = std::move(t->body);
                if (!finish(std::move(t), std::move(out))) stopped = true;
                continue;
            }
            const bool retry = fault != http_fault::status_other && t->attempts <= opt_.max_retries;
            if (!retry) {
                out.body = std::move(t->body);
                out.error = why + (fault == http_fault::status_other
                                       ? ""
                                       : " (gave up after " + std::to_string(t->attempts) + " attempts)");
                if (!finish(std::move(t), std::move(out))) stopped = true;
                continue;
            }
            // Back off, or wait what the server asked.
            double wait_s = std::min(opt_.backoff_max_s, opt_.backoff_base_s * std::pow(2.0, t->attempts - 1)) *
                            jitter(rng);
            std::string note = fault == http_fault::status_429 || fault == http_fault::status_5xx
                                   ? std::to_string(status)
                                   : std::string(http_fault_name(fault));
            if (!t->retry_after.empty()) {
                const double ra = http_retry_after_seconds(t->retry_after, double(std::time(nullptr)));
                if (ra >= 0) {
                    wait_s = std::min(ra, opt_.retry_after_max_s);
                    char buf[64];
                    std::snprintf(buf, sizeof buf, " retry-after %.3g s", wait_s);
                    note += buf;
                }
            }
            t->retried.push_back(note);
            ++st.retries;
            waiting.emplace(clock_type::now() + std::chrono::microseconds(int64_t(wait_s * 1e6)), std::move(t));
        }
        progress(false);
    }
    st.stopped = stopped;

    // Tear down: abandon what is in flight (a stopped run), free the handles.
    {
        std::lock_guard<std::mutex> lk(mu);
        stop_prep = true;
    }
    cv.notify_all();
    for (std::thread& th : prep) th.join();
    for (transfer* raw : attached) {  // in flight when the run stopped: abandoned
        std::unique_ptr<transfer> t(raw);
        curl_multi_remove_handle(multi, t->easy);
        pool.push_back(std::move(t));
    }
    attached.clear();
    for (auto& w : waiting) pool.push_back(std::move(w.second));
    waiting.clear();
    for (std::unique_ptr<transfer>& t : pool) {
        if (t->easy) curl_easy_cleanup(t->easy);
        if (t->headers) curl_slist_free_all(t->headers);
    }
    curl_multi_cleanup(multi);
    if (printed && tty) std::fprintf(stderr, "\n");
    st.wall_s = std::chrono::duration<double>(clock_type::now() - t0).count();
    return st;
}

}  // namespace aff::net
