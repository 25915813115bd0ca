"""Animated GIF of the trial (pre) and the simulation (post) side by side, in a sagittal and a frontal view.

Two renderers draw the same frames (docs/report.md):

* ``"mujoco"``: MuJoCo's offscreen renderer (the model's own capsules and contact spheres; pre blue, post
  orange, the floor grey). OpenGL contexts can crash a process, so the frames are rendered in a
  child process (``python -m collocate.reports.animation SPEC OUT``) with ``MUJOCO_GL=egl`` unless
  ``MUJOCO_GL`` is set.
* ``"matplotlib"``: a stick figure (each body origin joined to its parent's) drawn with matplotlib, for machines
  where no OpenGL context can be made.

``renderer="auto"`` tries MuJoCo and falls back to the stick figure; :class:`Animation` says which was used and
why. Each foot's ground reaction force is drawn as an arrow from its centre of pressure (1 cm per 10 N, i.e.
0.8 m for 800 N) while the foot is loaded. Panels: rows sagittal (from the affected side) and frontal (from the
front, the subject's right on the image's left), columns pre | post, so that a change is seen side by side rather
than in two overlaid figures a few centimetres apart; every panel follows the post motion's pelvis.
"""

from __future__ import annotations

import io
import os
import subprocess
import sys
import tempfile
from dataclasses import dataclass

import matplotlib.pyplot as plt
import mujoco
import numpy as np
from PIL import Image, ImageDraw

from .figures import COLOURS, style
from ..gait.mechanics import body_frames, body_points

FRAMES = 48  # frames of one animation (≤ 60)
PANEL = (240, 200)  # (width, height) px of one panel; 2 × 2 panels (sagittal, frontal × pre, post) → 480 × 400 px
#: the panels, row by row: (view, phase)
PANELS = (("sagittal", "pre"), ("sagittal", "post"), ("frontal", "pre"), ("frontal", "post"))
PHASE_NAMES = {"pre": "trial", "post": "design"}
ARROW_M_PER_N = 0.001  # GRF arrow length per newton (m/N)
PLAYBACK_S = 3.0  # one pass of the animation lasts about this long (slow motion)
PRE_RGBA = (0.23, 0.43, 0.65, 1.0)
POST_RGBA = (0.88, 0.48, 0.16, 1.0)
GRF_RGBA = {"pre": (0.05, 0.30, 0.85, 1.0), "post": (0.85, 0.15, 0.0, 1.0)}
LEGEND = "left: pre (trial)  right: post (design)  arrows: GRF, 1 cm per 10 N"
VIEW_AZIMUTH_DEG = {"sagittal": {"right": 90.0, "left": -90.0}, "frontal": 180.0}
ELEVATION_DEG = -8.0
DISTANCE_M = 2.6
ARROW_WIDTH_M = 0.02
#: appended to the MJCF for rendering only: a plain light background and a brighter headlight
RENDER_EXTRAS = ('<asset><texture type="skybox" builtin="flat" rgb1="1 1 1" rgb2="1 1 1" width="16" '
                 'height="16"/></asset><visual><headlight ambient="0.45 0.45 0.45" diffuse="0.6 0.6 0.6"/>'
                 '</visual>')


@dataclass(frozen=True)
class Animation:
    """An animated GIF (``data`` bytes) and how it was made: ``renderer`` ("mujoco" | "matplotlib"),
    ``note`` (why the fallback was used, or the GL backend), ``frames``, ``size`` (width, height) px,
    ``frame_ms`` (display time of one frame, ms) and ``span_s`` (the motion time it covers, s)."""

    data: bytes
    renderer: str
    note: str
    frames: int
    size: tuple
    frame_ms: int
    span_s: float


# ---- what to draw, renderer-independent ---------------------------------------------------------------
def _sample(motion, model, times) -> tuple[np.ndarray, dict]:
    """Model coordinates (F, n) and per-foot (CoP, force) (F, 3) each of ``motion`` at ``times`` (s)."""
    q = np.asarray(motion.q, float)[:, motion.columns(model)]
    q = np.stack([np.interp(times, motion.time, col) for col in q.T], axis=1)
    feet = {}
    for foot, r in motion.feet.items():
        cop = np.stack([np.interp(times, r.time, c) for c in np.asarray(r.cop, float).T], axis=1)
        force = np.stack([np.interp(times, r.time, c) for c in np.asarray(r.force, float).T], axis=1)
        feet[foot] = (cop, force)
    return q, feet


def grf_arrows(feet: dict, threshold_n: float = 20.0) -> np.ndarray:
    """Arrows (F, feet, 2, 3) ground frame, m: from the CoP to CoP + force·ARROW_M_PER_N; nan while a foot's
    vertical force is at or below ``threshold_n`` (N) or its CoP is undefined."""
    arrows = []
    for cop, force in feet.values():
        end = cop + ARROW_M_PER_N * force
        pair = np.stack([cop, end], axis=1)
        unloaded = (force[:, 1] <= threshold_n) | ~np.all(np.isfinite(cop), axis=1)
        pair[unloaded] = np.nan
        arrows.append(pair)
    return np.stack(arrows, axis=1) if arrows else np.full((0, 0, 2, 3), np.nan)


def frame_times(pre, post, frames: int = FRAMES) -> np.ndarray:
    """``frames`` times (s) over the span common to both motions."""
    t0, t1 = max(pre.time[0], post.time[0]), min(pre.time[-1], post.time[-1])
    return np.linspace(t0, t1, frames)


# ---- MuJoCo renderer (child process) ------------------------------------------------------------------
def _mjcf_text(model) -> str:
    if model.xml is not None:
        return model.xml
    with open(model.source, encoding="utf-8") as f:
        return f.read()


def _qpos(model, q: np.ndarray) -> np.ndarray:
    """MuJoCo qpos (F, nq) of model coordinates (F, n)."""
    zero = np.zeros_like(q)
    qpos = model.expansion_function.map(q.shape[0])(q.T, zero.T, zero.T)[0]
    return np.array(qpos).T


def _world(model, points: np.ndarray) -> np.ndarray:
    """Ground-frame points (..., 3) in MuJoCo's world frame."""
    return points @ np.asarray(model.ground_rotation).T + np.asarray(model.ground_origin)


def _mujoco_spec(model, q_pre, q_post, arrows_pre, arrows_post, pelvis, side) -> dict:
    return {"xml": _mjcf_text(model), "qpos_pre": _qpos(model, q_pre), "qpos_post": _qpos(model, q_post),
            "arrows_pre": _world(model, arrows_pre), "arrows_post": _world(model, arrows_post),
            "lookat": _world(model, pelvis), "side": side, "panel": np.array(PANEL)}


def render_mujoco(spec: dict, timeout_s: float = 300.0) -> tuple[list, str]:
    """Frames (list of (H, 2W, 3) uint8) rendered by MuJoCo in a child process; raises RuntimeError with the
    child's error when no OpenGL context can be made. Returns (frames, GL backend)."""
    env = dict(os.environ)
    backend = env.setdefault("MUJOCO_GL", "egl")
    if backend == "egl":
        env.setdefault("PYOPENGL_PLATFORM", "egl")
    with tempfile.TemporaryDirectory() as tmp:
        spec_path, out_path = os.path.join(tmp, "spec.npz"), os.path.join(tmp, "frames.npz")
        np.savez(spec_path, **{k: np.asarray(v) for k, v in spec.items()})
        try:
            done = subprocess.run([sys.executable, "-m", "collocate.reports.animation", spec_path, out_path], env=env,
                                  capture_output=True, text=True, timeout=timeout_s)
        except subprocess.TimeoutExpired:
            raise RuntimeError(f"MuJoCo rendering took longer than {timeout_s:g} s") from None
        if done.returncode != 0 or not os.path.isfile(out_path):
            tail = (done.stderr or done.stdout).strip().splitlines()[-1:] or [f"exit status {done.returncode}"]
            raise RuntimeError(f"MuJoCo offscreen rendering (MUJOCO_GL={backend}) failed: {tail[0]}")
        with np.load(out_path) as saved:
            return list(saved["frames"]), backend


def _colour_scene(scene, start: int, stop: int, rgba) -> None:
    for i in range(start, stop):
        if scene.geoms[i].type != mujoco.mjtGeom.mjGEOM_PLANE:
            scene.geoms[i].rgba[:] = rgba


def _add_arrow(scene, start, end, rgba) -> None:
    if scene.ngeom >= scene.maxgeom or not np.all(np.isfinite(start)) or not np.all(np.isfinite(end)):
        return
    geom = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_ARROW, np.zeros(3), np.zeros(3), np.eye(3).ravel(),
                        np.asarray(rgba, np.float32))
    mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_ARROW, ARROW_WIDTH_M, np.asarray(start, float),
                         np.asarray(end, float))
    scene.ngeom += 1


def _render_view(renderer, mj, datas, spec, k: int, azimuth: float, phase: str) -> np.ndarray:
    """One panel of frame ``k``: ``phase`` ("pre" blue, "post" orange) and its GRF arrows."""
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.lookat[:], camera.azimuth, camera.elevation, camera.distance = (
        spec["lookat"][k] - [0, 0, 0.12], azimuth, ELEVATION_DEG, DISTANCE_M)
    renderer.update_scene(datas[phase], camera=camera)
    scene = renderer.scene
    _colour_scene(scene, 0, scene.ngeom, PRE_RGBA if phase == "pre" else POST_RGBA)
    for start, end in spec[f"arrows_{phase}"][k]:
        _add_arrow(scene, start, end, GRF_RGBA[phase])
    return renderer.render()


def _with_extras(xml: str) -> str:
    """The MJCF with :data:`RENDER_EXTRAS` inserted before its closing ``</mujoco>``."""
    end = xml.rfind("</mujoco>")
    return xml[:end] + RENDER_EXTRAS + xml[end:]


def _render_frames(spec) -> np.ndarray:
    """Child process: every frame, the :data:`PANELS` in two rows, (F, 2H, 2W, 3) uint8."""
    mj = mujoco.MjModel.from_xml_string(_with_extras(str(spec["xml"])))
    width, height = (int(v) for v in spec["panel"])
    mj.vis.global_.offwidth, mj.vis.global_.offheight = max(width, 640), max(height, 480)
    datas = {phase: mujoco.MjData(mj) for phase in ("pre", "post")}
    side = str(spec["side"])
    azimuth = {"sagittal": VIEW_AZIMUTH_DEG["sagittal"][side], "frontal": VIEW_AZIMUTH_DEG["frontal"]}
    frames = []
    with mujoco.Renderer(mj, height, width) as renderer:
        for k in range(spec["qpos_post"].shape[0]):
            for phase, data in datas.items():
                data.qpos[:] = spec[f"qpos_{phase}"][k]
                mujoco.mj_kinematics(mj, data)
            panels = [_render_view(renderer, mj, datas, spec, k, azimuth[view], phase) for view, phase in PANELS]
            frames.append(np.concatenate([np.concatenate(panels[i:i + 2], axis=1) for i in (0, 2)], axis=0))
    return np.stack(frames)


# ---- matplotlib stick figure ----------------------------------------------------------------------------
def _links(model) -> list:
    """(child, parent) body index pairs to draw: every body below the ground body except the ground itself."""
    parent = np.asarray(model.mjmodel.body_parentid)
    ground = model.body_names.index("ground") if "ground" in model.body_names else 0
    return [(b, int(parent[b])) for b in range(1, len(parent)) if b != ground and parent[b] != ground
            and parent[b] != 0]


def _project(points: np.ndarray, view: str, side: str) -> tuple[np.ndarray, np.ndarray]:
    """Image (horizontal, vertical) coordinates (m) of ground-frame points: sagittal from the affected side
    (forward to the right when viewed from the right), frontal from the front (subject's right on the left)."""
    if view == "sagittal":
        return (points[..., 0] if side == "right" else -points[..., 0]), points[..., 1]
    return -points[..., 2], points[..., 1]


def _stick_panel(ax, view, side, bodies, links, arrows, centre, phases=("pre", "post")):
    """One panel: the stick figures of ``phases`` and their GRF arrows (ground frame, m), centred on ``centre``."""
    for phase in phases:
        h, v = _project(bodies[phase], view, side)
        for child, parent in links:
            ax.plot([h[child], h[parent]], [v[child], v[parent]], color=COLOURS[phase],
                    lw=2.2 if phase == "post" else 1.6, alpha=1.0 if phase == "post" else 0.7,
                    solid_capstyle="round")
        for start, end in arrows[phase]:
            if np.all(np.isfinite(start)):
                (h0, h1), (v0, v1) = _project(np.stack([start, end]), view, side)
                ax.annotate("", (h1, v1), (h0, v0), zorder=5, arrowprops={"arrowstyle": "-|>", "lw": 1.6,
                                                                          "color": COLOURS[phase]})
    ch = _project(centre, view, side)[0]
    ax.set(xlim=(ch - 1.0, ch + 1.0), ylim=(-0.05, 1.9), aspect="equal",
           title=f"{view}: {' + '.join(PHASE_NAMES[p] for p in phases)}")
    ax.axhline(0.0, color="#888888", lw=0.8)
    ax.set_xticks([])
    ax.set_yticks([])


def render_matplotlib(model, q_pre, q_post, arrows_pre, arrows_post, pelvis, side) -> list:
    """Stick-figure frames (list of (H, W, 3) uint8), the :data:`PANELS` in two rows, with matplotlib (Agg)."""
    links = _links(model)
    origins = {"pre": body_frames(model, q_pre)[0], "post": body_frames(model, q_post)[0]}
    frames = []
    width, height = 2 * PANEL[0], 2 * PANEL[1]
    with style():
        for k in range(q_post.shape[0]):
            fig, axes = plt.subplots(2, 2, figsize=(width / 100, height / 100), dpi=100)
            for ax, (view, phase) in zip(axes.ravel(), PANELS):
                _stick_panel(ax, view, side, {p: o[k] for p, o in origins.items()}, links,
                             {"pre": arrows_pre[k], "post": arrows_post[k]}, pelvis[k], (phase,))
            fig.subplots_adjust(left=0.02, right=0.98, bottom=0.06, top=0.9, wspace=0.05, hspace=0.25)
            fig.canvas.draw()
            frames.append(np.asarray(fig.canvas.buffer_rgba())[..., :3].copy())
            plt.close(fig)
    return frames


# ---- the animation ------------------------------------------------------------------------------------------
def _label(frames: list, times: np.ndarray, renderer: str) -> list:
    """Frames as PIL images with the legend and the time (s) written on them."""
    out = []
    for frame, t in zip(frames, times):
        image = Image.fromarray(np.ascontiguousarray(frame))
        draw = ImageDraw.Draw(image)
        for xy, text in (((4, 2), f"t = {t:.3f} s  ({renderer})  rows: sagittal, frontal"),
                         ((4, image.height - 13), LEGEND)):
            draw.rectangle(draw.textbbox(xy, text), fill=(255, 255, 255))
            draw.text(xy, text, fill=(0, 0, 0))
        out.append(image)
    return out


def to_gif(images: list, frame_ms: int) -> bytes:
    """An endlessly looping animated GIF of PIL images."""
    buffer = io.BytesIO()
    images[0].save(buffer, format="GIF", save_all=True, append_images=images[1:], duration=frame_ms, loop=0,
                   optimize=True)
    return buffer.getvalue()


def animate(model, pre, post, side: str, renderer: str = "auto", frames: int = FRAMES) -> Animation:
    """Animated GIF of ``pre`` and ``post`` (:class:`~collocate.gait.mechanics.Motion`) side by side
    (:data:`PANELS`), with each foot's GRF arrow. ``renderer``: "auto" (MuJoCo, else the matplotlib stick
    figure), "mujoco" (raise RuntimeError when it cannot render) or "matplotlib"."""
    if renderer not in ("auto", "mujoco", "matplotlib"):
        raise ValueError(f"renderer {renderer!r}: expected 'auto', 'mujoco' or 'matplotlib'")
    times = frame_times(pre, post, min(int(frames), 60))
    (q_pre, feet_pre), (q_post, feet_post) = _sample(pre, model, times), _sample(post, model, times)
    arrows_pre, arrows_post = grf_arrows(feet_pre), grf_arrows(feet_post)
    pelvis = body_points(model, q_post, "pelvis")
    images, used, note = None, "matplotlib", "matplotlib stick figure requested"
    if renderer != "matplotlib":
        try:
            spec = _mujoco_spec(model, q_pre, q_post, arrows_pre, arrows_post, pelvis, side)
            images, backend = render_mujoco(spec)
            used, note = "mujoco", f"MuJoCo offscreen renderer, MUJOCO_GL={backend}"
        except RuntimeError as exc:
            if renderer == "mujoco":
                raise
            note = f"matplotlib stick figure: {exc}"
    if images is None:
        images = render_matplotlib(model, q_pre, q_post, arrows_pre, arrows_post, pelvis, side)
    frame_ms = int(max(40, round(1000 * PLAYBACK_S / len(times))))
    labelled = _label(images, times, used)
    return Animation(to_gif(labelled, frame_ms), used, note, len(labelled), labelled[0].size, frame_ms,
                     float(times[-1] - times[0]))


def _main(argv) -> int:
    """``python -m collocate.reports.animation SPEC.npz OUT.npz``: render the MuJoCo frames of a spec."""
    spec_path, out_path = argv
    with np.load(spec_path, allow_pickle=False) as saved:
        spec = {k: saved[k] for k in saved.files}
    np.savez(out_path, frames=_render_frames(spec))
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
