#pragma once
/// The seams of roel, one concept each. A type that models a concept plugs into the generic
/// algorithms (SAC, DADS, POET) without touching library code. Each concept says what a model
/// must provide and why; a type that fails one gets a compiler error naming the missing member.
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "roel/core/rng.hpp"
#include "roel/core/types.hpp"
#include "roel/io/safetensors.hpp"

// clang-format 14 misreads requires-expressions (e.g. `same_as<T, int>` as a comparison): this
// file is laid out by hand.
// clang-format off
namespace roel {

/// An environment a learner can run several copies of (environment copies of a collection, one
/// per lane for ES rollouts): copyable, or `replica()` returns a fresh environment on the same
/// terrain (BipedalWalker, whose Box2D world cannot be copied). A copy's episodes after
/// `reset(rng)` equal the original's for the same rng.
template <class E>
concept ReplicableEnvironment = std::copy_constructible<E> || requires(const E& env) {
  { env.replica() } -> std::same_as<E>;
};

/// A copy of `env` on the same terrain (see ReplicableEnvironment).
template <ReplicableEnvironment E>
E replicate(const E& env) {
  if constexpr (std::copy_constructible<E>) return env;
  else return env.replica();
}

/// What one environment step reports. Truncation (a time limit) is not termination: a learner
/// bootstraps through a truncated step and not through a terminated one.
struct StepResult {
  float reward = 0.0f;
  bool terminated = false;
  bool truncated = false;
};

/// An episodic environment with fixed observation and action sizes.
///
/// Required:
/// - `static constexpr int observation_dim, action_dim` — sizes are compile-time so buffers and
///   networks are sized once;
/// - `void reset(Rng&)` — start an episode, drawing its randomness from the given stream;
/// - `StepResult step(ConstVectorRef action)` — advance one step, action in [−1, 1]^action_dim;
/// - `observation()` — the current observation, convertible to `ConstVectorRef`; valid after
///   `reset` and each `step`, no allocation.
template <class E>
concept Environment = requires(E env, Rng& rng, ConstVectorRef action) {
  requires std::same_as<std::remove_cv_t<decltype(E::observation_dim)>, int>;
  requires std::same_as<std::remove_cv_t<decltype(E::action_dim)>, int>;
  { env.reset(rng) } -> std::same_as<void>;
  { env.step(action) } -> std::same_as<StepResult>;
  { env.observation() } -> std::convertible_to<ConstVectorRef>;
};

/// An environment encoding (POET's EE): the parameters an environment is built from, which POET
/// mutates and compares.
///
/// Required: `mutate(Rng&)` returns a child differing in at least one field; `name()` is stable
/// (equal encodings, equal names); `==` compares (the loop rejects duplicate children);
/// `to_json()` / `from_json(text)` serialize (from_json validates and throws `roel::Error` on
/// bad input).
template <class Enc>
concept Encoding = std::equality_comparable<Enc> && requires(const Enc enc, Rng& rng,
                                                             const std::string& text) {
  { enc.mutate(rng) } -> std::same_as<Enc>;
  { enc.name() } -> std::convertible_to<std::string>;
  { enc.to_json() } -> std::convertible_to<std::string>;
  { Enc::from_json(text) } -> std::same_as<Enc>;
};

/// An encoding with a hand-designed distance, found by argument-dependent lookup: what original
/// POET's novelty (the `EncodingDistance` policy) compares. PATA-EC does not need it.
///
/// Required: `double distance(const Enc&, const Enc&)`, symmetric, 0 for equal encodings.
template <class Enc>
concept EncodingWithDistance = Encoding<Enc> && requires(const Enc a, const Enc b) {
  { distance(a, b) } -> std::convertible_to<double>;
};

/// An environment POET can evolve: built from an `Encoding` (the EE) and a terrain seed.
///
/// Required: `typename E::Encoding` modelling `Encoding`; a constructor `E(const Encoding&,
/// std::uint64_t seed)`; `encoding()` returns it back.
template <class E>
concept EvolvableEnvironment =
    Environment<E> && Encoding<typename E::Encoding> &&
    std::constructible_from<E, const typename E::Encoding&, std::uint64_t> && requires(const E env) {
      { env.encoding() } -> std::convertible_to<const typename E::Encoding&>;
    };

/// What POET needs of an agent (the "a" of an ea-pair), for environments of type `Env`.
///
/// Required:
/// - copyable — a transfer copies an agent into another pair;
/// - `train(Env& env, int steps, Rng& rng)` — `steps` training steps on `env` (a DADS step:
///   collect 500 environment steps, train the skill dynamics, 64 SAC updates; an ES step: one ES
///   update). `env` is freshly built for the call, so episodes start anew in each call and
///   continue across the steps of one call (the result is then independent of where a run was
///   checkpointed);
/// - `double score(Env& env, Rng& rng) const` — the number the minimal criterion, PATA-EC and
///   transfer compare (DADS: average intrinsic reward per step over 5 episodes; ES: mean
///   extrinsic return). It must be safe to call concurrently on one agent from several threads
///   (no mutable members: take workspaces locally), because POET evaluates one agent in many
///   environments at once;
/// - `void save(io::TensorFile&, const std::string& prefix) const` and
///   `void load(const io::TensorFile&, const std::string& prefix)` — the complete learner state
///   (networks, optimizer moments, replay contents, counters) under tensor/metadata names that
///   start with `prefix`, so a checkpoint restores a run exactly; `load` throws `roel::Error` on
///   a mismatch (other shapes, missing tensors).
/// Randomness comes only from the `Rng` passed in, never from state kept in the learner.
template <class L, class Env>
concept Learner = std::copyable<L> && Environment<Env> &&
    requires(L learner, const L& agent, Env& env, Rng& rng, io::TensorFile& file,
             const io::TensorFile& stored, const std::string& prefix) {
      learner.train(env, 1, rng);
      { agent.score(env, rng) } -> std::convertible_to<double>;
      { agent.save(file, prefix) } -> std::same_as<void>;
      { learner.load(stored, prefix) } -> std::same_as<void>;
    };

/// Runs independent jobs and returns their results in job order. Parallelism in roel lives
/// here (across ea-pairs and evaluation cells); jobs must not share mutable state, and each job
/// draws from its own `Rng` stream, so the results do not depend on the executor.
///
/// Required: `std::vector<Result> map(std::size_t count, F job)` where `job(i)` returns `Result`;
/// `workers()` — how many jobs may run at once. `Result` is what the caller's jobs return (POET:
/// `PoetJobResult<Agent>`, see PoetExecutor).
template <class X, class Result = double>
concept Executor = requires(X executor, std::size_t count, std::function<Result(std::size_t)> job) {
  { executor.map(count, job) } -> std::same_as<std::vector<Result>>;
  { executor.workers() } -> std::convertible_to<std::size_t>;
};

namespace rl {
struct TransitionBatch;  // rl/replay_buffer.hpp
}

/// A reward policy: turns a sampled batch of transitions into the rewards SAC learns from.
///
/// Required: `void relabel(const TransitionBatch& batch, Eigen::Ref<roel::Vector> rewards)`.
/// Contract:
/// - `rewards` has `batch.size()` entries on entry; `relabel` writes every one of them, the
///   reward of column j of `batch` (before SAC's reward scale, which SAC applies itself);
/// - it may read every field of `batch` (s, z, a, stored r, s', terminated) but not keep
///   references to it past the call (the batch is refilled for the next update);
/// - it is called once per SAC update, before any network is changed, so it sees the same
///   policy the batch is about to train; it may keep state and draw randomness (DADS draws its
///   alternative skills), which is why it is called on a non-const object: such a model must
///   take its randomness from an `Rng` stream it owns, for determinism;
/// - rewards must be finite; SAC refuses a non-finite reward with `roel::Error`.
template <class R>
concept Reward = requires(R& reward, const rl::TransitionBatch& batch, Eigen::Ref<Vector> rewards) {
  { reward.relabel(batch, rewards) } -> std::same_as<void>;
};

/// Where SAC's episode skills come from: a skill prior (SkillPrior, DADS' p(z)), one fixed skill
/// (fine-tuning), or none (plain SAC).
///
/// Required: `skill_dim()` — the skill vector's size (0: no skills, plain SAC);
/// `void sample(Rng&, Eigen::Ref<roel::Vector> skill)` — draw one skill into `skill` (sized
/// skill_dim), taking all randomness from the given stream.
template <class S>
concept SkillSource = requires(S& source, Rng& rng, Eigen::Ref<Vector> skill) {
  { source.skill_dim() } -> std::convertible_to<int>;
  { source.sample(rng, skill) } -> std::same_as<void>;
};

/// A skill source that may also redraw the skill inside an episode provides
/// `bool resample_now(std::int64_t episode_step, Rng&)` (DADS priors' optional resampling).
template <class S>
concept ResamplingSkillSource = SkillSource<S> && requires(const S& source, std::int64_t step, Rng& rng) {
  { source.resample_now(step, rng) } -> std::convertible_to<bool>;
};

/// A skill prior p(z), what DADS draws skills from: a skill source (episode skills, redrawn
/// inside an episode when `resample_now` says so) that also fills a whole batch at once — the
/// reward's L alternatives: `sample(rng, skills)` fills every column of a skill_dim × n matrix,
/// one draw per column in column order, so a one-column batch is one episode's draw.
/// `static constexpr bool enumerable`: true when the reward may marginalize over every skill
/// exactly; then also `enumerate<float>()` → skill_dim × D with each skill once.
template <class P>
concept SkillPrior = ResamplingSkillSource<P> && requires(const P prior, Matrix& skills, Rng& rng) {
  { P::enumerable } -> std::convertible_to<bool>;
  prior.sample(rng, skills);
} && (!P::enumerable || requires(const P prior) {
  { prior.template enumerate<float>() } -> std::convertible_to<Matrix>;
});

namespace rl {
struct CopyStep;      // rl/episodes.hpp
struct EpisodeState;  // rl/episodes.hpp
enum class EpisodeEnd;  // rl/episodes.hpp
}  // namespace rl

/// What a loop tells the episode engine (rl/episodes.hpp), which runs every episode in roel:
/// the loop's part of playing a batch of environment copies, one round at a time.
///
/// Required:
/// - `void begin(int copy, Env& env, Eigen::Ref<Vector> skill)` — start an episode on copy
///   `copy`: reset `env` from the stream the loop keeps for that copy, write the episode's skill
///   (sized skill_dim; left as it was when the loop has no skills);
/// - `void act(ConstMatrixRef observations, ConstMatrixRef skills, Matrix& actions,
///   std::span<const int> copies)` — the round's actions: column i of `actions` (resized to
///   action_dim × copies.size()) for copy `copies[i]`, whose observation and skill are column i
///   of the inputs; one batched forward, not one per copy;
/// - `void transition(const rl::CopyStep&)` — a used step of one copy (finite reward and next
///   observation), in copy order: store it, add its reward, draw it.
template <class D, class Env>
concept EpisodeDriver = Environment<Env> && requires(D& driver, int copy, Env& env, Eigen::Ref<Vector> skill,
                                                     ConstMatrixRef inputs, Matrix& actions,
                                                     std::span<const int> copies, const rl::CopyStep& step) {
  driver.begin(copy, env, skill);
  driver.act(inputs, inputs, actions, copies);
  driver.transition(step);
};

/// Optional hook of an episode driver: a skill that may change within an episode (a prior's
/// resampling, a planner): `void choose(int copy, std::int64_t step, ConstVectorRef observation,
/// Eigen::Ref<Vector> skill)` before each step of a running episode, `step` counting its steps.
template <class D>
concept SchedulesSkills = requires(D& driver, int copy, std::int64_t step, ConstVectorRef observation,
                                   Eigen::Ref<Vector> skill) {
  driver.choose(copy, step, observation, skill);
};

/// Optional hook of an episode driver: hears every episode's end and why (a fault included):
/// `void ended(int copy, const rl::EpisodeState&, rl::EpisodeEnd)`.
template <class D>
concept HearsEpisodeEnds = requires(D& driver, int copy, const rl::EpisodeState& state, rl::EpisodeEnd why) {
  driver.ended(copy, state, why);
};

namespace exec {
template <class Env, class Agent>
struct PoetJob;  // exec/jobs.hpp
template <class Agent>
struct PoetJobResult;  // exec/jobs.hpp
}  // namespace exec

/// Optional hook of an executor: POET's jobs as data rather than closures, for executors whose
/// workers are other processes (MpiExecutor serializes them).
///
/// Required: `std::vector<PoetJobResult<Agent>> run_jobs(std::vector<PoetJob<Env, Agent>>&)`,
/// results in job order, each as `run_poet_job` (exec/jobs.hpp) would compute it.
template <class X, class Env, class Agent>
concept RunsPoetJobs = requires(X& executor, std::vector<exec::PoetJob<Env, Agent>>& jobs) {
  { executor.run_jobs(jobs) } -> std::same_as<std::vector<exec::PoetJobResult<Agent>>>;
};

/// What the POET loop needs of its executor: its jobs run as data (RunsPoetJobs) or, one closure
/// per job, through `map` — the job type the loop really submits.
template <class X, class Env, class Agent>
concept PoetExecutor = RunsPoetJobs<X, Env, Agent> || Executor<X, exec::PoetJobResult<Agent>>;

namespace poet {
template <class Encoding>
struct NoveltyInput;  // poet/novelty.hpp
enum class NoveltyEvaluations;  // poet/novelty.hpp
}  // namespace poet

/// How POET characterizes a new environment and scores its novelty (the EC): `PataEc`
/// (Enhanced POET, ROEL) or `EncodingDistance` (original POET), or the user's own.
///
/// Required: `static constexpr const char* name` — stored with a run, so a resume with another
/// novelty is refused; `static constexpr NoveltyEvaluations evaluations` — the evaluations the
/// loop must run first (none, or every agent in every environment: the score matrices of
/// `NoveltyInput`); `std::vector<double> operator()(const NoveltyInput<Enc>&) const` — one
/// novelty per candidate, larger is more novel.
template <class N, class Enc>
concept Novelty = requires(const N novelty, const poet::NoveltyInput<Enc>& in) {
  { N::name } -> std::convertible_to<const char*>;
  { N::evaluations } -> std::convertible_to<poet::NoveltyEvaluations>;
  { novelty(in) } -> std::same_as<std::vector<double>>;
};

/// An environment whose episodes travel along a course (BipedalWalker): `course_position()` (the
/// hull's x) and `first_obstacle_position()`. The §5.2 rollouts then report how far each episode
/// went and whether it got to the first obstacle (eval/skill_rollouts.hpp).
template <class E>
concept CourseEnvironment = requires(const E& e) {
  { e.course_position() } -> std::convertible_to<double>;
  { e.first_obstacle_position() } -> std::convertible_to<double>;
};

/// What a skill dynamics model must offer the planner (eval/skill_planning.hpp): widths, which
/// observation entries it predicts (empty: all), and its mean prediction of the next observation
/// on them.
template <class D>
concept PlanningDynamics = requires(const D& d, const Matrix& s, const Matrix& z) {
  { d.config().observation_dim } -> std::convertible_to<int>;
  { d.config().skill_dim } -> std::convertible_to<int>;
  { d.config().predicted_dimensions } -> std::convertible_to<std::vector<int>>;
  { d.predict_next(s, z) } -> std::convertible_to<Matrix>;
};

// --- Settings (core/settings.hpp) ------------------------------------------------------------

/// An enum's names, for settings of that type (core/settings.hpp): specialize with
///   static constexpr std::array<std::pair<E, const char*>, N> values{{{E::a, "a"}, ...}};
template <class E>
struct SettingChoices;

namespace detail {
struct IgnoreSetting {
  template <class Member>
  void operator()(const char*, Member, const char*) const {}
};
}  // namespace detail

/// A type that declares its settings as a table: `for_each_setting(f)` calling f(key, &S::member,
/// help) once per setting, and `validate(where)` (core/settings.hpp: its JSON, the command's
/// options and TOML keys all come from that table).
template <class S>
concept SettingsTable = requires(const S& s, const std::string& where) {
  S::for_each_setting(detail::IgnoreSetting{});
  s.validate(where);
};

/// Integers other than bool (which a setting reads as true or false).
template <class T>
concept SettingInteger = std::integral<T> && !std::same_as<T, bool>;

/// An enum whose names SettingChoices declares.
template <class E>
concept NamedEnum = std::is_enum_v<E> && requires {
  SettingChoices<E>::values;
};

}  // namespace roel
// clang-format on
