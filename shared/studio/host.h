// host.h - what the review studio (shared/studio) needs from the platform it runs on, and nothing more:
// HTTP to the review server (docs/review.md), image textures, SAM's decoder and GrabCut (the SAM tool's
// fallback when the server has no SAM model). Two hosts implement it:
// web/ (the browser: fetch, ImageBitmap -> WebGL textures, ONNX Runtime Web) and native/review/ (the
// GLFW window: cpp-httplib, stb -> OpenGL textures, ONNX Runtime).
//
// Threading: every callback runs on the UI thread, from inside host::poll() (called once per frame) or
// later; never re-entrantly from the call that started the request. Requests may complete in any order.
// Paths are server paths ("/api/samples", "/api/image?id=mug"); the host adds its origin and the token.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace aff::studio {

struct http_response {
    int status = 0;      // HTTP status; 0 when the request failed before a response (see error)
    std::string body;    // the response body (JSON text for /api/*)
    std::string error;   // a transport error ("connection refused", ...) or ""
    bool ok() const { return status >= 200 && status < 300; }
};

struct texture {
    uint64_t id = 0;     // the GL texture name, usable as ImTextureID; 0 = none / failed
    int width = 0, height = 0;        // the TEXTURE's size (at most max_side on its long side)
    int image_width = 0, image_height = 0;  // the original image's size
    std::string error;   // why it failed ("" when id != 0)
};

// One decoder run on the embedding of the image `embedding_path` names (the host fetches and caches the
// embedding itself; docs/review.md "GET /api/embedding"). Tensors are prepared by the engine
// (aff/sam.h): point_coords [1, N, 2] in the model's 1024 frame and point_labels [1, N].
struct sam_decode_request {
    std::string embedding_path;     // e.g. "/api/embedding?id=mug"
    std::vector<float> point_coords;  // N * 2
    std::vector<float> point_labels;  // N
    std::vector<float> mask_input;    // 256 * 256 previous low-res logits, or empty (has_mask_input 0)
    int width = 0, height = 0;        // the original image size (orig_im_size for SAM 1 graphs)
};
struct sam_decode_result {
    std::vector<float> low_res;  // C * 256 * 256 low-res logits, candidate-major
    std::vector<float> scores;   // C predicted IoUs
    int candidates = 0;          // C
    std::string error;           // "" on success; else what is wrong (shown to the user, never silent)
    double millis = 0;           // decoder time
};

// One GrabCut run (OpenCV's cv::grabCut, the conventions of native/backends/grabcut.h: the box plus a
// margin is the work region, downscaled to at most 512 px on its long side; positive / negative clicks
// are sure-foreground / sure-background discs; 5 iterations; a fixed RNG seed). Everything in ORIGINAL
// pixels; boxes inclusive. The host fetches the image itself (image_path) and never holds it in full
// in wasm memory: the browser crops the work region from its ImageBitmap.
struct grabcut_request {
    std::string image_path;           // e.g. "/api/image?id=mug"
    int width = 0, height = 0;        // the original image size
    bool has_box = false;
    double box[4] = {0, 0, 0, 0};     // x1, y1, x2, y2 (inclusive)
    std::vector<double> points;       // N * 2 (x, y)
    std::vector<int> labels;          // N: 1 positive, 0 negative
};
// The mask of a region: mask[y * w + x] (0 / 1) is pixel (x0 + x, y0 + y); outside it is 0.
struct grabcut_result {
    int x0 = 0, y0 = 0, w = 0, h = 0;
    std::vector<uint8_t> mask;
    std::string error;   // "" on success; else what is wrong (shown to the user)
    std::string note;    // what the run did that a user should know ("box smaller than 3 px ..."), or ""
    double millis = 0;   // GrabCut time (crop + cv::grabCut + scaling back)
};

class host {
public:
    virtual ~host() = default;
    virtual void http_get(const std::string& path, std::function<void(http_response)> done) = 0;
    virtual void http_post(const std::string& path, const std::string& json_body,
                           std::function<void(http_response)> done) = 0;
    // Fetches and decodes an image, uploads it as an RGBA texture no larger than max_side on its long
    // side (large images are downscaled while decoding, never held at full size in wasm memory).
    virtual void load_texture(const std::string& path, int max_side, std::function<void(texture)> done) = 0;
    // Uploads an RGBA8 overlay (w * h * 4 bytes) into `tex` (0: creates one); returns its id.
    virtual uint64_t upload_rgba(uint64_t tex, const uint8_t* rgba, int w, int h) = 0;
    virtual void free_texture(uint64_t tex) = 0;
    // SAM: whether a decoder is configured ("" when yes, else why not, shown in the UI), and a run.
    virtual std::string sam_unavailable_reason() const = 0;
    virtual void sam_decode(const sam_decode_request& req, std::function<void(sam_decode_result)> done) = 0;
    // GrabCut: "" when this host can run it, else why not; a run (the callback gets an error when not).
    virtual std::string grabcut_unavailable_reason() const { return "this host has no GrabCut"; }
    virtual void grabcut(const grabcut_request& req, std::function<void(grabcut_result)> done) {
        (void)req;
        grabcut_result r;
        r.error = grabcut_unavailable_reason();
        done(std::move(r));
    }
    // Delivers finished callbacks; called once per frame by the app.
    virtual void poll() = 0;
    virtual double now_ms() const = 0;
    // Hands a string to the page / process for tests ("state" JSON); no-op where meaningless.
    virtual void publish(const std::string& key, const std::string& json) { (void)key; (void)json; }
};

}  // namespace aff::studio
