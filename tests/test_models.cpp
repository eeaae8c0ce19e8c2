// The shipped skills (models/, made by scripts/ship-models.sh from the paper-scale experiment):
// every file matches its SHA-256 in models/SHA256SUMS, and each agent, loaded the way `roel eval`
// loads it, reproduces the small evaluation committed beside it (models/check/summary.json)
// within the tolerances below. The evaluation itself is library code (eval/paper_evaluation.hpp)
// and must not depend on the thread count.
//
// ROEL_MODELS_DIR (environment) points the test at another models directory.
#include <doctest/doctest.h>

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include <roel/eval/paper_evaluation.hpp>
#include <roel/exec/threads.hpp>
#include <roel/io/atomic_file.hpp>
#include <roel/io/sha256.hpp>

#include "runs.hpp"

namespace fs = std::filesystem;

namespace {

fs::path models_dir() {
  if (const char* dir = std::getenv("ROEL_MODELS_DIR"); dir != nullptr && *dir != '\0') return dir;
  return ROEL_SOURCE_MODELS_DIR;
}

nlohmann::json check_summary() {
  return nlohmann::json::parse(roel::io::read_file(models_dir() / "check" / "summary.json"));
}

roel::eval::PaperEvaluationOptions check_options(const nlohmann::json& settings) {
  roel::eval::PaperEvaluationOptions o;
  o.episodes = settings.at("episodes").get<int>();
  o.dynamics_skills = settings.at("dynamics_skills").get<int>();
  o.max_steps = settings.at("max_steps").get<int>();
  o.seed = settings.at("seed").get<std::uint64_t>();
  return o;
}

// Tolerances. On the build scripts/test.sh makes, which made the check, the numbers come back to
// the last bit; another BLAS, compiler or flag set rounds the networks differently in the last
// bits and a walker's contacts amplify that over an episode. Measured on the shipped ROEL agent,
// this build against the OpenBLAS build (models/README.md): one skill's travel moved 1.19 m, the
// mean over skills 0.16 m, the aggregates up to 5.4%, no count.
constexpr double skill_travel_tolerance_m = 1.5;
constexpr double mean_travel_tolerance_m = 0.3;
constexpr double relative_tolerance = 0.10;

void check_close(const nlohmann::json& got, const nlohmann::json& want, const std::string& what) {
  CAPTURE(what);
  for (const char* key : {"dispersion_of_skill_means", "dynamics_error_x_velocity", "dynamics_error_y_velocity",
                          "dynamics_error_angle", "mean_episode_length"}) {
    CAPTURE(key);
    const double g = got.at(key).get<double>(), w = want.at(key).get<double>();
    CHECK(std::abs(g - w) <= relative_tolerance * std::max(std::abs(w), 1e-3));
  }
  CHECK(got.at("dynamics_skills") == want.at("dynamics_skills"));
  const auto& gd = got.at("mean_displacement");
  const auto& wd = want.at("mean_displacement");
  REQUIRE(gd.size() == wd.size());
  double total = 0.0;
  for (std::size_t k = 0; k < gd.size(); ++k) {
    CAPTURE(k);
    const double difference = std::abs(gd[k].get<double>() - wd[k].get<double>());
    CHECK(difference <= skill_travel_tolerance_m);
    total += difference;
  }
  CHECK(total / static_cast<double>(gd.size()) <= mean_travel_tolerance_m);
  for (const char* key : {"skills_travelling_over_5m", "skills_reaching_first_obstacle"}) {
    CAPTURE(key);
    CHECK(std::abs(got.at(key).get<int>() - want.at(key).get<int>()) <= 1);
  }
}

}  // namespace

TEST_CASE("every shipped file matches its SHA-256 in models/SHA256SUMS") {
  const fs::path dir = models_dir();
  std::istringstream sums(roel::io::read_file(dir / "SHA256SUMS"));
  int files = 0;
  for (std::string line; std::getline(sums, line);) {
    if (line.empty()) continue;
    REQUIRE(line.size() > 66);  // "<64 hex>  <path>", as sha256sum writes it
    const std::string digest = line.substr(0, 64), path = line.substr(66);
    CAPTURE(path);
    CHECK(roel::io::sha256_hex(roel::io::read_file(dir / path)) == digest);
    ++files;
  }
  // Each shipped agent: its weights and config; and the check evaluation.
  CHECK(files >= 3);
  const auto summary = check_summary();  // the loop below reads into it: keep it alive
  for (const auto& label : summary.at("runs")) {
    const fs::path run = summary.at(label.get<std::string>()).at("run_dir").get<std::string>();
    CAPTURE(run);
    CHECK(fs::exists(dir / run.filename() / roel::cli::evaluation_weights_file));
  }
}

TEST_CASE("a shipped entry whose file no longer matches models/SHA256SUMS is refused before it loads") {
  const fs::path copy = fs::temp_directory_path() / ("roel_test_models_" + std::to_string(::getpid()));
  fs::remove_all(copy);
  fs::create_directories(copy);
  fs::copy(models_dir() / "roel", copy / "roel", fs::copy_options::recursive);
  fs::copy_file(models_dir() / "SHA256SUMS", copy / "SHA256SUMS");
  CHECK_NOTHROW(roel::cli::open_run(copy / "roel"));  // the intact copy loads
  std::string bytes = roel::io::read_file(copy / "roel" / roel::cli::evaluation_weights_file);
  REQUIRE(bytes.size() > 200);
  bytes[200] = static_cast<char>(bytes[200] ^ 1);
  roel::io::write_file_atomically(copy / "roel" / roel::cli::evaluation_weights_file, bytes);
  CHECK_THROWS_WITH_AS(roel::cli::open_run(copy / "roel"), doctest::Contains("SHA256SUMS lists"), roel::Error);
  fs::remove(copy / "roel" / roel::cli::evaluation_weights_file);
  CHECK_THROWS_WITH_AS(roel::cli::open_run(copy / "roel"), doctest::Contains("but missing"), roel::Error);
  fs::remove_all(copy);
}

TEST_CASE("the shipped agents reproduce their committed check evaluation, whatever the thread count") {
  const fs::path dir = models_dir();
  const auto summary = check_summary();
  const auto& settings = summary.at("settings");
  const auto options = check_options(settings);
  const std::pair<std::string, roel::envs::TerrainEncoding> encodings[] = {
      {"in_sample", roel::envs::TerrainEncoding::from_json(settings.at("in_sample").dump())},
      {"out_of_sample", roel::envs::TerrainEncoding::from_json(settings.at("out_of_sample").dump())}};
  REQUIRE(!summary.at("runs").empty());
  roel::exec::ThreadExecutor two(2), one(1);
  for (const auto& label_json : summary.at("runs")) {
    const std::string label = label_json.get<std::string>();
    CAPTURE(label);
    const auto& want = summary.at(label);
    // The directory as shipped: models/<stage>, whatever path the check was made from.
    const auto run = roel::cli::open_run(dir / fs::path(want.at("run_dir").get<std::string>()).filename());
    CHECK(run.label == label);
    const auto agent = roel::cli::load_agent(run);
    for (std::size_t e = 0; e < 2; ++e) {
      auto o = options;
      o.encoding_index = e;
      const auto result = roel::eval::evaluate_like_the_paper(agent, run.dads.skills, encodings[e].second, o, two);
      check_close(result.summary(), want.at(encodings[e].first), label + " " + encodings[e].first);
      if (e == 0) {  // one lane gives the same numbers bit for bit
        const auto serial = roel::eval::evaluate_like_the_paper(agent, run.dads.skills, encodings[e].second, o, one);
        CHECK(serial.summary() == result.summary());
        CHECK(serial.returns == result.returns);
      }
    }
  }
}
