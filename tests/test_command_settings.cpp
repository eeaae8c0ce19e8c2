// The roel command's settings (examples/roel/settings.hpp): their defaults are the library's;
// and its TOML config reader (toml_config.hpp): dotted keys set options, the command line
// overrides the file, and every bad key, type or line is refused with file, key, value and what
// was expected.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "poet_history.hpp"
#include "settings.hpp"
#include "support/fixtures.hpp"
#include "toml_config.hpp"

namespace {

std::filesystem::path temp_file(const std::string& name) {
  return roel::testing::scratch_dir("test_command_settings", name);
}

struct TomlFixture {
  CLI::App app{"test"};
  int iterations = 24;
  double rate = 3e-4;
  std::vector<int> hidden{512, 512};
  bool flag = false;
  std::string name = "x";
  TomlFixture() {
    roel::cli::add_toml_config(app);
    app.add_option("--poet.iterations", iterations);
    app.add_option("--dads.learning_rate", rate);
    app.add_option("--dads.hidden", hidden);
    app.add_flag("--resume", flag);
    app.add_option("--name", name);
  }
  void parse(const std::string& toml, std::vector<std::string> args) {
    const auto path = temp_file("config.toml");
    {
      std::ofstream out(path);
      out << toml;
    }
    args.insert(args.begin(), {"test", "--config", path.string()});
    std::vector<const char*> argv;
    for (const auto& a : args) argv.push_back(a.c_str());
    app.parse(static_cast<int>(argv.size()), argv.data());
    roel::cli::apply_toml_config(app);
  }
};

}  // namespace

TEST_CASE("a TOML config sets options by dotted keys, and the command line overrides it") {
  TomlFixture f;
  f.parse("name = \"run\"\nresume = true\n[poet]\niterations = 6\n[dads]\nlearning_rate = 1e-3\nhidden = [64, 32]\n",
          {"--poet.iterations", "9"});
  CHECK(f.iterations == 9);
  CHECK(f.rate == doctest::Approx(1e-3));
  CHECK(f.hidden == std::vector<int>{64, 32});
  CHECK(f.flag);
  CHECK(f.name == "run");
}

TEST_CASE("a TOML config with an unknown key names it and suggests the closest known one") {
  TomlFixture f;
  CHECK_THROWS_WITH_AS(f.parse("[poet]\niteratons = 6\n", {}),
                       doctest::Contains("config.toml:2: key 'poet.iteratons' = 6: expected a setting of this command "
                                         "(did you mean 'poet.iterations'?)"),
                       roel::Error);
  TomlFixture g;
  CHECK_THROWS_WITH_AS(g.parse("learning_rate = 0.1\n", {}), doctest::Contains("did you mean 'dads.learning_rate'?"),
                       roel::Error);
}

TEST_CASE("a TOML config refuses wrong types and malformed text with file and line") {
  TomlFixture a;
  CHECK_THROWS_WITH_AS(a.parse("[poet]\niterations = \"six\"\n", {}),
                       doctest::Contains("config.toml:2: key 'poet.iterations' = 'six': expected an integer"),
                       roel::Error);
  TomlFixture b;
  CHECK_THROWS_WITH_AS(b.parse("[dads]\nhidden = 64\n", {}), doctest::Contains("expected a list, each an integer"),
                       roel::Error);
  TomlFixture c;
  CHECK_THROWS_WITH_AS(c.parse("resume = 1\n", {}), doctest::Contains("expected true or false"), roel::Error);
  TomlFixture d;
  CHECK_THROWS_WITH_AS(d.parse("[poet\niterations = 3\n", {}), doctest::Contains("config.toml:1:"), roel::Error);
  CHECK_THROWS_WITH_AS(TomlFixture().parse("[dads]\nlearning_rate = 1e-3\nlearning_rate = 2e-3\n", {}),
                       doctest::Contains("malformed TOML"), roel::Error);
}

TEST_CASE("the command's default DADS settings make the library's default DADS learner") {
  // The flat settings hold one value where the learner has several fields: a library default
  // they cannot express (say, critics wider than the actor) would show here.
  const roel::dads::DadsLearnerConfig made = roel::cli::DadsSettings{}.learner_config();
  const roel::dads::DadsLearnerConfig library;
  CHECK(made.agent.collect_steps == library.agent.collect_steps);
  CHECK(made.agent.gradient_steps == library.agent.gradient_steps);
  CHECK(made.agent.replay_capacity == library.agent.replay_capacity);
  CHECK(made.agent.evaluation_episodes == library.agent.evaluation_episodes);
  CHECK(made.agent.warmup_steps == library.agent.warmup_steps);
  CHECK(made.agent.sac.actor_hidden == library.agent.sac.actor_hidden);
  CHECK(made.agent.sac.critic_hidden == library.agent.sac.critic_hidden);
  CHECK(made.agent.sac.batch_size == library.agent.sac.batch_size);
  CHECK(made.agent.sac.actor_learning_rate == library.agent.sac.actor_learning_rate);
  CHECK(made.agent.sac.critic_learning_rate == library.agent.sac.critic_learning_rate);
  CHECK(made.agent.sac.alpha == library.agent.sac.alpha);
  CHECK(made.agent.sac.learn_alpha == library.agent.sac.learn_alpha);
  CHECK(made.agent.sac.reward_scale == library.agent.sac.reward_scale);
  CHECK(made.initial_collect_steps == library.initial_collect_steps);
  CHECK(made.score == library.score);
  CHECK(made.reward_once_per_step == library.reward_once_per_step);
  CHECK(made.dynamics.hidden == library.dynamics.hidden);
  CHECK(made.dynamics.batch_size == library.dynamics.batch_size);
  CHECK(made.dynamics.learning_rate == library.dynamics.learning_rate);
  CHECK(made.dynamics.steps_per_iteration == library.dynamics.steps_per_iteration);
  CHECK(made.dynamics.variance == library.dynamics.variance);
  CHECK(made.agent.sac.precision == library.agent.sac.precision);
  CHECK(made.dynamics.precision == library.dynamics.precision);
  // The one default filled in by type: DadsLearner's −|A|/2 for an unset target entropy, left
  // unset by both and filled in when a learner is made for an environment.
  CHECK_FALSE(library.agent.sac.target_entropy.has_value());
  CHECK_FALSE(made.agent.sac.target_entropy.has_value());
  const auto learner = roel::cli::DadsSettings{}.make_learner<roel::envs::BipedalWalker>(0);
  CHECK(*learner.config().agent.sac.target_entropy == -0.5 * roel::envs::BipedalWalker::action_dim);
  // And they round-trip through config.json.
  const roel::cli::DadsSettings s;
  CHECK(roel::settings_to_json(roel::cli::DadsSettings::from_json(s.to_json(), "t")) == s.to_json());
  CHECK_THROWS_WITH_AS(roel::cli::DadsSettings::from_json({{"skils", 8}}, "config.json"),
                       doctest::Contains("did you mean 'skills'"), roel::Error);
  // An optional setting: null is unset, a number sets it, anything else names key and value.
  CHECK(s.to_json().at("target_entropy").is_null());
  CHECK(*roel::cli::DadsSettings::from_json({{"target_entropy", -3.0}}, "t").target_entropy == -3.0);
  CHECK_FALSE(roel::cli::DadsSettings::from_json({{"target_entropy", nullptr}}, "t").target_entropy.has_value());
  CHECK_THROWS_WITH_AS(roel::cli::DadsSettings::from_json({{"target_entropy", "low"}}, "config.json"),
                       doctest::Contains("dads.target_entropy"), roel::Error);
}

TEST_CASE("an optional setting is an option that leaves the library's default until given") {
  roel::cli::DadsSettings unset, given;
  CLI::App a, b;
  roel::cli::add_dads_options(a, unset);
  roel::cli::add_dads_options(b, given);
  const char* none[] = {"roel"};
  a.parse(1, none);
  CHECK_FALSE(unset.target_entropy.has_value());
  const char* args[] = {"roel", "--dads.target_entropy", "-1.5"};
  b.parse(3, args);
  REQUIRE(given.target_entropy.has_value());
  CHECK(*given.target_entropy == -1.5);
}

TEST_CASE("an enum setting is an option by name: a bad name lists the choices, on the command line and in TOML") {
  roel::cli::DadsSettings s;
  CLI::App app;
  roel::cli::add_toml_config(app);
  roel::cli::add_dads_options(app, s);
  const char* args[] = {"roel", "--dads.variance", "learned", "--dads.score", "episode_return"};
  app.parse(5, args);
  CHECK(s.variance == roel::nn::MixtureVariance::learned);
  CHECK(s.score == roel::dads::DadsLearnerConfig::Score::episode_return);
  CHECK(s.to_json().at("variance") == "learned");

  roel::cli::DadsSettings t;
  CLI::App bad;
  roel::cli::add_dads_options(bad, t);
  const char* wide[] = {"roel", "--dads.variance", "wide"};
  CHECK_THROWS_WITH_AS(bad.parse(3, wide), doctest::Contains("key 'dads.variance' = wide: expected fixed or learned"),
                       CLI::ValidationError);

  roel::cli::DadsSettings u;
  CLI::App file;
  roel::cli::add_toml_config(file);
  roel::cli::add_dads_options(file, u);
  const auto path = temp_file("enum.toml");
  {
    std::ofstream out(path);
    out << "[dads]\nprecision = \"fp16\"\n";
  }
  const std::string p = path.string();
  const char* with_file[] = {"roel", "--config", p.c_str()};
  file.parse(3, with_file);
  std::string message;
  try {
    roel::cli::apply_toml_config(file);
  } catch (const roel::Error& e) {
    message = e.what();
  }
  CHECK(message.find("enum.toml") != std::string::npos);
  CHECK(message.find("key 'dads.precision' = fp16: expected fp32 or bf16") != std::string::npos);
}

TEST_CASE("dads.dynamics_precision sets the skill dynamics' products apart from SAC's; unset it follows precision") {
  using roel::nn::Precision;
  // Unset (every config written before the key): the dynamics take `precision`, as before.
  const roel::cli::DadsSettings s;
  CHECK(s.to_json().at("dynamics_precision").is_null());
  CHECK(
      roel::cli::DadsSettings::from_json({{"precision", "fp32"}}, "config.json").learner_config().dynamics.precision ==
      Precision::fp32);
  // An old config.json (no such key) reads, and rewrites itself unchanged but for the new null.
  nlohmann::json old = s.to_json();
  old.erase("dynamics_precision");
  CHECK(roel::settings_to_json(roel::cli::DadsSettings::from_json(old, "config.json")) == s.to_json());
  // Set, it alone decides the dynamics' precision; the actor's and critics' stay `precision`.
  const auto explicit_fp32 = roel::cli::DadsSettings::from_json({{"dynamics_precision", "fp32"}}, "config.json");
  REQUIRE(explicit_fp32.dynamics_precision.has_value());
  CHECK(explicit_fp32.learner_config().dynamics.precision == Precision::fp32);
  CHECK(explicit_fp32.learner_config().agent.sac.precision == Precision::fp32);
  // A bad name is refused naming file, key and value.
  CHECK_THROWS_WITH_AS(roel::cli::DadsSettings::from_json({{"dynamics_precision", "fp8"}}, "config.json"),
                       doctest::Contains("'dads.dynamics_precision' = fp8: expected fp32 or bf16"), roel::Error);
  // On the command line.
  roel::cli::DadsSettings cli;
  CLI::App app;
  roel::cli::add_dads_options(app, cli);
  const char* args[] = {"roel", "--dads.dynamics_precision", "fp32"};
  app.parse(3, args);
  REQUIRE(cli.dynamics_precision.has_value());
  CHECK(*cli.dynamics_precision == Precision::fp32);
  if (roel::nn::built_with_onednn() && roel::nn::cpu_has_avx512_bf16()) {
    const auto split =
        roel::cli::DadsSettings::from_json({{"precision", "bf16"}, {"dynamics_precision", "fp32"}}, "config.json");
    CHECK(split.learner_config().agent.sac.precision == Precision::bf16);
    CHECK(split.learner_config().dynamics.precision == Precision::fp32);
    const auto other = roel::cli::DadsSettings::from_json({{"dynamics_precision", "bf16"}}, "config.json");
    CHECK(other.learner_config().agent.sac.precision == Precision::fp32);
    CHECK(other.learner_config().dynamics.precision == Precision::bf16);
    // Unset, the dynamics follow a `precision` that is not the default.
    const auto follows = roel::cli::DadsSettings::from_json({{"precision", "bf16"}}, "config.json");
    CHECK(follows.learner_config().agent.sac.precision == Precision::bf16);
    CHECK(follows.learner_config().dynamics.precision == Precision::bf16);
  }
}

TEST_CASE("a POET history skips metrics lines that parse but are not a POET iteration's, as it skips damage") {
  const auto line = [](const char* text) { return nlohmann::json::parse(text); };
  const std::vector<nlohmann::json> lines{
      line("7"),  // a damaged line that still parses, first: the start's pairs come from the first good line
      line(R"({"iteration": 0, "annecs": 0, "pairs": [{"id": 0, "name": "r0", "encoding": {}}], "archive": []})"),
      line(R"({"iteratioN": 1})"),
      line(R"({"iteration": "1"})"),
      line(R"({"iteration": 1, "pairs": [{"id": "zero", "name": "r0"}]})"),
      line(R"({"iteration": 1, "reproduction": {"admitted": [{"id": 1}]}})"),
      line(R"({"iteration": 1, "annecs": 1, "archive": [0],
               "pairs": [{"id": 0, "name": "r0", "encoding": {}}, {"id": 1, "name": "r1", "encoding": {}}],
               "reproduction": {"admitted": [{"id": 1, "name": "r1", "parent": 0}]}})"),
      line("[1, 2]"),  // a damaged last line: the archive comes from the last good line
  };
  const nlohmann::json history = roel::cli::poet_history(lines);
  CHECK(history.at("iterations").size() == 2);
  CHECK(history.at("iterations").at(1).at("annecs") == 1);
  CHECK(history.at("iterations").at(1).at("admitted") == 1);
  const auto& tree = history.at("tree");
  REQUIRE(tree.size() == 2);
  CHECK(tree.at(0).at("name") == "r0");
  CHECK(tree.at(0).at("archived") == true);
  CHECK(tree.at(1).at("parent") == 0);
  CHECK(tree.at(1).at("created") == 1);
  CHECK(tree.at(1).at("archived") == false);
}
