// EsLearner (original POET's learner): the ES gradient estimate, learning on PointMass,
// save/load, validation, and original POET (ES + encoding distance) through the same loop.
#include <doctest/doctest.h>

#include <cmath>

#include <roel/envs/point_mass.hpp>
#include <roel/poet.hpp>
#include <roel/rl/es.hpp>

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
  roel::rl::EsLearner<roel::PointMass> es(config, init);
  roel::PointMass env(roel::PointMassEncoding{}, 0);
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
    roel::rl::EsLearner<roel::PointMass> es(config, init);
    roel::PointMass env(roel::PointMassEncoding{}, 0);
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
  roel::rl::EsLearner<roel::PointMass> es(config, init);
  roel::PointMass env(roel::PointMassEncoding{}, 0);
  roel::Rng rng(2);
  es.train_step(env, rng);
  roel::io::TensorFile file;
  es.save(file, "pair3");
  const auto bytes = roel::io::serialize_safetensors(file);
  roel::Rng other(9);
  roel::rl::EsLearner<roel::PointMass> back(config, other);
  back.load(roel::io::parse_safetensors(bytes, "mem"), "pair3");
  CHECK(back.policy().parameters() == es.policy().parameters());
  CHECK(back.sigma() == es.sigma());
  CHECK(back.learning_rate() == es.learning_rate());
  // Both continue identically.
  roel::Rng a(5), b(5);
  es.train_step(env, a);
  back.train_step(env, b);
  CHECK(back.policy().parameters() == es.policy().parameters());
  CHECK_THROWS_AS(back.load(roel::io::parse_safetensors(bytes, "mem"), "pair4"), roel::Error);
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
  roel::PoetConfig config;
  config.iterations = 4;
  config.reproduce_every = 2;
  config.transfer_every = 2;
  config.training_steps_per_iteration = 2;
  config.reproduction_threshold = -100;
  config.mc_lower = -60;
  config.mc_upper = 100;
  roel::ThreadExecutor threads(2);
  roel::POET<roel::PointMass, roel::rl::EsLearner<roel::PointMass>, roel::EncodingDistance, roel::ThreadExecutor> poet(
      config, roel::PointMassEncoding{}, roel::rl::EsLearner<roel::PointMass>(es, init), threads);
  for (int i = 0; i < config.iterations; ++i) poet.step();
  CHECK(poet.iteration() == 4);
  CHECK(poet.active().size() >= 2);
}
