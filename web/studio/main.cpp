// main.cpp - the review studio in the browser: emscripten's built-in JS GLFW + WebGL2 + Dear ImGui
// (imgui_impl_glfw + imgui_impl_opengl3 with "#version 300 es"), driving aff::studio::app
// (shared/studio/app.h) through the browser host (web_host.h), one frame per requestAnimationFrame.
//
// Sizes: ImGui works in CSS pixels (what the tests and the host's state call "display coordinates").
// The canvas fills the window (index.html's CSS); each frame its drawing buffer is set to CSS size x
// devicePixelRatio, and GLFW's cursor (emscripten reports it in drawing-buffer pixels) is mapped back to
// CSS pixels. The default font is baked at round(devicePixelRatio) x 13 px and drawn at 1 / that scale,
// so text stays sharp on high-density screens.
#include <GLES3/gl3.h>
#include <GLFW/glfw3.h>
#include <emscripten.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>

#include "imgui.h"
#include "imgui_impl_glfw.h"
#include "imgui_impl_opengl3.h"
#include "studio/app.h"
#include "web_host.h"

extern "C" {
void aff_js_canvas_metrics(double* out);  // library_web_host.js: css w, css h, dpr, buffer w, buffer h
void aff_js_canvas_resize(int w, int h);
void aff_js_frame_done(int frames, double work_ms);  // counts frames; the first marks window.__studioTiming
}

namespace {

struct studio_main {
    GLFWwindow* window = nullptr;
    aff::web::web_host host;
    std::unique_ptr<aff::studio::app> app;
    int font_scale = 0;  // the integer scale the font atlas is baked at
    long frames = 0;
};

// (Re)bakes the default font at `scale` x its size when only the default font is loaded (a UI that adds
// its own fonts keeps them).
void set_font_scale(studio_main& m, int scale) {
    ImGuiIO& io = ImGui::GetIO();
    if (scale == m.font_scale) return;
    ImVector<ImFontConfig>& cfgs = io.Fonts->ConfigData;
    if (cfgs.Size > 1 || (cfgs.Size == 1 && std::strncmp(cfgs[0].Name, "ProggyClean", 11) != 0)) return;
    bool rebuild = m.font_scale != 0;
    m.font_scale = scale;
    io.Fonts->Clear();
    ImFontConfig cfg;
    cfg.SizePixels = 13.0f * static_cast<float>(scale);
    io.Fonts->AddFontDefault(&cfg);
    io.FontGlobalScale = 1.0f / static_cast<float>(scale);
    if (rebuild) {
        ImGui_ImplOpenGL3_DestroyFontsTexture();
        ImGui_ImplOpenGL3_CreateFontsTexture();
    }
}

std::string make_client_id() {
    unsigned long long r = static_cast<unsigned long long>(emscripten_random() * 4294967296.0);
    char buf[32];
    std::snprintf(buf, sizeof buf, "web-%08llx", r);
    return buf;
}

void frame(void* arg) {
    auto& m = *static_cast<studio_main*>(arg);
    const double t0 = emscripten_get_now();

    double mt[5];
    aff_js_canvas_metrics(mt);
    double css_w = std::max(1.0, mt[0]), css_h = std::max(1.0, mt[1]), dpr = mt[2] > 0 ? mt[2] : 1.0;
    int fb_w = std::max(1, static_cast<int>(std::lround(css_w * dpr)));
    int fb_h = std::max(1, static_cast<int>(std::lround(css_h * dpr)));
    if (fb_w != static_cast<int>(mt[3]) || fb_h != static_cast<int>(mt[4])) aff_js_canvas_resize(fb_w, fb_h);
    set_font_scale(m, std::max(1, static_cast<int>(std::lround(dpr))));

    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGuiIO& io = ImGui::GetIO();
    io.DisplaySize = ImVec2(static_cast<float>(css_w), static_cast<float>(css_h));
    io.DisplayFramebufferScale = ImVec2(static_cast<float>(fb_w / css_w), static_cast<float>(fb_h / css_h));
    if (io.MousePos.x > -FLT_MAX && io.MousePos.y > -FLT_MAX)
        io.MousePos = ImVec2(static_cast<float>(io.MousePos.x * css_w / fb_w),
                             static_cast<float>(io.MousePos.y * css_h / fb_h));

    ImGui::NewFrame();
    m.app->frame();  // calls host.poll() itself (host.h)
    ImGui::Render();

    glViewport(0, 0, fb_w, fb_h);
    glClearColor(0.106f, 0.114f, 0.129f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
    aff_js_frame_done(static_cast<int>(++m.frames), emscripten_get_now() - t0);
}

}  // namespace

int main() {
    if (!glfwInit()) {
        std::fprintf(stderr, "studio: glfwInit failed\n");
        return 1;
    }
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 0);
    glfwWindowHint(GLFW_CLIENT_API, GLFW_OPENGL_ES_API);
    // Lives for the page's lifetime (emscripten_set_main_loop never returns).
    auto* m = new studio_main();
    m->window = glfwCreateWindow(1280, 800, "Affordance Studio", nullptr, nullptr);
    if (!m->window) {
        std::fprintf(stderr, "studio: could not create a WebGL2 context (does this browser have WebGL2?)\n");
        return 1;
    }
    glfwMakeContextCurrent(m->window);

    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr;  // nothing persists in the page's memory file system
    ImGui::StyleColorsDark();
    ImGui_ImplGlfw_InitForOpenGL(m->window, true);
    ImGui_ImplOpenGL3_Init("#version 300 es");

    aff::studio::app_options opt;
    opt.client = make_client_id();
    m->app = std::make_unique<aff::studio::app>(m->host, opt);

    emscripten_set_main_loop_arg(frame, m, 0, 1);
    return 0;
}
