#include "cmd_field.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <memory>

namespace magcald {
namespace {

struct FieldArgs {
    magcal::geo::FieldRequest request;
    bool json = false;
};

int run_field(FieldArgs& args) {
    if (args.request.date.empty()) args.request.date = today_utc();
    auto field = magcal::geo::compute_field(args.request);
    if (!field) {
        std::cerr << "magcalctl field: " << field.error().message << "\n";
        return 1;
    }
    if (args.json)
        std::cout << field_to_json(args.request, field.value()) << "\n";
    else
        std::cout << field_to_text(args.request, field.value());
    if (!field->valid && !args.json) std::cerr << "magcalctl field: warning: " << field->warning << "\n";
    return 0;
}

}  // namespace

std::string today_utc() {
    const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
    std::tm tm{};
    gmtime_r(&now, &tm);
    char buf[16];
    std::strftime(buf, sizeof buf, "%Y-%m-%d", &tm);
    return buf;
}

std::string field_to_json(const magcal::geo::FieldRequest& q, const magcal::geo::GeomagneticField& f) {
    nlohmann::ordered_json j;
    j["total_nT"] = f.total_nT;
    j["horizontal_nT"] = f.horizontal_nT;
    j["north_nT"] = f.north_nT;
    j["east_nT"] = f.east_nT;
    j["down_nT"] = f.down_nT;
    j["declination_deg"] = f.declination_deg;
    j["inclination_deg"] = f.inclination_deg;
    j["model"] = f.model;
    j["valid"] = f.valid;
    if (!f.valid) j["warning"] = f.warning;
    j["model_dir"] = f.model_dir;
    j["decimal_year"] = f.decimal_year;
    j["lat_deg"] = q.lat_deg;
    j["lon_deg"] = q.lon_deg;
    j["alt_m"] = q.height_m;
    return j.dump(2);
}

std::string field_to_text(const magcal::geo::FieldRequest& q, const magcal::geo::GeomagneticField& f) {
    char buf[2048];
    std::snprintf(buf, sizeof buf,
                  "model         %s (%s), date %.4f\n"
                  "position      lat %.6f, lon %.6f, alt %.1f m (WGS-84)\n"
                  "total F       %10.1f nT  (Hm = %.3f uT)\n"
                  "horizontal H  %10.1f nT\n"
                  "north X       %10.1f nT\n"
                  "east Y        %10.1f nT\n"
                  "down Z        %10.1f nT  (positive down)\n"
                  "declination D %10.2f deg (positive east)\n"
                  "inclination I %10.2f deg (positive down)\n"
                  "valid         %s\n",
                  f.model.c_str(), f.model_dir.c_str(), f.decimal_year, q.lat_deg, q.lon_deg, q.height_m, f.total_nT, f.total_nT * 1e-3,
                  f.horizontal_nT, f.north_nT, f.east_nT, f.down_nT, f.declination_deg, f.inclination_deg,
                  f.valid ? "yes" : ("NO: " + f.warning).c_str());
    return buf;
}

void register_field_command(CLI::App& app) {
    auto args = std::make_shared<FieldArgs>();
    CLI::App* cmd = app.add_subcommand("field", "Earth's magnetic field from the geomagnetic model (offline)");
    cmd->add_option("--lat", args->request.lat_deg, "geodetic latitude, degrees (north positive)")
        ->required()
        ->check(CLI::Range(-90.0, 90.0));
    cmd->add_option("--lon", args->request.lon_deg, "longitude, degrees (east positive)")
        ->required()
        ->check(CLI::Range(-360.0, 360.0));
    cmd->add_option("--alt", args->request.height_m, "height above the WGS-84 ellipsoid, metres (default 0)");
    cmd->add_option("--date", args->request.date, "YYYY-MM-DD or decimal year (default: today, UTC)");
    cmd->add_option("--model", args->request.model, "model name: wmm2025 (default) or igrf14");
    cmd->add_option("--model-dir", args->request.model_dir,
                    "directory holding NAME.wmm and NAME.wmm.cof (default: search the installed data, "
                    "$GEOGRAPHICLIB_MAGNETIC_PATH first)");
    cmd->add_flag("--json", args->json, "print one JSON object");
    cmd->callback([args] {
        const int rc = run_field(*args);
        if (rc != 0) throw CLI::RuntimeError(rc);
    });
}

}  // namespace magcald
