// nn::gemm, the one seam of every network product: bf16 factors with fp32 accumulation against
// an independent oracle, determinism across calls and lane counts, and the refusals.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include <nlohmann/json.hpp>

#include <roel/dads/dads_reward.hpp>
#include <roel/dads/skill_dynamics.hpp>
#include <roel/exec/lanes.hpp>
#include <roel/nn/gemm.hpp>
#include <roel/nn/mlp.hpp>
#include <roel/rl/sac.hpp>

using roel::Matrix;
using roel::Rng;
using roel::nn::Precision;
using MatD = roel::MatrixT<double>;

namespace {

/// bf16 runs on this machine (the CPU has AVX512_BF16 and roel was built with oneDNN).
bool bf16_here() {
  return !roel::nn::bf16_unavailable_reason(roel::nn::built_with_onednn(), roel::nn::cpu_has_avx512_bf16());
}

/// The oracle's rounding, written independently of roel's bit manipulation: x to 8 significant
/// bits, ties to even (the default floating-point rounding mode of std::nearbyint).
double round_to_bf16(float x) {
  if (x == 0.0f || !std::isfinite(x)) return x;
  if (std::fabs(x) < std::numeric_limits<float>::min()) return std::copysign(0.0, x);
  int exponent = 0;
  const double mantissa = std::frexp(double(x), &exponent);  // in [0.5, 1)
  return std::ldexp(std::nearbyint(std::ldexp(mantissa, 8)), exponent - 8);
}

MatD rounded(const Matrix& m) {
  MatD out(m.rows(), m.cols());
  for (Eigen::Index j = 0; j < m.cols(); ++j)
    for (Eigen::Index i = 0; i < m.rows(); ++i) out(i, j) = round_to_bf16(m(i, j));
  return out;
}

Matrix uniform(Rng& rng, Eigen::Index rows, Eigen::Index cols) {
  Matrix m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j)
    for (Eigen::Index i = 0; i < rows; ++i) m(i, j) = float(2.0 * rng.uniform() - 1.0);
  return m;
}

}  // namespace

TEST_CASE("bf16 rounding is to nearest, ties to even, NaN kept and denormals flushed") {
  using roel::nn::from_bf16;
  using roel::nn::to_bf16;
  CHECK(from_bf16(to_bf16(1.0f)) == 1.0f);
  CHECK(from_bf16(to_bf16(1.0f + std::ldexp(1.0f, -8))) == 1.0f);  // tie: down to the even 1.0
  CHECK(from_bf16(to_bf16(1.0f + 3 * std::ldexp(1.0f, -8))) == 1.0f + std::ldexp(1.0f, -6));  // tie: up to even
  CHECK(from_bf16(to_bf16(1.0f + std::ldexp(1.0f, -8) + std::ldexp(1.0f, -20))) ==
        1.0f + std::ldexp(1.0f, -7));  // above the tie
  CHECK(std::isnan(from_bf16(to_bf16(std::numeric_limits<float>::quiet_NaN()))));
  CHECK(from_bf16(to_bf16(std::numeric_limits<float>::denorm_min())) == 0.0f);
  CHECK(std::signbit(from_bf16(to_bf16(-std::numeric_limits<float>::denorm_min()))));
  Rng rng(3);
  for (int i = 0; i < 10000; ++i) {
    const float x = float((2.0 * rng.uniform() - 1.0) * std::ldexp(1.0, int(rng.uniform() * 40) - 20));
    REQUIRE(double(from_bf16(to_bf16(x))) == round_to_bf16(x));
  }
}

TEST_CASE("bf16 gemm equals the exact product of the bf16-rounded factors, accumulated in fp32") {
  if (!bf16_here()) {
    MESSAGE("bf16 is not available here: ",
            *roel::nn::bf16_unavailable_reason(roel::nn::built_with_onednn(), roel::nn::cpu_has_avx512_bf16()));
    return;
  }
  Rng rng(11);
  // Odd sizes (no kernel's block multiple), factors as blocks of wider matrices (outer strides),
  // every transposition, and C as a block too.
  const Eigen::Index M = 37, K = 131, N = 29;
  const Matrix wide_a = uniform(rng, M + 3, K + 5), wide_at = uniform(rng, K + 2, M + 4);
  const Matrix wide_b = uniform(rng, K + 1, N + 6), wide_bt = uniform(rng, N + 7, K + 3);
  for (const bool transpose_a : {false, true})
    for (const bool transpose_b : {false, true})
      for (const bool accumulate : {false, true}) {
        CAPTURE(transpose_a);
        CAPTURE(transpose_b);
        CAPTURE(accumulate);
        const Matrix a = transpose_a ? Matrix(wide_at.block(1, 2, K, M).transpose()) : Matrix(wide_a.block(2, 1, M, K));
        const Matrix b = transpose_b ? Matrix(wide_bt.block(3, 1, N, K).transpose()) : Matrix(wide_b.block(1, 4, K, N));
        Matrix c_wide = uniform(rng, M + 2, N + 1);
        const Matrix c0 = c_wide.block(1, 1, M, N);
        auto c = c_wide.block(1, 1, M, N);
        auto run = [&](const auto& fa, const auto& fb) { roel::nn::gemm(Precision::bf16, fa, fb, c, accumulate); };
        if (transpose_a && transpose_b)
          run(wide_at.block(1, 2, K, M).transpose(), wide_bt.block(3, 1, N, K).transpose());
        else if (transpose_a)
          run(wide_at.block(1, 2, K, M).transpose(), wide_b.block(1, 4, K, N));
        else if (transpose_b)
          run(wide_a.block(2, 1, M, K), wide_bt.block(3, 1, N, K).transpose());
        else
          run(wide_a.block(2, 1, M, K), wide_b.block(1, 4, K, N));

        const MatD oracle = rounded(a) * rounded(b) + (accumulate ? MatD(c0.cast<double>()) : MatD::Zero(M, N));
        const MatD magnitude = rounded(a).cwiseAbs() * rounded(b).cwiseAbs() + MatD(c0.cast<double>().cwiseAbs());
        const MatD unrounded =
            a.cast<double>() * b.cast<double>() + (accumulate ? MatD(c0.cast<double>()) : MatD::Zero(M, N));
        // fp32 accumulation of K products: each partial sum rounds once, ≤ K·2⁻²⁴ relative.
        const double bound = double(K + 1) * std::ldexp(1.0, -24);
        const MatD error = (c.cast<double>() - oracle).cwiseAbs();
        CHECK((error.array() <= bound * magnitude.array()).all());
        // And the factors were rounded: the fp32 product is far from the result somewhere.
        CHECK(((c.cast<double>() - unrounded).cwiseAbs().array() > 10 * bound * magnitude.array()).any());
      }
}

TEST_CASE("bf16 gemm writes only C's block and gives the same bits on every call") {
  if (!bf16_here()) return;
  Rng rng(12);
  const Matrix a = uniform(rng, 64, 96), b = uniform(rng, 96, 40);
  Matrix wide = Matrix::Constant(70, 44, 7.0f);
  roel::nn::gemm(Precision::bf16, a, b, wide.block(3, 2, 64, 40));
  const Matrix first = wide;
  CHECK((wide.topRows(3).array() == 7.0f).all());
  CHECK((wide.bottomRows(3).array() == 7.0f).all());
  CHECK((wide.leftCols(2).array() == 7.0f).all());
  CHECK((wide.rightCols(2).array() == 7.0f).all());
  for (int r = 0; r < 3; ++r) {
    roel::nn::gemm(Precision::bf16, a, b, wide.block(3, 2, 64, 40));
    CHECK(wide == first);
  }
}

TEST_CASE("fp32 gemm is Eigen's product, bit for bit") {
  Rng rng(13);
  const Matrix a = uniform(rng, 50, 70), b = uniform(rng, 70, 30);
  Matrix c(50, 30);
  roel::nn::gemm(Precision::fp32, a, b, c);
  const Matrix eigen = a * b;
  CHECK(c == eigen);
  Matrix d = c;
  roel::nn::gemm(Precision::fp32, a.transpose().transpose(), b, d, true);
  Matrix e = c;
  e.noalias() += a * b;
  CHECK(d == e);
}

TEST_CASE("An MLP in bf16 has forward outputs and gradients close to fp32's, and fp32 ones unchanged") {
  if (!bf16_here()) return;
  Rng init(5), data(6);
  roel::nn::Mlp<float> fp32({12, {48, 48}, 3}, roel::nn::Init::glorot_uniform, init);
  roel::nn::Mlp<float> bf16 = fp32;
  bf16.set_precision(Precision::bf16);
  CHECK(bf16.precision() == Precision::bf16);
  CHECK(roel::nn::Mlp<float>(fp32).precision() == Precision::fp32);
  const Matrix x = uniform(data, 12, 33), g = uniform(data, 3, 33);
  roel::nn::Mlp<float>::Workspace ws32, ws16;
  const Matrix y32 = fp32.forward(x, ws32), y16 = bf16.forward(x, ws16);
  roel::Vector grad32, grad16;
  fp32.backward(g, ws32, &grad32, true);
  bf16.backward(g, ws16, &grad16, true);
  // bf16 keeps 8 bits: ≈ 0.2% per product, a few tenths of a percent after three layers.
  CHECK((y16 - y32).norm() <= 2e-2 * y32.norm());
  // Gradients differ more: a ReLU gate whose pre-activation is within bf16's rounding of 0
  // flips, and each flip changes a whole δ entry (measured: 3–10% here, the same order as the
  // share of such gates' square root). The oracle test above bounds the products themselves.
  CHECK((grad16 - grad32).norm() <= 0.2 * grad32.norm());
  CHECK((ws16.input_gradient - ws32.input_gradient).norm() <= 0.2 * ws32.input_gradient.norm());
  CHECK(grad16.dot(grad32) >= 0.98 * grad16.norm() * grad32.norm());
  CHECK(y16 != y32);  // the products really were bf16
  // The fp32 network is the plain Eigen expression.
  Matrix h = fp32.weight(0) * x;
  h.colwise() += fp32.bias(0);
  CHECK(ws32.activations[1] == h.cwiseMax(0.0f));
}

TEST_CASE("The DADS reward in bf16 is close to fp32's and the same bits on 1, 2 and 3 lanes") {
  if (!bf16_here()) return;
  roel::dads::SkillDynamicsConfig config;
  config.observation_dim = 5;
  config.skill_dim = 6;
  config.hidden = {64, 64};
  config.components = 4;
  Rng init(31), rng(32);
  roel::dads::SkillDynamics<float> fp32(config, init);
  config.precision = Precision::bf16;
  Rng init16(31);
  roel::dads::SkillDynamics<float> bf16(config, init16);
  CHECK(bf16.network().parameters() == fp32.network().parameters());
  const Eigen::Index B = 100;
  const Matrix obs = uniform(rng, 5, B), next = obs + 0.1f * uniform(rng, 5, B);
  Matrix skills = Matrix::Zero(6, B);
  for (Eigen::Index i = 0; i < B; ++i) skills(i % 6, i) = 1.0f;
  auto rewards = [&](const roel::dads::SkillDynamics<float>& dynamics, std::size_t lanes) {
    roel::exec::LanePool pool(lanes);
    const roel::exec::LaneScope scope(&pool);
    roel::dads::DadsRewardWorkspace<float> ws;
    ws.chunk_columns = 64;
    roel::Vector r(B);
    roel::dads::dads_reward(dynamics, obs, next, skills, r, ws);
    return r;
  };
  const roel::Vector r32 = rewards(fp32, 1), one = rewards(bf16, 1);
  CHECK(one.allFinite());
  CHECK((one - r32).cwiseAbs().maxCoeff() < 0.05);
  CHECK(one != r32);
  CHECK((rewards(bf16, 2).array() == one.array()).all());
  CHECK((rewards(bf16, 3).array() == one.array()).all());
}

TEST_CASE("A SAC update in bf16 gives the same networks on 1 and 2 lanes") {
  if (!bf16_here()) return;
  roel::rl::SacConfig config;
  config.actor_hidden = {32, 32};
  config.critic_hidden = {32, 32};
  config.batch_size = 16;
  config.precision = Precision::bf16;
  auto updated = [&](std::size_t lanes) {
    roel::exec::LanePool pool(lanes);
    const roel::exec::LaneScope scope(&pool);
    Rng init(41), data(42);
    roel::rl::Sac<> sac(3, 0, 2, config, init);
    roel::rl::TransitionBatch batch(3, 0, 2, 16);
    batch.observations = uniform(data, 3, 16);
    batch.next_observations = uniform(data, 3, 16);
    batch.actions = 0.5f * uniform(data, 2, 16);
    batch.rewards = uniform(data, 16, 1);
    batch.terminated.setZero();
    for (int k = 0; k < 3; ++k) sac.update(batch);
    return std::vector<roel::Vector>{sac.actor().parameters(), sac.critic1().parameters(), sac.critic2().parameters()};
  };
  const auto one = updated(1);
  CHECK(updated(2) == one);
}

TEST_CASE("Precision refuses unknown names and machines without bf16, naming key and value") {
  using roel::nn::bf16_unavailable_reason;
  CHECK(roel::nn::parse_precision("fp32", "test") == Precision::fp32);
  CHECK(roel::nn::parse_precision("bf16", "test") == Precision::bf16);
  try {
    roel::nn::parse_precision("fp16", "config.toml", "dads.precision");
    FAIL("parse_precision accepted fp16");
  } catch (const roel::Error& e) {
    const std::string m = e.what();
    CHECK(m.find("config.toml") != std::string::npos);
    CHECK(m.find("'dads.precision'") != std::string::npos);
    CHECK(m.find("fp16") != std::string::npos);
    CHECK(m.find("fp32 or bf16") != std::string::npos);
  }
  CHECK_FALSE(bf16_unavailable_reason(true, true));
  REQUIRE(bf16_unavailable_reason(false, true));
  CHECK(bf16_unavailable_reason(false, true)->find("libdnnl-dev") != std::string::npos);
  REQUIRE(bf16_unavailable_reason(true, false));
  CHECK(bf16_unavailable_reason(true, false)->find("AVX512_BF16") != std::string::npos);
  // The configs read and check the key.
  CHECK_THROWS_WITH_AS(roel::rl::SacConfig::from_json({{"precision", "half"}}, "sac.json"),
                       doctest::Contains("'precision' = half"), roel::Error);
  CHECK(roel::rl::SacConfig::from_json({{"precision", "fp32"}}, "sac.json").precision == Precision::fp32);
  CHECK(roel::rl::SacConfig{}.to_json().at("precision") == "fp32");
  if (bf16_here()) {
    CHECK(roel::rl::SacConfig::from_json({{"precision", "bf16"}}, "sac.json").precision == Precision::bf16);
  } else {
    // Where bf16 cannot run, asking for it is refused with the reason.
    CHECK_THROWS_WITH_AS(roel::rl::SacConfig::from_json({{"precision", "bf16"}}, "sac.json"), doctest::Contains("bf16"),
                         roel::Error);
    roel::nn::Mlp<float> net({2, {4}, 1});
    CHECK_THROWS_AS(net.set_precision(Precision::bf16), roel::Error);
  }
}
