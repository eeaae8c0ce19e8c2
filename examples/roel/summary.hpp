#pragma once
// `roel summary --run-dir EXP` — the experiment's results in one place, from the stages' final
// outputs only (so it runs anywhere the finals are, e.g. a fresh clone with them committed):
// what the skills do per agent and terrain, ANNECS and the candidates per iteration, the tree of
// environments, the visited region, the paper's claims beside the measured numbers, and the
// compute. Writes EXP/summary/final/{summary.json, summary.md}; docs/results.md is written from them.
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <roel/core/json.hpp>
#include <roel/io/atomic_file.hpp>
#include <roel/io/run_directory.hpp>

#include "poet_history.hpp"

namespace roel::cli {

class SummaryCommand {
 public:
  void add(CLI::App& root) {
    app_ = root.add_subcommand("summary",
                               "the experiment's results (tables, claims, compute) from its stages' final outputs");
    app_->add_option("--run-dir", run_dir_, "experiment directory (roel experiment --run-dir)")->required();
    app_->add_option("--out", out_, "output directory (default: <run-dir>/summary/final)");
    app_->add_option("--cores", cores_, "cores the stages ran on, for core-hours")->capture_default_str();
  }
  CLI::App* app() const noexcept { return app_; }

  int run() const {
    const std::filesystem::path root(run_dir_);
    const std::filesystem::path out = out_.empty() ? root / "summary" / "final" : std::filesystem::path(out_);
    const nlohmann::json summary = summarize(root, cores_);
    std::filesystem::create_directories(out);
    io::write_file_atomically(out / "summary.json", summary.dump(1) + "\n");
    io::write_file_atomically(out / "summary.md", markdown(summary));
    std::printf("%s", markdown(summary).c_str());
    std::printf("outputs: %s/summary.json, %s/summary.md\n", out.c_str(), out.c_str());
    return 0;
  }

  /// Everything from the finals of the stages roel, eval and the stage.json files.
  static nlohmann::json summarize(const std::filesystem::path& root, int cores) {
    const auto final_of = [&](const char* stage) { return root / stage / "final"; };
    const auto read_json = [](const std::filesystem::path& p) {
      if (!std::filesystem::exists(p)) throw Error(p.string() + ": missing (has that stage run to its end?)");
      try {
        return parse_json(io::read_file(p), p.string());
      } catch (const nlohmann::json::exception& e) {
        throw Error(p.string() + ": not valid JSON: " + e.what());
      }
    };
    nlohmann::json s;
    // The POET run: per iteration, and the tree.
    s["poet"] = poet_history(io::RunDirectory(final_of("roel")).read_metrics());
    s["visited"] = read_json(final_of("roel") / "visited.json");
    s["visited"].erase("encodings");
    // The evaluation: per agent and terrain.
    const auto eval = read_json(final_of("eval") / "summary.json");
    nlohmann::json agents = nlohmann::json::object();
    for (const auto& label : eval.at("runs")) {
      const auto& r = eval.at(label.get<std::string>());
      nlohmann::json a;
      for (const char* enc : {"in_sample", "out_of_sample"}) {
        const auto& e = r.at(enc);
        a[enc] = {{"dispersion_of_skill_means", e.at("dispersion_of_skill_means")},
                  {"dynamics_error_x_velocity", e.at("dynamics_error_x_velocity")},
                  {"dynamics_error_y_velocity", e.at("dynamics_error_y_velocity")},
                  {"dynamics_error_angle", e.at("dynamics_error_angle")},
                  {"mean_episode_length", e.at("mean_episode_length")},
                  {"skills_travelling_over_5m", e.value("skills_travelling_over_5m", nlohmann::json())},
                  {"skills_reaching_first_obstacle", e.value("skills_reaching_first_obstacle", nlohmann::json())}};
      }
      a["mean_shift_of_skill_means"] = r.at("mean_shift_of_skill_means");
      agents[label.get<std::string>()] = a;
    }
    s["agents"] = agents;
    s["claims"] = claims(agents);
    // Compute: wall time per stage, core-hours, beside the paper's.
    nlohmann::json compute = nlohmann::json::array();
    double wall = 0.0;
    for (const char* stage : {"roel", "dads", "dads_dr", "eval", "render"}) {
      const auto p = root / stage / "final" / "stage.json";
      if (!std::filesystem::exists(p)) continue;
      const auto j = read_json(p);
      const double w = j.value("wall_seconds", 0.0);
      wall += w;
      compute.push_back({{"stage", stage},
                         {"wall_hours", w / 3600.0},
                         {"core_hours", w * cores / 3600.0},
                         {"sessions", j.value("sessions", 1)}});
    }
    s["compute"] = {{"stages", compute},
                    {"cores", cores},
                    {"wall_hours", wall / 3600.0},
                    {"core_hours", wall * cores / 3600.0},
                    {"paper_core_hours", 224 * 12}};
    return s;
  }

  /// The paper's four claims (§5.2, figures 3 and 4) beside the measured numbers. A claim about
  /// the out-of-sample terrain is untested when no skill of the agents compared gets to its
  /// first obstacle (then the terrains differ only where no agent goes).
  static nlohmann::json claims(const nlohmann::json& agents) {
    nlohmann::json out = nlohmann::json::array();
    if (!agents.contains("ROEL") || !agents.contains("DADS")) return out;
    const auto& roel = agents.at("ROEL");
    const auto& dads = agents.at("DADS");
    const auto num = [](const nlohmann::json& j, const char* k) { return j.value(k, 0.0); };
    const auto reaches = [](const nlohmann::json& a) {
      const auto v = a.at("out_of_sample").at("skills_reaching_first_obstacle");
      return v.is_number() && v.get<int>() > 0;
    };
    const bool oos_tested = reaches(roel) && reaches(dads);
    const double r_in = num(roel.at("in_sample"), "dispersion_of_skill_means");
    const double d_in = num(dads.at("in_sample"), "dispersion_of_skill_means");
    out.push_back({{"claim", "in sample, ROEL's skill returns are more dispersed than DADS' (figure 3)"},
                   {"measured", {{"ROEL", r_in}, {"DADS", d_in}}},
                   {"verdict", r_in > d_in ? "agree" : "disagree"}});
    const double r_change = std::abs(num(roel.at("out_of_sample"), "dispersion_of_skill_means") - r_in);
    const double d_change = std::abs(num(dads.at("out_of_sample"), "dispersion_of_skill_means") - d_in);
    out.push_back({{"claim", "out of sample, ROEL's skill returns barely change while DADS' dispersion changes a lot"},
                   {"measured",
                    {{"ROEL_mean_shift", roel.at("mean_shift_of_skill_means")},
                     {"DADS_mean_shift", dads.at("mean_shift_of_skill_means")},
                     {"ROEL_dispersion_change", r_change},
                     {"DADS_dispersion_change", d_change}}},
                   {"verdict", !oos_tested ? "untested" : (r_change < d_change ? "agree" : "disagree")}});
    if (agents.contains("DADS-DR")) {
      const auto& dr = agents.at("DADS-DR");
      const double r_err = num(roel.at("in_sample"), "dynamics_error_x_velocity");
      const double dr_err = num(dr.at("in_sample"), "dynamics_error_x_velocity");
      out.push_back({{"claim", "in sample, DADS-DR predicts the dynamics better than ROEL (figure 4)"},
                     {"measured", {{"ROEL_x_velocity_error", r_err}, {"DADS-DR_x_velocity_error", dr_err}}},
                     {"verdict", dr_err < r_err ? "agree" : "disagree"}});
      const double r_ratio = num(roel.at("out_of_sample"), "dynamics_error_x_velocity") / std::max(r_err, 1e-12);
      const double dr_ratio = num(dr.at("out_of_sample"), "dynamics_error_x_velocity") / std::max(dr_err, 1e-12);
      out.push_back(
          {{"claim", "out of sample, DADS-DR's dynamics error grows (up to 3x) while ROEL's stays flat"},
           {"measured", {{"ROEL_out_over_in", r_ratio}, {"DADS-DR_out_over_in", dr_ratio}}},
           {"verdict", !(reaches(roel) && reaches(dr)) ? "untested" : (dr_ratio > r_ratio ? "agree" : "disagree")}});
    }
    return out;
  }

  /// The summary's tables as Markdown (what docs/results.md is written from).
  static std::string markdown(const nlohmann::json& s) {
    std::ostringstream md;
    md.precision(4);
    md << "## What the skills do\n\n| agent | terrain | dispersion of skill means | skills > 5 m | skills reaching the first "
          "obstacle | mean episode length | dynamics error x-vel | y-vel | angle |\n|---|---|---|---|---|---|---|---|---|\n";
    for (auto it = s.at("agents").begin(); it != s.at("agents").end(); ++it)
      for (const char* enc : {"in_sample", "out_of_sample"}) {
        const auto& e = it.value().at(enc);
        md << "| " << it.key() << " | " << enc << " | " << e.at("dispersion_of_skill_means").get<double>() << " | "
           << e.at("skills_travelling_over_5m").dump() << " | " << e.at("skills_reaching_first_obstacle").dump()
           << " | " << e.at("mean_episode_length").get<double>() << " | "
           << e.at("dynamics_error_x_velocity").get<double>() << " | "
           << e.at("dynamics_error_y_velocity").get<double>() << " | " << e.at("dynamics_error_angle").get<double>()
           << " |\n";
      }
    md << "\n## The POET run per iteration\n\n| iteration | active | archived | ANNECS | candidates | admitted | refused "
          "(MC lower) | refused (MC upper) | transfers |\n|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& it : s.at("poet").at("iterations"))
      md << "| " << it.at("iteration").dump() << " | " << it.at("active").dump() << " | " << it.at("archived").dump()
         << " | " << it.at("annecs").dump() << " | " << it.value("candidates", nlohmann::json("")).dump() << " | "
         << it.value("admitted", nlohmann::json("")).dump() << " | "
         << it.value("refused_mc_lower", nlohmann::json("")).dump() << " | "
         << it.value("refused_mc_upper", nlohmann::json("")).dump() << " | "
         << it.value("transfers", nlohmann::json("")).dump() << " |\n";
    md << "\n## The tree of environments\n\n| id | environment | parent | created at iteration | archived |\n|---|---|---|---|---|\n";
    for (const auto& n : s.at("poet").at("tree"))
      md << "| " << n.at("id").dump() << " | `" << n.at("name").get<std::string>() << "` | " << n.at("parent").dump()
         << " | " << n.at("created").dump() << " | " << (n.at("archived").get<bool>() ? "yes" : "no") << " |\n";
    md << "\nVisited region: `" << s.at("visited").at("region").dump()
       << "`; the out-of-sample encoding's distance to the "
       << "nearest visited one: " << s.at("visited").at("out_of_sample_distance_to_nearest_visited").get<double>()
       << ".\n";
    md << "\n## The paper's claims beside ours\n\n| paper | measured | verdict |\n|---|---|---|\n";
    for (const auto& c : s.at("claims"))
      md << "| " << c.at("claim").get<std::string>() << " | `" << c.at("measured").dump() << "` | "
         << c.at("verdict").get<std::string>() << " |\n";
    md << "\n## Compute\n\n| stage | wall hours | core-hours | sessions |\n|---|---|---|---|\n";
    for (const auto& c : s.at("compute").at("stages"))
      md << "| " << c.at("stage").get<std::string>() << " | " << c.at("wall_hours").get<double>() << " | "
         << c.at("core_hours").get<double>() << " | " << c.at("sessions").dump() << " |\n";
    md << "| all | " << s.at("compute").at("wall_hours").get<double>() << " | "
       << s.at("compute").at("core_hours").get<double>() << " | |\n\nThe paper: 224 cores × 12 h ≈ "
       << s.at("compute").at("paper_core_hours").dump() << " core-hours.\n";
    return md.str();
  }

 private:
  CLI::App* app_ = nullptr;
  std::string run_dir_;
  std::string out_;
  int cores_ = 2;
};

}  // namespace roel::cli
