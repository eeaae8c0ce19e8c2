// The shortest useful ROEL program: POET co-evolving BipedalWalker terrains with DADS agents
// (20 skills, no extrinsic reward), logging and checkpointing into runs/quickstart.
#include <cstdio>

#include <roel/roel.hpp>

int main() try {
  roel::poet::PoetConfig config;  // the paper's ROEL settings (appendix A.2)
  config.iterations = 2;          // a first look; the paper runs 24
  config.training_steps_per_iteration = 2;

  roel::Rng init(config.seed);
  roel::dads::DadsLearner<roel::envs::BipedalWalker> agent({}, roel::dads::DiscreteUniformPrior(20), init);
  roel::exec::ThreadExecutor executor;  // one job per ea-pair / evaluation, all cores
  roel::ROEL<> roel_run(config, roel::envs::TerrainEncoding::flat(), agent, executor);
  roel_run.run("runs/quickstart");  // config.json, metrics.jsonl, checkpoints/
} catch (const roel::Error& e) {    // bad input or I/O: one clear line, exit code 2
  std::fprintf(stderr, "error: %s\n", e.what());
  return 2;
}
