// The neural-network core: dense layers, activations, MLP backward, losses, Adam, Polyak
// averaging and initialization. Gradient checks run in double precision, where central
// differences with h = 1e-6 are accurate to ~1e-9, so a 1e-6 relative tolerance separates a
// correct gradient from a wrong one by orders of magnitude.
#include <doctest/doctest.h>

#include <cmath>
#include <functional>

#include <roel/nn/adam.hpp>
#include <roel/nn/loss.hpp>
#include <roel/nn/mlp.hpp>

using roel::nn::Activation;
using roel::nn::Init;
using MlpD = roel::nn::Mlp<double>;
using MatD = roel::MatrixT<double>;
using VecD = roel::VectorT<double>;

namespace {

MatD random_matrix(roel::Rng& rng, int rows, int cols) {
  MatD m(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) m(i, j) = rng.normal();
  return m;
}

/// Loss ⟨C, f(x)⟩ with fixed random C: dL/dy = C, so every output and layer is exercised.
double projected_output(const MlpD& mlp, const MatD& x, const MatD& c) {
  MlpD::Workspace ws;
  return (mlp.forward(x, ws).array() * c.array()).sum();
}

double relative_error(double a, double b) { return std::abs(a - b) / std::max({1e-8, std::abs(a), std::abs(b)}); }

void check_mlp_gradients(Activation hidden, Activation output) {
  roel::Rng rng(42);
  MlpD mlp({5, {7, 6}, 3, hidden, output}, Init::glorot_uniform, rng);
  // Non-zero biases so that the bias gradient path is tested with realistic activations.
  for (int l = 0; l < mlp.layer_count(); ++l)
    for (int i = 0; i < mlp.bias(l).size(); ++i) mlp.bias(l)(i) = 0.1 * rng.normal();
  const MatD x = random_matrix(rng, 5, 4);
  const MatD c = random_matrix(rng, 3, 4);

  MlpD::Workspace ws;
  mlp.forward(x, ws);
  VecD gradient;
  mlp.backward(c, ws, &gradient, /*input_gradient=*/true);

  const double h = 1e-6;
  double worst = 0.0;
  for (Eigen::Index k = 0; k < mlp.parameter_count(); ++k) {
    MlpD plus = mlp, minus = mlp;
    plus.parameters()(k) += h;
    minus.parameters()(k) -= h;
    const double numeric = (projected_output(plus, x, c) - projected_output(minus, x, c)) / (2 * h);
    worst = std::max(worst, relative_error(numeric, gradient(k)));
  }
  CHECK(worst < 1e-6);

  double worst_input = 0.0;
  for (Eigen::Index k = 0; k < x.size(); ++k) {
    MatD xp = x, xm = x;
    xp(k) += h;
    xm(k) -= h;
    const double numeric = (projected_output(mlp, xp, c) - projected_output(mlp, xm, c)) / (2 * h);
    worst_input = std::max(worst_input, relative_error(numeric, ws.input_gradient(k)));
  }
  CHECK(worst_input < 1e-6);
}

}  // namespace

TEST_CASE("MLP forward produces outputs × batch and equals the layer formula") {
  roel::Rng rng(1);
  roel::nn::Mlp<float> mlp({3, {5}, 2, Activation::tanh, Activation::identity}, Init::glorot_uniform, rng);
  mlp.bias(0).setConstant(0.25f);
  roel::nn::Mlp<float>::Workspace ws;
  const roel::Matrix x = roel::Matrix::Random(3, 7);
  const auto& y = mlp.forward(x, ws);
  REQUIRE(y.rows() == 2);
  REQUIRE(y.cols() == 7);
  const roel::Matrix hidden = ((mlp.weight(0) * x).colwise() + mlp.bias(0)).array().tanh().matrix();
  const roel::Matrix expected = (mlp.weight(1) * hidden).colwise() + mlp.bias(1);
  CHECK((y - expected).cwiseAbs().maxCoeff() < 1e-6f);
}

TEST_CASE("MLP gradients match central finite differences: ReLU hidden, identity output") {
  check_mlp_gradients(Activation::relu, Activation::identity);
}

TEST_CASE("MLP gradients match central finite differences: tanh hidden, tanh output") {
  check_mlp_gradients(Activation::tanh, Activation::tanh);
}

TEST_CASE("MLP gradients match central finite differences: identity layers") {
  check_mlp_gradients(Activation::identity, Activation::identity);
}

TEST_CASE("MLP with no hidden layer is one dense layer with correct gradients") {
  roel::Rng rng(3);
  MlpD mlp({4, {}, 2}, Init::he_normal, rng);
  CHECK(mlp.layer_count() == 1);
  CHECK(mlp.parameter_count() == 4 * 2 + 2);
  const MatD x = random_matrix(rng, 4, 3), c = random_matrix(rng, 2, 3);
  MlpD::Workspace ws;
  mlp.forward(x, ws);
  VecD g;
  mlp.backward(c, ws, &g);
  // dL/dW = C Xᵀ, dL/db = C·1 for a single identity layer.
  const MatD expected_w = c * x.transpose();
  CHECK((mlp.weight_view(g.data(), 0) - expected_w).cwiseAbs().maxCoeff() < 1e-12);
  CHECK((mlp.bias_view(g.data(), 0) - c.rowwise().sum()).cwiseAbs().maxCoeff() < 1e-12);
}

TEST_CASE("MLP backward accumulates into an existing gradient when asked") {
  roel::Rng rng(4);
  MlpD mlp({3, {4}, 2}, Init::glorot_uniform, rng);
  const MatD x = random_matrix(rng, 3, 5), c = random_matrix(rng, 2, 5);
  MlpD::Workspace ws;
  mlp.forward(x, ws);
  VecD once, twice;
  mlp.backward(c, ws, &once);
  mlp.backward(c, ws, &twice);
  mlp.backward(c, ws, &twice, false, /*accumulate=*/true);
  CHECK((twice - 2 * once).cwiseAbs().maxCoeff() < 1e-12);
}

TEST_CASE("MLP refuses an input of the wrong width with a clear error") {
  roel::Rng rng(5);
  roel::nn::Mlp<float> mlp({3, {4}, 2}, Init::glorot_uniform, rng);
  roel::nn::Mlp<float>::Workspace ws;
  CHECK_THROWS_WITH_AS(mlp.forward(roel::Matrix::Zero(4, 2), ws), doctest::Contains("input rows"), roel::Error);
  CHECK_THROWS_AS(roel::nn::Mlp<float>({0, {4}, 2}), roel::Error);
}

TEST_CASE("half squared error gradient matches finite differences") {
  roel::Rng rng(6);
  const MatD p = random_matrix(rng, 3, 4), t = random_matrix(rng, 3, 4);
  MatD g;
  const double loss = roel::nn::half_squared_error<double>(p, t, g);
  CHECK(loss == doctest::Approx(0.5 * (p - t).squaredNorm() / 4));
  const double h = 1e-6;
  for (Eigen::Index k = 0; k < p.size(); ++k) {
    MatD pp = p, pm = p, unused;
    pp(k) += h;
    pm(k) -= h;
    const double numeric =
        (roel::nn::half_squared_error<double>(pp, t, unused) - roel::nn::half_squared_error<double>(pm, t, unused)) /
        (2 * h);
    CHECK(relative_error(numeric, g(k)) < 1e-6);
  }
}

TEST_CASE("Adam matches a hand-computed two-step example (PyTorch semantics)") {
  // θ0 = (1, −2), g1 = (0.5, −1), g2 = (0.1, 0.2), lr 0.1, β = (0.9, 0.999), ε = 1e-8.
  // Step 1: m = (0.05, −0.1), v = (2.5e-4, 1e-3); m̂/√v̂ = (1, −1) → θ1 = (0.900000002, −1.900000001).
  // Step 2: m = (0.055, −0.07), v = (2.5975e-4, 1.039e-3), bias corrections 0.19 and 0.001999
  //         → θ2 = (0.8196959063846517, −1.8488973939904945).
  roel::nn::Adam<double> adam(2, {.learning_rate = 0.1, .beta1 = 0.9, .beta2 = 0.999, .epsilon = 1e-8});
  VecD theta(2);
  theta << 1.0, -2.0;
  VecD g(2);
  g << 0.5, -1.0;
  adam.step(theta, g);
  CHECK(theta(0) == doctest::Approx(0.900000002).epsilon(1e-12));
  CHECK(theta(1) == doctest::Approx(-1.900000001).epsilon(1e-12));
  g << 0.1, 0.2;
  adam.step(theta, g);
  CHECK(theta(0) == doctest::Approx(0.8196959063846517).epsilon(1e-12));
  CHECK(theta(1) == doctest::Approx(-1.8488973939904945).epsilon(1e-12));
  CHECK(adam.steps() == 2);
}

TEST_CASE("Adam's weight decay adds λθ to the gradient") {
  roel::nn::Adam<double> plain(1, {.learning_rate = 0.01}), decayed(1, {.learning_rate = 0.01, .weight_decay = 0.5});
  VecD a(1), b(1), g(1), g_with_decay(1);
  a << 2.0;
  b << 2.0;
  g << 0.3;
  g_with_decay << 0.3 + 0.5 * 2.0;
  decayed.step(a, g);
  plain.step(b, g_with_decay);
  CHECK(a(0) == doctest::Approx(b(0)).epsilon(1e-14));
}

TEST_CASE("Adam refuses a gradient of the wrong size") {
  roel::nn::Adam<float> adam(3);
  roel::Vector p = roel::Vector::Zero(3), g = roel::Vector::Zero(2);
  CHECK_THROWS_AS(adam.step(p, g), roel::Error);
}

TEST_CASE("soft update moves the target a fraction τ towards the source") {
  roel::Rng rng(7);
  roel::nn::Mlp<float> source({2, {3}, 1}, Init::glorot_uniform, rng);
  roel::nn::Mlp<float> target({2, {3}, 1}, Init::glorot_uniform, rng);
  const roel::Vector before = target.parameters();
  roel::nn::soft_update(target, source, 0.005f);
  const roel::Vector expected = 0.995f * before + 0.005f * source.parameters();
  CHECK((target.parameters() - expected).cwiseAbs().maxCoeff() < 1e-7f);
  roel::nn::Mlp<float> other({2, {4}, 1});
  CHECK_THROWS_AS(roel::nn::soft_update(other, source, 0.1f), roel::Error);
}

TEST_CASE("initialization is seeded, bounded by its scheme and leaves biases at zero") {
  roel::Rng a(11), b(11), c(12);
  roel::nn::Mlp<float> x({64, {32}, 16}, Init::glorot_uniform, a);
  roel::nn::Mlp<float> y({64, {32}, 16}, Init::glorot_uniform, b);
  roel::nn::Mlp<float> z({64, {32}, 16}, Init::glorot_uniform, c);
  CHECK(x.parameters() == y.parameters());
  CHECK(x.parameters() != z.parameters());
  const float glorot_limit = std::sqrt(6.0f / (64 + 32));
  CHECK(x.weight(0).cwiseAbs().maxCoeff() <= glorot_limit);
  CHECK(x.weight(0).cwiseAbs().maxCoeff() > 0.9f * glorot_limit);  // the range is used
  CHECK(x.bias(0).isZero());

  roel::Rng d(13);
  roel::nn::Mlp<double> he({400, {}, 300}, Init::he_normal, d);
  const double variance = he.weight(0).array().square().mean();
  CHECK(variance == doctest::Approx(2.0 / 400).epsilon(0.02));
  roel::Rng e(14);
  roel::nn::Mlp<double> heu({400, {}, 300}, Init::he_uniform, e);
  CHECK(heu.weight(0).cwiseAbs().maxCoeff() <= std::sqrt(6.0 / 400));
  CHECK(heu.weight(0).array().square().mean() == doctest::Approx(2.0 / 400).epsilon(0.02));
}

TEST_CASE("Rng streams are reproducible and independent per id tuple") {
  roel::Rng a = roel::Rng::stream(1, {2, 3}), b = roel::Rng::stream(1, {2, 3}), c = roel::Rng::stream(1, {3, 2});
  CHECK(a.next() == b.next());
  CHECK(a.next() != c.next());
  roel::Rng n(9);
  double sum = 0, sum_sq = 0;
  for (int i = 0; i < 20000; ++i) {
    const double x = n.normal();
    sum += x;
    sum_sq += x * x;
  }
  CHECK(std::abs(sum / 20000) < 0.03);
  CHECK(sum_sq / 20000 == doctest::Approx(1.0).epsilon(0.03));
  for (int i = 0; i < 1000; ++i) {
    const auto k = n.integer(5, 10);
    CHECK((k >= 5 && k <= 10));
  }
}
