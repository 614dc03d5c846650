#include "cli/cli.h"

#include <unistd.h>

namespace aff::cli {

void print_error(const error& e) {
    std::fprintf(stderr, "error: %s\n", error_string(e).c_str());
}

stderr_progress::stderr_progress() : tty_(::isatty(2) != 0) {}

void stderr_progress::emit(kind, const std::string& text) {
    std::fwrite(text.data(), 1, text.size(), stderr);
    std::fflush(stderr);
}

}  // namespace aff::cli
