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
(3 variables per sphere) solved by Ipopt (limited-memory Hessian) in about a second. With ``kinematics_weight``
the legs' kinematics are fitted too (the idea of RCNL's Ground Contact Personalization): per frame, every
coordinate between the pelvis and a foot may deviate from the IK, at a cost per (deviation / 1°)², so that the
spheres are placed for a foot motion near the IK rather than for the IK's own errors.
:func:`with_sphere_offsets` writes the result back into the MJCF text, so the calibrated model is an ordinary
model file.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree

import casadi as ca
import numpy as np
from scipy import sparse
from scipy.optimize import least_squares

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
#: the legs' largest deviation from the IK per frame (°, or cm on a slide) when the kinematics are fitted too, and
#: the time constant (s) of the deviation rate's cost
MAX_KINEMATIC_DEVIATION_DEG = 5.0
DEVIATION_RATE_TIME_S = 0.02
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
    kinematics_rms_deg: dict | None = None  # foot -> the legs' fitted deviation from the IK (° RMS); None: IK fixed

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
        if self.kinematics_rms_deg is not None:
            summary["kinematics_deviation_rms_deg"] = self.kinematics_rms_deg
        return summary


def fit_sphere_offsets(model: Model, q, qd, measured_force, body_weight_n: float, floor_velocity=None,
                       max_horizontal_m: float = MAX_HORIZONTAL_OFFSET_M,
                       max_vertical_m: float = MAX_VERTICAL_OFFSET_M,
                       regularization: float = REGULARIZATION, measured_cop=None,
                       cop_weight: float = 0.0, kinematics_weight: float = 0.0,
                       frame_interval_s: float | None = None) -> ContactCalibration:
    """Fit every sphere's body-frame offset to the measured vertical GRF under the trial's kinematics (see the module).

    ``q``, ``qd``: (N, n) rad/m and rad/s, m/s; ``measured_force``: (N, 3, nfeet) N, ground frame, feet as
    :attr:`Model.feet`; ``floor_velocity``: (3,) m/s, ground frame (a treadmill belt) or None. With
    ``cop_weight`` > 0 and ``measured_cop`` ((N, 3, nfeet) m, ground frame, NaN unloaded) the fit also matches
    the centre of pressure: ``cop_weight`` · mean over frames and feet loaded above :data:`COP_MIN_LOAD_N` of
    |F_y,model · (CoP_model − CoP_measured) / F_y,measured / 1 cm|² (horizontal, the CoP-tracking goal's residual).
    With ``kinematics_weight`` > 0 the leg coordinates (:func:`leg_coordinates`) are variables per frame too, within
    :data:`MAX_KINEMATIC_DEVIATION_DEG` of ``q``, their rates the central differences of the deviations
    (``frame_interval_s``, s, the frames' uniform spacing), at ``kinematics_weight`` · mean over frames and
    coordinates of ((δq / 1°)² + (τ·δq̇ / 1°)²), τ = :data:`DEVIATION_RATE_TIME_S`."""
    spheres = model.contact_spheres
    if not spheres:
        raise ModelError("contact calibration needs contact spheres; the model has none", model.source)
    q, qd = np.atleast_2d(np.asarray(q, float)), np.atleast_2d(np.asarray(qd, float))
    measured = np.asarray(measured_force, float)
    frames, ns = q.shape[0], len(spheres)
    v_floor = np.zeros(3) if floor_velocity is None else np.asarray(floor_velocity, float)
    fy = measured[:, VERTICAL, :].T  # nfeet x frames, N
    loaded = fy > COP_MIN_LOAD_N  # nfeet x frames: where the plate's CoP counts
    limit = np.tile(100 * np.array([max_horizontal_m, max_vertical_m, max_horizontal_m]), ns)
    data = _FrameData(fy, np.nan_to_num(np.asarray(measured_cop, float)) if measured_cop is not None else None,
                      loaded, v_floor)
    deviation_deg = None
    if kinematics_weight > 0:
        weights = (1 / (body_weight_n * np.sqrt(fy.size)), np.sqrt(cop_weight / max(1, int(loaded.sum()))),
                   np.sqrt(regularization), kinematics_weight)
        offsets_cm, deviation_deg, status = _fit_with_kinematics(model, q, qd, data, weights, limit,
                                                                 frame_interval_s)
    else:
        offset_cm = ca.SX.sym("offset_cm", 3, ns)
        r = _frame_function(model).map(frames)(*_frame_inputs(offset_cm, q, qd, data))  # (3 nfeet) x frames
        error = r[:len(model.feet), :] / body_weight_n
        objective = ca.sumsqr(error) / error.numel() + regularization * ca.sumsqr(offset_cm)
        if cop_weight > 0 and data.cop is not None:
            objective += cop_weight * ca.sumsqr(r[len(model.feet):, :]) / max(1, int(loaded.sum()))
        solver = ca.nlpsol("contact_calibration", "ipopt", {"x": ca.vec(offset_cm), "f": objective},
                           {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                            "ipopt.hessian_approximation": "limited-memory"})
        result = solver(x0=0, lbx=-limit, ubx=limit)
        offsets_cm, status = np.array(result["x"]).reshape(ns, 3).T, solver.stats()["return_status"]
    legs = _LegSelection(model) if deviation_deg is not None else None
    q_fit = q if legs is None else q + legs.to_coordinates(deviation_deg).T
    qd_fit = qd if legs is None else qd + legs.to_coordinates(deviation_deg @ _rate_matrix(frames,
                                                                                         frame_interval_s)).T
    before = _misfits(model, q, qd, np.zeros((3, ns)), data)
    after = _misfits(model, q_fit, qd_fit, offsets_cm, data)
    cop_rms = {}
    if data.cop is not None:  # mm RMS per foot over its loaded frames
        per_foot_loaded = np.maximum(1, loaded.sum(axis=1))
        for key, (_, cop) in (("before", before), ("after", after)):
            values = 10 * np.sqrt(np.sum(cop, axis=1) / per_foot_loaded)
            cop_rms[key] = dict(zip(model.feet, values.tolist()))
    rms = {key: dict(zip(model.feet, (100 * np.sqrt(np.mean((force / body_weight_n) ** 2, axis=1))).tolist()))
           for key, (force, _) in (("before", before), ("after", after))}
    return ContactCalibration(
        offsets={s.name: tuple(float(v) / 100 for v in d) for s, d in zip(spheres, offsets_cm.T)},
        rms_before_pct_bw=rms["before"], rms_after_pct_bw=rms["after"], frames=frames, status=status,
        cop_rms_before_mm=cop_rms.get("before"), cop_rms_after_mm=cop_rms.get("after"),
        kinematics_rms_deg=None if legs is None else legs.rms(deviation_deg))


@dataclass(frozen=True)
class _FrameData:
    """The plates per frame: vertical force (nfeet x frames, N), CoP ((frames, 3, nfeet) m, ground frame; zeros
    where unloaded) or None, where the CoP counts (nfeet x frames), the floor's velocity (3,) m/s."""

    fy: np.ndarray
    cop: np.ndarray | None
    loaded: np.ndarray
    v_floor: np.ndarray

    @property
    def cop_horizontal(self) -> list:
        """Per horizontal axis, the measured CoP (nfeet x frames, m; zeros where there is none)."""
        cop = np.zeros((self.fy.shape[1], 3, self.fy.shape[0])) if self.cop is None else self.cop
        return [cop[:, axis, :].T for axis in HORIZONTAL]

    @property
    def cop_scale(self) -> np.ndarray:
        """100 / measured F_y where loaded, else 0 (nfeet x frames): turns a moment (N·m) into a CoP error (cm)."""
        return np.where(self.loaded, 100.0 / np.where(self.loaded, self.fy, 1.0), 0.0)


def _cop_residuals_cm(vertical, points, on_foot, cop_horizontal, cop_scale) -> list:
    """Per horizontal axis (nfeet x frames, cm): Σ_spheres F_y·(p − c) over the measured F_y, zero where unloaded
    (the CoP-tracking goal's form, smooth where the model's foot carries nothing). ``vertical``: (nsphere x
    frames) N; ``points``: (3, nsphere·frames) m, ground frame; numbers or CasADi expressions."""
    ns = on_foot.shape[1]
    out = []
    for axis, cop in zip(HORIZONTAL, cop_horizontal):
        lever = ca.reshape(points[axis, :], ns, vertical.shape[1])  # sphere application points, m, ground frame
        moment = ca.mtimes(on_foot, vertical * lever) - ca.mtimes(on_foot, vertical) * cop
        out.append(moment * cop_scale)
    return out


@functools.lru_cache(maxsize=4)
def _frame_function(model: Model, jacobians: bool = False) -> ca.Function:
    """Per frame: (offsets (3 x nsphere) cm, q, q̇, v_floor, F_y (nfeet), CoP x, CoP z (nfeet), CoP scale (nfeet))
    → the vertical force error per foot (N) and the CoP residuals per axis and foot (cm, :func:`_cop_residuals_cm`),
    with ``jacobians`` also their Jacobians in the offsets, q and q̇."""
    ns, nfeet = len(model.contact_spheres), len(model.feet)
    off, q, qd, v_floor = (ca.SX.sym("offset_cm", 3, ns), ca.SX.sym("q", model.n), ca.SX.sym("qd", model.n),
                           ca.SX.sym("v_floor", 3))
    fy, cop_x, cop_z, scale = (ca.SX.sym(name, nfeet) for name in ("fy", "cop_x", "cop_z", "scale"))
    forces, points = model.contact_function(q, qd, v_floor, ca.DM(model.sphere_positions) + off / 100)
    feet = np.array(model.sphere_feet)
    on_foot = ca.DM(np.array([feet == f for f in model.feet], float))
    vertical = forces[VERTICAL, :].T
    r = ca.vertcat(ca.mtimes(on_foot, vertical) - fy,
                   *_cop_residuals_cm(vertical, points, on_foot, [cop_x, cop_z], scale))
    derivatives = [ca.jacobian(r, ca.vec(off)), ca.jacobian(r, q), ca.jacobian(r, qd)] if jacobians else []
    return ca.Function("contact_frame", [off, q, qd, v_floor, fy, cop_x, cop_z, scale], [r, *derivatives])


def _frame_inputs(offsets_cm, q, qd, data: _FrameData) -> list:
    frames = q.shape[0]
    cop_x, cop_z = data.cop_horizontal
    offsets = offsets_cm if isinstance(offsets_cm, ca.SX) else ca.DM(offsets_cm)  # symbols (the NLP) or values
    return [ca.repmat(offsets, 1, frames), q.T, qd.T, np.tile(data.v_floor[:, None], frames), data.fy,
            cop_x, cop_z, data.cop_scale]


def _misfits(model: Model, q, qd, offsets_cm, data: _FrameData) -> tuple[np.ndarray, np.ndarray]:
    """(vertical force error (nfeet x frames, N), squared CoP residual (nfeet x frames, cm²)) at these
    kinematics and offsets (cm)."""
    nfeet = len(model.feet)
    r = np.array(_frame_function(model).map(q.shape[0])(*_frame_inputs(offsets_cm, q, qd, data)))
    return r[:nfeet], r[nfeet:2 * nfeet] ** 2 + r[2 * nfeet:] ** 2


class _LegSelection:
    """The leg coordinates of :func:`leg_coordinates`, all feet stacked; deviations in ° (cm on a slide)."""

    def __init__(self, model: Model):
        legs = leg_coordinates(model)
        self.columns = [i for foot in model.feet for i in legs[foot]]
        self.rows, k = {}, 0
        for foot in model.feet:
            self.rows[foot] = list(range(k, k + len(legs[foot])))
            k += len(legs[foot])
        unit = [np.radians(1.0) if model.coordinates[i].kind == "hinge" else 0.01 for i in self.columns]
        self.matrix = np.zeros((model.n, len(self.columns)))  # rad (m) of each coordinate per ° (cm) of deviation
        self.matrix[self.columns, range(len(self.columns))] = unit

    def to_coordinates(self, deviation):
        """(model.n, frames) rad / m from (n_leg, frames) ° / cm."""
        return self.matrix @ deviation

    def rms(self, deviation) -> dict:
        """foot -> ° RMS of its legs' deviation."""
        return {foot: float(np.sqrt(np.mean(deviation[rows] ** 2))) for foot, rows in self.rows.items()}


def _rate_matrix(frames: int, frame_interval_s: float) -> np.ndarray:
    """(frames x frames) D with (x @ D)[:, j] the central difference of x at frame j (one-sided at the ends), 1/s."""
    difference = np.zeros((frames, frames))
    for j in range(frames):
        lo, hi = max(j - 1, 0), min(j + 1, frames - 1)
        difference[lo, j] -= 1.0 / ((hi - lo) * frame_interval_s)
        difference[hi, j] += 1.0 / ((hi - lo) * frame_interval_s)
    return difference


def _fit_with_kinematics(model: Model, q, qd, data: _FrameData, weights, limit, frame_interval_s):
    """Offsets (3 x nsphere, cm), leg deviations (n_leg x frames, °) and a status: the fit of the module with the
    legs' kinematics free, as a sparse bounded least-squares problem (``scipy.optimize.least_squares``, trust-region
    reflective) on the per-frame residuals and their exact Jacobians. ``weights``: the force rows' (1/N), the CoP
    rows' (1/cm), the offsets' regularisation (1/cm) and ``kinematics_weight``."""
    if not frame_interval_s or frame_interval_s <= 0:
        raise ValueError("kinematics_weight needs frame_interval_s, the frames' spacing (s)")
    frames, ns, nfeet = q.shape[0], len(model.contact_spheres), len(model.feet)
    w_force, w_cop, w_offset, kinematics_weight = weights
    legs = _LegSelection(model)
    nc = len(legs.columns)
    rate = _rate_matrix(frames, frame_interval_s)
    w_dev = np.sqrt(kinematics_weight / (nc * frames))
    row_weight = np.concatenate([np.full(nfeet, w_force), np.full(2 * nfeet, w_cop)])
    residuals, with_jacobians = _frame_function(model).map(frames), _frame_function(model, True).map(frames)
    nr, no = 3 * nfeet, 3 * ns

    def unpack(z):  # offsets (3 x nsphere, cm), deviations (n_leg x frames, °)
        return z[:no].reshape(ns, 3).T, z[no:].reshape(nc, frames, order="F")

    def evaluate(z, function):
        offsets, dev = unpack(z)
        out = function(*_frame_inputs(offsets, q + legs.to_coordinates(dev).T,
                                      qd + legs.to_coordinates(dev @ rate).T, data))
        return [np.array(o) for o in (out if isinstance(out, (list, tuple)) else [out])]

    def residual(z):
        r, = evaluate(z, residuals)
        dev = unpack(z)[1]
        return np.concatenate([(r * row_weight[:, None]).ravel(order="F"), w_offset * z[:no],
                               w_dev * dev.ravel(order="F"), w_dev * DEVIATION_RATE_TIME_S * (dev @ rate).ravel(
                                   order="F")])

    rate_block = sparse.kron(sparse.csr_matrix(rate.T), sparse.identity(nc))  # vec(dev @ D) = (Dᵀ ⊗ I) vec(dev)

    def jacobian(z):
        _, j_off, j_q, j_qd = evaluate(z, with_jacobians)
        w = row_weight[:, None]
        j_off = (j_off.reshape(nr, no, frames, order="F") * w[:, :, None]).transpose(2, 0, 1).reshape(-1, no)
        a = np.einsum("rnf,nc->frc", j_q.reshape(nr, -1, frames, order="F") * w[:, :, None], legs.matrix)
        b = np.einsum("rnf,nc->frc", j_qd.reshape(nr, -1, frames, order="F") * w[:, :, None], legs.matrix)
        blocks = sparse.block_diag(list(a)) + sparse.block_diag(list(b)) @ rate_block
        top = sparse.hstack([sparse.csr_matrix(j_off), blocks])
        regular = sparse.block_diag([w_offset * sparse.identity(no),
                                     sparse.vstack([w_dev * sparse.identity(nc * frames),
                                                    w_dev * DEVIATION_RATE_TIME_S * rate_block])])
        return sparse.vstack([top, regular]).tocsr()

    bounds = np.concatenate([limit, np.full(nc * frames, MAX_KINEMATIC_DEVIATION_DEG)])
    result = least_squares(residual, np.zeros(no + nc * frames), jac=jacobian, bounds=(-bounds, bounds),
                           method="trf", tr_solver="lsmr")
    return (*unpack(result.x), result.message)


def leg_coordinates(model: Model) -> dict:
    """foot -> indices (in :attr:`Model.coordinate_names`) of the independent coordinates between the feet's
    common ancestor (the pelvis) and that foot's contact bodies: the joints that move the foot relative to the
    pelvis (not the pelvis's own, which move both feet and the whole body)."""
    mj = model.mjmodel

    def ancestors(body):  # body, its parent, ... up to the world (0), excluded
        chain = []
        while body > 0:
            chain.append(body)
            body = int(mj.body_parentid[body])
        return chain

    bodies = {foot: {model.body_id(s.body) for s, side in zip(model.contact_spheres, model.sphere_feet)
                     if side == foot} for foot in model.feet}
    chains = {foot: set().union(*(ancestors(b) for b in ids)) for foot, ids in bodies.items()}
    common = set.intersection(*chains.values()) if len(chains) > 1 else {int(mj.body_rootid[b]) for b in chains[
        model.feet[0]]}  # one foot: every joint below the tree's root
    return {foot: [i for i, c in enumerate(model.coordinates) if int(mj.jnt_bodyid[c.joint_id]) in chain - common]
            for foot, chain in chains.items()}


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
    moved = load_model(ElementTree.tostring(root, encoding="unicode"), origin=model.origin)
    expected = {s.name: np.asarray(s.position) + np.asarray(offsets.get(s.name, 0.0)) for s in model.contact_spheres}
    for s in moved.contact_spheres:  # geom positions must be body-frame positions (no <frame> in between)
        if not np.allclose(s.position, expected[s.name], atol=1e-9):
            raise ModelError(f"contact calibration: sphere '{s.name}' did not move as asked (is it inside a "
                             "<frame>?)", model.source)
    return moved
