// custom_env — your own environment under POET with the DADS learner, outside roel's tree.
//
// `HillCart` is a cart on a track with hills: the observation is (position, velocity), the
// action a force. Its encoding (the POET "EE") is how steep and how many the hills are and how
// much friction the track has; POET mutates it, keeps children that pass the minimal criterion
// and ranks them by PATA-EC novelty, while each pair's DADS agent learns skills on its track
// without reward. Nothing here touches library code: the environment models
// roel::EvolvableEnvironment, its encoding roel::Encoding, and POET takes both as templates.
#include <cmath>
#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>
#include <roel/poet.hpp>

namespace hill {

/// What POET evolves: the track's hills and friction.
struct HillEncoding {
  double steepness = 0.0;  ///< slope amplitude of the hills, in [0, 2]
  int hills = 1;           ///< hills over the track, in [1, 6]
  double friction = 0.1;   ///< velocity lost per second, in [0, 1]

  bool operator==(const HillEncoding&) const = default;

  void validate() const {
    if (!(steepness >= 0.0 && steepness <= 2.0))
      throw roel::Error::invalid("HillEncoding", "steepness", steepness, "[0, 2]");
    if (hills < 1 || hills > 6) throw roel::Error::invalid("HillEncoding", "hills", hills, "an integer in [1, 6]");
    if (!(friction >= 0.0 && friction <= 1.0))
      throw roel::Error::invalid("HillEncoding", "friction", friction, "[0, 1]");
  }
  /// A child: every field moves a little; the child always differs from its parent.
  HillEncoding mutate(roel::Rng& rng) const {
    for (;;) {
      HillEncoding child = *this;
      child.steepness = std::clamp(std::round((steepness + rng.uniform(-0.3, 0.3)) * 10) / 10, 0.0, 2.0);
      child.hills = static_cast<int>(std::clamp<std::int64_t>(hills + rng.integer(-1, 1), 1, 6));
      child.friction = std::clamp(std::round((friction + rng.uniform(-0.1, 0.1)) * 10) / 10, 0.0, 1.0);
      if (!(child == *this)) return child;
    }
  }
  std::string name() const {
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "s%.1f_h%d_f%.1f", steepness, hills, friction);
    return buffer;
  }
  std::string to_json() const {
    return nlohmann::json{{"steepness", steepness}, {"hills", hills}, {"friction", friction}}.dump();
  }
  static HillEncoding from_json(const std::string& text) {
    try {
      const auto j = nlohmann::json::parse(text);
      HillEncoding e{j.at("steepness").get<double>(), j.at("hills").get<int>(), j.at("friction").get<double>()};
      e.validate();
      return e;
    } catch (const nlohmann::json::exception& error) {
      throw roel::Error(std::string("HillEncoding: ") + error.what());
    }
  }
};

/// Original POET's hand-designed novelty metric: only EncodingDistance needs it (PataEc does not).
inline double distance(const HillEncoding& a, const HillEncoding& b) {
  return std::hypot(a.steepness - b.steepness, (a.hills - b.hills) / 6.0, a.friction - b.friction);
}

/// The cart: x in [−1, 1] (walls at the ends), 100 steps per episode.
class HillCart {
 public:
  using Encoding = HillEncoding;
  static constexpr int observation_dim = 2;
  static constexpr int action_dim = 1;

  HillCart(const HillEncoding& encoding, std::uint64_t /*seed*/) : encoding_(encoding) { encoding_.validate(); }

  const HillEncoding& encoding() const { return encoding_; }
  void reset(roel::Rng& rng) {
    x_ = static_cast<float>(rng.uniform(-0.1, 0.1));
    v_ = 0.0f;
    t_ = 0;
    observe();
  }
  roel::StepResult step(roel::ConstVectorRef action) {
    if (!std::isfinite(action[0])) throw roel::Error::invalid("HillCart::step", "action", action[0], "a finite number");
    constexpr float dt = 0.05f;
    const float force = std::clamp(action[0], -1.0f, 1.0f);
    const float slope = static_cast<float>(encoding_.steepness * std::sin(encoding_.hills * 3.14159265 * x_));
    v_ += dt * (2.0f * force - 3.0f * slope - static_cast<float>(encoding_.friction) * v_);
    x_ += dt * v_;
    if (x_ < -1.0f || x_ > 1.0f) {
      x_ = std::clamp(x_, -1.0f, 1.0f);
      v_ = 0.0f;
    }
    ++t_;
    observe();
    return {0.0f, false, t_ >= 100};  // reward-free: DADS brings its own
  }
  const Eigen::Vector2f& observation() const { return observation_; }

 private:
  void observe() { observation_ << x_, v_; }
  HillEncoding encoding_;
  float x_ = 0.0f, v_ = 0.0f;
  int t_ = 0;
  Eigen::Vector2f observation_ = Eigen::Vector2f::Zero();
};

static_assert(roel::EvolvableEnvironment<HillCart>);

}  // namespace hill

int main() {
  try {
    // A small DADS learner: 4 skills, (64, 64) networks, 200 environment steps per DADS step.
    roel::dads::DadsLearnerConfig learner;
    learner.agent.collect_steps = 200;
    learner.agent.gradient_steps = 16;
    learner.agent.replay_capacity = 2000;
    learner.agent.evaluation_episodes = 2;
    learner.agent.sac.actor_hidden = learner.agent.sac.critic_hidden = learner.dynamics.hidden = {64, 64};
    learner.agent.sac.batch_size = learner.dynamics.batch_size = 64;
    roel::Rng init = roel::Rng::stream(3, {0}, roel::Purpose::initialization);
    roel::dads::DadsLearner<hill::HillCart> agent(learner, roel::dads::DiscreteUniformPrior(4), init);

    roel::poet::PoetConfig poet;
    poet.seed = 3;
    poet.iterations = 6;
    poet.training_steps_per_iteration = 3;
    poet.reproduce_every = 2;
    poet.transfer_every = 2;
    poet.mc_lower = -10.0;  // a permissive criterion, so this short demo admits children
    poet.reproduction_threshold = -10.0;

    roel::exec::ThreadExecutor executor;
    roel::poet::POET<hill::HillCart, decltype(agent)> loop(poet, hill::HillEncoding{}, agent, executor);
    loop.run();
    std::printf("POET + DADS on HillCart: %d iterations, %zu active pairs, %zu archived\n", loop.iteration(),
                loop.active().size(), loop.archive().size());
    for (const auto& p : loop.active())
      std::printf("  pair %llu  %-16s intrinsic reward per step %.3f\n", static_cast<unsigned long long>(p.id),
                  p.encoding.name().c_str(), p.score());
    if (loop.active().size() < 2) {
      std::fprintf(stderr, "custom_env: expected reproduction to admit at least one child\n");
      return 1;
    }
  } catch (const roel::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
  return 0;
}
