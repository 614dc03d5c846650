// net_common.cpp - shared pieces of the network commands (net_common.h).
#include "net/net_common.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "aff/chat.h"
#include "io/files.h"

namespace aff::net {

void api_options_add(CLI::App* c, api_options& o, bool endpoint_required) {
    auto* e = c->add_option("--endpoint", o.endpoint,
                            "OpenAI-compatible API base, e.g. http://127.0.0.1:8000/v1 (requests go to "
                            "ENDPOINT/chat/completions)");
    if (endpoint_required) e->required();
    c->add_option("--model", o.model, "Model name sent in each request");
    c->add_option("--api-key-env", o.api_key_env,
                  "Environment variable holding the API key, sent as 'Authorization: Bearer' and never printed "
                  "(empty: no key)")
        ->capture_default_str();
    c->add_option("--concurrency", o.concurrency, "Requests in flight")->capture_default_str();
    c->add_option("--timeout", o.timeout_s, "Seconds one attempt may take (connect + answer)")
        ->capture_default_str();
    c->add_option("--connect-timeout", o.connect_timeout_s, "Seconds to connect")->capture_default_str();
    c->add_option("--retries", o.retries,
                  "Retries per request on 429 / 5xx / connection errors / timeouts / truncated or malformed bodies")
        ->capture_default_str();
    c->add_option("--backoff", o.backoff_s, "First retry wait in seconds (doubles, with jitter; Retry-After wins)")
        ->capture_default_str();
    c->add_flag("--progress", o.progress, "Show the progress line even when stderr is not a terminal");
    c->add_flag("--quiet", o.quiet, "No progress line");
}

http_options api_options_http(const api_options& o, const std::string& label) {
    http_options h;
    h.concurrency = o.concurrency;
    h.timeout_s = o.timeout_s;
    h.connect_timeout_s = o.connect_timeout_s;
    h.max_retries = o.retries;
    h.backoff_base_s = o.backoff_s;
    h.api_key = http_api_key_from_env(o.api_key_env);
    h.progress = o.quiet ? 0 : (o.progress ? 1 : -1);
    h.label = label;
    return h;
}

std::string chat_url(const std::string& endpoint) {
    std::string e = endpoint;
    while (!e.empty() && e.back() == '/') e.pop_back();
    const std::string tail = "/chat/completions";
    if (e.size() >= tail.size() && e.compare(e.size() - tail.size(), tail.size(), tail) == 0) return e;
    return e + tail;
}

std::string chat_body_problem(const std::string& body) {
    result<chat_response> r = chat_response_parse(body);
    if (!r) return error_string(r.error());
    if (r->choices.empty()) return "no choices";
    if (r->choices[0].content_null) return "choices[0].message.content is null";
    return {};
}

jsonl_appender::~jsonl_appender() {
    if (fd_ >= 0) ::close(fd_);
}

status jsonl_appender::open(const std::string& path, std::vector<ojson>* kept, bool* torn) {
    path_ = path;
    if (torn) *torn = false;
    const std::string dir = std::filesystem::path(path).parent_path().string();
    if (!dir.empty() && !native::dir_exists(dir))
        if (status st = native::make_dirs(dir); !st) return st;
    int64_t keep = 0, size = 0;
    if (native::file_exists(path)) {
        result<std::string> text = native::file_read(path);
        if (!text) return text.error();
        size_t pos = 0;
        while (pos < text->size()) {
            const size_t nl = text->find('\n', pos);
            if (nl == std::string::npos) break;  // torn: killed mid-write
            std::string_view l(text->data() + pos, nl - pos);
            if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
            if (l.find_first_not_of(" \t") == std::string_view::npos) {
                pos = nl + 1;
                continue;
            }
            ojson j = ojson::parse(l, nullptr, false);
            if (j.is_discarded() || !j.is_object()) break;  // a torn line followed by a later append
            if (kept) kept->push_back(std::move(j));
            pos = nl + 1;
        }
        keep = int64_t(pos);
        size = int64_t(text->size());
        if (pos < text->size() && torn) *torn = true;
    }
    fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) return io_error(path, std::string("cannot open for appending: ") + std::strerror(errno));
    // Truncate only a torn tail: an untouched file keeps its mtime (the engine compares them).
    if ((keep < size && ::ftruncate(fd_, off_t(keep)) != 0) || ::lseek(fd_, off_t(keep), SEEK_SET) < 0)
        return io_error(path, std::string("cannot truncate the torn tail: ") + std::strerror(errno));
    return ok();
}

status jsonl_appender::append(const ojson& line) {
    const std::string text = line.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
    const char* p = text.data();
    size_t left = text.size();
    while (left > 0) {
        const ssize_t n = ::write(fd_, p, left);
        if (n < 0) {
            if (errno == EINTR) continue;
            return io_error(path_, std::string("write failed: ") + std::strerror(errno));
        }
        p += n;
        left -= size_t(n);
    }
    if (::fsync(fd_) != 0) return io_error(path_, std::string("fsync failed: ") + std::strerror(errno));
    return ok();
}

void print_error(const error& e) { std::fprintf(stderr, "error: %s\n", error_string(e).c_str()); }

error io_error(const std::string& file, const std::string& message) {
    error e = make_error(errc::io_error, message);
    e.file = file;
    return e;
}

int64_t unix_ms() {
    return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
        .count();
}

std::string json_id(const ojson& line) {
    auto it = line.find("id");
    if (it == line.end() || it->is_null()) return {};
    return it->is_string() ? it->get<std::string>() : it->dump();
}

status write_atomic(const std::string& path, const std::string& text) {
    const std::string dir = std::filesystem::path(path).parent_path().string();
    if (!dir.empty() && !native::dir_exists(dir))
        if (status st = native::make_dirs(dir); !st) return st;
    return native::file_write_atomic(path, text);
}

int report_failures(const std::vector<std::string>& failures) {
    for (size_t i = 0; i < failures.size() && i < 20; ++i) std::fprintf(stderr, "failed: %s\n", failures[i].c_str());
    if (failures.size() > 20) std::fprintf(stderr, "failed: ... and %zu more\n", failures.size() - 20);
    if (failures.empty()) return 0;
    std::fprintf(stderr, "%zu request(s) failed and wrote nothing: rerun the same command to retry them\n",
                 failures.size());
    return 1;
}

std::string self_exe() {
    std::error_code ec;
    std::filesystem::path p = std::filesystem::read_symlink("/proc/self/exe", ec);
    return ec ? std::string("affordance") : p.string();
}

}  // namespace aff::net
