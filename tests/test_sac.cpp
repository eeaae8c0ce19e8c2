// Soft Actor-Critic: the Pendulum environment, the tanh-Gaussian head, the replay buffer, the
// reward policy, SAC's losses (gradients against central finite differences in double), TD
// targets with termination vs truncation, checkpoints, and learning Pendulum swing-up.
#include <doctest/doctest.h>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <numbers>
#include <vector>

#include <roel/envs/pendulum.hpp>
#include <roel/envs/point_mass.hpp>
#include <roel/nn/tanh_gaussian.hpp>
#include <roel/rl/replay_buffer.hpp>
#include <roel/rl/reward.hpp>
#include <roel/rl/sac.hpp>
#include <roel/rl/sac_learner.hpp>

namespace {

using roel::Matrix;
using roel::Rng;
using roel::Vector;
using roel::envs::Pendulum;
using roel::rl::ReplayBuffer;
using roel::rl::SacLosses;
using roel::rl::TransitionBatch;
using MatD = roel::MatrixT<double>;
using VecD = roel::VectorT<double>;
using RowD = roel::nn::RowVectorT<double>;
using NetD = roel::nn::Mlp<double>;

/// Largest |analytic − numeric| / max(1, |numeric|) over every parameter of `net`, with the
/// numeric gradient from central differences of `loss` (h = 1e-6, double).
double max_gradient_error(NetD& net, const VecD& analytic, const std::function<double()>& loss) {
  REQUIRE(analytic.size() == net.parameter_count());
  double worst = 0.0;
  const double h = 1e-6;
  for (Eigen::Index i = 0; i < net.parameter_count(); ++i) {
    const double saved = net.parameters()[i];
    net.parameters()[i] = saved + h;
    const double up = loss();
    net.parameters()[i] = saved - h;
    const double down = loss();
    net.parameters()[i] = saved;
    const double numeric = (up - down) / (2 * h);
    worst = std::max(worst, std::abs(analytic[i] - numeric) / std::max(1.0, std::abs(numeric)));
  }
  return worst;
}

/// Small double networks for gradient checks: policy input 5 (obs 3 + skill 2), action 2.
struct SmallSac {
  static constexpr int policy_in = 5, action_dim = 2, batch = 7;
  Rng rng{11};
  NetD actor{{policy_in, {8, 6}, 2 * action_dim}, roel::nn::Init::glorot_uniform, rng};
  NetD q1{{policy_in + action_dim, {8, 6}, 1}, roel::nn::Init::glorot_uniform, rng};
  NetD q2{{policy_in + action_dim, {8, 6}, 1}, roel::nn::Init::glorot_uniform, rng};
  MatD policy_input = MatD::Random(policy_in, batch);
  MatD critic_input = MatD::Random(policy_in + action_dim, batch);
  MatD noise = MatD::Zero(action_dim, batch);
  SmallSac() {
    for (Eigen::Index j = 0; j < noise.cols(); ++j)
      for (Eigen::Index i = 0; i < noise.rows(); ++i) noise(i, j) = rng.normal();
    // Non-zero biases so the minimum of the twin critics is not always the same one.
    q1.bias(2).setConstant(0.3);
    q2.bias(2).setConstant(0.25);
  }
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// Pendulum

TEST_CASE("Pendulum step follows gym's Pendulum-v1 dynamics and cost") {
  Pendulum env;
  env.set_state(2.5, -3.0);
  Vector action(1);
  action << 0.4f;  // torque 0.8
  const auto result = env.step(action);
  const double u = 0.8;
  const double cost = 2.5 * 2.5 + 0.1 * 9.0 + 0.001 * u * u;
  double velocity = -3.0 + (3.0 * 10.0 / 2.0 * std::sin(2.5) + 3.0 * u) * 0.05;
  const double angle = 2.5 + velocity * 0.05;
  CHECK(result.reward == doctest::Approx(-cost).epsilon(1e-6));
  CHECK(env.angular_velocity() == doctest::Approx(velocity));
  CHECK(env.angle() == doctest::Approx(angle));
  CHECK(env.observation()[0] == doctest::Approx(std::cos(angle)).epsilon(1e-6));
  CHECK(env.observation()[1] == doctest::Approx(std::sin(angle)).epsilon(1e-6));
  CHECK(env.observation()[2] == doctest::Approx(velocity).epsilon(1e-6));
  CHECK_FALSE(result.terminated);
  CHECK_FALSE(result.truncated);
}

TEST_CASE("Pendulum clips torque to ±2, speed to ±8, and wraps the angle in the cost") {
  Pendulum env;
  env.set_state(3.0 * std::numbers::pi, 7.9);  // normalized angle π−… → cost uses −π..π
  Vector action(1);
  action << 5.0f;  // clipped to torque 2
  const auto result = env.step(action);
  const double theta = Pendulum::normalized_angle(3.0 * std::numbers::pi);
  CHECK(std::abs(theta) == doctest::Approx(std::numbers::pi));
  CHECK(result.reward == doctest::Approx(-(theta * theta + 0.1 * 7.9 * 7.9 + 0.001 * 4.0)).epsilon(1e-6));
  CHECK(env.angular_velocity() == doctest::Approx(8.0));
}

TEST_CASE("Pendulum truncates after 200 steps, never terminates, and restarts in range") {
  Pendulum env;
  Rng rng(3);
  for (int episode = 0; episode < 20; ++episode) {
    env.reset(rng);
    CHECK(std::abs(env.angle()) <= std::numbers::pi);
    CHECK(std::abs(env.angular_velocity()) <= 1.0);
    Vector action = Vector::Zero(1);
    for (int t = 1; t <= 200; ++t) {
      const auto r = env.step(action);
      CHECK_FALSE(r.terminated);
      if (r.truncated != (t == 200)) FAIL("truncation at the wrong step ", t);
    }
  }
}

TEST_CASE("Pendulum refuses a non-finite action") {
  Pendulum env;
  Vector action(1);
  action << std::numeric_limits<float>::quiet_NaN();
  CHECK_THROWS_AS(env.step(action), roel::Error);
  action << std::numeric_limits<float>::infinity();
  CHECK_THROWS_AS(env.step(action), roel::Error);
}

// ---------------------------------------------------------------------------------------------
// Tanh-Gaussian head

TEST_CASE("Tanh-Gaussian log-density integrates to 1 over (-1, 1) and matches the closed form") {
  for (auto [mu, log_sigma] : {std::pair{0.3, -0.5}, std::pair{-1.2, 0.4}, std::pair{0.0, -2.0}}) {
    const double sigma = std::exp(log_sigma);
    // Midpoint rule in u = atanh(a), a ∈ (−1, 1): ∫ p(a) da = ∫ p(tanh u)·(1 − tanh² u) du.
    // Integrating in a directly needs a grid that resolves the tanh pile-up at ±1, so the
    // grid is uniform in u and the Jacobian is taken exactly from the closed form.
    const int n = 40000;
    const double lo = mu - 12 * sigma, hi = mu + 12 * sigma, du = (hi - lo) / n;
    MatD mean = MatD::Constant(1, n, mu), log_std = MatD::Constant(1, n, log_sigma), u(1, n);
    for (int i = 0; i < n; ++i) u(0, i) = lo + (i + 0.5) * du;
    const RowD log_p = roel::nn::tanh_gaussian_log_probability<double>(mean, log_std, u);
    double integral = 0.0, worst = 0.0;
    for (int i = 0; i < n; ++i) {
      const double a = std::tanh(u(0, i));
      const double z = (u(0, i) - mu) / sigma;
      // Closed form: N(atanh a; μ, σ) / (1 − a²).
      const double closed = std::exp(-0.5 * z * z) / (sigma * std::sqrt(2 * std::numbers::pi)) / (1 - a * a);
      // Where 1 − a² still has its digits in double (|a| < 0.999): the comparison is exact there.
      if (std::abs(a) < 0.999 && closed > 1e-200)
        worst = std::max(worst, std::abs(log_p(0, i) - std::log(closed)) / std::max(1.0, std::abs(std::log(closed))));
      integral += std::exp(log_p(0, i)) * (1 - a * a) * du;
    }
    CHECK(integral == doctest::Approx(1.0).epsilon(1e-6));
    CHECK(worst < 1e-9);
  }
  // And in a itself, on a plain uniform grid, where the density is smooth (σ small, μ central).
  {
    const double mu = 0.2, log_sigma = -1.0;
    const int n = 200000;
    MatD mean = MatD::Constant(1, n, mu), log_std = MatD::Constant(1, n, log_sigma), u(1, n);
    const double da = 2.0 / n;
    for (int i = 0; i < n; ++i) u(0, i) = std::atanh(-1.0 + (i + 0.5) * da);
    const RowD log_p = roel::nn::tanh_gaussian_log_probability<double>(mean, log_std, u);
    CHECK(log_p.array().exp().sum() * da == doctest::Approx(1.0).epsilon(1e-6));
  }
}

TEST_CASE("Tanh-Gaussian forward samples a = tanh(mu + sigma*eps), clips log-std, stays finite") {
  roel::nn::TanhGaussian<float> head(2);
  Matrix out(4, 3);
  out << 0.5f, -1.0f, 30.0f,  // mean of action 0
      0.0f, 2.0f, -30.0f,     // mean of action 1
      -1.0f, 5.0f, -25.0f,    // raw log-std 0 (5 → 2, −25 → −20)
      0.5f, 0.0f, 1.0f;       // raw log-std 1
  Matrix eps(2, 3);
  eps << 1.0f, -0.5f, 0.2f, 0.3f, 0.0f, -1.0f;
  head.forward(out, eps);
  CHECK(head.log_std()(0, 1) == 2.0f);
  CHECK(head.log_std()(0, 2) == -20.0f);
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 2; ++i) {
      const float u = out(i, j) + std::exp(head.log_std()(i, j)) * eps(i, j);
      CHECK(head.actions()(i, j) == doctest::Approx(std::tanh(u)));
    }
  // |u| = 30: 1 − a² is 0 in float, the stable form still gives a finite log-density.
  CHECK(std::isfinite(head.log_probabilities()[2]));
  const Matrix mean = out.topRows(2), log_std = head.log_std();
  const auto reference = roel::nn::tanh_gaussian_log_probability<float>(mean, log_std, head.pre_tanh());
  CHECK(head.log_probabilities()[0] == doctest::Approx(reference[0]).epsilon(1e-5));
  CHECK(head.log_probabilities()[1] == doctest::Approx(reference[1]).epsilon(1e-5));
}

TEST_CASE("Tanh-Gaussian backward matches finite differences, with zero gradient where clipped") {
  roel::nn::TanhGaussian<double> head(2);
  Rng rng(5);
  const int n = 6;
  MatD out = MatD::Random(4, n);
  out(2, 1) = 4.0;    // above the log-std bound: clipped
  out(3, 4) = -23.0;  // below it: clipped
  MatD eps(2, n);
  roel::nn::TanhGaussian<double>::draw_noise(rng, eps);
  const MatD weight_a = MatD::Random(2, n);
  const RowD weight_logp = RowD::Random(n);
  // L = Σ w_a ⊙ a + Σ w_p ⊙ log π.
  auto loss = [&](const MatD& o) {
    head.forward(o, eps);
    return (weight_a.array() * head.actions().array()).sum() +
           (weight_logp.array() * head.log_probabilities().array()).sum();
  };
  loss(out);
  head.backward(weight_a, weight_logp);
  const MatD analytic = head.head_gradient();
  CHECK(analytic(2, 1) == 0.0);
  CHECK(analytic(3, 4) == 0.0);
  double worst = 0.0;
  for (Eigen::Index i = 0; i < out.size(); ++i) {
    MatD up = out, down = out;
    up(i) += 1e-6;
    down(i) -= 1e-6;
    const double numeric = (loss(up) - loss(down)) / 2e-6;
    worst = std::max(worst, std::abs(numeric - analytic(i)));
  }
  CHECK(worst < 1e-6);
}

// ---------------------------------------------------------------------------------------------
// Replay buffer and reward

TEST_CASE("Replay buffer is a ring: it fills, wraps over the oldest, and keeps its capacity") {
  ReplayBuffer buffer(4, 2, 1, 1);
  for (int t = 0; t < 6; ++t) {
    Vector s = Vector::Constant(2, float(t)), z = Vector::Constant(1, 10.0f + t), a = Vector::Constant(1, -float(t)),
           s2 = Vector::Constant(2, t + 0.5f);
    buffer.add(s, z, a, 100.0f + t, s2, t % 2 == 1);
    CHECK(buffer.size() == std::min(t + 1, 4));
  }
  CHECK(buffer.capacity() == 4);
  CHECK(buffer.added() == 6);
  // Slots 0, 1 were overwritten by transitions 4, 5; slots 2, 3 hold 2, 3.
  const auto& st = buffer.storage();
  CHECK(st.observations(0, 0) == 4.0f);
  CHECK(st.observations(0, 1) == 5.0f);
  CHECK(st.observations(0, 2) == 2.0f);
  CHECK(st.rewards[1] == 105.0f);
  CHECK(st.terminated[1] == 1.0f);
  CHECK(st.terminated[0] == 0.0f);
  Vector wrong(3);
  CHECK_THROWS_AS(buffer.add(wrong, Vector::Zero(1), Vector::Zero(1), 0.0f, wrong, false), roel::Error);
}

TEST_CASE("Replay buffer samples whole transitions uniformly from the filled part only") {
  ReplayBuffer buffer(100, 1, 0, 1);
  for (int t = 0; t < 10; ++t) {
    Vector s = Vector::Constant(1, float(t));
    buffer.add(s, Vector(0), Vector::Constant(1, 2.0f * t), float(3 * t), Vector::Constant(1, t + 1.0f), false);
  }
  auto batch = buffer.make_batch(5000);
  Rng rng(9);
  buffer.sample(rng, batch);
  std::vector<int> counts(10, 0);
  for (int j = 0; j < batch.size(); ++j) {
    const float s = batch.observations(0, j);
    REQUIRE(s >= 0.0f);
    REQUIRE(s <= 9.0f);
    // The fields of one column belong to one transition.
    CHECK(batch.actions(0, j) == 2.0f * s);
    CHECK(batch.rewards[j] == 3.0f * s);
    CHECK(batch.next_observations(0, j) == s + 1.0f);
    ++counts[static_cast<int>(s)];
  }
  // 500 expected per value; 5 σ ≈ 106.
  for (int c : counts) CHECK(std::abs(c - 500) < 110);
  // The same stream gives the same batch; sampling into a made batch keeps its storage.
  const float* data = batch.observations.data();
  Rng rng2(9);
  auto batch2 = buffer.make_batch(5000);
  buffer.sample(rng2, batch2);
  CHECK(batch2.observations == batch.observations);
  buffer.sample(rng, batch);
  CHECK(batch.observations.data() == data);
  ReplayBuffer empty(3, 1, 0, 1);
  auto b = empty.make_batch(2);
  CHECK_THROWS_AS(empty.sample(rng, b), roel::Error);
}

TEST_CASE("Replay buffer load refuses a ring position that its size and count do not give, and changes nothing") {
  ReplayBuffer buffer(4, 1, 0, 1);
  auto add = [](ReplayBuffer& b, float t) {
    b.add(Vector::Constant(1, t), Vector(0), Vector::Constant(1, t), t, Vector::Constant(1, t), false);
  };
  add(buffer, 1.0f);
  add(buffer, 2.0f);
  roel::io::TensorFile good;
  buffer.save(good, "replay");
  REQUIRE(good.metadata.at("replay.ring") == "2 2 2");
  // Not full, a ring writes at `size`: "2 3 2" would add at slot 3 and sample the unwritten slot 2.
  for (const std::string ring : {"2 3 2", "2 0 2", "2 2 5", "2 2 2 junk", "2 2 -2", "2 2 99999999999999999999"}) {
    CAPTURE(ring);
    roel::io::TensorFile file = good;
    file.metadata["replay.ring"] = ring;
    ReplayBuffer target(4, 1, 0, 1);
    add(target, 9.0f);
    CHECK_THROWS_WITH_AS(target.load(file, "replay", "replay.safetensors"),
                         doctest::Contains(("replay.safetensors: key 'replay.ring' = " + ring + ": expected").c_str()),
                         roel::Error);
    CHECK(target.size() == 1);
    CHECK(target.added() == 1);
  }
  // Full, the ring may stand anywhere: where the count puts it.
  for (int t = 3; t <= 5; ++t) add(buffer, float(t));
  roel::io::TensorFile full;
  buffer.save(full, "replay");
  REQUIRE(full.metadata.at("replay.ring") == "4 1 5");
  ReplayBuffer target(4, 1, 0, 1);
  target.load(full, "replay", "replay.safetensors");
  CHECK(target.size() == 4);
  full.metadata["replay.ring"] = "4 2 5";
  CHECK_THROWS_WITH_AS(target.load(full, "replay", "replay.safetensors"), doctest::Contains("'replay.ring' = 4 2 5"),
                       roel::Error);
}

TEST_CASE("ExtrinsicReward relabels a batch with its stored environment rewards") {
  TransitionBatch batch(2, 0, 1, 3);
  batch.rewards << 1.0f, -2.0f, 0.5f;
  Vector rewards = Vector::Zero(3);
  roel::rl::ExtrinsicReward{}.relabel(batch, rewards);
  CHECK(rewards == batch.rewards);
}

// ---------------------------------------------------------------------------------------------
// SAC losses (double) against finite differences

TEST_CASE("Critic loss gradient matches central finite differences for both critics") {
  SmallSac s;
  SacLosses<double> losses(SmallSac::action_dim);
  const RowD targets = RowD::Random(SmallSac::batch) * 2.0;
  VecD g1, g2, scratch1, scratch2;
  losses.critic_loss(s.q1, s.q2, s.critic_input, targets, g1, g2);
  auto loss = [&] { return losses.critic_loss(s.q1, s.q2, s.critic_input, targets, scratch1, scratch2); };
  CHECK(max_gradient_error(s.q1, g1, loss) < 1e-6);
  CHECK(max_gradient_error(s.q2, g2, loss) < 1e-6);
}

TEST_CASE("Actor loss gradient matches central finite differences (through the twin-critic minimum)") {
  SmallSac s;
  SacLosses<double> losses(SmallSac::action_dim);
  const double alpha = 0.2;
  VecD gradient, scratch;
  const double value = losses.actor_loss(s.actor, s.q1, s.q2, s.policy_input, s.noise, alpha, gradient);
  CHECK(std::isfinite(value));
  auto loss = [&] { return losses.actor_loss(s.actor, s.q1, s.q2, s.policy_input, s.noise, alpha, scratch); };
  CHECK(gradient.norm() > 1e-3);  // the check would pass trivially on a zero gradient
  CHECK(max_gradient_error(s.actor, gradient, loss) < 1e-6);
}

TEST_CASE("Actor loss passes no gradient through a clipped log-std") {
  SmallSac s;
  // Push every raw log-std far above 2: σ is then constant, so the log-std bias gets no gradient.
  s.actor.bias(2).tail(SmallSac::action_dim).setConstant(50.0);
  SacLosses<double> losses(SmallSac::action_dim);
  VecD gradient;
  losses.actor_loss(s.actor, s.q1, s.q2, s.policy_input, s.noise, 0.2, gradient);
  const auto g_bias = s.actor.bias_view(gradient.data(), 2);
  CHECK(g_bias.tail(SmallSac::action_dim).cwiseAbs().maxCoeff() == 0.0);
  CHECK(g_bias.head(SmallSac::action_dim).cwiseAbs().maxCoeff() > 0.0);
}

TEST_CASE("Alpha loss gradient matches central finite differences in log alpha") {
  const RowD log_p = RowD::Random(9) - RowD::Constant(9, 1.0);
  for (double log_alpha : {-2.3, 0.0, 0.7}) {
    double gradient = 0.0, unused = 0.0;
    SacLosses<double>::alpha_loss(log_alpha, log_p, -2.0, gradient);
    const double h = 1e-6;
    const double numeric = (SacLosses<double>::alpha_loss(log_alpha + h, log_p, -2.0, unused) -
                            SacLosses<double>::alpha_loss(log_alpha - h, log_p, -2.0, unused)) /
                           (2 * h);
    CHECK(gradient == doctest::Approx(numeric).epsilon(1e-8));
    // Entropy below target (log π > −H̄ on average) must raise α: the gradient is negative.
    CHECK(gradient == doctest::Approx(-(log_p.mean() - 2.0)));
  }
}

TEST_CASE("TD target bootstraps through truncation but not through termination") {
  SmallSac s;
  SacLosses<double> losses(SmallSac::action_dim);
  const int n = SmallSac::batch;
  VecD rewards = VecD::Random(n);
  VecD terminated = VecD::Zero(n);
  terminated[2] = 1.0;
  terminated[5] = 1.0;
  const double gamma = 0.9, alpha = 0.3, scale = 10.0;
  const RowD y =
      losses.td_targets(s.actor, s.q1, s.q2, s.policy_input, s.noise, rewards, terminated, gamma, alpha, scale);
  // By hand: a' and log π from the head, then min of the twin (target) critics.
  roel::nn::TanhGaussian<double> head(SmallSac::action_dim);
  NetD::Workspace ws;
  head.forward(s.actor.forward(s.policy_input, ws), s.noise);
  MatD x(SmallSac::policy_in + SmallSac::action_dim, n);
  x << s.policy_input, head.actions();
  const RowD v1 = s.q1.forward(x, ws);
  const RowD v2 = s.q2.forward(x, ws);
  for (int j = 0; j < n; ++j) {
    const double soft_value = std::min(v1[j], v2[j]) - alpha * head.log_probabilities()[j];
    const double expected = scale * rewards[j] + (terminated[j] == 1.0 ? 0.0 : gamma * soft_value);
    CHECK(y[j] == doctest::Approx(expected).epsilon(1e-12));
  }
  CHECK(y[2] == doctest::Approx(scale * rewards[2]));
  CHECK(y[3] != doctest::Approx(scale * rewards[3]));
}

// ---------------------------------------------------------------------------------------------
// SAC (float) as a whole

TEST_CASE("SacConfig defaults are the paper's and validate() refuses bad values") {
  roel::rl::SacConfig c;
  CHECK(c.actor_hidden == std::vector<int>{512, 512});
  CHECK(c.discount == 0.99);
  CHECK(c.target_update_rate == 0.005);
  CHECK(c.batch_size == 256);
  CHECK(c.alpha == 0.1);
  CHECK_NOTHROW(c.validate());
  auto bad = c;
  bad.discount = 1.5;
  CHECK_THROWS_WITH_AS(bad.validate(), doctest::Contains("key 'discount' = 1.5"), roel::Error);
  bad = c;
  bad.critic_hidden = {64, 0};
  CHECK_THROWS_WITH_AS(bad.validate(), doctest::Contains("key 'critic_hidden' = 0"), roel::Error);
  bad = c;
  bad.alpha = 0.0;
  CHECK_THROWS_WITH_AS(bad.validate(), doctest::Contains("key 'alpha' = 0"), roel::Error);
  bad = c;
  bad.target_update_rate = 0.0;
  CHECK_THROWS_WITH_AS(bad.validate(), doctest::Contains("key 'target_update_rate' = 0"), roel::Error);
  const auto round = roel::rl::SacConfig::from_json(c.to_json(), "test");
  CHECK(round.to_json() == c.to_json());
  CHECK_THROWS_WITH_AS(roel::rl::SacConfig::from_json({{"discount", -1.0}}, "test"),
                       doctest::Contains("key 'discount' = -1"), roel::Error);
  CHECK_THROWS_WITH_AS(roel::rl::SacConfig::from_json({{"no_such_key", 1}}, "test"), doctest::Contains("no_such_key"),
                       roel::Error);
}

namespace {
roel::rl::SacConfig small_config() {
  roel::rl::SacConfig c;
  c.actor_hidden = {16, 16};
  c.critic_hidden = {16, 16};
  c.batch_size = 32;
  c.learn_alpha = true;
  return c;
}
TransitionBatch random_batch(int n, Rng& rng) {
  TransitionBatch b(3, 2, 1, n);
  for (auto* m : {&b.observations, &b.skills, &b.actions, &b.next_observations})
    for (Eigen::Index i = 0; i < m->size(); ++i) (*m)(i) = float(rng.uniform(-1, 1));
  for (int j = 0; j < n; ++j) {
    b.rewards[j] = float(rng.uniform(-1, 1));
    b.terminated[j] = rng.uniform() < 0.1 ? 1.0f : 0.0f;
  }
  return b;
}
}  // namespace

TEST_CASE("SAC update moves targets by tau, learns alpha, and is deterministic in its seed") {
  Rng rng_a(21), rng_b(21), data_rng(4);
  roel::rl::Sac<> a(3, 2, 1, small_config(), rng_a), b(3, 2, 1, small_config(), rng_b);
  const auto batch = random_batch(32, data_rng);
  const Vector target_before = a.target_critic1().parameters();
  const Vector critic_before = a.critic1().parameters();
  const float alpha_before = a.alpha();
  const auto stats = a.update(batch);
  b.update(batch);
  CHECK(std::isfinite(stats.critic_loss));
  CHECK(std::isfinite(stats.actor_loss));
  CHECK(stats.alpha == doctest::Approx(alpha_before));
  CHECK(a.alpha() != alpha_before);
  // θ̄ ← (1 − τ)θ̄ + τθ with θ the critic after its step.
  const Vector expected = 0.995f * target_before + 0.005f * a.critic1().parameters();
  CHECK((a.target_critic1().parameters() - expected).cwiseAbs().maxCoeff() < 1e-6f);
  CHECK(a.critic1().parameters() != critic_before);
  CHECK(a.actor().parameters() == b.actor().parameters());
  CHECK(a.critic2().parameters() == b.critic2().parameters());
  // Batched act: stochastic actions in (−1, 1); deterministic ones are tanh(μ), repeatable.
  Rng act_rng(1);
  const Matrix obs = Matrix::Random(3, 5), skills = Matrix::Random(2, 5);
  const Matrix d1 = a.act(obs, skills, act_rng, true);
  const Matrix d2 = a.act(obs, skills, act_rng, true);
  CHECK(d1 == d2);
  const Matrix s1 = a.act(obs, skills, act_rng, false);
  CHECK(s1 != d1);
  CHECK(s1.cwiseAbs().maxCoeff() <= 1.0f);
}

TEST_CASE("SAC refuses a batch of the wrong widths; a non-finite reward stops the update unapplied") {
  Rng rng(2), data_rng(3);
  roel::rl::Sac<> sac(3, 2, 1, small_config(), rng);
  TransitionBatch wrong(4, 2, 1, 8);
  CHECK_THROWS_AS(sac.update(wrong), roel::Error);
  auto batch = random_batch(8, data_rng);
  batch.rewards[3] = std::numeric_limits<float>::quiet_NaN();
  const roel::Vector actor = sac.actor().parameters(), critic = sac.critic1().parameters();
  const auto stats = sac.update(batch);
  CHECK_FALSE(stats.finite());
  CHECK(std::string(stats.fault) == "relabelled reward");
  CHECK(sac.actor().parameters() == actor);  // nothing applied (SacLearner rolls back and logs it)
  CHECK(sac.critic1().parameters() == critic);
  CHECK(sac.updates() == 0);
}

TEST_CASE("SAC save/load restores networks, optimizers, alpha and noise stream exactly") {
  Rng rng(31), data_rng(8), other_rng(99);
  roel::rl::Sac<> sac(3, 2, 1, small_config(), rng);
  for (int i = 0; i < 3; ++i) sac.update(random_batch(32, data_rng));
  const auto dir = std::filesystem::temp_directory_path() / ("roel_test_sac_checkpoint_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  sac.save(dir);
  roel::rl::Sac<> restored(3, 2, 1, small_config(), other_rng);
  restored.load(dir);
  CHECK(restored.alpha() == sac.alpha());
  CHECK(restored.updates() == 3);
  const auto batch = random_batch(32, data_rng);
  sac.update(batch);
  restored.update(batch);
  CHECK(restored.actor().parameters() == sac.actor().parameters());
  CHECK(restored.target_critic2().parameters() == sac.target_critic2().parameters());
  CHECK(restored.alpha() == sac.alpha());
  // Another architecture is refused, naming the tensor.
  auto other = small_config();
  other.actor_hidden = {8, 8};
  roel::rl::Sac<> mismatched(3, 2, 1, other, other_rng);
  CHECK_THROWS_WITH_AS(mismatched.load(dir), doctest::Contains("actor"), roel::Error);
  std::filesystem::remove_all(dir);
}

TEST_CASE("SAC load refuses a negative step count and numbers its fields cannot hold, and changes nothing") {
  Rng rng(31), data_rng(8), other_rng(99);
  roel::rl::Sac<> sac(3, 2, 1, small_config(), rng);
  sac.update(random_batch(32, data_rng));
  roel::io::TensorFile good;
  sac.save(good, "");
  const auto state = nlohmann::json::parse(good.metadata.at("sac"));
  struct Case {
    const char* pointer;
    nlohmann::json value;
    const char* message;
  };
  const std::vector<Case> cases{
      // A negative Adam step count makes the next step's bias correction 1 − β^0 = 0.
      {"/adam_steps/actor", -1, "sac.safetensors: key 'adam_steps.actor' = -1: expected a non-negative integer"},
      {"/adam_steps/alpha", -5, "sac.safetensors: key 'adam_steps.alpha' = -5: expected a non-negative integer"},
      {"/updates", 1.5, "sac.safetensors: key 'updates' = 1.5: expected a non-negative integer"},
      // get<int> of 1e20 is undefined behaviour (float-to-int out of range).
      {"/observation_dim", 1e20, "sac.safetensors: key 'observation_dim' = 1e+20: expected an integer"},
      {"/log_alpha", 1e300, "sac.safetensors: key 'log_alpha' = 1e+300: expected a finite float"},
      {"/alpha_second_moment", -1e40, "sac.safetensors: key 'alpha_second_moment' = -1e+40: expected a finite float"},
      // Adam divides by the root of the second moment: a negative one is NaN at the next update.
      {"/alpha_second_moment", -1, "sac.safetensors: key 'alpha_second_moment' = -1: expected a non-negative number"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.pointer);
    nlohmann::json bad = state;
    bad[nlohmann::json::json_pointer(c.pointer)] = c.value;
    roel::io::TensorFile file = good;
    file.metadata["sac"] = bad.dump();
    roel::rl::Sac<> target(3, 2, 1, small_config(), other_rng);
    const Vector actor = target.actor().parameters();
    CHECK_THROWS_WITH_AS(target.load(file, "", "sac.safetensors"), c.message, roel::Error);
    CHECK(target.actor().parameters() == actor);
    CHECK(target.updates() == 0);
  }
  {  // A negative entry in a network's second moment, likewise.
    roel::io::TensorFile file = good;
    for (auto& t : file.tensors)
      if (t.name == "adam.critic1.second_moment") t.data[0] = -1.0f;
    roel::rl::Sac<> target(3, 2, 1, small_config(), other_rng);
    CHECK_THROWS_WITH_AS(
        target.load(file, "", "sac.safetensors"),
        "sac.safetensors: key 'adam.critic1.second_moment' = (a negative entry): expected non-negative "
        "second moments",
        roel::Error);
  }
  roel::rl::Sac<> target(3, 2, 1, small_config(), other_rng);
  target.load(good, "", "sac.safetensors");
  CHECK(target.actor().parameters() == sac.actor().parameters());
}

TEST_CASE("SAC with a fixed alpha keeps the paper's 0.1 through updates") {
  auto config = small_config();
  config.learn_alpha = false;
  Rng rng(6), data_rng(7);
  roel::rl::Sac<> sac(3, 2, 1, config, rng);
  const auto stats = sac.update(random_batch(32, data_rng));
  CHECK(sac.alpha() == doctest::Approx(0.1f));
  CHECK(stats.alpha_loss == 0.0f);
}

namespace {
/// A one-hot skill source over 3 skills that counts its draws.
struct CountingSkills {
  int draws = 0;
  int skill_dim() const { return 3; }
  void sample(Rng& rng, Eigen::Ref<Vector> skill) {
    skill.setZero();
    skill[rng.integer(0, 2)] = 1.0f;
    ++draws;
  }
};
}  // namespace

TEST_CASE("SacLearner draws the skill at each episode start and stores it with every transition") {
  roel::rl::SacLearnerConfig config;
  config.sac = small_config();
  config.collect_steps = 450;
  config.gradient_steps = 2;
  config.warmup_steps = 100;
  config.replay_capacity = 1000;
  Rng init(1), rng(2);
  roel::rl::SacLearner<Pendulum, roel::rl::ExtrinsicReward, CountingSkills> learner(config, init);
  Pendulum env;
  const auto report = learner.train_step(env, rng);
  CHECK(report.environment_steps == 450);
  CHECK(report.episodes_finished == 2);  // truncations at 200 and 400
  CHECK(report.updates == 2);
  CHECK(std::isfinite(report.mean_episode_return));
  CHECK(learner.skills().draws == 3);
  const auto& st = learner.replay().storage();
  CHECK(learner.replay().size() == 450);
  for (int episode = 0; episode < 3; ++episode) {
    const int first = 200 * episode, last = std::min(200 * episode + 199, 449);
    CHECK(st.skills.col(first).sum() == 1.0f);
    for (int t = first; t <= last; ++t)
      if (st.skills.col(t) != st.skills.col(first)) FAIL("skill changed within episode ", episode);
  }
  // Pendulum only truncates: nothing is stored as terminal, so SAC bootstraps everywhere.
  CHECK(st.terminated.head(450).sum() == 0.0f);
  // Consecutive transitions chain: s'_t = s_{t+1} within an episode.
  CHECK(st.next_observations.col(10) == st.observations.col(11));
  // Evaluating on the training env resets it, so the next train_step starts a new episode.
  // Oracle: the same episode played by hand on a second pendulum from a copy of the stream, its
  // cost summed from gym's formula on the state before each step (not from the reward returned).
  Rng replay_rng = rng;
  Pendulum by_hand;
  by_hand.reset(replay_rng);
  Vector skill = Vector::Zero(3);
  skill[replay_rng.integer(0, 2)] = 1.0f;  // CountingSkills' draw
  double expected = 0.0;
  for (int t = 0; t < 200; ++t) {
    const Matrix action = learner.sac().act(by_hand.observation(), skill, replay_rng, true);
    const double u = std::clamp(2.0 * static_cast<double>(action(0, 0)), -2.0, 2.0);
    const double theta = std::remainder(by_hand.angle(), 2.0 * std::numbers::pi);
    expected -= theta * theta + 0.1 * by_hand.angular_velocity() * by_hand.angular_velocity() + 0.001 * u * u;
    by_hand.step(action.col(0));
  }
  const double mean_return = learner.evaluate(env, 1, rng);
  CHECK(expected < -1.0);  // a real episode, not an empty sum
  CHECK(mean_return == doctest::Approx(expected).epsilon(1e-5));
  CHECK(learner.skills().draws == 4);
  // 450 steps from a fresh episode start 3 episodes (continuing the one at step 50 would
  // start only 2).
  learner.train_step(env, rng);
  CHECK(learner.skills().draws == 7);
}

TEST_CASE("SacLearner with environment copies steps them in lockstep, each with its own episodes, deterministically") {
  roel::rl::SacLearnerConfig config;
  config.sac = small_config();
  config.collect_steps = 450;
  config.gradient_steps = 1;
  config.warmup_steps = 100;  // rounds before step 100 act at random, later ones use the policy
  config.replay_capacity = 1000;
  config.environment_copies = 3;
  auto make = [&] {
    Rng init(1);
    return roel::rl::SacLearner<Pendulum, roel::rl::ExtrinsicReward, CountingSkills>(config, init);
  };
  auto a = make(), b = make();
  Pendulum env_a, env_b;
  Rng rng_a(2), rng_b(2);
  const auto first = a.train_step(env_a, rng_a);
  b.train_step(env_b, rng_b);
  CHECK(first.environment_steps == 450);
  CHECK(first.episodes_finished == 0);  // 150 steps per copy, truncation at 200
  CHECK(a.skills().draws == 3);         // one episode start per copy
  const auto& st = a.replay().storage();
  CHECK(a.replay().size() == 450);
  // Round r holds copies 0, 1, 2 at columns 3r, 3r + 1, 3r + 2: each copy's transitions chain.
  for (int c = 0; c < 3; ++c) CHECK(st.next_observations.col(300 + c) == st.observations.col(303 + c));
  CHECK(st.observations.col(0) != st.observations.col(1));  // copies start from their own resets
  // Same seed, same copies: the same transitions, in the same order.
  CHECK(st.observations.leftCols(450) == b.replay().storage().observations.leftCols(450));
  CHECK(st.actions.leftCols(450) == b.replay().storage().actions.leftCols(450));
  // The next call continues every copy's episode: all three truncate at their step 200.
  const auto second = a.train_step(env_a, rng_a);
  CHECK(second.episodes_finished == 3);
  CHECK(std::isfinite(second.mean_episode_return));
  // A learner ends its copies with end_episode(): the next call starts fresh episodes.
  a.end_episode();
  a.collect(env_a, 3, rng_a);
  CHECK(a.skills().draws == 6 + 3);

  config.environment_copies = 0;
  CHECK_THROWS_WITH_AS(config.validate(), doctest::Contains("environment_copies"), roel::Error);
}

TEST_CASE("SacLearner gives the same bits on 1, 2 and 3 lanes: twin critics, copies stepped side by side") {
  // Lanes (exec/lanes.hpp) run the critics' work and the environment copies' steps as tasks;
  // none of it may depend on how many lanes there are.
  roel::rl::SacLearnerConfig config;
  config.sac = small_config();
  config.collect_steps = 90;
  config.gradient_steps = 6;
  config.warmup_steps = 40;
  config.replay_capacity = 1000;
  config.environment_copies = 3;
  auto train = [&](std::size_t lanes) {
    roel::exec::LanePool pool(lanes);
    const roel::exec::LaneScope scope(&pool);
    CHECK(roel::exec::lane_count() == lanes);
    Rng init(1), rng(2);
    roel::rl::SacLearner<Pendulum, roel::rl::ExtrinsicReward, CountingSkills> learner(config, init);
    Pendulum env;
    for (int s = 0; s < 3; ++s) learner.train_step(env, rng);
    const auto& sac = learner.sac();
    return std::vector<roel::Vector>{
        sac.actor().parameters(),
        sac.critic1().parameters(),
        sac.critic2().parameters(),
        sac.target_critic1().parameters(),
        sac.target_critic2().parameters(),
        learner.replay().storage().observations.leftCols(learner.replay().size()).reshaped()};
  };
  const auto one = train(1);
  CHECK(train(2) == one);
  CHECK(train(3) == one);
}

namespace {
/// Pendulum whose every 40th step reports a NaN reward, like a simulator fault.
struct FaultyPendulum : Pendulum {
  int steps = 0;
  roel::StepResult step(roel::ConstVectorRef action) {
    roel::StepResult r = Pendulum::step(action);
    if (++steps % 40 == 0) r.reward = std::numeric_limits<float>::quiet_NaN();
    return r;
  }
};
}  // namespace

TEST_CASE("SacLearner with environment copies stores no transition with a non-finite reward") {
  roel::rl::SacLearnerConfig config;
  config.sac = small_config();
  config.collect_steps = 300;
  config.gradient_steps = 0;
  config.warmup_steps = 0;
  config.replay_capacity = 1000;
  config.environment_copies = 2;
  Rng init(1), rng(2);
  roel::rl::SacLearner<FaultyPendulum> learner(config, init);
  FaultyPendulum env;
  learner.collect(env, 300, rng);
  const auto n = learner.replay().size();
  CHECK(n == 300 - 2 * 3);  // each copy meets 3 faults in its 150 steps, each dropped
  CHECK(learner.replay().storage().rewards.head(n).allFinite());
}

TEST_CASE("SacLearnerConfig refuses a replay smaller than a batch") {
  roel::rl::SacLearnerConfig config;
  config.replay_capacity = 100;
  CHECK_THROWS_WITH_AS(config.validate(), doctest::Contains("key 'replay_capacity' = 100"), roel::Error);
  Rng init(1);
  CHECK_THROWS_WITH_AS((roel::rl::SacLearner<Pendulum>(config, init)), doctest::Contains("'replay_capacity'"),
                       roel::Error);
}

// ---------------------------------------------------------------------------------------------
// Learning

TEST_CASE("SAC learns Pendulum swing-up: mean return above -200 over 10 evaluation episodes") {
  // Budget: 12,000 environment steps with one update per step after a 1,000-step random
  // warm-up, (64, 64) networks, batch 128, learned α — about 11,000 updates, well under a
  // minute in Release on one core. Evaluated (10 deterministic episodes) every 1,000 steps
  // from 6,000 on; passes at the first evaluation above −200.
  const auto config = roel::rl::SacLearnerConfig::small_control();
  Rng init(1), train_rng(2), eval_rng(3);
  roel::rl::SacLearner<Pendulum> learner(config, init);
  Pendulum env, eval_env;
  const auto start = std::chrono::steady_clock::now();
  double best = -1e9;
  std::int64_t steps_at_success = -1;
  while (learner.environment_steps() < 12000) {
    learner.train_step(env, train_rng);
    const auto steps = learner.environment_steps();
    if (steps >= 6000 && steps % 1000 == 0) {
      const double mean_return = learner.evaluate(eval_env, 10, eval_rng);
      best = std::max(best, mean_return);
      MESSAGE("Pendulum: ", steps, " steps, mean return ", mean_return, ", alpha ", learner.sac().alpha());
      if (mean_return > -200.0) {
        steps_at_success = steps;
        break;
      }
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  MESSAGE("Pendulum: best mean return ", best, " after ", learner.environment_steps(), " steps in ", seconds, " s");
  CHECK(steps_at_success > 0);
  CHECK(best > -200.0);
}

TEST_CASE("SAC in bf16 learns Pendulum swing-up too: mean return above -200 over 10 evaluation episodes") {
  // The test above with the networks' products in bf16 (fp32 accumulation, fp32 weights and
  // Adam): the same budget and bar. Where the CPU or the build has no bf16 the config refuses
  // (tests/test_gemm.cpp checks that), so the test says so and stops.
  auto config = roel::rl::SacLearnerConfig::small_control();
  config.sac.precision = roel::nn::Precision::bf16;
  if (roel::nn::bf16_unavailable_reason(roel::nn::built_with_onednn(), roel::nn::cpu_has_avx512_bf16())) {
    MESSAGE("bf16 is not available here");
    return;
  }
  Rng init(1), train_rng(2), eval_rng(3);
  roel::rl::SacLearner<Pendulum> learner(config, init);
  REQUIRE(learner.sac().critic1().precision() == roel::nn::Precision::bf16);
  Pendulum env, eval_env;
  double best = -1e9;
  while (learner.environment_steps() < 12000 && best <= -200.0) {
    learner.train_step(env, train_rng);
    const auto steps = learner.environment_steps();
    if (steps >= 6000 && steps % 1000 == 0) {
      best = std::max(best, learner.evaluate(eval_env, 10, eval_rng));
      MESSAGE("Pendulum (bf16): ", steps, " steps, best mean return ", best);
    }
  }
  CHECK(best > -200.0);
}

TEST_CASE("SacLearner is a POET Learner: save then load continues training exactly") {
  using Learner = roel::rl::SacLearner<roel::envs::PointMass>;
  static_assert(roel::Learner<Learner, roel::envs::PointMass>);
  roel::rl::SacLearnerConfig config;
  config.sac.actor_hidden = {16};
  config.sac.critic_hidden = {16};
  config.sac.batch_size = 32;
  config.collect_steps = 50;
  config.gradient_steps = 4;
  config.warmup_steps = 60;
  config.replay_capacity = 500;
  config.evaluation_episodes = 2;
  roel::Rng init(1);
  Learner learner(config, init);
  {
    roel::envs::PointMass env(roel::envs::PointMassEncoding{}, 0);
    roel::Rng rng(2);
    learner.train(env, 3, rng);
  }
  roel::io::TensorFile file;
  learner.save(file, "pair7");
  const auto bytes = roel::io::serialize_safetensors(file);
  roel::Rng other(9);
  Learner restored(config, other);
  restored.load(roel::io::parse_safetensors(bytes, "checkpoint"), "pair7");
  CHECK(restored.replay().size() == learner.replay().size());
  CHECK(restored.environment_steps() == learner.environment_steps());

  roel::envs::PointMass env_a(roel::envs::PointMassEncoding{}, 0), env_b(roel::envs::PointMassEncoding{}, 0);
  roel::Rng a(3), b(3);
  learner.train(env_a, 2, a);
  restored.train(env_b, 2, b);
  CHECK(restored.sac().actor().parameters() == learner.sac().actor().parameters());
  roel::Rng sa(4), sb(4);
  CHECK(restored.score(env_a, sa) == learner.score(env_b, sb));
  CHECK_THROWS_WITH_AS(restored.load(roel::io::parse_safetensors(bytes, "checkpoint"), "pair8"),
                       doctest::Contains("pair8"), roel::Error);
  // The environment step count is the whole text, a count (std::stoll took "-1 junk" as -1).
  for (const std::string text : {"-1 junk", "-1", " 3", "3x", "99999999999999999999"}) {
    CAPTURE(text);
    auto damaged = roel::io::parse_safetensors(bytes, "checkpoint");
    damaged.metadata["pair7.environment_steps"] = text;
    const std::string expected = "key 'environment_steps' = " + text + ": expected a non-negative integer";
    CHECK_THROWS_WITH_AS(restored.load(damaged, "pair7"), doctest::Contains(expected.c_str()), roel::Error);
  }
}
