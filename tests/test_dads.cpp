// DADS: skill priors, normalizer, mixture-of-Gaussians head, skill dynamics, the reward kernel.
#include <doctest/doctest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <vector>

#include <roel/dads/dads_reward.hpp>
#include <roel/dads/skill_dynamics.hpp>
#include <roel/dads/skill_prior.hpp>
#include <roel/nn/mixture_gaussian.hpp>
#include <roel/nn/normalizer.hpp>
#include <roel/rl/replay_buffer.hpp>

using roel::Rng;
using roel::dads::ContinuousUniformPrior;
using roel::dads::DiscreteUniformPrior;
using roel::dads::SkillDynamics;
using roel::dads::SkillDynamicsConfig;
using roel::nn::MixtureGaussianHead;
using roel::nn::MixtureVariance;
using MatD = roel::MatrixT<double>;
using VecD = roel::VectorT<double>;

namespace {

template <class Scalar>
roel::MatrixT<Scalar> uniform_matrix(Rng& rng, Eigen::Index rows, Eigen::Index cols, double lo = -1.0,
                                     double hi = 1.0) {
  roel::MatrixT<Scalar> m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j)
    for (Eigen::Index i = 0; i < rows; ++i) m(i, j) = Scalar(rng.uniform(lo, hi));
  return m;
}

SkillDynamicsConfig small_config(int observation_dim, int skill_dim, std::vector<int> hidden,
                                 MixtureVariance variance = MixtureVariance::fixed_unit) {
  SkillDynamicsConfig c;
  c.observation_dim = observation_dim;
  c.skill_dim = skill_dim;
  c.hidden = std::move(hidden);
  c.variance = variance;
  return c;
}

/// A random dynamics with non-trivial biases and normalizer statistics, so the kernel's
/// bias, normalization and selection paths are all exercised.
template <class Scalar>
SkillDynamics<Scalar> random_dynamics(SkillDynamicsConfig config, Rng& rng) {
  SkillDynamics<Scalar> dynamics(std::move(config), rng);
  auto& p = dynamics.network().parameters();
  for (int l = 0; l < dynamics.network().layer_count(); ++l)
    dynamics.network().bias(l) = uniform_matrix<Scalar>(rng, dynamics.network().bias(l).size(), 1, -0.3, 0.3);
  (void)p;
  const int w = dynamics.input_width(), t = dynamics.target_width();
  dynamics.input_normalizer().set_statistics(uniform_matrix<Scalar>(rng, w, 1, -0.5, 0.5),
                                             uniform_matrix<Scalar>(rng, w, 1, 0.5, 2.0));
  dynamics.target_normalizer().set_statistics(uniform_matrix<Scalar>(rng, t, 1, -0.1, 0.1),
                                              uniform_matrix<Scalar>(rng, t, 1, 0.01, 0.1));
  return dynamics;
}

template <class Scalar>
roel::MatrixT<Scalar> one_hot(const std::vector<int>& indices, int D) {
  roel::MatrixT<Scalar> m = roel::MatrixT<Scalar>::Zero(D, Eigen::Index(indices.size()));
  for (std::size_t j = 0; j < indices.size(); ++j) m(indices[j], Eigen::Index(j)) = Scalar(1);
  return m;
}

struct Transitions {
  roel::Matrix observations, next_observations, skills;
};

Transitions random_transitions(Rng& rng, int obs_dim, int D, Eigen::Index B) {
  Transitions t;
  t.observations = uniform_matrix<float>(rng, obs_dim, B);
  t.next_observations = t.observations + uniform_matrix<float>(rng, obs_dim, B, -0.3, 0.3);
  t.skills = DiscreteUniformPrior(D).sample(rng, B);
  return t;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Skill priors

TEST_CASE("DiscreteUniformPrior draws one-hot skills with uniform frequencies") {
  Rng rng(1);
  const DiscreteUniformPrior prior(20);
  const roel::Matrix z = prior.sample(rng, 20000);
  CHECK(z.rows() == 20);
  CHECK(((z.array() == 0.0f) || (z.array() == 1.0f)).all());
  CHECK((z.colwise().sum().array() == 1.0f).all());
  // Each count is Binomial(20000, 1/20): mean 1000, sd ≈ 31; 5 sd bounds.
  const Eigen::VectorXf counts = z.rowwise().sum();
  CHECK(counts.minCoeff() > 1000 - 155);
  CHECK(counts.maxCoeff() < 1000 + 155);
}

TEST_CASE("DiscreteUniformPrior enumerates every skill once") {
  const DiscreteUniformPrior prior(7);
  const roel::Matrix all = prior.enumerate();
  CHECK(all.isApprox(roel::Matrix::Identity(7, 7)));
  for (int k = 0; k < 7; ++k) CHECK(DiscreteUniformPrior::skill_index(all.col(k)) == k);
  CHECK(DiscreteUniformPrior::enumerable);
  CHECK_FALSE(ContinuousUniformPrior::enumerable);
}

TEST_CASE("ContinuousUniformPrior draws within [-1, 1] with the uniform's moments") {
  Rng rng(2);
  const ContinuousUniformPrior prior(3);
  const roel::Matrix z = prior.sample(rng, 30000);
  CHECK(z.rows() == 3);
  CHECK(z.minCoeff() >= -1.0f);
  CHECK(z.maxCoeff() < 1.0f);
  const Eigen::VectorXf mean = z.rowwise().mean();
  const Eigen::VectorXf second = z.array().square().rowwise().mean();
  CHECK(mean.cwiseAbs().maxCoeff() < 0.02f);                       // sd of the mean ≈ 0.0033
  CHECK((second.array() - 1.0f / 3.0f).abs().maxCoeff() < 0.02f);  // E z² = 1/3
}

TEST_CASE("Priors are deterministic given the stream") {
  Rng a(9), b(9);
  CHECK(DiscreteUniformPrior(5).sample(a, 100) == DiscreteUniformPrior(5).sample(b, 100));
  CHECK(ContinuousUniformPrior(2).sample(a, 100) == ContinuousUniformPrior(2).sample(b, 100));
}

TEST_CASE("Skill resampling is off by default and consumes no random numbers") {
  roel::dads::SkillResampling off;
  Rng rng(3), untouched(3);
  for (int step = 0; step < 100; ++step) CHECK_FALSE(off.resample_now(step, rng));
  CHECK(rng.next() == untouched.next());
}

TEST_CASE("Skill resampling follows its interval") {
  roel::dads::SkillResampling every(0.0, 10);
  Rng rng(4);
  for (int step = 0; step < 50; ++step) CHECK(every.resample_now(step, rng) == (step > 0 && step % 10 == 0));
}

TEST_CASE("Skill resampling with a probability redraws at about that rate") {
  roel::dads::SkillResampling sometimes(0.2, 0);
  Rng rng(5);
  int count = 0;
  for (int step = 1; step <= 10000; ++step) count += sometimes.resample_now(step, rng);
  CHECK(count > 2000 - 200);  // sd = 40
  CHECK(count < 2000 + 200);
}

TEST_CASE("Priors and resampling refuse invalid settings with roel::Error") {
  CHECK_THROWS_WITH_AS(DiscreteUniformPrior(1), doctest::Contains("key 'skill_count' = 1"), roel::Error);
  CHECK_THROWS_WITH_AS(ContinuousUniformPrior(0), doctest::Contains("key 'skill_dim' = 0"), roel::Error);
  CHECK_THROWS_WITH_AS(DiscreteUniformPrior(4, {1.5, 0}), doctest::Contains("key 'probability' = 1.5"), roel::Error);
  CHECK_THROWS_WITH_AS(ContinuousUniformPrior(2, {0.0, -1}), doctest::Contains("key 'interval_steps' = -1"),
                       roel::Error);
  Rng rng(1);
  roel::Matrix wrong(3, 4);
  CHECK_THROWS_WITH_AS(DiscreteUniformPrior(4).sample(rng, wrong), doctest::Contains("key 'skill rows' = 3"),
                       roel::Error);
}

// ---------------------------------------------------------------------------------------------
// Normalizer

TEST_CASE("Normalizer moves its statistics as TF batch norm (momentum 0.99)") {
  roel::nn::Normalizer<double> norm(2);
  MatD batch(2, 4);
  batch << 1, 2, 3, 4,  //
      -2, 0, 2, 4;
  norm.update(batch);
  // Batch mean (2.5, 1), biased variance (1.25, 5); start μ = 0, σ² = 1.
  CHECK(norm.mean()(0) == doctest::Approx(0.01 * 2.5));
  CHECK(norm.mean()(1) == doctest::Approx(0.01 * 1.0));
  CHECK(norm.variance()(0) == doctest::Approx(0.99 + 0.01 * 1.25));
  CHECK(norm.variance()(1) == doctest::Approx(0.99 + 0.01 * 5.0));
  for (int i = 0; i < 3000; ++i) norm.update(batch);
  CHECK(norm.mean()(0) == doctest::Approx(2.5).epsilon(1e-6));
  CHECK(norm.variance()(1) == doctest::Approx(5.0).epsilon(1e-6));
}

TEST_CASE("Normalizer in inference mode is frozen and denormalize inverts it") {
  roel::nn::Normalizer<double> norm(3);
  norm.set_statistics((VecD(3) << 1, -2, 0.5).finished(), (VecD(3) << 4, 0.25, 1).finished());
  Rng rng(6);
  const MatD x = uniform_matrix<double>(rng, 3, 5);
  const MatD y = norm.apply(x);
  CHECK(norm.mean()(0) == 1.0);
  CHECK(y(0, 0) == doctest::Approx((x(0, 0) - 1.0) / std::sqrt(4.0 + 1e-3)));
  MatD back(3, 5);
  norm.denormalize(y, back);
  CHECK((back - x).cwiseAbs().maxCoeff() < 1e-12);
}

TEST_CASE("Normalizer training mode standardizes a batch with its own statistics") {
  roel::nn::Normalizer<double> norm(2);
  Rng rng(7);
  const MatD batch = (uniform_matrix<double>(rng, 2, 500, 0.0, 10.0));
  MatD out;
  norm.normalize_batch(batch, out);
  CHECK(out.rowwise().mean().cwiseAbs().maxCoeff() < 1e-12);
  const VecD var = out.array().square().rowwise().mean();
  // σ²/(σ² + ε) with σ² ≈ 100/12.
  CHECK(var(0) == doctest::Approx(1.0).epsilon(2e-4));
  CHECK(norm.mean()(0) > 0.0);  // the moving mean moved toward the batch
}

// ---------------------------------------------------------------------------------------------
// Mixture-of-Gaussians head

namespace {
double explicit_mixture_log_prob(const MixtureGaussianHead<double>& head, const VecD& out, const VecD& t) {
  const int K = head.components(), d = head.target_dim();
  double lse_logits = 0;
  for (int k = 0; k < K; ++k) lse_logits += std::exp(out(k));
  double q = 0;
  for (int k = 0; k < K; ++k) {
    double density = std::exp(out(k)) / lse_logits;
    for (int e = 0; e < d; ++e) {
      double sigma = 1.0;
      if (head.learned()) sigma = std::clamp(std::log(1.0 + std::exp(out(head.std_row(k) + e))), 0.3, 10.0);
      const double z = (t(e) - out(head.mean_row(k) + e)) / sigma;
      density *= std::exp(-0.5 * z * z) / (sigma * std::sqrt(2.0 * M_PI));
    }
    q += density;
  }
  return std::log(q);
}

void check_mixture_log_prob(MixtureVariance variance) {
  const MixtureGaussianHead<double> head(3, 2, variance);
  Rng rng(8);
  const MatD out = uniform_matrix<double>(rng, head.output_size(), 6, -2.0, 2.0);
  const MatD t = uniform_matrix<double>(rng, 2, 6, -2.0, 2.0);
  VecD lp(6);
  typename MixtureGaussianHead<double>::Scratch scratch;
  head.log_prob(out, t, lp, scratch);
  for (int j = 0; j < 6; ++j)
    CHECK(lp(j) == doctest::Approx(explicit_mixture_log_prob(head, out.col(j), t.col(j))).epsilon(1e-12));
}

void check_mixture_gradient(MixtureVariance variance) {
  const MixtureGaussianHead<double> head(4, 3, variance);
  Rng rng(9);
  MatD out = uniform_matrix<double>(rng, head.output_size(), 5, -2.0, 2.0);
  const MatD t = uniform_matrix<double>(rng, 3, 5, -2.0, 2.0);
  if (head.learned()) out(head.std_row(1), 0) = -3.0;  // σ clipped at 0.3: no gradient there
  MatD gradient, g2;
  MixtureGaussianHead<double>::Scratch scratch, s2;
  head.negative_log_likelihood(out, t, gradient, scratch);
  const double h = 1e-6;
  double worst = 0;
  for (Eigen::Index i = 0; i < out.size(); ++i) {
    MatD plus = out, minus = out;
    plus(i) += h;
    minus(i) -= h;
    const double fd =
        (head.negative_log_likelihood(plus, t, g2, s2) - head.negative_log_likelihood(minus, t, g2, s2)) / (2 * h);
    worst = std::max(worst, std::abs(fd - gradient(i)));
  }
  CHECK(worst < 1e-8);
  if (head.learned()) CHECK(gradient(head.std_row(1), 0) == 0.0);
}
}  // namespace

TEST_CASE("Mixture head log-density equals the explicit mixture formula, fixed variance") {
  check_mixture_log_prob(MixtureVariance::fixed_unit);
}

TEST_CASE("Mixture head log-density equals the explicit mixture formula, learned clipped variance") {
  check_mixture_log_prob(MixtureVariance::learned);
}

TEST_CASE("Mixture head gradient of -mean log q matches finite differences, fixed variance") {
  check_mixture_gradient(MixtureVariance::fixed_unit);
}

TEST_CASE("Mixture head gradient of -mean log q matches finite differences, learned variance") {
  check_mixture_gradient(MixtureVariance::learned);
}

TEST_CASE("Mixture head predicts the weighted mixture mean and the modal mean") {
  const MixtureGaussianHead<double> head(2, 1);
  MatD out(4, 1);
  out << std::log(3.0), 0.0, 10.0, -2.0;  // π = (0.75, 0.25), μ = (10, −2)
  MatD mean, modal;
  head.mixture_mean(out, mean);
  head.modal_mean(out, modal);
  CHECK(mean(0, 0) == doctest::Approx(0.75 * 10.0 + 0.25 * -2.0));
  CHECK(modal(0, 0) == 10.0);
  CHECK(head.output_size() == 4);
  CHECK(MixtureGaussianHead<double>(4, 24, MixtureVariance::learned).output_size() == 4 + 2 * 96);
}

// ---------------------------------------------------------------------------------------------
// Skill dynamics

TEST_CASE("SkillDynamicsConfig defaults are the paper's and validate() names the bad key") {
  SkillDynamicsConfig c;
  CHECK(c.hidden == std::vector<int>{512, 512});
  CHECK(c.components == 4);
  CHECK(c.batch_size == 256);
  CHECK(c.learning_rate == 3e-4);
  CHECK(c.variance == MixtureVariance::fixed_unit);
  CHECK_THROWS_WITH_AS(c.validate(), doctest::Contains("observation_dim"), roel::Error);
  c.observation_dim = 4;
  c.validate();
  c.predicted_dimensions = {0, 4};
  CHECK_THROWS_WITH_AS(c.validate(), doctest::Contains("predicted_dimensions"), roel::Error);
  c.predicted_dimensions = {1, 1};
  CHECK_THROWS_WITH_AS(c.validate(), doctest::Contains("distinct"), roel::Error);
}

TEST_CASE("Skill dynamics loss gradient matches central finite differences") {
  for (auto variance : {MixtureVariance::fixed_unit, MixtureVariance::learned}) {
    Rng rng(10);
    auto config = small_config(3, 2, {6, 5}, variance);
    config.components = 3;
    config.input_dimensions = {0, 2};
    SkillDynamics<double> dynamics(config, rng);
    auto& p = dynamics.network().parameters();
    for (Eigen::Index i = 0; i < p.size(); ++i) p(i) += 0.1 * rng.normal();
    const MatD obs = uniform_matrix<double>(rng, 3, 7);
    const MatD next = obs + 0.5 * uniform_matrix<double>(rng, 3, 7);
    const MatD z = uniform_matrix<double>(rng, 2, 7);
    SkillDynamics<double>::Workspace ws;
    VecD gradient;
    dynamics.training_loss(obs, next, z, &gradient, ws);
    const double h = 1e-6;
    double worst = 0;
    for (Eigen::Index i = 0; i < p.size(); ++i) {
      const double saved = p(i);
      p(i) = saved + h;
      const double up = dynamics.training_loss(obs, next, z, nullptr, ws);
      p(i) = saved - h;
      const double down = dynamics.training_loss(obs, next, z, nullptr, ws);
      p(i) = saved;
      worst = std::max(worst, std::abs((up - down) / (2 * h) - gradient(i)));
    }
    CHECK(worst < 1e-7);
  }
}

TEST_CASE("Skill dynamics learns a known linear system") {
  // Δs = A·s + c_z for 4 one-hot skills; s ∈ [−1, 1]³. After 3000 Adam steps the prediction
  // error must be below 10% of the RMS of Δs (a constant predictor's error is ≈ 100%).
  Rng rng(11);
  auto config = small_config(3, 4, {64, 64});
  config.learning_rate = 1e-3;
  SkillDynamics<float> dynamics(config, rng);
  roel::Matrix A(3, 3), C(3, 4);
  A << 0.2f, -0.1f, 0.0f, 0.05f, 0.1f, -0.2f, 0.0f, 0.3f, 0.1f;
  C << 0.5f, -0.5f, 0.0f, 0.0f, 0.0f, 0.0f, 0.5f, -0.5f, 0.2f, 0.2f, -0.2f, -0.2f;
  auto make = [&](Eigen::Index n, roel::Matrix& s, roel::Matrix& next, roel::Matrix& z) {
    s = uniform_matrix<float>(rng, 3, n);
    z = DiscreteUniformPrior(4).sample(rng, n);
    next = s + A * s + C * z;
  };
  roel::Matrix s, next, z;
  make(4096, s, next, z);
  dynamics.train(s, next, z, 3000, rng);
  roel::Matrix ts, tnext, tz;
  make(1000, ts, tnext, tz);
  const roel::Matrix predicted = dynamics.predict_next(ts, tz);
  const double error = std::sqrt((predicted - tnext).squaredNorm() / double(tnext.size()));
  const double scale = std::sqrt((tnext - ts).squaredNorm() / double(tnext.size()));
  MESSAGE("relative prediction error " << error / scale);
  CHECK(error < 0.1 * scale);
}

TEST_CASE("Skill dynamics restricted to chosen dimensions sees and predicts only those") {
  Rng rng(12);
  auto config = small_config(5, 3, {8});
  config.input_dimensions = {0, 1};
  config.predicted_dimensions = {1, 3};
  SkillDynamics<float> dynamics(config, rng);
  CHECK(dynamics.network().inputs() == 2 + 3);
  CHECK(dynamics.head().target_dim() == 2);
  roel::Matrix obs = uniform_matrix<float>(rng, 5, 4);
  roel::Matrix next = obs + uniform_matrix<float>(rng, 5, 4, -0.1, 0.1);
  const roel::Matrix z = DiscreteUniformPrior(3).sample(rng, 4);
  const roel::Vector before = dynamics.log_prob(obs, next, z);
  const roel::Matrix predicted = dynamics.predict_next(obs, z);
  CHECK(predicted.rows() == 2);
  // Changing an entry the dynamics neither sees nor predicts changes nothing.
  obs.row(4).array() += 3.0f;
  next.row(4).array() -= 2.0f;
  CHECK((dynamics.log_prob(obs, next, z) - before).cwiseAbs().maxCoeff() == 0.0f);
  // Changing a predicted-but-unseen entry of s' changes the likelihood.
  next(3, 0) += 0.5f;
  CHECK(dynamics.log_prob(obs, next, z)(0) != before(0));
}

TEST_CASE("Skill dynamics training moves the moving statistics; inference leaves them frozen") {
  Rng rng(13);
  SkillDynamics<float> dynamics(small_config(2, 2, {8}), rng);
  const roel::Matrix obs = uniform_matrix<float>(rng, 2, 64, 2.0, 4.0);
  const roel::Matrix next = obs + uniform_matrix<float>(rng, 2, 64, 0.0, 1.0);
  const roel::Matrix z = DiscreteUniformPrior(2).sample(rng, 64);
  dynamics.log_prob(obs, next, z);
  CHECK(dynamics.input_normalizer().mean().isZero());
  dynamics.train(obs, next, z, 1, rng);
  CHECK(dynamics.input_normalizer().mean()(0) == doctest::Approx(0.01 * obs.row(0).mean()).epsilon(1e-4));
  CHECK(dynamics.target_normalizer().mean()(1) == doctest::Approx(0.01 * (next - obs).row(1).mean()).epsilon(1e-4));
  CHECK(dynamics.optimizer().steps() == 1);
}

TEST_CASE("Skill dynamics save and load round-trip weights, statistics and optimizer state") {
  Rng rng(14);
  const auto config = small_config(3, 2, {8, 8});
  SkillDynamics<float> dynamics(config, rng);
  const Transitions t = random_transitions(rng, 3, 2, 32);
  dynamics.train(t.observations, t.next_observations, t.skills, 5, rng);
  const auto path = std::filesystem::temp_directory_path() /
                    ("roel_test_skill_dynamics_" + std::to_string(::getpid()) + ".safetensors");
  dynamics.save(path);
  Rng other(99);
  SkillDynamics<float> loaded(config, other);
  loaded.load(path);
  CHECK(loaded.network().parameters() == dynamics.network().parameters());
  CHECK(loaded.input_normalizer().variance() == dynamics.input_normalizer().variance());
  CHECK(loaded.target_normalizer().mean() == dynamics.target_normalizer().mean());
  CHECK(loaded.optimizer().steps() == 5);
  CHECK(loaded.optimizer().second_moment() == dynamics.optimizer().second_moment());
  SkillDynamics<float> wrong(small_config(3, 2, {8, 9}), other);
  CHECK_THROWS_WITH_AS(wrong.load(path), doctest::Contains("shape"), roel::Error);
  std::filesystem::remove(path);
}

TEST_CASE("Skill dynamics refuses a negative variance or step count, naming file and key, and changes nothing") {
  Rng rng(7);
  SkillDynamics<float> dynamics(small_config(3, 2, {4}), rng);
  roel::io::TensorFile good;
  dynamics.save(good, "sd");
  // A good input mean before a bad target variance: the mean must not be committed.
  roel::io::TensorFile bad = good;
  for (auto& t : bad.tensors) {
    if (t.name == "sd.input_normalizer.mean") t.data.assign(t.data.size(), 5.0f);
    if (t.name == "sd.target_normalizer.variance") t.data[0] = -1.0f;
  }
  CHECK_THROWS_WITH_AS(dynamics.load(bad, "sd", "dyn.safetensors"),
                       "dyn.safetensors: key 'sd.target_normalizer.variance' = -1: expected non-negative variances",
                       roel::Error);
  CHECK(dynamics.input_normalizer().mean().isZero());
  CHECK(dynamics.target_normalizer().variance().isOnes());
  // A negative Adam step count would make the bias correction 1 − β^0 = 0.
  for (const std::string steps : {"-1", "-1 junk", "3 junk", " 3", "", "99999999999999999999"}) {
    roel::io::TensorFile file = good;
    file.metadata["sd.optimizer.steps"] = steps;
    CHECK_THROWS_WITH_AS(
        dynamics.load(file, "sd", "dyn.safetensors"),
        ("dyn.safetensors: key 'sd.optimizer.steps' = " + steps + ": expected a non-negative integer").c_str(),
        roel::Error);
  }
  CHECK(dynamics.optimizer().steps() == 0);
  // The same file without the bad variance loads the mean: the checks above refused, not ignored.
  for (auto& t : bad.tensors)
    if (t.name == "sd.target_normalizer.variance") t.data[0] = 1.0f;
  bad.metadata["sd.optimizer.steps"] = "12";
  dynamics.load(bad, "sd", "dyn.safetensors");
  CHECK(dynamics.input_normalizer().mean()(0) == 5.0f);
  CHECK(dynamics.optimizer().steps() == 12);
}

// ---------------------------------------------------------------------------------------------
// The reward kernel (eq. 3)

TEST_CASE("Reward kernel equals the naive implementation for enumerated one-hot skills") {
  for (auto variance : {MixtureVariance::fixed_unit, MixtureVariance::learned}) {
    Rng rng(15);
    auto config = small_config(6, 5, {32, 32}, variance);
    config.input_dimensions = {0, 1, 2, 4};
    const auto dynamics = random_dynamics<float>(config, rng);
    const Transitions t = random_transitions(rng, 6, 5, 37);
    roel::Vector fast(37), naive(37);
    roel::dads::DadsRewardWorkspace<float> ws;
    roel::dads::dads_reward(dynamics, t.observations, t.next_observations, t.skills, fast, ws);
    roel::dads::naive::dads_reward(dynamics, t.observations, t.next_observations, t.skills, nullptr, naive);
    CHECK((fast - naive).cwiseAbs().maxCoeff() < 1e-5f);
    CHECK(naive.maxCoeff() - naive.minCoeff() > 0.1f);  // the rewards are not all alike
  }
}

namespace {
/// Eq. 3 from scratch, in double, sharing nothing with the library's code paths: its own
/// standardization from the normalizers' statistics, its own loops for the MLP forward (ReLU
/// hidden layers, linear head) and the mixture density (explicit_mixture_log_prob), and the
/// sum over every other one-hot skill:
///   r = log q(Δ|s,z) − log( (1 + Σ_{z'≠z} q(Δ|s,z')/q(Δ|s,z)) / D ), each ratio's log clipped at ±50.
double reward_from_scratch(const SkillDynamics<float>& dynamics, const VecD& s, const VecD& s_next, int skill) {
  const auto& config = dynamics.config();
  const int D = config.skill_dim;
  auto standardize = [](const roel::nn::Normalizer<float>& n, const VecD& x) {
    VecD y(x.size());
    for (Eigen::Index i = 0; i < x.size(); ++i)
      y(i) = (x(i) - n.mean()(i)) / std::sqrt(double(n.variance()(i)) + n.options().epsilon);
    return y;
  };
  VecD state(config.input_width()), delta(config.target_width());
  for (int i = 0; i < config.input_width(); ++i)
    state(i) = s(config.input_dimensions.empty() ? i : config.input_dimensions[std::size_t(i)]);
  for (int i = 0; i < config.target_width(); ++i) {
    const int k = config.predicted_dimensions.empty() ? i : config.predicted_dimensions[std::size_t(i)];
    delta(i) = s_next(k) - s(k);
  }
  state = standardize(dynamics.input_normalizer(), state);
  delta = standardize(dynamics.target_normalizer(), delta);
  const auto& net = dynamics.network();
  MixtureGaussianHead<double> head(dynamics.head().components(), dynamics.head().target_dim(),
                                   dynamics.head().variance(), dynamics.head().std_min(), dynamics.head().std_max());
  auto log_q = [&](int z) {
    VecD x(state.size() + D);
    x << state, VecD::Zero(D);
    x(state.size() + z) = 1.0;
    for (int l = 0; l < net.layer_count(); ++l) {
      const auto W = net.weight(l);
      const auto b = net.bias(l);
      VecD y(W.rows());
      for (Eigen::Index r = 0; r < W.rows(); ++r) {
        double sum = b(r);
        for (Eigen::Index c = 0; c < W.cols(); ++c) sum += double(W(r, c)) * x(c);
        y(r) = l + 1 < net.layer_count() ? std::max(sum, 0.0) : sum;
      }
      x = y;
    }
    return explicit_mixture_log_prob(head, x, delta);
  };
  const double own = log_q(skill);
  double ratio_sum = 1.0;
  for (int z = 0; z < D; ++z)
    if (z != skill) ratio_sum += std::exp(std::clamp(log_q(z) - own, -50.0, 50.0));
  return std::log(double(D)) - std::log(ratio_sum);
}
}  // namespace

TEST_CASE("Reward kernel equals eq. 3 computed from scratch: own standardization, MLP loops and mixture density") {
  for (auto variance : {MixtureVariance::fixed_unit, MixtureVariance::learned}) {
    CAPTURE(static_cast<int>(variance));
    Rng rng(31);
    auto config = small_config(6, 5, {24, 16}, variance);
    config.input_dimensions = {0, 2, 3, 5};
    config.predicted_dimensions = {0, 1, 3};
    const auto dynamics = random_dynamics<float>(config, rng);
    const Transitions t = random_transitions(rng, 6, 5, 23);
    roel::Vector fast(23);
    roel::dads::DadsRewardWorkspace<float> ws;
    roel::dads::dads_reward(dynamics, t.observations, t.next_observations, t.skills, fast, ws);
    double spread_min = 1e9, spread_max = -1e9;
    for (Eigen::Index i = 0; i < 23; ++i) {
      CAPTURE(i);
      Eigen::Index skill = 0;
      t.skills.col(i).maxCoeff(&skill);
      const double oracle = reward_from_scratch(dynamics, t.observations.col(i).cast<double>(),
                                                t.next_observations.col(i).cast<double>(), int(skill));
      CHECK(double(fast(i)) == doctest::Approx(oracle).epsilon(1e-4).scale(1.0));
      spread_min = std::min(spread_min, oracle);
      spread_max = std::max(spread_max, oracle);
    }
    CHECK(spread_max - spread_min > 0.1);  // rewards that differ: the comparison has teeth
  }
}

TEST_CASE("Reward kernel equals the naive implementation for continuous skills") {
  Rng rng(16);
  auto config = small_config(4, 3, {32, 32});
  const auto dynamics = random_dynamics<float>(config, rng);
  const ContinuousUniformPrior prior(3);
  const roel::Matrix obs = uniform_matrix<float>(rng, 4, 29);
  const roel::Matrix next = obs + uniform_matrix<float>(rng, 4, 29, -0.3, 0.3);
  const roel::Matrix z = prior.sample(rng, 29);
  const roel::Matrix alternatives = prior.sample(rng, 100 * 29);
  roel::Vector fast(29), naive(29);
  roel::dads::DadsRewardWorkspace<float> ws;
  roel::dads::dads_reward(dynamics, obs, next, z, alternatives, fast, ws);
  roel::dads::naive::dads_reward(dynamics, obs, next, z, &alternatives, naive);
  CHECK((fast - naive).cwiseAbs().maxCoeff() < 1e-5f);
}

TEST_CASE("Reward kernel gives the same rewards for any chunk size") {
  Rng rng(17);
  const auto dynamics = random_dynamics<double>(small_config(3, 4, {16}), rng);
  const MatD obs = uniform_matrix<double>(rng, 3, 23);
  const MatD next = obs + uniform_matrix<double>(rng, 3, 23, -0.3, 0.3);
  const MatD z = DiscreteUniformPrior(4).sample_as<double>(rng, 23);
  VecD naive(23);
  roel::dads::naive::dads_reward(dynamics, obs, next, z, nullptr, naive);
  for (Eigen::Index chunk : {1, 5, 23, 46, 50, 1000}) {
    roel::dads::DadsRewardWorkspace<double> ws;
    ws.chunk_columns = chunk;
    VecD fast(23);
    roel::dads::dads_reward(dynamics, obs, next, z, fast, ws);
    CHECK((fast - naive).cwiseAbs().maxCoeff() < 1e-12);
  }
}

TEST_CASE("Rewards never exceed log(L+1)") {
  Rng rng(18);
  const auto dynamics = random_dynamics<float>(small_config(4, 6, {32}), rng);
  const Transitions t = random_transitions(rng, 4, 6, 200);
  roel::Vector r(200);
  roel::dads::DadsRewardWorkspace<float> ws;
  roel::dads::dads_reward(dynamics, t.observations, t.next_observations, t.skills, r, ws);
  CHECK(r.maxCoeff() <= std::log(6.0f) + 1e-6f);
  CHECK(r.minCoeff() >= -50.0f - std::log(6.0f));
}

TEST_CASE("Rewards approach log(L+1) when the dynamics separates skills perfectly") {
  // Each skill moves the state far from where the others do (W_z scaled up), and the observed
  // s' is what the true skill predicts: q(s'|s,z_i) ≪ q(s'|s,z) for every alternative.
  Rng rng(19);
  auto config = small_config(2, 5, {32});
  config.prediction = roel::dads::PredictionMean::modal;
  auto dynamics = random_dynamics<float>(config, rng);
  dynamics.target_normalizer().set_statistics(roel::Vector::Zero(2), roel::Vector::Ones(2));
  dynamics.network().weight(0).rightCols(5) *= 200.0f;
  dynamics.network().bias(1).head(4) << 20.0f, 0.0f, 0.0f, 0.0f;  // one dominant expert
  const roel::Matrix obs = uniform_matrix<float>(rng, 2, 50);
  const roel::Matrix z = DiscreteUniformPrior(5).sample(rng, 50);
  const roel::Matrix next = dynamics.predict_next(obs, z);
  roel::Vector r(50);
  roel::dads::DadsRewardWorkspace<float> ws;
  roel::dads::dads_reward(dynamics, obs, next, z, r, ws);
  CHECK(r.minCoeff() > std::log(5.0f) - 1e-3f);
}

TEST_CASE("Rewards are zero when every skill predicts the same distribution") {
  Rng rng(20);
  auto dynamics = random_dynamics<float>(small_config(3, 5, {32, 32}), rng);
  dynamics.network().weight(0).rightCols(5).setZero();  // q no longer depends on z
  const Transitions t = random_transitions(rng, 3, 5, 40);
  roel::Vector r(40);
  roel::dads::DadsRewardWorkspace<float> ws;
  roel::dads::dads_reward(dynamics, t.observations, t.next_observations, t.skills, r, ws);
  CHECK(r.cwiseAbs().maxCoeff() < 1e-6f);
  // The same with sampled continuous-style alternatives.
  const roel::Matrix alternatives = DiscreteUniformPrior(5).sample(rng, 10 * 40);
  roel::dads::dads_reward(dynamics, t.observations, t.next_observations, t.skills, alternatives, r, ws);
  CHECK(r.cwiseAbs().maxCoeff() < 1e-6f);
}

TEST_CASE("Reward kernel reuses its workspace without reallocating at a fixed size") {
  Rng rng(21);
  const auto dynamics = random_dynamics<float>(small_config(4, 5, {16, 16}), rng);
  const Transitions t = random_transitions(rng, 4, 5, 64);
  roel::Vector r(64);
  roel::dads::DadsRewardWorkspace<float> ws;
  ws.chunk_columns = 128;
  roel::dads::dads_reward(dynamics, t.observations, t.next_observations, t.skills, r, ws);
  // Where each of the workspace's buffers lives.
  const auto buffers = [&ws] {
    std::vector<const float*> at{ws.states.data(),
                                 ws.targets.data(),
                                 ws.state_part.data(),
                                 ws.log_probs.data(),
                                 ws.true_log_probs.data(),
                                 ws.lanes[0].mixture.terms.data(),
                                 ws.lanes[0].mixture.joint_max.data()};
    for (const auto& m : ws.lanes[0].layers) at.push_back(m.data());
    return at;
  };
  const std::vector<const float*> before = buffers();
  roel::dads::dads_reward(dynamics, t.observations, t.next_observations, t.skills, r, ws);
  const std::vector<const float*> after = buffers();
  CHECK(before == after);
}

TEST_CASE("Reward kernel gives the same bits on 1, 2 and 3 lanes") {
  // Chunks are tasks on the job's lanes (exec/lanes.hpp); the chunking depends only on sizes.
  Rng rng(23);
  const auto dynamics = random_dynamics<float>(small_config(4, 6, {32, 32}), rng);
  const Transitions t = random_transitions(rng, 4, 6, 100);
  const roel::Matrix alternatives = ContinuousUniformPrior(6).sample(rng, 7 * 100);
  auto rewards = [&](std::size_t lanes, bool enumerate) {
    roel::exec::LanePool pool(lanes);
    const roel::exec::LaneScope scope(&pool);
    roel::dads::DadsRewardWorkspace<float> ws;
    ws.chunk_columns = 64;  // 100 transitions in blocks of 64: 2 blocks × several chunks each
    roel::Vector r(100);
    if (enumerate)
      roel::dads::dads_reward(dynamics, t.observations, t.next_observations, t.skills, r, ws);
    else
      roel::dads::dads_reward(dynamics, t.observations, t.next_observations, t.skills, alternatives, r, ws);
    return r;
  };
  for (const bool enumerate : {true, false}) {
    const roel::Vector one = rewards(1, enumerate);
    CHECK(one.allFinite());
    CHECK((rewards(2, enumerate).array() == one.array()).all());
    CHECK((rewards(3, enumerate).array() == one.array()).all());
  }
}

TEST_CASE("Reward kernel refuses to enumerate skills that are not one-hot") {
  Rng rng(22);
  const auto dynamics = random_dynamics<float>(small_config(2, 3, {8}), rng);
  const roel::Matrix obs = uniform_matrix<float>(rng, 2, 4);
  const roel::Matrix z = ContinuousUniformPrior(3).sample(rng, 4);
  roel::Vector r(4);
  roel::dads::DadsRewardWorkspace<float> ws;
  CHECK_THROWS_WITH_AS(roel::dads::dads_reward(dynamics, obs, obs, z, r, ws), doctest::Contains("one-hot"),
                       roel::Error);
  roel::Vector short_rewards(3);
  CHECK_THROWS_AS(roel::dads::dads_reward(dynamics, obs, obs, one_hot<float>({0, 1, 2, 0}, 3), short_rewards, ws),
                  roel::Error);
}

TEST_CASE("Reward from a prior enumerates a discrete prior and samples a continuous one reproducibly") {
  Rng rng(23);
  const auto dynamics = random_dynamics<float>(small_config(3, 4, {16}), rng);
  const Transitions t = random_transitions(rng, 3, 4, 16);
  roel::dads::DadsRewardWorkspace<float> ws;
  roel::Vector enumerated(16), direct(16);
  Rng unused(0);
  roel::dads::dads_reward(dynamics, DiscreteUniformPrior(4), t.observations, t.next_observations, t.skills, 0, unused,
                          enumerated, ws);
  roel::dads::dads_reward(dynamics, t.observations, t.next_observations, t.skills, direct, ws);
  CHECK(enumerated == direct);
  const ContinuousUniformPrior continuous(4);
  const roel::Matrix z = continuous.sample(rng, 16);
  roel::Vector a(16), b(16);
  Rng s1(5), s2(5);
  roel::dads::dads_reward(dynamics, continuous, t.observations, t.next_observations, z, 50, s1, a, ws);
  roel::dads::dads_reward(dynamics, continuous, t.observations, t.next_observations, z, 50, s2, b, ws);
  CHECK(a == b);
  CHECK_THROWS_AS(roel::dads::dads_reward(dynamics, continuous, t.observations, t.next_observations, z, 0, s1, a, ws),
                  roel::Error);
}

TEST_CASE("Rewards clip each alternative's log-ratio at 50 when the true skill is far less likely") {
  // s' is what skill 0 predicts while the transition is labelled with skill 1: ℓ_0 − ℓ ≫ 50, so
  // that alternative contributes exactly e^50 and r = log D − log(1 + e^50 + the rest).
  Rng rng(24);
  auto config = small_config(2, 3, {32});
  config.prediction = roel::dads::PredictionMean::modal;
  auto dynamics = random_dynamics<float>(config, rng);
  dynamics.target_normalizer().set_statistics(roel::Vector::Zero(2), roel::Vector::Ones(2));
  dynamics.network().weight(0).rightCols(3) *= 200.0f;
  dynamics.network().bias(1).head(4) << 20.0f, 0.0f, 0.0f, 0.0f;
  const roel::Matrix obs = uniform_matrix<float>(rng, 2, 8);
  const roel::Matrix next = dynamics.predict_next(obs, one_hot<float>(std::vector<int>(8, 0), 3));
  const roel::Matrix labelled = one_hot<float>(std::vector<int>(8, 1), 3);
  roel::Vector fast(8), naive(8);
  roel::dads::DadsRewardWorkspace<float> ws;
  roel::dads::dads_reward(dynamics, obs, next, labelled, fast, ws);
  roel::dads::naive::dads_reward(dynamics, obs, next, labelled, nullptr, naive);
  const float floor = std::log(3.0f) - std::log(1.0f + 2.0f * std::exp(50.0f));
  CHECK(fast.minCoeff() >= floor - 1e-4f);
  CHECK(fast.maxCoeff() < std::log(3.0f) - 49.0f);  // the clipped term dominates
  CHECK((fast - naive).cwiseAbs().maxCoeff() < 1e-4f);
}

TEST_CASE("Skill dynamics log_prob standardizes input and target with the moving statistics") {
  Rng rng(25);
  const auto dynamics = random_dynamics<double>(small_config(3, 2, {8}), rng);
  const MatD obs = uniform_matrix<double>(rng, 3, 5);
  const MatD next = obs + uniform_matrix<double>(rng, 3, 5, -0.2, 0.2);
  const MatD z = uniform_matrix<double>(rng, 2, 5);
  const auto& in = dynamics.input_normalizer();
  const auto& out = dynamics.target_normalizer();
  MatD input(5, 5);
  for (int i = 0; i < 3; ++i)
    input.row(i) = ((obs.row(i).array() - in.mean()(i)) / std::sqrt(in.variance()(i) + 1e-3)).matrix();
  input.bottomRows(2) = z;
  MatD target(3, 5);
  for (int i = 0; i < 3; ++i)
    target.row(i) = (((next - obs).row(i).array() - out.mean()(i)) / std::sqrt(out.variance()(i) + 1e-3)).matrix();
  roel::nn::Mlp<double>::Workspace mlp_ws;
  const MatD head = dynamics.network().forward(input, mlp_ws);
  const VecD lp = dynamics.log_prob(obs, next, z);
  for (int j = 0; j < 5; ++j)
    CHECK(lp(j) ==
          doctest::Approx(explicit_mixture_log_prob(dynamics.head(), head.col(j), target.col(j))).epsilon(1e-10));
}

TEST_CASE("DadsReward relabels a SAC batch with eq. 3 from the current skill dynamics") {
  Rng rng(26);
  auto dynamics = random_dynamics<float>(small_config(3, 4, {16}), rng);
  const Transitions t = random_transitions(rng, 3, 4, 12);
  roel::rl::TransitionBatch batch(3, 4, 2, 12);
  batch.observations = t.observations;
  batch.next_observations = t.next_observations;
  batch.skills = t.skills;
  batch.rewards.setConstant(7.0f);  // stored extrinsic rewards are ignored
  roel::dads::DadsReward<SkillDynamics<float>, DiscreteUniformPrior> reward(dynamics, DiscreteUniformPrior(4), 0,
                                                                            Rng(1));
  roel::Vector relabelled(12), expected(12);
  reward.relabel(batch, relabelled);
  roel::dads::DadsRewardWorkspace<float> ws;
  roel::dads::dads_reward(dynamics, t.observations, t.next_observations, t.skills, expected, ws);
  CHECK(relabelled == expected);
  // It reads the dynamics as it is now: a changed network changes the rewards.
  dynamics.network().weight(0).rightCols(4).setZero();
  reward.relabel(batch, relabelled);
  CHECK(relabelled.cwiseAbs().maxCoeff() < 1e-6f);
  using Continuous = roel::dads::DadsReward<SkillDynamics<float>, ContinuousUniformPrior>;
  CHECK_THROWS_AS(Continuous(dynamics, ContinuousUniformPrior(4), 0, Rng(1)), roel::Error);
  CHECK_THROWS_AS(Continuous(dynamics, ContinuousUniformPrior(3), 10, Rng(1)), roel::Error);
}

namespace {
/// Whether this build's fp32 GEMM gives a column the same bits wherever it sits in the right
/// factor: Eigen's kernel and OpenBLAS's AVX-512 one do; OpenBLAS's Haswell kernel (the
/// OPENBLAS_CORETYPE=Haswell of some machines) rounds a column's last bit by its position.
bool gemm_columns_position_independent() {
  Rng rng(5);
  const roel::Matrix w = uniform_matrix<float>(rng, 64, 64, -1.0f, 1.0f);
  const roel::Matrix x = uniform_matrix<float>(rng, 64, 301, -1.0f, 1.0f);
  const roel::Matrix a = w * x.rightCols(300), b = w * x.leftCols(300);  // column j of x at j−1 and j
  return a.leftCols(299) == b.rightCols(299);
}
}  // namespace

TEST_CASE("DadsReward that scored the replay buffer relabels sampled batches with the same bits") {
  // The paper's sizes where they matter for the kernel's chunking: 20 one-hot skills, a buffer
  // of several chunks (1,500 transitions), batches of 256 sampled from it. Same bits where the
  // GEMM's are independent of a column's position; else (OpenBLAS's Haswell kernel) the
  // transitions sit at other columns in the two computations, so only last bits may differ.
  const bool bitwise = gemm_columns_position_independent();
  MESSAGE("GEMM columns position-independent: ", bitwise);
  Rng rng(27);
  auto dynamics = random_dynamics<float>(small_config(6, 20, {64, 64}), rng);
  roel::rl::ReplayBuffer buffer(2000, 6, 20, 2);
  DiscreteUniformPrior prior(20);
  roel::Vector skill(20), action(2);
  for (int i = 0; i < 1500; ++i) {
    prior.sample(rng, skill);
    const roel::Vector s = uniform_matrix<float>(rng, 6, 1, -1.0f, 1.0f).col(0);
    const roel::Vector s2 = s + 0.1f * uniform_matrix<float>(rng, 6, 1, -1.0f, 1.0f).col(0);
    action.setZero();
    buffer.add(s, skill, action, 0.0f, s2, false);
  }
  roel::dads::DadsReward<SkillDynamics<float>, DiscreteUniformPrior> per_batch(dynamics, prior, 0, Rng(1));
  roel::dads::DadsReward<SkillDynamics<float>, DiscreteUniformPrior> scored(dynamics, prior, 0, Rng(1));
  scored.score_buffer(buffer.storage(), buffer.size());
  auto batch = buffer.make_batch(256);
  roel::Vector a(256), b(256);
  for (int round = 0; round < 3; ++round) {
    buffer.sample(rng, batch);
    per_batch.relabel(batch, a);
    scored.relabel(batch, b);
    if (bitwise)
      CHECK(a == b);
    else
      CHECK((a - b).cwiseAbs().maxCoeff() <= 1e-5f);
  }
  // After forget_buffer_scores the batch is computed again from the dynamics as it is now.
  scored.forget_buffer_scores();
  dynamics.network().weight(0).rightCols(20).setZero();
  scored.relabel(batch, b);
  CHECK(b.cwiseAbs().maxCoeff() < 1e-6f);
  CHECK(a.cwiseAbs().maxCoeff() > 1e-3f);
}
