// Known answers: the paper's three configurations (Tables 2–4 as truth, σ = 0.37/0.39/0.39 µT),
// simulated by emu::simulate with HMC5843 quantisation (1300 counts/G), N = 3000 uniform attitudes and
// a smooth 120 s sweep: recovered b within 0.1 µT, correction within 0.3% (Frobenius) of
// sqrtm((AAᵀ)⁻¹), σ̂ within 5% of σ (quantisation adds q²/12, q = 0.077 µT: +0.1%), verdict good.
#include <gtest/gtest.h>

#include "emulation/simulator.hpp"
#include "fit/calibrator.hpp"
#include "fit_test_support.hpp"
#include "model/error_model.hpp"

namespace magcal {
namespace {

struct Case {
    const char* name;
    emu::SensorTruth (*truth)();
};

void check_configuration(const Case& c, emu::Orientations orientations, int samples, std::uint64_t seed) {
    SCOPED_TRACE(c.name);
    const emu::SensorTruth truth = c.truth();
    emu::SimOptions o;
    o.samples = samples;
    o.seed = seed;
    o.orientations = orientations;
    o.counts_per_gauss = 1300.0;
    const auto sim = emu::simulate(o, truth);
    std::vector<Vec3> raw;
    for (const auto& s : sim)
        if (!s.overflow) raw.push_back(s.raw_uT);
    ASSERT_EQ(raw.size(), sim.size());  // no overflow at gain 1 for these biases

    CalibratorOptions opt;
    opt.field_norm_uT = o.field_ned_uT.norm();
    const auto rep = calibrate(raw, opt);
    ASSERT_TRUE(rep.fitted);
    const double b_err = (rep.bias_uT - truth.b_uT).norm();
    const double c_err = test::rel_frobenius(rep.correction, symmetric_correction(truth.A));
    const double s_err = rep.sigma_uT / truth.noise_uT - 1.0;
    std::printf("%-6s %-7s N=%d: |db| %.4f uT, correction %.4f%%, sigma %.4f (truth %.2f), coverage %.2f, %s\n",
                c.name, orientations == emu::Orientations::uniform ? "uniform" : "sweep", samples, b_err,
                100 * c_err, rep.sigma_uT, truth.noise_uT, rep.coverage, std::string(to_string(rep.verdict)).c_str());
    EXPECT_LT(b_err, 0.1);
    EXPECT_LT(c_err, 0.003);
    EXPECT_LT(std::abs(s_err), 0.05);
    EXPECT_EQ(rep.verdict, Verdict::good) << ::testing::PrintToString(rep.reason_codes());
}

const Case kCases[] = {{"void", emu::paper_void}, {"screw", emu::paper_screw}, {"nut", emu::paper_nut}};

TEST(PaperConfigurations, UniformAttitudes) {
    for (const auto& c : kCases) check_configuration(c, emu::Orientations::uniform, 3000, 11);
}

TEST(PaperConfigurations, SmoothSweep) {
    for (const auto& c : kCases) check_configuration(c, emu::Orientations::smooth, 6000, 12);
}

TEST(PaperConfigurations, TruthIsThePrintedTables) {
    // Known answers: Table 3 (screw) b = (4.29, 44.15, −27.86), σ = 0.39; Table 2 σ = 0.37.
    EXPECT_LT((emu::paper_screw().b_uT - test::table3_b()).norm(), 1e-12);
    EXPECT_LT((emu::paper_screw().A - test::table3_A()).norm(), 1e-12);
    EXPECT_DOUBLE_EQ(emu::paper_screw().noise_uT, 0.39);
    EXPECT_DOUBLE_EQ(emu::paper_void().noise_uT, 0.37);
}

}  // namespace
}  // namespace magcal
