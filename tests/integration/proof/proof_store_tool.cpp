// Calibration files for the daemon kill test, written and checked with core's Store (daemon/core/store.hpp).
//   proof_store_tool seed STATE_DIR CONFIG_DIR each configured sensor gets a file with a current calibration
//                                             and two earlier ones (three Store::save calls), its identity
//                                             taken from its config file, as the daemon would write it
//   proof_store_tool toggled REF_DIR OUT_DIR  OUT_DIR/<name>.json = REF after Store::rollback(name, 1)
//   proof_store_tool check STATE_DIR REF_DIR TOGGLED_DIR
//        every REF_DIR/<name>.json must exist in STATE_DIR, parse (parse_calibration_file) and be
//        byte-identical to the REF (old) or the TOGGLED (new) version; no *.corrupt-* file may exist.
//        Prints "old N new M tmp T" and exits 1 on any other state.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "core/config.hpp"
#include "core/store.hpp"

namespace fs = std::filesystem;
using namespace magcald;

namespace {

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

CalibrationRecord record(const SensorConfig& c, int k) {
    CalibrationRecord r;
    r.calibration.bias_uT = magcal::Vec3(1.0 * k, 2.0 - k, 3.0 + 0.5 * k);
    r.calibration.correction << 1.0 + 0.01 * k, 0.002, 0.0, 0.002, 0.99, 0.001, 0.0, 0.001, 1.01;
    r.calibration.field_norm_uT = 55.12;
    r.calibration.sigma_uT = 0.39;
    Provenance& p = r.provenance;
    p.time_utc = "2026-12-12T1" + std::to_string(k) + ":00:00Z";
    p.time_unix_s = 1796990400 + 3600 * k;
    p.lat_deg = 51.08;
    p.lon_deg = -114.13;
    p.alt_m = 1100;
    p.model = "wmm2025";
    p.field_norm_source = "model";
    p.field_norm_uT = 55.12;
    p.declination_deg = 13.3;
    p.samples = 1000;
    p.used_samples = 990;
    p.verdict = "good";
    p.sigma_uT = 0.39;
    p.residual_rms_uT = 0.4;
    p.coverage = 0.9;
    p.conditioning = 0.1;
    p.software_version = "0.1.0";
    p.sensor = {c.name, c.device, c.chip, c.mux ? c.mux->address : -1, c.mux ? c.mux->channel : -1, c.address, c.gain};
    return r;
}

}  // namespace

int main(int argc, char** argv) {
    std::string cmd = argc > 1 ? argv[1] : "";
    if (cmd == "seed" && argc == 4) {
        Store store(argv[2]);
        ConfigLoad load = load_config(argv[3]);
        if (!load.ok()) {
            std::fprintf(stderr, "%s", load.summary().c_str());
            return 1;
        }
        for (const SensorConfig& c : load.config.sensors)
            for (int k = 1; k <= 3; ++k)
                if (auto s = store.save(c.name, record(c, k)); !s) {
                    std::fprintf(stderr, "seed %s: %s\n", c.name.c_str(), s.error().message.c_str());
                    return 1;
                }
        return 0;
    }
    if (cmd == "toggled" && argc == 4) {
        fs::create_directories(argv[3]);
        for (auto& e : fs::directory_iterator(argv[2])) {
            if (e.path().extension() != ".json") continue;
            fs::copy_file(e.path(), fs::path(argv[3]) / e.path().filename(), fs::copy_options::overwrite_existing);
            if (auto r = Store(argv[3]).rollback(e.path().stem().string(), 1); !r) {
                std::fprintf(stderr, "rollback %s: %s\n", e.path().c_str(), r.error().message.c_str());
                return 1;
            }
        }
        return 0;
    }
    if (cmd == "check" && argc == 5) {
        int old_n = 0, new_n = 0, tmp = 0, bad = 0;
        for (auto& e : fs::directory_iterator(argv[2])) {
            std::string n = e.path().filename().string();
            if (n.find(".corrupt") != std::string::npos) { std::printf("corrupt file: %s\n", n.c_str()); ++bad; }
            if (n.find(".tmp-") != std::string::npos) ++tmp;
        }
        for (auto& e : fs::directory_iterator(argv[3])) {
            if (e.path().extension() != ".json") continue;
            const fs::path now = fs::path(argv[2]) / e.path().filename();
            if (!fs::exists(now)) { std::printf("missing: %s\n", now.c_str()); ++bad; continue; }
            std::string text = slurp(now);
            if (!parse_calibration_file(text)) { std::printf("does not parse: %s\n", now.c_str()); ++bad; continue; }
            if (text == slurp(e.path())) ++old_n;
            else if (text == slurp(fs::path(argv[4]) / e.path().filename())) ++new_n;
            else { std::printf("neither old nor new: %s (%zu bytes)\n", now.c_str(), text.size()); ++bad; }
        }
        std::printf("old %d new %d tmp %d\n", old_n, new_n, tmp);
        return bad ? 1 : 0;
    }
    std::fprintf(stderr, "usage: %s seed DIR CONFIG_DIR | toggled REF OUT | check DIR REF TOGGLED\n", argv[0]);
    return 2;
}
