// mask_file.h - reading a mask image FILE under the one rule of aff/image.h (`> 0` for lossless label
// images, `>= 128` for lossy JPEG, or the user's --threshold / --label), and keeping count of what was
// applied so that a command can say it. Every command that reads a mask file goes through here
// (import --from masks / instructpart, mask to-rle / info, validate, the dataset's PNG masks).
//
//   native::mask_file_tally tally;
//   result<mask> m = native::mask_file_read(path, rule, &tally);   // errors carry the path
//   if (std::string n = tally.note(); !n.empty()) report(n);      // "2 mask file(s) are JPEG (lossy): ..."
#pragma once

#include <map>
#include <string>

#include "aff/image.h"
#include "io/files.h"

namespace aff::native {

// What the reads of one run applied: per rule text ("JPEG (lossy): foreground is grey >= 128"), how many
// files and the first of them.
struct mask_file_tally {
    struct entry {
        int64_t files = 0;
        std::string first;
        bool lossy = false;
    };
    std::map<std::string, entry> by_rule;

    void add(const std::string& path, const mask_read_info& how) {
        entry& e = by_rule[mask_read_rule_text(how)];
        if (e.files++ == 0) e.first = path;
        e.lossy = e.lossy || how.lossy;
    }
    bool any_lossy() const {
        for (const auto& [rule, e] : by_rule)
            if (e.lossy) return true;
        return false;
    }
    // One line per rule that read a lossy file ("" when none did): what was read and how to change it.
    std::string note() const {
        std::string out;
        for (const auto& [rule, e] : by_rule) {
            if (!e.lossy) continue;
            if (!out.empty()) out += "; ";
            out += std::to_string(e.files) + " mask file(s) (" + e.first + (e.files > 1 ? ", ..." : "") +
                   ") read as " + rule +
                   ": lossy compression leaves noise around the edges, so any non-zero "
                   "value would be wrong (pass --threshold T to choose the level)";
        }
        return out;
    }
};

// Reads and decodes `path` under `rule`; the error names the file. `tally` (optional) records the rule
// applied.
inline result<mask> mask_file_read(const std::string& path, const mask_read_rule& rule = {},
                                   mask_file_tally* tally = nullptr) {
    result<std::string> bytes = file_read(path);
    if (!bytes) return bytes.error();
    mask_read_info how;
    result<mask> m =
        image_decode_mask(reinterpret_cast<const uint8_t*>(bytes->data()), bytes->size(), rule, &how);
    if (!m) {
        error e = m.error();
        e.file = path;
        return e;
    }
    if (tally) tally->add(path, how);
    return m;
}

}  // namespace aff::native
