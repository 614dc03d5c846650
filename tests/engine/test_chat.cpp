// engine.chat: base64 (RFC 4648 vectors), data URLs, the chat-completions request (parsed back),
// response extraction and its strict errors.
#include <string>
#include <vector>

#include "../../engine/src/json_lite.h"  // private to the engine: used here only to read requests back
#include "aff/chat.h"
#include "check.h"

using aff::detail::jnode;
using aff::detail::json_doc;
using aff::detail::jtype;

namespace {
std::vector<uint8_t> bytes_of(const std::string& s) {
    return std::vector<uint8_t>(s.begin(), s.end());
}
std::string str(const json_doc& d, const jnode* n) {
    return n && n->type == jtype::string ? std::string(d.str(*n)) : "<none>";
}
const jnode* child(const json_doc& d, const jnode& arr, size_t i) {
    const jnode* out = nullptr;
    size_t k = 0;
    d.for_each(arr, [&](const jnode& c) {
        if (k++ == i) out = &c;
    });
    return out;
}
}  // namespace

TEST(base64_rfc4648_vectors) {
    // ref: RFC 4648 section 10.
    const char* const plain[] = {"", "f", "fo", "foo", "foob", "fooba", "foobar"};
    const char* const enc[] = {"", "Zg==", "Zm8=", "Zm9v", "Zm9vYg==", "Zm9vYmE=", "Zm9vYmFy"};
    for (int i = 0; i < 7; ++i) {
        CHECK_EQ(aff::base64_encode(bytes_of(plain[i])), std::string(enc[i]));
        auto d = aff::base64_decode(enc[i]);
        CHECK(d.has_value());
        if (d) CHECK(d.value() == bytes_of(plain[i]));
    }
    // High bytes use '+' and '/': 0xFB 0xFF 0xBF -> "+/+/".
    CHECK_EQ(aff::base64_encode(std::vector<uint8_t>{0xFB, 0xFF, 0xBF}), std::string("+/+/"));
    // All 256 byte values round-trip.
    std::vector<uint8_t> all(256);
    for (int i = 0; i < 256; ++i) all[size_t(i)] = uint8_t(i);
    for (size_t n = 0; n <= 256; n += 37) {
        std::vector<uint8_t> part(all.begin(), all.begin() + long(n));
        auto d = aff::base64_decode(aff::base64_encode(part));
        CHECK(d.has_value() && d.value() == part);
    }
}

TEST(base64_decode_is_strict) {
    auto len = aff::base64_decode("Zg=");
    CHECK(!len.has_value());
    auto bits = aff::base64_decode("Zh==");  // 'h' leaves non-zero bits before the padding
    CHECK(!bits.has_value());
    if (!bits) CHECK_EQ(bits.error().column, int64_t(1));
    auto chr = aff::base64_decode("Zm9v!m9v");
    CHECK(!chr.has_value());
    if (!chr) {
        CHECK_EQ(chr.error().column, int64_t(4));
        CHECK(chr.error().code == aff::errc::parse_error);
    }
    CHECK(!aff::base64_decode("Zg==Zg==").has_value());  // padding in the middle
    CHECK(!aff::base64_decode("Zm9v\nZm9v").has_value());
}

TEST(data_url_roundtrip) {
    const std::vector<uint8_t> png = {0x89, 'P', 'N', 'G', 0, 1, 2};
    const std::string url = aff::data_url_make("image/png", png);
    CHECK_EQ(url.substr(0, 22), std::string("data:image/png;base64,"));
    auto p = aff::data_url_parse(url);
    CHECK(p.has_value());
    if (p) {
        CHECK_EQ(p->mime, std::string("image/png"));
        CHECK(p->bytes == png);
    }
    CHECK(!aff::data_url_parse("http://x/y.png").has_value());
    CHECK(!aff::data_url_parse("data:image/png,abc").has_value());
    auto bad = aff::data_url_parse("data:image/png;base64,Zm9v!m9v");
    CHECK(!bad.has_value());
    if (!bad) CHECK_EQ(bad.error().column, int64_t(22 + 4));
}

TEST(request_structure_parses_back) {
    aff::chat_request rq;
    rq.model = "affordance-r1";
    rq.system = "You are a helpful assistant.";
    rq.image_urls = {aff::data_url_make("image/png", {1, 2, 3})};
    rq.text = "Please answer \"where\" with\nbboxs\tand points. \xC3\xA9";
    rq.temperature = 0.7;
    rq.max_tokens = 1024;
    auto body = aff::chat_request_json(rq);
    CHECK(body.has_value());
    if (!body) return;
    json_doc d;
    CHECK(aff::detail::json_lite_parse(body.value(), d));
    const jnode& root = d.root();
    CHECK(root.type == jtype::object);
    CHECK_EQ(str(d, d.find(root, "model")), std::string("affordance-r1"));
    const jnode* t = d.find(root, "temperature");
    CHECK(t && t->type == jtype::number && t->d == 0.7);
    const jnode* mt = d.find(root, "max_tokens");
    CHECK(mt && mt->type == jtype::integer && mt->i == 1024);
    CHECK(d.find(root, "n") == nullptr);  // n == 1 is not written
    CHECK(d.find(root, "seed") == nullptr);
    const jnode* msgs = d.find(root, "messages");
    CHECK(msgs && msgs->type == jtype::array && msgs->count == 2);
    if (!msgs || msgs->count != 2) return;
    const jnode* sys = child(d, *msgs, 0);
    CHECK_EQ(str(d, d.find(*sys, "role")), std::string("system"));
    CHECK_EQ(str(d, d.find(*sys, "content")), rq.system);
    const jnode* user = child(d, *msgs, 1);
    CHECK_EQ(str(d, d.find(*user, "role")), std::string("user"));
    const jnode* content = d.find(*user, "content");
    CHECK(content && content->type == jtype::array && content->count == 2);
    if (!content || content->count != 2) return;
    const jnode* img = child(d, *content, 0);
    CHECK_EQ(str(d, d.find(*img, "type")), std::string("image_url"));
    const jnode* iu = d.find(*img, "image_url");
    CHECK(iu != nullptr);
    if (iu) CHECK_EQ(str(d, d.find(*iu, "url")), std::string("data:image/png;base64,AQID"));
    const jnode* txt = child(d, *content, 1);
    CHECK_EQ(str(d, d.find(*txt, "type")), std::string("text"));
    CHECK_EQ(str(d, d.find(*txt, "text")), rq.text);  // escapes round-trip, UTF-8 kept
}

TEST(request_optional_keys_and_errors) {
    aff::chat_request rq;
    rq.model = std::string("m");
    rq.text = std::string("x");
    rq.n = 4;
    rq.seed = 1234;
    rq.top_p = 0.9;
    rq.extra_json = R"({"top_k": 1, "stop": ["</answer>"]})";
    auto body = aff::chat_request_json(rq);
    CHECK(body.has_value());
    if (body) {
        json_doc d;
        CHECK(aff::detail::json_lite_parse(body.value(), d));
        const jnode& root = d.root();
        CHECK(d.find(root, "n") && d.find(root, "n")->i == 4);
        CHECK(d.find(root, "seed") && d.find(root, "seed")->i == 1234);
        CHECK(d.find(root, "top_p") && d.find(root, "top_p")->d == 0.9);
        CHECK(d.find(root, "top_k") && d.find(root, "top_k")->i == 1);
        CHECK(d.find(root, "stop") && d.find(root, "stop")->type == jtype::array);
        CHECK(d.find(root, "messages")->count == 1);  // no system message
        CHECK(body->find("\"temperature\":0,") != std::string::npos);
    }
    auto expect_error = [](aff::chat_request r, const char* field) {
        auto b = aff::chat_request_json(r);
        CHECK(!b.has_value());
        if (!b) CHECK_EQ(b.error().field, std::string(field));
    };
    aff::chat_request base;
    base.model = std::string("m");
    base.text = std::string("x");
    aff::chat_request r1 = base;
    r1.model = "";
    expect_error(r1, "model");
    aff::chat_request r2 = base;
    r2.temperature = -1;
    expect_error(r2, "temperature");
    aff::chat_request r3 = base;
    r3.max_tokens = 0;
    expect_error(r3, "max_tokens");
    aff::chat_request r4 = base;
    r4.extra_json = R"({"model": "other"})";
    expect_error(r4, "extra_json");
    aff::chat_request r5 = base;
    r5.extra_json = "[1]";
    expect_error(r5, "extra_json");
    aff::chat_request r6 = base;
    r6.text = std::string("bad \xFF byte");
    expect_error(r6, "text");
    aff::chat_request r7 = base;
    r7.top_p = 0.0;
    expect_error(r7, "top_p");
}

TEST(response_extraction) {
    const char* body = R"({"id":"chatcmpl-1","object":"chat.completion","model":"aff-r1",
        "choices":[{"index":1,"message":{"role":"assistant","content":"second"},"finish_reason":"length"},
                   {"index":0,"message":{"role":"assistant","content":"<think>a</think>","reasoning_content":"r"},
                    "finish_reason":"stop"}],
        "usage":{"prompt_tokens":1000,"completion_tokens":200,"total_tokens":1200}})";
    auto r = aff::chat_response_parse(body);
    CHECK(r.has_value());
    if (!r) return;
    CHECK_EQ(r->id, std::string("chatcmpl-1"));
    CHECK_EQ(r->model, std::string("aff-r1"));
    CHECK_EQ(r->choices.size(), size_t(2));
    CHECK_EQ(r->choices[0].content, std::string("<think>a</think>"));  // sorted by index
    CHECK_EQ(r->choices[0].reasoning, std::string("r"));
    CHECK_EQ(r->choices[0].finish_reason, std::string("stop"));
    CHECK_EQ(r->choices[1].finish_reason, std::string("length"));
    CHECK(r->has_usage);
    CHECK_EQ(r->usage.prompt_tokens, int64_t(1000));
    CHECK_EQ(r->usage.completion_tokens, int64_t(200));
    CHECK_EQ(r->usage.total_tokens, int64_t(1200));

    auto parts = aff::chat_response_parse(
        R"({"choices":[{"message":{"content":[{"type":"text","text":"ab"},{"type":"image_url","image_url":{}},{"type":"text","text":"c"}]},"finish_reason":null}]})");
    CHECK(parts.has_value());
    if (parts) {
        CHECK_EQ(parts->choices[0].content, std::string("abc"));
        CHECK_EQ(parts->choices[0].finish_reason, std::string(""));
        CHECK(!parts->has_usage);
        CHECK_EQ(parts->usage.total_tokens, int64_t(-1));
    }
    auto null_content =
        aff::chat_response_parse(R"({"choices":[{"message":{"content":null,"refusal":"no"}}]})");
    CHECK(null_content.has_value());
    if (null_content) {
        CHECK(null_content->choices[0].content_null);
        CHECK_EQ(null_content->choices[0].refusal, std::string("no"));
    }
}

TEST(response_errors_are_strict_and_clear) {
    auto api = aff::chat_response_parse(
        R"({"error":{"message":"Rate limit reached","type":"rate_limit_error","code":429,"param":null}})");
    CHECK(!api.has_value());
    if (!api) {
        CHECK(api.error().code == aff::errc::missing_field);
        CHECK_EQ(api.error().field, std::string("error"));
        CHECK(api.error().message.find("Rate limit reached") != std::string::npos);
        CHECK(api.error().message.find("429") != std::string::npos);
    }
    auto ex =
        aff::chat_error_extract(R"({"error":{"message":"m","type":"t","code":"context_length_exceeded"}})");
    CHECK(ex.has_value());
    if (ex) {
        CHECK_EQ(ex->message, std::string("m"));
        CHECK_EQ(ex->type, std::string("t"));
        CHECK_EQ(ex->code, std::string("context_length_exceeded"));
    }
    auto vllm = aff::chat_error_extract(
        R"({"object":"error","message":"bad model","type":"NotFoundError","code":404})");
    CHECK(vllm.has_value() && vllm->message == "bad model" && vllm->code == "404");
    auto fastapi = aff::chat_error_extract(R"({"detail":"Not Found"})");
    CHECK(fastapi.has_value() && fastapi->message == "Not Found");
    CHECK(!aff::chat_error_extract(R"({"choices":[]})").has_value());
    CHECK(!aff::chat_error_extract("not json").has_value());

    const std::string full = R"({"choices":[{"message":{"content":"hello"}}]})";
    auto cut = aff::chat_response_parse(std::string_view(full).substr(0, 25));
    CHECK(!cut.has_value());
    if (!cut) {
        CHECK(cut.error().code == aff::errc::parse_error);
        CHECK(cut.error().message.find("truncated") != std::string::npos);
    }
    auto mal = aff::chat_response_parse(R"({"choices": [}])");
    CHECK(!mal.has_value());
    if (!mal) {
        CHECK(mal.error().code == aff::errc::parse_error);
        CHECK_EQ(mal.error().column, int64_t(13));
    }
    auto arr = aff::chat_response_parse("[1,2]");
    CHECK(!arr.has_value() && arr.error().code == aff::errc::parse_error);
    auto none = aff::chat_response_parse(R"({"id":"x"})");
    CHECK(!none.has_value() && none.error().field == "choices");
    auto empty = aff::chat_response_parse(R"({"choices":[]})");
    CHECK(!empty.has_value() && empty.error().field == "choices");
    auto nomsg = aff::chat_response_parse(R"({"choices":[{"text":"legacy"}]})");
    CHECK(!nomsg.has_value() && nomsg.error().field == "choices[0].message");
    auto badc = aff::chat_response_parse(R"({"choices":[{"message":{"content":5}}]})");
    CHECK(!badc.has_value());
    if (!badc) {
        CHECK(badc.error().code == aff::errc::wrong_type);
        CHECK_EQ(badc.error().field, std::string("choices[0].message.content"));
    }
}

AFF_TEST_MAIN()
