"""Whether a participant's mass (kg) fits the trial's plates and the model (issue 43: a mass given in grams was
accepted silently). One check, called where a problem's trial is loaded (:func:`collocate.problem.file.
load_problem_trial`) and by ``collocate baseline --mass-kg``.

The plates' implied mass is the total vertical ground reaction (N) averaged over whole gait cycles, over g. Over
a whole trial that mean is not the body weight: Rajagopal's shared trial reads 0.71 body weights, its feet
unloaded (stepping off the plates) in 20 % of the samples. A cycle counts when it runs from a heel strike to the
same foot's next heel strike and some foot is loaded in every sample of it; without such a cycle (OpenCap's
one-stride trials) the plates are not compared.
"""

from __future__ import annotations

import numpy as np

from ..conventions import DEFAULT_EVENT_THRESHOLD_N, GRAVITY
from ..errors import display_path

#: fraction: a participant mass farther than this from the plates' implied mass does not fit the trial
PLATE_MASS_TOLERANCE = 0.15
#: fraction: a participant mass farther than this from the model's total mass does not fit the model
MODEL_MASS_TOLERANCE = 0.30


def _vertical(trial) -> tuple[np.ndarray, np.ndarray]:
    """(time (s), vertical ground reaction (N) per foot, feet × samples) of the trial's plates."""
    feet = list(trial.feet.values())
    return np.asarray(feet[0].time, float), np.array([np.asarray(f.vertical_n, float) for f in feet])


def plate_cycles(trial, threshold_n: float = DEFAULT_EVENT_THRESHOLD_N) -> list[tuple[float, float]]:
    """Whole gait cycles (heel strike, the same foot's next heel strike; s) of either foot in which some foot's
    vertical ground reaction exceeds ``threshold_n`` (N) in every sample: every stance in them is on the plates."""
    time, vertical = _vertical(trial)
    loaded = np.any(vertical > threshold_n, axis=0)
    cycles = []
    for foot in trial.feet:
        strikes = trial.events(foot, threshold_n).heel_strike
        for start, end in zip(strikes[:-1], strikes[1:]):
            inside = (time >= start) & (time < end)
            if inside.any() and loaded[inside].all():
                cycles.append((float(start), float(end)))
    return sorted(cycles)


def plate_mass_kg(trial, threshold_n: float = DEFAULT_EVENT_THRESHOLD_N) -> tuple[float | None, int]:
    """(mass in kg the plates imply, number of cycles): the total vertical ground reaction (N) averaged over each
    of :func:`plate_cycles`, the cycles' means averaged, over g; (None, 0) without a whole cycle on the plates."""
    cycles = plate_cycles(trial, threshold_n)
    if not cycles:
        return None, 0
    time, vertical = _vertical(trial)
    total = vertical.sum(axis=0)
    means = [float(np.mean(total[(time >= start) & (time < end)])) for start, end in cycles]
    return float(np.mean(means)) / GRAVITY, len(cycles)


def mass_mismatch(mass_kg: float, trial=None, model_mass_kg: float | None = None,
                  threshold_n: float = DEFAULT_EVENT_THRESHOLD_N, model_name: str | None = None) -> str | None:
    """Why ``mass_kg`` (kg) does not fit: more than :data:`PLATE_MASS_TOLERANCE` from the mass the trial's plates
    imply (:func:`plate_mass_kg`), or more than :data:`MODEL_MASS_TOLERANCE` from ``model_mass_kg`` (kg, the
    model's total mass; ``model_name`` names it); None when it fits or there is nothing to compare it with."""
    found = []
    if trial is not None:
        implied, cycles = plate_mass_kg(trial, threshold_n)
        if implied is not None and abs(implied - mass_kg) > PLATE_MASS_TOLERANCE * mass_kg:
            plates = display_path(trial.sources.get("grf")) if trial.sources.get("grf") else "the plates"
            found.append(f"the plates' mean vertical force over {cycles} whole gait cycle(s) of {plates} implies "
                         f"{implied:.4g} kg (more than {100 * PLATE_MASS_TOLERANCE:g} % off)")
    if model_mass_kg is not None and abs(model_mass_kg - mass_kg) > MODEL_MASS_TOLERANCE * mass_kg:
        model = f" ({model_name})" if model_name else ""
        found.append(f"the model's total mass{model} is {model_mass_kg:.4g} kg (more than "
                     f"{100 * MODEL_MASS_TOLERANCE:g} % off)")
    if not found:
        return None
    return (f"participant mass {mass_kg:g} kg does not fit: {'; '.join(found)}; expected the body mass in kg "
            "(not g or lb)")
