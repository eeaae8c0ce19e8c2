// roel._roel — the compiled half of the `roel` Python package (python/roel/__init__.py is the
// other): the library's BipedalWalker, one walker or N in one call, terrain encodings, trained
// agents, and the `roel` command's subcommands run in-process with their own options.
//
// A thin layer: every rule (settings, their ranges, the run formats) stays in the library or in
// the command's headers (examples/roel/), which this file includes rather than restates. Errors
// are roel::Error with roel's one-line message, raised in Python as roel.Error (a ValueError).
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/operators.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <roel/envs/bipedal_walker.hpp>
#include <roel/exec/lanes.hpp>
#include <roel/render/walker.hpp>
#include <roel/version.hpp>
#ifdef ROEL_HAVE_CAIRO
#include <roel/render/png.hpp>
#endif

#include "dads_baseline.hpp"
#include "eval.hpp"
#include "experiment.hpp"
#include "plan.hpp"
#include "render.hpp"
#include "report.hpp"
#include "runs.hpp"
#include "sac.hpp"
#include "select.hpp"
#include "subcommand.hpp"
#include "summary.hpp"
#include "train.hpp"

#ifdef EIGEN_USE_BLAS
extern "C" void openblas_set_num_threads(int);
#endif

namespace py = pybind11;

namespace roel::python {

using Observations = py::array_t<float, py::array::c_style>;
using FloatInput = py::array_t<float, py::array::c_style | py::array::forcecast>;

constexpr int obs_dim = envs::BipedalWalker::observation_dim;
constexpr int act_dim = envs::BipedalWalker::action_dim;

/// The stream a walker's resets draw from (the initial push): Gymnasium's `reset(seed=s)`.
inline Rng reset_stream(std::uint64_t seed) { return Rng::stream(seed, {}, Purpose::environment); }

inline py::object json_to_python(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}
inline nlohmann::json python_to_json(const py::handle& object, const std::string& where) {
  const std::string text = py::module_::import("json").attr("dumps")(object).cast<std::string>();
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw Error(where + ": not JSON: " + e.what());
  }
}

/// An encoding from a preset name ("flat", "normal", "hardcore", "out_of_sample"), a JSON
/// text, a dict of TerrainEncoding fields, or an Encoding: the command's `--encoding` rules.
inline envs::TerrainEncoding to_encoding(const py::handle& spec) {
  if (py::isinstance<envs::TerrainEncoding>(spec)) return spec.cast<envs::TerrainEncoding>();
  if (py::isinstance<py::str>(spec)) return cli::parse_encoding(spec.cast<std::string>(), "roel.Encoding");
  if (py::isinstance<py::dict>(spec)) {
    try {
      return envs::TerrainEncoding::from_json_object(python_to_json(spec, "roel.Encoding"));
    } catch (const Error& e) {
      throw Error(std::string("roel.Encoding: ") + e.what());
    }
  }
  throw Error::invalid(
      "roel.Encoding", "encoding", py::str(spec).cast<std::string>(),
      "flat, normal, hardcore, out_of_sample, a JSON text, a dict of encoding fields or a roel.Encoding");
}

inline py::array_t<float> observation_array(const envs::BipedalWalker::Observation& o) {
  py::array_t<float> out(obs_dim);
  std::memcpy(out.mutable_data(), o.data(), sizeof(float) * obs_dim);
  return out;
}

/// The walker's current frame as gym draws it (a window following the hull), as an RGB array
/// (height, width, 3) of uint8.
inline py::array_t<std::uint8_t> render_rgb(const envs::BipedalWalker& walker, int width_px, int height_px) {
#ifdef ROEL_HAVE_CAIRO
  const render::Frame frame = render::walker_frame(walker, render::skill_color(0), width_px, height_px);
  const render::RgbImage image = render::rasterize(frame);
  py::array_t<std::uint8_t> out({image.height_px, image.width_px, 3});
  std::memcpy(out.mutable_data(), image.pixels.data(), image.pixels.size());
  return out;
#else
  (void)walker, (void)width_px, (void)height_px;
  throw Error("roel.BipedalWalker.render: this roel was built without Cairo (Debian: libcairo2-dev, then rebuild)");
#endif
}

/// One walker (the state behind roel.BipedalWalker): the terrain is fixed by (encoding, seed);
/// resets draw the initial push from a stream that `reset(seed)` restarts, as Gymnasium's
/// np_random is reseeded, and otherwise continues.
class Walker {
 public:
  Walker(const envs::TerrainEncoding& encoding, std::uint64_t seed, int episode_steps)
      : walker_(encoding, seed, envs::BipedalWalkerOptions{episode_steps, std::nullopt}),
        rng_(reset_stream(seed)),
        seed_(seed) {}

  py::array_t<float> reset(std::optional<std::uint64_t> seed) {
    if (seed) rng_ = reset_stream(*seed);
    walker_.reset(rng_);
    reset_done_ = true;
    return observation_array(walker_.observation());
  }

  py::tuple step(const FloatInput& action) {
    if (!reset_done_) throw Error("roel.BipedalWalker.step: call reset() first (Gymnasium's order)");
    if (action.size() != act_dim)
      throw Error::invalid("roel.BipedalWalker.step", "action",
                           "an array of " + std::to_string(action.size()) + " numbers",
                           "4 numbers in [-1, 1] (hip 1, knee 1, hip 2, knee 2)");
    const Eigen::Map<const Vector> a(action.data(), act_dim);
    const StepResult r = walker_.step(a);
    return py::make_tuple(observation_array(walker_.observation()), static_cast<double>(r.reward), r.terminated,
                          r.truncated);
  }

  py::array_t<std::uint8_t> render(int width_px, int height_px) const {
    if (!reset_done_) throw Error("roel.BipedalWalker.render: call reset() first");
    return render_rgb(walker_, width_px, height_px);
  }

  const envs::BipedalWalker& walker() const { return walker_; }
  std::uint64_t seed() const { return seed_; }

 private:
  envs::BipedalWalker walker_;
  Rng rng_;
  std::uint64_t seed_;
  bool reset_done_ = false;
};

/// N walkers stepped in one call (the state behind roel.VectorBipedalWalker): walker i has
/// terrain seed seed + i and its own reset stream, reseeded to s + i by reset(seed=s) as
/// Gymnasium's vector environments seed their copies. The loop over walkers runs in C++ with
/// the GIL released, on `threads` lanes (each walker writes only its own rows, so results do
/// not depend on the thread count). Autoreset as Gymnasium's: "next_step" (the step after an
/// episode's end resets that walker, ignores its action and returns reward 0, both flags
/// false) or "same_step" (the ending step resets at once and returns the new episode's first
/// observation; the last one goes to final_observations).
class VectorWalker {
 public:
  VectorWalker(int count, const envs::TerrainEncoding& encoding, std::uint64_t seed, int episode_steps,
               std::string autoreset, std::size_t threads)
      : autoreset_(std::move(autoreset)), lanes_(std::max<std::size_t>(1, threads)) {
    if (count < 1) throw Error::invalid("roel.VectorBipedalWalker", "num_envs", count, "at least 1");
    if (autoreset_ != "next_step" && autoreset_ != "same_step")
      throw Error::invalid("roel.VectorBipedalWalker", "autoreset_mode", autoreset_, "'next_step' or 'same_step'");
    for (int i = 0; i < count; ++i) {
      walkers_.emplace_back(encoding, seed + static_cast<std::uint64_t>(i),
                            envs::BipedalWalkerOptions{episode_steps, std::nullopt});
      rngs_.push_back(reset_stream(seed + static_cast<std::uint64_t>(i)));
    }
    pending_reset_.assign(walkers_.size(), 0);
  }

  int size() const { return static_cast<int>(walkers_.size()); }

  py::array_t<float> reset(std::optional<std::uint64_t> seed) {
    Observations obs({size(), obs_dim});
    float* o = obs.mutable_data();
    {
      py::gil_scoped_release release;
      for_each_walker([&](std::size_t i) {
        if (seed) rngs_[i] = reset_stream(*seed + i);
        walkers_[i].reset(rngs_[i]);
        pending_reset_[i] = 0;
        copy_observation(i, o);
      });
    }
    reset_done_ = true;
    return obs;
  }

  /// (observations (N, 24) float32, rewards (N,) float64, terminations (N,) bool, truncations
  /// (N,) bool, final observations (N, 24) or None, final mask (N,) bool or None).
  py::tuple step(const FloatInput& actions) {
    if (!reset_done_) throw Error("roel.VectorBipedalWalker.step: call reset() first (Gymnasium's order)");
    if (actions.ndim() != 2 || actions.shape(0) != size() || actions.shape(1) != act_dim)
      throw Error::invalid("roel.VectorBipedalWalker.step", "actions", "an array of shape " + shape_text(actions),
                           "shape (" + std::to_string(size()) + ", 4): one action per walker");
    const bool same_step = autoreset_ == "same_step";
    Observations obs({size(), obs_dim});
    py::array_t<double> rewards(size());
    py::array_t<bool> terminated(size()), truncated(size());
    std::optional<Observations> final_obs;
    std::optional<py::array_t<bool>> final_mask;
    if (same_step) final_obs.emplace(std::vector<py::ssize_t>{size(), obs_dim}), final_mask.emplace(size());
    float* o = obs.mutable_data();
    double* rew = rewards.mutable_data();
    bool* term = terminated.mutable_data();
    bool* trunc = truncated.mutable_data();
    float* fo = same_step ? final_obs->mutable_data() : nullptr;
    bool* fm = same_step ? final_mask->mutable_data() : nullptr;
    const float* a = actions.data();
    {
      py::gil_scoped_release release;
      for_each_walker([&](std::size_t i) {
        if (pending_reset_[i]) {  // next_step: this step is the reset
          walkers_[i].reset(rngs_[i]);
          pending_reset_[i] = 0;
          rew[i] = 0.0, term[i] = trunc[i] = false;
          copy_observation(i, o);
          return;
        }
        const StepResult r = walkers_[i].step(Eigen::Map<const Vector>(a + i * act_dim, act_dim));
        rew[i] = r.reward, term[i] = r.terminated, trunc[i] = r.truncated;
        const bool ended = r.terminated || r.truncated;
        if (same_step) {
          fm[i] = ended;
          if (ended) {
            copy_observation(i, fo);
            walkers_[i].reset(rngs_[i]);
          } else {
            std::fill(fo + i * obs_dim, fo + (i + 1) * obs_dim, 0.0f);
          }
        } else if (ended) {
          pending_reset_[i] = 1;
        }
        copy_observation(i, o);
      });
    }
    return py::make_tuple(obs, rewards, terminated, truncated,
                          final_obs ? py::object(*final_obs) : py::object(py::none()),
                          final_mask ? py::object(*final_mask) : py::object(py::none()));
  }

  py::array_t<std::uint8_t> render(int index, int width_px, int height_px) const {
    if (!reset_done_) throw Error("roel.VectorBipedalWalker.render: call reset() first");
    if (index < 0 || index >= size())
      throw Error::invalid("roel.VectorBipedalWalker.render", "index", index, "0 to " + std::to_string(size() - 1));
    return render_rgb(walkers_[static_cast<std::size_t>(index)], width_px, height_px);
  }

 private:
  template <class F>
  void for_each_walker(F&& f) {
    if (lanes_.size() <= 1) {
      for (std::size_t i = 0; i < walkers_.size(); ++i) f(i);
      return;
    }
    lanes_.run(walkers_.size(), [&](std::size_t i, std::size_t) { f(i); });
  }
  void copy_observation(std::size_t i, float* out) const {
    std::memcpy(out + i * obs_dim, walkers_[i].observation().data(), sizeof(float) * obs_dim);
  }
  static std::string shape_text(const py::array& a) {
    std::string s = "(";
    for (py::ssize_t d = 0; d < a.ndim(); ++d) s += (d ? ", " : "") + std::to_string(a.shape(d));
    return s + (a.ndim() == 1 ? ",)" : ")");
  }

  std::vector<envs::BipedalWalker> walkers_;
  std::vector<Rng> rngs_;
  std::vector<char> pending_reset_;
  std::string autoreset_;
  exec::LanePool lanes_;
  bool reset_done_ = false;
};

/// A trained agent (roel.Agent): a ROEL pair's, a DADS or DADS-DR run's, or an exported one
/// (a `models/` entry or a stage's final/: evaluation.safetensors + config.json), loaded as
/// `roel eval`, `render` and `select` load it.
class Agent {
 public:
  Agent(const std::string& dir, std::optional<std::uint64_t> pair, std::uint64_t seed)
      : run_(cli::open_run(dir)),
        agent_(cli::load_agent(run_, pair, &pair_)),
        rng_(Rng::stream(seed, {}, Purpose::exploration)) {}

  /// Actions (action_dim per row) for observations (N, 24) or (24,) under skills (one index,
  /// or N indices): tanh of the policy mean when deterministic, else a sample.
  py::array_t<float> action(const FloatInput& observations, const py::object& skill, bool deterministic) {
    const bool single = observations.ndim() == 1;
    if (!((single && observations.shape(0) == obs_dim) ||
          (observations.ndim() == 2 && observations.shape(1) == obs_dim)))
      throw Error::invalid("roel.Agent.action", "observation",
                           "an array of " + std::to_string(observations.size()) + " numbers", "shape (24,) or (N, 24)");
    const Eigen::Index n = single ? 1 : observations.shape(0);
    const Eigen::Map<const Matrix> o(observations.data(), obs_dim, n);  // row-major (N, 24) = column-major 24 × N
    std::vector<std::int64_t> ks;
    if (py::isinstance<py::int_>(skill))
      ks.assign(static_cast<std::size_t>(n), skill.cast<std::int64_t>());
    else
      ks = skill.cast<std::vector<std::int64_t>>();
    if (static_cast<Eigen::Index>(ks.size()) != n)
      throw Error::invalid("roel.Agent.action", "skill", std::to_string(ks.size()) + " skills",
                           "one skill, or one per observation (" + std::to_string(n) + ")");
    Matrix z = Matrix::Zero(run_.dads.skills, n);
    for (Eigen::Index i = 0; i < n; ++i) {
      const auto k = ks[static_cast<std::size_t>(i)];
      if (k < 0 || k >= run_.dads.skills)
        throw Error::invalid("roel.Agent.action", "skill", k, "0 to " + std::to_string(run_.dads.skills - 1));
      z(k, i) = 1.0f;
    }
    Matrix actions;
    if (deterministic) {
      nn::Mlp<float>::Workspace ws;
      Matrix input;
      agent_.agent().sac().act_deterministic(o, z, ws, input, actions);
    } else {
      actions = agent_.agent().sac().act(o, z, rng_, false);
    }
    py::array_t<float> out =
        single ? py::array_t<float>(act_dim) : py::array_t<float>({static_cast<py::ssize_t>(n), py::ssize_t{act_dim}});
    std::memcpy(out.mutable_data(), actions.data(), sizeof(float) * static_cast<std::size_t>(actions.size()));
    return out;
  }

  int skills() const { return run_.dads.skills; }
  const std::string& label() const { return run_.label; }
  std::optional<std::uint64_t> pair() const { return run_.label == "ROEL" ? std::optional(pair_) : std::nullopt; }
  std::string dir() const { return run_.dir.string(); }
  const nlohmann::json& config() const { return run_.config; }

 private:
  cli::TrainedRun run_;
  std::uint64_t pair_ = 0;
  cli::WalkerAgent agent_;
  Rng rng_;
};

/// Runs a training subcommand with a Python progress callback `progress(line, done, total)`
/// called after each iteration or chunk (with the GIL; Ctrl-C stops the run there, after its
/// checkpoint, so it resumes exactly).
template <class Command>
int run_training(const std::vector<std::string>& args, const py::object& progress) {
  cli::ProgressCallback callback;
  if (!progress.is_none())
    callback = [&progress](const nlohmann::json& line, int done, int total) {
      py::gil_scoped_acquire gil;
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
      progress(json_to_python(line), done, total);
    };
  py::gil_scoped_release release;
  return cli::run_subcommand<Command>(args, callback);
}

/// Any subcommand of the `roel` command, in-process: `run_command(["eval", "--run-dir", ...])`.
int run_command(const std::vector<std::string>& args) {
  if (args.empty()) throw Error("roel.run_command: no subcommand (e.g. ['report', '--run-dir', 'runs/quick'])");
  const std::string& name = args.front();
  py::gil_scoped_release release;
  if (name == "train") return cli::run_subcommand<cli::TrainCommand>(args);
  if (name == "dads") return cli::run_subcommand<cli::DadsCommand>(args);
  if (name == "eval") return cli::run_subcommand<cli::EvalCommand>(args);
  if (name == "render") return cli::run_subcommand<cli::RenderCommand>(args);
  if (name == "select") return cli::run_subcommand<cli::SelectCommand>(args);
  if (name == "experiment") return cli::run_subcommand<cli::ExperimentCommand>(args);
  if (name == "summary") return cli::run_subcommand<cli::SummaryCommand>(args);
  if (name == "report") return cli::run_subcommand<cli::ReportCommand>(args);
  if (name == "sac") return cli::run_subcommand<cli::SacCommand>(args);
  if (name == "plan") return cli::run_subcommand<cli::PlanCommand>(args);
  throw Error::invalid("roel.run_command", "subcommand", name,
                       "train, dads, sac, eval, render, select, plan, experiment, summary or report");
}

}  // namespace roel::python

PYBIND11_MODULE(_roel, m) {
  using namespace roel;
  using namespace roel::python;
  m.doc() = "roel's compiled core: the BipedalWalker, encodings, agents and the roel command in-process";
  m.attr("version") = roel::version;
#ifdef EIGEN_USE_BLAS
  openblas_set_num_threads(1);  // parallelism lives in the executors; BLAS runs single-threaded
#endif

  // roel::Error, and what the command also reports as bad input (exit code 2): CLI11's usage
  // errors and malformed run files, all as roel.Error with the command's one line.
  static py::exception<Error> error(m, "Error", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Error& e) {
      error(e.what());
    } catch (const CLI::ParseError& e) {
      error((std::string(e.what()) + " (see `roel <subcommand> --help`)").c_str());
    } catch (const nlohmann::json::exception& e) {
      error((std::string("malformed run files: ") + e.what()).c_str());
    }
  });

  m.attr("observation_low") =
      std::vector<float>(envs::BipedalWalker::observation_low.begin(), envs::BipedalWalker::observation_low.end());
  m.attr("observation_high") =
      std::vector<float>(envs::BipedalWalker::observation_high.begin(), envs::BipedalWalker::observation_high.end());

  py::class_<envs::TerrainEncoding>(m, "Encoding", "POET's terrain encoding (TerrainEncoding)")
      .def(py::init([](const py::object& spec) { return to_encoding(spec); }), py::arg("spec") = "flat",
           "From a preset name, a JSON text or a dict of fields (missing fields: flat ground's)")
      .def_static("flat", &envs::TerrainEncoding::flat)
      .def_static("normal", &envs::TerrainEncoding::normal, "gym's BipedalWalker-v3 terrain as an encoding")
      .def_static("hardcore", &envs::TerrainEncoding::hardcore, "gym's hardcore terrain as POET ranges")
      .def_static("out_of_sample", &envs::TerrainEncoding::out_of_sample_test, "the paper's out-of-sample test terrain")
      .def_static("from_json", &envs::TerrainEncoding::from_json, py::arg("text"))
      .def("to_json", &envs::TerrainEncoding::to_json)
      .def("to_dict", [](const envs::TerrainEncoding& e) { return json_to_python(e.to_json_object()); })
      .def_property_readonly("name", &envs::TerrainEncoding::name)
      .def(
          "mutate",
          [](const envs::TerrainEncoding& e, std::uint64_t seed, const py::object& mutation) {
            envs::TerrainMutation bounds;
            if (!mutation.is_none())
              bounds = envs::TerrainMutation::from_json(python_to_json(mutation, "roel.Encoding.mutate"),
                                                        "roel.Encoding.mutate");
            Rng rng = Rng::stream(seed, {}, Purpose::mutation);
            return e.mutate(rng, bounds);
          },
          py::arg("seed"), py::arg("mutation") = py::none(),
          "A child encoding (always different), drawn from the stream of `seed`; `mutation` bounds it as "
          "--terrain.* does (max_ground_roughness, max_pit_gap, max_stump_height, stair, ...)")
      .def(
          "distance", [](const envs::TerrainEncoding& a, const envs::TerrainEncoding& b) { return distance(a, b); },
          py::arg("other"), "original POET's encoding distance")
      .def(py::self == py::self)
      .def("__repr__", [](const envs::TerrainEncoding& e) { return "roel.Encoding(" + e.to_json() + ")"; });

  py::class_<Walker>(m, "Walker")
      .def(py::init([](const py::object& encoding, std::uint64_t seed, int episode_steps) {
             return Walker(to_encoding(encoding), seed, episode_steps);
           }),
           py::arg("encoding"), py::arg("seed"), py::arg("episode_steps"))
      .def("reset", &Walker::reset, py::arg("seed") = py::none())
      .def("step", &Walker::step, py::arg("action"))
      .def("render", &Walker::render, py::arg("width"), py::arg("height"))
      .def_property_readonly("encoding", [](const Walker& w) { return w.walker().encoding(); })
      .def_property_readonly("seed", &Walker::seed)
      .def_property_readonly("episode_step", [](const Walker& w) { return w.walker().episode_step(); })
      .def_property_readonly("course_position", [](const Walker& w) { return w.walker().course_position(); });

  py::class_<VectorWalker>(m, "VectorWalker")
      .def(py::init([](int count, const py::object& encoding, std::uint64_t seed, int episode_steps,
                       std::string autoreset, std::size_t threads) {
             return std::make_unique<VectorWalker>(count, to_encoding(encoding), seed, episode_steps,
                                                   std::move(autoreset), threads);
           }),
           py::arg("num_envs"), py::arg("encoding"), py::arg("seed"), py::arg("episode_steps"),
           py::arg("autoreset_mode"), py::arg("threads"))
      .def("reset", &VectorWalker::reset, py::arg("seed") = py::none())
      .def("step", &VectorWalker::step, py::arg("actions"))
      .def("render", &VectorWalker::render, py::arg("index"), py::arg("width"), py::arg("height"))
      .def_property_readonly("num_envs", &VectorWalker::size);

  py::class_<Agent>(m, "Agent", "A trained agent's skills (a ROEL pair, a DADS run, or an exported models/ entry)")
      .def(py::init<const std::string&, std::optional<std::uint64_t>, std::uint64_t>(), py::arg("run_dir"),
           py::arg("pair") = py::none(), py::arg("seed") = 0)
      .def("action", &Agent::action, py::arg("observation"), py::arg("skill"), py::arg("deterministic") = true,
           "actions (4,) or (N, 4) for observations (24,) or (N, 24) under a skill index (or one per row); "
           "deterministic: tanh of the policy mean, else a sample from the agent's stream")
      .def_property_readonly("skills", &Agent::skills)
      .def_property_readonly("label", &Agent::label)
      .def_property_readonly("pair", &Agent::pair)
      .def_property_readonly("run_dir", &Agent::dir)
      .def_property_readonly("config", [](const Agent& a) { return json_to_python(a.config()); });

  m.def("train", &run_training<cli::TrainCommand>, py::arg("args"), py::arg("progress") = py::none(),
        "`roel train` with these arguments (the subcommand's name first)");
  m.def("dads", &run_training<cli::DadsCommand>, py::arg("args"), py::arg("progress") = py::none(),
        "`roel dads` with these arguments (the subcommand's name first)");
  m.def("sac", &run_training<cli::SacCommand>, py::arg("args"), py::arg("progress") = py::none(),
        "`roel sac` with these arguments (the subcommand's name first)");
  m.def("run_command", &run_command, py::arg("args"),
        "any `roel` subcommand in-process, e.g. ['report', '--run-dir', DIR]");
}
