#pragma once
// Running a subcommand of the `roel` command from inside a program (a stage of `roel
// experiment`, or a call from Python: python/module.cpp), and what a training subcommand reports
// while it runs. The arguments are parsed by the subcommand's own CLI11 options, so the options,
// defaults, TOML files and checks are exactly the command line's: there is one place per setting.
#include <chrono>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <roel/core/progress.hpp>

namespace roel::cli {

/// What a training subcommand reports after each POET iteration or single-learner chunk: its
/// metrics line, the iterations (or DADS steps) done and the total. Without one, the command
/// prints its progress line.
using ProgressCallback = std::function<void(const nlohmann::json& line, int done, int total)>;

/// Runs a single learner's run (run/learner_run.hpp: `roel dads`, `roel sac`) on `env` to its
/// end, reporting each chunk's metrics line to `on_chunk`, or without one on the progress line
/// as `status(line)`. Returns the wall seconds this process spent on it.
template <class Run, class Env, class Status>
double run_reporting(Run& run, Env& env, const ProgressCallback& on_chunk, const Status& status, int checkpoint_every) {
  const auto start = std::chrono::steady_clock::now();
  Progress progress(run.config().steps, run.steps_done());
  run.run(
      env,
      [&](const nlohmann::json& line) {
        if (on_chunk)
          on_chunk(line, run.steps_done(), run.config().steps);
        else
          progress.update(run.steps_done(), status(line));
      },
      checkpoint_every);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

/// Parses `args` (the subcommand's name, then its options as on the command line) into
/// `command`, whose options are added to `app`; `app` must outlive the command's run().
template <class Command>
void parse_subcommand(CLI::App& app, Command& command, const std::vector<std::string>& args) {
  command.add(app);
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 parses a reversed vector
  app.parse(reversed);
}

/// Runs another subcommand of this program with `args`; `run_arguments` go to its run().
template <class Command, class... RunArguments>
int run_subcommand(const std::vector<std::string>& args, RunArguments&&... run_arguments) {
  CLI::App app;
  Command command;
  parse_subcommand(app, command, args);
  return command.run(std::forward<RunArguments>(run_arguments)...);
}

}  // namespace roel::cli
