#pragma once
// `roel render` — a skill's rollout on any encoding, as a filmstrip PNG and/or an animated
// GIF (the paper's figures 1 and 2): one row per (run, skill), the same terrain for all, so
// ROEL's and DADS' behaviour on one out-of-sample terrain can be set side by side.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include <roel/eval/skill_rollouts.hpp>
#include <roel/eval/skill_selection.hpp>
#include <roel/io/atomic_file.hpp>
#include <roel/render/svg.hpp>
#include <roel/render/walker.hpp>
#include <roel/rl/episodes.hpp>
#ifdef ROEL_HAVE_CAIRO
#include <roel/render/png.hpp>
#endif

#include "runs.hpp"
#include "toml_config.hpp"

namespace roel::cli {

/// How a skill's rollout is drawn: at most `steps` steps, `frames` filmstrip panels of
/// `width_px × height_px`, and every second step's frame too when `animate` (for a GIF).
struct RolloutDrawing {
  int steps = 400;
  int frames = 8;
  int width_px = 300;
  int height_px = 200;
  bool animate = false;
};

/// A skill's rollout as pictures: the filmstrip panels (the first labelled), the animation
/// frames, and the observations (what `roel select --demo` reads back).
struct SkillRollout {
  std::vector<render::Frame> panels;
  std::vector<render::Frame> animation;
  std::vector<float> observations;  ///< observation_dim per step, the reset observation first
  int steps = 0;
  double episode_return = 0.0;
  bool ended = false;  ///< the episode terminated or was truncated before `steps`
};

/// Skill `k`'s deterministic policy on (encoding, terrain_seed), drawn. The reset stream is
/// (terrain_seed, k): every run's skill k meets the same start on the same terrain, so rows of
/// different runs compare.
inline SkillRollout roll_out_skill(const WalkerAgent& agent, int k, int skills, const envs::TerrainEncoding& encoding,
                                   std::uint64_t terrain_seed, const RolloutDrawing& drawing,
                                   const std::string& label) {
  if (drawing.steps <= 0) throw Error::invalid("roll_out_skill", "steps", drawing.steps, "a positive number of steps");
  envs::BipedalWalker walker(encoding, terrain_seed);
  const render::Color color = render::skill_color(k);
  // The drawing's part of the episode: the reset, then after every step its observation, every
  // second step's frame for the animation and every stride-th a filmstrip panel.
  struct Drawing {
    const WalkerAgent& agent;
    const RolloutDrawing& drawing;
    const envs::BipedalWalker& walker;
    const Vector z;
    const std::string& label;
    render::Color color;
    Rng rng;
    SkillRollout out{};
    int drawn = 0;
    nn::Mlp<float>::Workspace ws{};
    Matrix input{};

    void record() {
      out.observations.insert(out.observations.end(), walker.observation().data(),
                              walker.observation().data() + envs::BipedalWalker::observation_dim);
    }
    render::Frame snapshot() {
      render::Frame f = render::walker_frame(walker, color, drawing.width_px, drawing.height_px);
      if (drawn == 0) {
        const auto& v = f.viewport.world;
        f.shapes.push_back(render::Text{{v.x_min + 0.3, v.y_max - 0.8}, label, render::black, 14.0f});
      }
      ++drawn;
      return f;
    }
    void begin(int, envs::BipedalWalker& w, Eigen::Ref<Vector> skill) {
      w.reset(rng);
      skill = z;
      record();
      out.panels.push_back(snapshot());
      if (drawing.animate) out.animation.push_back(out.panels.back());
    }
    void act(ConstMatrixRef observations, ConstMatrixRef skills, Matrix& actions, std::span<const int>) {
      agent.agent().sac().act_deterministic(observations, skills, ws, input, actions);
    }
    void transition(const rl::CopyStep& step) {
      const int t = ++out.steps;
      out.episode_return += step.result.reward;
      record();
      if (drawing.animate && t % 2 == 0)
        out.animation.push_back(render::walker_frame(walker, color, drawing.width_px, drawing.height_px));
      if (t % std::max(1, drawing.steps / drawing.frames) == 0 && drawn < drawing.frames)
        out.panels.push_back(snapshot());
    }
    void ended(int, const rl::EpisodeState&, rl::EpisodeEnd why) { out.ended = why != rl::EpisodeEnd::step_limit; }
  } d{agent,
      drawing,
      walker,
      eval::one_hot_skill(k, skills),
      label,
      color,
      Rng::stream(terrain_seed, {static_cast<std::uint64_t>(k)}, Purpose::evaluation)};
  rl::EpisodeBatch<envs::BipedalWalker> batch({&walker}, skills);
  rl::play_to_end(batch, d, drawing.steps);
  while (d.drawn < drawing.frames) d.out.panels.push_back(d.snapshot());  // ended early: hold the last pose
  return std::move(d.out);
}

class RenderCommand {
 public:
  void add(CLI::App& root) {
    app_ = root.add_subcommand("render", "draw skills' rollouts as a filmstrip PNG (and GIF): paper figures 1 and 2");
    add_toml_config(*app_);
    app_->add_option("--run-dir", run_dirs_, "trained runs (one row per run and skill)")->required();
    app_->add_option("--pair", pair_, "ROEL: the active pair whose agent acts (default: the oldest)");
    app_->add_option("--skill", skills_, "skills to draw (default: 0)");
    app_->add_option("--encoding", encoding_, "terrain: normal, flat, hardcore, out_of_sample or JSON")
        ->capture_default_str();
    app_->add_option("--terrain-seed", terrain_seed_, "terrain seed (the same terrain for every row)")
        ->capture_default_str();
    app_->add_option("--steps", steps_, "steps to roll out at most")->capture_default_str();
    app_->add_option("--frames", frames_, "filmstrip panels per row")->capture_default_str();
    app_->add_option("--out", out_, "filmstrip image (.png with Cairo, else .svg)")->capture_default_str();
    app_->add_option("--gif", gif_, "also an animated GIF of the rollouts (needs ffmpeg)");
    app_->add_option("--save-observations", observations_,
                     "write the first row's observations as CSV (a demonstration for `roel select --demo`)");
    app_->add_option("--width", width_px_, "panel width in pixels")->capture_default_str();
    app_->add_option("--height", height_px_, "panel height in pixels")->capture_default_str();
  }
  CLI::App* app() const noexcept { return app_; }

  int run() {
    apply_toml_config(*app_);
    if (skills_.empty()) skills_ = {0};
    if (steps_ <= 0) throw Error::invalid("roel render", "steps", steps_, "a positive number of steps");
    if (frames_ <= 0) throw Error::invalid("roel render", "frames", frames_, "a positive number of panels");
    const envs::TerrainEncoding encoding = parse_encoding(encoding_, "roel render --encoding");
    std::vector<render::Frame> panels, animation;
    int row = 0;
    for (const auto& d : run_dirs_) {
      const TrainedRun run = open_run(d);
      std::uint64_t pair_used = 0;
      const WalkerAgent agent = load_agent(run, pair_, &pair_used);
      for (int k : skills_) {
        const std::string label = run.label + (run.label == "ROEL" ? " pair " + std::to_string(pair_used) : "") +
                                  ", skill " + std::to_string(k);
        SkillRollout r = roll_out_skill(agent, k, run.dads.skills, encoding, terrain_seed_,
                                        {steps_, frames_, width_px_, height_px_, !gif_.empty()}, label);
        panels.insert(panels.end(), r.panels.begin(), r.panels.end());
        animation.insert(animation.end(), r.animation.begin(), r.animation.end());
        std::printf("  %-28s %4d steps, return %8.2f%s\n", label.c_str(), r.steps, r.episode_return,
                    r.ended ? " (episode ended)" : "");
        if (row == 0 && !observations_.empty()) {
          const Eigen::Map<const Matrix> o(
              r.observations.data(), envs::BipedalWalker::observation_dim,
              static_cast<Eigen::Index>(r.observations.size() / envs::BipedalWalker::observation_dim));
          io::write_file_atomically(observations_, eval::demonstration_csv(o));
        }
        ++row;
      }
    }
    const render::Frame strip = render::tile(panels, frames_);
    std::filesystem::path out = out_;
#ifdef ROEL_HAVE_CAIRO
    if (out.extension() == ".svg")
      render::write_svg(strip, out);
    else
      render::write_png(strip, out);
    if (!gif_.empty()) render::write_gif(animation, gif_, 25.0);
#else
    if (out.extension() != ".svg") out.replace_extension(".svg");
    render::write_svg(strip, out);
    if (!gif_.empty()) throw Error("roel render --gif: this roel was built without Cairo (libcairo2-dev)");
#endif
    std::printf("outputs: %s%s%s%s%s\n", out.c_str(), gif_.empty() ? "" : ", ", gif_.c_str(),
                observations_.empty() ? "" : ", ", observations_.c_str());
    return 0;
  }

 private:
  CLI::App* app_ = nullptr;
  std::vector<std::string> run_dirs_;
  std::optional<std::uint64_t> pair_;
  std::vector<int> skills_;
  std::string encoding_ = "normal";
  std::uint64_t terrain_seed_ = 1;
  int steps_ = 400;
  int frames_ = 8;
  std::string out_ = "skills.png";
  std::string gif_;
  std::string observations_;
  int width_px_ = 300;
  int height_px_ = 200;
};

}  // namespace roel::cli
