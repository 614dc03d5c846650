// `affordance import --from masks`: the escape hatch. A folder of images and PNG masks plus an
// instructions file, CSV (header id,image,mask,instruction[,object,part,affordance,split], any column
// order) or JSONL (objects with those keys). Paths are relative to --src (or absolute). Each row
// becomes one sample whose mask is stored inline as COCO RLE: foreground by the one rule of aff/image.h
// (any non-zero value for PNG label images, grey >= 128 for JPEG, --threshold T, --label V), or with
// --labels name=value,... one sample per named value present. --no-images: no image files, the size
// is the mask's.
// A bad row (missing image, unreadable mask, size mismatch, duplicate id) is reported with the file,
// line and row number, and skipped. docs/formats.md, "Importing", is the reference.
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "aff/image.h"
#include "aff/rle.h"
#include "importers/importer.h"
#include "importers/walk.h"
#include "io/files.h"
#include "io/mask_file.h"

namespace aff::native {

namespace {

using json = nlohmann::json;

struct row {
    int64_t line = 0;  // 1-based line where the row starts
    int64_t number = 0;  // 1-based data row (the CSV header is not a row)
    std::string id, image, instruction, object, part, affordance, split;
    std::vector<std::string> masks;
    std::string problem;  // set when the row itself is malformed
};

// RFC 4180 CSV: quoted fields with "" escapes, commas and newlines inside quotes, CRLF, a UTF-8 BOM.
// One record per row with the line it starts on; blank lines are skipped; a malformed record carries
// its problem.
struct csv_record {
    int64_t line = 0;
    std::vector<std::string> fields;
    std::string problem;
};

std::vector<csv_record> csv_parse(std::string_view text) {
    std::vector<csv_record> out;
    size_t i = 0;
    if (text.substr(0, 3) == "\xEF\xBB\xBF") i = 3;
    int64_t line = 1;
    while (i < text.size()) {
        csv_record rec;
        rec.line = line;
        std::string field;
        bool in_quotes = false, quoted = false, done = false;
        while (!done) {
            if (i >= text.size()) {
                if (in_quotes) rec.problem = "a quoted field is not closed before the end of the file";
                rec.fields.push_back(std::move(field));
                break;
            }
            const char c = text[i];
            if (in_quotes) {
                if (c == '"') {
                    if (i + 1 < text.size() && text[i + 1] == '"') {
                        field.push_back('"');
                        i += 2;
                    } else {
                        in_quotes = false;
                        ++i;
                    }
                } else {
                    if (c == '\n') ++line;
                    field.push_back(c);
                    ++i;
                }
                continue;
            }
            if (c == '"' && field.empty() && !quoted) {
                in_quotes = quoted = true;
                ++i;
            } else if (c == ',') {
                rec.fields.push_back(std::move(field));
                field.clear();
                quoted = false;
                ++i;
            } else if (c == '\r' || c == '\n') {
                rec.fields.push_back(std::move(field));
                if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
                ++i;
                ++line;
                done = true;
            } else {
                if (quoted && rec.problem.empty()) rec.problem = "text after a closing quote (write \"\" for a quote inside a quoted field)";
                field.push_back(c);
                ++i;
            }
        }
        const bool blank = rec.fields.size() == 1 && rec.fields[0].empty() && rec.problem.empty();
        if (!blank) out.push_back(std::move(rec));
    }
    return out;
}

const char* const kKnown[] = {"id", "image", "mask", "instruction", "object", "part", "affordance", "split"};

status read_csv(const std::string& path, std::string_view text, std::vector<row>& rows, import_report& rep,
                bool image_optional) {
    std::vector<csv_record> recs = csv_parse(text);
    if (recs.empty()) {
        error e = make_error(errc::missing_field, "empty file: expected the header id,image,mask,instruction[,object,part,affordance,split]");
        e.file = path;
        return e;
    }
    const csv_record& head = recs[0];
    std::unordered_map<std::string, size_t> col;
    for (size_t k = 0; k < head.fields.size(); ++k) {
        std::string name = head.fields[k];
        while (!name.empty() && (name.back() == ' ' || name.back() == '\t')) name.pop_back();
        while (!name.empty() && (name.front() == ' ' || name.front() == '\t')) name.erase(0, 1);
        bool known = false;
        for (const char* n : kKnown) known = known || name == n;
        if (!known) {
            rep.notes.push_back(path + ":" + std::to_string(head.line) + ": column '" + name + "' is not one of id, image, mask, instruction, object, part, affordance, split (ignored)");
            continue;
        }
        if (col.count(name)) {
            error e = make_error(errc::invalid_argument, "column '" + name + "' appears twice in the header");
            e.file = path;
            e.line = head.line;
            return e;
        }
        col[name] = k;
    }
    for (const char* need : {"id", "image", "mask", "instruction"})
        if (!col.count(need) && !(image_optional && std::string_view(need) == "image")) {
            error e = make_error(errc::missing_field, std::string("the header has no '") + need +
                                                          "' column: expected id,image,mask,instruction[,object,part,affordance,split]");
            e.file = path;
            e.line = head.line;
            return e;
        }
    for (size_t r = 1; r < recs.size(); ++r) {
        const csv_record& rec = recs[r];
        row x;
        x.line = rec.line;
        x.number = int64_t(r);
        x.problem = rec.problem;
        if (x.problem.empty() && rec.fields.size() != head.fields.size())
            x.problem = std::to_string(rec.fields.size()) + " fields where the header has " + std::to_string(head.fields.size());
        auto get = [&](const char* name) -> std::string {
            auto it = col.find(name);
            return it != col.end() && it->second < rec.fields.size() ? rec.fields[it->second] : std::string();
        };
        x.id = get("id");
        x.image = get("image");
        if (std::string m = get("mask"); !m.empty()) x.masks.push_back(m);
        x.instruction = get("instruction");
        x.object = get("object");
        x.part = get("part");
        x.affordance = get("affordance");
        x.split = get("split");
        rows.push_back(std::move(x));
    }
    return ok();
}

void read_jsonl(const std::string& /*path*/, std::string_view text, std::vector<row>& rows) {
    int64_t n = 0;
    for_each_line(text, [&](int64_t line_no, std::string_view line) {
        row x;
        x.line = line_no;
        x.number = ++n;
        json j = json::parse(line, nullptr, false);
        if (j.is_discarded() || !j.is_object()) {
            x.problem = j.is_discarded() ? "not valid JSON" : "a line must be a JSON object";
            rows.push_back(std::move(x));
            return true;
        }
        auto str = [&](const char* key, std::string& out) {
            auto it = j.find(key);
            if (it == j.end() || it->is_null()) return;
            if (it->is_string()) {
                out = it->get<std::string>();
            } else if (it->is_number_integer() && std::string_view(key) == "id") {
                out = it->dump();
            } else if (x.problem.empty()) {
                x.problem = std::string("'") + key + "' must be a string, found " + it->type_name();
            }
        };
        str("id", x.id);
        str("image", x.image);
        str("instruction", x.instruction);
        str("object", x.object);
        str("part", x.part);
        str("affordance", x.affordance);
        str("split", x.split);
        if (auto m = j.find("mask"); m != j.end() && !m->is_null()) {
            if (m->is_string()) {
                x.masks.push_back(m->get<std::string>());
            } else if (m->is_array()) {
                for (const json& e : *m) {
                    if (!e.is_string()) {
                        if (x.problem.empty()) x.problem = "'mask' must be a path or a list of paths";
                        break;
                    }
                    x.masks.push_back(e.get<std::string>());
                }
            } else if (x.problem.empty()) {
                x.problem = "'mask' must be a path or a list of paths";
            }
        }
        rows.push_back(std::move(x));
        return true;
    });
}

}  // namespace

status import_masks(const import_options& opt, dataset_writer& out, import_report& rep) {
    if (!dir_exists(opt.src)) {
        error e = make_error(errc::io_error, "not a folder: --src must be the folder holding the images, the masks and instructions.{jsonl,csv}");
        e.file = opt.src;
        return e;
    }
    std::string path = opt.instructions;
    if (path.empty()) {
        const std::string jl = path_join(opt.src, "instructions.jsonl"), csv = path_join(opt.src, "instructions.csv");
        if (file_exists(jl) && file_exists(csv)) {
            error e = make_error(errc::invalid_argument, "both instructions.jsonl and instructions.csv are here: pass the one to use as --instructions");
            e.file = opt.src;
            return e;
        }
        path = file_exists(jl) ? jl : csv;
        if (!file_exists(path)) {
            error e = make_error(errc::io_error, "no instructions.jsonl or instructions.csv in this folder: write one (docs/formats.md, Importing) or pass --instructions FILE");
            e.file = opt.src;
            return e;
        }
    }
    result<std::string> text = file_read(path);
    if (!text) return text.error();
    std::vector<row> rows;
    const std::string ext = walk::extension_lower(path);
    const size_t first = text->find_first_not_of(" \t\r\n\xEF\xBB\xBF");
    const bool is_jsonl = ext == ".jsonl" || ext == ".json" || (ext != ".csv" && first != std::string::npos && (*text)[first] == '{');
    std::fprintf(stderr, "  reading %s (%s)\n", path.c_str(), is_jsonl ? "JSONL" : "CSV");
    if (is_jsonl) {
        read_jsonl(path, *text, rows);
    } else if (status s = read_csv(path, *text, rows, rep, opt.no_images); !s) {
        return s;
    }

    std::unordered_map<std::string, extent> probed;  // image path -> size
    const bool named = !opt.named_labels.empty();
    mask_read_rule rule = opt.mask_rule;
    if (named) {
        rule.labels.clear();
        for (const auto& [name, v] : opt.named_labels) rule.labels.push_back(v);  // any of them: read once
    }
    int64_t absent_labels = 0;  // (row, named value) pairs without a pixel
    for (row& x : rows) {
        ++rep.read;
        const std::string where = path + ":" + std::to_string(x.line) + ": row " + std::to_string(x.number);
        auto skip = [&](const std::string& why) { rep.skip(where, why + " (skipped)"); };
        if (!x.problem.empty()) {
            skip(x.problem);
            continue;
        }
        if (x.id.empty()) {
            skip("no id");
            continue;
        }
        if (x.image.empty() && !opt.no_images) {
            skip("no image path (pass --no-images to import masks without images, for eval)");
            continue;
        }
        if (x.masks.empty()) {
            skip("no mask path");
            continue;
        }
        std::string split = x.split.empty() ? opt.split : x.split;
        if (!opt.split.empty() && split != opt.split) {
            ++rep.filtered;
            continue;
        }
        const std::string image_path = x.image.empty() ? std::string() : path_join(opt.src, x.image);
        extent size{0, 0};
        if (!opt.no_images) {
            if (auto it = probed.find(image_path); it != probed.end()) {
                size = it->second;
            } else {
                if (!file_exists(image_path)) {
                    skip("image " + image_path +
                         " not found (pass --no-images to import masks without images, for eval)");
                    continue;
                }
                result<extent> e = walk::probe_image_file(image_path);
                if (!e) {
                    skip("image " + image_path + ": " + e.error().message);
                    continue;
                }
                size = *e;
                probed.emplace(image_path, size);
            }
        }
        // The masks of the row; with --labels, the label values they hold (decoded once, split below).
        std::string bad;
        std::vector<std::string> mask_paths;
        std::vector<mask> decoded;
        for (const std::string& m : x.masks) {
            const std::string mp = path_join(opt.src, m);
            result<mask> mk = mask_file_read(mp, rule, &rep.masks_read);
            if (!mk) {
                bad = "mask " + mp + " cannot be read: " + mk.error().message;
                break;
            }
            if (size.width == 0)
                size = extent{mk->width(), mk->height()};  // --no-images: the first mask's size
            if (mk->width() != size.width || mk->height() != size.height) {
                bad =
                    "mask " + mp + " is " + std::to_string(mk->width()) + "x" + std::to_string(mk->height()) +
                    (opt.no_images ? " but the row's first mask is " : " but image " + image_path + " is ") +
                    std::to_string(size.width) + "x" + std::to_string(size.height);
                break;
            }
            mask_paths.push_back(mp);
            decoded.push_back(std::move(mk.value()));
        }
        if (!bad.empty()) {
            skip(bad);
            continue;
        }
        sample base;
        base.width = size.width;
        base.height = size.height;
        base.instruction = x.instruction;
        base.object = x.object;
        base.part = x.part;
        base.affordance = x.affordance;
        base.split = split;
        if (opt.no_images) base.image = x.image;  // kept as written (not placed), possibly ""
        // One sample (the rule's foreground), or one per named label value.
        std::vector<std::pair<std::string, mask_read_rule>> outputs;
        if (!named) {
            outputs.emplace_back("", rule);
        } else {
            for (const auto& [name, v] : opt.named_labels) outputs.emplace_back(name, mask_read_rule{0, {v}});
        }
        int64_t written_here = 0;
        for (const auto& [name, r] : outputs) {
            sample s = base;
            s.id = name.empty() ? x.id : x.id + "/" + name;
            if (!name.empty()) s.affordance = name;
            bool empty = true;
            for (size_t k = 0; k < decoded.size() && bad.empty(); ++k) {
                rle enc;
                if (named) {
                    // Re-read under this one value (the files are small next to the decode of the image).
                    result<mask> mk = mask_file_read(mask_paths[k], r, nullptr);
                    if (!mk) {
                        bad = "mask " + mask_paths[k] + " cannot be read: " + mk.error().message;
                        break;
                    }
                    enc = rle_encode(mk->view());
                } else {
                    enc = rle_encode(decoded[k].view());
                }
                empty = empty && rle_area(enc) == 0;
                s.gt_masks.push_back(mask_ref{std::move(enc), {}});
            }
            if (!bad.empty()) break;
            if (empty) {
                if (named) {
                    ++absent_labels;
                    continue;
                }
                bad = rule.labels.empty()
                          ? "the mask has no foreground pixels"
                          : "the mask has no pixel of value " + std::to_string(rule.labels[0]);
                break;
            }
            if (status st = out.add(std::move(s), opt.no_images ? std::string() : image_path); !st) {
                bad = error_string(st.error());
                break;
            }
            ++written_here;
        }
        if (!bad.empty()) {
            skip(bad);
            continue;
        }
        if (named && written_here == 0) {
            skip("the label map has none of the values of --labels");
            continue;
        }
        rep.written += written_here;
    }
    if (named) {
        rep.count("label_values_absent", absent_labels);
        if (absent_labels > 0)
            rep.notes.push_back(
                path + ": " + std::to_string(absent_labels) +
                " (row, --labels value) pair(s) have no pixel of that value in the row's masks: "
                "no sample for them");
    }
    return ok();
}

}  // namespace aff::native
