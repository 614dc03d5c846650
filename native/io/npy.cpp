#include "io/npy.h"

#include <fcntl.h>
#include <unistd.h>
#include <bit>
#include <cerrno>
#include <cstdio>
#include <cstring>

namespace aff::native {

static_assert(std::endian::native == std::endian::little, "npy.cpp writes the host's bytes as little-endian");

namespace {

error npy_error(errc code, const std::string& path, std::string what) {
    error e = make_error(code, std::move(what));
    e.file = path;
    return e;
}

bool shape_count(const std::vector<int64_t>& shape, int64_t& n) {
    n = 1;
    for (int64_t d : shape) {
        if (d < 0) return false;
        if (d != 0 && n > INT64_MAX / d) return false;
        n *= d;
    }
    return true;
}

bool write_all(int fd, const char* p, size_t left) {
    while (left > 0) {
        ssize_t w = ::write(fd, p, left);
        if (w < 0) {
            if (errno == EINTR) continue;
            return false;
        }
        p += w;
        left -= size_t(w);
    }
    return true;
}

status write_npy(const std::string& path, const char* descr, const void* data, size_t elem,
                 const std::vector<int64_t>& shape) {
    int64_t n = 0;
    if (!shape_count(shape, n) || (n > 0 && data == nullptr))
        return npy_error(errc::invalid_argument, path,
                         "npy: the shape has a negative or too large dimension");
    const std::string header = npy_header(descr, shape);
    const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
    int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) return npy_error(errc::io_error, tmp, std::string("cannot create: ") + std::strerror(errno));
    bool good = write_all(fd, header.data(), header.size()) &&
                write_all(fd, static_cast<const char*>(data), size_t(n) * elem);
    if (!good) {
        error e = npy_error(errc::io_error, tmp, std::string("write failed: ") + std::strerror(errno));
        ::close(fd);
        ::unlink(tmp.c_str());
        return e;
    }
    if (::fsync(fd) != 0 || ::close(fd) != 0) {
        error e = npy_error(errc::io_error, tmp, std::string("fsync/close failed: ") + std::strerror(errno));
        ::unlink(tmp.c_str());
        return e;
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        error e =
            npy_error(errc::io_error, path,
                      std::string("cannot rename the temporary file into place: ") + std::strerror(errno));
        ::unlink(tmp.c_str());
        return e;
    }
    return ok();
}

size_t descr_size(const std::string& d) {
    if (d == "<f4" || d == "<i4") return 4;
    if (d == "<f8" || d == "<i8") return 8;
    if (d == "|u1" || d == "<u1" || d == "|i1") return 1;
    return 0;
}

}  // namespace

std::string npy_header(const std::string& descr, const std::vector<int64_t>& shape) {
    // ref: numpy/lib/format.py: "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }", a 1-tuple
    // keeps its comma "(5,)", then spaces and a newline up to a multiple of 64 bytes.
    std::string dict = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': (";
    for (size_t i = 0; i < shape.size(); ++i) {
        if (i) dict += ", ";
        dict += std::to_string(shape[i]);
    }
    if (shape.size() == 1) dict += ",";
    dict += "), }";
    const size_t prefix = 10;  // magic (6) + version (2) + header length (2)
    size_t total = prefix + dict.size() + 1;
    size_t pad = (64 - total % 64) % 64;
    dict.append(pad, ' ');
    dict += '\n';
    std::string out("\x93NUMPY\x01\x00", 8);
    const size_t len = dict.size();
    out += char(len & 0xff);
    out += char((len >> 8) & 0xff);
    return out + dict;
}

status npy_write_f32(const std::string& path, const float* data, const std::vector<int64_t>& shape) {
    return write_npy(path, "<f4", data, sizeof(float), shape);
}

status npy_write_i64(const std::string& path, const int64_t* data, const std::vector<int64_t>& shape) {
    return write_npy(path, "<i8", data, sizeof(int64_t), shape);
}

int64_t npy_array::count() const {
    int64_t n = 1;
    for (int64_t d : shape) n *= d;
    return n;
}

result<npy_array> npy_read(const std::string& path) {
    FILE* f = std::fopen(path.c_str(), "rb");
    if (!f)
        return npy_error(errc::io_error, path,
                         std::string("cannot open for reading: ") + std::strerror(errno));
    std::string data;
    char buf[1 << 16];
    size_t got;
    while ((got = std::fread(buf, 1, sizeof buf, f)) > 0) data.append(buf, got);
    const bool bad_read = std::ferror(f) != 0;
    std::fclose(f);
    if (bad_read) return npy_error(errc::io_error, path, "read failed");
    auto bad = [&](const std::string& what) {
        return npy_error(errc::parse_error, path, "not a valid .npy file: " + what);
    };
    if (data.size() < 10 || data.compare(0, 6, "\x93NUMPY") != 0)
        return bad("the magic \\x93NUMPY is missing");
    const int major = static_cast<unsigned char>(data[6]);
    size_t hlen = 0, hstart = 0;
    if (major == 1) {
        hlen = size_t(static_cast<unsigned char>(data[8])) | size_t(static_cast<unsigned char>(data[9])) << 8;
        hstart = 10;
    } else if (major == 2 || major == 3) {
        if (data.size() < 12) return bad("truncated header");
        for (int i = 0; i < 4; ++i) hlen |= size_t(static_cast<unsigned char>(data[8 + i])) << (8 * i);
        hstart = 12;
    } else {
        return npy_error(errc::unsupported, path,
                         "npy format version " + std::to_string(major) + " is not supported");
    }
    if (data.size() < hstart + hlen) return bad("truncated header");
    const std::string h = data.substr(hstart, hlen);
    npy_array a;
    auto value_after = [&](const char* key) -> size_t {
        size_t k = h.find(key);
        if (k == std::string::npos) return std::string::npos;
        k = h.find(':', k);
        if (k == std::string::npos) return std::string::npos;
        k = h.find_first_not_of(' ', k + 1);
        return k;
    };
    size_t d = value_after("'descr'");
    if (d == std::string::npos || h[d] != '\'') return bad("no 'descr' in the header");
    size_t de = h.find('\'', d + 1);
    if (de == std::string::npos) return bad("unterminated 'descr'");
    a.descr = h.substr(d + 1, de - d - 1);
    size_t fo = value_after("'fortran_order'");
    if (fo == std::string::npos) return bad("no 'fortran_order' in the header");
    if (h.compare(fo, 4, "True") == 0)
        return npy_error(errc::unsupported, path,
                         "Fortran-order arrays are not supported; save with C order");
    size_t s = value_after("'shape'");
    if (s == std::string::npos || h[s] != '(') return bad("no 'shape' tuple in the header");
    size_t se = h.find(')', s);
    if (se == std::string::npos) return bad("unterminated 'shape'");
    const std::string tuple = h.substr(s + 1, se - s - 1);
    size_t i = 0;
    while (i < tuple.size()) {
        while (i < tuple.size() && (tuple[i] == ' ' || tuple[i] == ',')) ++i;
        if (i >= tuple.size()) break;
        size_t j = i;
        int64_t v = 0;
        while (j < tuple.size() && tuple[j] >= '0' && tuple[j] <= '9') {
            if (v > (INT64_MAX - 9) / 10) return bad("a dimension is too large");
            v = v * 10 + (tuple[j] - '0');
            ++j;
        }
        if (j == i) return bad("a dimension of 'shape' is not a number");
        a.shape.push_back(v);
        i = j;
    }
    const size_t es = descr_size(a.descr);
    if (es == 0)
        return npy_error(
            errc::unsupported, path,
            "dtype '" + a.descr + "' is not supported (use float32, float64, int32, int64 or uint8)");
    int64_t n = 0;
    if (!shape_count(a.shape, n)) return bad("the shape is too large");
    const size_t want = size_t(n) * es, have = data.size() - hstart - hlen;
    if (have != want)
        return bad("the data holds " + std::to_string(have) + " bytes but the shape needs " +
                   std::to_string(want));
    a.bytes.assign(data.begin() + std::ptrdiff_t(hstart + hlen), data.end());
    return a;
}

}  // namespace aff::native
