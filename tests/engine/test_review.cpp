// Tests of review.h: the decisions journal (docs/formats.md "Review decisions journal, version 1"), its
// replay, the statuses, the curated selection ("Curated export") and the sample list's filters / sorts.
// Expected values are written by hand from the documented rules.
#include "aff/review.h"

#include <cmath>
#include <string>
#include <vector>

#include "check.h"

namespace {

aff::rle make_rle(int h, int w, std::vector<uint32_t> counts) {
    aff::rle r;
    r.height = h;
    r.width = w;
    r.counts = std::move(counts);
    return r;
}

aff::decision dec(const std::string& id, int item, aff::verdict v, int64_t seq = 0) {
    aff::decision d;
    d.id = id;
    d.item = item;
    d.v = v;
    d.seq = seq;
    return d;
}

aff::decision fix(const std::string& id, int item, aff::verdict v, aff::rle m, int64_t seq = 0) {
    aff::decision d = dec(id, item, v, seq);
    d.mask = std::move(m);
    d.mask_source = "brush";
    return d;
}

aff::review_state replay(const std::vector<aff::decision>& ds) {
    aff::review_state s;
    for (const auto& d : ds) s.apply(d);
    return s;
}

using aff::review_status;
using aff::verdict;

}  // namespace

TEST(verdict_and_status_names) {
    CHECK_EQ(std::string(aff::verdict_name(verdict::none)), "none");
    CHECK_EQ(std::string(aff::verdict_name(verdict::accept)), "accept");
    CHECK_EQ(std::string(aff::verdict_name(verdict::reject)), "reject");
    CHECK_EQ(std::string(aff::verdict_name(verdict::needs_fix)), "needs_fix");
    for (verdict v : {verdict::none, verdict::accept, verdict::reject, verdict::needs_fix}) {
        auto p = aff::verdict_parse(aff::verdict_name(v));
        REQUIRE(p.has_value());
        CHECK(*p == v);
    }
    CHECK(!aff::verdict_parse("Accept").has_value());
    CHECK(!aff::verdict_parse("").has_value());
    const char* names[] = {"undecided", "accepted", "rejected", "needs_fix", "fixed", "partial"};
    for (int i = 0; i < 6; ++i) CHECK_EQ(std::string(aff::review_status_name(review_status(i))), names[i]);
}

TEST(decision_line_exact_text) {
    aff::decision d = dec("mug_handle", -1, verdict::accept, 7);
    d.note = "ok \"quoted\"";
    d.user = "ana";
    d.time_ms = 1767225600000;
    d.client = "tab-1";
    CHECK_EQ(
        aff::decision_to_json(d),
        std::string("{\"v\":1,\"seq\":7,\"id\":\"mug_handle\",\"item\":-1,\"verdict\":\"accept\",\"note\":"
                    "\"ok \\\"quoted\\\"\","
                    "\"mask_source\":\"\",\"user\":\"ana\",\"time_ms\":1767225600000,\"client\":\"tab-1\"}"));
    // A 4x4 centre square: counts 5 2 2 2 5, compressed "52203" (coco-rle.md).
    aff::decision f = fix("s", 2, verdict::needs_fix, make_rle(4, 4, {5, 2, 2, 2, 5}), 8);
    CHECK_EQ(aff::decision_to_json(f),
             std::string("{\"v\":1,\"seq\":8,\"id\":\"s\",\"item\":2,\"verdict\":\"needs_fix\",\"note\":\"\","
                         "\"mask\":{\"size\":[4,4],\"counts\":\"52203\"},\"mask_source\":\"brush\",\"user\":"
                         "\"\",\"time_ms\":0,\"client\":\"\"}"));
}

TEST(decision_round_trip) {
    aff::decision d = fix("a/b c", 3, verdict::accept, make_rle(3, 5, {0, 4, 6, 5}), 12);
    d.note = "handle only, caf\xc3\xa9";
    d.user = "bo";
    d.time_ms = -5;  // before 1970: still an integer
    d.client = "window";
    d.mask_source = "sam2";
    d.extra_json = "{\"tool\":{\"clicks\":[[1,2,1]]}}";
    const std::string line = aff::decision_to_json(d);
    auto p = aff::decision_parse(line);
    REQUIRE(p.has_value());
    CHECK_EQ(p->seq, 12);
    CHECK_EQ(p->id, "a/b c");
    CHECK_EQ(p->item, 3);
    CHECK(p->v == verdict::accept);
    CHECK_EQ(p->note, d.note);
    REQUIRE(p->mask.has_value());
    CHECK(*p->mask == *d.mask);
    CHECK_EQ(p->mask_source, "sam2");
    CHECK_EQ(p->user, "bo");
    CHECK_EQ(p->time_ms, -5);
    CHECK_EQ(p->client, "window");
    CHECK_EQ(p->extra_json, d.extra_json);
    CHECK_EQ(aff::decision_to_json(p.value()), line);  // stable
}

TEST(decision_unknown_fields_are_kept) {
    const std::string in =
        "{\"id\":5,\"verdict\":\"reject\",\"zeta\":[1,2.5,\"x\"],\"alpha\":{\"k\":null},\"seq\":3}";
    auto p = aff::decision_parse(in);
    REQUIRE(p.has_value());
    CHECK_EQ(p->id, "5");  // an integer id reads as its decimal text
    CHECK_EQ(p->item, -1);
    CHECK_EQ(p->seq, 3);
    CHECK_EQ(p->extra_json, "{\"alpha\":{\"k\":null},\"zeta\":[1,2.5,\"x\"]}");
    const std::string out = aff::decision_to_json(p.value());
    CHECK_EQ(
        out,
        std::string(
            "{\"v\":1,\"seq\":3,\"id\":\"5\",\"item\":-1,\"verdict\":\"reject\",\"note\":\"\",\"mask_"
            "source\":\"\","
            "\"user\":\"\",\"time_ms\":0,\"client\":\"\",\"alpha\":{\"k\":null},\"zeta\":[1,2.5,\"x\"]}"));
    // A known name smuggled into extra_json is not written twice.
    aff::decision d = dec("x", -1, verdict::none);
    d.extra_json = "{\"seq\":99,\"other\":1}";
    CHECK_EQ(aff::decision_to_json(d),
             std::string("{\"v\":1,\"seq\":0,\"id\":\"x\",\"item\":-1,\"verdict\":\"none\",\"note\":\"\","
                         "\"mask_source\":\"\",\"user\":\"\",\"time_ms\":0,\"client\":\"\",\"other\":1}"));
}

TEST(decision_parse_errors_name_the_field) {
    struct bad {
        const char* line;
        aff::errc code;
        const char* field;
    };
    const bad cases[] = {
        {"{\"verdict\":\"accept\"}", aff::errc::missing_field, "id"},
        {"{\"id\":\"a\"}", aff::errc::missing_field, "verdict"},
        {"{\"id\":\"a\",\"verdict\":\"maybe\"}", aff::errc::wrong_type, "verdict"},
        {"{\"id\":\"a\",\"verdict\":1}", aff::errc::wrong_type, "verdict"},
        {"{\"id\":\"a\",\"verdict\":\"accept\",\"item\":-2}", aff::errc::wrong_type, "item"},
        {"{\"id\":\"a\",\"verdict\":\"accept\",\"item\":1.5}", aff::errc::wrong_type, "item"},
        {"{\"id\":\"a\",\"verdict\":\"accept\",\"seq\":-1}", aff::errc::wrong_type, "seq"},
        {"{\"id\":\"a\",\"verdict\":\"accept\",\"note\":3}", aff::errc::wrong_type, "note"},
        {"{\"id\":\"a\",\"verdict\":\"accept\",\"time_ms\":\"now\"}", aff::errc::wrong_type, "time_ms"},
        {"{\"id\":\"a\",\"verdict\":\"accept\",\"mask\":{\"size\":[4,4],\"counts\":\"5220\"}}",
         aff::errc::invalid_rle, "mask.counts"},
        {"{\"id\":\"a\",\"verdict\":\"accept\",\"mask\":{\"size\":[4,4]}}", aff::errc::missing_field,
         "mask.counts"},
        {"{\"id\":\"a\",\"verdict\":\"accept\",\"mask\":{\"size\":[4],\"counts\":\"\"}}",
         aff::errc::wrong_type, "mask.size"},
        {"{\"id\":\"a\",\"verdict\":\"accept\",\"mask\":{\"size\":[2,2],\"counts\":[1,-1,4]}}",
         aff::errc::invalid_rle, "mask.counts"},
        {"{\"id\":\"a\",\"verdict\":\"accept\",\"mask\":\"52203\"}", aff::errc::wrong_type, "mask"},
        {"{\"id\":\"a\",\"verdict\":\"accept\",\"v\":2}", aff::errc::unsupported, "v"},
        {"[1,2]", aff::errc::wrong_type, ""},
    };
    for (const bad& b : cases) {
        auto p = aff::decision_parse(b.line);
        CHECK(!p.has_value());
        if (p.has_value()) {
            std::printf("  accepted: %s\n", b.line);
            continue;
        }
        CHECK_EQ(int(p.error().code), int(b.code));
        CHECK_EQ(p.error().field, std::string(b.field));
        CHECK(!p.error().message.empty());
    }
    // A syntax error carries the byte column: the stray 'x' is at offset 10.
    auto p = aff::decision_parse("{\"id\":\"a\",x}");
    REQUIRE(!p.has_value());
    CHECK_EQ(int(p.error().code), int(aff::errc::parse_error));
    CHECK_EQ(p.error().column, 10);
    // Uncompressed counts and a null mask are accepted.
    auto q = aff::decision_parse(
        "{\"id\":\"a\",\"verdict\":\"accept\",\"mask\":{\"size\":[4,4],\"counts\":[5,2,2,2,5]}}");
    REQUIRE(q.has_value());
    REQUIRE(q->mask.has_value());
    CHECK_EQ(aff::rle_to_string(*q->mask), "52203");
    auto n = aff::decision_parse("{\"id\":\"a\",\"verdict\":\"accept\",\"mask\":null,\"seq\":4.0}");
    REQUIRE(n.has_value());
    CHECK(!n->mask.has_value());
    CHECK_EQ(n->seq, 4);
}

TEST(replay_last_writer_wins_and_file_order) {
    const std::string text =
        "{\"v\":1,\"seq\":1,\"id\":\"a\",\"verdict\":\"accept\",\"user\":\"ana\"}\n"
        "{\"v\":1,\"seq\":2,\"id\":\"b\",\"verdict\":\"reject\"}\n"
        "\n"
        "{\"v\":1,\"seq\":3,\"id\":\"a\",\"verdict\":\"reject\",\"note\":\"wrong part\",\"user\":\"bo\"}\r\n"
        // seq not above the last: still applied (file order is the truth), last_seq stays the maximum
        "{\"v\":1,\"seq\":2,\"id\":\"b\",\"verdict\":\"accept\"}\n";
    aff::replay_report rep;
    aff::review_state st = aff::journal_replay(text, &rep);
    CHECK_EQ(rep.lines, 4u);
    CHECK_EQ(rep.applied, 4u);
    CHECK(!rep.torn_tail);
    CHECK_EQ(rep.valid_bytes, text.size());
    CHECK(rep.problems.empty());
    CHECK_EQ(st.last_seq(), 3);
    const aff::sample_review* a = st.find("a");
    REQUIRE(a != nullptr);
    CHECK(a->sample.v == verdict::reject);
    CHECK_EQ(a->sample.note, "wrong part");
    CHECK_EQ(a->sample.user, "bo");
    CHECK_EQ(a->sample.seq, 3);
    CHECK(st.status("a") == review_status::rejected);
    CHECK(st.status("b") == review_status::accepted);
    CHECK(st.status("nobody") == review_status::undecided);
    CHECK(st.find("nobody") == nullptr);
    CHECK_EQ(st.decided_count(), 2u);
}

TEST(replay_torn_tail_is_ignored) {
    const std::string good =
        "{\"seq\":1,\"id\":\"a\",\"verdict\":\"accept\"}\n{\"seq\":2,\"id\":\"b\",\"verdict\":\"accept\"}\n";
    const std::string text = good + "{\"seq\":3,\"id\":\"a\",\"verd";
    aff::replay_report rep;
    aff::review_state st = aff::journal_replay(text, &rep);
    CHECK(rep.torn_tail);
    CHECK_EQ(rep.lines, 3u);
    CHECK_EQ(rep.applied, 2u);
    CHECK(rep.problems.empty());
    CHECK_EQ(rep.valid_bytes, good.size());
    CHECK(st.status("a") == review_status::accepted);
    CHECK_EQ(st.last_seq(), 2);
    // A last line without a newline that parses is applied; valid_bytes still ends at the last newline.
    const std::string whole = good + "{\"seq\":3,\"id\":\"a\",\"verdict\":\"reject\"}";
    aff::review_state st2 = aff::journal_replay(whole, &rep);
    CHECK(!rep.torn_tail);
    CHECK_EQ(rep.applied, 3u);
    CHECK_EQ(rep.valid_bytes, good.size());
    CHECK(st2.status("a") == review_status::rejected);
    // Empty text, and no report pointer.
    aff::review_state st3 = aff::journal_replay("", &rep);
    CHECK_EQ(rep.lines, 0u);
    CHECK_EQ(rep.valid_bytes, 0u);
    CHECK_EQ(st3.decided_count(), 0u);
    CHECK_EQ(aff::journal_replay(text).decided_count(), 2u);
}

TEST(replay_bad_middle_line_is_reported_and_skipped) {
    const std::string text =
        "{\"seq\":1,\"id\":\"a\",\"verdict\":\"accept\"}\n"
        "{\"seq\":2,\"id\":\"b\",\"verdict\":\"accep\"}\n"  // line 2: unknown verdict
        "not json at all\n"                                 // line 3: syntax
        "{\"seq\":4,\"id\":\"c\",\"verdict\":\"reject\"}\n";
    aff::replay_report rep;
    aff::review_state st = aff::journal_replay(text, &rep);
    CHECK_EQ(rep.lines, 4u);
    CHECK_EQ(rep.applied, 2u);
    CHECK(!rep.torn_tail);
    REQUIRE(rep.problems.size() == 2u);
    CHECK_EQ(rep.problems[0].line, 2);
    CHECK_EQ(rep.problems[0].field, "verdict");
    CHECK_EQ(rep.problems[1].line, 3);
    CHECK_EQ(int(rep.problems[1].code), int(aff::errc::parse_error));
    CHECK(st.status("a") == review_status::accepted);
    CHECK(st.status("b") == review_status::undecided);
    CHECK(st.status("c") == review_status::rejected);
    CHECK_EQ(st.last_seq(), 4);
}

TEST(undo_is_a_restoring_line) {
    aff::review_state st;
    aff::decision a = dec("s", -1, verdict::accept, 1);
    a.note = "looks right";
    st.apply(a);
    const aff::target_state before = st.target("s", -1);  // what the UI remembers for undo
    aff::decision r = dec("s", -1, verdict::reject, 2);
    st.apply(r);
    CHECK(st.status("s") == review_status::rejected);
    aff::decision undo = aff::decision_restoring("s", -1, before);
    undo.seq = 3;
    // The undo is written to the journal like any line, and replays the same way.
    const std::string journal = aff::decision_to_json(a) + "\n" + aff::decision_to_json(r) + "\n" +
                                aff::decision_to_json(undo) + "\n";
    aff::review_state re = aff::journal_replay(journal);
    st.apply(undo);
    for (const aff::review_state* m : {&st, &re}) {
        CHECK(m->status("s") == review_status::accepted);
        CHECK_EQ(m->target("s", -1).note, "looks right");
        CHECK_EQ(m->last_seq(), 3);
    }
    // Undo of a first decision: back to none (undecided).
    aff::review_state u;
    const aff::target_state empty = u.target("t", 1);
    u.apply(fix("t", 1, verdict::accept, make_rle(2, 2, {1, 3})));
    CHECK_EQ(u.find("t")->items.size(), 1u);
    u.apply(aff::decision_restoring("t", 1, empty));
    CHECK_EQ(u.find("t")->items.size(), 0u);  // a cleared item is removed
    CHECK(u.status("t") == review_status::undecided);
    CHECK_EQ(u.decided_count(), 0u);
}

TEST(statuses) {
    const aff::rle m = make_rle(2, 2, {1, 3});
    struct row {
        std::vector<aff::decision> ds;
        int items;
        review_status want;
    };
    const row rows[] = {
        {{}, 2, review_status::undecided},
        {{dec("s", -1, verdict::none)}, 2, review_status::undecided},
        {{dec("s", -1, verdict::accept)}, 2, review_status::accepted},
        {{dec("s", -1, verdict::accept)}, 0, review_status::accepted},
        {{dec("s", -1, verdict::accept)}, -1, review_status::accepted},
        {{dec("s", -1, verdict::reject), fix("s", 0, verdict::accept, m)}, 2, review_status::rejected},
        {{dec("s", -1, verdict::needs_fix)}, 2, review_status::needs_fix},
        {{dec("s", -1, verdict::needs_fix)}, 0, review_status::needs_fix},
        {{fix("s", -1, verdict::needs_fix, m)}, 2, review_status::fixed},
        {{fix("s", -1, verdict::accept, m), dec("s", 0, verdict::needs_fix)}, 2, review_status::fixed},
        // item-level
        {{dec("s", 0, verdict::accept)}, 2, review_status::partial},
        {{dec("s", 0, verdict::accept)}, -1, review_status::partial},
        {{dec("s", 0, verdict::accept), dec("s", 1, verdict::reject)}, 2, review_status::accepted},
        {{dec("s", 0, verdict::reject), dec("s", 1, verdict::reject)}, 2, review_status::rejected},
        {{dec("s", 0, verdict::accept), fix("s", 1, verdict::needs_fix, m)}, 2, review_status::fixed},
        {{dec("s", 0, verdict::accept), dec("s", 1, verdict::needs_fix)}, 2, review_status::needs_fix},
        {{dec("s", 0, verdict::needs_fix)}, 2, review_status::needs_fix},  // pending beats partial
        // sample verdict inherited by undecided items
        {{dec("s", -1, verdict::accept), dec("s", 1, verdict::reject)}, 2, review_status::accepted},
        {{dec("s", -1, verdict::accept), dec("s", 0, verdict::reject), dec("s", 1, verdict::reject)},
         2,
         review_status::rejected},
        {{dec("s", -1, verdict::accept), fix("s", 0, verdict::accept, m)}, 2, review_status::fixed},
        {{dec("s", -1, verdict::needs_fix), fix("s", 0, verdict::needs_fix, m)}, 2, review_status::needs_fix},
        {{dec("s", -1, verdict::needs_fix), fix("s", 0, verdict::needs_fix, m), dec("s", 1, verdict::accept)},
         2,
         review_status::fixed},
        {{dec("s", -1, verdict::reject), dec("s", 0, verdict::accept)}, 2, review_status::rejected},
        // an item decision beyond the known item count is ignored
        {{dec("s", 5, verdict::accept)}, 2, review_status::undecided},
    };
    int i = 0;
    for (const row& r : rows) {
        aff::review_state st = replay(r.ds);
        const review_status got = st.status("s", r.items);
        if (got != r.want)
            std::printf("  row %d: got %s, want %s\n", i, aff::review_status_name(got),
                        aff::review_status_name(r.want));
        CHECK(got == r.want);
        ++i;
    }
}

TEST(curate_rules) {
    // Three 2x2 masks, column-major counts (zeros first): item 0 top-left, item 1 bottom-right.
    const aff::rle i0 = make_rle(2, 2, {0, 1, 3}), i1 = make_rle(2, 2, {3, 1}),
                   uni = make_rle(2, 2, {0, 1, 2, 1});
    const aff::rle fx = make_rle(2, 2, {2, 2});  // the right column
    const std::vector<aff::rle> items = {i0, i1}, none_items, unions = {uni};
    auto run = [&](const std::vector<aff::decision>& ds, const std::vector<aff::rle>& im) {
        aff::review_state st = replay(ds);
        return aff::curate(st.find("s"), im, unions);
    };
    {  // no decision
        aff::curated c = aff::curate(nullptr, items, unions);
        CHECK(!c.keep);
        CHECK_EQ(c.reason, "undecided");
        CHECK(c.status == review_status::undecided);
        CHECK_EQ(run({dec("s", -1, verdict::none)}, items).reason, "undecided");
    }
    {  // sample reject wins over item fixes
        aff::curated c = run({fix("s", 0, verdict::accept, fx), dec("s", -1, verdict::reject)}, items);
        CHECK(!c.keep);
        CHECK_EQ(c.reason, "rejected");
        CHECK(c.status == review_status::rejected);
        CHECK(c.masks.empty());
    }
    {  // sample-level fixed mask replaces everything
        for (verdict v : {verdict::accept, verdict::needs_fix}) {
            aff::curated c = run(
                {dec("s", 0, verdict::reject), dec("s", 1, verdict::needs_fix), fix("s", -1, v, fx)}, items);
            CHECK(c.keep);
            CHECK(c.fixed);
            REQUIRE(c.masks.size() == 1u);
            CHECK(c.masks[0] == fx);
            CHECK(c.items == std::vector<int>{-1});
            CHECK(c.status == review_status::fixed);
            CHECK_EQ(c.reason, "");
        }
    }
    {  // sample accepted: every item inherits accept -> both predicted item masks
        aff::curated c = run({dec("s", -1, verdict::accept)}, items);
        CHECK(c.keep);
        CHECK(!c.fixed);
        REQUIRE(c.masks.size() == 2u);
        CHECK(c.masks[0] == i0);
        CHECK(c.masks[1] == i1);
        CHECK(c.items == (std::vector<int>{0, 1}));
        CHECK(c.status == review_status::accepted);
    }
    {  // sample accepted, item 1 rejected -> item 0 only
        aff::curated c = run({dec("s", -1, verdict::accept), dec("s", 1, verdict::reject)}, items);
        CHECK(c.keep);
        REQUIRE(c.masks.size() == 1u);
        CHECK(c.masks[0] == i0);
        CHECK(c.items == std::vector<int>{0});
    }
    {  // item 1 accepted with a fixed mask replaces its prediction
        aff::curated c = run({dec("s", 0, verdict::accept), fix("s", 1, verdict::accept, fx)}, items);
        CHECK(c.keep);
        CHECK(c.fixed);
        REQUIRE(c.masks.size() == 2u);
        CHECK(c.masks[0] == i0);
        CHECK(c.masks[1] == fx);
        CHECK(c.status == review_status::fixed);
    }
    {  // needs_fix with a fixed mask is kept; needs_fix without one leaves the sample out
        aff::curated c = run({dec("s", 0, verdict::reject), fix("s", 1, verdict::needs_fix, fx)}, items);
        CHECK(c.keep);
        CHECK(c.masks.size() == 1u && c.masks[0] == fx);
        CHECK(c.items == std::vector<int>{1});
        aff::curated p = run({dec("s", 0, verdict::accept), dec("s", 1, verdict::needs_fix)}, items);
        CHECK(!p.keep);
        CHECK_EQ(p.reason, "needs_fix");
        CHECK(p.masks.empty());
        CHECK(p.status == review_status::needs_fix);
        aff::curated q = run({dec("s", -1, verdict::needs_fix)}, items);
        CHECK(!q.keep);
        CHECK_EQ(q.reason, "needs_fix");
        aff::curated r = run({dec("s", -1, verdict::needs_fix)}, none_items);
        CHECK_EQ(r.reason, "needs_fix");
    }
    {  // an undecided item leaves the sample out as partial
        aff::curated c = run({dec("s", 0, verdict::accept)}, items);
        CHECK(!c.keep);
        CHECK_EQ(c.reason, "partial");
        CHECK(c.status == review_status::partial);
    }
    {  // every item rejected
        aff::curated c =
            run({dec("s", -1, verdict::accept), dec("s", 0, verdict::reject), dec("s", 1, verdict::reject)},
                items);
        CHECK(!c.keep);
        CHECK_EQ(c.reason, "rejected");
        CHECK(c.status == review_status::rejected);
    }
    {  // no item masks: accepted keeps the prediction's union as it is
        aff::curated c = run({dec("s", -1, verdict::accept)}, none_items);
        CHECK(c.keep);
        REQUIRE(c.masks.size() == 1u);
        CHECK(c.masks[0] == uni);
        CHECK(c.items == std::vector<int>{-1});
        CHECK(!c.fixed);
        // item decisions are ignored then (the GT under review has no items)
        aff::curated d = run({dec("s", -1, verdict::accept), dec("s", 0, verdict::reject)}, none_items);
        CHECK(d.keep);
        CHECK(d.masks.size() == 1u && d.masks[0] == uni);
    }
    {  // an empty result is no_mask: empty union, all-zero item masks, an all-zero fixed mask
        aff::review_state st = replay({dec("s", -1, verdict::accept)});
        aff::curated a = aff::curate(st.find("s"), none_items, none_items);
        CHECK(!a.keep);
        CHECK_EQ(a.reason, "no_mask");
        const std::vector<aff::rle> zeros = {aff::rle_empty(2, 2), aff::rle_empty(2, 2)};
        aff::curated b = aff::curate(st.find("s"), zeros, unions);
        CHECK(!b.keep);
        CHECK_EQ(b.reason, "no_mask");
        aff::curated z = run({fix("s", -1, verdict::accept, aff::rle_empty(2, 2))}, items);
        CHECK(!z.keep);
        CHECK_EQ(z.reason, "no_mask");
    }
    {  // decisions on items beyond the prediction's are ignored
        aff::curated c = run({dec("s", -1, verdict::accept), fix("s", 7, verdict::accept, fx)}, items);
        CHECK(c.keep);
        CHECK(c.items == (std::vector<int>{0, 1}));
        CHECK(!c.fixed);
    }
}

namespace {

std::vector<aff::sample_row> list_rows() {
    //            id        object   part      aff     instruction                    judge      iou    reward
    //            items
    std::vector<aff::sample_row> rows(6);
    auto set = [&](int i, const char* id, const char* obj, const char* aff, const char* ins,
                   const char* judge, double iou, double reward) {
        rows[size_t(i)].id = id;
        rows[size_t(i)].object = obj;
        rows[size_t(i)].part = "handle";
        rows[size_t(i)].affordance = aff;
        rows[size_t(i)].instruction = ins;
        rows[size_t(i)].judge = judge;
        rows[size_t(i)].iou = iou;
        rows[size_t(i)].reward = reward;
        rows[size_t(i)].items = 1;
    };
    set(0, "mug_1", "mug", "grasp", "Hold the HOT mug", "accept", 0.8, 2.5);
    set(1, "knife_1", "knife", "cut", "Cut the bread", "reject", -1, 1.0);
    set(2, "mug_2", "mug", "grasp", "Where to grip?", "", 0.3, -1);
    set(3, "cup_1", "cup", "contain", "Pour water in", "accept", 0.8, 3.0);
    set(4, "knife_2", "knife", "grasp", "hold the knife safely", "reject", 1.0, 1.0);
    set(5, "pan_1", "pan", "grasp", "Fry an egg: où tenir ?", "", 0.0, 0.5);
    rows[5].part = "long HANDLE";
    return rows;
}

std::vector<int> sel(const aff::review_state& st, aff::list_filter f) {
    return aff::list_select(list_rows(), st, f);
}

}  // namespace

TEST(list_select_filters) {
    aff::review_state st = replay({dec("mug_1", -1, verdict::accept), dec("knife_1", -1, verdict::reject),
                                   dec("cup_1", 0, verdict::needs_fix),
                                   fix("pan_1", -1, verdict::accept, make_rle(1, 1, {0, 1}))});
    aff::list_filter f;
    CHECK(sel(st, f) == (std::vector<int>{0, 1, 2, 3, 4, 5}));
    f.statuses = 1u << int(review_status::undecided);
    CHECK(sel(st, f) == (std::vector<int>{2, 4}));
    f.statuses |= 1u << int(review_status::fixed);
    CHECK(sel(st, f) == (std::vector<int>{2, 4, 5}));
    f.statuses = 1u << int(review_status::needs_fix);
    CHECK(sel(st, f) == std::vector<int>{3});
    f = {};
    f.iou_set = true;
    f.iou_min = 0.3;
    f.iou_max = 0.8;  // inclusive bounds; the unknown IoU of knife_1 never passes
    CHECK(sel(st, f) == (std::vector<int>{0, 2, 3}));
    f.iou_min = 0;
    f.iou_max = 1;
    CHECK(sel(st, f) == (std::vector<int>{0, 2, 3, 4, 5}));
    f = {};
    f.object = "knife";
    CHECK(sel(st, f) == (std::vector<int>{1, 4}));
    f.affordance = "grasp";
    CHECK(sel(st, f) == std::vector<int>{4});
    f = {};
    f.judge = "accept";
    CHECK(sel(st, f) == (std::vector<int>{0, 3}));
    f.object = "Mug";  // exact: case matters for the label filters
    CHECK(sel(st, f).empty());
    f = {};
    f.text = "hot";  // instruction, case-folded
    CHECK(sel(st, f) == std::vector<int>{0});
    f.text = "HOLD";
    CHECK(sel(st, f) == (std::vector<int>{0, 4}));
    f.text = "KNIFE_";  // id
    CHECK(sel(st, f) == (std::vector<int>{1, 4}));
    f.text = "long h";  // part
    CHECK(sel(st, f) == std::vector<int>{5});
    f.text = "contain";  // affordance
    CHECK(sel(st, f) == std::vector<int>{3});
    f.text = "O\xc3\xb9";  // non-ASCII bytes match exactly, the ASCII letter folds
    CHECK(sel(st, f) == std::vector<int>{5});
    f.text = "\xc3\x99";  // U+00D9 (capital U grave) does not fold to U+00F9
    CHECK(sel(st, f).empty());
    f.text = "SAFELY";  // at the very end of a field
    CHECK(sel(st, f) == std::vector<int>{4});
    f.text = "cup_1";  // the whole field
    CHECK(sel(st, f) == std::vector<int>{3});
    f.text = "hold the hot mug!";  // longer than the field
    CHECK(sel(st, f).empty());
    f.text = "nothing like this";
    CHECK(sel(st, f).empty());
    f.text = "a";
    f.object = "mug";
    f.statuses = 1u << int(review_status::accepted);
    CHECK(sel(st, f) == std::vector<int>{0});
}

TEST(list_select_sorts_ties_and_unknowns) {
    aff::review_state st = replay({dec("mug_1", -1, verdict::accept), dec("knife_1", -1, verdict::reject),
                                   dec("cup_1", 0, verdict::needs_fix),
                                   fix("pan_1", -1, verdict::accept, make_rle(1, 1, {0, 1}))});
    aff::list_filter f;
    f.descending = true;
    CHECK(sel(st, f) == (std::vector<int>{5, 4, 3, 2, 1, 0}));
    f = {};
    f.key = aff::sort_key::id;
    CHECK(sel(st, f) == (std::vector<int>{3, 1, 4, 0, 2, 5}));
    f.descending = true;
    CHECK(sel(st, f) == (std::vector<int>{5, 2, 0, 4, 1, 3}));
    f = {};
    f.key = aff::sort_key::iou;  // 0.8 tie (rows 0, 3) keeps dataset order; unknown (1) last
    CHECK(sel(st, f) == (std::vector<int>{5, 2, 0, 3, 4, 1}));
    f.descending = true;  // ties still in dataset order, unknown still last
    CHECK(sel(st, f) == (std::vector<int>{4, 0, 3, 2, 5, 1}));
    f = {};
    f.key = aff::sort_key::reward;  // 1.0 tie (1, 4); unknown (2) last
    CHECK(sel(st, f) == (std::vector<int>{5, 1, 4, 0, 3, 2}));
    f.descending = true;
    CHECK(sel(st, f) == (std::vector<int>{3, 0, 1, 4, 5, 2}));
    f = {};
    f.key = aff::sort_key::status;  // undecided 0 (2, 4), accepted 1 (0), rejected 2 (1), needs_fix 3 (3),
                                    // fixed 4 (5)
    CHECK(sel(st, f) == (std::vector<int>{2, 4, 0, 1, 3, 5}));
    f.descending = true;
    CHECK(sel(st, f) == (std::vector<int>{5, 3, 1, 0, 2, 4}));
    f = {};
    f.key = aff::sort_key::object;
    CHECK(sel(st, f) == (std::vector<int>{3, 1, 4, 0, 2, 5}));
    f.key = aff::sort_key::affordance;  // contain, cut, grasp x4 in dataset order
    CHECK(sel(st, f) == (std::vector<int>{3, 1, 0, 2, 4, 5}));
    f.descending = true;
    CHECK(sel(st, f) == (std::vector<int>{0, 2, 4, 5, 1, 3}));
    // filter and sort together
    f = {};
    f.key = aff::sort_key::iou;
    f.descending = true;
    f.affordance = "grasp";
    CHECK(sel(st, f) == (std::vector<int>{4, 0, 2, 5}));
    // NaN reads as unknown
    std::vector<aff::sample_row> rows = list_rows();
    rows[0].iou = std::nan("");
    f = {};
    f.key = aff::sort_key::iou;
    CHECK(aff::list_select(rows, st, f) == (std::vector<int>{5, 2, 3, 4, 0, 1}));
    CHECK(aff::list_select(std::vector<aff::sample_row>{}, st, f).empty());
    // The overload with statuses kept by the caller gives the same answers.
    const std::vector<aff::sample_row> base = list_rows();
    const std::vector<review_status> sts = aff::list_statuses(base, st);
    CHECK(sts == (std::vector<review_status>{review_status::accepted, review_status::rejected,
                                             review_status::undecided, review_status::needs_fix,
                                             review_status::undecided, review_status::fixed}));
    f = {};
    f.key = aff::sort_key::status;
    f.statuses = (1u << int(review_status::fixed)) | (1u << int(review_status::undecided));
    CHECK(aff::list_select(base, sts, f) == (std::vector<int>{2, 4, 5}));
    CHECK(aff::list_select(base, st, f) == (std::vector<int>{2, 4, 5}));
}

TEST(list_select_ten_thousand_rows) {
    // The studio lists 10,000 samples: filter + sort must not depend on more than the rows themselves.
    std::vector<aff::sample_row> rows(10000);
    aff::review_state st;
    for (int i = 0; i < 10000; ++i) {
        aff::sample_row& r = rows[size_t(i)];
        r.id = "sample_with_a_long_identifier_" + std::to_string(i);
        r.object = i % 3 ? "mug" : "knife";
        r.affordance = "grasp";
        r.instruction =
            "I want to drink my hot coffee without burning my fingers, number " + std::to_string(i);
        r.iou = (i % 7) / 7.0;
        r.reward = i % 11 ? double(i % 5) : -1;
        r.items = 1;
        if (i % 4 == 0) st.apply(dec(r.id, -1, verdict::accept));
    }
    aff::list_filter f;
    f.text = "NUMBER 99";
    f.key = aff::sort_key::iou;
    f.descending = true;
    std::vector<int> got = aff::list_select(rows, st, f);
    // "number 99" matches 99, 990-999, 9900-9999: 1 + 10 + 100
    CHECK_EQ(got.size(), 111u);
    for (size_t k = 1; k < got.size(); ++k) {
        const double a = rows[size_t(got[k - 1])].iou, b = rows[size_t(got[k])].iou;
        CHECK(a > b || (a == b && got[k - 1] < got[k]));
    }
    f = {};
    f.statuses = 1u << int(review_status::accepted);
    CHECK_EQ(aff::list_select(rows, st, f).size(), 2500u);
}

AFF_TEST_MAIN()
