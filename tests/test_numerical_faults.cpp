// Numerical faults: a NaN or infinity in a reward, loss, gradient, parameter or observation is
// detected; the learner rolls back to its last good parameters, records the fault, and training
// goes on; POET logs the faults in the iteration's metrics line and the run completes; scoring
// ends an episode at a non-finite observation. The NaNs
// are injected: a reward policy that poisons one relabelling, parameters overwritten between
// rounds, and an environment whose observation turns NaN at one step.
#include <doctest/doctest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>

#include <roel/envs/point_mass.hpp>
#include <roel/roel.hpp>

namespace fs = std::filesystem;

namespace {

constexpr float not_a_number = std::numeric_limits<float>::quiet_NaN();

/// The stored reward, except on relabelling number `poison_at`, where one entry becomes `poison`.
struct PoisonedReward {
  int calls = 0;
  int poison_at = -1;
  float poison = not_a_number;
  void relabel(const roel::rl::TransitionBatch& batch, Eigen::Ref<roel::Vector> rewards) {
    rewards = batch.rewards;
    if (++calls == poison_at) rewards[0] = poison;
  }
};

/// PointMass whose observation is NaN after step `poison_step` of its life (counted across
/// episodes), as a simulator fault would make it; the next reset clears it.
struct PoisonedPointMass {
  using Encoding = roel::envs::PointMassEncoding;
  static constexpr int observation_dim = roel::envs::PointMass::observation_dim;
  static constexpr int action_dim = roel::envs::PointMass::action_dim;
  PoisonedPointMass(const Encoding& e, std::uint64_t seed, int poison_step = 5)
      : env(e, seed), poison_step(poison_step) {}
  void reset(roel::Rng& rng) {
    env.reset(rng);
    poisoned = false;
  }
  roel::StepResult step(roel::ConstVectorRef action) {
    auto result = env.step(action);
    poisoned = ++steps == poison_step;
    if (poisoned && truncate_instead) {  // the oracle's twin: a clean episode that ends here
      poisoned = false;
      result.truncated = true;
    }
    return result;
  }
  const roel::envs::PointMass::Observation& observation() const {
    return poisoned ? nan_observation : env.observation();
  }
  const Encoding& encoding() const { return env.encoding(); }

  roel::envs::PointMass env;
  int poison_step;
  bool truncate_instead = false;
  int steps = 0;
  bool poisoned = false;
  roel::envs::PointMass::Observation nan_observation = roel::envs::PointMass::Observation::Constant(not_a_number);
};
static_assert(roel::EvolvableEnvironment<PoisonedPointMass>);

roel::rl::SacLearnerConfig tiny_sac() {
  roel::rl::SacLearnerConfig c;
  c.sac.actor_hidden = {16};
  c.sac.critic_hidden = {16};
  c.sac.batch_size = 16;
  c.collect_steps = 40;
  c.gradient_steps = 8;
  c.warmup_steps = 40;
  c.replay_capacity = 400;
  c.evaluation_episodes = 1;
  return c;
}

roel::dads::DadsLearnerConfig tiny_dads() {
  roel::dads::DadsLearnerConfig c;
  c.agent = tiny_sac();
  c.agent.warmup_steps = 0;
  c.dynamics.hidden = {16};
  c.dynamics.batch_size = 16;
  c.dynamics.steps_per_iteration = 4;
  return c;
}

using PoisonableSac = roel::rl::SacLearner<roel::envs::PointMass, PoisonedReward>;

/// A learner with one clean round of updates behind it.
PoisonableSac trained_sac(roel::envs::PointMass& env, roel::Rng& rng) {
  roel::Rng init(1);
  PoisonableSac learner(tiny_sac(), init);
  learner.collect(env, 60, rng);
  REQUIRE(learner.update(8, rng) == 8);
  REQUIRE(learner.take_numerical_faults().empty());
  return learner;
}

}  // namespace

TEST_CASE("a NaN reward stops the SAC update; the learner rolls back, records it, and trains on") {
  roel::envs::PointMass env(roel::envs::PointMassEncoding{}, 0);
  roel::Rng rng(2);
  auto learner = trained_sac(env, rng);
  const roel::Vector actor = learner.sac().actor().parameters();
  const roel::Vector critic = learner.sac().critic1().parameters();
  const auto updates = learner.sac().updates();
  learner.sac().reward().poison_at = learner.sac().reward().calls + 3;  // the 3rd update of the next round

  CHECK(learner.update(8, rng) == 2);                  // two updates made, the third refused
  CHECK(learner.sac().actor().parameters() == actor);  // back to the last good round, exactly
  CHECK(learner.sac().critic1().parameters() == critic);
  CHECK(learner.sac().updates() == updates);
  const auto faults = learner.take_numerical_faults();
  REQUIRE(faults.size() == 1);
  CHECK(faults[0].component == "sac");
  CHECK(faults[0].detail == "non-finite relabelled reward");
  CHECK(faults[0].action.find("rolled back") != std::string::npos);
  CHECK(learner.take_numerical_faults().empty());  // taken once

  CHECK(learner.update(8, rng) == 8);  // training goes on
  CHECK(learner.sac().actor().parameters() != actor);
  CHECK(learner.sac().finite());
  CHECK(learner.take_numerical_faults().empty());
}

TEST_CASE("an overflowing loss is caught before it reaches the parameters") {
  roel::envs::PointMass env(roel::envs::PointMassEncoding{}, 0);
  roel::Rng rng(3);
  auto learner = trained_sac(env, rng);
  const roel::Vector critic = learner.sac().critic1().parameters();
  learner.sac().reward().poison = 3e38f;  // finite, but its square overflows the critic loss
  learner.sac().reward().poison_at = learner.sac().reward().calls + 1;
  CHECK(learner.update(8, rng) == 0);
  CHECK(learner.sac().critic1().parameters() == critic);
  const auto faults = learner.take_numerical_faults();
  REQUIRE(faults.size() == 1);
  CHECK(faults[0].detail == "non-finite critic loss");
}

TEST_CASE("NaN parameters found at the next round are rolled back to the last good round") {
  roel::envs::PointMass env(roel::envs::PointMassEncoding{}, 0);
  roel::Rng rng(4);
  auto learner = trained_sac(env, rng);
  const roel::Vector actor = learner.sac().actor().parameters();
  learner.sac().actor().parameters()[3] = not_a_number;  // e.g. a bit flip in memory
  CHECK(learner.update(8, rng) == 8);
  const auto faults = learner.take_numerical_faults();
  REQUIRE(faults.size() == 1);
  CHECK(faults[0].detail == "non-finite parameters (before updates)");
  CHECK(learner.sac().finite());
  CHECK(learner.sac().actor().parameters() != actor);  // rolled back, then 8 good updates
  // A copy holds no rollback state of its own until its first round; a copy with NaN
  // parameters has nothing to roll back to and says so.
  auto copy = learner;
  copy.sac().actor().parameters()[0] = not_a_number;
  CHECK_THROWS_WITH_AS(copy.update(1, rng), doctest::Contains("no good state to roll back to"), roel::Error);
}

TEST_CASE("a non-finite observation is neither acted on nor stored; the episode restarts") {
  roel::Rng init(5), rng(6);
  roel::rl::SacLearner<PoisonedPointMass> learner(tiny_sac(), init);
  PoisonedPointMass env(roel::envs::PointMassEncoding{}, 0, /*poison_step=*/7);
  learner.collect(env, 40, rng);
  CHECK(learner.environment_steps() == 40);
  CHECK(learner.replay().size() == 39);  // the poisoned transition was dropped
  const auto& stored = learner.replay().storage();
  CHECK(stored.observations.leftCols(learner.replay().size()).allFinite());
  CHECK(stored.next_observations.leftCols(learner.replay().size()).allFinite());
  const auto faults = learner.take_numerical_faults();
  REQUIRE(faults.size() == 1);
  CHECK(faults[0].component == "environment");
  CHECK(faults[0].detail == "non-finite observation");
  CHECK(faults[0].environment_steps == 7);  // the poisoned step counts as taken
}

TEST_CASE("NaN skill dynamics are rolled back and the DADS step goes on") {
  using Dads = roel::dads::DadsLearner<roel::envs::PointMass>;
  roel::Rng init(7), rng(8);
  Dads learner(tiny_dads(), roel::dads::DiscreteUniformPrior(4), init);
  roel::envs::PointMass env(roel::envs::PointMassEncoding{}, 0);
  learner.train_step(env, rng);
  REQUIRE(learner.take_numerical_faults().empty());
  learner.skill_dynamics().network().parameters()[0] = not_a_number;
  const auto report = learner.train_step(env, rng);
  CHECK(std::isfinite(report.dynamics_loss));
  CHECK(learner.skill_dynamics().finite());
  CHECK(learner.agent().sac().finite());  // the SAC updates saw finite DADS rewards
  CHECK(report.updates == tiny_dads().agent.gradient_steps);
  const auto faults = learner.take_numerical_faults();
  REQUIRE(faults.size() == 1);
  CHECK(faults[0].component == "skill_dynamics");
  CHECK(faults[0].detail == "non-finite parameters (before training)");
}

TEST_CASE("a checkpoint holding NaN parameters is refused on load") {
  roel::envs::PointMass env(roel::envs::PointMassEncoding{}, 0);
  roel::Rng rng(9);
  auto learner = trained_sac(env, rng);
  roel::io::TensorFile file;
  learner.save(file, "pair0");
  for (auto& t : file.tensors)
    if (t.name == "pair0.sac.critic1.0.weight") t.data[1] = not_a_number;
  CHECK_THROWS_WITH_AS(learner.load(file, "pair0"), doctest::Contains("non-finite"), roel::Error);
}

TEST_CASE("unreported faults travel with a saved agent") {
  roel::Rng init(10), rng(11);
  roel::rl::SacLearner<PoisonedPointMass> learner(tiny_sac(), init);
  PoisonedPointMass env(roel::envs::PointMassEncoding{}, 0);
  learner.collect(env, 20, rng);
  roel::io::TensorFile file;
  learner.save(file, "a");
  roel::Rng other(12);
  roel::rl::SacLearner<PoisonedPointMass> restored(tiny_sac(), other);
  restored.load(roel::io::parse_safetensors(roel::io::serialize_safetensors(file), "mem"), "a");
  const auto faults = learner.take_numerical_faults();
  REQUIRE(faults.size() == 1);  // the NaN observation at step 5
  CHECK(faults[0].detail == "non-finite observation");
  CHECK(restored.take_numerical_faults() == faults);
  CHECK(restored.take_numerical_faults().empty());
}

TEST_CASE("scoring ends an episode at a non-finite observation instead of acting on it") {
  using Dads = roel::dads::DadsLearner<PoisonedPointMass>;
  roel::Rng init(14);
  auto dads_config = tiny_dads();
  auto sac_config = tiny_sac();
  dads_config.agent.evaluation_episodes = sac_config.evaluation_episodes = 3;
  Dads dads(dads_config, roel::dads::DiscreteUniformPrior(4), init);
  roel::rl::SacLearner<PoisonedPointMass> sac(sac_config, init);
  // Oracle: the same episodes on a twin environment that truncates where the fault strikes — the
  // first episode cut short, the other two whole. One rule for both scores (the episode engine,
  // rl/episodes.hpp): the step into the NaN observation is not used, its reward counted nowhere,
  // so each twin ends after step 2.
  auto twin = [](int end) {
    PoisonedPointMass env(roel::envs::PointMassEncoding{}, 0, end);
    env.truncate_instead = true;
    return env;
  };
  PoisonedPointMass a(roel::envs::PointMassEncoding{}, 0, 3), b(roel::envs::PointMassEncoding{}, 0, 3);
  auto a_twin = twin(2), b_twin = twin(2);
  roel::Rng r1(15), r2(15), r3(15), r4(15);
  const double dads_score = dads.score(a, r1), sac_score = sac.score(b, r3);
  CHECK(dads_score == dads.score(a_twin, r2));
  CHECK(sac_score == sac.score(b_twin, r4));
  CHECK(sac_score != 0.0);
  CHECK(r1.state().words == r2.state().words);  // the same draws: resets, skills and alternatives
  CHECK(a.steps > 3);                           // the later episodes were played
}

TEST_CASE("a POET run whose environments emit NaN observations goes on and logs each fault") {
  using Dads = roel::dads::DadsLearner<PoisonedPointMass>;
  roel::poet::PoetConfig config;
  config.seed = 1;
  config.iterations = 3;
  config.training_steps_per_iteration = 2;
  config.reproduce_every = 100;  // one pair: every environment is trained in before it is scored
  roel::Rng init(13);
  roel::exec::SerialExecutor serial;
  roel::poet::POET<PoisonedPointMass, Dads, roel::poet::PataEc, roel::exec::SerialExecutor> poet(
      config, roel::envs::PointMassEncoding{}, Dads(tiny_dads(), roel::dads::DiscreteUniformPrior(4), init), serial);
  const fs::path dir = fs::temp_directory_path() / ("roel_test_numerical_faults_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  poet.run(dir);
  CHECK(poet.iteration() == 3);
  const auto lines = roel::io::RunDirectory(dir).read_metrics();
  REQUIRE(lines.size() == 3);
  for (const auto& line : lines) {
    REQUIRE(line.contains("numerical_faults"));
    REQUIRE(line["numerical_faults"].size() == 1);  // one fresh environment per iteration, one poisoned step
    CHECK(line["numerical_faults"][0]["pair"] == 0);
    CHECK(line["numerical_faults"][0]["component"] == "environment");
    CHECK(std::isfinite(line["pairs"][0]["score"].get<double>()));
  }
  CHECK(poet.active()[0].agent.agent().sac().finite());
  // The run's checkpoints hold no pending faults and resume cleanly.
  auto resumed = decltype(poet)::resume(dir, Dads(tiny_dads(), roel::dads::DiscreteUniformPrior(4), init), serial);
  CHECK(resumed.iteration() == 3);
  fs::remove_all(dir);
}
