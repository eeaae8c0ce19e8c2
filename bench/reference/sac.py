"""PyTorch reference for bench/bench_sac.cpp: the same SAC update — actor and twin critics
(512, 512), batch 256, 24-d observation + 20-d one-hot skill, 4-d action, tanh-Gaussian
actor with log-std clipped to [-20, 2], TD targets from Polyak target critics (tau 0.005),
Adam 3e-4 for critics, actor and log alpha (learned, target entropy -|A|) — in the usual
PyTorch form (Spinning Up / pranz24 style: critics frozen during the actor step), one thread.
Prints one JSON object mapping the Google Benchmark names of bench_sac.cpp to mean seconds per
iteration: `sac_update` in fp32 and `sac_update_bf16` with every forward pass inside
torch.autocast("cpu", dtype=torch.bfloat16) (backward outside it, as PyTorch's docs ask)."""
import json
import math
import sys

import torch
import torch.nn.functional as F

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from timing import time_per_iteration  # noqa: E402

torch.set_num_threads(1)
torch.manual_seed(1)

OBS, SKILL, ACT, BATCH, HIDDEN = 24, 20, 4, 256, 512
GAMMA, TAU, LR = 0.99, 0.005, 3e-4


def mlp(inputs, outputs):
    return torch.nn.Sequential(
        torch.nn.Linear(inputs, HIDDEN), torch.nn.ReLU(),
        torch.nn.Linear(HIDDEN, HIDDEN), torch.nn.ReLU(),
        torch.nn.Linear(HIDDEN, outputs))


actor = mlp(OBS + SKILL, 2 * ACT)
q1, q2 = mlp(OBS + SKILL + ACT, 1), mlp(OBS + SKILL + ACT, 1)
q1_target, q2_target = mlp(OBS + SKILL + ACT, 1), mlp(OBS + SKILL + ACT, 1)
q1_target.load_state_dict(q1.state_dict())
q2_target.load_state_dict(q2.state_dict())
for p in list(q1_target.parameters()) + list(q2_target.parameters()):
    p.requires_grad_(False)
critic_parameters = list(q1.parameters()) + list(q2.parameters())
log_alpha = torch.tensor([math.log(0.1)], requires_grad=True)
actor_optimizer = torch.optim.Adam(actor.parameters(), lr=LR)
critic_optimizer = torch.optim.Adam(critic_parameters, lr=LR)
alpha_optimizer = torch.optim.Adam([log_alpha], lr=LR)
target_entropy = -float(ACT)

obs = torch.rand(BATCH, OBS) * 2 - 1
next_obs = torch.rand(BATCH, OBS) * 2 - 1
skill = F.one_hot(torch.randint(0, SKILL, (BATCH,)), SKILL).float()
action = torch.rand(BATCH, ACT) * 2 - 1
reward = torch.rand(BATCH, 1) * 2 - 1
terminated = torch.zeros(BATCH, 1)
policy_input = torch.cat([obs, skill], 1)
next_policy_input = torch.cat([next_obs, skill], 1)
LOG2 = math.log(2.0)
HALF_LOG_2PI = 0.5 * math.log(2 * math.pi)


def sample(x):
    mean, log_std = actor(x).chunk(2, dim=1)
    log_std = log_std.clamp(-20.0, 2.0)
    eps = torch.randn_like(mean)
    u = mean + log_std.exp() * eps
    a = torch.tanh(u)
    log_prob = (-0.5 * eps.pow(2) - log_std - HALF_LOG_2PI
                - 2.0 * (LOG2 - u - F.softplus(-2.0 * u))).sum(1, keepdim=True)
    return a, log_prob


def update(bf16=False):
    autocast = lambda: torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16)  # noqa: E731
    alpha = log_alpha.exp().detach()
    with torch.no_grad(), autocast():
        next_a, next_log_prob = sample(next_policy_input)
        x = torch.cat([next_policy_input, next_a.to(next_policy_input.dtype)], 1)
        soft_value = torch.min(q1_target(x), q2_target(x)).float() - alpha * next_log_prob.float()
        y = reward + GAMMA * (1.0 - terminated) * soft_value
    with autocast():
        x = torch.cat([policy_input, action], 1)
        critic_loss = (q1(x).float() - y).pow(2).mean() + (q2(x).float() - y).pow(2).mean()
    critic_optimizer.zero_grad()
    critic_loss.backward()
    critic_optimizer.step()

    for p in critic_parameters:
        p.requires_grad_(False)
    with autocast():
        a, log_prob = sample(policy_input)
        log_prob = log_prob.float()
        x = torch.cat([policy_input, a.float()], 1)
        actor_loss = (alpha * log_prob - torch.min(q1(x), q2(x)).float()).mean()
    actor_optimizer.zero_grad()
    actor_loss.backward()
    actor_optimizer.step()
    for p in critic_parameters:
        p.requires_grad_(True)

    alpha_loss = -(log_alpha * (log_prob.detach() + target_entropy)).mean()
    alpha_optimizer.zero_grad()
    alpha_loss.backward()
    alpha_optimizer.step()

    with torch.no_grad():
        for net, target in ((q1, q1_target), (q2, q2_target)):
            for p, pt in zip(net.parameters(), target.parameters()):
                pt.mul_(1.0 - TAU).add_(p, alpha=TAU)


print(json.dumps({"sac_update": time_per_iteration(update, min_seconds=2.0),
                  "sac_update_bf16": time_per_iteration(lambda: update(bf16=True), min_seconds=2.0)}))
