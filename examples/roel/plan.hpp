#pragma once
// `roel plan` — zero-shot planning with a trained run's skill dynamics (DADS §6): a model-
// predictive controller over skills (eval/skill_planning.hpp) for the task "move forward as far
// as possible", beside the best single skill held for the whole episode, on the same terrains
// and resets. Writes plan.json; prints the comparison.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <numeric>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <roel/core/progress.hpp>
#include <roel/eval/skill_planning.hpp>
#include <roel/eval/skill_rollouts.hpp>
#include <roel/exec/threads.hpp>
#include <roel/io/atomic_file.hpp>

#include "runs.hpp"
#include "settings.hpp"
#include "toml_config.hpp"

namespace roel::cli {

class PlanCommand {
 public:
  void add(CLI::App& root) {
    app_ = root.add_subcommand("plan", "plan over skills with the learned skill dynamics (MPC) for a task");
    app_->footer(
        "Task 'forward': the predicted forward distance, from the predicted hull velocity "
        "(observation 2 = 0.12 vx, so a step covers obs[2] / 6 m).");
    add_toml_config(*app_);
    app_->add_option("--run-dir", run_dir_, "a trained run (roel train / roel dads) or models/ entry")->required();
    app_->add_option("--pair", pair_, "ROEL: the active pair whose skills plan (default: the oldest)");
    app_->add_option("--task", task_, "'forward': move forward as far as possible")->capture_default_str();
    app_->add_option("--encoding", encoding_, "terrain: normal, flat, hardcore, out_of_sample or JSON")
        ->capture_default_str();
    app_->add_option("--episodes", episodes_, "episodes (terrains) for the planner and for each single skill")
        ->capture_default_str();
    app_->add_option("--max-steps", max_steps_, "cut episodes at this many steps (0: the walker's 2000)")
        ->capture_default_str();
    app_->add_option("--seed", seed_, "seed of terrains, resets and the planner's draws")->capture_default_str();
    app_->add_option("--threads", threads_, "worker threads for the single-skill episodes (0: all cores)")
        ->capture_default_str();
    app_->add_option("--out", out_, "output directory (default: <run>/plan)");
    add_setting_options(*app_, planner_, "planner");
  }
  CLI::App* app() const noexcept { return app_; }

  int run() {
    apply_toml_config(*app_);
    if (task_ != "forward") throw Error::invalid("roel plan", "task", task_, "'forward'");
    if (episodes_ <= 0) throw Error::invalid("roel plan", "episodes", episodes_, "a positive count");
    if (max_steps_ < 0) throw Error::invalid("roel plan", "max-steps", max_steps_, "0 or a positive step count");
    planner_.validate("roel plan --planner");
    const envs::TerrainEncoding encoding = parse_encoding(encoding_, "roel plan --encoding");
    const TrainedRun run = open_run(run_dir_);
    std::uint64_t pair_used = 0;
    const WalkerAgent agent = load_agent(run, pair_, &pair_used);
    const auto& sac = agent.agent().sac();
    const auto& dynamics = agent.skill_dynamics();
    const int skills = run.dads.skills;
    auto make_env = [&](int e) {
      return envs::BipedalWalker(encoding,
                                 Rng::stream(seed_, {static_cast<std::uint64_t>(e)}, Purpose::terrain).next());
    };
    const Rng resets = Rng::stream(seed_, {1}, Purpose::evaluation);  // every method: the same resets

    // The best single skill: every skill held for whole episodes on the same terrains.
    exec::ThreadExecutor executor(threads_);
    Progress progress(skills + episodes_);
    int done = 0;
    const auto single = executor.map(static_cast<std::size_t>(skills), [&](std::size_t k) {
      Rng rng = resets;
      return eval::rollout_skill(sac, eval::one_hot_skill(static_cast<int>(k), skills), episodes_, make_env, rng, false,
                                 max_steps_);
    });
    std::vector<double> single_mean;
    for (const auto& s : single) single_mean.push_back(mean(s.displacements));
    const int best = static_cast<int>(std::max_element(single_mean.begin(), single_mean.end()) - single_mean.begin());
    done += skills;
    progress.update(done, "single skills");

    // MPC: one planner per episode, replanning every primitive_horizon steps.
    const auto forward = [](const Matrix&, const Matrix& next, Vector& reward) {
      reward = next.row(2).transpose() / 6.0f;
    };
    std::vector<eval::SkillPlanner<std::decay_t<decltype(dynamics)>>> planners;
    std::vector<Rng> planner_rngs;
    std::vector<int> current(static_cast<std::size_t>(episodes_), 0);
    std::vector<std::vector<int>> chosen(static_cast<std::size_t>(episodes_));
    std::vector<std::vector<double>> predicted(static_cast<std::size_t>(episodes_));
    // The box predicted states stay in: the dynamics' input statistics (moving mean and
    // variance of the states it trained on), mean ± state_clip σ.
    std::optional<std::pair<Vector, Vector>> bounds;
    if (planner_.state_clip > 0.0) {
      if (!dynamics.config().normalize || !dynamics.config().input_dimensions.empty())
        throw Error::invalid("roel plan", "planner.state_clip", planner_.state_clip,
                             "0 for skill dynamics without input statistics over the whole observation");
      const auto& n = dynamics.input_normalizer();
      const Vector sd = n.variance().cwiseSqrt() * static_cast<float>(planner_.state_clip);
      bounds.emplace(n.mean() - sd, n.mean() + sd);
    }
    for (int e = 0; e < episodes_; ++e) {
      planners.emplace_back(dynamics, planner_);
      if (bounds) planners.back().bound_states(bounds->first, bounds->second);
      planner_rngs.push_back(Rng::stream(seed_, {2, static_cast<std::uint64_t>(e)}, Purpose::exploration));
    }
    Rng rng = resets;
    int last_reported = -1;
    const auto mpc = eval::rollout_skills(
        sac, episodes_, make_env, rng,
        [&](int e, int t, ConstVectorRef observation, Eigen::Ref<Vector> z) {
          if (t % planner_.primitive_horizon == 0) {
            double expected = 0.0;
            current[e] = planners[e].plan(observation, forward, planner_rngs[e], &expected);
            chosen[e].push_back(current[e]);
            predicted[e].push_back(expected);
            if (t > last_reported) {  // the first episode to reach step t reports it
              last_reported = t;
              progress.update(done, "planning, step " + std::to_string(t));
            }
          }
          z = eval::one_hot_skill(current[e], skills);
        },
        false, max_steps_);
    done += episodes_;
    progress.update(done, "planned");

    const double mpc_mean = mean(mpc.displacements);
    nlohmann::json report{{"run_dir", run_dir_},
                          {"kind", run.label},
                          {"task", task_},
                          {"encoding", encoding.to_json_object()},
                          {"episodes", episodes_},
                          {"max_steps", max_steps_},
                          {"seed", seed_},
                          {"planner", planner_.to_json()},
                          {"mpc",
                           {{"displacements", mpc.displacements},
                            {"returns", mpc.returns},
                            {"lengths", mpc.lengths},
                            {"mean_displacement", mpc_mean},
                            {"skills_chosen", chosen},
                            {"predicted_distance_of_plan", predicted}}},
                          {"single_skill",
                           {{"mean_displacement_per_skill", single_mean},
                            {"best_skill", best},
                            {"best",
                             {{"displacements", single[best].displacements},
                              {"returns", single[best].returns},
                              {"lengths", single[best].lengths},
                              {"mean_displacement", single_mean[best]}}}}}};
    if (run.label == "ROEL") report["pair"] = pair_used;
    const std::filesystem::path out =
        out_.empty() ? std::filesystem::path(run_dir_) / "plan" : std::filesystem::path(out_);
    std::filesystem::create_directories(out);
    io::write_file_atomically(out / "plan.json", report.dump(2) + "\n");
    std::printf("\n%s on %s, task forward, %d episodes (the same terrains and resets for each row):\n",
                run.label.c_str(), encoding.name().c_str(), episodes_);
    std::printf("  %-34s %10s %10s\n", "", "distance m", "return");
    std::printf("  %-34s %10.2f %10.2f\n", "MPC over skills (skill dynamics)", mpc_mean, mean(mpc.returns));
    std::printf("  %-34s %10.2f %10.2f\n", ("best single skill (" + std::to_string(best) + ") held").c_str(),
                single_mean[best], mean(single[best].returns));
    std::printf("outputs: %s/plan.json\n", out.c_str());
    return 0;
  }

 private:
  static double mean(const std::vector<double>& v) {
    return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  }

  CLI::App* app_ = nullptr;
  std::string run_dir_;
  std::optional<std::uint64_t> pair_;
  std::string task_ = "forward";
  std::string encoding_ = "normal";
  int episodes_ = 5;
  int max_steps_ = 0;
  std::uint64_t seed_ = 0;
  std::size_t threads_ = 0;
  std::string out_;
  eval::SkillPlannerConfig planner_;
};

}  // namespace roel::cli
