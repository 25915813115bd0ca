"""collocate calibrate (collocate.calibration): the surrogate search on an analytic case, errors that name the
calibration file and field, and a small calibration end to end on OpenCap subject 4 (issue 20's keys in
calibration.json, a rerun that resumes from the cache, --weights-from, a folder of another calibration refused)."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml
from scipy.stats import qmc

from collocate.api import solve
from collocate.calibration import calibrate, load_calibration
from collocate.calibration.file import Pair
from collocate.calibration.method import Measured, cross_validation, fit_surrogates, pair_entry, surrogate_minimum
from collocate.calibration.report import write_report
from collocate.cli import main
from collocate.errors import CollocateError, ProblemError

from .conftest import ROOT

SHIPPED = ROOT / "calibrations" / "opencap_subject4_toe_out.yaml"


def test_surrogate_finds_the_weights_that_match_both_peaks():
    """Peaks y₁ = 10 + 20·x₀ + 3·x₀², y₂ = 5 + 10·x₁ (x₂ has no effect) sampled on a 20-point Latin hypercube:
    the surrogates' minimum of Σ (T − μ)² for T = y(0.5, 0.7, ·) lies at x₀ = 0.5, x₁ = 0.7, and leave-one-out
    predicts the peaks within 2 % of their range."""
    x = qmc.LatinHypercube(3, seed=1).random(20)
    y = np.column_stack([10 + 20 * x[:, 0] + 3 * x[:, 0] ** 2, 5 + 10 * x[:, 1]])
    target = [10 + 10 + 0.75, 12.0]
    gps = fit_surrogates(x, y, seed=0)
    best = surrogate_minimum(gps, target, 3, seed=0, optimism=0.0, avoid=x)
    assert best[0] == pytest.approx(0.5, abs=0.03) and best[1] == pytest.approx(0.7, abs=0.03)
    cv = cross_validation(x, y, gps, target)
    assert cv["rmse_nm"][0] < 0.02 * 23 and cv["rmse_nm"][1] < 0.02 * 10
    assert len(cv["held_back"]) == 20


def _write(tmp_path, data, name="cal.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _shipped(shared_data, shipped=SHIPPED):
    """The shipped file with paths made absolute (so that it can be written elsewhere)."""
    data = yaml.safe_load(shipped.read_text())
    base = shipped.parent
    data["inner_problem"] = str((base / data["inner_problem"]).resolve())
    data["participant"]["model"] = str((base / data["participant"]["model"]).resolve())
    for pair in [data["calibrate_on"], *data["test_on"]]:
        for trial in pair.values():
            trial["ik"], trial["grf"] = (str((base / trial[k]).resolve()) for k in ("ik", "grf"))
    return data


def _solve_by_hand(data, natural, weights, toward=None):
    """The KAM peaks (N·m) of the calibration's inner problem solved with collocate.api.solve on ``natural``, on its
    own foot path or ``toward`` a modified trial's (offsets fitted to it), with ``weights``."""
    path = [] if toward is None else [
        "goals.foot_path.offsets_from=" + json.dumps({k: toward[k] for k in ("ik", "grf", "mapping")})]
    result = solve(data["inner_problem"], None, [
        f"model.path={data['participant']['model']}", "participant.mass_kg=62.6", "participant.height_m=1.68",
        "participant.affected_side=left", f"trial.ik={natural['ik']}", f"trial.grf={natural['grf']}",
        f"trial.mapping={natural['mapping']}", *data["set"], *path,
        *(f"{k}={v}" for k, v in weights.items())], verbose=False, simulated_baseline=False)
    return result.peak_summary()["kam_peaks_nm"]["post"]


def test_a_predicted_peak_at_another_phase_than_the_measured_one_is_a_warning():
    """The second KAM peak of a curve without a push-off hump lies at the half's boundary (50 % of the stance) where
    the measured one is at 74 %: the pair's entry warns that the two are different events; at 70 % it does not."""
    grid = np.linspace(0.0, 1.0, 101)
    measured = Measured(grid, np.zeros_like(grid), (0.0, 1.0), [27.4, 13.1], [24.0, 74.0])
    pair = Pair({"name": "walking1"}, {"name": "walkingTO1"}, "calibrate_on")
    record = {"predicted_nm": [30.0, 17.0], "phases_pct": [26.0, 50.0], "status": "success", "result_dir": "x"}
    entry = pair_entry(pair, measured, measured, record)
    assert entry["kam_peak_phases_pct_stance"] == {"measured": [24.0, 74.0], "predicted": [26.0, 50.0]}
    assert len(entry["warnings"]) == 1
    assert "second KAM peak lies at 50 %" in entry["warnings"][0] and "walkingTO1's at 74 %" in entry["warnings"][0]
    assert pair_entry(pair, measured, measured, {**record, "phases_pct": [26.0, 70.0]})["warnings"] == []


@pytest.mark.parametrize("change, field, message", [
    (lambda d: d["weights"].update({"goals.effort.weight": [10, 1]}), "weights.goals.effort.weight",
     "low < high"),
    (lambda d: d.update(inner_problem="missing.yaml"), "inner_problem", "file not found"),
    (lambda d: d["calibrate_on"]["modified"].update(name=d["calibrate_on"]["natural"]["name"]),
     "calibrate_on.modified.name", "both named"),
    (lambda d: d.update(test_ons=[]), "test_ons", "unknown key"),
    (lambda d: d["test_on"].append(d["calibrate_on"]), "test_on[2].modified.name", "calibrated on is no test"),
    (lambda d: d.update(calibrate_on=[]), "calibrate_on", "at least 1 item"),
    (lambda d: d.update(calibrate_on=[d["calibrate_on"], {"natural": d["calibrate_on"]["natural"]}]),
     "calibrate_on[1].modified", "missing required key 'modified'"),
    (lambda d: d["weights"].update({"goals.tracking[7].weight": [1, 10]}), "weights.goals.tracking[7].weight",
     "has 3 item"),
])
def test_errors_name_the_calibration_file_and_field(tmp_path, shared_data, change, field, message):
    data = _shipped(shared_data)
    change(data)
    with pytest.raises(ProblemError, match=message) as caught:
        load_calibration(_write(tmp_path, data))
    assert "cal.yaml" in str(caught.value) and f"field '{field}'" in str(caught.value)


@pytest.mark.solve
@pytest.mark.slow
def test_small_calibration_end_to_end(tmp_path, shared_data, capsys):
    """Two Latin-hypercube samples, no infill, on a 30 ms mesh: calibration.json carries issue 20's keys; a rerun
    runs no inner solve; --weights-from predicts the test pair with the same weights; another calibration may not
    write into the folder."""
    data = _shipped(shared_data)
    data.update(set=["mesh.interval_s=0.03", "solver.max_iterations=200"], test_on=[],
                search={"method": "lhs", "samples": 2, "seed": 3}, workers=1)
    small = _write(tmp_path, data)
    out = tmp_path / "cal"
    assert main(["calibrate", str(small), "-o", str(out), "--no-report"]) == 0
    result = json.loads((out / "calibration.json").read_text())
    for key in ("weights", "inner_solves", "seconds", "calibrate_on", "test_on"):
        assert key in result
    entry = result["calibrate_on"]
    assert (entry["natural"], entry["modified"]) == ("walking1", "walkingTO1")
    assert len(entry["kam_peaks_nm"]["measured"]) == 2 and len(entry["kam_peaks_nm"]["predicted"]) == 2
    measured, predicted = entry["kam_peaks_nm"]["measured"], entry["kam_peaks_nm"]["predicted"]
    assert entry["error_pct"] == pytest.approx([100 * (p - m) / m for m, p in zip(measured, predicted)])
    first, second = entry["kam_peak_phases_pct_stance"]["measured"]  # walkingTO1's own peaks, one in each half
    assert 10 < first < 40 and 50 <= second < 100
    assert len(entry["kam_peak_phases_pct_stance"]["predicted"]) == 2 and isinstance(entry["warnings"], list)
    assert result["inner_solves"] == 2 and set(result["weights"]) == set(data["weights"])
    best = min(result["search"]["samples"], key=lambda s: s["error_nm2"])
    assert best["weights"] == result["weights"]

    assert main(["calibrate", str(small), "-o", str(out), "--no-report"]) == 0  # resumed: every solve cached
    assert json.loads((out / "calibration.json").read_text())["inner_solves_run"] == 0

    tests = dict(data, test_on=[_shipped(shared_data)["test_on"][0]])
    with_test = _write(tmp_path, tests, "with_test.yaml")
    assert main(["calibrate", str(with_test), "--weights-from", str(out), "-o", str(tmp_path / "pred")]) == 0
    predicted = json.loads((tmp_path / "pred" / "calibration.json").read_text())
    assert predicted["weights"] == result["weights"] and "calibrate_on" not in predicted
    assert [(e["natural"], e["modified"]) for e in predicted["test_on"]] == [("walking2", "walkingTO2")]
    page = (tmp_path / "pred" / "report.html").read_text()
    phases = predicted["test_on"][0]["kam_peak_phases_pct_stance"]  # the report shows where each peak lies
    assert f"{phases['measured'][1]:.0f} → {phases['predicted'][1]:.0f}" in page

    with pytest.raises(CollocateError, match="another calibration"):
        calibrate(load_calibration(with_test), out)


@pytest.mark.solve
@pytest.mark.slow
def test_an_inverse_calibration_says_where_its_peaks_lie(tmp_path, shared_data):
    """The inverse formulation's inner solves report their peaks' phases too (summary.json
    ``peak_phases_pct_stance``), so its calibration.json holds them: two Latin-hypercube samples of the shipped
    inverse calibration, each predicted peak in its half of the stance."""
    data = _shipped(shared_data, SHIPPED.with_name("opencap_subject4_toe_out_inverse.yaml"))
    data.update(test_on=[], search={"method": "lhs", "samples": 2, "seed": 3}, workers=1)
    entry = calibrate(load_calibration(_write(tmp_path, data)), tmp_path / "cal")["calibrate_on"]
    first, second = entry["kam_peak_phases_pct_stance"]["predicted"]
    assert 0 <= first <= 50 <= second <= 100 and isinstance(entry["warnings"], list)


@pytest.mark.solve
@pytest.mark.slow
def test_change_prediction_adds_the_simulated_change_to_the_measured_natural_peaks(tmp_path, shared_data):
    """``prediction: change``: per weight sample two inner solves, toward the modified foot path and on the natural
    trial's own (offsets 0); the baseline's peaks are those of the inner problem solved by hand with no offsets,
    and the prediction is the natural trial's measured peaks plus the change between the two solves. A folder of
    the absolute calibration is refused (another key)."""
    data = _shipped(shared_data)
    data.update(set=["mesh.interval_s=0.03", "solver.max_iterations=200"], test_on=[], prediction="change",
                search={"method": "lhs", "samples": 2, "seed": 3}, workers=2)
    path = _write(tmp_path, data)
    out = tmp_path / "cal"
    result = calibrate(load_calibration(path), out)
    entry = result["calibrate_on"]
    assert result["prediction"] == "change" and result["inner_solves"] == 4
    peaks = entry["kam_peaks_nm"]
    natural = entry["naive"]["kam_peaks_nm"]  # the natural trial's measured peaks
    assert peaks["predicted"] == pytest.approx([n + s - b for n, s, b in zip(natural, peaks["simulated"],
                                                                           peaks["baseline"])])
    assert peaks["simulated"] != pytest.approx(peaks["baseline"], abs=0.05)  # the toe-out foot path moved the KAM
    by_hand = _solve_by_hand(data, data["calibrate_on"]["natural"], result["weights"])
    assert peaks["baseline"] == pytest.approx(by_hand, rel=1e-4)
    data["prediction"] = "absolute"
    with pytest.raises(CollocateError, match="another calibration"):
        calibrate(load_calibration(_write(tmp_path, data, "absolute.yaml")), out)


@pytest.mark.solve
@pytest.mark.slow
def test_a_calibration_on_two_pairs_sums_their_errors(tmp_path, shared_data):
    """``calibrate_on`` as a list: each weight sample solves both pairs (2 samples × 2 pairs + 1 test pair = 5 inner
    solves); each pair's entry holds its own solve, whose peaks are those of the inner problem solved by hand toward
    that pair's modified foot path; a sample's E is the sum of both pairs' squared errors; the weights are the
    sample's with the least sum; calibration.json lists both pairs."""
    shipped = _shipped(shared_data)
    data = dict(shipped, set=["mesh.interval_s=0.03", "solver.max_iterations=200"],
                calibrate_on=[shipped["calibrate_on"], shipped["test_on"][0]], test_on=[shipped["test_on"][1]],
                search={"method": "lhs", "samples": 2, "seed": 3}, workers=2)
    cal = load_calibration(_write(tmp_path, data))
    assert [p.field for p in cal.calibrate_on] == ["calibrate_on[0]", "calibrate_on[1]"]
    result = calibrate(cal, tmp_path / "cal")
    first, second = result["calibrate_on"]
    assert [(e["natural"], e["modified"]) for e in (first, second, *result["test_on"])] == [
        ("walking1", "walkingTO1"), ("walking2", "walkingTO2"), ("walking4", "walkingTO3")]
    assert result["inner_solves"] == 5
    samples = result["search"]["samples"]
    for s in samples:
        assert [r["pair"] for r in s["pairs"]] == ["calibrate_on[0]", "calibrate_on[1]"]
        assert s["error_nm2"] == pytest.approx(sum(
            (m - p) ** 2 for e, r in zip((first, second), s["pairs"])
            for m, p in zip(e["kam_peaks_nm"]["measured"], r["predicted_nm"])))
    assert result["weights"] == min(samples, key=lambda s: s["error_nm2"])["weights"]
    walking2, to2 = data["calibrate_on"][1]["natural"], data["calibrate_on"][1]["modified"]
    by_hand = _solve_by_hand(data, walking2, result["weights"], toward=to2)
    assert second["kam_peaks_nm"]["predicted"] == pytest.approx(by_hand, rel=1e-4)
    page = write_report(result, tmp_path / "cal").read_text()
    assert page.count("<th>calibrated on</th>") == 2 and "calibrate_on[1]: KAM over the stance" in page
