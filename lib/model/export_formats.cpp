#include "model/export_formats.hpp"
#include "model/interference.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <map>

#include "model/validate.hpp"

namespace magcal {
namespace {

constexpr double kMilligaussPerMicrotesla = 10.0;
constexpr double kGaussPerMicrotesla = 0.01;
constexpr std::size_t kArduPilotSlots = 3;  // COMPASS_OFS, COMPASS_OFS2, COMPASS_OFS3
constexpr std::size_t kPx4Slots = 4;        // CAL_MAG0 .. CAL_MAG3

Mat3 symmetric_from(const Vec3& diag, const Vec3& off) {
    Mat3 m;
    m << diag.x(), off.x(), off.y(),  //
        off.x(), diag.y(), off.z(),   //
        off.y(), off.z(), diag.z();
    return m;
}

std::string num(double v) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    return buf;
}

bool parse_double(std::string_view s, double& v) {
    if (!s.empty() && s.front() == '+') s.remove_prefix(1);
    auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    return ec == std::errc() && end == s.data() + s.size() && std::isfinite(v);
}

Error import_error(std::string_view source, int line, const std::string& what) {
    return Error{"bad_import", std::string(source) + ":" + std::to_string(line) + ": " + what};
}

Status check_exportable(const SensorCalibration& s, bool needs_symmetric) {
    const Calibration& c = s.calibration;
    if (!c.correction.allFinite() || !c.bias_uT.allFinite() || !std::isfinite(c.field_norm_uT) || !std::isfinite(c.sigma_uT))
        return Status::fail("not_finite", "calibration of '" + escaped_name(s.sensor) + "' holds a NaN or infinite number");
    const double asym = (c.correction - c.correction.transpose()).norm();
    if (needs_symmetric && asym > 1e-9 * std::max(1.0, c.correction.norm()))
        return Status::fail("not_symmetric", "correction of '" + escaped_name(s.sensor) +
                                                 "' is not symmetric; this format holds a symmetric matrix only");
    return {};
}

std::string printable(std::string_view s) {
    std::string out;
    for (char c : s.substr(0, 32)) out += (c >= 0x20 && c < 0x7f) ? c : '?';
    return out;
}

// "sensor=s00 field_norm_uT=50" pairs from a "# magcald: ..." comment.
std::map<std::string, std::string, std::less<>> metadata_pairs(std::string_view comment) {
    std::map<std::string, std::string, std::less<>> out;
    std::size_t pos = 0;
    while (pos < comment.size()) {
        while (pos < comment.size() && comment[pos] == ' ') ++pos;
        std::size_t end = comment.find(' ', pos);
        if (end == std::string_view::npos) end = comment.size();
        std::string_view pair = comment.substr(pos, end - pos);
        if (std::size_t eq = pair.find('='); eq != std::string_view::npos && eq > 0)
            out.emplace(std::string(pair.substr(0, eq)), std::string(pair.substr(eq + 1)));
        pos = end;
    }
    return out;
}

// --- MATLAB ---------------------------------------------------------------------------------

std::string matlab_identifier(const std::string& sensor, std::size_t index) {
    std::string id;
    for (char c : sensor) id += (std::isalnum(static_cast<unsigned char>(c)) || c == '_') ? c : '_';
    if (id.empty()) id = "mag" + std::to_string(index);
    if (!std::isalpha(static_cast<unsigned char>(id.front()))) id = "sensor_" + id;
    return id;
}

std::string matlab_matrix(const Mat3& m) {
    std::string s = "[";
    for (int r = 0; r < 3; ++r) {
        for (int k = 0; k < 3; ++k) s += " " + num(m(r, k));
        s += r < 2 ? " ;" : " ]";
    }
    return s;
}

std::string export_matlab(std::span<const SensorCalibration> cals) {
    std::string out =
        "% magcald calibration in the MATLAB magcal convention (row vectors):\n"
        "%   C = (D - b) * A\n"
        "% D: N-by-3 raw samples [uT], one sample per row; b: 1-by-3 hard-iron offset [uT];\n"
        "% A: 3-by-3 soft-iron correction; expmfs: expected field strength [uT]; sigma: noise [uT].\n"
        "% magcald's own form is h = A' * (raw - b') with column vectors (A is symmetric).\n";
    for (std::size_t i = 0; i < cals.size(); ++i) {
        const MatlabMagcal m = to_matlab_magcal(cals[i].calibration);
        const std::string id = matlab_identifier(cals[i].sensor, i);
        out += "% sensor " + escaped_name(cals[i].sensor) + "\n";
        out += id + ".A = " + matlab_matrix(m.A) + ";\n";
        out += id + ".b = [ " + num(m.b(0)) + " " + num(m.b(1)) + " " + num(m.b(2)) + " ];\n";
        out += id + ".expmfs = " + num(m.expmfs_uT) + ";\n";
        out += id + ".sigma = " + num(cals[i].calibration.sigma_uT) + ";\n";
    }
    return out;
}

// A tiny reader for "name = value;" statements: value a number or a [ ... ] matrix.
class MatlabReader {
public:
    MatlabReader(std::string_view text, std::string_view source) : text_(text), source_(source) {}

    Result<std::vector<SensorCalibration>> read() {
        while (skip_space_and_comments()) {
            statement_line_ = line_;
            std::string_view ident = identifier();
            if (ident.empty()) return import_error(source_, line_, "cannot read '" + printable(rest_of_line()) + "'");
            skip_blanks();
            if (!eat('=')) return import_error(source_, line_, "expected '=' after '" + std::string(ident) + "'");
            skip_blanks();
            if (!is_ours(ident)) {  // another variable of a pasted script: skip its statement
                pos_ += rest_of_line().size();
                continue;
            }
            std::vector<double> values;
            int rows = 1;
            if (eat('[')) {
                if (Status s = matrix_body(values, rows); !s) return s.error();
            } else {
                std::string_view tok = token();
                double v = 0.0;
                if (!parse_double(tok, v))
                    return import_error(source_, line_, "'" + printable(tok) + "' is not a finite number");
                values.push_back(v);
            }
            skip_blanks();
            eat(';');
            if (Status s = assign(ident, values, rows); !s) return s.error();
        }
        std::vector<std::pair<std::size_t, SensorCalibration>> found;
        for (auto& [prefix, entry] : entries_) {
            if (!entry.have_A || !entry.have_b)
                return import_error(source_, line_, "'" + (prefix.empty() ? std::string("A/b") : prefix) +
                                                        "' needs both A and b");
            found.push_back({entry.order, {entry.name, from_matlab_magcal(entry.m, entry.sigma), entry.line}});
        }
        std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
        std::vector<SensorCalibration> out;
        for (auto& f : found) out.push_back(std::move(f.second));
        if (out.empty()) return import_error(source_, std::max(1, line_), "no calibration (A and b) found");
        return out;
    }

private:
    struct Entry {
        MatlabMagcal m;
        double sigma = 0.0;
        bool have_A = false, have_b = false;
        std::string name;
        std::size_t order = 0;
        int line = 0;  // of its first statement
    };

    static bool is_ours(std::string_view ident) {
        std::size_t dot = ident.rfind('.');
        std::string_view f = dot == std::string_view::npos ? ident : ident.substr(dot + 1);
        return f == "A" || f == "b" || f == "expmfs" || f == "sigma";
    }
    bool at_end() const { return pos_ >= text_.size(); }
    char peek() const { return at_end() ? '\0' : text_[pos_]; }
    bool eat(char c) {
        if (peek() != c) return false;
        ++pos_;
        return true;
    }
    void skip_blanks() {
        while (!at_end() && (peek() == ' ' || peek() == '\t' || peek() == '\r')) ++pos_;
    }
    std::string_view rest_of_line() const {
        std::size_t end = text_.find('\n', pos_);
        return text_.substr(pos_, (end == std::string_view::npos ? text_.size() : end) - pos_);
    }
    // Skips white space and % comments; remembers "% sensor NAME" for the next variable.
    bool skip_space_and_comments() {
        for (;;) {
            skip_blanks();
            if (at_end()) return false;
            if (peek() == '\n') {
                ++pos_;
                ++line_;
                continue;
            }
            if (peek() == '%') {
                std::string_view comment = rest_of_line();
                constexpr std::string_view tag = "% sensor ";
                if (comment.substr(0, tag.size()) == tag) {
                    std::string_view name = comment.substr(tag.size());
                    while (!name.empty() && (name.back() == '\r' || name.back() == ' ')) name.remove_suffix(1);
                    pending_name_ = std::string(name);
                    have_pending_name_ = true;
                }
                pos_ += comment.size();
                continue;
            }
            return true;
        }
    }
    std::string_view identifier() {
        std::size_t start = pos_;
        while (!at_end() && (std::isalnum(static_cast<unsigned char>(peek())) || peek() == '_' || peek() == '.')) ++pos_;
        std::string_view id = text_.substr(start, pos_ - start);
        if (!id.empty() && !std::isalpha(static_cast<unsigned char>(id.front()))) {
            pos_ = start;
            return {};
        }
        return id;
    }
    std::string_view token() {
        std::size_t start = pos_;
        while (!at_end() && std::string_view(" \t\r\n,;]").find(peek()) == std::string_view::npos) ++pos_;
        return text_.substr(start, pos_ - start);
    }
    Status matrix_body(std::vector<double>& values, int& rows) {
        std::size_t in_row = 0, row_len = 0;
        for (;;) {
            if (at_end()) return import_error(source_, line_, "matrix without closing ']'");
            char c = peek();
            if (c == ']') {
                ++pos_;
                break;
            }
            if (c == ' ' || c == '\t' || c == '\r' || c == ',') {
                ++pos_;
                continue;
            }
            if (c == ';' || c == '\n') {
                if (c == '\n') ++line_;
                ++pos_;
                if (in_row > 0) {
                    if (row_len != 0 && in_row != row_len) return import_error(source_, line_, "matrix rows differ in length");
                    row_len = in_row;
                    in_row = 0;
                    ++rows;
                }
                continue;
            }
            std::string_view tok = token();
            double v = 0.0;
            if (tok.empty() || !parse_double(tok, v))
                return import_error(source_, line_, "'" + printable(tok.empty() ? rest_of_line() : tok) + "' is not a finite number");
            if (values.size() >= 9) return import_error(source_, line_, "matrix larger than 3x3");
            values.push_back(v);
            ++in_row;
        }
        if (in_row == 0 && rows > 1) --rows;  // a trailing ';' before ']'
        else if (row_len != 0 && in_row != row_len) return import_error(source_, line_, "matrix rows differ in length");
        return {};
    }
    Status assign(std::string_view ident, const std::vector<double>& values, int rows) {
        std::size_t dot = ident.rfind('.');
        std::string prefix = dot == std::string_view::npos ? "" : std::string(ident.substr(0, dot));
        std::string_view field = dot == std::string_view::npos ? ident : ident.substr(dot + 1);
        auto [it, inserted] = entries_.try_emplace(prefix);
        Entry& e = it->second;
        if (inserted) {
            e.name = have_pending_name_ ? pending_name_ : prefix;
            e.order = entries_.size();
            e.line = statement_line_;
            have_pending_name_ = false;
        }
        if (field == "A") {
            if (values.size() != 9 || rows != 3) return import_error(source_, line_, "A must be 3-by-3");
            for (int i = 0; i < 9; ++i) e.m.A(i / 3, i % 3) = values[std::size_t(i)];
            e.have_A = true;
        } else if (field == "b") {
            if (values.size() != 3) return import_error(source_, line_, "b must have 3 elements");
            e.m.b << values[0], values[1], values[2];
            e.have_b = true;
        } else if (field == "expmfs" || field == "sigma") {
            if (values.size() != 1) return import_error(source_, line_, std::string(field) + " must be a number");
            (field == "expmfs" ? e.m.expmfs_uT : e.sigma) = values[0];
        }
        return {};
    }

    std::string_view text_;
    std::string_view source_;
    std::size_t pos_ = 0;
    int line_ = 1;
    int statement_line_ = 1;
    std::map<std::string, Entry> entries_;
    std::string pending_name_;
    bool have_pending_name_ = false;
};

// --- ArduPilot and PX4 parameter files -----------------------------------------------------

struct ParamSlot {
    std::array<double, 9> v{};  // offsets xyz, diagonal xyz, off-diagonal xyz
    std::array<bool, 9> have{};
    std::string sensor;
    double field_norm_uT = 0.0, sigma_uT = 0.0;
    int line = 0;  // its first line (metadata or parameter)
};

// Parameter name -> (slot, index into ParamSlot::v), or false.
bool ardupilot_param(std::string_view name, std::size_t& slot, std::size_t& index) {
    constexpr std::string_view prefix = "COMPASS_";
    if (name.substr(0, prefix.size()) != prefix) return false;
    name.remove_prefix(prefix.size());
    std::size_t group = 0;
    if (name.substr(0, 3) == "OFS") group = 0;
    else if (name.substr(0, 3) == "DIA") group = 1;
    else if (name.substr(0, 3) == "ODI") group = 2;
    else return false;
    name.remove_prefix(3);
    slot = 1;
    if (!name.empty() && (name[0] == '2' || name[0] == '3')) {
        slot = std::size_t(name[0] - '0');
        name.remove_prefix(1);
    }
    if (name.size() != 2 || name[0] != '_' || name[1] < 'X' || name[1] > 'Z') return false;
    index = group * 3 + std::size_t(name[1] - 'X');
    return true;
}

bool px4_param(std::string_view name, std::size_t& slot, std::size_t& index) {
    constexpr std::string_view prefix = "CAL_MAG";
    if (name.substr(0, prefix.size()) != prefix || name.size() < prefix.size() + 4) return false;
    name.remove_prefix(prefix.size());
    if (name[0] < '0' || name[0] > '3' || name[1] != '_') return false;
    slot = std::size_t(name[0] - '0');
    name.remove_prefix(2);
    if (name[0] < 'X' || name[0] > 'Z') return false;
    const std::size_t axis = std::size_t(name[0] - 'X');
    name.remove_prefix(1);
    if (name == "OFF") index = axis;
    else if (name == "SCALE") index = 3 + axis;
    else if (name == "ODIAG") index = 6 + axis;
    else return false;
    return true;
}

Result<ImportedCalibrations> import_params(std::string_view text, std::string_view source, ExportFormat format) {
    std::map<std::size_t, ParamSlot> slots;
    int line_no = 0;
    std::size_t pos = 0;
    while (pos < text.size()) {
        std::size_t end = text.find('\n', pos);
        if (end == std::string_view::npos) end = text.size();
        std::string_view line = text.substr(pos, end - pos);
        pos = end + 1;
        ++line_no;
        if (std::size_t hash = line.find('#'); hash != std::string_view::npos) {
            std::string_view comment = line.substr(hash + 1);
            constexpr std::string_view tag = " magcald:";
            if (comment.substr(0, tag.size()) == tag) {
                auto kv = metadata_pairs(comment.substr(tag.size()));
                double slot_d = 0.0;
                if (auto it = kv.find("slot"); it != kv.end() && parse_double(it->second, slot_d) && slot_d >= 0 && slot_d < 8) {
                    ParamSlot& s = slots[std::size_t(slot_d)];
                    if (s.line == 0) s.line = line_no;
                    if (auto n = kv.find("sensor"); n != kv.end() && n->second != "-") s.sensor = n->second;  // "-": unnamed
                    if (auto f = kv.find("field_norm_uT"); f != kv.end()) parse_double(f->second, s.field_norm_uT);
                    if (auto g = kv.find("sigma_uT"); g != kv.end()) parse_double(g->second, s.sigma_uT);
                }
            }
            line = line.substr(0, hash);
        }
        // Tokens split on blanks and commas: "NAME VALUE", "NAME,VALUE", "param set NAME VALUE", QGC rows.
        std::vector<std::string_view> tokens;
        for (std::size_t p = 0; p < line.size();) {
            while (p < line.size() && std::string_view(" \t\r,").find(line[p]) != std::string_view::npos) ++p;
            std::size_t q = p;
            while (q < line.size() && std::string_view(" \t\r,").find(line[q]) == std::string_view::npos) ++q;
            if (q > p) tokens.push_back(line.substr(p, q - p));
            p = q;
        }
        for (std::size_t t = 0; t < tokens.size(); ++t) {
            std::size_t slot = 0, index = 0;
            const bool ours = format == ExportFormat::ardupilot ? ardupilot_param(tokens[t], slot, index)
                                                                : px4_param(tokens[t], slot, index);
            if (!ours) continue;
            double v = 0.0;
            if (t + 1 >= tokens.size() || !parse_double(tokens[t + 1], v))
                return import_error(source, line_no, std::string(tokens[t]) + " has no finite value");
            ParamSlot& s = slots[slot];
            if (s.line == 0) s.line = line_no;
            s.v[index] = v;
            s.have[index] = true;
            break;
        }
    }
    ImportedCalibrations out;
    out.format = format;
    for (auto& [slot, s] : slots) {
        if (!s.have[0] && !s.have[1] && !s.have[2]) continue;  // metadata without parameters
        if (!s.have[0] || !s.have[1] || !s.have[2])
            return import_error(source, line_no, "slot " + std::to_string(slot) + " lacks one of its three offsets");
        for (std::size_t i = 3; i < 6; ++i)
            if (!s.have[i]) s.v[i] = 1.0;  // both tools default the diagonal to 1, the off-diagonal to 0
        const Vec3 ofs(s.v[0], s.v[1], s.v[2]), dia(s.v[3], s.v[4], s.v[5]), odi(s.v[6], s.v[7], s.v[8]);
        Calibration c = format == ExportFormat::ardupilot
                            ? from_ardupilot(ArduPilotCompass{ofs, dia, odi}, s.field_norm_uT, s.sigma_uT)
                            : from_px4(Px4Mag{ofs, dia, odi}, s.field_norm_uT, s.sigma_uT);
        out.calibrations.push_back({s.sensor, c, s.line});
    }
    if (out.calibrations.empty()) return import_error(source, std::max(1, line_no), "no calibration parameters found");
    return out;
}

std::string slot_comment(std::size_t slot, const SensorCalibration& s) {
    return "# magcald: slot=" + std::to_string(slot) + " sensor=" + (s.sensor.empty() ? "-" : escaped_name(s.sensor)) +
           " field_norm_uT=" + num(s.calibration.field_norm_uT) + " sigma_uT=" + num(s.calibration.sigma_uT) + "\n";
}

std::string export_ardupilot(std::span<const SensorCalibration> cals) {
    std::string out =
        "# magcald calibration in the ArduPilot AP_Compass convention:\n"
        "#   field_mGauss = M * (raw_mGauss + COMPASS_OFS)     (offsets are ADDED, in milligauss; 1 uT = 10 mGauss)\n"
        "#   M = [DIA_X ODI_X ODI_Y; ODI_X DIA_Y ODI_Z; ODI_Y ODI_Z DIA_Z]   (symmetric, dimensionless)\n"
        "# COMPASS_SCALE is set to 1 so no older scale factor stays applied. Load with MAVProxy 'param load'\n"
        "# or Mission Planner (NAME VALUE per line).\n";
    bool motct_written = false;
    for (std::size_t i = 0; i < cals.size(); ++i) {
        const std::size_t slot = i + 1;
        const std::string n = slot == 1 ? "" : std::to_string(slot);
        const ArduPilotCompass a = to_ardupilot(cals[i].calibration);
        out += slot_comment(slot, cals[i]);
        const char* axes = "XYZ";
        for (int k = 0; k < 3; ++k) out += "COMPASS_OFS" + n + "_" + axes[k] + " " + num(a.offsets_mG[k]) + "\n";
        for (int k = 0; k < 3; ++k) out += "COMPASS_DIA" + n + "_" + axes[k] + " " + num(a.diagonals[k]) + "\n";
        for (int k = 0; k < 3; ++k) out += "COMPASS_ODI" + n + "_" + axes[k] + " " + num(a.offdiagonals[k]) + "\n";
        out += "COMPASS_SCALE" + n + " 1\n";
        if (cals[i].interference_uT_per_A) {
            // One COMPASS_MOTCT for every slot (ArduPilot has one): written with the first slot that has a term.
            std::string mot = ardupilot_mot_params(to_ardupilot_mot(*cals[i].interference_uT_per_A, cals[i].calibration,
                                                                     LoadKind::current_a), static_cast<int>(slot));
            if (!motct_written) {
                out += "# Interference from current: field_mGauss += COMPASS_MOT * current_A after the matrix (COMPASS_MOTCT 2:\n"
                       "# current in A), MOT = -10 * M * k with magcald's Interference k (uT per A, sensor frame).\n";
                motct_written = true;
            } else {
                mot.erase(0, mot.find('\n') + 1);
            }
            out += mot;
        }
    }
    return out;
}

std::string export_px4(std::span<const SensorCalibration> cals) {
    std::string out =
        "# magcald calibration in the PX4 CAL_MAGn convention:\n"
        "#   field_gauss = S * (raw_gauss - CAL_MAGn_OFF)      (offsets are SUBTRACTED, in gauss; 1 uT = 0.01 gauss)\n"
        "#   S = [XSCALE XODIAG YODIAG; XODIAG YSCALE ZODIAG; YODIAG ZODIAG ZSCALE]   (symmetric, dimensionless)\n"
        "# Paste into the PX4 shell (nsh) or set in QGroundControl; CAL_MAGn_ID must name your device.\n";
    for (std::size_t i = 0; i < cals.size(); ++i) {
        const Px4Mag p = to_px4(cals[i].calibration);
        const std::string n = "CAL_MAG" + std::to_string(i) + "_";
        out += slot_comment(i, cals[i]);
        const char* axes = "XYZ";
        for (int k = 0; k < 3; ++k) out += "param set " + n + axes[k] + "OFF " + num(p.offset_G[k]) + "\n";
        for (int k = 0; k < 3; ++k) out += "param set " + n + axes[k] + "SCALE " + num(p.scale[k]) + "\n";
        for (int k = 0; k < 3; ++k) out += "param set " + n + axes[k] + "ODIAG " + num(p.offdiag[k]) + "\n";
    }
    return out;
}

}  // namespace

// MATLAB: C = (D − b)·A for rows is Cᵀ = Aᵀ(Dᵀ − bᵀ); equal to h = M(raw − b) when Aᵀ = M.
MatlabMagcal to_matlab_magcal(const Calibration& c) {
    return MatlabMagcal{c.correction.transpose(), c.bias_uT.transpose(), c.field_norm_uT};
}
Calibration from_matlab_magcal(const MatlabMagcal& m, double sigma_uT) {
    Calibration c;
    c.correction = m.A.transpose();
    c.bias_uT = m.b.transpose();
    c.field_norm_uT = m.expmfs_uT;
    c.sigma_uT = sigma_uT;
    return c;
}

// ArduPilot: 10·h = M(10·raw + ofs) = 10·M(raw − b) when ofs = −10·b.
Mat3 ArduPilotCompass::matrix() const { return symmetric_from(diagonals, offdiagonals); }
ArduPilotCompass to_ardupilot(const Calibration& c) {
    const Mat3 m = 0.5 * (c.correction + c.correction.transpose());
    return ArduPilotCompass{-kMilligaussPerMicrotesla * c.bias_uT, m.diagonal(), Vec3(m(0, 1), m(0, 2), m(1, 2))};
}
Calibration from_ardupilot(const ArduPilotCompass& a, double field_norm_uT, double sigma_uT) {
    Calibration c;
    c.correction = a.matrix();
    c.bias_uT = -a.offsets_mG / kMilligaussPerMicrotesla;
    c.field_norm_uT = field_norm_uT;
    c.sigma_uT = sigma_uT;
    return c;
}

// PX4: 0.01·h = S(0.01·raw − off) = 0.01·S(raw − b) when off = 0.01·b.
Mat3 Px4Mag::matrix() const { return symmetric_from(scale, offdiag); }
Px4Mag to_px4(const Calibration& c) {
    const Mat3 m = 0.5 * (c.correction + c.correction.transpose());
    return Px4Mag{kGaussPerMicrotesla * c.bias_uT, m.diagonal(), Vec3(m(0, 1), m(0, 2), m(1, 2))};
}
Calibration from_px4(const Px4Mag& p, double field_norm_uT, double sigma_uT) {
    Calibration c;
    c.correction = p.matrix();
    c.bias_uT = p.offset_G / kGaussPerMicrotesla;
    c.field_norm_uT = field_norm_uT;
    c.sigma_uT = sigma_uT;
    return c;
}

std::optional<ExportFormat> parse_export_format(std::string_view name) {
    if (name == "matlab") return ExportFormat::matlab;
    if (name == "ardupilot") return ExportFormat::ardupilot;
    if (name == "px4") return ExportFormat::px4;
    return std::nullopt;
}

Result<std::string> export_text(ExportFormat format, std::span<const SensorCalibration> calibrations) {
    if (calibrations.empty()) return Result<std::string>::fail("no_calibration", "nothing to export");
    const bool symmetric = format != ExportFormat::matlab;
    for (const SensorCalibration& s : calibrations)
        if (Status st = check_exportable(s, symmetric); !st) return st.error();
    switch (format) {
        case ExportFormat::matlab: return export_matlab(calibrations);
        case ExportFormat::ardupilot:
            if (calibrations.size() > kArduPilotSlots)
                return Result<std::string>::fail("too_many_sensors",
                                                 "ArduPilot holds at most 3 compass calibrations; choose up to 3 sensors");
            return export_ardupilot(calibrations);
        case ExportFormat::px4:
            if (calibrations.size() > kPx4Slots)
                return Result<std::string>::fail("too_many_sensors",
                                                 "PX4 holds at most 4 magnetometer calibrations; choose up to 4 sensors");
            return export_px4(calibrations);
    }
    return Result<std::string>::fail("bad_format", "unknown export format");
}

Result<ImportedCalibrations> import_text(std::string_view text, std::string_view source) {
    if (text.find("COMPASS_OFS") != std::string_view::npos) return import_params(text, source, ExportFormat::ardupilot);
    if (text.find("CAL_MAG") != std::string_view::npos) return import_params(text, source, ExportFormat::px4);
    auto m = MatlabReader(text, source).read();
    if (!m) return m.error();
    return ImportedCalibrations{ExportFormat::matlab, std::move(m.value())};
}

}  // namespace magcal
