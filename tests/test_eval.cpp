// eval/: lockstep skill rollouts, the figure-3 normal fits, the figure-4 prediction error,
// skill selection by demonstration, demonstration files, the DADS-DR encoding region.
#include <doctest/doctest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include <roel/dads/learner.hpp>
#include <roel/envs/bipedal_walker.hpp>
#include <roel/envs/domain_randomization.hpp>
#include <roel/envs/point_mass.hpp>
#include <roel/eval/dynamics_error.hpp>
#include <roel/eval/skill_choice.hpp>
#include <roel/eval/skill_planning.hpp>
#include <roel/eval/skill_returns.hpp>
#include <roel/eval/skill_rollouts.hpp>
#include <roel/eval/skill_selection.hpp>
#include <roel/exec/serial.hpp>
#include <roel/exec/threads.hpp>

#include "support/fixtures.hpp"

namespace {

using Learner = roel::dads::DadsLearner<roel::envs::PointMass>;

roel::envs::PointMassEncoding wide_box() {
  roel::envs::PointMassEncoding e;
  e.box_size = 6.0;
  return e;
}

// The PointMass skill-discovery learner of test_dads_learner (8 skills, learned σ), trained
// once for every test case here that needs distinct skills.
const Learner& trained_learner() {
  static const Learner learner = [] {
    roel::dads::DadsLearnerConfig c;
    c.agent.sac.actor_hidden = c.agent.sac.critic_hidden = c.dynamics.hidden = {64, 64};
    c.agent.sac.batch_size = c.dynamics.batch_size = 128;
    c.agent.collect_steps = 200;
    c.agent.gradient_steps = 32;
    c.agent.replay_capacity = 5000;
    c.agent.sac.actor_learning_rate = c.agent.sac.critic_learning_rate = c.dynamics.learning_rate = 1e-3;
    c.dynamics.steps_per_iteration = 16;
    c.dynamics.variance = roel::nn::MixtureVariance::learned;
    c.agent.sac.alpha = 0.1;  // test_dads_learner's fixed-α SAC, no initial collection
    c.agent.sac.learn_alpha = false;
    c.agent.sac.reward_scale = 1.0;
    c.initial_collect_steps = 0;
    roel::Rng init(7);
    Learner l(c, roel::dads::DiscreteUniformPrior(8), init);
    roel::envs::PointMass env(wide_box(), 0);
    roel::Rng rng(8);
    for (int step = 0; step < 150; ++step) l.train_step(env, rng);
    return l;
  }();
  return learner;
}

std::filesystem::path temp_file(const std::string& name) { return roel::testing::scratch_dir("test_eval", name); }

}  // namespace

TEST_CASE("lockstep rollouts of a skill equal episodes run one at a time") {
  const Learner& learner = trained_learner();
  const roel::Vector z = roel::eval::one_hot_skill(3, 8);
  roel::Rng rng(11);
  const auto batch = roel::eval::rollout_skill(
      learner.agent().sac(), z, 5, [](int) { return roel::envs::PointMass(wide_box(), 0); }, rng, true);
  roel::Rng again(11);
  for (int e = 0; e < 5; ++e) {
    roel::envs::PointMass env(wide_box(), 0);
    roel::Rng episode(again.next());
    env.reset(episode);
    roel::nn::Mlp<float>::Workspace ws;
    roel::Matrix input, action;
    double total = 0.0;
    int steps = 0;
    for (;;) {
      // Equal up to the rounding of a batched product against a one-column one (OpenBLAS's
      // sgemm against its sgemv: 1.4e-6 relative seen at one step of episode 3).
      CHECK(batch.observations[e].col(steps).isApprox(roel::Vector(env.observation()), 1e-5f));
      learner.agent().sac().act_deterministic(env.observation(), z, ws, input, action);
      const auto r = env.step(action.col(0));
      total += r.reward;
      ++steps;
      if (r.terminated || r.truncated) break;
    }
    CHECK(batch.lengths[e] == steps);
    // A batched product sums in another order than a one-column one: equal up to float rounding.
    CHECK(batch.returns[e] == doctest::Approx(total).epsilon(1e-5));
  }
}

TEST_CASE("the skill that explains a demonstration best is the skill that made it") {
  const Learner& learner = trained_learner();
  int recovered = 0;
  for (int k = 0; k < 8; ++k) {
    roel::Rng rng(200 + k);
    const auto demo = roel::eval::rollout_skill(
        learner.agent().sac(), roel::eval::one_hot_skill(k, 8), 1,
        [](int) { return roel::envs::PointMass(wide_box(), 0); }, rng, true);
    const auto ll = roel::eval::demonstration_log_likelihoods(learner.skill_dynamics(), 8, demo.observations[0]);
    recovered += roel::eval::best_index(ll) == k;
  }
  MESSAGE(recovered << " of 8 skills recovered from their own demonstrations");
  CHECK(recovered >= 7);
}

namespace {

/// One episode of `policy`'s deterministic skill `z` on `env`, reset from `reset`, stepped here
/// rather than by the library's episode loops: the oracle of the returns of the cases below.
template <class Policy, class Env>
double return_by_hand(const Policy& policy, const roel::Vector& z, Env& env, roel::Rng& reset) {
  env.reset(reset);
  roel::nn::Mlp<float>::Workspace ws;
  roel::Matrix input, action;
  double total = 0.0;
  for (;;) {
    policy.act_deterministic(env.observation(), z, ws, input, action);
    const auto r = env.step(action.col(0));
    total += r.reward;
    if (r.terminated || r.truncated) return total;
  }
}

}  // namespace

TEST_CASE("a fine-tuning learner starts as the chosen skill: same actions, same returns, fresh critics") {
  // Any skill-conditioned actor will do (an untrained one: this case also runs under the
  // sanitizers, which the trained learner would take minutes to make).
  roel::dads::DadsLearnerConfig made_config;
  made_config.agent.sac.actor_hidden = made_config.agent.sac.critic_hidden = made_config.dynamics.hidden = {64, 64};
  roel::Rng made(7);
  const Learner learner(made_config, roel::dads::DiscreteUniformPrior(8), made);
  const auto& source = learner.agent().sac();
  const int k = 5;
  roel::rl::SacLearnerConfig config;
  config.sac.actor_hidden = config.sac.critic_hidden = {64, 64};
  config.warmup_steps = 1000;  // a fine-tuning learner acts from the skill at once: no random warm-up
  roel::Rng init(21);
  auto tuned =
      roel::eval::fine_tuning_learner<roel::envs::PointMass>(source, roel::eval::one_hot_skill(k, 8), config, init);
  CHECK(tuned.config().warmup_steps == 0);
  CHECK(tuned.skills().skill_dim() == 8);
  // Its episodes (SacLearner::evaluate) are the skill's episodes (rollout_skill), step for step.
  roel::Rng a(5);
  roel::envs::PointMass env(wide_box(), 0);
  const double tuned_return = tuned.evaluate(env, 1, a);
  roel::Rng c(5);  // evaluate resets from its stream: the same reset
  roel::envs::PointMass replay(wide_box(), 0);
  const double skill_return = return_by_hand(source, roel::eval::one_hot_skill(k, 8), replay, c);
  CHECK(tuned_return == doctest::Approx(skill_return).epsilon(1e-6));
  // The critics estimate the new (extrinsic) return from scratch: not the source's intrinsic ones.
  CHECK_FALSE(tuned.sac().critic1().parameters().isApprox(source.critic1().parameters()));
  CHECK(tuned.sac().actor().parameters() == source.actor().parameters());
}

TEST_CASE(
    "the walker's skill choice takes the skill with the best return, and fine-tuning reports the same skill before") {
  // An untrained walker agent (tiny networks): its skills differ only by chance, which is all
  // the choice needs — the oracle is each skill's mean return computed on its own.
  const int skills = 4;
  roel::Rng made(3);
  const roel::dads::DadsLearner<roel::envs::BipedalWalker> agent(roel::testing::tiny_dads_config(),
                                                                 roel::dads::DiscreteUniformPrior(skills), made);
  const auto& sac = agent.agent().sac();
  const auto encoding = roel::envs::TerrainEncoding::normal();
  std::vector<double> alone;
  for (int k = 0; k < skills; ++k) alone.push_back(roel::eval::mean_skill_return(sac, k, skills, encoding, 2, 9, 0));
  roel::exec::ThreadExecutor two(2);
  roel::exec::SerialExecutor one;
  const auto threaded = roel::eval::skill_with_best_return(sac, skills, encoding, 2, 9, two);
  const auto serial = roel::eval::skill_with_best_return(sac, skills, encoding, 2, 9, one);
  CHECK(threaded.scores == alone);
  CHECK(serial.scores == alone);
  // Each skill's return stepped by hand on the selection's first terrain (stream 0 of seed 9: the
  // terrain seed from its terrain stream, the reset from the first draw of its evaluation
  // stream). One episode: two run in lockstep, as one batch, whose products round apart from a
  // single column's, and a walker's episode magnifies that.
  for (int k = 0; k < skills; ++k) {
    CAPTURE(k);
    roel::Rng terrains = roel::Rng::stream(9, {0, std::uint64_t(k)}, roel::Purpose::terrain);
    roel::Rng resets = roel::Rng::stream(9, {0, std::uint64_t(k)}, roel::Purpose::evaluation);
    roel::envs::BipedalWalker env(encoding, terrains.next());
    roel::Rng reset(resets.next());
    const double by_hand = return_by_hand(sac, roel::eval::one_hot_skill(k, skills), env, reset);
    CHECK(roel::eval::mean_skill_return(sac, k, skills, encoding, 1, 9, 0) == doctest::Approx(by_hand).epsilon(1e-6));
  }
  CHECK(threaded.skill == static_cast<int>(std::max_element(alone.begin(), alone.end()) - alone.begin()));
  CHECK(alone[0] != alone[1]);  // the skills do act differently: the choice is not vacuous
  CHECK_THROWS_WITH_AS(roel::eval::skill_with_best_return(sac, skills, encoding, 0, 9, one),
                       doctest::Contains("episodes"), roel::Error);

  // Fine-tuning: the config is the skill's own loop; "before" is the untouched skill on the
  // training terrain, measured like "after"; training moves the actor.
  const auto config = roel::eval::fine_tuning_config(agent.config().agent, 1);
  CHECK(config.collect_steps == agent.config().agent.collect_steps);
  CHECK(config.evaluation_episodes == 1);
  const int k = threaded.skill;
  auto tuned = roel::eval::fine_tune_skill(sac, k, skills, config, encoding, 2, 1, 5);
  CHECK(tuned.learner.sac().actor().parameters() != sac.actor().parameters());
  roel::Rng init(1);
  auto untouched = roel::eval::fine_tuning_learner<roel::envs::BipedalWalker>(sac, roel::eval::one_hot_skill(k, skills),
                                                                              config, init);
  roel::envs::BipedalWalker env(encoding, roel::Rng::stream(5, {2}, roel::Purpose::terrain).next());
  roel::Rng before = roel::Rng::stream(5, {3}, roel::Purpose::evaluation);
  CHECK(tuned.return_before == untouched.evaluate(env, 1, before));
  // Both returns stepped by hand: the training terrain, reset from the evaluation stream; before
  // with the source's actor, after with the tuned one.
  const roel::Vector z = roel::eval::one_hot_skill(k, skills);
  roel::envs::BipedalWalker hand(encoding, roel::Rng::stream(5, {2}, roel::Purpose::terrain).next());
  roel::Rng hand_before = roel::Rng::stream(5, {3}, roel::Purpose::evaluation);
  CHECK(tuned.return_before == doctest::Approx(return_by_hand(sac, z, hand, hand_before)).epsilon(1e-6));
  roel::Rng hand_after = roel::Rng::stream(5, {3}, roel::Purpose::evaluation);
  CHECK(tuned.return_after == doctest::Approx(return_by_hand(tuned.learner.sac(), z, hand, hand_after)).epsilon(1e-6));
}

TEST_CASE("the skill dynamics predicts a skill's own episodes better than another skill's") {
  const Learner& learner = trained_learner();
  roel::Rng rng(5);
  const roel::Vector z0 = roel::eval::one_hot_skill(0, 8), z4 = roel::eval::one_hot_skill(4, 8);
  const auto episodes = roel::eval::rollout_skill(
      learner.agent().sac(), z0, 4, [](int) { return roel::envs::PointMass(wide_box(), 0); }, rng, true);
  std::vector<int> counts;
  const auto own = roel::eval::skill_prediction_error(learner.skill_dynamics(), z0, episodes, {0, 1}, &counts);
  const auto other = roel::eval::skill_prediction_error(learner.skill_dynamics(), z4, episodes, {0, 1});
  REQUIRE(own[0].size() == std::size_t(episodes.lengths[0]));
  CHECK(counts[0] == 4);
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return s / v.size();
  };
  MESSAGE("mean |error| own skill " << mean(own[0]) + mean(own[1]) << ", other skill "
                                    << mean(other[0]) + mean(other[1]));
  CHECK(mean(own[0]) + mean(own[1]) < 0.5 * (mean(other[0]) + mean(other[1])));
}

TEST_CASE("combine_skill_errors averages the skills running at each step, with their SD") {
  // Skill A: errors 1, 2 over two steps; skill B: 3 at step 0 only.
  const std::vector<std::vector<std::vector<double>>> per_skill{{{1.0, 2.0}}, {{3.0, 0.0}}};
  const std::vector<std::vector<int>> counts{{2, 1}, {1, 0}};
  const auto c = roel::eval::combine_skill_errors(per_skill, counts, {2});
  CHECK(c.mean[0][0] == doctest::Approx(2.0));
  CHECK(c.sd[0][0] == doctest::Approx(std::sqrt(2.0)));
  CHECK(c.mean[0][1] == doctest::Approx(2.0));
  CHECK(c.sd[0][1] == 0.0);
  CHECK(c.skills_at_step == std::vector<int>{2, 1});
}

TEST_CASE("fit_normal gives the empirical mean and n-1 standard deviation") {
  const auto f = roel::eval::fit_normal({1.0, 2.0, 3.0, 4.0});
  CHECK(f.mean == doctest::Approx(2.5));
  CHECK(f.sd == doctest::Approx(std::sqrt(5.0 / 3.0)));
  CHECK(f.density(2.5) == doctest::Approx(1.0 / (f.sd * std::sqrt(2 * M_PI))));
  const std::vector<roel::eval::NormalFit> fits{{0.0, 1.0, 3}, {2.0, 1.0, 3}};
  CHECK(roel::eval::dispersion_of_means(fits) == doctest::Approx(std::sqrt(2.0)));
  CHECK(roel::eval::mean_shift(fits, {{1.0, 1.0, 3}, {2.0, 1.0, 3}}) == doctest::Approx(0.5));
  CHECK_THROWS_AS(roel::eval::fit_normal({}), roel::Error);
}

TEST_CASE("a demonstration file of the wrong width or with a non-number is refused with its line") {
  const auto path = temp_file("demo.csv");
  {
    std::ofstream out(path);
    out << "# header\n0.1,0.2\n0.3,0.4,0.5\n";
  }
  CHECK_THROWS_WITH_AS(roel::eval::read_demonstration_csv(path.string(), 2),
                       doctest::Contains("demo.csv:3: key 'width' = 3: expected 2 numbers per line"), roel::Error);
  {
    std::ofstream out(path);
    out << "0.1,0.2\n0.3,abc\n";
  }
  CHECK_THROWS_WITH_AS(roel::eval::read_demonstration_csv(path.string(), 2), doctest::Contains("column 2"),
                       roel::Error);
  {
    std::ofstream out(path);
    out << roel::eval::demonstration_csv((roel::Matrix(2, 3) << 1, 2, 3, 4, 5, 6).finished());
  }
  const auto m = roel::eval::read_demonstration_csv(path.string(), 2);
  CHECK(m.cols() == 3);
  CHECK(m(1, 2) == 6.0f);
  std::filesystem::remove(path);
  CHECK_THROWS_WITH_AS(roel::eval::read_demonstration_csv(path.string(), 2), doctest::Contains("a readable CSV file"),
                       roel::Error);
}

TEST_CASE("the DADS-DR region spans the visited encodings and every draw lies inside it") {
  roel::envs::TerrainEncoding a = roel::envs::TerrainEncoding::flat(), b;
  b.ground_roughness = 2.4;
  b.pit_gap = {0.4, 1.6};
  roel::envs::TerrainEncoding c = b;
  c.ground_roughness = 1.0;
  c.stump_width = {1.0, 2.0};
  c.stump_height = {0.2, 0.6};
  c.stump_float = {0.0, 1.0};
  const std::vector<roel::envs::TerrainEncoding> visited{a, b, c};
  const auto region = roel::envs::EncodingRegion::spanned_by(visited);
  CHECK(region.low.ground_roughness == 0.0);
  CHECK(region.high.ground_roughness == 2.4);
  CHECK(region.pit_fraction == doctest::Approx(2.0 / 3.0));
  CHECK(region.stump_fraction == doctest::Approx(1.0 / 3.0));
  CHECK(region.stair_fraction == 0.0);
  roel::Rng rng(3);
  int pits = 0, stumps = 0;
  for (int i = 0; i < 300; ++i) {
    const auto e = region.sample(rng);
    CHECK(e.ground_roughness >= 0.0);
    CHECK(e.ground_roughness <= 2.4);
    if (e.has_pits()) {
      ++pits;
      CHECK(e.pit_gap.low >= 0.4);
      CHECK(e.pit_gap.high <= 1.6);
    }
    if (e.has_stumps()) {
      ++stumps;
      CHECK(e.stump_height.high <= 0.6);
    }
    CHECK_FALSE(e.has_stairs());
  }
  CHECK(pits == doctest::Approx(200).epsilon(0.2));
  CHECK(stumps == doctest::Approx(100).epsilon(0.3));
  // One encoding spans itself: DADS on gym's walker is the region of {normal}.
  const auto normal = roel::envs::TerrainEncoding::normal();
  const auto single = roel::envs::EncodingRegion::spanned_by(std::span<const roel::envs::TerrainEncoding>(&normal, 1));
  CHECK(single.sample(rng) == normal);
  CHECK(roel::envs::EncodingRegion::from_json(region.to_json(), "test").high == region.high);
}

TEST_CASE("a DADS-DR region is refused where a low exceeds its high or a draw could lack an obstacle's ranges") {
  const auto region = [](const std::string& low, const std::string& high, const std::string& fractions) {
    return [=] {
      roel::envs::EncodingRegion::from_json(
          nlohmann::json::parse(R"({"low": )" + low + R"(, "high": )" + high + ", " + fractions + "}"), "config.json");
    };
  };
  const std::string none = R"("pit_fraction": 0, "stump_fraction": 0, "stair_fraction": 0)";
  // std::clamp(x, 5, 1) in sample() is undefined behaviour.
  CHECK_THROWS_WITH_AS(region(R"({"ground_roughness": 5})", R"({"ground_roughness": 1})", none)(),
                       "config.json: key 'low.ground_roughness' = 5: expected at most high.ground_roughness = 1",
                       roel::Error);
  CHECK_THROWS_WITH_AS(region(R"({"pit_gap": [2, 3]})", R"({"pit_gap": [1, 3]})", none)(),
                       "config.json: key 'low.pit_gap' = [2, 3]: expected bounds at most high.pit_gap = [1, 3]",
                       roel::Error);
  CHECK_THROWS_WITH_AS(region(R"({"pit_gap": [1, 4]})", R"({"pit_gap": [1, 3]})", none)(),
                       "config.json: key 'low.pit_gap' = [1, 4]: expected bounds at most high.pit_gap = [1, 3]",
                       roel::Error);
  // Stumps in high only: a draw takes stump_width from [0, 2], so [0, 0] (a partial stump) can come out.
  const std::string stumps = R"({"stump_width": [1, 2], "stump_height": [0, 0.4], "stump_float": [0, 1]})";
  CHECK_THROWS_WITH_AS(
      region("{}", stumps, R"("pit_fraction": 0, "stump_fraction": 1, "stair_fraction": 0)")(),
      "config.json: key 'low.stump_width' = [0, 0]: expected stumps configured in low, as stump_fraction = 1 draws them",
      roel::Error);
  CHECK_THROWS_WITH_AS(region(stumps, "{}", none)(),
                       "config.json: key 'low.stump_width' = [1, 2]: expected bounds at most high.stump_width = [0, 0]",
                       roel::Error);
  // What spanned_by makes is accepted, and a region without a type's draws may leave it out of low.
  CHECK_NOTHROW(region("{}", stumps, none)());
  CHECK_NOTHROW(region(stumps, stumps, R"("pit_fraction": 0, "stump_fraction": 0.5, "stair_fraction": 0)")());
  // A region made in code is checked by the walker before its first reset draws from it.
  roel::envs::EncodingRegion made;
  made.low.ground_roughness = 2.0;
  CHECK_THROWS_WITH_AS(roel::envs::DomainRandomizedWalker{made},
                       doctest::Contains("DomainRandomizedWalker region: key 'low.ground_roughness' = 2"), roel::Error);
}

TEST_CASE("the DomainRandomizedWalker draws a new encoding from its region at every reset") {
  roel::envs::TerrainEncoding rough = roel::envs::TerrainEncoding::normal();
  rough.ground_roughness = 3.0;
  const std::vector<roel::envs::TerrainEncoding> visited{roel::envs::TerrainEncoding::flat(), rough};
  roel::envs::DomainRandomizedWalker env(roel::envs::EncodingRegion::spanned_by(visited));
  CHECK_THROWS_AS(env.observation(), roel::Error);
  roel::Rng rng(1);
  std::vector<double> seen;
  for (int i = 0; i < 5; ++i) {
    env.reset(rng);
    seen.push_back(env.encoding().ground_roughness);
    CHECK(env.observation().allFinite());
    CHECK_FALSE(env.step(roel::Vector::Zero(4)).terminated);
  }
  std::sort(seen.begin(), seen.end());
  CHECK(seen.front() < seen.back());
}

namespace {

/// A course of one coordinate: each step moves the walker by its action; the first obstacle is
/// at 5. What a skill "travels" and whether it "reaches the first obstacle" is known exactly.
struct Line {
  static constexpr int observation_dim = 1;
  static constexpr int action_dim = 1;
  roel::Vector x = roel::Vector::Zero(1);
  int steps = 0;
  int limit = 8;
  void reset(roel::Rng&) {
    x.setZero();
    steps = 0;
  }
  roel::StepResult step(roel::ConstVectorRef a) {
    x[0] += a[0];
    return {0.0f, false, ++steps >= limit};
  }
  const roel::Vector& observation() const { return x; }
  double course_position() const { return x[0]; }
  double first_obstacle_position() const { return 5.0; }
};

/// Acts a = 0.5 · z (deterministic), whatever the observation.
struct SkillTimesHalf {
  int skill_dim() const { return 1; }
  void act_deterministic(roel::ConstMatrixRef, roel::ConstMatrixRef skills, roel::nn::Mlp<float>::Workspace&,
                         roel::Matrix&, roel::Matrix& actions) const {
    actions = 0.5f * skills;
  }
};

}  // namespace

TEST_CASE("skill rollouts measure how far each episode travels and whether it meets the first obstacle") {
  roel::Rng rng(3);
  roel::Vector z(1);
  z << 1.0f;  // 8 steps of 0.5: 4 m, short of the obstacle at 5
  auto slow = roel::eval::rollout_skill(
      SkillTimesHalf{}, z, 3, [](int) { return Line{}; }, rng);
  REQUIRE(slow.displacements.size() == 3);
  for (std::size_t e = 0; e < 3; ++e) {
    CHECK(slow.displacements[e] == doctest::Approx(4.0));
    CHECK_FALSE(slow.reached_first_obstacle[e]);
  }
  z << 1.6f;  // 8 × 0.8 = 6.4 m: past it
  auto fast = roel::eval::rollout_skill(
      SkillTimesHalf{}, z, 2, [](int) { return Line{}; }, rng);
  CHECK(fast.displacements[0] == doctest::Approx(6.4));
  CHECK(fast.reached_first_obstacle[1]);
  z << -2.0f;  // backwards: −8 m, never reaches it
  auto back = roel::eval::rollout_skill(
      SkillTimesHalf{}, z, 1, [](int) { return Line{}; }, rng);
  CHECK(back.displacements[0] == doctest::Approx(-8.0));
  CHECK_FALSE(back.reached_first_obstacle[0]);
}

TEST_CASE("a skill schedule switches skills inside an episode") {
  roel::Rng rng(3);
  // Skill 1.0 for the first 3 steps (1.5 m), then −0.4 for the other 5 (−1 m).
  auto switched = roel::eval::rollout_skills(
      SkillTimesHalf{}, 2, [](int) { return Line{}; }, rng,
      [](int, int t, roel::ConstVectorRef, Eigen::Ref<roel::Vector> z) { z[0] = t < 3 ? 1.0f : -0.4f; });
  CHECK(switched.displacements[0] == doctest::Approx(0.5));
  CHECK(switched.displacements[1] == doctest::Approx(0.5));
}

namespace {

/// A skill dynamics model whose predictions are known by hand: state (x, gear). Skill 0 moves
/// x by 1 and drops the gear to 0; skill 1 stays and raises the gear by 1; skill 2 moves x by
/// the gear. Greedy choice takes skill 0; two skills ahead, 1 then 2 goes farther.
struct GearDynamics {
  struct Config {
    int observation_dim = 2;
    int skill_dim = 3;
    std::vector<int> predicted_dimensions;
  };
  Config c;
  const Config& config() const { return c; }
  roel::Matrix predict_next(const roel::Matrix& s, const roel::Matrix& z) const {
    roel::Matrix next = s;
    for (Eigen::Index i = 0; i < s.cols(); ++i) {
      if (z(0, i) == 1.0f) next.col(i) << s(0, i) + 1.0f, 0.0f;
      if (z(1, i) == 1.0f) next(1, i) = s(1, i) + 1.0f;
      if (z(2, i) == 1.0f) next(0, i) = s(0, i) + s(1, i);
    }
    return next;
  }
};

const auto progress_in_x = [](const roel::Matrix& s, const roel::Matrix& next, roel::Vector& r) {
  r = (next.row(0) - s.row(0)).transpose();
};

}  // namespace

TEST_CASE("the skill planner's predicted returns are the model's, step by step") {
  GearDynamics model;
  roel::eval::SkillPlannerConfig config;
  config.planning_horizon = 2;
  config.primitive_horizon = 5;
  roel::eval::SkillPlanner<GearDynamics> planner(model, config);
  roel::Vector start(2);
  start << 0.0f, 0.0f;
  roel::Vector returns;
  // (0, 0): 10 × 1. (0, 2): 5, gear 0. (1, 2): gear 5 after five steps, then 5 × 5 = 25. (1, 1): 0. (2, 0): 0 + 5.
  planner.predicted_returns(start, {0, 0, 0, 2, 1, 2, 1, 1, 2, 0}, progress_in_x, returns);
  REQUIRE(returns.size() == 5);
  CHECK(returns[0] == doctest::Approx(10.0));
  CHECK(returns[1] == doctest::Approx(5.0));
  CHECK(returns[2] == doctest::Approx(25.0));
  CHECK(returns[3] == doctest::Approx(0.0));
  CHECK(returns[4] == doctest::Approx(5.0));
  // Bounded states: the gear stops at 2, so (1, 2) covers 5 × 2 = 10; x is capped at 7.
  roel::Vector low(2), high(2);
  low << -100.0f, 0.0f;
  high << 7.0f, 2.0f;
  planner.bound_states(low, high);
  planner.predicted_returns(start, {1, 2, 0, 0}, progress_in_x, returns);
  CHECK(returns[0] == doctest::Approx(7.0));  // 2, 4, 6, then 7 and 7: the cap
  CHECK(returns[1] == doctest::Approx(7.0));  // 1 … 7 and held there
  CHECK_THROWS_AS(planner.bound_states(high, low), roel::Error);
}

TEST_CASE("the skill planner looks ahead: it starts with the skill whose sequel goes farthest, not the greedy one") {
  GearDynamics model;
  roel::eval::SkillPlannerConfig config;
  config.planning_horizon = 2;
  config.primitive_horizon = 5;
  roel::Rng rng(11);
  roel::Vector start(2);
  start << 0.0f, 0.0f;
  for (int trial = 0; trial < 5; ++trial) {
    roel::eval::SkillPlanner<GearDynamics> planner(model, config);
    double predicted = 0.0;
    CHECK(planner.plan(start, progress_in_x, rng, &predicted) == 1);  // 1 then 2: 25; greedy 0 then 0: 10
    CHECK(predicted == doctest::Approx(25.0));
    // The plan shifted: its next step already favours skill 2 from the geared-up state.
    roel::Vector geared(2);
    geared << 0.0f, 5.0f;
    CHECK(planner.plan(geared, progress_in_x, rng) == 2);
  }
  // One skill ahead only, the greedy choice is right by the model.
  config.planning_horizon = 1;
  roel::eval::SkillPlanner<GearDynamics> myopic(model, config);
  CHECK(myopic.plan(start, progress_in_x, rng) == 0);
}

TEST_CASE("the skill planner refuses settings out of range, naming them") {
  GearDynamics model;
  roel::eval::SkillPlannerConfig config;
  config.candidates = 0;
  CHECK_THROWS_WITH_AS(roel::eval::SkillPlanner<GearDynamics>(model, config), doctest::Contains("candidates"),
                       roel::Error);
  config = {};
  config.exploration = 1.5;
  CHECK_THROWS_WITH_AS(roel::eval::SkillPlanner<GearDynamics>(model, config), doctest::Contains("exploration"),
                       roel::Error);
}

TEST_CASE("the walker's first obstacle: none on flat terrain, past the start pad on the out-of-sample terrain") {
  roel::Rng rng(1);
  roel::envs::BipedalWalker flat(roel::envs::TerrainEncoding::flat(), 2);
  flat.reset(rng);
  CHECK(std::isinf(flat.first_obstacle_position()));
  roel::envs::BipedalWalker oos(roel::envs::TerrainEncoding::out_of_sample_test(), 2);
  oos.reset(rng);
  const double start = oos.course_position();
  CHECK(std::isfinite(oos.first_obstacle_position()));
  // gym's walker starts mid start pad (TERRAIN_STARTPAD = 20 steps of 14/30 m); obstacles follow it.
  CHECK(oos.first_obstacle_position() > start);
  CHECK(oos.first_obstacle_position() >= 20 * 14.0 / 30.0);
}
