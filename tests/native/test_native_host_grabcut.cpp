// test_native_host_grabcut.cpp - the native window's GrabCut (native/review/native_host.h grabcut, the SAM
// tool's fallback without a SAM model) against a REAL review server (native/review/server.h, in process, on
// a copy of assets/sample, no --sam): the host fetches the image over HTTP, runs native/backends/grabcut.h, and the
// region it answers, pasted into the image, is exactly what the backend gives on the decoded image.
// A missing image is an error that names it.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <thread>

#include "aff/image.h"
#include "aff/mask.h"
#include "backends/grabcut.h"
#include "check.h"
#include "review/native_host.h"
#include "review/server.h"

namespace {

aff::studio::grabcut_result run(aff::native::native_host& h, const aff::studio::grabcut_request& q) {
    aff::studio::grabcut_result out;
    bool done = false;
    h.grabcut(q, [&](aff::studio::grabcut_result r) {
        out = std::move(r);
        done = true;
    });
    const auto t0 = std::chrono::steady_clock::now();
    while (!done && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(30)) {
        h.poll();
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    if (!done) out.error = "timed out";
    return out;
}

}  // namespace

TEST(the_native_host_runs_the_grabcut_backend_on_the_served_image) {
    // A copy of the sample: the server opens DATA/review/decisions.jsonl.
    namespace fs = std::filesystem;
    const fs::path data = fs::path(AFF_TEST_TMP_DIR) / "data";
    fs::remove_all(AFF_TEST_TMP_DIR);
    fs::create_directories(data);
    fs::copy(AFF_SAMPLE_DIR, data, fs::copy_options::recursive);
    fs::remove_all(data / "review");
    aff::native::review_options o;
    o.data = data.string();
    o.port = 0;
    o.quiet = true;
    o.cache = AFF_TEST_TMP_DIR "/cache";
    auto srv = aff::native::review_server_create(o);
    CHECK(srv.has_value());
    if (!srv) return;
    auto port = (*srv)->bind();
    CHECK(port.has_value());
    if (!port) return;
    std::thread serve([&] { (*srv)->run(); });
    {
        aff::native::native_host_options ho;
        ho.base_url = "http://127.0.0.1:" + std::to_string(*port);
        aff::native::native_host h(ho);
        CHECK_EQ(h.grabcut_unavailable_reason(), "");
        CHECK(!h.sam_unavailable_reason().empty());

        aff::studio::grabcut_request q;
        q.image_path = "/api/image?id=mug_handle";
        q.width = 640;
        q.height = 480;
        q.has_box = true;
        q.box[0] = 368, q.box[1] = 181, q.box[2] = 443, q.box[3] = 348;
        q.points = {405, 265, 370, 183};
        q.labels = {1, 0};
        const aff::studio::grabcut_result r = run(h, q);
        CHECK_EQ(r.error, "");
        CHECK(r.w > 0 && r.h > 0 && r.mask.size() == size_t(r.w) * size_t(r.h));
        // The backend itself on the same file.
        std::ifstream f(std::string(AFF_SAMPLE_DIR) + "/images/mug.png", std::ios::binary);
        std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
        auto im = aff::image_decode_rgb(bytes.data(), bytes.size());
        CHECK(im.has_value());
        if (im && r.error.empty()) {
            auto seg = aff::native::grabcut_create();
            CHECK(seg->set_image(im->pixels.data(), im->width, im->height, "").has_value());
            aff::seg_request sr;
            sr.box = aff::box{368, 181, 443, 348};
            sr.points = {{405, 265}, {370, 183}};
            sr.labels = {1, 0};
            auto want = seg->segment(sr);
            CHECK(want.has_value());
            aff::mask got(640, 480);
            for (int y = 0; y < r.h; ++y)
                for (int x = 0; x < r.w; ++x)
                    got.data()[size_t(r.y0 + y) * 640 + size_t(r.x0 + x)] = r.mask[size_t(y) * size_t(r.w) + size_t(x)];
            int64_t diff = 0;
            for (size_t i = 0; i < size_t(640 * 480); ++i) diff += got.data()[i] != want->m.data()[i];
            CHECK_EQ(diff, 0);
            const int64_t area = aff::mask_area(got.view());
            CHECK(area > 0 && area < 76 * 168);
            CHECK(r.x0 >= 368 && r.y0 >= 181 && r.x0 + r.w - 1 <= 443 && r.y0 + r.h - 1 <= 348);
        }
        // The same image again (kept) and a missing one.
        CHECK_EQ(run(h, q).mask, r.mask);
        q.image_path = "/api/image?id=no_such_sample";
        const aff::studio::grabcut_result bad = run(h, q);
        CHECK(bad.error.find("no_such_sample") != std::string::npos);
    }
    (*srv)->stop();
    serve.join();
}

AFF_TEST_MAIN()
