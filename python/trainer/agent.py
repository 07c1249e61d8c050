"""SAC and DDPG updates, with the Q-filtered behaviour-cloning loss of SILP (paper Eq. 3-4,
after Nair et al. 2018).

Actor loss with demonstrations (methods silp and bc's fine-tuning):
``lambda1 * sum_i J_i + lambda2 * sum_{demo rows} Qf_i * ||pi(s_i) - a_i||^2``, where
``J_i = -Q(s_i, pi(s_i))`` (DDPG) or ``alpha * log pi(a~|s_i) - min Q(s_i, a~)`` (SAC),
``Qf_i = 1[Q(s_i, a_i) > Q(s_i, pi(s_i))]`` (with ``q_filter_return``: ``max(Q(s_i, a_i), G_i)``
on the left, G_i the known return of the demo's path, Batch.demo_return) and, for SAC, ``pi(s)`` in the BC and filter terms
is the deterministic action ``tanh(mu(s))``. lambda1 = 0.004 ~ 1/256 and lambda2 = 0.03125 =
1/32 make the sums act like means (DESIGN.md). Without demonstrations the actor loss is the
usual mean of ``J_i``.
"""

from __future__ import annotations

import copy
import operator
import warnings
from functools import reduce
from typing import NamedTuple

import numpy as np
import torch
from torch import nn

from trainer.config import TrainConfig
from trainer.manual_ddpg import ManualDDPG
from trainer.manual_sac import ManualSAC
from trainer.networks import Actor, Critic, GoalDelta, fold_goal_delta
from trainer.normalizer import Normalizer
from trainer.provenance import cpu_bf16_native
from trainer.replay import ACT, OBS, Batch


class TensorBatch(NamedTuple):
    obs: torch.Tensor
    act: torch.Tensor
    rew: torch.Tensor
    next_obs: torch.Tensor
    done: torch.Tensor
    steps: torch.Tensor
    demo_return: torch.Tensor


def to_tensors(b: Batch, device: torch.device) -> TensorBatch:
    return TensorBatch(*(torch.as_tensor(x, dtype=torch.float32, device=device) for x in b))


def bc_loss(pi_demo: torch.Tensor, a_demo: torch.Tensor, q_filter: torch.Tensor) -> torch.Tensor:
    """Sum over demo rows of ``Qf * ||pi(s) - a||^2`` (paper Eq. 2 under the filter of Eq. 4)."""
    return (q_filter * ((pi_demo - a_demo) ** 2).sum(-1)).sum()


def polyak(target: list[torch.Tensor], source: list[torch.Tensor], tau: float) -> None:
    """``t <- t + tau (s - t)`` for every pair of parameters, in one fused multi-tensor
    kernel. Takes parameter lists made once: listing a module's parameters costs ~0.1 ms."""
    with torch.no_grad():
        torch._foreach_lerp_(target, source, tau)


class Agent:
    """Networks, optimisers and the update of one algorithm (``cfg.algo.name``)."""

    def __init__(self, cfg: TrainConfig, device: torch.device) -> None:
        self.cfg, self.device = cfg, device
        self.sac = cfg.algo.name == "sac"
        bf16 = cfg.algo.matmul_precision == "bf16"
        if bf16 and device.type == "cpu" and not cpu_bf16_native():
            warnings.warn(
                "--matmul-precision bf16 on a CPU without native bfloat16 (no AVX512-BF16/AMX): torch emulates "
                "the products, so an update runs many times slower than fp32 (the default)", RuntimeWarning, stacklevel=2)
        self.actor = Actor(OBS, ACT, cfg.algo.hidden, stochastic=self.sac, goal_delta=cfg.algo.goal_delta, bf16=bf16).to(device)
        self.critics = nn.ModuleList([
            Critic(OBS, ACT, cfg.algo.hidden, cfg.algo.critic_layer_norm, cfg.algo.goal_delta, bf16)
            for _ in range(2 if self.sac else 1)
        ]).to(device)
        self.critics_target = copy.deepcopy(self.critics)
        self.actor_target = None if self.sac else copy.deepcopy(self.actor)
        # Weight averages of the actor for evaluation only (``actor_ema``)
        self.actor_emas = [copy.deepcopy(self.actor).requires_grad_(False) for _ in cfg.eval.actor_ema]
        # (target, source) parameter lists of the Polyak updates after each step; parameters are
        # updated and loaded in place, so the lists stay valid.
        self.critic_pairs: tuple[list[torch.Tensor], list[torch.Tensor]] = (list(self.critics_target.parameters()), list(self.critics.parameters()))
        self.actor_target_params: list[torch.Tensor] | None = None if self.actor_target is None else list(self.actor_target.parameters())
        self.ema_params: list[list[torch.Tensor]] = [list(e.parameters()) for e in self.actor_emas]
        # fused Adam: one kernel per step instead of one per tensor (CPU and CUDA, torch >= 2.4)
        self.actor_params: list[torch.Tensor] = list(self.actor.parameters())
        self.actor_opt = torch.optim.Adam(self.actor_params, lr=cfg.algo.actor_lr, fused=True)
        self.critic_opt = torch.optim.Adam(self.critics.parameters(), lr=cfg.algo.critic_lr, fused=True)
        self.log_alpha = torch.zeros(1, device=device, requires_grad=True)
        self.alpha_opt = torch.optim.Adam([self.log_alpha], lr=cfg.algo.alpha_lr)
        self.target_entropy = float(cfg.algo.target_entropy)
        self.norm = Normalizer(OBS, cfg.algo.obs_norm, device)
        self.manual = None if not cfg.manual_update else ManualSAC(self) if self.sac else ManualDDPG(self)
        self.generator = torch.Generator(device)
        """Every random draw of the agent (SAC's exploration and reparameterisation noise).
        It starts where torch's global generator stands after the networks' initialisation,
        so a lone agent draws what it would have drawn from the global generator, and
        several agents in one process (a population) draw independently of each other."""
        self.generator.set_state(torch.get_rng_state() if device.type == "cpu" else torch.cuda.get_rng_state(device))

    # ---- acting -------------------------------------------------------------------------
    @torch.no_grad()
    def act(self, obs: np.ndarray, explore: bool, rng: np.random.Generator, actor: nn.Module | None = None) -> np.ndarray:
        """Actions for a batch of states; ``actor`` (an actor average or a kept copy of the
        same architecture) gives the deterministic action instead of the training actor."""
        o = self.norm(torch.as_tensor(obs, dtype=torch.float32, device=self.device))
        if actor is not None:
            if explore:
                raise ValueError("only the training actor explores; other actors act deterministically (explore=False)")
            return actor(o).cpu().numpy().astype(np.float64)
        if not explore:
            return self.actor(o).cpu().numpy().astype(np.float64)
        if self.sac:
            a = self.actor.sample(o, self.generator)[0].cpu().numpy().astype(np.float64)
            return a
        a = self.actor(o).cpu().numpy().astype(np.float64)
        a = np.clip(a + rng.normal(0.0, self.cfg.algo.ddpg_noise, a.shape), -1.0, 1.0)
        rand = rng.random(len(a)) < self.cfg.algo.ddpg_epsilon
        a[rand] = rng.uniform(-1.0, 1.0, (int(rand.sum()), ACT))
        return a

    # ---- learning -----------------------------------------------------------------------
    def q_min(self, critics: nn.ModuleList, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
        qs = [c(obs, act) for c in critics]
        return torch.min(qs[0], qs[1]) if len(qs) == 2 else qs[0]

    @torch.no_grad()
    def td_target(self, b: TensorBatch, alpha: torch.Tensor) -> torch.Tensor:
        """The critics' regression target ``r + gamma^k (1 - done) Q'(s', a')`` (soft, with
        ``-alpha log pi(a'|s')``, for SAC)."""
        if self.sac:
            a2, logp2, _ = self.actor.sample(b.next_obs, self.generator)
            q_next = self.q_min(self.critics_target, b.next_obs, a2) - alpha * logp2
        else:
            assert self.actor_target is not None
            q_next = self.critics_target[0](b.next_obs, self.actor_target(b.next_obs))
        return b.rew + torch.pow(self.cfg.algo.gamma, b.steps) * (1.0 - b.done) * q_next

    def update(self, batch: Batch, n_demo: int = 0) -> dict[str, float]:
        """One gradient step on ``batch``; its last ``n_demo`` rows are demonstrations."""
        b = to_tensors(batch, self.device)
        b = b._replace(obs=self.norm(b.obs), next_obs=self.norm(b.next_obs))
        cfg = self.cfg
        if self.manual is not None:
            metrics = self.manual.update(b, n_demo)
            self.update_targets()
            return metrics
        alpha = self.log_alpha.exp().detach()
        y = self.td_target(b, alpha)
        critic_loss: torch.Tensor = reduce(operator.add, [((c(b.obs, b.act) - y) ** 2).mean() for c in self.critics])
        self.critic_opt.zero_grad(set_to_none=True)
        critic_loss.backward()
        self.critic_opt.step()

        metrics = {"losses/critic": critic_loss.detach().item()}
        if self.sac:
            a, logp, a_det = self.actor.sample(b.obs, self.generator)
            j = alpha * logp - self.q_min(self.critics, b.obs, a)
        else:
            a_det = self.actor(b.obs)
            j = -self.critics[0](b.obs, a_det)
        if n_demo > 0:
            obs_d, act_d, pi_d = b.obs[-n_demo:], b.act[-n_demo:], a_det[-n_demo:]
            with torch.no_grad():
                if cfg.method.q_filter:
                    q_demo = torch.maximum(self.q_min(self.critics, obs_d, act_d), b.demo_return[-n_demo:])
                    q_filter = (q_demo > self.q_min(self.critics, obs_d, pi_d)).float()
                else:
                    q_filter = torch.ones(n_demo, device=self.device)
            bc = bc_loss(pi_d, act_d, q_filter)
            actor_loss = cfg.method.lambda1 * j.sum() + cfg.method.lambda2 * bc
            metrics["losses/bc"] = bc.detach().item()
            metrics["charts/q_filter_rate"] = q_filter.mean().item()
        else:
            actor_loss = j.mean()
        self.actor_opt.zero_grad(set_to_none=True)
        # Gradients for the actor only: autograd skips the critics' weight gradients.
        actor_loss.backward(inputs=self.actor_params)
        self.actor_opt.step()
        metrics["losses/actor"] = actor_loss.detach().item()

        if self.sac:
            alpha_loss = -(self.log_alpha * (logp.detach() + self.target_entropy)).mean()
            self.alpha_opt.zero_grad(set_to_none=True)
            alpha_loss.backward()
            self.alpha_opt.step()
            metrics["losses/alpha"] = alpha_loss.detach().item()
            metrics["charts/alpha"] = alpha.detach().item()
        self.update_targets()
        return metrics

    def update_targets(self) -> None:
        """The Polyak steps after an update: target critics (and DDPG's target actor) by
        ``cfg.algo.tau``, then the actor averages."""
        polyak(*self.critic_pairs, self.cfg.algo.tau)
        if self.actor_target_params is not None:
            polyak(self.actor_target_params, self.actor_params, self.cfg.algo.tau)
        self.update_emas()

    def update_emas(self) -> None:
        """Moves each ``cfg.eval.actor_ema`` average towards the actor by its rate (after an actor step)."""
        for rate, params in zip(self.cfg.eval.actor_ema, self.ema_params):
            polyak(params, self.actor_params, rate)

    def bc_update(self, demo: Batch) -> dict[str, float]:
        """Pure behaviour cloning (method bc): mean squared error to the demo actions."""
        b = to_tensors(demo, self.device)
        loss = ((self.actor(self.norm(b.obs)) - b.act) ** 2).sum(-1).mean()
        self.actor_opt.zero_grad(set_to_none=True)
        loss.backward()
        self.actor_opt.step()
        self.update_emas()
        return {"losses/bc": loss.detach().item()}

    # ---- state --------------------------------------------------------------------------
    def state_dict(self) -> dict:
        d = {
            "actor": self.actor.state_dict(),
            "critics": self.critics.state_dict(),
            "critics_target": self.critics_target.state_dict(),
            "actor_opt": self.actor_opt.state_dict(),
            "critic_opt": self.critic_opt.state_dict(),
            "log_alpha": self.log_alpha.detach().clone(),
            "alpha_opt": self.alpha_opt.state_dict(),
            "obs_norm": {k: torch.as_tensor(v) for k, v in self.norm.state_dict().items()},
        }
        if self.actor_target is not None:
            d["actor_target"] = self.actor_target.state_dict()
        if self.actor_emas:
            d["actor_ema"] = [e.state_dict() for e in self.actor_emas]
        return d

    def export_actor(self, actor: nn.Module | None = None) -> Actor:
        """A copy of the actor (or of ``actor``, an average or kept copy of it, an
        :class:`Actor`) that takes raw states and has the plain layout: the goal-offset
        feature and the normaliser folded into its first layer."""
        actor = copy.deepcopy(self.actor if actor is None else actor).cpu()
        if not isinstance(actor, Actor):
            raise TypeError(f"export_actor takes an Actor, got {type(actor).__name__}")
        if isinstance(actor.pre, GoalDelta):  # obs_norm is off then (config check)
            layer = actor.body[0]
            assert isinstance(layer, nn.Linear)
            actor.body[0] = fold_goal_delta(layer)
            actor.pre = nn.Identity()
        first = actor.body[0]
        assert isinstance(first, nn.Linear)
        self.norm.fold_into(first)
        return actor

    def load_state_dict(self, d: dict) -> None:
        self.actor.load_state_dict(d["actor"])
        self.critics.load_state_dict(d["critics"])
        self.critics_target.load_state_dict(d["critics_target"])
        self.actor_opt.load_state_dict(d["actor_opt"])
        self.critic_opt.load_state_dict(d["critic_opt"])
        with torch.no_grad():
            self.log_alpha.copy_(d["log_alpha"])
        self.alpha_opt.load_state_dict(d["alpha_opt"])
        if "obs_norm" in d:  # checkpoints from before the normaliser hold none (it was off)
            self.norm.load_state_dict({k: v.numpy() for k, v in d["obs_norm"].items()})
        if self.actor_target is not None:
            self.actor_target.load_state_dict(d["actor_target"])
        # The config identity (checkpoint.load) has already matched cfg.eval.actor_ema.
        for ema, sd in zip(self.actor_emas, d.get("actor_ema", [])):
            ema.load_state_dict(sd)
