// The generic POET loop: PATA-EC and novelty, reproduction (minimal criterion, duplicates,
// capacity, archive), transfer, determinism across executors, resume, and the plug-in promise:
// a user-defined environment and learner, defined only in this file, run through POET.
#include <doctest/doctest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>
#include <string>

#include <roel/envs/point_mass.hpp>
#include <roel/roel.hpp>

#include "support/count_allocations.hpp"
#include "support/fixtures.hpp"

namespace fs = std::filesystem;

namespace {

fs::path fresh_dir(const std::string& name) { return roel::testing::scratch_dir("test_poet", name); }

/// A learner written only here: a linear policy a = tanh(W·obs + b) trained by hill climbing
/// (antithetic perturbations, keep the better). Score: mean reward per step over 2 episodes.
template <class Env>
struct HillClimber {
  roel::Vector theta = roel::Vector::Zero(Env::action_dim * (Env::observation_dim + 1));

  roel::Vector act(const roel::Vector& params, roel::ConstVectorRef obs) const {
    const auto W = Eigen::Map<const roel::Matrix>(params.data(), Env::action_dim, Env::observation_dim);
    const auto b = params.tail(Env::action_dim);
    return (W * obs + b).array().tanh().matrix();
  }
  double episode_return(const roel::Vector& params, Env& env, roel::Rng& rng) const {
    env.reset(rng);
    double total = 0;
    int steps = 0;
    for (;;) {
      const roel::Vector a = act(params, env.observation());
      const auto r = env.step(a);
      total += r.reward;
      ++steps;
      if (r.terminated || r.truncated) break;
    }
    return total / steps;
  }
  void train(Env& env, int steps, roel::Rng& rng) {
    for (int s = 0; s < steps; ++s) train_step(env, rng);
  }
  void train_step(Env& env, roel::Rng& rng) {
    roel::Vector eps(theta.size());
    for (auto& e : eps) e = static_cast<float>(rng.normal());
    const roel::Vector plus = theta + 0.3f * eps, minus = theta - 0.3f * eps;
    const double up = episode_return(plus, env, rng), down = episode_return(minus, env, rng);
    const double here = episode_return(theta, env, rng);
    if (std::max(up, down) > here) theta = up >= down ? plus : minus;
  }
  double score(Env& env, roel::Rng& rng) const {
    return 0.5 * (episode_return(theta, env, rng) + episode_return(theta, env, rng));
  }
  void save(roel::io::TensorFile& file, const std::string& prefix) const {
    file.tensors.push_back(
        {prefix + ".theta", {theta.size()}, std::vector<float>(theta.data(), theta.data() + theta.size())});
  }
  void load(const roel::io::TensorFile& file, const std::string& prefix) {
    const auto* t = file.find(prefix + ".theta");
    if (t == nullptr || static_cast<Eigen::Index>(t->data.size()) != theta.size())
      throw roel::Error("HillClimber: tensor " + prefix + ".theta missing or of the wrong size");
    theta = Eigen::Map<const roel::Vector>(t->data.data(), theta.size());
  }
};

/// An environment written only here: a 1-D corridor whose encoding is its length.
struct CorridorEncoding {
  double length = 1.0;
  bool operator==(const CorridorEncoding&) const = default;
  CorridorEncoding mutate(roel::Rng& rng) const {
    CorridorEncoding c = *this;
    c.length = std::round((length + (rng.uniform() < 0.5 ? -0.5 : 0.5)) * 2) / 2;
    if (c.length < 0.5) c.length = length + 0.5;
    return c;
  }
  std::string name() const { return "corridor_" + std::to_string(length); }
  std::string to_json() const { return nlohmann::json{{"length", length}}.dump(); }
  static CorridorEncoding from_json(const std::string& text) {
    return {nlohmann::json::parse(text).at("length").get<double>()};
  }
};
double distance(const CorridorEncoding& a, const CorridorEncoding& b) { return std::abs(a.length - b.length); }

struct Corridor {
  using Encoding = CorridorEncoding;
  static constexpr int observation_dim = 1;
  static constexpr int action_dim = 1;
  Corridor(const CorridorEncoding& e, std::uint64_t) : encoding_(e) {}
  void reset(roel::Rng&) {
    obs_.setZero();
    steps_ = 0;
  }
  roel::StepResult step(roel::ConstVectorRef a) {
    obs_(0) += 0.1f * std::clamp(a(0), -1.0f, 1.0f);
    ++steps_;
    const bool at_end = obs_(0) >= encoding_.length;
    return {at_end ? 1.0f : -0.01f, at_end, steps_ >= 50};
  }
  const Eigen::Matrix<float, 1, 1>& observation() const { return obs_; }
  const CorridorEncoding& encoding() const { return encoding_; }
  CorridorEncoding encoding_;
  Eigen::Matrix<float, 1, 1> obs_ = Eigen::Matrix<float, 1, 1>::Zero();
  int steps_ = 0;
};
static_assert(roel::EvolvableEnvironment<Corridor>);

/// An agent whose score is its quality, whatever the environment; a training step adds 1.
struct QualityAgent {
  double quality = 0;
  void train(Corridor&, int steps, roel::Rng&) { quality += steps; }
  double score(Corridor&, roel::Rng&) const { return quality; }
  void save(roel::io::TensorFile& f, const std::string& p) const {
    f.tensors.push_back({p + ".quality", {1}, {static_cast<float>(quality)}});
  }
  void load(const roel::io::TensorFile& f, const std::string& p) { quality = f.find(p + ".quality")->data[0]; }
};

using PointMassPoet = roel::poet::POET<roel::envs::PointMass, HillClimber<roel::envs::PointMass>, roel::poet::PataEc,
                                       roel::exec::SerialExecutor>;

roel::poet::PoetConfig small_config() {
  return roel::testing::tiny_poet_config({.seed = 5,
                                          .iterations = 6,
                                          .training_steps_per_iteration = 2,
                                          .children_per_parent = 2,
                                          .max_admitted = 2,
                                          .reproduction_threshold = -1.0,
                                          .mc_lower = -0.45,
                                          .mc_upper = 0.9});
}

template <class Poet>
std::vector<float> all_parameters(const Poet& poet) {
  std::vector<float> out;
  for (const auto& p : poet.active())
    out.insert(out.end(), p.agent.theta.data(), p.agent.theta.data() + p.agent.theta.size());
  for (const auto& p : poet.archive())
    out.insert(out.end(), p.agent.theta.data(), p.agent.theta.data() + p.agent.theta.size());
  return out;
}

}  // namespace

TEST_CASE("PATA-EC clips scores to the minimal-criterion range and replaces them by centered ranks") {
  Eigen::VectorXd scores(4);
  scores << 10, 30, 20, -5;  // MC [0, 25] → clipped 10, 25, 20, 0 → ranks 1, 3, 2, 0
  const Eigen::VectorXd ec = roel::poet::pata_ec(scores, 0.0, 25.0);
  CHECK(ec(0) == doctest::Approx(1.0 / 3 - 0.5));
  CHECK(ec(1) == doctest::Approx(0.5));
  CHECK(ec(2) == doctest::Approx(2.0 / 3 - 0.5));
  CHECK(ec(3) == doctest::Approx(-0.5));
  // Two agents both above the MC's upper bound tie after clipping: broken by position.
  Eigen::VectorXd high(2);
  high << 50, 40;
  const Eigen::VectorXd tied = roel::poet::pata_ec(high, 0.0, 25.0);
  CHECK(tied(0) == doctest::Approx(-0.5));
  CHECK(tied(1) == doctest::Approx(0.5));
}

TEST_CASE("PATA-EC of a single agent is 0, not the reference's NaN") {
  Eigen::VectorXd one(1);
  one << 3.0;
  const Eigen::VectorXd ec = roel::poet::pata_ec(one, 0.0, 10.0);
  CHECK(ec(0) == 0.0);
}

TEST_CASE("novelty is the mean distance to the k nearest, using all when k exceeds the population") {
  Eigen::MatrixXd population(2, 3);
  population << 0, 3, 0,  //
      0, 0, 4;
  Eigen::VectorXd c = Eigen::VectorXd::Zero(2);  // distances 0, 3, 4
  CHECK(roel::poet::k_nearest_novelty(c, population, 2) == doctest::Approx(1.5));
  CHECK(roel::poet::k_nearest_novelty(c, population, 5) == doctest::Approx(7.0 / 3));
  CHECK(roel::poet::k_nearest_novelty(c, Eigen::MatrixXd(2, 0), 5) == 0.0);
  CHECK_THROWS_AS(roel::poet::k_nearest_novelty(c, population, 0), roel::Error);
}

TEST_CASE("PataEc novelty of a hand-computed score matrix") {
  roel::poet::NoveltyInput<CorridorEncoding> in;
  in.k = 1;
  in.mc_lower = 0;
  in.mc_upper = 100;
  in.population_scores.resize(2, 3);
  in.population_scores << 1, 2, 3,  // ranks (−0.5, 0, 0.5)
      3, 2, 1;                      // ranks (0.5, 0, −0.5)
  in.candidate_scores.resize(1, 3);
  in.candidate_scores << 5, 6, 7;  // ranks like row 0 → nearest distance 0
  in.population = {{1.0}, {2.0}};
  in.candidates = {{3.0}};
  CHECK(roel::poet::PataEc{}(in).at(0) == doctest::Approx(0.0));
  in.candidate_scores << 2, 3, 1;  // ranks (0, 0.5, −0.5): distances √0.5 and √1.25
  CHECK(roel::poet::PataEc{}(in).at(0) == doctest::Approx(std::sqrt(0.5)));
  CHECK(roel::poet::EncodingDistance{}(in).at(0) == doctest::Approx(1.0));
}

TEST_CASE("the minimal criterion accepts scores inside [lower, upper] only") {
  CHECK(roel::poet::minimal_criterion(0.05, 0.05, 100));
  CHECK(roel::poet::minimal_criterion(100, 0.05, 100));
  CHECK_FALSE(roel::poet::minimal_criterion(0.049, 0.05, 100));
  CHECK_FALSE(roel::poet::minimal_criterion(100.1, 0.05, 100));
  CHECK_FALSE(roel::poet::minimal_criterion(std::nan(""), 0.05, 100));
}

TEST_CASE("reproduction filters by the minimal criterion, rejects duplicates, respects capacity and archives") {
  roel::exec::SerialExecutor serial;
  auto config = small_config();
  config.iterations = 9;
  // Inside the spread of this run's candidate scores (about −0.22 … 0.51), so both bounds refuse
  // some candidates and admit others.
  config.mc_lower = -0.18;
  config.mc_upper = 0.48;
  PointMassPoet poet(config, roel::envs::PointMassEncoding{}, {}, serial);
  std::vector<nlohmann::json> lines;
  for (int i = 0; i < config.iterations; ++i) lines.push_back(poet.step());
  CHECK(static_cast<int>(poet.active().size()) <= config.capacity);
  CHECK(poet.active().size() + poet.archive().size() > 1);  // children were admitted
  CHECK(poet.archive().size() >= 1);                        // and the oldest retired
  std::set<std::string> names;
  for (const auto& p : poet.active()) names.insert(p.encoding.name());
  for (const auto& p : poet.archive()) names.insert(p.encoding.name());
  CHECK(names.size() == poet.active().size() + poet.archive().size());  // no duplicate encodings
  // The test's own reading of the minimal criterion (the paper's "within [lower, upper]"), not
  // the library's function.
  auto within = [&](double s) { return s >= config.mc_lower && s <= config.mc_upper; };
  int checked = 0, refused_below = 0, refused_above = 0;
  for (const auto& line : lines) {
    if (!line.contains("reproduction")) continue;
    const auto& r = line["reproduction"];
    std::set<std::string> passed;
    for (const auto& c : r["candidates"]) {
      const double s = c["parent_score"];
      CHECK(c["passed_minimal_criterion"].get<bool>() == within(s));
      if (c["passed_minimal_criterion"]) passed.insert(c["name"]);
      refused_below += s < config.mc_lower;
      refused_above += s > config.mc_upper;
    }
    for (const auto& a : r["admitted"]) {
      CHECK(passed.count(a["name"]) == 1);  // only children that passed the MC
      CHECK(within(a["score"].get<double>()));
      ++checked;
    }
    CHECK(static_cast<int>(r["admitted"].size()) <= config.max_admitted);
  }
  CHECK(checked > 0);
  CHECK(refused_below > 0);  // both bounds bind
  CHECK(refused_above > 0);
  // The oldest pair is the one that retired first.
  CHECK(poet.archive().front().id == 0);
}

namespace {
using CorridorPoet = roel::poet::POET<Corridor, QualityAgent, roel::poet::EncodingDistance, roel::exec::SerialExecutor>;

/// Two pairs built through the loop itself: reproduction at iteration 2 admits one child,
/// transfer only at iteration 3. QualityAgent scores its quality anywhere; training adds 1.
roel::poet::PoetConfig two_pair_config() {
  roel::poet::PoetConfig c;
  c.iterations = 4;
  c.training_steps_per_iteration = 1;
  c.capacity = 2;
  c.reproduce_every = 2;
  c.transfer_every = 3;
  c.reproduction_threshold = 0;
  c.mc_lower = -1e9;
  c.mc_upper = 1e9;
  c.max_admitted = 1;
  c.children_per_parent = 1;
  return c;
}
}  // namespace

TEST_CASE("a child starts from the best agent, direct or fine-tuned in its environment") {
  roel::exec::SerialExecutor serial;
  CorridorPoet poet(two_pair_config(), CorridorEncoding{1.0}, QualityAgent{0}, serial);
  poet.step();                    // iteration 0: pair 0 trains to 1
  poet.step();                    // iteration 1: 2
  const auto line = poet.step();  // iteration 2: child from fine-tuned (3) rather than direct (2); both train
  REQUIRE(poet.active().size() == 2);
  CHECK(line["reproduction"]["admitted"][0]["initial_agent"]["fine_tuned"].get<bool>());
  CHECK(poet.active()[0].agent.quality == doctest::Approx(3));
  CHECK(poet.active()[1].agent.quality == doctest::Approx(4));
}

TEST_CASE("transfer adopts a better agent and keeps a worse one out") {
  roel::exec::SerialExecutor serial;
  CorridorPoet poet(two_pair_config(), CorridorEncoding{1.0}, QualityAgent{0}, serial);
  for (int i = 0; i < 3; ++i) poet.step();
  // Iteration 3 trains (pair 0 → 4, pair 1 → 5), then transfers: for pair 0 (recent best 4),
  // pair 1's agent scores 5 directly and 6 fine-tuned → adopts the fine-tuned copy. For pair 1
  // (recent best 5), pair 0's agent scores 4 → kept out.
  const auto line = poet.step();
  REQUIRE(line.contains("transfers"));
  REQUIRE(line["transfers"].size() == 1);
  CHECK(line["transfers"][0]["target"] == poet.active()[0].id);
  CHECK(line["transfers"][0]["fine_tuned"].get<bool>());
  CHECK(poet.active()[0].agent.quality == doctest::Approx(6));
  CHECK(poet.active()[1].agent.quality == doctest::Approx(5));
}

namespace {
/// An agent that only improves at home (a corridor of length 1): a training step adds 1 there
/// and costs 3 anywhere else, so fine-tuning a transferred agent makes it worse than it came.
struct HomeAgent : QualityAgent {
  void train(Corridor& env, int steps, roel::Rng&) { quality += env.encoding().length == 1.0 ? steps : -3.0 * steps; }
};
using HomePoet = roel::poet::POET<Corridor, HomeAgent, roel::poet::EncodingDistance, roel::exec::SerialExecutor>;
}  // namespace

TEST_CASE("transfer rules: 'proposals' adopts only fine-tuned agents, 'direct_or_proposals' also direct ones") {
  // Worked by hand. Iterations 0-1: pair 0 trains at home to 2. Iteration 2: the child (away
  // from home) starts from pair 0's agent as it is (2; fine-tuned it would be -1), then trains
  // to -1 while pair 0 reaches 3. Iteration 3: pair 0 → 4, the child → -4; the child's recent
  // best is its admission score 2. Pair 0's agent scores 4 > 2 there directly (screened in) but
  // 4 - 3 = 1 < 2 once fine-tuned; the child's agent (-4) is screened out of pair 0's home.
  for (const std::string rule : {"proposals", "direct_or_proposals"}) {
    CAPTURE(rule);
    roel::exec::SerialExecutor serial;
    auto config = two_pair_config();
    config.transfer_rule = rule;
    HomePoet poet(config, CorridorEncoding{1.0}, HomeAgent{}, serial);
    for (int i = 0; i < 3; ++i) poet.step();
    REQUIRE(poet.active().size() == 2);
    REQUIRE(poet.active()[1].recent_best() == doctest::Approx(2));
    const auto line = poet.step();
    REQUIRE(line.contains("transfers"));
    if (rule == "proposals") {
      CHECK(line["transfers"].empty());
      CHECK(poet.active()[1].agent.quality == doctest::Approx(-4));
    } else {
      REQUIRE(line["transfers"].size() == 1);
      CHECK(line["transfers"][0]["target"] == poet.active()[1].id);
      CHECK(line["transfers"][0]["source"] == poet.active()[0].id);
      CHECK_FALSE(line["transfers"][0]["fine_tuned"].get<bool>());
      CHECK(line["transfers"][0]["score"].get<double>() == doctest::Approx(4));
      CHECK(poet.active()[1].agent.quality == doctest::Approx(4));
    }
    CHECK(poet.active()[0].agent.quality == doctest::Approx(4));
  }
}

TEST_CASE("retire rules: 'on_admission' retires before the next child picks its agent, 'after_admissions' after all") {
  // Capacity 1, two children admitted at iteration 2, both away from home so each starts from
  // an agent as it is (quality 2: pair 0's, or the first child's copy of it; ties go to the
  // oldest source). Retiring on admission removes pair 0 before the second child chooses, so
  // its agent comes from the first child; retiring after the admissions leaves pair 0 a source.
  for (const std::string rule : {"after_admissions", "on_admission"}) {
    CAPTURE(rule);
    roel::exec::SerialExecutor serial;
    auto config = two_pair_config();
    config.capacity = 1;
    config.children_per_parent = 2;
    config.max_admitted = 2;
    config.retire_rule = rule;
    HomePoet poet(config, CorridorEncoding{1.0}, HomeAgent{}, serial);
    poet.step();
    poet.step();
    const auto line = poet.step();
    const auto& r = line["reproduction"];
    REQUIRE(r["admitted"].size() == 2);
    const auto first = r["admitted"][0]["id"].get<std::uint64_t>();
    CHECK(r["admitted"][0]["initial_agent"]["source"] == 0);
    CHECK_FALSE(r["admitted"][0]["initial_agent"]["fine_tuned"].get<bool>());
    CHECK(r["admitted"][1]["initial_agent"]["source"] == (rule == "on_admission" ? first : 0));
    CHECK(r["retired"] == nlohmann::json::array({0, first}));  // the oldest first, down to capacity
    REQUIRE(poet.active().size() == 1);
    CHECK(poet.active()[0].id == r["admitted"][1]["id"].get<std::uint64_t>());
    CHECK(poet.archive().size() == 2);
  }
}

TEST_CASE("ThreadExecutor returns results in job order and rethrows the first failing job") {
  roel::exec::ThreadExecutor pool(2);
  const auto squares = pool.map(100, [](std::size_t i) { return static_cast<double>(i * i); });
  for (std::size_t i = 0; i < 100; ++i) CHECK(squares[i] == static_cast<double>(i * i));
  for (int round = 0; round < 50; ++round) {  // many short maps: no lost or stale jobs
    const auto r = pool.map(3, [&](std::size_t i) { return static_cast<double>(i + round); });
    CHECK(r[2] == doctest::Approx(2 + round));
  }
  CHECK_THROWS_WITH_AS(pool.map(10,
                                [](std::size_t i) -> double {
                                  if (i == 3 || i == 7) throw roel::Error("job " + std::to_string(i));
                                  return 0;
                                }),
                       "job 3", roel::Error);
}

TEST_CASE("LanePool runs every task once, on lanes below its size; errors come back in index order") {
  roel::exec::LanePool pool(3);
  CHECK(pool.size() == 3);
  const roel::exec::LaneScope scope(&pool);
  CHECK(roel::exec::lane_count() == 3);
  for (int round = 0; round < 50; ++round) {  // many short runs: no lost or repeated task
    std::vector<int> runs(40, 0);
    std::vector<std::size_t> lane_of(40, 99);
    roel::exec::for_each_task(40, [&](std::size_t i, std::size_t lane) {
      ++runs[i];
      lane_of[i] = lane;
      // Inside a task there are no lanes: nested work runs inline, in order, on lane 0.
      std::vector<std::size_t> nested;
      roel::exec::for_each_task(3, [&](std::size_t j, std::size_t inner_lane) {
        nested.push_back(j);
        CHECK(inner_lane == 0);
      });
      CHECK(nested == std::vector<std::size_t>{0, 1, 2});
    });
    CHECK(std::count(runs.begin(), runs.end(), 1) == 40);
    CHECK(*std::max_element(lane_of.begin(), lane_of.end()) < 3);
  }
  CHECK_THROWS_WITH_AS(roel::exec::for_each_task(20,
                                                 [](std::size_t i, std::size_t) {
                                                   if (i == 5 || i == 13)
                                                     throw roel::Error("task " + std::to_string(i));
                                                 }),
                       "task 5", roel::Error);
  // Hot paths run several of these per SAC update: after the first, they allocate nothing.
  std::vector<float> out(10);
  roel::exec::for_each_task(10, [&](std::size_t i, std::size_t) { out[i] = static_cast<float>(i); });
  const long before = roel::testing::allocations.load();
  for (int round = 0; round < 100; ++round)
    roel::exec::for_each_task(10, [&](std::size_t i, std::size_t lane) { out[i] += static_cast<float>(lane + 1); });
  CHECK(roel::testing::allocations.load() == before);
  // Without a scope, tasks run inline.
  const roel::exec::LaneScope none(nullptr);
  CHECK(roel::exec::lane_count() == 1);
}

TEST_CASE("a run with 2 threads equals the serial run bit for bit") {
  roel::exec::SerialExecutor serial;
  roel::exec::ThreadExecutor threads(2);
  const auto config = small_config();
  PointMassPoet a(config, roel::envs::PointMassEncoding{}, {}, serial);
  roel::poet::POET<roel::envs::PointMass, HillClimber<roel::envs::PointMass>, roel::poet::PataEc,
                   roel::exec::ThreadExecutor>
      b(config, roel::envs::PointMassEncoding{}, {}, threads);
  for (int i = 0; i < config.iterations; ++i) {
    auto la = a.step(), lb = b.step();
    la.erase("timings_seconds");
    lb.erase("timings_seconds");
    CHECK(la == lb);
  }
  CHECK(all_parameters(a) == all_parameters(b));
}

TEST_CASE("resume continues exactly: 4 iterations straight equal 2 + resume + 2") {
  roel::exec::SerialExecutor serial;
  auto config = small_config();
  config.iterations = 4;
  const fs::path straight_dir = fresh_dir("straight"), split_dir = fresh_dir("split");
  PointMassPoet straight(config, roel::envs::PointMassEncoding{}, {}, serial);
  straight.run(straight_dir);

  auto half = config;
  half.iterations = 2;
  {
    PointMassPoet first(half, roel::envs::PointMassEncoding{}, {}, serial);
    first.run(split_dir);
  }
  auto resumed = PointMassPoet::resume(split_dir, {}, serial, /*iterations=*/4);
  CHECK(resumed.iteration() == 2);
  resumed.run(split_dir);
  CHECK(resumed.iteration() == 4);
  CHECK(all_parameters(resumed) == all_parameters(straight));
  CHECK(resumed.annecs() == straight.annecs());

  auto strip = [](std::vector<nlohmann::json> lines) {
    for (auto& l : lines) l.erase("timings_seconds");
    return lines;
  };
  const auto ms = strip(roel::io::RunDirectory(straight_dir).read_metrics());
  const auto mr = strip(roel::io::RunDirectory(split_dir).read_metrics());
  CHECK(ms.size() == 4);
  CHECK(ms == mr);
  // What the loop writes, its readers take: the shape check beside the writer accepts each line.
  int reproductions = 0;
  for (const auto& line : ms) {
    CHECK(roel::poet::is_iteration_metrics(line));
    reproductions += line.contains("reproduction");
  }
  CHECK(reproductions > 0);
}

TEST_CASE("a new run refuses a directory that already holds a run") {
  roel::exec::SerialExecutor serial;
  auto config = small_config();
  config.iterations = 1;
  const fs::path dir = fresh_dir("occupied");
  PointMassPoet a(config, roel::envs::PointMassEncoding{}, {}, serial);
  a.run(dir);
  const auto before = roel::io::read_file(dir / "metrics.jsonl");
  PointMassPoet b(config, roel::envs::PointMassEncoding{}, {}, serial);
  CHECK_THROWS_WITH_AS(b.run(dir), doctest::Contains("already holds a run"), roel::Error);
  CHECK(roel::io::read_file(dir / "metrics.jsonl") == before);
}

TEST_CASE("POET settings are validated, naming the key") {
  roel::poet::PoetConfig c;
  c.capacity = 0;
  CHECK_THROWS_WITH_AS(c.validate(), doctest::Contains("capacity"), roel::Error);
  CHECK_THROWS_WITH_AS(roel::poet::PoetConfig::from_json(nlohmann::json{{"capcity", 3}}, "run.json"),
                       doctest::Contains("run.json: key 'capcity'"), roel::Error);
  CHECK_THROWS_WITH_AS(roel::poet::PoetConfig::from_json(nlohmann::json{{"mc_lower", "low"}}, "run.json"),
                       doctest::Contains("mc_lower"), roel::Error);
  CHECK_THROWS_WITH_AS(roel::poet::PoetConfig::from_json(nlohmann::json{{"mc_lower", 5.0}, {"mc_upper", 1.0}}),
                       doctest::Contains("mc_upper"), roel::Error);
  const auto back = roel::poet::PoetConfig::from_json(roel::poet::PoetConfig{}.to_json());
  CHECK(back == roel::poet::PoetConfig{});
}

TEST_CASE("a user-defined environment and learner run through POET<Env, Learner>") {
  roel::exec::SerialExecutor serial;
  roel::poet::PoetConfig config;
  config.iterations = 4;
  config.reproduce_every = 1;
  config.reproduction_threshold = -1;
  config.mc_lower = -1;
  config.mc_upper = 1;
  config.training_steps_per_iteration = 3;
  roel::poet::POET<Corridor, HillClimber<Corridor>, roel::poet::PataEc, roel::exec::SerialExecutor> poet(
      config, CorridorEncoding{0.5}, {}, serial);
  for (int i = 0; i < config.iterations; ++i) poet.step();
  CHECK(poet.iteration() == 4);
  REQUIRE(poet.active().size() > 1);
  // What the user's types say must hold of every pair: encodings the user's mutate() can make
  // from 0.5 (multiples of 0.5, at least 0.5), no two pairs with one encoding (duplicates are
  // rejected), a child admitted after iteration 0, and the root's climber trained (its
  // parameters left zero).
  std::vector<double> lengths;
  for (const auto* group : {&poet.active(), &poet.archive()})
    for (const auto& pair : *group) {
      const double l = pair.encoding.length;
      CHECK(l >= 0.5);
      CHECK(std::fmod(l, 0.5) == doctest::Approx(0.0));
      CHECK(std::find(lengths.begin(), lengths.end(), l) == lengths.end());
      lengths.push_back(l);
      if (pair.id != 0) CHECK(pair.created_iteration >= 1);
      CHECK(pair.passed_minimal_criterion == (pair.id != 0));
    }
  // The root, active or archived, was trained.
  const auto is_root = [](const auto& p) { return p.id == 0; };
  auto root = std::find_if(poet.active().begin(), poet.active().end(), is_root);
  if (root == poet.active().end()) root = std::find_if(poet.archive().begin(), poet.archive().end(), is_root);
  REQUIRE(root != poet.archive().end());
  CHECK(root->agent.theta.norm() > 0.0f);
}
