// window.h - the studio in a native window (GLFW + OpenGL 3): the shared Dear ImGui app (shared/studio)
// on a native_host talking to an in-process review server. Built only when the target aff_studio
// exists (AFF_HAVE_STUDIO_WINDOW); review_cmd.cpp says so otherwise.
#pragma once

#include <string>

namespace aff::native {

struct window_options {
    std::string base_url;    // the in-process server, "http://127.0.0.1:PORT"
    std::string token;       // sent as X-Affordance-Token when not empty
    std::string user;        // written into decisions
    std::string sam_spec;    // --sam as given ("" none): the window runs the decoder itself
    int width = 1280, height = 800;
    int frames = 0;          // > 0: render this many frames, then close
    std::string screenshot;  // PNG of the last frame ("" none)
};

// Runs the window on the calling (main) thread until it is closed; returns the process exit code.
int review_window_run(const window_options& o);

}  // namespace aff::native
