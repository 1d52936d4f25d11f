#include "agent/rl/ddpg.h"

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
      agent.Train(rng, 1);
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
      agent.Train(rng, 1);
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

// A state that flips sign every step, s' = −s, and a reward for following
// it, −|a − 0.5 s|: the best policy alternates its action. Returns
// |π(1) − π(−1)| after training with the given smoothness λ.
double AlternationAfterTraining(double smoothness) {
  DdpgConfig config;
  config.hidden = {16, 16};
  config.actor_lr = 1e-3;
  config.critic_lr = 1e-3;
  config.warmup_steps = 64;
  config.noise = NoiseKind::kGaussian;
  config.noise_sigma = 0.3;
  config.gamma = 0.5;
  config.smoothness = smoothness;
  Rng rng(11);
  DdpgAgent agent(1, 1, Vector::Constant(1, 1.0f), config, rng);
  float x = 1.0f;
  for (int k = 0; k < 3000; ++k) {
    const Vector s = Vector::Constant(1, x);
    const Vector a = agent.Act(s, true, rng);
    agent.Observe(s, a, -std::abs(a(0) - 0.5f * x), Vector::Constant(1, -x), false, false);
    agent.Train(rng, 1);
    x = -x;
  }
  return std::abs(agent.Act(Vector::Constant(1, 1.0f), false, rng)(0) -
                  agent.Act(Vector::Constant(1, -1.0f), false, rng)(0));
}

TEST(DdpgTest, SmoothnessDampsAnAlternatingPolicy) {
  const double free = AlternationAfterTraining(0.0);
  const double smooth = AlternationAfterTraining(5.0);
  std::printf("alternation |pi(1) - pi(-1)|: %.3f free, %.3f with smoothness 5\n", free, smooth);
  // Unregularised it learns to alternate (the optimum is 1.0 apart); the
  // charge on π(s) − π(s′) holds the two actions together.
  EXPECT_GT(free, 0.6);
  EXPECT_LT(smooth, 0.5 * free);
}

TEST(DdpgTest, TheActorSeesOnlyItsRows) {
  DdpgConfig config;
  config.warmup_steps = 32;
  config.batch_size = 32;
  config.actor_lr = 1e-3;
  config.smoothness = 1.0;
  Rng rng(2);
  DdpgAgent agent(3, 1, Vector::Constant(1, 1.0f), config, rng, {0, 2});
  EXPECT_EQ(agent.actor().input_size(), 2);
  EXPECT_EQ(agent.critic(0).input_size(), 4);  // the whole state and the action
  for (int k = 0; k < 200; ++k) {
    const float x = static_cast<float>(std::sin(0.3 * k));
    const Vector s{{x, 10.0f * x, -x}};
    const Vector a = agent.Act(s, true, rng);
    agent.Observe(s, a, -std::abs(a(0) - x), s, false, false);
    agent.Train(rng, 1);
  }
  // Row 1 is hidden from the actor: changing it changes nothing.
  const Vector s{{0.2f, -3.0f, 0.4f}}, t{{0.2f, 7.0f, 0.4f}};
  EXPECT_EQ(agent.Act(s, false, rng), agent.Act(t, false, rng));
  EXPECT_EQ(agent.Act(s, false, rng), agent.actor().Forward(Vector{{0.2f, 0.4f}}));
  EXPECT_TRUE(testing::Contains(
      testing::InvalidArgumentMessage([&] { DdpgAgent bad(3, 1, Vector::Constant(1, 1.0f), config, rng, {0, 3}); }),
      "actor input row 3"));
}

// A bandit whose best action is −0.8·e, whatever the context c: state
// [e, c], anchor [e → 0, c kept].
TEST(DdpgTest, AnchoredActorIsZeroOnTheReferenceAndLearnsItsCorrection) {
  DdpgConfig config;
  config.gamma = 0.0;
  config.warmup_steps = 64;
  config.batch_size = 64;
  config.actor_lr = 1e-3;
  config.critic_lr = 1e-3;
  config.noise = NoiseKind::kGaussian;
  config.noise_sigma = 0.3;
  config.smoothness = 0.1;
  config.anchor = true;
  Rng rng(4);
  DdpgAgent agent(2, 1, Vector::Constant(1, 1.0f), config, rng, {}, {-1, 1});
  const auto on_reference = [&](float c) { return agent.Act(Vector{{0.0f, c}}, false, rng)(0); };
  // Untrained, π(s) − π(s̄) is already exactly zero on the reference.
  EXPECT_EQ(on_reference(0.7f), 0.0f);
  const double before = std::abs(agent.Act(Vector{{0.5f, 0.3f}}, false, rng)(0) + 0.4);
  for (int k = 0; k < 3000; ++k) {
    const Vector s{{static_cast<float>(rng.Uniform(-1.0, 1.0)), static_cast<float>(rng.Uniform(-1.0, 1.0))}};
    const Vector a = agent.Act(s, true, rng);
    agent.Observe(s, a, -std::abs(a(0) + 0.8f * s(0)), s, true, true);
    agent.Train(rng, 1);
  }
  for (float c : {-0.9f, 0.0f, 0.6f}) EXPECT_EQ(on_reference(c), 0.0f) << "c " << c;
  const double after = std::abs(agent.Act(Vector{{0.5f, 0.3f}}, false, rng)(0) + 0.4);
  std::printf("anchored bandit: |u(0.5) + 0.4| %.3f untrained, %.3f trained\n", before, after);
  EXPECT_LT(after, 0.15);
  EXPECT_LT(after, 0.5 * before);
  EXPECT_GT(agent.Act(Vector{{-0.5f, -0.6f}}, false, rng)(0), 0.2f);
  EXPECT_TRUE(testing::Contains(
      testing::InvalidArgumentMessage([&] { DdpgAgent bad(2, 1, Vector::Constant(1, 1.0f), config, rng, {}, {-1}); }),
      "anchor: 1 rows for an actor of 2 inputs"));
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
  config.smoothness = -1.0;
  EXPECT_TRUE(testing::Contains(testing::InvalidArgumentMessage([&] { Validate(config, "pair1"); }),
                                "pair1.smoothness"));
  config = DdpgConfig{};
  config.reward_scale = 0.0;
  EXPECT_TRUE(testing::Contains(testing::InvalidArgumentMessage([&] { Validate(config, "pair2"); }),
                                "pair2.reward_scale"));
}

}  // namespace
}  // namespace armtwin::agent
