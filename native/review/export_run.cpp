// export_run.cpp - see export_run.h.
#include "review/export_run.h"

#include "io/export.h"

namespace aff::native {

result<std::string> export_run(const export_request& r) {
    export_options o;
    o.data = r.data;
    o.pred = r.pred;
    o.out = r.out;
    o.format = r.format;
    o.decisions = r.journal;
    o.state = r.state;
    o.overwrite = r.overwrite;
    o.quiet = true;
    result<export_report> rep = export_dataset(o);
    if (!rep) return rep.error();
    return rep->manifest_json;
}

}  // namespace aff::native
