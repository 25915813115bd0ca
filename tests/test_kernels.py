"""Compiled per-point kernels equal CasADi's own evaluation and are built once (cached by a hash)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from collocate import kernels


def _small_function():
    x = ca.SX.sym("x", 4)
    p = ca.SX.sym("p", 2)
    y = ca.vertcat(ca.sin(x[0]) * x[1] ** 2 + p[0], ca.exp(-x[2]) * ca.cos(x[3]) * p[1])
    return ca.Function("small_kernel", [x, p], [y, ca.jacobian(y, x)])


def test_compiled_kernel_matches_and_is_cached(tmp_path, monkeypatch):
    monkeypatch.setenv("COLLOCATE_CACHE", str(tmp_path))
    fn = _small_function()
    fast = kernels.compiled(fn)
    rng = np.random.default_rng(0)
    for _ in range(5):
        x, p = rng.normal(size=4), rng.normal(size=2)
        for ours, ref in zip(fast(x, p), fn(x, p)):
            np.testing.assert_allclose(np.array(ours), np.array(ref), rtol=1e-12, atol=1e-14)
    libraries = list((tmp_path / "kernels").glob("small_kernel_*.so"))
    assert len(libraries) == 1
    stamp = libraries[0].stat().st_mtime_ns
    kernels.compiled(fn)  # second request: loaded from the cache, not rebuilt
    assert libraries[0].stat().st_mtime_ns == stamp
    assert kernels.kernel_key(fn) != kernels.kernel_key(fn, ("-O0", "-fPIC", "-shared"))
