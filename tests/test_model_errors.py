"""Bad model input gives a collocate ModelError naming the file and the element."""

from __future__ import annotations

import pytest

import collocate
from collocate import ModelError

BODY = '<body name="b" pos="0 0 1"><inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>{}</body>'


def _write(tmp_path, inner, extra=""):
    path = tmp_path / "bad_model.xml"
    path.write_text(f"<mujoco>{extra}<worldbody>{BODY.format(inner)}</worldbody></mujoco>")
    return path


def test_missing_file(tmp_path):
    with pytest.raises(ModelError, match=r"no_such_model\.xml: model file not found"):
        collocate.load_model(tmp_path / "no_such_model.xml")


def test_mjcf_that_does_not_compile_names_file_element_and_line(tmp_path):
    path = _write(tmp_path, '<joint name="j" type="hinge" axis="0 0 0"/>')
    with pytest.raises(ModelError) as err:
        collocate.load_model(path)
    message = str(err.value)
    assert "bad_model.xml" in message and "does not compile" in message and "line" in message
    assert str(tmp_path) not in message  # no machine-specific absolute path


def test_unsupported_joint_type(tmp_path):
    path = _write(tmp_path, '<joint name="shoulder" type="ball"/>')
    with pytest.raises(ModelError, match=r"bad_model\.xml: <joint name='shoulder'>: joint is a ball joint"):
        collocate.load_model(path)


def test_contact_sphere_without_parameters(tmp_path):
    path = _write(tmp_path, '<joint name="j" type="hinge"/><geom name="contact_r_s1" type="sphere" size="0.03"/>')
    with pytest.raises(ModelError, match=r"<geom name='contact_r_s1'>: contact sphere has no contact parameters"):
        collocate.load_model(path)


def test_contact_geom_that_is_not_a_sphere(tmp_path):
    path = _write(tmp_path, '<joint name="j" type="hinge"/><geom name="contact_heel" type="box" size="0.03 0.03 0.03"'
                  ' user="1e6 2 0.8 0.8 0.5 0.2"/>', '<size nuser_geom="6"/>')
    with pytest.raises(ModelError, match=r"<geom name='contact_heel'>: contact geoms .* must be spheres"):
        collocate.load_model(path)


def test_chained_couplings_are_refused(tmp_path):
    inner = '<joint name="a" type="hinge"/><joint name="b" type="hinge"/><joint name="c" type="hinge"/>'
    eq = ('<equality><joint joint1="b" joint2="a" polycoef="0 1 0 0 0"/>'
          '<joint joint1="c" joint2="b" polycoef="0 1 0 0 0"/></equality>')
    path = tmp_path / "chain.xml"
    path.write_text(f"<mujoco><worldbody>{BODY.format(inner)}</worldbody>{eq}</mujoco>")
    with pytest.raises(ModelError, match="chains of couplings are not supported"):
        collocate.load_model(path)


def test_wrong_state_width_is_a_clear_error():
    body = BODY.format('<joint name="j"/>')
    model = collocate.load_model(f"<mujoco><worldbody>{body}</worldbody></mujoco>")
    with pytest.raises(ModelError, match="expected 1 values per state"):
        model.inverse_dynamics([0.0, 0.0], [0.0, 0.0], [0.0, 0.0])


def test_malformed_coupling_spline_names_the_numeric_element(tmp_path):
    inner = '<joint name="a" type="hinge"/><body name="c"><joint name="b" type="slide"/>' \
            '<inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/></body>'
    extra = ('<equality><joint joint1="b" joint2="a" polycoef="0 1 0 0 0"/></equality>'
             '<custom><numeric name="collocate_coupling_b" data="0 1 2 3"/></custom>')
    with pytest.raises(ModelError, match=r"bad_model\.xml.*collocate_coupling_b.*5 \+ 5"):
        collocate.load_model(_write(tmp_path, inner, extra))
