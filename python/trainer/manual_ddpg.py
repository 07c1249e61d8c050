"""The DDPG update with hand-written gradients: the losses of ``Agent.update`` for
``algo="ddpg"`` (trainer/agent.py), through the explicit forward and backward passes of
trainer/manual_sac.py (why: see there).

One critic, a deterministic actor ``a = tanh(mu(s))`` and a target of each:
``y = r + gamma^k (1 - done) Q'(s', pi'(s'))``, the critic loss ``mean((Q(s, a) - y)^2)``,
and the actor loss ``-mean Q(s, pi(s))`` or, with demos, ``lambda1 * sum(-Q(s, pi(s))) +
lambda2 * BC`` (Eq. 4, the Q-filter on the updated critic). ``d tanh(mu) / d mu = 1 - a^2``.
The Q-filter's ``Q(s_d, pi(s_d))`` is the actor pass's own value on the demo rows (the same
input, so the same number up to GEMM rounding); ``Q(s_d, a_d)`` rides along as extra rows of
that pass. Tested against autograd in tests/python/test_manual_sac.py.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch

from trainer.config import manual_supported
from trainer.gemm import Gemm
from trainer.manual_sac import Tape, adam_step, assign, backward, forward, linears

if TYPE_CHECKING:
    from trainer.agent import Agent, TensorBatch


class ManualDDPG:
    """``Agent.update`` for DDPG with explicit gradients; views of the agent's networks, the
    agent's own optimisers (checkpoints and exports are unchanged). The caller does the
    Polyak steps of both targets."""

    def __init__(self, agent: "Agent") -> None:
        if not manual_supported(agent.cfg) or agent.actor_target is None:
            raise ValueError("manual DDPG update: this configuration needs the autograd update")
        self.agent = agent
        self.actor_body = linears(agent.actor.body)
        self.target_body = linears(agent.actor_target.body)
        self.critic = linears(agent.critics[0].q)
        self.target = linears(agent.critics_target[0].q)
        self.pre = agent.actor.pre  # the critics' pre is the same map (GoalDelta or identity)
        self.gemm = Gemm(agent.cfg.run.gemm, agent.cfg.run.threads)

    def q(self, layers: list, x: torch.Tensor, act: torch.Tensor, tape: Tape | None = None) -> torch.Tensor:
        return forward(layers, torch.cat([x, act], -1), relu_last=False, tape=tape, gemm=self.gemm).squeeze(-1)

    @torch.no_grad()
    def update(self, b: "TensorBatch", n_demo: int) -> dict[str, float]:
        ag, cfg = self.agent, self.agent.cfg
        actor, actor_t = ag.actor, ag.actor_target
        assert actor_t is not None
        n = len(b.obs)
        x, x2 = self.pre(b.obs), self.pre(b.next_obs)

        # TD target (Agent.td_target)
        g = self.gemm
        a2 = torch.tanh(g.linear(forward(self.target_body, x2, relu_last=True, gemm=g), actor_t.mu.weight, actor_t.mu.bias))
        y = b.rew + torch.pow(cfg.algo.gamma, b.steps) * (1.0 - b.done) * self.q(self.target, x2, a2)

        # critic: mean((Q - y)^2)
        tape = Tape()
        err = self.q(self.critic, x, b.act, tape) - y
        grads, _ = backward(self.critic, tape, (2.0 / n * err).unsqueeze(-1), relu_last=False, gemm=g)
        assign(self.critic, grads)
        adam_step(ag.critic_opt)
        metrics = {"losses/critic": (err * err).mean().item()}

        # actor: the updated critic at (s, pi(s)), and at (s_d, a_d) for the Q-filter
        atape = Tape()
        h = forward(self.actor_body, x, relu_last=True, tape=atape, gemm=g)
        a = torch.tanh(g.linear(h, actor.mu.weight, actor.mu.bias))
        ctape = Tape()
        if n_demo > 0:
            obs_d, act_d, pi_d = x[-n_demo:], b.act[-n_demo:], a[-n_demo:]
            q, qd = torch.split(self.q(self.critic, torch.cat([x, obs_d]), torch.cat([a, act_d]), ctape), [n, n_demo])
        else:
            q = self.q(self.critic, x, a, ctape)
        w = cfg.method.lambda1 if n_demo > 0 else 1.0 / n
        g_mu_bc = None
        if n_demo > 0:
            if cfg.method.q_filter:
                q_filter = (torch.maximum(qd, b.demo_return[-n_demo:]) > q[-n_demo:]).float()
            else:
                q_filter = torch.ones(n_demo, device=x.device)
            diff = pi_d - act_d
            bc = (q_filter * (diff * diff).sum(-1)).sum()
            actor_loss = cfg.method.lambda1 * (-q).sum() + cfg.method.lambda2 * bc
            g_mu_bc = (cfg.method.lambda2 * 2.0) * q_filter.unsqueeze(-1) * diff * (1.0 - pi_d * pi_d)
            metrics["losses/bc"] = bc.item()
            metrics["charts/q_filter_rate"] = q_filter.mean().item()
        else:
            actor_loss = (-q).mean()
        na = b.act.shape[-1]
        cols = slice(x.shape[-1], x.shape[-1] + na)
        d = torch.full((n, 1), -w, device=x.device, dtype=q.dtype)
        _, da = backward(self.critic, ctape, d, relu_last=False, weights=False, input_cols=cols, rows=n, gemm=g)
        assert da is not None
        g_mu = da * (1.0 - a * a)
        if g_mu_bc is not None:
            g_mu[-n_demo:] += g_mu_bc
        actor.mu.weight.grad, actor.mu.bias.grad = g.mm(g_mu.t(), h), g_mu.sum(0)
        grads, _ = backward(self.actor_body, atape, g.mm(g_mu, actor.mu.weight), relu_last=True, gemm=g)
        assign(self.actor_body, grads)
        adam_step(ag.actor_opt)
        metrics["losses/actor"] = actor_loss.item()
        return metrics
