// reasoner_probe.cpp - drives aff::reasoner::qwen_model for test_reasoner.py on inputs the NumPy reference
// made (its ids, its processor's pixel values), so the model is checked apart from the tokenizer and the
// image processor.
//
//   reasoner_probe forward  MODEL IN.json OUT.npy [--dtype fp32|bf16]
//   reasoner_probe generate MODEL IN.json N [--no-cache] [--dtype fp32|bf16]     (one JSON line on stdout)
//
// IN.json: {"ids": [...], "images": [{"pixels": "P.npy", "grid": [t, h, w]}]} (pixels: float32 .npy,
// [rows, cols], as numpy writes it). forward writes the logits [ids, vocab] as float32 .npy; generate
// prints {"ids": [...], "stopped": bool}. Errors: error_string on stderr, exit 1.
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "reasoner/qwen_model.h"

namespace {

bool read_npy_f32(const std::string& path, std::vector<float>& data, int64_t& rows, int64_t& cols) {
    std::ifstream f(path, std::ios::binary);
    if (!f) return false;
    std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    if (bytes.size() < 10 || bytes.compare(0, 6, "\x93NUMPY") != 0) return false;
    const int major = static_cast<unsigned char>(bytes[6]);
    size_t hlen, off;
    if (major == 1) {
        hlen = static_cast<unsigned char>(bytes[8]) | (static_cast<unsigned char>(bytes[9]) << 8);
        off = 10;
    } else {
        hlen = 0;
        for (int i = 0; i < 4; ++i) hlen |= size_t(static_cast<unsigned char>(bytes[8 + i])) << (8 * i);
        off = 12;
    }
    const std::string header = bytes.substr(off, hlen);
    if (header.find("'<f4'") == std::string::npos || header.find("'fortran_order': False") == std::string::npos)
        return false;
    const size_t p = header.find("'shape': (");
    if (p == std::string::npos) return false;
    if (std::sscanf(header.c_str() + p + 10, "%ld, %ld", &rows, &cols) != 2) return false;
    const size_t n = size_t(rows) * size_t(cols);
    if (bytes.size() < off + hlen + n * 4) return false;
    data.resize(n);
    std::memcpy(data.data(), bytes.data() + off + hlen, n * 4);
    return true;
}

bool write_npy_f32(const std::string& path, const std::vector<float>& data, int64_t rows, int64_t cols) {
    std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" + std::to_string(rows) + ", " +
                         std::to_string(cols) + "), }";
    while ((10 + header.size() + 1) % 64 != 0) header += ' ';
    header += '\n';
    std::ofstream f(path, std::ios::binary);
    const unsigned char magic[8] = {0x93, 'N', 'U', 'M', 'P', 'Y', 1, 0};
    f.write(reinterpret_cast<const char*>(magic), 8);
    const unsigned char len[2] = {static_cast<unsigned char>(header.size() & 0xff),
                                  static_cast<unsigned char>(header.size() >> 8)};
    f.write(reinterpret_cast<const char*>(len), 2);
    f.write(header.data(), std::streamsize(header.size()));
    f.write(reinterpret_cast<const char*>(data.data()), std::streamsize(data.size() * 4));
    return bool(f);
}

int fail(const std::string& msg) {
    std::cerr << "reasoner_probe: " << msg << "\n";
    return 1;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 4) return fail("usage: reasoner_probe forward|generate MODEL IN.json OUT.npy|N [--no-cache] [--dtype D]");
    const std::string mode = argv[1], model_dir = argv[2], in_path = argv[3];
    aff::reasoner::run_options ro;
    bool use_cache = true;
    for (int i = 5; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--no-cache") use_cache = false;
        else if (a == "--dtype" && i + 1 < argc) ro.dtype = argv[++i];
        else return fail("unknown option " + a);
    }
    std::ifstream jf(in_path);
    if (!jf) return fail("cannot read " + in_path);
    nlohmann::json in = nlohmann::json::parse(jf, nullptr, false);
    if (in.is_discarded()) return fail(in_path + ": not JSON");
    aff::reasoner::prompt_input pi;
    for (auto& v : in["ids"]) pi.ids.push_back(v.get<int64_t>());
    if (in.contains("images")) {
        for (auto& im : in["images"]) {
            aff::reasoner::image_tensor t;
            if (!read_npy_f32(im["pixels"].get<std::string>(), t.pixel_values, t.rows, t.cols))
                return fail("cannot read the float32 [rows, cols] .npy " + im["pixels"].get<std::string>());
            t.grid_t = im["grid"][0].get<int64_t>();
            t.grid_h = im["grid"][1].get<int64_t>();
            t.grid_w = im["grid"][2].get<int64_t>();
            pi.images.push_back(std::move(t));
        }
    }
    auto m = aff::reasoner::qwen_model::load(model_dir, ro);
    if (!m) return fail(aff::error_string(m.error()));
    if (mode == "forward") {
        auto logits = (*m)->forward_logits(pi);
        if (!logits) return fail(aff::error_string(logits.error()));
        const int64_t rows = int64_t(pi.ids.size());
        const int64_t cols = rows ? int64_t(logits->size()) / rows : 0;
        if (!write_npy_f32(argv[4], *logits, rows, cols)) return fail(std::string("cannot write ") + argv[4]);
        return 0;
    }
    if (mode == "generate") {
        aff::reasoner::sample_options so;
        so.max_new_tokens = std::atoi(argv[4]);
        so.temperature = 0.0;
        so.use_cache = use_cache;
        auto g = (*m)->generate({pi}, so);
        if (!g) return fail(aff::error_string(g.error()));
        nlohmann::json out;
        out["ids"] = (*g)[0].ids;
        out["stopped"] = (*g)[0].stopped;
        std::cout << out.dump() << "\n";
        return 0;
    }
    return fail("unknown mode " + mode);
}
