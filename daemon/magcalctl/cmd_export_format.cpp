#include "cmd_export_format.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include "calibration_json.hpp"
#include "commands.hpp"
#include "model/validate.hpp"

namespace magcald {
namespace {

ExportSource& export_source() {
    static ExportSource s;
    return s;
}
ImportSink& import_sink() {
    static ImportSink s;
    return s;
}

struct ExportArgs {
    std::vector<std::string> sensors;
    std::string format = "json";
    std::string from;
    std::string out;
    bool json = false;  // shorthand for --format json
};

struct ImportArgs {
    std::string file;
    std::vector<std::string> names;
    bool dry_run = false;
    bool force = false;
    bool json = false;
};

[[noreturn]] void fail(const char* cmd, const std::string& message) {
    std::cerr << "magcalctl " << cmd << ": " << message << "\n";
    throw CLI::RuntimeError(1);
}

std::vector<magcal::SensorCalibration> pick(std::vector<magcal::SensorCalibration> all,
                                            const std::vector<std::string>& names, const std::string& where) {
    if (names.empty()) return all;
    std::vector<magcal::SensorCalibration> out;
    for (const std::string& n : names) {
        auto it = std::find_if(all.begin(), all.end(), [&](const auto& c) { return c.sensor == n; });
        if (it == all.end()) {
            std::string have;
            for (const auto& c : all) have += (have.empty() ? "" : ", ") + (c.sensor.empty() ? "(unnamed)" : magcal::escaped_name(c.sensor));
            fail("export", "no sensor '" + magcal::escaped_name(n) + "' in " + where + " (it has: " + have + ")");
        }
        out.push_back(*it);
    }
    return out;
}

void run_export(ExportArgs a) {
    if (a.json) {
        if (a.format != "json") fail("export", "--json and --format " + a.format + " contradict each other");
        a.format = "json";
    }
    std::vector<magcal::SensorCalibration> cals;
    if (!a.from.empty()) {
        auto read = read_calibration_file(a.from);
        if (!read) fail("export", read.error().message);
        // The daemon's rules on what leaves too: a name that is no sensor name is never written into a file.
        if (auto st = check_calibrations(*read, a.from); !st) fail("export", st.error().message);
        cals = pick(std::move(read.value()), a.sensors, a.from);
    } else if (export_source()) {
        auto got = export_source()(a.sensors);
        if (!got) fail("export", got.error().message);
        cals = std::move(got.value());
    } else {
        fail("export", "give --from FILE (this magcalctl has no daemon connection)");
    }
    auto text = format_calibrations(a.format, cals);
    if (!text) fail("export", text.error().message);
    if (a.out.empty()) {
        std::cout << *text;
        if (!text->empty() && text->back() != '\n') std::cout << "\n";
        return;
    }
    std::ofstream out(a.out, std::ios::binary | std::ios::trunc);
    out << *text << (text->empty() || text->back() != '\n' ? "\n" : "");
    out.close();
    if (!out) fail("export", a.out + ": cannot write");
}

std::string describe(const magcal::SensorCalibration& s) {
    const auto& c = s.calibration;
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "sensor %s\n  bias_uT      %10.4f %10.4f %10.4f\n  correction   %10.6f %10.6f %10.6f\n"
                  "               %10.6f %10.6f %10.6f\n               %10.6f %10.6f %10.6f\n"
                  "  field_norm   %.4f uT   sigma %.4f uT\n",
                  s.sensor.empty() ? "(unnamed)" : magcal::escaped_name(s.sensor).c_str(), c.bias_uT.x(), c.bias_uT.y(), c.bias_uT.z(),
                  c.correction(0, 0), c.correction(0, 1), c.correction(0, 2), c.correction(1, 0), c.correction(1, 1),
                  c.correction(1, 2), c.correction(2, 0), c.correction(2, 1), c.correction(2, 2), c.field_norm_uT,
                  c.sigma_uT);
    return buf;
}

void run_import(const ImportArgs& a) {
    auto read = read_calibration_file(a.file);
    if (!read) fail("import", read.error().message);
    std::vector<magcal::SensorCalibration> cals = std::move(read.value());
    if (!a.names.empty()) {
        if (a.names.size() != cals.size())
            fail("import", a.file + " holds " + std::to_string(cals.size()) + " calibration(s) but " +
                               std::to_string(a.names.size()) + " --sensor name(s) were given");
        for (std::size_t i = 0; i < cals.size(); ++i) cals[i].sensor = a.names[i];
    }
    // The daemon's own checks: the name rule always; magcal::validate_import here when nothing will be sent
    // (--dry-run, no daemon connection, an unnamed calibration), else by the daemon itself (ImportCalibration
    // calls it and answers InvalidArgument with the same words).
    const bool send = import_sink() && !a.dry_run;
    const bool unnamed = std::any_of(cals.begin(), cals.end(), [](const auto& c) { return c.sensor.empty(); });
    if (auto st = send && !unnamed ? check_sensor_names(cals, a.file) : check_calibrations(cals, a.file); !st)
        fail("import", st.error().message);
    if (send) {
        for (const auto& c : cals)
            if (c.sensor.empty()) fail("import", a.file + ": a calibration has no sensor name; name them with --sensor");
        std::error_code ec;
        const std::filesystem::path file = std::filesystem::absolute(a.file, ec);
        const std::string source = "magcalctl import " + (ec ? a.file : file.lexically_normal().string());
        if (auto st = import_sink()(cals, source, a.force); !st) fail("import", a.file + ": " + st.error().message);
    }
    // σ̂ 0 is "unknown" to the daemon: the heading then has no accuracy (HeadingAccuracy NaN), and
    // magcald-bridge withholds it. Said on stderr so --json output stays one document.
    for (std::size_t i = 0; i < cals.size(); ++i)
        if (!(cals[i].calibration.sigma_uT > 0))
            std::cerr << "magcalctl import: " << a.file << ": calibration " << i + 1
                      << (cals[i].sensor.empty() ? std::string() : " (sensor " + magcal::escaped_name(cals[i].sensor) + ")")
                      << " has no sigma (σ̂ unknown): its heading accuracy is unknown (HeadingAccuracy NaN, "
                         "magcald-bridge sends no heading); give sigma_uT\n";
    if (a.json) {
        std::cout << calibrations_to_json(cals) << "\n";
        return;
    }
    for (const auto& c : cals) std::cout << describe(c);
    std::cout << (send ? "imported " : "checked ") << cals.size() << " calibration(s) from " << a.file
              << (send ? " into magcald\n" : (import_sink() ? " (dry run: nothing sent)\n" : " (not sent: no daemon connection)\n"));
}

}  // namespace

void set_export_daemon_source(ExportSource source) { export_source() = std::move(source); }
void set_import_daemon_sink(ImportSink sink) { import_sink() = std::move(sink); }

magcal::Result<std::string> format_calibrations(const std::string& format,
                                                const std::vector<magcal::SensorCalibration>& calibrations) {
    if (format == "json") return calibrations_to_json(calibrations);
    auto f = magcal::parse_export_format(format);
    if (!f) return magcal::Result<std::string>::fail("bad_format", "unknown format '" + format + "' (json|matlab|ardupilot|px4)");
    return magcal::export_text(*f, calibrations);
}

void register_export_command(CLI::App& app) {
    auto a = std::make_shared<ExportArgs>();
    CLI::App* cmd = app.add_subcommand("export", "print calibrations as JSON or in MATLAB/ArduPilot/PX4 conventions");
    cmd->add_option("sensors", a->sensors, "sensors to export (default: all)");
    cmd->add_option("--format", a->format, "json (default), matlab, ardupilot or px4; each states its convention")
        ->check(CLI::IsMember({"json", "matlab", "ardupilot", "px4"}));
    cmd->add_option("--from", a->from, "read the calibrations from FILE (JSON, fit --json output, or another format) instead of the daemon");
    cmd->add_option("--out", a->out, "write to FILE instead of standard output");
    cmd->add_flag("--json", a->json, "the same as --format json");
    cmd->callback([a] { run_export(*a); });
}

void register_import_command(CLI::App& app) {
    auto a = std::make_shared<ImportArgs>();
    CLI::App* cmd = app.add_subcommand("import", "read calibrations (JSON, MATLAB, ArduPilot, PX4), check them and hand them to magcald");
    cmd->add_option("file", a->file, "calibration file")->required();
    cmd->add_option("--sensor", a->names, "name the calibrations in the file's order (repeat)");
    cmd->add_flag("--dry-run", a->dry_run, "only read and check, send nothing to the daemon");
    cmd->add_flag("--force", a->force, "let the daemon apply a calibration it judges poor");
    cmd->add_flag("--json", a->json, "print what was read as magcald JSON");
    cmd->callback([a] { run_import(*a); });
}

}  // namespace magcald
