#pragma once
// `roel select` — using the learned skills. Choose a skill by index (--skill), by a
// demonstration (--demo: the skill under which the skill dynamics finds the demonstrated
// transitions most likely), or by a task (--task extrinsic: the best extrinsic return on
// --encoding); then optionally fine-tune it with SAC on the extrinsic reward (--fine-tune N),
// starting from the skill's policy. Writes the chosen policy (actor weights + skill) and a
// selection.json report.
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <roel/core/progress.hpp>
#include <roel/eval/skill_choice.hpp>
#include <roel/exec/threads.hpp>
#include <roel/io/atomic_file.hpp>
#include <roel/nn/mlp_io.hpp>

#include "runs.hpp"
#include "toml_config.hpp"

namespace roel::cli {

class SelectCommand {
 public:
  void add(CLI::App& root) {
    app_ =
        root.add_subcommand("select", "choose a skill (by index, demonstration or task) and optionally fine-tune it");
    app_->footer("Exactly one of --skill, --demo, --task.");
    add_toml_config(*app_);
    app_->add_option("--run-dir", run_dir_, "a trained run (roel train / roel dads)")->required();
    app_->add_option("--pair", pair_, "ROEL: the active pair whose skills are used (default: the oldest)");
    app_->add_option("--skill", skill_, "take this skill");
    app_->add_option("--demo", demo_, "CSV of observations, one per line: take the skill that explains it best");
    app_->add_option("--task", task_, "'extrinsic': the skill with the best extrinsic return on --encoding");
    app_->add_option("--encoding", encoding_, "target terrain: normal, flat, hardcore, out_of_sample or JSON")
        ->capture_default_str();
    app_->add_option("--episodes", episodes_, "episodes per skill for returns")->capture_default_str();
    app_->add_option("--fine-tune", fine_tune_steps_, "SAC training steps on the extrinsic reward (0: none)")
        ->capture_default_str();
    app_->add_option("--seed", seed_, "seed of terrains, resets and fine-tuning")->capture_default_str();
    app_->add_option("--out", out_, "output directory (default: <run>/selected)");
    app_->add_option("--threads", threads_, "worker threads (0: all cores)")->capture_default_str();
  }
  CLI::App* app() const noexcept { return app_; }

  int run() {
    apply_toml_config(*app_);
    const int ways = (skill_ ? 1 : 0) + (demo_.empty() ? 0 : 1) + (task_.empty() ? 0 : 1);
    if (ways != 1)
      throw Error::invalid("roel select", "--skill/--demo/--task", std::to_string(ways) + " given",
                           "exactly one of them");
    if (!task_.empty() && task_ != "extrinsic") throw Error::invalid("roel select", "task", task_, "'extrinsic'");
    if (episodes_ <= 0) throw Error::invalid("roel select", "episodes", episodes_, "a positive count");
    if (fine_tune_steps_ < 0) throw Error::invalid("roel select", "fine-tune", fine_tune_steps_, "0 or more steps");
    const envs::TerrainEncoding encoding = parse_encoding(encoding_, "roel select --encoding");
    const TrainedRun run = open_run(run_dir_);
    std::uint64_t pair_used = 0;
    const WalkerAgent agent = load_agent(run, pair_, &pair_used);
    const int skills = run.dads.skills;
    exec::ThreadExecutor executor(threads_);
    nlohmann::json report{{"run_dir", run_dir_}, {"kind", run.label}, {"encoding", encoding.to_json_object()}};
    if (run.label == "ROEL") report["pair"] = pair_used;

    int chosen = 0;
    if (skill_) {
      chosen = *skill_;
      eval::one_hot_skill(chosen, skills);  // range check
      report["how"] = "index";
    } else if (!demo_.empty()) {
      const Matrix demo = eval::read_demonstration_csv(demo_, envs::BipedalWalker::observation_dim);
      const eval::SkillChoice choice = eval::skill_explaining(agent.skill_dynamics(), skills, demo);
      chosen = choice.skill;
      report["how"] = "demonstration";
      report["demonstration"] = {
          {"file", demo_}, {"steps", demo.cols() - 1}, {"log_likelihood_per_skill", choice.scores}};
      std::printf("log q(demonstration | z) per skill (%lld transitions):\n", static_cast<long long>(demo.cols() - 1));
      for (int k = 0; k < skills; ++k)
        std::printf("  skill %2d  %12.2f%s\n", k, choice.scores[k], k == chosen ? "  <- chosen" : "");
    } else {
      const eval::SkillChoice choice =
          eval::skill_with_best_return(agent.agent().sac(), skills, encoding, episodes_, seed_, executor);
      chosen = choice.skill;
      report["how"] = "task:extrinsic";
      report["mean_return_per_skill"] = choice.scores;
      std::printf("mean extrinsic return per skill on %s (%d episodes each):\n", encoding.name().c_str(), episodes_);
      for (int k = 0; k < skills; ++k)
        std::printf("  skill %2d  %9.2f%s\n", k, choice.scores[k], k == chosen ? "  <- chosen" : "");
    }
    report["skill"] = chosen;
    const std::filesystem::path out =
        out_.empty() ? std::filesystem::path(run_dir_) / "selected" : std::filesystem::path(out_);
    std::filesystem::create_directories(out);
    const double before = eval::mean_skill_return(agent.agent().sac(), chosen, skills, encoding, episodes_, seed_, 1);
    report["mean_return"] = before;
    std::printf("skill %d: mean extrinsic return %.2f on %s over %d episodes\n", chosen, before,
                encoding.name().c_str(), episodes_);
    io::TensorFile policy;
    nn::append_tensors(policy, agent.agent().sac().actor(), "actor");
    policy.metadata["format"] = "roel.skill_policy";
    policy.metadata["skill"] = std::to_string(chosen);
    policy.metadata["skills"] = std::to_string(skills);
    io::save_safetensors(out / "policy.safetensors", policy);

    if (fine_tune_steps_ > 0) {
      const rl::SacLearnerConfig config = eval::fine_tuning_config(agent.config().agent, episodes_);
      Progress progress(fine_tune_steps_);
      auto tuned =
          eval::fine_tune_skill(agent.agent().sac(), chosen, skills, config, encoding, fine_tune_steps_, episodes_,
                                seed_, [&](int step, const rl::TrainStepReport& r) {
                                  char status[96];
                                  std::snprintf(status, sizeof status, "episode return %.1f", r.mean_episode_return);
                                  progress.update(step, status);
                                });
      const double start = tuned.return_before, after = tuned.return_after;
      report["fine_tuning"] = {{"steps", fine_tune_steps_},
                               {"return_before", start},
                               {"return_after", after},
                               {"terrain", "one terrain of the encoding, seed from --seed"}};
      std::printf("fine-tuned %d SAC steps on the extrinsic reward: return %.2f -> %.2f (same terrain, %d episodes)\n",
                  fine_tune_steps_, start, after, episodes_);
      tuned.learner.sac().save(out / "fine_tuned");
    }
    io::write_file_atomically(out / "selection.json", report.dump(2) + "\n");
    std::printf("outputs: %s/selection.json, %s/policy.safetensors%s\n", out.c_str(), out.c_str(),
                fine_tune_steps_ > 0 ? (", " + (out / "fine_tuned/sac.safetensors").string()).c_str() : "");
    return 0;
  }

 private:
  CLI::App* app_ = nullptr;
  std::string run_dir_;
  std::optional<std::uint64_t> pair_;
  std::optional<int> skill_;
  std::string demo_;
  std::string task_;
  std::string encoding_ = "normal";
  int episodes_ = 10;
  int fine_tune_steps_ = 0;
  std::uint64_t seed_ = 0;
  std::string out_;
  std::size_t threads_ = 0;
};

}  // namespace roel::cli
