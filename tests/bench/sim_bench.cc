// Benchmarks of the twin's hot path. Prints Google Benchmark's table, then
// the twin's overhead over raw ODE as a ratio measured in the same run:
// one control period of OdeTwin (all its ODE steps, the torques applied at
// each, and the readout) against the same number of bare dWorldStep calls
// on the same world. Goal: ≤ 1.3×.
//
//   build/bin/sim_bench [--benchmark_repetitions=5]

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <string>

#include <benchmark/benchmark.h>
#include <ode/ode.h>

#include "sim/arm_dynamics.h"
#include "sim/ode_twin.h"

namespace armtwin::sim {
namespace {

const Vector3 kStart(0.3, 0.4, -0.9);

// A holding torque plus a small wobble: the arm stays near kStart, so the
// benchmark measures ordinary motion, never a runaway state.
TwinInput InputAt(const ArmModel& model, long k) {
  TwinInput input;
  input.torque = GravityTorque(model, kStart) + Vector3(1e-4, 0.01, 0.002) * std::sin(0.05 * static_cast<double>(k));
  return input;
}

void BM_OdeTwinControlPeriod(benchmark::State& state) {
  OdeTwin twin;
  twin.Reset(kStart, Vector3::Zero());
  long k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(twin.Step(InputAt(twin.model(), k)));
    if (++k % 2000 == 0) twin.Reset(kStart, Vector3::Zero());
  }
  state.counters["ode_steps"] = twin.config().Substeps();
}
BENCHMARK(BM_OdeTwinControlPeriod);

void BM_OdeTwinControlPeriodWithWrench(benchmark::State& state) {
  OdeTwin twin;
  twin.Reset(kStart, Vector3::Zero());
  long k = 0;
  for (auto _ : state) {
    TwinInput input = InputAt(twin.model(), k);
    input.wrench_WE(5) = 0.001;
    benchmark::DoNotOptimize(twin.Step(input));
    if (++k % 2000 == 0) twin.Reset(kStart, Vector3::Zero());
  }
}
BENCHMARK(BM_OdeTwinControlPeriodWithWrench);

void BM_RawWorldStepsPerControlPeriod(benchmark::State& state) {
  OdeTwin twin;
  twin.Reset(kStart, Vector3::Zero());
  const int substeps = twin.config().Substeps();
  const double h = twin.config().ode_step;
  long k = 0;
  for (auto _ : state) {
    for (int s = 0; s < substeps; ++s) dWorldStep(twin.world(), h);
    if (++k % 2000 == 0) twin.Reset(kStart, Vector3::Zero());
  }
  state.counters["ode_steps"] = substeps;
}
BENCHMARK(BM_RawWorldStepsPerControlPeriod);

void BM_AnalyticForwardDynamics(benchmark::State& state) {
  const ArmModel model;
  Vector3 q = kStart, qd(0.1, -0.2, 0.3);
  const Vector3 tau(0.0, 0.3, 0.05);
  for (auto _ : state) {
    benchmark::DoNotOptimize(ForwardDynamics(model, q, qd, tau));
    q(0) += 1e-9;  // defeat hoisting
  }
}
BENCHMARK(BM_AnalyticForwardDynamics);

// Passes everything to the console and keeps, per benchmark, the fastest
// repetition's real time (the least disturbed by the shared machine).
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      if (run.run_type != Run::RT_Iteration || run.error_occurred) continue;
      auto [it, inserted] = best_ns_.emplace(run.run_name.function_name, std::numeric_limits<double>::max());
      it->second = std::min(it->second, run.GetAdjustedRealTime());
    }
  }
  double Best(const std::string& name) const {
    const auto it = best_ns_.find(name);
    return it == best_ns_.end() ? std::nan("") : it->second;
  }

 private:
  std::map<std::string, double> best_ns_;
};

}  // namespace
}  // namespace armtwin::sim

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  armtwin::sim::RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  const double twin = reporter.Best("BM_OdeTwinControlPeriod");
  const double raw = reporter.Best("BM_RawWorldStepsPerControlPeriod");
  if (std::isfinite(twin) && std::isfinite(raw)) {
    std::printf("\ncontrol period: OdeTwin %.2f us, raw dWorldStep x%d %.2f us, ratio %.3f (goal <= 1.3)\n",
                twin / 1e3, armtwin::sim::TwinConfig{}.Substeps(), raw / 1e3, twin / raw);
  }
  benchmark::Shutdown();
  return 0;
}
