#include "agent/rl/replay_buffer.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>

namespace armtwin::agent {
namespace {

[[noreturn]] void ThrowInvalid(const std::string& where, const std::string& what) {
  throw std::invalid_argument("ReplayBuffer::" + where + ": " + what);
}

std::string Str(Eigen::Index x) { return std::to_string(x); }

// The shortest text that reads back as `x`.
std::string Str(float x) {
  char text[32];
  return std::string(text, std::to_chars(text, text + sizeof(text), x).ptr);
}

void CheckPositive(const char* name, Eigen::Index value) {
  if (value <= 0) ThrowInvalid("ReplayBuffer", name + (" (" + Str(value) + ") must be positive"));
}

void CheckSize(const std::string& where, const char* name, Eigen::Index size,
               const char* expected_name, Eigen::Index expected) {
  if (size != expected) {
    ThrowInvalid(where, name + (" has size " + Str(size) + "; expected ") + expected_name + " = " +
                            Str(expected));
  }
}

void CheckShape(const char* name, const Matrix& m, Eigen::Index rows, const char* rows_name,
                Eigen::Index cols) {
  if (m.rows() != rows || m.cols() != cols) {
    ThrowInvalid("Restore", name +
                                (" is " + Str(m.rows()) + "x" + Str(m.cols()) + "; expected " +
                                 Str(rows) + "x" + Str(cols) + " (") +
                                rows_name + " x capacity)");
  }
}

// Throws naming `name` and its first non-finite entry (column-major order).
template <typename Derived>
void CheckFinite(const std::string& where, const char* name, const Eigen::DenseBase<Derived>& v) {
  for (Eigen::Index j = 0; j < v.cols(); ++j) {
    for (Eigen::Index i = 0; i < v.rows(); ++i) {
      if (!std::isfinite(v(i, j))) {
        ThrowInvalid(where, name + (" has a non-finite entry " + Str(v(i, j)) + " at (" + Str(i) +
                                    ", " + Str(j) + ")"));
      }
    }
  }
}

bool IsDiscount(float d) { return d >= 0.0f && d <= 1.0f; }

}  // namespace

ReplayBuffer::ReplayBuffer(Eigen::Index capacity, int state_size, int action_size)
    : capacity_(capacity), state_size_(state_size), action_size_(action_size) {
  CheckPositive("capacity", capacity);
  CheckPositive("state_size", state_size);
  CheckPositive("action_size", action_size);
  storage_.states = Matrix::Zero(state_size, capacity);
  storage_.actions = Matrix::Zero(action_size, capacity);
  storage_.rewards = Vector::Zero(capacity);
  storage_.terminals = Vector::Zero(capacity);
  storage_.next_states = Matrix::Zero(state_size, capacity);
  storage_.discounts = Vector::Zero(capacity);
}

void ReplayBuffer::Add(const Eigen::Ref<const Vector>& s, const Eigen::Ref<const Vector>& a,
                       float r, bool terminal, const Eigen::Ref<const Vector>& s_next,
                       float discount) {
  // Everything is checked before anything is written.
  CheckSize("Add", "s", s.size(), "state_size", state_size_);
  CheckSize("Add", "a", a.size(), "action_size", action_size_);
  CheckSize("Add", "s_next", s_next.size(), "state_size", state_size_);
  CheckFinite("Add", "s", s);
  CheckFinite("Add", "a", a);
  CheckFinite("Add", "s_next", s_next);
  if (!std::isfinite(r)) ThrowInvalid("Add", "r (" + Str(r) + ") is not finite");
  if (!IsDiscount(discount)) {
    ThrowInvalid("Add", "discount (" + Str(discount) + ") must be in [0, 1]");
  }

  const Eigen::Index j = storage_.head;
  if (marked_ && j < storage_.size) {
    const auto i = static_cast<Eigen::Index>(overwritten_slots_.size());
    if (i == overwritten_.states.cols()) {
      // Room doubles: amortised, and kept for the next mark.
      const Eigen::Index room = std::max<Eigen::Index>(64, 2 * i);
      overwritten_.states.conservativeResize(state_size_, room);
      overwritten_.actions.conservativeResize(action_size_, room);
      overwritten_.next_states.conservativeResize(state_size_, room);
      overwritten_.rewards.conservativeResize(room);
      overwritten_.terminals.conservativeResize(room);
      overwritten_.discounts.conservativeResize(room);
    }
    overwritten_.states.col(i) = storage_.states.col(j);
    overwritten_.actions.col(i) = storage_.actions.col(j);
    overwritten_.next_states.col(i) = storage_.next_states.col(j);
    overwritten_.rewards(i) = storage_.rewards(j);
    overwritten_.terminals(i) = storage_.terminals(j);
    overwritten_.discounts(i) = storage_.discounts(j);
    overwritten_slots_.push_back(j);
  }
  storage_.states.col(j) = s;
  storage_.actions.col(j) = a;
  storage_.rewards(j) = r;
  storage_.terminals(j) = terminal ? 1.0f : 0.0f;
  storage_.next_states.col(j) = s_next;
  storage_.discounts(j) = discount;
  storage_.head = (j + 1) % capacity_;
  if (storage_.size < capacity_) ++storage_.size;
}

void ReplayBuffer::Mark() {
  marked_ = true;
  marked_head_ = storage_.head;
  marked_size_ = storage_.size;
  overwritten_slots_.clear();
}

void ReplayBuffer::RollBack() {
  if (!marked_) throw std::logic_error("ReplayBuffer::RollBack: no Mark() to roll back to");
  // Newest first, so a slot overwritten twice ends as it was at the mark.
  for (auto i = static_cast<Eigen::Index>(overwritten_slots_.size()) - 1; i >= 0; --i) {
    const Eigen::Index j = overwritten_slots_[static_cast<std::size_t>(i)];
    storage_.states.col(j) = overwritten_.states.col(i);
    storage_.actions.col(j) = overwritten_.actions.col(i);
    storage_.next_states.col(j) = overwritten_.next_states.col(i);
    storage_.rewards(j) = overwritten_.rewards(i);
    storage_.terminals(j) = overwritten_.terminals(i);
    storage_.discounts(j) = overwritten_.discounts(i);
  }
  // Slots filled past the mark's size go back to zero, as never written.
  for (Eigen::Index j = marked_size_; j < storage_.size; ++j) {
    storage_.states.col(j).setZero();
    storage_.actions.col(j).setZero();
    storage_.next_states.col(j).setZero();
    storage_.rewards(j) = 0.0f;
    storage_.terminals(j) = 0.0f;
    storage_.discounts(j) = 0.0f;
  }
  storage_.head = marked_head_;
  storage_.size = marked_size_;
  overwritten_slots_.clear();
}

void ReplayBuffer::ClearMark() {
  marked_ = false;
  overwritten_slots_.clear();
}

void ReplayBuffer::Sample(int batch_size, Rng& rng, Batch* batch) const {
  if (batch == nullptr) ThrowInvalid("Sample", "batch must not be null");
  if (batch_size < 1) {
    ThrowInvalid("Sample", "batch_size (" + std::to_string(batch_size) + ") must be >= 1");
  }
  if (storage_.size == 0) throw std::logic_error("ReplayBuffer::Sample: the buffer is empty");

  // resize() is a no-op when the size is unchanged.
  batch->s.resize(state_size_, batch_size);
  batch->a.resize(action_size_, batch_size);
  batch->s_next.resize(state_size_, batch_size);
  batch->r.resize(batch_size);
  batch->not_terminal_discount.resize(batch_size);

  // The slots are drawn a chunk at a time (in the same order, one draw per
  // sample) and then gathered: the gathers are random reads from a buffer
  // far larger than L1, and without the generator's work between them the
  // CPU overlaps their cache misses.
  constexpr Eigen::Index kChunk = 64;
  Eigen::Index slots[kChunk];
  const auto n = static_cast<std::uint64_t>(storage_.size);
  const Eigen::Index s_rows = state_size_, a_rows = action_size_;
  for (Eigen::Index begin = 0; begin < batch_size; begin += kChunk) {
    const Eigen::Index count = std::min<Eigen::Index>(kChunk, batch_size - begin);
    for (Eigen::Index k = 0; k < count; ++k) slots[k] = static_cast<Eigen::Index>(rng.UniformIndex(n));
    for (Eigen::Index k = 0; k < count; ++k) {
      const Eigen::Index i = begin + k, j = slots[k];
      // Plain loops: for a handful of floats, std::copy_n's memmove call
      // costs more than the copy.
      const float* s_src = storage_.states.data() + j * s_rows;
      const float* s_next_src = storage_.next_states.data() + j * s_rows;
      const float* a_src = storage_.actions.data() + j * a_rows;
      float* s_dst = batch->s.data() + i * s_rows;
      float* s_next_dst = batch->s_next.data() + i * s_rows;
      float* a_dst = batch->a.data() + i * a_rows;
      for (Eigen::Index e = 0; e < s_rows; ++e) {
        s_dst[e] = s_src[e];
        s_next_dst[e] = s_next_src[e];
      }
      for (Eigen::Index e = 0; e < a_rows; ++e) a_dst[e] = a_src[e];
      batch->r(i) = storage_.rewards(j);
      batch->not_terminal_discount(i) = (1.0f - storage_.terminals(j)) * storage_.discounts(j);
    }
  }
}

void ReplayBuffer::Restore(Storage storage) {
  CheckShape("states", storage.states, state_size_, "state_size", capacity_);
  CheckShape("actions", storage.actions, action_size_, "action_size", capacity_);
  CheckShape("next_states", storage.next_states, state_size_, "state_size", capacity_);
  CheckSize("Restore", "rewards", storage.rewards.size(), "capacity", capacity_);
  CheckSize("Restore", "terminals", storage.terminals.size(), "capacity", capacity_);
  CheckSize("Restore", "discounts", storage.discounts.size(), "capacity", capacity_);

  const Eigen::Index size = storage.size;
  const Eigen::Index head = storage.head;
  if (size < 0 || size > capacity_) {
    ThrowInvalid("Restore",
                 "size (" + Str(size) + ") must be in [0, capacity = " + Str(capacity_) + "]");
  }
  if (head < 0 || head >= capacity_) {
    ThrowInvalid("Restore",
                 "head (" + Str(head) + ") must be in [0, capacity = " + Str(capacity_) + ")");
  }
  if (size < capacity_ && head != size) {
    ThrowInvalid("Restore", "head (" + Str(head) + ") must equal size (" + Str(size) +
                                ") while the buffer is not full");
  }

  // Only the filled slots [0, size) are ever sampled; they must be valid.
  CheckFinite("Restore", "states", storage.states.leftCols(size));
  CheckFinite("Restore", "actions", storage.actions.leftCols(size));
  CheckFinite("Restore", "next_states", storage.next_states.leftCols(size));
  CheckFinite("Restore", "rewards", storage.rewards.head(size));
  for (Eigen::Index j = 0; j < size; ++j) {
    const float p = storage.terminals(j);
    if (p != 0.0f && p != 1.0f) {
      ThrowInvalid("Restore", "terminals(" + Str(j) + ") = " + Str(p) + " must be 0 or 1");
    }
    const float d = storage.discounts(j);
    if (!IsDiscount(d)) {
      ThrowInvalid("Restore", "discounts(" + Str(j) + ") = " + Str(d) + " must be in [0, 1]");
    }
  }

  storage_ = std::move(storage);
}

}  // namespace armtwin::agent
