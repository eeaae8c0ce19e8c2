#pragma once
/// The replay buffer of off-policy SAC: a fixed-capacity ring of transitions
/// (s, z, a, r, s', terminated), sampled uniformly into preallocated batch matrices.
///
/// Storage is one column matrix per field (features × capacity), so a sampled batch is a
/// column gather into the same layout the networks consume (features × batch). Only
/// `terminated` is stored: a time-limit truncation is not an end of the MDP, and SAC
/// bootstraps through it. The stored environment reward is kept for `ExtrinsicReward` and for
/// logging; `DadsReward` recomputes rewards for every sampled batch.
#include <algorithm>
#include <charconv>
#include <cstdint>
#include <string>
#include <system_error>

#include <Eigen/Core>

#include "roel/core/error.hpp"
#include "roel/core/rng.hpp"
#include "roel/core/types.hpp"
#include "roel/io/safetensors.hpp"

namespace roel::rl {

/// A batch of transitions, one per column: what SAC updates on and a Reward relabels.
struct TransitionBatch {
  Matrix observations;       ///< observation_dim × n: s
  Matrix skills;             ///< skill_dim × n: z (0 rows when there are no skills)
  Matrix actions;            ///< action_dim × n: a ∈ [−1, 1]
  Vector rewards;            ///< n: the environment's (extrinsic) reward
  Matrix next_observations;  ///< observation_dim × n: s'
  Vector terminated;         ///< n: 1 where s' is terminal (no bootstrap), else 0
  /// n: the buffer slot each column was sampled from (filled by ReplayBuffer::sample; empty
  /// for a batch built otherwise). A reward that has scored the whole buffer reads these.
  Eigen::VectorXi slots;

  TransitionBatch() = default;
  /// Preallocated storage for `size` transitions of the given widths.
  TransitionBatch(int observation_dim, int skill_dim, int action_dim, int size)
      : observations(observation_dim, size),
        skills(skill_dim, size),
        actions(action_dim, size),
        rewards(size),
        next_observations(observation_dim, size),
        terminated(size) {}

  int size() const noexcept { return static_cast<int>(observations.cols()); }
  int observation_dim() const noexcept { return static_cast<int>(observations.rows()); }
  int skill_dim() const noexcept { return static_cast<int>(skills.rows()); }
  int action_dim() const noexcept { return static_cast<int>(actions.rows()); }
};

/// A fixed-capacity ring of transitions; the oldest is overwritten once full.
class ReplayBuffer {
 public:
  ReplayBuffer(int capacity, int observation_dim, int skill_dim, int action_dim) {
    if (capacity <= 0) throw Error::invalid("ReplayBuffer", "capacity", capacity, "a positive number of transitions");
    if (observation_dim <= 0)
      throw Error::invalid("ReplayBuffer", "observation_dim", observation_dim, "a positive size");
    if (skill_dim < 0) throw Error::invalid("ReplayBuffer", "skill_dim", skill_dim, "0 or more");
    if (action_dim <= 0) throw Error::invalid("ReplayBuffer", "action_dim", action_dim, "a positive size");
    capacity_ = capacity;
    storage_ = TransitionBatch(observation_dim, skill_dim, action_dim, capacity);
  }

  int capacity() const noexcept { return capacity_; }
  /// Transitions held: grows to the capacity, then stays there.
  int size() const noexcept { return size_; }
  bool empty() const noexcept { return size_ == 0; }
  /// Transitions ever added (the ring position is added % capacity).
  std::int64_t added() const noexcept { return added_; }
  int observation_dim() const noexcept { return storage_.observation_dim(); }
  int skill_dim() const noexcept { return storage_.skill_dim(); }
  int action_dim() const noexcept { return storage_.action_dim(); }

  /// Appends one transition, overwriting the oldest when full.
  void add(ConstVectorRef observation, ConstVectorRef skill, ConstVectorRef action, float reward,
           ConstVectorRef next_observation, bool terminated) {
    if (observation.size() != observation_dim() || next_observation.size() != observation_dim() ||
        skill.size() != skill_dim() || action.size() != action_dim())
      throw Error("ReplayBuffer::add: transition sizes (observation " + std::to_string(observation.size()) +
                  ", skill " + std::to_string(skill.size()) + ", action " + std::to_string(action.size()) +
                  ", next observation " + std::to_string(next_observation.size()) + ") differ from the buffer's (" +
                  std::to_string(observation_dim()) + ", " + std::to_string(skill_dim()) + ", " +
                  std::to_string(action_dim()) + ")");
    if (storage_.size() != capacity_)
      storage_ = TransitionBatch(observation_dim(), skill_dim(), action_dim(), capacity_);
    storage_.observations.col(next_) = observation;
    storage_.skills.col(next_) = skill;
    storage_.actions.col(next_) = action;
    storage_.rewards[next_] = reward;
    storage_.next_observations.col(next_) = next_observation;
    storage_.terminated[next_] = terminated ? 1.0f : 0.0f;
    next_ = (next_ + 1) % capacity();
    if (size_ < capacity()) ++size_;
    ++added_;
  }

  /// A batch of `size` columns with this buffer's widths, to pass to `sample` repeatedly.
  TransitionBatch make_batch(int size) const {
    if (size <= 0) throw Error::invalid("ReplayBuffer::make_batch", "size", size, "a positive batch size");
    TransitionBatch batch(observation_dim(), skill_dim(), action_dim(), size);
    batch.slots.resize(size);
    return batch;
  }

  /// Fills `batch` (its column count is the batch size) with transitions drawn uniformly with
  /// replacement from `rng`. Allocates nothing when `batch` came from `make_batch`.
  void sample(Rng& rng, TransitionBatch& batch) const {
    if (size_ == 0) throw Error("ReplayBuffer::sample: the buffer is empty");
    if (batch.observation_dim() != observation_dim() || batch.skill_dim() != skill_dim() ||
        batch.action_dim() != action_dim() || batch.next_observations.cols() != batch.size() ||
        batch.rewards.size() != batch.size() || batch.terminated.size() != batch.size() ||
        batch.skills.cols() != batch.size() || batch.actions.cols() != batch.size() ||
        batch.slots.size() != batch.size())
      throw Error("ReplayBuffer::sample: batch was not made by make_batch for this buffer");
    for (int j = 0; j < batch.size(); ++j) {
      const auto i = static_cast<Eigen::Index>(rng.integer(0, size_ - 1));
      batch.slots[j] = static_cast<int>(i);
      batch.observations.col(j) = storage_.observations.col(i);
      batch.skills.col(j) = storage_.skills.col(i);
      batch.actions.col(j) = storage_.actions.col(i);
      batch.rewards[j] = storage_.rewards[i];
      batch.next_observations.col(j) = storage_.next_observations.col(i);
      batch.terminated[j] = storage_.terminated[i];
    }
  }

  /// Forgets every transition (capacity and widths stay).
  void clear() noexcept {
    size_ = 0;
    next_ = 0;
    added_ = 0;
  }

  /// Empties the buffer and frees its storage (an archived agent is only evaluated again); the
  /// next `add` allocates it anew. The widths and the capacity stay.
  void release() {
    clear();
    storage_ = TransitionBatch(observation_dim(), skill_dim(), action_dim(), 0);
  }

  /// The stored transitions in slot order (slot = insertion index % capacity); the first
  /// `size()` columns are valid. For tests and checkpoints.
  const TransitionBatch& storage() const noexcept { return storage_; }

  /// Appends the held transitions (slot order, `size()` columns) and the ring position to
  /// `file` under `prefix`, so a checkpoint restores sampling exactly.
  void save(io::TensorFile& file, const std::string& prefix) const {
    auto put = [&](const std::string& name, const Matrix& m) {
      const Eigen::Index rows = m.rows();
      io::Tensor t{prefix + "." + name, {static_cast<std::int64_t>(size_), rows}, {}};
      t.data.assign(m.data(), m.data() + rows * size_);  // column j = row j of [size, rows]
      file.tensors.push_back(std::move(t));
    };
    put("observations", storage_.observations);
    put("skills", storage_.skills);
    put("actions", storage_.actions);
    put("next_observations", storage_.next_observations);
    io::Tensor r{prefix + ".rewards",
                 {static_cast<std::int64_t>(size_)},
                 {storage_.rewards.data(), storage_.rewards.data() + size_}};
    io::Tensor d{prefix + ".terminated",
                 {static_cast<std::int64_t>(size_)},
                 {storage_.terminated.data(), storage_.terminated.data() + size_}};
    file.tensors.push_back(std::move(r));
    file.tensors.push_back(std::move(d));
    file.metadata[prefix + ".ring"] =
        std::to_string(size_) + " " + std::to_string(next_) + " " + std::to_string(added_);
  }

  /// Restores what `save` wrote; widths must match this buffer and the contents must fit.
  void load(const io::TensorFile& file, const std::string& prefix, const std::string& where) {
    const auto ring = file.metadata.find(prefix + ".ring");
    if (ring == file.metadata.end()) throw Error(where + ": replay buffer '" + prefix + "' is missing");
    // Three non-negative integers, the whole text (sscanf took "2 2 2 junk" and overflowed on
    // 20 digits); then the ring as `add` leaves it: size = min(added, capacity) and next =
    // added % capacity, so a buffer not yet full writes at `size` (else it would sample unwritten
    // slots).
    std::int64_t size = -1, next = -1, added = -1;
    const std::string& text = ring->second;
    const char* at = text.data();
    const char* const end = text.data() + text.size();
    bool parsed = true;
    for (std::int64_t* field : {&size, &next, &added}) {
      if (field != &size) parsed = parsed && at != end && *at++ == ' ';
      const auto result = std::from_chars(at, end, *field);
      parsed = parsed && result.ec == std::errc() && *field >= 0;
      at = result.ptr;
    }
    if (!parsed || at != end || size != std::min<std::int64_t>(added, capacity()) || next != added % capacity())
      throw Error::invalid(where, prefix + ".ring", text,
                           "'size next added' as a ring of capacity " + std::to_string(capacity()) +
                               " leaves them: size = min(added, capacity), next = added % capacity");
    // An empty buffer (an archived agent's) stays unallocated until something is added.
    TransitionBatch loaded = size == 0 ? TransitionBatch(observation_dim(), skill_dim(), action_dim(), 0)
                             : storage_.size() == capacity_
                                 ? storage_
                                 : TransitionBatch(observation_dim(), skill_dim(), action_dim(), capacity_);
    auto get = [&](const std::string& name, Matrix& m) {
      const io::Tensor* t = file.find(prefix + "." + name);
      const std::vector<std::int64_t> shape{size, m.rows()};
      if (t == nullptr || t->shape != shape)
        throw Error(where + ": replay tensor '" + prefix + "." + name + "' is missing or not [" + std::to_string(size) +
                    ", " + std::to_string(m.rows()) + "] (other environment or skill sizes?)");
      std::copy(t->data.begin(), t->data.end(), m.data());
    };
    auto get_vector = [&](const std::string& name, Vector& v) {
      const io::Tensor* t = file.find(prefix + "." + name);
      if (t == nullptr || t->shape != std::vector<std::int64_t>{size})
        throw Error(where + ": replay tensor '" + prefix + "." + name + "' is missing or has the wrong size");
      std::copy(t->data.begin(), t->data.end(), v.data());
    };
    get("observations", loaded.observations);
    get("skills", loaded.skills);
    get("actions", loaded.actions);
    get("next_observations", loaded.next_observations);
    get_vector("rewards", loaded.rewards);
    get_vector("terminated", loaded.terminated);
    storage_ = std::move(loaded);
    size_ = static_cast<int>(size);
    next_ = static_cast<int>(next);
    added_ = added;
  }

 private:
  TransitionBatch storage_;  ///< capacity_ columns, or none while released
  int capacity_ = 0;
  int size_ = 0;
  int next_ = 0;
  std::int64_t added_ = 0;
};

}  // namespace roel::rl
