"""Frames drawn as triads, and two forward kinematics of a snake side by side."""

import base64
import re

import numpy as np
import pytest
import umsgpack

from seasnake_edu.description import snake
from seasnake_edu.description.transforms import rot_x, trans
from seasnake_edu.kinematics import SnakeKinematics
from seasnake_edu.viz import OfflineViewer
from seasnake_edu.viz.frame_sets import (
    BODY_TRIAD,
    INPUT_TRIAD,
    draw_frames,
    frames_side_by_side,
    input_frames_of,
)


def _commands(viewer):
    html = viewer.html()
    block = html[html.index("var commands = [") :]
    block = block[: block.index("];")]
    return [
        umsgpack.unpackb(base64.b64decode(b)) for b in re.findall(r'"([A-Za-z0-9+/=]+)"', block)
    ]


def _poses(commands):
    return {
        c["path"]: np.array(c["matrix"]).reshape(4, 4).T
        for c in commands
        if c["type"] == "set_transform"
    }


def _rod_lengths(commands, prefix):
    """Length of each axis rod drawn under ``prefix`` (meshcat cylinders: 'height')."""
    out = {}
    for c in commands:
        if c["type"] == "set_object" and c["path"].startswith(prefix):
            (geometry,) = c["object"]["geometries"]
            out[c["path"][len(prefix) :]] = geometry["height"]
    return out


def test_draw_frames_puts_a_triad_at_every_frame_moved_by_the_pose(rng):
    frames = SnakeKinematics(snake(3)).body_frames(rng.uniform(-1, 1, 3))
    shift = trans(0.1, 0.2, -0.3)
    viewer = OfflineViewer()
    draw_frames(viewer, frames, path="mine/B", scale=0.07, pose=shift)
    commands = _commands(viewer)
    poses = _poses(commands)
    for k, T in enumerate(frames):
        np.testing.assert_allclose(poses[f"/meshcat/mine/B/{k}"], shift @ T, atol=1e-12)
        rods = _rod_lengths(commands, f"/meshcat/mine/B/{k}/")
        assert rods == {"x": 0.07, "y": 0.07, "z": 0.07}
    with pytest.raises(ValueError, match=r"\(N, 4, 4\)"):
        draw_frames(viewer, np.eye(4))
    with pytest.raises(ValueError, match="pose"):
        draw_frames(viewer, frames, pose=np.eye(3))


def test_input_frames_follow_the_next_modules_rule():
    # I_{i+1} = B_i Trans(-0.0366) Rot_x(pi/2), a rule input_frames_of does not use
    q = np.array([0.5, -0.3, 0.9, 0.2, -0.7])
    B = SnakeKinematics(snake(5)).body_frames(q)
    I_frames = input_frames_of(B, q)
    np.testing.assert_allclose(I_frames[0], np.eye(4), atol=1e-12)
    for i in range(4):
        np.testing.assert_allclose(
            I_frames[i + 1], B[i] @ trans(-0.0366) @ rot_x(np.pi / 2), atol=1e-12
        )
    with pytest.raises(ValueError, match="one finite angle per frame"):
        input_frames_of(B, q[:3])


def test_versions_stand_side_by_side_with_triads_at_body_and_input_frames():
    q = np.array([0.6, 0.4, -0.5, 0.7])
    B = SnakeKinematics(snake(4)).body_frames(q)
    mine = B.copy()
    mine[:, :3, 3] += 0.01  # a version that differs, to tell the two apart
    inputs = input_frames_of(mine, q)
    viewer = frames_side_by_side(
        {"Pinocchio": B, "your FK": mine}, {"your FK": inputs}, spacing=0.4
    )
    commands = _commands(viewer)
    poses = _poses(commands)
    beside = trans(0, 0.4, 0)
    for i in range(4):
        np.testing.assert_allclose(poses[f"/meshcat/Pinocchio/B/{i}"], B[i], atol=1e-12)
        np.testing.assert_allclose(poses[f"/meshcat/your_FK/B/{i}"], beside @ mine[i], atol=1e-12)
        # the housing's axis (meshcat cylinders run along y) lies along the body's x axis
        housing = poses[f"/meshcat/your_FK/modules/SA{i + 1:02d}"]
        assert abs(housing[:3, 1] @ mine[i, :3, 0]) == pytest.approx(1.0)
    assert _rod_lengths(commands, "/meshcat/your_FK/B/0/")["x"] == BODY_TRIAD
    assert _rod_lengths(commands, "/meshcat/your_FK/I/0/")["x"] == INPUT_TRIAD
    np.testing.assert_allclose(poses["/meshcat/your_FK/I/3"], beside @ inputs[3], atol=1e-12)
    assert not any(p.startswith("/meshcat/Pinocchio/I/") for p in poses)  # none were given
    # each head sits in front of its head frame (+x), shifted with its version
    head = poses["/meshcat/your_FK/head"]
    assert head[0, 3] > 0 and head[1, 3] == pytest.approx(0.4) and head[2, 3] == 0


def test_side_by_side_refuses_what_it_cannot_draw():
    B = np.stack([np.eye(4)] * 3)
    for kwargs, match in (
        ({"body_frames": {}}, "empty"),
        ({"body_frames": {"a": B}, "input_frames": {"b": B}}, "have no body_frames"),
        ({"body_frames": {"a": B[0]}}, r"\(N, 4, 4\)"),
        ({"body_frames": {"a": B}, "spacing": float("nan")}, "spacing"),
        ({"body_frames": {"..": B}}, "letter or digit"),
    ):
        with pytest.raises(ValueError, match=match):
            frames_side_by_side(**kwargs)
