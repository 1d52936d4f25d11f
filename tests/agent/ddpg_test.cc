#include "agent/ddpg.h"

#include <cmath>

#include <gtest/gtest.h>

#include "test_util.h"

namespace armtwin::agent {
namespace {

// A toy control problem: a point x in [−1, 1] moved by the action,
// x' = x + 0.2 a, rewarded −|x'|. The optimal policy pushes towards 0.
struct Toy {
  float x = 0.0f;
  float Step(float a) {
    x = std::clamp(x + 0.2f * a, -1.0f, 1.0f);
    return -std::abs(x);
  }
};

// Mean |x| after 10 greedy steps from 20 fixed starts.
double GreedyError(DdpgAgent& agent, Rng& rng) {
  double total = 0.0;
  for (int i = 0; i < 20; ++i) {
    Toy toy;
    toy.x = -0.95f + 0.1f * static_cast<float>(i);
    for (int k = 0; k < 10; ++k) {
      const Vector s = Vector::Constant(1, toy.x);
      toy.Step(agent.Act(s, false, rng)(0));
    }
    total += std::abs(toy.x);
  }
  return total / 20.0;
}

double TrainToy(bool td3, int n_step, double* before) {
  DdpgConfig config;
  config.hidden = {32, 32};
  config.gamma = 0.9;
  config.actor_lr = 1e-3;
  config.critic_lr = 1e-3;
  config.rho = 0.01;
  config.batch_size = 64;
  config.buffer_size = 10000;
  config.warmup_steps = 200;
  config.noise = NoiseKind::kGaussian;
  config.noise_sigma = 0.3;
  config.td3 = td3;
  config.n_step = n_step;
  Rng rng(7);
  DdpgAgent agent(1, 1, Vector::Constant(1, 1.0f), config, rng);
  *before = GreedyError(agent, rng);
  for (int episode = 0; episode < 60; ++episode) {
    Toy toy;
    toy.x = static_cast<float>(rng.Uniform(-1.0, 1.0));
    agent.BeginEpisode();
    for (int k = 0; k < 25; ++k) {
      const Vector s = Vector::Constant(1, toy.x);
      const Vector a = agent.Act(s, true, rng);
      const float r = toy.Step(a(0));
      agent.Observe(s, a, r, Vector::Constant(1, toy.x), false, k == 24);
      agent.Train(rng);
    }
  }
  return GreedyError(agent, rng);
}

TEST(DdpgTest, LearnsTheToyProblem) {
  double before = 0.0;
  const double after = TrainToy(false, 1, &before);
  std::printf("DDPG toy: mean |x| %.3f untrained -> %.3f trained\n", before, after);
  // Untrained the policy is ~0 and leaves |x| ≈ 0.5; trained it drives
  // every start close to 0 (observed 0.03).
  EXPECT_GT(before, 0.4);
  EXPECT_LT(after, 0.15);
}

TEST(DdpgTest, Td3AndNStepLearnItToo) {
  double before = 0.0;
  const double td3 = TrainToy(true, 1, &before);
  const double nstep = TrainToy(false, 3, &before);
  std::printf("TD3 toy: %.3f, 3-step DDPG toy: %.3f\n", td3, nstep);
  EXPECT_LT(td3, 0.15);
  EXPECT_LT(nstep, 0.15);
}

TEST(DdpgTest, SameSeedSameTraining) {
  auto run = [] {
    DdpgConfig config;
    config.warmup_steps = 64;
    config.actor_lr = 1e-3;
    config.td3 = true;
    Rng rng(3);
    DdpgAgent agent(2, 1, Vector::Constant(1, 0.5f), config, rng);
    for (int k = 0; k < 300; ++k) {
      const Vector s = Vector::Constant(2, static_cast<float>(std::sin(0.1 * k)));
      const Vector a = agent.Act(s, true, rng);
      agent.Observe(s, a, -std::abs(a(0)), s, false, false);
      agent.Train(rng);
    }
    return agent.actor().params();
  };
  const Vector a = run(), b = run();
  EXPECT_EQ(a, b);
}

TEST(DdpgTest, RandomStepsSpanTheWholeActionBoxThenThePolicyActs) {
  DdpgConfig config;
  config.random_steps = 500;
  config.noise_sigma = 0.0;  // after the random steps: the policy alone
  Rng rng(5);
  const Vector scale = Vector{{0.5f, 2.0f}};
  DdpgAgent agent(1, 2, scale, config, rng);
  const Vector s = Vector::Constant(1, 0.3f);
  Vector lo = scale, hi = -scale;
  for (int k = 0; k < 500; ++k) {
    const Vector a = agent.Act(s, true, rng);
    lo = lo.cwiseMin(a);
    hi = hi.cwiseMax(a);
    agent.Observe(s, a, 0.0, s, false, false);
  }
  // Uniform over the box: 500 draws come within 2 % of both ends.
  EXPECT_TRUE((hi.array() <= scale.array()).all() && (lo.array() >= -scale.array()).all());
  EXPECT_TRUE((hi.array() > 0.96f * scale.array()).all()) << hi.transpose();
  EXPECT_TRUE((lo.array() < -0.96f * scale.array()).all()) << lo.transpose();
  // Once the buffer holds random_steps transitions the policy acts (with
  // σ = 0, exactly the actor's output).
  EXPECT_EQ(agent.Act(s, true, rng), agent.actor().Forward(s));
  config.random_steps = -1;
  EXPECT_TRUE(testing::Contains(testing::InvalidArgumentMessage([&] { Validate(config, "pair1"); }),
                                "pair1.random_steps"));
}

TEST(DdpgTest, NStepReturnsAreDiscountedSums) {
  DdpgConfig config;
  config.n_step = 3;
  config.gamma = 0.5;
  config.warmup_steps = 1000;
  Rng rng(1);
  DdpgAgent agent(1, 1, Vector::Constant(1, 1.0f), config, rng);
  agent.BeginEpisode();
  for (int k = 0; k < 5; ++k) {
    const Vector s = Vector::Constant(1, static_cast<float>(k));
    agent.Observe(s, Vector::Zero(1), 1.0, Vector::Constant(1, static_cast<float>(k + 1)), false, k == 4);
  }
  // 5 transitions: three full 3-step returns 1 + 0.5 + 0.25 bootstrapped
  // from the state 3 steps on, then the end flushes 2-step and 1-step ones,
  // bootstrapped with γ² and γ from the last state.
  const auto& st = agent.buffer().storage();
  ASSERT_EQ(agent.buffer().size(), 5);
  EXPECT_FLOAT_EQ(st.rewards(0), 1.75f);
  EXPECT_FLOAT_EQ(st.discounts(0), 0.125f);
  EXPECT_FLOAT_EQ(st.rewards(3), 1.5f);
  EXPECT_FLOAT_EQ(st.discounts(3), 0.25f);
  EXPECT_FLOAT_EQ(st.rewards(4), 1.0f);
  EXPECT_FLOAT_EQ(st.discounts(4), 0.5f);
  EXPECT_FLOAT_EQ(st.next_states(0, 0), 3.0f);
  EXPECT_FLOAT_EQ(st.next_states(0, 2), 5.0f);
  EXPECT_FLOAT_EQ(st.next_states(0, 3), 5.0f);
}

TEST(DdpgTest, BadConfigNamesTheKey) {
  DdpgConfig config;
  config.gamma = 1.5;
  try {
    Validate(config, "pair1");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("pair1.gamma"), std::string::npos);
  }
  config = DdpgConfig{};
  config.noise = static_cast<NoiseKind>(7);  // no such kind
  EXPECT_THROW(Validate(config, "pair2"), std::invalid_argument);
  config = DdpgConfig{};
  config.reward_scale = 0.0;
  EXPECT_TRUE(testing::Contains(testing::InvalidArgumentMessage([&] { Validate(config, "pair2"); }),
                                "pair2.reward_scale"));
}

}  // namespace
}  // namespace armtwin::agent
