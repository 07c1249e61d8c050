"""The training loop: collect an epoch of episodes, plan demos (silp), update, evaluate,
log, checkpoint. One epoch = ``episodes_per_epoch`` episodes then ``updates_per_epoch``
gradient updates (Luo et al., IJCNN 2020). Each epoch's episodes are drawn with the seed
``split_seed(seed, epoch)``, so a run resumed from a checkpoint at an epoch boundary
continues exactly as the unbroken run would."""

from __future__ import annotations

import copy
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np
import torch
from torch import nn

import silp
from trainer import checkpoint as ckpt_io
from trainer import provenance
from trainer.agent import Agent
from trainer.checkpoint import CheckpointError
from trainer.config import ConfigError, TrainConfig
from trainer.demos import PrmDemos, collect_policy_demos, plan_silp_demos
from trainer.stay_rows import stay_rows
from trainer.evaluate import Evaluator, reachable_draws
from trainer.logs import TensorBoard, ema_prefix, on_test_set, plot_curves, policy_name, write_csv
from trainer.replay import Batch, ReplayBuffer
from trainer.rollout import run_episodes


class NanLossError(RuntimeError):
    """A loss became NaN or infinite; the message names the update and the last good checkpoint."""


def _rng_state(rng: np.random.Generator) -> str:
    return json.dumps(rng.bit_generator.state)


def _set_rng_state(rng: np.random.Generator, s: str) -> None:
    rng.bit_generator.state = json.loads(s)


RANDOM_TRIES = 100
"""Uniform draws per env and step before :func:`random_valid_actions` keeps an invalid one."""


def random_valid_actions(venv: silp.VecEnv, rng: np.random.Generator) -> np.ndarray:
    """One uniform random action per env of ``venv``, each redrawn (up to
    :data:`RANDOM_TRIES` draws) until its motion is collision-free from the env's current
    state (``VecEnv.valid_actions``): the paper's random exploration "with valid actions"."""
    n = venv.num_envs
    a = rng.uniform(-1.0, 1.0, (n, 3))
    bad = ~venv.valid_actions(a)
    for _ in range(RANDOM_TRIES - 1):
        if not bad.any():
            break
        a[bad] = rng.uniform(-1.0, 1.0, (int(bad.sum()), 3))
        bad[bad] = ~venv.valid_actions(a)[bad]
    return a


def progress_bar(cfg: TrainConfig, desc: str, initial: int):
    """A tqdm bar over ``cfg.run.epochs`` epochs (None without ``progress``)."""
    if not cfg.run.progress:
        return None
    from tqdm import tqdm

    return tqdm(total=cfg.run.epochs, initial=initial, desc=desc, unit="epoch", dynamic_ncols=True)


class Trainer:
    """Holds one run's state; ``run()`` trains to ``cfg.run.epochs`` and writes the outputs."""

    def __init__(self, cfg: TrainConfig) -> None:
        cfg.validate()
        self.cfg = cfg
        torch.set_num_threads(cfg.run.threads)
        if cfg.run.device.startswith("cuda") and not torch.cuda.is_available():
            raise ConfigError(f"device {cfg.run.device!r} requested but CUDA is not available on this machine")
        self.device = torch.device(cfg.run.device)
        torch.manual_seed(cfg.run.seed)
        self.rng = np.random.default_rng(cfg.run.seed)
        self.agent = Agent(cfg, self.device)
        self.buffer = ReplayBuffer(cfg.algo.buffer_size, cfg.algo.n_step, cfg.algo.gamma)
        self.demos = ReplayBuffer(cfg.method.demo_buffer_size, cfg.algo.n_step, cfg.algo.gamma) if cfg.method.name in ("silp", "bc") else None
        self.prm_demos = PrmDemos(cfg) if cfg.method.prm_demos else None
        self.venv = silp.VecEnv(num_envs=cfg.algo.episodes_per_epoch, seed=cfg.run.seed, config=cfg.env_config())
        self.evaluator = Evaluator(cfg.eval_env_config(), cfg.eval.eval_episodes, cfg.eval.eval_seed, reachable_only=cfg.eval.eval_reachable_only)
        self.validator = None if not cfg.eval.validation_episodes else Evaluator(
            cfg.eval_env_config(), cfg.eval.validation_episodes, cfg.eval.validation_seed, reachable_only=cfg.eval.eval_reachable_only,
        )
        self.selected: dict | None = None
        self.selected_actor: dict[str, torch.Tensor] | None = None
        self.epoch = 0
        self.env_steps = 0
        self.updates = 0
        self.wall = 0.0
        self.planner_s = 0.0
        self.episodic_return = float("nan")
        self.rows: list[dict] = []
        self.last_good: Path | None = None
        self.dir = cfg.run_dir
        self.ckpt_path = self.dir / "checkpoint.pt"

    # ---- persistence ----------------------------------------------------------------------
    def save(self) -> None:
        state = {
            "identity": json.dumps(self.cfg.identity()),
            "epoch": self.epoch, "env_steps": self.env_steps, "updates": self.updates,
            "wall": self.wall, "planner_s": self.planner_s,
            "rows": json.dumps(self.rows),
            "agent": self.agent.state_dict(),
            "buffer": ckpt_io.to_torch(self.buffer.state()),
            "demos": ckpt_io.to_torch(self.demos.state()) if self.demos is not None else {},
            "np_rng": _rng_state(self.rng),
            "torch_rng": self.agent.generator.get_state(),
        }
        if self.selected is not None:
            state["selected"] = json.dumps(self.selected)
            state["selected_actor"] = self.selected_actor
        ckpt_io.save_atomic(state, self.ckpt_path)
        self.last_good = self.ckpt_path

    def restore(self) -> None:
        c = ckpt_io.load(self.ckpt_path, self.cfg.identity())
        try:
            self._restore_from(c)
        except (KeyError, TypeError, ValueError, RuntimeError) as e:  # json, numpy and torch's load errors
            raise ckpt_io.CheckpointError(f"checkpoint {self.ckpt_path} is malformed ({type(e).__name__}: {e}); nothing was resumed") from e

    def _restore_from(self, c: dict) -> None:
        self.epoch, self.env_steps, self.updates = int(c["epoch"]), int(c["env_steps"]), int(c["updates"])
        self.wall, self.planner_s = float(c["wall"]), float(c["planner_s"])
        self.rows = json.loads(c["rows"])
        self.agent.load_state_dict(c["agent"])
        self.buffer.load_state(ckpt_io.to_numpy(c["buffer"]))
        if self.demos is not None:
            self.demos.load_state(ckpt_io.to_numpy(c["demos"]))
        _set_rng_state(self.rng, c["np_rng"])
        self.agent.generator.set_state(c["torch_rng"])
        if "selected" in c:
            self.selected, self.selected_actor = json.loads(c["selected"]), c["selected_actor"]
        self.last_good = self.ckpt_path

    # ---- one epoch ------------------------------------------------------------------------
    def policy(self, explore: bool, actor: nn.Module | None = None):
        """The training actor's (or ``actor``'s, deterministic) batched action function."""
        return lambda obs: self.agent.act(obs, explore, self.rng, actor)

    def candidates(self) -> list[tuple[str, nn.Module | None]]:
        """(column prefix, actor) of every policy an evaluation runs: the training actor
        (``eval/``, actor None) and each ``actor_ema`` average (``eval_ema<rate>/``)."""
        return [("eval/", None), *((ema_prefix(r), e) for r, e in zip(self.cfg.eval.actor_ema, self.agent.actor_emas))]

    def evaluate(self) -> dict:
        """The evaluation columns of a row: each candidate's on the evaluation set and, with a
        validation set, on that (``val...`` columns); the validation set's best candidate so
        far becomes the selected policy (``validation_episodes``), whose
        evaluation-set numbers fill the ``select/...`` columns."""
        out: dict = {}
        for prefix, actor in self.candidates():
            if self.cfg.eval.snapshots:
                self.write_snapshot(prefix, actor)
            res = self.evaluator(self.policy(False, actor))
            out.update({prefix + k.removeprefix("eval/"): v for k, v in res.items()})
            if self.validator is None:
                continue
            vres = self.validator(self.policy(False, actor))
            for k in ("success_rate", "clean_success_rate"):
                out["val" + prefix.removeprefix("eval")[:-1] + "/" + k] = vres["eval/" + k]
            score = vres[f"eval/{self.cfg.eval.select_by}_rate"]
            if self.selected is None or score >= self.selected.get("val_score", self.selected["val_success_rate"]):
                self.selected = {
                    "epoch": self.epoch, "policy": policy_name(prefix), "val_success_rate": vres["eval/success_rate"], "val_score": score,
                    **{k.removeprefix("eval/"): v for k, v in res.items()},
                }
                src = self.agent.actor if actor is None else actor
                self.selected_actor = {k: v.detach().clone() for k, v in src.state_dict().items()}
        if self.selected is not None:
            out.update({"select/" + k: v for k, v in self.selected.items()})
        return out

    def write_snapshot(self, prefix: str, actor: nn.Module | None) -> None:
        """Writes candidate ``actor`` (None: the training actor) of this epoch to
        ``snapshots/e<epoch>_<policy>.safetensors`` (``snapshots``)."""
        name = policy_name(prefix)
        folder = self.dir / "snapshots"
        folder.mkdir(exist_ok=True)
        meta = ckpt_io.actor_meta(self.cfg, epoch=self.epoch, policy=name)
        ckpt_io.export_actor(self.agent.export_actor(actor), folder / f"e{self.epoch:04d}_{name}.safetensors", meta)

    def selected_module(self) -> nn.Module | None:
        """A copy of the actor holding the selected policy's weights (None without a validation set)."""
        if self.selected_actor is None:
            return None
        m = copy.deepcopy(self.agent.actor).requires_grad_(False)
        m.load_state_dict(self.selected_actor)
        return m

    def behaviour_policy(self):
        """What collects this epoch's episodes: random actions in the random phase
        (:func:`random_valid_actions` or uniform, ``cfg.algo.random_actions``), then the exploring
        policy."""
        cfg = self.cfg
        if self.epoch < cfg.algo.random_epochs:
            if cfg.algo.random_actions == "valid":
                return lambda obs: random_valid_actions(self.venv, self.rng)
            return lambda obs: self.rng.uniform(-1.0, 1.0, (len(obs), 3))
        return self.policy(explore=True)

    def collect(self) -> float:
        cfg = self.cfg
        e = run_episodes(self.venv, silp.split_seed(cfg.run.seed, self.epoch), self.behaviour_policy())
        stay_rng = np.random.default_rng(silp.split_seed(cfg.run.seed ^ 0x57A7, self.epoch))
        for i in range(len(e.length)):
            episode = e.episode(i)
            if cfg.env.collision_handling == "skip":  # SILP+ type-1: collision rows are not stored
                keep = ~episode[5]
                episode = tuple(x[keep] for x in episode)
            self.buffer.add_episode(*episode)
            if cfg.method.stay_fraction > 0:
                self.buffer.add_episode(*stay_rows(episode[0], cfg.method.stay_fraction, stay_rng, cfg.env.success_radius))
        self.agent.norm.update(np.concatenate([e.visited_states(i) for i in range(len(e.length))]))
        self.env_steps += int(e.length.sum())
        if cfg.method.name == "silp":
            assert self.demos is not None
            t0 = time.perf_counter()
            demos = plan_silp_demos(e, cfg, seed=silp.split_seed(cfg.run.seed ^ 0x5117, self.epoch))
            self.planner_s += time.perf_counter() - t0
            obs, act, rew, next_obs, done, demo_return = demos
            self.demos.add_episode(obs, act, rew, next_obs, done, demo_return=demo_return)
            if self.prm_demos is not None:
                t0 = time.perf_counter()
                obs, act, rew, next_obs, done, demo_return = self.prm_demos(e, seed=silp.split_seed(cfg.run.seed ^ 0x9A3D, self.epoch))
                self.planner_s += time.perf_counter() - t0
                if len(obs):
                    self.demos.add_episode(obs, act, rew, next_obs, done, demo_return=demo_return)
        self.episodic_return = float(np.mean([e.rew[: e.length[i], i].sum() for i in range(len(e.length))]))
        return float(e.success.mean())

    def uses_demos(self) -> bool:
        """Whether this epoch's update batches end in demonstration rows (silp, once it has some)."""
        return self.demos is not None and len(self.demos) > 0 and self.cfg.method.name == "silp"

    def sample_batch(self, use_demos: bool) -> tuple[Batch, int]:
        """One update's batch and its number of demonstration rows (the last ones):
        ``batch_size`` rows (HER-relabelled for her), of which ``demo_batch`` are from the
        demo buffer when ``use_demos``."""
        cfg = self.cfg
        n_pi = cfg.algo.batch_size - cfg.method.demo_batch if use_demos else cfg.algo.batch_size
        if cfg.method.name == "her":
            b = self.buffer.sample_her(self.rng, n_pi, cfg.method.her_k, cfg.env.success_radius)
        else:
            b = self.buffer.sample(self.rng, n_pi)
        if not use_demos:
            return b, 0
        assert self.demos is not None
        return Batch.cat(b, self.demos.sample(self.rng, cfg.method.demo_batch)), cfg.method.demo_batch

    def check_finite(self, metrics: dict[str, float]) -> None:
        """Raises :class:`NanLossError` when a logged value of the last update is not finite."""
        bad = [k for k, v in metrics.items() if not math.isfinite(v)]
        if bad:
            raise NanLossError(
                f"{self.cfg.name}: {', '.join(bad)} not finite at update {self.updates} (epoch {self.epoch}); "
                f"last good checkpoint: {self.last_good or 'none written yet'}"
            )

    def update(self) -> dict[str, float]:
        """The epoch's ``updates_per_epoch`` gradient steps; returns each logged loss and
        chart as its mean over them."""
        cfg = self.cfg
        sums: dict[str, float] = {}
        if len(self.buffer) == 0:
            return sums
        use_demos = self.uses_demos()
        for _ in range(cfg.algo.updates_per_epoch):
            metrics = self.agent.update(*self.sample_batch(use_demos))
            self.updates += 1
            self.check_finite(metrics)
            for k, v in metrics.items():
                sums[k] = sums.get(k, 0.0) + v
        return {k: v / cfg.algo.updates_per_epoch for k, v in sums.items()}

    def bc_epoch(self) -> dict[str, float]:
        assert self.demos is not None
        total = 0.0
        for _ in range(self.cfg.algo.updates_per_epoch):
            total += self.agent.bc_update(self.demos.sample(self.rng, self.cfg.algo.batch_size))["losses/bc"]
            self.updates += 1
        return {"losses/bc": total / self.cfg.algo.updates_per_epoch}

    # ---- the run --------------------------------------------------------------------------
    def open(self) -> None:
        """Readies the run folder for training: :meth:`resume_or_refuse`, then :meth:`write_start`."""
        self.resume_or_refuse()
        self.write_start()

    def resume_or_refuse(self) -> None:
        """Restores the run folder's checkpoint (``resume``), or refuses a folder that holds
        a run (:class:`CheckpointError`); writes nothing."""
        cfg = self.cfg
        if cfg.run.resume:
            if self.ckpt_path.exists():
                self.restore()
            else:
                print(f"--resume: no checkpoint in {self.dir}, starting fresh", file=sys.stderr)
        elif self.ckpt_path.exists():
            raise CheckpointError(f"{self.dir} already holds a run; pass --resume to continue it or choose another --run-name")

    def write_start(self) -> None:
        """Writes ``config.json``, ``eval_set.json`` and ``environment.json`` (provenance)
        into the run folder, keeping the rows of a run cut before its first checkpoint as
        ``metrics.before-restart.csv``; collects BC's demonstrations."""
        cfg = self.cfg
        self.dir.mkdir(parents=True, exist_ok=True)
        old_metrics = self.dir / "metrics.csv"
        if self.epoch == 0 and old_metrics.exists():
            # a run cut before its first checkpoint: it starts over, and its rows are kept
            kept = self.dir / "metrics.before-restart.csv"
            os.replace(old_metrics, kept)
            print(f"{self.dir.name}: starting over without a checkpoint; the earlier metrics.csv is now {kept.name}", file=sys.stderr)
        (self.dir / "config.json").write_text(cfg.to_json())
        ev = self.evaluator
        eval_set = {"task": cfg.env.task, "seed": cfg.eval.eval_seed, "reachable_only": cfg.eval.eval_reachable_only, "draws": list(ev.draws), "skipped_unreachable": list(ev.skipped)}
        if self.validator is not None:
            vs = self.validator
            eval_set["validation"] = {"seed": cfg.eval.validation_seed, "draws": list(vs.draws), "skipped_unreachable": list(vs.skipped)}
        (self.dir / "eval_set.json").write_text(json.dumps(eval_set))
        manual = self.agent.manual
        changed = provenance.record(self.dir, self.epoch, gemm=manual.gemm.backend if manual is not None else "torch")
        if changed:
            print(
                f"warning: resuming {self.dir.name} at epoch {self.epoch} under a different build ({', '.join(changed)} changed; "
                "environment.json has both): from here the run may differ from an unbroken one", file=sys.stderr,
            )
        if cfg.method.name == "bc" and self.demos is not None and len(self.demos) == 0:
            self.demos.add_episode(*collect_policy_demos(cfg))

    def end_epoch(self, train_sr: float, metrics: dict[str, float], tb: TensorBoard) -> dict | None:
        """After an epoch's work, with ``epoch`` and ``wall`` counted: every ``eval_every``
        epochs and at the end, the evaluation and the ``metrics.csv`` row (returned; None on
        other epochs); every ``checkpoint_every`` epochs and at the end, the checkpoint."""
        cfg = self.cfg
        row = None
        if self.epoch % cfg.eval.eval_every == 0 or self.epoch == cfg.run.epochs:
            row = {
                "epoch": self.epoch, "env_steps": self.env_steps, "updates": self.updates,
                "wall_s": round(self.wall, 3), "updates_per_s": self.updates / max(self.wall, 1e-9),
                "planner_s": round(self.planner_s, 4), "demos": len(self.demos) if self.demos is not None else 0,
                "sps": self.env_steps / max(self.wall, 1e-9), "train/success_rate": train_sr,
                "charts/episodic_return": self.episodic_return, **metrics,
                **self.evaluate(),
            }
            self.rows.append(row)
            tb.log(row, self.env_steps)
            write_csv(self.dir / "metrics.csv", self.rows)
        if self.epoch % cfg.run.checkpoint_every == 0 or self.epoch == cfg.run.epochs:
            self.save()
        return row

    def bar_postfix(self, row: dict) -> dict[str, str]:
        """The progress bar's figures after an evaluation row."""
        post = {"success": f"{row['eval/success_rate']:.2f}"}
        if self.cfg.eval.actor_ema:  # the first average's, which --export-ema exports
            post["average"] = f"{row[ema_prefix(self.cfg.eval.actor_ema[0]) + 'success_rate']:.2f}"
        return post | {"steps_s": f"{self.env_steps / max(self.wall, 1e-9):.0f}"}

    def run(self) -> dict:
        cfg = self.cfg
        self.open()
        tb = TensorBoard(self.dir / "tb")
        bar = progress_bar(cfg, cfg.name, self.epoch)
        try:
            while self.epoch < cfg.run.epochs:
                t0 = time.perf_counter()
                if cfg.method.name == "bc":
                    train_sr = float("nan")
                    metrics = self.bc_epoch()
                else:
                    train_sr = self.collect()
                    metrics = self.update()
                self.epoch += 1
                self.wall += time.perf_counter() - t0
                row = self.end_epoch(train_sr, metrics, tb)
                if bar is not None:
                    if row is not None:
                        bar.set_postfix(**self.bar_postfix(row))
                    bar.update(1)
            if self.rows:
                tb.hparams(json.loads(cfg.to_json()), self.rows[-1])
        finally:
            if bar is not None:
                bar.close()
            tb.close()
        self.finish()
        return self.rows[-1] if self.rows else {}

    def test(self) -> None:
        """Every policy once on the test set (``test_episodes``): the actor
        (``test/``), each average (``test_ema<rate>/``) and the selected policy
        (``test_select/``), into the last row; the set's draws into ``eval_set.json``.
        Deterministic policies on fixed draws, so a rerun (``--resume`` of a finished run)
        writes the same numbers."""
        cfg = self.cfg
        ev = Evaluator(cfg.eval_env_config(), cfg.eval.test_episodes, cfg.eval.test_seed, reachable_only=cfg.eval.eval_reachable_only)
        policies = [(on_test_set(prefix), actor) for prefix, actor in self.candidates()]
        if self.selected_actor is not None:
            policies.append((on_test_set("select/"), self.selected_module()))
        row = self.rows[-1]
        for prefix, actor in policies:
            row.update({prefix + k.removeprefix("eval/"): v for k, v in ev(self.policy(False, actor)).items()})
        path = self.dir / "eval_set.json"
        eval_set = json.loads(path.read_text())
        eval_set["test"] = {"seed": cfg.eval.test_seed, "draws": list(ev.draws), "skipped_unreachable": list(ev.skipped)}
        path.write_text(json.dumps(eval_set))

    def finish(self) -> None:
        cfg = self.cfg
        if cfg.eval.test_episodes and self.rows:
            self.test()
        write_csv(self.dir / "metrics.csv", self.rows)
        if self.rows:
            plot_curves(self.rows, self.dir / "curves.png", f"{cfg.algo.name.upper()}-{cfg.method.name} task {cfg.env.task}")
        policy = self.selected_module() if self.validator is not None else self.agent.actor_emas[0] if cfg.eval.export_ema else None
        meta = ckpt_io.actor_meta(cfg, epoch=self.epoch)
        if cfg.eval.export_ema:
            meta["actor_ema"] = cfg.eval.actor_ema[0]
        if self.selected is not None:
            meta["selected"] = {k: self.selected[k] for k in ("epoch", "policy", "val_success_rate")} | {"select_by": cfg.eval.select_by}
        ckpt_io.export_actor(self.agent.export_actor(policy), self.dir / "actor.safetensors", meta)
        if cfg.run.mcap_episodes > 0:
            n = cfg.run.mcap_episodes
            silp.record_mcap(
                str(self.dir / "policy.mcap"), self.policy(False, policy),
                episodes=n, seed=cfg.eval.eval_seed, config=cfg.eval_env_config(),
                draws=list(reachable_draws(cfg.env_task, n, cfg.eval.eval_seed)[0]) if cfg.eval.eval_reachable_only else None,
            )
