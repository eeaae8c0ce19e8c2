// POET's rules decided from hand-built scores, no environment run: the minimal criterion and the
// bound that refuses, eligibility, admission order, a child's initial agent, admission,
// retirement, transfer (both rules), ANNECS, the evaluations PATA-EC asks for, and the schemas
// of the metrics lines and checkpoint state. Expected decisions are worked out by hand from the
// papers' rules (Wang et al. 2019 §3, 2020 §3–4; ROEL appendix A.2), not from the code.
#include <doctest/doctest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <roel/exec/jobs.hpp>
#include <roel/exec/serial.hpp>
#include <roel/poet/annecs.hpp>
#include <roel/poet/checkpoint.hpp>
#include <roel/poet/metrics.hpp>
#include <roel/poet/novelty.hpp>
#include <roel/poet/reproduction.hpp>
#include <roel/poet/transfer.hpp>

namespace {

constexpr double not_a_number = std::numeric_limits<double>::quiet_NaN();

}  // namespace

TEST_CASE("the minimal criterion names the bound that refuses a score") {
  CHECK_FALSE(roel::poet::refused_by(0.05, 0.05, 100).has_value());  // both bounds are inside
  CHECK_FALSE(roel::poet::refused_by(100, 0.05, 100).has_value());
  CHECK(roel::poet::refused_by(0.0499, 0.05, 100) == roel::poet::McBound::lower);
  CHECK(roel::poet::refused_by(100.01, 0.05, 100) == roel::poet::McBound::upper);
  CHECK(roel::poet::refused_by(-1e300, 0.05, 100) == roel::poet::McBound::lower);
  CHECK(roel::poet::refused_by(not_a_number, 0.05, 100) == roel::poet::McBound::lower);  // no score is not "too easy"
}

TEST_CASE("parents at or above the reproduction threshold are eligible, in pair order") {
  CHECK(roel::poet::eligible_parents({-0.2, -0.1, 0.5, not_a_number, -0.10001}, -0.1) ==
        std::vector<std::size_t>{1, 2});
  CHECK(roel::poet::eligible_parents({-3.0}, -0.1).empty());
}

TEST_CASE("children are offered admission most novel first, ties in candidate order") {
  CHECK(roel::poet::admission_order({0.2, 0.5, 0.2, 0.9, 0.5}) == std::vector<std::size_t>{3, 1, 4, 0, 2});
  CHECK(roel::poet::admission_order({}).empty());
}

TEST_CASE("a child starts from the highest proposal, the first one on ties") {
  // Sources 0..2, each as it is (even index) and fine-tuned (odd index).
  const auto choice = roel::poet::best_initial_agent({1.0, 1.5, 2.0, 1.9, 0.3, 2.0});
  CHECK(choice.source == 1);
  CHECK_FALSE(choice.fine_tuned);
  CHECK(choice.score == 2.0);
  const auto tuned = roel::poet::best_initial_agent({-5.0, -4.0, -6.0, -4.5});
  CHECK(tuned.source == 0);
  CHECK(tuned.fine_tuned);
  CHECK(tuned.score == -4.0);
}

TEST_CASE("a reproduction step from hand-built scores: minimal criterion, novelty order, admission, retirement") {
  // Five candidates: the parent's score in each (MC [0, 10]), the novelty of those that pass,
  // and the best initial-agent proposal of each (sources 0, 1; as is, fine-tuned).
  const double mc_lower = 0.0, mc_upper = 10.0;
  const std::vector<double> parent_scores{3.0, -1.0, 11.0, 5.0, 0.0};
  // By hand: candidates 0, 3, 4 pass; 1 is refused by the lower bound, 2 by the upper one.
  std::vector<std::size_t> passing;
  std::vector<roel::poet::McBound> refusals;
  for (std::size_t c = 0; c < parent_scores.size(); ++c) {
    const auto bound = roel::poet::refused_by(parent_scores[c], mc_lower, mc_upper);
    if (bound)
      refusals.push_back(*bound);
    else
      passing.push_back(c);
  }
  CHECK(passing == std::vector<std::size_t>{0, 3, 4});
  CHECK(refusals == std::vector<roel::poet::McBound>{roel::poet::McBound::lower, roel::poet::McBound::upper});

  const std::vector<double> novelty{0.4, 0.9, 0.4};                         // of candidates 0, 3, 4
  const std::vector<std::vector<double>> proposals{{2.0, 12.0, 1.0, 11.0},  // candidate 0: best 12 → refused (upper)
                                                   {1.0, 3.0, 4.0, 2.0},    // candidate 3: source 1 as is, 4
                                                   {-2.0, -1.0, -3.0, 0.5}};  // candidate 4: source 1 tuned, 0.5
  // By hand, max_admitted 2: candidate 3 (most novel) admitted from source 1 as is; candidate 0
  // (0.4, earlier than 4) refused by the upper bound; candidate 4 admitted from source 1
  // fine-tuned. Three active pairs plus two children at capacity 4: the oldest one retires.
  int admitted = 0;
  std::vector<std::size_t> admitted_candidates, refused_candidates;
  std::vector<roel::poet::AdmissionDecision> decisions;
  for (std::size_t i : roel::poet::admission_order(novelty)) {
    if (admitted >= 2) break;
    const auto decision = roel::poet::admission(roel::poet::best_initial_agent(proposals[i]), mc_lower, mc_upper);
    decisions.push_back(decision);
    if (decision.admitted()) {
      admitted_candidates.push_back(passing[i]);
      ++admitted;
    } else {
      refused_candidates.push_back(passing[i]);
    }
  }
  CHECK(admitted_candidates == std::vector<std::size_t>{3, 4});
  CHECK(refused_candidates == std::vector<std::size_t>{0});
  REQUIRE(decisions.size() == 3);
  CHECK(decisions[0].initial_agent.source == 1);
  CHECK_FALSE(decisions[0].initial_agent.fine_tuned);
  CHECK(decisions[0].initial_agent.score == 4.0);
  CHECK(decisions[1].refused_by == roel::poet::McBound::upper);
  CHECK(decisions[1].initial_agent.score == 12.0);
  CHECK(decisions[2].initial_agent.source == 1);
  CHECK(decisions[2].initial_agent.fine_tuned);
  CHECK(decisions[2].initial_agent.score == 0.5);
  CHECK(roel::poet::retirements(3 + 2, 4) == 1);
}

TEST_CASE("the oldest pairs over capacity retire, none at or under it") {
  CHECK(roel::poet::retirements(7, 6) == 1);
  CHECK(roel::poet::retirements(9, 6) == 3);
  CHECK(roel::poet::retirements(6, 6) == 0);
  CHECK(roel::poet::retirements(2, 6) == 0);
}

namespace {

// Direct scores direct(t, s) of agent s in environment t (diagonal unused), each target's
// threshold (best recent self-score), and the fine-tuned scores of the screened cells.
struct TransferScores {
  Eigen::MatrixXd direct{4, 4};
  std::vector<double> thresholds{4.0, 1.0, 1.0, 5.0};
  TransferScores() {
    direct << not_a_number, 5.0, 3.0, 0.0,  //
        2.0, not_a_number, 2.0, 0.0,        //
        1.0, 1.0, not_a_number, 1.0,        //
        6.0, 2.0, 2.0, not_a_number;
  }
};

bool same(const roel::poet::TransferDecision& d, std::size_t target, std::size_t source, bool fine_tuned, double score,
          double threshold) {
  return d.target == target && d.source == source && d.fine_tuned == fine_tuned && d.score == score &&
         d.threshold == threshold;
}

}  // namespace

TEST_CASE("transfer screens in the sources whose direct score beats the target's threshold") {
  const TransferScores s;
  const auto screened = roel::poet::screened_for_fine_tuning(s.direct, s.thresholds);
  // By hand: t0 ← s1 (5 > 4); t1 ← s0, s2 (2 > 1); t2: none (1 is not above 1); t3 ← s0 (6 > 5).
  REQUIRE(screened.size() == 4);
  const std::vector<std::pair<std::size_t, std::size_t>> expected{{0, 1}, {1, 0}, {1, 2}, {3, 0}};
  for (std::size_t k = 0; k < screened.size(); ++k) {
    CHECK(screened[k].target == expected[k].first);
    CHECK(screened[k].source == expected[k].second);
  }
  Eigen::MatrixXd undefined = Eigen::MatrixXd::Constant(2, 2, not_a_number);
  CHECK(roel::poet::screened_for_fine_tuning(undefined, {-1e9, -1e9}).empty());
}

TEST_CASE("transfer rule 'proposals' adopts only fine-tuned agents above the target's threshold") {
  const TransferScores s;
  const auto screened = roel::poet::screened_for_fine_tuning(s.direct, s.thresholds);
  const std::vector<double> tuned{4.5, 0.5, 3.0, 3.5};  // (0,1), (1,0), (1,2), (3,0)
  const auto d =
      roel::poet::transfer_decisions(s.direct, s.thresholds, screened, tuned, roel::poet::TransferRule::proposals);
  // By hand: t0 adopts s1 tuned (4.5 > 4); t1 adopts s2 tuned (3 > 1, the better proposal);
  // t2 has no proposal; t3's only proposal (3.5) does not beat 5 although its direct 6 does.
  REQUIRE(d.size() == 2);
  CHECK(same(d[0], 0, 1, true, 4.5, 4.0));
  CHECK(d[0].proposal == 0);
  CHECK(same(d[1], 1, 2, true, 3.0, 1.0));
  CHECK(d[1].proposal == 2);
}

TEST_CASE("transfer rule 'direct_or_proposals' adopts the better of direct and fine-tuned, fine-tuned on ties") {
  const TransferScores s;
  const auto screened = roel::poet::screened_for_fine_tuning(s.direct, s.thresholds);
  const std::vector<double> tuned{4.5, 0.5, 3.0, 3.5};
  const auto d = roel::poet::transfer_decisions(s.direct, s.thresholds, screened, tuned,
                                                roel::poet::TransferRule::direct_or_proposals);
  // By hand: t0 direct s1 (5 > 4.5); t1 tuned s2 (3 > direct 2); t2 none (1 ≤ 1); t3 direct s0 (6).
  REQUIRE(d.size() == 3);
  CHECK(same(d[0], 0, 1, false, 5.0, 4.0));
  CHECK(same(d[1], 1, 2, true, 3.0, 1.0));
  CHECK(same(d[2], 3, 0, false, 6.0, 5.0));
  // A fine-tuned proposal equal to the best direct score wins.
  const std::vector<double> tied{5.0, 0.5, 3.0, 3.5};
  const auto t = roel::poet::transfer_decisions(s.direct, s.thresholds, screened, tied,
                                                roel::poet::TransferRule::direct_or_proposals);
  REQUIRE_FALSE(t.empty());
  CHECK(same(t[0], 0, 1, true, 5.0, 4.0));
}

TEST_CASE("ANNECS counts an admitted environment once, when its agent reaches the reproduction threshold") {
  const std::vector<roel::poet::AnnecsEntry> active{
      {true, false, 0.5},   // admitted, solved now → counts
      {true, true, 1.0},    // counted before
      {false, false, 9.0},  // the initial environment never counts
      {true, false, -0.2},  // not yet solved
      {true, false, -0.1},  // exactly the threshold counts
      {true, false, not_a_number},
  };
  CHECK(roel::poet::annecs_increments(active, -0.1) == std::vector<std::size_t>{0, 4});
}

TEST_CASE("PATA-EC asks for every agent in every environment, population rows first") {
  roel::poet::NoveltyInput<int> in;
  in.population = {10, 11};
  in.candidates = {20};
  const auto cells = in.score_cells();
  REQUIRE(cells.size() == 6);  // 3 environments × 2 agents
  for (std::size_t k = 0; k < cells.size(); ++k) {
    CHECK(cells[k].environment == k / 2);
    CHECK(cells[k].agent == k % 2);
  }
  in.set_scores({1, 2, 3, 4, 5, 6});
  CHECK(in.population_scores(1, 0) == 3);
  CHECK(in.population_scores(0, 1) == 2);
  CHECK(in.candidate_scores.rows() == 1);
  CHECK(in.candidate_scores(0, 1) == 6);
  static_assert(roel::poet::PataEc::evaluations == roel::poet::NoveltyEvaluations::every_agent_in_every_environment);
  static_assert(roel::poet::EncodingDistance::evaluations == roel::poet::NoveltyEvaluations::none);
}

TEST_CASE("a reproduction record is written as metrics.jsonl has it") {
  roel::poet::ReproductionRecord r;
  r.eligible = {0, 2};
  r.candidates = {{"a", 0, 0.5, std::nullopt}, {"b", 2, -3.0, roel::poet::McBound::lower}};
  r.admitted = {{std::uint64_t{7}, "a", 0, 0.25, 2, true, 0.75, std::nullopt}};
  r.refused = {{std::nullopt, "c", 2, 0.125, 0, false, 200.0, roel::poet::McBound::upper}};
  r.retired = {0};
  CHECK(
      roel::poet::to_json(r).dump() ==
      R"({"admitted":[{"id":7,"initial_agent":{"fine_tuned":true,"source":2},"name":"a","novelty":0.25,"parent":0,"score":0.75}],)"
      R"("candidates":[{"name":"a","parent":0,"parent_score":0.5,"passed_minimal_criterion":true,"refused_by":null},)"
      R"({"name":"b","parent":2,"parent_score":-3.0,"passed_minimal_criterion":false,"refused_by":"mc_lower"}],)"
      R"("eligible":[0,2],)"
      R"("refused":[{"initial_agent":{"fine_tuned":false,"source":0},"name":"c","novelty":0.125,"parent":2,"refused_by":"mc_upper","score":200.0}],)"
      R"("retired":[0]})");
  r.pata_ec_scores =
      roel::poet::ScoreMatrixRecord{{0, 2}, Eigen::MatrixXd::Constant(2, 2, 1.5), Eigen::MatrixXd::Zero(1, 2)};
  CHECK(roel::poet::to_json(r).at("pata_ec_scores").dump() ==
        R"({"agents":[0,2],"rows":[[1.5,1.5],[1.5,1.5],[0.0,0.0]]})");
  CHECK(roel::poet::to_json(std::vector<roel::poet::TransferRecord>{{3, 1, false, 2.5, 2.0}}).dump() ==
        R"([{"fine_tuned":false,"score":2.5,"source":1,"target":3,"threshold":2.0}])");
}

namespace {

struct LengthEncoding {
  double length = 1.0;
  bool operator==(const LengthEncoding&) const = default;
  std::string to_json() const { return nlohmann::json{{"length", length}}.dump(); }
  static LengthEncoding from_json(const std::string& text) {
    return {nlohmann::json::parse(text).at("length").get<double>()};
  }
};

struct ScalarAgent {
  float value = 0;
  void save(roel::io::TensorFile& f, const std::string& p) const { f.tensors.push_back({p + ".value", {1}, {value}}); }
  void load(const roel::io::TensorFile& f, const std::string& p) {
    const auto* t = f.find(p + ".value");
    if (t == nullptr) throw roel::Error("no tensor " + p + ".value");
    value = t->data.at(0);
  }
};

}  // namespace

TEST_CASE("checkpoint state round-trips every pair's bookkeeping and agent") {
  using Pair = roel::poet::EaPair<LengthEncoding, ScalarAgent>;
  std::vector<Pair> active, archive;
  active.emplace_back(3, LengthEncoding{2.5}, 99, ScalarAgent{1.5f}, 2);
  active.back().recent_scores = {0.1, 0.2};
  active.back().passed_minimal_criterion = true;
  archive.emplace_back(0, LengthEncoding{1.0}, 7, ScalarAgent{-2.0f}, 0);
  archive.back().solved = true;
  const auto [state, agents] = roel::poet::checkpoint_contents(5, 4, 1, active, archive);
  CHECK(state.at("active").at(0).dump() ==
        R"({"created_iteration":2,"encoding":{"length":2.5},"id":3,"passed_minimal_criterion":true,)"
        R"("recent_scores":[0.1,0.2],"solved":false,"terrain_seed":99})");
  CHECK(agents.find("pair3.value") != nullptr);
  const auto back = roel::poet::read_poet_state<LengthEncoding>({"/nowhere", state, agents}, ScalarAgent{});
  CHECK(back.iteration == 5);
  CHECK(back.next_id == 4);
  CHECK(back.annecs == 1);
  REQUIRE(back.active.size() == 1);
  REQUIRE(back.archive.size() == 1);
  CHECK(back.active[0].encoding == LengthEncoding{2.5});
  CHECK(back.active[0].agent.value == 1.5f);
  CHECK(back.active[0].recent_scores == std::deque<double>{0.1, 0.2});
  CHECK(back.archive[0].agent.value == -2.0f);
  CHECK(back.archive[0].solved);
  nlohmann::json broken = state;
  broken["active"][0].erase("solved");
  CHECK_THROWS_WITH_AS(roel::poet::read_poet_state<LengthEncoding>({"/nowhere", broken, agents}, ScalarAgent{}),
                       doctest::Contains("malformed checkpoint state"), roel::Error);
}

namespace {

/// An encoding with what PATA-EC needs and no distance.
struct PlainEncoding {
  int size = 1;
  bool operator==(const PlainEncoding&) const = default;
  PlainEncoding mutate(roel::Rng&) const { return {size + 1}; }
  std::string name() const { return std::to_string(size); }
  std::string to_json() const { return std::to_string(size); }
  static PlainEncoding from_json(const std::string& text) { return {std::stoi(text)}; }
};
struct MeasuredEncoding : PlainEncoding {
  MeasuredEncoding mutate(roel::Rng&) const { return {{size + 1}}; }
  static MeasuredEncoding from_json(const std::string& text) { return {{std::stoi(text)}}; }
};
double distance(const MeasuredEncoding& a, const MeasuredEncoding& b) { return std::abs(a.size - b.size); }

/// An executor whose `map` takes only jobs returning double: an Executor, but not one the POET
/// loop can give its jobs to.
struct DoublesOnlyExecutor {
  std::vector<double> map(std::size_t count, const std::function<double(std::size_t)>& job) {
    std::vector<double> out;
    for (std::size_t i = 0; i < count; ++i) out.push_back(job(i));
    return out;
  }
  std::size_t workers() const { return 1; }
};

struct AnyEnv {
  using Encoding = PlainEncoding;
};

}  // namespace

TEST_CASE("the seams: distance only for EncodingDistance, executors checked with the loop's own jobs") {
  static_assert(roel::Encoding<PlainEncoding>);
  static_assert(!roel::EncodingWithDistance<PlainEncoding>);
  static_assert(roel::EncodingWithDistance<MeasuredEncoding>);
  static_assert(roel::Novelty<roel::poet::PataEc, PlainEncoding>);
  static_assert(roel::Novelty<roel::poet::EncodingDistance, MeasuredEncoding>);
  static_assert(roel::Executor<DoublesOnlyExecutor>);
  static_assert(!roel::PoetExecutor<DoublesOnlyExecutor, AnyEnv, ScalarAgent>);
  static_assert(roel::PoetExecutor<roel::exec::SerialExecutor, AnyEnv, ScalarAgent>);
  static_assert(!roel::RunsPoetJobs<roel::exec::SerialExecutor, AnyEnv, ScalarAgent>);
  // EncodingDistance really measures with the encoding's distance.
  roel::poet::NoveltyInput<MeasuredEncoding> in;
  in.population = {MeasuredEncoding{{1}}, MeasuredEncoding{{4}}};
  in.candidates = {MeasuredEncoding{{2}}};
  in.k = 1;
  CHECK(roel::poet::EncodingDistance{}(in) == std::vector<double>{1.0});
}
