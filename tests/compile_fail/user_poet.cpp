// A user's environment and learner plugged into POET<Env, Learner>, complete except for the one
// member the build leaves out (ROEL_OMIT_*), so the concept diagnostics a user meets first can be
// checked: the compile must fail with a message naming that member (compile_fail/CMakeLists.txt).
// Built with nothing left out, it must compile: the fixture itself is sound.
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>
#include <roel/poet.hpp>

// <roel/poet.hpp> is the generic loop: a user's environment must not pay for Box2D (b2_math.h is
// included by every Box2D header the walker uses).
#ifdef B2_MATH_H
#error "<roel/poet.hpp> includes Box2D"
#endif

namespace user {

/// The fewest members an encoding needs under PATA-EC: no `distance`.
struct RoomEncoding {
  int size = 1;
  bool operator==(const RoomEncoding&) const = default;
  RoomEncoding mutate(roel::Rng&) const { return {size + 1}; }
  std::string name() const { return "room" + std::to_string(size); }
  std::string to_json() const { return nlohmann::json{{"size", size}}.dump(); }
  static RoomEncoding from_json(const std::string& text) { return {nlohmann::json::parse(text).at("size").get<int>()}; }
};
#ifdef ROEL_WITH_DISTANCE
double distance(const RoomEncoding& a, const RoomEncoding& b) {
  return a.size > b.size ? a.size - b.size : b.size - a.size;
}
#endif

struct Room {
  using Encoding = RoomEncoding;
  static constexpr int observation_dim = 1;
  static constexpr int action_dim = 1;
  Room(const RoomEncoding& e, std::uint64_t) : encoding_(e) {}
  void reset(roel::Rng&) { obs_.setZero(); }
#ifndef ROEL_OMIT_STEP
  roel::StepResult step(roel::ConstVectorRef a) {
    obs_(0) += a(0);
    return {0.0f, false, true};
  }
#endif
  const roel::Vector& observation() const { return obs_; }
  const RoomEncoding& encoding() const { return encoding_; }
  RoomEncoding encoding_;
  roel::Vector obs_ = roel::Vector::Zero(1);
};

struct Walker {
  double skill = 0;
  void train(Room&, int steps, roel::Rng&) { skill += steps; }
#ifndef ROEL_OMIT_SCORE
  double score(Room&, roel::Rng&) const { return skill; }
#endif
  void save(roel::io::TensorFile& f, const std::string& p) const {
    f.tensors.push_back({p + ".skill", {1}, {static_cast<float>(skill)}});
  }
  void load(const roel::io::TensorFile& f, const std::string& p) { skill = f.find(p + ".skill")->data.at(0); }
};

}  // namespace user

#ifdef ROEL_ENCODING_DISTANCE
using Novelty = roel::poet::EncodingDistance;
#else
using Novelty = roel::poet::PataEc;
#endif

int main() {
  roel::exec::SerialExecutor serial;
  roel::poet::PoetConfig config;
  config.iterations = 1;
  roel::poet::POET<user::Room, user::Walker, Novelty, roel::exec::SerialExecutor> poet(config, user::RoomEncoding{}, {},
                                                                                       serial);
  poet.step();
  return poet.iteration() == 1 ? 0 : 1;
}
