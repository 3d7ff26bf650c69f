#include "cmd_report.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>

#include "calibration_json.hpp"
#include "common/angles.hpp"
#include "core/limits.hpp"
#include "cmd_fit.hpp"
#include "commands.hpp"

namespace magcald {
namespace {

ReportSource& report_source() {
    static ReportSource s;
    return s;
}

struct ReportArgs {
    FitArgs fit;              // fit.file is --from
    std::string calibration;  // --calibration FILE
    std::string calibration_sensor;
    std::string out = "report.html";
    std::string svg_dir;
    std::string headings;
    double declination_deg = 0.0;
    std::string title;
    std::vector<std::string> sensors;
    bool all = false;
    bool json = false;
};

[[noreturn]] void fail(const std::string& message, int code = 1) {
    std::cerr << "magcalctl report: " << message << "\n";
    throw CLI::RuntimeError(code);
}

// The deviation card of a `fit --mode level|heading --json` file ("deviation": table, coefficients,
// maxima; null numbers are unknown); none for other files.
std::optional<magcal::DeviationTable> deviation_of(const std::string& json_text) {
    const auto j = nlohmann::json::parse(json_text, nullptr, false);
    if (!j.is_object() || !j.contains("deviation") || !j["deviation"].is_object()) return std::nullopt;
    const auto& d = j["deviation"];
    auto num = [](const nlohmann::json& v) { return v.is_number() ? v.get<double>() : std::numeric_limits<double>::quiet_NaN(); };
    magcal::DeviationTable t;
    t.before_deg.fill(std::numeric_limits<double>::quiet_NaN());
    t.after_deg.fill(std::numeric_limits<double>::quiet_NaN());
    for (int i = 0; i < magcal::kDeviationBins; ++i) t.heading_deg[std::size_t(i)] = 15.0 * i;
    if (!d.contains("table") || !d["table"].is_array()) return std::nullopt;
    for (const auto& row : d["table"]) {
        if (!row.is_object() || !row.contains("heading_deg")) continue;
        const int i = int(std::lround(num(row["heading_deg"]) / 15.0));
        if (i < 0 || i >= magcal::kDeviationBins) continue;
        if (row.contains("before_deg")) t.before_deg[std::size_t(i)] = num(row["before_deg"]);
        if (row.contains("after_deg")) t.after_deg[std::size_t(i)] = num(row["after_deg"]);
    }
    auto smith = [&](const char* key, magcal::SmithCoefficients& c) {
        c.abcde.fill(std::numeric_limits<double>::quiet_NaN());
        if (!d.contains(key) || !d[key].is_object()) return;
        const char* names[] = {"A", "B", "C", "D", "E"};
        for (int k = 0; k < 5; ++k)
            if (d[key].contains(names[k])) c.abcde[std::size_t(k)] = num(d[key][names[k]]);
    };
    smith("coefficients", t.after_coefficients);
    smith("coefficients_before", t.before_coefficients);
    t.max_after_deg = d.contains("max_deviation_deg") ? num(d["max_deviation_deg"]) : std::numeric_limits<double>::quiet_NaN();
    t.max_before_deg = d.contains("max_deviation_before_deg") ? num(d["max_deviation_before_deg"]) : std::numeric_limits<double>::quiet_NaN();
    return t;
}

void write_file(const std::string& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << text;
    out.close();
    if (!out) fail(path + ": cannot write");
}

magcal::report::SensorReport offline_report(const ReportArgs& a) {
    auto samples = load_samples_uT(a.fit.file, a.fit.units, a.fit.columns);
    if (!samples) fail(samples.error().message);
    magcal::report::SensorReport r;
    r.name = a.title.empty() ? std::filesystem::path(a.fit.file).filename().string() : a.title;
    r.raw_uT = samples->xyz;

    if (!a.calibration.empty()) {
        auto text = read_text_file(a.calibration, limits::kCalibrationFileBytes);   // as read_calibration_file
        if (!text) fail(text.error().message);
        auto cals = read_calibrations(*text, a.calibration);   // bounded: the parses of *text below are too
        if (!cals) fail(cals.error().message);
        auto it = cals->begin();
        if (!a.calibration_sensor.empty()) {
            it = std::find_if(cals->begin(), cals->end(), [&](const auto& c) { return c.sensor == a.calibration_sensor; });
            if (it == cals->end()) fail("no sensor '" + a.calibration_sensor + "' in " + a.calibration);
        }
        if (auto st = check_calibrations({*it}, a.calibration); !st) fail(st.error().message);
        r.calibration = it->calibration;
        r.field_norm_uT = a.fit.field_norm_uT.value_or(r.calibration.field_norm_uT);
        if (!(r.field_norm_uT > 0)) fail(a.calibration + " gives no field norm; add --field-norm UT");
        r.facts.push_back({"calibration from", a.calibration + (it->sensor.empty() ? "" : " (sensor " + it->sensor + ")")});
        r.deviation = deviation_of(*text);
        if (r.deviation) {
            const auto j = nlohmann::json::parse(*text, nullptr, false);
            const std::string ref = j["deviation"].value("reference", "");
            r.deviation_note = ref == "given" ? "Reference: the file's heading_deg column."
                               : ref == "fit" ? "Reference: the turn's own fit, so the after-card is zero by construction (a turn "
                                                "cannot see a rotation of the whole card, Smith's A)."
                                              : "";
        }
    } else {
        std::string warning;
        auto options = calibrator_options(a.fit, &warning);
        if (!options) fail(options.error().message);
        const magcal::CalibrationReport fit = magcal::calibrate(r.raw_uT, *options);
        if (!fit.fitted) {
            std::string why;
            for (const auto& reason : fit.reasons) why += " " + reason.code;
            fail(a.fit.file + ": no calibration could be fitted (" + why.substr(why.empty() ? 0 : 1) + ")", 3);
        }
        r.calibration = fit.calibration();
        r.field_norm_uT = fit.field_norm_uT;
        r.verdict = std::string(magcal::to_string(fit.verdict));
        for (const auto& reason : fit.reasons) r.reasons.push_back(reason.sentence + " [" + reason.code + "]");
        r.facts.push_back({"method", std::string(magcal::to_string(fit.method))});
        r.facts.push_back({"field norm source", std::string(to_string(fit.field_norm_source)) + (warning.empty() ? "" : " (" + warning + ")")});
        r.facts.push_back({"samples used", std::to_string(fit.used_samples) + " of " + std::to_string(fit.samples)});
        r.facts.push_back({"coverage (geodesic cells, fit)", std::to_string(int(std::lround(100 * fit.coverage))) + " %"});
    }
    r.facts.push_back({"samples file", a.fit.file + " (" + a.fit.units + ")"});

    if (!a.headings.empty()) {
        auto text = read_text_file(a.headings);
        if (!text) fail(text.error().message);
        const std::vector<magcal::CsvColumnRequest> req{
            {{"t", "time", "t_s", "time_s", "timestamp"}, false},
            {{"heading", "heading_deg", "yaw", "yaw_deg", "reference_heading_deg", "true_heading_deg"}, true}};
        auto cols = magcal::read_csv_columns(*text, req, a.headings);
        if (!cols) fail(cols.error().message);
        std::vector<std::size_t> kept;
        auto ref = match_reference_headings(samples->t, r.raw_uT.size(), cols->values[0], cols->values[1], kept);
        if (!ref) fail(a.headings + ": " + ref.error().message);
        std::vector<double> t;
        std::vector<magcal::Vec3> raw;
        for (std::size_t k : kept) {
            t.push_back(samples->t.empty() ? double(k) : samples->t[k]);
            raw.push_back(r.raw_uT[k]);
        }
        r.heading = magcal::report::heading_trace(t, raw, r.calibration, *ref, a.declination_deg);
        if (samples->t.empty()) r.heading->note += " No time column: the x axis is the sample number.";
    }
    return r;
}

void run_report(const ReportArgs& a) {
    std::vector<magcal::report::SensorReport> sensors;
    const bool online = a.all || !a.sensors.empty();
    if (online && !a.fit.file.empty()) fail("give either --from FILE or sensors/--all, not both");
    if (online) {
        if (!report_source()) fail("reports of daemon sensors need the daemon connection; use --from FILE.csv");
        auto got = report_source()(a.sensors, a.all);
        if (!got) fail(got.error().message);
        sensors = std::move(got.value());
    } else if (!a.fit.file.empty()) {
        sensors.push_back(offline_report(a));
    } else {
        fail("give --from FILE.csv (or SENSOR.../--all with the daemon)");
    }
    const std::string title = a.title.empty() ? "magcald calibration report" : a.title;
    write_file(a.out, magcal::report::make_html(title, sensors));
    std::vector<std::string> svg_files;
    if (!a.svg_dir.empty()) {
        std::error_code ec;
        std::filesystem::create_directories(a.svg_dir, ec);
        if (ec) fail(a.svg_dir + ": " + ec.message());
        for (const auto& s : sensors)
            for (const auto& f : magcal::report::make_figures(s)) {
                const std::string stem = sensors.size() > 1 ? s.name + "-" + f.name : f.name;
                svg_files.push_back((std::filesystem::path(a.svg_dir) / (stem + ".svg")).string());
                write_file(svg_files.back(), f.svg);
            }
    }
    if (a.json) {
        nlohmann::ordered_json j;
        j["report"] = a.out;
        j["svg_files"] = svg_files;
        j["sensors"] = nlohmann::ordered_json::array();
        for (const auto& s : sensors) j["sensors"].push_back({{"name", s.name}, {"verdict", s.verdict}, {"samples", s.raw_uT.size()}});
        std::cout << j.dump(2) << "\n";
        return;
    }
    std::cout << "report written to " << a.out;
    if (!svg_files.empty()) std::cout << " and " << svg_files.size() << " SVG file(s) to " << a.svg_dir;
    std::cout << "\n";
}

}  // namespace

void set_report_daemon_source(ReportSource source) { report_source() = std::move(source); }

magcal::Result<std::vector<double>> match_reference_headings(const std::vector<double>& sample_t, std::size_t sample_count,
                                                             const std::vector<double>& ref_t,
                                                             const std::vector<double>& ref_deg,
                                                             std::vector<std::size_t>& kept) {
    using R = magcal::Result<std::vector<double>>;
    kept.clear();
    std::vector<double> out;
    if (ref_deg.empty()) return R::fail("bad_headings", "no reference headings");
    if (!sample_t.empty() && !ref_t.empty()) {
        if (!std::is_sorted(ref_t.begin(), ref_t.end())) return R::fail("bad_headings", "reference times must not decrease");
        // Unwrap so interpolation between 359° and 1° passes through 0°, not 180°.
        std::vector<double> unwrapped(ref_deg.size());
        unwrapped[0] = ref_deg[0];
        for (std::size_t i = 1; i < ref_deg.size(); ++i)
            unwrapped[i] = unwrapped[i - 1] + magcal::report::angle_diff_deg(ref_deg[i], ref_deg[i - 1]);
        for (std::size_t k = 0; k < sample_t.size(); ++k) {
            const double t = sample_t[k];
            if (t < ref_t.front() || t > ref_t.back()) continue;
            std::size_t hi = std::size_t(std::lower_bound(ref_t.begin(), ref_t.end(), t) - ref_t.begin());
            double h = unwrapped[hi];
            if (hi > 0 && ref_t[hi] > t) {
                const double f = (t - ref_t[hi - 1]) / (ref_t[hi] - ref_t[hi - 1]);
                h = unwrapped[hi - 1] + f * (unwrapped[hi] - unwrapped[hi - 1]);
            }
            out.push_back(magcal::wrap_360(h));
            kept.push_back(k);
        }
        if (out.empty()) return R::fail("bad_headings", "no sample time falls within the reference times");
        return out;
    }
    if (ref_deg.size() != sample_count)
        return R::fail("bad_headings", std::to_string(ref_deg.size()) + " headings for " + std::to_string(sample_count) +
                                           " samples, and no time column in both files to match them");
    for (std::size_t k = 0; k < sample_count; ++k) kept.push_back(k);
    return ref_deg;
}

void register_report_command(CLI::App& app) {
    auto a = std::make_shared<ReportArgs>();
    CLI::App* cmd = app.add_subcommand("report", "write the calibration report: HTML with inline SVG figures (and SVG files)");
    cmd->add_option("sensors", a->sensors, "daemon sensors to report on (needs the daemon)");
    cmd->add_flag("--all", a->all, "report on every daemon sensor (needs the daemon)");
    cmd->add_option("--from", a->fit.file, "CSV of raw samples to fit and report on (offline)");
    cmd->add_option("--calibration", a->calibration, "judge the samples against this calibration file instead of fitting them");
    cmd->add_option("--calibration-sensor", a->calibration_sensor, "which sensor of the --calibration file (default: the first)");
    cmd->add_option("--out", a->out, "HTML file to write (default: report.html)");
    cmd->add_option("--svg-dir", a->svg_dir, "also write each figure as an SVG file into this directory");
    cmd->add_option("--headings", a->headings, "CSV of reference headings in degrees (column heading, heading_deg, yaw or yaw_deg; time t, t_s or time), e.g. the emulation truth log");
    cmd->add_option("--declination", a->declination_deg, "degrees added to magnetic headings before comparing with the reference");
    cmd->add_option("--title", a->title, "title of the report (default: the file name)");
    add_fit_options(*cmd, a->fit);
    cmd->add_flag("--json", a->json, "print what was written as one JSON object");
    cmd->callback([a] { run_report(*a); });
}

}  // namespace magcald
