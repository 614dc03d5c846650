#include "io/vectors_io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <cerrno>
#include <cstring>

#include "io/files.h"

namespace aff::native {

namespace {

constexpr size_t kChunk = size_t(4) << 20;  // 4 MiB, as the engine's reader window

struct fd_closer {
    int fd = -1;
    ~fd_closer() {
        if (fd >= 0) ::close(fd);
    }
};

error with_path(error e, const std::string& path) {
    e.file = path;
    return e;
}

}  // namespace

result<std::unique_ptr<word_vectors>> word_vectors_load_file(
    const std::string& path, const std::unordered_set<std::string>* keep, int64_t limit,
    const std::function<void(int64_t, int64_t)>& progress, vectors_format format) {
    fd_closer f;
    f.fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (f.fd < 0) {
        const int err = errno;
        return with_path(
            make_error(errc::io_error, std::string("cannot open the word2vec file: ") + std::strerror(err) +
                                           (err == ENOENT ? " (check the path given for the vectors)" : "")),
            path);
    }
    struct stat st;
    if (::fstat(f.fd, &st) == 0 && S_ISDIR(st.st_mode))
        return with_path(make_error(errc::io_error, "is a folder, not a word2vec file"), path);
#ifdef POSIX_FADV_SEQUENTIAL
    (void)::posix_fadvise(f.fd, 0, 0, POSIX_FADV_SEQUENTIAL);
#endif
    int read_errno = 0;
    auto read_some = [&](char* buf, size_t size) -> int64_t {
        for (;;) {
            const ssize_t n = ::read(f.fd, buf, size);
            if (n >= 0) return int64_t(n);
            if (errno == EINTR) continue;
            read_errno = errno;
            return -1;
        }
    };

    // The first chunk decides the format (when asked to) and is then handed to the engine first.
    std::string head;
    size_t head_pos = 0;
    if (format == vectors_format::detect) {
        head.resize(kChunk);
        size_t got = 0;
        while (got < head.size()) {
            const int64_t n = read_some(head.data() + got, head.size() - got);
            if (n < 0)
                return with_path(
                    make_error(errc::io_error, std::string("read failed: ") + std::strerror(read_errno)),
                    path);
            if (n == 0) break;
            got += size_t(n);
        }
        head.resize(got);
    }
    const bool binary = format == vectors_format::detect ? word_vectors_detect_binary(head)
                                                         : format == vectors_format::binary;
    byte_reader reader = [&](char* buf, size_t size) -> int64_t {
        if (head_pos < head.size()) {
            const size_t n = std::min(size, head.size() - head_pos);
            std::memcpy(buf, head.data() + head_pos, n);
            head_pos += n;
            if (head_pos == head.size()) std::string().swap(head);  // 4 MiB back, head_pos stays past
            return int64_t(n);
        }
        return read_some(buf, size);
    };
    word_vectors_options opt;
    opt.binary = binary;
    opt.keep = keep;
    opt.limit = limit;
    opt.progress = progress;
    result<std::unique_ptr<word_vectors>> r = word_vectors::load(reader, opt);
    if (!r) {
        error e = r.error();
        if (e.code == errc::io_error && read_errno != 0)
            e.message += std::string(" (") + std::strerror(read_errno) + ")";
        if (format == vectors_format::detect && e.code == errc::parse_error && e.line != 1)
            e.message += binary
                             ? " [read as binary: the format was detected; override it if the file is text]"
                             : " [read as text: the format was detected; override it if the file is binary]";
        return with_path(std::move(e), path);
    }
    return r;
}

result<std::unique_ptr<wordnet>> wordnet_load_dir(const std::string& dir) {
    const char* names[4] = {"index.verb", "data.verb", "index.noun", "data.noun"};
    std::string text[4];
    for (int i = 0; i < 4; ++i) {
        const std::string p = path_join(dir, names[i]);
        if (!file_exists(p)) {
            error e = make_error(errc::io_error,
                                 "the WordNet database file is missing: install Debian's wordnet-base "
                                 "(tools/setup.sh installs it: apt-get install wordnet-base)");
            e.file = p;
            return e;
        }
        result<std::string> r = file_read(p);
        if (!r) return r.error();
        text[i] = std::move(r.value());
    }
    result<std::unique_ptr<wordnet>> wn = wordnet::load(text[0], text[1], text[2], text[3]);
    if (!wn) {
        error e = wn.error();
        if (!e.file.empty()) e.file = path_join(dir, e.file);
        return e;
    }
    return wn;
}

result<std::unique_ptr<wordnet>> wordnet_load_default() {
    return wordnet_load_dir(kWordnetDefaultDir);
}

}  // namespace aff::native
