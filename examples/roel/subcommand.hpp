#pragma once
// Running a subcommand of the `roel` command from inside a program: a stage of `roel
// experiment`, or a call from Python (python/module.cpp). The arguments are parsed by the
// subcommand's own CLI11 options, so the options, defaults, TOML files and checks are exactly
// the command line's: there is one place per setting.
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

namespace roel::cli {

/// What a training subcommand reports after each POET iteration or single-learner chunk: its
/// metrics line, the iterations (or DADS steps) done and the total. Without one, the command
/// prints its progress line.
using ProgressCallback = std::function<void(const nlohmann::json& line, int done, int total)>;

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
