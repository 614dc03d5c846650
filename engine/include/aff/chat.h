// chat.h - OpenAI chat-completions: request bodies, response extraction, base64 and data URLs.
//
// Pure text in, text out: the engine builds the JSON body and reads the JSON reply; the native HTTP
// client (native/net) or the browser's fetch moves the bytes. Nothing here throws.
//
//   aff::chat_request rq;
//   rq.model = "affordance-r1";
//   rq.system = std::string(t->system);
//   rq.image_urls = {aff::data_url_make(img->mime, img->bytes)};
//   rq.text = text.value();
//   aff::result<std::string> body = aff::chat_request_json(rq);   // POST to {base}/chat/completions
//   ...
//   aff::result<aff::chat_response> r = aff::chat_response_parse(reply_body);
//   if (!r) { /* malformed JSON, an {"error": {...}} body, no choices: the message says which */ }
//   std::string_view answer = r->choices[0].content;
//
// Request shape (keys in this order; optional keys only when set):
//   {"model": M, "messages": [{"role": "system", "content": S}?,
//     {"role": "user", "content": [{"type": "image_url", "image_url": {"url": U}}..., {"type": "text",
//     "text": T}]}], "temperature": t, "max_tokens": k, "n": n?, "seed": s?, "top_p": p?, ...extra}
// Images come before the text, as the reference puts the image first.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "aff/status.h"

namespace aff {

// ---- base64 (RFC 4648, standard alphabet, '=' padding) ------------------------------------------

std::string base64_encode(const uint8_t* data, size_t size);
inline std::string base64_encode(const std::vector<uint8_t>& v) {
    return base64_encode(v.data(), v.size());
}
// Strict: length a multiple of 4, padding only at the end, no whitespace, non-zero trailing bits
// rejected. Errors: parse_error with the byte column of the first bad character.
result<std::vector<uint8_t>> base64_decode(std::string_view text);

// "data:{mime};base64,{base64(bytes)}"
std::string data_url_make(std::string_view mime, const std::vector<uint8_t>& bytes);
// Splits a base64 data URL; errors (parse_error) for anything else.
struct data_url {
    std::string mime;
    std::vector<uint8_t> bytes;
};
result<data_url> data_url_parse(std::string_view url);

// ---- Request -------------------------------------------------------------------------------------

struct chat_request {
    std::string model;                    // required
    std::string system;                   // "" = no system message
    std::vector<std::string> image_urls;  // data URLs or http(s) URLs, sent before the text, in order
    std::string text;                     // the user text (prompt_render)
    double temperature = 0.0;             // >= 0; 0 is greedy, as the reference's do_sample=False
    int max_tokens = 1024;                // > 0 (ref: evaluation_aff_r1.py max_new_tokens=1024)
    int n = 1;                            // choices per request; the key is written only when n > 1
    std::optional<int64_t> seed;          // written when set
    std::optional<double> top_p;          // written when set
    std::string extra_json;               // "" or a JSON object whose members are appended at the top
                                          // level (server-specific keys, e.g. {"top_k": 1}); a key
                                          // that repeats one above is an error
};

// The JSON body, compact, UTF-8. Errors (invalid_argument, field names the member): empty model,
// negative/NaN temperature, max_tokens < 1, n < 1, top_p outside (0, 1], extra_json not an object or
// repeating a key, text or system not valid UTF-8 (the message gives the byte offset).
result<std::string> chat_request_json(const chat_request& r);

// ---- Response ------------------------------------------------------------------------------------

struct chat_usage {
    int64_t prompt_tokens = -1;  // -1 when the server did not say
    int64_t completion_tokens = -1;
    int64_t total_tokens = -1;
};

struct chat_choice {
    int index = 0;
    std::string content;        // message.content; a list of parts is joined (its "text" parts, in order)
    bool content_null = false;  // content was null or absent (e.g. a refusal or tool call)
    std::string reasoning;      // message.reasoning_content (vLLM/DeepSeek reasoning parsers), "" if none
    std::string refusal;        // message.refusal, "" if none
    std::string finish_reason;  // "stop", "length" (cut off at max_tokens), ...; "" when null
};

struct chat_response {
    std::string id;
    std::string model;                 // the model the server says answered
    std::vector<chat_choice> choices;  // sorted by index
    chat_usage usage;
    bool has_usage = false;
};

// An {"error": {...}} body (OpenAI, vLLM, llama.cpp servers) or {"error": "text"}, or a FastAPI
// {"detail": "..."} body.
struct chat_api_error {
    std::string message;
    std::string type;   // "" when absent
    std::string code;   // as text ("429", "context_length_exceeded"), "" when absent
    std::string param;  // "" when absent
};
// The server's error, when `body` is a JSON object carrying one; nullopt otherwise (incl. bad JSON).
std::optional<chat_api_error> chat_error_extract(std::string_view body);

// Strict extraction. Errors:
//  - parse_error: not JSON / truncated (column = byte offset), or not an object;
//  - missing_field, field "error": the body is a server error (message: the server's message, type,
//    code) -- call chat_error_extract for the parts;
//  - missing_field / wrong_type with the JSON path ("choices", "choices[0].message.content", ...):
//    no or empty `choices`, a choice without `message`, content neither a string, a list nor null.
result<chat_response> chat_response_parse(std::string_view body);

}  // namespace aff
