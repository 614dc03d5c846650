// app.cpp - the studio's Dear ImGui drawing and input (app.h); all state and logic live in session.
//
// Keys are read as GLFW key codes from io.KeysDown (ImGui 1.86 keeps the backend's own indices there;
// both platforms use the GLFW backend: Emscripten's GLFW in the browser, GLFW 3 natively). '+', '-',
// '?' and '=' are read as typed characters so that they work on any keyboard layout.
#include "studio/app.h"

#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "studio/session.h"

namespace aff::studio {

namespace {

// GLFW key codes (ref: GLFW 3 glfw3.h; letters and digits are their upper-case ASCII codes).
constexpr int key_space = 32, key_slash = 47, key_0 = 48, key_1 = 49, key_escape = 256, key_enter = 257,
              key_right = 262, key_left = 263, key_kp_0 = 320, key_kp_enter = 335;
constexpr int key(char c) { return int(c); }

ImU32 col(rgba8 c, float alpha = 1.f) { return IM_COL32(c.r, c.g, c.b, int(c.a * alpha)); }
ImVec2 iv(point p) { return ImVec2(float(p.x), float(p.y)); }
ImTextureID tex_id(uint64_t id) { return reinterpret_cast<ImTextureID>(static_cast<intptr_t>(id)); }

const ImVec4 red(0.95f, 0.35f, 0.3f, 1), amber(0.95f, 0.7f, 0.2f, 1), green(0.4f, 0.85f, 0.5f, 1),
    grey(0.6f, 0.6f, 0.6f, 1);

const char* status_short(review_status s) {
    switch (s) {
        case review_status::undecided: return "-";
        case review_status::accepted: return "ok";
        case review_status::rejected: return "no";
        case review_status::needs_fix: return "fix?";
        case review_status::fixed: return "fixed";
        case review_status::partial: return "part";
    }
    return "-";
}
ImVec4 verdict_colour(verdict v) {
    switch (v) {
        case verdict::accept: return green;
        case verdict::reject: return red;
        case verdict::needs_fix: return amber;
        case verdict::none: break;
    }
    return grey;
}

const char* help_text =
    "Navigation\n"
    "  D / Right     next sample            A / Left   previous sample\n"
    "  N             next undecided sample  /          search box\n"
    "  I             cycle the selection: whole sample -> item 0 -> item 1 ... -> whole sample\n"
    "Decisions (for the selection; saved at once)\n"
    "  Y accept   X reject   F needs-fix   Ctrl+Z undo   Ctrl+Shift+Z (or Ctrl+Y) redo\n"
    "Fixing a mask\n"
    "  S  SAM tool: left click positive, right or Shift+click negative, left drag a box\n"
    "     1-3 choose a candidate, Ctrl+Z undo the last click, Esc clear the clicks (again: leave)\n"
    "     (without a SAM model on the server: GrabCut on the box and the clicks, one candidate)\n"
    "  B  brush   E  eraser (drag; Ctrl+Z undoes the last stroke)\n"
    "  Enter  save the fixed mask (an accept with that mask)   Esc  leave the tool\n"
    "View\n"
    "  wheel or + / -  zoom     0  fit     middle drag, Space+drag or (view tool) drag  pan\n"
    "  G  GT overlay   P  prediction overlay   V  difference view (TP / FP / FN)\n"
    "  H or ?  this help";

}  // namespace

struct app::impl {
    host& h;
    session s;
    char search[256] = {};
    bool focus_search = false;
    bool scroll_to_current = false;
    int last_current = -2;
    int export_format = 0;
    bool show_export = false;
    float iou_range[2] = {0, 1};
    float reward_range[2] = {0, 2};
    // canvas mouse state
    bool press_left = false, press_right = false, dragging_box = false, panning = false;
    ImVec2 press_pos;
    char note[1024] = {};
    int note_for_current = -2, note_for_selection = -3;

    impl(host& hh, const app_options& o) : h(hh), s(hh, session_options{o.user, o.client, o.max_texture_side}) {}

    void frame();
    void keys();
    void toolbar();
    void list_panel();
    void canvas();
    void trace_panel();
    void decision_buttons();
    void sam_panel();
    void help_window();
    void export_window();
};

app::app(host& h, app_options opt) : p_(std::make_unique<impl>(h, opt)) {}
app::~app() = default;

std::string app::state_json() const { return p_->s.state_json(); }

void app::frame() {
    p_->frame();
    p_->h.publish("state", p_->s.state_json());
}

void app::impl::frame() {
    s.frame_tick();
    s.update();
    if (s.current() != last_current) {
        scroll_to_current = true;
        last_current = s.current();
    }
    // Keep the note field in step with the selection (and with other tabs while it is not being edited).
    if (note_for_current != s.current() || note_for_selection != s.selection() ||
        (!ImGui::GetIO().WantTextInput && std::strncmp(note, s.note_buffer().c_str(), sizeof note) != 0)) {
        std::snprintf(note, sizeof note, "%s", s.note_buffer().c_str());
        note_for_current = s.current();
        note_for_selection = s.selection();
    }

    ImGuiIO& io = ImGui::GetIO();
    ImGui::SetNextWindowPos(ImVec2(0, 0));
    ImGui::SetNextWindowSize(io.DisplaySize);
    ImGui::Begin("Affordance Studio", nullptr,
                 ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoBringToFrontOnFocus |
                     ImGuiWindowFlags_NoSavedSettings);
    toolbar();
    if (!s.error().empty()) ImGui::TextColored(red, "%s", s.error().c_str());
    const float left_w = std::clamp(io.DisplaySize.x * 0.28f, 280.f, 460.f);
    const float right_w = std::clamp(io.DisplaySize.x * 0.28f, 280.f, 460.f);
    ImGui::BeginChild("list", ImVec2(left_w, 0), true);
    list_panel();
    ImGui::EndChild();
    ImGui::SameLine();
    const float centre_w = std::max(100.f, ImGui::GetContentRegionAvail().x - right_w - ImGui::GetStyle().ItemSpacing.x);
    ImGui::BeginChild("canvas", ImVec2(centre_w, 0), true, ImGuiWindowFlags_NoScrollbar | ImGuiWindowFlags_NoScrollWithMouse);
    canvas();
    ImGui::EndChild();
    ImGui::SameLine();
    ImGui::BeginChild("trace", ImVec2(0, 0), true);
    trace_panel();
    ImGui::EndChild();
    ImGui::End();
    keys();
    if (s.help()) help_window();
    if (show_export) export_window();
}

void app::impl::keys() {
    ImGuiIO& io = ImGui::GetIO();
    const bool ctrl = io.KeyCtrl || io.KeySuper;
    auto pressed = [](int k) { return k >= 0 && k < 512 && ImGui::IsKeyPressed(k, false); };
    auto pressed_rep = [](int k) { return k >= 0 && k < 512 && ImGui::IsKeyPressed(k, true); };
    if (io.WantTextInput) return;  // typing in a text field (Esc there only leaves the field)
    if (pressed(key_escape)) {
        if (s.help()) s.help() = false;
        else if (show_export) show_export = false;
        else if (s.current_tool() == tool::sam && s.sam_clicks() > 0) s.sam_clear();
        else if (s.current_tool() != tool::view || s.editing()) s.leave_tool();
    }
    if (pressed(key_enter) || pressed(key_kp_enter)) s.save_fix();
    // Characters: layout independent.
    for (int i = 0; i < io.InputQueueCharacters.Size; ++i) {
        const ImWchar c = io.InputQueueCharacters[i];
        const point centre{s.view().canvas_x + s.view().canvas_w / 2.0, s.view().canvas_y + s.view().canvas_h / 2.0};
        if (c == '+' || c == '=') s.zoom_at(1.25, centre);
        else if (c == '-') s.zoom_at(0.8, centre);
        else if (c == '?') s.help() = !s.help();
    }
    if (ctrl) {
        if (pressed_rep(key('Z')) || pressed_rep(key('Y'))) {
            const bool redo = pressed_rep(key('Y')) || io.KeyShift;
            if (redo) s.redo();
            else if (s.current_tool() == tool::sam && s.sam_undo()) {
            } else if ((s.current_tool() == tool::brush || s.current_tool() == tool::eraser) && s.brush_undo()) {
            } else s.undo();
        }
        return;
    }
    if (pressed_rep(key('D')) || pressed_rep(key_right)) s.next();
    if (pressed_rep(key('A')) || pressed_rep(key_left)) s.prev();
    if (pressed_rep(key('N'))) s.next_undecided();
    if (pressed(key('I'))) s.cycle_selection();
    if (pressed(key('Y'))) s.decide(verdict::accept);
    if (pressed(key('X'))) s.decide(verdict::reject);
    if (pressed(key('F'))) s.decide(verdict::needs_fix);
    if (pressed(key('S'))) s.set_tool(tool::sam);
    if (pressed(key('B'))) s.set_tool(tool::brush);
    if (pressed(key('E'))) s.set_tool(tool::eraser);
    if (pressed(key('G'))) { s.overlays().gt = !s.overlays().gt; s.overlays_changed(); }
    if (pressed(key('P'))) { s.overlays().pred = !s.overlays().pred; s.overlays_changed(); }
    if (pressed(key('V'))) { s.overlays().diff = !s.overlays().diff; s.overlays_changed(); }
    if (pressed(key('H'))) s.help() = !s.help();
    if (pressed(key_0) || pressed(key_kp_0)) s.fit();
    if (pressed(key_slash) && !io.KeyShift) focus_search = true;
    for (int k = 0; k < 9; ++k)
        if (pressed(key_1 + k) && s.current_tool() == tool::sam) s.sam_pick(k);
}

void app::impl::toolbar() {
    const size_t n = s.rows().size(), decided = s.decided();
    char buf[128];
    std::snprintf(buf, sizeof buf, "%zu decided of %zu", decided, n);
    ImGui::ProgressBar(n ? float(decided) / float(n) : 0.f, ImVec2(170, 0), buf);
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", s.dataset_name().c_str());  // the dataset folder
    ImGui::SameLine();
    auto tool_button = [&](const char* label, tool t) {
        const bool on = s.current_tool() == t;
        if (on) ImGui::PushStyleColor(ImGuiCol_Button, ImGui::GetStyleColorVec4(ImGuiCol_ButtonActive));
        if (ImGui::SmallButton(label)) s.set_tool(t);
        if (on) ImGui::PopStyleColor();
        ImGui::SameLine();
    };
    tool_button("view", tool::view);
    tool_button("SAM (S)", tool::sam);
    tool_button("brush (B)", tool::brush);
    tool_button("eraser (E)", tool::eraser);
    ImGui::TextUnformatted("|");
    ImGui::SameLine();
    overlay_modes& o = s.overlays();
    if (ImGui::Checkbox("pred (P)", &o.pred)) s.overlays_changed();
    ImGui::SameLine();
    if (ImGui::Checkbox("GT (G)", &o.gt)) s.overlays_changed();
    ImGui::SameLine();
    if (ImGui::Checkbox("diff (V)", &o.diff)) s.overlays_changed();
    ImGui::SameLine();
    if (o.diff) {  // the legend of the difference view
        auto swatch = [](const char* label, rgba8 c) {
            ImGui::TextColored(ImVec4(c.r / 255.f, c.g / 255.f, c.b / 255.f, 1), "%s", label);
            ImGui::SameLine();
        };
        swatch("TP", colour_tp);
        swatch("FP", colour_fp);
        swatch("FN", colour_fn);
    }
    ImGui::SetNextItemWidth(90);
    ImGui::SliderFloat("##opacity", &s.opacity(), 0.f, 1.f, "opacity %.2f");
    ImGui::SameLine();
    if (ImGui::SmallButton("fit (0)")) s.fit();
    ImGui::SameLine();
    if (ImGui::SmallButton("export...")) show_export = true;
    ImGui::SameLine();
    if (ImGui::SmallButton("help (H)")) s.help() = !s.help();
    ImGui::SameLine();
    const size_t pend = s.pending(), fail = s.failed();
    if (fail) {
        ImGui::TextColored(red, "%zu decision(s) not saved", fail);
        ImGui::SameLine();
        if (ImGui::SmallButton("retry")) s.retry_failed();
    } else if (pend) {
        ImGui::TextColored(amber, "saving %zu...", pend);
    } else {
        ImGui::TextColored(grey, "saved (seq %lld)", static_cast<long long>(s.last_seq()));
    }
    if (!s.journal_error().empty()) {
        ImGui::SameLine();
        ImGui::TextColored(red, "%s", s.journal_error().c_str());
    }
}

void app::impl::list_panel() {
    bool changed = false;
    list_filter& f = s.filter();
    if (focus_search) {
        ImGui::SetKeyboardFocusHere();
        focus_search = false;
    }
    ImGui::SetNextItemWidth(-1);
    if (ImGui::InputTextWithHint("##search", "search id, instruction, object, part (/)", search, sizeof search)) {
        f.text = search;
        changed = true;
    }
    static const review_status statuses[] = {review_status::undecided, review_status::accepted, review_status::rejected,
                                             review_status::needs_fix, review_status::fixed, review_status::partial};
    for (int k = 0; k < 6; ++k) {
        bool on = (f.statuses >> int(statuses[k])) & 1u;
        if (ImGui::Checkbox(review_status_name(statuses[k]), &on)) {
            f.statuses ^= 1u << int(statuses[k]);
            changed = true;
        }
        if (k % 3 != 2) ImGui::SameLine();
    }
    if (ImGui::Checkbox("IoU", &f.iou_set)) changed = true;
    ImGui::SameLine();
    ImGui::SetNextItemWidth(-1);
    if (ImGui::DragFloatRange2("##iou", &iou_range[0], &iou_range[1], 0.01f, 0.f, 1.f, "%.2f", "%.2f")) {
        f.iou_min = iou_range[0];
        f.iou_max = iou_range[1];
        f.iou_set = true;
        changed = true;
    }
    extra_filter& x = s.filter_extra();
    if (ImGui::Checkbox("reward", &x.reward_set)) changed = true;
    ImGui::SameLine();
    ImGui::SetNextItemWidth(-1);
    if (ImGui::DragFloatRange2("##reward", &reward_range[0], &reward_range[1], 0.01f, 0.f, 10.f, "%.2f", "%.2f")) {
        x.reward_min = reward_range[0];
        x.reward_max = reward_range[1];
        x.reward_set = true;
        changed = true;
    }
    auto combo = [&](const char* label, std::string& value, const std::vector<std::string>& options) {
        ImGui::SetNextItemWidth(-1);
        const std::string preview = value.empty() ? std::string(label) + ": any" : std::string(label) + ": " + value;
        if (ImGui::BeginCombo((std::string("##") + label).c_str(), preview.c_str())) {
            if (ImGui::Selectable("any", value.empty())) {
                value.clear();
                changed = true;
            }
            for (const std::string& o : options)
                if (ImGui::Selectable(o.c_str(), o == value)) {
                    value = o;
                    changed = true;
                }
            ImGui::EndCombo();
        }
    };
    // The option lists are computed only while a combo is open would be nicer; rows rarely change.
    static std::vector<std::string> objects, affordances, judges;
    static size_t for_rows = size_t(-1);
    if (for_rows != s.rows().size()) {
        objects = s.distinct_objects();
        affordances = s.distinct_affordances();
        judges = s.distinct_judges();
        for_rows = s.rows().size();
    }
    combo("object", f.object, objects);
    combo("affordance", f.affordance, affordances);
    combo("judge", f.judge, judges);
    static const char* keys[] = {"dataset order", "id", "IoU", "reward", "status", "object", "affordance"};
    int k = int(f.key);
    ImGui::SetNextItemWidth(150);
    if (ImGui::Combo("##sort", &k, keys, 7)) {
        f.key = sort_key(k);
        changed = true;
    }
    ImGui::SameLine();
    if (ImGui::Checkbox("descending", &f.descending)) changed = true;
    if (changed) s.filter_changed();

    const std::vector<int>& rows = s.filtered();
    ImGui::Text("%zu shown of %zu", rows.size(), s.rows().size());
    const int pos = s.position();
    if (ImGui::BeginTable("samples", 6,
                          ImGuiTableFlags_ScrollY | ImGuiTableFlags_RowBg | ImGuiTableFlags_BordersInnerV |
                              ImGuiTableFlags_Resizable | ImGuiTableFlags_SizingFixedFit)) {
        ImGui::TableSetupScrollFreeze(0, 1);
        // Fixed widths from the font (a digit's advance), so short columns never clip their values.
        const float cw = ImGui::CalcTextSize("0").x;
        ImGui::TableSetupColumn("st", ImGuiTableColumnFlags_WidthFixed, cw * 3.5f);
        ImGui::TableSetupColumn("id", ImGuiTableColumnFlags_WidthStretch);
        ImGui::TableSetupColumn("aff", ImGuiTableColumnFlags_WidthFixed, cw * 6.5f);
        ImGui::TableSetupColumn("IoU", ImGuiTableColumnFlags_WidthFixed, cw * 4.5f);
        ImGui::TableSetupColumn("rwd", ImGuiTableColumnFlags_WidthFixed, cw * 4.f);
        ImGui::TableSetupColumn("judge", ImGuiTableColumnFlags_WidthFixed, cw * 6.f);
        ImGui::TableHeadersRow();
        ImGuiListClipper clipper;
        clipper.Begin(int(rows.size()));
        if (scroll_to_current && pos >= 0) clipper.ForceDisplayRangeByIndices(pos, pos + 1);
        while (clipper.Step()) {
            for (int i = clipper.DisplayStart; i < clipper.DisplayEnd; ++i) {
                const int r = rows[size_t(i)];
                const sample_row& row = s.rows()[size_t(r)];
                ImGui::TableNextRow();
                ImGui::TableNextColumn();
                const review_status st = s.status_of(r);
                ImGui::PushID(r);
                const bool sel = r == s.current();
                if (ImGui::Selectable(status_short(st), sel, ImGuiSelectableFlags_SpanAllColumns)) s.open(r);
                if (sel && scroll_to_current) {
                    ImGui::SetScrollHereY();
                    scroll_to_current = false;
                }
                ImGui::PopID();
                ImGui::TableNextColumn();
                ImGui::TextUnformatted(row.id.c_str());
                if (ImGui::IsItemHovered() && !row.instruction.empty()) ImGui::SetTooltip("%s", row.instruction.c_str());
                ImGui::TableNextColumn();
                ImGui::TextUnformatted(row.affordance.c_str());
                ImGui::TableNextColumn();
                if (row.iou >= 0) ImGui::Text("%.2f", row.iou);
                else ImGui::TextDisabled("-");
                ImGui::TableNextColumn();
                if (row.reward >= 0) ImGui::Text("%.2f", row.reward);
                else ImGui::TextDisabled("-");
                ImGui::TableNextColumn();
                ImGui::TextUnformatted(row.judge.c_str());
            }
        }
        if (pos < 0) scroll_to_current = false;
        ImGui::EndTable();
    }
}

void app::impl::canvas() {
    ImGuiIO& io = ImGui::GetIO();
    const ImVec2 origin = ImGui::GetCursorScreenPos();
    ImVec2 size = ImGui::GetContentRegionAvail();
    size.x = std::max(size.x, 50.f);
    size.y = std::max(size.y, 50.f);
    s.set_canvas(origin.x, origin.y, size.x, size.y);
    ImGui::InvisibleButton("##image", size,
                           ImGuiButtonFlags_MouseButtonLeft | ImGuiButtonFlags_MouseButtonRight |
                               ImGuiButtonFlags_MouseButtonMiddle);
    const bool hovered = ImGui::IsItemHovered();
    ImDrawList* dl = ImGui::GetWindowDrawList();
    dl->PushClipRect(origin, ImVec2(origin.x + size.x, origin.y + size.y), true);
    dl->AddRectFilled(origin, ImVec2(origin.x + size.x, origin.y + size.y), IM_COL32(30, 30, 34, 255));
    const view_transform& v = s.view();
    if (s.current() >= 0) {
        const extent sz = s.row_sizes()[size_t(s.current())];
        const ImVec2 a = iv(v.to_screen({0, 0})), b = iv(v.to_screen({double(sz.width), double(sz.height)}));
        const texture& t = s.image_texture();
        if (t.id) dl->AddImage(tex_id(t.id), a, b);
        else dl->AddRectFilled(a, b, IM_COL32(60, 60, 66, 255));
        const overlay_modes& o = s.overlays();
        if (s.overlay_texture() && (o.pred || o.gt || o.diff))
            dl->AddImage(tex_id(s.overlay_texture()), a, b, ImVec2(0, 0), ImVec2(1, 1),
                         IM_COL32(255, 255, 255, int(255 * s.opacity())));
        if (s.editing() && s.edit_texture())
            dl->AddImage(tex_id(s.edit_texture()), a, b, ImVec2(0, 0), ImVec2(1, 1),
                         IM_COL32(255, 255, 255, int(255 * std::max(0.35f, s.opacity()))));
        if (!t.id) {
            const char* msg = t.error.empty() ? "loading image..." : t.error.c_str();
            dl->AddText(ImVec2(a.x + 8, a.y + 8), IM_COL32(255, 200, 120, 255), msg);
        }
        // Answer items: box and point, with their index (inclusive boxes cover [x1, x2 + 1)).
        if (const sample_detail* d = s.detail()) {
            for (size_t k = 0; k < d->items.size(); ++k) {
                const item_view& it = d->items[k];
                const bool sel = int(k) == s.selection();
                const ImU32 c = sel ? IM_COL32(255, 255, 255, 255) : col(colour_pred);
                char label[24];
                std::snprintf(label, sizeof label, "%zu", k);
                if (it.has_box) {
                    const ImVec2 p0 = iv(v.to_screen({it.box.x1, it.box.y1}));
                    const ImVec2 p1 = iv(v.to_screen({it.box.x2 + 1, it.box.y2 + 1}));
                    dl->AddRect(p0, p1, c, 0, 0, sel ? 2.5f : 1.5f);
                    dl->AddRectFilled(ImVec2(p0.x, p0.y - 16), ImVec2(p0.x + 14, p0.y), c);
                    dl->AddText(ImVec2(p0.x + 3, p0.y - 15), IM_COL32(0, 0, 0, 255), label);
                }
                if (it.has_point) {
                    const ImVec2 p = iv(v.to_screen({it.pt.x + 0.5, it.pt.y + 0.5}));
                    dl->AddCircleFilled(p, sel ? 6.f : 4.5f, c);
                    dl->AddCircle(p, sel ? 6.f : 4.5f, IM_COL32(0, 0, 0, 255));
                    if (!it.has_box) dl->AddText(ImVec2(p.x + 7, p.y - 7), c, label);
                }
            }
            if (s.overlays().gt)
                for (const point& p : d->gt_points) {
                    const ImVec2 q = iv(v.to_screen({p.x + 0.5, p.y + 0.5}));
                    dl->AddCircle(q, 5.f, col(colour_gt), 0, 2.f);
                }
        }
        // SAM prompts.
        if (const sam_step* st = s.sam_top()) {
            if (st->input.box) {
                const auto& bx = *st->input.box;
                dl->AddRect(iv(v.to_screen({bx.x1, bx.y1})), iv(v.to_screen({bx.x2 + 1, bx.y2 + 1})),
                            col(colour_edit), 0, 0, 2.f);
            }
            for (size_t k = 0; k < st->input.points.size(); ++k) {
                const ImVec2 q = iv(v.to_screen({st->input.points[k].x + 0.5, st->input.points[k].y + 0.5}));
                const bool pos = st->input.labels[k] == 1;
                dl->AddCircleFilled(q, 5.f, pos ? IM_COL32(40, 220, 90, 255) : IM_COL32(230, 50, 50, 255));
                dl->AddCircle(q, 5.f, IM_COL32(255, 255, 255, 255));
            }
        }
    }

    // Input.
    const point mouse{io.MousePos.x, io.MousePos.y};
    const tool t = s.current_tool();
    const bool space = ImGui::IsKeyDown(key_space) && !io.WantTextInput;
    // The brush takes pixel-centre coordinates (aff/overlay.h: pixel (x, y) is centred at (x, y)).
    auto brush_at = [&](point screen) {
        const point c = v.to_image(screen);
        return point{c.x - 0.5, c.y - 0.5};
    };
    if (hovered && io.MouseWheel != 0) s.zoom_at(std::pow(1.15, double(io.MouseWheel)), mouse);
    if (ImGui::IsItemActive() && (ImGui::IsMouseDragging(ImGuiMouseButton_Middle, 0.f) ||
                                  (space && ImGui::IsMouseDragging(ImGuiMouseButton_Left, 0.f)) ||
                                  (t == tool::view && ImGui::IsMouseDragging(ImGuiMouseButton_Left, 0.f))))
        s.pan(io.MouseDelta.x, io.MouseDelta.y);
    if (!space && (t == tool::sam || t == tool::brush || t == tool::eraser)) {
        if (hovered && ImGui::IsMouseClicked(ImGuiMouseButton_Left)) {
            press_left = true;
            press_pos = io.MousePos;
            if (t != tool::sam) s.brush_begin(brush_at(mouse));
        }
        if (hovered && ImGui::IsMouseClicked(ImGuiMouseButton_Right)) press_right = true;
        if (press_left && t != tool::sam && ImGui::IsMouseDown(ImGuiMouseButton_Left)) s.brush_move(brush_at(mouse));
        const float dx = io.MousePos.x - press_pos.x, dy = io.MousePos.y - press_pos.y;
        const bool moved = dx * dx + dy * dy > 16.f;
        if (press_left && t == tool::sam && moved && ImGui::IsMouseDown(ImGuiMouseButton_Left))
            dl->AddRect(ImVec2(std::min(press_pos.x, io.MousePos.x), std::min(press_pos.y, io.MousePos.y)),
                        ImVec2(std::max(press_pos.x, io.MousePos.x), std::max(press_pos.y, io.MousePos.y)),
                        col(colour_edit), 0, 0, 1.5f);
        if (press_left && ImGui::IsMouseReleased(ImGuiMouseButton_Left)) {
            press_left = false;
            if (t == tool::sam) {
                if (moved) {
                    const point a = v.to_image({press_pos.x, press_pos.y}), b = v.to_image(mouse);
                    s.sam_box({a.x, a.y, b.x, b.y});
                } else {
                    s.sam_click(v.to_image(mouse), !io.KeyShift);
                }
            } else {
                s.brush_end();
            }
        }
        if (press_right && ImGui::IsMouseReleased(ImGuiMouseButton_Right)) {
            press_right = false;
            if (t == tool::sam && hovered) s.sam_click(v.to_image(mouse), false);
        }
        if (hovered && t != tool::sam)
            dl->AddCircle(io.MousePos, float(s.brush_radius() * v.zoom), IM_COL32(255, 255, 255, 200), 0, 1.5f);
    } else {
        press_left = press_right = false;
    }
    dl->PopClipRect();
}

void app::impl::decision_buttons() {
    auto button = [&](const char* label, verdict v, ImVec4 c) {
        const bool on = s.target(s.selection()).v == v;
        ImGui::PushStyleColor(ImGuiCol_Button, on ? c : ImVec4(c.x * 0.35f, c.y * 0.35f, c.z * 0.35f, 1));
        if (ImGui::Button(label)) s.decide(v);
        ImGui::PopStyleColor();
        ImGui::SameLine();
    };
    button("accept (Y)", verdict::accept, green);
    button("reject (X)", verdict::reject, red);
    button("needs fix (F)", verdict::needs_fix, amber);
    if (ImGui::Button("clear")) s.decide(verdict::none);
    ImGui::SetNextItemWidth(-70);
    if (ImGui::InputTextWithHint("##note", "note for the selection", note, sizeof note)) s.note_buffer() = note;
    const bool enter_note = ImGui::IsItemDeactivatedAfterEdit();
    ImGui::SameLine();
    if (ImGui::Button("save note") || enter_note) s.set_note(note);
    if (s.target(s.selection()).mask) {
        ImGui::TextColored(green, "fixed mask (%s)", s.target(s.selection()).mask_source.c_str());
        ImGui::SameLine();
        if (ImGui::SmallButton("discard fix")) s.discard_fix();
    }
}

void app::impl::sam_panel() {
    const tool t = s.current_tool();
    if (t == tool::view && !s.editing()) return;
    ImGui::Separator();
    if (t == tool::sam) {
        const std::string why = s.sam_unavailable();
        if (!why.empty()) {
            ImGui::PushStyleColor(ImGuiCol_Text, red);
            ImGui::PushTextWrapPos(0);
            ImGui::Text("SAM is not available: %s", why.c_str());
            ImGui::PopTextWrapPos();
            ImGui::PopStyleColor();
        } else {
            if (s.sam_uses_grabcut()) ImGui::TextColored(amber, "GrabCut (no SAM model)");
            if (s.sam_seeded())
                ImGui::TextColored(green, "started from item %d's box and point", s.sam_seed_item());
            else
                ImGui::TextDisabled(s.selection() >= 0 ? "the selected item has no box or point: click or drag a box"
                                                       : "whole sample selected: click or drag a box");
            ImGui::Text("clicks %d, steps %zu%s  %s %.0f ms", s.sam_clicks(), s.sam_steps().size(),
                        s.sam_busy() ? (s.sam_uses_grabcut() ? "  (GrabCut running...)" : "  (decoding...)") : "",
                        s.sam_uses_grabcut() ? "GrabCut" : "decode", s.sam_decode_ms());
            if (const sam_step* st = s.sam_top(); st && st->has_result && !st->note.empty())
                ImGui::TextDisabled("%s", st->note.c_str());
            if (const sam_step* st = s.sam_top();
                st && st->has_result && st->scores.size() == size_t(st->candidates) && !st->grabcut) {
                for (int k = 0; k < st->candidates; ++k) {
                    char label[64];
                    std::snprintf(label, sizeof label, "%d: %.3f", k + 1, st->scores[size_t(k)]);
                    if (ImGui::RadioButton(label, st->chosen == k)) s.sam_pick(k);
                    ImGui::SameLine();
                }
                ImGui::NewLine();
            }
        }
        if (!s.sam_error().empty() && s.sam_error() != why) {
            ImGui::PushTextWrapPos(0);
            ImGui::TextColored(red, "%s", s.sam_error().c_str());
            ImGui::PopTextWrapPos();
        }
    }
    if (t == tool::brush || t == tool::eraser) {
        float r = float(s.brush_radius());
        ImGui::SetNextItemWidth(160);
        if (ImGui::SliderFloat("radius (px)", &r, 1.f, 200.f, "%.0f")) s.brush_radius() = r;
    }
    if (s.editing()) {
        ImGui::Text("edit mask: %lld px (%s)", static_cast<long long>(s.edit_area()),
                    s.edit_source().empty() ? "unchanged" : s.edit_source().c_str());
        if (ImGui::Button("save fix (Enter)")) s.save_fix();
        ImGui::SameLine();
        if (ImGui::Button("discard (Esc)")) s.leave_tool();
    }
}

void app::impl::trace_panel() {
    const int cur = s.current();
    if (cur < 0) {
        ImGui::TextDisabled(s.ready() ? "no samples" : "loading...");
        return;
    }
    const sample_row& row = s.rows()[size_t(cur)];
    ImGui::Text("%s  (%d / %zu)", row.id.c_str(), cur + 1, s.rows().size());
    ImGui::SameLine();
    ImGui::TextColored(verdict_colour(s.target(-1).v), "[%s]", review_status_name(s.status_of(cur)));
    const sample_detail* d = s.detail();
    if (!s.detail_error().empty()) {
        ImGui::PushTextWrapPos(0);
        ImGui::TextColored(red, "%s", s.detail_error().c_str());
        ImGui::PopTextWrapPos();
    }
    if (!d) {
        ImGui::TextDisabled("loading sample...");
        return;
    }
    ImGui::PushTextWrapPos(0);
    ImGui::TextColored(ImVec4(0.8f, 0.85f, 1, 1), "%s / %s / %s", d->object.c_str(), d->part.c_str(), d->affordance.c_str());
    ImGui::TextUnformatted(d->instruction.c_str());
    ImGui::PopTextWrapPos();
    if (d->has_eval) ImGui::Text("IoU vs GT %.4f  (I %llu, U %llu)", d->iou, static_cast<unsigned long long>(d->intersection),
                                 static_cast<unsigned long long>(d->union_));
    else ImGui::TextDisabled(d->gt ? "IoU: no prediction" : "no GT");
    if (!d->judge.empty()) ImGui::TextWrapped("judge: %s", d->judge.c_str());
    if (d->has_reward && ImGui::TreeNodeEx("reward", ImGuiTreeNodeFlags_DefaultOpen, "reward %.4f", d->reward_total)) {
        for (const auto& [name, value] : d->reward_terms) ImGui::BulletText("%s %s", name.c_str(), value.c_str());
        ImGui::TreePop();
    }
    ImGui::Separator();
    ImGui::TextUnformatted("decision for:");
    ImGui::SameLine();
    if (ImGui::RadioButton("whole sample", s.selection() < 0)) s.select(-1);
    for (size_t k = 0; k < d->items.size(); ++k) {
        const target_state ts = s.target(int(k));
        char label[96];
        std::snprintf(label, sizeof label, "item %zu %s%s", k, d->items[k].affordance.c_str(), ts.mask ? " (fixed)" : "");
        ImGui::PushStyleColor(ImGuiCol_Text, ts.v == verdict::none ? ImGui::GetStyleColorVec4(ImGuiCol_Text)
                                                                   : verdict_colour(ts.v));
        if (ImGui::RadioButton(label, s.selection() == int(k))) s.select(int(k));
        ImGui::PopStyleColor();
        if (k + 1 < d->items.size()) ImGui::SameLine();
    }
    decision_buttons();
    sam_panel();
    ImGui::Separator();
    ImGui::BeginChild("reasoning", ImVec2(0, 0), false);
    if (!d->has_prediction) {
        ImGui::TextColored(amber, "no prediction for this sample");
    } else if (!d->has_response) {
        ImGui::TextDisabled("the prediction has no response text");
    } else {
        const std::string_view text = d->response_text;
        auto block = [&](const char* name, const text_block& b) {
            ImVec4 c = b.state == block_state::complete ? ImVec4(0.7f, 0.8f, 1, 1) : b.state == block_state::truncated ? amber : red;
            ImGui::TextColored(c, "<%s> %s", name, b.state == block_state::complete ? "" : block_state_name(b.state));
            if (b.state == block_state::none) return;
            const std::string_view content = b.content(text);
            ImGui::PushTextWrapPos(0);
            ImGui::TextUnformatted(content.data(), content.data() + content.size());
            ImGui::PopTextWrapPos();
        };
        if (!d->parsed.notes.empty()) {
            ImGui::PushStyleColor(ImGuiCol_Text, amber);
            ImGui::PushTextWrapPos(0);
            for (const std::string& n : d->parsed.notes) ImGui::BulletText("%s", n.c_str());
            ImGui::PopTextWrapPos();
            ImGui::PopStyleColor();
        }
        block("think", d->parsed.think);
        block("rethink", d->parsed.rethink);
        block("answer", d->parsed.answer);
        if (d->parsed.answer.state != block_state::none && !d->parsed.parsed.json_ok)
            ImGui::TextColored(red, "answer JSON: %s", d->parsed.parsed.diagnostic.message.c_str());
        if (!d->items_source.empty())
            ImGui::TextDisabled("%zu item(s) from %s, given in %s pixels", d->items.size(),
                                d->items_source == "items" ? "the prediction's items" : "the answer",
                                d->coords.c_str());
    }
    ImGui::EndChild();
}

void app::impl::help_window() {
    ImGuiIO& io = ImGui::GetIO();
    ImGui::SetNextWindowPos(ImVec2(io.DisplaySize.x / 2, io.DisplaySize.y / 2), ImGuiCond_Always, ImVec2(0.5f, 0.5f));
    ImGui::SetNextWindowBgAlpha(0.94f);
    bool open = true;
    if (ImGui::Begin("Keys (H or ? to close)", &open, ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoSavedSettings))
        ImGui::TextUnformatted(help_text);
    ImGui::End();
    if (!open) s.help() = false;
}

void app::impl::export_window() {
    bool open = true;
    ImGui::SetNextWindowSize(ImVec2(520, 360), ImGuiCond_FirstUseEver);
    if (ImGui::Begin("Export the curated dataset", &open, ImGuiWindowFlags_NoSavedSettings)) {
        static const char* formats[] = {"coco", "png", "easyr1", "reasonaff"};
        ImGui::SetNextItemWidth(160);
        ImGui::Combo("format", &export_format, formats, 4);
        ImGui::SameLine();
        if (s.export_busy()) ImGui::TextDisabled("exporting...");
        else if (ImGui::Button("export")) s.export_start(formats[export_format]);
        ImGui::TextDisabled("accepted and fixed samples; the server writes DIR/review/export-<format>");
        if (!s.export_error().empty()) {
            ImGui::PushTextWrapPos(0);
            ImGui::TextColored(red, "%s", s.export_error().c_str());
            ImGui::PopTextWrapPos();
        }
        if (!s.export_report().empty()) {
            ImGui::BeginChild("report", ImVec2(0, 0), true);
            ImGui::TextUnformatted(s.export_report().c_str());
            ImGui::EndChild();
        }
    }
    ImGui::End();
    if (!open) show_export = false;
}

}  // namespace aff::studio
