// native_host.h - aff::studio::host (shared/studio/host.h) for the native window: HTTP through cpp-httplib
// clients on a small worker pool (to the in-process review server), images decoded with stb_image and
// downscaled with stb_image_resize before they become OpenGL textures, and SAM's decoder in ONNX Runtime
// on the embedding the server serves (GET /api/embedding, the last few kept in memory); GrabCut through
// native/backends/grabcut.h when the server has no SAM model.
//
// Threads: workers do the network, decoding and decoder runs; GL calls (texture uploads) and every
// callback happen on the UI thread inside poll(). Construct, poll and destroy it on the thread that owns
// the GL context.
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "studio/host.h"

namespace aff::native {

struct native_host_options {
    std::string base_url;  // "http://127.0.0.1:PORT"
    std::string token;     // sent as X-Affordance-Token ("" none)
    std::string sam_spec;  // "sam2:ENC,DEC" | "sam:ENC,DEC" | "" (the decoder file is read from here)
    int workers = 4;       // HTTP / decode threads (the SAM decoder has its own single thread)
};

class native_host final : public studio::host {
public:
    explicit native_host(native_host_options o);
    ~native_host() override;
    native_host(const native_host&) = delete;
    native_host& operator=(const native_host&) = delete;

    void http_get(const std::string& path, std::function<void(studio::http_response)> done) override;
    void http_post(const std::string& path, const std::string& json_body,
                   std::function<void(studio::http_response)> done) override;
    void load_texture(const std::string& path, int max_side, std::function<void(studio::texture)> done) override;
    uint64_t upload_rgba(uint64_t tex, const uint8_t* rgba, int w, int h) override;
    void free_texture(uint64_t tex) override;
    std::string sam_unavailable_reason() const override;
    void sam_decode(const studio::sam_decode_request& req,
                    std::function<void(studio::sam_decode_result)> done) override;
    // GrabCut (the SAM tool's fallback without a SAM model): native/backends/grabcut.h on the image the
    // server serves, decoded once per image on the SAM worker thread (the last image is kept).
    std::string grabcut_unavailable_reason() const override { return {}; }
    void grabcut(const studio::grabcut_request& req, std::function<void(studio::grabcut_result)> done) override;
    void poll() override;
    double now_ms() const override;
    void publish(const std::string& key, const std::string& json) override;

    // Work started and not yet delivered by poll() (0: idle).
    int pending() const;
    std::string published(const std::string& key) const;

    struct decoder;  // the ONNX Runtime session (native_host.cpp)

private:
    class pool;
    native_host_options o_;
    std::unique_ptr<pool> io_, sam_;
    std::unique_ptr<decoder> dec_;
    std::string sam_reason_;
    struct grabcut_image;                       // touched only on the sam_ worker thread
    std::shared_ptr<grabcut_image> gc_image_;

    mutable std::mutex mu_;
    std::deque<std::function<void()>> ready_;  // completions, run by poll()
    int pending_ = 0;
    std::vector<std::pair<std::string, std::string>> published_;
    void finish(std::function<void()> fn);
};

}  // namespace aff::native
