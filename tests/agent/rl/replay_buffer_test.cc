#include "agent/rl/replay_buffer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "agent/rl/rng.h"
#include "test_util.h"

namespace armtwin::agent {
namespace {

using armtwin::testing::CompareMatrices;

constexpr int kStateSize = 3;
constexpr int kActionSize = 2;
constexpr float kGamma = 0.99f;
constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

// Expects `fn` to throw E whose message contains `needle`.
template <typename E = std::invalid_argument, typename Fn>
void ExpectThrowWith(Fn fn, const std::string& needle) {
  try {
    fn();
    FAIL() << "no exception; expected one mentioning '" << needle << "'";
  } catch (const E& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

// Transition k, every field a distinct exactly representable function of k
// so a stored or sampled column tells which transition it is. Every third
// one is terminal; odd ones carry a 3-step discount, even ones a 1-step one;
// the non-terminal ones stand for episodes that go on or were cut by their
// time limit (p = 0 either way).
struct Transition {
  Vector s = Vector(kStateSize);
  Vector a = Vector(kActionSize);
  float r = 0.0f;
  bool terminal = false;
  Vector s_next = Vector(kStateSize);
  float discount = 0.0f;
};

Transition MakeTransition(int k) {
  const auto x = static_cast<float>(k);
  Transition t;
  t.s << x, x + 0.25f, x + 0.5f;
  t.a << -x, -x - 0.5f;
  t.r = 0.5f * x;
  t.terminal = k % 3 == 0;
  t.s_next = t.s.array() + 1000.0f;
  t.discount = k % 2 == 0 ? kGamma : kGamma * kGamma * kGamma;
  return t;
}

void AddTransition(ReplayBuffer* buffer, int k) {
  const Transition t = MakeTransition(k);
  buffer->Add(t.s, t.a, t.r, t.terminal, t.s_next, t.discount);
}

// A buffer after Add() of transitions 0, 1, ..., count − 1.
ReplayBuffer MakeBuffer(Eigen::Index capacity, int count) {
  ReplayBuffer buffer(capacity, kStateSize, kActionSize);
  for (int k = 0; k < count; ++k) AddTransition(&buffer, k);
  return buffer;
}

// The transition a state column encodes.
int Id(const Eigen::Ref<const Vector>& s) { return static_cast<int>(s(0)); }

::testing::AssertionResult SlotHolds(const ReplayBuffer::Storage& storage, Eigen::Index j, int k) {
  const Transition t = MakeTransition(k);
  const bool ok = storage.states.col(j) == t.s && storage.actions.col(j) == t.a &&
                  storage.rewards(j) == t.r && storage.terminals(j) == (t.terminal ? 1.0f : 0.0f) &&
                  storage.next_states.col(j) == t.s_next && storage.discounts(j) == t.discount;
  if (ok) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "slot " << j << " does not hold transition " << k
                                       << " (its s is " << storage.states.col(j).transpose() << ")";
}

::testing::AssertionResult SameStorage(const ReplayBuffer::Storage& actual,
                                       const ReplayBuffer::Storage& expected) {
  for (const auto& r : {CompareMatrices(actual.states, expected.states, 0.0),
                        CompareMatrices(actual.actions, expected.actions, 0.0),
                        CompareMatrices(actual.rewards, expected.rewards, 0.0),
                        CompareMatrices(actual.terminals, expected.terminals, 0.0),
                        CompareMatrices(actual.next_states, expected.next_states, 0.0),
                        CompareMatrices(actual.discounts, expected.discounts, 0.0)}) {
    if (!r) return r;
  }
  if (actual.head != expected.head || actual.size != expected.size) {
    return ::testing::AssertionFailure() << "head/size " << actual.head << "/" << actual.size
                                         << " vs " << expected.head << "/" << expected.size;
  }
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult SameBatch(const ReplayBuffer::Batch& actual,
                                     const ReplayBuffer::Batch& expected) {
  for (const auto& r :
       {CompareMatrices(actual.s, expected.s, 0.0), CompareMatrices(actual.a, expected.a, 0.0),
        CompareMatrices(actual.s_next, expected.s_next, 0.0),
        CompareMatrices(actual.r, expected.r, 0.0),
        CompareMatrices(actual.not_terminal_discount, expected.not_terminal_discount, 0.0)}) {
    if (!r) return r;
  }
  return ::testing::AssertionSuccess();
}

// Checks that every column of `batch` is one whole stored transition with an
// id in [first, last], and that not_terminal_discount = (1 − p) · d.
void ExpectBatchOfTransitions(const ReplayBuffer::Batch& batch, int first, int last) {
  for (Eigen::Index i = 0; i < batch.s.cols(); ++i) {
    const int k = Id(batch.s.col(i));
    ASSERT_GE(k, first) << "column " << i;
    ASSERT_LE(k, last) << "column " << i;
    const Transition t = MakeTransition(k);
    EXPECT_TRUE(CompareMatrices(batch.s.col(i), t.s, 0.0)) << "column " << i;
    EXPECT_TRUE(CompareMatrices(batch.a.col(i), t.a, 0.0)) << "column " << i;
    EXPECT_TRUE(CompareMatrices(batch.s_next.col(i), t.s_next, 0.0)) << "column " << i;
    EXPECT_EQ(batch.r(i), t.r) << "column " << i;
    EXPECT_EQ(batch.not_terminal_discount(i), t.terminal ? 0.0f : t.discount) << "column " << i;
  }
}

TEST(ReplayBufferTest, ConstructorAllocatesAnEmptyZeroBuffer) {
  const ReplayBuffer buffer(7, kStateSize, kActionSize);
  EXPECT_EQ(buffer.size(), 0);
  EXPECT_EQ(buffer.capacity(), 7);
  EXPECT_EQ(buffer.state_size(), kStateSize);
  EXPECT_EQ(buffer.action_size(), kActionSize);
  EXPECT_EQ(buffer.head(), 0);
  const ReplayBuffer::Storage& storage = buffer.storage();
  EXPECT_TRUE(CompareMatrices(storage.states, Matrix::Zero(kStateSize, 7), 0.0));
  EXPECT_TRUE(CompareMatrices(storage.actions, Matrix::Zero(kActionSize, 7), 0.0));
  EXPECT_TRUE(CompareMatrices(storage.next_states, Matrix::Zero(kStateSize, 7), 0.0));
  EXPECT_TRUE(CompareMatrices(storage.rewards, Vector::Zero(7), 0.0));
  EXPECT_TRUE(CompareMatrices(storage.terminals, Vector::Zero(7), 0.0));
  EXPECT_TRUE(CompareMatrices(storage.discounts, Vector::Zero(7), 0.0));
}

TEST(ReplayBufferTest, ConstructorRejectsNonPositiveSizesNamingThem) {
  ExpectThrowWith([] { ReplayBuffer(0, kStateSize, kActionSize); }, "capacity (0)");
  ExpectThrowWith([] { ReplayBuffer(-4, kStateSize, kActionSize); }, "capacity (-4)");
  ExpectThrowWith([] { ReplayBuffer(5, 0, kActionSize); }, "state_size (0)");
  ExpectThrowWith([] { ReplayBuffer(5, kStateSize, -1); }, "action_size (-1)");
}

TEST(ReplayBufferTest, AddFillsSlotsInOrderUntilFull) {
  ReplayBuffer buffer(4, kStateSize, kActionSize);
  for (int k = 0; k < 4; ++k) {
    AddTransition(&buffer, k);
    EXPECT_EQ(buffer.size(), k + 1);
    EXPECT_EQ(buffer.head(), (k + 1) % 4);
    for (int j = 0; j <= k; ++j) EXPECT_TRUE(SlotHolds(buffer.storage(), j, j));
  }
}

TEST(ReplayBufferTest, AddAcceptsColumnsAndSegmentsOfLargerObjects) {
  ReplayBuffer buffer(2, kStateSize, kActionSize);
  const Transition t = MakeTransition(5);
  Matrix states(kStateSize, 2);
  states << t.s, t.s_next;
  Vector packed(kActionSize + 1);
  packed << 42.0f, t.a;
  buffer.Add(states.col(0), packed.tail(kActionSize), t.r, t.terminal, states.col(1), t.discount);
  EXPECT_TRUE(SlotHolds(buffer.storage(), 0, 5));
}

TEST(ReplayBufferTest, WrapAroundKeepsTheNewestAndOverwritesTheOldestInOrder) {
  constexpr int kCapacity = 5;
  ReplayBuffer buffer(kCapacity, kStateSize, kActionSize);
  for (int k = 0; k < 12; ++k) {
    AddTransition(&buffer, k);
    EXPECT_EQ(buffer.size(), std::min(k + 1, kCapacity));
    EXPECT_EQ(buffer.head(), (k + 1) % kCapacity);
    // The slots hold exactly the newest min(k + 1, 5) transitions: slot j
    // the latest k' ≤ k with k' ≡ j (mod 5), so each Add replaced the oldest.
    for (int j = 0; j < std::min(k + 1, kCapacity); ++j) {
      const int newest_in_slot = k - ((k - j) % kCapacity + kCapacity) % kCapacity;
      EXPECT_TRUE(SlotHolds(buffer.storage(), j, newest_in_slot)) << "after adding " << k;
    }
  }
  // After 12: transitions 7..11; from head() onwards in age order.
  EXPECT_EQ(buffer.size(), kCapacity);
  EXPECT_EQ(buffer.head(), 2);
  for (int age = 0; age < kCapacity; ++age) {
    EXPECT_TRUE(SlotHolds(buffer.storage(), (buffer.head() + age) % kCapacity, 7 + age));
  }
}

TEST(ReplayBufferTest, AddRejectsWrongSizesNamingTheArgument) {
  ReplayBuffer buffer = MakeBuffer(5, 3);
  const ReplayBuffer::Storage before = buffer.storage();
  const Transition t = MakeTransition(9);
  const Vector short_state = Vector::Zero(kStateSize - 1);
  const Vector long_action = Vector::Zero(kActionSize + 1);
  ExpectThrowWith([&] { buffer.Add(short_state, t.a, t.r, false, t.s_next, kGamma); },
                  "s has size 2; expected state_size = 3");
  ExpectThrowWith([&] { buffer.Add(t.s, long_action, t.r, false, t.s_next, kGamma); },
                  "a has size 3; expected action_size = 2");
  ExpectThrowWith([&] { buffer.Add(t.s, t.a, t.r, false, short_state, kGamma); },
                  "s_next has size 2; expected state_size = 3");
  EXPECT_TRUE(SameStorage(buffer.storage(), before));
}

TEST(ReplayBufferTest, AddRejectsNonFiniteValuesAndBadDiscountsNamingTheArgument) {
  ReplayBuffer buffer = MakeBuffer(5, 3);
  const ReplayBuffer::Storage before = buffer.storage();
  const Transition t = MakeTransition(9);
  Vector bad_s = t.s;
  bad_s(1) = kNan;
  Vector bad_a = t.a;
  bad_a(0) = -kInf;
  ExpectThrowWith([&] { buffer.Add(bad_s, t.a, t.r, false, t.s_next, kGamma); },
                  "s has a non-finite entry nan at (1, 0)");
  ExpectThrowWith([&] { buffer.Add(t.s, bad_a, t.r, false, t.s_next, kGamma); },
                  "a has a non-finite entry -inf at (0, 0)");
  ExpectThrowWith([&] { buffer.Add(t.s, t.a, t.r, false, bad_s, kGamma); },
                  "s_next has a non-finite entry");
  ExpectThrowWith([&] { buffer.Add(t.s, t.a, kNan, false, t.s_next, kGamma); },
                  "r (nan) is not finite");
  ExpectThrowWith([&] { buffer.Add(t.s, t.a, kInf, false, t.s_next, kGamma); },
                  "r (inf) is not finite");
  ExpectThrowWith([&] { buffer.Add(t.s, t.a, t.r, false, t.s_next, kNan); },
                  "discount (nan) must be in [0, 1]");
  ExpectThrowWith([&] { buffer.Add(t.s, t.a, t.r, false, t.s_next, -0.25f); },
                  "discount (-0.25) must be in [0, 1]");
  ExpectThrowWith([&] { buffer.Add(t.s, t.a, t.r, false, t.s_next, 1.5f); },
                  "discount (1.5) must be in [0, 1]");
  EXPECT_TRUE(SameStorage(buffer.storage(), before));
  // The ends of the range are accepted.
  buffer.Add(t.s, t.a, t.r, true, t.s_next, 0.0f);
  buffer.Add(t.s, t.a, t.r, false, t.s_next, 1.0f);
  EXPECT_EQ(buffer.size(), 5);
}

TEST(ReplayBufferTest, SampleReturnsOnlyWholeStoredTransitions) {
  const ReplayBuffer buffer = MakeBuffer(5, 12);  // holds 7..11
  Rng rng(11);
  ReplayBuffer::Batch batch;
  buffer.Sample(500, rng, &batch);
  ASSERT_EQ(batch.s.rows(), kStateSize);
  ASSERT_EQ(batch.s.cols(), 500);
  ASSERT_EQ(batch.a.rows(), kActionSize);
  ASSERT_EQ(batch.a.cols(), 500);
  ASSERT_EQ(batch.s_next.rows(), kStateSize);
  ASSERT_EQ(batch.s_next.cols(), 500);
  ASSERT_EQ(batch.r.size(), 500);
  ASSERT_EQ(batch.not_terminal_discount.size(), 500);
  ExpectBatchOfTransitions(batch, 7, 11);
}

TEST(ReplayBufferTest, SampleOfAPartlyFilledBufferUsesOnlyTheFilledSlots) {
  const ReplayBuffer buffer = MakeBuffer(100, 3);
  Rng rng(12);
  ReplayBuffer::Batch batch;
  buffer.Sample(300, rng, &batch);
  ExpectBatchOfTransitions(batch, 0, 2);
}

TEST(ReplayBufferTest, NotTerminalDiscountIsZeroForTerminalsAndTheDiscountOtherwise) {
  ReplayBuffer buffer(3, 1, 1);
  const Vector x = Vector::Constant(1, 0.0f);
  const float gamma3 = kGamma * kGamma * kGamma;
  // Reward tags each case: a terminal step, an episode cut by its time limit
  // (not terminal), and an ongoing 3-step return.
  buffer.Add(x, x, 1.0f, /*terminal=*/true, x, kGamma);
  buffer.Add(x, x, 2.0f, /*terminal=*/false, x, kGamma);
  buffer.Add(x, x, 3.0f, /*terminal=*/false, x, gamma3);
  Rng rng(13);
  ReplayBuffer::Batch batch;
  buffer.Sample(60, rng, &batch);
  int seen[3] = {0, 0, 0};
  for (Eigen::Index i = 0; i < 60; ++i) {
    const int tag = static_cast<int>(batch.r(i));
    ASSERT_GE(tag, 1);
    ASSERT_LE(tag, 3);
    ++seen[tag - 1];
    const float expected = tag == 1 ? 0.0f : tag == 2 ? kGamma : gamma3;
    EXPECT_EQ(batch.not_terminal_discount(i), expected) << "reward " << tag;
  }
  for (int c : seen) EXPECT_GT(c, 0);
}

TEST(ReplayBufferTest, SampleDrawsOneUniformIndexPerSampleInOrder) {
  const ReplayBuffer buffer = MakeBuffer(8, 13);  // slot j holds 8 + j for j < 5, j otherwise
  Rng rng(14);
  Rng twin(14);
  ReplayBuffer::Batch batch;
  buffer.Sample(40, rng, &batch);
  for (Eigen::Index i = 0; i < 40; ++i) {
    const auto j = static_cast<Eigen::Index>(twin.UniformIndex(8));
    EXPECT_TRUE(CompareMatrices(batch.s.col(i), buffer.storage().states.col(j), 0.0))
        << "column " << i;
  }
  EXPECT_TRUE(rng == twin) << "Sample drew more or fewer numbers than one per sample";
}

TEST(ReplayBufferTest, SameSeedGivesTheSameBatchesAndDifferentSeedsDiffer) {
  const ReplayBuffer buffer = MakeBuffer(64, 100);
  Rng rng_a(21);
  Rng rng_b(21);
  Rng rng_c(22);
  ReplayBuffer::Batch a, b, c;
  for (int round = 0; round < 3; ++round) {
    buffer.Sample(32, rng_a, &a);
    buffer.Sample(32, rng_b, &b);
    buffer.Sample(32, rng_c, &c);
    EXPECT_TRUE(SameBatch(a, b)) << "round " << round;
    // 32 draws from 64 slots agree by chance with probability 64^-32.
    EXPECT_FALSE(SameBatch(a, c)) << "round " << round;
  }
  EXPECT_TRUE(rng_a == rng_b);
}

TEST(ReplayBufferTest, SampleResizesTheBatchOnlyWhenItsSizeChanges) {
  const ReplayBuffer buffer = MakeBuffer(10, 10);
  Rng rng(31);
  ReplayBuffer::Batch batch;
  buffer.Sample(16, rng, &batch);
  const float* s = batch.s.data();
  const float* a = batch.a.data();
  const float* s_next = batch.s_next.data();
  const float* r = batch.r.data();
  const float* ntd = batch.not_terminal_discount.data();
  buffer.Sample(16, rng, &batch);
  EXPECT_EQ(batch.s.data(), s);
  EXPECT_EQ(batch.a.data(), a);
  EXPECT_EQ(batch.s_next.data(), s_next);
  EXPECT_EQ(batch.r.data(), r);
  EXPECT_EQ(batch.not_terminal_discount.data(), ntd);
  buffer.Sample(3, rng, &batch);
  EXPECT_EQ(batch.s.cols(), 3);
  EXPECT_EQ(batch.a.cols(), 3);
  EXPECT_EQ(batch.s_next.cols(), 3);
  EXPECT_EQ(batch.r.size(), 3);
  EXPECT_EQ(batch.not_terminal_discount.size(), 3);
  ExpectBatchOfTransitions(batch, 0, 9);
}

TEST(ReplayBufferTest, SampleRejectsAnEmptyBufferAndBadArgumentsWithoutDrawing) {
  const ReplayBuffer empty(5, kStateSize, kActionSize);
  const ReplayBuffer buffer = MakeBuffer(5, 2);
  Rng rng(41);
  const Rng before = rng;
  ReplayBuffer::Batch batch;
  ExpectThrowWith<std::logic_error>([&] { empty.Sample(4, rng, &batch); }, "empty");
  ExpectThrowWith([&] { buffer.Sample(0, rng, &batch); }, "batch_size (0) must be >= 1");
  ExpectThrowWith([&] { buffer.Sample(-2, rng, &batch); }, "batch_size (-2)");
  ExpectThrowWith([&] { buffer.Sample(4, rng, nullptr); }, "batch must not be null");
  EXPECT_TRUE(rng == before);
}

// Pearson's chi-square over slot counts, checked in both tails: the upper
// one catches bias, the lower one a sampler too even to be random (e.g.
// round robin). With the fixed seed the statistic is fixed; the bounds are
// the 0.1% and 99.9% quantiles of χ²(49) (23.98 and 85.35, from tables).
TEST(ReplayBufferTest, SamplingIsUniformOverSlots) {
  constexpr int kCapacity = 50;
  constexpr int kBatch = 1000;
  constexpr int kRounds = 100;
  const ReplayBuffer buffer = MakeBuffer(kCapacity, 70);  // wrapped: holds 20..69
  Rng rng(51);
  ReplayBuffer::Batch batch;
  std::vector<int> count(kCapacity, 0);
  for (int round = 0; round < kRounds; ++round) {
    buffer.Sample(kBatch, rng, &batch);
    for (Eigen::Index i = 0; i < kBatch; ++i) {
      const int k = Id(batch.s.col(i));
      ASSERT_GE(k, 20);
      ASSERT_LT(k, 70);
      ++count[static_cast<std::size_t>(k - 20)];
    }
  }
  const double expected = static_cast<double>(kBatch) * kRounds / kCapacity;
  double chi2 = 0.0;
  for (int c : count) {
    EXPECT_GT(c, 0) << "a slot was never sampled";
    chi2 += (c - expected) * (c - expected) / expected;
  }
  EXPECT_GT(chi2, 23.98);
  EXPECT_LT(chi2, 85.35);
}

TEST(ReplayBufferTest, RestoreRoundTripIsExact) {
  for (const int count : {0, 3, 12}) {
    SCOPED_TRACE("after " + std::to_string(count) + " adds");
    ReplayBuffer original = MakeBuffer(5, count);
    ReplayBuffer restored = MakeBuffer(5, 4);  // different contents, same shape
    restored.Restore(original.storage());
    EXPECT_TRUE(SameStorage(restored.storage(), original.storage()));
    EXPECT_EQ(restored.size(), original.size());
    EXPECT_EQ(restored.head(), original.head());
    // Both continue identically.
    for (int k = 100; k < 103; ++k) {
      AddTransition(&original, k);
      AddTransition(&restored, k);
    }
    EXPECT_TRUE(SameStorage(restored.storage(), original.storage()));
    Rng rng_a(61);
    Rng rng_b(61);
    ReplayBuffer::Batch a, b;
    original.Sample(20, rng_a, &a);
    restored.Sample(20, rng_b, &b);
    EXPECT_TRUE(SameBatch(a, b));
  }
}

TEST(ReplayBufferTest, RestoreRejectsInconsistentStorageNamingTheField) {
  ReplayBuffer buffer = MakeBuffer(5, 7);
  const ReplayBuffer::Storage before = buffer.storage();
  const ReplayBuffer::Storage good = MakeBuffer(5, 3).storage();  // head 3, size 3

  const auto expect_rejected = [&](auto edit, const std::string& needle) {
    ReplayBuffer::Storage bad = good;
    edit(bad);
    ExpectThrowWith([&] { buffer.Restore(bad); }, needle);
    EXPECT_TRUE(SameStorage(buffer.storage(), before)) << needle;
  };
  using S = ReplayBuffer::Storage;
  expect_rejected([](S& s) { s.states.resize(kStateSize + 1, 5); },
                  "states is 4x5; expected 3x5 (state_size x capacity)");
  expect_rejected([](S& s) { s.actions.resize(kActionSize, 6); },
                  "actions is 2x6; expected 2x5 (action_size x capacity)");
  expect_rejected([](S& s) { s.next_states.resize(kStateSize, 4); }, "next_states is 3x4");
  expect_rejected([](S& s) { s.rewards.resize(4); }, "rewards has size 4; expected capacity = 5");
  expect_rejected([](S& s) { s.terminals.resize(6); }, "terminals has size 6");
  expect_rejected([](S& s) { s.discounts.resize(0); }, "discounts has size 0");
  expect_rejected([](S& s) { s.size = 6; }, "size (6) must be in [0, capacity = 5]");
  expect_rejected([](S& s) { s.size = -1; }, "size (-1)");
  expect_rejected([](S& s) { s.head = 5; }, "head (5) must be in [0, capacity = 5)");
  expect_rejected([](S& s) { s.head = -1; }, "head (-1)");
  expect_rejected([](S& s) { s.head = 1; }, "head (1) must equal size (3)");
  expect_rejected([](S& s) { s.states(2, 1) = kNan; },
                  "states has a non-finite entry nan at (2, 1)");
  expect_rejected([](S& s) { s.actions(0, 2) = kInf; }, "actions has a non-finite entry");
  expect_rejected([](S& s) { s.next_states(0, 0) = kNan; }, "next_states has a non-finite entry");
  expect_rejected([](S& s) { s.rewards(1) = kNan; }, "rewards has a non-finite entry");
  expect_rejected([](S& s) { s.terminals(2) = 0.5f; }, "terminals(2) = 0.5 must be 0 or 1");
  expect_rejected([](S& s) { s.discounts(0) = 1.25f; }, "discounts(0) = 1.25 must be in [0, 1]");
  expect_rejected([](S& s) { s.discounts(1) = kNan; }, "discounts(1) = nan");

  // Unused slots (≥ size) are not validated: they are never sampled.
  ReplayBuffer::Storage unused = good;
  unused.states(0, 4) = kNan;
  unused.terminals(4) = 0.5f;
  buffer.Restore(unused);
  EXPECT_EQ(buffer.size(), 3);
  // A full buffer may have its head anywhere.
  ReplayBuffer::Storage full = MakeBuffer(5, 5).storage();
  full.head = 3;
  buffer.Restore(full);
  EXPECT_EQ(buffer.head(), 3);
}

// A round rolled back leaves the buffer as it was at its mark, bit for bit,
// whether the round only filled free slots, wrapped over old ones, or
// overwrote a slot twice.
TEST(ReplayBufferTest, RollBackRestoresTheBufferAsItWasAtTheMark) {
  constexpr int kCapacity = 5;
  for (const int before : {0, 2, 5, 7}) {
    for (const int during : {1, 3, 6, 11}) {
      ReplayBuffer buffer(kCapacity, kStateSize, kActionSize);
      for (int k = 0; k < before; ++k) AddTransition(&buffer, k);
      const ReplayBuffer::Storage at_mark = buffer.storage();
      buffer.Mark();
      for (int k = 0; k < during; ++k) AddTransition(&buffer, 100 + k);
      buffer.RollBack();
      EXPECT_TRUE(SameStorage(buffer.storage(), at_mark)) << before << " then " << during;
      // The mark holds: the same round again, rolled back again.
      for (int k = 0; k < during; ++k) AddTransition(&buffer, 200 + k);
      buffer.RollBack();
      EXPECT_TRUE(SameStorage(buffer.storage(), at_mark)) << before << " then " << during << ", twice";
    }
  }
  ReplayBuffer unmarked(kCapacity, kStateSize, kActionSize);
  EXPECT_THROW(unmarked.RollBack(), std::logic_error);
  unmarked.Mark();
  unmarked.ClearMark();
  EXPECT_THROW(unmarked.RollBack(), std::logic_error);
}

}  // namespace
}  // namespace armtwin::agent
