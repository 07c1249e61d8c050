"""Actor and critic MLPs (IJCNN 2020: hidden (512, 256, 64), ReLU, tanh actor output)."""

from __future__ import annotations

import math

import torch
from torch import nn

from silp import STATE_DIM
from silp.obs import EE, GOAL


LOG_STD_MIN, LOG_STD_MAX = -20.0, 2.0


class BF16Linear(nn.Linear):
    """A Linear whose matrix product runs in bfloat16: weights, bias and gradients stay
    float32 (the optimiser sees float32), input and output are float32, only the GEMM's
    operands are rounded to bfloat16 (8-bit mantissa; products accumulate in float32 inside
    oneDNN). On CPUs with AVX512-BF16 or AMX the product runs 2-2.5x faster than in float32.
    Its state dict is a plain Linear's, so exported actors keep their format."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        bf = torch.bfloat16
        return nn.functional.linear(x.to(bf), self.weight.to(bf), self.bias.to(bf)).float()


def mlp(sizes: list[int], layer_norm: bool = False, bf16: bool = False, bf16_last: bool = False) -> nn.Sequential:
    """Linear layers with ReLU between them; ``layer_norm`` puts a LayerNorm (Ba et al.
    2016) before each ReLU, as in the critics of RLPD (Ball et al. 2023) and BRO (Nauman et
    al. 2024). ``bf16`` makes the hidden-to-hidden layers :class:`BF16Linear`: not the
    first (it reads the raw state, whose positions need float32's resolution) and not the
    last unless ``bf16_last`` (a Q-value of -25 has a bfloat16 step of 0.125)."""
    layers: list[nn.Module] = []
    n = len(sizes) - 1
    for i in range(n):
        low = bf16 and i > 0 and (i < n - 1 or bf16_last)
        layers.append((BF16Linear if low else nn.Linear)(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2:
            if layer_norm:
                layers.append(nn.LayerNorm(sizes[i + 1]))
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


GOAL_DELTA_SCALE = 10.0
"""Scale of the goal-offset input feature: ``10 (g - ee)``, the offset in decimetres."""


class GoalDelta(nn.Module):
    """Appends ``GOAL_DELTA_SCALE * (g - ee)`` to the 15-d state (option ``goal_delta``).
    A linear function of the state, so an actor's first layer absorbs it exactly on export
    (:func:`fold_goal_delta`); what it changes is the conditioning: the network no longer
    has to learn equal and opposite weights on ee and g to locate the goal to a centimetre."""

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return torch.cat([obs, GOAL_DELTA_SCALE * (obs[..., GOAL] - obs[..., EE])], -1)


def fold_goal_delta(first: nn.Linear) -> nn.Linear:
    """A Linear on the 15-d state equal to ``first`` applied to ``GoalDelta()(state)``."""
    with torch.no_grad():
        w = first.weight.double()
        extra = GOAL_DELTA_SCALE * w[:, STATE_DIM:STATE_DIM + 3]
        w15 = w[:, :STATE_DIM].clone()
        w15[:, GOAL] += extra
        w15[:, EE] -= extra
        # skip_init: no draw from torch's global generator (an export mid-run must not move it)
        out = torch.nn.utils.skip_init(nn.Linear, STATE_DIM, first.out_features, device=first.weight.device)
        out.weight.copy_(w15.float())
        out.bias.copy_(first.bias)
    return out


def noise(like: torch.Tensor, generator: torch.Generator | None) -> torch.Tensor:
    """A standard normal tensor shaped like ``like`` drawn from ``generator`` (None: torch's
    global generator): ``torch.randn_like`` with a generator."""
    return torch.randn(like.shape, generator=generator, dtype=like.dtype, device=like.device)


LOG_2PI_HALF = 0.5 * math.log(2 * math.pi)


def squashed_logp(u: torch.Tensor, mu: torch.Tensor, std: torch.Tensor, log_std: torch.Tensor) -> torch.Tensor:
    """log pi(tanh(u)) of a tanh-squashed diagonal Gaussian N(mu, std^2) sampled at ``u``,
    summed over the last dimension, with the tanh correction of Haarnoja et al. 2018,
    App. C in its stable form ``2 (log 2 - u - softplus(-2u))``."""
    logp = (-0.5 * ((u - mu) / std) ** 2 - log_std - LOG_2PI_HALF).sum(-1)
    return logp - (2 * (math.log(2) - u - nn.functional.softplus(-2 * u))).sum(-1)


class Actor(nn.Module):
    """Deterministic (DDPG) or tanh-Gaussian (SAC) policy. ``forward`` gives the
    deterministic action ``tanh(mu(s))`` in both cases; that is what evaluation, the BC
    target of SAC and the exported policy use."""

    def __init__(
        self, obs_dim: int, act_dim: int, hidden: tuple[int, ...], stochastic: bool, goal_delta: bool = False, bf16: bool = False,
    ) -> None:
        super().__init__()
        self.stochastic = stochastic
        self.pre = GoalDelta() if goal_delta else nn.Identity()
        self.body = mlp([obs_dim + (3 if goal_delta else 0), *hidden], bf16=bf16, bf16_last=True)
        self.body.append(nn.ReLU())
        self.mu = nn.Linear(hidden[-1], act_dim)
        self.log_std = nn.Linear(hidden[-1], act_dim) if stochastic else None

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return torch.tanh(self.mu(self.body(self.pre(obs))))

    def sample(self, obs: torch.Tensor, generator: torch.Generator | None = None) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """SAC: a reparameterised sample, its log-probability (with the tanh correction of
        Haarnoja et al. 2018, App. C), and the deterministic action; the noise is drawn from
        ``generator`` (default: torch's global one)."""
        h = self.body(self.pre(obs))
        mu = self.mu(h)
        assert self.log_std is not None
        log_std = self.log_std(h).clamp(LOG_STD_MIN, LOG_STD_MAX)
        std = log_std.exp()
        u = mu + std * noise(mu, generator)
        a = torch.tanh(u)
        logp = squashed_logp(u, mu, std, log_std)
        return a, logp, torch.tanh(mu)


class Critic(nn.Module):
    """Q(s, a); SAC uses two (clipped double Q), DDPG one."""

    def __init__(
        self, obs_dim: int, act_dim: int, hidden: tuple[int, ...], layer_norm: bool = False,
        goal_delta: bool = False, bf16: bool = False,
    ) -> None:
        super().__init__()
        self.pre = GoalDelta() if goal_delta else nn.Identity()
        self.q = mlp([obs_dim + act_dim + (3 if goal_delta else 0), *hidden, 1], layer_norm, bf16=bf16)

    def forward(self, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
        return self.q(torch.cat([self.pre(obs), act], dim=-1)).squeeze(-1)
