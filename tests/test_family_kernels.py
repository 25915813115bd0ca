"""Model families (issue 21): one compiled kernel serves every scaled member of a model's topology.

The reference is each member's own numeric kernel (its numbers baked in as constants, evaluated by CasADi's VM):
the family kernel, compiled once for one member and fed another member's family constants, must reproduce it.
"""

from __future__ import annotations

import re
import time

import numpy as np
import pytest

from collocate.formulations import transcription as tr
from collocate.model import kernels, load_model
from collocate.model.family import family_constants
from collocate.problem.goals import CoordinateTracking
from tests.random_models import random_tree_xml

GOALS = (CoordinateTracking,)


def _scaled(xml: str, factor: float) -> str:
    """The same tree scaled as OpenSim's scale tool would: lengths × factor, masses × factor³, inertias × factor⁵,
    sphere radii × factor; the coupling polynomials and reference angles changed too."""
    def times(values: str, k: float) -> str:
        return " ".join(f"{float(v) * k:.8g}" for v in values.split())

    xml = re.sub(r'(?<![a-z])pos="([^"]+)"', lambda m: f'pos="{times(m.group(1), factor)}"', xml)
    xml = re.sub(r'mass="([^"]+)"', lambda m: f'mass="{times(m.group(1), factor ** 3)}"', xml)
    xml = re.sub(r'diaginertia="([^"]+)"', lambda m: f'diaginertia="{times(m.group(1), factor ** 5)}"', xml)
    xml = re.sub(r'type="sphere" size="([^"]+)"', lambda m: f'type="sphere" size="{times(m.group(1), factor)}"', xml)
    xml = re.sub(r'polycoef="([^"]+)"', lambda m: f'polycoef="{times(m.group(1), 1.1)}"', xml)
    return re.sub(r'ref="([^"]+)"', lambda m: f'ref="{times(m.group(1), 0.8)}"', xml)


@pytest.fixture()
def family(tmp_path, monkeypatch):
    """A random tree with couplings and contact spheres, and a scaled copy of it; an empty kernel cache."""
    monkeypatch.setenv("COLLOCATE_CACHE", str(tmp_path))
    monkeypatch.setattr(tr, "FAMILY_FLAGS", ("-O0", "-fPIC", "-shared"))  # quick to build
    monkeypatch.setenv("COLLOCATE_KERNEL_FLAGS", "-O0 -fPIC -shared")  # and so in the background build
    xml = random_tree_xml(11, n_bodies=5, couplings=True, contact=True)
    return load_model(xml), load_model(_scaled(xml, 1.07))


def _inputs(model, kernel, rng):
    """A scaled point, tracking references and the numeric kernel's parameters (unit scales, the floor at rest,
    the model's spheres, random tracking weights)."""
    nx, n = kernel.size1_in(0), model.n
    par = np.concatenate([np.ones(nx + n), np.zeros(3), [700.0], model.sphere_positions.ravel(order="F"),
                          rng.uniform(0.5, 2.0, 2 * n)])
    return rng.normal(0, 0.3, nx), rng.normal(0, 0.3, kernel.size1_in(1)), par


@pytest.mark.slow
def test_scaled_member_solves_on_the_first_members_compile(family, tmp_path):
    first, scaled = family
    assert not np.allclose(family_constants(first), family_constants(scaled))
    assert tr._family_kernel(first, GOALS)[1] == tr._family_kernel(scaled, GOALS)[1]  # one key for both
    tr.compiled_family_kernels(first, GOALS)
    libraries = sorted((tmp_path / "kernels").glob("point_*.so"))
    assert len(libraries) == 3 and tr.family_kernels_cached(scaled, GOALS)
    stamps = [p.stat().st_mtime_ns for p in libraries]
    _, compiled, kind = tr.model_kernels(scaled, GOALS, "auto")
    assert kind == "compiled"
    assert sorted((tmp_path / "kernels").glob("point_*.so")) == libraries  # no new compile
    assert [p.stat().st_mtime_ns for p in libraries] == stamps
    own = tr.derivative_kernels(tr.point_kernel(scaled, GOALS))  # the scaled model's numbers as constants
    rng = np.random.default_rng(2)
    kernel = tr._family_kernel(scaled, GOALS)[0]
    for _ in range(3):
        x, ref, par = _inputs(scaled, kernel, rng)
        fed = np.concatenate([par, family_constants(scaled)])
        lam = rng.normal(size=scaled.n)
        for name, extra in (("jacobian", ()), ("gradient", ()), ("hessian", (lam, 0.7))):
            ours, theirs = compiled[name].call([x, ref, fed, *extra]), own[name].call([x, ref, par, *extra])
            for ours, theirs in zip(ours, theirs):
                np.testing.assert_allclose(np.array(ours), np.array(theirs), rtol=1e-9, atol=1e-9)
        first_numbers = np.concatenate([par, family_constants(first)])  # the first member's: another answer
        assert np.max(np.abs(np.array(compiled["jacobian"](x, ref, first_numbers)[1])
                             - np.array(own["jacobian"](x, ref, par)[1]))) > 1e-3


@pytest.mark.slow
def test_auto_mode_builds_in_the_background_then_uses_the_compile(family, tmp_path):
    """'auto' on an empty cache: the SX VM now and one background build; once it is done, the compiled kernels
    (a second request meanwhile starts no second build)."""
    model, _ = family
    assert tr.model_kernels(model, GOALS, "auto")[2] == "vm"
    assert not tr.start_family_build(model, GOALS)  # one at a time
    deadline = time.time() + 120
    while not tr.family_kernels_cached(model, GOALS) and time.time() < deadline:
        time.sleep(0.5)
    assert tr.model_kernels(model, GOALS, "auto")[2] == "compiled"
    while (tmp_path / "kernels" / "background_build.lock").exists() and time.time() < deadline:
        time.sleep(0.2)  # the lock goes when the process ends
    assert not (tmp_path / "kernels" / "background_build.lock").exists()
    assert tr.model_kernels(model, GOALS, "vm")[2] == "vm"


def test_kernel_mode_names_and_errors(monkeypatch):
    monkeypatch.delenv("COLLOCATE_KERNELS", raising=False)
    assert [kernels.kernel_mode(v) for v in (None, True, False, "vm")] == ["auto", "compiled", "vm", "vm"]
    monkeypatch.setenv("COLLOCATE_KERNELS", "compiled")
    assert kernels.kernel_mode(None) == "compiled"
    monkeypatch.setenv("COLLOCATE_KERNELS", "fast")
    with pytest.raises(kernels.CollocateError, match="kernel mode 'fast'.*expected one of auto, vm, compiled"):
        kernels.kernel_mode(None)


def test_background_build_finds_goals_outside_the_registry():
    """The build process re-imports each goal class by module and name: also those defined outside GOALS (the
    demo's synthesis goal), which a lookup by key would miss."""
    from collocate import demo
    from collocate.formulations.family_build import goal_class

    for cls in (CoordinateTracking, demo.TargetGrf):
        assert goal_class(f"{cls.__module__}:{cls.__qualname__}") is cls
