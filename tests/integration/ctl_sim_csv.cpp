// Writes simulated raw samples as CSV for the magcalctl integration tests and the report demo.
//   ctl_sim_csv OUT.csv [--config void|screw|nut] [--samples N] [--seed S] [--orient uniform|smooth|yaw|cap]
//               [--units uT|nT|G] [--quantise] [--headings OUT_HEADINGS.csv]
// Columns: t,x,y,z (t in s). --headings also writes the platform's true attitude with the column names
// of the emulation truth log (emulation/truth_log.hpp): t_s, roll_deg, pitch_deg, yaw_deg in (−180, 180];
// the Earth field is the simulator's default (declination atan2(4.0, 16.5) = 13.63°).
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <string>

#include "emulation/simulator.hpp"
#include "emulation/trajectory.hpp"

namespace {
int usage() {
    std::fprintf(stderr, "usage: ctl_sim_csv OUT.csv [--config void|screw|nut] [--samples N] [--seed S] "
                         "[--orient uniform|smooth|yaw|cap] [--units uT|nT|G] [--quantise] [--headings FILE]\n");
    return 2;
}
}  // namespace

int main(int argc, char** argv) {
    if (argc < 2) return usage();
    const char* out_path = argv[1];
    std::string config = "screw", orient = "uniform", units = "uT", headings;
    magcal::emu::SimOptions o;
    o.samples = 1500;
    o.seed = 7;
    for (int i = 2; i < argc; ++i) {
        const std::string a = argv[i];
        const bool has = i + 1 < argc;
        if (a == "--config" && has) config = argv[++i];
        else if (a == "--samples" && has) o.samples = std::atoi(argv[++i]);
        else if (a == "--seed" && has) o.seed = std::strtoull(argv[++i], nullptr, 10);
        else if (a == "--orient" && has) orient = argv[++i];
        else if (a == "--units" && has) units = argv[++i];
        else if (a == "--headings" && has) headings = argv[++i];
        else if (a == "--quantise") o.counts_per_gauss = 1300.0;
        else return usage();
    }
    magcal::emu::SensorTruth truth = config == "void" ? magcal::emu::paper_void()
                                     : config == "nut" ? magcal::emu::paper_nut()
                                                       : magcal::emu::paper_screw();
    if (orient == "uniform") o.orientations = magcal::emu::Orientations::uniform;
    else if (orient == "smooth") o.orientations = magcal::emu::Orientations::smooth;
    else if (orient == "yaw") o.orientations = magcal::emu::Orientations::yaw_only;
    else if (orient == "cap") o.orientations = magcal::emu::Orientations::cap, o.cap_deg = 20;
    else return usage();
    const double scale = units == "nT" ? 1000.0 : units == "G" ? 0.01 : 1.0;

    const auto samples = magcal::emu::simulate(o, truth);
    std::FILE* f = std::fopen(out_path, "w");
    std::FILE* h = headings.empty() ? nullptr : std::fopen(headings.c_str(), "w");
    if (!f || (!headings.empty() && !h)) {
        std::perror("ctl_sim_csv");
        return 1;
    }
    std::fprintf(f, "# simulated %s configuration (paper Table %s), %d samples, seed %llu, units %s\nt,x,y,z\n",
                 config.c_str(), config == "void" ? "2" : config == "nut" ? "4" : "3", o.samples,
                 static_cast<unsigned long long>(o.seed), units.c_str());
    if (h) std::fprintf(h, "t_s,roll_deg,pitch_deg,yaw_deg\n");
    for (const auto& s : samples) {
        if (s.overflow) continue;
        std::fprintf(f, "%.3f,%.6f,%.6f,%.6f\n", s.t_s, s.raw_uT.x() * scale, s.raw_uT.y() * scale, s.raw_uT.z() * scale);
        if (h) {
            const magcal::Vec3 rpy = magcal::emu::quat_to_rpy_deg(s.attitude);
            std::fprintf(h, "%.3f,%.4f,%.4f,%.4f\n", s.t_s, rpy.x(), rpy.y(), rpy.z());
        }
    }
    std::fclose(f);
    if (h) std::fclose(h);
    return 0;
}
