"""Randomised MJCF test models: tilted joint axes, offset anchors, rotated bodies and inertia frames."""

from __future__ import annotations

import numpy as np


def _vec(rng, scale=1.0):
    return " ".join(f"{v:.6f}" for v in rng.normal(scale=scale, size=3))


def _quat(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    return " ".join(f"{v:.8f}" for v in q)


def _inertial(rng):
    return (f'<inertial pos="{_vec(rng, 0.1)}" quat="{_quat(rng)}" mass="{rng.uniform(0.5, 5):.4f}" '
            f'diaginertia="{" ".join(f"{v:.5f}" for v in rng.uniform(0.08, 0.15, 3))}"/>')


def random_tree_xml(seed: int, n_bodies: int = 7, ball_and_free: bool = False, couplings: bool = False,
                    contact: bool = False) -> str:
    """A random kinematic tree; each body has 1–3 hinge/slide joints (with ``ref`` offsets).

    ``ball_and_free``: the root gets a free joint and one body a ball joint. ``couplings``: two joint
    equalities with quartic ``polycoef``. ``contact``: two contact spheres with Falisse parameters.
    """
    rng = np.random.default_rng(seed)
    joints = []
    parents = [-1] + [int(rng.integers(0, i)) for i in range(1, n_bodies)]
    children = {i: [] for i in range(n_bodies)}
    for i, p in enumerate(parents[1:], start=1):
        children[p].append(i)

    def body(i):
        parts = [f'<body name="b{i}" pos="{_vec(rng, 0.3)}" quat="{_quat(rng)}">']
        if i == 0 and ball_and_free:
            parts.append('<freejoint name="root"/>')
        elif i == 2 and ball_and_free:
            parts.append(f'<joint name="ball2" type="ball" pos="{_vec(rng, 0.1)}"/>')
        else:
            for k in range(int(rng.integers(1, 4))):
                kind = "slide" if rng.random() < 0.25 else "hinge"
                name = f"j{i}_{k}"
                joints.append(name)
                parts.append(f'<joint name="{name}" type="{kind}" axis="{_vec(rng)}" pos="{_vec(rng, 0.1)}" '
                             f'ref="{rng.uniform(-0.3, 0.3):.4f}"/>')
        parts.append(_inertial(rng))
        if contact and i in (n_bodies - 1, n_bodies - 2):
            parts.append(f'<geom name="contact_s{i}" type="sphere" size="0.032" pos="{_vec(rng, 0.05)}" '
                         'contype="0" conaffinity="0" user="1e6 2.0 0.8 0.8 0.5 0.2"/>')
        for c in children[i]:
            parts.append(body(c))
        parts.append("</body>")
        return "\n".join(parts)

    tree = body(0)
    equality = ""
    if couplings:
        hinge_free = [j for j in joints]
        dep1, ind1, dep2 = hinge_free[-1], hinge_free[0], hinge_free[-2]
        coefs = lambda: " ".join(f"{v:.5f}" for v in rng.normal(scale=[0.05, 0.5, 0.3, 0.1, 0.05]))  # noqa: E731
        equality = (f'<equality><joint joint1="{dep1}" joint2="{ind1}" polycoef="{coefs()}"/>'
                    f'<joint joint1="{dep2}" joint2="{ind1}" polycoef="{coefs()}"/></equality>')
    size = '<size nuser_geom="6"/>' if contact else ""
    floor = '<geom name="floor" type="plane" size="5 5 0.1" contype="0" conaffinity="0"/>' if contact else ""
    return (f'<mujoco model="random{seed}"><option gravity="0 0 -9.80665"/>{size}<worldbody>{floor}{tree}'
            f"</worldbody>{equality}</mujoco>")
