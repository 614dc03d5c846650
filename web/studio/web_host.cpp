// web_host.cpp - the browser host (see web_host.h). The aff_js_* functions are implemented in
// library_web_host.js (linked with --js-library); the aff_web_*_done functions are exported to it.
#include "web_host.h"

#ifdef AFF_HAVE_OPENCV_WASM
#include "grabcut_crop.h"
#endif

#include <GLES3/gl3.h>
#include <emscripten.h>

#include <cassert>
#include <cstdlib>
#include <utility>

extern "C" {
// Starts fetch(path) (method 0 GET, 1 POST with the body as JSON); ends in aff_web_http_done(req, ...).
void aff_js_http(int req, int method, const char* path, const char* body, int body_len);
// Fetches an image, decodes it downscaled to max_side into a new WebGL texture; ends in
// aff_web_texture_done(req, ...).
void aff_js_load_texture(int req, const char* path, int max_side);
// One SAM decoder run (bridge.js); `mask` may be null (no previous logits). Ends in aff_web_sam_done.
void aff_js_sam_decode(int req, const char* embedding_path, const float* coords, const float* labels, int n,
                       const float* mask, int width, int height);
int aff_js_sam_reason_version();                   // bumps whenever the text below changes
int aff_js_sam_reason(char* buf, int capacity);    // writes the reason ("" = available); returns its length
void aff_js_publish(const char* key, const char* json);
// Crops (cx, cy, cw, ch) of the image at `path`, scaled to sw x sh, as RGB; ends in aff_web_grabcut_pixels.
void aff_js_grabcut_crop(int req, const char* path, int cx, int cy, int cw, int ch, int sw, int sh);
}

namespace aff::web {
namespace {
web_host* g_host = nullptr;

std::string take_string(char* p, int len = -1) {
    if (!p) return {};
    std::string s = len >= 0 ? std::string(p, static_cast<size_t>(len)) : std::string(p);
    std::free(p);
    return s;
}
}  // namespace

web_host::web_host() {
    assert(!g_host && "one web_host per page");
    g_host = this;
}
web_host::~web_host() { g_host = nullptr; }
web_host* web_host::current() { return g_host; }

void web_host::http_get(const std::string& path, std::function<void(studio::http_response)> done) {
    int id = next_id_++;
    http_.emplace(id, std::move(done));
    aff_js_http(id, 0, path.c_str(), nullptr, 0);
}

void web_host::http_post(const std::string& path, const std::string& json_body,
                         std::function<void(studio::http_response)> done) {
    int id = next_id_++;
    http_.emplace(id, std::move(done));
    aff_js_http(id, 1, path.c_str(), json_body.data(), static_cast<int>(json_body.size()));
}

void web_host::load_texture(const std::string& path, int max_side, std::function<void(studio::texture)> done) {
    int id = next_id_++;
    tex_.emplace(id, std::move(done));
    aff_js_load_texture(id, path.c_str(), max_side > 0 ? max_side : 4096);
}

uint64_t web_host::upload_rgba(uint64_t tex, const uint8_t* rgba, int w, int h) {
    GLint prev = 0;
    glGetIntegerv(GL_TEXTURE_BINDING_2D, &prev);
    GLuint name = static_cast<GLuint>(tex);
    bool fresh = name == 0;
    if (fresh) glGenTextures(1, &name);
    glBindTexture(GL_TEXTURE_2D, name);
    if (fresh) {
        // Overlays are masks: nearest when zoomed in shows the real pixels; linear when shrunk.
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    }
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA, w, h, 0, GL_RGBA, GL_UNSIGNED_BYTE, rgba);
    glBindTexture(GL_TEXTURE_2D, static_cast<GLuint>(prev));
    return name;
}

void web_host::free_texture(uint64_t tex) {
    if (tex == 0) return;
    GLuint name = static_cast<GLuint>(tex);
    glDeleteTextures(1, &name);
}

std::string web_host::sam_unavailable_reason() const {
    int v = aff_js_sam_reason_version();
    if (v != reason_version_) {
        char buf[1024];
        int n = aff_js_sam_reason(buf, sizeof buf);
        reason_.assign(buf, static_cast<size_t>(n < 0 ? 0 : n));
        reason_version_ = v;
    }
    return reason_;
}

void web_host::sam_decode(const studio::sam_decode_request& req,
                          std::function<void(studio::sam_decode_result)> done) {
    int id = next_id_++;
    size_t n = req.point_labels.size();
    if (req.point_coords.size() != n * 2 || n == 0 ||
        (!req.mask_input.empty() && req.mask_input.size() != 256u * 256u)) {
        studio::sam_decode_result r;
        r.error = "SAM request is malformed: " + std::to_string(req.point_coords.size()) + " coordinates for " +
                  std::to_string(n) + " labels, mask_input of " + std::to_string(req.mask_input.size()) +
                  " values (expected 2 per label, at least one label, and 0 or 65536)";
        ready_.push_back([done = std::move(done), r = std::move(r)]() mutable { done(std::move(r)); });
        return;
    }
    sam_.emplace(id, std::move(done));
    aff_js_sam_decode(id, req.embedding_path.c_str(), req.point_coords.data(), req.point_labels.data(),
                      static_cast<int>(n), req.mask_input.empty() ? nullptr : req.mask_input.data(), req.width,
                      req.height);
}

struct web_host::grabcut_job {
#ifdef AFF_HAVE_OPENCV_WASM
    grabcut_plan plan;
#endif
    std::function<void(studio::grabcut_result)> done;
};

std::string web_host::grabcut_unavailable_reason() const {
#ifdef AFF_HAVE_OPENCV_WASM
    return {};
#else
    return "this studio build has no OpenCV for wasm: run tools/build_opencv_wasm.sh, then reconfigure and "
           "rebuild the wasm build";
#endif
}

void web_host::grabcut(const studio::grabcut_request& req, std::function<void(studio::grabcut_result)> done) {
    auto job = std::make_shared<grabcut_job>();
    job->done = std::move(done);
#ifdef AFF_HAVE_OPENCV_WASM
    job->plan = grabcut_plan_make(req);
    if (!job->plan.error.empty() || job->plan.box_is_mask) {
        studio::grabcut_result r = job->plan.box_is_mask ? grabcut_box_result(job->plan) : studio::grabcut_result();
        r.error = job->plan.error;
        ready_.push_back([job, r = std::move(r)]() mutable { job->done(std::move(r)); });
        return;
    }
    int id = next_id_++;
    grabcut_.emplace(id, job);
    const grabcut_plan& p = job->plan;
    aff_js_grabcut_crop(id, req.image_path.c_str(), p.cx, p.cy, p.cw, p.ch, p.sw, p.sh);
#else
    (void)req;
    studio::grabcut_result r;
    r.error = grabcut_unavailable_reason();
    ready_.push_back([job, r = std::move(r)]() mutable { job->done(std::move(r)); });
#endif
}

void web_host::finish_grabcut(int req, const uint8_t* rgb, int sw, int sh, double crop_ms, std::string error) {
    auto it = grabcut_.find(req);
    if (it == grabcut_.end()) return;
    auto job = std::move(it->second);
    grabcut_.erase(it);
    studio::grabcut_result r;
#ifdef AFF_HAVE_OPENCV_WASM
    if (error.empty() && (!rgb || sw != job->plan.sw || sh != job->plan.sh))
        error = "the browser cropped " + std::to_string(sw) + "x" + std::to_string(sh) + " pixels, not the " +
                std::to_string(job->plan.sw) + "x" + std::to_string(job->plan.sh) + " asked for";
    if (error.empty()) {
        const double t0 = emscripten_get_now();
        r = grabcut_run(job->plan, rgb);
        r.millis = crop_ms + (emscripten_get_now() - t0);
    } else {
        r.error = std::move(error);
    }
#else
    (void)rgb, (void)sw, (void)sh, (void)crop_ms;
    r.error = error.empty() ? grabcut_unavailable_reason() : std::move(error);
#endif
    ready_.push_back([job, r = std::move(r)]() mutable { job->done(std::move(r)); });
}

void web_host::poll() {
    // Callbacks may start new requests (which may finish synchronously into ready_): run only what was
    // queued before this poll, the rest next frame.
    size_t n = ready_.size();
    for (size_t i = 0; i < n && !ready_.empty(); ++i) {
        auto fn = std::move(ready_.front());
        ready_.pop_front();
        fn();
    }
}

double web_host::now_ms() const { return emscripten_get_now(); }

void web_host::publish(const std::string& key, const std::string& json) {
    aff_js_publish(key.c_str(), json.c_str());
}

void web_host::finish_http(int req, studio::http_response r) {
    auto it = http_.find(req);
    if (it == http_.end()) return;
    auto fn = std::move(it->second);
    http_.erase(it);
    ready_.push_back([fn = std::move(fn), r = std::move(r)]() mutable { fn(std::move(r)); });
}

void web_host::finish_texture(int req, studio::texture t) {
    auto it = tex_.find(req);
    if (it == tex_.end()) {
        free_texture(t.id);  // nobody waits for it
        return;
    }
    auto fn = std::move(it->second);
    tex_.erase(it);
    ready_.push_back([fn = std::move(fn), t = std::move(t)]() mutable { fn(std::move(t)); });
}

void web_host::finish_sam(int req, studio::sam_decode_result r) {
    auto it = sam_.find(req);
    if (it == sam_.end()) return;
    auto fn = std::move(it->second);
    sam_.erase(it);
    ready_.push_back([fn = std::move(fn), r = std::move(r)]() mutable { fn(std::move(r)); });
}

}  // namespace aff::web

// ---- called from library_web_host.js (buffers are malloc'ed there and freed here) ----------------------
extern "C" {

EMSCRIPTEN_KEEPALIVE void aff_web_http_done(int req, int status, char* body, int body_len, char* error) {
    aff::studio::http_response r;
    r.status = status;
    r.body = aff::web::take_string(body, body_len);
    r.error = aff::web::take_string(error);
    if (auto* h = aff::web::web_host::current()) h->finish_http(req, std::move(r));
}

EMSCRIPTEN_KEEPALIVE void aff_web_texture_done(int req, unsigned id, int w, int h, int iw, int ih, char* error) {
    aff::studio::texture t;
    t.id = id;
    t.width = w;
    t.height = h;
    t.image_width = iw;
    t.image_height = ih;
    t.error = aff::web::take_string(error);
    if (auto* host = aff::web::web_host::current()) host->finish_texture(req, std::move(t));
}

EMSCRIPTEN_KEEPALIVE void aff_web_sam_done(int req, float* low_res, int candidates, float* scores, double millis,
                                           char* error) {
    aff::studio::sam_decode_result r;
    r.candidates = candidates;
    r.millis = millis;
    if (low_res && candidates > 0) r.low_res.assign(low_res, low_res + size_t(candidates) * 256 * 256);
    if (scores && candidates > 0) r.scores.assign(scores, scores + candidates);
    std::free(low_res);
    std::free(scores);
    r.error = aff::web::take_string(error);
    if (!r.error.empty()) {
        r.low_res.clear();
        r.scores.clear();
        r.candidates = 0;
    }
    if (auto* h = aff::web::web_host::current()) h->finish_sam(req, std::move(r));
}

EMSCRIPTEN_KEEPALIVE void aff_web_grabcut_pixels(int req, uint8_t* rgb, int sw, int sh, double crop_ms, char* error) {
    std::string e = aff::web::take_string(error);
    if (auto* h = aff::web::web_host::current()) h->finish_grabcut(req, rgb, sw, sh, crop_ms, std::move(e));
    std::free(rgb);
}

}  // extern "C"
