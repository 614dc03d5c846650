// infer_run.h - the commands' cores, callable in-process (the engine loop runs them as steps).
#pragma once

#include <string>
#include <vector>

#include "aff/status.h"
#include "net/http_client.h"
#include "net/net_common.h"

namespace aff::net {

struct infer_options {
    std::string data, out, recorded;
    api_options api;
    int samples = 1;             // answers per sample
    double temperature = 0.0;    // ref: evaluation_aff_r1.py greedy decoding
    int max_tokens = 1024;       // ref: evaluation_aff_r1.py max_new_tokens=1024
    int64_t seed = -1;           // -1: no seed sent
    std::string prompt = "affordance-r1/eval";
    std::string resize = "squash840";
    std::string image_format = "png";  // png (lossless, as the reference's pixels) | jpeg
    int jpeg_quality = 90;
    // The local reasoner (api.model names a checkpoint folder and there is no endpoint): docs/reasoner.md.
    std::string device = "cpu", dtype = "fp32";
    int batch = 1;       // prompts generated together (left padded)
    int threads = 0;     // CPU threads (0: all cores)
};

struct infer_summary {
    size_t total = 0;     // units (samples x K) asked for
    size_t resumed = 0;   // lines kept from an earlier run
    size_t written = 0;   // lines written by this run
    std::vector<std::string> missing;   // recorded mode: samples without a recorded response
    std::vector<std::string> failures;  // "id: why" for requests that failed after their retries
    http_stats http;
    double wall_s = 0;
    bool local = false;        // answered by the local reasoner
    size_t new_tokens = 0;     // local: tokens generated
};

// True when `o` asks the local reasoner: no --endpoint, no --recorded, and --model is a folder with a
// config.json.
bool infer_is_local(const infer_options& o);

result<infer_summary> infer_run(const infer_options& o);
int infer_print(const infer_options& o, const result<infer_summary>& r);  // prints; the exit code
std::string http_summary_text(const http_stats& h);

struct judge_options {
    std::string data, pred, out;
    api_options api;             // no endpoint: the geometric judge
    std::string policy;          // "accept=7,reject=3" style overrides or a JSON object (judge_cmd.cpp)
    std::string prompt;          // judge prompt key ("" = newest)
    int max_tokens = 512;
};

struct judge_summary {
    size_t total = 0, resumed = 0, written = 0;
    size_t accepted = 0, rejected = 0, human = 0;  // over every line in OUT (kept + new)
    std::vector<std::string> failures;
    std::string judge_name;  // the model, or the geometric judge's name
    http_stats http;
    double wall_s = 0;
};

result<judge_summary> judge_run(const judge_options& o);
int judge_print(const judge_options& o, const result<judge_summary>& r);

}  // namespace aff::net
