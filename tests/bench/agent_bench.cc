// One DDPG (and TD3) update of one actor-critic pair: critic, actor and
// target updates, 2 x 64 layers, at minibatch 64, 100 and 256, the state and
// action sizes of pair 1 (6 -> 2, the paper's s1 and tau1). The anchor on
// this kind of machine: RLtools (OpenBLAS, fast-math) critic 68 us + actor
// 56 us at minibatch 100; the goal is a whole update <= 100 us on one core.
//
// BM_KeepRound: what a DDS training pays per round of episodes to be able
// to undo it when its twin is lost (agent/train/training_run.cc, RoundMark): the
// trainer's state saved (SaveTrainerState, configs/default.yaml's networks)
// and both replay buffers marked. Compare it with the updates of one
// episode: ~2000 steps x 2 pairs x BM_DdpgUpdate at minibatch 100.
//
//   build/bin/agent_bench [--benchmark_repetitions=3]

#include <benchmark/benchmark.h>

#include "agent/train/checkpoint.h"
#include "agent/rl/ddpg.h"
#include "agent/task/environment.h"
#include "agent/train/trainer.h"
#include "agent/train/training_config.h"

namespace armtwin::agent {
namespace {

void Fill(DdpgAgent& agent, Rng& rng, int state_size) {
  for (int k = 0; k < 5000; ++k) {
    Vector s(state_size), s2(state_size), a(2);
    for (int i = 0; i < state_size; ++i) {
      s(i) = static_cast<float>(rng.Normal());
      s2(i) = static_cast<float>(rng.Normal());
    }
    a << static_cast<float>(rng.Uniform(-1, 1)), static_cast<float>(rng.Uniform(-1, 1));
    agent.Observe(s, a, -static_cast<double>(s.norm()), s2, false, false);
  }
}

void BM_DdpgUpdate(benchmark::State& state) {
  DdpgConfig config;
  config.batch_size = static_cast<int>(state.range(0));
  config.buffer_size = 10000;
  config.td3 = state.range(1) != 0;
  config.policy_delay = 1;  // TD3 here: an actor update every time, like DDPG
  Rng rng(1);
  const int state_size = 6;
  DdpgAgent agent(state_size, 2, Vector::Constant(2, 1.0f), config, rng);
  Fill(agent, rng, state_size);
  for (auto _ : state) benchmark::DoNotOptimize(agent.Update(rng));
  state.SetLabel(config.td3 ? "td3" : "ddpg");
}
BENCHMARK(BM_DdpgUpdate)->ArgsProduct({{64, 100, 256}, {0, 1}})->Unit(benchmark::kMicrosecond);

void BM_KeepRound(benchmark::State& state) {
  const TrainingConfig config = LoadTrainingConfig(std::string(ARMTWIN_SOURCE_DIR) + "/configs/default.yaml");
  const sim::ArmModel model;
  InProcessEnvironment env(model, sim::TwinConfig{});
  Trainer trainer(config, model, env);
  for (auto _ : state) {
    benchmark::DoNotOptimize(SaveTrainerState(trainer).size());
    trainer.pair1().buffer().Mark();
    trainer.pair2().buffer().Mark();
  }
  state.SetLabel(std::to_string(SaveTrainerState(trainer).size()) + " bytes");
}
BENCHMARK(BM_KeepRound)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace armtwin::agent

BENCHMARK_MAIN();
