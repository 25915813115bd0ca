"""``DIR/report.html`` of a calibration: the calibrated weights; per pair the measured and predicted KAM peaks with
the naive prediction (modified = natural) beside, and the KAM curves over the stance (measured modified, measured
natural, predicted by the inner solve); the search's verified errors; the surrogate's predicted vs true peaks at
held-back samples (leave-one-out). Images are embedded; folders are relative to DIR (no machine paths)."""

from __future__ import annotations

import html
from pathlib import Path

import numpy as np

from ..reports import figures
from ..reports.report import STYLE, image
from ..data import read_storage
from .method import result_entries

PEAKS = ("first", "second")


def _e(text) -> str:
    return html.escape(str(text), quote=True)


def _png(fig, alt: str) -> str:
    picture = image(figures.to_png(fig), "image/png", alt, "figure")
    return f"<figure>{picture}<figcaption>{_e(alt)}</figcaption></figure>"


def _pct(values) -> str:
    return " / ".join(f"{v:+.1f} %" for v in values) if values else "–"


def _nm(values) -> str:
    return " / ".join(f"{v:.1f}" for v in values) if values else "–"


def _phases(entry: dict) -> str:
    """Where in the stance (%) the measured and the predicted peaks lie, "measured → predicted" per peak."""
    found = entry.get("kam_peak_phases_pct_stance") or {}
    measured, predicted = found.get("measured"), found.get("predicted")
    if not measured or not predicted:
        return "–"
    return " / ".join(f"{m:.0f} → {p:.0f}" for m, p in zip(measured, predicted))


def pairs_table(entries) -> str:
    rows = "".join(
        f"<tr><th>{_e(role)}</th><td>{_e(e['natural'])} → {_e(e['modified'])}</td>"
        f"<td>{_nm(e['kam_peaks_nm']['measured'])}</td><td>{_nm(e['kam_peaks_nm']['predicted'])}</td>"
        f"<td class='error'>{_pct(e['error_pct'])}</td><td>{_phases(e)}</td><td>{_nm(e['naive']['kam_peaks_nm'])}</td>"
        f"<td>{_pct(e['naive']['error_pct'])}</td></tr>" for role, e in entries)
    return ("<table><thead><tr><th></th><th>pair</th><th>measured KAM peaks (N·m)</th><th>predicted</th>"
            "<th>error</th><th>peaks at (% stance), measured → predicted</th><th>naive (= natural)</th>"
            f"<th>naive error</th></tr></thead><tbody>{rows}</tbody></table>")


def _predicted_curve(out: Path, entry: dict, natural: dict) -> tuple | None:
    """The predicted KAM over 0–100 % of the natural trial's stance (N·m): the inner solve's, or for a change
    prediction (``baseline_dir``) the measured natural curve plus the inner solve's minus its baseline's."""
    if not entry.get("result_dir"):
        return None
    hs, to = natural["stance_s"]
    percent = np.linspace(0.0, 100.0, 101)

    def simulated(folder):
        table = read_storage(out / folder / "knee_moments.sto")
        return np.interp(hs + percent / 100 * (to - hs), table.time, table.data[:, table.index("kam_post")])

    if entry.get("baseline_dir"):
        change = simulated(entry["result_dir"]) - simulated(entry["baseline_dir"])
        return percent, np.interp(percent, natural["percent_stance"], natural["kam_nm"]) + change
    return percent, simulated(entry["result_dir"])


def curves_figure(out: Path, field: str, entry: dict, curves: dict):
    with figures.style():
        fig, ax = figures.plt.subplots(figsize=(6.4, 3.6))
        for key, label, style in (("measured_modified", f"measured {entry['modified']}", "-"),
                                  ("measured_natural", f"measured {entry['natural']} (naive)", ":")):
            ax.plot(curves[key]["percent_stance"], curves[key]["kam_nm"], style, label=label)
        predicted = _predicted_curve(out, entry, curves["measured_natural"])
        if predicted is not None:
            ax.plot(*predicted, "--", label=f"predicted from {entry['natural']}")
        ax.set_xlabel("stance (%)")
        ax.set_ylabel("external KAM (N·m)")
        ax.set_title(f"{field}: {entry['natural']} → {entry['modified']}")
        ax.legend()
        fig.tight_layout()
    return fig


def surrogate_figure(cv: dict, pairs: list[str] | None = None):
    """Held-back against true peaks, one panel per surrogate: per calibration pair (labels ``pairs``; one pair
    unlabelled) its first and second KAM peak."""
    true = np.array([h["true_nm"] for h in cv["held_back"]])
    predicted = np.array([h["predicted_nm"] for h in cv["held_back"]])
    outputs = true.shape[1]
    rows = max(1, outputs // len(PEAKS))
    with figures.style():
        fig, axes = figures.plt.subplots(rows, len(PEAKS), figsize=(8.0, 3.6 * rows), squeeze=False)
        for k, ax in enumerate(axes.ravel()[:outputs]):
            ax.plot(true[:, k], predicted[:, k], "o")
            lo, hi = min(true[:, k].min(), predicted[:, k].min()), max(true[:, k].max(), predicted[:, k].max())
            ax.plot([lo, hi], [lo, hi], "k-", lw=0.8)
            pair = f"{pairs[k // len(PEAKS)]}: " if pairs and len(pairs) > 1 else ""
            ax.set_xlabel(f"{pair}true {PEAKS[k % len(PEAKS)]} KAM peak (N·m)")
            ax.set_ylabel("surrogate, held back (N·m)")
            ax.set_title(f"RMSE {cv['rmse_nm'][k]:.2f} N·m ({cv['rmse_pct'][k]:.1f} %)")
        fig.tight_layout()
    return fig


def search_figure(samples):
    errors = np.array([s["error_nm2"] for s in samples], float)
    with figures.style():
        fig, ax = figures.plt.subplots(figsize=(6.4, 3.2))
        for kind, marker in (("lhs", "o"), ("infill", "s")):
            idx = [i for i, s in enumerate(samples) if s["kind"] == kind and np.isfinite(errors[i])]
            ax.semilogy(idx, errors[idx], marker, ls="none", label=kind)
        ax.set_xlabel("inner solve")
        ax.set_ylabel("verified E (N·m²)")
        ax.legend()
        fig.tight_layout()
    return fig


def build_page(result: dict, out: Path) -> str:
    listed = result_entries(result)
    entries = [(role, e) for role, _, e in listed]
    weights = "".join(f"<tr><th>{_e(k)}</th><td>{v:.4g}</td></tr>" for k, v in result["weights"].items())
    parts = [f"<p>{result['inner_solves']} inner solve(s) ({result['inner_solves_run']} run here, the rest cached), "
             f"{result['seconds']:.0f} s with {result['workers']} worker(s); method {_e(result['method'])}"
             + (f", weights from {_e(result['weights_from'])}" if "weights_from" in result else "")
             + ("; each prediction is the natural trial's measured peaks plus the inner problem's change (toward the "
                "modified foot path minus on its own foot path)" if result.get("prediction") == "change" else "")
             + ".</p>",
             f"<table><caption>Weights</caption><tbody>{weights}</tbody></table>", pairs_table(entries)]
    warned = [w for _, e in entries for w in e.get("warnings", [])]
    if warned:
        parts.append("<ul class='warnings'>" + "".join(f"<li>warning: {_e(w)}</li>" for w in warned) + "</ul>")
    for _, field, entry in listed:
        parts.append(_png(curves_figure(out, field, entry, result["curves"][field]),
                          f"{field}: KAM over the stance, measured and predicted (N·m)"))
    search = result.get("search")
    if search:
        parts.append(_png(search_figure(search["samples"]), "Verified error E of each inner solve of the search"))
        if "surrogate" in search:
            calibrated = [f"{e['natural']} → {e['modified']}" for role, _, e in listed if role == "calibrated on"]
            parts.append(_png(surrogate_figure(search["surrogate"]["cross_validation"], calibrated),
                              "Surrogate: predicted vs true KAM peaks at held-back samples (leave-one-out)"))
    return (f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>collocate calibration: "
            f"{_e(result['calibration'])}</title><style>{STYLE}</style></head><body><h1>collocate calibration: "
            f"{_e(result['calibration'])}</h1><p>Calibration file {_e(result['calibration_file'])}.</p>"
            f"{''.join(parts)}</body></html>\n")


def write_report(result: dict, output_dir) -> Path:
    """Write ``DIR/report.html``; return its path."""
    path = Path(output_dir) / "report.html"
    path.write_text(build_page(result, Path(output_dir)), encoding="utf-8")
    return path
