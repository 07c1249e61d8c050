"""Actor and critic MLPs (IJCNN 2020: hidden (512, 256, 64), ReLU, tanh actor output)."""

from __future__ import annotations

import math

import torch
from torch import nn

from trainer.model_features import FEATURES, ModelFeatures

LOG_STD_MIN, LOG_STD_MAX = -20.0, 2.0


def mlp(sizes: list[int], layer_norm: bool = False) -> nn.Sequential:
    """Linear layers with ReLU between them; ``layer_norm`` puts a LayerNorm (Ba et al.
    2016) before each ReLU, as in the critics of RLPD (Ball et al. 2023) and BRO (Nauman et
    al. 2024)."""
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2:
            if layer_norm:
                layers.append(nn.LayerNorm(sizes[i + 1]))
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class Actor(nn.Module):
    """Deterministic (DDPG) or tanh-Gaussian (SAC) policy. ``forward`` gives the
    deterministic action ``tanh(mu(s))`` in both cases; that is what evaluation, the BC
    target of SAC and the exported policy use."""

    def __init__(self, obs_dim: int, act_dim: int, hidden: tuple[int, ...], stochastic: bool) -> None:
        super().__init__()
        self.stochastic = stochastic
        self.body = mlp([obs_dim, *hidden])
        self.body.append(nn.ReLU())
        self.mu = nn.Linear(hidden[-1], act_dim)
        self.log_std = nn.Linear(hidden[-1], act_dim) if stochastic else None

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return torch.tanh(self.mu(self.body(obs)))

    def sample(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """SAC: a reparameterised sample, its log-probability (with the tanh correction of
        Haarnoja et al. 2018, App. C), and the deterministic action."""
        h = self.body(obs)
        mu = self.mu(h)
        assert self.log_std is not None
        log_std = self.log_std(h).clamp(LOG_STD_MIN, LOG_STD_MAX)
        std = log_std.exp()
        u = mu + std * torch.randn_like(mu)
        a = torch.tanh(u)
        logp = (-0.5 * ((u - mu) / std) ** 2 - log_std - 0.5 * math.log(2 * math.pi)).sum(-1)
        logp = logp - (2 * (math.log(2) - u - nn.functional.softplus(-2 * u))).sum(-1)
        return a, logp, torch.tanh(mu)


class Critic(nn.Module):
    """Q(s, a); SAC uses two (clipped double Q), DDPG one. With ``model_features`` the
    input also holds f_s's predicted end-effector and its offset to the goal
    (trainer/model_features.py)."""

    def __init__(
        self, obs_dim: int, act_dim: int, hidden: tuple[int, ...], layer_norm: bool = False, model_features: bool = False
    ) -> None:
        super().__init__()
        self.features = ModelFeatures() if model_features else None
        extra = FEATURES if model_features else 0
        self.q = mlp([obs_dim + act_dim + extra, *hidden, 1], layer_norm)

    def forward(self, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
        parts = [obs, act] if self.features is None else [obs, act, self.features(obs, act)]
        return self.q(torch.cat(parts, dim=-1)).squeeze(-1)
