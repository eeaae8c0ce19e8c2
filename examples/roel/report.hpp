#pragma once
// `roel report --run-dir DIR [--out DIR]` — a static HTML page of a run that opens from disk
// (no server, no script): for a POET run (ROEL, or original POET with ES) the tree of
// environments (parent → child, active or archived, each with a terrain thumbnail and its
// encoding), ANNECS and the pairs' scores per iteration, and each active pair's skills as
// filmstrips (and GIFs when ffmpeg is on PATH); for a DADS or DADS-DR run its training curves
// and skills; and the evaluation figures (`roel eval`) when the run has them.
//
// It reads the run as it is on disk, so it works on a run still going: metrics.jsonl up to its
// last complete line, the latest complete checkpoint for the agents. Run it again to refresh.
// The page and its pictures are written into --out (default DIR/report): index.html, img/.
#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <roel/envs/terrain_generation.hpp>
#include <roel/io/atomic_file.hpp>
#include <roel/io/run_directory.hpp>
#include <roel/render/svg.hpp>
#include <roel/render/walker.hpp>
#ifdef ROEL_HAVE_CAIRO
#include <roel/render/png.hpp>
#endif

#include "poet_history.hpp"
#include "render.hpp"
#include "runs.hpp"

namespace roel::cli {

class ReportCommand {
 public:
  void add(CLI::App& root) {
    app_ = root.add_subcommand("report", "a static HTML page of a run (tree of environments, ANNECS, skills, figures)");
    app_->footer(
        "The page opens from disk (no server). On a run still going it shows what is on disk so far;\n"
        "run it again to refresh. An experiment directory (roel experiment) reports its ROEL stage.");
    app_->add_option("--run-dir", run_dir_, "a run (roel train / roel dads) or an experiment directory")->required();
    app_->add_option("--out", out_, "output directory (default: <run-dir>/report)");
    app_->add_option("--steps", drawing_.steps, "steps of each skill's rollout")->capture_default_str();
    app_->add_option("--frames", drawing_.frames, "filmstrip panels per skill")->capture_default_str();
    app_->add_option("--skills", max_skills_, "skills drawn per agent (0: all)")->capture_default_str();
    app_->add_flag("--no-gif", no_gif_, "filmstrips only, even where ffmpeg is on PATH");
  }
  CLI::App* app() const noexcept { return app_; }

  int run() {
    if (drawing_.steps <= 0) throw Error::invalid("roel report", "steps", drawing_.steps, "a positive number of steps");
    if (drawing_.frames <= 0)
      throw Error::invalid("roel report", "frames", drawing_.frames, "a positive number of panels");
    if (max_skills_ < 0) throw Error::invalid("roel report", "skills", max_skills_, "0 (all) or a positive count");
    std::filesystem::path dir(run_dir_);
    const std::filesystem::path out = out_.empty() ? dir / "report" : std::filesystem::path(out_);
    std::vector<std::filesystem::path> figure_dirs{dir / "eval"};
    // An experiment directory: its ROEL stage's run (or its final copy) and the eval stage's figures.
    if (std::filesystem::exists(dir / "pipeline.json") && !std::filesystem::exists(dir / "config.json")) {
      figure_dirs = {dir / "eval" / "final"};
      dir =
          std::filesystem::exists(dir / "roel" / "run" / "config.json") ? dir / "roel" / "run" : dir / "roel" / "final";
    }
    if (!std::filesystem::exists(io::RunDirectory(dir).config_path()))
      throw Error(dir.string() + ": not a run directory (no config.json); train one with `roel train` or `roel dads`");
    std::filesystem::create_directories(out / "img");
    const std::string page = write_report(dir, out, figure_dirs);
    io::write_file_atomically(out / "index.html", page);
    std::printf("outputs: %s/index.html (open it in a browser), %s/img/\n", out.c_str(), out.c_str());
    return 0;
  }

 private:
  /// The page of the run in `dir`, its pictures written into `out`/img.
  std::string write_report(const std::filesystem::path& dir, const std::filesystem::path& out,
                           const std::vector<std::filesystem::path>& figure_dirs) const {
    io::RunDirectory run(dir);
    const nlohmann::json config = run.read_config();
    const std::string command = config.value("command", std::string());
    const bool poet = config.contains("poet") && command != "dads";
    // A line of another shape than its run's is damage, skipped as read_metrics skips one that
    // does not parse (poet_history.hpp).
    const std::vector<nlohmann::json> lines = poet ? poet_lines(run.read_metrics()) : learner_lines(run.read_metrics());
    std::string label = poet ? (config.value("learner", std::string("dads")) == "es" ? "original POET (ES)" : "ROEL")
                             : (config.value("domain_randomization", nlohmann::json()).is_null() ? "DADS" : "DADS-DR");
    if (!poet && command != "dads") label = "run";

    std::ostringstream body;
    body << "<h1>" << escaped(label) << " run <code>" << escaped(dir.string()) << "</code></h1>\n";
    body << "<p class=\"status\">" << escaped(progress_text(config, lines, poet)) << "</p>\n";

    // The latest checkpoint: pairs' encodings and terrain seeds, and the agents. A run still
    // going may replace it while it is read; the page then says so and shows the rest.
    std::optional<io::RunDirectory::Checkpoint> checkpoint;
    std::string checkpoint_note;
    try {
      if (!std::filesystem::exists(dir / evaluation_weights_file)) checkpoint = run.read_latest_checkpoint();
    } catch (const Error& e) {
      checkpoint_note =
          std::string("the latest checkpoint could not be read (") + e.what() + "); run roel report again";
    }

    if (poet) body << tree_section(out, lines, checkpoint);
    body << curves_section(lines, poet);
    body << skills_section(dir, out, config, checkpoint, checkpoint_note, poet && label != "ROEL");
    body << figures_section(out, figure_dirs);

    std::ostringstream html;
    html << "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>roel report: "
         << escaped(label) << " " << escaped(dir.filename().string()) << "</title>\n<style>\n"
         << style() << "</style>\n</head>\n<body>\n"
         << body.str() << "<footer>Written by <code>roel report --run-dir " << escaped(dir.string())
         << "</code> from the files on disk; run it again to refresh.</footer>\n</body>\n</html>\n";
    return html.str();
  }

  /// A single learner's metrics lines: objects whose "steps_done" (a count) and "iteration" (a
  /// number), where present, are what progress_text and the curves read.
  static std::vector<nlohmann::json> learner_lines(const std::vector<nlohmann::json>& lines) {
    std::vector<nlohmann::json> kept;
    for (const auto& line : lines) {
      if (!line.is_object()) continue;
      const auto steps = line.find("steps_done"), iteration = line.find("iteration");
      if (steps != line.end() && !(steps->is_number_unsigned() &&
                                   steps->get<std::uint64_t>() <= std::uint64_t(std::numeric_limits<int>::max())))
        continue;
      if (iteration != line.end() && !iteration->is_number()) continue;
      kept.push_back(line);
    }
    return kept;
  }

  static std::string progress_text(const nlohmann::json& config, const std::vector<nlohmann::json>& lines, bool poet) {
    // A POET line's iteration counts from 0; a single-learner line's is its steps done.
    const int done = lines.empty() ? 0
                     : poet        ? lines.back().value("iteration", 0) + 1
                                   : lines.back().value("steps_done", 0);
    const int total = poet ? config.at("poet").value("iterations", 0)
                           : config.value("run", nlohmann::json::object()).value("steps", 0);
    const char* unit = poet ? "iteration" : "DADS step";
    std::string text = std::string(unit) + " " + std::to_string(done) + " of " + std::to_string(total);
    text += done >= total && total > 0 ? " (finished)" : " (not finished: still going or stopped)";
    return text + "; " + std::to_string(lines.size()) + " metrics lines read";
  }

  // ---- The tree of environments --------------------------------------------------------

  std::string tree_section(const std::filesystem::path& out, const std::vector<nlohmann::json>& lines,
                           const std::optional<io::RunDirectory::Checkpoint>& checkpoint) const {
    const nlohmann::json history = poet_history(lines);
    // Encodings and terrain seeds: every pair logged in metrics.jsonl, then the checkpoint's
    // active and archived pairs (which also hold the terrain seeds).
    std::map<std::uint64_t, nlohmann::json> encoding, score;
    std::map<std::uint64_t, std::uint64_t> seed;
    for (const auto& line : lines)
      for (const auto& p : line.value("pairs", nlohmann::json::array())) {
        encoding[p.at("id").get<std::uint64_t>()] = p.at("encoding");
        score[p.at("id").get<std::uint64_t>()] = p.value("score", nlohmann::json());
      }
    if (checkpoint)
      for (const char* list : {"active", "archive"})
        for (const auto& p : checkpoint->state.value(list, nlohmann::json::array())) {
          encoding[p.at("id").get<std::uint64_t>()] = p.at("encoding");
          seed[p.at("id").get<std::uint64_t>()] = p.value("terrain_seed", std::uint64_t{0});
        }
    std::map<std::uint64_t, std::vector<const nlohmann::json*>> children;
    std::vector<const nlohmann::json*> roots;
    std::map<std::uint64_t, bool> known;
    for (const auto& n : history.at("tree")) known[n.at("id").get<std::uint64_t>()] = true;
    for (const auto& n : history.at("tree")) {
      const auto& parent = n.at("parent");
      if (parent.is_number_unsigned() && known.count(parent.get<std::uint64_t>()))
        children[parent.get<std::uint64_t>()].push_back(&n);
      else
        roots.push_back(&n);
    }
    int archived = 0;
    for (const auto& n : history.at("tree")) archived += n.at("archived").get<bool>();
    std::ostringstream s;
    const std::size_t admitted = history.at("tree").size();
    s << "<section id=\"tree\">\n<h2>The tree of environments</h2>\n<p>" << admitted
      << (admitted == 1 ? " environment" : " environments") << " admitted (the start included), " << archived
      << " archived. Each child was mutated from its parent and passed the minimal criterion.</p>\n<ul class=\"tree\">\n";
    std::function<void(const nlohmann::json&)> node = [&](const nlohmann::json& n) {
      const auto id = n.at("id").get<std::uint64_t>();
      const bool is_archived = n.at("archived").get<bool>();
      s << "<li><div class=\"env-node " << (is_archived ? "archived" : "active") << "\" id=\"env-" << id
        << "\" data-id=\"" << id << "\">\n<div class=\"node-head\"><b>pair " << id << "</b> <span class=\"badge\">"
        << (is_archived ? "archived" : "active") << "</span> admitted at iteration " << n.at("created").dump();
      if (score.count(id) && score[id].is_number()) s << ", latest score " << number(score[id].get<double>());
      s << "</div>\n<div class=\"env-name\"><code>" << escaped(n.at("name").get<std::string>()) << "</code></div>\n";
      if (encoding.count(id)) {
        const std::string picture = "img/env_" + std::to_string(id) + ".svg";
        write_terrain_thumbnail(envs::TerrainEncoding::from_json_object(encoding[id]), seed.count(id) ? seed[id] : 0,
                                out / picture);
        s << "<img class=\"terrain\" src=\"" << picture << "\" alt=\"terrain of pair " << id << "\">\n"
          << "<details><summary>encoding</summary><pre>" << escaped(encoding[id].dump(1)) << "</pre></details>\n";
      }
      s << "</div>\n";
      if (children.count(id)) {
        s << "<ul>\n";
        for (const auto* c : children[id]) node(*c);
        s << "</ul>\n";
      }
      s << "</li>\n";
    };
    for (const auto* r : roots) node(*r);
    s << "</ul>\n</section>\n";
    return s.str();
  }

  /// The whole course of (encoding, seed), start to finish, as a small SVG.
  static void write_terrain_thumbnail(const envs::TerrainEncoding& encoding, std::uint64_t seed,
                                      const std::filesystem::path& path) {
    const envs::Terrain terrain = envs::generate_terrain(encoding, seed);
    render::Frame frame;
    frame.viewport = render::walker_course_viewport(terrain, 480, 60);
    frame.background = render::WalkerPalette{}.sky;
    render::append_walker_terrain(frame, terrain);
    render::write_svg(frame, path);
  }

  // ---- Curves per iteration -------------------------------------------------------------

  std::string curves_section(const std::vector<nlohmann::json>& lines, bool poet) const {
    std::ostringstream s;
    s << "<section id=\"curves\">\n<h2>" << (poet ? "ANNECS and scores per iteration" : "Training per chunk")
      << "</h2>\n";
    if (lines.empty()) return s.str() + "<p>No metrics line yet.</p>\n</section>\n";
    if (poet) {
      Series annecs{"ANNECS", {}};
      std::map<std::uint64_t, Series> scores;
      for (const auto& line : lines) {
        const double x = line.value("iteration", 0);
        annecs.points.push_back({x, line.value("annecs", 0.0)});
        for (const auto& p : line.value("pairs", nlohmann::json::array()))
          if (p.value("score", nlohmann::json()).is_number()) {
            auto& series = scores[p.at("id").get<std::uint64_t>()];
            series.label = "pair " + p.at("id").dump();
            series.points.push_back({x, p.at("score").get<double>()});
          }
      }
      std::vector<Series> score_series;
      for (auto& [id, series] : scores) score_series.push_back(series);
      s << "<div class=\"charts\">\n"
        << line_chart("ANNECS", "iteration", {annecs})
        << line_chart("score of each active pair (own agent)", "iteration", score_series) << "</div>\n";
      s << iteration_table(poet_history(lines).at("iterations"));
    } else {
      // Every number the chunks' lines hold, one small chart each.
      std::map<std::string, Series> series;
      for (const auto& line : lines)
        for (auto it = line.begin(); it != line.end(); ++it)
          if (it.value().is_number() && it.key() != "iteration" && it.key() != "steps_done") {
            series[it.key()].label = it.key();
            series[it.key()].points.push_back(
                {line.value("steps_done", line.value("iteration", 0.0)), it.value().get<double>()});
          }
      s << "<div class=\"charts\">\n";
      for (const auto& [key, one] : series) s << line_chart(key, "DADS steps", {one});
      s << "</div>\n";
    }
    return s.str() + "</section>\n";
  }

  static std::string iteration_table(const nlohmann::json& iterations) {
    std::ostringstream s;
    s << "<table>\n<tr><th>iteration</th><th>active</th><th>archived</th><th>ANNECS</th><th>candidates</th><th>admitted</th>"
         "<th>refused (MC lower)</th><th>refused (MC upper)</th><th>transfers</th></tr>\n";
    const auto cell = [](const nlohmann::json& it, const char* key) {
      return it.contains(key) ? it.at(key).dump() : std::string();
    };
    for (const auto& it : iterations)
      s << "<tr><td>" << cell(it, "iteration") << "</td><td>" << cell(it, "active") << "</td><td>"
        << cell(it, "archived") << "</td><td>" << cell(it, "annecs") << "</td><td>" << cell(it, "candidates")
        << "</td><td>" << cell(it, "admitted") << "</td><td>" << cell(it, "refused_mc_lower") << "</td><td>"
        << cell(it, "refused_mc_upper") << "</td><td>" << cell(it, "transfers") << "</td></tr>\n";
    return s.str() + "</table>\n";
  }

  struct Series {
    std::string label;
    std::vector<std::pair<double, double>> points;
  };

  /// A line chart as inline SVG: axes with their ranges, one colored line per series, a legend.
  static std::string line_chart(const std::string& title, const std::string& x_label,
                                const std::vector<Series>& series) {
    constexpr double width = 440, height = 240, left = 72, right = 12, top = 24,
                     bottom = 36;  // left: room for "-0.005378"
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    for (const auto& one : series)
      for (const auto& [x, y] : one.points) {
        x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
      }
    if (x0 > x1) x0 = 0, x1 = 1, y0 = 0, y1 = 1;
    if (x1 - x0 < 1e-12) x0 -= 0.5, x1 += 0.5;
    if (y1 - y0 < 1e-12) y0 -= 0.5, y1 += 0.5;
    const auto px = [&](double x) { return left + (x - x0) / (x1 - x0) * (width - left - right); };
    const auto py = [&](double y) { return height - bottom - (y - y0) / (y1 - y0) * (height - top - bottom); };
    std::ostringstream s;
    s << "<figure class=\"chart\"><svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\""
      << height << "\" viewBox=\"0 0 " << width << " " << height << "\">\n<text x=\"" << left
      << "\" y=\"16\" font-size=\"13\">" << escaped(title) << "</text>\n<rect x=\"" << left << "\" y=\"" << top
      << "\" width=\"" << width - left - right << "\" height=\"" << height - top - bottom
      << "\" fill=\"none\" stroke=\"#999\"/>\n";
    const auto tick = [&](double x, double y, const std::string& text, const char* anchor) {
      s << "<text x=\"" << number(x) << "\" y=\"" << number(y) << "\" font-size=\"10\" text-anchor=\"" << anchor
        << "\">" << escaped(text) << "</text>\n";
    };
    tick(left - 4, py(y1) + 4, number(y1), "end");
    tick(left - 4, py(y0), number(y0), "end");
    tick(px(x0), height - bottom + 14, number(x0), "start");
    tick(px(x1), height - bottom + 14, number(x1), "end");
    tick((left + width - right) / 2, height - 6, x_label, "middle");
    for (std::size_t k = 0; k < series.size(); ++k) {
      const render::Color c = render::skill_color(static_cast<int>(k));
      std::string color;
      render::detail::append_color(color, "stroke", c);
      s << "<polyline fill=\"none\" stroke-width=\"2\"" << color << " points=\"";
      for (const auto& [x, y] : series[k].points) s << number(px(x)) << "," << number(py(y)) << " ";
      s << "\"/>\n";
      for (const auto& [x, y] : series[k].points)  // markers: a series of one point has no line
        s << "<circle r=\"2.5\" cx=\"" << number(px(x)) << "\" cy=\"" << number(py(y)) << "\" fill=\""
          << color.substr(color.find('#'), 7) << "\"/>\n";
      if (series.size() > 1)
        s << "<text x=\"" << width - right - 4 << "\" y=\"" << top + 12 + 12 * static_cast<double>(k)
          << "\" font-size=\"10\" text-anchor=\"end\" fill=\"" << color.substr(color.find('#'), 7) << "\">"
          << escaped(series[k].label) << "</text>\n";
    }
    return s.str() + "</svg></figure>\n";
  }

  // ---- Skills ---------------------------------------------------------------------------

  std::string skills_section(const std::filesystem::path& dir, const std::filesystem::path& out,
                             const nlohmann::json& config,
                             const std::optional<io::RunDirectory::Checkpoint>& checkpoint, const std::string& note,
                             bool no_skills) const {
    std::ostringstream s;
    s << "<section id=\"skills\">\n<h2>Skills</h2>\n";
    if (no_skills) return s.str() + "<p>Original POET's ES agents have no skills.</p>\n</section>\n";
    if (!note.empty()) return s.str() + "<p>" + escaped(note) + "</p>\n</section>\n";
    const bool exported = std::filesystem::exists(dir / evaluation_weights_file);
    if (!checkpoint && !exported)
      return s.str() + "<p>No checkpoint yet: the skills appear after the first one.</p>\n</section>\n";
    const TrainedRun run = open_run(dir);
    // Which agents, and where each acts: a POET pair on its own environment; a single learner
    // on its training encoding (DADS-DR and exported agents: gym's normal walker).
    struct Shown {
      std::string name;
      WalkerAgent agent;
      envs::TerrainEncoding encoding;
      std::uint64_t terrain_seed;
    };
    std::vector<Shown> shown;
    if (exported || run.label != "ROEL") {
      std::uint64_t pair = 0;
      WalkerAgent agent = load_agent(run, std::nullopt, &pair);
      envs::TerrainEncoding encoding = config.contains("encoding")
                                           ? envs::TerrainEncoding::from_json_object(config.at("encoding"))
                                           : envs::TerrainEncoding::normal();
      shown.push_back(
          {run.label == "ROEL" ? "pair " + std::to_string(pair) : run.label, std::move(agent), encoding, 1});
    } else {
      for (const auto& p : checkpoint->state.at("active")) {
        const auto id = p.at("id").get<std::uint64_t>();
        shown.push_back({"pair " + std::to_string(id), load_pair_agent(run, *checkpoint, id),
                         envs::TerrainEncoding::from_json_object(p.at("encoding")),
                         p.value("terrain_seed", std::uint64_t{0})});
      }
    }
    const int skills = max_skills_ == 0 ? run.dads.skills : std::min(max_skills_, run.dads.skills);
    bool animate = !no_gif_;
#ifdef ROEL_HAVE_CAIRO
    animate = animate && render::ffmpeg_available();
    const char* format = ".png";
#else
    animate = false;
    const char* format = ".svg";
#endif
    s << "<p>Each row is one skill's deterministic policy for " << drawing_.steps << " steps on the agent's environment"
      << (checkpoint ? " (checkpoint " + escaped(checkpoint->directory.filename().string()) + ")" : std::string())
      << ".</p>\n";
    for (const auto& agent : shown) {
      std::vector<render::Frame> panels;
      std::vector<std::vector<render::Frame>> animations;
      RolloutDrawing drawing = drawing_;
      drawing.animate = animate;
      for (int k = 0; k < skills; ++k) {
        SkillRollout r = roll_out_skill(agent.agent, k, run.dads.skills, agent.encoding, agent.terrain_seed, drawing,
                                        agent.name + ", skill " + std::to_string(k));
        panels.insert(panels.end(), r.panels.begin(), r.panels.end());
        animations.push_back(std::move(r.animation));
      }
      std::string file = agent.name;
      std::replace(file.begin(), file.end(), ' ', '_');
      const std::string strip = "img/skills_" + file + format;
      const render::Frame tiled = render::tile(panels, drawing.frames);
#ifdef ROEL_HAVE_CAIRO
      render::write_png(tiled, out / strip);
#else
      render::write_svg(tiled, out / strip);
#endif
      s << "<figure class=\"skills\" data-agent=\"" << escaped(agent.name) << "\"><figcaption>" << escaped(agent.name)
        << " on <code>" << escaped(agent.encoding.name()) << "</code>, terrain seed " << agent.terrain_seed
        << "</figcaption>\n<img src=\"" << strip << "\" alt=\"skills of " << escaped(agent.name) << "\">\n";
#ifdef ROEL_HAVE_CAIRO
      if (animate) {
        // All skills side by side, one GIF frame per time step; an ended episode holds its last frame.
        std::size_t length = 0;
        for (const auto& a : animations) length = std::max(length, a.size());
        std::vector<render::Frame> frames;
        for (std::size_t t = 0; t < length; ++t) {
          std::vector<render::Frame> row;
          for (const auto& a : animations) row.push_back(a[std::min(t, a.size() - 1)]);
          frames.push_back(render::tile(row, std::min(skills, 5)));
        }
        const std::string gif = "img/skills_" + file + ".gif";
        render::write_gif(frames, out / gif, 25.0);
        s << "<img class=\"gif\" src=\"" << gif << "\" alt=\"skills of " << escaped(agent.name) << " (animated)\">\n";
      }
#endif
      s << "</figure>\n";
    }
    return s.str() + "</section>\n";
  }

  // ---- Evaluation figures ---------------------------------------------------------------

  static std::string figures_section(const std::filesystem::path& out, const std::vector<std::filesystem::path>& dirs) {
    std::ostringstream s;
    bool any = false;
    for (const auto& d : dirs)
      for (const char* name : {"figure3.png", "figure4.png"})
        if (std::filesystem::exists(d / name)) {
          if (!any) s << "<section id=\"evaluation\">\n<h2>Evaluation (paper §5.2)</h2>\n";
          any = true;
          std::filesystem::copy_file(d / name, out / "img" / name, std::filesystem::copy_options::overwrite_existing);
          s << "<figure><img src=\"img/" << name << "\" alt=\"" << name << "\"><figcaption>"
            << escaped((d / name).string()) << "</figcaption></figure>\n";
        }
    if (any) s << "</section>\n";
    return s.str();
  }

  // ---- Text -----------------------------------------------------------------------------

  static std::string escaped(const std::string& text) {
    std::string out;
    render::detail::append_escaped(out, text);
    return out;
  }
  static std::string number(double x) {
    char text[32];
    const auto r = std::to_chars(text, text + sizeof text, x, std::chars_format::general, 4);
    return std::string(text, r.ptr);
  }
  static const char* style() {
    return "body{font-family:sans-serif;margin:1.5em;max-width:1500px;color:#222}\n"
           "code,pre{font-size:12px}pre{background:#f4f4f4;padding:4px;max-width:480px;overflow:auto}\n"
           ".tree,.tree ul{list-style:none;padding-left:1.6em;border-left:1px solid #bbb;margin:0}\n"
           ".tree{border-left:none;padding-left:0}\n"
           ".env-node{display:inline-block;border:1px solid #6a9;border-radius:6px;padding:6px;margin:6px 0;background:#f6fff8}\n"
           ".env-node.archived{border-color:#aaa;background:#f2f2f2;opacity:.8}\n"
           ".badge{font-size:11px;padding:1px 5px;border-radius:8px;background:#6a9;color:#fff}\n"
           ".archived .badge{background:#999}\n"
           ".terrain{display:block;width:480px;height:60px;margin-top:4px}\n"
           ".charts{display:flex;flex-wrap:wrap;gap:12px}.chart{margin:0}\n"
           "table{border-collapse:collapse;font-size:13px;margin-top:1em}td,th{border:1px solid #ccc;padding:2px 8px;text-align:right}\n"
           "figure.skills img{max-width:100%;display:block;margin:4px 0}\n"
           "footer{margin-top:2em;color:#777;font-size:12px}\n";
  }

  CLI::App* app_ = nullptr;
  std::string run_dir_;
  std::string out_;
  RolloutDrawing drawing_{200, 6, 240, 160, false};
  int max_skills_ = 0;
  bool no_gif_ = false;
};

}  // namespace roel::cli
