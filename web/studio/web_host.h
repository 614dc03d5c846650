// web_host.h - aff::studio::host in the browser (shared/studio/host.h): HTTP through fetch, images decoded
// by the browser (fetch -> createImageBitmap, downscaled while decoding) straight into WebGL textures,
// and SAM's decoder through ONNX Runtime Web. The JavaScript side is web/studio/bridge.js (fetch, images,
// ORT-web) plus web/studio/library_web_host.js (the glue that touches the wasm heap and the GL context).
//
// Flow of a request: a host call stores the callback under a fresh request id and starts the JS work;
// when the JS promise settles, the glue calls one of the exported aff_web_*_done functions, which only
// queues the result; poll() (once per frame, from the main loop) runs the queued callbacks. So callbacks
// never run inside the call that started them, nor outside the frame loop.
//
// Memory: image pixels never enter the wasm heap (a 6000 x 4000 photo would be 96 MB); the SAM embedding
// stays in JS as ort.Tensors (bridge.js keeps the last few images' embeddings). Only the 256 x 256
// low-res logits of each decode are copied in. GrabCut (when built with OpenCV for wasm,
// AFF_HAVE_OPENCV_WASM) copies in only the cropped work region, at most 512 px on its long side.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <unordered_map>

#include "studio/host.h"

namespace aff::web {

class web_host final : public studio::host {
public:
    web_host();
    ~web_host() override;
    web_host(const web_host&) = delete;
    web_host& operator=(const web_host&) = delete;

    void http_get(const std::string& path, std::function<void(studio::http_response)> done) override;
    void http_post(const std::string& path, const std::string& json_body,
                   std::function<void(studio::http_response)> done) override;
    void load_texture(const std::string& path, int max_side, std::function<void(studio::texture)> done) override;
    uint64_t upload_rgba(uint64_t tex, const uint8_t* rgba, int w, int h) override;
    void free_texture(uint64_t tex) override;
    std::string sam_unavailable_reason() const override;
    void sam_decode(const studio::sam_decode_request& req,
                    std::function<void(studio::sam_decode_result)> done) override;
    std::string grabcut_unavailable_reason() const override;
    void grabcut(const studio::grabcut_request& req, std::function<void(studio::grabcut_result)> done) override;
    void poll() override;
    double now_ms() const override;
    void publish(const std::string& key, const std::string& json) override;

    // Called by the exported aff_web_*_done functions (the JS glue): queue a finished request.
    void finish_http(int req, studio::http_response r);
    void finish_texture(int req, studio::texture t);
    void finish_sam(int req, studio::sam_decode_result r);
    // The cropped work image of a GrabCut run (rgb: sw * sh * 3 bytes, or null with an error): runs
    // GrabCut on it (grabcut_crop.h) and queues the result.
    void finish_grabcut(int req, const uint8_t* rgb, int sw, int sh, double crop_ms, std::string error);

    static web_host* current();  // the one instance (the exported C functions reach it through this)

private:
    int next_id_ = 1;
    std::unordered_map<int, std::function<void(studio::http_response)>> http_;
    std::unordered_map<int, std::function<void(studio::texture)>> tex_;
    std::unordered_map<int, std::function<void(studio::sam_decode_result)>> sam_;
    struct grabcut_job;
    std::unordered_map<int, std::shared_ptr<grabcut_job>> grabcut_;
    std::deque<std::function<void()>> ready_;  // finished callbacks waiting for poll()
    mutable int reason_version_ = -1;           // bridge.js bumps its version when the SAM status changes
    mutable std::string reason_;
};

}  // namespace aff::web
