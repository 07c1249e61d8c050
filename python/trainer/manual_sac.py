"""The SAC update with hand-written gradients: the same losses as ``Agent.update``
(trainer/agent.py), computed by explicit forward and backward passes through the MLPs
instead of autograd.

Why: on one CPU thread at batch 256 an update's time is dominated by per-op overhead, not
by its GEMMs (BENCHMARKS.md: 1,243 aten calls per update, GEMMs 48 % of the
time on SB3's network). Autograd records, schedules and accumulates every op; here each
layer costs a GEMM for its output, one per gradient it needs, a bias sum and a ReLU mask,
and nothing else. The twin critics' input gradient is taken only for the action columns.

The gradients are those of the autograd losses (tested to float rounding against
``Agent.update``, tests/python/test_manual_sac.py), with the closed forms of the SAC
terms: for ``u = mu + std * eps``, ``a = tanh(u)`` and ``logp`` as in ``Actor.sample``,
``d logp / du = 2 a`` (the tanh correction of Haarnoja et al. 2018, App. C; the Gaussian
term ``-eps^2 / 2`` does not depend on mu or std once u is reparameterised), ``d logp /
d log_std = -1`` per component, and ``du / d log_std = std * eps`` (zero where the clamp to
[LOG_STD_MIN, LOG_STD_MAX] is active). ``torch.min``'s gradient goes to the smaller critic,
half to each on a tie, as autograd does; each critic's backward pass takes only the rows
whose gradient it gets. The products run on the BLAS ``gemm`` picks
(trainer/gemm.py). ``BF16Linear`` layers run their backward GEMMs
in bfloat16 too, as autograd does through their casts.

Covers SAC with plain MLP critics (no ``critic_layer_norm``); ``config.manual_supported``
says whether a config is covered.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch
from torch import nn

from trainer.config import manual_supported
from trainer.gemm import TORCH, Gemm
from trainer.networks import LOG_STD_MAX, LOG_STD_MIN, BF16Linear, noise, squashed_logp

if TYPE_CHECKING:
    from trainer.agent import Agent, TensorBatch

BF16 = torch.bfloat16
NARROW = 32
"""Input widths below which :func:`backward` forms a weight gradient as a transposed product."""


def linears(seq: nn.Module | torch.Tensor) -> list[nn.Linear]:
    """The Linear layers of an MLP built by ``networks.mlp`` (an ``nn.Sequential`` of Linear
    layers with ReLU between them, nothing else); raises ``TypeError`` for anything else."""
    if not isinstance(seq, nn.Sequential):
        raise TypeError(f"manual update needs an nn.Sequential MLP, found {type(seq).__name__}")
    layers = [m for m in seq if isinstance(m, nn.Linear)]
    others = [m for m in seq if not isinstance(m, (nn.Linear, nn.ReLU))]
    if others:
        raise TypeError(f"manual update needs Linear/ReLU MLPs, found {type(others[0]).__name__}")
    return layers


class Tape:
    """What a forward pass keeps for its backward: each layer's input and weight (in the
    dtype its GEMM used) and the ReLU outputs."""

    __slots__ = ("inputs", "weights", "relu_out")

    def __init__(self) -> None:
        self.inputs: list[torch.Tensor] = []
        self.weights: list[torch.Tensor] = []
        self.relu_out: list[torch.Tensor] = []


def forward(
    layers: list[nn.Linear], x: torch.Tensor, relu_last: bool, tape: Tape | None = None, gemm: Gemm = TORCH,
) -> torch.Tensor:
    """``layers`` with ReLU between them (and after the last with ``relu_last``), as
    ``nn.Sequential`` computes it; with ``tape``, records what :func:`backward` needs.
    ``gemm`` multiplies the float32 layers (trainer/gemm.py)."""
    h = x
    n = len(layers)
    for k, lin in enumerate(layers):
        relu = k < n - 1 or relu_last
        if isinstance(lin, BF16Linear):
            inp, w = (h if h.dtype == BF16 else h.to(BF16)), lin.weight.to(BF16)
            h = nn.functional.linear(inp, w, lin.bias.to(BF16))
            # Between two bf16 layers the ReLU runs on the bf16 output: exactly what the
            # float round trip (.float(), ReLU, .to(bf16)) of BF16Linear gives, two casts less.
            if not (relu and k + 1 < n and isinstance(layers[k + 1], BF16Linear)):
                h = h.float()
        else:
            inp, w = h, lin.weight
            h = gemm.linear(h, w, lin.bias)
        if relu:
            h = h.relu_()
            if tape is not None:
                tape.relu_out.append(h)
        if tape is not None:
            tape.inputs.append(inp)
            tape.weights.append(w)
    return h


def take(t: torch.Tensor, rows: slice | torch.Tensor) -> torch.Tensor:
    """``t[rows]``: a view for a slice, ``index_select`` for row indices (the same rows as
    advanced indexing, at a fifth of its time for a 256-wide layer: 8-16 against 73-87 us,
    scratch timing on a Zen 3)."""
    return t[rows] if isinstance(rows, slice) else t.index_select(0, rows)


def backward(
    layers: list[nn.Linear], tape: Tape, d: torch.Tensor, relu_last: bool, weights: bool = True, input_cols: slice | None = None,
    rows: int | slice | torch.Tensor | None = None, gemm: Gemm = TORCH,
) -> tuple[list[tuple[torch.Tensor, torch.Tensor]], torch.Tensor | None]:
    """Backpropagates ``d`` (the loss gradient at the output) through a :func:`forward` pass.

    ``rows`` (a slice, ``n`` for the first n, or a tensor of row indices) picks the rows of
    the pass that ``d`` belongs to; the others get no gradient. Returns ``[(dW, db)]`` per
    layer (empty unless ``weights``) and, with ``input_cols``, the gradient at those columns
    of the input.
    ``gemm`` multiplies the float32 products (trainer/gemm.py)."""
    n = len(layers)
    r = slice(None) if rows is None else slice(rows) if isinstance(rows, int) else rows
    grads: list[tuple[torch.Tensor, torch.Tensor]] = []
    if relu_last:
        d = torch.ops.aten.threshold_backward(d, take(tape.relu_out[n - 1], r), 0)
    dx = None
    for k in range(n - 1, -1, -1):
        low = isinstance(layers[k], BF16Linear)
        db_ = d.to(BF16) if low and d.dtype != BF16 else d
        if weights:
            inp = take(tape.inputs[k], r)
            # For a narrow input (the first layer's raw state) MKL's product with a
            # transposed left operand is slow on AVX2 (90 vs 55 us at 256 x 256 x 21,
            # BENCHMARKS.md); the transposed product has the same terms (its float
            # sums may run in another order).
            dw = gemm.mm(inp.t(), db_).t().contiguous() if inp.shape[-1] < NARROW else gemm.mm(db_.t(), inp)
            db = db_.sum(0)
            grads.append((dw.float(), db.float()) if low else (dw, db))
        if k > 0:
            d = gemm.mm(db_, tape.weights[k])
            below = take(tape.relu_out[k - 1], r)
            if d.dtype != below.dtype:  # a bf16 ReLU output (see forward) keeps d in bf16
                d = d.float()
            d = torch.ops.aten.threshold_backward(d, below, 0)
        elif input_cols is not None:
            # (W_cols^T d^T)^T: a product with only len(cols) output columns is slow in MKL
            # (100 vs 23 us for the 3 action columns at 256 x 256)
            dx = gemm.mm(tape.weights[k][:, input_cols].t().contiguous(), db_.t()).t()
            if low:
                dx = dx.float()
    grads.reverse()
    return grads, dx


def assign(layers: list[nn.Linear], grads: list[tuple[torch.Tensor, torch.Tensor]]) -> None:
    for lin, (dw, db) in zip(layers, grads):
        lin.weight.grad = dw
        lin.bias.grad = db


def adam_step(opt: torch.optim.Adam) -> None:
    """``opt.step()`` for a fused, single-group Adam, without the wrapper's per-call Python
    work: the kernel ``opt.step()`` runs (``torch._fused_adam_``, after the same step-count
    increment) on the optimiser's own state tensors, so its ``state_dict`` is unchanged and
    the result is bit-identical (tests/python/test_manual_sac.py). Falls back to
    ``opt.step()`` for anything else (first step, before the state exists; several groups;
    amsgrad, maximize, decoupled weight decay, a tensor lr)."""
    groups = opt.param_groups
    g = groups[0]
    params = g["params"]
    state = opt.state
    if (
        len(groups) != 1 or not g.get("fused") or g["amsgrad"] or g["maximize"] or g.get("differentiable")
        or g.get("decoupled_weight_decay") or isinstance(g["lr"], torch.Tensor)
        or not hasattr(torch, "_fused_adam_") or len(state) != len(params)
    ):
        opt.step()
        return
    sts = [state[p] for p in params]
    flat = step_views(opt, sts)
    flat.add_(1)  # every parameter's step count, in one op
    steps = [st["step"] for st in sts]
    beta1, beta2 = g["betas"]
    torch._fused_adam_(
        params, [p.grad for p in params], [st["exp_avg"] for st in sts], [st["exp_avg_sq"] for st in sts], [], steps,
        amsgrad=False, lr=g["lr"], beta1=beta1, beta2=beta2, weight_decay=g["weight_decay"], eps=g["eps"], maximize=False,
        grad_scale=None, found_inf=None,
    )


def step_views(opt: torch.optim.Adam, sts: list[dict]) -> torch.Tensor:
    """One 1-D tensor whose elements are the parameters' ``step`` tensors of ``opt``: each
    ``state[p]["step"]`` is made (once, and again whenever the state was replaced, e.g. by
    ``load_state_dict``) a 0-dim view of its own element, holding the same value, so one
    ``add_`` on the returned tensor counts a step for all of them. torch's ``_foreach_add_``
    over a dozen 0-dim CPU tensors takes ~110 us, one ``add_`` ~6 (scratch timing on a
    Zen 3). ``opt.step()``, ``state_dict`` and checkpoints still see one count per parameter."""
    cached = getattr(opt, "_silp_steps", None)
    if cached is None or len(cached[1]) != len(sts) or not all(st["step"] is v for st, v in zip(sts, cached[1])):
        flat = torch.stack([st["step"] for st in sts])
        views = flat.unbind(0)
        for st, v in zip(sts, views):
            st["step"] = v
        cached = opt._silp_steps = (flat, views)  # type: ignore[attr-defined]
    return cached[0]


def scalar_adam_step(opt: torch.optim.Adam) -> None:
    """``opt.step()`` for a plain (single-tensor, not fused, not foreach) Adam over one
    parameter, e.g. SAC's log-temperature: the same arithmetic as torch's
    ``_single_tensor_adam`` in the same order, on the optimiser's own state, without the
    Python around it (about 25 us a step on this machine's CPU, scratch timing). Bit-identical (tests/python/test_manual_sac.py); falls back
    to ``opt.step()`` for the first step and any other configuration."""
    groups = opt.param_groups
    g = groups[0]
    if (
        len(groups) != 1 or len(g["params"]) != 1 or g.get("fused") or g.get("foreach") or g["amsgrad"] or g["maximize"]
        or g.get("differentiable") or g.get("capturable") or g.get("decoupled_weight_decay") or g["weight_decay"] != 0
        or isinstance(g["lr"], torch.Tensor) or g["params"][0] not in opt.state
    ):
        opt.step()
        return
    p = g["params"][0]
    st = opt.state[p]
    beta1, beta2 = g["betas"]
    st["step"] += 1
    step = st["step"].item()
    st["exp_avg"].lerp_(p.grad, 1 - beta1)
    st["exp_avg_sq"].mul_(beta2).addcmul_(p.grad, p.grad, value=1 - beta2)
    step_size = g["lr"] / (1 - beta1**step)
    denom = (st["exp_avg_sq"].sqrt() / (1 - beta2**step) ** 0.5).add_(g["eps"])
    with torch.no_grad():
        p.addcdiv_(st["exp_avg"], denom, value=-step_size)


class ManualSAC:
    """``Agent.update`` for SAC with explicit gradients; holds views of the agent's networks
    and steps the agent's own optimisers, so checkpoints and exports are unchanged."""

    def __init__(self, agent: "Agent") -> None:
        if not manual_supported(agent.cfg) or agent.cfg.algo.name != "sac":
            raise ValueError("manual SAC update: this configuration needs the autograd update")
        self.agent = agent
        self.actor_body = linears(agent.actor.body)
        self.critics = [linears(c.q) for c in agent.critics]
        self.targets = [linears(c.q) for c in agent.critics_target]
        self.pre = agent.actor.pre  # the critics' pre is the same map (GoalDelta or identity)
        self.gemm = Gemm(agent.cfg.run.gemm, agent.cfg.run.threads)

    def q(self, nets: list[list[nn.Linear]], x: torch.Tensor, act: torch.Tensor, tapes: list[Tape] | None = None) -> list[torch.Tensor]:
        inp = torch.cat([x, act], -1)
        return [
            forward(layers, inp, relu_last=False, tape=None if tapes is None else tapes[i], gemm=self.gemm).squeeze(-1)
            for i, layers in enumerate(nets)
        ]

    @torch.no_grad()
    def update(self, b: "TensorBatch", n_demo: int) -> dict[str, float]:
        ag, cfg = self.agent, self.agent.cfg
        actor = ag.actor
        assert actor.log_std is not None
        alpha = ag.log_alpha.exp()
        n = len(b.obs)
        # One actor pass over [s'; s] (its weights do not change before its own step): rows
        # :n feed the TD target, rows n: the actor loss. Noise in Actor.sample's order.
        xx = self.pre(torch.cat([b.next_obs, b.obs]))
        x2, x = xx[:n], xx[n:]
        atape = Tape()
        h = forward(self.actor_body, xx, relu_last=True, tape=atape, gemm=self.gemm)
        mu_all = self.gemm.linear(h, actor.mu.weight, actor.mu.bias)
        ls_all = self.gemm.linear(h, actor.log_std.weight, actor.log_std.bias)
        log_std = ls_all.clamp(LOG_STD_MIN, LOG_STD_MAX)
        std_all = log_std.exp()
        eps_all = torch.cat([noise(mu_all[:n], ag.generator), noise(mu_all[n:], ag.generator)])
        u = mu_all + std_all * eps_all
        a_all = torch.tanh(u)
        logp_all = squashed_logp(u, mu_all, std_all, log_std)
        a2, logp2 = a_all[:n], logp_all[:n]
        a, logp, mu, ls_raw, std, eps = a_all[n:], logp_all[n:], mu_all[n:], ls_all[n:], std_all[n:], eps_all[n:]

        # TD target (Agent.td_target)
        t1, t2 = self.q(self.targets, x2, a2)
        y = b.rew + torch.pow(cfg.algo.gamma, b.steps) * (1.0 - b.done) * (torch.min(t1, t2) - alpha * logp2)

        # critics: sum over the two of mean((Q - y)^2)
        tapes = [Tape(), Tape()]
        qs = self.q(self.critics, x, b.act, tapes)
        critic_loss = torch.zeros((), device=x.device)
        for layers, tape, q in zip(self.critics, tapes, qs):
            err = q - y
            critic_loss = critic_loss + (err * err).mean()
            grads, _ = backward(layers, tape, (2.0 / n * err).unsqueeze(-1), relu_last=False, gemm=self.gemm)
            assign(layers, grads)
        adam_step(ag.critic_opt)
        metrics = {"losses/critic": critic_loss.item()}

        # actor: lambda1 * sum J + lambda2 * BC (with demos) or mean J. The updated critics
        # see (s, a~) for J and, on the demo rows, (s_d, a_d) and (s_d, pi(s_d)) for the
        # Q-filter, in one pass; only the first n rows are backpropagated.
        ctapes = [Tape(), Tape()]
        if n_demo > 0:
            pi_d, obs_d, act_d = torch.tanh(mu[-n_demo:]), x[-n_demo:], b.act[-n_demo:]
            q1, q2 = self.q(self.critics, torch.cat([x, obs_d, obs_d]), torch.cat([a, act_d, pi_d]), ctapes)
            (q1, qd1, qp1), (q2, qd2, qp2) = (torch.split(q1, [n, n_demo, n_demo]), torch.split(q2, [n, n_demo, n_demo]))
        else:
            q1, q2 = self.q(self.critics, x, a, ctapes)
        j = alpha * logp - torch.min(q1, q2)
        w = cfg.method.lambda1 if n_demo > 0 else 1.0 / n
        g_mu_bc = None
        if n_demo > 0:
            if cfg.method.q_filter:
                q_demo = torch.maximum(torch.min(qd1, qd2), b.demo_return[-n_demo:])
                q_filter = (q_demo > torch.min(qp1, qp2)).float()
            else:
                q_filter = torch.ones(n_demo, device=x.device)
            diff = pi_d - act_d
            bc = (q_filter * (diff * diff).sum(-1)).sum()
            actor_loss = cfg.method.lambda1 * j.sum() + cfg.method.lambda2 * bc
            g_mu_bc = (cfg.method.lambda2 * 2.0) * q_filter.unsqueeze(-1) * diff * (1.0 - pi_d * pi_d)
            metrics["losses/bc"] = bc.item()
            metrics["charts/q_filter_rate"] = q_filter.mean().item()
        else:
            actor_loss = j.mean()
        # d(-w min(q1, q2)) / dq_i: to the smaller critic, half each on a tie (torch.min)
        # Each row's gradient flows through one critic (both on a tie), so each backward
        # pass takes only its own rows: half the products of two full passes.
        tie = (q1 == q2).float() * 0.5
        d1 = -w * ((q1 < q2).float() + tie)
        d2 = -w * ((q2 < q1).float() + tie)
        na = b.act.shape[-1]
        cols = slice(x.shape[-1], x.shape[-1] + na)
        da = torch.zeros(n, na, device=x.device, dtype=a.dtype)
        for layers, tape, d in zip(self.critics, ctapes, (d1, d2)):
            sel = d.nonzero().squeeze(-1)
            if len(sel):
                _, dx = backward(layers, tape, d.index_select(0, sel).unsqueeze(-1), relu_last=False, weights=False, input_cols=cols, rows=sel, gemm=self.gemm)
                assert dx is not None
                da.index_add_(0, sel, dx)
        g_u = da * (1.0 - a * a) + (w * alpha * 2.0) * a
        g_mu = g_u
        if g_mu_bc is not None:
            g_mu = g_u.clone()
            g_mu[-n_demo:] += g_mu_bc
        in_range = (ls_raw >= LOG_STD_MIN) & (ls_raw <= LOG_STD_MAX)
        g_ls = (g_u * std * eps - w * alpha) * in_range
        h_a = h[n:]
        mm = self.gemm.mm
        actor.mu.weight.grad, actor.mu.bias.grad = mm(g_mu.t(), h_a), g_mu.sum(0)
        actor.log_std.weight.grad, actor.log_std.bias.grad = mm(g_ls.t(), h_a), g_ls.sum(0)
        dh = mm(g_mu, actor.mu.weight).add_(mm(g_ls, actor.log_std.weight))
        grads, _ = backward(self.actor_body, atape, dh, relu_last=True, rows=slice(n, None), gemm=self.gemm)
        assign(self.actor_body, grads)
        adam_step(ag.actor_opt)
        metrics["losses/actor"] = actor_loss.item()

        # temperature: -mean(log_alpha (logp + H))
        c = logp + ag.target_entropy
        metrics["losses/alpha"] = -(ag.log_alpha * c).mean().item()
        ag.log_alpha.grad = -c.mean().reshape(1)
        scalar_adam_step(ag.alpha_opt)
        metrics["charts/alpha"] = alpha.item()
        return metrics
