// Tests of dataset.h (one-line JSON for samples and predictions, COCO RLE objects) and image.h
// (PNG mask encoding/decoding in memory).
//
// The line format (docs/formats.md, version 1): a sample has id, image, width, height, optional
// instruction/object/part/affordance/split, and gt {masks: [COCO RLE object | PNG path], boxes:
// [[x1,y1,x2,y2]], points: [[x,y]], heatmap: path}; unknown top-level fields are kept verbatim. A
// prediction has id, optional response, coords ("original" | "model840"), masks (COCO RLE objects)
// and items [{bbox_2d, point_2d, affordance}].
#include "aff/dataset.h"

#include <cstdint>
#include <string>
#include <vector>

#include "aff/image.h"
#include "check.h"

namespace {

// ---- a minimal PNG writer for grey images of 8 or 16 bits (stb_image_write has no 16-bit output):
// zlib "stored" blocks, CRC-32 and Adler-32 written out by hand (PNG spec, RFC 1950/1951).
uint32_t crc32(const uint8_t* p, size_t n, uint32_t crc = 0xffffffffu) {
    for (size_t i = 0; i < n; ++i) {
        crc ^= p[i];
        for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
    }
    return crc;
}

void put32(std::vector<uint8_t>& v, uint32_t x) {
    for (int s = 24; s >= 0; s -= 8) v.push_back(uint8_t(x >> s));
}

void chunk(std::vector<uint8_t>& png, const char* type, const std::vector<uint8_t>& data) {
    put32(png, uint32_t(data.size()));
    std::vector<uint8_t> body(type, type + 4);
    body.insert(body.end(), data.begin(), data.end());
    png.insert(png.end(), body.begin(), body.end());
    put32(png, crc32(body.data(), body.size()) ^ 0xffffffffu);
}

// Grey PNG, `bits` 8 or 16, samples row-major (16-bit samples written big-endian).
std::vector<uint8_t> grey_png(int w, int h, int bits, const std::vector<uint16_t>& samples) {
    std::vector<uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    std::vector<uint8_t> ihdr;
    put32(ihdr, uint32_t(w));
    put32(ihdr, uint32_t(h));
    ihdr.push_back(uint8_t(bits));
    ihdr.push_back(0);  // colour type 0: grey
    ihdr.push_back(0);  // deflate
    ihdr.push_back(0);  // filter method 0
    ihdr.push_back(0);  // no interlace
    chunk(png, "IHDR", ihdr);
    std::vector<uint8_t> raw;
    for (int y = 0; y < h; ++y) {
        raw.push_back(0);  // filter type None
        for (int x = 0; x < w; ++x) {
            const uint16_t v = samples[size_t(y) * size_t(w) + size_t(x)];
            if (bits == 16) raw.push_back(uint8_t(v >> 8));
            raw.push_back(uint8_t(v & 0xff));
        }
    }
    std::vector<uint8_t> z = {0x78, 0x01, 0x01};  // zlib header; one final stored block
    z.push_back(uint8_t(raw.size() & 0xff));
    z.push_back(uint8_t(raw.size() >> 8));
    z.push_back(uint8_t(~raw.size() & 0xff));
    z.push_back(uint8_t((~raw.size() >> 8) & 0xff));
    z.insert(z.end(), raw.begin(), raw.end());
    uint32_t a = 1, b = 0;
    for (uint8_t c : raw) {
        a = (a + c) % 65521u;
        b = (b + a) % 65521u;
    }
    put32(z, (b << 16) | a);
    chunk(png, "IDAT", z);
    chunk(png, "IEND", {});
    return png;
}

const char* good_sample =
    R"({"id": "s1", "image": "images/knife.jpg", "width": 4, "height": 3,)"
    R"( "instruction": "Where would you hold this knife?", "object": "knife", "part": "handle",)"
    R"( "affordance": "hold", "split": "test",)"
    R"( "gt": {"masks": [{"size": [3, 4], "counts": "32103"}, {"size": [3, 4], "counts": [3, 2, 1, 2, 4]},)"
    R"( "masks/knife-handle.png"], "boxes": [[1, 0, 2, 1]], "points": [[1.5, 0.5]], "heatmap": "heat/knife.png"},)"
    R"( "source": "reasonaff", "meta": {"k": [1, 2]}})";

const char* good_prediction =
    R"({"id": "s1", "response": "<think>a</think><rethink>b</rethink><answer>[]</answer>",)"
    R"( "coords": "model840", "masks": [{"size": [3, 4], "counts": "32103"}, {"size": [3, 4], "counts": [12]}],)"
    R"( "items": [{"bbox_2d": [105, 105, 205, 205], "point_2d": [160, 160], "affordance": "hold"}],)"
    R"( "model": "affordance-r1-7b"})";

const std::vector<uint32_t> table_counts = {3, 2, 1, 2, 4};  // coco-rle.md, the 3x4 row

bool starts_with(const std::string& s, const std::string& p) { return s.compare(0, p.size(), p) == 0; }

void check_same_sample(const aff::sample& a, const aff::sample& b) {
    CHECK_EQ(a.id, b.id);
    CHECK_EQ(a.image, b.image);
    CHECK_EQ(a.width, b.width);
    CHECK_EQ(a.height, b.height);
    CHECK_EQ(a.instruction, b.instruction);
    CHECK_EQ(a.object, b.object);
    CHECK_EQ(a.part, b.part);
    CHECK_EQ(a.affordance, b.affordance);
    CHECK_EQ(a.split, b.split);
    REQUIRE(a.gt_masks.size() == b.gt_masks.size());
    for (size_t i = 0; i < a.gt_masks.size(); ++i) {
        CHECK_EQ(a.gt_masks[i].inline_rle.has_value(), b.gt_masks[i].inline_rle.has_value());
        if (a.gt_masks[i].inline_rle && b.gt_masks[i].inline_rle) CHECK(*a.gt_masks[i].inline_rle == *b.gt_masks[i].inline_rle);
        CHECK_EQ(a.gt_masks[i].png_path, b.gt_masks[i].png_path);
    }
    CHECK(a.gt_boxes == b.gt_boxes);
    CHECK(a.gt_points == b.gt_points);
    CHECK_EQ(a.gt_heatmap, b.gt_heatmap);
}

}  // namespace

TEST(dataset_sample_parse_good) {
    auto r = aff::sample_parse(good_sample);
    REQUIRE(r);
    const aff::sample& s = r.value();
    CHECK_EQ(s.id, std::string("s1"));
    CHECK_EQ(s.image, std::string("images/knife.jpg"));
    CHECK_EQ(s.width, 4);
    CHECK_EQ(s.height, 3);
    CHECK_EQ(s.instruction, std::string("Where would you hold this knife?"));
    CHECK_EQ(s.object, std::string("knife"));
    CHECK_EQ(s.part, std::string("handle"));
    CHECK_EQ(s.affordance, std::string("hold"));
    CHECK_EQ(s.split, std::string("test"));
    REQUIRE(s.gt_masks.size() == 3);
    // an RLE with a compressed string
    REQUIRE(s.gt_masks[0].inline_rle.has_value());
    CHECK(s.gt_masks[0].inline_rle->counts == table_counts);
    CHECK_EQ(s.gt_masks[0].inline_rle->height, 3);
    CHECK_EQ(s.gt_masks[0].inline_rle->width, 4);
    // the same RLE as a list of ints
    REQUIRE(s.gt_masks[1].inline_rle.has_value());
    CHECK(*s.gt_masks[1].inline_rle == *s.gt_masks[0].inline_rle);
    // a PNG path
    CHECK(!s.gt_masks[2].inline_rle.has_value());
    CHECK_EQ(s.gt_masks[2].png_path, std::string("masks/knife-handle.png"));
    REQUIRE(s.gt_boxes.size() == 1);
    CHECK(s.gt_boxes[0] == (aff::box{1, 0, 2, 1}));
    REQUIRE(s.gt_points.size() == 1);
    CHECK(s.gt_points[0] == (aff::point{1.5, 0.5}));
    CHECK_EQ(s.gt_heatmap, std::string("heat/knife.png"));
    // unknown top-level fields are kept
    CHECK(s.extra_json.find("\"source\"") != std::string::npos);
    CHECK(s.extra_json.find("reasonaff") != std::string::npos);
    CHECK(s.extra_json.find("\"meta\"") != std::string::npos);
    CHECK(s.extra_json.find("\"id\"") == std::string::npos);
}

TEST(dataset_sample_minimal) {
    auto r = aff::sample_parse(R"({"id": "m", "image": "a.png", "width": 10, "height": 20})");
    REQUIRE(r);
    CHECK_EQ(r->id, std::string("m"));
    CHECK(r->gt_masks.empty());
    CHECK(r->gt_boxes.empty());
    CHECK(r->gt_heatmap.empty());
    CHECK(r->extra_json.empty());
}

TEST(dataset_sample_rules_from_formats_md) {
    // docs/formats.md: an integer id is read as its decimal text; CRLF line ends are accepted;
    // width/height are positive integers; every mask must have the sample's size.
    auto a = aff::sample_parse(R"({"id": 42, "image": "a.png", "width": 4, "height": 3})");
    REQUIRE(a);
    CHECK_EQ(a->id, std::string("42"));
    auto p = aff::prediction_parse(R"({"id": 7, "masks": []})");
    REQUIRE(p);
    CHECK_EQ(p->id, std::string("7"));
    auto crlf = aff::sample_parse(std::string(R"({"id": "c", "image": "a.png", "width": 4, "height": 3})") + "\r");
    REQUIRE(crlf);
    CHECK_EQ(crlf->id, std::string("c"));
    auto zero = aff::sample_parse(R"({"id": "z", "image": "a.png", "width": 0, "height": 3})");
    REQUIRE(!zero);
    CHECK_EQ(zero.error().field, std::string("width"));
    auto neg = aff::sample_parse(R"({"id": "z", "image": "a.png", "width": 4, "height": -3})");
    REQUIRE(!neg);
    CHECK_EQ(neg.error().field, std::string("height"));
    // A valid 4 x 3 RLE (size [H, W] = [4, 3]) on a sample of width 4, height 3 ([H, W] = [3, 4]).
    auto size = aff::sample_parse(
        R"({"id": "s", "image": "a.png", "width": 4, "height": 3, "gt": {"masks": [{"size": [4, 3], "counts": "32103"}]}})");
    REQUIRE(!size);
    CHECK_EQ(size.error().code, aff::errc::size_mismatch);
    CHECK(starts_with(size.error().field, "gt.masks[0]"));
}

TEST(dataset_sample_roundtrip) {
    auto r = aff::sample_parse(good_sample);
    REQUIRE(r);
    const std::string text = aff::sample_to_json(r.value());
    CHECK(text.find('\n') == std::string::npos);  // one line
    auto back = aff::sample_parse(text);
    REQUIRE(back);
    check_same_sample(r.value(), back.value());
    CHECK(back->extra_json.find("reasonaff") != std::string::npos);
    CHECK_EQ(aff::sample_to_json(back.value()), text);  // stable
}

TEST(dataset_sample_roundtrip_from_struct) {
    aff::sample s;
    s.id = "built";
    s.image = "dir/img 1.jpg";
    s.width = 44;
    s.height = 1;
    s.instruction = "quote \" backslash \\ tab \t unicode \xc3\xa9";
    aff::mask_ref m;
    aff::rle r;
    r.height = 1;
    r.width = 44;
    r.counts = {0, 44};  // compressed "0\1": contains a backslash that JSON must escape
    m.inline_rle = r;
    s.gt_masks.push_back(m);
    s.gt_boxes.push_back({0, 0, 43, 0});
    s.gt_points.push_back({21, 0});
    CHECK_EQ(aff::rle_to_string(r), std::string("0\\1"));
    auto back = aff::sample_parse(aff::sample_to_json(s));
    REQUIRE(back);
    check_same_sample(s, back.value());
}

TEST(dataset_prediction_parse_good) {
    auto r = aff::prediction_parse(good_prediction);
    REQUIRE(r);
    const aff::prediction& p = r.value();
    CHECK_EQ(p.id, std::string("s1"));
    REQUIRE(p.response.has_value());
    CHECK_EQ(*p.response, std::string("<think>a</think><rethink>b</rethink><answer>[]</answer>"));
    CHECK(p.coords == aff::coord_space::model840);
    CHECK(p.has_masks);
    REQUIRE(p.masks.size() == 2);
    CHECK(p.masks[0].counts == table_counts);
    CHECK(p.masks[1].counts == (std::vector<uint32_t>{12}));
    CHECK_EQ(p.masks[1].height, 3);
    CHECK_EQ(p.masks[1].width, 4);
    REQUIRE(p.items.size() == 1);
    REQUIRE(p.items[0].bbox.has_value());
    CHECK(*p.items[0].bbox == (aff::box{105, 105, 205, 205}));
    REQUIRE(p.items[0].point.has_value());
    CHECK(*p.items[0].point == (aff::point{160, 160}));
    CHECK_EQ(p.items[0].affordance, std::string("hold"));
    CHECK(p.extra_json.find("affordance-r1-7b") != std::string::npos);
}

TEST(dataset_prediction_defaults) {
    auto r = aff::prediction_parse(R"({"id": "a", "response": "no answer"})");
    REQUIRE(r);
    CHECK(!r->has_masks);
    CHECK(r->masks.empty());
    CHECK(r->coords == aff::coord_space::original);
    auto o = aff::prediction_parse(R"({"id": "a", "coords": "original", "masks": []})");
    REQUIRE(o);
    CHECK(o->coords == aff::coord_space::original);
    CHECK(o->has_masks);  // an explicit empty list is a prediction of nothing
    CHECK(o->masks.empty());
    CHECK(!o->response.has_value());
    CHECK_EQ(std::string(aff::coord_space_name(aff::coord_space::original)), std::string("original"));
    CHECK_EQ(std::string(aff::coord_space_name(aff::coord_space::model840)), std::string("model840"));
}

TEST(dataset_prediction_roundtrip) {
    auto r = aff::prediction_parse(good_prediction);
    REQUIRE(r);
    const std::string text = aff::prediction_to_json(r.value());
    CHECK(text.find('\n') == std::string::npos);
    auto back = aff::prediction_parse(text);
    REQUIRE(back);
    const aff::prediction& a = r.value();
    const aff::prediction& b = back.value();
    CHECK_EQ(a.id, b.id);
    CHECK(a.response == b.response);
    CHECK(a.coords == b.coords);
    CHECK_EQ(a.has_masks, b.has_masks);
    CHECK(a.masks == b.masks);
    REQUIRE(b.items.size() == 1);
    CHECK(b.items[0].bbox == a.items[0].bbox);
    CHECK(b.items[0].point == a.items[0].point);
    CHECK_EQ(b.items[0].affordance, a.items[0].affordance);
    CHECK(b.extra_json.find("affordance-r1-7b") != std::string::npos);
    CHECK_EQ(aff::prediction_to_json(b), text);
    // has_masks = false survives too (no masks key written back)
    auto nm = aff::prediction_parse(R"({"id": "a", "response": "x"})");
    REQUIRE(nm);
    auto nm2 = aff::prediction_parse(aff::prediction_to_json(nm.value()));
    REQUIRE(nm2);
    CHECK(!nm2->has_masks);
}

TEST(dataset_malformed_json) {
    const std::string lines[] = {
        R"({"id": "a", "image": })",  // value missing
        R"({"id": "a")",              // truncated
        R"({id: "a"})",               // unquoted key
        "",                           // empty line
        R"({"id": "a"} trailing)",
    };
    for (const std::string& line : lines) {
        auto s = aff::sample_parse(line);
        REQUIRE(!s);
        CHECK_EQ(s.error().code, aff::errc::parse_error);
        CHECK(s.error().column >= 0);
        CHECK(s.error().column <= int64_t(line.size()));
        CHECK(!s.error().message.empty());
        auto p = aff::prediction_parse(line);
        REQUIRE(!p);
        CHECK_EQ(p.error().code, aff::errc::parse_error);
        CHECK(p.error().column >= 0);
    }
    // The column is the 0-based byte offset of the offending byte: the '}' at offset 21 here
    // ({"id": "a", "image": } has '{' at 0 and ':' at 19); a truncated line fails at its end.
    auto s = aff::sample_parse(R"({"id": "a", "image": })");
    REQUIRE(!s);
    CHECK_EQ(s.error().column, int64_t(21));
    auto t = aff::prediction_parse(R"({"id": "a")");
    REQUIRE(!t);
    CHECK_EQ(t.error().column, int64_t(10));
    // Not an object at all.
    auto arr = aff::sample_parse("[1, 2]");
    REQUIRE(!arr);
    CHECK(arr.error().code == aff::errc::wrong_type || arr.error().code == aff::errc::parse_error);
}

TEST(dataset_missing_id) {
    auto s = aff::sample_parse(R"({"image": "a.jpg", "width": 4, "height": 3})");
    REQUIRE(!s);
    CHECK_EQ(s.error().code, aff::errc::missing_field);
    CHECK_EQ(s.error().field, std::string("id"));
    auto p = aff::prediction_parse(R"({"response": "x", "coords": "original"})");
    REQUIRE(!p);
    CHECK_EQ(p.error().code, aff::errc::missing_field);
    CHECK_EQ(p.error().field, std::string("id"));
    auto w = aff::sample_parse(R"({"id": "a", "image": "a.jpg", "height": 3})");
    REQUIRE(!w);
    CHECK_EQ(w.error().code, aff::errc::missing_field);
    CHECK_EQ(w.error().field, std::string("width"));
}

TEST(dataset_wrong_type) {
    auto a = aff::sample_parse(R"({"id": "a", "image": "a.jpg", "width": "4", "height": 3})");
    REQUIRE(!a);
    CHECK_EQ(a.error().code, aff::errc::wrong_type);
    CHECK_EQ(a.error().field, std::string("width"));
    auto b = aff::sample_parse(R"({"id": "a", "image": 12, "width": 4, "height": 3})");
    REQUIRE(!b);
    CHECK_EQ(b.error().code, aff::errc::wrong_type);
    CHECK_EQ(b.error().field, std::string("image"));
    auto c = aff::sample_parse(R"({"id": ["a"], "image": "a.jpg", "width": 4, "height": 3})");
    REQUIRE(!c);
    CHECK_EQ(c.error().code, aff::errc::wrong_type);
    CHECK_EQ(c.error().field, std::string("id"));
    auto d = aff::sample_parse(R"({"id": "a", "image": "a.jpg", "width": 4, "height": 3, "gt": {"boxes": [[1, 2, 3]]}})");
    REQUIRE(!d);
    CHECK_EQ(d.error().code, aff::errc::wrong_type);
    CHECK(starts_with(d.error().field, "gt.boxes[0]"));
    auto e = aff::prediction_parse(R"({"id": "a", "response": 5})");
    REQUIRE(!e);
    CHECK_EQ(e.error().code, aff::errc::wrong_type);
    CHECK_EQ(e.error().field, std::string("response"));
    auto f = aff::prediction_parse(R"({"id": "a", "masks": {"size": [3, 4], "counts": "32103"}})");
    REQUIRE(!f);
    CHECK_EQ(f.error().code, aff::errc::wrong_type);
    CHECK_EQ(f.error().field, std::string("masks"));
    auto g = aff::prediction_parse(R"({"id": "a", "masks": [{"size": [3, 4], "counts": 12}]})");
    REQUIRE(!g);
    CHECK_EQ(g.error().code, aff::errc::wrong_type);
    CHECK(starts_with(g.error().field, "masks[0]"));
    auto h = aff::prediction_parse(R"({"id": "a", "items": [{"bbox_2d": [1, 2, 3, "4"]}]})");
    REQUIRE(!h);
    CHECK_EQ(h.error().code, aff::errc::wrong_type);
    CHECK(starts_with(h.error().field, "items[0].bbox_2d"));
}

TEST(dataset_invalid_rle) {
    // "3210" decodes to 3 2 1 2 (sum 8) but the size says 3 x 4 = 12.
    auto a = aff::prediction_parse(R"({"id": "a", "masks": [{"size": [3, 4], "counts": "3210"}]})");
    REQUIRE(!a);
    CHECK_EQ(a.error().code, aff::errc::invalid_rle);
    CHECK(starts_with(a.error().field, "masks[0]"));
    auto b = aff::prediction_parse(
        R"({"id": "a", "masks": [{"size": [3, 4], "counts": "32103"}, {"size": [3, 4], "counts": [3, 2, 1, 2]}]})");
    REQUIRE(!b);
    CHECK_EQ(b.error().code, aff::errc::invalid_rle);
    CHECK(starts_with(b.error().field, "masks[1]"));
    auto c = aff::prediction_parse(R"({"id": "a", "masks": [{"size": [2, 2], "counts": [3, -1, 2]}]})");
    REQUIRE(!c);
    CHECK_EQ(c.error().code, aff::errc::invalid_rle);
    CHECK(starts_with(c.error().field, "masks[0]"));
    auto d = aff::prediction_parse(R"({"id": "a", "masks": [{"size": [7, 1], "counts": "23 1N"}]})");
    REQUIRE(!d);
    CHECK_EQ(d.error().code, aff::errc::invalid_rle);
    auto e = aff::sample_parse(
        R"({"id": "a", "image": "a.jpg", "width": 4, "height": 3, "gt": {"masks": ["m.png", {"size": [3, 4], "counts": "3210"}]}})");
    REQUIRE(!e);
    CHECK_EQ(e.error().code, aff::errc::invalid_rle);
    CHECK(starts_with(e.error().field, "gt.masks[1]"));
}

TEST(dataset_bad_coords) {
    for (const char* c : {"sam1024", "Original", "model", "840"}) {
        auto r = aff::prediction_parse(std::string(R"({"id": "a", "coords": ")") + c + "\"}");
        CHECK(!r);
        if (!r) {
            CHECK(r.error().code != aff::errc::ok);
            CHECK_EQ(r.error().field, std::string("coords"));
        }
    }
    auto n = aff::prediction_parse(R"({"id": "a", "coords": 840})");
    REQUIRE(!n);
    CHECK_EQ(n.error().code, aff::errc::wrong_type);
    CHECK_EQ(n.error().field, std::string("coords"));
}

TEST(dataset_rle_json) {
    aff::rle r;
    r.height = 3;
    r.width = 4;
    r.counts = table_counts;
    const std::string text = aff::rle_to_json(r);
    CHECK(text.find("\"32103\"") != std::string::npos);
    CHECK(text.find("\"size\"") != std::string::npos);
    auto back = aff::rle_parse_json(text);
    REQUIRE(back);
    CHECK(back.value() == r);
    auto list = aff::rle_parse_json(R"({"size": [3, 4], "counts": [3, 2, 1, 2, 4]})");
    REQUIRE(list);
    CHECK(list.value() == r);
    // A counts string holding a backslash survives JSON escaping: 44 zeros in a 44 x 1 mask is "\1".
    aff::rle z;
    z.height = 44;
    z.width = 1;
    z.counts = {44};
    CHECK_EQ(aff::rle_to_string(z), std::string("\\1"));
    auto zb = aff::rle_parse_json(aff::rle_to_json(z));
    REQUIRE(zb);
    CHECK(zb.value() == z);
    auto esc = aff::rle_parse_json(R"({"size": [44, 1], "counts": "\\1"})");
    REQUIRE(esc);
    CHECK(esc.value() == z);
    // errors
    auto bad = aff::rle_parse_json(R"({"size": [3, 4], "counts": "3210"})");
    REQUIRE(!bad);
    CHECK_EQ(bad.error().code, aff::errc::invalid_rle);
    auto nosize = aff::rle_parse_json(R"({"counts": "32103"})");
    REQUIRE(!nosize);
    CHECK_EQ(nosize.error().code, aff::errc::missing_field);
    auto nocounts = aff::rle_parse_json(R"({"size": [3, 4]})");
    REQUIRE(!nocounts);
    CHECK_EQ(nocounts.error().code, aff::errc::missing_field);
    auto syntax = aff::rle_parse_json(R"({"size": [3, 4], "counts": )");
    REQUIRE(!syntax);
    CHECK_EQ(syntax.error().code, aff::errc::parse_error);
}

// ---- image.h ----

TEST(image_png_mask_roundtrip) {
    aff::mask m(5, 3);
    m.span().set(0, 0, 1);
    m.span().set(4, 2, 1);
    m.span().set(2, 1, 200);  // any non-zero byte is foreground
    const std::vector<uint8_t> png = aff::png_encode_mask(m.view());
    REQUIRE(png.size() > 8);
    const uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    for (int i = 0; i < 8; ++i) CHECK_EQ(int(png[size_t(i)]), int(sig[i]));
    auto ext = aff::image_probe(png.data(), png.size());
    REQUIRE(ext);
    CHECK(ext.value() == (aff::extent{5, 3}));
    auto back = aff::image_decode_mask(png.data(), png.size());
    REQUIRE(back);
    CHECK_EQ(back->width(), 5);
    CHECK_EQ(back->height(), 3);
    for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 5; ++x) {
            const int expect = m.view().at(x, y) ? 1 : 0;
            CHECK_EQ(int(back->view().row(y)[x]), expect);  // decoded masks are 0/1
        }
    // As a heat map the same file reads 0 / 255 (foreground is written as 255).
    auto heat = aff::image_decode_heatmap(png.data(), png.size());
    REQUIRE(heat);
    CHECK_EQ(heat->width, 5);
    CHECK_EQ(heat->height, 3);
    CHECK_EQ(heat->at(0, 0), 255.0);
    CHECK_EQ(heat->at(2, 1), 255.0);
    CHECK_EQ(heat->at(1, 0), 0.0);
}

TEST(image_png_rgb_grey_levels) {
    // Grey RGB pixels (v, v, v) convert to grey v; mask foreground is any non-zero grey.
    const uint8_t rgb[] = {0, 0, 0, 100, 100, 100, 255, 255, 255,  //
                           7, 7, 7, 0, 0, 0, 30, 30, 30};
    const std::vector<uint8_t> png = aff::png_encode_rgb(rgb, 3, 2);
    auto ext = aff::image_probe(png.data(), png.size());
    REQUIRE(ext);
    CHECK(ext.value() == (aff::extent{3, 2}));
    auto heat = aff::image_decode_heatmap(png.data(), png.size());
    REQUIRE(heat);
    CHECK_NEAR(heat->at(0, 0), 0.0, 1.0);
    CHECK_NEAR(heat->at(1, 0), 100.0, 1.0);
    CHECK_NEAR(heat->at(2, 0), 255.0, 1.0);
    CHECK_NEAR(heat->at(2, 1), 30.0, 1.0);
    auto m = aff::image_decode_mask(png.data(), png.size());
    REQUIRE(m);
    CHECK(!m->view().at(0, 0));
    CHECK(m->view().at(1, 0));
    CHECK(m->view().at(0, 1));
    CHECK(!m->view().at(1, 1));
    CHECK(m->view().at(2, 1));
}

TEST(image_grey_levels_8_bit) {
    // Any non-zero grey level is foreground, even 1; heat maps keep the levels.
    const std::vector<uint8_t> png = grey_png(4, 1, 8, {0, 1, 128, 255});
    auto ext = aff::image_probe(png.data(), png.size());
    REQUIRE(ext);
    CHECK(ext.value() == (aff::extent{4, 1}));
    auto m = aff::image_decode_mask(png.data(), png.size());
    REQUIRE(m);
    CHECK_EQ(int(m->view().row(0)[0]), 0);
    CHECK_EQ(int(m->view().row(0)[1]), 1);
    CHECK_EQ(int(m->view().row(0)[2]), 1);
    CHECK_EQ(int(m->view().row(0)[3]), 1);
    auto h = aff::image_decode_heatmap(png.data(), png.size());
    REQUIRE(h);
    CHECK_EQ(h->at(1, 0), 1.0);
    CHECK_EQ(h->at(2, 0), 128.0);
    CHECK_EQ(h->at(3, 0), 255.0);
}

TEST(image_grey_levels_16_bit) {
    // 16-bit label PNGs (foreground stored as 1, or as an instance id) are common. image.h: masks
    // take any non-zero grey level as foreground; heat maps scale 16-bit to 0..255 (v * 255 / 65535).
    const std::vector<uint8_t> png = grey_png(4, 1, 16, {0, 1, 300, 65535});
    auto ext = aff::image_probe(png.data(), png.size());
    REQUIRE(ext);
    CHECK(ext.value() == (aff::extent{4, 1}));
    auto h = aff::image_decode_heatmap(png.data(), png.size());
    REQUIRE(h);
    CHECK_NEAR(h->at(0, 0), 0.0, 1e-9);
    CHECK_NEAR(h->at(1, 0), 255.0 / 65535.0, 1e-9);
    CHECK_NEAR(h->at(2, 0), 300.0 * 255.0 / 65535.0, 1e-9);
    CHECK_NEAR(h->at(3, 0), 255.0, 1e-9);
    auto m = aff::image_decode_mask(png.data(), png.size());
    REQUIRE(m);
    CHECK_EQ(int(m->view().row(0)[0]), 0);
    CHECK_EQ(int(m->view().row(0)[1]), 1);  // grey level 1 of 65535 is still foreground
    CHECK_EQ(int(m->view().row(0)[2]), 1);
    CHECK_EQ(int(m->view().row(0)[3]), 1);
}

TEST(image_corrupt_bytes) {
    const std::string junk = "this is not an image at all, just some text bytes";
    const auto* jb = reinterpret_cast<const uint8_t*>(junk.data());
    CHECK(!aff::image_probe(jb, junk.size()));
    CHECK(!aff::image_decode_mask(jb, junk.size()));
    CHECK(!aff::image_decode_heatmap(jb, junk.size()));
    CHECK(!aff::image_decode_mask(nullptr, 0));
    CHECK(!aff::image_probe(nullptr, 0));
    // A real PNG cut short: the signature alone, and half of the file.
    aff::mask m(16, 16, 1);
    std::vector<uint8_t> png = aff::png_encode_mask(m.view());
    REQUIRE(png.size() > 40);
    CHECK(!aff::image_probe(png.data(), 8));
    CHECK(!aff::image_decode_mask(png.data(), 8));
    CHECK(!aff::image_decode_mask(png.data(), png.size() / 2));
    auto e = aff::image_decode_mask(jb, junk.size());
    REQUIRE(!e);
    CHECK(e.error().code != aff::errc::ok);
    CHECK(!e.error().message.empty());
}

AFF_TEST_MAIN()

TEST(dataset_rle_json_error_wording) {
    // Issue 11: a size of [2e9, 2e9] is "too large", not "not non-negative integers"; a count of 2^64 - 1
    // is shown as itself, not as -1; a parse error quotes at most 40 characters of a long token.
    auto big = aff::rle_parse_json(R"({"size": [2e9, 2e9], "counts": "0"})");
    REQUIRE(!big);
    CHECK(big.error().message.find("too large") != std::string::npos);
    CHECK(big.error().message.find("non-negative") == std::string::npos);
    auto neg = aff::rle_parse_json(R"({"size": [-2, 2], "counts": "0"})");
    REQUIRE(!neg);
    CHECK(neg.error().message.find("non-negative integers") != std::string::npos);
    auto u64 = aff::rle_parse_json(R"({"size": [2, 2], "counts": [18446744073709551615]})");
    REQUIRE(!u64);
    CHECK(u64.error().message.find("18446744073709551615") != std::string::npos);
    CHECK(u64.error().message.find("-1") == std::string::npos);
    const std::string counts(250, '5');
    auto cut = aff::rle_parse_json(R"({"size": [2, 2], "counts": ")" + counts);
    REQUIRE(!cut);
    CHECK(cut.error().code == aff::errc::parse_error);
    CHECK(cut.error().message.find(std::string(41, '5')) == std::string::npos);
    CHECK(cut.error().message.find("...") != std::string::npos);
    CHECK(cut.error().message.size() < 200);
}
