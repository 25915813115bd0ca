"""Smooth Hunt–Crossley sphere–half-space contact, as OpenSim's SmoothSphereHalfSpaceForce (Simbody's
``SmoothSphereHalfSpaceForce``; Sherman et al. 2011; parameters of Falisse et al. 2019), in CasADi.

Per sphere: indentation δ = r − (distance of the centre above the plane) (m); Hertz force
fH = 4/3·k·√(r·k)·(δ² + cf)^(3/4) with k = ½·E^(2/3), smoothed by ½ + ½·tanh(bd·δ); Hunt–Crossley
fn = fH·(1 + 1.5·c·δ̇)·(½ + ½·tanh(bv·(δ̇ + 2/(3c)))); friction ff = fn·(min(v/vt, 1)·(μd + 2(μs − μd)/(1 + (v/vt)²))
+ μv·v) with v = √(|v_t|² + cf), opposing the slip velocity v_t of the body point at the contact point
relative to the floor (which may move, as a treadmill belt). The contact point is the sphere's lowest point
raised by δ/2 (midway between the surfaces). One deliberate difference from OpenSim: the min(v/vt, 1) kink is
smoothed (:data:`FRICTION_SATURATION_SMOOTHING`).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

#: OpenSim defaults (SmoothSphereHalfSpaceForce properties)
CONSTANT_CONTACT_FORCE = 1e-5  # cf, N (also the slip-velocity regulariser, m²/s²)
HERTZ_SMOOTHING = 300.0  # bd, 1/m
HUNT_CROSSLEY_SMOOTHING = 50.0  # bv, s/m
#: OpenSim saturates the Coulomb term with min(v/vt, 1), whose derivative jumps at v = vt and made Ipopt cycle
#: between two iterates on real data. collocate uses ½(r + 1 − √((r − 1)² + ε)) instead: at most ½√ε = 0.5 %
#: below OpenSim's value, at v = vt only, and identical to within 1e-6 relative for |v − vt| > 0.1 vt.
FRICTION_SATURATION_SMOOTHING = 1e-4  # ε


@dataclass(frozen=True)
class ContactSphere:
    """A contact sphere fixed to a body. Position in the body frame (m); parameters in SI units."""

    name: str
    body: str
    position: tuple[float, float, float]
    radius: float  # m
    stiffness: float  # N/m
    dissipation: float  # s/m
    static_friction: float  # –
    dynamic_friction: float  # –
    viscous_friction: float  # s/m
    transition_velocity: float  # m/s


def normal_force(sphere: ContactSphere, indentation, indentation_rate):
    """Smooth Hunt–Crossley normal force (N, ≥ 0 up to the smoothing) for indentation (m) and its rate (m/s)."""
    k = 0.5 * sphere.stiffness ** (2.0 / 3.0)
    cf = CONSTANT_CONTACT_FORCE
    f_hertz = (4.0 / 3.0) * k * ca.sqrt(sphere.radius * k) * (ca.sqrt(indentation**2 + cf)) ** 1.5
    f_hertz = f_hertz * (0.5 + 0.5 * ca.tanh(HERTZ_SMOOTHING * indentation))
    c = sphere.dissipation
    f_hc = f_hertz * (1 + 1.5 * c * indentation_rate)
    return f_hc * (0.5 + 0.5 * ca.tanh(HUNT_CROSSLEY_SMOOTHING * (indentation_rate + 2.0 / (3.0 * c))))


def friction_force(sphere: ContactSphere, fn, slip_velocity):
    """Smooth Coulomb + viscous friction (N, vector) opposing ``slip_velocity`` (m/s, tangential)."""
    slip = ca.sqrt(ca.sumsqr(slip_velocity) + CONSTANT_CONTACT_FORCE)
    ratio = slip / sphere.transition_velocity
    mu_s, mu_d = sphere.static_friction, sphere.dynamic_friction
    saturation = 0.5 * (ratio + 1 - ca.sqrt((ratio - 1) ** 2 + FRICTION_SATURATION_SMOOTHING))
    magnitude = fn * (saturation * (mu_d + 2 * (mu_s - mu_d) / (1 + ratio**2)) + sphere.viscous_friction * slip)
    return -magnitude * slip_velocity / slip


def sphere_contact(sphere: ContactSphere, centre, centre_velocity_at, plane_point, plane_normal,
                   plane_velocity=None):
    """Force on the sphere's body (N) and its point of application (m), all in one frame (world).

    ``centre`` is the sphere centre; ``centre_velocity_at(point)`` returns the velocity of the body point at
    ``point``; the half-space is {x : (x − plane_point)·plane_normal ≤ 0} with unit outward ``plane_normal``,
    its surface moving tangentially at ``plane_velocity`` (m/s; a treadmill belt; default at rest).
    """
    height = ca.dot(centre - plane_point, plane_normal)
    indentation = sphere.radius - height
    point = centre - (sphere.radius - 0.5 * indentation) * plane_normal
    velocity = centre_velocity_at(point)
    if plane_velocity is not None:
        velocity = velocity - plane_velocity
    indentation_rate = -ca.dot(velocity, plane_normal)
    slip_velocity = velocity + indentation_rate * plane_normal
    fn = normal_force(sphere, indentation, indentation_rate)
    return fn * plane_normal + friction_force(sphere, fn, slip_velocity), point
