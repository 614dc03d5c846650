// journal.cpp - see journal.h.
#include "review/journal.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "io/files.h"

namespace aff::native {

namespace {

error sys_error(const std::string& path, const std::string& what) {
    error e = make_error(errc::io_error, what + ": " + std::strerror(errno));
    e.file = path;
    return e;
}

// Holds an exclusive flock for its lifetime.
class file_lock {
public:
    explicit file_lock(int fd) : fd_(fd) {
        int rc;
        while ((rc = ::flock(fd_, LOCK_EX)) != 0 && errno == EINTR) {
        }
        locked_ = rc == 0;
    }
    ~file_lock() {
        if (locked_) ::flock(fd_, LOCK_UN);
    }
    bool locked() const { return locked_; }

private:
    int fd_;
    bool locked_ = false;
};

status write_all(int fd, const std::string& path, const char* p, size_t n) {
    while (n > 0) {
        ssize_t w = ::write(fd, p, n);
        if (w < 0) {
            if (errno == EINTR) continue;
            return sys_error(path, "cannot append to the review journal");
        }
        p += w;
        n -= size_t(w);
    }
    return ok();
}

result<std::string> read_range(int fd, const std::string& path, uint64_t from, uint64_t to) {
    std::string text(size_t(to - from), '\0');
    size_t got = 0;
    while (got < text.size()) {
        ssize_t r = ::pread(fd, text.data() + got, text.size() - got, off_t(from + got));
        if (r < 0) {
            if (errno == EINTR) continue;
            return sys_error(path, "cannot read the review journal");
        }
        if (r == 0) break;  // shrank meanwhile: use what is there
        got += size_t(r);
    }
    text.resize(got);
    return text;
}

std::string_view trim_cr(std::string_view line) {
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    return line;
}

bool blank(std::string_view line) { return line.find_first_not_of(" \t") == std::string_view::npos; }

}  // namespace

review_journal::~review_journal() {
    if (fd_ >= 0) ::close(fd_);
}

result<std::unique_ptr<review_journal>> review_journal_open(const std::string& dataset_dir) {
    const std::string dir = path_join(dataset_dir, "review");
    const bool had_dir = dir_exists(dir);
    status made = make_dirs(dir);
    if (!made) return made.error();
    std::unique_ptr<review_journal> j(new review_journal());
    j->path_ = path_join(dir, "decisions.jsonl");
    const bool existed = file_exists(j->path_);
    j->fd_ = ::open(j->path_.c_str(), O_RDWR | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (j->fd_ < 0) return sys_error(j->path_, "cannot open the review journal (is the dataset folder writable?)");
    if (!existed) {  // make the new directory entries durable too
        for (const std::string& d : had_dir ? std::vector<std::string>{dir} : std::vector<std::string>{dir, dataset_dir}) {
            int dfd = ::open(d.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
            if (dfd >= 0) {
                ::fsync(dfd);
                ::close(dfd);
            }
        }
    }
    struct stat st;
    if (::fstat(j->fd_, &st) != 0) return sys_error(j->path_, "cannot stat the review journal");
    result<std::string> text = read_range(j->fd_, j->path_, 0, uint64_t(st.st_size));
    if (!text) return text.error();
    j->state_ = journal_replay(*text, &j->opened_);
    for (error& e : j->opened_.problems) e.file = j->path_;
    // The line list (for since()) and the consumed prefix: complete lines only. A last line without a
    // newline is left for the next append, which completes or cuts it under the lock.
    const size_t end = text->rfind('\n') == std::string::npos ? 0 : text->rfind('\n') + 1;
    std::string_view all(text->data(), end);
    size_t pos = 0;
    while (pos < all.size()) {
        size_t nl = all.find('\n', pos);
        std::string_view line = trim_cr(all.substr(pos, nl - pos));
        pos = nl + 1;
        ++j->known_lines_;
        if (blank(line)) continue;
        result<decision> d = decision_parse(line);
        if (!d) continue;  // reported by journal_replay
        j->last_seq_ = std::max(j->last_seq_, d->seq);
        j->lines_.push_back({d->seq, std::string(line)});
    }
    j->known_ = end;
    return j;
}

status review_journal::absorb(bool locked) {
    struct stat st;
    if (::fstat(fd_, &st) != 0) return sys_error(path_, "cannot stat the review journal");
    const uint64_t size = uint64_t(st.st_size);
    if (size < known_) {
        // Someone cut below a line we had read: never done by a journal writer. Re-read from scratch.
        lines_.clear();
        state_ = review_state();
        last_seq_ = 0;
        known_ = 0;
        known_lines_ = 0;
        later_problems_.push_back(path_ + ": the file shrank below what was read: re-read from the start");
    }
    if (size == known_) return ok();
    result<std::string> text = read_range(fd_, path_, known_, size);
    if (!text) return text.error();
    size_t pos = 0;
    while (true) {
        size_t nl = text->find('\n', pos);
        if (nl == std::string::npos) break;
        std::string_view line = trim_cr(std::string_view(*text).substr(pos, nl - pos));
        pos = nl + 1;
        ++known_lines_;
        if (blank(line)) continue;
        result<decision> d = decision_parse(line);
        if (!d) {
            later_problems_.push_back(path_ + ":" + std::to_string(known_lines_) + ": " + error_string(d.error()) +
                                      " (line skipped)");
            continue;
        }
        state_.apply(*d);
        last_seq_ = std::max(last_seq_, d->seq);
        lines_.push_back({d->seq, std::string(line)});
    }
    known_ += pos;
    if (pos == text->size() || !locked) return ok();
    // A tail without a newline, under the lock: nobody is writing it. A complete decision gets its newline
    // (a writer killed between the two); anything else is a torn write that was never acknowledged: cut it.
    std::string_view tail = trim_cr(std::string_view(*text).substr(pos));
    result<decision> d = decision_parse(tail);
    if (d) {
        status w = write_all(fd_, path_, "\n", 1);
        if (!w) return w;
        ++known_lines_;
        state_.apply(*d);
        last_seq_ = std::max(last_seq_, d->seq);
        lines_.push_back({d->seq, std::string(tail)});
        known_ = size + 1;
        return ok();
    }
    if (::ftruncate(fd_, off_t(known_)) != 0) return sys_error(path_, "cannot cut the torn last line of the review journal");
    later_problems_.push_back(path_ + ": cut a torn last line (" + std::to_string(text->size() - pos) +
                              " bytes, a writer killed mid-line; it was never acknowledged)");
    return ok();
}

status review_journal::append(std::vector<decision>& ds) {
    std::lock_guard<std::mutex> g(mu_);
    file_lock lock(fd_);
    if (!lock.locked()) return sys_error(path_, "cannot lock the review journal");
    status a = absorb(true);
    if (!a) return a;
    std::string text;
    std::vector<journal_line> added;
    int64_t seq = last_seq_;
    for (decision& d : ds) {
        d.seq = ++seq;
        journal_line l{d.seq, decision_to_json(d)};
        text += l.text;
        text += '\n';
        added.push_back(std::move(l));
    }
    status w = write_all(fd_, path_, text.data(), text.size());
    if (w && ::fdatasync(fd_) != 0) w = sys_error(path_, "cannot fsync the review journal");
    if (!w) {
        // Leave nothing of the batch behind: its client gets an error and may retry.
        if (::ftruncate(fd_, off_t(known_)) != 0) {
        }
        return w;
    }
    known_ += text.size();
    known_lines_ += int64_t(ds.size());
    last_seq_ = seq;
    for (size_t i = 0; i < ds.size(); ++i) {
        state_.apply(ds[i]);
        lines_.push_back(std::move(added[i]));
    }
    return ok();
}

status review_journal::refresh() {
    std::lock_guard<std::mutex> g(mu_);
    return absorb(false);
}

int64_t review_journal::last_seq() const {
    std::lock_guard<std::mutex> g(mu_);
    return last_seq_;
}

size_t review_journal::size() const {
    std::lock_guard<std::mutex> g(mu_);
    return lines_.size();
}

std::vector<journal_line> review_journal::since(int64_t seq) const {
    std::lock_guard<std::mutex> g(mu_);
    std::vector<journal_line> out;
    for (const journal_line& l : lines_)  // linear: a poll over 100,000 lines takes well under 1 ms
        if (l.seq > seq) out.push_back(l);
    return out;
}

void review_journal::with_state(const std::function<void(const review_state&)>& fn) const {
    std::lock_guard<std::mutex> g(mu_);
    fn(state_);
}

std::vector<std::string> review_journal::later_problems() const {
    std::lock_guard<std::mutex> g(mu_);
    return later_problems_;
}

}  // namespace aff::native
