// `affordance import --from instructpart`: InstructPart (Wan et al., the data ReasonAff is built on).
//
// Layout (ref: docs/reference/affordance-r1.md section 8; the dataset's README): every folder that
// holds a data_*.json (train/train200 ... train/train1800, test, all) also holds images/ and masks/.
// The JSON is a list of {"image_path", "part_list": [{"object", "part", "affordance", "action",
// "instruction": [6 variants]}]}; the mask of a part is masks/{image_base}-{object}-{part}.{ext} with
// spaces as '_'. One sample per part entry. The train folders are nested (train200 is inside train600,
// ...) and `all` repeats train + test, so a part entry already imported from another folder is imported
// once (test first, then the largest train folder) and the repeats are counted in one note.
#include <algorithm>
#include <cctype>
#include <map>
#include <nlohmann/json.hpp>
#include <unordered_map>

#include "aff/image.h"
#include "aff/rle.h"
#include "importers/importer.h"
#include "importers/walk.h"
#include "io/files.h"
#include "io/mask_file.h"

namespace aff::native {

namespace {

std::string spaces_to_underscores(std::string s) {
    std::replace(s.begin(), s.end(), ' ', '_');
    return s;
}

std::string lower(std::string s) {
    for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

// The split a folder belongs to: the first path component (from the source folder down, the source
// folder's own name included) that starts with train / test / val; "" when none (e.g. `all`).
std::string split_of(const std::string& src, const std::string& folder) {
    std::vector<std::string> parts;
    parts.push_back(walk::file_name(walk::absolute(src)));
    std::error_code ec;
    auto rel = std::filesystem::relative(folder, src, ec);
    if (!ec)
        for (const auto& p : rel) parts.push_back(p.string());
    for (const std::string& p : parts) {
        const std::string l = lower(p);
        if (l.rfind("train", 0) == 0) return "train";
        if (l.rfind("test", 0) == 0) return "test";
        if (l.rfind("val", 0) == 0) return "val";
    }
    return "";
}

// The largest number in a path ("train/train1800" -> 1800), 0 when none.
long number_in(const std::string& s) {
    long best = 0, cur = -1;
    for (char c : s + " ") {
        if (std::isdigit(static_cast<unsigned char>(c))) {
            cur = (cur < 0 ? 0 : cur * 10) + (c - '0');
            if (cur > 100000000) cur = 100000000;
        } else if (cur >= 0) {
            best = std::max(best, cur);
            cur = -1;
        }
    }
    return best;
}

struct folder {
    std::string json;  // the data_*.json file
    std::string dir;   // its folder
    std::string split;
    int rank = 3;  // test 0, val 1, train 2, other 3
    long number = 0;
};

struct image_info {
    bool ok = false;
    std::string path, why;
    extent size;
};

std::string str_field(const nlohmann::json& j, const char* key) {
    auto it = j.find(key);
    if (it == j.end() || !it->is_string()) return "";
    return it->get<std::string>();
}

// The entries of a data_*.json document: a list, one entry object, or an object of entries; false when
// it is none of these.
bool entries_of(const nlohmann::json& doc, std::vector<const nlohmann::json*>& entries) {
    if (doc.is_array()) {
        for (const auto& e : doc) entries.push_back(&e);
    } else if (doc.is_object() && doc.contains("image_path")) {
        entries.push_back(&doc);
    } else if (doc.is_object()) {
        for (auto it = doc.begin(); it != doc.end(); ++it) entries.push_back(&it.value());
    } else {
        return false;
    }
    return true;
}

// The sample id of one part entry: {image_base}-{object}-{part}/{action or affordance}, spaces as '_'.
std::string part_id(const std::string& image_base, const nlohmann::json& part,
                    std::string* mask_base = nullptr) {
    auto str = [&](const char* key) {
        auto it = part.find(key);
        return it != part.end() && it->is_string() ? it->get<std::string>() : std::string();
    };
    const std::string base =
        image_base + "-" + spaces_to_underscores(str("object")) + "-" + spaces_to_underscores(str("part"));
    if (mask_base) *mask_base = base;
    const std::string action = str("action");
    return base + "/" + spaces_to_underscores(action.empty() ? str("affordance") : action);
}

}  // namespace

status import_instructpart(const import_options& opt, dataset_writer& out, import_report& rep) {
    if (!dir_exists(opt.src)) {
        error e = make_error(errc::io_error,
                             "InstructPart folder not found (expected train/..., test/ with data_*.json)");
        e.file = opt.src;
        return e;
    }
    if (opt.instruction_variant < 0 || opt.instruction_variant > 5)
        return make_error(
            errc::invalid_argument,
            "--instruction-variant must be 0..5 (0 human-written, 1 GPT-4 rewritten, 2 object-part sentence, "
            "3 object-part-affordance sentence, 4 part-of-object name, 5 part-of-object-affordance name)",
            "--instruction-variant");
    const std::vector<std::string> jsons = walk::files_under(
        opt.src, [](const std::string& n) { return n.rfind("data_", 0) == 0 && walk::ends_with(n, ".json"); },
        4);
    if (jsons.empty()) {
        error e = make_error(
            errc::io_error,
            "no data_*.json under this folder: is it InstructPart (train/train200/data_train.json, "
            "test/data_test.json, ...)?");
        e.file = opt.src;
        return e;
    }
    std::vector<folder> folders, other_splits;
    for (const std::string& j : jsons) {
        folder f;
        f.json = j;
        f.dir = walk::parent(j);
        f.split = split_of(opt.src, f.dir);
        f.rank = f.split == "test" ? 0 : f.split == "val" ? 1 : f.split == "train" ? 2 : 3;
        std::error_code ec;
        f.number = number_in(std::filesystem::relative(f.dir, opt.src, ec).string());
        if (!opt.split.empty() && f.split != opt.split) {
            other_splits.push_back(f);
            continue;
        }
        folders.push_back(f);
    }
    if (folders.empty()) {
        error e = make_error(errc::invalid_argument,
                             "no data_*.json of split '" + opt.split +
                                 "' here (the split is the train/test folder a file is under)",
                             "--split");
        e.file = opt.src;
        return e;
    }
    std::stable_sort(folders.begin(), folders.end(), [](const folder& a, const folder& b) {
        if (a.rank != b.rank) return a.rank < b.rank;
        if (a.number != b.number) return a.number > b.number;
        return a.json < b.json;
    });

    std::unordered_map<std::string, std::string> seen;  // sample id -> the JSON it came from
    int64_t repeats = 0, fallbacks = 0;
    std::map<std::string, int64_t> repeat_from;  // JSON -> repeated entries
    static const char* mask_exts[] = {".png", ".jpg", ".jpeg", ".bmp", ".PNG", ".JPG", ".JPEG"};

    for (const folder& f : folders) {
        result<std::string> text = file_read(f.json);
        if (!text) {
            rep.skip(f.json, error_string(text.error()) + " (file skipped)");
            continue;
        }
        auto doc = nlohmann::json::parse(*text, nullptr, false);
        if (doc.is_discarded()) {
            rep.skip(f.json, "not valid JSON (file skipped)");
            continue;
        }
        std::vector<const nlohmann::json*> entries;
        if (!entries_of(doc, entries)) {
            rep.skip(f.json, "expected a list of {image_path, part_list} entries (file skipped)");
            continue;
        }
        std::unordered_map<std::string, image_info> images;
        for (size_t ei = 0; ei < entries.size(); ++ei) {
            const nlohmann::json& entry = *entries[ei];
            const std::string where = f.json + " entry " + std::to_string(ei);
            if (!entry.is_object()) {
                rep.skip(where, "not an object (skipped)");
                continue;
            }
            const std::string image_path = str_field(entry, "image_path");
            auto pl = entry.find("part_list");
            if (image_path.empty() || pl == entry.end() || !pl->is_array()) {
                rep.skip(where, "needs \"image_path\" (string) and \"part_list\" (list) (skipped)");
                continue;
            }
            // image_path is relative to images/ ("image_name.jpg"); accept it relative to the folder too.
            image_info& img = images[image_path];
            if (!img.ok && img.why.empty()) {
                const std::string base = walk::file_name(image_path);
                for (const std::string& c :
                     {path_join(path_join(f.dir, "images"), image_path), path_join(f.dir, image_path),
                      path_join(path_join(f.dir, "images"), base)}) {
                    if (file_exists(c)) {
                        img.path = c;
                        break;
                    }
                }
                if (img.path.empty()) {
                    img.why = "image not found (looked in " + path_join(f.dir, "images") + "/)";
                    img.path = path_join(path_join(f.dir, "images"), image_path);
                } else if (result<extent> sz = walk::probe_image_file(img.path); !sz) {
                    img.why = "unreadable image: " + sz.error().message;
                } else {
                    img.size = *sz;
                    img.ok = true;
                }
            }
            const std::string image_base = walk::stem(image_path);
            for (size_t pi = 0; pi < pl->size(); ++pi) {
                const nlohmann::json& part = (*pl)[pi];
                const std::string pwhere = where + " part " + std::to_string(pi);
                if (!part.is_object()) {
                    ++rep.read;
                    rep.skip(pwhere, "not an object (skipped)");
                    continue;
                }
                const std::string object = str_field(part, "object"), part_name = str_field(part, "part");
                const std::string affordance = str_field(part, "affordance"),
                                  action = str_field(part, "action");
                std::string mask_base;
                const std::string id = part_id(image_base, part, &mask_base);
                if (auto s = seen.find(id); s != seen.end()) {
                    if (s->second != f.json) {  // nested train folders, or `all`
                        ++repeats;
                        ++rep.filtered;
                        ++repeat_from[f.json];
                        continue;
                    }
                    ++rep.read;
                    rep.skip(pwhere, "part entry '" + id + "' appears twice in this file (second skipped)");
                    continue;
                }
                seen[id] = f.json;
                ++rep.read;
                if (object.empty() || part_name.empty()) {
                    rep.skip(pwhere, "needs \"object\" and \"part\" strings (skipped)");
                    continue;
                }
                if (!img.ok) {
                    rep.skip(img.path, img.why + " (part '" + id + "' skipped)");
                    continue;
                }
                std::string mask_path;
                const std::string mask_dir = path_join(f.dir, "masks");
                for (const char* ext : mask_exts)
                    if (file_exists(path_join(mask_dir, mask_base + ext))) {
                        mask_path = path_join(mask_dir, mask_base + ext);
                        break;
                    }
                if (mask_path.empty() && file_exists(path_join(mask_dir, mask_base)))
                    mask_path = path_join(mask_dir, mask_base);
                if (mask_path.empty()) {
                    rep.skip(path_join(mask_dir, mask_base + ".png"),
                             "mask not found (tried .png, .jpg, .jpeg, .bmp) (part '" + id + "' skipped)");
                    continue;
                }
                result<mask> m = mask_file_read(mask_path, opt.mask_rule, &rep.masks_read);
                if (!m) {
                    rep.skip(mask_path, "unreadable mask: " + m.error().message + " (skipped)");
                    continue;
                }
                if (m->width() != img.size.width || m->height() != img.size.height) {
                    rep.skip(mask_path, "mask is " + std::to_string(m->width()) + "x" +
                                            std::to_string(m->height()) + " but its image " + img.path +
                                            " is " + std::to_string(img.size.width) + "x" +
                                            std::to_string(img.size.height) + " (skipped)");
                    continue;
                }
                rle r = rle_encode(m->view());
                if (rle_area(r) == 0) {
                    rep.skip(mask_path, "mask has no foreground pixels (skipped)");
                    continue;
                }
                std::vector<std::string> instructions;
                if (auto ins = part.find("instruction"); ins != part.end()) {
                    if (ins->is_string())
                        instructions.push_back(ins->get<std::string>());
                    else if (ins->is_array())
                        for (const auto& x : *ins)
                            instructions.push_back(x.is_string() ? x.get<std::string>() : std::string());
                }
                sample s;
                s.id = id;
                s.width = img.size.width;
                s.height = img.size.height;
                int variant = opt.instruction_variant;  // the variant `instruction` really holds
                if (size_t(opt.instruction_variant) < instructions.size()) {
                    s.instruction = instructions[size_t(opt.instruction_variant)];
                } else if (!instructions.empty()) {
                    s.instruction = instructions[0];
                    variant = 0;
                    ++fallbacks;
                }
                s.object = object;
                s.part = part_name;
                s.affordance = affordance;
                s.split = f.split;
                mask_ref mr;
                mr.inline_rle = std::move(r);
                s.gt_masks.push_back(std::move(mr));
                nlohmann::ordered_json extra;
                extra["action"] = action;
                extra["instructions"] = instructions;
                // The variant `instruction` really is (null: the entry has no instruction at all).
                if (instructions.empty()) {
                    extra["instruction_variant"] = nullptr;
                    extra["instruction_variant_requested"] = opt.instruction_variant;
                } else {
                    extra["instruction_variant"] = variant;
                    if (variant != opt.instruction_variant)
                        extra["instruction_variant_requested"] = opt.instruction_variant;
                }
                s.extra_json = extra.dump();
                status a = out.add(std::move(s), img.path);
                if (!a) {
                    if (a.error().code != errc::duplicate_id) return a;
                    rep.skip(pwhere, a.error().message + " (skipped)");
                    continue;
                }
                ++rep.written;
            }
        }
    }
    // Part entries of the other splits: left out by --split, counted as filtered (once each: the train
    // folders are nested, and all/ repeats train + test).
    if (!other_splits.empty()) {
        std::unordered_map<std::string, int> left_out;  // id -> 1
        std::map<std::string, int64_t> per_split;
        for (const folder& f : other_splits) {
            result<std::string> text = file_read(f.json);
            if (!text) continue;
            auto doc = nlohmann::json::parse(*text, nullptr, false);
            std::vector<const nlohmann::json*> entries;
            if (doc.is_discarded() || !entries_of(doc, entries)) continue;
            for (const nlohmann::json* e : entries) {
                if (!e->is_object()) continue;
                const std::string image_path = str_field(*e, "image_path");
                auto pl = e->find("part_list");
                if (image_path.empty() || pl == e->end() || !pl->is_array()) continue;
                for (const auto& part : *pl) {
                    if (!part.is_object()) continue;
                    const std::string id = part_id(walk::stem(image_path), part);
                    if (seen.count(id) || !left_out.emplace(id, 1).second) continue;
                    ++rep.filtered;
                    ++per_split[f.split.empty() ? std::string("(none)") : f.split];
                }
            }
        }
        std::string list;
        for (const auto& [sp, n] : per_split)
            list += (list.empty() ? "" : ", ") + sp + " " + std::to_string(n);
        if (!per_split.empty())
            rep.notes.push_back(opt.src + ": --split " + opt.split + " left out " +
                                std::to_string(left_out.size()) + " part entries of other splits (" + list +
                                "), counted as filtered");
    }
    if (repeats > 0) {
        std::string from;
        for (const auto& [json, n] : repeat_from)
            from += (from.empty() ? "" : ", ") + json + " (" + std::to_string(n) + ")";
        rep.notes.push_back(
            opt.src + ": " + std::to_string(repeats) +
            " part entries repeat ones already imported from another folder and were imported once "
            "(InstructPart's train folders are nested, and all/ repeats train + test): " +
            from);
    }
    if (fallbacks > 0)
        rep.notes.push_back(
            opt.src + ": " + std::to_string(fallbacks) + " part entries have fewer than " +
            std::to_string(opt.instruction_variant + 1) +
            " instructions; their `instruction` is variant 0 (all of them are in `instructions`)");
    return ok();
}

}  // namespace aff::native
