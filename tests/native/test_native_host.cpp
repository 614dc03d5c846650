// test_native_host.cpp - the native window's host (native/review/native_host.h) against a real in-process
// review server on a copy of the sample: callbacks run only inside poll(), HTTP answers and errors, and
// SAM 2's decoder through ONNX Runtime on the served embedding, with the analytic test decoder of
// tools/gen_test_models.py (its best candidate is the prompted box in the 256 x 256 low-res grid, and
// has_mask_input adds mask_input to the logits). Textures need a GL context: test_review_server.py's
// window case covers them.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>

#include "check.h"
#include "review/native_host.h"
#include "review/server.h"

namespace fs = std::filesystem;

namespace {

struct fixture {
    std::unique_ptr<aff::native::review_server> srv;
    std::thread serving;
    std::string base;
    std::string sam;
    fixture() {
        const fs::path dir = fs::path(AFF_TEST_TMP_DIR) / "ds";
        fs::remove_all(dir);
        fs::create_directories(dir.parent_path());
        fs::copy(fs::path(AFF_SOURCE_DIR) / "assets" / "sample", dir, fs::copy_options::recursive);
        fs::remove_all(dir / "review");
        sam = std::string("sam2:") + AFF_SAM_MODELS_DIR + "/sam2_encoder.onnx," + AFF_SAM_MODELS_DIR + "/sam2_decoder.onnx";
        aff::native::review_options o;
        o.data = dir.string();
        o.pred = (dir / "predictions.jsonl").string();
        o.sam = sam;
        o.port = 0;
        o.quiet = true;
        auto s = aff::native::review_server_create(o);
        if (!s) {
            std::fprintf(stderr, "server: %s\n", aff::error_string(s.error()).c_str());
            std::abort();
        }
        srv = std::move(*s);
        auto port = srv->bind();
        if (!port) std::abort();
        base = "http://127.0.0.1:" + std::to_string(*port);
        serving = std::thread([this] { srv->run(); });
    }
    ~fixture() {
        srv->stop();
        serving.join();
    }
};

fixture& fx() {
    static fixture f;
    return f;
}

// Polls until `done` or 20 s.
template <class F>
bool poll_until(aff::native::native_host& h, F done) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (!done()) {
        if (std::chrono::steady_clock::now() > end) return false;
        h.poll();
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return true;
}

aff::native::native_host_options host_opts() {
    aff::native::native_host_options o;
    o.base_url = fx().base;
    o.sam_spec = fx().sam;
    return o;
}

}  // namespace

TEST(http_callbacks_run_only_inside_poll) {
    aff::native::native_host h(host_opts());
    std::optional<aff::studio::http_response> got;
    h.http_get("/api/info", [&](aff::studio::http_response r) { got = std::move(r); });
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the answer is there by now, undelivered
    CHECK(!got.has_value());
    CHECK_EQ(h.pending(), 1);
    CHECK(poll_until(h, [&] { return got.has_value(); }));
    CHECK_EQ(got->status, 200);
    auto j = nlohmann::json::parse(got->body);
    CHECK_EQ(j["samples"].get<int>(), 15);
    CHECK_EQ(j["sam"]["contract"].get<std::string>(), std::string("sam2"));
    CHECK_EQ(h.pending(), 0);
}

TEST(http_post_and_errors) {
    aff::native::native_host h(host_opts());
    std::optional<aff::studio::http_response> ok, bad, missing;
    h.http_post("/api/decisions", R"({"id": "mug_handle", "verdict": "accept"})", [&](auto r) { ok = std::move(r); });
    h.http_post("/api/decisions", R"({"id": "mug_handle", "verdict": "maybe"})", [&](auto r) { bad = std::move(r); });
    h.http_get("/api/sample?id=nope", [&](auto r) { missing = std::move(r); });
    CHECK(poll_until(h, [&] { return ok && bad && missing; }));
    CHECK_EQ(ok->status, 200);
    CHECK(ok->ok());
    CHECK_EQ(nlohmann::json::parse(ok->body)["seq"].size(), size_t(1));
    CHECK_EQ(bad->status, 400);
    CHECK(bad->body.find("verdict") != std::string::npos);
    CHECK_EQ(missing->status, 404);
    // a refused connection is a transport error, status 0
    aff::native::native_host_options o = host_opts();
    o.base_url = "http://127.0.0.1:1";
    aff::native::native_host dead(o);
    std::optional<aff::studio::http_response> none;
    dead.http_get("/api/info", [&](auto r) { none = std::move(r); });
    CHECK(poll_until(dead, [&] { return none.has_value(); }));
    CHECK_EQ(none->status, 0);
    CHECK(!none->error.empty());
}

TEST(sam2_decode_on_the_served_embedding_is_the_box) {
    aff::native::native_host h(host_opts());
    CHECK_EQ(h.sam_unavailable_reason(), std::string());
    // mug_handle is 640 x 480; SAM 2 stretches to 1024 x 1024: the box [160,120]-[319,239] in original
    // pixels is [256,256]-[510.4,509.9] in the frame, [64, 127.85] x [64, 127.7] in the 256 grid.
    aff::studio::sam_decode_request req;
    req.embedding_path = "/api/embedding?id=mug_handle";
    req.point_coords = {160 * 1.6f, 120 * (1024.f / 480), 319 * 1.6f, 239 * (1024.f / 480)};
    req.point_labels = {2, 3};
    req.width = 640;
    req.height = 480;
    std::optional<aff::studio::sam_decode_result> a, b;
    h.sam_decode(req, [&](aff::studio::sam_decode_result r) { a = std::move(r); });
    CHECK(poll_until(h, [&] { return a.has_value(); }));
    CHECK_EQ(a->error, std::string());
    CHECK_EQ(a->candidates, 3);
    CHECK_EQ(a->low_res.size(), size_t(3 * 256 * 256));
    CHECK_EQ(a->scores.size(), size_t(3));
    if (a->candidates != 3 || a->low_res.size() != size_t(3 * 256 * 256)) return;
    CHECK(a->scores[1] > a->scores[0] && a->scores[1] > a->scores[2]);  // candidate 1 is the box
    const float* box = a->low_res.data() + 256 * 256;
    auto at = [&](const float* m, int x, int y) { return m[y * 256 + x]; };
    int wrong = 0;
    for (int y = 0; y < 256; ++y)
        for (int x = 0; x < 256; ++x) {
            const bool inside = x >= 64 && x <= 127 && y >= 64 && y <= 127;
            if ((at(box, x, y) > 0) != inside) ++wrong;
        }
    CHECK_EQ(wrong, 0);
    // refinement: has_mask_input = 1 adds mask_input to the logits (then clipped to +-32)
    req.mask_input.assign(256 * 256, 5.0f);
    h.sam_decode(req, [&](aff::studio::sam_decode_result r) { b = std::move(r); });
    CHECK(poll_until(h, [&] { return b.has_value(); }));
    CHECK_EQ(b->error, std::string());
    if (b->low_res.size() != a->low_res.size()) return;
    int checked = 0, off = 0;
    for (size_t i = 0; i < a->low_res.size(); ++i)
        if (std::fabs(a->low_res[i] + 5) < 31) {
            ++checked;
            if (std::fabs(b->low_res[i] - (a->low_res[i] + 5)) > 1e-4f) ++off;
        }
    CHECK(checked > 1000);
    CHECK_EQ(off, 0);
}

TEST(sam_without_a_model_says_why) {
    aff::native::native_host_options o = host_opts();
    o.sam_spec.clear();
    aff::native::native_host h(o);
    CHECK(h.sam_unavailable_reason().find("--sam") != std::string::npos);
    std::optional<aff::studio::sam_decode_result> r;
    aff::studio::sam_decode_request req;
    req.embedding_path = "/api/embedding?id=mug_handle";
    h.sam_decode(req, [&](aff::studio::sam_decode_result x) { r = std::move(x); });
    CHECK(poll_until(h, [&] { return r.has_value(); }));
    CHECK(!r->error.empty());
}

AFF_TEST_MAIN()
