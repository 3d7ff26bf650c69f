#include "fit_output.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>

namespace magcald {
namespace {

using ojson = nlohmann::ordered_json;

// NaN/inf become null (JSON has no NaN); nlohmann would do so too, but say it explicitly.
ojson number(double v) { return std::isfinite(v) ? ojson(v) : ojson(nullptr); }

ojson vec3(const magcal::Vec3& v) { return ojson::array({number(v.x()), number(v.y()), number(v.z())}); }

ojson mat3(const magcal::Mat3& m) {
    ojson rows = ojson::array();
    for (int r = 0; r < 3; ++r) rows.push_back(ojson::array({number(m(r, 0)), number(m(r, 1)), number(m(r, 2))}));
    return rows;
}

std::string line(const char* format, double a) {
    char buf[160];
    std::snprintf(buf, sizeof buf, format, a);
    return buf;
}

}  // namespace

std::string fit_report_json(const magcal::CalibrationReport& r, const FitContext& ctx) {
    ojson j;
    j["method"] = std::string(magcal::to_string(r.method));
    j["samples"] = r.samples;
    j["used_samples"] = r.used_samples;
    j["field_norm_uT"] = number(r.field_norm_uT);
    j["field_norm_source"] = std::string(to_string(r.field_norm_source));
    j["bias_uT"] = vec3(r.bias_uT);
    j["correction"] = mat3(r.correction);
    j["distortion"] = mat3(r.distortion);
    j["sigma_uT"] = number(r.sigma_uT);
    j["residual_rms_uT"] = number(r.residual_rms_uT);
    j["coverage"] = number(r.coverage);
    j["verdict"] = std::string(magcal::to_string(r.verdict));
    j["reasons"] = r.reason_codes();
    ojson segments = ojson::array();
    for (const magcal::FitSegment& s : r.segments) {
        ojson one;
        if (r.times_given) one["start"] = number(s.start), one["end"] = number(s.end);
        else one["start"] = s.first, one["end"] = s.last;
        one["samples"] = s.samples;
        one["used"] = s.used;
        segments.push_back(std::move(one));
    }
    j["segments"] = segments;

    j["file"] = ctx.file;
    j["units"] = ctx.units;
    j["convention"] = "h = correction * (raw - bias_uT); column vectors; uT; correction = A^-1, distortion = A, row-major";
    ojson details = ojson::array();
    for (const magcal::Reason& reason : r.reasons)
        details.push_back({{"code", reason.code}, {"severity", std::string(magcal::to_string(reason.severity))},
                           {"sentence", reason.sentence}});
    j["reason_details"] = details;
    j["invalid_samples"] = r.invalid_samples;
    j["outliers_removed"] = r.outliers_removed;
    j["raw_residual_rms_uT"] = number(r.raw_residual_rms_uT);
    j["raw_norm_rel_spread"] = number(r.raw_norm_rel_spread);
    j["calibrated_norm_rel_spread"] = number(r.calibrated_norm_rel_spread);
    j["conditioning"] = number(r.conditioning);
    j["sigma_dof_corrected_uT"] = number(r.sigma_dof_corrected_uT);
    ojson missing = ojson::array();
    for (const magcal::MissingRegion& m : r.missing_regions) missing.push_back(m.phrase);
    j["missing_regions"] = missing;
    j["bias_rms_bound_uT"] = number(r.bias_rms_bound_uT);
    j["correction_rel_rms_bound"] = number(r.correction_rel_rms_bound);
    if (!ctx.field_model_warning.empty()) j["field_model_warning"] = ctx.field_model_warning;
    return j.dump(2);
}

std::string fit_report_text(const magcal::CalibrationReport& r, const FitContext& ctx) {
    std::string out;
    char buf[256];
    std::snprintf(buf, sizeof buf, "%s: %lld samples, %lld used (%lld invalid, %lld outliers removed), method %s\n",
                  ctx.file.c_str(), static_cast<long long>(r.samples), static_cast<long long>(r.used_samples),
                  static_cast<long long>(r.invalid_samples), static_cast<long long>(r.outliers_removed),
                  std::string(magcal::to_string(r.method)).c_str());
    out += buf;
    if (r.fitted) {
        std::snprintf(buf, sizeof buf, "field norm Hm     %.3f uT (%s)\n", r.field_norm_uT, std::string(to_string(r.field_norm_source)).c_str());
        out += buf;
        if (!ctx.field_model_warning.empty()) out += "                  warning: " + ctx.field_model_warning + "\n";
        std::snprintf(buf, sizeof buf, "bias b            %9.3f %9.3f %9.3f uT\n", r.bias_uT.x(), r.bias_uT.y(), r.bias_uT.z());
        out += buf;
        out += "correction A^-1   (h = A^-1 (raw - b))\n";
        for (int k = 0; k < 3; ++k) {
            std::snprintf(buf, sizeof buf, "                  %9.5f %9.5f %9.5f\n", r.correction(k, 0), r.correction(k, 1),
                          r.correction(k, 2));
            out += buf;
        }
        out += line("noise sigma       %.3f uT\n", r.sigma_uT);
        std::snprintf(buf, sizeof buf,
                      "field-norm error  before %.3f uT RMS (spread %.2f%%), after %.3f uT RMS (spread %.2f%%)\n",
                      r.raw_residual_rms_uT, 100 * r.raw_norm_rel_spread, r.residual_rms_uT,
                      100 * r.calibrated_norm_rel_spread);
        out += buf;
        out += line("coverage          %.0f%% of the sphere\n", 100 * r.coverage);
    } else {
        out += "no calibration could be computed\n";
    }
    if (r.segments.size() > 1) {
        out += "segments          (distortion states, in recording order)\n";
        for (const magcal::FitSegment& s : r.segments) {
            if (r.times_given) std::snprintf(buf, sizeof buf, "                  %10.3f s to %10.3f s", s.start, s.end);
            else std::snprintf(buf, sizeof buf, "                  sample %lld to %lld", static_cast<long long>(s.first), static_cast<long long>(s.last));
            out += buf;
            out += " (" + std::to_string(s.samples) + " samples)" + (s.used ? " used\n" : "\n");
        }
    }
    out += "verdict           " + std::string(magcal::to_string(r.verdict)) + "\n";
    for (const magcal::Reason& reason : r.reasons)
        out += "  - " + reason.sentence + " [" + reason.code + ", " + std::string(magcal::to_string(reason.severity)) + "]\n";
    return out;
}

}  // namespace magcald
