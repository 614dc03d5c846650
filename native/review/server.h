// server.h - the review studio's HTTP server (docs/review.md, "HTTP API, version 1"): the dataset, its
// predictions with their per-sample IoU, images, SAM embeddings, the decisions journal and the curated
// export, behind a small JSON API, plus the studio's static files.
//
//   aff::native::review_options o;  o.data = "my-dataset";  o.pred = "my-dataset/predictions.jsonl";
//   auto srv = aff::native::review_server_create(o);     // loads everything (errors name file and line)
//   aff::result<int> port = (*srv)->bind();             // o.port 0: a free port
//   std::printf("%s\n", (*srv)->url().c_str());
//   (*srv)->run();                                      // serves until stop() (from any thread)
//
// Security: it listens on 127.0.0.1 unless `host` is set; then a token is required (one is made up when
// `token` is empty). Without a token, requests whose Host or Origin is not this loopback server are
// refused (DNS rebinding, cross-site posts).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "aff/status.h"

namespace aff::native {

struct review_options {
    std::string data;        // dataset folder (required)
    std::string pred;        // predictions JSONL ("" none)
    std::string cache;       // embedding cache ("" = DATA/review/cache)
    std::string sam;         // "sam2:ENC.onnx,DEC.onnx" | "sam:ENC,DEC" | "" (no SAM)
    std::string host;        // "" = 127.0.0.1 and no token needed
    int port = 8765;         // 0: a free port
    std::string token;       // required on every request when not empty (made up when host is set)
    std::string user;        // written into decisions that carry none
    std::string web;         // the studio's static files ("" = AFF_STUDIO_DIR, else EXE/../wasm/studio)
    bool skip_bad = false;   // report bad dataset/prediction lines and go on
    int threads = 0;         // ONNX Runtime threads for the encoder (0: its default)
    int64_t max_pixels = 100'000'000;  // larger images get no embedding (reported)
    bool quiet = false;      // no load summary on stderr
};

class review_server {
public:
    virtual ~review_server() = default;
    // Binds the listening socket; returns the port (useful with port 0).
    virtual result<int> bind() = 0;
    // Serves until stop(). Returns false when the server failed (after bind()).
    virtual bool run() = 0;
    virtual void stop() = 0;
    // http://127.0.0.1:PORT/ (the host when one was given), with ?token=T when a token is required.
    virtual std::string url() const = 0;
    virtual const std::string& token() const = 0;
    virtual int port() const = 0;
};

result<std::unique_ptr<review_server>> review_server_create(const review_options& o);

// Where the studio's static files are looked for when --web is not given.
std::string review_default_web_dir();

}  // namespace aff::native
