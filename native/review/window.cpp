// window.cpp - see window.h: GLFW + OpenGL 3.0 + Dear ImGui (imgui_impl_glfw, imgui_impl_opengl3 with
// "#version 130") around aff::studio::app on a native_host.
//
// --frames N (tests, screenshots): renders N frames, then keeps rendering until the host has delivered
// every request it started (at most 20 s more), so that the last frame shows the loaded data; then writes
// --screenshot (the last frame, read back before the swap, rows flipped, written unfiltered so that simple
// PNG readers can check it) and exits.
#include "review/window.h"

#include <GLFW/glfw3.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <thread>
#include <vector>

#include "imgui.h"
#include "imgui_impl_glfw.h"
#include "imgui_impl_opengl3.h"
#include "review/native_host.h"
#include "studio/app.h"

#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#endif
#include <stb/stb_image_write.h>  // compiled once in the engine (engine/src/stb_impl.cpp)
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

namespace aff::native {

namespace {

bool write_screenshot(const std::string& path, int w, int h) {
    std::vector<unsigned char> px(size_t(w) * h * 3), flipped(px.size());
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadBuffer(GL_BACK);
    glReadPixels(0, 0, w, h, GL_RGB, GL_UNSIGNED_BYTE, px.data());
    for (int y = 0; y < h; ++y)  // GL's origin is the bottom-left
        std::copy_n(px.data() + size_t(h - 1 - y) * w * 3, size_t(w) * 3, flipped.data() + size_t(y) * w * 3);
    stbi_write_force_png_filter = 0;
    const bool ok = stbi_write_png(path.c_str(), w, h, 3, flipped.data(), w * 3) != 0;
    stbi_write_force_png_filter = -1;
    return ok;
}

void glfw_error(int code, const char* what) { std::fprintf(stderr, "GLFW error %d: %s\n", code, what); }

}  // namespace

int review_window_run(const window_options& o) {
    glfwSetErrorCallback(glfw_error);
    if (!glfwInit()) {
        std::fprintf(stderr, "error: cannot open a window (glfwInit failed): is there a display? (DISPLAY=%s; try xvfb-run -a)\n",
                     std::getenv("DISPLAY") ? std::getenv("DISPLAY") : "");
        return 1;
    }
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 0);
    glfwWindowHint(GLFW_RESIZABLE, o.frames > 0 ? GLFW_FALSE : GLFW_TRUE);
    GLFWwindow* win = glfwCreateWindow(o.width, o.height, "Affordance Studio", nullptr, nullptr);
    if (!win) {
        std::fprintf(stderr, "error: cannot create an OpenGL 3.0 window (does the display have OpenGL 3?)\n");
        glfwTerminate();
        return 1;
    }
    glfwMakeContextCurrent(win);
    glfwSwapInterval(o.frames > 0 ? 0 : 1);

    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr;
    ImGui::StyleColorsDark();
    ImGui_ImplGlfw_InitForOpenGL(win, true);
    ImGui_ImplOpenGL3_Init("#version 130");

    int rc = 0;
    {
        native_host_options ho;
        ho.base_url = o.base_url;
        ho.token = o.token;
        ho.sam_spec = o.sam_spec;
        native_host host(ho);
        studio::app_options ao;
        ao.user = o.user;
        char client[32];
        std::snprintf(client, sizeof client, "window-%lld",
                      (long long)(std::chrono::system_clock::now().time_since_epoch().count() & 0xffffffff));
        ao.client = client;
        studio::app app(host, ao);

        using clock = std::chrono::steady_clock;
        const auto deadline_extra = std::chrono::seconds(20);
        clock::time_point counted_out{};
        int frame = 0, idle_frames = 0;
        while (!glfwWindowShouldClose(win)) {
            glfwPollEvents();
            ImGui_ImplOpenGL3_NewFrame();
            ImGui_ImplGlfw_NewFrame();
            ImGui::NewFrame();
            app.frame();  // polls the host
            ImGui::Render();
            int fw = 0, fh = 0;
            glfwGetFramebufferSize(win, &fw, &fh);
            glViewport(0, 0, fw, fh);
            glClearColor(0.106f, 0.114f, 0.129f, 1.0f);
            glClear(GL_COLOR_BUFFER_BIT);
            ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
            ++frame;
            if (o.frames > 0 && frame >= o.frames) {
                if (counted_out == clock::time_point{}) counted_out = clock::now();
                idle_frames = host.pending() == 0 ? idle_frames + 1 : 0;
                // the last frame: N reached and the host idle for a few frames (or waited long enough)
                if (idle_frames >= 3 || clock::now() - counted_out > deadline_extra) {
                    if (!o.screenshot.empty() && !write_screenshot(o.screenshot, fw, fh)) {
                        std::fprintf(stderr, "error: cannot write the screenshot %s\n", o.screenshot.c_str());
                        rc = 1;
                    }
                    std::printf("affordance review --window: %d frames; state %s\n", frame, host.published("state").c_str());
                    std::fflush(stdout);
                    break;
                }
            }
            glfwSwapBuffers(win);
            if (o.frames > 0) std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
    }
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
    glfwDestroyWindow(win);
    glfwTerminate();
    return rc;
}

}  // namespace aff::native
