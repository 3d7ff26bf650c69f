// The daemon's per-cycle heading work (daemon/core/heading_pipeline.hpp) at twelve sensors: the array
// heading alone (ArrayHeadingEstimator::estimate) against the pipeline's estimate, which adds the run-time
// consistency check (inputs copied, ConsistencyMonitor::update, the exclusion flags). The difference is
// what the check costs the sample path; the goal is ≤ 1 µs per sensor-sample ("per_sensor").
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "core/heading_pipeline.hpp"

using namespace magcal;

namespace {

const Vec3 kField(16.5, 4.0, 52.9);

std::vector<ArraySensor> sensors(std::size_t n) {
    ArraySensor a;
    a.calibration.field_norm_uT = kField.norm();
    a.calibration.sigma_uT = 0.4;
    a.quality.samples = 500;
    return std::vector<ArraySensor>(n, a);
}

Vec3 reading(std::size_t i, std::size_t n) {
    const double a = 0.3 * static_cast<double>(i);
    Vec3 v(kField.x() + 0.2 * std::cos(a), kField.y() + 0.2 * std::sin(a), kField.z());
    if (i == n / 2) v += Vec3(15, -20, 0);   // one disturbed sensor: the robust fits do real work
    return v;
}

void per_sensor(benchmark::State& state, std::size_t n) {
    state.counters["per_sensor"] = benchmark::Counter(static_cast<double>(state.iterations() * n),
                                                      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

}  // namespace

static void BM_ArrayHeadingOnly(benchmark::State& state) {
    const auto n = static_cast<std::size_t>(state.range(0));
    ArrayHeadingEstimator est(sensors(n), FieldReference::from_ned(kField));
    std::vector<SensorReading> r(n);
    for (std::size_t i = 0; i < n; ++i) r[i] = {reading(i, n), true};
    ArrayHeading out;
    for (auto _ : state) {
        r[0].field_sensor_uT.x() += 1e-9;
        est.estimate(r, nullptr, out);
        benchmark::DoNotOptimize(out.magnetic_deg);
    }
    per_sensor(state, n);
}
BENCHMARK(BM_ArrayHeadingOnly)->Arg(12);

static void BM_PipelineWithConsistency(benchmark::State& state) {
    const auto n = static_cast<std::size_t>(state.range(0));
    magcald::HeadingPipeline p;
    std::vector<std::uint32_t> keys(n);
    for (std::size_t i = 0; i < n; ++i) keys[i] = static_cast<std::uint32_t>(i + 1);
    p.rebuild(sensors(n), FieldReference::from_ned(kField), keys);
    std::int64_t t = 1'000'000'000;
    for (auto _ : state) {
        for (std::size_t i = 0; i < n; ++i) p.set_reading(i, reading(i, n), true);
        t += 20'000'000;
        p.estimate(std::nullopt, t, t);
        benchmark::DoNotOptimize(p.result().magnetic_deg);
    }
    per_sensor(state, n);
}
BENCHMARK(BM_PipelineWithConsistency)->Arg(12);
