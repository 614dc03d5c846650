#include "io/files.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <sys/stat.h>
#include <unistd.h>

namespace aff::native {

namespace {
error io_error(const std::string& path, const std::string& what) {
    error e = make_error(errc::io_error, what + ": " + std::strerror(errno));
    e.file = path;
    return e;
}
}  // namespace

result<std::string> file_read(const std::string& path) {
    FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) return io_error(path, "cannot open for reading");
    std::string data;
    char buf[1 << 16];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) data.append(buf, n);
    bool bad = std::ferror(f) != 0;
    std::fclose(f);
    if (bad) return io_error(path, "read failed");
    return data;
}

status file_write_atomic(const std::string& path, std::string_view data) {
    std::string tmp = path + ".tmp-" + std::to_string(::getpid());
    int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) return io_error(tmp, "cannot create");
    const char* p = data.data();
    size_t left = data.size();
    while (left > 0) {
        ssize_t w = ::write(fd, p, left);
        if (w < 0) {
            if (errno == EINTR) continue;
            error e = io_error(tmp, "write failed");
            ::close(fd);
            ::unlink(tmp.c_str());
            return e;
        }
        p += w;
        left -= size_t(w);
    }
    if (::fsync(fd) != 0 || ::close(fd) != 0) {
        error e = io_error(tmp, "fsync/close failed");
        ::unlink(tmp.c_str());
        return e;
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        error e = io_error(path, "cannot rename the temporary file into place");
        ::unlink(tmp.c_str());
        return e;
    }
    return ok();
}

bool file_exists(const std::string& path) {
    struct stat st;
    return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

bool dir_exists(const std::string& path) {
    struct stat st;
    return ::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

status make_dirs(const std::string& path) {
    std::error_code ec;
    std::filesystem::create_directories(path, ec);
    if (ec) {
        error e = make_error(errc::io_error, "cannot create directory: " + ec.message());
        e.file = path;
        return e;
    }
    return ok();
}

std::string path_join(const std::string& dir, const std::string& rel) {
    if (rel.empty()) return dir;
    if (rel[0] == '/' || dir.empty()) return rel;
    return dir.back() == '/' ? dir + rel : dir + "/" + rel;
}

void for_each_line(std::string_view text, const std::function<bool(int64_t, std::string_view)>& fn) {
    int64_t line_no = 0;
    size_t pos = 0;
    while (pos < text.size()) {
        size_t nl = text.find('\n', pos);
        size_t end = nl == std::string_view::npos ? text.size() : nl;
        std::string_view line = text.substr(pos, end - pos);
        ++line_no;
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        bool blank = line.find_first_not_of(" \t") == std::string_view::npos;
        if (!blank && !fn(line_no, line)) return;
        if (nl == std::string_view::npos) break;
        pos = nl + 1;
    }
}

}  // namespace aff::native
