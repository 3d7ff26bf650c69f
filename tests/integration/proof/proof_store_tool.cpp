// Calibration files for the daemon kill test, written and checked with core's Store (daemon/core/store.hpp).
//   proof_store_tool seed STATE_DIR CONFIG_DIR each configured sensor gets a file with a current calibration
//                                             and two earlier ones (three Store::save calls), its identity
//                                             taken from its config file, as the daemon would write it
//   proof_store_tool toggled REF_DIR OUT_DIR  OUT_DIR/<name>.json = REF after Store::rollback(name, 1)
//   proof_store_tool check STATE_DIR REF_DIR TOGGLED_DIR [--swap]
//        every REF_DIR/<name>.json must exist in STATE_DIR, parse (parse_calibration_file) and be
//        byte-identical to the REF (old) or the TOGGLED (new) version; no *.corrupt-* file may exist.
//        Prints "old N new M tmp T" and exits 1 on any other state. --swap, when the check passed: every
//        file found new swaps its REF and TOGGLED versions (the next round's old is this round's new), in
//        one process instead of the 12 cmp and up to 36 cp a shell loop forked per round.
//   proof_store_tool invariant STATE_DIR BEFORE_DIR HISTORY
//        the store invariant after an adversarial case: every file that Store::load trusts parses, no
//        temporary/backup/journal file is left, and each sensor's history is intact against the copy
//        BEFORE_DIR taken before the case: every record (current and history) is still there, except the
//        oldest ones pushed out of a full history (HISTORY entries) by as many new ones. Exit 1 otherwise.
//   proof_store_tool current STATE_DIR
//        per stored file: "NAME BX BY BZ SIGMA" of the calibration on disk in force, "NAME none" without
//        one, "NAME untrusted" / "NAME corrupt" when Store::load refuses it (for the in-force check).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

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
    p.field_norm_source = magcal::FieldNormSource::model;
    p.field_norm_uT = 55.12;
    p.declination_deg = 13.3;
    p.samples = 1000;
    p.used_samples = 990;
    p.verdict = magcal::Verdict::good;
    p.sigma_uT = 0.39;
    p.residual_rms_uT = 0.4;
    p.coverage = 0.9;
    p.conditioning = 0.1;
    p.software_version = "0.1.0";
    p.sensor = {c.name, c.device, c.chip, c.mux ? c.mux->address : -1, c.mux ? c.mux->channel : -1, c.address, c.gain};
    return r;
}

std::vector<std::string> records_of(const SensorFile& f) {
    SensorFile one;
    one.sensor = f.sensor;
    std::vector<std::string> out;
    auto text = [&](const CalibrationRecord& r) {
        one.current = r;
        return serialize_calibration_file(one);
    };
    if (f.current) out.push_back(text(*f.current));
    for (const CalibrationRecord& r : f.history) out.push_back(text(r));
    return out;
}

int invariant(const fs::path& dir, const fs::path& before_dir, int history) {
    int bad = 0, files = 0;
    Store store(dir, history), before_store(before_dir, history);
    for (auto& e : fs::directory_iterator(dir)) {
        const std::string n = e.path().filename().string();
        if (n.find(".tmp-") != std::string::npos || n.find(".bak-") != std::string::npos || n == ".transaction") {
            std::printf("left behind: %s\n", n.c_str());
            ++bad;
        }
        if (e.path().extension() != ".json" || n[0] == '.') continue;
        const std::string sensor = e.path().stem().string();
        auto now = store.load(sensor);
        if (!now && now.error().code == "untrusted") continue;   // never read; checked to be unchanged by the caller
        if (!now) { std::printf("%s: %s\n", n.c_str(), now.error().message.c_str()); ++bad; continue; }
        ++files;
        if (!fs::exists(before_dir / n)) continue;
        auto then = before_store.load(sensor);
        if (!then) continue;
        const auto was = records_of(*then), is = records_of(*now);
        std::size_t missing = 0, first_missing = was.size();
        for (std::size_t i = 0; i < was.size(); ++i)
            if (std::find(is.begin(), is.end(), was[i]) == is.end()) {
                ++missing;
                first_missing = std::min(first_missing, i);
            }
        const std::size_t added = is.size() + missing - was.size();
        const bool trimmed = static_cast<int>(now->history.size()) == history && first_missing + missing == was.size() && missing <= added;
        if (missing > 0 && !trimmed) {
            std::printf("%s: %zu of %zu earlier records lost (history %zu -> %zu)\n", n.c_str(), missing, was.size(), then->history.size(),
                        now->history.size());
            ++bad;
        }
    }
    std::printf("invariant: %d files parse, history intact%s\n", files, bad ? "; VIOLATED" : "");
    return bad ? 1 : 0;
}

int current(const fs::path& dir) {
    Store store(dir);
    for (auto& e : fs::directory_iterator(dir)) {
        const std::string n = e.path().filename().string();
        if (e.path().extension() != ".json" || n[0] == '.') continue;
        auto f = store.load(e.path().stem().string());
        if (!f) std::printf("%s %s\n", e.path().stem().c_str(), f.error().code.c_str());
        else if (!f->current) std::printf("%s none\n", e.path().stem().c_str());
        else {
            const auto& c = f->current->calibration;
            std::printf("%s %.17g %.17g %.17g %.17g\n", e.path().stem().c_str(), c.bias_uT.x(), c.bias_uT.y(), c.bias_uT.z(), c.sigma_uT);
        }
    }
    return 0;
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
    if (cmd == "check" && (argc == 5 || (argc == 6 && std::string(argv[5]) == "--swap"))) {
        int old_n = 0, new_n = 0, tmp = 0, bad = 0;
        std::vector<std::string> now_new;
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
            else if (text == slurp(fs::path(argv[4]) / e.path().filename())) { ++new_n; now_new.push_back(e.path().filename().string()); }
            else { std::printf("neither old nor new: %s (%zu bytes)\n", now.c_str(), text.size()); ++bad; }
        }
        std::printf("old %d new %d tmp %d\n", old_n, new_n, tmp);
        if (bad) return 1;
        if (argc == 6)
            for (const auto& n : now_new) {
                const fs::path ref = fs::path(argv[3]) / n, tog = fs::path(argv[4]) / n, swap = fs::path(argv[3]) / (n + ".swap");
                fs::rename(ref, swap);
                fs::rename(tog, ref);
                fs::rename(swap, tog);
            }
        return 0;
    }
    if (cmd == "invariant" && argc == 5) return invariant(argv[2], argv[3], std::atoi(argv[4]));
    if (cmd == "current" && argc == 3) return current(argv[2]);
    std::fprintf(stderr, "usage: %s seed DIR CONFIG_DIR | toggled REF OUT | check DIR REF TOGGLED [--swap] | invariant DIR BEFORE HISTORY | current DIR\n", argv[0]);
    return 2;
}
