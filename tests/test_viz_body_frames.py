"""The snake drawn from body frames: the page carries the viewer and places each module."""

import base64
import re

import numpy as np
import pytest
import umsgpack

from seasnake_edu.description import snake
from seasnake_edu.kinematics import SnakeKinematics
from seasnake_edu.viz import show_snake, snake_html, snake_viewer


def _decoded(html):
    block = html[html.index("var commands = [") :]
    block = block[: block.index("];")]
    return [
        umsgpack.unpackb(base64.b64decode(b)) for b in re.findall(r'"([A-Za-z0-9+/=]+)"', block)
    ]


def test_static_view_places_each_module_on_its_body_frame():
    q = np.random.default_rng(3).uniform(-1, 1, 5)
    frames = SnakeKinematics(snake(5)).body_frames(q)
    html = snake_html(frames)
    assert "MeshCat.Viewer" in html and len(html) > 500_000  # the viewer script is embedded
    poses = {
        c["path"]: np.array(c["matrix"]).reshape(4, 4).T
        for c in _decoded(html)
        if c["type"] == "set_transform"
    }
    for i, B in enumerate(frames):
        M = poses[f"/meshcat/snake/SA{i + 1:02d}"]
        # the module's cylinder runs along the body x axis (meshcat cylinders run along y) ...
        assert abs(M[:3, 1] @ B[:3, 0]) == pytest.approx(1.0)
        # ... centred between the input face (0.0273 ahead) and the output face (0.0366 behind)
        centre = B[:3, 3] + B[:3, 0] * (0.0273 - 0.0366) / 2
        np.testing.assert_allclose(M[:3, 3], centre, atol=1e-12)


def test_sequence_is_animated_with_one_track_per_module():
    q = 0.5 * np.sin(np.linspace(0, 2 * np.pi, 8)[:, None] + np.arange(4))
    frames = SnakeKinematics(snake(4)).body_frames(q)
    html = snake_viewer(frames, fps=10).html()
    (anim,) = [c for c in _decoded(html) if c["type"] == "set_animation"]
    assert anim["type"] == "set_animation"
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    modules = [f"SA{i:02d}" for i in range(1, 5)]
    # each module's housing and its body frame's triad move; the head moves with the frames
    assert sorted(clips) == sorted(
        ["/meshcat/snake/head"]
        + [f"/meshcat/snake/{m}" for m in modules]
        + [f"/meshcat/frames/{m}" for m in modules]
    )
    track = next(t for t in clips["/meshcat/snake/SA03"]["tracks"] if t["name"] == ".position")
    assert len(track["keys"]) == 8 and clips["/meshcat/snake/SA03"]["fps"] == 10
    triad = next(t for t in clips["/meshcat/frames/SA03"]["tracks"] if t["name"] == ".position")
    np.testing.assert_allclose([k["value"] for k in triad["keys"]], frames[:, 2, :3, 3], atol=1e-6)


def test_bad_frames_are_refused_and_display_is_an_iframe():
    with pytest.raises(ValueError, match=r"\(N, 4, 4\)"):
        snake_html(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="finite"):
        snake_html(np.full((2, 4, 4), np.nan))
    assert "<iframe srcdoc=" in show_snake(np.tile(np.eye(4), (2, 1, 1))).data


def test_the_chassis_and_the_head_follow_the_frames_given():
    from seasnake_edu.description.transforms import rot_z, trans

    q = 0.4 * np.sin(np.linspace(0, 2 * np.pi, 5)[:, None] + np.arange(4))
    frames = SnakeKinematics(snake(4)).body_frames(q)
    chassis = np.array([trans(0.1 * t, 0, 0) @ rot_z(0.2 * t) for t in range(5)])
    moved = np.einsum("ij,tnjk->tnik", trans(0.5, 0.2, 0), frames)  # no longer in the head frame
    (anim,) = [
        c for c in _decoded(snake_html(moved, chassis=chassis)) if c["type"] == "set_animation"
    ]
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    track = next(t for t in clips["/meshcat/frames/chassis"]["tracks"] if t["name"] == ".position")
    np.testing.assert_allclose([k["value"] for k in track["keys"]], chassis[:, :3, 3], atol=1e-6)
    # the head is drawn in line with module 1: its cylinder's centre ahead of joint 1
    head = next(t for t in clips["/meshcat/snake/head"]["tracks"] if t["name"] == ".position")
    ahead = np.einsum("tij,tj->ti", moved[:, 0, :3, :3], [[1.0, 0, 0]] * 5)
    centres = np.array([k["value"] for k in head["keys"]])
    along = np.einsum("ti,ti->t", centres - moved[:, 0, :3, 3], ahead)
    assert (along > 0.0273).all()
    with pytest.raises(ValueError, match="chassis must have shape"):
        snake_html(frames, chassis=np.eye(3))
    with pytest.raises(ValueError, match="head must have shape"):
        snake_html(frames, head=np.zeros((2, 4, 4)))
