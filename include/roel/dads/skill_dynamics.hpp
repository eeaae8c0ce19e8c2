#pragma once
/// Skill dynamics q_φ(Δs | s, z) (DADS, Sharma et al. 2020; paper §3.2): how the state changes
/// under skill z. The intrinsic reward (eq. 3, dads/dads_reward.hpp) compares its likelihood of
/// an observed transition under the true skill with that under alternative skills.
///
/// As the reference implementation:
/// - it models Δs = s' − s, not s';
/// - input concat(normalize(s), z) → MLP (512, 512) ReLU → mixture of K = 4 diagonal Gaussian
///   experts over normalize(Δs) (unit variance by default; learned σ ∈ [0.3, 10] optional);
/// - input and target are standardized with moving mean/variance (TF batch norm, momentum
///   0.99, ε 1e-3): batch statistics while training, the moving averages at inference
///   (log-probabilities for the reward, predictions);
/// - maximum likelihood with Adam 3e-4 on batches of 256.
/// One deliberate difference: the reference's input batch norm has a learned scale and offset;
/// here it has none, because an affine map of the input is absorbed by the first layer.
///
/// The x-y prior trick: `input_dimensions` / `predicted_dimensions` restrict which observation
/// entries the dynamics sees and predicts (e.g. {0, 1} for an agent's x-y position).
#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <numeric>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "roel/core/error.hpp"
#include "roel/core/numbers.hpp"
#include "roel/core/rng.hpp"
#include "roel/core/types.hpp"
#include "roel/io/safetensors.hpp"
#include "roel/nn/adam.hpp"
#include "roel/nn/gemm.hpp"
#include "roel/nn/init.hpp"
#include "roel/nn/mixture_gaussian.hpp"
#include "roel/nn/mlp.hpp"
#include "roel/nn/mlp_io.hpp"
#include "roel/nn/normalizer.hpp"

namespace roel::dads {

/// Which point `SkillDynamics::predict_next` returns.
enum class PredictionMean {
  mixture,  ///< Σ_k π_k μ_k — the reference's choice (`_use_modal_mean = False`): the
            ///< minimum-squared-error prediction of the mixture, smooth in (s, z)
  modal,    ///< μ of the expert with the largest weight: a sharper single mode when
            ///< the experts disagree (the reference's `_use_modal_mean` option)
};

/// Configuration of the skill dynamics; defaults from the paper (A.1: hidden (512, 512),
/// batch 256, Adam 3e-4, D = 20 skills) and the DADS reference (K = 4 experts, fixed unit
/// variance, normalization on, 8 dynamics steps per iteration).
struct SkillDynamicsConfig {
  int observation_dim = 0;            ///< full observation width (required)
  int skill_dim = 20;                 ///< skill width (one-hot D or continuous d)
  std::vector<int> hidden{512, 512};  ///< hidden layer widths (ReLU)
  int components = 4;                 ///< mixture experts K
  nn::MixtureVariance variance = nn::MixtureVariance::fixed_unit;
  double std_min = 0.3;                   ///< learned-σ clip, lower (reference 0.3)
  double std_max = 10.0;                  ///< learned-σ clip, upper (reference 10)
  std::vector<int> input_dimensions;      ///< observation entries the dynamics sees; empty: all
  std::vector<int> predicted_dimensions;  ///< observation entries whose Δ it predicts; empty: all
  bool normalize = true;                  ///< standardize input and target (reference: on)
  nn::NormalizerOptions normalizer{};     ///< momentum 0.99, ε 1e-3
  double learning_rate = 3e-4;
  int batch_size = 256;
  int steps_per_iteration = 8;               ///< dynamics Adam steps per DADS iteration (reference: 8)
  nn::Init init = nn::Init::glorot_uniform;  ///< TF Dense default, what the reference used
  PredictionMean prediction = PredictionMean::mixture;
  /// The network's products, in training and in eq. 3: fp32 (the paper's) or bf16 with fp32
  /// accumulation (nn/gemm.hpp); normalizers, density and Adam stay fp32.
  nn::Precision precision = nn::Precision::fp32;

  int input_width() const {
    return input_dimensions.empty() ? observation_dim : static_cast<int>(input_dimensions.size());
  }
  int target_width() const {
    return predicted_dimensions.empty() ? observation_dim : static_cast<int>(predicted_dimensions.size());
  }

  void validate() const {
    constexpr const char* where = "SkillDynamicsConfig";
    if (observation_dim < 1) throw Error::invalid(where, "observation_dim", observation_dim, "at least 1");
    if (skill_dim < 1) throw Error::invalid(where, "skill_dim", skill_dim, "at least 1");
    for (int h : hidden)
      if (h < 1) throw Error::invalid(where, "hidden", h, "positive layer widths");
    if (components < 1) throw Error::invalid(where, "components", components, "at least 1");
    if (variance == nn::MixtureVariance::learned && !(std_min > 0.0 && std_min < std_max))
      throw Error::invalid(where, "std_min", std_min, "0 < std_min < std_max = " + std::to_string(std_max));
    auto check_dims = [&](const std::vector<int>& dims, const char* key) {
      std::vector<int> sorted = dims;
      std::sort(sorted.begin(), sorted.end());
      for (std::size_t i = 0; i < sorted.size(); ++i) {
        if (sorted[i] < 0 || sorted[i] >= observation_dim)
          throw Error::invalid(where, key, sorted[i],
                               "indices in [0, observation_dim = " + std::to_string(observation_dim) + ")");
        if (i > 0 && sorted[i] == sorted[i - 1]) throw Error::invalid(where, key, sorted[i], "distinct indices");
      }
    };
    check_dims(input_dimensions, "input_dimensions");
    check_dims(predicted_dimensions, "predicted_dimensions");
    normalizer.validate();
    if (!(learning_rate > 0.0)) throw Error::invalid(where, "learning_rate", learning_rate, "a positive value");
    if (batch_size < 1) throw Error::invalid(where, "batch_size", batch_size, "at least 1");
    if (steps_per_iteration < 0) throw Error::invalid(where, "steps_per_iteration", steps_per_iteration, "0 or more");
    nn::require_precision(precision, where);
  }
};

/// q_φ(Δs | s, z): an MLP with a mixture-of-Gaussians head over normalized Δs.
/// @tparam Scalar float for training and rewards; double for gradient checks in tests.
template <class Scalar = float>
class SkillDynamics {
 public:
  using Mat = MatrixT<Scalar>;
  using Vec = VectorT<Scalar>;
  using Network = nn::Mlp<Scalar>;
  using Head = nn::MixtureGaussianHead<Scalar>;
  using ConstMatRef = Eigen::Ref<const Mat>;

  /// Buffers of one log-probability or loss evaluation; reuse at a fixed batch size
  /// allocates nothing.
  struct Workspace {
    Mat input;                                                  ///< concat(normalized s, z)
    Mat target;                                                 ///< normalized Δs
    Mat head_gradient;                                          ///< ∂loss/∂head
    typename nn::MixtureGaussianHead<Scalar>::Scratch scratch;  ///< loss buffers (training)
    typename nn::MixtureGaussianHead<Scalar>::Scratch mixture;  ///< log-density buffers
    Mat point;                                                  ///< predictions
    Vec log_probs;
    Vec batch_mean, batch_variance;
    typename Network::Workspace network;
  };

  explicit SkillDynamics(SkillDynamicsConfig config, Rng& rng) : config_(std::move(config)) {
    config_.validate();
    head_ = Head(config_.components, config_.target_width(), config_.variance, config_.std_min, config_.std_max);
    network_ = Network(nn::MlpShape{config_.input_width() + config_.skill_dim, config_.hidden, head_.output_size(),
                                    nn::Activation::relu, nn::Activation::identity},
                       config_.init, rng);
    if constexpr (std::is_same_v<Scalar, float>) network_.set_precision(config_.precision, "SkillDynamicsConfig");
    input_normalizer_ = nn::Normalizer<Scalar>(config_.input_width(), config_.normalizer);
    target_normalizer_ = nn::Normalizer<Scalar>(config_.target_width(), config_.normalizer);
    adam_ = nn::Adam<Scalar>(network_.parameter_count(), {config_.learning_rate});
    input_index_ = indices(config_.input_dimensions);
    target_index_ = indices(config_.predicted_dimensions);
  }

  const SkillDynamicsConfig& config() const noexcept { return config_; }
  const Network& network() const noexcept { return network_; }
  Network& network() noexcept { return network_; }
  const Head& head() const noexcept { return head_; }
  const nn::Normalizer<Scalar>& input_normalizer() const noexcept { return input_normalizer_; }
  const nn::Normalizer<Scalar>& target_normalizer() const noexcept { return target_normalizer_; }
  nn::Normalizer<Scalar>& input_normalizer() noexcept { return input_normalizer_; }
  nn::Normalizer<Scalar>& target_normalizer() noexcept { return target_normalizer_; }
  const nn::Adam<Scalar>& optimizer() const noexcept { return adam_; }

  /// Frees the training step's buffers (batch activations, gradient, sampled batch, shuffle
  /// order) of a model that is only evaluated from now on; the next training step makes them.
  void release_training_buffers() {
    ws_ = Workspace{};
    gradient_ = Vec();
    moving_scratch_ = Mat();
    batch_observations_ = Mat();
    batch_next_ = Mat();
    batch_skills_ = Mat();
    std::vector<Eigen::Index>().swap(order_);
    std::vector<Eigen::Index>().swap(picked_);
  }
  int observation_dim() const noexcept { return config_.observation_dim; }
  int skill_dim() const noexcept { return config_.skill_dim; }
  int input_width() const noexcept { return config_.input_width(); }
  int target_width() const noexcept { return config_.target_width(); }

  // ---- inference mode (moving statistics, frozen) ------------------------------------------

  /// normalize(s) on the input dimensions: input_width × n. `out` is resized.
  void normalized_states(const ConstMatRef& observations, Mat& out) const {
    check_observations(observations, "observations");
    select(observations, input_index_, out);
    if (config_.normalize) input_normalizer_.apply(out, out);
  }

  /// normalize(s' − s) on the predicted dimensions: target_width × n. `out` is resized.
  void normalized_targets(const ConstMatRef& observations, const ConstMatRef& next_observations, Mat& out) const {
    check_observations(observations, "observations");
    check_observations(next_observations, "next_observations");
    check_same_columns(observations, next_observations, "next_observations");
    delta(observations, next_observations, out);
    if (config_.normalize) target_normalizer_.apply(out, out);
  }

  /// log q_φ(s' − s | s, z) for each column (inference mode), into `out` (n).
  void log_prob(const ConstMatRef& observations, const ConstMatRef& next_observations, const ConstMatRef& skills,
                Eigen::Ref<Vec> out, Workspace& ws) const {
    build_input(observations, skills, ws.input, /*training=*/false, ws);
    normalized_targets(observations, next_observations, ws.target);
    const Mat& head = network_.forward(ws.input, ws.network);
    head_.log_prob(head, ws.target, out, ws.mixture);
  }
  Vec log_prob(const ConstMatRef& observations, const ConstMatRef& next_observations, const ConstMatRef& skills) const {
    Workspace ws;
    Vec out(observations.cols());
    log_prob(observations, next_observations, skills, out, ws);
    return out;
  }

  /// The predicted next observation on the predicted dimensions (target_width × n):
  /// s + de-normalized mixture mean (or modal mean, per config().prediction).
  Mat predict_next(const ConstMatRef& observations, const ConstMatRef& skills, Workspace& ws) const {
    build_input(observations, skills, ws.input, /*training=*/false, ws);
    const Mat& head = network_.forward(ws.input, ws.network);
    if (config_.prediction == PredictionMean::mixture)
      head_.mixture_mean(head, ws.point);
    else
      head_.modal_mean(head, ws.point);
    Mat next(target_width(), observations.cols());
    if (config_.normalize)
      target_normalizer_.denormalize(ws.point, next);
    else
      next = ws.point;
    Mat current;
    select(observations, target_index_, current);
    next += current;
    return next;
  }
  Mat predict_next(const ConstMatRef& observations, const ConstMatRef& skills) const {
    Workspace ws;
    return predict_next(observations, skills, ws);
  }

  // ---- training (batch statistics) ---------------------------------------------------------

  /// −mean log q on a batch in training mode (normalized with the batch's own statistics, the
  /// moving averages untouched), and its gradient w.r.t. network().parameters() into
  /// `gradient` unless null. A pure function of the parameters: what the gradient check uses.
  Scalar training_loss(const ConstMatRef& observations, const ConstMatRef& next_observations, const ConstMatRef& skills,
                       Vec* gradient, Workspace& ws) const {
    build_input(observations, skills, ws.input, /*training=*/true, ws);
    check_observations(next_observations, "next_observations");
    check_same_columns(observations, next_observations, "next_observations");
    delta(observations, next_observations, ws.target);
    if (config_.normalize) standardize_with_batch(ws.target, ws);
    const Mat& head = network_.forward(ws.input, ws.network);
    const Scalar loss = head_.negative_log_likelihood(head, ws.target, ws.head_gradient, ws.scratch);
    if (gradient != nullptr) network_.backward(ws.head_gradient, ws.network, gradient);
    return loss;
  }

  /// One maximum-likelihood step on every column given: moves the moving statistics toward
  /// the batch's (as TF's batch-norm update ops), then one Adam step. Returns the loss before
  /// the step.
  double train_step(const ConstMatRef& observations, const ConstMatRef& next_observations, const ConstMatRef& skills) {
    const Scalar loss = training_loss(observations, next_observations, skills, &gradient_, ws_);
    if (config_.normalize) {
      select(observations, input_index_, moving_scratch_);
      input_normalizer_.update(moving_scratch_);
      delta(observations, next_observations, moving_scratch_);
      target_normalizer_.update(moving_scratch_);
    }
    adam_.step(network_.parameters(), gradient_);
    return static_cast<double>(loss);
  }

  /// `steps` steps (config().steps_per_iteration when negative) on batches of
  /// config().batch_size columns drawn without replacement from the given transitions (all of
  /// them when there are fewer), as the reference. Returns the mean loss over the steps.
  double train(const ConstMatRef& observations, const ConstMatRef& next_observations, const ConstMatRef& skills,
               int steps, Rng& rng) {
    if (steps < 0) steps = config_.steps_per_iteration;
    const Eigen::Index n = observations.cols();
    check_same_columns(observations, next_observations, "next_observations");
    check_same_columns(observations, skills, "skills");
    if (n == 0) throw Error("SkillDynamics::train: no transitions");
    const Eigen::Index batch = std::min<Eigen::Index>(n, config_.batch_size);
    double total = 0.0;
    for (int step = 0; step < steps; ++step) {
      if (batch == n) {
        total += train_step(observations, next_observations, skills);
        continue;
      }
      // Partial Fisher–Yates: the first `batch` entries are a uniform sample without replacement.
      order_.resize(static_cast<std::size_t>(n));
      std::iota(order_.begin(), order_.end(), Eigen::Index(0));
      for (Eigen::Index i = 0; i < batch; ++i)
        std::swap(order_[static_cast<std::size_t>(i)], order_[static_cast<std::size_t>(rng.integer(i, n - 1))]);
      picked_.assign(order_.begin(), order_.begin() + batch);
      batch_observations_ = observations(Eigen::all, picked_);
      batch_next_ = next_observations(Eigen::all, picked_);
      batch_skills_ = skills(Eigen::all, picked_);
      total += train_step(batch_observations_, batch_next_, batch_skills_);
    }
    return steps > 0 ? total / steps : 0.0;
  }

  // ---- numerical faults --------------------------------------------------------------------

  /// Everything a training step changes, to roll back to after a numerical fault.
  struct TrainingState {
    Vec parameters;
    nn::Adam<Scalar> adam;
    nn::Normalizer<Scalar> input_normalizer, target_normalizer;
  };
  void save_training_state(TrainingState& s) const {
    s.parameters = network_.parameters();
    s.adam = adam_;
    s.input_normalizer = input_normalizer_;
    s.target_normalizer = target_normalizer_;
  }
  void restore_training_state(const TrainingState& s) {
    network_.parameters() = s.parameters;
    adam_ = s.adam;
    input_normalizer_ = s.input_normalizer;
    target_normalizer_ = s.target_normalizer;
  }
  /// True when the parameters, Adam moments and normalizer statistics are all finite.
  bool finite() const {
    return network_.parameters().allFinite() && adam_.first_moment().allFinite() && adam_.second_moment().allFinite() &&
           input_normalizer_.mean().allFinite() && input_normalizer_.variance().allFinite() &&
           target_normalizer_.mean().allFinite() && target_normalizer_.variance().allFinite();
  }

  // ---- persistence -------------------------------------------------------------------------

  /// Network (as a PyTorch Linear stack, "<prefix>.<l>"), normalizer statistics and Adam
  /// state, appended to `file` under `prefix`; the shape-defining configuration goes into the
  /// metadata so a load into a differently shaped dynamics fails clearly.
  /// `with_optimizer` false writes what evaluation needs only (network and normalizers, a third
  /// of the bytes); `load` of such a file leaves the optimizer state as it was.
  void save(io::TensorFile& file, const std::string& prefix, bool with_optimizer = true) const {
    if constexpr (std::is_same_v<Scalar, float>)
      nn::append_tensors(file, network_, prefix);
    else
      nn::append_tensors(file, network_.template cast<float>(), prefix);
    auto vector_tensor = [&](const std::string& name, const Vec& v) {
      const VectorT<float> f = v.template cast<float>();
      file.tensors.push_back({prefix + "." + name, {f.size()}, std::vector<float>(f.data(), f.data() + f.size())});
    };
    vector_tensor("input_normalizer.mean", input_normalizer_.mean());
    vector_tensor("input_normalizer.variance", input_normalizer_.variance());
    vector_tensor("target_normalizer.mean", target_normalizer_.mean());
    vector_tensor("target_normalizer.variance", target_normalizer_.variance());
    file.metadata[prefix + ".format"] = "roel.skill_dynamics.v1";
    file.metadata[prefix + ".shape"] = shape_json().dump();
    if (!with_optimizer) return;
    vector_tensor("optimizer.first_moment", adam_.first_moment());
    vector_tensor("optimizer.second_moment", adam_.second_moment());
    file.metadata[prefix + ".optimizer.steps"] = std::to_string(adam_.steps());
  }

  /// Loads what `save(file, prefix)` wrote; the shapes must match this dynamics'
  /// configuration. `where` names the source in errors; a bad file changes nothing.
  void load(const io::TensorFile& file, const std::string& prefix, const std::string& where) {
    const auto shape = file.metadata.find(prefix + ".shape");
    if (shape == file.metadata.end())
      throw Error(where + ": metadata '" + prefix + ".shape' is missing (not a skill-dynamics file?)");
    if (shape->second != shape_json().dump())
      throw Error::invalid(where, prefix + ".shape", shape->second, shape_json().dump());
    nn::Mlp<float> loaded(network_.shape());
    nn::load_tensors(loaded, file, prefix, where);
    auto vector_tensor = [&](const std::string& name, Eigen::Index size) {
      const io::Tensor* t = file.find(prefix + "." + name);
      if (t == nullptr) throw Error(where + ": tensor '" + prefix + "." + name + "' is missing");
      if (t->shape != std::vector<std::int64_t>{size})
        throw Error::invalid(where, prefix + "." + name, t->element_count(), "a vector of " + std::to_string(size));
      return Eigen::Map<const VectorT<float>>(t->data.data(), size).template cast<Scalar>().eval();
    };
    const Eigen::Index p = network_.parameter_count();
    const Vec input_mean = vector_tensor("input_normalizer.mean", input_width());
    const Vec input_variance = vector_tensor("input_normalizer.variance", input_width());
    const Vec target_mean = vector_tensor("target_normalizer.mean", target_width());
    const Vec target_variance = vector_tensor("target_normalizer.variance", target_width());
    // Evaluation weights carry no optimizer state (save with_optimizer = false).
    const bool with_optimizer = file.find(prefix + ".optimizer.first_moment") != nullptr;
    const Vec first = with_optimizer ? vector_tensor("optimizer.first_moment", p) : adam_.first_moment();
    const Vec second = with_optimizer ? vector_tensor("optimizer.second_moment", p) : adam_.second_moment();
    std::int64_t steps = with_optimizer ? 0 : adam_.steps();
    if (const auto it = file.metadata.find(prefix + ".optimizer.steps"); it != file.metadata.end()) {
      // The whole text, not a prefix ("-1 junk"); a negative count would make the next step's bias
      // correction 1 − β^0 = 0.
      const auto count = parse_count(it->second);
      if (!count) throw Error::invalid(where, prefix + ".optimizer.steps", it->second, "a non-negative integer");
      steps = *count;
    }
    // Checked here, not by set_statistics, so that nothing is committed before every check.
    for (const auto& [name, variance] : {std::pair{"input_normalizer.variance", &input_variance},
                                         std::pair{"target_normalizer.variance", &target_variance}})
      for (const Scalar v : *variance)
        if (!(v >= Scalar(0))) throw Error::invalid(where, prefix + "." + name, v, "non-negative variances");
    // Everything read: commit.
    input_normalizer_.set_statistics(input_mean, input_variance);
    target_normalizer_.set_statistics(target_mean, target_variance);
    adam_.first_moment() = first;
    adam_.second_moment() = second;
    adam_.set_steps(steps);
    network_.parameters() = loaded.parameters().template cast<Scalar>();
  }

  /// One safetensors file (tensors under "skill_dynamics"), written atomically.
  void save(const std::filesystem::path& path) const {
    io::TensorFile file;
    save(file, "skill_dynamics");
    io::save_safetensors(path, file);
  }

  /// Loads what `save(path)` wrote into this dynamics; the shapes must match its configuration.
  void load(const std::filesystem::path& path) { load(io::load_safetensors(path), "skill_dynamics", path.string()); }

  // ---- internals shared with the reward kernel ---------------------------------------------

  /// Gathers the given observation rows (all rows when `index` is empty) into `out`.
  void select(const ConstMatRef& observations, const std::vector<Eigen::Index>& index, Mat& out) const {
    if (index.empty())
      out = observations;
    else
      out = observations(index, Eigen::all);
  }
  const std::vector<Eigen::Index>& input_index() const noexcept { return input_index_; }
  const std::vector<Eigen::Index>& target_index() const noexcept { return target_index_; }

 private:
  static std::vector<Eigen::Index> indices(const std::vector<int>& dims) {
    return std::vector<Eigen::Index>(dims.begin(), dims.end());
  }

  nlohmann::json shape_json() const {
    return {{"observation_dim", config_.observation_dim},
            {"skill_dim", config_.skill_dim},
            {"hidden", config_.hidden},
            {"components", config_.components},
            {"learned_variance", config_.variance == nn::MixtureVariance::learned},
            {"input_dimensions", config_.input_dimensions},
            {"predicted_dimensions", config_.predicted_dimensions}};
  }

  void check_observations(const ConstMatRef& m, const char* what) const {
    if (m.rows() != config_.observation_dim)
      throw Error::invalid("SkillDynamics", std::string(what) + " rows", m.rows(),
                           std::to_string(config_.observation_dim) + " (observation_dim)");
  }
  static void check_same_columns(const ConstMatRef& a, const ConstMatRef& b, const char* what) {
    if (a.cols() != b.cols())
      throw Error::invalid("SkillDynamics", std::string(what) + " columns", b.cols(),
                           std::to_string(a.cols()) + " (one per transition)");
  }

  void delta(const ConstMatRef& observations, const ConstMatRef& next_observations, Mat& out) const {
    if (target_index_.empty())
      out = next_observations - observations;
    else
      out = next_observations(target_index_, Eigen::all) - observations(target_index_, Eigen::all);
  }

  /// Training-mode standardization in place with the batch's mean and biased variance.
  void standardize_with_batch(Mat& x, Workspace& ws) const {
    nn::Normalizer<Scalar>::batch_statistics(x, ws.batch_mean, ws.batch_variance);
    const Scalar eps = Scalar(config_.normalizer.epsilon);
    // σ into its own buffer first: Eigen would evaluate a broadcast expression into a
    // temporary vector on every call.
    ws.batch_variance = (ws.batch_variance.array() + eps).sqrt().matrix();
    x = ((x.colwise() - ws.batch_mean).array().colwise() / ws.batch_variance.array()).matrix();
  }

  void build_input(const ConstMatRef& observations, const ConstMatRef& skills, Mat& input, bool training,
                   Workspace& ws) const {
    check_observations(observations, "observations");
    if (skills.rows() != config_.skill_dim)
      throw Error::invalid("SkillDynamics", "skills rows", skills.rows(),
                           std::to_string(config_.skill_dim) + " (skill_dim)");
    check_same_columns(observations, skills, "skills");
    const int w = input_width();
    Mat& states = ws.point;  // scratch
    select(observations, input_index_, states);
    if (config_.normalize) {
      if (training)
        standardize_with_batch(states, ws);
      else
        input_normalizer_.apply(states, states);
    }
    input.resize(w + config_.skill_dim, observations.cols());
    input.topRows(w) = states;
    input.bottomRows(config_.skill_dim) = skills;
  }

  SkillDynamicsConfig config_;
  Head head_;
  Network network_;
  nn::Normalizer<Scalar> input_normalizer_;
  nn::Normalizer<Scalar> target_normalizer_;
  nn::Adam<Scalar> adam_;
  std::vector<Eigen::Index> input_index_, target_index_;
  // Training buffers (reused across steps).
  Workspace ws_;
  Vec gradient_;
  Mat moving_scratch_, batch_observations_, batch_next_, batch_skills_;
  std::vector<Eigen::Index> order_, picked_;
};

}  // namespace roel::dads
