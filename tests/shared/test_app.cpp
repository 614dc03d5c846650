// test_app.cpp - the whole Dear ImGui app (shared/studio/app.h) in a headless ImGui context (no GL: the
// draw data is built and dropped), driven by key and mouse events as the GLFW backends deliver them
// (io.KeysDown with GLFW key codes, characters, mouse position / buttons), against the fixture host.
// Checks what the browser tests check, natively: keys, decisions, the SAM click round trip to the frame.
#include <imgui.h>

#include <chrono>
#include <cstdio>

#include "check.h"
#include "fixture_host.h"
#include "studio/app.h"

using fixture::json;

namespace {

struct harness {
    fixture::host h{AFF_SAMPLE_DIR};
    std::unique_ptr<aff::studio::app> a;
    ImGuiContext* ctx = nullptr;

    explicit harness(const std::string& contract = "", int rows = 0) {
        h.sam_contract = contract;
        if (rows > 0) {  // synthetic rows: copies of the first sample under other ids
            const json base = h.samples[0];
            h.samples.clear();
            for (int i = 0; i < rows; ++i) {
                json s = base;
                s["id"] = "s" + std::to_string(i);
                h.samples.push_back(s);
            }
        }
        ctx = ImGui::CreateContext();
        ImGuiIO& io = ImGui::GetIO();
        io.IniFilename = nullptr;
        io.DisplaySize = ImVec2(1280, 800);
        io.DeltaTime = 1.f / 60;
        unsigned char* px = nullptr;
        int w = 0, hh = 0;
        io.Fonts->GetTexDataAsRGBA32(&px, &w, &hh);
        a = std::make_unique<aff::studio::app>(h, aff::studio::app_options{"ann", "tab-app", 4096});
        frames(10);
    }
    ~harness() {
        a.reset();
        ImGui::DestroyContext(ctx);
    }
    void frames(int n) {
        for (int i = 0; i < n; ++i) {
            h.clock_ms += 16;
            ImGui::NewFrame();
            a->frame();
            ImGui::Render();
        }
    }
    void key(int k, bool shift = false, bool ctrl = false) {
        ImGuiIO& io = ImGui::GetIO();
        io.KeyShift = shift;
        io.KeyCtrl = ctrl;
        io.KeysDown[k] = true;
        frames(1);
        io.KeysDown[k] = false;
        io.KeyShift = io.KeyCtrl = false;
        frames(3);
    }
    void chr(char c) {
        ImGui::GetIO().AddInputCharacter(c);
        frames(2);
    }
    // The last published state (a member: CHECK_EQ binds references to its operands).
    json last;
    const json& state() {
        last = json::parse(h.published.at("state"));
        return last;
    }
    // Clicks the centre of original pixel (x, y), using the published view.
    // ImGui floors mouse positions to whole screen pixels: zoom in first (zoom >= 2) for exact pixels.
    void click_pixel(double x, double y, int button = 0) {
        const json v = state()["view"];
        const double x0 = v["image_screen"][0], y0 = v["image_screen"][1], z = v["zoom"];
        ImGuiIO& io = ImGui::GetIO();
        io.MousePos = ImVec2(float(x0 + (x + 0.5) * z), float(y0 + (y + 0.5) * z));
        frames(1);
        io.MouseDown[button] = true;
        frames(1);
        io.MouseDown[button] = false;
        frames(3);
    }
};

}  // namespace

TEST(keys_navigate_and_decide) {
    harness t;
    json st = t.state();
    CHECK_EQ(st["ready"], true);
    CHECK_EQ(st["current"]["index"].get<int>(), 0);
    t.key('D');
    CHECK_EQ(t.state()["current"]["index"].get<int>(), 1);
    t.key(263);  // Left
    CHECK_EQ(t.state()["current"]["index"].get<int>(), 0);
    t.key('Y');
    CHECK_EQ(t.state()["current"]["sample_verdict"], "accept");
    CHECK_EQ(t.h.journal.size(), size_t(1));
    t.key('I');
    CHECK_EQ(t.state()["current"]["selection"].get<int>(), 0);
    t.key('X');
    CHECK_EQ(t.state()["current"]["items"][0]["verdict"], "reject");
    t.key('Z', false, true);  // Ctrl+Z
    CHECK_EQ(t.state()["current"]["items"][0]["verdict"], "none");
    t.key('Z', true, true);  // Ctrl+Shift+Z
    CHECK_EQ(t.state()["current"]["items"][0]["verdict"], "reject");
    t.key('N');
    CHECK_EQ(t.state()["current"]["index"].get<int>(), 1);
    t.key('F');
    CHECK_EQ(t.state()["current"]["status"], "needs_fix");
    CHECK_EQ(t.state()["decided"].get<int>(), 2);
    CHECK_EQ(t.h.posts_invalid, 0);
}

TEST(overlay_help_and_zoom_keys) {
    harness t;
    t.key('G');
    CHECK_EQ(t.state()["overlay"]["gt"], true);
    t.key('V');
    CHECK_EQ(t.state()["overlay"]["diff"], true);
    t.key('P');
    CHECK_EQ(t.state()["overlay"]["pred"], false);
    t.key('H');
    CHECK_EQ(t.state()["help"], true);
    t.key(256);  // Esc closes it
    CHECK_EQ(t.state()["help"], false);
    t.chr('?');
    CHECK_EQ(t.state()["help"], true);
    t.chr('?');
    const double z = t.state()["view"]["zoom"];
    CHECK(z > 0);
    t.chr('+');
    CHECK_NEAR(t.state()["view"]["zoom"].get<double>(), z * 1.25, 1e-9);
    t.key('0');
    CHECK_NEAR(t.state()["view"]["zoom"].get<double>(), z, 1e-9);
    json f = t.state()["frame_ms"];
    CHECK(f["count"].get<int>() > 10);
    CHECK_NEAR(f["mean"].get<double>(), 16.0, 1e-9);
}

TEST(sam_tool_clicks_land_on_the_right_pixels_and_enter_saves) {
    harness t("sam2");
    for (int i = 0; i < 7; ++i) t.chr('+');  // around the canvas centre: the image centre stays in view
    CHECK(t.state()["view"]["zoom"].get<double>() >= 2.5);
    t.key('S');
    CHECK_EQ(t.state()["tool"], "sam");
    CHECK_EQ(t.state()["sam"]["available"], true);
    t.click_pixel(330, 250);
    json st = t.state();
    CHECK_EQ(st["sam"]["clicks"].get<int>(), 1);
    CHECK_EQ(st["sam"]["points"][0][0].get<double>(), 330.0);
    CHECK_EQ(st["sam"]["points"][0][1].get<double>(), 250.0);
    CHECK_EQ(t.h.sam_requests.size(), size_t(1));
    if (!t.h.sam_requests.empty()) {
        CHECK_NEAR(t.h.sam_requests[0].point_coords[0], 330 * 1024.0 / 640, 1e-3);
        CHECK_NEAR(t.h.sam_requests[0].point_coords[1], 250 * 1024.0 / 480, 1e-3);
    }
    CHECK(st["sam"]["edit_area"].get<int>() > 0);
    CHECK_EQ(st["sam"]["candidates"].size(), size_t(3));
    t.key('1');
    CHECK_EQ(t.state()["sam"]["chosen"].get<int>(), 0);
    t.click_pixel(300, 230, 1);  // right click: negative
    CHECK_EQ(t.state()["sam"]["points"][1][2].get<int>(), 0);
    t.key('Z', false, true);  // undoes the click, not a decision
    CHECK_EQ(t.state()["sam"]["clicks"].get<int>(), 1);
    t.key(257);  // Enter
    st = t.state();
    CHECK_EQ(st["tool"], "view");
    CHECK_EQ(st["current"]["sample_verdict"], "accept");
    CHECK_EQ(st["current"]["status"], "fixed");
    CHECK_EQ(t.h.journal.size(), size_t(1));
    if (!t.h.journal.empty()) CHECK_EQ(t.h.journal[0]["mask_source"], "sam2");
}

TEST(sam_without_a_model_says_why) {
    harness t;
    t.key('S');
    json st = t.state();
    CHECK_EQ(st["sam"]["available"], false);
    CHECK(st["sam"]["reason"].get<std::string>().find("--sam") != std::string::npos);
    t.click_pixel(10, 10);
    CHECK(t.h.sam_requests.empty());
    CHECK(!t.state()["sam"]["last_error"].get<std::string>().empty());
}

TEST(ten_thousand_rows_search_by_key) {
    harness t("", 10000);
    CHECK_EQ(t.state()["samples"].get<int>(), 10000);
    const auto t0 = std::chrono::steady_clock::now();
    t.frames(120);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() / 120;
    std::printf("  10,000 rows: %.3f ms CPU per frame (headless ImGui, UI only)\n", ms);
    t.key(47);  // '/' focuses the search box
    for (char c : std::string("s999")) t.chr(c);
    CHECK_EQ(t.state()["filtered"].get<int>(), 11);  // s999, s9990..s9999
    t.key('D');  // typing: keys do not navigate
    CHECK_EQ(t.state()["current"]["index"].get<int>(), 0);
}

AFF_TEST_MAIN()
