"""`collocate report` on real solves: two stances of the RCNL knee-OA trial (issue 5's problem file, 20 ms mesh).

The HTML is parsed with :mod:`html.parser`; every image is decoded from its data URI and opened with Pillow; each
number is compared with ``summary.json`` read here, participant mean ± SD recomputed here with numpy.
"""

from __future__ import annotations

import base64
import io
import json
import math
import os
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from collocate import cli

ROOT = Path(__file__).resolve().parents[1]
PROBLEM = ROOT / "problems" / "gupta2022_kam_reduction.yaml"
SCRIPT = ROOT / "tools" / "check_report_chromium.sh"
STANCES = (0, 1)
CM = {"cm": 100.0}


class Page(HTMLParser):
    """Images (attrs), numbers (attrs + text) and the text of elements with a class of interest."""

    def __init__(self, text: str):
        super().__init__()
        self.images, self.numbers, self.classes = [], [], {}
        self._open = []
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "img":
            self.images.append(attrs)
        elif tag in ("span", "strong"):
            self._open.append((attrs, []))

    def handle_data(self, data):
        for _, parts in self._open:
            parts.append(data)

    def handle_endtag(self, tag):
        if tag in ("span", "strong") and self._open:
            attrs, parts = self._open.pop()
            text = "".join(parts)
            if "data-key" in attrs:
                self.numbers.append((attrs, text))
            if attrs.get("class"):
                self.classes.setdefault(attrs["class"], []).append((attrs, text))


@pytest.fixture(scope="session")
def solved(tmp_path_factory, shared_data):
    """Two solve output folders (stances 0 and 1 of the trial), each solved once."""
    from collocate.problem.file import load_problem
    from collocate.api import solve

    root = tmp_path_factory.mktemp("report")
    folders = []
    for stance in STANCES:
        problem = load_problem(PROBLEM, ["mesh.interval_s=0.02", f"window.stance={stance}"])
        folder = root / f"stance{stance}"
        solve(problem, folder, verbose=False)
        folders.append(folder)
    return folders


@pytest.fixture(scope="session")
def report(solved):
    """The page written by `collocate report DIR DIR -o report.html` (renderer auto), and its parse."""
    page = solved[0].parent / "report.html"
    assert cli.main(["report", *map(str, solved), "-o", str(page)]) == 0
    text = page.read_text(encoding="utf-8")
    return page, text, Page(text)


def summaries(folders) -> dict:
    return {f.name: json.loads((f / "summary.json").read_text()) for f in folders}


def leaf(tree, key: str):
    for part in key.split("."):
        tree = tree[int(part)] if isinstance(tree, list) else tree[part]
    return tree


def decode(src: str) -> tuple[str, bytes]:
    head, data = src.split(",", 1)
    assert head.startswith("data:image/") and head.endswith(";base64"), head[:40]
    return head[len("data:"):-len(";base64")], base64.b64decode(data, validate=True)


# ---- what the solve writes -------------------------------------------------------------------------------
@pytest.mark.solve
@pytest.mark.slow
def test_solve_writes_model_problem_trial_and_analysis(solved):
    from collocate.model import load_model

    for folder in solved:
        for name in ("model.xml", "problem.json", "trial_states.sto", "trial_grf.mot"):
            assert (folder / name).is_file(), name
        model = load_model((folder / "model.xml").read_text())
        assert "knee_adduction_r" in model.coordinate_names
        problem = json.loads((folder / "problem.json").read_text())
        assert not any(os.path.isabs(problem[k]) for k in ("model", "ik", "grf"))
        analysis = json.loads((folder / "summary.json").read_text())["analysis"]
        assert "error" not in analysis, analysis
        assert analysis["kam"]["pre"]["first_peak_nm"] > 0 and analysis["step"]["pre"]["step_width_m"] > 0


# ---- the page ---------------------------------------------------------------------------------------------
@pytest.mark.solve
@pytest.mark.slow
def test_every_figure_and_the_animations_are_embedded(report, solved):
    _, _, page = report
    kinds = {}
    for attrs in page.images:
        mime, data = decode(attrs["src"])
        image = Image.open(io.BytesIO(data))
        image.load()
        kinds.setdefault(attrs["data-kind"], []).append((mime, image, data))
    figures, animations = kinds["figure"], kinds["animation"]
    assert len(figures) == 4  # knee moments, coordinate changes, step parameters, lever arms
    for mime, image, data in figures:
        assert mime == "image/png" and data.startswith(b"\x89PNG\r\n\x1a\n") and image.format == "PNG"
        assert image.width > 300 and image.height > 200
    assert len(animations) == len(solved)  # one per trial
    for mime, image, data in animations:
        assert mime == "image/gif" and data[:6] in (b"GIF87a", b"GIF89a") and image.format == "GIF"
        assert 10 <= image.n_frames <= 60 and image.width <= 480 and image.height <= 480
        image.seek(image.n_frames - 1)  # every frame decodes
    renderers = [a.get("data-renderer") for a, _ in page.classes["renderer"]]
    assert len(renderers) == len(solved) and set(renderers) <= {"mujoco", "matplotlib"}


#: data-keys of numbers read from summary.json itself (the rest are its analysis block's)
SUMMARY_LEVEL = ("kam_peaks_nm.", "kfm_peaks_nm.", "simulated_baseline.", "cues.")


@pytest.mark.solve
@pytest.mark.slow
def test_numbers_match_summary_json(report, solved):
    _, _, page = report
    stored = summaries(solved)
    trial_values, stats_checked = 0, set()
    for attrs, text in page.numbers:
        scale = CM.get(attrs["data-unit"], 1.0)
        if "data-trial" in attrs:
            value = leaf(stored[attrs["data-trial"]], attrs["data-key"])
            expected = None if value is None else scale * value
            trial_values += 1
        elif attrs["data-key"].startswith(SUMMARY_LEVEL):  # the solve's own
            values = np.array([leaf(s, attrs["data-key"]) for s in stored.values()], float) * scale
            expected = values.mean() if attrs["data-stat"] == "mean" else values.std(ddof=1)
            stats_checked.add((attrs["data-key"], attrs["data-stat"]))
        else:
            values = np.array([leaf(s["analysis"], attrs["data-key"]) for s in stored.values()], float) * scale
            expected = values.mean() if attrs["data-stat"] == "mean" else values.std(ddof=1)
            stats_checked.add((attrs["data-key"], attrs["data-stat"]))
        if expected is None or not math.isfinite(expected):
            assert text == "–"
        elif "e" in text or attrs["data-key"].startswith("consistency."):
            assert float(text) == pytest.approx(expected, rel=5e-3, abs=1e-12)
        else:
            decimals = len(text.split(".")[1]) if "." in text else 0
            assert abs(float(text) - expected) <= 0.5 * 10 ** -decimals + 1e-9, (attrs, text, expected)
    assert trial_values > 100
    # the N·m peaks are summary.json's (issue 43 item 5), the %BW·Ht ones and the rest the analyses'
    for key in ("kam_peaks_nm.pre.0", "kam_peaks_nm.post.0", "kam_peaks_nm.pre.1", "kam_peaks_nm.post.1",
                "kfm_peaks_nm.pre.0", "kfm_peaks_nm.post.0", "kfm_peaks_nm.change_pct.1",
                "simulated_baseline.kfm_peaks_nm.1", "kam.pre.first_peak_pct_bw_ht", "kfm.post.second_peak_pct_bw_ht",
                "lever_arm.change.frontal_abs_m", "step.change.step_width_m"):
        assert (key, "mean") in stats_checked and (key, "sd") in stats_checked, key


@pytest.mark.solve
@pytest.mark.slow
def test_headline_counts_the_trials_with_paper_outcome(report, solved):
    _, text, _ = report
    headline = text.split("<section id='headline'>", 1)[1].split("</section>", 1)[0]
    stored = summaries(solved).values()

    def met(kam_pre, kfm_pre, s):
        return (all(post < pre for pre, post in zip(kam_pre, s["kam_peaks_nm"]["post"]))
                and all(post <= 1.05 * pre for pre, post in zip(kfm_pre, s["kfm_peaks_nm"]["post"])))

    simulated = sum(met(s["simulated_baseline"]["kam_peaks_nm"], s["simulated_baseline"]["kfm_peaks_nm"], s)
                    for s in stored)
    measured = sum(met(s["kam_peaks_nm"]["pre"], s["kfm_peaks_nm"]["pre"], s) for s in stored)
    assert f"higher) against the simulated baseline: {simulated} of {len(stored)} trial(s)" in headline
    assert f"higher) against the measured trial: {measured} of {len(stored)} trial(s)" in headline


@pytest.mark.solve
@pytest.mark.slow
def test_headline_lists_peaks_lever_arm_and_step_width(report):
    _, text, page = report
    headline = text.split("<section id='headline'>", 1)[1].split("</section>", 1)[0]
    keys = {a["data-key"] for a, _ in Page(headline).numbers}
    # the peaks are summary.json's (computed once by the solve), the rest the analyses' means
    assert {"kam_peaks_nm.pre.0", "kam_peaks_nm.post.0", "kam_peaks_nm.pre.1", "kam_peaks_nm.post.1",
            "kfm_peaks_nm.pre.0", "kfm_peaks_nm.post.0", "lever_arm.change.frontal_abs_m"} <= keys
    # the step width against the simulated baseline, the measured trial beside it (issue 43 item 8)
    assert {"cues.step_width.change_vs_baseline", "cues.step_width.simulated_baseline",
            "cues.step_width.measured"} <= keys
    assert "Frontal-plane GRF lever arm" in headline and "Step width" in headline and "simulated baseline" in headline


@pytest.mark.solve
@pytest.mark.slow
def test_consistent_critical_coordinates(report, solved):
    _, _, page = report
    sets = [set(s["analysis"]["critical_coordinates"]["critical"]) for s in summaries(solved).values()]
    needed = math.ceil(0.8 * len(sets))
    expected = {n for n in set.union(*sets) if sum(n in s for s in sets) >= needed}
    shown = page.classes["consistent"][0][1]
    assert set(shown.split(", ")) - {"none"} == expected


@pytest.mark.solve
@pytest.mark.slow
def test_self_contained_without_machine_paths(report, solved):
    _, text, _ = report
    assert "<script" not in text and "<link" not in text
    assert "src='http" not in text and 'src="http' not in text and "src='file:" not in text
    for path in (str(solved[0].parent), str(ROOT), str(ROOT.parent), os.path.expanduser("~")):
        assert path not in text, path
    for section in ("peaks", "steps", "lever", "critical", "figures", "animation", "solver", "consistency",
                    "problem"):
        assert f"<section id='{section}'>" in text


@pytest.mark.solve
@pytest.mark.slow
def test_stick_figure_fallback_without_opengl(solved, monkeypatch):
    """With no usable OpenGL backend the animation falls back to matplotlib and says why."""
    from collocate.reports.animation import animate
    from collocate.reports.report import load_result

    monkeypatch.setenv("MUJOCO_GL", "no-such-backend")
    result = load_result(solved[0])
    anim = animate(result.model, result.pre, result.post, "right", renderer="auto", frames=8)
    assert anim.renderer == "matplotlib" and "failed" in anim.note
    image = Image.open(io.BytesIO(anim.data))
    assert image.format == "GIF" and image.n_frames == 8 and image.size == (480, 400)  # 2 × 2 panels
    with pytest.raises(RuntimeError):
        animate(result.model, result.pre, result.post, "right", renderer="mujoco", frames=2)


@pytest.mark.solve
@pytest.mark.slow
@pytest.mark.skipif(shutil.which("chromium") is None, reason="chromium (Debian package) is not installed")
def test_report_renders_in_headless_chromium(report):
    page, _, _ = report
    shot = page.with_suffix(".png")
    done = subprocess.run(["bash", str(SCRIPT), str(page), str(shot), "1200x2000"], capture_output=True,
                          text=True, timeout=180)
    assert done.returncode == 0, done.stderr
    image = np.asarray(Image.open(shot).convert("L"), float)
    assert image.shape == (2000, 1200)
    assert image.std() > 10  # text, tables and figures, not a blank page


def test_a_loaded_frame_without_cop_reads_back_as_nan(tmp_path):
    """grf_table writes an undefined CoP as 0; a loaded frame whose source gave no CoP (plates define it above their
    own load threshold) must read back as nan, not as the ground origin (it put the CoP 0.7 m from the foot)."""
    from collocate import load_model
    from collocate.reports.report import motion_from_files
    from collocate.data import grf_table, write_storage
    from collocate.formulations.solution import write_states

    from .conftest import MODELS

    model = load_model(MODELS / "gait3d.xml")
    times = np.linspace(0.0, 0.02, 3)
    write_states(tmp_path / "states.sto", model, times, np.zeros((3, model.n)), np.zeros((3, model.n)))
    force = np.array([[0.0, 0.0, 0.0], [1.0, 40.0, -3.0], [5.0, 300.0, -10.0]])
    cop = np.array([[np.nan] * 3, [np.nan] * 3, [0.2, 0.0, 0.1]])
    zeros = np.zeros((3, 3))
    write_storage(tmp_path / "grf.mot", grf_table(times, {"right": (force, cop, zeros), "left": (zeros, cop, zeros)}),
                  name="grf")
    right = motion_from_files(model, tmp_path / "states.sto", tmp_path / "grf.mot", "right").foot("right")
    assert np.isnan(right.cop[:2]).all()
    np.testing.assert_allclose(right.cop[2], [0.2, 0.0, 0.1])
    np.testing.assert_allclose(right.force, force)
