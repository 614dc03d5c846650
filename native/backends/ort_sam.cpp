// ort_sam.cpp - SAM / SAM 2 through ONNX Runtime's C++ API (ort_sam.h).
//
// The contracts (input/output names and shapes, which output holds what) are the engine's table,
// aff/sam_contract.h (ref: docs/reference/sam-onnx.md); the prompt encoding, the encoder's input tensor and the mask post-processing are the
// engine's pure functions (aff/sam.h), used as they are.
//
// Choices:
//  - One Ort::Env per process (a function-local static), logging at ERROR level.
//  - Models are checked at load time against the contract: every input the contract names must exist
//    with a compatible rank and dims (a dynamic dim in the model fits anything), be float32, and the
//    model may have no input the contract lacks (we could not feed it). Outputs we read must exist;
//    the SAM decoder's full-resolution `masks` is optional.
//  - Encoder outputs must have exactly the contract's shapes at run time; decoder outputs are checked
//    at run time too ([1,C], [1,C,256,256], [1,C,H,W]) before they are read.
//  - SAM (v1): the mask comes from the decoder's `masks` (logits at H x W, segment-anything's
//    postprocess inside the graph) when the model has it, else from low_res_masks through
//    aff::sam_low_res_to_mask. SAM 2: always from the low-res `masks` through aff::sam_low_res_to_mask.
//  - CUDA: the provider is appended only when Ort::GetAvailableProviders() lists it (the npm builds
//    used here are CPU-only); otherwise a note says the CPU is used.
#include "backends/ort_sam.h"

#include <onnxruntime_cxx_api.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <exception>

#include "aff/sam_contract.h"
#include "io/files.h"

namespace aff::native {

bool ort_available() {
    return true;
}

namespace {

Ort::Env& ort_env() {
    static Ort::Env env(ORT_LOGGING_LEVEL_ERROR, "affordance");
    return env;
}

std::string base_name(const std::string& path) {
    const size_t slash = path.find_last_of('/');
    return slash == std::string::npos ? path : path.substr(slash + 1);
}

std::string one_line(std::string s) {
    for (char& c : s)
        if (c == '\n' || c == '\r') c = ' ';
    while (!s.empty() && s.back() == ' ') s.pop_back();
    return s;
}

error model_error(errc code, const std::string& file, std::string message) {
    error e = make_error(code, std::move(message));
    e.file = file;
    return e;
}

// ---- model inspection -----------------------------------------------------------------------------

struct io_info {
    std::string name;
    std::vector<int64_t> shape;    // -1: dynamic
    std::vector<std::string> sym;  // symbolic names of dynamic dims ("" when none)
    ONNXTensorElementDataType type = ONNX_TENSOR_ELEMENT_DATA_TYPE_UNDEFINED;
    bool is_tensor = false;
};

std::string dims_string(const io_info& io) {
    std::string s = "[";
    for (size_t i = 0; i < io.shape.size(); ++i) {
        if (i) s += ",";
        if (io.shape[i] >= 0)
            s += std::to_string(io.shape[i]);
        else
            s += i < io.sym.size() && !io.sym[i].empty() ? io.sym[i] : std::string("?");
    }
    return s + "]";
}

io_info read_io(const Ort::TypeInfo& ti, std::string name) {
    io_info io;
    io.name = std::move(name);
    if (ti.GetONNXType() != ONNX_TYPE_TENSOR) return io;
    io.is_tensor = true;
    auto t = ti.GetTensorTypeAndShapeInfo();
    io.type = t.GetElementType();
    io.shape = t.GetShape();
    std::vector<const char*> sym = t.GetSymbolicDimensions();
    for (const char* s : sym) io.sym.push_back(s ? s : "");
    return io;
}

struct ort_model {
    std::string path;
    std::unique_ptr<Ort::Session> session;
    std::vector<io_info> inputs, outputs;

    const io_info* input(const std::string& n) const {
        for (const io_info& i : inputs)
            if (i.name == n) return &i;
        return nullptr;
    }
    const io_info* output(const std::string& n) const {
        for (const io_info& o : outputs)
            if (o.name == n) return &o;
        return nullptr;
    }
};

std::string list_ios(const std::vector<io_info>& ios) {
    std::string s;
    for (const io_info& io : ios) {
        if (!s.empty()) s += ", ";
        s += io.name + " " + dims_string(io);
    }
    return s.empty() ? std::string("(none)") : s;
}

// The contracts themselves (names, shapes, roles) are the engine's table, aff/sam_contract.h.
using port = sam_port;
using contract_spec = sam_io_contract;

contract_spec encoder_spec(sam_contract c) { return sam_encoder_contract(c); }
const contract_spec& decoder_spec(sam_contract c) { return sam_decoder_contract(c); }

bool dims_fit(const std::vector<int64_t>& have, const std::vector<int64_t>& want) {
    if (have.size() != want.size()) return false;
    for (size_t i = 0; i < have.size(); ++i)
        if (have[i] >= 0 && want[i] >= 0 && have[i] != want[i]) return false;
    return true;
}

status check_ports(const ort_model& m, const contract_spec& spec, bool inputs) {
    const std::vector<io_info>& have = inputs ? m.inputs : m.outputs;
    const std::vector<port>& want = inputs ? spec.inputs : spec.outputs;
    const char* kind = inputs ? "input" : "output";
    std::string expected;
    for (const port& p : want) {
        if (!expected.empty()) expected += ", ";
        expected += std::string(p.name) + " " + p.dims + (p.required ? "" : " (optional)");
    }
    for (const port& p : want) {
        const io_info* io = nullptr;
        for (const io_info& h : have)
            if (h.name == p.name) io = &h;
        if (!io) {
            if (!p.required) continue;
            return model_error(errc::unsupported, m.path,
                               std::string("this is not a ") + spec.what +
                                   " of the expected contract: it has no " + kind + " '" + p.name +
                                   "' (expected float32 " + p.dims + "); its " + kind + "s are " +
                                   list_ios(have) + "; the contract's are " + expected + ": " + spec.hint);
        }
        if (!io->is_tensor || io->type != ONNX_TENSOR_ELEMENT_DATA_TYPE_FLOAT)
            return model_error(errc::unsupported, m.path,
                               std::string(spec.what) + " " + kind + " '" + p.name +
                                   "' is not a float32 tensor (the contract expects float32 " + p.dims +
                                   "): " + spec.hint);
        if (!dims_fit(io->shape, p.shape))
            return model_error(errc::unsupported, m.path,
                               std::string(spec.what) + " " + kind + " '" + p.name + "' has shape " +
                                   dims_string(*io) + "; the contract expects " + p.dims + ": " + spec.hint);
    }
    if (inputs) {
        for (const io_info& h : have) {
            bool known = false;
            for (const port& p : want) known = known || h.name == p.name;
            if (!known)
                return model_error(errc::unsupported, m.path,
                                   std::string("the model has an input '") + h.name + "' " + dims_string(h) +
                                       " that the " + spec.what + " contract does not have (its inputs are " +
                                       expected + "): " + spec.hint);
        }
    }
    return ok();
}

result<ort_model> load_model(const std::string& path, const ort_sam_options& opt, const char* role,
                             std::string& notes) {
    if (!file_exists(path))
        return model_error(errc::io_error, path, std::string(role) + " model file not found: check the path");
    ort_model m;
    m.path = path;
    try {
        ort_env();  // first: ONNX Runtime's logging must exist before providers are appended
        Ort::SessionOptions so;
        if (opt.threads > 0) so.SetIntraOpNumThreads(opt.threads);
        so.SetInterOpNumThreads(1);
        so.SetGraphOptimizationLevel(GraphOptimizationLevel::ORT_ENABLE_ALL);
        if (opt.cuda) {
            std::vector<std::string> prov = Ort::GetAvailableProviders();
            if (std::find(prov.begin(), prov.end(), "CUDAExecutionProvider") != prov.end()) {
                try {
                    OrtCUDAProviderOptions cuda{};
                    so.AppendExecutionProvider_CUDA(cuda);
                } catch (const Ort::Exception& e) {
                    // Builds with shared providers list CUDA but fail here when
                    // libonnxruntime_providers_cuda.so (or CUDA itself) is missing.
                    if (notes.find("CUDA was asked for") == std::string::npos)
                        notes += "CUDA was asked for but could not be enabled (" + one_line(e.what()) +
                                 "); running on the CPU\n";
                }
            } else {
                std::string list;
                for (const std::string& p : prov) list += (list.empty() ? "" : ", ") + p;
                if (notes.find("CUDA was asked for") == std::string::npos)
                    notes += "CUDA was asked for but this ONNX Runtime has no CUDA provider (it has " + list +
                             "); running on the CPU. A CUDA build of libonnxruntime.so in the prefix of "
                             "cmake/onnxruntime.cmake enables it\n";
            }
        }
        m.session = std::make_unique<Ort::Session>(ort_env(), path.c_str(), so);
        Ort::AllocatorWithDefaultOptions alloc;
        for (size_t i = 0; i < m.session->GetInputCount(); ++i)
            m.inputs.push_back(
                read_io(m.session->GetInputTypeInfo(i), m.session->GetInputNameAllocated(i, alloc).get()));
        for (size_t i = 0; i < m.session->GetOutputCount(); ++i)
            m.outputs.push_back(
                read_io(m.session->GetOutputTypeInfo(i), m.session->GetOutputNameAllocated(i, alloc).get()));
    } catch (const std::exception& e) {
        return model_error(errc::unsupported, path,
                           std::string("ONNX Runtime cannot load this ") + role + " model: " + e.what());
    }
    return m;
}

Ort::MemoryInfo& cpu_memory() {
    static Ort::MemoryInfo mi = Ort::MemoryInfo::CreateCpu(OrtArenaAllocator, OrtMemTypeDefault);
    return mi;
}

Ort::Value float_tensor(const float* data, size_t count, const std::vector<int64_t>& shape) {
    // ONNX Runtime only reads inputs; the C API takes a non-const pointer.
    return Ort::Value::CreateTensor<float>(cpu_memory(), const_cast<float*>(data), count, shape.data(),
                                           shape.size());
}

std::vector<int64_t> value_shape(const Ort::Value& v) {
    return v.GetTensorTypeAndShapeInfo().GetShape();
}

error too_large(int w, int h, int64_t max_pixels) {
    return make_error(errc::invalid_argument,
                      "the image is " + std::to_string(w) + " x " + std::to_string(h) + " = " +
                          std::to_string(int64_t(w) * h) + " pixels, above the limit of " +
                          std::to_string(max_pixels) +
                          " (max_pixels / --max-pixels): downscale it or raise the limit",
                      "image");
}

status check_image(const uint8_t* rgb, int w, int h, int64_t max_pixels) {
    if (!rgb || w <= 0 || h <= 0)
        return make_error(
            errc::invalid_argument,
            "empty image (" + std::to_string(w) + " x " + std::to_string(h) + "): nothing to segment",
            "image");
    if (max_pixels > 0 && int64_t(w) * int64_t(h) > max_pixels) return too_large(w, h, max_pixels);
    return ok();
}

// ---- the encoder ----------------------------------------------------------------------------------

class ort_encoder final : public sam_encoder {
public:
    ort_encoder(sam_contract c, ort_model m, sam_encoder_input kind, std::string hash,
                const ort_sam_options& opt)
        : contract_(c),
          m_(std::move(m)),
          kind_(kind),
          hash_(std::move(hash)),
          opt_(opt),
          spec_(encoder_spec(c)) {}

    sam_contract contract() const override { return contract_; }
    const std::string& model_hash() const override { return hash_; }
    const std::string& path() const { return m_.path; }

    result<sam_embedding> encode(const uint8_t* rgb, int width, int height) override {
        status s = check_image(rgb, width, height, opt_.max_pixels);
        if (!s) return s.error();
        const sam_frame frame = sam_frame_make(contract_, {width, height});
        tensor t = sam_encoder_tensor(frame, rgb, kind_);
        sam_embedding e;
        e.contract = contract_;
        e.image = {width, height};
        e.model_hash = hash_;
        try {
            Ort::Value in = float_tensor(t.data.data(), t.data.size(), t.shape);
            const char* in_name = spec_.inputs[0].name;
            std::vector<const char*> out_names;
            for (const port& p : spec_.outputs) out_names.push_back(p.name);
            std::vector<Ort::Value> out = m_.session->Run(Ort::RunOptions{nullptr}, &in_name, &in, 1,
                                                          out_names.data(), out_names.size());
            t = {};  // free the input early (16 MiB for SAM 2)
            for (size_t i = 0; i < spec_.outputs.size(); ++i) {
                const port& p = spec_.outputs[i];
                const std::vector<int64_t> shape = value_shape(out[i]);
                if (shape != p.shape)
                    return model_error(errc::unsupported, m_.path,
                                       std::string(spec_.what) + " output '" + p.name + "' came out as " +
                                           shape_string(shape) + "; the contract expects " + p.dims + ": " +
                                           spec_.hint);
                sam_embedding_tensor et;
                et.name = p.name;
                et.shape = shape;
                const float* d = out[i].GetTensorData<float>();
                et.data.assign(d, d + shape_count(shape));
                e.tensors.push_back(std::move(et));
            }
        } catch (const std::exception& ex) {
            return model_error(errc::unsupported, m_.path,
                               std::string("running the encoder failed: ") + ex.what());
        }
        return e;
    }

    status check(const sam_embedding& e, extent image) const override {
        auto bad = [](std::string what) { return make_error(errc::size_mismatch, std::move(what)); };
        if (e.contract != contract_)
            return bad(std::string("it was computed for the ") + sam_contract_name(e.contract) +
                       " contract, not " + sam_contract_name(contract_));
        if (!e.model_hash.empty() && !hash_.empty() && e.model_hash != hash_)
            return bad("it was computed by another encoder model (" + e.model_hash + ")");
        if (e.image != image)
            return bad("it was computed for a " + std::to_string(e.image.width) + " x " +
                       std::to_string(e.image.height) + " image, not " + std::to_string(image.width) + " x " +
                       std::to_string(image.height));
        if (e.tensors.size() != spec_.outputs.size())
            return bad("it holds " + std::to_string(e.tensors.size()) + " tensors, the encoder gives " +
                       std::to_string(spec_.outputs.size()));
        for (size_t i = 0; i < spec_.outputs.size(); ++i)
            if (e.tensors[i].name != spec_.outputs[i].name || e.tensors[i].shape != spec_.outputs[i].shape)
                return bad("tensor " + std::to_string(i) + " is " + e.tensors[i].name + " " +
                           shape_string(e.tensors[i].shape) + ", the encoder gives " + spec_.outputs[i].name +
                           " " + spec_.outputs[i].dims);
        return ok();
    }

private:
    sam_contract contract_;
    ort_model m_;
    sam_encoder_input kind_;
    std::string hash_;
    ort_sam_options opt_;
    contract_spec spec_;
};

result<std::unique_ptr<ort_encoder>> make_encoder(const std::string& path,
                                                  std::optional<sam_contract> contract,
                                                  const ort_sam_options& opt, bool want_hash,
                                                  std::string& notes) {
    result<ort_model> m = load_model(path, opt, "encoder", notes);
    if (!m) return m.error();
    sam_contract c;
    if (contract) {
        c = *contract;
    } else if (m->input(sam_port_find(sam_encoder_contract(sam_contract::sam2).inputs, sam_role::image)->name)) {
        c = sam_contract::sam2;
    } else if (m->input(sam_port_find(sam_encoder_contract(sam_contract::sam1).inputs, sam_role::image)->name)) {
        c = sam_contract::sam1;
    } else {
        return model_error(errc::unsupported, path,
                           std::string("cannot tell the encoder's contract: it has neither `") +
                               sam_encoder_contract(sam_contract::sam2).inputs[0].name + "` (SAM 2) nor `" +
                               sam_encoder_contract(sam_contract::sam1).inputs[0].name +
                               "` (SAM) as input (its inputs are " + list_ios(m->inputs) + "); " +
                               sam_encoder_contract(sam_contract::sam2).hint);
    }
    contract_spec spec = encoder_spec(c);
    sam_encoder_input kind =
        c == sam_contract::sam2 ? sam_encoder_input::sam2_nchw : sam_encoder_input::sam1_hwc;
    if (c == sam_contract::sam1) {
        // Also accepted: a SAM encoder without preprocessing, `input_image` [1,3,1024,1024] (sam.h
        // sam1_nchw).
        const io_info* in = m->input(spec.inputs[0].name);
        if (in && in->shape.size() == 4) {
            spec.inputs[0] = sam1_encoder_nchw_input();
            kind = sam_encoder_input::sam1_nchw;
        } else if (in && in->shape.size() == 3 && (in->shape[0] >= 0 || in->shape[1] >= 0)) {
            return model_error(
                errc::unsupported, path,
                "SAM encoder input '" + in->name + "' has the fixed size " + dims_string(*in) +
                    "; the contract feeds the image resized to long side 1024 (dynamic [h,w,3]): " +
                    std::string(spec.hint));
        }
    }
    status s = check_ports(*m, spec, true);
    if (!s) return s.error();
    s = check_ports(*m, spec, false);
    if (!s) return s.error();
    std::string hash;
    if (want_hash) {
        result<std::string> h = embed_model_hash(path);
        if (!h) return h.error();
        hash = *h;
    }
    return std::make_unique<ort_encoder>(c, std::move(*m), kind, std::move(hash), opt);
}

// ---- the segmenter --------------------------------------------------------------------------------

class ort_sam_segmenter final : public image_segmenter {
public:
    ort_sam_segmenter(sam_contract c, std::unique_ptr<ort_encoder> enc, ort_model dec,
                      const ort_sam_options& opt, std::string notes)
        : contract_(c), enc_(std::move(enc)), dec_(std::move(dec)), opt_(opt), notes_(std::move(notes)) {
        name_ = std::string(sam_contract_name(c)) + ":" + base_name(enc_->path());
        const sam_io_contract& d = sam_decoder_contract(c);
        scores_ = sam_port_find(d.outputs, sam_role::scores);
        low_ = sam_port_find(d.outputs, sam_role::low_res);
        full_ = sam_port_find(d.outputs, sam_role::full_res);
        full_res_ = full_ && dec_.output(full_->name) != nullptr;
    }

    std::string name() const override { return name_; }
    const std::string& notes() const { return notes_; }

    status set_image(const uint8_t* rgb, int width, int height, std::string_view key) override {
        ready_ = false;
        status s = check_image(rgb, width, height, opt_.max_pixels);
        if (!s) return s;
        const extent image{width, height};
        std::string cache_file, image_hash;
        if (!opt_.cache_dir.empty() && !key.empty()) {
            image_hash = embed_image_hash(rgb, width, height);
            cache_file = embed_cache_file(path_join(opt_.cache_dir, enc_->model_hash()), image_hash);
            if (file_exists(cache_file)) {
                result<sam_embedding> e = embed_read(cache_file);
                status fits = e ? enc_->check(*e, image) : status(e.error());
                if (fits && e->image_hash != image_hash)
                    fits = make_error(errc::size_mismatch,
                                      "it belongs to another image (" + e->image_hash + ")");
                if (fits) {
                    emb_ = std::move(*e);
                    frame_ = sam_frame_make(contract_, image);
                    ready_ = true;
                    return ok();
                }
                note("embedding cache file " + cache_file + " for " + std::string(key) + " is unusable (" +
                     fits.error().message + "): recomputing it");
            }
        }
        result<sam_embedding> e = enc_->encode(rgb, width, height);
        if (!e) return e.error();
        if (!cache_file.empty()) {
            e->image_hash = image_hash;
            status w = embed_write(cache_file, *e);
            if (!w) return w;
        }
        emb_ = std::move(*e);
        frame_ = sam_frame_make(contract_, image);
        ready_ = true;
        return ok();
    }

    result<seg_result> segment(const seg_request& req) override {
        if (!ready_)
            return make_error(errc::invalid_argument,
                              "segment() before a successful set_image(): give the image first");
        if (req.points.empty() && !req.box)
            return make_error(errc::invalid_argument, "the request has no points and no box: give a prompt",
                              "points");
        sam_prompt_input in;
        in.points = req.points;
        in.labels = req.labels;
        in.box = req.box;
        result<sam_prompt> p = sam_prompt_encode(frame_, in, sam_prompt_defaults(contract_));
        if (!p) return p.error();
        const int n = p->count();
        const int w = frame_.original.width, h = frame_.original.height;
        constexpr size_t kLow = size_t(sam_low_res) * sam_low_res;
        try {
            std::vector<float> zeros;
            const float* mask_in = req.prev_low_res;
            if (!mask_in) {
                zeros.assign(kLow, 0.0f);
                mask_in = zeros.data();
            }
            const float has_mask = req.prev_low_res ? 1.0f : 0.0f;
            const float orig[2] = {float(h), float(w)};
            std::vector<const char*> names;
            std::vector<Ort::Value> values;
            const sam_io_contract& contract = sam_decoder_contract(contract_);
            for (const io_info& io : dec_.inputs) {
                const std::string& nm = io.name;
                names.push_back(io.name.c_str());
                const sam_port* port = sam_port_named(contract.inputs, nm);
                assert(port);  // check_ports admitted only the contract's inputs
                if (port->role == sam_role::points) {
                    values.push_back(float_tensor(p->coords.data(), p->coords.size(), {1, n, 2}));
                } else if (port->role == sam_role::labels) {
                    values.push_back(float_tensor(p->labels.data(), p->labels.size(), {1, n}));
                } else if (port->role == sam_role::prev_mask) {
                    values.push_back(float_tensor(mask_in, kLow, {1, 1, sam_low_res, sam_low_res}));
                } else if (port->role == sam_role::has_prev_mask) {
                    values.push_back(float_tensor(&has_mask, 1, {1}));
                } else if (port->role == sam_role::image_size) {
                    values.push_back(float_tensor(orig, 2, {2}));
                } else {
                    const sam_embedding_tensor* t = nullptr;
                    for (const sam_embedding_tensor& et : emb_.tensors)
                        if (et.name == nm) t = &et;
                    assert(t);  // check_ports admitted only the contract's inputs
                    values.push_back(float_tensor(t->data.data(), t->data.size(), t->shape));
                }
            }
            std::vector<const char*> out_names = {scores_->name, low_->name};
            if (full_res_) out_names.push_back(full_->name);
            std::vector<Ort::Value> out =
                dec_.session->Run(Ort::RunOptions{nullptr}, names.data(), values.data(), values.size(),
                                  out_names.data(), out_names.size());
            const std::vector<int64_t> s_iou = value_shape(out[0]), s_low = value_shape(out[1]);
            const int64_t c = s_iou.size() == 2 ? s_iou[1] : 0;
            if (s_iou.size() != 2 || s_iou[0] != 1 || c < 1 ||
                s_low != std::vector<int64_t>{1, c, sam_low_res, sam_low_res})
                return model_error(errc::unsupported, dec_.path,
                                   std::string("the decoder gave ") + out_names[0] + " " + shape_string(s_iou) +
                                       " and " + out_names[1] + " " + shape_string(s_low) +
                                       "; the contract expects [1,C] and [1,C,256,256]");
            seg_result r;
            const float* iou = out[0].GetTensorData<float>();
            r.scores.assign(iou, iou + c);
            r.chosen = sam_select(r.scores.data(), int(c), req.candidate);
            const float* low = out[1].GetTensorData<float>() + size_t(r.chosen) * kLow;
            r.low_res.assign(low, low + kLow);
            if (full_res_) {
                const std::vector<int64_t> s_full = value_shape(out[2]);
                if (s_full != std::vector<int64_t>{1, c, h, w})
                    return model_error(errc::unsupported, dec_.path,
                                       std::string("the decoder gave ") + full_->name + " " + shape_string(s_full) + " for a " +
                                           std::to_string(w) + " x " + std::to_string(h) +
                                           " image; the contract expects [1," + std::to_string(c) + "," +
                                           std::to_string(h) + "," + std::to_string(w) + "]");
                r.m = sam_logits_to_mask(
                    out[2].GetTensorData<float>() + size_t(r.chosen) * size_t(w) * size_t(h), w, h);
            } else {
                r.m = sam_low_res_to_mask(frame_, r.low_res.data());
            }
            return r;
        } catch (const std::exception& ex) {
            return model_error(errc::unsupported, dec_.path,
                               std::string("running the decoder failed: ") + ex.what());
        }
    }

private:
    void note(const std::string& text) {
        std::fprintf(stderr, "note: %s\n", text.c_str());
        notes_ += text + "\n";
    }

    sam_contract contract_;
    std::unique_ptr<ort_encoder> enc_;
    ort_model dec_;
    ort_sam_options opt_;
    std::string notes_, name_;
    const sam_port* scores_ = nullptr;  // the decoder outputs read (aff/sam_contract.h)
    const sam_port* low_ = nullptr;
    const sam_port* full_ = nullptr;    // SAM 1's optional full-size masks
    bool full_res_ = false;
    bool ready_ = false;
    sam_frame frame_;
    sam_embedding emb_;
};

void print_notes(const std::string& notes) {
    size_t start = 0;
    while (start < notes.size()) {
        size_t end = notes.find('\n', start);
        if (end == std::string::npos) end = notes.size();
        if (end > start) std::fprintf(stderr, "note: %.*s\n", int(end - start), notes.c_str() + start);
        start = end + 1;
    }
}

}  // namespace

result<std::unique_ptr<image_segmenter>> ort_sam_create(sam_contract contract,
                                                        const std::string& encoder_path,
                                                        const std::string& decoder_path,
                                                        const ort_sam_options& opt) {
    std::string notes;
    result<std::unique_ptr<ort_encoder>> enc =
        make_encoder(encoder_path, contract, opt, !opt.cache_dir.empty(), notes);
    if (!enc) return enc.error();
    result<ort_model> dec = load_model(decoder_path, opt, "decoder", notes);
    if (!dec) return dec.error();
    const contract_spec& spec = decoder_spec(contract);
    status s = check_ports(*dec, spec, true);
    if (!s) return s.error();
    s = check_ports(*dec, spec, false);
    if (!s) return s.error();
    print_notes(notes);
    std::unique_ptr<image_segmenter> seg = std::make_unique<ort_sam_segmenter>(
        contract, std::move(*enc), std::move(*dec), opt, std::move(notes));
    return seg;
}

result<std::unique_ptr<sam_encoder>> ort_sam_encoder_create(const std::string& encoder_path,
                                                            std::optional<sam_contract> contract,
                                                            const ort_sam_options& opt) {
    std::string notes;
    result<std::unique_ptr<ort_encoder>> enc = make_encoder(encoder_path, contract, opt, true, notes);
    if (!enc) return enc.error();
    print_notes(notes);
    std::unique_ptr<sam_encoder> e = std::move(*enc);
    return e;
}

std::string ort_sam_notes(const image_segmenter& seg) {
    if (const auto* s = dynamic_cast<const ort_sam_segmenter*>(&seg)) return s->notes();
    return {};
}

}  // namespace aff::native
