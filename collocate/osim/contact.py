"""Foot–ground contact spheres for the imported MJCF: Falisse et al. 2019 set A (scaled to the foot) or the
model's own ContactGeometrySet + SmoothSphereHalfSpaceForce.

Set A (Falisse et al. 2019, J R Soc Interface 16:20190402; 3dpredictsim / PredSim.cpp): six spheres per foot,
radius 0.032 m, positions in the gait2392 ``calcn_r``/``toes_r`` frames below (left foot: z negated).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# name, body (side-less), x, y, z (m, right foot, generic gait2392 foot)
FALISSE2019_SET_A = (
    ("s1", "calcn", 0.00190115788407966, -0.021859, -0.00382630379623308),
    ("s2", "calcn", 0.148386399942063, -0.021859, -0.028713422052654),
    ("s3", "calcn", 0.133001170607051, -0.021859, 0.0516362473449566),
    ("s4", "toes", 0.06, -0.0214476, -0.0187603084619177),
    ("s5", "calcn", 0.0662346661991635, -0.021859, 0.0263641606741698),
    ("s6", "toes", 0.045, -0.0214476, 0.0618569567549652),
)
FALISSE2019_RADIUS = 0.032  # m, not scaled
# stiffness N/m, dissipation s/m, static, dynamic, viscous friction, transition velocity m/s (method.md §2)
FALISSE2019_PARAMETERS = (1e6, 2.0, 0.8, 0.8, 0.5, 0.2)
GAIT2392_GENERIC_MTP = np.array([0.1788, -0.002, 0.00108])  # calcn → toes joint offset of generic gait2392 (m)


@dataclass
class Sphere:
    """A contact sphere: geom ``name`` on ``body`` at ``pos`` (m, body frame), ``user`` parameters (see conventions)."""

    name: str
    body: str
    pos: np.ndarray
    radius: float
    parameters: tuple[float, ...]


def falisse2019(foot_scale) -> list[Sphere]:
    """Set A on ``calcn_{r,l}``/``toes_{r,l}``; ``foot_scale(body) -> (3,)`` gives each body's scale factors."""
    spheres = []
    for side, mirror in (("r", 1.0), ("l", -1.0)):
        for name, body, x, y, z in FALISSE2019_SET_A:
            body_name = f"{body}_{side}"
            pos = np.array([x, y, mirror * z]) * foot_scale(body_name)
            spheres.append(Sphere(f"contact_{side}_{name}", body_name, pos, FALISSE2019_RADIUS, FALISSE2019_PARAMETERS))
    return spheres
