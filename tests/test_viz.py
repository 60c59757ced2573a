import base64
import re

import numpy as np
import pytest

from seasnake_edu.description import snake
from seasnake_edu.kinematics import SnakeKinematics
from seasnake_edu.viz import OfflineViewer, RobotScene, animation_html


def _decoded_commands(html):
    import umsgpack

    block = html[html.index("var commands = [") :]
    block = block[: block.index("];")]
    blobs = re.findall(r'"([A-Za-z0-9+/=]+)"', block)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def test_offline_page_inlines_the_viewer_and_replays_every_command():
    viewer = OfflineViewer(title="t")
    RobotScene(viewer, snake(3))
    html = viewer.html()
    assert "MeshCat.Viewer" in html and "handle_command_bytearray" in html
    assert "http://" not in html.split("<script>")[0]  # nothing fetched from a server
    commands = _decoded_commands(html)
    assert len(commands) == viewer.n_commands
    assert {c["type"] for c in commands} >= {"set_object", "set_transform"}


def test_scene_places_links_at_their_forward_kinematics(rng):
    robot = snake(5)
    kin = SnakeKinematics(robot)
    q = rng.uniform(-1, 1, 5)
    viewer = OfflineViewer()
    scene = RobotScene(viewer, robot, frames=False)
    scene.set_pose(kin.frames(q))
    placed = {}
    for c in _decoded_commands(viewer.html()):
        if c["type"] == "set_transform" and c["path"].count("/") == 3:  # /meshcat/robot/<link>
            placed[c["path"].rsplit("/", 1)[1]] = np.array(c["matrix"]).reshape(4, 4).T
    for name in robot.module_names:
        np.testing.assert_allclose(placed[name], kin.frame(q, name), atol=1e-6)


def test_saved_page_is_written(tmp_path):
    path = OfflineViewer().save(tmp_path / "sub" / "page.html")
    assert path.exists() and path.stat().st_size > 100_000


def test_shapes_writes_the_animation_and_the_figure(tmp_path, capsys):
    from seasnake_edu.cli import main

    assert (
        main(
            ["shapes", "--seconds", "0.5", "--fps", "10", "--modules", "6", "--out", str(tmp_path)]
        )
        == 0
    )
    out = capsys.readouterr().out
    html, png = tmp_path / "snake_sidewinding.html", tmp_path / "snake_sidewinding.png"
    assert str(html) in out and str(png) in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    commands = _decoded_commands(html.read_text())
    anims = [c for c in commands if c["type"] == "set_animation"]
    assert len(anims) == 1, "both copies must move in one animation"
    assert len(anims[0]["animations"]) >= 2 * 8  # two copies of 8 links at least


def test_shapes_rejects_an_unknown_gait(tmp_path, capsys):
    from seasnake_edu.cli import main

    assert main(["shapes", "--gait", "moonwalk", "--out", str(tmp_path)]) == 2
    assert "known gaits" in capsys.readouterr().err


@pytest.mark.parametrize("flag", ["--seconds", "--fps"])
def test_shapes_rejects_non_positive_times(tmp_path, flag, capsys):
    from seasnake_edu.cli import main

    assert main(["shapes", flag, "0", "--out", str(tmp_path)]) == 2
    assert "positive" in capsys.readouterr().err


@pytest.fixture
def animated():
    from seasnake_edu.description.transforms import rot_x, rot_z, trans

    robot = snake(3)
    n_links = len(robot.links)
    times = np.linspace(0, 1, 11)

    # Every link its own frame (position and attitude differ per link and per frame), so a
    # link given another link's motion shows.
    def pose(t, i):
        return trans(0.1 * t + 0.2 * i, 0.03 * i, 0.01 * i**2) @ rot_z(t + 0.4 * i) @ rot_x(0.3 * i)

    frames = np.array([[pose(t, i) for i in range(n_links)] for t in times])
    chassis = np.array([trans(0, 0.1 * t, 0) @ rot_x(-t) for t in times])
    html = animation_html(robot, times, frames, extra={"virtual_chassis": chassis})
    return robot, times, frames, chassis, html


def _matrix_from_js_quaternion(q):
    """Rotation matrix of three.js's quaternion order x, y, z, w."""
    x, y, z, w = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _track_frames(clip):
    """(F, 4, 4) poses and the key times (s) of one meshcat animation clip."""
    tracks = {t["name"]: t["keys"] for t in clip["tracks"]}
    pos, quat = tracks[".position"], tracks[".quaternion"]
    assert [k["time"] for k in pos] == [k["time"] for k in quat]
    poses = np.tile(np.eye(4), (len(pos), 1, 1))
    poses[:, :3, 3] = [k["value"] for k in pos]
    poses[:, :3, :3] = [_matrix_from_js_quaternion(k["value"]) for k in quat]
    return poses, np.array([k["time"] for k in pos]) / clip["fps"]


def test_animation_page_is_self_contained(animated):
    *_, html = animated
    assert html.startswith("<!DOCTYPE html>")
    assert not re.search(r"<script[^>]+src=", html), "no external scripts"


def test_animation_holds_every_housing_and_moves_the_links(animated):
    robot, times, frames, chassis, html = animated
    cmds = _decoded_commands(html)
    housings = [c for c in cmds if c["type"] == "set_object" and "/geom" in c["path"]]
    assert len(housings) == sum(len(link.geoms) for link in robot.links)
    geometry = housings[0]["object"]["geometries"][0]
    assert geometry["type"] == "CylinderGeometry"
    assert geometry["radiusTop"] == pytest.approx(0.0255)
    (anim,) = [c for c in cmds if c["type"] == "set_animation"]
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    assert len(clips) == len(robot.links) + 1  # every link and the chassis triad
    placed = {
        c["path"]: np.array(c["matrix"]).reshape(4, 4).T
        for c in cmds
        if c["type"] == "set_transform"
    }
    for i, link in enumerate(robot.links):  # each link's track carries its own frames
        poses, key_times = _track_frames(clips[f"/meshcat/robot/{link.name}"])
        np.testing.assert_allclose(poses, frames[:, i], atol=1e-9, err_msg=link.name)
        np.testing.assert_allclose(key_times, times, atol=1e-12)
        np.testing.assert_allclose(placed[f"/meshcat/robot/{link.name}"], frames[0, i], atol=1e-9)
    poses, _ = _track_frames(clips["/meshcat/robot_virtual_chassis"])
    np.testing.assert_allclose(poses, chassis, atol=1e-9)


def test_animation_refuses_bad_frames():
    robot = snake(2)
    with pytest.raises(ValueError, match="link_frames"):
        animation_html(robot, [0.0], np.zeros((1, 2, 4, 4)))
    with pytest.raises(ValueError, match="same length"):
        animation_html(robot, [0.0, 1.0], np.tile(np.eye(4), (1, len(robot.links), 1, 1)))
