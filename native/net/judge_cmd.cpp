// judge_cmd.cpp - `affordance judge`: a VLM judge (the image with the predicted mask overlaid, the
// instruction and the reasoning; judge.h's prompt judge-vlm@1) or, with no endpoint, the geometric
// judge (geometric@1), turned into accept / reject / human by a policy. One line per prediction,
// appended and fsync'ed; a rerun skips the ids OUT holds (docs/engine.md, "affordance judge").
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <set>

#include "aff/chat.h"
#include "aff/dataset.h"
#include "aff/geometry.h"
#include "aff/image.h"
#include "aff/judge.h"
#include "aff/prompt.h"
#include "aff/response.h"
#include "aff/rle.h"
#include "cli/commands.h"
#include "io/dataset_io.h"
#include "io/files.h"
#include "net/infer_run.h"
#include "net/net_common.h"

namespace aff::net {

namespace {

// One prediction to judge: its line, the parsed masks / items (original pixels), its sample.
struct judge_item {
    ojson line;
    size_t sample = 0;
    rle mask;  // union of `masks`
    std::vector<box> boxes;
    std::vector<point> points;
    ojson items_json = ojson::array();
    std::optional<double> reward;
};

result<judge_policy> policy_parse(const std::string& text) {
    judge_policy p;
    if (text.empty()) return p;
    // "accept=7,reject=3" (either part may be left out)
    size_t pos = 0;
    while (pos < text.size()) {
        size_t comma = text.find(',', pos);
        if (comma == std::string::npos) comma = text.size();
        const std::string part = text.substr(pos, comma - pos);
        const size_t eq = part.find('=');
        char* end = nullptr;
        const double v = eq == std::string::npos ? 0 : std::strtod(part.c_str() + eq + 1, &end);
        if (eq == std::string::npos || end == part.c_str() + eq + 1 || *end)
            return make_error(errc::invalid_argument,
                              "--policy '" + text + "': write accept=SCORE,reject=SCORE (e.g. accept=7,reject=3)",
                              "policy");
        const std::string k = part.substr(0, eq);
        if (k == "accept")
            p.accept_min_score = v;
        else if (k == "reject")
            p.reject_max_score = v;
        else
            return make_error(errc::invalid_argument, "--policy: unknown key '" + k + "' (accept, reject)", "policy");
        pos = comma + 1;
    }
    if (status st = judge_policy_check(p); !st) return st.error();
    return p;
}

ojson num(double v) {
    if (v == double(int64_t(v))) return ojson(int64_t(v));
    return ojson(v);
}

}  // namespace

result<judge_summary> judge_run(const judge_options& o) {
    judge_summary sum;
    const auto t0 = std::chrono::steady_clock::now();
    const bool vlm = !o.api.endpoint.empty();
    if (vlm && o.api.model.empty())
        return make_error(errc::invalid_argument, "--model is required with --endpoint (the judge model's name)");
    result<judge_policy> pol = policy_parse(o.policy);
    if (!pol) return pol.error();
    sum.judge_name = vlm ? o.api.model : std::string(judge_geometric_key);

    result<native::dataset> ds = native::dataset_load(o.data);
    if (!ds) return ds.error();
    result<std::string> text = native::file_read(o.pred);
    if (!text) return text.error();

    std::vector<judge_item> items;
    std::optional<error> bad;
    native::for_each_line(*text, [&](int64_t n, std::string_view l) {
        auto fail = [&](error e) {
            e.file = o.pred;
            e.line = n;
            bad = e;
            return false;
        };
        judge_item it;
        it.line = ojson::parse(l, nullptr, false);
        if (it.line.is_discarded() || !it.line.is_object())
            return fail(make_error(errc::parse_error, "not a JSON object line"));
        result<prediction> p = prediction_parse(l);
        if (!p) return fail(p.error());
        auto si = ds->index.find(p->id);
        if (si == ds->index.end())
            return fail(make_error(errc::unknown_id, "sample id '" + p->id + "' is not in " + o.data + " (wrong --data?)",
                                   "id"));
        it.sample = si->second;
        const sample& s = ds->samples[it.sample];
        if (!p->has_masks)
            return fail(make_error(errc::missing_field,
                                   "the line has no 'masks': run `affordance segment` on the predictions first and "
                                   "judge its output",
                                   "masks"));
        if (p->masks.empty()) {
            it.mask = rle_empty(s.height, s.width);
        } else {
            result<rle> u = rle_merge(p->masks);
            if (!u) return fail(u.error());
            it.mask = std::move(*u);
        }
        if (it.mask.height != s.height || it.mask.width != s.width)
            return fail(make_error(errc::size_mismatch, "the mask is not the sample's size", "masks"));
        std::string ic = it.line.value("items_coords", it.line.value("coords", std::string("original")));
        const extent img{s.width, s.height};
        for (const prediction_item& pi : p->items) {
            ojson j = ojson::object();
            if (pi.bbox) {
                box b = ic == "model840" ? box_model_to_original(*pi.bbox, img) : *pi.bbox;
                it.boxes.push_back(b);
                j["bbox_2d"] = {num(b.x1), num(b.y1), num(b.x2), num(b.y2)};
            }
            if (pi.point) {
                point q = ic == "model840" ? point_model_to_original(*pi.point, img) : *pi.point;
                it.points.push_back(q);
                j["point_2d"] = {num(q.x), num(q.y)};
            }
            if (!pi.affordance.empty()) j["affordance"] = pi.affordance;
            it.items_json.push_back(j);
        }
        if (auto r = it.line.find("reward"); r != it.line.end()) {
            if (r->is_number()) it.reward = r->get<double>();
            if (r->is_object() && r->contains("total") && (*r)["total"].is_number())
                it.reward = (*r)["total"].get<double>();
        }
        items.push_back(std::move(it));
        return true;
    });
    if (bad) return *bad;
    sum.total = items.size();

    // OUT: resume by id; a file written by another judge is refused.
    jsonl_appender out;
    std::vector<ojson> kept;
    bool torn = false;
    if (status st = out.open(o.out, &kept, &torn); !st) return st.error();
    std::set<std::string> done;
    auto count = [&](const std::string& d) {
        if (d == "accept") ++sum.accepted;
        else if (d == "reject") ++sum.rejected;
        else ++sum.human;
    };
    for (size_t i = 0; i < kept.size(); ++i) {
        const ojson& j = kept[i];
        const std::string who = j.contains("judge") && j["judge"].is_object() ? j["judge"].value("judge", std::string()) : "";
        if (who != sum.judge_name) {
            error e = make_error(errc::invalid_argument,
                                 "line " + std::to_string(i + 1) + " was judged by '" + who + "', not '" + sum.judge_name +
                                     "': write to another --out, or delete the file");
            e.file = o.out;
            return e;
        }
        done.insert(json_id(j));
        count(j["judge"].value("decision", std::string("human")));
    }
    sum.resumed = done.size();
    if (torn) std::fprintf(stderr, "note: %s ended in a torn line (a killed run): it was dropped\n", o.out.c_str());
    if (!done.empty()) std::fprintf(stderr, "resuming: %zu judged line(s) in %s are kept\n", done.size(), o.out.c_str());

    std::vector<size_t> todo;
    for (size_t i = 0; i < items.size(); ++i)
        if (!done.count(json_id(items[i].line))) todo.push_back(i);

    auto write = [&](const judge_item& it, const judge_verdict& v, judge_decision d, const ojson& extra) -> status {
        ojson line;
        line["id"] = it.line["id"];
        ojson j;
        j["verdict"] = verdict_kind_name(v.verdict);
        j["score"] = v.score;
        j["reason"] = v.reason;
        j["judge"] = sum.judge_name;
        j["prompt"] = vlm ? ojson(judge_prompt_key) : ojson(nullptr);
        j["policy"] = judge_policy_describe(*pol);
        j["decision"] = judge_decision_name(d);
        for (auto e = extra.begin(); e != extra.end(); ++e) j[e.key()] = e.value();
        line["judge"] = j;
        count(judge_decision_name(d));
        return out.append(line);
    };

    if (!vlm) {
        std::fprintf(stderr, "affordance judge: no --endpoint: the geometric judge (%s) decides, not a VLM\n",
                     judge_geometric_key);
        for (size_t i : todo) {
            const judge_item& it = items[i];
            if (status big = rle_check_decodable(it.mask.height, it.mask.width,
                                                 "the mask of sample '" + ds->samples[it.sample].id + "'");
                !big) {
                error e = big.error();
                e.file = o.pred;
                return e;
            }
            mask m = rle_to_mask(it.mask);
            geometric_judge_input in;
            in.mask = m.view();
            in.boxes = it.boxes;
            in.points = it.points;
            in.reward_total = it.reward;
            geometric_judgement g = judge_geometric(in);
            ojson checks = ojson::array();
            for (const judge_check& c : g.checks)
                checks.push_back({{"name", c.name}, {"applicable", c.applicable}, {"passed", c.passed},
                                  {"value", c.value}, {"detail", c.detail}});
            if (status st = write(it, g.verdict, judge_policy_apply(*pol, g.verdict), {{"checks", checks}}); !st)
                return st.error();
            ++sum.written;
        }
        sum.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        return sum;
    }

    const std::string url = chat_url(o.api.endpoint);
    http_client client(api_options_http(o.api, "judge"));
    auto build = [&](size_t k) -> http_request {
        http_request r;
        r.url = url;
        const judge_item& it = items[todo[k]];
        const sample& s = ds->samples[it.sample];
        const std::string path = native::path_join(ds->dir, s.image);
        result<std::string> bytes = native::file_read(path);
        if (!bytes) {
            r.error = "sample '" + s.id + "': " + error_string(bytes.error());
            return r;
        }
        result<rgb_image> im =
            image_decode_rgb(reinterpret_cast<const uint8_t*>(bytes->data()), bytes->size(), 400'000'000);
        if (!im) {
            r.error = "sample '" + s.id + "': " + path + ": " + error_string(im.error());
            return r;
        }
        if (status big = rle_check_decodable(it.mask.height, it.mask.width, "the mask"); !big) {
            r.error = "sample '" + s.id + "': " + error_string(big.error());
            return r;
        }
        mask m = rle_to_mask(it.mask);
        result<rgb_image> ov = judge_overlay_render(*im, m.view(), it.boxes, it.points);
        if (!ov) {
            r.error = "sample '" + s.id + "': " + error_string(ov.error());
            return r;
        }
        judge_prompt_input in;
        in.instruction = s.instruction;
        in.object = s.object;
        in.part = s.part;
        in.affordance = s.affordance;
        if (it.line.contains("response") && it.line["response"].is_string()) {
            const std::string resp = it.line["response"].get<std::string>();
            response rp = response_parse(resp);
            std::string reasoning(rp.think.content(resp));
            if (rp.rethink.state != block_state::none)
                reasoning += (reasoning.empty() ? "" : "\n") + std::string(rp.rethink.content(resp));
            in.reasoning = reasoning;
        }
        in.answer = it.items_json.empty() ? std::string() : it.items_json.dump();
        chat_request rq;
        rq.model = o.api.model;
        rq.system = std::string(judge_prompt_system());
        rq.image_urls = {data_url_make("image/png", rgb_encode_png(*ov))};
        rq.text = judge_prompt_render(in);
        rq.temperature = 0;
        rq.max_tokens = o.max_tokens;
        result<std::string> body = chat_request_json(rq);
        if (!body) {
            r.error = "sample '" + s.id + "': " + error_string(body.error());
            return r;
        }
        r.body = std::move(*body);
        return r;
    };
    std::optional<error> fatal;
    auto on_done = [&](size_t k, const http_outcome& res) -> bool {
        const judge_item& it = items[todo[k]];
        if (!res.ok) {
            sum.failures.push_back(json_id(it.line) + ": " + res.error);
            return true;
        }
        result<chat_response> cr = chat_response_parse(res.body);
        const std::string reply = cr && !cr->choices.empty() ? cr->choices[0].content : std::string();
        result<judge_verdict> v = judge_verdict_parse_any(reply);
        ojson extra = {{"timing", {{"ms", int64_t(res.ms + 0.5)}, {"attempts", res.attempts}}}};
        judge_verdict jv;
        judge_decision d;
        if (v) {
            jv = *v;
            d = judge_policy_apply(*pol, jv);
            extra["parse"] = judge_parse_mode_name(jv.mode);
        } else {
            // The judge answered but not with a verdict: a person decides, and the line says why.
            jv.verdict = verdict_kind::unsure;
            jv.score = 0;
            jv.reason = "the judge's reply is not a verdict: " + error_string(v.error());
            d = judge_decision::human;
            extra["parse"] = "failed";
            extra["reply"] = reply.substr(0, 2000);
        }
        if (status st = write(it, jv, d, extra); !st) {
            fatal = st.error();
            return false;
        }
        ++sum.written;
        return true;
    };
    sum.http = client.run(todo.size(), build, on_done, chat_body_problem);
    if (fatal) return *fatal;
    sum.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return sum;
}

int judge_print(const judge_options& o, const result<judge_summary>& r) {
    if (!r) {
        print_error(r.error());
        return r.error().code == errc::invalid_argument ? 2 : 1;
    }
    const judge_summary& s = *r;
    std::fprintf(stderr,
                 "affordance judge: %zu/%zu judged by %s in %s (%zu new, %zu kept); accept %zu, reject %zu, human "
                 "%zu; %zu failed; %.2f s%s%s\n",
                 s.resumed + s.written, s.total, s.judge_name.c_str(), o.out.c_str(), s.written, s.resumed, s.accepted,
                 s.rejected, s.human, s.failures.size(), s.wall_s, o.api.endpoint.empty() ? "" : "; ",
                 o.api.endpoint.empty() ? "" : http_summary_text(s.http).c_str());
    return report_failures(s.failures);
}

}  // namespace aff::net

namespace aff::cli {

void judge_register(CLI::App& app, int& exit_code) {
    auto o = std::make_shared<net::judge_options>();
    CLI::App* c = app.add_subcommand(
        "judge", "Judge segmented predictions with a VLM (the mask overlaid on the image) or, with no endpoint, "
                 "the geometric judge");
    c->add_option("--data", o->data, "Dataset folder")->required();
    c->add_option("--pred", o->pred, "Segmented predictions (`affordance segment` output: masks + items)")->required();
    c->add_option("--out", o->out, "Judge JSONL to append to (a rerun skips the ids it holds)")->required();
    net::api_options_add(c, o->api, false);
    c->add_option("--policy", o->policy,
                  "Thresholds: accept=SCORE,reject=SCORE (default accept=7,reject=3: accept when the verdict is "
                  "accept and score >= 7; reject when the verdict is reject or score <= 3; else a person decides)");
    c->add_option("--max-tokens", o->max_tokens, "max_tokens of the judge's reply")->capture_default_str();
    c->callback([o, &exit_code] { exit_code = net::judge_print(*o, net::judge_run(*o)); });
}

}  // namespace aff::cli
