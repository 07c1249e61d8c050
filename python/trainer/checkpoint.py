"""Atomic checkpoints (torch.save to a temp file, then os.replace) loaded with
``weights_only=True``, and the safetensors export of the actor."""

from __future__ import annotations

import json
import os
import zipfile
from pathlib import Path

import numpy as np
import torch
from safetensors.torch import save

from trainer.config import with_legacy


class CheckpointError(RuntimeError):
    """A checkpoint is missing, corrupt, or from another configuration."""


def to_torch(tree):
    """numpy arrays -> tensors (weights_only loading accepts tensors, not ndarrays)."""
    if isinstance(tree, np.ndarray):
        return torch.from_numpy(tree if tree.flags.c_contiguous else tree.copy())  # keeps 0-d arrays 0-d
    if isinstance(tree, dict):
        return {k: to_torch(v) for k, v in tree.items()}
    if isinstance(tree, (list, tuple)):
        return type(tree)(to_torch(v) for v in tree)
    return tree


def to_numpy(tree):
    if isinstance(tree, torch.Tensor):
        return tree.numpy()
    if isinstance(tree, dict):
        return {k: to_numpy(v) for k, v in tree.items()}
    return tree


def save_atomic(obj: dict, path: Path) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    torch.save(obj, tmp)
    os.replace(tmp, path)


def load(path: Path, identity: dict) -> dict:
    """Loads a checkpoint, checking it belongs to a run with the same ``identity``."""
    if not path.exists():
        raise CheckpointError(f"no checkpoint at {path}")
    try:
        with zipfile.ZipFile(path) as z:
            bad = z.testzip()  # the CRC-32 of every member, as torch.save wrote them
    except (zipfile.BadZipFile, OSError) as e:
        raise CheckpointError(f"cannot read checkpoint {path}: {e}") from e
    if bad is not None:
        raise CheckpointError(f"checkpoint {path} is corrupt: {bad} fails its CRC-32 check")
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as e:  # torch raises several types on corrupt files
        raise CheckpointError(f"cannot read checkpoint {path}: {e}") from e
    if not isinstance(ckpt, dict) or "identity" not in ckpt:
        raise CheckpointError(f"checkpoint {path} has no configuration identity; it was not written by silp-train")
    # A setting added after the checkpoint was written had its legacy value then.
    try:
        theirs = with_legacy(json.loads(ckpt["identity"]))
    except (TypeError, ValueError) as e:
        raise CheckpointError(f"checkpoint {path} has an unreadable configuration identity: {e}") from e
    if theirs != identity:
        diff = sorted(k for k in set(theirs) | set(identity) if theirs.get(k) != identity.get(k))
        raise CheckpointError(f"checkpoint {path} was written by a different configuration (differs in: {', '.join(diff)})")
    return ckpt


def actor_meta(cfg, **extra) -> dict:
    """The safetensors metadata of an exported actor of ``cfg``'s run (what :func:`load_actor`
    needs to rebuild it), plus ``extra`` (e.g. ``epoch``)."""
    from trainer.replay import ACT, OBS

    return {"algo": cfg.algo.name, "method": cfg.method.name, "task": cfg.env.task, "hidden": list(cfg.algo.hidden), "obs_dim": OBS, "act_dim": ACT, **extra}


def canonical_header(blob: bytes) -> bytes:
    """``blob`` (a safetensors file) with its ``__metadata__`` keys in sorted order.

    The safetensors writer emits the metadata map in hash order, which changes from one call
    to the next; sorting it makes identical weights and metadata identical bytes. The header
    keeps its length (the same JSON, reordered, padded with spaces as the format allows)."""
    n = int.from_bytes(blob[:8], "little")
    header = json.loads(blob[8 : 8 + n])
    meta = header.pop("__metadata__", None)
    ordered = {"__metadata__": dict(sorted(meta.items()))} if meta else {}
    ordered.update(header)
    text = json.dumps(ordered, separators=(",", ":"), ensure_ascii=False).encode()
    if len(text) > n:
        raise ValueError(f"re-serialised safetensors header is {len(text)} bytes, longer than the {n} written")
    return blob[:8] + text.ljust(n, b" ") + blob[8 + n :]


def export_actor(actor: torch.nn.Module, path: Path, meta: dict) -> None:
    """Writes the actor's weights as safetensors with the architecture in the metadata
    (atomically; the same weights and metadata give the same bytes)."""
    tensors = {k: v.detach().cpu().contiguous() for k, v in actor.state_dict().items()}
    blob = canonical_header(save(tensors, metadata={k: json.dumps(v) for k, v in meta.items()}))
    tmp = path.with_suffix(".tmp")
    tmp.write_bytes(blob)
    os.replace(tmp, path)


def load_actor(path: str | Path) -> torch.nn.Module:
    """Loads an exported actor (``actor.safetensors``); errors name the file and tensor."""
    from safetensors import safe_open

    from trainer.networks import Actor

    import silp

    path = Path(path)
    if not path.exists():
        raise CheckpointError(f"no actor file at {path}")
    # The Rust runtime's loader decides what a valid actor file is (f32 tensors of the
    # declared shapes, every weight finite), for silp-eval, NativePolicy and silp-env alike.
    try:
        silp.NativePolicy(str(path))
    except silp.SilpError as e:
        raise CheckpointError(f"invalid actor {path}: {e}") from e
    try:
        with safe_open(str(path), "pt") as f:
            meta = {k: json.loads(v) for k, v in (f.metadata() or {}).items()}
            tensors = {k: f.get_tensor(k) for k in f.keys()}
    except Exception as e:
        raise CheckpointError(f"cannot read actor {path}: {e}") from e
    for key in ("hidden", "algo"):
        if key not in meta:
            raise CheckpointError(f"actor {path} has no '{key}' in its metadata (not written by silp-train)")
    actor = Actor(meta.get("obs_dim", 15), meta.get("act_dim", 3), tuple(meta["hidden"]), stochastic=meta["algo"] == "sac")
    try:
        actor.load_state_dict(tensors)
    except RuntimeError as e:
        raise CheckpointError(f"actor {path} does not match its declared architecture: {e}") from e
    return actor.eval()


def actor_policy(actor: torch.nn.Module):
    """``actor`` (e.g. from :func:`load_actor`) as the batched policy the rollouts take:
    float64 states ``(n, obs_dim)`` in, its deterministic float64 actions out, no autograd."""

    def policy(obs: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return actor(torch.as_tensor(obs, dtype=torch.float32)).numpy().astype(np.float64)

    return policy


def load_agent(run_dir: str | Path):
    """The config and the agent (actor, critics, normaliser) of a run folder's last
    checkpoint, for probes and analysis; errors as :func:`load`."""
    from trainer.agent import Agent
    from trainer.config import TrainConfig

    run_dir = Path(run_dir)
    if not (run_dir / "config.json").exists():
        raise CheckpointError(f"no config.json in {run_dir}")
    cfg = TrainConfig.from_json((run_dir / "config.json").read_text())
    agent = Agent(cfg, torch.device("cpu"))
    agent.load_state_dict(load(run_dir / "checkpoint.pt", cfg.identity())["agent"])
    return cfg, agent
