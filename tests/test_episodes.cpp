// The episode engine (rl/episodes.hpp): a lockstep batch plays each copy's episode exactly as
// that copy alone would (checked against a plain step loop), on any lane count; the non-finite
// rule; the engine's and the environment's episode ends; a driver's bad actions are refused.
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include <doctest/doctest.h>

#include "roel/core/error.hpp"
#include "roel/exec/lanes.hpp"
#include "roel/rl/episodes.hpp"

namespace {

using roel::ConstMatrixRef;
using roel::ConstVectorRef;
using roel::Matrix;
using roel::Rng;
using roel::StepResult;
using roel::Vector;
using roel::rl::EpisodeEnd;

/// A walk on a line: the observation is (x, t), a step moves x by the action and pays it; the
/// episode terminates past x = 3 and is truncated after `limit` steps. The reset draws x from
/// the stream. A fault can be scripted: a NaN reward or observation at step `fault_step`, or a
/// NaN observation straight after the reset.
struct Line {
  static constexpr int observation_dim = 2;
  static constexpr int action_dim = 1;
  enum class Fault { none, reward, observation, reset } fault = Fault::none;
  int fault_step = -1;
  int limit = 50;
  Vector o = Vector::Zero(2);

  void reset(Rng& rng) {
    o[0] = static_cast<float>(rng.uniform(-1.0, 1.0));
    o[1] = 0.0f;
    if (fault == Fault::reset) o[0] = std::numeric_limits<float>::quiet_NaN();
  }
  StepResult step(ConstVectorRef a) {
    const int t = static_cast<int>(o[1]);
    o[0] += a[0];
    o[1] += 1.0f;
    StepResult r{a[0], o[0] > 3.0f, o[1] >= static_cast<float>(limit)};
    if (t == fault_step && fault == Fault::reward) r.reward = std::numeric_limits<float>::quiet_NaN();
    if (t == fault_step && fault == Fault::observation) o[0] = std::numeric_limits<float>::infinity();
    return r;
  }
  const Vector& observation() const { return o; }
};

/// The policy of the tests: a = 0.02 + 0.01 x + z (a skill shifts it).
float policy(float x, float z) { return 0.02f + 0.01f * x + z; }

struct Recorded {
  std::vector<float> observations, actions, rewards;
  double episode_return = 0.0;
  std::int64_t steps = 0;
  EpisodeEnd end = EpisodeEnd::step_limit;
  int ends = 0;
};

/// Records every copy's steps; copy c resets from its own stream and acts with skill z_c = 0.1 c.
/// It notes whether it was ever handed a non-finite observation.
struct Recorder {
  std::vector<Rng> streams;
  std::vector<float> skills;
  std::vector<Recorded> copies;
  int forwards = 0;
  bool saw_non_finite = false;

  explicit Recorder(int n) : copies(static_cast<std::size_t>(n)) {
    for (int c = 0; c < n; ++c) {
      streams.emplace_back(1000u + static_cast<std::uint64_t>(c));
      skills.push_back(0.1f * static_cast<float>(c));
    }
  }
  void begin(int c, Line& env, Eigen::Ref<Vector> z) {
    env.reset(streams[static_cast<std::size_t>(c)]);
    z[0] = skills[static_cast<std::size_t>(c)];
  }
  void act(ConstMatrixRef s, ConstMatrixRef z, Matrix& a, std::span<const int> copies_in_round) {
    ++forwards;
    CHECK(s.cols() == static_cast<Eigen::Index>(copies_in_round.size()));
    a.resize(1, s.cols());
    for (Eigen::Index i = 0; i < s.cols(); ++i) {
      if (!s.col(i).allFinite()) saw_non_finite = true;
      a(0, i) = policy(s(0, i), z(0, i));
    }
  }
  void transition(const roel::rl::CopyStep& step) {
    auto& r = copies[static_cast<std::size_t>(step.copy)];
    r.observations.push_back(step.observation[0]);
    r.actions.push_back(step.action[0]);
    r.rewards.push_back(step.result.reward);
  }
  void ended(int c, const roel::rl::EpisodeState& state, EpisodeEnd why) {
    auto& r = copies[static_cast<std::size_t>(c)];
    r.episode_return = state.episode_return;
    r.steps = state.step;
    r.end = why;
    ++r.ends;
  }
};

/// The oracle: copy c's episode by a plain loop, no engine.
Recorded alone(Line env, int c, int step_limit = 0) {
  Recorded r;
  Rng rng(1000u + static_cast<std::uint64_t>(c));
  env.reset(rng);
  const float z = 0.1f * static_cast<float>(c);
  for (;;) {
    const float x = env.observation()[0];
    Vector a(1);
    a[0] = policy(x, z);
    const StepResult s = env.step(a);
    r.observations.push_back(x);
    r.actions.push_back(a[0]);
    r.rewards.push_back(s.reward);
    r.episode_return += s.reward;
    ++r.steps;
    if (s.terminated) return r.end = EpisodeEnd::terminated, r;
    if (s.truncated) return r.end = EpisodeEnd::truncated, r;
    if (step_limit > 0 && r.steps >= step_limit) return r.end = EpisodeEnd::step_limit, r;
  }
}

std::vector<Line> lines(int n) {
  std::vector<Line> envs(static_cast<std::size_t>(n));
  for (int c = 0; c < n; ++c) envs[static_cast<std::size_t>(c)].limit = 20 + 7 * c;  // episodes of different lengths
  return envs;
}

Recorder play(std::vector<Line>& envs, int step_limit = 0) {
  std::vector<Line*> copies;
  for (auto& e : envs) copies.push_back(&e);
  roel::rl::EpisodeBatch<Line> batch(copies, 1);
  Recorder recorder(static_cast<int>(envs.size()));
  roel::rl::play_to_end(batch, recorder, step_limit);
  return recorder;
}

void check_same(const Recorded& a, const Recorded& b) {
  CHECK(a.observations == b.observations);
  CHECK(a.actions == b.actions);
  CHECK(a.rewards == b.rewards);
  CHECK(a.episode_return == b.episode_return);
  CHECK(a.steps == b.steps);
  CHECK(a.end == b.end);
}

}  // namespace

TEST_CASE("a lockstep batch plays each copy's episode as that copy alone, one forward per round") {
  auto envs = lines(5);
  const auto played = play(envs);
  std::int64_t longest = 0;
  for (int c = 0; c < 5; ++c) {
    CAPTURE(c);
    const Recorded oracle = alone(lines(5)[static_cast<std::size_t>(c)], c);
    check_same(played.copies[static_cast<std::size_t>(c)], oracle);
    CHECK(played.copies[static_cast<std::size_t>(c)].ends == 1);
    longest = std::max(longest, oracle.steps);
  }
  // The episodes differ in length; the batch made one forward per round, the longest's steps.
  CHECK(played.forwards == longest);
  CHECK_FALSE(played.saw_non_finite);
}

TEST_CASE("a batch gives the same episodes on one lane and on three") {
  auto one = lines(6);
  const auto on_one = play(one);
  roel::exec::LanePool pool(3);
  const roel::exec::LaneScope scope(&pool);
  auto three = lines(6);
  const auto on_three = play(three);
  for (int c = 0; c < 6; ++c)
    check_same(on_one.copies[static_cast<std::size_t>(c)], on_three.copies[static_cast<std::size_t>(c)]);
}

TEST_CASE("the engine's step limit, the environment's truncation and termination end episodes") {
  auto envs = lines(3);
  const auto limited = play(envs, 4);
  for (int c = 0; c < 3; ++c) {
    const auto& r = limited.copies[static_cast<std::size_t>(c)];
    CHECK(r.steps == 4);
    CHECK(r.end == EpisodeEnd::step_limit);
    check_same(r, alone(lines(3)[static_cast<std::size_t>(c)], c, 4));
  }
  // Copy 4 (skill 0.4) walks past x = 3 before its time limit; copy 0 is truncated at 20 steps.
  auto more = lines(5);
  const auto free = play(more);
  CHECK(free.copies[4].end == EpisodeEnd::terminated);
  CHECK(free.copies[0].end == EpisodeEnd::truncated);
  CHECK(free.copies[0].steps == 20);
}

TEST_CASE("the non-finite rule: a fault ends the copy's episode, its step is not used, others go on") {
  SUBCASE("a non-finite reward") {
    auto envs = lines(2);
    envs[1].fault = Line::Fault::reward;
    envs[1].fault_step = 3;
    const auto played = play(envs);
    const auto& r = played.copies[1];
    CHECK(r.end == EpisodeEnd::non_finite_reward);
    CHECK(roel::rl::is_fault(r.end));
    CHECK(r.steps == 3);  // steps 0, 1, 2 used; step 3 not
    CHECK(r.rewards.size() == 3);
    const Recorded oracle = alone(lines(2)[1], 1, 3);
    CHECK(r.rewards == oracle.rewards);
    CHECK(r.episode_return == oracle.episode_return);
    check_same(played.copies[0], alone(lines(2)[0], 0));  // the other copy is untouched
  }
  SUBCASE("a non-finite next observation") {
    auto envs = lines(2);
    envs[0].fault = Line::Fault::observation;
    envs[0].fault_step = 0;
    const auto played = play(envs);
    CHECK(played.copies[0].end == EpisodeEnd::non_finite_observation);
    CHECK(played.copies[0].steps == 0);
    CHECK(played.copies[0].rewards.empty());
    CHECK_FALSE(played.saw_non_finite);  // never acted on
    check_same(played.copies[1], alone(lines(2)[1], 1));
  }
  SUBCASE("a non-finite observation after the reset is never acted on") {
    auto envs = lines(3);
    envs[1].fault = Line::Fault::reset;
    const auto played = play(envs);
    CHECK(played.copies[1].end == EpisodeEnd::non_finite_observation_before_step);
    CHECK(played.copies[1].ends == 1);
    CHECK(played.copies[1].rewards.empty());
    CHECK_FALSE(played.saw_non_finite);
    check_same(played.copies[2], alone(lines(3)[2], 2));
  }
  CHECK_FALSE(roel::rl::is_fault(EpisodeEnd::truncated));
}

TEST_CASE("sequential episodes on one environment continue its driver's stream") {
  // play_episodes is a batch of one copy: three episodes in a row draw their resets one after
  // another from the same stream, as a plain loop over episodes does.
  Line env;
  env.limit = 5;
  Recorder recorder(1);
  roel::rl::play_episodes(env, 1, 3, recorder);
  CHECK(recorder.copies[0].ends == 3);
  CHECK(recorder.copies[0].rewards.size() == 15);
  Rng rng(1000u);
  Line oracle;
  std::vector<float> starts;
  for (int e = 0; e < 3; ++e) {
    oracle.reset(rng);
    starts.push_back(oracle.observation()[0]);
  }
  CHECK(recorder.copies[0].observations[0] == starts[0]);
  CHECK(recorder.copies[0].observations[5] == starts[1]);
  CHECK(recorder.copies[0].observations[10] == starts[2]);
}

TEST_CASE("bad use of the engine is refused with a roel::Error") {
  CHECK_THROWS_AS(roel::rl::EpisodeBatch<Line>({}, 1), roel::Error);
  CHECK_THROWS_WITH(roel::rl::EpisodeBatch<Line>({}, 1), doctest::Contains("at least one environment"));
  struct WrongWidth : Recorder {
    WrongWidth() : Recorder(1) {}
    void act(ConstMatrixRef s, ConstMatrixRef, Matrix& a, std::span<const int>) { a.resize(2, s.cols()); }
  } driver;
  Line env;
  roel::rl::EpisodeBatch<Line> batch({&env}, 1);
  CHECK_THROWS_WITH(batch.round(driver, 1, true), doctest::Contains("action_dim"));
}
