// Run-time consistency (lib/heading/consistency.hpp): one cycle of twelve sensors. The goal is ≤ 1 µs per
// sensor-sample, i.e. ≤ 12 µs a cycle; the per-sensor figure is the "per_sensor" counter.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "heading/consistency.hpp"

using namespace magcal;

static void BM_ConsistencyCycle(benchmark::State& state) {
    const auto n = static_cast<std::size_t>(state.range(0));
    ConsistencyMonitor mon(n);
    std::vector<ConsistencyInput> in(n);
    for (std::size_t i = 0; i < n; ++i) {
        const double a = 0.3 * static_cast<double>(i);
        in[i].field_platform_uT = Vec3(16.5 + 0.2 * std::cos(a), 4.0 + 0.2 * std::sin(a), 52.9);
        in[i].covariance_platform = 0.16 * Mat3::Identity() + 0.01 * Mat3::Ones();
        in[i].valid = true;
    }
    in[n / 2].field_platform_uT += Vec3(15, -20, 0);   // one disturbed sensor: the IRLS does real work
    for (auto _ : state) {
        in[0].field_platform_uT.x() += 1e-9;           // not a constant input
        mon.update(in, 0.1);
        benchmark::DoNotOptimize(mon.result());
    }
    state.counters["per_sensor"] = benchmark::Counter(static_cast<double>(state.iterations() * n),
                                                      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_ConsistencyCycle)->Arg(6)->Arg(12)->Arg(16);
