#include "aff/dataset.h"

#include <cmath>
#include <cstdint>

#include "json_util.h"

namespace aff {

using detail::get_id;
using detail::get_int;
using detail::get_string;
using detail::index_path;
using detail::join_path;
using detail::json;
using detail::number_array;
using detail::ojson;
using detail::type_name;

const char* coord_space_name(coord_space c) { return c == coord_space::model840 ? "model840" : "original"; }

namespace {

#define AFF_TRY(expr)                         \
    do {                                      \
        status aff_s_ = (expr);               \
        if (!aff_s_) return aff_s_.error();   \
    } while (0)

result<rle> rle_from_json(const json& v, const std::string& path) {
    if (!v.is_object())
        return make_error(errc::wrong_type, std::string("a COCO RLE must be an object {\"size\": [H, W], \"counts\": ...}, found ") +
                                                type_name(v), path);
    auto sz = v.find("size");
    if (sz == v.end()) return make_error(errc::missing_field, "COCO RLE without 'size' [H, W]", join_path(path, "size"));
    double hw[2];
    AFF_TRY(number_array(*sz, 2, join_path(path, "size"), hw));
    for (double d : hw)
        if (!(d >= 0) || d != std::floor(d))
            return make_error(errc::wrong_type,
                              "size must be two non-negative integers [H, W], found " + sz->dump(),
                              join_path(path, "size"));
    if (hw[0] > double(1 << 30) || hw[1] > double(1 << 30))
        return make_error(
            errc::invalid_rle,
            "size " + sz->dump() + " is too large: each of H and W must be at most 1073741824 (2^30)",
            join_path(path, "size"));
    const int h = int(hw[0]), w = int(hw[1]);
    auto c = v.find("counts");
    if (c == v.end()) return make_error(errc::missing_field, "COCO RLE without 'counts'", join_path(path, "counts"));
    if (c->is_string()) {
        result<rle> r = rle_from_string(c->get_ref<const std::string&>(), h, w);
        if (!r) {
            r.error().field = join_path(path, "counts");
            return r.error();
        }
        return r;
    }
    if (c->is_array()) {
        std::vector<int64_t> counts;
        counts.reserve(c->size());
        for (size_t i = 0; i < c->size(); ++i) {
            const json& e = (*c)[i];
            if (!e.is_number_integer())
                return make_error(errc::wrong_type, std::string("uncompressed counts must be integers, found ") + type_name(e),
                                  index_path(join_path(path, "counts"), i));
            if (e.is_number_unsigned() &&
                e.get<uint64_t>() > uint64_t(INT64_MAX))  // shown as itself, never as -1
                return make_error(errc::invalid_rle,
                                  "count " + e.dump() + " at index " + std::to_string(i) +
                                      " is larger than a COCO RLE run can be (4294967295)",
                                  index_path(join_path(path, "counts"), i));
            counts.push_back(e.get<int64_t>());
        }
        result<rle> r = rle_from_counts(counts, h, w);
        if (!r) {
            r.error().field = join_path(path, r.error().field.empty() ? std::string("counts") : r.error().field);
            return r.error();
        }
        return r;
    }
    return make_error(errc::wrong_type, std::string("counts must be a string or a list of integers, found ") + type_name(*c),
                      join_path(path, "counts"));
}

ojson rle_json(const rle& r) {
    ojson j = ojson::object();
    j["size"] = {r.height, r.width};
    j["counts"] = rle_to_string(r);
    return j;
}

std::string extra_fields(const json& obj, std::initializer_list<const char*> known) {
    json extra = json::object();
    for (auto it = obj.begin(); it != obj.end(); ++it) {
        bool k = false;
        for (const char* n : known) k = k || it.key() == n;
        if (!k) extra[it.key()] = it.value();
    }
    return extra.empty() ? std::string() : extra.dump();
}

void merge_extra(ojson& out, const std::string& extra) {
    if (extra.empty()) return;
    json e = json::parse(extra, nullptr, false);
    if (!e.is_object()) return;
    for (auto it = e.begin(); it != e.end(); ++it)
        if (!out.contains(it.key())) out[it.key()] = it.value();
}

}  // namespace

result<sample> sample_parse(std::string_view line) {
    json j;
    AFF_TRY(detail::json_parse(line, j));
    if (!j.is_object())
        return make_error(errc::wrong_type, std::string("a sample line must be a JSON object, found ") + type_name(j));
    sample s;
    AFF_TRY(get_id(j, "id", "id", s.id));
    AFF_TRY(get_string(j, "image", "image", s.image, true));
    AFF_TRY(get_int(j, "width", "width", s.width, true));
    AFF_TRY(get_int(j, "height", "height", s.height, true));
    if (s.width <= 0 || s.height <= 0)
        return make_error(errc::wrong_type, "width and height must be positive", s.width <= 0 ? "width" : "height");
    AFF_TRY(get_string(j, "instruction", "instruction", s.instruction, false));
    AFF_TRY(get_string(j, "object", "object", s.object, false));
    AFF_TRY(get_string(j, "part", "part", s.part, false));
    AFF_TRY(get_string(j, "affordance", "affordance", s.affordance, false));
    AFF_TRY(get_string(j, "split", "split", s.split, false));
    auto gt = j.find("gt");
    if (gt != j.end() && !gt->is_null()) {
        if (!gt->is_object()) return make_error(errc::wrong_type, std::string("must be an object, found ") + type_name(*gt), "gt");
        if (auto m = gt->find("masks"); m != gt->end() && !m->is_null()) {
            if (!m->is_array()) return make_error(errc::wrong_type, "must be a list of COCO RLE objects or PNG paths", "gt.masks");
            for (size_t i = 0; i < m->size(); ++i) {
                const json& e = (*m)[i];
                const std::string path = index_path("gt.masks", i);
                mask_ref ref;
                if (e.is_string()) {
                    ref.png_path = e.get<std::string>();
                    if (ref.png_path.empty()) return make_error(errc::wrong_type, "empty mask path", path);
                } else {
                    result<rle> r = rle_from_json(e, path);
                    if (!r) return r.error();
                    if (r->height != s.height || r->width != s.width)
                        return make_error(errc::size_mismatch,
                                          "mask size [" + std::to_string(r->height) + ", " + std::to_string(r->width) +
                                              "] differs from the sample's [height, width] = [" + std::to_string(s.height) +
                                              ", " + std::to_string(s.width) + "]",
                                          join_path(path, "size"));
                    ref.inline_rle = std::move(r.value());
                }
                s.gt_masks.push_back(std::move(ref));
            }
        }
        if (auto b = gt->find("boxes"); b != gt->end() && !b->is_null()) {
            if (!b->is_array()) return make_error(errc::wrong_type, "must be a list of [x1, y1, x2, y2]", "gt.boxes");
            for (size_t i = 0; i < b->size(); ++i) {
                double v[4];
                AFF_TRY(number_array((*b)[i], 4, index_path("gt.boxes", i), v));
                s.gt_boxes.push_back({v[0], v[1], v[2], v[3]});
            }
        }
        if (auto p = gt->find("points"); p != gt->end() && !p->is_null()) {
            if (!p->is_array()) return make_error(errc::wrong_type, "must be a list of [x, y]", "gt.points");
            for (size_t i = 0; i < p->size(); ++i) {
                double v[2];
                AFF_TRY(number_array((*p)[i], 2, index_path("gt.points", i), v));
                s.gt_points.push_back({v[0], v[1]});
            }
        }
        AFF_TRY(get_string(*gt, "heatmap", "gt.heatmap", s.gt_heatmap, false));
    }
    s.extra_json = extra_fields(j, {"id", "image", "width", "height", "instruction", "object", "part", "affordance",
                                    "split", "gt"});
    return s;
}

result<prediction> prediction_parse(std::string_view line) {
    json j;
    AFF_TRY(detail::json_parse(line, j));
    if (!j.is_object())
        return make_error(errc::wrong_type, std::string("a prediction line must be a JSON object, found ") + type_name(j));
    prediction p;
    AFF_TRY(get_id(j, "id", "id", p.id));
    if (auto r = j.find("response"); r != j.end() && !r->is_null()) {
        if (!r->is_string()) return make_error(errc::wrong_type, std::string("must be a string, found ") + type_name(*r), "response");
        p.response = r->get<std::string>();
    }
    std::string coords;
    AFF_TRY(get_string(j, "coords", "coords", coords, false));
    if (coords.empty() || coords == "original") {
        p.coords = coord_space::original;
    } else if (coords == "model840") {
        p.coords = coord_space::model840;
    } else {
        return make_error(errc::wrong_type, "unknown coordinate space '" + coords + "': use original or model840", "coords");
    }
    if (auto m = j.find("masks"); m != j.end() && !m->is_null()) {
        if (!m->is_array()) return make_error(errc::wrong_type, "must be a list of COCO RLE objects", "masks");
        p.has_masks = true;
        for (size_t i = 0; i < m->size(); ++i) {
            result<rle> r = rle_from_json((*m)[i], index_path("masks", i));
            if (!r) return r.error();
            p.masks.push_back(std::move(r.value()));
        }
    }
    if (auto it = j.find("items"); it != j.end() && !it->is_null()) {
        if (!it->is_array()) return make_error(errc::wrong_type, "must be a list of answer items", "items");
        for (size_t i = 0; i < it->size(); ++i) {
            const json& e = (*it)[i];
            const std::string path = index_path("items", i);
            if (!e.is_object()) return make_error(errc::wrong_type, "an answer item must be an object", path);
            prediction_item item;
            if (auto b = e.find("bbox_2d"); b != e.end()) {
                double v[4];
                AFF_TRY(number_array(*b, 4, join_path(path, "bbox_2d"), v));
                item.bbox = box{v[0], v[1], v[2], v[3]};
            }
            if (auto q = e.find("point_2d"); q != e.end()) {
                double v[2];
                AFF_TRY(number_array(*q, 2, join_path(path, "point_2d"), v));
                item.point = point{v[0], v[1]};
            }
            AFF_TRY(get_string(e, "affordance", join_path(path, "affordance").c_str(), item.affordance, false));
            p.items.push_back(std::move(item));
        }
    }
    p.extra_json = extra_fields(j, {"id", "response", "coords", "masks", "items"});
    return p;
}

std::string sample_to_json(const sample& s) {
    ojson j;
    j["id"] = s.id;
    j["image"] = s.image;
    j["width"] = s.width;
    j["height"] = s.height;
    j["instruction"] = s.instruction;
    j["object"] = s.object;
    j["part"] = s.part;
    j["affordance"] = s.affordance;
    j["split"] = s.split;
    ojson gt = ojson::object();
    ojson masks = ojson::array();
    for (const mask_ref& m : s.gt_masks) {
        if (m.inline_rle) {
            ojson r;
            r["size"] = {m.inline_rle->height, m.inline_rle->width};
            r["counts"] = rle_to_string(*m.inline_rle);
            masks.push_back(r);
        } else {
            masks.push_back(m.png_path);
        }
    }
    gt["masks"] = masks;
    ojson boxes = ojson::array();
    for (const box& b : s.gt_boxes) boxes.push_back({detail::number<ojson>(b.x1), detail::number<ojson>(b.y1), detail::number<ojson>(b.x2), detail::number<ojson>(b.y2)});
    gt["boxes"] = boxes;
    ojson points = ojson::array();
    for (const point& p : s.gt_points) points.push_back({detail::number<ojson>(p.x), detail::number<ojson>(p.y)});
    gt["points"] = points;
    if (!s.gt_heatmap.empty()) gt["heatmap"] = s.gt_heatmap;
    j["gt"] = gt;
    merge_extra(j, s.extra_json);
    return j.dump();
}

std::string prediction_to_json(const prediction& p) {
    ojson j;
    j["id"] = p.id;
    if (p.response) j["response"] = *p.response;
    j["coords"] = coord_space_name(p.coords);
    if (!p.items.empty()) {
        ojson items = ojson::array();
        for (const prediction_item& it : p.items) {
            ojson e = ojson::object();
            if (it.bbox) e["bbox_2d"] = {detail::number<ojson>(it.bbox->x1), detail::number<ojson>(it.bbox->y1), detail::number<ojson>(it.bbox->x2), detail::number<ojson>(it.bbox->y2)};
            if (it.point) e["point_2d"] = {detail::number<ojson>(it.point->x), detail::number<ojson>(it.point->y)};
            if (!it.affordance.empty()) e["affordance"] = it.affordance;
            items.push_back(e);
        }
        j["items"] = items;
    }
    if (p.has_masks || !p.masks.empty()) {
        ojson masks = ojson::array();
        for (const rle& r : p.masks) {
            ojson o;
            o["size"] = {r.height, r.width};
            o["counts"] = rle_to_string(r);
            masks.push_back(o);
        }
        j["masks"] = masks;
    }
    merge_extra(j, p.extra_json);
    return j.dump();
}

std::string rle_to_json(const rle& r) { return rle_json(r).dump(); }

result<rle> rle_parse_json(std::string_view text) {
    json j;
    AFF_TRY(detail::json_parse(text, j));
    return rle_from_json(j, "");
}

}  // namespace aff
