"""Draw the README's figure: the affected knee's KAM over the stance, before and after the design.

    python docs/figures/make_kam_figure.py RESULTS_DIR [OUTPUT.png]

RESULTS_DIR is the output folder of a KAM solve (`collocate solve ... -o RESULTS_DIR`, or `built.solve(RESULTS_DIR)`):
its `knee_moments.sto` has the curves (`kam_pre`: the measured trial's inverse dynamics with its force plates;
`kam_sim_pre`: the simulated baseline, present unless the solve skipped it; `kam_post`: the design) and its
`summary.json` the affected leg's stance (`stance_s`, heel strike to toe-off); `problem.json` names the problem. Writes
docs/figures/kam_before_after.png unless OUTPUT.png is given.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

DEFAULT_OUTPUT = Path(__file__).with_name("kam_before_after.png")


def read_sto(path: Path) -> dict:
    """The columns of an OpenSim storage file (header up to `endheader`, then a tab-separated table)."""
    lines = path.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip() == "endheader") + 1
    names = lines[start].split("\t")
    data = np.array([[float(v) for v in line.split("\t")] for line in lines[start + 1:] if line.strip()])
    return {name: data[:, i] for i, name in enumerate(names)}


def main(argv: list[str]) -> int:
    if not argv:
        print(__doc__)
        return 2
    folder = Path(argv[0])
    output = Path(argv[1]) if len(argv) > 1 else DEFAULT_OUTPUT
    curves = read_sto(folder / "knee_moments.sto")
    summary = json.loads((folder / "summary.json").read_text())
    heel_strike, toe_off = summary["stance_s"]
    t = curves["time"]
    inside = (t >= heel_strike - 1e-9) & (t <= toe_off + 1e-9)
    pct = 100.0 * (t[inside] - heel_strike) / (toe_off - heel_strike)

    fig, ax = plt.subplots(figsize=(7, 3.5), dpi=100)
    ax.plot(pct, curves["kam_pre"][inside], color="0.45", ls="--", lw=1.5,
            label="before: measured trial (force-plate inverse dynamics)")
    if "kam_sim_pre" in curves:
        ax.plot(pct, curves["kam_sim_pre"][inside], color="tab:blue", lw=1.5,
                label="before: simulated baseline (knee penalties off)")
    ax.plot(pct, curves["kam_post"][inside], color="tab:red", lw=2.0, label="after: the design")
    ax.axhline(0.0, color="0.8", lw=0.8, zorder=0)
    ax.set_xlim(0, 100)
    ax.set_xlabel("affected leg's stance (%)")
    ax.set_ylabel("knee adduction moment (N·m)")
    problem = folder / "problem.json"
    name = json.loads(problem.read_text()).get("name", folder.name) if problem.is_file() else folder.name
    ax.set_title(f"{name}, {summary.get('transcription', {}).get('scheme', '')}: the affected knee's KAM",
                 fontsize=10)
    ax.legend(fontsize=8, frameon=False, loc="upper right")
    ax.spines[["top", "right"]].set_visible(False)
    fig.tight_layout()
    output.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(output, dpi=100, pil_kwargs={"optimize": True})
    print(f"figure written: {output}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
