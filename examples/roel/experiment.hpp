#pragma once
// `roel experiment` — the paper's whole comparison (§5) as one resumable pipeline
// (roel::run::Pipeline) in one directory, from one config file:
//   roel     ROEL (POET + DADS) from the flat start           final: the evaluated agent, visited region
//   dads     DADS on gym's normal walker, baseline_steps        final: its agent
//   dads_dr  DADS-DR over the region ROEL visited              final: its agent
//   eval     figures 3 and 4 (`roel eval` on the three finals)  final: CSVs, summary.json, PNGs
//   render   figures 1 and 2 (`roel render`)                    final: filmstrips
//   summary  what the skills do, the POET run, claims, compute   final: summary.json (`roel summary` writes .md too)
// Running the same command again continues where it stopped (each training stage resumes from
// its latest checkpoint); later stages read only the earlier stages' final/ directories.
#include <algorithm>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include <roel/core/json.hpp>
#include <roel/roel.hpp>
#include <roel/run/pipeline.hpp>

#include "dads_baseline.hpp"
#include "eval.hpp"
#include "render.hpp"
#include "runs.hpp"
#include "settings.hpp"
#include "subcommand.hpp"
#include "summary.hpp"
#include "toml_config.hpp"

namespace roel::cli {

class ExperimentCommand {
 public:
  void add(CLI::App& root) {
    app_ =
        root.add_subcommand("experiment", "the paper's comparison, ROEL vs DADS vs DADS-DR, as one resumable pipeline");
    app_->footer("Run the same command again to continue. Stage outputs: DIR/<stage>/final/ (docs/results.md).");
    add_toml_config(*app_);
    app_->add_option("--run-dir", run_dir_, "experiment directory (keep it outside the repository checkout)")
        ->required();
    app_->add_option("--threads", threads_, "cores to use in every stage (0: all); results do not depend on it")
        ->capture_default_str();
    app_->add_option("--seed", poet_.seed, "master seed of every stage")->capture_default_str();
    app_->add_option("--checkpoint-steps", checkpoint_steps_,
                     "baselines: checkpoint every N steps inside a chunk (1: a stop loses at most the step under way; "
                     "0: at chunk ends only); results do not depend on it")
        ->capture_default_str();
    app_->add_option("--experiment.baseline_steps", baseline_steps_, "DADS steps of DADS and DADS-DR (paper A.2: 5600)")
        ->capture_default_str();
    app_->add_option("--experiment.chunk", chunk_, "baseline steps per chunk: fresh episodes and a checkpoint")
        ->capture_default_str();
    app_->add_option("--experiment.episodes", episodes_, "evaluation episodes per skill (paper: 100)")
        ->capture_default_str();
    app_->add_option("--experiment.dynamics_skills", dynamics_skills_, "skills of figure 4 (paper: 5)")
        ->capture_default_str();
    app_->add_option("--experiment.render_steps", render_steps_, "steps drawn in figures 1 and 2")
        ->capture_default_str();
    app_->add_option("--experiment.render_skills", render_skills_, "ROEL skills drawn in figure 1")
        ->capture_default_str();
    add_poet_options(*app_, poet_);
    add_terrain_options(*app_, terrain_);
    add_dads_options(*app_, dads_);
  }
  CLI::App* app() const noexcept { return app_; }

  int run() {
    apply_toml_config(*app_);
    poet_.validate("roel experiment settings");
    terrain_.validate("roel experiment settings");
    dads_.learner_config("roel experiment settings");
    if (baseline_steps_ <= 0)
      throw Error::invalid("roel experiment", "experiment.baseline_steps", baseline_steps_, "a positive count");
    if (chunk_ <= 0) throw Error::invalid("roel experiment", "experiment.chunk", chunk_, "a positive count");
    if (episodes_ <= 0) throw Error::invalid("roel experiment", "experiment.episodes", episodes_, "a positive count");
    if (render_skills_ <= 0 || render_skills_ > dads_.skills)
      throw Error::invalid("roel experiment", "experiment.render_skills", render_skills_,
                           "1 to the number of skills (" + std::to_string(dads_.skills) + ")");
    const std::filesystem::path root(run_dir_);
    const nlohmann::json config{{"seed", poet_.seed},
                                {"poet", poet_.to_json()},
                                {"terrain", terrain_.to_json()},
                                {"dads", dads_.to_json()},
                                {"experiment",
                                 {{"baseline_steps", baseline_steps_},
                                  {"chunk", chunk_},
                                  {"episodes", episodes_},
                                  {"dynamics_skills", dynamics_skills_},
                                  {"render_steps", render_steps_},
                                  {"render_skills", render_skills_}}}};
    const std::size_t cores = threads_ == 0 ? std::max(1u, std::thread::hardware_concurrency()) : threads_;
    run::Pipeline pipeline(root, config);
    // Units: DADS training steps. ROEL's budget is the paper's formula over its iterations;
    // the evaluation of three agents costs about as much as 150 DADS steps here, the renders 10.
    const double roel_units = roel_budget();
    pipeline.add(
        {"roel", roel_units, "DADS steps", [&](const run::StageContext& ctx) { return roel_stage(ctx, cores); }});
    pipeline.add({"dads", double(baseline_steps_), "DADS steps",
                  [&](const run::StageContext& ctx) { return dads_stage(ctx, cores, false); }});
    pipeline.add({"dads_dr", double(baseline_steps_), "DADS steps",
                  [&](const run::StageContext& ctx) { return dads_stage(ctx, cores, true); }});
    pipeline.add({"eval", 150.0 * episodes_ / 100.0, "DADS steps",
                  [&](const run::StageContext& ctx) { return eval_stage(ctx, cores); }});
    pipeline.add({"render", 10.0, "DADS steps", [&](const run::StageContext& ctx) { return render_stage(ctx); }});
    pipeline.add({"summary", 1.0, "DADS steps", [&](const run::StageContext& ctx) {
                    const nlohmann::json summary = SummaryCommand::summarize(root, static_cast<int>(cores));
                    std::filesystem::create_directories(ctx.final_directory());
                    io::write_file_atomically(ctx.final_directory() / "summary.json", summary.dump(1) + "\n");
                    io::write_file_atomically(ctx.final_directory() / "summary.md", SummaryCommand::markdown(summary));
                    return nlohmann::json{{"claims", summary.at("claims")}, {"compute", summary.at("compute")}};
                  }});
    pipeline.run();
    std::printf("experiment done: %s (stages' final outputs in %s/<stage>/final/)\n", root.c_str(), root.c_str());
    return 0;
  }

 private:
  /// DADS steps ROEL trains in all when every reproduction fills the population (paper A.2:
  /// 3 × 3 × 40 + 3 × 21 × 40 = 5400 at its settings), an estimate for the progress line.
  double roel_budget() const {
    double steps = 0.0;
    int pairs = 1;
    for (int i = 0; i < poet_.iterations; ++i) {
      if (i > 0 && i % poet_.reproduce_every == 0) pairs = std::min(poet_.capacity, pairs + poet_.max_admitted);
      steps += pairs * poet_.training_steps_per_iteration;
    }
    return steps;
  }

  nlohmann::json roel_stage(const run::StageContext& ctx, std::size_t cores) const {
    const auto dir = ctx.directory() / "run";
    exec::ThreadExecutor executor(cores);
    auto agent = dads_.make_learner<envs::BipedalWalker>(poet_.seed);
    const bool resume = std::filesystem::exists(io::RunDirectory(dir).config_path());
    auto poet =
        resume ? ROEL<>::resume(dir, agent, executor) : ROEL<>(poet_, envs::TerrainEncoding::flat(), agent, executor);
    const envs::TerrainMutation terrain = terrain_;
    poet.set_mutation([terrain](const envs::TerrainEncoding& e, Rng& rng) { return e.mutate(rng, terrain); });
    const double budget = roel_budget();
    double steps_done = 0.0;
    for (const auto& line : io::RunDirectory(dir).read_metrics()) steps_done += trained_steps(line);
    ctx.progress(steps_done, budget,
                 "iteration " + std::to_string(poet.iteration()) + " of " + std::to_string(poet_.iterations));
    poet.run(dir,
             {{"command", "train"}, {"learner", "dads"}, {"dads", dads_.to_json()}, {"terrain", terrain.to_json()}},
             [&](const nlohmann::json& line) {
               steps_done += trained_steps(line);
               ctx.progress(std::min(steps_done, budget), budget,
                            "iteration " + std::to_string(poet.iteration()) + ": " + poet.status_text());
             });
    // Final outputs: the evaluated agent (the oldest active pair: the lineage trained from the
    // start, as `roel eval` picks it), the visited region, the metrics.
    const auto run = open_run(dir);
    std::uint64_t pair = 0;
    const WalkerAgent evaluated = load_agent(run, std::nullopt, &pair);
    nlohmann::json final_config = run.config;
    final_config["evaluated_pair"] = pair;
    export_final(ctx, dir, evaluated, final_config);
    const auto visited = visited_encodings(dir);
    const auto region = envs::EncodingRegion::spanned_by(visited);
    nlohmann::json list = nlohmann::json::array();
    double nearest = std::numeric_limits<double>::infinity();
    const auto oos = envs::TerrainEncoding::out_of_sample_test();
    for (const auto& e : visited) {
      list.push_back(e.to_json_object());
      nearest = std::min(nearest, distance(e, oos));
    }
    const nlohmann::json visited_json{{"encodings", list},
                                      {"region", region.to_json()},
                                      {"out_of_sample", oos.to_json_object()},
                                      {"out_of_sample_distance_to_nearest_visited", nearest}};
    io::write_file_atomically(ctx.final_directory() / "visited.json", visited_json.dump(1) + "\n");
    return {{"iterations", poet.iteration()},
            {"active", poet.active().size()},
            {"archived", poet.archive().size()},
            {"annecs", poet.annecs()},
            {"evaluated_pair", pair},
            {"visited_encodings", visited.size()},
            {"out_of_sample_distance_to_nearest_visited", nearest}};
  }

  /// DADS steps a POET metrics line's optimize phase trained (pairs × steps per iteration).
  double trained_steps(const nlohmann::json& line) const {
    return static_cast<double>(line.value("pairs", nlohmann::json::array()).size()) *
           poet_.training_steps_per_iteration;
  }

  nlohmann::json dads_stage(const run::StageContext& ctx, std::size_t cores, bool domain_randomization) const {
    DadsCommand dads;
    dads.run_dir_ = (ctx.directory() / "run").string();
    dads.steps_ = baseline_steps_;
    dads.checkpoint_every_ = chunk_;
    dads.checkpoint_steps_ = checkpoint_steps_;
    dads.seed_ = poet_.seed;
    dads.dads_ = dads_;
    dads.domain_randomization_ = domain_randomization;
    if (domain_randomization) dads.from_run_ = ctx.final_of("roel").string();
    exec::LanePool lanes(cores);
    const bool resume = std::filesystem::exists(io::RunDirectory(dads.run_dir_).config_path());
    dads.train(lanes, resume ? std::optional<int>(0) : std::nullopt,
               [&](const nlohmann::json& line, int done, int steps) {
                 ctx.progress(done, steps, DadsCommand::chunk_status(line));
               });
    const auto run = open_run(dads.run_dir_);
    const WalkerAgent agent = load_agent(run);
    export_final(ctx, dads.run_dir_, agent, run.config);
    return {{"steps", baseline_steps_}, {"label", run.label}};
  }

  /// A stage's agent as evaluation weights, with its run's config and metrics: a directory
  /// `roel eval`, `roel render` and `roel select` load like a run.
  static void export_final(const run::StageContext& ctx, const std::filesystem::path& run_dir, const WalkerAgent& agent,
                           const nlohmann::json& config) {
    const auto out = ctx.final_directory();
    std::filesystem::create_directories(out);
    io::TensorFile weights;
    agent.save_evaluation(weights, "agent");
    io::save_safetensors(out / evaluation_weights_file, weights);
    io::write_file_atomically(out / "config.json", config.dump(2) + "\n");
    io::write_file_atomically(out / "metrics.jsonl", io::read_file(io::RunDirectory(run_dir).metrics_path()));
  }

  nlohmann::json eval_stage(const run::StageContext& ctx, std::size_t cores) const {
    const auto out = ctx.final_directory();
    std::vector<std::string> args{"eval",
                                  "--run-dir",
                                  ctx.final_of("roel").string(),
                                  ctx.final_of("dads").string(),
                                  ctx.final_of("dads_dr").string(),
                                  "--out",
                                  out.string(),
                                  "--episodes",
                                  std::to_string(episodes_),
                                  "--dynamics-skills",
                                  std::to_string(dynamics_skills_),
                                  "--seed",
                                  std::to_string(poet_.seed),
                                  "--threads",
                                  std::to_string(cores)};
    ctx.progress(0, 1, "figures 3 and 4: " + std::to_string(episodes_) + " episodes per skill, 3 agents, 2 terrains");
    run_subcommand<EvalCommand>(args);
    return parse_json(io::read_file(out / "summary.json"), (out / "summary.json").string());
  }

  nlohmann::json render_stage(const run::StageContext& ctx) const {
    const auto out = ctx.final_directory();
    std::filesystem::create_directories(out);
    std::vector<std::string> fig1{"render", "--run-dir", ctx.final_of("roel").string(),  "--encoding",
                                  "normal", "--steps",   std::to_string(render_steps_),  "--frames",
                                  "6",      "--out",     (out / "figure1.png").string(), "--skill"};
    for (int k = 0; k < render_skills_; ++k) fig1.push_back(std::to_string(k));
    ctx.progress(0, 2, "figure 1: ROEL's skills on gym's normal terrain");
    run_subcommand<RenderCommand>(fig1);
    std::vector<std::string> fig2{"render",
                                  "--run-dir",
                                  ctx.final_of("roel").string(),
                                  ctx.final_of("dads").string(),
                                  "--encoding",
                                  "out_of_sample",
                                  "--steps",
                                  std::to_string(render_steps_),
                                  "--frames",
                                  "6",
                                  "--out",
                                  (out / "figure2.png").string(),
                                  "--skill",
                                  "0",
                                  "1",
                                  "2",
                                  "3"};
    ctx.progress(1, 2, "figure 2: ROEL and DADS on the out-of-sample terrain");
    run_subcommand<RenderCommand>(fig2);
    ctx.progress(2, 2, "done");
    return {{"figure1", "figure1.png"}, {"figure2", "figure2.png"}};
  }

  CLI::App* app_ = nullptr;
  poet::PoetConfig poet_;
  envs::TerrainMutation terrain_;
  DadsSettings dads_;
  std::string run_dir_;
  std::size_t threads_ = 0;
  int checkpoint_steps_ = 1;
  int baseline_steps_ = 5600;
  int chunk_ = 40;
  int episodes_ = 100;
  int dynamics_skills_ = 5;
  int render_steps_ = 600;
  int render_skills_ = 6;
};

}  // namespace roel::cli
