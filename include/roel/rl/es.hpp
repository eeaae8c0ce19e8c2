#pragma once
/// EsLearner — original POET's learner: OpenAI-ES (Salimans et al. 2017) as POET runs it
/// (poet.md): a 24 → 40 → 40 → 4 tanh policy; each step evaluates `perturbation_pairs`
/// mirrored perturbations θ ± σε, shapes the returns by centered ranks, estimates
///   g = Σᵢ (rank(R⁺ᵢ) − rank(R⁻ᵢ)) εᵢ / (2n σ),
/// and lets Adam ascend g with L2 (descends −g + λθ); σ and the learning rate decay
/// geometrically to floors. Score = mean extrinsic return of `evaluation_episodes`.
///
/// A noise table is not needed: perturbation i of a step is regenerated from its own seeded
/// stream, so nothing is shared and nothing large is kept — and the mirrored pairs are
/// independent tasks that the job's lanes share (the same step on any lane count).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "roel/concepts.hpp"
#include "roel/core/error.hpp"
#include "roel/core/numbers.hpp"
#include "roel/core/ranks.hpp"
#include "roel/core/rng.hpp"
#include "roel/core/types.hpp"
#include "roel/exec/lanes.hpp"
#include "roel/io/safetensors.hpp"
#include "roel/nn/adam.hpp"
#include "roel/nn/mlp.hpp"
#include "roel/nn/mlp_io.hpp"
#include "roel/rl/episodes.hpp"

namespace roel::rl {

struct EsConfig {
  std::vector<int> hidden{40, 40};
  int perturbation_pairs = 256;  ///< mirrored pairs per step (512 rollouts)
  int evaluation_episodes = 5;
  double sigma = 0.1, sigma_decay = 0.999, sigma_min = 0.01;
  double learning_rate = 0.01, learning_rate_decay = 0.9999, learning_rate_min = 0.001;
  double l2_coefficient = 0.01;
  int max_episode_steps = 2000;  ///< POET caps every rollout at 2000 steps

  void validate(const std::string& where = "EsConfig") const {
    if (perturbation_pairs <= 0)
      throw Error::invalid(where, "perturbation_pairs", perturbation_pairs, "a positive count");
    if (evaluation_episodes <= 0)
      throw Error::invalid(where, "evaluation_episodes", evaluation_episodes, "a positive count");
    if (!(sigma > 0)) throw Error::invalid(where, "sigma", sigma, "a number > 0");
    if (!(sigma_min > 0 && sigma_min <= sigma)) throw Error::invalid(where, "sigma_min", sigma_min, "in (0, sigma]");
    if (!(sigma_decay > 0 && sigma_decay <= 1)) throw Error::invalid(where, "sigma_decay", sigma_decay, "in (0, 1]");
    if (!(learning_rate > 0)) throw Error::invalid(where, "learning_rate", learning_rate, "a number > 0");
    if (!(learning_rate_decay > 0 && learning_rate_decay <= 1))
      throw Error::invalid(where, "learning_rate_decay", learning_rate_decay, "in (0, 1]");
    if (!(learning_rate_min > 0 && learning_rate_min <= learning_rate))
      throw Error::invalid(where, "learning_rate_min", learning_rate_min, "in (0, learning_rate]");
    if (!(l2_coefficient >= 0)) throw Error::invalid(where, "l2_coefficient", l2_coefficient, "a number ≥ 0");
    if (max_episode_steps <= 0) throw Error::invalid(where, "max_episode_steps", max_episode_steps, "a positive count");
  }
};

/// The ES gradient estimate from mirrored returns: returns_plus/minus (n), noise (params × n).
/// Fitness shaping by centered ranks over all 2n returns makes the step invariant to the
/// scale of returns (the −100 of a fall does not dominate).
inline Vector es_gradient(const Eigen::VectorXd& returns_plus, const Eigen::VectorXd& returns_minus,
                          const Matrix& noise, double sigma) {
  const Eigen::Index n = returns_plus.size();
  Eigen::VectorXd all(2 * n);
  all << returns_plus, returns_minus;
  const Eigen::VectorXd ranks = centered_ranks(all);
  const Vector weights = (ranks.head(n) - ranks.tail(n)).cast<float>();
  return (noise * weights) / static_cast<float>(2.0 * static_cast<double>(n) * sigma);
}

template <Environment Env>
class EsLearner {
 public:
  using Policy = nn::Mlp<float>;

  EsLearner(EsConfig config, Rng& init_rng) : config_(std::move(config)) {
    config_.validate();
    policy_ =
        Policy({Env::observation_dim, config_.hidden, Env::action_dim, nn::Activation::tanh, nn::Activation::tanh},
               nn::Init::glorot_uniform, init_rng);
    adam_ = nn::Adam<float>(policy_.parameter_count(), {.learning_rate = config_.learning_rate});
    sigma_ = config_.sigma;
  }

  const EsConfig& config() const noexcept { return config_; }
  const Policy& policy() const noexcept { return policy_; }
  double sigma() const noexcept { return sigma_; }
  double learning_rate() const noexcept { return adam_.options().learning_rate; }

  /// The deterministic policy's action for one observation.
  Vector act(ConstVectorRef observation) const {
    typename Policy::Workspace ws;
    return policy_.forward(observation, ws);
  }

  /// `steps` ES updates on `env` (the Learner seam).
  void train(Env& env, int steps, Rng& rng) {
    for (int s = 0; s < steps; ++s) train_step(env, rng);
  }

  /// One ES update on `env` (perturbation_pairs mirrored rollouts).
  void train_step(Env& env, Rng& rng) {
    const Eigen::Index p = policy_.parameter_count();
    const int n = config_.perturbation_pairs;
    const std::uint64_t step_seed = rng.next();
    Matrix noise(p, n);
    Eigen::VectorXd plus(n), minus(n);
    // Each mirrored pair is a task on the job's lanes (exec/lanes.hpp): its noise comes from its
    // own stream and it writes only its own column and returns, so any lane count gives the
    // same step. Lane 0 rolls out on `env`, the others on replicas of it.
    const std::size_t lanes = ReplicableEnvironment<Env> ? exec::lane_count() : 1;
    std::vector<Policy> perturbed(lanes, policy_);
    std::vector<typename Policy::Workspace> workspaces(lanes);
    std::vector<Env> replicas;
    if constexpr (ReplicableEnvironment<Env>)
      for (std::size_t l = 1; l < lanes; ++l) replicas.push_back(replicate(env));
    auto pair = [&](std::size_t task, std::size_t lane) {
      const int i = static_cast<int>(task);
      Env& e = lane == 0 ? env : replicas[lane - 1];
      Rng noise_rng = Rng::stream(step_seed, {std::uint64_t(i)});
      for (Eigen::Index k = 0; k < p; ++k) noise(k, i) = static_cast<float>(noise_rng.normal());
      // The same episode randomness for both mirrored halves: the difference is the noise's.
      const std::uint64_t episode_seed = noise_rng.next();
      perturbed[lane].parameters() = policy_.parameters() + static_cast<float>(sigma_) * noise.col(i);
      Rng episode = Rng(episode_seed);
      plus(i) = episode_return(perturbed[lane], e, episode, workspaces[lane]);
      perturbed[lane].parameters() = policy_.parameters() - static_cast<float>(sigma_) * noise.col(i);
      episode = Rng(episode_seed);
      minus(i) = episode_return(perturbed[lane], e, episode, workspaces[lane]);
    };
    if (lanes > 1)
      exec::for_each_task(static_cast<std::size_t>(n), pair);
    else
      for (int i = 0; i < n; ++i) pair(static_cast<std::size_t>(i), 0);
    const Vector g = es_gradient(plus, minus, noise, sigma_);
    // Adam minimizes: ascend g, with L2 pulling θ to 0.
    const Vector descent = -g + static_cast<float>(config_.l2_coefficient) * policy_.parameters();
    adam_.step(policy_.parameters(), descent);
    sigma_ = std::max(config_.sigma_min, sigma_ * config_.sigma_decay);
    adam_.options().learning_rate =
        std::max(config_.learning_rate_min, adam_.options().learning_rate * config_.learning_rate_decay);
  }

  /// Mean extrinsic return of the unperturbed policy over `evaluation_episodes`.
  double score(Env& env, Rng& rng) const {
    typename Policy::Workspace ws;
    double total = 0;
    for (int e = 0; e < config_.evaluation_episodes; ++e) total += episode_return(policy_, env, rng, ws);
    return total / config_.evaluation_episodes;
  }

  void save(io::TensorFile& file, const std::string& prefix) const {
    nn::append_tensors(file, policy_, prefix + ".policy");
    auto vec = [&](const std::string& name, const Vector& v) {
      file.tensors.push_back({prefix + "." + name, {v.size()}, std::vector<float>(v.data(), v.data() + v.size())});
    };
    vec("adam.first_moment", adam_.first_moment());
    vec("adam.second_moment", adam_.second_moment());
    // Scalars kept exactly: doubles as decimal text in the metadata.
    file.metadata[prefix + ".sigma"] = exact(sigma_);
    file.metadata[prefix + ".learning_rate"] = exact(adam_.options().learning_rate);
    file.metadata[prefix + ".adam_steps"] = std::to_string(adam_.steps());
  }

  /// Loads into a copy first: a refused file changes nothing.
  void load(const io::TensorFile& file, const std::string& prefix) {
    EsLearner copy = *this;
    copy.load_into(file, prefix);
    *this = std::move(copy);
  }

 private:
  void load_into(const io::TensorFile& file, const std::string& prefix) {
    const std::string where = "EsLearner '" + prefix + "'";
    nn::load_tensors(policy_, file, prefix + ".policy", where);
    auto vec = [&](const std::string& name, Vector& v) {
      const io::Tensor* t = file.find(prefix + "." + name);
      if (t == nullptr || static_cast<Eigen::Index>(t->data.size()) != v.size())
        throw Error("EsLearner '" + prefix + "': tensor " + name + " is missing or has the wrong size");
      v = Eigen::Map<const Vector>(t->data.data(), v.size());
    };
    vec("adam.first_moment", adam_.first_moment());
    vec("adam.second_moment", adam_.second_moment());
    auto meta = [&](const std::string& key) {
      const auto it = file.metadata.find(prefix + "." + key);
      if (it == file.metadata.end()) throw Error(where + ": metadata " + key + " is missing");
      return it->second;
    };
    auto positive = [&](const std::string& key) {
      const std::string text = meta(key);
      const auto value = parse_finite(text);
      if (!value || *value <= 0) throw Error::invalid(where, prefix + "." + key, text, "a positive number");
      return *value;
    };
    sigma_ = positive("sigma");
    adam_.options().learning_rate = positive("learning_rate");
    const std::string steps = meta("adam_steps");
    const auto count = parse_count(steps);
    if (!count) throw Error::invalid(where, prefix + ".adam_steps", steps, "a non-negative integer");
    adam_.set_steps(*count);
  }

  static std::string exact(double x) {
    char buffer[40];
    std::snprintf(buffer, sizeof buffer, "%.17g", x);
    return buffer;
  }

  /// One rollout of `policy` (a deterministic tanh policy, no skills), at most
  /// max_episode_steps: its undiscounted return.
  double episode_return(const Policy& policy, Env& env, Rng& rng, typename Policy::Workspace& ws) const {
    struct Rollout {
      const Policy& policy;
      Rng& rng;
      typename Policy::Workspace& ws;
      double total = 0.0;
      void begin(int, Env& e, Eigen::Ref<Vector>) { e.reset(rng); }
      void act(ConstMatrixRef observations, ConstMatrixRef, Matrix& actions, std::span<const int>) {
        actions = policy.forward(observations, ws);
      }
      void transition(const CopyStep& step) { total += step.result.reward; }
    } rollout{policy, rng, ws};
    play_episodes(env, 0, 1, rollout, config_.max_episode_steps);
    return rollout.total;
  }

  EsConfig config_;
  Policy policy_;
  nn::Adam<float> adam_;
  double sigma_ = 0.1;
};

}  // namespace roel::rl
