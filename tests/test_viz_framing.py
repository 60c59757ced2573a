"""The camera is aimed at the robot and fits it; the floor lies under it; triads point right."""

import numpy as np
import pytest

from seasnake_edu.viz import OfflineViewer
from seasnake_edu.viz.framing import FIT_ASPECT, add_ground, camera_for, set_camera
from seasnake_edu.viz.triads import draw_triad

from .page_camera import camera_of, commands, project

W, H = int(300 * FIT_ASPECT), 300


@pytest.mark.parametrize("heading", [0.0, 0.7, 2.0])
def test_every_point_is_in_view_and_the_view_is_filled(rng, heading):
    c, s = np.cos(heading), np.sin(heading)
    body = np.c_[np.linspace(0, 1.2, 30), 0.1 * np.sin(np.linspace(0, 6, 30)), np.zeros(30)]
    points = body @ np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]]) + [3.0, -2.0, 0.03]
    position, target = camera_for(points)
    np.testing.assert_allclose(target, (points.min(0) + points.max(0)) / 2)
    pix = project(points, position, target, W, H)
    assert (pix[:, 0] > 0).all() and (pix[:, 0] < W).all()
    assert (pix[:, 1] > 0).all() and (pix[:, 1] < H).all()
    # fitted, not merely in view: the body spans most of the picture's width
    assert np.ptp(pix[:, 0]) > 0.6 * W
    assert position[2] > target[2], "the camera looks down on the robot"


def test_bad_points_are_refused():
    with pytest.raises(ValueError, match=r"\(\.\.\., 3\)"):
        camera_for(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="finite"):
        camera_for([[0, 0, np.nan]])
    with pytest.raises(ValueError, match="elevation"):
        camera_for([[0, 0, 0]], elevation_deg=90)
    with pytest.raises(ValueError, match="differ"):
        set_camera(OfflineViewer(), (1, 1, 1), (1, 1, 1))


def test_the_page_camera_is_where_it_was_put():
    viewer = OfflineViewer()
    set_camera(viewer.visualizer, (2.0, -1.0, 0.8), (1.0, 0.5, 0.1))
    position, target = camera_of(viewer.html())
    np.testing.assert_allclose(position, (2.0, -1.0, 0.8))
    np.testing.assert_allclose(target, (1.0, 0.5, 0.1))


def test_the_floor_covers_the_points_and_hides_meshcats_grid():
    viewer = OfflineViewer()
    points = np.array([[-0.93, 0.12, 0.2], [0.41, -0.33, 0.0]])
    x0, x1, y0, y1 = add_ground(viewer, points, height=-0.02, border=0.3)
    assert x0 <= -1.23 and x1 >= 0.71 and y0 <= -0.63 and y1 >= 0.42
    assert x1 - x0 < 1.34 + 0.6 + 0.4  # whole 0.2 m pairs of squares, no more
    cmds = commands(viewer.html())
    floor = [c for c in cmds if c["path"] == "/meshcat/ground"]
    pose = np.array(floor[-1]["matrix"]).reshape(4, 4).T
    assert pose[2, 3] < -0.02 and pose[2, 3] > -0.03  # its top face at the height asked
    box = floor[0]["object"]["geometries"][0]
    assert (box["width"], box["height"]) == pytest.approx((x1 - x0, y1 - y0))
    hidden = {c["path"] for c in cmds if c["type"] == "set_property" and c["value"] is False}
    assert hidden == {"/Grid", "/Axes"}


def test_triad_rods_run_along_their_axes():
    viewer = OfflineViewer()
    draw_triad(viewer["f"], scale=0.1)
    poses = {
        c["path"][-1]: np.array(c["matrix"]).reshape(4, 4).T
        for c in commands(viewer.html())
        if c["type"] == "set_transform"
    }
    for k, axis in enumerate("xyz"):  # a meshcat cylinder runs along its own y
        np.testing.assert_allclose(poses[axis][:3, 1], np.eye(3)[k], atol=1e-12)
        np.testing.assert_allclose(poses[axis][:3, 3], 0.05 * np.eye(3)[k], atol=1e-12)
    with pytest.raises(ValueError, match="scale"):
        draw_triad(viewer["g"], scale=0)
