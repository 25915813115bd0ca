"""Cost-weight calibration (paper 000, method.md §5; ``docs/calibration.md``).

Inner problem: the natural trial solved toward the modified trial's foot path (``goals.foot_path.offsets_from``)
with weights w. Outer problem: minimise E(w) = (T₁ − T₁′(w))² + (T₂ − T₂′(w))² (N·m²) over the modified trial's two
measured KAM peaks T₁, T₂ and the inner solution's T₁′, T₂′. Search (``search.method: surrogate``): a Latin
hypercube of w (``scipy.stats.qmc``, on the weights' log scale), a Gaussian-process regression per peak
(scikit-learn, Matérn 5/2 with one length scale per weight, plus noise), the minimum of E on the surrogate,
verified by true inner solves and added to the samples, round after round until the best verified E stops
improving (by 1 %). ``search.method: lhs`` takes the best verified sample of a plain Latin hypercube instead (the
search without a surrogate). The calibrated w then predicts each ``test_on`` pair's modified KAM peaks with one
inner solve each. With ``prediction: change`` every prediction is the natural trial's measured peaks plus the
change the inner problem predicts (the solve toward the modified foot path minus the same problem on the natural
trial's own foot path), so that the model's error on the natural trial cancels. Inner solves run as jobs of the
study runner (:func:`collocate.study.run_study`): in parallel, cached by key under ``DIR/inner``, resumable.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import minimize
from scipy.stats import qmc
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel

from ..gait.mechanics import peak_phases, peaks
from ..gait.trust import peak_phase_warnings
from ..errors import CollocateError, display_path
from ..problem.file import load_problem_model, load_problem_trial, window_times
from ..gait.foot_path import stance_in
from ..problem.goals import FOOT_PATH_OFFSET_KEYS
from ..gait.reference import trial_knee_moments
from ..study import Study, run_study
from ..study.file import Job, keyed_jobs, problem_name
from .file import Calibration, Pair

RESULT = "calibration.json"
INNER = "inner"
IMPROVEMENT = 0.01  # a round that lowers the best verified E by less than this fraction ends the search
CANDIDATES = 4096  # Sobol points on which the surrogate's minimum is sought before a local polish
OPTIMISM = (0.0, 1.0, 2.0)  # k of the rounds' bounds: |T − μ| shrunk by k·σ (0 = the surrogate's mean)
GRID_POINTS = 400  # samples of a trial's window for its measured knee moments


@dataclass
class Measured:
    """A trial's measured external KAM (N·m) on its window, its affected stance (s), the stance's two peaks and
    where in the stance they lie (% of heel strike → toe-off)."""

    time: np.ndarray
    kam: np.ndarray
    stance: tuple
    peaks_nm: list
    phases_pct: list


def measured_kam(problem) -> Measured:
    """The problem's trial's KAM from its inverse dynamics with the plates (:func:`reference.trial_knee_moments`,
    as a solve's ``pre``), with its two peaks over the affected stance inside the window."""
    model = load_problem_model(problem)
    trial = load_problem_trial(problem, model)
    start, end = window_times(problem, trial)
    grid = np.linspace(start, end, GRID_POINTS)
    kam = trial_knee_moments(model, trial, grid, problem.filter, problem.affected_side)["kam"]
    stance = stance_in(trial, problem.affected_side, start, end, problem.event_threshold_n)
    return Measured(grid, np.asarray(kam, float), stance, [float(p) for p in peaks(grid, kam, *stance)],
                    list(peak_phases(grid, kam, *stance)))


# ---- the weights' box --------------------------------------------------------------------------------------------

def to_weights(cal: Calibration, unit) -> dict:
    """Weights (6 significant digits) of points of the unit cube (log scale between each range's ends)."""
    out = {}
    for x, (key, (low, high)) in zip(unit, cal.weights.items()):
        out[key] = float(f"{10 ** (math.log10(low) + float(x) * (math.log10(high) - math.log10(low))):.6g}")
    return out


def to_unit(cal: Calibration, weights: dict) -> np.ndarray:
    return np.array([(math.log10(weights[k]) - math.log10(lo)) / (math.log10(hi) - math.log10(lo))
                     for k, (lo, hi) in cal.weights.items()])


# ---- inner solves through the study runner -----------------------------------------------------------------------

class Inner:
    """Runs inner solves as study jobs under ``out/inner`` and remembers each one's outcome. ``natural_peaks``:
    each pair's (by its field) natural trial's measured KAM peaks (N·m), which a ``prediction: change``
    calibration adds the predicted change to."""

    def __init__(self, cal: Calibration, out: Path, workers: int, natural_peaks: dict | None = None):
        self.cal, self.out, self.workers = cal, out / INNER, workers
        self.natural_peaks = natural_peaks or {}
        self.solved = 0  # inner solves run (not taken from the cache) by this process
        self.records: list = []

    def job(self, pair: Pair, trial: dict, weights: dict, own_foot_path: bool = False) -> Job:
        sets = self.cal.pair_overrides(pair, trial, own_foot_path) + self.cal.weight_overrides(weights)
        variant = {**weights, **({f"goals.foot_path.{k}": 0 for k in FOOT_PATH_OFFSET_KEYS} if own_foot_path else {})}
        return Job(self.cal.participant["name"], trial["name"], problem_name(self.cal.inner_problem),
                   self.cal.inner_problem, variant, tuple(sets), pair.field)

    def run(self, items: list, kind: str) -> list[dict]:
        """Solve each (pair, weights) of ``items`` on the pair's natural trial, in parallel (with ``prediction:
        change`` also on the natural trial's own foot path); one record each: its weights, the predicted KAM peaks
        (N·m; None when a solve failed) and where in the stance the solve toward the modified foot path has them
        (``phases_pct``), status, result folder (relative to DIR) and, for a change, the two solves' own peaks
        (``simulated_nm``, ``baseline_nm``) and the baseline's folder."""
        change = self.cal.prediction == "change"
        jobs = []
        for pair, w in items:
            jobs += [self.job(pair, pair.natural, w)] + ([self.job(pair, pair.natural, w, True)] if change else [])
        study = Study(name=f"{self.cal.name}-inner", source=self.cal.source, jobs=tuple(keyed_jobs(jobs)),
                      workers=self.workers, simulated_baseline=False, warm_start=False,
                      participants=(self.cal.participant["name"],))
        records = iter(run_study(study, self.out, workers=self.workers, progress=False, report=False).records)
        out = []
        for pair, weights in items:
            solves = [next(records) for _ in range(2 if change else 1)]
            failed = next((r for r in solves if r["status"] != "success"), None)
            entry = {"weights": weights, "kind": kind, "pair": pair.field,
                     "status": failed["status"] if failed else "success", "predicted_nm": None, "phases_pct": None,
                     "result_dir": None,
                     "cached": all(r.get("cached") for r in solves), "solves": len(solves),
                     "solves_run": sum(not r.get("cached") for r in solves)}
            if failed is None:
                (simulated, phases), *baseline = [self._peaks(r) for r in solves]
                entry.update(predicted_nm=simulated, phases_pct=phases, result_dir=f"{INNER}/{solves[0]['result_dir']}")
                if change:
                    natural = self.natural_peaks[pair.field]
                    entry.update(predicted_nm=[n + s - b for n, s, b in zip(natural, simulated, baseline[0][0])],
                                 simulated_nm=simulated, baseline_nm=baseline[0][0],
                                 baseline_dir=f"{INNER}/{solves[1]['result_dir']}")
            out.append(entry)
        self.solved += sum(r["solves_run"] for r in out)
        self.records += out
        return out

    def _peaks(self, record: dict) -> tuple[list, list]:
        """A solve's KAM peaks (N·m) and where in the stance they lie (%), from its summary.json."""
        summary = json.loads((self.out / record["result_dir"] / "summary.json").read_text())
        return ([float(v) for v in summary["kam_peaks_nm"]["post"]],
                [float(v) for v in summary["peak_phases_pct_stance"]["kam"]["post"]])


def error_nm2(measured, predicted) -> float:
    """E = Σ (T − T′)² (N·m²); inf for a failed solve."""
    if predicted is None:
        return math.inf
    return float(sum((m - p) ** 2 for m, p in zip(measured, predicted)))


def error_pct(measured, predicted) -> list:
    return [100.0 * (p - m) / abs(m) for m, p in zip(measured, predicted)]


# ---- the surrogate -----------------------------------------------------------------------------------------------

def fit_surrogates(x: np.ndarray, y: np.ndarray, seed: int) -> list[GaussianProcessRegressor]:
    """One Gaussian process per KAM peak on unit-cube inputs ``x`` (samples × weights) and peaks ``y`` (N·m)."""
    d = x.shape[1]
    out = []
    for k in range(y.shape[1]):
        kernel = (ConstantKernel(1.0, (1e-3, 1e3)) * Matern(np.full(d, 0.5), (1e-2, 1e2), nu=2.5)
                  + WhiteKernel(1e-2, (1e-6, 1.0)))
        gp = GaussianProcessRegressor(kernel, normalize_y=True, n_restarts_optimizer=3, random_state=seed)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            out.append(gp.fit(x, y[:, k]))
    return out


def surrogate_minimum(gps, measured, d: int, seed: int, optimism: float, avoid: np.ndarray) -> np.ndarray:
    """The unit-cube point minimising Σ_k max(0, |T_k − μ_k| − optimism·σ_k)² on the surrogates (Sobol candidates,
    the best few polished by L-BFGS-B), at least 1e-3 away from the points ``avoid``."""
    target = np.asarray(measured, float)

    def objective(x):
        x = np.atleast_2d(x)
        total = np.zeros(len(x))
        for gp, t in zip(gps, target):
            mu, sd = gp.predict(x, return_std=True)
            total += np.maximum(0.0, np.abs(t - mu) - optimism * sd) ** 2
        return total

    candidates = qmc.Sobol(d, seed=seed).random(CANDIDATES)
    values = objective(candidates)
    found = []
    for start in candidates[np.argsort(values)[:4]]:
        polished = minimize(lambda x: float(objective(x)[0]), start, method="L-BFGS-B", bounds=[(0.0, 1.0)] * d)
        found.append((float(polished.fun), np.clip(polished.x, 0.0, 1.0)))
    for x in [x for _, x in sorted(found, key=lambda f: f[0])] + list(candidates[np.argsort(values)]):
        if not len(avoid) or np.min(np.linalg.norm(avoid - x, axis=1)) > 1e-3:
            return x
    return candidates[0]


def cross_validation(x: np.ndarray, y: np.ndarray, gps, measured) -> dict:
    """Leave-one-out: each sample held back, the surrogates refitted on the others with their fitted kernels;
    ``held_back`` (true and predicted peaks, N·m), the RMSE per peak (N·m and % of the measured peak)."""
    predicted = np.zeros_like(y)
    for i in range(len(x)):
        keep = np.arange(len(x)) != i
        for k, gp in enumerate(gps):
            refit = GaussianProcessRegressor(gp.kernel_, normalize_y=True, optimizer=None).fit(x[keep], y[keep, k])
            predicted[i, k] = refit.predict(x[i:i + 1])[0]
    rmse = np.sqrt(np.mean((predicted - y) ** 2, axis=0))
    return {"held_back": [{"true_nm": list(map(float, t)), "predicted_nm": list(map(float, p))}
                          for t, p in zip(y, predicted)],
            "rmse_nm": list(map(float, rmse)), "rmse_pct": [float(100 * r / abs(m)) for r, m in zip(rmse, measured)]}


# ---- the search --------------------------------------------------------------------------------------------------

def _joined(records: list[dict]) -> dict:
    """One weight sample's record over several calibration pairs: their predicted peaks side by side (None when
    one solve failed), the first failure's status, the pairs' own records under ``pairs``."""
    if len(records) == 1:
        return records[0]
    failed = next((r for r in records if r["status"] != "success"), None)
    return {"weights": records[0]["weights"], "kind": records[0]["kind"], "pair": [r["pair"] for r in records],
            "status": failed["status"] if failed else "success",
            "predicted_nm": None if failed else [v for r in records for v in r["predicted_nm"]],
            "cached": all(r["cached"] for r in records), "solves": sum(r["solves"] for r in records),
            "solves_run": sum(r["solves_run"] for r in records), "pairs": records}


def pair_records(cal: Calibration, sample: dict) -> list[dict]:
    """A search sample's record per calibration pair (``cal.calibrate_on``'s order)."""
    return sample["pairs"] if len(cal.calibrate_on) > 1 else [sample]


def search(cal: Calibration, inner: Inner, measured: list) -> tuple[dict, dict]:
    """(calibrated weights, the search's record: samples with their E, rounds, surrogate cross-validation).
    ``measured``: the calibration pairs' measured modified KAM peaks (N·m), pair after pair; with several pairs E
    is the sum over them and the surrogates model every pair's peaks."""
    d = len(cal.weights)
    pairs = cal.calibrate_on

    def solve(points, kind):
        records = inner.run([(pair, to_weights(cal, u)) for u in points for pair in pairs], kind)
        return [_joined(records[i:i + len(pairs)]) for i in range(0, len(records), len(pairs))]

    design = qmc.LatinHypercube(d, seed=cal.seed).random(cal.samples)
    samples = solve(design, "lhs")
    for s in samples:
        s["error_nm2"] = error_nm2(measured, s["predicted_nm"])
    if not any(s["predicted_nm"] for s in samples):
        raise CollocateError(f"every inner solve of the Latin hypercube failed, e.g. {samples[0]['status']}",
                             source=cal.source)
    record = {"method": cal.method, "rounds": []}
    if cal.method == "surrogate":
        best = min(s["error_nm2"] for s in samples)
        for r in range(cal.infill_rounds):
            good = [s for s in samples if s["predicted_nm"]]
            x = np.array([to_unit(cal, s["weights"]) for s in good])
            y = np.array([s["predicted_nm"] for s in good])
            gps = fit_surrogates(x, y, cal.seed)
            points = []
            for j in range(cal.infill_per_round):
                avoid = np.vstack([x, *points]) if points else x
                points.append(surrogate_minimum(gps, measured, d, cal.seed + 100 * r + j,
                                                OPTIMISM[min(j, len(OPTIMISM) - 1)], avoid))
            new = solve(points, "infill")
            for s, p in zip(new, points):
                s["error_nm2"] = error_nm2(measured, s["predicted_nm"])
                s["surrogate_nm"] = [float(gp.predict(p[None])[0]) for gp in gps]
            samples += new
            now = min(s["error_nm2"] for s in samples)
            record["rounds"].append({"round": r + 1, "best_error_nm2": now,
                                     "verified_error_nm2": [s["error_nm2"] for s in new]})
            if not now < best * (1 - IMPROVEMENT):
                break
            best = now
        good = [s for s in samples if s["predicted_nm"]]
        x = np.array([to_unit(cal, s["weights"]) for s in good])
        y = np.array([s["predicted_nm"] for s in good])
        gps = fit_surrogates(x, y, cal.seed)
        record["surrogate"] = {"kernels": [str(gp.kernel_) for gp in gps],
                               "cross_validation": cross_validation(x, y, gps, measured)}
    record["samples"] = samples
    chosen = min(samples, key=lambda s: s["error_nm2"])
    return chosen["weights"], record


# ---- the whole calibration ---------------------------------------------------------------------------------------

def calibration_key(cal: Calibration) -> str:
    """sha256 of what a calibration's result depends on: the calibration file's settings (paths as given) and the
    bytes of the inner problem file."""
    with open(cal.inner_problem, "rb") as f:
        problem = hashlib.sha256(f.read()).hexdigest()
    data = {"weights": cal.weights, "participant": cal.participant, "pairs": [
        [p.natural, p.modified] for p in (*cal.calibrate_on, *cal.test_on)], "sets": cal.sets, "method": cal.method,
        "search": [cal.samples, cal.infill_rounds, cal.infill_per_round, cal.seed], "problem": problem}
    if cal.prediction != "absolute":  # (absolute calibrations keep the keys they had)
        data["prediction"] = cal.prediction
    if cal.calibrate_on_list:  # (the pairs alone do not tell which of them are calibrated on)
        data["calibrated_on"] = len(cal.calibrate_on)
    return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()


def check_output(out: Path, key: str, weights_from: Path | None) -> None:
    """Refuse a folder whose calibration.json is another calibration's (or the one ``--weights-from`` reads)."""
    path = out / RESULT
    if weights_from is not None and out.resolve() == weights_from.resolve():
        raise CollocateError("--weights-from and -o name the same folder; its calibration.json would be replaced: "
                             "choose another -o", source=str(out))
    if path.is_file():
        try:
            earlier = json.loads(path.read_text()).get("key")
        except (OSError, ValueError):
            earlier = None
        if earlier != key:
            raise CollocateError(f"the output folder holds another calibration's {RESULT}; choose another -o "
                                 "(a rerun of the same calibration resumes it)", source=str(out))


def read_weights(cal: Calibration, folder: Path) -> dict:
    """The calibrated weights of ``folder/calibration.json``; they must be this file's weights."""
    path = folder / RESULT
    try:
        weights = json.loads(path.read_text())["weights"]
    except (OSError, ValueError, KeyError) as exc:
        raise CollocateError(f"cannot read the calibrated weights: {exc}", source=str(path)) from None
    if set(weights) != set(cal.weights):
        raise CollocateError(f"its weights ({', '.join(weights)}) are not the calibration file's "
                             f"({', '.join(cal.weights)})", source=str(path))
    return {k: float(weights[k]) for k in cal.weights}


def pair_entry(pair: Pair, measured: Measured, natural: Measured, record: dict) -> dict:
    """A pair's entry of calibration.json (issue 20's keys, the naive prediction beside; a change prediction's
    two solves' own peaks as ``kam_peaks_nm.simulated`` and ``.baseline``). ``kam_peak_phases_pct_stance`` says
    where in the stance the measured modified trial's peaks and the inner solve's lie, and ``warnings`` when they
    are more than :data:`~collocate.gait.trust.PEAK_PHASE_WARN_PCT` apart: the predicted peak is then
    another event of the stance than the one it predicts."""
    predicted, phases = record["predicted_nm"], record.get("phases_pct")
    peaks_nm = {"measured": measured.peaks_nm, "predicted": predicted,
                **{k.removesuffix("_nm"): record[k] for k in ("simulated_nm", "baseline_nm") if k in record}}
    found = {"kam": {"pre": measured.phases_pct, "post": phases}} if phases else {}
    modified = pair.modified["name"]
    return {"natural": pair.natural["name"], "modified": modified, "kam_peaks_nm": peaks_nm,
            "kam_peak_phases_pct_stance": {"measured": measured.phases_pct, "predicted": phases},
            "warnings": peak_phase_warnings(found, f"{pair.label}: the predicted",
                                            f"the measured {modified}'s"),
            "error_pct": error_pct(measured.peaks_nm, predicted) if predicted else None,
            "status": record["status"], "result_dir": record["result_dir"], "baseline_dir": record.get("baseline_dir"),
            "naive": {"kam_peaks_nm": natural.peaks_nm, "error_pct": error_pct(measured.peaks_nm, natural.peaks_nm)}}


def calibrate(cal: Calibration, output_dir, workers: int | None = None, weights_from=None) -> dict:
    """Calibrate (or, with ``weights_from``, a folder of an earlier calibration, only predict the ``test_on``
    pairs), write ``DIR/calibration.json`` and return it."""
    t0 = time.perf_counter()
    out = Path(output_dir)
    key = calibration_key(cal)
    if weights_from is not None:  # a prediction: its key names the weights it used
        given = read_weights(cal, Path(weights_from))
        key += "-" + hashlib.sha256(json.dumps(given, sort_keys=True).encode()).hexdigest()[:16]
    check_output(out, key, None if weights_from is None else Path(weights_from))
    out.mkdir(parents=True, exist_ok=True)
    pairs = ([] if weights_from is not None else list(cal.calibrate_on)) + list(cal.test_on)
    measured = {p.field: (measured_kam(cal.load_inner(p, p.modified)), measured_kam(cal.load_inner(p, p.natural)))
                for p in pairs}
    inner = Inner(cal, out, workers or cal.workers, {f: natural.peaks_nm for f, (_, natural) in measured.items()})
    result = {"calibration": cal.name, "calibration_file": os.path.basename(cal.source), "key": key,
              "prediction": cal.prediction}
    if weights_from is None:
        weights, record = search(cal, inner, [v for p in cal.calibrate_on for v in measured[p.field][0].peaks_nm])
        chosen = next(s for s in record["samples"] if s["weights"] == weights)
        entries = [pair_entry(p, *measured[p.field], r) for p, r in zip(cal.calibrate_on, pair_records(cal, chosen))]
        result["calibrate_on"] = entries if cal.calibrate_on_list else entries[0]
    else:
        weights, record = given, None
        result["weights_from"] = display_path(weights_from)
    tests = inner.run([(p, weights) for p in cal.test_on], "test")
    result.update(weights=weights, method=cal.method if record else "weights_from",
                  test_on=[pair_entry(p, *measured[p.field], r) for p, r in zip(cal.test_on, tests)],
                  inner_solves=sum(r["solves"] for r in inner.records), inner_solves_run=inner.solved,
                  seconds=time.perf_counter() - t0, workers=inner.workers)
    if record is not None:
        result["search"] = record
    result["curves"] = {p.field: {"measured_modified": _curve(measured[p.field][0]),
                                  "measured_natural": _curve(measured[p.field][1])} for p in pairs}
    partial = out / (RESULT + ".partial")
    partial.write_text(json.dumps(result, indent=2, default=float))
    os.replace(partial, out / RESULT)
    return result


def result_entries(result: dict) -> list[tuple[str, str, dict]]:
    """(role, field, entry) of each pair of a calibration.json: the pair(s) calibrated on ("calibrated on",
    ``calibrate_on`` or ``calibrate_on[i]``), then the test pairs ("predicted", ``test_on[i]``)."""
    calibrated = result.get("calibrate_on")
    if isinstance(calibrated, list):
        out = [("calibrated on", f"calibrate_on[{i}]", e) for i, e in enumerate(calibrated)]
    else:
        out = [] if calibrated is None else [("calibrated on", "calibrate_on", calibrated)]
    return out + [("predicted", f"test_on[{i}]", e) for i, e in enumerate(result["test_on"])]


def _curve(m: Measured) -> dict:
    """KAM (N·m) over 0–100 % of the stance (101 samples)."""
    hs, to = m.stance
    percent = np.linspace(0.0, 100.0, 101)
    return {"percent_stance": percent.tolist(), "stance_s": [hs, to],
            "kam_nm": np.interp(hs + percent / 100 * (to - hs), m.time, m.kam).tolist()}


__all__ = ["Measured", "measured_kam", "calibrate", "search", "fit_surrogates", "surrogate_minimum",
           "cross_validation", "result_entries", "RESULT"]
