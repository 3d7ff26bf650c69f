// Prints the accuracy table of BENCHMARKS.md: the paper's three configurations (Tables 2–4 as truth,
// HMC5843 quantisation at gain 1) and a high-noise case, ALS against OLS. Per row, medians over TRIALS
// seeded trials of: ‖b̂ − b‖, the correction's Frobenius error against sqrtm((AAᵀ)⁻¹) (the recoverable
// truth, als.md §4.3), σ̂, and the level-turn heading RMS error of a single sensor after calibration:
// on a noisy turn (dominated by per-sample noise, σ/H ≈ 1.35° at H = 17 µT), on a noise-free turn (the
// calibration's own error, which includes the rotation a magnitude-only fit cannot see: 1.116° for
// Table 3's non-symmetric A, als.md §4.3) and on a noise-free turn in the recoverable frame.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "emulation/simulator.hpp"
#include "emulation/trajectory.hpp"
#include "fit/calibrator.hpp"
#include "heading/heading.hpp"
#include "model/error_model.hpp"

namespace {

using namespace magcal;

constexpr int kTrials = 25;
constexpr int kSweepSamples = 3000;

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? NAN : v[v.size() / 2];
}

// RMS heading error over a full level turn; `frame` rotates the calibrated vector first (identity, or
// the polar factor U of A to compare in the recoverable frame).
double heading_rms(const Calibration& cal, const emu::SensorTruth& truth, const Mat3& frame, std::uint64_t seed) {
    emu::SimOptions turn;
    turn.samples = 720;
    turn.rate_hz = 10.0;
    turn.rate_dps = 5.0;  // 720 samples at 10 Hz and 5 °/s: one full turn
    turn.orientations = emu::Orientations::yaw_only;
    turn.counts_per_gauss = 1300;
    turn.seed = seed;
    const double declination = std::atan2(turn.field_ned_uT.y(), turn.field_ned_uT.x()) * 180.0 / M_PI;
    double sum = 0;
    int n = 0;
    for (const auto& s : emu::simulate(turn, truth)) {
        if (s.overflow) continue;
        const double yaw = emu::quat_to_rpy_deg(s.attitude).z();
        const double h = magnetic_heading_level(frame * cal.apply(s.raw_uT));
        const double e = magcal::wrap_180(h - (yaw - declination));
        sum += e * e;
        ++n;
    }
    return std::sqrt(sum / std::max(n, 1));
}

struct Row {
    std::string name;
    emu::SensorTruth truth;
};

void run_row(const Row& row, FitMethod method) {
    std::vector<double> db, dc, sig, hd, hd_clean, hd_rec;
    emu::SensorTruth clean = row.truth;
    clean.noise_uT = 0.0;  // a noise-free turn shows the heading error the calibration itself leaves
    const Mat3 p_inv = symmetric_correction(row.truth.A);
    // U = P⁻¹A: the rotation the symmetric root leaves in the calibrated field (als.md §4.3).
    const Mat3 u = p_inv * row.truth.A;
    const double hm = emu::SimOptions{}.field_ned_uT.norm();
    for (int k = 0; k < kTrials; ++k) {
        emu::SimOptions o;
        o.samples = kSweepSamples;
        o.orientations = emu::Orientations::uniform;
        o.counts_per_gauss = 1300;
        o.seed = 1000 + static_cast<std::uint64_t>(k);
        std::vector<Vec3> raw;
        for (const auto& s : emu::simulate(o, row.truth))
            if (!s.overflow) raw.push_back(s.raw_uT);
        CalibratorOptions opt;
        opt.method = method;
        opt.field_norm_uT = hm;
        opt.compute_uncertainty = false;
        const CalibrationReport r = calibrate(raw, opt);
        if (!r.fitted) continue;
        db.push_back((r.bias_uT - row.truth.b_uT).norm());
        dc.push_back((r.correction - p_inv).norm() / p_inv.norm() * 100.0);
        sig.push_back(r.sigma_uT);
        hd.push_back(heading_rms(r.calibration(), row.truth, Mat3::Identity(), 5000 + k));
        hd_clean.push_back(heading_rms(r.calibration(), clean, Mat3::Identity(), 5000 + k));
        hd_rec.push_back(heading_rms(r.calibration(), clean, u.transpose(), 5000 + k));
    }
    std::printf("| %s | %s | %.4f | %.3f | %.3f | %.2f | %.3f | %.3f |\n", row.name.c_str(),
                std::string(to_string(method)).c_str(), median(db), median(dc), median(sig), median(hd),
                median(hd_clean), median(hd_rec));
}

}  // namespace

int main() {
    std::vector<Row> rows{{"void (Table 2), σ 0.37", emu::paper_void()},
                          {"screw (Table 3), σ 0.39", emu::paper_screw()},
                          {"nut (Table 4), σ 0.39", emu::paper_nut()}};
    Row noisy{"screw, σ 5 µT (high noise)", emu::paper_screw()};
    noisy.truth.noise_uT = 5.0;
    rows.push_back(noisy);
    std::printf("accuracy_table: %d trials per row, N = %d uniform attitudes, HMC5843 quantisation (1300 counts/G), Hm given;\n"
                "heading: one sensor, level full turn, 720 samples; medians over trials\n\n",
                kTrials, kSweepSamples);
    std::printf("| case | method | ‖Δb‖ µT | correction err %% | σ̂ µT | heading RMS °, noisy turn | "
                "heading RMS °, noise-free turn | same, recoverable frame |\n");
    std::printf("|---|---|---|---|---|---|---|---|\n");
    for (const Row& row : rows)
        for (FitMethod m : {FitMethod::als, FitMethod::ols}) run_row(row, m);
    return 0;
}
