// EsLearner (original POET's learner): the ES gradient estimate, learning on PointMass,
// save/load, validation, and original POET (ES + encoding distance) through the same loop.
#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <roel/envs/point_mass.hpp>
#include <roel/rl/es.hpp>
#include <roel/roel.hpp>

#include "support/fixtures.hpp"

TEST_CASE("the mirrored, rank-shaped ES gradient points up the fitness slope") {
  // Fitness f(θ) = −‖θ − θ*‖² at θ = 0: the true gradient is 2θ*.
  const int p = 10, n = 2000;
  roel::Rng rng(3);
  roel::Vector target(p);
  for (int k = 0; k < p; ++k) target(k) = static_cast<float>(rng.normal());
  roel::Matrix noise(p, n);
  Eigen::VectorXd plus(n), minus(n);
  const double sigma = 0.1;
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < p; ++k) noise(k, i) = static_cast<float>(rng.normal());
    plus(i) = -(sigma * noise.col(i) - target).squaredNorm();
    minus(i) = -(-sigma * noise.col(i) - target).squaredNorm();
  }
  const roel::Vector g = roel::rl::es_gradient(plus, minus, noise, sigma);
  const double cosine = g.dot(target) / (g.norm() * target.norm());
  CHECK(cosine > 0.95);
}

TEST_CASE("ES improves a PointMass policy's score towards the goal") {
  roel::rl::EsConfig config;
  config.perturbation_pairs = 16;
  config.evaluation_episodes = 2;
  config.learning_rate = 0.05;
  config.learning_rate_min = 0.01;
  roel::Rng init(1);
  roel::rl::EsLearner<roel::envs::PointMass> es(config, init);
  roel::envs::PointMass env(roel::envs::PointMassEncoding{}, 0);
  roel::Rng eval(2);
  const double before = es.score(env, eval);
  roel::Rng train(3);
  for (int step = 0; step < 40; ++step) es.train_step(env, train);
  roel::Rng eval2(2);
  const double after = es.score(env, eval2);
  MESSAGE("ES on PointMass: score " << before << " → " << after);
  // Mean return over 100 steps: −(distance/box) per step far from the goal, +1 inside it.
  CHECK(after > before + 10.0);
  CHECK(es.sigma() < config.sigma);  // σ decays
}

TEST_CASE("an ES step gives the same bits on 1 and 3 lanes (mirrored pairs as tasks)") {
  roel::rl::EsConfig config;
  config.perturbation_pairs = 9;
  auto train = [&](std::size_t lanes) {
    roel::exec::LanePool pool(lanes);
    const roel::exec::LaneScope scope(&pool);
    roel::Rng init(1), rng(2);
    roel::rl::EsLearner<roel::envs::PointMass> es(config, init);
    roel::envs::PointMass env(roel::envs::PointMassEncoding{}, 0);
    for (int s = 0; s < 3; ++s) es.train_step(env, rng);
    return roel::Vector(es.policy().parameters());
  };
  const roel::Vector one = train(1);
  CHECK(train(3) == one);
}

TEST_CASE("EsLearner save then load restores the learner exactly") {
  roel::rl::EsConfig config;
  config.perturbation_pairs = 4;
  roel::Rng init(1);
  roel::rl::EsLearner<roel::envs::PointMass> es(config, init);
  roel::envs::PointMass env(roel::envs::PointMassEncoding{}, 0);
  roel::Rng rng(2);
  es.train_step(env, rng);
  roel::io::TensorFile file;
  es.save(file, "pair3");
  const auto bytes = roel::io::serialize_safetensors(file);
  roel::Rng other(9);
  roel::rl::EsLearner<roel::envs::PointMass> back(config, other);
  back.load(roel::io::parse_safetensors(bytes, "mem"), "pair3");
  CHECK(back.policy().parameters() == es.policy().parameters());
  CHECK(back.sigma() == es.sigma());
  CHECK(back.learning_rate() == es.learning_rate());
  // Both continue identically.
  roel::Rng a(5), b(5);
  es.train_step(env, a);
  back.train_step(env, b);
  CHECK(back.policy().parameters() == es.policy().parameters());
  CHECK_THROWS_WITH_AS(back.load(roel::io::parse_safetensors(bytes, "mem"), "pair4"), doctest::Contains("pair4"),
                       roel::Error);
  // Damaged metadata is refused naming the key, and the refused load changes nothing (the policy
  // was loaded into the learner before the metadata was read; std::stod and std::stoll took
  // prefixes such as "-1 junk").
  const roel::Vector before = back.policy().parameters();
  for (const auto& [key, text] : std::vector<std::pair<std::string, std::string>>{{"adam_steps", "-1 junk"},
                                                                                  {"adam_steps", "-3"},
                                                                                  {"sigma", "0.1x"},
                                                                                  {"sigma", "nan"},
                                                                                  {"sigma", "-0.5"},
                                                                                  {"learning_rate", "inf"}}) {
    CAPTURE(key);
    CAPTURE(text);
    auto damaged = roel::io::parse_safetensors(bytes, "mem");
    damaged.tensors[0].data[0] += 1.0f;  // a policy that differs, so a partial load would show
    damaged.metadata["pair3." + key] = text;
    CHECK_THROWS_WITH_AS(back.load(damaged, "pair3"), doctest::Contains(("key 'pair3." + key + "' = " + text).c_str()),
                         roel::Error);
    CHECK(back.policy().parameters() == before);
  }
}

TEST_CASE("ES settings out of range are refused naming the key") {
  roel::rl::EsConfig c;
  c.sigma = -1;
  CHECK_THROWS_WITH_AS(c.validate(), doctest::Contains("sigma"), roel::Error);
  c = {};
  c.perturbation_pairs = 0;
  CHECK_THROWS_WITH_AS(c.validate(), doctest::Contains("perturbation_pairs"), roel::Error);
}

TEST_CASE("original POET (ES, encoding distance) runs through the same loop unchanged") {
  roel::rl::EsConfig es;
  es.perturbation_pairs = 8;
  es.evaluation_episodes = 2;
  roel::Rng init(1);
  roel::poet::PoetConfig config;
  config.iterations = 4;
  config.reproduce_every = 2;
  config.transfer_every = 2;
  config.training_steps_per_iteration = 2;
  config.reproduction_threshold = -100;
  config.mc_lower = -60;
  config.mc_upper = 100;
  roel::exec::ThreadExecutor threads(2);
  const roel::rl::EsLearner<roel::envs::PointMass> first(es, init);
  roel::poet::POET<roel::envs::PointMass, roel::rl::EsLearner<roel::envs::PointMass>, roel::poet::EncodingDistance,
                   roel::exec::ThreadExecutor>
      poet(config, roel::envs::PointMassEncoding{}, first, threads);
  const auto dir = roel::testing::scratch_dir("test_es_original_poet", "");
  poet.run(dir);
  CHECK(poet.iteration() == 4);
  CHECK(poet.active().size() >= 2);
  CHECK(poet.active().size() <= static_cast<std::size_t>(config.capacity));
  // ES trained the root pair: its policy moved.
  CHECK_FALSE(poet.active().front().agent.policy().parameters() == first.policy().parameters());
  // Every reproduction decision against the test's own reading of the rules: the minimal
  // criterion on each candidate's parent score and each admitted child's score, the bound that
  // refused, most novel first, at most max_admitted.
  const auto lines = roel::io::RunDirectory(dir).read_metrics();
  REQUIRE(lines.size() == 4);
  auto in_mc = [&](double score) { return score >= config.mc_lower && score <= config.mc_upper; };
  auto bound = [&](double score) -> nlohmann::json {
    if (score < config.mc_lower) return "mc_lower";
    if (score > config.mc_upper) return "mc_upper";
    return nullptr;
  };
  int admitted_in_all = 0, candidates_checked = 0, refused_checked = 0;
  for (const auto& line : lines) {
    if (!line.contains("reproduction")) continue;
    const auto& r = line["reproduction"];
    for (const auto& c : r.at("candidates")) {
      const double score = c["parent_score"].get<double>();
      CHECK(c["passed_minimal_criterion"].get<bool>() == in_mc(score));
      CHECK(c["refused_by"] == bound(score));
      ++candidates_checked;
    }
    const auto admitted = r.at("admitted");
    CHECK(admitted.size() <= static_cast<std::size_t>(config.max_admitted));
    for (std::size_t i = 0; i < admitted.size(); ++i) {
      CHECK(in_mc(admitted[i]["score"].get<double>()));
      CHECK(admitted[i]["novelty"].get<double>() > 0.0);  // a new encoding, away from every one there is
      if (i > 0) CHECK(admitted[i]["novelty"].get<double>() <= admitted[i - 1]["novelty"].get<double>());
    }
    for (const auto& refused : r.at("refused")) {
      CHECK_FALSE(in_mc(refused["score"].get<double>()));
      CHECK(refused["refused_by"] == bound(refused["score"].get<double>()));
      ++refused_checked;
    }
    admitted_in_all += static_cast<int>(admitted.size());
  }
  CHECK(admitted_in_all == static_cast<int>(poet.active().size() + poet.archive().size()) - 1);
  MESSAGE("candidates ", candidates_checked, ", admitted ", admitted_in_all, ", refused ", refused_checked);
  // The checks above saw real decisions. Here every candidate passes (3 of 3): both bounds
  // binding is test_poet's case, with the same rules.
  REQUIRE(admitted_in_all >= 1);
  REQUIRE(candidates_checked >= admitted_in_all);
}
