"""Compiled per-point kernels equal CasADi's own evaluation and are built once (cached by a hash)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from collocate.model import kernels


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


def test_lazy_kernel_is_built_only_on_a_cache_miss(tmp_path, monkeypatch):
    """compiled_lazily: the function is made (and compiled) once per key; a warm cache never calls ``make``, and
    another key source is another library."""
    monkeypatch.setenv("COLLOCATE_CACHE", str(tmp_path))
    made = []

    def make():
        made.append(1)
        return _small_function()

    first = kernels.compiled_lazily("small_kernel", "source A", make)
    again = kernels.compiled_lazily("small_kernel", "source A", make)
    assert len(made) == 1
    x, p = np.arange(4.0), np.array([0.5, -1.0])
    np.testing.assert_allclose(np.array(again(x, p)[0]), np.array(_small_function()(x, p)[0]), rtol=1e-12)
    np.testing.assert_allclose(np.array(first(x, p)[1]), np.array(_small_function()(x, p)[1]), rtol=1e-12)
    kernels.compiled_lazily("small_kernel", "source B", make)
    assert len(made) == 2 and len(list((tmp_path / "kernels").glob("small_kernel_*.so"))) == 2
