#include "cmd_fit.hpp"

#include <CLI/CLI.hpp>

#include <iostream>
#include <memory>

#include "calibration_json.hpp"
#include "cmd_field.hpp"
#include "commands.hpp"
#include "fit_modes.hpp"
#include "fit_output.hpp"
#include "geo/field_request.hpp"

namespace magcald {
namespace {

// The model field for modes level/heading: --lat/--lon, or --field-norm with --inclination.
magcal::Result<std::optional<ModeField>> mode_field(const FitArgs& args, std::string* warning) {
    if (args.lat_deg && args.lon_deg) {
        magcal::geo::FieldRequest q;
        q.lat_deg = *args.lat_deg;
        q.lon_deg = *args.lon_deg;
        q.height_m = args.alt_m;
        q.date = args.date.empty() ? today_utc() : args.date;
        q.model = args.model;
        q.model_dir = args.model_dir;
        auto f = magcal::geo::compute_field(q);
        if (!f) return f.error();
        if (!f->valid && warning) *warning = f->warning;
        return std::optional<ModeField>(ModeField{f->total_uT(), f->inclination_deg, f->declination_deg});
    }
    if (args.field_norm_uT && args.inclination_deg)
        return std::optional<ModeField>(ModeField{*args.field_norm_uT, *args.inclination_deg, 0.0});
    return std::optional<ModeField>();
}

void run_fit_mode(const FitArgs& args, const magcal::CsvSamples& samples) {
    FitContext ctx{args.file, args.units, ""};
    auto options = calibrator_options(args, &ctx.field_model_warning);  // validates the field arguments
    if (!options) {
        std::cerr << "magcalctl fit: " << options.error().message << "\n";
        throw CLI::RuntimeError(1);
    }
    auto field = mode_field(args, &ctx.field_model_warning);
    if (!field) {
        std::cerr << "magcalctl fit: " << field.error().message << "\n";
        throw CLI::RuntimeError(1);
    }
    auto text = read_text_file(args.file);
    if (!text) {
        std::cerr << text.error().message << "\n";
        throw CLI::RuntimeError(1);
    }
    auto cols = samples.has_header ? read_mode_columns(*text, args.file, samples.xyz.size()) : ModeColumns{};
    if (!cols) {
        std::cerr << cols.error().message << "\n";
        throw CLI::RuntimeError(1);
    }
    const ModeFitOutput out = fit_mode(args.mode, samples, *cols, *field, ctx);
    std::cout << (args.json ? out.json + "\n" : out.text);
    std::cout.flush();
    if (out.rejected) throw CLI::RuntimeError(3);
}

void run_fit(const FitArgs& args) {
    auto samples = load_samples_uT(args.file, args.units, args.columns);
    if (!samples) {
        std::cerr << samples.error().message << "\n";  // "FILE:LINE: what", nothing else
        throw CLI::RuntimeError(1);
    }
    if (args.mode != magcal::CalibrationMode::sphere) return run_fit_mode(args, *samples);
    FitContext ctx{args.file, args.units, ""};
    auto options = calibrator_options(args, &ctx.field_model_warning);
    if (!options) {
        std::cerr << "magcalctl fit: " << options.error().message << "\n";
        throw CLI::RuntimeError(1);
    }
    const magcal::CalibrationReport report = magcal::calibrate(samples->xyz, samples->t, *options);
    std::cout << (args.json ? fit_report_json(report, ctx) + "\n" : fit_report_text(report, ctx));
    std::cout.flush();
    if (report.verdict == magcal::Verdict::rejected) throw CLI::RuntimeError(3);
}

}  // namespace

magcal::Result<double> microtesla_per_unit(const std::string& units) {
    if (units == "uT") return 1.0;
    if (units == "nT") return 1e-3;
    if (units == "G") return 100.0;
    if (units == "mG") return 0.1;
    if (units == "counts") return 1.0;
    return magcal::Result<double>::fail("bad_units", "unknown units '" + units + "' (uT, nT, G, mG or counts)");
}

magcal::Result<magcal::CsvSamples> load_samples_uT(const std::string& file, const std::string& units,
                                                   const std::string& columns) {
    auto scale = microtesla_per_unit(units);
    if (!scale) return scale.error();
    magcal::CsvOptions options;
    options.source = file;
    if (!columns.empty()) {
        auto spec = magcal::parse_column_spec(columns);
        if (!spec) return spec.error();
        options.columns = *spec;
    }
    auto text = read_text_file(file, magcal::kCsvMaxBytes, magcal::kCsvMaxLineBytes);
    if (!text) return text.error();
    auto samples = magcal::read_csv_samples(*text, options);
    if (!samples) return samples.error();
    if (*scale != 1.0)
        for (magcal::Vec3& v : samples->xyz) v *= *scale;
    return samples;
}

magcal::Result<magcal::CalibratorOptions> calibrator_options(const FitArgs& args, std::string* warning) {
    magcal::CalibratorOptions o;
    auto method = magcal::fit_method_from_string(args.method);
    if (!method) return magcal::Result<magcal::CalibratorOptions>::fail("bad_method", "unknown method '" + args.method + "' (als, ols or sphere)");
    o.method = *method;
    o.units_trusted = args.units != "counts";
    o.sensor_range_uT = args.range_uT;
    o.expected_noise_uT = args.noise_uT;
    const bool located = args.lat_deg.has_value() || args.lon_deg.has_value();
    if (located && args.field_norm_uT)
        return magcal::Result<magcal::CalibratorOptions>::fail("bad_arguments", "give either --field-norm or --lat/--lon, not both");
    if (args.field_norm_uT) {
        o.field_norm_uT = *args.field_norm_uT;
        o.field_norm_source = magcal::FieldNormSource::given;
    } else if (located) {
        if (!args.lat_deg || !args.lon_deg)
            return magcal::Result<magcal::CalibratorOptions>::fail("bad_arguments", "--lat and --lon go together");
        magcal::geo::FieldRequest q;
        q.lat_deg = *args.lat_deg;
        q.lon_deg = *args.lon_deg;
        q.height_m = args.alt_m;
        q.date = args.date.empty() ? today_utc() : args.date;
        q.model = args.model;
        q.model_dir = args.model_dir;
        auto field = magcal::geo::compute_field(q);
        if (!field) return field.error();
        if (!field->valid && warning) *warning = field->warning;
        o.field_norm_uT = field->total_uT();
        o.field_norm_source = magcal::FieldNormSource::model;
    }
    return o;
}

void add_fit_options(CLI::App& cmd, FitArgs& a) {
    cmd.add_option("--method", a.method, "als (default: adjusted least squares), ols (ordinary) or sphere (hard iron only)")
        ->check(CLI::IsMember({"als", "ols", "sphere"}));
    cmd.add_option("--field-norm", a.field_norm_uT, "reference field magnitude Hm in uT (default: estimated from the data)")
        ->check(CLI::PositiveNumber);
    cmd.add_option("--units", a.units, "units of the samples in the file: uT (default), nT, G, mG, or counts (an arbitrary scale: the field norm is not checked against the data)")
        ->check(CLI::IsMember({"uT", "nT", "G", "mG", "counts"}));
    cmd.add_option("--range-uT", a.range_uT, "the sensor's measurement range per axis, uT (+-R): a fit whose field would saturate it is rejected (implausible_bias)")
        ->check(CLI::PositiveNumber);
    cmd.add_option("--noise-uT", a.noise_uT, "the sensor's expected noise per axis, uT: noise_too_high beyond 2.5x, and the noise floor of the state-change test")
        ->check(CLI::PositiveNumber);
    cmd.add_option("--columns", a.columns, "x,y,z columns as I,J,K: 1-based numbers or header names (default: x,y,z or mx,my,mz, else the first three numeric)");
    cmd.add_option("--lat", a.lat_deg, "latitude (degrees) for Hm from the geomagnetic model")->check(CLI::Range(-90.0, 90.0));
    cmd.add_option("--lon", a.lon_deg, "longitude (degrees) for Hm from the geomagnetic model")->check(CLI::Range(-360.0, 360.0));
    cmd.add_option("--alt", a.alt_m, "height above the WGS-84 ellipsoid in metres (with --lat/--lon; default 0)");
    cmd.add_option("--date", a.date, "YYYY-MM-DD or decimal year for the model (default: today, UTC)");
    cmd.add_option("--model", a.model, "geomagnetic model: wmm2025 (default) or igrf14");
    cmd.add_option("--model-dir", a.model_dir, "directory holding the model files (default: search the installed data)");
}

void register_fit_command(CLI::App& app) {
    auto a = std::make_shared<FitArgs>();
    CLI::App* cmd = app.add_subcommand("fit", "calibrate recorded samples (CSV) offline: bias, correction, noise, verdict");
    cmd->add_option("file", a->file, "CSV of raw samples: header optional, # comments, columns x,y,z or mx,my,mz")->required();
    add_fit_options(*cmd, *a);
    cmd->add_flag("--json", a->json, "print one JSON object (the keys of the fit report) instead of text");
    cmd->add_option_function<std::string>(
           "--mode", [a](const std::string& name) { a->mode = *magcal::parse_calibration_mode(name); },
           "sphere (default: a full sweep), level (full turns about the vertical) or heading (holds at the "
           "headings of a heading_deg column)")
        ->check(CLI::IsMember({"sphere", "level", "heading"}));
    cmd->add_option("--inclination", a->inclination_deg,
                    "model inclination in degrees (positive down), with --field-norm, for modes level and heading")
        ->check(CLI::Range(-90.0, 90.0));
    cmd->footer("Exit codes: 0 good or poor, 3 rejected (output still printed), 1 bad file or arguments.");
    cmd->callback([a] { run_fit(*a); });
}

}  // namespace magcald
