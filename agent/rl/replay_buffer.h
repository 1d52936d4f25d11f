#pragma once

/// @file
/// DDPG's experience replay: a preallocated ring of transitions
/// (s, a, r, p, s', γⁿ) sampled uniformly with replacement into minibatches.
/// Everything is allocated in the constructor; Add() of contiguous vectors
/// and Sample() at an unchanged batch size do not allocate.

#include <vector>

#include <Eigen/Core>

#include "agent/rl/rng.h"
#include "agent/rl/types.h"

namespace armtwin::agent {

/// A fixed-capacity ring of transitions. Slot j holds column j of every
/// field; Add() writes the slot head() and advances it, so once full each Add
/// overwrites the oldest transition. The filled slots are always [0, size()).
///
/// A transition is (s, a, r, p, s', d): the state, the action taken, the
/// reward, the terminal flag p (1 when s' is terminal, 0 otherwise; an
/// episode cut by its time limit is not terminal, p = 0), the next state and
/// the discount d that multiplies the bootstrap value: γ for a one-step
/// return, γⁿ for an n-step one (the caller computes it).
class ReplayBuffer {
 public:
  /// The raw contents, for checkpoints: every field slot by slot (columns in
  /// ring order, not in age order) plus the ring position. Slots ≥ size are
  /// unused (zero unless restored otherwise) and never sampled.
  struct Storage {
    /// States s, one column per slot. (state_size × capacity)
    Matrix states;
    /// Actions a, one column per slot. (action_size × capacity)
    Matrix actions;
    /// Rewards r, one per slot. (dim capacity)
    Vector rewards;
    /// Terminal flags p, 1 or 0, one per slot. (dim capacity)
    Vector terminals;
    /// Next states s', one column per slot. (state_size × capacity)
    Matrix next_states;
    /// Bootstrap discounts d (γ or γⁿ), in [0, 1], one per slot.
    /// (dim capacity)
    Vector discounts;
    /// Slot the next Add() writes, in [0, capacity); equals size while the
    /// buffer is not full.
    Eigen::Index head = 0;
    /// Number of stored transitions, in [0, capacity].
    Eigen::Index size = 0;
  };

  /// A minibatch, one column (or entry) per sample.
  struct Batch {
    /// States s. (state_size × batch size)
    Matrix s;
    /// Actions a. (action_size × batch size)
    Matrix a;
    /// Next states s'. (state_size × batch size)
    Matrix s_next;
    /// Rewards r. (dim batch size)
    Vector r;
    /// (1 − p) · d per sample, so the critic's target is
    /// y = r + not_terminal_discount ∘ Q'(s', μ'(s')). (dim batch size)
    Vector not_terminal_discount;
  };

  /// Allocates room for `capacity` transitions, all zero, and starts empty.
  /// @throws std::invalid_argument naming capacity, state_size or
  ///   action_size when it is not positive.
  ReplayBuffer(Eigen::Index capacity, int state_size, int action_size);

  /// Stores one transition in slot head(), overwriting the oldest when full.
  /// @param s state (dim state_size)
  /// @param a action (dim action_size)
  /// @param r reward
  /// @param terminal whether s_next is terminal (p = 1); false for an
  ///   episode cut by its time limit
  /// @param s_next next state (dim state_size)
  /// @param discount the bootstrap discount d, γ or γⁿ, in [0, 1]
  /// @throws std::invalid_argument naming the argument when a size is wrong,
  ///   a value is not finite or discount is outside [0, 1]; the buffer is
  ///   then unchanged.
  void Add(const Eigen::Ref<const Vector>& s, const Eigen::Ref<const Vector>& a, float r,
           bool terminal, const Eigen::Ref<const Vector>& s_next, float discount);

  /// Draws batch_size slots uniformly with replacement, one
  /// rng.UniformIndex(size()) call per sample in column order, and gathers
  /// them into *batch. The batch's matrices are resized only when their size
  /// changes, so repeated calls at one batch size do not allocate.
  /// @param batch_size number of samples B, ≥ 1
  /// @param rng the generator the draws come from
  /// @param batch output, resized to B columns (entries)
  /// @throws std::invalid_argument when batch_size < 1 or batch is null;
  ///   std::logic_error when the buffer is empty. Nothing is drawn then.
  void Sample(int batch_size, Rng& rng, Batch* batch) const;

  /// Number of stored transitions, in [0, capacity()].
  Eigen::Index size() const { return storage_.size; }
  /// Maximum number of transitions.
  Eigen::Index capacity() const { return capacity_; }
  /// Dimension of s and s'.
  int state_size() const { return state_size_; }
  /// Dimension of a.
  int action_size() const { return action_size_; }
  /// Slot the next Add() writes; the oldest transition once full.
  Eigen::Index head() const { return storage_.head; }

  /// The raw contents, for writing a checkpoint.
  const Storage& storage() const { return storage_; }

  /// Replaces the contents with `storage` (e.g. read from a checkpoint), so
  /// that storage() afterwards equals it exactly and Add()/Sample() continue
  /// as they would have in the buffer it was saved from.
  /// @throws std::invalid_argument naming the field when a matrix's size
  ///   does not match (state_size, action_size, capacity), head or size is
  ///   out of range or inconsistent (head must equal size while not full), or
  ///   a filled slot holds a non-finite value, a flag other than 0 or 1, or a
  ///   discount outside [0, 1]; the buffer is then unchanged.
  void Restore(Storage storage);

  /// Starts recording what Add() changes, so that RollBack() can undo it:
  /// the ring position, and each slot it overwrites once full (a copy of
  /// the old transition, so the cost is one transition per Add, and only
  /// while recording; the record's room is kept from mark to mark, so Add
  /// allocates only when a round overwrites more than any before it). A learner marks the start of a round of episodes and
  /// rolls back the round's transitions when a twin was lost in it.
  /// Marking again forgets the previous mark.
  void Mark();
  /// Puts the buffer back as it was at Mark(), bit for bit; the mark is
  /// kept (a later RollBack returns there again). @throws std::logic_error
  /// without a mark.
  void RollBack();
  /// Stops recording (Mark() starts again).
  void ClearMark();

 private:
  Eigen::Index capacity_;
  int state_size_;
  int action_size_;
  Storage storage_;
  bool marked_ = false;
  Eigen::Index marked_head_ = 0;
  Eigen::Index marked_size_ = 0;
  // The slots overwritten since the mark, in order, and their old contents:
  // entry i of `overwritten_` (as a Storage, columns [0, overwritten_slots_
  // size)) held slot overwritten_slots_[i].
  Storage overwritten_;
  std::vector<Eigen::Index> overwritten_slots_;
};

}  // namespace armtwin::agent
