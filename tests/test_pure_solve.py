"""A built problem's ``solve()`` is pure (issue 42 item 4): it returns a Solution, writes nothing and prints nothing
(Ipopt's C output included); ``Solution.write(dir)`` writes the files a ``solve(dir)`` writes; progress reaches a
caller through a callback, one label per solve."""

from __future__ import annotations

import json
import os

import pytest

import collocate
from collocate.errors import CollocateError

from .conftest import ROOT

GUPTA = ROOT / "problems" / "gupta2022_kam_reduction.yaml"
#: a 30 ms mesh and paper 004's scaled spheres: a quick solve with its simulated baseline
QUICK = ["mesh.interval_s=0.03", "contact_calibration.enabled=false"]

pytestmark = [pytest.mark.solve]


@pytest.mark.slow
def test_solve_writes_and_prints_nothing_and_write_writes_the_outputs(tmp_path, shared_data, monkeypatch, capfd):
    empty = tmp_path / "empty"
    empty.mkdir()
    monkeypatch.chdir(empty)
    built = collocate.build(GUPTA, QUICK)
    capfd.readouterr()
    calls = []
    solution = built.solve(progress=lambda label, iteration, *rest: calls.append((label, iteration)))
    out, err = capfd.readouterr()
    assert (out, err) == ("", "")
    assert list(empty.iterdir()) == []
    assert solution.success and solution.simulated_baseline is not None
    assert {label for label, _ in calls} == {"trapezoidal", "simulated baseline: trapezoidal"}
    design = [i for label, i in calls if label == "trapezoidal"]
    assert design == list(range(solution.iterations + 1))  # Ipopt's iterations 0..N of the design's solve

    folder = solution.write(tmp_path / "out")
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["objective"] == solution.objective and summary["iterations"] == solution.iterations
    assert summary["simulated_baseline"]["objective"] == solution.simulated_baseline.objective
    assert "This is Ipopt version" in (folder / "ipopt.log").read_text()
    assert not summary["versions"]["ipopt"].startswith("bundled")  # read from the kept log
    assert {"states.sto", "controls.sto", "grf.mot", "knee_moments.sto", "solution.npz",
            "simulated_baseline.npz"} <= set(os.listdir(folder))
    with pytest.raises(CollocateError, match="earlier outputs"):
        solution.write(folder)


@pytest.mark.slow
def test_a_second_solve_of_the_same_built_problem_is_the_same(shared_data):
    """The built problem is not changed by a solve: the KFM ceiling from the simulated baseline and the
    Hermite–Simpson warm start act on that solve's own transcription, so a second solve starts from the same point
    and ends at the same optimum in as many iterations."""
    built = collocate.build(GUPTA, QUICK + ["transcription=hermite-simpson", "bounds.knee_flexion_moment_max_pct=105",
                                            "bounds.knee_flexion_moment_reference=simulated_baseline"])
    x0, bounds = built.transcription.x0.copy(), built.ocp.bound_context
    first, second = built.solve(), built.solve()
    assert (built.transcription.x0 == x0).all() and built.ocp.bound_context == bounds
    assert second.iterations == first.iterations and second.objective == first.objective
    assert first.transcription.ocp.bound_context.kfm_peaks_nm != bounds.kfm_peaks_nm  # the ceiling was applied
