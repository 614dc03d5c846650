// Tests of matfile.h: MATLAB Level 5 MAT-files built byte by byte here, from the layout in MathWorks'
// "MAT-File Format" document (128-byte header, 8-byte tags, small data element format, miMATRIX
// subelements, miCOMPRESSED zlib streams). The compressed variant is a zlib stream written by hand as
// one stored (BTYPE=00) deflate block with its adler-32 (RFC 1950/1951), so the reader's inflate path
// runs without any compressor. Expected values are the numbers written into the bytes.
#include "aff/matfile.h"

#include <cstdint>
#include <string>
#include <vector>

#include "check.h"

namespace {

using bytes = std::vector<uint8_t>;

// mi types and mx classes, written from the format document's tables (not from the reader).
enum : uint32_t {
    INT8 = 1,
    UINT8 = 2,
    INT16 = 3,
    UINT16 = 4,
    INT32 = 5,
    UINT32 = 6,
    SINGLE = 7,
    DOUBLE = 9,
    MATRIX = 14,
    COMPRESSED = 15
};
enum : uint32_t {
    CELL_CLASS = 1,
    STRUCT_CLASS = 2,
    DOUBLE_CLASS = 6,
    SINGLE_CLASS = 7,
    INT16_CLASS = 10,
    UINT8_CLASS = 9,
    INT32_CLASS = 12
};

void append(bytes& a, const bytes& b) {
    for (uint8_t c : b) a.push_back(c);
}

struct writer {
    bool be = false;
    void u16(bytes& b, uint32_t v) const {
        if (be)
            b.insert(b.end(), {uint8_t(v >> 8), uint8_t(v)});
        else
            b.insert(b.end(), {uint8_t(v), uint8_t(v >> 8)});
    }
    void u32(bytes& b, uint32_t v) const {
        if (be)
            b.insert(b.end(), {uint8_t(v >> 24), uint8_t(v >> 16), uint8_t(v >> 8), uint8_t(v)});
        else
            b.insert(b.end(), {uint8_t(v), uint8_t(v >> 8), uint8_t(v >> 16), uint8_t(v >> 24)});
    }
    bytes header() const {
        const std::string text = "MATLAB 5.0 MAT-file, written by test_matfile.cpp";
        bytes b(124, 0);  // 116 bytes of text padded with spaces, then the subsystem data offset: zeros
        for (size_t i = 0; i < 116; ++i) b[i] = i < text.size() ? uint8_t(text[i]) : uint8_t(' ');
        u16(b, 0x0100);
        if (be)
            b.insert(b.end(), {'M', 'I'});
        else
            b.insert(b.end(), {'I', 'M'});
        return b;
    }
    // A data element: tag, data, padding to 8 bytes.
    bytes element(uint32_t type, const bytes& data) const {
        bytes b;
        u32(b, type);
        u32(b, uint32_t(data.size()));
        append(b, data);
        while (b.size() % 8) b.push_back(0);
        return b;
    }
    // The small data element format: [nbytes:16][type:16] then up to 4 data bytes.
    bytes small(uint32_t type, const bytes& data) const {
        bytes b;
        u32(b, uint32_t(data.size()) << 16 | type);
        append(b, data);
        while (b.size() < 8) b.push_back(0);
        return b;
    }
    bytes name(const std::string& n) const {
        bytes d(n.begin(), n.end());
        return d.size() <= 4 ? small(INT8, d) : element(INT8, d);
    }
    bytes matrix(uint32_t cls, uint32_t flag_bits, std::vector<int32_t> dims, const std::string& nm,
                 const bytes& real_element) const {
        bytes body, f, d;
        u32(f, flag_bits << 8 | cls);
        u32(f, 0);
        bytes part = element(UINT32, f);
        append(body, part);
        for (int32_t x : dims) u32(d, uint32_t(x));
        part = element(INT32, d);
        append(body, part);
        part = name(nm);
        append(body, part);
        append(body, real_element);
        return element(MATRIX, body);
    }
};

// RFC 1950 adler-32, written out here independently of the reader.
uint32_t adler(const bytes& d) {
    uint32_t a = 1, b = 0;
    for (uint8_t c : d) {
        a = (a + c) % 65521;
        b = (b + a) % 65521;
    }
    return b << 16 | a;
}

// A zlib stream of one stored deflate block: CMF 0x78, FLG 0x01 ((0x78 * 256 + 0x01) % 31 == 0), then
// BFINAL=1 BTYPE=00, LEN and NLEN little-endian, the bytes, and the adler-32 big-endian.
bytes zlib_stored(const bytes& d) {
    bytes z = {0x78,
               0x01,
               0x01,
               uint8_t(d.size()),
               uint8_t(d.size() >> 8),
               uint8_t(~d.size()),
               uint8_t(~d.size() >> 8)};
    append(z, d);
    const uint32_t a = adler(d);
    z.insert(z.end(), {uint8_t(a >> 24), uint8_t(a >> 16), uint8_t(a >> 8), uint8_t(a)});
    return z;
}

// gt_label, 3 rows x 2 columns, as a picture:  1 2 / 3 4 / 0 7  ->  column-major 1 3 0 2 4 7.
bytes gt_label_element(const writer& w) {
    return w.matrix(UINT8_CLASS, 0, {3, 2}, "gt_label", w.element(UINT8, {1, 3, 0, 2, 4, 7}));
}

bytes gt_label_file(bool be) {
    writer w{be};
    bytes f = w.header();
    append(f, gt_label_element(w));
    return f;
}

void check_gt_label(const aff::mat_array* a) {
    REQUIRE(a != nullptr);
    CHECK_EQ(a->name, std::string("gt_label"));
    CHECK(a->cls == aff::mat_class::uint8);
    REQUIRE(a->dims.size() == 2);
    CHECK_EQ(a->dims[0], 3);
    CHECK_EQ(a->dims[1], 2);
    CHECK_EQ(a->rows(), 3);
    CHECK_EQ(a->cols(), 2);
    REQUIRE(a->real.size() == 6);
    CHECK((a->real == std::vector<double>{1, 3, 0, 2, 4, 7}));
    CHECK_EQ(a->at(0, 1), 2.0);  // row 0, column 1 of the picture
    CHECK_EQ(a->at(2, 1), 7.0);
    CHECK_EQ(a->at(2, 0), 0.0);
}

aff::result<aff::mat_file> parse(const bytes& b, const aff::mat_parse_options& o = {}) {
    return aff::mat_parse(b.data(), b.size(), o);
}

bool has(const std::string& text, const std::string& part) {
    return text.find(part) != std::string::npos;
}

}  // namespace

TEST(matfile_uint8_little_endian) {
    const bytes f = gt_label_file(false);
    CHECK_EQ(f.size(), size_t(128 + 8 + 16 + 16 + 16 + 16));  // header, tag, flags, dims, name, data(6->8)
    auto r = parse(f);
    REQUIRE(r.has_value());
    CHECK(!r->big_endian);
    CHECK_EQ(r->version, 0x0100);
    CHECK(has(r->description, "written by test_matfile.cpp"));
    CHECK_EQ(r->arrays.size(), size_t(1));
    check_gt_label(r->find("gt_label"));
    CHECK_EQ(r->arrays[0].offset, size_t(128));
    CHECK(r->find("nothing") == nullptr);
    std::vector<uint8_t> u8;
    REQUIRE(aff::mat_to_u8(r->arrays[0], u8).has_value());
    CHECK((u8 == std::vector<uint8_t>{1, 3, 0, 2, 4, 7}));
}

TEST(matfile_uint8_big_endian) {
    const bytes f = gt_label_file(true);
    CHECK_EQ(f[126], 'M');
    auto r = parse(f);
    REQUIRE(r.has_value());
    CHECK(r->big_endian);
    CHECK_EQ(r->version, 0x0100);
    check_gt_label(r->find("gt_label"));
}

TEST(matfile_other_classes_and_small_elements) {
    for (bool be : {false, true}) {
        writer w{be};
        bytes f = w.header();
        // int16 1x3 [-2 300 -32768], stored as miINT16.
        bytes d;
        for (int v : {-2, 300, -32768}) w.u16(d, uint32_t(uint16_t(int16_t(v))));
        append(f, w.matrix(INT16_CLASS, 0, {1, 3}, "i16", w.element(INT16, d)));
        // single 2x1 [0.5 -1.25].
        d.clear();
        w.u32(d, 0x3f000000u);  // 0.5f
        w.u32(d, 0xbfa00000u);  // -1.25f
        append(f, w.matrix(SINGLE_CLASS, 0, {2, 1}, "sgl", w.element(SINGLE, d)));
        // double 1x1 named "x" (small-format name), value 2.5 = 0x4004000000000000.
        d.clear();
        if (be) {
            w.u32(d, 0x40040000u);
            w.u32(d, 0);
        } else {
            w.u32(d, 0);
            w.u32(d, 0x40040000u);
        }
        append(f, w.matrix(DOUBLE_CLASS, 0, {1, 1}, "x", w.element(DOUBLE, d)));
        // A double array stored as miUINT8 in the small data element format (as MATLAB does for
        // small integer-valued doubles): 1x3 [9 0 255], logical flag off; and a logical 1x2 [1 0].
        append(f, w.matrix(DOUBLE_CLASS, 0, {1, 3}, "dbl_u8", w.small(UINT8, {9, 0, 255})));
        append(f, w.matrix(UINT8_CLASS, 0x02, {1, 2}, "lg", w.small(UINT8, {1, 0})));
        // int32 stored as miINT32: -7 and 2^31 - 1.
        d.clear();
        w.u32(d, uint32_t(-7));
        w.u32(d, 0x7fffffffu);
        append(f, w.matrix(INT32_CLASS, 0x04, {2, 1}, "i32", w.element(INT32, d)));

        auto r = parse(f);
        REQUIRE(r.has_value());
        CHECK_EQ(r->arrays.size(), size_t(6));
        const aff::mat_array* a = r->find("i16");
        REQUIRE(a);
        CHECK(a->cls == aff::mat_class::int16);
        CHECK((a->real == std::vector<double>{-2, 300, -32768}));
        a = r->find("sgl");
        REQUIRE(a);
        CHECK((a->real == std::vector<double>{0.5, -1.25}));
        a = r->find("x");
        REQUIRE(a);
        CHECK(a->cls == aff::mat_class::float64);
        CHECK((a->real == std::vector<double>{2.5}));
        a = r->find("dbl_u8");
        REQUIRE(a);
        CHECK(a->cls == aff::mat_class::float64);
        CHECK((a->real == std::vector<double>{9, 0, 255}));
        a = r->find("lg");
        REQUIRE(a);
        CHECK(a->logical);
        CHECK((a->real == std::vector<double>{1, 0}));
        a = r->find("i32");
        REQUIRE(a);
        CHECK(a->global);
        CHECK((a->real == std::vector<double>{-7, 2147483647.0}));
        std::vector<uint8_t> u8;
        CHECK(!aff::mat_to_u8(*a, u8).has_value());  // -7 is not a label
        CHECK(!aff::mat_to_u8(*r->find("sgl"), u8).has_value());
        CHECK(aff::mat_to_u8(*r->find("dbl_u8"), u8).has_value());
    }
}

TEST(matfile_compressed_stored_block) {
    for (bool be : {false, true}) {
        writer w{be};
        const bytes inner = gt_label_element(w);
        const bytes z = zlib_stored(inner);
        CHECK_EQ(z.size() % 2, size_t(1));  // 11 + a multiple of 8: the next element is not 8-aligned
        bytes f = w.header();
        w.u32(f, COMPRESSED);
        w.u32(f, uint32_t(z.size()));
        append(f, z);  // miCOMPRESSED is not padded
        const size_t second = f.size();
        append(f, w.matrix(UINT8_CLASS, 0, {1, 1}, "after", w.small(UINT8, {42})));
        auto r = parse(f);
        REQUIRE(r.has_value());
        CHECK_EQ(r->arrays.size(), size_t(2));
        check_gt_label(r->find("gt_label"));
        CHECK_EQ(r->find("gt_label")->offset, size_t(128));  // the compressed element's offset
        REQUIRE(r->find("after"));
        CHECK((r->find("after")->real == std::vector<double>{42}));
        CHECK_EQ(r->find("after")->offset, second);

        // A wrong adler-32 is caught (stb does not check it).
        bytes bad = f;
        bad[128 + 8 + z.size() - 1] ^= 0x01;
        auto e = parse(bad);
        REQUIRE(!e.has_value());
        CHECK(has(e.error().message, "adler-32"));
        CHECK(has(e.error().message, "byte 128"));

        // A corrupt element inside the inflated data names both offsets: the flags subelement sits at
        // byte 8 of the inflated bytes (after the miMATRIX tag).
        bytes inner_bad = inner;
        inner_bad[be ? 11 : 8] = 5;  // flags type miUINT32 (6) -> miINT32 (5)
        bytes f2 = w.header();
        const bytes z2 = zlib_stored(inner_bad);
        w.u32(f2, COMPRESSED);
        w.u32(f2, uint32_t(z2.size()));
        append(f2, z2);
        e = parse(f2);
        REQUIRE(!e.has_value());
        CHECK(has(e.error().message,
                  "MAT-file byte 8 within the data inflated from the miCOMPRESSED element at byte 128"));
        CHECK(has(e.error().message, "array flags"));
    }
}

TEST(matfile_truncated_and_corrupt) {
    const bytes f = gt_label_file(false);
    // Every cut of the file fails, except the header alone (a file with no variables).
    for (size_t n = 0; n < f.size(); ++n) {
        bytes cut(f.begin(), f.begin() + std::ptrdiff_t(n));
        auto r = parse(cut);
        if (n == 128) {
            REQUIRE(r.has_value());
            CHECK(r->arrays.empty());
            continue;
        }
        REQUIRE(!r.has_value());
        CHECK(r.error().code == aff::errc::parse_error);
        CHECK(has(r.error().message, "MAT-file byte "));
    }
    auto r = parse(bytes(f.begin(), f.begin() + 100));
    REQUIRE(!r.has_value());
    CHECK(has(r.error().message, "MAT-file byte 0"));
    CHECK(has(r.error().message, "128-byte header"));
    r = parse(bytes(f.begin(), f.end() - 9));  // inside the data: the miMATRIX tag at 128 overruns
    REQUIRE(!r.has_value());
    CHECK(has(r.error().message, "MAT-file byte 128"));
    CHECK(has(r.error().message, "truncated"));

    // Dimensions subelement (at 128 + 8 + 16 = 152) given the wrong type.
    bytes bad = f;
    bad[152] = INT16;
    r = parse(bad);
    REQUIRE(!r.has_value());
    CHECK(has(r.error().message, "MAT-file byte 152"));
    CHECK(has(r.error().message, "dimensions"));

    // Data of the wrong length for the dimensions: dims 3x3 instead of 3x2 (the second dim at 164).
    bad = f;
    bad[164] = 3;
    r = parse(bad);
    REQUIRE(!r.has_value());
    CHECK(has(r.error().message, "need 9 values"));

    // Not a MAT-file, and a v7.3 (HDF5) file.
    bad = f;
    bad[126] = 'X';
    r = parse(bad);
    REQUIRE(!r.has_value());
    CHECK(has(r.error().message, "MAT-file byte 126"));
    bad = f;
    bad[125] = 0x02;  // version 0x0200, little endian
    bad[124] = 0x00;
    r = parse(bad);
    REQUIRE(!r.has_value());
    CHECK(r.error().code == aff::errc::unsupported);
    CHECK(has(r.error().message, "7.3"));

    // A corrupt zlib stream: a stored block whose NLEN is not ~LEN.
    writer w{false};
    bytes z = zlib_stored(gt_label_element(w));
    z[5] ^= 0xff;
    bytes fz = w.header();
    w.u32(fz, COMPRESSED);
    w.u32(fz, uint32_t(z.size()));
    append(fz, z);
    r = parse(fz);
    REQUIRE(!r.has_value());
    CHECK(has(r.error().message, "MAT-file byte 128"));
    CHECK(has(r.error().message, "inflate"));
    // A truncated zlib stream inside a consistent tag.
    z = zlib_stored(gt_label_element(w));
    z.resize(z.size() - 20);
    fz = w.header();
    w.u32(fz, COMPRESSED);
    w.u32(fz, uint32_t(z.size()));
    append(fz, z);
    r = parse(fz);
    REQUIRE(!r.has_value());
    CHECK(has(r.error().message, "MAT-file byte 128"));
}

TEST(matfile_unsupported_variables_are_skipped) {
    writer w{false};
    bytes f = w.header();
    // A 1x1 struct with no fields and a 1x1 cell: listed as skipped, the label still read.
    append(f, w.matrix(STRUCT_CLASS, 0, {1, 1}, "meta", w.element(INT32, {4, 0, 0, 0})));
    append(f, w.matrix(CELL_CLASS, 0, {1, 1}, "names", {}));
    // A complex double: skipped.
    append(f, w.matrix(DOUBLE_CLASS, 0x08, {1, 1}, "z", w.element(DOUBLE, bytes(8, 0))));
    append(f, gt_label_element(w));
    auto r = parse(f);
    REQUIRE(r.has_value());
    CHECK_EQ(r->arrays.size(), size_t(1));
    check_gt_label(r->find("gt_label"));
    REQUIRE(r->skipped.size() == 3);
    CHECK_EQ(r->skipped[0].name, std::string("meta"));
    CHECK(has(r->skipped[0].reason, "struct"));
    CHECK_EQ(r->skipped[1].name, std::string("names"));
    CHECK(has(r->skipped[1].reason, "cell"));
    CHECK(has(r->skipped[2].reason, "complex"));

    // `only`: the other numeric variables are walked but not decoded.
    append(f, w.matrix(UINT8_CLASS, 0, {1, 1}, "other", w.small(UINT8, {3})));
    aff::mat_parse_options o;
    o.only = "gt_label";
    r = parse(f, o);
    REQUIRE(r.has_value());
    CHECK_EQ(r->arrays.size(), size_t(1));
    check_gt_label(r->find("gt_label"));
    CHECK(r->find("other") == nullptr);

    // max_elements refuses big arrays before allocating them.
    o.only.clear();
    o.max_elements = 5;
    r = parse(gt_label_file(false), o);
    REQUIRE(!r.has_value());
    CHECK(r.error().code == aff::errc::invalid_argument);
}

AFF_TEST_MAIN()
