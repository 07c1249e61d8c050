"""trainer/gemm.py: both BLAS backends give torch's products, route what they should to
torch, and reject unknown names."""

from __future__ import annotations

import pytest
import torch

import trainer.gemm as gemm
from trainer.config import ConfigError, TrainConfig
from trainer.gemm import MIN_SIDE, Gemm, resolve


def operands(m: int, k: int, n: int, layout: str) -> tuple[torch.Tensor, torch.Tensor]:
    g = torch.Generator().manual_seed(m * 7 + k * 3 + n)
    if layout == "plain":
        return torch.randn(m, k, generator=g), torch.randn(k, n, generator=g)
    if layout == "transposed":  # both operands transposed views, as backward's d^T and W^T
        return torch.randn(k, m, generator=g).t(), torch.randn(n, k, generator=g).t()
    # a column slice of a wider matrix (the action columns of a critic's first layer), and a
    # row-strided view that BLAS cannot take as it lies
    return torch.randn(m, k + 5, generator=g)[:, 2 : k + 2], torch.randn(2 * k, n, generator=g)[::2]


@pytest.mark.parametrize("backend", ["torch", "openblas"])
@pytest.mark.parametrize("layout", ["plain", "transposed", "sliced"])
@pytest.mark.parametrize("shape", [(256, 64, 96), (40, 33, 32), (256, 3, 64), (5, 64, 64), (64, 64, 1)])
def test_mm_is_torchs_product(backend, layout, shape):
    a, b = operands(*shape, layout)
    out = Gemm(backend).mm(a, b)
    ref = a.double() @ b.double()
    assert out.dtype == torch.float32 and out.shape == (shape[0], shape[2]) and out.is_contiguous()
    assert (out.double() - ref).abs().max().item() <= 1e-5 * ref.abs().max().item()


@pytest.mark.parametrize("backend", ["torch", "openblas"])
def test_linear_is_nn_linear(backend):
    lin = torch.nn.Linear(48, 40)
    x = torch.randn(70, 48)
    with torch.no_grad():  # weights that require grad are read through detach
        got = Gemm(backend).linear(x, lin.weight, lin.bias)
        ref = lin(x)
        none = Gemm(backend).linear(x, lin.weight, None)
    assert (got - ref).abs().max().item() < 1e-5
    assert (none + lin.bias - ref).abs().max().item() < 1e-5


def test_numpy_takes_only_wide_float32_cpu_products():
    g = Gemm("openblas")
    wide = torch.randn(MIN_SIDE, MIN_SIDE)
    assert g._numpy(wide, wide)
    assert not g._numpy(wide[:, : MIN_SIDE - 1], torch.randn(MIN_SIDE - 1, MIN_SIDE))
    assert not g._numpy(wide.to(torch.bfloat16), wide.to(torch.bfloat16))
    assert not Gemm("torch")._numpy(wide, wide)
    # a bfloat16 product still comes out right, through torch
    a = torch.randn(64, 64).to(torch.bfloat16)
    assert g.mm(a, a).dtype == torch.bfloat16


def test_openblas_runs_on_the_configured_threads():
    from threadpoolctl import threadpool_info

    Gemm("openblas", threads=1)
    blas = [i for i in threadpool_info() if i["internal_api"] == "openblas"]
    assert blas and all(i["num_threads"] == 1 for i in blas)


def test_auto_resolves_by_cpu_vendor_and_numpy_blas(monkeypatch):
    monkeypatch.setattr(gemm, "numpy_blas", lambda: "scipy-openblas")
    monkeypatch.setattr(gemm, "cpu_vendor", lambda: "AuthenticAMD")
    assert resolve("auto") == "openblas"
    for other in ("GenuineIntel", "", "ARM"):
        monkeypatch.setattr(gemm, "cpu_vendor", lambda v=other: v)
        assert resolve("auto") == "torch"
    monkeypatch.setattr(gemm, "cpu_vendor", lambda: "AuthenticAMD")
    monkeypatch.setattr(gemm, "numpy_blas", lambda: "accelerate")
    assert resolve("auto") == "torch"
    assert resolve("torch") == "torch" and resolve("openblas") == "openblas"


def test_unknown_backend_names_the_valid_ones():
    with pytest.raises(ValueError, match="auto, torch, openblas"):
        resolve("eigen")
    with pytest.raises(ConfigError, match="auto, torch, openblas"):
        TrainConfig(gemm="eigen").validate()
    # the backend is not part of a run's identity (float rounding only, like update_impl)
    assert TrainConfig(gemm="torch").identity() == TrainConfig(gemm="openblas").identity()


@pytest.mark.skipif(not __import__("os").path.exists("/proc/cpuinfo"), reason="reads /proc/cpuinfo")
def test_this_machines_numpy_blas_and_vendor_are_read():
    assert gemm.numpy_blas() != ""
    assert gemm.cpu_vendor() != ""
