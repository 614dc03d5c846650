// resample_probe - runs engine/include/aff/resample.h for test_resample_pil.py.
//   resample_probe SPEC   SPEC holds lines "IN.png OUT.png WIDTH HEIGHT FILTER" (FILTER: Pillow's name,
//                         e.g. bicubic); each IN is decoded to RGB, resized, and written to OUT as PNG.
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "aff/image.h"
#include "aff/resample.h"
#include "io/files.h"
#include "tasks/preprocess.h"

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: resample_probe SPEC\n");
        return 2;
    }
    std::ifstream spec(argv[1]);
    std::string line;
    int n = 0;
    while (std::getline(spec, line)) {
        if (line.empty()) continue;
        std::istringstream is(line);
        std::string in, out, filter;
        int w = 0, h = 0;
        if (!(is >> in >> out >> w >> h >> filter)) {
            std::fprintf(stderr, "bad spec line: %s\n", line.c_str());
            return 2;
        }
        aff::result<aff::resample_filter> f = aff::resample_filter_from_name(filter);
        aff::result<aff::rgb_image> im = aff::native::rgb_image_load(in);
        if (!f || !im) {
            std::fprintf(stderr, "%s\n", aff::error_string(!f ? f.error() : im.error()).c_str());
            return 1;
        }
        aff::rgb_image r = aff::rgb_resize_pil(*im, {w, h}, *f);
        std::vector<uint8_t> png = aff::png_encode_rgb(r.pixels.data(), r.width, r.height);
        aff::status s = aff::native::file_write_atomic(
            out, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
        if (!s) {
            std::fprintf(stderr, "%s\n", aff::error_string(s.error()).c_str());
            return 1;
        }
        ++n;
    }
    std::printf("%d resized\n", n);
    return 0;
}
