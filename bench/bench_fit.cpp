// Benchmarks of the calibration core (goals: one sample into the accumulator ≤ 30 ns; one ALS
// fit from the accumulator ≤ 50 µs and flat from N = 10² to 10⁶), plus OLS, the sphere fit, the full
// calibrate() (outlier pass, quality, Cramér–Rao) and the coverage grid for comparison.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "fit/calibrator.hpp"
#include "fit/coverage.hpp"
#include "fit/ellipsoid_fit.hpp"
#include "fit/robust_start.hpp"
#include "fit/state_change.hpp"

namespace {

using magcal::Mat3;
using magcal::Vec3;

std::vector<Vec3> samples(int n, std::uint64_t seed = 1) {
    Mat3 a;
    a << 1.0321, 0.0199, -0.0241, -0.0199, 1.0114, -0.0083, -0.0241, -0.0083, 1.0035;
    const Vec3 b(4.29, 44.15, -27.86);
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> g;
    std::vector<Vec3> x;
    x.reserve(n);
    for (int i = 0; i < n; ++i) {
        const Vec3 d = Vec3(g(rng), g(rng), g(rng)).normalized();
        x.push_back(56.0 * a * d + b + 0.39 * Vec3(g(rng), g(rng), g(rng)));
    }
    return x;
}

magcal::MomentAccumulator accumulator(int n) {
    magcal::MomentAccumulator acc(Vec3(4, 44, -28), 56.0);
    for (const auto& p : samples(n)) acc.add(p);
    return acc;
}

void BM_AccumulatorAdd(benchmark::State& state) {
    const auto x = samples(4096);
    magcal::MomentAccumulator acc(Vec3(4, 44, -28), 56.0);
    std::size_t i = 0;
    for (auto _ : state) {
        acc.add(x[i++ & 4095]);
        benchmark::DoNotOptimize(acc);
    }
    state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_AccumulatorAdd);

void fit_bench(benchmark::State& state, magcal::FitMethod method) {
    const auto acc = accumulator(int(state.range(0)));
    for (auto _ : state) {
        auto f = magcal::fit_ellipsoid(acc, method, 56.0);
        benchmark::DoNotOptimize(f);
    }
}
void BM_AlsFit(benchmark::State& state) { fit_bench(state, magcal::FitMethod::als); }
void BM_OlsFit(benchmark::State& state) { fit_bench(state, magcal::FitMethod::ols); }
void BM_SphereFit(benchmark::State& state) { fit_bench(state, magcal::FitMethod::sphere); }
BENCHMARK(BM_AlsFit)->RangeMultiplier(10)->Range(100, 1000000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_OlsFit)->RangeMultiplier(10)->Range(100, 1000000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SphereFit)->Arg(1000)->Unit(benchmark::kMicrosecond);

// The whole offline path: validity filter, accumulation, fit, outlier pass, residuals, coverage, CRB.
void BM_Calibrate(benchmark::State& state) {
    const auto x = samples(int(state.range(0)));
    magcal::CalibratorOptions o;
    o.field_norm_uT = 56.0;
    for (auto _ : state) {
        auto r = magcal::calibrate(x, o);
        benchmark::DoNotOptimize(r);
    }
    state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_Calibrate)->Arg(1000)->Arg(100000)->Unit(benchmark::kMillisecond);

// 3 % of the samples from a second hard-iron state (+30 µT on x), at every 33rd position: the plain
// fit is pulled off, so calibrate() takes the robust start.
std::vector<Vec3> contaminated(int n) {
    auto x = samples(n, 3);
    for (int i = 0; i < n; i += 33) x[std::size_t(i)] += Vec3(30, 0, 0);
    return x;
}

void BM_CalibrateContaminated(benchmark::State& state) {
    const auto x = contaminated(int(state.range(0)));
    magcal::CalibratorOptions o;
    o.field_norm_uT = 56.0;
    for (auto _ : state) {
        auto r = magcal::calibrate(x, o);
        benchmark::DoNotOptimize(r);
    }
    state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_CalibrateContaminated)->Arg(1000)->Arg(100000)->Unit(benchmark::kMillisecond);

// The state-change search alone (one consistent state: the full binary-segmentation cost).
void BM_StateSegments(benchmark::State& state) {
    const auto x = samples(int(state.range(0)));
    for (auto _ : state) {
        auto s = magcal::find_state_segments(x);
        benchmark::DoNotOptimize(s);
    }
}
BENCHMARK(BM_StateSegments)->Arg(5000)->Arg(100000)->Unit(benchmark::kMillisecond);

// The daemon's live refit at its worst (calibration_session.cpp): the plain fit of a sweep's 5000
// retained samples is no ellipsoid (simulated here by always taking the fallback), so the robust start
// on a 400-sample subsample, the fit of its inliers and the re-binning of the coverage run.
void BM_LiveRefitRobust(benchmark::State& state) {
    const auto x = contaminated(int(state.range(0)));
    magcal::MomentAccumulator acc(Vec3(4, 44, -28), 56.0);
    for (const auto& p : x) acc.add(p);
    magcal::RobustStartOptions ro;
    ro.subsample = 400;
    magcal::CoverageGrid grid;
    for (auto _ : state) {
        auto plain = magcal::fit_ellipsoid(acc, magcal::FitMethod::als, 56.0);
        benchmark::DoNotOptimize(plain);
        auto f = magcal::fit_ellipsoid_robust(x, magcal::FitMethod::als, 56.0, ro);
        grid.clear();
        if (f)
            for (const auto& p : x) grid.add(f->correction * (p - f->bias_uT));
        benchmark::DoNotOptimize(grid);
    }
}
BENCHMARK(BM_LiveRefitRobust)->Arg(1000)->Arg(5000)->Unit(benchmark::kMillisecond);

void BM_CoverageAdd(benchmark::State& state) {
    magcal::CoverageGrid::Options o;
    o.subdivisions = int(state.range(0));
    magcal::CoverageGrid grid(o);
    const auto x = samples(4096);
    std::size_t i = 0;
    for (auto _ : state) {
        bool b = grid.add(x[i++ & 4095] - Vec3(4.29, 44.15, -27.86));
        benchmark::DoNotOptimize(b);
    }
}
BENCHMARK(BM_CoverageAdd)->Arg(1)->Arg(2);

}  // namespace
