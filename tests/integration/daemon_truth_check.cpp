// daemon_truth_check: compares the calibrations magcald recovered with the emulation's truth.
//   daemon_truth_check --field-toml EMULATION.toml
//       prints the magcald.conf lines that give the daemon the emulation's reference field
//       ([field] norm_uT = |field_ned_uT|, or the same [location]).
//   daemon_truth_check --compare EMULATION.toml DUMP [BIAS_TOL_uT CORRECTION_TOL]
//       DUMP lines: "name <busctl --json Bias> <busctl --json Correction>". Known answer per sensor:
//       b = the emulation's b_uT, correction = sqrtm((A·Aᵀ)⁻¹) (the symmetric root, als.md §4.1).
//       Exit 0 when every sensor is within |Δb| <= BIAS_TOL (default 0.3 µT) and
//       ‖ΔC‖_F/‖C‖_F <= CORRECTION_TOL (default 0.005), 1 otherwise.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include <Eigen/Eigenvalues>
#include <nlohmann/json.hpp>

#include "emulation/emulation_config.hpp"

namespace {

std::string read_file(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot read " + path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

magcal::emu::EmulationConfig load(const std::string& path) {
    auto cfg = magcal::emu::parse_emulation(read_file(path), path);
    if (!cfg.ok()) throw std::runtime_error(cfg.error().message);
    return cfg.value();
}

magcal::Mat3 symmetric_inverse_root(const magcal::Mat3& A) {
    Eigen::SelfAdjointEigenSolver<magcal::Mat3> es((A * A.transpose()).inverse());
    return es.eigenvectors() * es.eigenvalues().cwiseSqrt().asDiagonal() * es.eigenvectors().transpose();
}

int field_toml(const std::string& path) {
    auto cfg = load(path);
    if (cfg.location) {
        std::printf("[location]\nlat = %.6f\nlon = %.6f\nalt_m = %.1f\n", cfg.location->lat_deg,
                    cfg.location->lon_deg, cfg.location->alt_m);
    } else {
        std::printf("[field]\nnorm_uT = %.6f\n", cfg.field_ned_uT.norm());
    }
    return 0;
}

int compare(const std::string& emu_path, const std::string& dump_path, double bias_tol, double corr_tol) {
    auto cfg = load(emu_path);
    std::ifstream in(dump_path);
    std::string line;
    int checked = 0, bad = 0;
    double worst_b = 0, worst_c = 0;
    std::printf("%-6s %10s %12s\n", "sensor", "|db| uT", "dC/C %");
    while (std::getline(in, line)) {
        std::istringstream ls(line);
        std::string name, bias_js, corr_js;
        ls >> name >> bias_js >> corr_js;
        if (name.empty()) continue;
        const magcal::emu::EmulatedSensor* truth = nullptr;
        for (const auto& bus : cfg.buses)
            for (const auto& s : bus.sensors)
                if (s.name == name) truth = &s;
        if (!truth) {
            std::printf("%-6s not in the emulation\n", name.c_str());
            ++bad;
            continue;
        }
        auto b = nlohmann::json::parse(bias_js).at("data");
        auto c = nlohmann::json::parse(corr_js).at("data");
        if (b.size() != 3 || c.size() != 9) {
            std::printf("%-6s wrong lengths (Bias %zu, Correction %zu)\n", name.c_str(), b.size(), c.size());
            ++bad;
            continue;
        }
        magcal::Vec3 bias(b[0].get<double>(), b[1].get<double>(), b[2].get<double>());
        magcal::Mat3 corr;
        for (int i = 0; i < 9; ++i) corr(i / 3, i % 3) = c[i].get<double>();
        magcal::Mat3 corr_true = symmetric_inverse_root(truth->A);
        double db = (bias - truth->b_uT).norm();
        double dc = (corr - corr_true).norm() / corr_true.norm();
        bool ok = db <= bias_tol && dc <= corr_tol;
        std::printf("%-6s %10.4f %12.4f %s\n", name.c_str(), db, dc * 100, ok ? "ok" : "OUT OF TOLERANCE");
        worst_b = std::max(worst_b, db);
        worst_c = std::max(worst_c, dc);
        ++checked;
        if (!ok) ++bad;
    }
    std::printf("checked %d sensors: worst |db| = %.4f uT (tol %.3f), worst dC/C = %.4f %% (tol %.3f %%)\n", checked,
                worst_b, bias_tol, worst_c * 100, corr_tol * 100);
    return (bad == 0 && checked > 0) ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
    try {
        std::string mode = argc > 1 ? argv[1] : "";
        if (mode == "--field-toml" && argc == 3) return field_toml(argv[2]);
        if (mode == "--compare" && (argc == 4 || argc == 6))
            return compare(argv[2], argv[3], argc == 6 ? std::stod(argv[4]) : 0.3,
                           argc == 6 ? std::stod(argv[5]) : 0.005);
        std::cerr << "usage: daemon_truth_check --field-toml EMU | --compare EMU DUMP [BIAS_TOL CORR_TOL]\n";
        return 2;
    } catch (const std::exception& e) {
        std::cerr << "daemon_truth_check: " << e.what() << '\n';
        return 2;
    }
}
