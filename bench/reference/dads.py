#!/usr/bin/python3
"""PyTorch reference of the DADS reward kernel (paper eq. 3), the way the DADS reference computes
it: inputs tiled L times and run as one forward pass, mixture log-density via logsumexp, then
r = log(L+1) - log(1 + sum_i exp(clip(l_i - l, -50, 50))).

Peers of roel's kernel, each under its own name:
  BM_dads_reward_*                      the straightforward port (the DADS reference's way), fp32
  BM_dads_reward_*_bf16                 the same inside torch.autocast("cpu", dtype=bfloat16)
  BM_dads_reward_one_hot_split_fp32     the strongest fp32 port a user would write: the first
                                        layer's state part W_s·s + b once per transition, each
                                        one-hot skill's part a column of W_z added to it, the rest
                                        in chunks of 2 skills × 256 transitions (as roel does)
  BM_dads_reward_one_hot_split_bf16     that port inside autocast

Same sizes as bench/bench_dads.cpp: 256 transitions, observation 24, skill 20, dynamics
44 -> 512 -> 512 -> (4 logits + 4 x 24 means), fixed unit variance. One thread.
Prints one JSON object: {Google Benchmark name: mean seconds per iteration} — wall-clock
seconds, or with --cpu the process CPU seconds (Google Benchmark's "CPU" column: the fairer
figure when the machine is shared).

Run:  env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE OPENBLAS_NUM_THREADS=1 \
        /usr/bin/python3 bench/reference/dads.py
"""
import json
import math
import sys
import time

import torch

torch.set_num_threads(1)
torch.manual_seed(0)

OBS, SKILLS, B, HIDDEN, K = 24, 20, 256, 512, 4


class SkillDynamics(torch.nn.Module):
    def __init__(self):
        super().__init__()
        self.net = torch.nn.Sequential(
            torch.nn.Linear(OBS + SKILLS, HIDDEN), torch.nn.ReLU(),
            torch.nn.Linear(HIDDEN, HIDDEN), torch.nn.ReLU(),
            torch.nn.Linear(HIDDEN, K + K * OBS))
        self.register_buffer("in_mean", torch.zeros(OBS))
        self.register_buffer("in_var", torch.ones(OBS))
        self.register_buffer("out_mean", torch.zeros(OBS))
        self.register_buffer("out_var", torch.ones(OBS))

    def log_prob(self, s, z, delta):
        """log q(delta | s, z), inference-mode normalization, fixed unit variance."""
        s = (s - self.in_mean) / torch.sqrt(self.in_var + 1e-3)
        t = (delta - self.out_mean) / torch.sqrt(self.out_var + 1e-3)
        out = self.net(torch.cat([s, z], dim=1))
        logits = torch.log_softmax(out[:, :K], dim=1)
        means = out[:, K:].reshape(-1, K, OBS)
        comp = -0.5 * ((t.unsqueeze(1) - means) ** 2).sum(-1) - 0.5 * OBS * math.log(2 * math.pi)
        return torch.logsumexp(logits + comp, dim=1)


def dads_reward(dyn, s, s_next, z, alt_z, num_reps):
    delta = s_next - s
    logp = dyn.log_prob(s, z, delta)
    logp_alt = dyn.log_prob(s.repeat(num_reps, 1), alt_z, delta.repeat(num_reps, 1))
    logp_alt = logp_alt.reshape(num_reps, -1)
    return math.log(num_reps + 1) - torch.log(
        1 + torch.exp(torch.clamp(logp_alt - logp.reshape(1, -1), -50, 50)).sum(0))


def dads_reward_one_hot_split(dyn, s, s_next, skill_index, chunk=2):
    """Eq. 3 over all one-hot skills with the first layer split, chunked over skills."""
    s_n = (s - dyn.in_mean) / torch.sqrt(dyn.in_var + 1e-3)
    t = ((s_next - s) - dyn.out_mean) / torch.sqrt(dyn.out_var + 1e-3)
    first, hidden, last = dyn.net[0], dyn.net[2], dyn.net[4]
    state_part = torch.nn.functional.linear(s_n, first.weight[:, :OBS], first.bias)  # B x H, once
    skill_columns = first.weight[:, OBS:].t()  # SKILLS x H: W_z e_k
    ell = []
    for k0 in range(0, SKILLS, chunk):
        h = torch.relu(state_part.unsqueeze(0) + skill_columns[k0:k0 + chunk].unsqueeze(1))
        out = last(torch.relu(hidden(h.reshape(-1, HIDDEN)))).float()
        logits = torch.log_softmax(out[:, :K], dim=1)
        means = out[:, K:].reshape(-1, K, OBS)
        comp = -0.5 * ((t.repeat(out.shape[0] // B, 1).unsqueeze(1) - means) ** 2).sum(-1) \
            - 0.5 * OBS * math.log(2 * math.pi)
        ell.append(torch.logsumexp(logits + comp, dim=1).reshape(-1, B))
    ell = torch.cat(ell, dim=0)  # SKILLS x B
    true = ell.gather(0, skill_index.view(1, -1))
    return math.log(SKILLS) - torch.log(torch.exp(torch.clamp(ell - true, -50, 50)).sum(0))


CLOCK = time.process_time if "--cpu" in sys.argv else time.perf_counter


def timeit(fn, min_seconds=2.0, min_iterations=5):
    fn()  # warm up
    n, start = 0, CLOCK()
    while True:
        fn()
        n += 1
        elapsed = CLOCK() - start
        if elapsed >= min_seconds and n >= min_iterations:
            return elapsed / n


def main():
    dyn = SkillDynamics()
    s = torch.randn(B, OBS)
    s_next = s + 0.1 * torch.randn(B, OBS)
    results = {}
    with torch.no_grad():
        # 20 one-hot skills, all others enumerated by rolling (L = 19), as the reference.
        idx = torch.randint(0, SKILLS, (B,))
        z = torch.nn.functional.one_hot(idx, SKILLS).float()
        reps = SKILLS - 1

        def one_hot():
            alt = torch.cat([torch.roll(z, i, dims=1) for i in range(1, reps + 1)], dim=0)
            return dads_reward(dyn, s, s_next, z, alt, reps)

        results["BM_dads_reward_one_hot_enumerated"] = timeit(one_hot)
        with torch.autocast("cpu", dtype=torch.bfloat16):
            results["BM_dads_reward_one_hot_enumerated_bf16"] = timeit(one_hot)

        def split():
            return dads_reward_one_hot_split(dyn, s, s_next, idx)

        # The split port computes the same rewards as the straightforward one.
        assert torch.allclose(split(), one_hot(), atol=1e-3), "split port disagrees"
        results["BM_dads_reward_one_hot_split_fp32"] = timeit(split)
        with torch.autocast("cpu", dtype=torch.bfloat16):
            results["BM_dads_reward_one_hot_split_bf16"] = timeit(split)
        # Continuous 20-d skills, L = 100 prior samples per transition.
        # The alternatives are drawn once, outside the timing, as in bench_dads.cpp.
        zc = torch.rand(B, SKILLS) * 2 - 1
        alt_c = torch.rand(100 * B, SKILLS) * 2 - 1

        def continuous():
            return dads_reward(dyn, s, s_next, zc, alt_c, 100)

        results["BM_dads_reward_continuous_L100"] = timeit(continuous)
        with torch.autocast("cpu", dtype=torch.bfloat16):
            results["BM_dads_reward_continuous_L100_bf16"] = timeit(continuous)
    json.dump(results, sys.stdout)
    print()


if __name__ == "__main__":
    main()
