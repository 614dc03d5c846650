// net_common.h - what infer / judge / rewrite / engine share: the server options on the command line,
// the chat URL, the resumable append-only JSONL output, and small helpers.
//
// Resumable output (jsonl_appender): OUT is append-only. Opening it keeps every complete line (ending in
// '\n' and parsing as a JSON object) and truncates a torn tail (a process killed mid-write), so a rerun
// sees exactly the lines that were fsync'ed and skips their samples. Each line is written with one
// write() and fsync'ed before the next sample counts as done.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "aff/status.h"
#include "net/http_client.h"

namespace aff::net {

using ojson = nlohmann::ordered_json;

// The server options every command that talks to a model shares (and engine.json's "infer"/"judge").
struct api_options {
    std::string endpoint;                      // API base, e.g. http://127.0.0.1:8000/v1
    std::string model;
    std::string api_key_env = "OPENAI_API_KEY";
    int concurrency = 8;
    double timeout_s = 300, connect_timeout_s = 10;
    int retries = 5;
    double backoff_s = 0.5;
    bool progress = false;   // force the progress line when stderr is not a TTY
    bool quiet = false;      // no progress line even on a TTY
};

void api_options_add(CLI::App* c, api_options& o, bool endpoint_required);
http_options api_options_http(const api_options& o, const std::string& label);

// {endpoint}/chat/completions (an endpoint already ending in /chat/completions is kept).
std::string chat_url(const std::string& endpoint);

// "" when the body is a chat completion with a usable first choice; else why not (the client retries).
std::string chat_body_problem(const std::string& body);

class jsonl_appender {
  public:
    ~jsonl_appender();
    // Opens (creating) `path`; `kept` receives its complete lines; `torn` is set when a torn tail was
    // dropped. The folder is created when missing.
    status open(const std::string& path, std::vector<ojson>* kept, bool* torn);
    status append(const ojson& line);  // one line, written and fsync'ed
    const std::string& path() const { return path_; }

  private:
    std::string path_;
    int fd_ = -1;
};

void print_error(const error& e);
// Lists the first 20 failed requests ("failed: <id>: why") and, when any failed, says that nothing was
// written for them and a rerun retries them; returns the exit code (1 when any failed, else 0).
int report_failures(const std::vector<std::string>& failures);
error io_error(const std::string& file, const std::string& message);
int64_t unix_ms();
// The id as text (an integer id is its decimal text), "" when absent.
std::string json_id(const ojson& line);
// Writes text atomically (temporary + fsync + rename) into a file whose folder is created if missing.
status write_atomic(const std::string& path, const std::string& text);
// The executable's path (/proc/self/exe), to run sibling commands.
std::string self_exe();

}  // namespace aff::net
