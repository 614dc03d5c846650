// review_cmd.cpp - `affordance review`: the local server of the review studio (server.h, docs/review.md),
// or with --window the studio in a native window on an in-process server.
//
//   affordance review --data DIR [--pred FILE] [--cache DIR] [--sam sam2:ENC.onnx,DEC.onnx] [--port N]
//                     [--host H] [--token T] [--user NAME] [--web DIR] [--window [--frames N --screenshot PNG]]
//
// stdout gets exactly one line, `affordance review: http://127.0.0.1:PORT/` (with `?token=T` when a token is
// needed), flushed as soon as the server listens, so that scripts and tests can read it; everything else
// goes to stderr. SIGINT / SIGTERM stop it cleanly; a kill -9 loses nothing acknowledged (journal.h).
#include <pthread.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <thread>

#include "cli/commands.h"
#include "review/server.h"
#include "review/window.h"

namespace aff::cli {

namespace {

struct review_cli {
    native::review_options o;
    bool window = false;
    int frames = 0;
    std::string screenshot;
    int width = 1280, height = 800;
};

void print_error(const error& e) { std::fprintf(stderr, "error: %s\n", error_string(e).c_str()); }

int run_review(review_cli& c) {
    native::review_options& o = c.o;
    if (o.user.empty())
        if (const char* u = std::getenv("USER")) o.user = u;
    if (c.window) {
#ifndef AFF_HAVE_STUDIO_WINDOW
        std::fprintf(stderr,
                     "error: this build has no window support (the studio UI, target aff_studio, or GLFW / OpenGL / "
                     "Dear ImGui were missing when it was configured): run tools/setup.sh and rebuild, or leave out "
                     "--window and open the printed URL in a browser\n");
        return 2;
#endif
        if (!o.host.empty()) {
            std::fprintf(stderr, "error: --window serves the studio to itself on 127.0.0.1: leave out --host\n");
            return 2;
        }
        if (o.port == 8765) o.port = 0;  // the default port is for browsers; the window takes any free one
    } else if (c.frames || !c.screenshot.empty()) {
        std::fprintf(stderr, "error: --frames and --screenshot go with --window\n");
        return 2;
    }
    // Block SIGINT / SIGTERM in every thread (they inherit this mask); one thread waits for them.
    sigset_t sigs;
    sigemptyset(&sigs);
    sigaddset(&sigs, SIGINT);
    sigaddset(&sigs, SIGTERM);
    if (!c.window) pthread_sigmask(SIG_BLOCK, &sigs, nullptr);

    const auto t0 = std::chrono::steady_clock::now();
    result<std::unique_ptr<native::review_server>> srv = native::review_server_create(o);
    if (!srv) {
        print_error(srv.error());
        if (srv.error().line > 0) std::fprintf(stderr, "fix the line, or pass --skip-bad to report bad lines and go on\n");
        return srv.error().code == errc::invalid_argument && srv.error().field.rfind("--", 0) == 0 ? 2 : 1;
    }
    result<int> port = (*srv)->bind();
    if (!port) {
        print_error(port.error());
        return 1;
    }
    const double load_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!o.quiet) std::fprintf(stderr, "affordance review: ready in %.2f s (Ctrl+C stops it)\n", load_s);
    native::review_server& s = **srv;

    if (c.window) {
#ifdef AFF_HAVE_STUDIO_WINDOW
        std::atomic<bool> served{false};
        std::thread serving([&s, &served] {
            s.run();
            served = true;
        });
        native::window_options w;
        w.base_url = "http://127.0.0.1:" + std::to_string(*port);
        w.token = s.token();
        w.user = o.user;
        w.frames = c.frames;
        w.screenshot = c.screenshot;
        w.width = c.width;
        w.height = c.height;
        w.sam_spec = o.sam;
        int rc = native::review_window_run(w);
        while (!served) {  // stop() is a no-op until the server listens: repeat until it has stopped
            s.stop();
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
        serving.join();
        return rc;
#else
        return 2;
#endif
    }

    std::printf("affordance review: %s\n", s.url().c_str());
    std::fflush(stdout);
    std::atomic<bool> stopped{false};
    std::thread watcher([&s, &stopped, sigs] {
        int sig = 0;
        sigwait(&sigs, &sig);
        std::fprintf(stderr, "affordance review: stopping (%s)\n", sig == SIGINT ? "SIGINT" : "SIGTERM");
        while (!stopped) {  // stop() is a no-op until the server listens: repeat until it has stopped
            s.stop();
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
    });
    const bool served = s.run();
    stopped = true;
    if (!served) {
        std::fprintf(stderr, "error: the server stopped unexpectedly\n");
        std::_Exit(1);
    }
    watcher.join();
    return 0;
}

}  // namespace

void review_register(CLI::App& app, int& exit_code) {
    auto c = std::make_shared<review_cli>();
    native::review_options& o = c->o;
    CLI::App* sub = app.add_subcommand(
        "review", "The review studio: serve a dataset, its predictions and the decisions journal to the browser app "
                  "(or a native window)");
    sub->add_option("--data", o.data, "Dataset folder (with samples.jsonl); decisions go to DIR/review/decisions.jsonl")
        ->required();
    sub->add_option("--pred", o.pred, "Predictions JSONL to review (masks, items, item_masks; reward and judge when present)");
    sub->add_option("--cache", o.cache, "SAM embedding cache folder (default DIR/review/cache)");
    sub->add_option("--sam", o.sam, "SAM model pair for click refinement: sam2:ENCODER.onnx,DECODER.onnx or sam:ENCODER.onnx,DECODER.onnx");
    sub->add_option("--port", o.port, "TCP port (default 8765; 0 picks a free one)");
    sub->add_option("--host", o.host, "Listen on this address instead of 127.0.0.1 (a token is then required)");
    sub->add_option("--token", o.token, "The token every request must carry (default with --host: a random one)");
    sub->add_option("--user", o.user, "Name written into decisions that carry none (default $USER)");
    sub->add_option("--web", o.web, "The studio's static files (default AFF_STUDIO_DIR, else <affordance>/../wasm/studio)");
    sub->add_flag("--skip-bad", o.skip_bad, "Report bad dataset/prediction lines and go on instead of failing");
    sub->add_option("--threads", o.threads, "ONNX Runtime threads for the SAM encoder (default: its own choice)");
    sub->add_option("--max-pixels", o.max_pixels, "Images larger than this get no embedding");
    sub->add_flag("--quiet", o.quiet, "Nothing on stderr but errors and warnings");
    sub->add_flag("--window", c->window, "Open the studio in a native window (GLFW + OpenGL 3) instead of printing a URL");
    sub->add_option("--frames", c->frames, "With --window: render this many frames, then exit (tests)");
    sub->add_option("--screenshot", c->screenshot, "With --window: write the last frame to this PNG");
    sub->add_option("--size", c->width, "With --window: the window width (its height is 5/8 of it)");
    sub->callback([c, &exit_code] {
        c->height = c->width * 5 / 8;
        exit_code = run_review(*c);
    });
}

}  // namespace aff::cli
