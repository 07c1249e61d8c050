"""Running mean/std normalisation of observations, as in the HER baselines' normaliser
(Andrychowicz et al. 2017; Plappert et al. 2018) but without clipping, so that on export
it folds exactly into the actor's first layer and the exported actor stays a plain MLP
on the raw 15-d state (``Normalizer.fold_into``)."""

from __future__ import annotations

import numpy as np
import torch
from torch import nn


class Normalizer:
    """``(x - mean) / max(std, eps)`` with statistics accumulated in float64 from every
    collected observation. Disabled, it is the identity."""

    def __init__(self, dim: int, enabled: bool, device: torch.device, eps: float = 0.01) -> None:
        self.dim, self.enabled, self.device, self.eps = dim, enabled, device, eps
        self.count = 0.0
        self.sum = np.zeros(dim)
        self.sumsq = np.zeros(dim)
        self._refresh()

    def _refresh(self) -> None:
        if self.count > 0:
            mean = self.sum / self.count
            std = np.sqrt(np.maximum(self.sumsq / self.count - mean**2, 0.0))
        else:
            mean, std = np.zeros(self.dim), np.ones(self.dim)
        self.mean_np, self.std_np = mean, np.maximum(std, self.eps)
        self.mean = torch.as_tensor(self.mean_np, dtype=torch.float32, device=self.device)
        self.std = torch.as_tensor(self.std_np, dtype=torch.float32, device=self.device)

    def update(self, obs: np.ndarray) -> None:
        """Adds the rows of ``obs`` (N, dim) to the statistics."""
        if not self.enabled or len(obs) == 0:
            return
        obs = np.asarray(obs, dtype=np.float64).reshape(-1, self.dim)
        self.count += len(obs)
        self.sum += obs.sum(0)
        self.sumsq += (obs**2).sum(0)
        self._refresh()

    def __call__(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.mean) / self.std if self.enabled else x

    def fold_into(self, first: nn.Linear) -> None:
        """Rewrites ``first`` (in place) so that ``first(x) == first_old(normalise(x))``:
        ``W' = W / std`` (per input), ``b' = b - W' mean``."""
        if not self.enabled:
            return
        with torch.no_grad():
            w = first.weight.double() / torch.as_tensor(self.std_np, dtype=torch.float64, device=first.weight.device)
            b = first.bias.double() - w @ torch.as_tensor(self.mean_np, dtype=torch.float64, device=first.weight.device)
            first.weight.copy_(w.float())
            first.bias.copy_(b.float())

    def state_dict(self) -> dict:
        return {"count": np.array(self.count), "sum": self.sum.copy(), "sumsq": self.sumsq.copy()}

    def load_state_dict(self, d: dict) -> None:
        self.count = float(np.asarray(d["count"]))
        self.sum = np.asarray(d["sum"], dtype=np.float64).copy()
        self.sumsq = np.asarray(d["sumsq"], dtype=np.float64).copy()
        self._refresh()
