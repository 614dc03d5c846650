// `affordance import --from coco`: a COCO instances JSON (images, annotations, categories) to a dataset
// folder, one sample per annotation. docs/formats.md, "Importing", describes the rules; in short:
//  - segmentation as polygons (several per object: their union, rasterised exactly as pycocotools
//    does, aff/polygon.h), uncompressed RLE (iscrowd 1, counts a list) or compressed RLE (a string);
//    masks are stored as compressed COCO RLE;
//  - sample id "<image_id>_<annotation id>" (or the annotation's `sample_id`, as `export` writes it);
//  - affordance / object / part from the category and the optional --mapping file, overridden by the
//    annotation's own `affordance` / `object` / `part` fields; instruction from the annotation's
//    `instruction` (or `attributes.instruction`, as CVAT writes attributes), else "";
//  - the image file's size is read from its header (never decoded) and must match the image entry;
//  - a bad annotation (unknown image or category, bad polygon, mask of another size, missing image
//    file) is reported with the file and the annotation id, and skipped.
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "aff/polygon.h"
#include "aff/rle.h"
#include "importers/importer.h"
#include "importers/walk.h"
#include "io/files.h"

namespace aff::native {

namespace {

using json = nlohmann::json;
namespace fs = std::filesystem;

error file_error(errc code, const std::string& file, const std::string& msg) {
    error e = make_error(code, msg);
    e.file = file;
    return e;
}

// An id as text: integers (COCO's ids) in decimal, strings as they are; "" when neither.
std::string id_text(const json& v) {
    if (v.is_number_integer()) return v.is_number_unsigned() ? std::to_string(v.get<uint64_t>()) : std::to_string(v.get<int64_t>());
    if (v.is_number_float()) {
        const double d = v.get<double>();
        if (std::isfinite(d) && d == std::floor(d) && std::fabs(d) < 9e15) return std::to_string(int64_t(d));
        return "";
    }
    if (v.is_string()) return v.get<std::string>();
    return "";
}

const char* kind_of(const json& v) { return v.type_name(); }

std::string number_text(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    return buf;
}

// JSON text -> value, with the line and column of a syntax error.
result<json> parse_json_file(const std::string& path, const std::string& text) {
    json j = json::parse(text, nullptr, false);
    if (!j.is_discarded()) return j;
    error e = file_error(errc::parse_error, path, "not valid JSON");
    try {
        json again = json::parse(text);  // throws, with the position
        (void)again;
    } catch (const json::parse_error& pe) {
        size_t byte = pe.byte > 0 ? pe.byte - 1 : 0;
        int64_t line = 1;
        size_t line_start = 0;
        for (size_t i = 0; i < byte && i < text.size(); ++i)
            if (text[i] == '\n') {
                ++line;
                line_start = i + 1;
            }
        e.line = line;
        e.column = int64_t(byte - line_start);
        std::string what = pe.what();
        if (auto p = what.find("syntax error"); p != std::string::npos) what = what.substr(p);
        e.message = "not valid JSON: " + what;
    }
    return e;
}

struct category_info {
    std::string name, affordance, object, part, instruction;
    bool drop = false;
};

struct image_info {
    std::string id, file_name, split;
    int width = 0, height = 0;
    std::string entry_problem;  // the image entry itself is bad
    bool resolved = false;      // the file has been looked for
    std::string path;           // the file, once found and its header checked
    std::string file_problem;   // why it cannot be used
};

// The instances JSON: --src itself, or the one JSON file in --src or --src/annotations.
result<std::string> find_instances(const std::string& src) {
    if (file_exists(src)) return src;
    if (!dir_exists(src)) return file_error(errc::io_error, src, "not found: pass the COCO instances JSON (or its folder) as --src");
    std::vector<std::string> found;
    for (const std::string& dir : {src, path_join(src, "annotations")})
        for (const std::string& name : walk::list(dir, false))
            if (walk::extension_lower(name) == ".json") found.push_back(path_join(dir, name));
    if (found.size() == 1) return found[0];
    std::string msg = found.empty() ? "no .json file here or in annotations/: pass the COCO instances JSON as --src"
                                    : "several JSON files here (";
    for (size_t i = 0; i < found.size(); ++i) msg += (i ? ", " : "") + found[i];
    if (!found.empty()) msg += "): pass the one to import as --src";
    return file_error(errc::invalid_argument, src, msg);
}

// --mapping: {"category name or id": "affordance" | {"affordance", "object", "part", "instruction"} | null}
result<json> load_mapping(const std::string& path) {
    result<std::string> text = file_read(path);
    if (!text) return text.error();
    result<json> j = parse_json_file(path, *text);
    if (!j) return j.error();
    if (!j->is_object())
        return file_error(errc::wrong_type, path, std::string("a mapping file is a JSON object {\"category\": \"affordance\", ...}, found ") + kind_of(*j));
    for (auto it = j->begin(); it != j->end(); ++it) {
        const json& v = it.value();
        if (v.is_null() || v.is_string()) continue;
        if (!v.is_object()) {
            error e = file_error(errc::wrong_type, path, std::string("must be a string (the affordance), an object or null, found ") + kind_of(v));
            e.field = it.key();
            return e;
        }
        for (auto f = v.begin(); f != v.end(); ++f) {
            const std::string& k = f.key();
            if (k != "affordance" && k != "object" && k != "part" && k != "instruction") {
                error e = file_error(errc::wrong_type, path, "unknown key '" + k + "': use affordance, object, part, instruction");
                e.field = it.key() + "." + k;
                return e;
            }
            if (!f.value().is_string()) {
                error e = file_error(errc::wrong_type, path, std::string("must be a string, found ") + kind_of(f.value()));
                e.field = it.key() + "." + k;
                return e;
            }
        }
    }
    return j;
}

category_info make_category(const std::string& name, const std::string& id, const json* mapping) {
    category_info c;
    c.name = name;
    c.affordance = name;  // unmapped: the category is the affordance label
    if (!mapping) return c;
    auto it = mapping->find(name);
    if (it == mapping->end()) it = mapping->find(id);
    if (it == mapping->end()) return c;
    const json& v = *it;
    if (v.is_null()) {
        c.drop = true;
    } else if (v.is_string()) {  // the category is an object; the mapping names its affordance
        c.affordance = v.get<std::string>();
        c.object = name;
    } else {
        c.affordance = v.value("affordance", name);
        c.object = v.value("object", std::string());
        c.part = v.value("part", std::string());
        c.instruction = v.value("instruction", std::string());
    }
    return c;
}

bool read_string(const json& obj, const char* key, std::string& out) {
    auto it = obj.find(key);
    if (it == obj.end() || !it->is_string()) return false;
    out = it->get<std::string>();
    return true;
}

// Optional [[x1, y1, x2, y2], ...] / [[x, y], ...] fields (written by `affordance export`).
template <size_t N>
bool read_tuples(const json& obj, const char* key, std::vector<std::array<double, N>>& out, std::string& why) {
    auto it = obj.find(key);
    if (it == obj.end() || it->is_null()) return true;
    if (!it->is_array()) {
        why = std::string("'") + key + "' must be a list";
        return false;
    }
    for (const json& e : *it) {
        if (!e.is_array() || e.size() != N) {
            why = std::string("'") + key + "' must hold lists of " + std::to_string(N) + " numbers";
            return false;
        }
        std::array<double, N> a{};
        for (size_t i = 0; i < N; ++i) {
            if (!e[i].is_number()) {
                why = std::string("'") + key + "' must hold numbers";
                return false;
            }
            a[i] = e[i].get<double>();
        }
        out.push_back(a);
    }
    return true;
}

}  // namespace

status import_coco(const import_options& opt, dataset_writer& out, import_report& rep) {
    result<std::string> json_path = find_instances(opt.src);
    if (!json_path) return json_path.error();
    const std::string& file = *json_path;
    std::fprintf(stderr, "  reading %s\n", file.c_str());
    result<std::string> text = file_read(file);
    if (!text) return text.error();
    result<json> root = parse_json_file(file, *text);
    if (!root) return root.error();
    text.value().clear();
    text.value().shrink_to_fit();
    if (!root->is_object() || !root->contains("images") || !root->contains("annotations") ||
        !(*root)["images"].is_array() || !(*root)["annotations"].is_array())
        return file_error(errc::wrong_type, file,
                          "not a COCO instances file: expected an object with the lists 'images' and 'annotations' (and 'categories')");

    std::optional<json> mapping;
    if (!opt.mapping.empty()) {
        result<json> m = load_mapping(opt.mapping);
        if (!m) return m.error();
        mapping = std::move(m.value());
    }
    const json* map_ptr = mapping ? &*mapping : nullptr;

    // Categories.
    std::unordered_map<std::string, category_info> categories;
    if (auto c = root->find("categories"); c != root->end() && c->is_array()) {
        for (size_t i = 0; i < c->size(); ++i) {
            const json& cat = (*c)[i];
            const std::string where = file + ": categories[" + std::to_string(i) + "]";
            if (!cat.is_object()) {
                rep.problems.push_back(where + ": not an object (ignored)");
                continue;
            }
            const std::string id = cat.contains("id") ? id_text(cat["id"]) : "";
            std::string name;
            if (id.empty() || !read_string(cat, "name", name)) {
                rep.problems.push_back(where + ": needs an 'id' and a string 'name' (ignored; its annotations will be skipped)");
                continue;
            }
            if (categories.count(id)) {
                rep.problems.push_back(where + ": category id " + id + " appears twice (the first is used)");
                continue;
            }
            categories.emplace(id, make_category(name, id, map_ptr));
        }
    }

    // Images (their files are looked for when an annotation needs them).
    std::unordered_map<std::string, image_info> images;
    const json& jimages = (*root)["images"];
    for (size_t i = 0; i < jimages.size(); ++i) {
        const json& im = jimages[i];
        image_info info;
        const std::string where = "images[" + std::to_string(i) + "]";
        if (!im.is_object() || !im.contains("id") || id_text(im["id"]).empty()) {
            rep.problems.push_back(file + ": " + where + ": needs an 'id' (ignored)");
            continue;
        }
        info.id = id_text(im["id"]);
        if (!read_string(im, "file_name", info.file_name) || info.file_name.empty())
            info.entry_problem = "image id " + info.id + " has no 'file_name'";
        auto dim = [&](const char* key, int& v) {
            auto it = im.find(key);
            if (it == im.end() || !it->is_number_integer() || it->get<int64_t>() <= 0 || it->get<int64_t>() > (1 << 30))
                return false;
            v = int(it->get<int64_t>());
            return true;
        };
        if (info.entry_problem.empty() && (!dim("width", info.width) || !dim("height", info.height)))
            info.entry_problem = "image id " + info.id + " needs positive integer 'width' and 'height'";
        read_string(im, "split", info.split);
        if (images.count(info.id)) {
            rep.problems.push_back(file + ": " + where + ": image id " + info.id + " appears twice (the first is used)");
            continue;
        }
        images.emplace(info.id, std::move(info));
    }

    // Where image files are looked for, in order.
    const std::string json_dir = fs::path(file).parent_path().string().empty() ? "." : fs::path(file).parent_path().string();
    std::vector<std::string> roots;
    if (!opt.images.empty()) {
        roots.push_back(opt.images);
    } else {
        const std::string up = path_join(json_dir, "..");
        roots = {json_dir, path_join(json_dir, "images"), up, path_join(up, "images")};
        // COCO's own layout: annotations/instances_val2017.json next to val2017/.
        const std::string stem = walk::stem(file);
        if (stem.rfind("instances_", 0) == 0) roots.push_back(path_join(up, stem.substr(10)));
        if (dir_exists(opt.src)) roots.push_back(path_join(opt.src, "images"));
        // Each folder once (by its normal form).
        std::vector<std::string> unique;
        std::unordered_set<std::string> seen;
        for (const std::string& r : roots)
            if (seen.insert(fs::path(r).lexically_normal().string()).second) unique.push_back(r);
        roots = std::move(unique);
    }
    auto resolve = [&](image_info& im) {
        if (im.resolved) return;
        im.resolved = true;
        std::string found;
        if (!im.file_name.empty() && im.file_name[0] == '/') {
            if (file_exists(im.file_name)) found = im.file_name;
        } else {
            for (const std::string& r : roots)
                if (file_exists(path_join(r, im.file_name))) {
                    found = path_join(r, im.file_name);
                    break;
                }
        }
        if (found.empty()) {
            im.file_problem = "image file '" + im.file_name + "' of image id " + im.id + " not found (looked in";
            for (const std::string& r : roots) im.file_problem += " " + r;
            im.file_problem += "; pass --images DIR)";
            return;
        }
        result<extent> size = walk::probe_image_file(found);
        if (!size) {
            im.file_problem = "image file " + found + " of image id " + im.id + ": " + size.error().message;
            return;
        }
        if (size->width != im.width || size->height != im.height) {
            im.file_problem = "image file " + found + " is " + std::to_string(size->width) + "x" + std::to_string(size->height) +
                              " but image id " + im.id + " says " + std::to_string(im.width) + "x" + std::to_string(im.height);
            return;
        }
        im.path = found;
    };

    int64_t polygons_outside = 0, annotations_outside = 0;
    std::vector<std::string> outside_examples;
    const json& anns = (*root)["annotations"];
    std::fprintf(stderr, "  %zu annotations, %zu images, %zu categories\n", anns.size(), images.size(), categories.size());
    for (size_t i = 0; i < anns.size(); ++i) {
        const json& a = anns[i];
        ++rep.read;
        const std::string at = "annotations[" + std::to_string(i) + "]";
        if (!a.is_object()) {
            rep.skip(file, at + ": not an object (skipped)");
            continue;
        }
        const std::string ann_id = a.contains("id") ? id_text(a["id"]) : "";
        const std::string where = ann_id.empty() ? at : "annotation id " + ann_id + " (" + at + ")";
        auto skip = [&](const std::string& why) { rep.skip(file, where + ": " + why + " (skipped)"); };
        if (ann_id.empty()) {
            skip("no 'id'");
            continue;
        }
        const std::string image_id = a.contains("image_id") ? id_text(a["image_id"]) : "";
        auto im_it = images.find(image_id);
        if (image_id.empty() || im_it == images.end()) {
            skip(image_id.empty() ? "no 'image_id'" : "unknown image_id " + image_id + " (no such entry in 'images')");
            continue;
        }
        image_info& im = im_it->second;
        if (!im.entry_problem.empty()) {
            skip(im.entry_problem);
            continue;
        }
        const std::string cat_id = a.contains("category_id") ? id_text(a["category_id"]) : "";
        auto cat_it = categories.find(cat_id);
        if (cat_id.empty() || cat_it == categories.end()) {
            skip(cat_id.empty() ? "no 'category_id'" : "unknown category_id " + cat_id + " (no such entry in 'categories')");
            continue;
        }
        const category_info& cat = cat_it->second;
        if (cat.drop) {
            ++rep.filtered;
            continue;
        }
        sample s;
        s.split = im.split;
        read_string(a, "split", s.split);
        if (s.split.empty()) s.split = opt.split;
        if (!opt.split.empty() && s.split != opt.split) {
            ++rep.filtered;
            continue;
        }

        // The mask.
        auto seg = a.find("segmentation");
        if (seg == a.end() || seg->is_null() || (seg->is_array() && seg->empty())) {
            skip("no 'segmentation' (a box alone is not a mask)");
            continue;
        }
        rle mask;
        int64_t outside_here = 0;  // polygons of this annotation with a vertex outside the image
        if (seg->is_array()) {  // polygons
            std::vector<std::vector<double>> polys;
            std::string bad;
            for (size_t p = 0; p < seg->size() && bad.empty(); ++p) {
                const json& poly = (*seg)[p];
                if (!poly.is_array()) {
                    bad = "segmentation[" + std::to_string(p) + "] is not a polygon (a list of numbers x0, y0, x1, y1, ...)";
                    break;
                }
                std::vector<double> xy;
                xy.reserve(poly.size());
                bool outside = false;
                for (size_t q = 0; q < poly.size(); ++q) {
                    if (!poly[q].is_number()) {
                        bad = "segmentation[" + std::to_string(p) + "][" + std::to_string(q) + "] is not a number";
                        break;
                    }
                    const double v = poly[q].get<double>();
                    // Vertices outside the image are kept: pycocotools rasterises the polygon and clips
                    // the mask to the image (ref: cocoapi maskApi.c rleFrPoly), and so do we
                    // (aff/polygon.h). They are only counted, for the report.
                    const double lim = (q % 2 == 0) ? im.width : im.height;
                    if (std::isfinite(v) && (v < 0 || v > lim)) outside = true;
                    xy.push_back(v);
                }
                if (outside) ++outside_here;
                polys.push_back(std::move(xy));
            }
            if (!bad.empty()) {
                skip(bad);
                continue;
            }
            result<rle> r = rle_from_polygons(polys, im.height, im.width);
            if (!r) {
                skip("bad polygon: " + r.error().message);
                continue;
            }
            mask = std::move(r.value());
            if (outside_here > 0) {
                polygons_outside += outside_here;
                ++annotations_outside;
                if (outside_examples.size() < 3) outside_examples.push_back(ann_id);
            }
        } else if (seg->is_object()) {  // RLE, compressed or not
            auto sz = seg->find("size");
            auto counts = seg->find("counts");
            if (sz == seg->end() || counts == seg->end() || !sz->is_array() || sz->size() != 2 || !(*sz)[0].is_number_integer() ||
                !(*sz)[1].is_number_integer()) {
                skip("an RLE segmentation needs 'size': [height, width] and 'counts'");
                continue;
            }
            const int64_t h = (*sz)[0].get<int64_t>(), w = (*sz)[1].get<int64_t>();
            if (h != im.height || w != im.width) {
                skip("mask size [" + std::to_string(h) + ", " + std::to_string(w) + "] does not fit the image (image id " +
                     image_id + " is [height, width] = [" + std::to_string(im.height) + ", " + std::to_string(im.width) + "])");
                continue;
            }
            result<rle> r = make_error(errc::invalid_rle, "");
            if (counts->is_string()) {
                r = rle_from_string(counts->get_ref<const std::string&>(), im.height, im.width);
            } else if (counts->is_array()) {
                std::vector<int64_t> c;
                c.reserve(counts->size());
                bool ints = true;
                for (const json& v : *counts) {
                    if (!v.is_number_integer()) {
                        ints = false;
                        break;
                    }
                    c.push_back(v.get<int64_t>());
                }
                if (!ints) {
                    skip("uncompressed RLE counts must be integers");
                    continue;
                }
                r = rle_from_counts(c, im.height, im.width);
            } else {
                skip(std::string("RLE 'counts' must be a string or a list of integers, found ") + kind_of(*counts));
                continue;
            }
            if (!r) {
                skip("bad RLE: " + r.error().message);
                continue;
            }
            mask = std::move(r.value());
        } else {
            skip(std::string("'segmentation' must be a list of polygons or an RLE object, found ") + kind_of(*seg));
            continue;
        }

        resolve(im);
        if (im.path.empty()) {
            skip(im.file_problem);
            continue;
        }

        // The sample.
        std::string sid;
        if (auto it = a.find("sample_id"); it != a.end()) sid = id_text(*it);
        if (sid.empty()) sid = image_id + "_" + ann_id;
        s.id = sid;
        s.width = im.width;
        s.height = im.height;
        s.affordance = cat.affordance;
        s.object = cat.object;
        s.part = cat.part;
        s.instruction = cat.instruction;
        read_string(a, "affordance", s.affordance);
        read_string(a, "object", s.object);
        read_string(a, "part", s.part);
        if (!read_string(a, "instruction", s.instruction))
            if (auto at2 = a.find("attributes"); at2 != a.end() && at2->is_object()) read_string(*at2, "instruction", s.instruction);
        std::vector<std::array<double, 4>> boxes;
        std::vector<std::array<double, 2>> points;
        std::string why;
        if (!read_tuples<4>(a, "gt_boxes", boxes, why) || !read_tuples<2>(a, "gt_points", points, why)) {
            skip(why);
            continue;
        }
        for (const auto& b : boxes) s.gt_boxes.push_back({b[0], b[1], b[2], b[3]});
        for (const auto& p : points) s.gt_points.push_back({p[0], p[1]});
        if (rle_area(mask) == 0) {
            skip(outside_here > 0 ? "the mask has no foreground pixels: its polygons lie outside the " +
                                        std::to_string(im.width) + "x" + std::to_string(im.height) + " image"
                                  : std::string("the mask has no foreground pixels"));
            continue;
        }
        s.gt_masks.push_back(mask_ref{std::move(mask), {}});
        if (status st = out.add(std::move(s), im.path); !st) {
            skip(error_string(st.error()));
            continue;
        }
        ++rep.written;
    }
    rep.count("polygons_outside_image", polygons_outside);
    if (polygons_outside > 0) {
        std::string ex;
        for (const std::string& a : outside_examples) ex += (ex.empty() ? "" : ", ") + a;
        rep.notes.push_back(file + ": " + std::to_string(polygons_outside) + " polygon(s) in " +
                            std::to_string(annotations_outside) +
                            " annotation(s) have vertices outside their image (annotation id " + ex +
                            (annotations_outside > 3 ? ", ..." : "") +
                            "); rasterised as pycocotools does, the parts outside clipped off");
    }
    return ok();
}

}  // namespace aff::native
