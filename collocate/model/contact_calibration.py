"""Participant-specific foot contact: fit the contact spheres' positions on the feet to a trial.

Paper 004 (§4) names its limitation: the same Falisse 2019 spheres, scaled to each participant, "rather than
optimizing the parameters of the foot contact model to each participant". Scaled spheres sit where a generic foot
would put them, not where this participant's markers put the foot: under the trial's own inverse kinematics the
RCNL participant's spheres are 2–3 cm inside the floor in mid-stance and the heel touches 50 ms before heel strike,
so the tracking solve has to bend the data to make the contact forces add up.

The fit moves every sphere by an offset in its body frame (m; x along the foot, y normal to the sole, z across it
for OpenSim feet), bounded and regularised toward the generic positions, so that under the trial's kinematics
(q, q̇ fixed, from IK) the contact model's vertical force on each foot matches the force plates':

    minimise   mean over frames and feet of ((F_y,model − F_y,measured) / BW)²  +  λ · Σ |offset / 1 cm|²

optionally plus the plates' centre of pressure (``cop_weight``, :func:`fit_sphere_offsets`): a small NLP
(3 variables per sphere) solved by Ipopt (limited-memory Hessian) in about a second.
:func:`with_sphere_offsets` writes the result back into the MJCF text, so the calibrated model is an ordinary
model file.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree

import casadi as ca
import numpy as np

from ..conventions import COP_MIN_LOAD_N
from ..errors import ModelError
from .model import Model, load_model

#: defaults of the problem file's ``contact_calibration`` section
MAX_HORIZONTAL_OFFSET_M = 0.03
MAX_VERTICAL_OFFSET_M = 0.04
#: λ, per (offset / 1 cm)². At 1e-3 the pull toward the generic positions outweighed the misfit it regularises
#: (on RCNL the fitted offsets, 56 cm² in all, cost 0.056 against a force misfit of 0.019). RCNL right stance 0,
#: tracking only, stance / other foot vertical GRF (% BW RMS): λ = 1e-2: 13.8 / 22.6; 1e-3: 10.0 / 15.7;
#: 3e-4: 9.4 / 13.4; 1e-4: 9.1 / 11.9, but at 1e-4 the spheres slide across the foot and the tracking KAM peaks
#: fall 28 % / 37 % below the trial's (docs/contact-calibration.md).
REGULARIZATION = 3e-4
VERTICAL = 1  # ground-frame axis of the vertical force (OpenSim: y up)
HORIZONTAL = (0, 2)  # ground-frame axes of the floor plane


@dataclass(frozen=True)
class ContactCalibration:
    """Fitted sphere offsets (m, body frame) and the vertical-GRF fit (% body weight RMS per foot, under the trial's
    kinematics) before and after."""

    offsets: dict  # sphere name -> (dx, dy, dz) m, body frame
    rms_before_pct_bw: dict  # foot -> % BW
    rms_after_pct_bw: dict  # foot -> % BW
    frames: int
    status: str  # Ipopt's return status
    cop_rms_before_mm: dict | None = None  # foot -> horizontal CoP misfit (mm RMS, loaded frames); None: no CoP
    cop_rms_after_mm: dict | None = None

    def describe(self) -> str:
        """One line: the fit before → after per foot and the largest move."""
        fit = ", ".join(f"{foot} {self.rms_before_pct_bw[foot]:.0f} → {self.rms_after_pct_bw[foot]:.1f}"
                        for foot in self.rms_before_pct_bw)
        largest = 1000 * max((max(abs(v) for v in d) for d in self.offsets.values()), default=0.0)
        cop = "" if self.cop_rms_before_mm is None else "; CoP " + ", ".join(
            f"{foot} {self.cop_rms_before_mm[foot]:.0f} → {self.cop_rms_after_mm[foot]:.0f}"
            for foot in self.cop_rms_before_mm) + " mm RMS"
        return (f"contact calibration: vertical GRF under IK {fit} % BW RMS{cop}; spheres moved up to "
                f"{largest:.0f} mm ({self.status})")

    def summary(self) -> dict:
        """JSON-ready: offsets in mm, RMS values in % BW."""
        summary = {"status": self.status, "frames": self.frames,
                   "offsets_mm": {k: [round(1000 * v, 2) for v in d] for k, d in self.offsets.items()},
                   "vertical_grf_rms_pct_bw": {"before": self.rms_before_pct_bw, "after": self.rms_after_pct_bw}}
        if self.cop_rms_before_mm is not None:
            summary["cop_rms_mm"] = {"before": self.cop_rms_before_mm, "after": self.cop_rms_after_mm}
        return summary


def fit_sphere_offsets(model: Model, q, qd, measured_force, body_weight_n: float, floor_velocity=None,
                       max_horizontal_m: float = MAX_HORIZONTAL_OFFSET_M,
                       max_vertical_m: float = MAX_VERTICAL_OFFSET_M,
                       regularization: float = REGULARIZATION, measured_cop=None,
                       cop_weight: float = 0.0) -> ContactCalibration:
    """Fit every sphere's body-frame offset to the measured vertical GRF under fixed kinematics (see the module).

    ``q``, ``qd``: (N, n) rad/m and rad/s, m/s; ``measured_force``: (N, 3, nfeet) N, ground frame, feet as
    :attr:`Model.feet`; ``floor_velocity``: (3,) m/s, ground frame (a treadmill belt) or None. With
    ``cop_weight`` > 0 and ``measured_cop`` ((N, 3, nfeet) m, ground frame, NaN unloaded) the fit also matches
    the centre of pressure: ``cop_weight`` · mean over frames and feet loaded above :data:`COP_MIN_LOAD_N` of
    |F_y,model · (CoP_model − CoP_measured) / F_y,measured / 1 cm|² (horizontal, the CoP-tracking goal's residual)."""
    spheres = model.contact_spheres
    if not spheres:
        raise ModelError("contact calibration needs contact spheres; the model has none", model.source)
    q, qd = np.atleast_2d(np.asarray(q, float)), np.atleast_2d(np.asarray(qd, float))
    measured = np.asarray(measured_force, float)
    frames, ns = q.shape[0], len(spheres)
    v_floor = np.zeros(3) if floor_velocity is None else np.asarray(floor_velocity, float)
    generic = ca.DM(model.sphere_positions)
    offset_cm = ca.SX.sym("offset_cm", 3, ns)
    forces, points = model.contact_function.map(frames)(q.T, qd.T, np.tile(v_floor[:, None], frames),
                                                         ca.repmat(generic + offset_cm / 100, 1, frames))
    vertical = ca.reshape(forces[VERTICAL, :], ns, frames)  # column = frame
    feet = np.array(model.sphere_feet)
    on_foot = ca.DM(np.array([feet == f for f in model.feet], float))  # nfeet x nsphere
    per_foot = ca.mtimes(on_foot, vertical)  # nfeet x frames
    error = (per_foot - ca.DM(measured[:, VERTICAL, :].T)) / body_weight_n
    objective = ca.sumsqr(error) / error.numel() + regularization * ca.sumsqr(offset_cm)
    loaded = measured[:, VERTICAL, :].T > COP_MIN_LOAD_N  # nfeet x frames: where the plate's CoP counts
    cop_misfit = None if measured_cop is None else _cop_misfit_cm2(vertical, points, on_foot, measured,
                                                                    measured_cop, loaded, ns, frames)
    if cop_weight > 0 and cop_misfit is not None:
        objective += cop_weight * ca.sum1(ca.sum2(cop_misfit)) / max(1, int(loaded.sum()))
    limit = 100 * np.array([max_horizontal_m, max_vertical_m, max_horizontal_m])
    solver = ca.nlpsol("contact_calibration", "ipopt", {"x": ca.vec(offset_cm), "f": objective},
                       {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                        "ipopt.hessian_approximation": "limited-memory"})
    result = solver(x0=0, lbx=np.tile(-limit, ns), ubx=np.tile(limit, ns))
    rms = ca.Function("rms", [offset_cm], [100 * ca.sqrt(ca.sum2(error**2) / frames)])
    offsets = np.array(result["x"]).reshape(ns, 3) / 100
    cop_rms = {}
    if cop_misfit is not None:  # mm RMS per foot over its loaded frames
        per_foot_loaded = np.maximum(1, loaded.sum(axis=1))
        misfit = ca.Function("cop_rms", [offset_cm], [ca.sum2(cop_misfit)])
        for key, x in (("before", 0), ("after", 100 * offsets.T)):
            values = 10 * np.sqrt(np.array(misfit(x)).ravel() / per_foot_loaded)
            cop_rms[key] = dict(zip(model.feet, values.tolist()))
    return ContactCalibration(
        offsets={s.name: tuple(float(v) for v in d) for s, d in zip(spheres, offsets)},
        rms_before_pct_bw=dict(zip(model.feet, np.array(rms(0)).ravel().tolist())),
        rms_after_pct_bw=dict(zip(model.feet, np.array(rms(100 * offsets.T)).ravel().tolist())),
        frames=frames, status=solver.stats()["return_status"], cop_rms_before_mm=cop_rms.get("before"),
        cop_rms_after_mm=cop_rms.get("after"))


def _cop_misfit_cm2(vertical, points, on_foot, measured_force, measured_cop, loaded, ns: int, frames: int):
    """(nfeet x frames) squared horizontal CoP residual (cm²), zero where unloaded: Σ_spheres F_y·(p − c) over the
    measured F_y (the CoP-tracking goal's form, smooth where the model's foot carries nothing); ``loaded``
    (nfeet x frames, bool): where it counts."""
    fy = measured_force[:, VERTICAL, :].T  # nfeet x frames
    cop = np.nan_to_num(np.asarray(measured_cop, float))
    total = 0
    for axis in HORIZONTAL:
        lever = ca.reshape(points[axis, :], ns, frames)  # sphere application points, m, ground frame
        moment = ca.mtimes(on_foot, vertical * lever) - ca.mtimes(on_foot, vertical) * ca.DM(cop[:, axis, :].T)
        total = total + (moment * ca.DM(np.where(loaded, 100.0 / np.where(loaded, fy, 1.0), 0.0))) ** 2
    return total


def with_sphere_offsets(model: Model, offsets: dict) -> Model:
    """A new :class:`Model` whose contact spheres are moved by ``offsets`` (sphere name -> (3,) m, body frame):
    the MJCF text with those geoms' ``pos`` rewritten, every other number left as written."""
    text = model.xml if model.xml is not None else Path(model.source).read_text()
    root = ElementTree.fromstring(text, ElementTree.XMLParser(target=ElementTree.TreeBuilder(insert_comments=True)))
    geoms = {g.get("name"): g for g in root.iter("geom")}
    for name, offset in offsets.items():
        if name not in geoms:
            raise ModelError(f"contact calibration: no geom named '{name}'", model.source)
        pos = np.array([float(v) for v in geoms[name].get("pos", "0 0 0").split()]) + np.asarray(offset, float)
        geoms[name].set("pos", " ".join(repr(float(v)) for v in pos))
    moved = load_model(ElementTree.tostring(root, encoding="unicode"))
    expected = {s.name: np.asarray(s.position) + np.asarray(offsets.get(s.name, 0.0)) for s in model.contact_spheres}
    for s in moved.contact_spheres:  # geom positions must be body-frame positions (no <frame> in between)
        if not np.allclose(s.position, expected[s.name], atol=1e-9):
            raise ModelError(f"contact calibration: sphere '{s.name}' did not move as asked (is it inside a "
                             "<frame>?)", model.source)
    return moved
