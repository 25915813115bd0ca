"""`collocate --version` and `collocate model-info`, checked against the compiled MuJoCo model and method.md."""

from __future__ import annotations

import json
import subprocess
import sys

import mujoco
import pytest

import collocate

from .conftest import MODELS

# method.md §2: OpenSim RRA generic optimal forces for gait2392 (N·m)
OPTIMAL_FORCES = {"hip_flexion": 300, "hip_adduction": 200, "hip_rotation": 100, "knee_angle": 300,
                  "knee_adduction": 300, "knee_rotation": 300, "ankle_angle": 300, "subtalar_angle": 100}
LUMBAR = {"lumbar_extension": 200, "lumbar_bending": 200, "lumbar_rotation": 200}


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "collocate", *args], capture_output=True, text=True, timeout=120)


def test_version():
    out = _cli("--version")
    assert out.returncode == 0 and out.stdout.strip() == f"collocate {collocate.__version__}"


def test_model_info_json_matches_compiled_model():
    path = MODELS / "gait3d.xml"
    out = _cli("model-info", str(path), "--json")
    assert out.returncode == 0, out.stderr
    info = json.loads(out.stdout)
    mj = mujoco.MjModel.from_xml_path(str(path))
    assert [c["name"] for c in info["coordinates"]] == [mj.joint(j).name for j in range(mj.njnt)]
    assert len(info["coordinates"]) == 25
    expected = {f"{k}_{s}": v for k, v in OPTIMAL_FORCES.items() for s in "rl"} | LUMBAR
    assert {a["coordinate"]: a["optimal_force"] for a in info["actuators"]} == expected
    assert len(info["contact_spheres"]) == 12
    assert info["total_mass_kg"] == pytest.approx(mujoco.mj_getTotalmass(mj), rel=1e-12)


def test_model_info_table_and_bad_file():
    out = _cli("model-info", str(MODELS / "gait3d.xml"))
    assert out.returncode == 0 and "knee_adduction_r" in out.stdout and "Total mass" in out.stdout
    bad = _cli("model-info", "missing_model.xml")
    assert bad.returncode == 2
    assert "missing_model.xml: model file not found" in bad.stderr and "Traceback" not in bad.stderr
