#pragma once
// `roel eval` — paper §5.2 on trained runs: figure 3 (the extrinsic return of every skill over
// many episodes, fitted by a normal, in and out of sample) and figure 4 (the skill dynamics'
// per-step prediction error on hull x-velocity, y-velocity and angle, mean ± 1 SD over 5
// skills). Several runs (ROEL, DADS, DADS-DR) are evaluated on the same terrains and drawn
// side by side.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <roel/core/json.hpp>
#include <roel/core/progress.hpp>
#include <roel/eval/paper_evaluation.hpp>
#include <roel/exec/threads.hpp>
#include <roel/io/atomic_file.hpp>

#include "plots.hpp"
#include "runs.hpp"
#include "toml_config.hpp"

namespace roel::cli {

class EvalCommand {
 public:
  void add(CLI::App& root) {
    app_ = root.add_subcommand("eval",
                               "paper §5.2 on trained runs: skill-return dispersion (fig. 3), dynamics error (fig. 4)");
    app_->footer(
        "Writes summary.json, per-run CSV files and PNG figures (gnuplot) into --out. With --add, runs\n"
        "join an earlier evaluation in --out made with the same settings (same terrains and episodes).");
    add_toml_config(*app_);
    app_->add_option("--run-dir", run_dirs_, "trained runs (roel train / roel dads); several are compared")->required();
    app_->add_option("--out", out_, "output directory (default: <first run>/eval)");
    app_->add_option("--pair", pair_, "ROEL: the active pair whose agent is evaluated (default: the oldest)");
    app_->add_option("--episodes", options_.episodes, "episodes per skill (paper: 100)")->capture_default_str();
    app_->add_option("--dynamics-skills", options_.dynamics_skills, "skills of figure 4 (paper: 5)")
        ->capture_default_str();
    app_->add_option("--max-steps", options_.max_steps, "cut episodes at this many steps (0: the walker's 2000)")
        ->capture_default_str();
    app_->add_option("--in-sample", in_sample_, "in-sample encoding: normal (gym's walker), flat, ... or JSON")
        ->capture_default_str();
    app_->add_option("--out-of-sample", out_of_sample_,
                     "out-of-sample encoding (paper: roughness 5, pits [0.5, 0.5], no stumps)")
        ->capture_default_str();
    app_->add_option("--seed", options_.seed, "seed of the evaluation terrains and resets")->capture_default_str();
    app_->add_option("--threads", threads_, "worker threads (0: all cores)")->capture_default_str();
    app_->add_flag("--add", add_, "add these runs to the evaluation already in --out (figures show all)");
  }
  CLI::App* app() const noexcept { return app_; }

  int run() {
    apply_toml_config(*app_);
    options_.validate();
    const std::vector<std::pair<std::string, envs::TerrainEncoding>> encodings{
        {"in_sample", parse_encoding(in_sample_, "roel eval --in-sample")},
        {"out_of_sample", parse_encoding(out_of_sample_, "roel eval --out-of-sample")}};
    std::vector<TrainedRun> runs;
    std::vector<std::string> labels;
    for (const auto& d : run_dirs_) {
      runs.push_back(open_run(d));
      std::string label = runs.back().label;
      int same = 0;
      for (const auto& l : labels) same += l.rfind(label, 0) == 0;
      labels.push_back(same ? label + "-" + std::to_string(same + 1) : label);
    }
    const std::filesystem::path out =
        out_.empty() ? std::filesystem::path(run_dirs_.front()) / "eval" : std::filesystem::path(out_);
    std::filesystem::create_directories(out);
    exec::ThreadExecutor executor(threads_);
    const nlohmann::json settings{{"episodes", options_.episodes},
                                  {"dynamics_skills", options_.dynamics_skills},
                                  {"max_steps", options_.max_steps},
                                  {"seed", options_.seed},
                                  {"in_sample", encodings[0].second.to_json_object()},
                                  {"out_of_sample", encodings[1].second.to_json_object()}};
    nlohmann::json summary{{"settings", settings}, {"runs", nlohmann::json::array()}};
    std::vector<std::string> shown;  // every run of the figures: earlier ones (--add), then these
    if (add_ && std::filesystem::exists(out / "summary.json")) {
      const std::string where = (out / "summary.json").string();
      try {
        nlohmann::json earlier = parse_json(io::read_file(out / "summary.json"), where);
        if (earlier.at("settings") != settings)
          throw Error::invalid(
              where, "settings", earlier.at("settings").dump(),
              "the settings of this evaluation (episodes, skills, steps, seed, encodings) to --add to it");
        for (const auto& label : earlier.at("runs"))
          if (std::find(labels.begin(), labels.end(), label.get<std::string>()) == labels.end()) {
            shown.push_back(label.get<std::string>());
            summary[shown.back()] = earlier.at(shown.back());
          }
      } catch (const nlohmann::json::exception& e) {
        throw Error(where + ": not an evaluation summary: " + e.what());
      }
    }
    for (const auto& l : labels) shown.push_back(l);
    Progress progress(static_cast<int>(runs.size() * encodings.size()));
    int done = 0;
    std::map<std::string, std::vector<eval::PaperEvaluation>> results;
    for (std::size_t r = 0; r < runs.size(); ++r) {
      std::uint64_t pair_used = 0;
      const WalkerAgent agent = load_agent(runs[r], pair_, &pair_used);
      std::ostringstream returns_csv, fits_csv, error_csv;
      returns_csv << "run,encoding,skill,episode,return\n";
      fits_csv << "run,encoding,skill,mean,sd,episodes,mean_length,mean_displacement,reached_first_obstacle\n";
      error_csv << "run,encoding,step,entry,mean,sd,skills\n";
      nlohmann::json run_summary{{"run_dir", runs[r].dir.string()}, {"kind", runs[r].label}};
      if (runs[r].label == "ROEL") run_summary["pair"] = pair_used;
      for (std::size_t e = 0; e < encodings.size(); ++e) {
        eval::PaperEvaluationOptions o = options_;
        o.encoding_index = e;
        auto result = eval::evaluate_like_the_paper(agent, runs[r].dads.skills, encodings[e].second, o, executor);
        const std::string& enc = encodings[e].first;
        for (std::size_t k = 0; k < result.returns.size(); ++k) {
          for (std::size_t i = 0; i < result.returns[k].size(); ++i)
            returns_csv << labels[r] << ',' << enc << ',' << k << ',' << i << ',' << result.returns[k][i] << '\n';
          const auto& f = result.skill_returns[k];
          fits_csv << labels[r] << ',' << enc << ',' << k << ',' << f.mean << ',' << f.sd << ',' << f.samples << ','
                   << result.mean_episode_length[k] << ',' << result.mean_displacement[k] << ','
                   << result.reached_first_obstacle[k] << '\n';
        }
        const auto& curve = result.dynamics_error;
        for (std::size_t t = 0; t < curve.skills_at_step.size(); ++t)
          for (std::size_t d = 0; d < curve.dimensions.size(); ++d)
            error_csv << labels[r] << ',' << enc << ',' << t << ','
                      << eval::PaperEvaluation::entry_name(curve.dimensions[d]) << ',' << curve.mean[d][t] << ','
                      << curve.sd[d][t] << ',' << curve.skills_at_step[t] << '\n';
        run_summary[enc] = result.summary();
        write_figure3_data(out, labels[r], enc, result);
        write_figure4_data(out, labels[r], enc, result);
        results[labels[r]].push_back(std::move(result));
        progress.update(++done, labels[r] + " " + enc);
      }
      const auto& v = results[labels[r]];
      run_summary["mean_shift_of_skill_means"] = eval::mean_shift(v[0].skill_returns, v[1].skill_returns);
      summary[labels[r]] = run_summary;
      io::write_file_atomically(out / (labels[r] + "_returns.csv"), returns_csv.str());
      io::write_file_atomically(out / (labels[r] + "_skill_returns.csv"), fits_csv.str());
      io::write_file_atomically(out / (labels[r] + "_dynamics_error.csv"), error_csv.str());
    }
    summary["runs"] = shown;
    io::write_file_atomically(out / "summary.json", summary.dump(2) + "\n");
    const bool f3 = draw_with_gnuplot(out / "figure3.gp", figure3_script(shown, encodings));
    const bool f4 = draw_with_gnuplot(out / "figure4.gp", figure4_script(shown, encodings));
    print_summary(summary, shown);
    std::printf(
        "outputs: %s/{summary.json, <run>_returns.csv, <run>_skill_returns.csv, <run>_dynamics_error.csv%s%s}\n",
        out.c_str(), f3 ? ", figure3.png" : "", f4 ? ", figure4.png" : "");
    return 0;
  }

 private:
  static std::string data_name(const std::string& figure, const std::string& label, const std::string& enc) {
    return figure + "_" + label + "_" + enc + ".dat";
  }

  // Figure 3 data: the fitted normal density of every skill on a common grid of returns.
  static void write_figure3_data(const std::filesystem::path& out, const std::string& label, const std::string& enc,
                                 const eval::PaperEvaluation& r) {
    double lo = 1e300, hi = -1e300;
    for (const auto& f : r.skill_returns) {
      lo = std::min(lo, f.mean - 3.5 * std::max(f.sd, 1.0));
      hi = std::max(hi, f.mean + 3.5 * std::max(f.sd, 1.0));
    }
    std::ostringstream data;
    data << "# return";
    for (std::size_t k = 0; k < r.skill_returns.size(); ++k) data << " skill" << k;
    data << '\n';
    const int points = 400;
    for (int i = 0; i <= points; ++i) {
      const double x = lo + (hi - lo) * i / points;
      data << x;
      for (const auto& f : r.skill_returns) data << ' ' << f.density(x);
      data << '\n';
    }
    io::write_file_atomically(out / data_name("fig3", label, enc), data.str());
  }

  // Figure 4 data: step, then mean and SD of each entry's error.
  static void write_figure4_data(const std::filesystem::path& out, const std::string& label, const std::string& enc,
                                 const eval::PaperEvaluation& r) {
    std::ostringstream data;
    data << "# step mean_x sd_x mean_y sd_y mean_angle sd_angle skills\n";
    const auto& c = r.dynamics_error;
    for (std::size_t t = 0; t < c.skills_at_step.size(); ++t) {
      if (c.skills_at_step[t] == 0) continue;
      data << t;
      for (std::size_t d = 0; d < c.dimensions.size(); ++d) data << ' ' << c.mean[d][t] << ' ' << c.sd[d][t];
      data << ' ' << c.skills_at_step[t] << '\n';
    }
    io::write_file_atomically(out / data_name("fig4", label, enc), data.str());
  }

  static std::string figure3_script(const std::vector<std::string>& labels,
                                    const std::vector<std::pair<std::string, envs::TerrainEncoding>>& encodings) {
    std::ostringstream gp;
    const int rows = static_cast<int>(labels.size());
    gp << "# Figure 3 of the paper: fitted normal of each skill's extrinsic return.\n"
       << "set terminal pngcairo size 1200," << 330 * rows << " font 'Sans,10'\n"
       << "set output 'figure3.png'\n"
       << "set multiplot layout " << rows << ",2 title 'Dispersion of skill returns (one normal per skill)'\n"
       << "unset key\nunset colorbox\nset xlabel 'extrinsic return'\nset ylabel 'density'\nset grid\n"
       << "set palette model HSV defined (0 0 0.85 0.85, 1 0.9 0.85 0.85)\n";
    for (const auto& label : labels)
      for (const auto& [enc, e] : encodings) {
        gp << "set title "
           << gp_quoted(label + ", " + (enc == "in_sample" ? "in-sample: " : "out-of-sample: ") + e.name())
           << " noenhanced\nplot for [k=2:*] " << gp_quoted(data_name("fig3", label, enc))
           << " using 1:k with lines lw 1.5 lc palette frac (k-2)/20.0\n";
      }
    gp << "unset multiplot\n";
    return gp.str();
  }

  static std::string figure4_script(const std::vector<std::string>& labels,
                                    const std::vector<std::pair<std::string, envs::TerrainEncoding>>& encodings) {
    std::ostringstream gp;
    gp << "# Figure 4 of the paper: skill-dynamics prediction error per step, mean ± 1 SD over skills.\n"
       << "set terminal pngcairo size 1200,900 font 'Sans,10'\n"
       << "set output 'figure4.png'\n"
       << "set multiplot layout 3,2 title 'Skill-dynamics prediction error |ŝ(t+1) − s(t+1)|'\n"
       << "set key top left\nset xlabel 'step'\nset grid\nset style fill transparent solid 0.2 noborder\n";
    const char* names[] = {"hull x-velocity", "hull y-velocity", "hull angle"};
    const char* colors[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd"};
    for (int d = 0; d < 3; ++d)
      for (const auto& [enc, e] : encodings) {
        gp << "set title "
           << gp_quoted(std::string(names[d]) + ", " + (enc == "in_sample" ? "in-sample" : "out-of-sample"))
           << " noenhanced\nset ylabel 'error'\nplot ";
        for (std::size_t r = 0; r < labels.size(); ++r) {
          const std::string file = gp_quoted(data_name("fig4", labels[r], enc));
          const int m = 2 + 2 * d, s = 3 + 2 * d;
          gp << (r ? ", " : "") << file << " using 1:(column(" << m << ")-column(" << s << ")):(column(" << m
             << ")+column(" << s << ")) with filledcurves lc rgb '" << colors[r % 4] << "' notitle, " << file
             << " using 1:" << m << " with lines lw 1.5 lc rgb '" << colors[r % 4] << "' title "
             << gp_quoted(labels[r]);
        }
        gp << '\n';
      }
    gp << "unset multiplot\n";
    return gp.str();
  }

  static void print_summary(const nlohmann::json& summary, const std::vector<std::string>& labels) {
    std::printf("\n%-9s %-14s %12s %12s %10s %10s %10s %9s %6s %9s\n", "run", "terrain", "dispersion", "mean shift",
                "err x-vel", "err y-vel", "err angle", "length", ">5 m", "obstacle");
    for (const auto& label : labels) {
      const auto& s = summary.at(label);
      for (const char* enc : {"in_sample", "out_of_sample"}) {
        const auto& e = s.at(enc);
        std::printf("%-9s %-14s %12.3f %12s %10.4f %10.4f %10.4f %9.1f %6d %9d\n", label.c_str(), enc,
                    e.at("dispersion_of_skill_means").get<double>(),
                    std::string(enc) == "in_sample"
                        ? ""
                        : std::to_string(s.at("mean_shift_of_skill_means").get<double>()).c_str(),
                    e.at("dynamics_error_x_velocity").get<double>(), e.at("dynamics_error_y_velocity").get<double>(),
                    e.at("dynamics_error_angle").get<double>(), e.at("mean_episode_length").get<double>(),
                    e.value("skills_travelling_over_5m", 0), e.value("skills_reaching_first_obstacle", 0));
      }
    }
  }

  CLI::App* app_ = nullptr;
  std::vector<std::string> run_dirs_;
  std::string out_;
  std::optional<std::uint64_t> pair_;
  eval::PaperEvaluationOptions options_;
  std::string in_sample_ = "normal";
  std::string out_of_sample_ = "out_of_sample";
  std::size_t threads_ = 0;
  bool add_ = false;
};

}  // namespace roel::cli
