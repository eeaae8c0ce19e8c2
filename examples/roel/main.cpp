// roel — the command: train ROEL, the DADS baselines, evaluate them as the paper does, draw
// and use the skills. `roel <subcommand> --help` tells each one's options; every option can
// also come from a TOML file (`--config FILE`, keys = option names, flags override).
//
// Exit codes: 0 done, 2 bad input (one line on stderr naming file, key, value, expected).
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>

#include <CLI/CLI.hpp>

#include <roel/version.hpp>

#include "dads_baseline.hpp"
#include "eval.hpp"
#include "experiment.hpp"
#include "plan.hpp"
#include "render.hpp"
#include "report.hpp"
#include "sac.hpp"
#include "select.hpp"
#include "summary.hpp"
#include "toml_config.hpp"
#include "train.hpp"

#ifdef EIGEN_USE_BLAS
extern "C" void openblas_set_num_threads(int);
#endif

namespace {

/// CLI11's "Could not convert: --NAME = VALUE" names the option and the value but not what the
/// option takes: say it the way roel::Error does, with the subcommand as the place. Any other
/// wording (another CLI11) is passed on as it is.
std::string conversion_message(const CLI::App& app, const CLI::ConversionError& e) {
  const std::string what = e.what(), prefix = "Could not convert: ", separator = " = ";
  const std::size_t at = what.find(separator);
  if (what.rfind(prefix, 0) != 0 || at == std::string::npos) return what;
  const std::string name = what.substr(prefix.size(), at - prefix.size());
  for (const CLI::App* sub : app.get_subcommands()) {
    const CLI::Option* op = sub->get_option_no_throw(name);
    if (op == nullptr) continue;
    const bool list = op->get_items_expected_max() > 1;
    return roel::Error::invalid("roel " + sub->get_name(), name.substr(name.find_first_not_of('-')),
                                what.substr(at + separator.size()),
                                list ? roel::cli::expected_each(*op) : roel::cli::expected(*op))
        .what();
  }
  return what;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"roel — rewardless open-ended learning (POET + DADS + SAC) on BipedalWalker"};
  app.set_version_flag("--version", std::string("roel ") + roel::version);
  app.require_subcommand(1);
  app.footer(
      "Examples:\n"
      "  roel train --config configs/quick.toml --run-dir runs/quick\n"
      "  roel dads --steps 200 --run-dir runs/dads\n"
      "  roel sac --run-dir runs/sac   # SAC from scratch on gym's walker (SB3 zoo's settings)\n"
      "  roel eval --run-dir runs/quick\n"
      "  roel render --run-dir runs/quick --skill 3 --encoding out_of_sample\n"
      "  roel select --run-dir runs/quick --task extrinsic --encoding normal\n"
      "  roel plan --run-dir models/roel --task forward   # MPC over skills with the skill dynamics\n"
      "  roel report --run-dir runs/quick   # a page: tree of environments, ANNECS, skills\n"
      "  roel experiment --config configs/paper.toml --run-dir ~/roel-paper");
#ifdef EIGEN_USE_BLAS
  openblas_set_num_threads(1);  // parallelism lives in the executors; BLAS runs single-threaded
#endif
  roel::cli::TrainCommand train;
  roel::cli::DadsCommand dads;
  roel::cli::EvalCommand eval;
  roel::cli::RenderCommand render;
  roel::cli::SelectCommand select;
  roel::cli::ExperimentCommand experiment;
  roel::cli::SummaryCommand summary;
  roel::cli::ReportCommand report;
  roel::cli::SacCommand sac;
  roel::cli::PlanCommand plan;
  train.add(app);
  dads.add(app);
  eval.add(app);
  render.add(app);
  select.add(app);
  experiment.add(app);
  summary.add(app);
  report.add(app);
  sac.add(app);
  plan.add(app);
  // A first word that names no subcommand is a mistyped one: CLI11 would take `roel sca --help`
  // for the top-level help (exit 0) and `roel sca` for a stray argument.
  if (argc > 1 && argv[1][0] != '-') {
    std::string known;
    bool found = false;
    for (auto* sub : app.get_subcommands([](CLI::App*) { return true; })) {
      known += (known.empty() ? "" : ", ") + sub->get_name();
      found = found || sub->check_name(argv[1]);
    }
    if (!found) {
      std::fprintf(stderr, "error: unknown subcommand '%s': expected one of %s (see roel --help)\n", argv[1],
                   known.c_str());
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
    if (train.app()->parsed()) return train.run();
    if (dads.app()->parsed()) return dads.run();
    if (eval.app()->parsed()) return eval.run();
    if (render.app()->parsed()) return render.run();
    if (select.app()->parsed()) return select.run();
    if (experiment.app()->parsed()) return experiment.run();
    if (summary.app()->parsed()) return summary.run();
    if (report.app()->parsed()) return report.run();
    if (sac.app()->parsed()) return sac.run();
    if (plan.app()->parsed()) return plan.run();
  } catch (const CLI::Success& e) {
    return app.exit(e);
  } catch (const CLI::ConversionError& e) {
    std::fprintf(stderr, "error: %s (see --help)\n", conversion_message(app, e).c_str());
    return 2;
  } catch (const CLI::ParseError& e) {
    // CLI11's own message names the option; usage errors are bad input too.
    std::fprintf(stderr, "error: %s (see --help)\n", e.what());
    return 2;
  } catch (const roel::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const nlohmann::json::exception& e) {
    std::fprintf(stderr, "error: malformed run files: %s\n", e.what());
    return 2;
  } catch (const std::filesystem::filesystem_error& e) {
    // A path the user gave that cannot be read or made (permissions, a file where a folder
    // should be): bad input, named with the reason.
    std::fprintf(stderr, "error: %s: %s (check the path and its permissions)\n", e.path1().string().c_str(),
                 e.code().message().c_str());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "internal error: %s\n", e.what());
    return 1;
  }
  return 0;
}
