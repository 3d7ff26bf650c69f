// The report's HTML page: a summary table per sensor and its figures inline. No scripts, no links out.
#include <cmath>
#include <cstdio>

#include "report/report.hpp"
#include "report/svg.hpp"

namespace magcal::report {
namespace {

constexpr const char* kStyle = R"(
body{font:14px/1.45 sans-serif;margin:24px auto;max-width:1100px;color:#222;padding:0 16px}
h1{font-size:22px;margin:0 0 4px} h2{font-size:18px;border-bottom:1px solid #ccc;padding-bottom:4px;margin-top:36px}
h3{font-size:15px;margin:22px 0 6px} table{border-collapse:collapse;margin:8px 0}
td,th{border:1px solid #ddd;padding:3px 8px;text-align:left;vertical-align:top} th{background:#f4f4f4}
td.num{text-align:right;font-family:monospace} .verdict{display:inline-block;padding:2px 10px;border-radius:10px;color:#fff;font-weight:bold}
.good{background:#2e8b57} .poor{background:#d4a017} .rejected{background:#b22222} .none{background:#888}
figure{margin:10px 0 24px} figcaption{color:#555;font-size:13px;max-width:900px} svg{max-width:100%;height:auto}
.matrix td{font-family:monospace;text-align:right;border:none;padding:1px 8px}
)";

std::string matrix_html(const Mat3& m) {
    std::string s = "<table class=\"matrix\">";
    for (int r = 0; r < 3; ++r) {
        s += "<tr>";
        for (int c = 0; c < 3; ++c) s += "<td>" + fmt(m(r, c), 5) + "</td>";
        s += "</tr>";
    }
    return s + "</table>";
}

std::string row(std::string_view key, std::string_view value_html) {
    return "<tr><th>" + xml_escape(key) + "</th><td>" + std::string(value_html) + "</td></tr>\n";
}

std::string degrees(double v) { return std::isfinite(v) ? fmt(v, 2) : "–"; }

// The deviation card as a marine user files it: every 15°, before and after; Smith's A–E; the maximum.
std::string deviation_table(const DeviationTable& t) {
    std::string html = "<table class=\"deviation\">\n<tr><th>heading (°)</th><th>deviation before (°)</th><th>deviation after (°)</th></tr>\n";
    for (int i = 0; i < kDeviationBins; ++i) {
        char h[8];
        std::snprintf(h, sizeof h, "%03.0f", t.heading_deg[size_t(i)]);
        html += "<tr><td class=\"num\">" + std::string(h) + "</td><td class=\"num\">" + degrees(t.before_deg[size_t(i)]) +
                "</td><td class=\"num\">" + degrees(t.after_deg[size_t(i)]) + "</td></tr>\n";
    }
    html += "</table>\n<table class=\"deviation-coefficients\">\n<tr><th></th><th>A</th><th>B</th><th>C</th><th>D</th><th>E</th><th>max</th></tr>\n";
    for (int which = 0; which < 2; ++which) {
        const auto& c = which == 0 ? t.before_coefficients : t.after_coefficients;
        html += std::string("<tr><th>") + (which == 0 ? "before" : "after") + "</th>";
        for (double v : c.abcde) html += "<td class=\"num\">" + degrees(v) + "</td>";
        html += "<td class=\"num\">" + degrees(which == 0 ? t.max_before_deg : t.max_after_deg) + "</td></tr>\n";
    }
    return html + "</table>\n";
}

std::string sensor_section(const SensorReport& s) {
    const double hm = s.field_norm_uT > 0 ? s.field_norm_uT : s.calibration.field_norm_uT;
    std::vector<Vec3> cal;
    cal.reserve(s.raw_uT.size());
    for (const Vec3& r : s.raw_uT) cal.push_back(s.calibration.apply(r));
    const NormStats before = norm_error_stats(s.raw_uT, hm), after = norm_error_stats(cal, hm);

    std::string html = "<h2>" + xml_escape(s.name) + "</h2>\n";
    const std::string v = s.verdict.empty() ? "none" : s.verdict;
    html += "<p>Verdict: <span class=\"verdict " + xml_escape(v) + "\">" + xml_escape(s.verdict.empty() ? "not judged" : s.verdict) +
            "</span></p>\n";
    if (!s.reasons.empty()) {
        html += "<ul>\n";
        for (const std::string& r : s.reasons) html += "<li>" + xml_escape(r) + "</li>\n";
        html += "</ul>\n";
    }
    html += "<table>\n";
    html += row("samples", std::to_string(s.raw_uT.size()));
    html += row("field norm Hm", fmt(hm, 3) + " µT");
    const Vec3& b = s.calibration.bias_uT;
    html += row("bias b", "(" + fmt(b.x(), 3) + ", " + fmt(b.y(), 3) + ", " + fmt(b.z(), 3) + ") µT");
    html += row("correction A⁻¹ (h = A⁻¹(raw − b))", matrix_html(s.calibration.correction));
    html += row("noise σ̂", fmt(s.calibration.sigma_uT, 3) + " µT");
    html += row("‖h‖ − Hm before", "RMS " + fmt(before.rms, 3) + " µT, mean " + fmt(before.mean, 3) + " µT, range " +
                                       fmt(before.min, 2) + " … " + fmt(before.max, 2) + " µT");
    html += row("‖h‖ − Hm after", "RMS " + fmt(after.rms, 3) + " µT, mean " + fmt(after.mean, 3) + " µT, range " +
                                      fmt(after.min, 2) + " … " + fmt(after.max, 2) + " µT");
    html += row("coverage (equal-area cells)", fmt(100 * equal_area_coverage(cal), 0) + " %");
    for (const auto& [k, val] : s.facts) html += row(k, xml_escape(val));
    html += "</table>\n";

    for (const Figure& f : make_figures(s)) {
        html += "<figure id=\"" + xml_escape(s.name) + "-" + f.name + "\">\n<h3>" + xml_escape(f.title) + "</h3>\n";
        // The standalone SVG document inlines as it is (HTML5 accepts the xmlns attribute).
        html += f.svg;
        html += "<figcaption>" + xml_escape(f.caption) + "</figcaption>\n</figure>\n";
        if (f.name == "deviation") html += deviation_table(*s.deviation);
    }
    return html;
}

}  // namespace

std::string make_html(std::string_view title, std::span<const SensorReport> sensors) {
    std::string html = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" + xml_escape(title) +
                       "</title>\n<style>" + kStyle + "</style>\n</head>\n<body>\n";
    html += "<h1>" + xml_escape(title) + "</h1>\n";
    html += "<p>magcald calibration report: raw magnetometer samples, the fitted calibration h = A⁻¹(raw − b), and how "
            "well the calibrated samples match the reference field norm Hm.</p>\n";
    if (sensors.size() > 1) {
        html += "<table><tr><th>sensor</th><th>verdict</th><th>σ̂ (µT)</th><th>samples</th></tr>\n";
        for (const SensorReport& s : sensors)
            html += "<tr><td><a href=\"#" + xml_escape(s.name) + "-projections\">" + xml_escape(s.name) + "</a></td><td>" +
                    xml_escape(s.verdict) + "</td><td class=\"num\">" + fmt(s.calibration.sigma_uT, 3) +
                    "</td><td class=\"num\">" + std::to_string(s.raw_uT.size()) + "</td></tr>\n";
        html += "</table>\n";
    }
    for (const SensorReport& s : sensors) html += sensor_section(s);
    html += "</body>\n</html>\n";
    return html;
}

}  // namespace magcal::report
