"""Compiled per-point kernels equal CasADi's own evaluation and are built once (cached by a hash)."""

from __future__ import annotations

import importlib.util
import re
import shutil
import subprocess

import casadi as ca
import numpy as np
import pytest

from collocate.errors import CollocateError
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
    key = kernels.kernel_key(fn)  # a cache folder shared with a machine of another architecture: not its library
    monkeypatch.setattr(kernels.platform, "machine", lambda: "riscv64")
    assert kernels.kernel_key(fn) != key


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


def _no_system_compiler(monkeypatch, tmp_path):
    """A PATH without any C compiler and no ``$CC``."""
    empty = tmp_path / "empty_bin"
    empty.mkdir()
    monkeypatch.setenv("PATH", str(empty))
    monkeypatch.delenv("CC", raising=False)


@pytest.fixture
def zig_only(tmp_path, monkeypatch):
    """zig's compiler as the only one (no system compiler on the PATH), the kernel cache in ``tmp_path / "cache"``."""
    pytest.importorskip("ziglang", reason="the compiler extra (ziglang) is not installed")
    monkeypatch.setenv("COLLOCATE_CACHE", str(tmp_path / "cache"))
    _no_system_compiler(monkeypatch, tmp_path)
    return tmp_path / "cache" / "kernels"


@pytest.mark.slow
def test_zig_compiles_where_no_system_compiler_is_found(zig_only):
    """Without gcc, cc or clang on the PATH, the ziglang package's C compiler builds the kernel, and it equals
    CasADi's own evaluation."""
    assert kernels.compiler_command() == list(kernels.ZIG_CC)
    fn = _small_function()
    fast = kernels.compiled(fn)
    x, p = np.array([0.3, -1.2, 0.7, 2.0]), np.array([0.5, -1.0])
    for ours, ref in zip(fast(x, p), fn(x, p)):
        np.testing.assert_allclose(np.array(ours), np.array(ref), rtol=1e-12, atol=1e-14)


@pytest.fixture
def objdump():
    """The system's objdump, looked up before a fixture empties the PATH (None where there is none)."""
    return shutil.which("objdump")


@pytest.mark.slow
def test_zig_builds_portable_libraries_and_leaves_no_copies(objdump, zig_only, tmp_path, monkeypatch):
    """A zig-built kernel has no debug information, no instructions beyond the architecture's baseline (zig's
    default is this machine's CPU: AVX where it has it, which an older node sharing the cache would not run), and
    zig's own cache keeps no copy of its object file."""
    monkeypatch.setenv("ZIG_GLOBAL_CACHE_DIR", str(tmp_path / "zig_cache"))
    kernels.compiled(_small_function())
    (library,) = zig_only.glob("small_kernel_*.so")
    assert b".debug_info" not in library.read_bytes()
    assert not list((tmp_path / "zig_cache").glob("**/small_kernel*"))
    if objdump:
        code = subprocess.run([objdump, "-d", str(library)], capture_output=True, text=True, check=True).stdout
        assert re.search(r"\s(add|mul)sd\s", code)  # the kernel's scalar arithmetic is there, SSE2-encoded
        assert not re.search(r"\sv(add|sub|mul|div|fmadd\w*)[sp]d\s", code)


def test_missing_compilers_give_a_clear_error(tmp_path, monkeypatch):
    """A ``$CC`` that is not on the PATH, or no compiler at all, is an error that says what to do; nothing is
    built."""
    monkeypatch.setenv("COLLOCATE_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("CC", "no-such-cc -O2")
    assert not kernels.compiler_available()
    with pytest.raises(CollocateError, match=r"C compiler 'no-such-cc -O2' \(CC\) not found on the PATH"):
        kernels.compiled(_small_function())
    _no_system_compiler(monkeypatch, tmp_path)
    real_find_spec = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "ziglang"
                        else real_find_spec(name, *a))
    assert kernels.compiler_command() is None
    with pytest.raises(CollocateError, match=r"no C compiler found \(gcc, cc, clang on the PATH, or the ziglang "
                                             r"package: pip install 'collocate\[compiler\]'\)"):
        kernels.compiled(_small_function())
    assert not list((tmp_path / "cache").glob("**/*.so"))


def test_cc_with_arguments_is_split_like_a_shell(monkeypatch):
    monkeypatch.setenv("CC", "gcc -march=x86-64")
    assert kernels.compiler_command() == (["gcc", "-march=x86-64"] if shutil.which("gcc") else None)


def test_cc_may_be_a_path_with_spaces(tmp_path, monkeypatch):
    """A ``$CC`` that names one executable is taken whole (a Windows path such as ``C:\\Program Files\\...``)."""
    folder = tmp_path / "Program Files"
    folder.mkdir()
    compiler = folder / "my cc"
    compiler.write_text("#!/bin/sh\n")
    compiler.chmod(0o755)
    monkeypatch.setenv("CC", str(compiler))
    assert kernels.compiler_command() == [str(compiler)]
