"""The hebi-py style API classes against hebi-py 2.15's own objects."""

import math

import hebi
import numpy as np
import pytest

import seasnake_edu.sim as sim
from seasnake_edu.sim.command import COMMAND_FIELDS


def _array_fields(obj):
    out = {}
    for name in dir(obj):
        if name.startswith("_"):
            continue
        try:
            value = getattr(obj, name)
        except Exception:  # some hebi getters need hardware
            continue
        if isinstance(value, np.ndarray):
            out[name] = (value.dtype, value.shape)
    return out


def test_feedback_fields_match_hebi_py():
    n = 3
    ours = _array_fields(sim.GroupFeedback(n))
    theirs = _array_fields(hebi.util.create_imitation_group(n).get_next_feedback())
    assert set(theirs) <= set(ours), f"missing: {sorted(set(theirs) - set(ours))}"
    for name, (dtype, shape) in theirs.items():
        assert ours[name] == (dtype, shape), f"{name}: ours {ours[name]}, hebi-py {(dtype, shape)}"


def test_command_fields_match_hebi_py():
    n = 4
    ours = _array_fields(sim.GroupCommand(n))
    theirs = _array_fields(hebi.GroupCommand(n))
    extra = {"pwm"}  # DirectPWM duty cycle, not in hebi-py 2.15
    for name in set(ours) - extra:
        assert name in theirs, f"{name} is not a hebi-py GroupCommand field"
        assert ours[name] == theirs[name], f"{name}: ours {ours[name]}, hebi-py {theirs[name]}"
    from seasnake_edu.actuator import GAIN_FIELDS

    for loop in ("position", "velocity", "effort"):
        for gain in GAIN_FIELDS:
            assert f"{loop}_{gain}" in ours and f"{loop}_{gain}" in theirs


def test_info_fields_exist_in_hebi_py():
    props = {n for n in dir(hebi.GroupInfo) if not n.startswith("_")}
    assert set(sim.INFO_FIELDS) <= props


def test_feedback_is_read_only():
    fbk = sim.GroupFeedback(2)
    with pytest.raises(AttributeError):
        fbk.position = [1.0, 2.0]
    fbk.position[0] = 1.0  # a copy, as hebi-py's: the feedback keeps its value
    assert fbk.position[0] == 0.0
    fbk.write(position=[1.0, 2.0])
    np.testing.assert_array_equal(fbk.get_position(), [1.0, 2.0])
    with pytest.raises(ValueError, match="shape"):
        fbk.write(position=[1.0, 2.0, 3.0], velocity=[0.0, 0.0])
    np.testing.assert_array_equal(fbk.position, [1.0, 2.0])  # nothing written on error


def test_command_broadcast_dtypes_and_unset_reads_nan():
    cmd = sim.GroupCommand(3)
    assert np.isnan(cmd.position).all() and not cmd.is_set("position").any()
    cmd.position = 0.5
    cmd.velocity = [1, 2, 3]
    cmd.position_d_on_error = [True, False, True]
    cmd.control_strategy = "Strategy3"
    assert cmd.position.dtype == np.float64 and cmd.velocity.dtype == np.float32
    np.testing.assert_array_equal(cmd.position, [0.5] * 3)
    np.testing.assert_array_equal(cmd.control_strategy, [3, 3, 3])
    cmd.position = [0.1, math.nan, 0.2]
    np.testing.assert_array_equal(cmd.is_set("position"), [True, False, True])
    cmd.position = None
    assert not cmd.is_set("position").any()
    cmd.clear()
    assert not any(cmd.is_set(f).any() for f in COMMAND_FIELDS)


@pytest.mark.parametrize(
    "field, value, error, message",
    [
        ("position", [1.0, 2.0], ValueError, "needs 3 values"),
        ("velocity", [1.0, 2.0, 3.0, 4.0], ValueError, "needs 3 values"),
        ("position", "up", TypeError, "numeric"),
        ("effort", [math.inf, 0, 0], ValueError, "finite"),
        ("velocity", 1e40, ValueError, "range of float32"),
        ("position_kp", -1.0, ValueError, r"\[0, inf\]"),
        ("velocity_target_lowpass", 1.5, ValueError, r"\[0, 1\]"),
        ("control_strategy", "Strategy9", ValueError, "not a control strategy"),
        ("control_strategy", 7, ValueError, "0-4"),
        ("pwm", 1.5, ValueError, "duty cycle"),
        ("spring_constant", -3.0, ValueError, "positive"),
    ],
)
def test_command_rejects_bad_values_and_keeps_the_old_one(field, value, error, message):
    cmd = sim.GroupCommand(3)
    before = np.array(getattr(cmd, field))
    with pytest.raises(error, match=message):
        setattr(cmd, field, value)
    np.testing.assert_array_equal(getattr(cmd, field), before)


def test_command_rejects_unknown_fields_and_bad_sizes():
    cmd = sim.GroupCommand(2)
    with pytest.raises(AttributeError):
        cmd.positon = 1.0  # typo
    with pytest.raises(ValueError):
        sim.GroupCommand(0)
    with pytest.raises(TypeError):
        sim.GroupCommand(2.5)
    with pytest.raises(TypeError):
        cmd.name = ["a", "b"]  # hebi-py takes a single str


def test_gains_we_write_are_read_by_hebi_py(tmp_path):
    ours = sim.GroupCommand(3)
    ours.control_strategy = [4, 3, 2]
    ours.position_kp = [10.0, 5.0, 1.5]
    ours.velocity_feed_forward = 0.25
    ours.effort_d_on_error = [False, True, False]
    ours.effort_min_output = -1.0
    ours.position_min_target = -math.inf
    path = tmp_path / "gains.xml"
    ours.write_gains(path)
    theirs = hebi.GroupCommand(3)
    theirs.read_gains(str(path))
    np.testing.assert_array_equal(theirs.control_strategy, [4, 3, 2])
    np.testing.assert_allclose(theirs.position_kp, [10.0, 5.0, 1.5])
    np.testing.assert_allclose(theirs.velocity_feed_forward, 0.25)
    np.testing.assert_array_equal(theirs.effort_d_on_error, [False, True, False])
    np.testing.assert_allclose(theirs.effort_min_output, -1.0)
    assert np.isneginf(theirs.position_min_target).all()
    assert np.isnan(theirs.velocity_kp).all()  # not written, not set


def test_gains_hebi_py_writes_are_read_by_us(tmp_path):
    theirs = hebi.GroupCommand(2)
    theirs.control_strategy = 4
    theirs.velocity_kp = [0.1, 0.2]
    theirs.position_d_on_error = [True, False]
    theirs.effort_output_lowpass = 0.15
    path = tmp_path / "hebi.xml"
    theirs.write_gains(str(path))
    ours = sim.GroupCommand(2)
    ours.read_gains(path)
    np.testing.assert_array_equal(ours.control_strategy, [4, 4])
    np.testing.assert_allclose(ours.velocity_kp, [0.1, 0.2])
    np.testing.assert_array_equal(ours.position_d_on_error, [True, False])
    np.testing.assert_allclose(ours.effort_output_lowpass, 0.15, rtol=1e-6)
    assert not ours.is_set("position_kp").any()


@pytest.mark.parametrize(
    "text, message",
    [
        (
            "<group_gains><position><kp>1 2 3</kp></position></group_gains>",
            "3 values for a group of 2",
        ),
        ("<group_gains><position><kp>1 x</kp></position></group_gains>", "not a list of numbers"),
        ("<group_gains><position><kp>1</kp></position>", "does not parse"),
        ("<gains><position><kp>1</kp></position></gains>", "<group_gains> root"),
        ("<group_gains><position><kq>1</kq></position></group_gains>", "unknown gain <kq>"),
        ("<group_gains><torque><kp>1</kp></torque></group_gains>", "unknown element <torque>"),
        ("<group_gains><control_strategy>4.5</control_strategy></group_gains>", "integers"),
        ("<group_gains><position><kp>-1</kp></position></group_gains>", r"\[0, inf\]"),
        (
            "<group_gains><velocity><kp>1</kp><output_lowpass>2</output_lowpass></velocity>"
            "</group_gains>",
            r"\[0, 1\]",
        ),  # fmt: skip
    ],
)
def test_malformed_gains_xml_raises_and_changes_nothing(tmp_path, text, message):
    path = tmp_path / "bad.xml"
    path.write_text(text)
    cmd = sim.GroupCommand(2)
    cmd.velocity_kp = 0.3
    with pytest.raises(ValueError, match=message):
        cmd.read_gains(path)
    np.testing.assert_allclose(cmd.velocity_kp, 0.3, rtol=1e-6)
    assert not cmd.is_set("position_kp").any()


def test_hebi_py_rejects_what_we_reject_on_count(tmp_path):
    """hebi-py also refuses a gains file whose value count does not match the group."""
    path = tmp_path / "three.xml"
    path.write_text("<group_gains><position><kp>1 2 3</kp></position></group_gains>")
    with pytest.raises(Exception):  # noqa: B017  (hebi-py raises its own HEBI_Exception)
        hebi.GroupCommand(2).read_gains(str(path))
    with pytest.raises(ValueError):
        sim.GroupCommand(2).read_gains(path)


def test_missing_gains_file():
    with pytest.raises(FileNotFoundError):
        sim.GroupCommand(1).read_gains("/nonexistent/gains.xml")


def test_copy_gains_from_info_and_hebi_command():
    info = sim.GroupInfo(2, {"position_kp": [3.0, 4.0], "control_strategy": [3, 4]})
    cmd = sim.GroupCommand(2)
    cmd.copy_gains_from(info)
    np.testing.assert_allclose(cmd.position_kp, [3.0, 4.0])
    np.testing.assert_array_equal(cmd.control_strategy, [3, 4])
    theirs = hebi.GroupCommand(2)
    theirs.position_kp = 7.0
    cmd.copy_gains_from(theirs)
    np.testing.assert_allclose(cmd.position_kp, [7.0, 7.0])
    with pytest.raises(ValueError, match="size"):
        cmd.copy_gains_from(hebi.GroupCommand(3))


def test_copies_and_field_names():
    a = sim.GroupCommand(2)
    a.position = [0.1, 0.2]
    a.velocity_kp = 0.3
    b = sim.GroupCommand(2)
    b.copy_from(a)
    np.testing.assert_array_equal(b.position, a.position)
    assert b.is_set("velocity_kp").all() and not b.is_set("effort").any()
    with pytest.raises(ValueError):
        b.copy_from(sim.GroupCommand(3))
    f = sim.GroupFeedback(2)
    f.write(effort=[1.0, 2.0])
    g = sim.GroupFeedback(2)
    g.copy_from(f)
    np.testing.assert_array_equal(g.effort, [1.0, 2.0])
    with pytest.raises(AttributeError):
        f.write(efort=[0, 0])
    with pytest.raises(ValueError, match="no field"):
        sim.GroupInfo(2, {"spring_const": 12.0})
