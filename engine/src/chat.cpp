// chat.cpp - see aff/chat.h.
#include "aff/chat.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "json_lite.h"

namespace aff {

using detail::jnode;
using detail::json_doc;
using detail::jtype;
using detail::jtype_name;

// ---- base64 ----------------------------------------------------------------------------------------

namespace {
constexpr char k_b64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

struct b64_table {
    int8_t v[256];
    constexpr b64_table() : v() {
        for (int i = 0; i < 256; ++i) v[i] = -1;
        for (int i = 0; i < 64; ++i) v[static_cast<unsigned char>(k_b64[i])] = int8_t(i);
    }
};
constexpr b64_table k_b64_dec{};
}  // namespace

std::string base64_encode(const uint8_t* data, size_t size) {
    std::string out;
    out.resize((size + 2) / 3 * 4);
    char* o = out.data();
    size_t i = 0;
    for (; i + 3 <= size; i += 3) {
        const uint32_t v = (uint32_t(data[i]) << 16) | (uint32_t(data[i + 1]) << 8) | data[i + 2];
        o[0] = k_b64[v >> 18];
        o[1] = k_b64[(v >> 12) & 63];
        o[2] = k_b64[(v >> 6) & 63];
        o[3] = k_b64[v & 63];
        o += 4;
    }
    if (size - i == 1) {
        const uint32_t v = uint32_t(data[i]) << 16;
        o[0] = k_b64[v >> 18];
        o[1] = k_b64[(v >> 12) & 63];
        o[2] = '=';
        o[3] = '=';
    } else if (size - i == 2) {
        const uint32_t v = (uint32_t(data[i]) << 16) | (uint32_t(data[i + 1]) << 8);
        o[0] = k_b64[v >> 18];
        o[1] = k_b64[(v >> 12) & 63];
        o[2] = k_b64[(v >> 6) & 63];
        o[3] = '=';
    }
    return out;
}

result<std::vector<uint8_t>> base64_decode(std::string_view s) {
    auto fail = [](size_t col, const std::string& what) {
        error e = make_error(errc::parse_error, "invalid base64: " + what);
        e.column = int64_t(col);
        return e;
    };
    if (s.size() % 4 != 0)
        return fail(s.size(), "length " + std::to_string(s.size()) + " is not a multiple of 4");
    std::vector<uint8_t> out;
    if (s.empty()) return out;
    size_t pad = 0;
    if (s[s.size() - 1] == '=') pad = s[s.size() - 2] == '=' ? 2 : 1;
    out.resize(s.size() / 4 * 3 - pad);
    const auto* p = reinterpret_cast<const unsigned char*>(s.data());
    const size_t full = (s.size() - (pad ? 4 : 0)) / 4;
    uint8_t* o = out.data();
    for (size_t q = 0; q < full; ++q, p += 4, o += 3) {
        const int a = k_b64_dec.v[p[0]], b = k_b64_dec.v[p[1]], c = k_b64_dec.v[p[2]], d = k_b64_dec.v[p[3]];
        if ((a | b | c | d) < 0) {
            size_t k = 0;
            while (k_b64_dec.v[p[k]] >= 0) ++k;
            return fail(q * 4 + k, std::string("character '") + char(p[k]) +
                                       "' is not in the base64 alphabet" +
                                       (p[k] == '=' ? " (padding is allowed only at the end)" : ""));
        }
        const uint32_t v = (uint32_t(a) << 18) | (uint32_t(b) << 12) | (uint32_t(c) << 6) | uint32_t(d);
        o[0] = uint8_t(v >> 16);
        o[1] = uint8_t(v >> 8);
        o[2] = uint8_t(v);
    }
    if (pad) {
        const size_t base = full * 4;
        const int n = 4 - int(pad);
        int vals[3] = {0, 0, 0};
        for (int k = 0; k < n; ++k) {
            vals[k] = k_b64_dec.v[p[k]];
            if (vals[k] < 0)
                return fail(base + size_t(k),
                            std::string("character '") + char(p[k]) + "' is not in the base64 alphabet");
        }
        if (pad == 2) {
            if (vals[1] & 15) return fail(base + 1, "non-zero bits before the padding");
            o[0] = uint8_t((vals[0] << 2) | (vals[1] >> 4));
        } else {
            if (vals[2] & 3) return fail(base + 2, "non-zero bits before the padding");
            o[0] = uint8_t((vals[0] << 2) | (vals[1] >> 4));
            o[1] = uint8_t(((vals[1] & 15) << 4) | (vals[2] >> 2));
        }
    }
    return out;
}

std::string data_url_make(std::string_view mime, const std::vector<uint8_t>& bytes) {
    std::string out;
    out.reserve(5 + mime.size() + 8 + (bytes.size() + 2) / 3 * 4);
    out += "data:";
    out += mime;
    out += ";base64,";
    out += base64_encode(bytes);
    return out;
}

result<data_url> data_url_parse(std::string_view url) {
    if (url.substr(0, 5) != "data:")
        return make_error(errc::parse_error, "not a data URL (it must start with 'data:')", "url");
    const size_t comma = url.find(',');
    if (comma == std::string_view::npos)
        return make_error(errc::parse_error, "data URL without ',' before the payload", "url");
    std::string_view meta = url.substr(5, comma - 5);
    constexpr std::string_view tag = ";base64";
    if (meta.size() < tag.size() || meta.substr(meta.size() - tag.size()) != tag)
        return make_error(errc::parse_error, "data URL is not base64 (';base64' missing)", "url");
    data_url d;
    d.mime = std::string(meta.substr(0, meta.size() - tag.size()));
    auto bytes = base64_decode(url.substr(comma + 1));
    if (!bytes) {
        error e = bytes.error();
        e.column += int64_t(comma + 1);
        e.field = "url";
        return e;
    }
    d.bytes = std::move(bytes.value());
    return d;
}

// ---- Request ---------------------------------------------------------------------------------------

namespace {

// Offset of the first byte that is not part of well-formed UTF-8, or npos.
size_t utf8_invalid_at(std::string_view s) {
    const auto* p = reinterpret_cast<const unsigned char*>(s.data());
    const size_t n = s.size();
    size_t i = 0;
    while (i < n) {
        const unsigned char c = p[i];
        if (c < 0x80) {
            ++i;
            continue;
        }
        int len = 0;
        uint32_t cp = 0;
        if ((c & 0xE0) == 0xC0)
            len = 2, cp = c & 0x1F;
        else if ((c & 0xF0) == 0xE0)
            len = 3, cp = c & 0x0F;
        else if ((c & 0xF8) == 0xF0)
            len = 4, cp = c & 0x07;
        else
            return i;
        if (i + size_t(len) > n) return i;
        for (int k = 1; k < len; ++k) {
            if ((p[i + size_t(k)] & 0xC0) != 0x80) return i;
            cp = (cp << 6) | (p[i + size_t(k)] & 0x3F);
        }
        const bool overlong =
            (len == 2 && cp < 0x80) || (len == 3 && cp < 0x800) || (len == 4 && cp < 0x10000);
        if (overlong || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return i;
        i += size_t(len);
    }
    return std::string_view::npos;
}

// The shortest decimal text that reads back as `v` (finite).
std::string number_text(double v) {
    if (v == std::floor(v) && std::fabs(v) < 1e15) {
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.0f", v);
        return std::string(std::strcmp(buf, "-0") == 0 ? "0" : buf);
    }
    char buf[40];
    for (int prec = 1; prec <= 17; ++prec) {
        std::snprintf(buf, sizeof buf, "%.*g", prec, v);
        if (std::strtod(buf, nullptr) == v) break;
    }
    return buf;
}

void append_key(std::string& out, std::string_view key) {
    out.push_back('"');
    out += key;
    out += "\":";
}

}  // namespace

result<std::string> chat_request_json(const chat_request& r) {
    auto bad = [](const char* field, std::string msg) {
        return make_error(errc::invalid_argument, std::move(msg), field);
    };
    if (r.model.empty()) return bad("model", "the request needs a model name (--model)");
    if (!std::isfinite(r.temperature) || r.temperature < 0)
        return bad("temperature",
                   "temperature must be a finite number >= 0, got " + number_text(r.temperature));
    if (r.max_tokens < 1)
        return bad("max_tokens", "max_tokens must be >= 1, got " + std::to_string(r.max_tokens));
    if (r.n < 1) return bad("n", "n must be >= 1, got " + std::to_string(r.n));
    if (r.top_p && (!std::isfinite(*r.top_p) || *r.top_p <= 0 || *r.top_p > 1))
        return bad("top_p", "top_p must be in (0, 1], got " + number_text(*r.top_p));
    struct text_field {
        const char* name;
        const std::string* s;
    };
    for (const text_field& f :
         {text_field{"model", &r.model}, text_field{"system", &r.system}, text_field{"text", &r.text}}) {
        size_t at = utf8_invalid_at(*f.s);
        if (at != std::string_view::npos) {
            error e = bad(f.name, std::string(f.name) + " is not valid UTF-8 at byte " + std::to_string(at) +
                                      " (re-encode the text as UTF-8)");
            e.column = int64_t(at);
            return e;
        }
    }
    for (size_t i = 0; i < r.image_urls.size(); ++i)
        if (r.image_urls[i].empty() || utf8_invalid_at(r.image_urls[i]) != std::string_view::npos)
            return bad("image_urls", "image URL " + std::to_string(i) + " is empty or not valid UTF-8");

    json_doc extra;
    if (!r.extra_json.empty()) {
        if (!detail::json_lite_parse(r.extra_json, extra, {false, 64, 4300})) {
            error e = bad("extra_json", "extra_json is not valid JSON: " + extra.error_message);
            e.column = int64_t(extra.error_offset);
            return e;
        }
        if (extra.root().type != jtype::object) return bad("extra_json", "extra_json must be a JSON object");
        static const char* const reserved[] = {"model", "messages", "temperature", "max_tokens",
                                               "n",     "seed",     "top_p"};
        std::string clash;
        extra.for_each(extra.root(), [&](const jnode& m) {
            std::string_view k = extra.key(m);
            for (const char* w : reserved) {
                const bool written = (std::strcmp(w, "n") != 0 || r.n > 1) &&
                                     (std::strcmp(w, "seed") != 0 || r.seed) &&
                                     (std::strcmp(w, "top_p") != 0 || r.top_p);
                if (k == w && written && clash.empty()) clash = std::string(k);
            }
        });
        if (!clash.empty())
            return bad("extra_json",
                       "extra_json repeats the key '" + clash + "' that the request already sets");
    }

    std::string out;
    size_t reserve = r.text.size() + r.system.size() + 256;
    for (const auto& u : r.image_urls) reserve += u.size() + 48;
    out.reserve(reserve);
    out += '{';
    append_key(out, "model");
    detail::json_lite_append_string(out, r.model);
    out += ',';
    append_key(out, "messages");
    out += '[';
    if (!r.system.empty()) {
        out += "{\"role\":\"system\",\"content\":";
        detail::json_lite_append_string(out, r.system);
        out += "},";
    }
    out += "{\"role\":\"user\",\"content\":[";
    for (const auto& u : r.image_urls) {
        out += "{\"type\":\"image_url\",\"image_url\":{\"url\":";
        detail::json_lite_append_string(out, u);
        out += "}},";
    }
    out += "{\"type\":\"text\",\"text\":";
    detail::json_lite_append_string(out, r.text);
    out += "}]}]";
    out += ',';
    append_key(out, "temperature");
    out += number_text(r.temperature);
    out += ',';
    append_key(out, "max_tokens");
    out += std::to_string(r.max_tokens);
    if (r.n > 1) {
        out += ',';
        append_key(out, "n");
        out += std::to_string(r.n);
    }
    if (r.seed) {
        out += ',';
        append_key(out, "seed");
        out += std::to_string(*r.seed);
    }
    if (r.top_p) {
        out += ',';
        append_key(out, "top_p");
        out += number_text(*r.top_p);
    }
    if (!r.extra_json.empty()) {
        extra.for_each(extra.root(), [&](const jnode& m) {
            out += ',';
            detail::json_lite_append_string(out, extra.key(m));
            out += ':';
            detail::json_lite_append(out, extra, m);
        });
    }
    out += '}';
    return out;
}

// ---- Response --------------------------------------------------------------------------------------

namespace {

// True when the body ends inside a string or an open object/list: a cut-off transfer rather than bad JSON.
bool looks_truncated(std::string_view s) {
    int depth = 0;
    bool in_str = false, esc = false;
    for (char c : s) {
        if (in_str) {
            if (esc)
                esc = false;
            else if (c == '\\')
                esc = true;
            else if (c == '"')
                in_str = false;
        } else if (c == '"') {
            in_str = true;
        } else if (c == '{' || c == '[') {
            ++depth;
        } else if (c == '}' || c == ']') {
            --depth;
        }
    }
    return in_str || depth > 0;
}

std::string scalar_text(const json_doc& d, const jnode& n) {
    switch (n.type) {
        case jtype::string:
            return std::string(d.str(n));
        case jtype::null:
            return {};
        default:
            return detail::json_lite_dump(d, n);
    }
}

std::optional<chat_api_error> error_from(const json_doc& d) {
    const jnode& root = d.root();
    if (root.type != jtype::object) return std::nullopt;
    chat_api_error e;
    if (const jnode* err = d.find(root, "error")) {
        if (err->type == jtype::string) {
            e.message = std::string(d.str(*err));
            return e;
        }
        if (err->type == jtype::object) {
            if (const jnode* m = d.find(*err, "message")) e.message = scalar_text(d, *m);
            if (const jnode* t = d.find(*err, "type")) e.type = scalar_text(d, *t);
            if (const jnode* c = d.find(*err, "code")) e.code = scalar_text(d, *c);
            if (const jnode* p = d.find(*err, "param")) e.param = scalar_text(d, *p);
            if (e.message.empty()) e.message = detail::json_lite_dump(d, *err);
            return e;
        }
        if (err->type != jtype::null) {
            e.message = detail::json_lite_dump(d, *err);
            return e;
        }
    }
    // vLLM's older ErrorResponse: {"object": "error", "message": ..., "type": ..., "code": ...}
    const jnode* obj = d.find(root, "object");
    if (obj && obj->type == jtype::string && d.str(*obj) == "error") {
        if (const jnode* m = d.find(root, "message")) e.message = scalar_text(d, *m);
        if (const jnode* t = d.find(root, "type")) e.type = scalar_text(d, *t);
        if (const jnode* c = d.find(root, "code")) e.code = scalar_text(d, *c);
        if (const jnode* p = d.find(root, "param")) e.param = scalar_text(d, *p);
        return e;
    }
    // FastAPI / Starlette: {"detail": "..."} (or a validation list) and no choices.
    const jnode* detail = d.find(root, "detail");
    if (detail && !d.find(root, "choices")) {
        e.message = scalar_text(d, *detail);
        return e;
    }
    return std::nullopt;
}

error field_error(errc code, std::string field, std::string msg, const jnode* at) {
    error e = make_error(code, std::move(msg), std::move(field));
    if (at) e.column = int64_t(at->offset);
    return e;
}

}  // namespace

std::optional<chat_api_error> chat_error_extract(std::string_view body) {
    json_doc d;
    if (!detail::json_lite_parse(body, d, {false, 128, 4300})) return std::nullopt;
    return error_from(d);
}

result<chat_response> chat_response_parse(std::string_view body) {
    json_doc d;
    if (!detail::json_lite_parse(body, d, {false, 128, 4300})) {
        const bool cut = body.empty() || looks_truncated(body);
        error e = make_error(
            errc::parse_error,
            std::string(cut ? "truncated JSON body (the transfer was cut off?): " : "malformed JSON body: ") +
                d.error_message + " (" + std::to_string(body.size()) + " bytes received)");
        e.column = int64_t(d.error_offset);
        return e;
    }
    const jnode& root = d.root();
    if (root.type != jtype::object)
        return make_error(errc::parse_error, std::string("the body is ") + jtype_name(root.type) +
                                                 ", not a chat completion object");
    if (auto api = error_from(d)) {
        std::string msg =
            "the server returned an error: " + (api->message.empty() ? "(no message)" : api->message);
        if (!api->type.empty()) msg += " (type " + api->type + ")";
        if (!api->code.empty()) msg += " (code " + api->code + ")";
        return make_error(errc::missing_field, msg, "error");
    }
    chat_response r;
    if (const jnode* id = d.find(root, "id"); id && id->type == jtype::string) r.id = std::string(d.str(*id));
    if (const jnode* m = d.find(root, "model"); m && m->type == jtype::string)
        r.model = std::string(d.str(*m));
    const jnode* choices = d.find(root, "choices");
    if (!choices)
        return make_error(errc::missing_field, "the body has no 'choices' (is this a chat completion?)",
                          "choices");
    if (choices->type != jtype::array)
        return field_error(errc::wrong_type, "choices",
                           std::string("'choices' is ") + jtype_name(choices->type) + ", expected a list",
                           choices);
    if (choices->count == 0)
        return field_error(errc::missing_field, "choices", "'choices' is empty", choices);
    size_t i = 0;
    error fail;
    d.for_each(*choices, [&](const jnode& c) {
        const size_t my = i++;
        if (fail.code != errc::ok) return;
        const std::string path = "choices[" + std::to_string(my) + "]";
        if (c.type != jtype::object) {
            fail = field_error(errc::wrong_type, path,
                               path + " is " + jtype_name(c.type) + ", expected an object", &c);
            return;
        }
        chat_choice ch;
        ch.index = int(my);
        if (const jnode* ix = d.find(c, "index"); ix && ix->type == jtype::integer) ch.index = int(ix->i);
        if (const jnode* fr = d.find(c, "finish_reason"); fr && fr->type == jtype::string)
            ch.finish_reason = std::string(d.str(*fr));
        const jnode* msg = d.find(c, "message");
        if (!msg) {
            fail = field_error(errc::missing_field, path + ".message",
                               path + " has no 'message' (a streamed or legacy completion?)", &c);
            return;
        }
        if (msg->type != jtype::object) {
            fail = field_error(
                errc::wrong_type, path + ".message",
                path + ".message is " + std::string(jtype_name(msg->type)) + ", expected an object", msg);
            return;
        }
        const jnode* content = d.find(*msg, "content");
        if (!content || content->type == jtype::null) {
            ch.content_null = true;
        } else if (content->type == jtype::string) {
            ch.content = std::string(d.str(*content));
        } else if (content->type == jtype::array) {
            size_t k = 0;
            d.for_each(*content, [&](const jnode& part) {
                const size_t pk = k++;
                if (fail.code != errc::ok) return;
                if (part.type == jtype::string) {
                    ch.content += d.str(part);
                    return;
                }
                if (part.type != jtype::object) {
                    fail = field_error(
                        errc::wrong_type, path + ".message.content[" + std::to_string(pk) + "]",
                        "a content part is " + std::string(jtype_name(part.type)) + ", expected an object",
                        &part);
                    return;
                }
                const jnode* ty = d.find(part, "type");
                const jnode* tx = d.find(part, "text");
                const bool texty = !ty || (ty->type == jtype::string &&
                                           (d.str(*ty) == "text" || d.str(*ty) == "output_text"));
                if (texty && tx && tx->type == jtype::string) ch.content += d.str(*tx);
            });
            if (fail.code != errc::ok) return;
        } else {
            fail = field_error(errc::wrong_type, path + ".message.content",
                               path + ".message.content is " + std::string(jtype_name(content->type)) +
                                   ", expected a string, a list of parts or null",
                               content);
            return;
        }
        for (const char* key : {"reasoning_content", "reasoning"})
            if (const jnode* rc = d.find(*msg, key); rc && rc->type == jtype::string && ch.reasoning.empty())
                ch.reasoning = std::string(d.str(*rc));
        if (const jnode* rf = d.find(*msg, "refusal"); rf && rf->type == jtype::string)
            ch.refusal = std::string(d.str(*rf));
        r.choices.push_back(std::move(ch));
    });
    if (fail.code != errc::ok) return fail;
    std::stable_sort(r.choices.begin(), r.choices.end(),
                     [](const chat_choice& a, const chat_choice& b) { return a.index < b.index; });
    if (const jnode* u = d.find(root, "usage"); u && u->type == jtype::object) {
        r.has_usage = true;
        auto get = [&](const char* k, int64_t& out) {
            if (const jnode* v = d.find(*u, k); v && v->type == jtype::integer) out = v->i;
        };
        get("prompt_tokens", r.usage.prompt_tokens);
        get("completion_tokens", r.usage.completion_tokens);
        get("total_tokens", r.usage.total_tokens);
    }
    return r;
}

}  // namespace aff
