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


def test_auto_resolves_by_cpu_generation_and_numpy_blas(monkeypatch):
    monkeypatch.setattr(gemm, "numpy_blas", lambda: "scipy-openblas")
    # Zen 2 (EPYC Rome, family 23 model 49; Renoir 0x60, Matisse 0x71)
    for cpu in (("AuthenticAMD", 23, 49), ("AuthenticAMD", 23, 0x30), ("AuthenticAMD", 23, 0x71)):
        monkeypatch.setattr(gemm, "cpu_id", lambda c=cpu: c)
        assert resolve("auto") == "openblas", cpu
    # Zen 1 / Zen+ (family 23 below model 0x30: 3.5x slower there), Zen 3 (family 25 model 1: even or
    # slower there), Zen 4/5 (unmeasured), older AMD, other vendors, unreadable
    for cpu in (("AuthenticAMD", 23, 1), ("AuthenticAMD", 23, 0x2F), ("AuthenticAMD", 25, 1), ("AuthenticAMD", 25, 0x11),
                ("AuthenticAMD", 26, 2), ("AuthenticAMD", 21, 2), ("GenuineIntel", 6, 85),
                ("", -1, -1), ("ARM", -1, -1), ("AuthenticAMD", -1, -1)):
        monkeypatch.setattr(gemm, "cpu_id", lambda c=cpu: c)
        assert resolve("auto") == "torch", cpu
    monkeypatch.setattr(gemm, "cpu_id", lambda: ("AuthenticAMD", 23, 49))
    monkeypatch.setattr(gemm, "numpy_blas", lambda: "accelerate")
    assert resolve("auto") == "torch"
    assert resolve("torch") == "torch" and resolve("openblas") == "openblas"


def test_cpu_id_reads_the_first_processor(monkeypatch, tmp_path):
    info = tmp_path / "cpuinfo"
    info.write_text(
        "processor\t: 0\nvendor_id\t: AuthenticAMD\ncpu family\t: 23\nmodel\t\t: 49\nmodel name\t: AMD EPYC\n\n"
        "processor\t: 1\nvendor_id\t: GenuineIntel\ncpu family\t: 6\nmodel\t\t: 85\n"
    )
    real_open = open

    def fake_open(path, *a, **k):
        return real_open(info if path == "/proc/cpuinfo" else path, *a, **k)

    monkeypatch.setattr("builtins.open", fake_open)
    gemm.cpu_id.cache_clear()
    try:
        assert gemm.cpu_id() == ("AuthenticAMD", 23, 49)
        info.write_text("vendor_id\t: AuthenticAMD\ncpu family\t: ?\n")
        gemm.cpu_id.cache_clear()
        assert gemm.cpu_id() == ("AuthenticAMD", -1, -1)
    finally:
        gemm.cpu_id.cache_clear()


def test_unknown_backend_names_the_valid_ones():
    with pytest.raises(ValueError, match="auto, torch, openblas"):
        resolve("eigen")
    with pytest.raises(ConfigError, match="auto, torch, openblas"):
        TrainConfig.of(gemm="eigen").validate()
    # the backend is not part of a run's identity (float rounding only, like update_impl)
    assert TrainConfig.of(gemm="torch").identity() == TrainConfig.of(gemm="openblas").identity()


@pytest.mark.skipif(not __import__("os").path.exists("/proc/cpuinfo"), reason="reads /proc/cpuinfo")
def test_this_machines_numpy_blas_and_cpu_are_read():
    assert gemm.numpy_blas() != ""
    vendor, family, model = gemm.cpu_id()
    assert vendor != "" and family >= 0 and model >= 0
