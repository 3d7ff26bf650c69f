#include "fit_modes.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "fit/heading_fit.hpp"
#include "heading/frames.hpp"
#include "heading/heading.hpp"

namespace magcald {
namespace {

using ojson = nlohmann::ordered_json;
constexpr double kDeg = std::numbers::pi / 180.0;

ojson number(double v) { return std::isfinite(v) ? ojson(v) : ojson(nullptr); }

ojson smith(const magcal::SmithCoefficients& c) {
    return {{"A", number(c.abcde[0])}, {"B", number(c.abcde[1])}, {"C", number(c.abcde[2])},
            {"D", number(c.abcde[3])}, {"E", number(c.abcde[4])}};
}

ojson deviation_json(const magcal::DeviationTable& t, const char* reference) {
    ojson table = ojson::array();
    for (int i = 0; i < magcal::kDeviationBins; ++i)
        table.push_back({{"heading_deg", t.heading_deg[size_t(i)]}, {"before_deg", number(t.before_deg[size_t(i)])},
                         {"after_deg", number(t.after_deg[size_t(i)])}});
    return {{"reference", reference},
            {"table", table},
            {"coefficients", smith(t.after_coefficients)},
            {"coefficients_before", smith(t.before_coefficients)},
            {"max_deviation_deg", number(t.max_after_deg)},
            {"max_deviation_before_deg", number(t.max_before_deg)}};
}

std::string join(const std::vector<std::string>& v) {
    std::string s;
    for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
    return s.empty() ? "-" : s;
}

// Heading of a sensor-frame field vector, tilt-compensated with gravity (sensor = platform).
double heading_of(const magcal::Vec3& h, const magcal::Vec3& g, double declination) {
    return magcal::true_heading(magcal::magnetic_heading_tilted(h, g), declination);
}

}  // namespace

magcal::Result<ModeColumns> read_mode_columns(const std::string& text, const std::string& source, std::size_t rows) {
    const std::vector<magcal::CsvColumnRequest> req = {
        {{"roll_deg"}, false}, {{"pitch_deg"}, false}, {{"gx"}, false},
        {{"gy"}, false},       {{"gz"}, false},        {{"heading_deg"}, false}};
    auto cols = magcal::read_csv_columns(text, req, source);
    if (!cols) return cols.error();
    ModeColumns out;
    const auto& v = cols->values;
    const auto& p = cols->present;
    if ((p[0] || p[1] || p[2] || p[3] || p[4]) && cols->rows != rows)
        return magcal::Result<ModeColumns>::fail("bad_csv", source + ": the attitude columns do not line up with the samples");
    if (p[0] && p[1]) {
        for (std::size_t i = 0; i < rows; ++i) {
            const magcal::Mat3 r = magcal::rotation_from_rpy_deg(magcal::Vec3(v[0][i], v[1][i], 0.0));
            out.gravity.push_back(r.transpose() * magcal::Vec3::UnitZ());
        }
    } else if (p[2] && p[3] && p[4]) {
        for (std::size_t i = 0; i < rows; ++i) out.gravity.emplace_back(v[2][i], v[3][i], v[4][i]);
    } else if (p[0] || p[1] || p[2] || p[3] || p[4]) {
        return magcal::Result<ModeColumns>::fail("bad_csv", source + ": give both roll_deg and pitch_deg, or all of gx, gy, gz");
    }
    if (p[5]) {
        if (cols->rows != rows)
            return magcal::Result<ModeColumns>::fail("bad_csv", source + ": the heading_deg column does not line up with the samples");
        out.heading_deg = v[5];
    }
    return out;
}

std::string deviation_text(const magcal::DeviationTable& t) {
    std::string out = "deviation         heading  before   after (degrees)\n";
    char buf[128];
    for (int i = 0; i < magcal::kDeviationBins; ++i) {
        std::snprintf(buf, sizeof buf, "                  %7.0f %7.2f %7.2f\n", t.heading_deg[size_t(i)],
                      t.before_deg[size_t(i)], t.after_deg[size_t(i)]);
        out += buf;
    }
    const auto& a = t.after_coefficients.abcde;
    const auto& b = t.before_coefficients.abcde;
    std::snprintf(buf, sizeof buf, "Smith A-E before  %.2f %.2f %.2f %.2f %.2f\n", b[0], b[1], b[2], b[3], b[4]);
    out += buf;
    std::snprintf(buf, sizeof buf, "Smith A-E after   %.2f %.2f %.2f %.2f %.2f\n", a[0], a[1], a[2], a[3], a[4]);
    out += buf;
    std::snprintf(buf, sizeof buf, "max deviation     before %.2f, after %.2f\n", t.max_before_deg, t.max_after_deg);
    out += buf;
    return out;
}

ModeFitOutput fit_mode(magcal::CalibrationMode mode, const magcal::CsvSamples& s, const ModeColumns& cols,
                       const std::optional<ModeField>& field, const FitContext& ctx) {
    ModeFitOutput out;
    const std::size_t n = s.xyz.size();
    const double decl = field ? field->declination_deg : 0.0;
    const bool have_gravity = !cols.gravity.empty();
    auto gravity = [&](std::size_t i) { return have_gravity ? cols.gravity[i] : magcal::Vec3::UnitZ(); };
    magcal::CalibrationReport rep;
    ojson extra;
    extra["mode"] = std::string(to_string(mode));
    magcal::DeviationTable dev;
    const char* reference = "given";
    if (mode == magcal::CalibrationMode::level) {
        magcal::LevelFitOptions o;
        if (field) {
            o.field_norm_uT = field->total_uT;
            o.inclination_deg = field->inclination_deg;
        }
        o.gravity_given = have_gravity;
        const auto r = magcal::fit_level(s.xyz, cols.gravity, o);
        rep = r.report;
        extra["determined"] = r.determined;
        extra["kept"] = r.kept;
        extra["assumed"] = r.assumed;
        extra["tilt_source"] = r.tilt_source;
        extra["tilt_variation_deg"] = number(r.tilt_variation_deg);
        extra["tilt_groups"] = r.tilt_groups;
        extra["heading_max_gap_deg"] = number(r.heading_max_gap_deg);
        extra["heading_turned_deg"] = number(r.heading_turned_deg);
        if (rep.fitted && !cols.heading_deg.empty()) {
            magcal::DeviationAccumulator acc;
            const auto cal = rep.calibration();
            for (std::size_t i = 0; i < n; ++i)
                acc.add(cols.heading_deg[i], heading_of(s.xyz[i], gravity(i), decl), heading_of(cal.apply(s.xyz[i]), gravity(i), decl));
            dev = acc.table();
        } else if (rep.fitted) {
            // No reference headings: the turn's own fit is the reference (the after-card is then zero).
            dev = magcal::turn_deviation(s.xyz, cols.gravity, rep.calibration(), magcal::Calibration::identity(), rep.calibration());
            reference = "fit";
        }
    } else {
        std::vector<magcal::HeadingObservation> obs;
        if (!field) {
            rep.reasons.push_back({"no_field_model", "mode heading needs the model field: --lat/--lon, or --field-norm with --inclination",
                                   magcal::Severity::fatal});
        } else if (cols.heading_deg.empty()) {
            rep.reasons.push_back({"no_headings", "mode heading needs a heading_deg column", magcal::Severity::fatal});
        } else {
            const double i = field->inclination_deg * kDeg, d = field->declination_deg * kDeg;
            const magcal::Vec3 ned(field->total_uT * std::cos(i) * std::cos(d), field->total_uT * std::cos(i) * std::sin(d),
                                   field->total_uT * std::sin(i));
            for (std::size_t k = 0; k < n;) {
                std::size_t e = k;
                magcal::HeadingObservation ob;
                ob.heading_deg = cols.heading_deg[k];
                magcal::Vec3 sum = magcal::Vec3::Zero(), sq = magcal::Vec3::Zero(), g = magcal::Vec3::Zero();
                while (e < n && std::abs(magcal::wrap_180(cols.heading_deg[e] - ob.heading_deg)) < 0.5) {
                    sum += s.xyz[e];
                    sq += s.xyz[e].cwiseProduct(s.xyz[e]);
                    g += gravity(e).normalized();
                    ++e;
                }
                ob.samples = std::int64_t(e - k);
                ob.mean_raw_uT = sum / double(e - k);
                const magcal::Vec3 var = sq / double(e - k) - ob.mean_raw_uT.cwiseProduct(ob.mean_raw_uT);
                ob.scatter_uT = std::sqrt(std::max(0.0, var.mean()));
                ob.gravity_sensor = g.normalized();
                ob.expected_uT = magcal::expected_field_sensor(ned, ob.heading_deg, ob.gravity_sensor, magcal::Mat3::Identity());
                obs.push_back(ob);
                k = e;
            }
            const auto r = magcal::fit_heading(obs);
            rep = r.report;
            extra["determined"] = r.determined;
            extra["kept"] = r.kept;
            extra["heading_spread_deg"] = r.heading_spread_deg;
            ojson held = ojson::array();
            for (const auto& ob : obs) held.push_back(ob.heading_deg);
            extra["headings_deg"] = held;
            if (rep.fitted) {
                magcal::DeviationAccumulator acc;
                const auto cal = rep.calibration();
                for (std::size_t k2 = 0; k2 < n; ++k2)
                    acc.add(cols.heading_deg[k2], heading_of(s.xyz[k2], gravity(k2), decl),
                            heading_of(cal.apply(s.xyz[k2]), gravity(k2), decl));
                dev = acc.table();
            }
        }
        rep.samples = std::int64_t(n);
        if (rep.reasons.size() && rep.reasons.back().severity == magcal::Severity::fatal && !rep.fitted)
            rep.verdict = magcal::Verdict::rejected;
    }
    if (!extra.contains("determined")) extra["determined"] = ojson::array();
    ojson j = ojson::parse(fit_report_json(rep, ctx));
    for (auto it = extra.begin(); it != extra.end(); ++it) j[it.key()] = it.value();
    if (rep.fitted) j["deviation"] = deviation_json(dev, reference);
    out.json = j.dump(2);
    out.text = fit_report_text(rep, ctx);
    out.text += "mode              " + std::string(to_string(mode)) + "\n";
    if (j.contains("determined")) {
        std::vector<std::string> det = j["determined"];
        out.text += "determined        " + join(det) + "\n";
    }
    if (j.contains("assumed")) {
        std::vector<std::string> as = j["assumed"];
        out.text += "assumed           " + join(as) + "\n";
    }
    if (rep.fitted) out.text += deviation_text(dev);
    out.rejected = rep.verdict == magcal::Verdict::rejected;
    return out;
}

}  // namespace magcald
