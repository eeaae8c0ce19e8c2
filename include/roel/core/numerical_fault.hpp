#pragma once
/// Numerical faults: a NaN or infinity in a loss, a gradient, the parameters or an observation.
///
/// A long run must survive one bad batch or one bad simulator step. Learners check the cheap
/// places (loss scalars each update, gradients before each optimizer step, `allFinite()` of
/// the parameters after each round of updates, each observation), roll back to their last good
/// parameters when something is not finite, and record a `NumericalFault`; POET writes the
/// faults of each iteration into its metrics line and the run goes on.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "roel/core/json.hpp"

namespace roel {

/// One detected and handled fault.
struct NumericalFault {
  std::string component;               ///< "sac", "skill_dynamics", "environment"
  std::string detail;                  ///< what was not finite ("critic loss", "observation")
  std::string action;                  ///< what the learner did ("rolled back to the last good parameters")
  std::int64_t environment_steps = 0;  ///< the learner's environment steps when detected

  bool operator==(const NumericalFault&) const = default;

  nlohmann::json to_json() const {
    return {{"component", component}, {"detail", detail}, {"action", action}, {"environment_steps", environment_steps}};
  }
  static NumericalFault from_json(const nlohmann::json& j) {
    return {j.at("component").get<std::string>(), j.at("detail").get<std::string>(), j.at("action").get<std::string>(),
            j.at("environment_steps").get<std::int64_t>()};
  }
};

/// Faults recorded but not yet reported; `take` hands them over and clears the list.
class NumericalFaultLog {
 public:
  void record(NumericalFault fault) { faults_.push_back(std::move(fault)); }
  std::vector<NumericalFault> take() { return std::exchange(faults_, {}); }
  const std::vector<NumericalFault>& pending() const noexcept { return faults_; }
  bool empty() const noexcept { return faults_.empty(); }

  /// As a JSON array string (for checkpoint metadata, so faults survive a save/load between
  /// processes before they are reported).
  std::string dump() const {
    nlohmann::json list = nlohmann::json::array();
    for (const auto& f : faults_) list.push_back(f.to_json());
    return list.dump();
  }
  void parse(const std::string& text) {
    std::vector<NumericalFault> faults;
    for (const auto& j : parse_json(text, "numerical faults")) faults.push_back(NumericalFault::from_json(j));
    faults_ = std::move(faults);
  }

 private:
  std::vector<NumericalFault> faults_;
};

/// A learner's last good state, to roll back to after a fault. Deliberately not copied with
/// the learner (it is as large as the networks): a copy starts without one and takes its own
/// at its next check. Assignment keeps this object's buffers, so refreshing it each round of
/// updates allocates nothing after the first.
template <class State>
class LastGood {
 public:
  LastGood() = default;
  LastGood(const LastGood&) {}
  LastGood(LastGood&&) noexcept = default;
  LastGood& operator=(const LastGood&) {
    present_ = false;
    return *this;
  }
  LastGood& operator=(LastGood&&) noexcept = default;

  bool present() const noexcept { return present_; }
  /// The buffer to save into; marks the state present.
  State& store() noexcept {
    present_ = true;
    return state_;
  }
  const State& get() const noexcept { return state_; }
  /// Forgets the state and frees its memory (archived agents are never trained again).
  void clear() {
    state_ = State{};
    present_ = false;
  }

 private:
  State state_{};
  bool present_ = false;
};

}  // namespace roel
