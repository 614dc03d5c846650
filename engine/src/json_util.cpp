#include "json_util.h"

namespace aff::detail {

namespace {
// A SAX handler that only records the first syntax error and its byte position.
struct error_probe {
    size_t position = 0;
    std::string message;
    bool null() { return true; }
    bool boolean(bool) { return true; }
    bool number_integer(json::number_integer_t) { return true; }
    bool number_unsigned(json::number_unsigned_t) { return true; }
    bool number_float(json::number_float_t, const json::string_t&) { return true; }
    bool string(json::string_t&) { return true; }
    bool binary(json::binary_t&) { return true; }
    bool start_object(std::size_t) { return true; }
    bool key(json::string_t&) { return true; }
    bool end_object() { return true; }
    bool start_array(std::size_t) { return true; }
    bool end_array() { return true; }
    bool parse_error(std::size_t pos, const std::string& last_token, const nlohmann::detail::exception& ex) {
        position = pos;
        message = ex.what();
        // nlohmann's message starts "[json.exception.parse_error.101] parse error at line 1, column N: "
        auto colon = message.find(": ");
        if (colon != std::string::npos && message.find("parse error") != std::string::npos)
            message = message.substr(colon + 2);
        // nlohmann echoes the token it last read ("last read: '...'"): a broken RLE string can make
        // that hundreds of characters; keep its first 40 and an ellipsis.
        const std::string tag = "last read: '";
        if (auto at = message.find(tag); at != std::string::npos) {
            const size_t from = at + tag.size();
            const size_t close = message.rfind('\'');
            const size_t len =
                close != std::string::npos && close >= from ? close - from : message.size() - from;
            if (len > 40) message = message.substr(0, from + 40) + "...'" + message.substr(from + len + 1);
        }
        if (!last_token.empty() && last_token.size() < 40) message += " (near '" + last_token + "')";
        return false;
    }
};
}  // namespace

status json_parse(std::string_view text, json& out) {
    out = json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/false);
    if (!out.is_discarded()) return ok();
    error_probe probe;
    json::sax_parse(text.begin(), text.end(), &probe, nlohmann::detail::input_format_t::json, true);
    error e = make_error(errc::parse_error, "malformed JSON: " + (probe.message.empty() ? std::string("syntax error")
                                                                                         : probe.message));
    e.column = probe.position > 0 ? int64_t(probe.position) - 1 : 0;
    return e;
}

const char* type_name(const json& v) {
    switch (v.type()) {
        case json::value_t::null: return "null";
        case json::value_t::object: return "an object";
        case json::value_t::array: return "an array";
        case json::value_t::string: return "a string";
        case json::value_t::boolean: return "a boolean";
        case json::value_t::number_integer:
        case json::value_t::number_unsigned: return "an integer";
        case json::value_t::number_float: return "a number";
        default: return "something else";
    }
}

status get_string(const json& obj, const char* key, const std::string& path, std::string& out, bool required) {
    auto it = obj.find(key);
    if (it == obj.end() || it->is_null()) {
        if (required) return make_error(errc::missing_field, std::string("required field '") + key + "' is missing", path);
        return ok();
    }
    if (!it->is_string())
        return make_error(errc::wrong_type, std::string("must be a string, found ") + type_name(*it), path);
    out = it->get_ref<const std::string&>();
    return ok();
}

status get_id(const json& obj, const char* key, const std::string& path, std::string& out) {
    auto it = obj.find(key);
    if (it == obj.end() || it->is_null())
        return make_error(errc::missing_field, std::string("required field '") + key + "' is missing", path);
    if (it->is_string()) {
        out = it->get_ref<const std::string&>();
        if (out.empty()) return make_error(errc::wrong_type, "must not be empty", path);
        return ok();
    }
    if (it->is_number_integer()) {
        out = std::to_string(it->get<int64_t>());
        return ok();
    }
    return make_error(errc::wrong_type, std::string("must be a string or an integer, found ") + type_name(*it), path);
}

status get_int(const json& obj, const char* key, const std::string& path, int& out, bool required) {
    auto it = obj.find(key);
    if (it == obj.end() || it->is_null()) {
        if (required) return make_error(errc::missing_field, std::string("required field '") + key + "' is missing", path);
        return ok();
    }
    if (it->is_number_integer()) {
        int64_t v = it->get<int64_t>();
        if (v < 0 || v > (1 << 30)) return make_error(errc::wrong_type, "integer out of range: " + std::to_string(v), path);
        out = int(v);
        return ok();
    }
    if (it->is_number_float()) {
        double d = it->get<double>();
        if (d == double(int64_t(d)) && d >= 0 && d <= double(1 << 30)) {
            out = int(d);
            return ok();
        }
    }
    return make_error(errc::wrong_type, std::string("must be a non-negative integer, found ") + type_name(*it), path);
}

status number_array(const json& v, size_t n, const std::string& path, double* out) {
    if (!v.is_array() || v.size() != n)
        return make_error(errc::wrong_type, "must be a list of " + std::to_string(n) + " numbers, found " +
                                                (v.is_array() ? "a list of " + std::to_string(v.size()) : std::string(type_name(v))),
                          path);
    for (size_t i = 0; i < n; ++i) {
        if (!v[i].is_number()) return make_error(errc::wrong_type, std::string("must be a number, found ") + type_name(v[i]), index_path(path, i));
        out[i] = v[i].get<double>();
    }
    return ok();
}

}  // namespace aff::detail
