// native_host.cpp - see native_host.h.
#include "review/native_host.h"

#include <GL/gl.h>
#include <httplib.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <list>
#include <nlohmann/json.hpp>
#include <unordered_map>

#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#endif
#include <stb/stb_image.h>  // compiled once in the engine (engine/src/stb_impl.cpp)
#define STB_IMAGE_RESIZE_IMPLEMENTATION
#define STB_IMAGE_RESIZE_STATIC
#include <stb/stb_image_resize.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

#ifdef AFF_HAVE_ORT
#include <onnxruntime_cxx_api.h>
#endif

#include "aff/sam_contract.h"
#include "backends/grabcut.h"
#include "backends/segmenters.h"

namespace aff::native {

namespace {
using json = nlohmann::json;
constexpr int low_side = sam_low_res;  // SAM's low-res logits are 256 x 256 (aff/sam.h)
constexpr size_t embeddings_kept = 3;  // images whose embeddings stay in memory (16 MiB each for SAM 2)
}  // namespace

// ---- the worker pool ------------------------------------------------------------------------------------

class native_host::pool {
public:
    explicit pool(int n) {
        for (int i = 0; i < std::max(1, n); ++i) threads_.emplace_back([this] { loop(); });
    }
    ~pool() {
        {
            std::lock_guard<std::mutex> g(mu_);
            stop_ = true;
        }
        cv_.notify_all();
        for (auto& t : threads_) t.join();
    }
    void push(std::function<void()> fn) {
        {
            std::lock_guard<std::mutex> g(mu_);
            q_.push_back(std::move(fn));
        }
        cv_.notify_one();
    }

private:
    void loop() {
        for (;;) {
            std::function<void()> fn;
            {
                std::unique_lock<std::mutex> l(mu_);
                cv_.wait(l, [this] { return stop_ || !q_.empty(); });
                if (stop_) return;  // unstarted work is dropped: its callbacks would outlive the UI
                fn = std::move(q_.front());
                q_.pop_front();
            }
            fn();
        }
    }
    std::mutex mu_;
    std::condition_variable cv_;
    std::deque<std::function<void()>> q_;
    bool stop_ = false;
    std::vector<std::thread> threads_;
};

// ---- HTTP -----------------------------------------------------------------------------------------------

namespace {

struct fetched {
    studio::http_response r;
    std::string embedding_header;  // X-Affordance-Embedding, when present
};

fetched http_do(const native_host_options& o, const std::string& method, const std::string& path,
                const std::string* body) {
    // One keep-alive client per worker thread (a client is not safe to share between threads).
    thread_local std::unique_ptr<httplib::Client> cli;
    thread_local std::string cli_base;
    if (!cli || cli_base != o.base_url) {
        cli = std::make_unique<httplib::Client>(o.base_url);
        cli->set_keep_alive(true);
        cli->set_connection_timeout(5);
        cli->set_read_timeout(600);  // an embedding on a big encoder can take a while on a CPU
        cli->set_write_timeout(60);
        cli_base = o.base_url;
    }
    httplib::Headers h;
    if (!o.token.empty()) h.emplace("X-Affordance-Token", o.token);
    httplib::Result res = method == "POST" ? cli->Post(path.c_str(), h, *body, "application/json") : cli->Get(path.c_str(), h);
    fetched f;
    if (!res) {
        f.r.error = method + " " + path + ": " + httplib::to_string(res.error());
        return f;
    }
    f.r.status = res->status;
    f.r.body = std::move(res->body);
    if (res->has_header("X-Affordance-Embedding")) f.embedding_header = res->get_header_value("X-Affordance-Embedding");
    return f;
}

std::string error_text(const studio::http_response& r, const std::string& path) {
    if (!r.error.empty()) return r.error;
    json j = json::parse(r.body, nullptr, false);
    if (j.is_object() && j.contains("error") && j["error"].is_object() && j["error"].contains("message"))
        return "GET " + path + ": HTTP " + std::to_string(r.status) + ": " + j["error"]["message"].get<std::string>();
    return "GET " + path + ": HTTP " + std::to_string(r.status);
}

}  // namespace

// ---- SAM's decoder --------------------------------------------------------------------------------------

struct embedding_tensor {
    std::string name;
    std::vector<int64_t> shape;
    std::vector<float> data;
};

#ifdef AFF_HAVE_ORT
struct native_host::decoder {
    Ort::Env env{ORT_LOGGING_LEVEL_ERROR, "affordance-studio"};
    std::unique_ptr<Ort::Session> session;
    const sam_io_contract* contract;  // aff/sam_contract.h: which input and output is which
    std::vector<std::string> inputs, outputs;
    ONNXTensorElementDataType orig_size_type = ONNX_TENSOR_ELEMENT_DATA_TYPE_FLOAT;
    // path -> tensors, most recently used first (touched only on the decoder's thread)
    std::list<std::pair<std::string, std::shared_ptr<std::vector<embedding_tensor>>>> embeddings;

    // The graph's role for an input or output name (embedding for names the contract lacks: they are
    // looked up in the embedding, as the encoder's outputs are).
    sam_role input_role(const std::string& name) const {
        const sam_port* p = sam_port_named(contract->inputs, name);
        return p ? p->role : sam_role::embedding;
    }
    const sam_port* output_port(const std::string& name) const { return sam_port_named(contract->outputs, name); }

    decoder(const std::string& file, sam_contract c) : contract(&sam_decoder_contract(c)) {
        Ort::SessionOptions so;
        so.SetIntraOpNumThreads(2);
        session = std::make_unique<Ort::Session>(env, file.c_str(), so);
        Ort::AllocatorWithDefaultOptions alloc;
        for (size_t i = 0; i < session->GetInputCount(); ++i) {
            inputs.emplace_back(session->GetInputNameAllocated(i, alloc).get());
            if (input_role(inputs.back()) == sam_role::image_size)
                orig_size_type = session->GetInputTypeInfo(i).GetTensorTypeAndShapeInfo().GetElementType();
        }
        for (size_t i = 0; i < session->GetOutputCount(); ++i)
            outputs.emplace_back(session->GetOutputNameAllocated(i, alloc).get());
    }
};
#else
struct native_host::decoder {};
#endif

// ---- native_host ----------------------------------------------------------------------------------------

native_host::native_host(native_host_options o) : o_(std::move(o)) {
    io_ = std::make_unique<pool>(o_.workers);
    sam_ = std::make_unique<pool>(1);  // one session, one decode at a time
    if (o_.sam_spec.empty()) {
        sam_reason_ = "no SAM model: start affordance review with --sam sam2:ENCODER.onnx,DECODER.onnx";
        return;
    }
    result<segmenter_spec> spec = segmenter_spec_parse(o_.sam_spec);
    if (!spec || spec->kind == segmenter_kind::grabcut) {
        sam_reason_ = "--sam " + o_.sam_spec + " is not a SAM model pair";
        return;
    }
#ifdef AFF_HAVE_ORT
    try {
        dec_ = std::make_unique<decoder>(spec->decoder, spec->kind == segmenter_kind::sam1 ? sam_contract::sam1
                                                                                          : sam_contract::sam2);
    } catch (const std::exception& e) {
        sam_reason_ = "the SAM decoder " + spec->decoder + " could not be loaded in ONNX Runtime: " + e.what();
    }
#else
    sam_reason_ = "this build has no ONNX Runtime: run tools/setup.sh and rebuild to fix masks with SAM";
#endif
}

native_host::~native_host() {
    sam_.reset();  // joins: no worker touches this object afterwards
    io_.reset();
}

void native_host::finish(std::function<void()> fn) {
    std::lock_guard<std::mutex> g(mu_);
    ready_.push_back(std::move(fn));
}

void native_host::poll() {
    std::deque<std::function<void()>> now;
    {
        std::lock_guard<std::mutex> g(mu_);
        now.swap(ready_);
    }
    for (auto& fn : now) {
        fn();
        std::lock_guard<std::mutex> g(mu_);
        --pending_;
    }
}

int native_host::pending() const {
    std::lock_guard<std::mutex> g(mu_);
    return pending_;
}

double native_host::now_ms() const {
    using namespace std::chrono;
    return duration<double, std::milli>(steady_clock::now().time_since_epoch()).count();
}

void native_host::publish(const std::string& key, const std::string& json_text) {
    std::lock_guard<std::mutex> g(mu_);
    for (auto& kv : published_)
        if (kv.first == key) {
            kv.second = json_text;
            return;
        }
    published_.emplace_back(key, json_text);
}

std::string native_host::published(const std::string& key) const {
    std::lock_guard<std::mutex> g(mu_);
    for (const auto& kv : published_)
        if (kv.first == key) return kv.second;
    return {};
}

void native_host::http_get(const std::string& path, std::function<void(studio::http_response)> done) {
    {
        std::lock_guard<std::mutex> g(mu_);
        ++pending_;
    }
    io_->push([this, path, done = std::move(done)]() mutable {
        fetched f = http_do(o_, "GET", path, nullptr);
        finish([done = std::move(done), r = std::move(f.r)]() mutable { done(std::move(r)); });
    });
}

void native_host::http_post(const std::string& path, const std::string& json_body,
                            std::function<void(studio::http_response)> done) {
    {
        std::lock_guard<std::mutex> g(mu_);
        ++pending_;
    }
    io_->push([this, path, json_body, done = std::move(done)]() mutable {
        fetched f = http_do(o_, "POST", path, &json_body);
        finish([done = std::move(done), r = std::move(f.r)]() mutable { done(std::move(r)); });
    });
}

void native_host::load_texture(const std::string& path, int max_side, std::function<void(studio::texture)> done) {
    {
        std::lock_guard<std::mutex> g(mu_);
        ++pending_;
    }
    io_->push([this, path, max_side, done = std::move(done)]() mutable {
        struct decoded {
            std::vector<uint8_t> rgba;
            int w = 0, h = 0, iw = 0, ih = 0;
            std::string error;
        };
        auto d = std::make_shared<decoded>();
        fetched f = http_do(o_, "GET", path, nullptr);
        if (!f.r.ok()) {
            d->error = error_text(f.r, path);
        } else {
            int w = 0, h = 0, n = 0;
            const auto* bytes = reinterpret_cast<const stbi_uc*>(f.r.body.data());
            stbi_uc* px = stbi_load_from_memory(bytes, int(f.r.body.size()), &w, &h, &n, 4);
            if (!px) {
                d->error = "cannot decode the image " + path + ": " + (stbi_failure_reason() ? stbi_failure_reason() : "?");
            } else {
                d->iw = w;
                d->ih = h;
                const int side = std::max(w, h);
                if (max_side > 0 && side > max_side) {  // downscale before it becomes a texture
                    const double s = double(max_side) / side;
                    d->w = std::max(1, int(w * s + 0.5));
                    d->h = std::max(1, int(h * s + 0.5));
                    d->rgba.resize(size_t(d->w) * d->h * 4);
                    stbir_resize_uint8(px, w, h, 0, d->rgba.data(), d->w, d->h, 0, 4);
                } else {
                    d->w = w;
                    d->h = h;
                    d->rgba.assign(px, px + size_t(w) * h * 4);
                }
                stbi_image_free(px);
            }
        }
        finish([this, d, done = std::move(done)]() mutable {
            studio::texture t;
            t.image_width = d->iw;
            t.image_height = d->ih;
            if (!d->error.empty()) {
                t.error = d->error;
            } else {
                t.id = upload_rgba(0, d->rgba.data(), d->w, d->h);
                t.width = d->w;
                t.height = d->h;
                if (!t.id) t.error = "OpenGL could not create a texture";
            }
            done(std::move(t));
        });
    });
}

uint64_t native_host::upload_rgba(uint64_t tex, const uint8_t* rgba, int w, int h) {
    GLuint id = GLuint(tex);
    if (!id) {
        glGenTextures(1, &id);
        if (!id) return 0;
    }
    glBindTexture(GL_TEXTURE_2D, id);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);  // mask pixels stay crisp when zoomed
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, w, h, 0, GL_RGBA, GL_UNSIGNED_BYTE, rgba);
    return id;
}

void native_host::free_texture(uint64_t tex) {
    GLuint id = GLuint(tex);
    if (id) glDeleteTextures(1, &id);
}

std::string native_host::sam_unavailable_reason() const { return dec_ ? std::string() : sam_reason_; }

void native_host::sam_decode(const studio::sam_decode_request& req, std::function<void(studio::sam_decode_result)> done) {
    {
        std::lock_guard<std::mutex> g(mu_);
        ++pending_;
    }
    sam_->push([this, req, done = std::move(done)]() mutable {
        studio::sam_decode_result out;
#ifdef AFF_HAVE_ORT
        try {
            if (!dec_) throw std::runtime_error(sam_reason_);
            decoder& d = *dec_;
            // The embedding, from the server once per image.
            std::shared_ptr<std::vector<embedding_tensor>> emb;
            for (auto it = d.embeddings.begin(); it != d.embeddings.end(); ++it)
                if (it->first == req.embedding_path) {
                    emb = it->second;
                    d.embeddings.splice(d.embeddings.begin(), d.embeddings, it);
                    break;
                }
            if (!emb) {
                fetched f = http_do(o_, "GET", req.embedding_path, nullptr);
                if (!f.r.ok()) throw std::runtime_error(error_text(f.r, req.embedding_path));
                json meta = json::parse(f.embedding_header, nullptr, false);
                if (!meta.is_object() || !meta.contains("tensors"))
                    throw std::runtime_error(req.embedding_path + " has no X-Affordance-Embedding header");
                emb = std::make_shared<std::vector<embedding_tensor>>();
                for (const json& t : meta["tensors"]) {
                    embedding_tensor e;
                    e.name = t.at("name").get<std::string>();
                    e.shape = t.at("shape").get<std::vector<int64_t>>();
                    const size_t off = t.at("offset").get<size_t>(), bytes = t.at("bytes").get<size_t>();
                    if (off + bytes > f.r.body.size() || bytes % 4)
                        throw std::runtime_error(req.embedding_path + ": tensor " + e.name + " lies outside the body");
                    e.data.resize(bytes / 4);
                    std::memcpy(e.data.data(), f.r.body.data() + off, bytes);
                    emb->push_back(std::move(e));
                }
                d.embeddings.emplace_front(req.embedding_path, emb);
                while (d.embeddings.size() > embeddings_kept) d.embeddings.pop_back();
            }
            // Feeds by role (aff/sam_contract.h), as the web host does.
            Ort::MemoryInfo mi = Ort::MemoryInfo::CreateCpu(OrtArenaAllocator, OrtMemTypeDefault);
            const int64_t n = int64_t(req.point_labels.size());
            std::vector<float> coords = req.point_coords, labels = req.point_labels;
            std::vector<float> mask_in = req.mask_input.empty() ? std::vector<float>(low_side * low_side, 0.f) : req.mask_input;
            if (int64_t(coords.size()) != 2 * n || mask_in.size() != size_t(low_side * low_side))
                throw std::runtime_error("a decode request needs 2 coordinates a point and a 256 x 256 mask input");
            float has_mask = req.mask_input.empty() ? 0.f : 1.f;
            float orig_f[2] = {float(req.height), float(req.width)};
            int64_t orig_i64[2] = {req.height, req.width};
            int32_t orig_i32[2] = {req.height, req.width};
            std::vector<Ort::Value> values;
            std::vector<const char*> names;
            const std::vector<int64_t> pc_shape = {1, n, 2}, pl_shape = {1, n}, mi_shape = {1, 1, low_side, low_side},
                                       one = {1}, two = {2};
            for (const std::string& name : d.inputs) {
                names.push_back(name.c_str());
                const sam_role role = d.input_role(name);
                if (role == sam_role::points)
                    values.push_back(Ort::Value::CreateTensor<float>(mi, coords.data(), coords.size(), pc_shape.data(), 3));
                else if (role == sam_role::labels)
                    values.push_back(Ort::Value::CreateTensor<float>(mi, labels.data(), labels.size(), pl_shape.data(), 2));
                else if (role == sam_role::prev_mask)
                    values.push_back(Ort::Value::CreateTensor<float>(mi, mask_in.data(), mask_in.size(), mi_shape.data(), 4));
                else if (role == sam_role::has_prev_mask)
                    values.push_back(Ort::Value::CreateTensor<float>(mi, &has_mask, 1, one.data(), 1));
                else if (role == sam_role::image_size) {
                    if (d.orig_size_type == ONNX_TENSOR_ELEMENT_DATA_TYPE_INT64)
                        values.push_back(Ort::Value::CreateTensor<int64_t>(mi, orig_i64, 2, two.data(), 1));
                    else if (d.orig_size_type == ONNX_TENSOR_ELEMENT_DATA_TYPE_INT32)
                        values.push_back(Ort::Value::CreateTensor<int32_t>(mi, orig_i32, 2, two.data(), 1));
                    else
                        values.push_back(Ort::Value::CreateTensor<float>(mi, orig_f, 2, two.data(), 1));
                } else {
                    auto it = std::find_if(emb->begin(), emb->end(), [&](const embedding_tensor& t) { return t.name == name; });
                    if (it == emb->end())
                        throw std::runtime_error("the decoder wants an input `" + name + "` that the embedding of " +
                                                 req.embedding_path + " does not have: are the encoder and decoder from the same export?");
                    values.push_back(Ort::Value::CreateTensor<float>(mi, it->data.data(), it->data.size(), it->shape.data(),
                                                                     it->shape.size()));
                }
            }
            std::vector<const char*> outs;
            for (const std::string& s : d.outputs) outs.push_back(s.c_str());
            const auto t0 = std::chrono::steady_clock::now();
            std::vector<Ort::Value> res = d.session->Run(Ort::RunOptions{nullptr}, names.data(), values.data(),
                                                         values.size(), outs.data(), outs.size());
            out.millis = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
            const Ort::Value* low = nullptr;
            const Ort::Value* scores = nullptr;
            const sam_port* low_port = sam_port_find(d.contract->outputs, sam_role::low_res);
            const sam_port* score_port = sam_port_find(d.contract->outputs, sam_role::scores);
            for (size_t i = 0; i < d.outputs.size(); ++i) {
                std::vector<int64_t> sh = res[i].GetTensorTypeAndShapeInfo().GetShape();
                const sam_port* port = d.output_port(d.outputs[i]);
                if (!port) continue;
                if (port->role == sam_role::low_res && sh.size() == 4 && sh[2] == low_side && sh[3] == low_side)
                    low = &res[i];
                else if (port->role == sam_role::scores)
                    scores = &res[i];
            }
            if (!low)
                throw std::runtime_error(std::string("the ") + d.contract->what + " has no low-res output (`" +
                                         low_port->name + "` " + low_port->dims + ")");
            if (!scores)
                throw std::runtime_error(std::string("the ") + d.contract->what + " has no `" + score_port->name +
                                         "` output");
            std::vector<int64_t> sh = low->GetTensorTypeAndShapeInfo().GetShape();
            const size_t c = size_t(sh[1]);
            const size_t sc = scores->GetTensorTypeAndShapeInfo().GetElementCount();
            if (low->GetTensorTypeAndShapeInfo().GetElementCount() != c * low_side * low_side || sc < c)
                throw std::runtime_error("the decoder answered logits and scores of unexpected shapes");
            const float* lp = low->GetTensorData<float>();
            const float* sp = scores->GetTensorData<float>();
            out.low_res.assign(lp, lp + c * low_side * low_side);
            out.scores.assign(sp, sp + c);
            out.candidates = int(c);
        } catch (const std::exception& e) {
            out = studio::sam_decode_result();
            out.error = std::string("SAM decode failed: ") + e.what();
        }
#else
        out.error = sam_reason_;
#endif
        finish([done = std::move(done), out = std::move(out)]() mutable { done(std::move(out)); });
    });
}

// ---- GrabCut ----------------------------------------------------------------------------------------------

struct native_host::grabcut_image {
    std::string path;
    std::unique_ptr<grabcut_segmenter> seg;  // holds the decoded RGB image
    int width = 0, height = 0;
};

void native_host::grabcut(const studio::grabcut_request& req, std::function<void(studio::grabcut_result)> done) {
    {
        std::lock_guard<std::mutex> g(mu_);
        ++pending_;
    }
    sam_->push([this, req, done = std::move(done)]() mutable {
        studio::grabcut_result out;
        const auto t0 = std::chrono::steady_clock::now();
        std::string err;
        if (!gc_image_ || gc_image_->path != req.image_path) {
            gc_image_.reset();
            fetched f = http_do(o_, "GET", req.image_path, nullptr);
            if (!f.r.ok()) {
                err = error_text(f.r, req.image_path);
            } else {
                int w = 0, h = 0, n = 0;
                const auto* bytes = reinterpret_cast<const stbi_uc*>(f.r.body.data());
                stbi_uc* px = stbi_load_from_memory(bytes, int(f.r.body.size()), &w, &h, &n, 3);
                if (!px) {
                    err = "cannot decode the image " + req.image_path + ": " +
                          (stbi_failure_reason() ? stbi_failure_reason() : "?");
                } else {
                    auto im = std::make_shared<grabcut_image>();
                    im->path = req.image_path;
                    im->seg = grabcut_create();
                    im->width = w;
                    im->height = h;
                    status st = im->seg->set_image(px, w, h, req.image_path);
                    stbi_image_free(px);
                    if (!st) err = st.error().message;
                    else gc_image_ = std::move(im);
                }
            }
        }
        if (err.empty() && (gc_image_->width != req.width || gc_image_->height != req.height))
            err = req.image_path + " is " + std::to_string(gc_image_->width) + "x" + std::to_string(gc_image_->height) +
                  ", not the sample's " + std::to_string(req.width) + "x" + std::to_string(req.height);
        if (err.empty()) {
            seg_request sr;
            if (req.has_box) sr.box = aff::box{req.box[0], req.box[1], req.box[2], req.box[3]};
            for (size_t k = 0; k < req.labels.size() && 2 * k + 1 < req.points.size(); ++k) {
                sr.points.push_back({req.points[2 * k], req.points[2 * k + 1]});
                sr.labels.push_back(req.labels[k]);
            }
            result<seg_result> r = gc_image_->seg->segment(sr);
            if (!r) {
                err = r.error().message;
            } else {
                // The answer as the bounding region of its foreground (an empty 0 x 0 region when none).
                const mask& m = r->m;
                int x1 = m.width(), y1 = m.height(), x2 = -1, y2 = -1;
                for (int y = 0; y < m.height(); ++y) {
                    const uint8_t* row = m.data() + size_t(y) * size_t(m.width());
                    for (int x = 0; x < m.width(); ++x)
                        if (row[x]) {
                            x1 = std::min(x1, x);
                            x2 = std::max(x2, x);
                            y1 = std::min(y1, y);
                            y2 = std::max(y2, y);
                        }
                }
                if (x2 >= 0) {
                    out.x0 = x1;
                    out.y0 = y1;
                    out.w = x2 - x1 + 1;
                    out.h = y2 - y1 + 1;
                    out.mask.resize(size_t(out.w) * size_t(out.h));
                    for (int y = 0; y < out.h; ++y)
                        std::memcpy(out.mask.data() + size_t(y) * size_t(out.w),
                                    m.data() + size_t(y1 + y) * size_t(m.width()) + size_t(x1), size_t(out.w));
                }
                out.note = gc_image_->seg->last_note();
            }
        }
        out.error = err;
        out.millis = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        finish([done = std::move(done), out = std::move(out)]() mutable { done(std::move(out)); });
    });
}

}  // namespace aff::native
