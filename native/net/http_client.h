// http_client.h - the HTTP client that drives OpenAI-compatible servers (vLLM, SGLang, llama.cpp's
// server, hosted APIs): libcurl's multi interface on one thread, N requests in flight.
//
//   aff::net::http_options opt;            // defaults below
//   opt.concurrency = 64;
//   aff::net::http_client client(opt);
//   client.run(n, [&](size_t i) { return request_for(i); },          // built on a small thread pool
//              [&](size_t i, const aff::net::http_outcome& r) { ... });  // on the calling thread
//
// Policy (one place, shared by infer / judge / rewrite / the bench):
//  - retried: connection errors, timeouts (connect and total), HTTP 408, 409, 425, 429 and 5xx, a body
//    cut short (Content-Length larger than what arrived: CURLE_PARTIAL_FILE), and a 2xx body that the
//    caller's `check` rejects (malformed JSON, no choices...). Everything else (400, 401, 404...) is
//    final at once: retrying does not help, and the caller reports it per sample.
//  - the wait before attempt k+1 is min(backoff_max_s, backoff_base_s * 2^(k-1)), with "equal jitter"
//    (a uniform factor in [0.5, 1]); a Retry-After header (seconds, or an HTTP date) replaces it when
//    present, capped at retry_after_max_s.
//  - at most 1 + max_retries attempts per request.
//  - the API key is sent as "Authorization: Bearer KEY"; it never appears in any message this client
//    makes (every error and echoed body passes through http_redact).
//  - progress: a line on stderr (done/total, rate, ETA, in flight, retries) when stderr is a TTY or
//    `progress` is set; run() returns the counts for the caller's final summary line.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace aff::net {

struct http_options {
    int concurrency = 8;              // requests in flight
    double connect_timeout_s = 10;    // TCP (+TLS) connect
    double timeout_s = 300;           // a whole attempt (reasoners write long answers)
    int max_retries = 5;              // attempts = 1 + max_retries
    double backoff_base_s = 0.5;      // first wait; doubles per attempt
    double backoff_max_s = 30;        // cap of the exponential wait
    double retry_after_max_s = 120;   // cap of a server's Retry-After
    std::string api_key;              // "" = no Authorization header
    int progress = -1;                // -1: when stderr is a TTY; 0 never; 1 always
    std::string label = "requests";   // the progress line's prefix ("infer", "judge"...)
    int prep_threads = 0;             // threads building request bodies (0: min(4, cores))
    uint64_t seed = 0;                // jitter seed (0: from the clock)
};

struct http_request {
    std::string url;
    std::string body;                  // POST body (JSON)
    std::vector<std::string> headers;  // extra "Name: value" lines
    std::string error;                 // non-empty: the request could not be built; reported, never sent
};

// Why an attempt failed (or ok). Counted per kind in http_stats.
enum class http_fault { none, connect, timeout, truncated, status_429, status_5xx, status_other, bad_body, build };
const char* http_fault_name(http_fault f);

struct http_outcome {
    bool ok = false;          // a 2xx whose body `check` accepted
    long status = 0;          // the last attempt's HTTP status (0: no response)
    std::string body;         // the last attempt's body
    int attempts = 0;
    double ms = 0;            // from the first attempt's start to the end of the last
    http_fault last_fault = http_fault::none;
    std::string error;        // when !ok: what happened on the last attempt (redacted)
    std::vector<std::string> retried;  // one short line per retried attempt: "500", "timeout", ...
};

struct http_stats {
    size_t total = 0, done = 0, ok = 0, failed = 0;
    size_t attempts = 0, retries = 0;
    size_t faults[9] = {};   // by http_fault
    double wall_s = 0;
    bool stopped = false;    // the caller asked to stop (on_done returned false)
};

class http_client {
  public:
    explicit http_client(http_options opt);
    ~http_client();
    http_client(const http_client&) = delete;
    http_client& operator=(const http_client&) = delete;

    // Sends n requests, build(i) making request i (called on prep threads, at most ~2*concurrency
    // ahead of the sends, so the bodies of a large run are never all in memory). on_done(i, outcome)
    // runs on this thread, in completion order; returning false stops the run (in-flight requests are
    // abandoned). `check`, when set, vets a 2xx body: a non-empty string is the reason it is unusable,
    // and the attempt is retried like a 5xx.
    http_stats run(size_t n, const std::function<http_request(size_t)>& build,
                   const std::function<bool(size_t, const http_outcome&)>& on_done,
                   const std::function<std::string(const std::string& body)>& check = {});

    const http_options& options() const { return opt_; }

  private:
    http_options opt_;
};

// `text` with every occurrence of `secret` (when at least 4 characters) replaced by "[redacted]".
std::string http_redact(std::string text, const std::string& secret);

// Seconds to wait from a Retry-After value: a non-negative number of seconds or an IMF-fixdate /
// RFC 850 / asctime HTTP date (ref: RFC 9110 section 10.2.3). -1 when unparseable. `now` is Unix time.
double http_retry_after_seconds(const std::string& value, double now_unix);

// The API key from the environment variable `name` ("" when unset); `name` empty gives "".
std::string http_api_key_from_env(const std::string& name);

// "N/M (P%), R/s, ETA S s" pieces for progress lines shared by the commands.
std::string http_format_eta(double seconds);

}  // namespace aff::net
