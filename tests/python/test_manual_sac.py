"""trainer/manual_sac.py and manual_ddpg.py: the hand-written SAC and DDPG gradients against autograd's."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from trainer.agent import Agent
from trainer.config import ConfigError, TrainConfig
from trainer.replay import OBS, ReplayBuffer


def batches(n: int, seed: int = 0) -> list:
    rng = np.random.default_rng(seed)
    size = 4000
    buf = ReplayBuffer(size)
    done = (rng.random(size) < 0.1).astype(float)
    buf.add_episode(rng.normal(size=(size, 15)), rng.uniform(-1, 1, (size, 3)), -rng.random(size), rng.normal(size=(size, 15)), done,
                    demo_return=np.where(rng.random(size) < 0.5, -rng.random(size) * 3, -np.inf))
    return [buf.sample(rng, 128) for _ in range(n)]


def trained(impl: str, bs: list, n_demo: int, **kw) -> tuple[Agent, list[dict]]:
    torch.manual_seed(0)
    agent = Agent(TrainConfig.of(update_impl=impl, method="silp" if n_demo else "baseline", **kw), torch.device("cpu"))
    return agent, [agent.update(b, n_demo) for b in bs]


def params(agent: Agent) -> dict[str, torch.Tensor]:
    nets = {"actor": agent.actor, "critics": agent.critics, "critics_target": agent.critics_target}
    if agent.actor_target is not None:
        nets["actor_target"] = agent.actor_target
    out = {f"{k}.{n}": p.detach() for k, net in nets.items() for n, p in net.named_parameters()}
    out["log_alpha"] = agent.log_alpha.detach()
    return out


@pytest.mark.parametrize(
    "kw, n_demo",
    [
        ({"hidden": (32, 32)}, 0),
        ({"hidden": (32, 32)}, 16),
        ({"hidden": (48, 32, 16), "matmul_precision": "bf16", "q_filter_return": "all"}, 16),
        ({"hidden": (32, 16), "goal_delta": False, "q_filter": False}, 16),
        ({"hidden": (32, 16), "n_step": 3}, 0),
        ({"algo": "ddpg", "hidden": (32, 32)}, 0),
        ({"algo": "ddpg", "hidden": (32, 32)}, 16),
        ({"algo": "ddpg", "hidden": (48, 32, 16), "matmul_precision": "bf16", "q_filter_return": "all"}, 16),
        ({"algo": "ddpg", "hidden": (32, 16), "goal_delta": False, "q_filter": False}, 16),
        ({"algo": "ddpg", "hidden": (32, 16), "n_step": 3}, 0),
        # the paper's network (512, 256, 64), where Table I runs the hand-written update
        ({"hidden": (512, 256, 64)}, 16),
        ({"algo": "ddpg", "hidden": (512, 256, 64)}, 16),
        # both BLAS backends (trainer/gemm.py) on layers wide enough for numpy's
        ({"hidden": (64, 48), "gemm": "openblas"}, 16),
        ({"hidden": (64, 48), "gemm": "torch"}, 16),
        ({"algo": "ddpg", "hidden": (64, 48), "gemm": "openblas"}, 16),
    ],
)
def test_manual_update_matches_autograd(kw, n_demo):
    """Eight updates from the same initialisation, batches and random stream: every
    parameter (targets too), the temperature and every logged loss agree to float rounding."""
    bs = batches(8)
    auto, m_auto = trained("autograd", bs, n_demo, **kw)
    man, m_man = trained("manual", bs, n_demo, **kw)
    assert auto.manual is None and man.manual is not None
    pa, pm = params(auto), params(man)
    assert pa.keys() == pm.keys()
    # Rounding grows with the width summed over: on the paper's 512-wide layers the two
    # orders differ by up to ~2e-5 of a tensor's largest entry after eight Adam steps; a
    # wrong gradient moves entries by a sizeable part of an Adam step (lr 1e-4 to 1e-3).
    rtol = 5e-5 if max(kw.get("hidden", (0,))) >= 256 else 1e-5
    for k in pa:
        scale = pa[k].abs().max().item() + 1e-6
        assert (pa[k] - pm[k]).abs().max().item() <= rtol * scale, k
    assert any((p - q).abs().max() > 0 for p, q in zip(params(trained("manual", bs[:1], n_demo, **kw)[0]).values(), pm.values()))
    for a, m in zip(m_auto, m_man):
        assert a.keys() == m.keys()
        for k in a:
            assert m[k] == pytest.approx(a[k], rel=1e-4, abs=1e-6), k


@pytest.mark.parametrize("gemm", ["torch", "openblas"])
def test_twin_critic_tie_sends_half_the_gradient_to_each(gemm):
    """Critic 2 a copy of critic 1: every row of the actor loss is a tie of torch.min, whose
    gradient goes half to each critic, and the manual update's per-critic row selection
    must give autograd's actor."""
    bs = batches(2)
    agents = []
    for impl in ("autograd", "manual"):
        torch.manual_seed(0)
        ag = Agent(TrainConfig.of(update_impl=impl, method="silp", hidden=(64, 48), gemm=gemm), torch.device("cpu"))
        ag.critics[1].load_state_dict(ag.critics[0].state_dict())
        ag.critics_target[1].load_state_dict(ag.critics_target[0].state_dict())
        ag.update(bs[0], 16)
        agents.append(ag)
    (pa, pm) = (params(a) for a in agents)
    for k in pa:
        if k.startswith("actor"):
            scale = pa[k].abs().max().item() + 1e-6
            assert (pa[k] - pm[k]).abs().max().item() <= 1e-5 * scale, k


def test_auto_picks_manual_where_it_applies():
    assert TrainConfig().manual_update and TrainConfig.of(algo="ddpg").manual_update
    assert not TrainConfig.of(critic_layer_norm=True).manual_update
    assert not TrainConfig.of(update_impl="autograd").manual_update
    with pytest.raises(ConfigError, match="plain critics"):
        TrainConfig.of(update_impl="manual", critic_layer_norm=True).validate()
    with pytest.raises(ConfigError, match="auto, manual, autograd"):
        TrainConfig.of(update_impl="jax").validate()
    # how gradients are computed is not part of a run's identity (a resume may switch)
    assert TrainConfig.of(update_impl="autograd").identity() == TrainConfig().identity()


def test_adam_step_is_the_optimisers_own_step_bit_for_bit():
    from trainer.manual_sac import adam_step

    torch.manual_seed(1)
    nets = [torch.nn.Sequential(torch.nn.Linear(5, 8), torch.nn.ReLU(), torch.nn.Linear(8, 2)) for _ in range(2)]
    nets[1].load_state_dict(nets[0].state_dict())
    opts = [torch.optim.Adam(n.parameters(), lr=3e-3, fused=True) for n in nets]
    for step in range(6):
        grads = [torch.randn_like(p) for p in nets[0].parameters()]
        for net in nets:
            for p, g in zip(net.parameters(), grads):
                p.grad = g.clone()
        opts[0].step()
        adam_step(opts[1])  # the first call falls back to opt.step() (no state yet)
    for p, q in zip(nets[0].parameters(), nets[1].parameters()):
        assert torch.equal(p, q)
    s0, s1 = opts[0].state_dict(), opts[1].state_dict()
    for k in s0["state"]:
        for name in ("step", "exp_avg", "exp_avg_sq"):
            assert torch.equal(s0["state"][k][name], s1["state"][k][name])


def test_adam_step_counts_survive_a_checkpoint_and_opt_step():
    """The step counts ``adam_step`` keeps as views of one tensor (``step_views``) are still
    one count per parameter: saved and loaded with ``weights_only=True``, continued by
    ``adam_step`` and by the optimiser's own ``step()`` in turn, the parameters and every
    count match an optimiser that only ever ran ``step()``."""
    import copy
    import io

    from trainer.manual_sac import adam_step

    torch.manual_seed(2)
    nets = [torch.nn.Sequential(torch.nn.Linear(5, 8), torch.nn.ReLU(), torch.nn.Linear(8, 2)) for _ in range(2)]
    nets[1].load_state_dict(nets[0].state_dict())
    opts = [torch.optim.Adam(n.parameters(), lr=3e-3, fused=True) for n in nets]

    def grads() -> None:
        gs = [torch.randn_like(p) for p in nets[0].parameters()]
        for net in nets:
            for p, g in zip(net.parameters(), gs):
                p.grad = g.clone()

    for _ in range(4):
        grads()
        opts[0].step()
        adam_step(opts[1])
    buf = io.BytesIO()
    torch.save({"net": nets[1].state_dict(), "opt": opts[1].state_dict()}, buf)
    buf.seek(0)
    saved = torch.load(buf, weights_only=True)
    nets[1] = copy.deepcopy(nets[0])
    nets[1].load_state_dict(saved["net"])
    opts[1] = torch.optim.Adam(nets[1].parameters(), lr=3e-3, fused=True)
    opts[1].load_state_dict(saved["opt"])
    for own in (False, True, False, False, True):
        grads()
        opts[0].step()
        opts[1].step() if own else adam_step(opts[1])
    for p, q in zip(nets[0].parameters(), nets[1].parameters()):
        assert torch.equal(p, q)
    counts = [st["step"].item() for st in opts[1].state.values()]
    assert counts == [st["step"].item() for st in opts[0].state.values()] == [9.0] * 4


def test_scalar_adam_step_is_the_optimisers_own_step_bit_for_bit():
    """SAC's temperature optimiser (plain Adam over one scalar): the same bits as ``step()``."""
    from trainer.manual_sac import scalar_adam_step

    xs = [torch.zeros(1, requires_grad=True) for _ in range(2)]
    opts = [torch.optim.Adam([x], lr=1e-3) for x in xs]
    gen = torch.Generator().manual_seed(2)
    for _ in range(50):
        g = torch.randn(1, generator=gen) * 3
        for x in xs:
            x.grad = g.clone()
        opts[0].step()
        scalar_adam_step(opts[1])  # the first call falls back to opt.step() (no state yet)
    assert xs[0].item() != 0.0 and torch.equal(xs[0], xs[1])
    s0, s1 = opts[0].state_dict()["state"][0], opts[1].state_dict()["state"][0]
    assert all(torch.equal(s0[k], s1[k]) for k in ("step", "exp_avg", "exp_avg_sq"))


def test_networks_of_the_wrong_kind_are_refused_by_name():
    from trainer.manual_sac import linears

    mlp = torch.nn.Sequential(torch.nn.Linear(4, 8), torch.nn.ReLU(), torch.nn.Linear(8, 2))
    assert [tuple(m.weight.shape) for m in linears(mlp)] == [(8, 4), (2, 8)]
    with pytest.raises(TypeError, match="nn.Sequential MLP, found Linear"):
        linears(torch.nn.Linear(4, 8))
    with pytest.raises(TypeError, match="Linear/ReLU MLPs, found Tanh"):
        linears(torch.nn.Sequential(torch.nn.Linear(4, 8), torch.nn.Tanh()))
    agent = Agent(TrainConfig.of(), torch.device("cpu"))
    assert agent.export_actor().body[0].in_features == OBS  # raw states, whatever the training input
    with pytest.raises(TypeError, match="export_actor takes an Actor, got Linear"):
        agent.export_actor(torch.nn.Linear(4, 8))
