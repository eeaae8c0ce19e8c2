// Reading trained runs back (run/trained_run.hpp): a run made through the library — a POET run,
// a single-learner run, or either exported as evaluation weights — loads its agent with the
// weights it was trained to, whichever reader asks; what a run lacks is a clear error.
#include <doctest/doctest.h>

#include <filesystem>
#include <string>
#include <vector>

#include <roel/dads/settings.hpp>
#include <roel/envs/point_mass.hpp>
#include <roel/exec/serial.hpp>
#include <roel/poet/loop.hpp>
#include <roel/poet/novelty.hpp>
#include <roel/run/learner_run.hpp>
#include <roel/run/trained_run.hpp>

#include "support/fixtures.hpp"

namespace fs = std::filesystem;

namespace {

using Learner = roel::dads::DadsLearner<roel::envs::PointMass>;
using Poet = roel::poet::POET<roel::envs::PointMass, Learner, roel::poet::PataEc, roel::exec::SerialExecutor>;

/// A tiny DADS learner as flat settings: what a program stores under "dads".
roel::dads::DadsSettings tiny_settings() {
  roel::dads::DadsSettings s;
  s.skills = 3;
  s.hidden = {8};
  s.collect_steps = 40;
  s.gradient_steps = 2;
  s.dynamics_steps = 1;
  s.batch_size = 16;
  s.replay_capacity = 200;
  s.initial_collect_steps = 20;
  s.evaluation_episodes = 1;
  return s;
}

std::vector<float> actor_of(const Learner& l) {
  const auto& theta = l.agent().sac().actor().parameters();
  return {theta.data(), theta.data() + theta.size()};
}
std::vector<float> dynamics_of(const Learner& l) {
  const auto& theta = l.skill_dynamics().network().parameters();
  return {theta.data(), theta.data() + theta.size()};
}

/// The agent `run` holds, made as every reader makes it: from the settings the run stored.
Learner reload(const roel::run::TrainedRun& run, std::optional<std::uint64_t> pair = std::nullopt,
               std::uint64_t* chosen = nullptr) {
  const auto settings = roel::dads::DadsSettings::of_run_config(run.config, run.where());
  return roel::run::load_agent(run, settings.make_learner<roel::envs::PointMass>(run.seed), pair, chosen);
}

}  // namespace

TEST_CASE("a POET run made through the library loads each active pair's agent as trained") {
  const fs::path dir = roel::testing::scratch_dir("test_runs", "poet");
  const auto settings = tiny_settings();
  auto config = roel::testing::tiny_poet_config({.seed = 5, .iterations = 3, .capacity = 3, .reproduce_every = 1});
  roel::exec::SerialExecutor serial;
  Poet poet(config, roel::envs::PointMassEncoding{}, settings.make_learner<roel::envs::PointMass>(config.seed), serial);
  poet.run(dir, {{"dads", settings.to_json()}});
  REQUIRE(poet.active().size() >= 2);  // a child was admitted: the choice of pair matters

  const auto run = roel::run::open_trained_run(dir);
  CHECK(run.kind == roel::run::RunKind::poet);
  CHECK(run.seed == 5);
  CHECK_FALSE(run.exported);
  std::uint64_t chosen = 999;
  const Learner oldest = reload(run, std::nullopt, &chosen);
  std::uint64_t oldest_id = poet.active().front().id;
  for (const auto& p : poet.active()) oldest_id = std::min(oldest_id, p.id);
  CHECK(chosen == oldest_id);
  for (const auto& p : poet.active()) {
    const Learner loaded = reload(run, p.id);
    CHECK(actor_of(loaded) == actor_of(p.agent));
    CHECK(dynamics_of(loaded) == dynamics_of(p.agent));
    if (p.id == oldest_id) CHECK(actor_of(oldest) == actor_of(p.agent));
  }
  CHECK_THROWS_WITH_AS(reload(run, 77), doctest::Contains("an active pair id of the latest checkpoint"), roel::Error);
}

TEST_CASE("a single-learner run loads its one agent; exported weights load like the run") {
  const fs::path dir = roel::testing::scratch_dir("test_runs", "learner");
  const auto settings = tiny_settings();
  using Run = roel::run::LearnerRun<roel::envs::PointMass, Learner>;
  auto made =
      Run::create(dir, {7, 2, 1}, settings.make_learner<roel::envs::PointMass>(7), {{"dads", settings.to_json()}});
  roel::envs::PointMass env(roel::envs::PointMassEncoding{}, 0);
  made.run(env);

  const auto run = roel::run::open_trained_run(dir);
  CHECK(run.kind == roel::run::RunKind::learner);
  CHECK(run.seed == 7);
  const Learner loaded = reload(run);
  CHECK(actor_of(loaded) == actor_of(made.agent()));
  CHECK(dynamics_of(loaded) == dynamics_of(made.agent()));
  CHECK_THROWS_WITH_AS(reload(run, 0), doctest::Contains("a single-learner run has one agent"), roel::Error);

  // Exported: config.json and the evaluation weights, no checkpoints.
  const fs::path out = roel::testing::scratch_dir("test_runs", "exported");
  fs::create_directories(out);
  fs::copy_file(dir / "config.json", out / "config.json");
  roel::io::TensorFile weights;
  made.agent().save_evaluation(weights, "agent");
  roel::io::save_safetensors(out / roel::run::evaluation_weights_file, weights);
  const auto exported = roel::run::open_trained_run(out);
  CHECK(exported.exported);
  const Learner from_export = reload(exported);
  CHECK(actor_of(from_export) == actor_of(made.agent()));
  CHECK(dynamics_of(from_export) == dynamics_of(made.agent()));
  CHECK_THROWS_WITH_AS(reload(exported, 3), doctest::Contains("evaluation weights hold one agent"), roel::Error);
}

TEST_CASE("what a run directory lacks is named: no config, no learner settings, no checkpoint") {
  const fs::path empty = roel::testing::scratch_dir("test_runs", "empty");
  fs::create_directories(empty);
  CHECK_THROWS_WITH_AS(roel::run::open_trained_run(empty), doctest::Contains("not a run directory (no config.json)"),
                       roel::Error);

  const fs::path bare = roel::testing::scratch_dir("test_runs", "bare");
  using Run = roel::run::LearnerRun<roel::envs::PointMass, Learner>;
  (void)Run::create(bare, {1, 2, 1}, tiny_settings().make_learner<roel::envs::PointMass>(1));  // no "dads" stored
  const auto run = roel::run::open_trained_run(bare);
  CHECK_THROWS_WITH_AS(roel::dads::DadsSettings::of_run_config(run.config, run.where()),
                       doctest::Contains("no 'dads' learner settings"), roel::Error);
  CHECK_THROWS_WITH_AS(roel::run::load_agent(run, tiny_settings().make_learner<roel::envs::PointMass>(1)),
                       doctest::Contains("no checkpoint yet"), roel::Error);

  const fs::path neither = roel::testing::scratch_dir("test_runs", "neither");
  fs::create_directories(neither);
  roel::io::write_file_atomically(neither / "config.json", "{\"learner\": \"dads\"}\n");
  CHECK_THROWS_WITH_AS(roel::run::open_trained_run(neither), doctest::Contains("'poet'"), roel::Error);
}
