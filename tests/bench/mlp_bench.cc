// Benchmarks of the DDPG networks' hot path: the batched Mlp forward pass,
// forward + backward to the parameter gradient (the critic update), and
// forward + backward to the input gradient only (∂Q/∂a for the actor
// update), for a critic {8, 64, 64, 1} and an actor {6, 64, 64, 2} at
// minibatch 64, 100 and 256. The counter GFLOP/s counts 2 flops per
// multiply-add of the matrix products.
//
//   build/bin/mlp_bench [--benchmark_repetitions=5]

#include <vector>

#include <benchmark/benchmark.h>

#include "agent/rl/mlp.h"
#include "agent/rl/rng.h"

namespace armtwin::agent {
namespace {

// Network id (benchmark argument 0) → layer sizes and output.
struct Network {
  std::vector<int> sizes;
  OutputActivation output;
};
const Network kNetworks[] = {
    {{8, 64, 64, 1}, OutputActivation::kLinear},  // critic: (state, action) → Q
    {{6, 64, 64, 2}, OutputActivation::kTanh},    // actor: state → action
};

enum class Pass { kForward, kForwardBackward, kForwardBackwardInput };

// Multiply-adds of the matrix products of one pass over a batch. With
// P = Σ_l n_l n_{l+1} B (one product per layer): the forward pass costs P,
// the parameter gradient δ·aᵀ another P, and the back-propagation Wᵀ·δ P
// minus the first layer's share unless the input gradient is wanted.
double MultiplyAdds(const std::vector<int>& sizes, long batch, Pass pass) {
  double per_pass = 0.0, first_layer = 0.0;
  for (std::size_t l = 0; l + 1 < sizes.size(); ++l) {
    const double layer = static_cast<double>(sizes[l]) * sizes[l + 1] * static_cast<double>(batch);
    per_pass += layer;
    if (l == 0) first_layer = layer;
  }
  switch (pass) {
    case Pass::kForward: return per_pass;
    case Pass::kForwardBackward: return 3.0 * per_pass - first_layer;
    case Pass::kForwardBackwardInput: return 2.0 * per_pass;
  }
  return per_pass;
}

void Run(benchmark::State& state, Pass pass) {
  const Network& network = kNetworks[state.range(0)];
  const long batch = state.range(1);
  Rng rng(7);
  Mlp mlp(network.sizes, network.output, Vector::Ones(network.sizes.back()), rng);
  Matrix X(mlp.input_size(), batch), dY(mlp.output_size(), batch);
  for (Eigen::Index i = 0; i < X.size(); ++i) X(i) = static_cast<float>(rng.Normal());
  for (Eigen::Index i = 0; i < dY.size(); ++i) dY(i) = static_cast<float>(rng.Normal());
  MlpWorkspace ws;
  Vector grad;
  Matrix dX;
  for (auto _ : state) {
    const Matrix& Y = mlp.Forward(X, &ws);
    benchmark::DoNotOptimize(Y.data());
    if (pass == Pass::kForwardBackward) {
      mlp.Backward(ws, dY, &grad, nullptr);
      benchmark::DoNotOptimize(grad.data());
    } else if (pass == Pass::kForwardBackwardInput) {
      mlp.Backward(ws, dY, nullptr, &dX);
      benchmark::DoNotOptimize(dX.data());
    }
    benchmark::ClobberMemory();
  }
  const double flops = 2.0 * MultiplyAdds(network.sizes, batch, pass);
  state.counters["GFLOP/s"] =
      benchmark::Counter(flops * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
  state.SetItemsProcessed(state.iterations() * batch);
}

void BM_Forward(benchmark::State& state) { Run(state, Pass::kForward); }
void BM_ForwardBackward(benchmark::State& state) { Run(state, Pass::kForwardBackward); }
void BM_ForwardBackwardInput(benchmark::State& state) { Run(state, Pass::kForwardBackwardInput); }

// Args: {network id, batch}.
void Shapes(benchmark::internal::Benchmark* b) {
  b->ArgNames({"net", "batch"});
  for (long net : {0, 1}) {
    for (long batch : {64, 100, 256}) b->Args({net, batch});
  }
}
BENCHMARK(BM_Forward)->Apply(Shapes);
BENCHMARK(BM_ForwardBackward)->Apply(Shapes);
BENCHMARK(BM_ForwardBackwardInput)->Apply(Shapes);

}  // namespace
}  // namespace armtwin::agent

BENCHMARK_MAIN();
