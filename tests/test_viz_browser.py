"""The offline 3-D views, as a student's browser shows them (headless Chromium).

A page is opened, its screenshot taken, and the robot looked for where the page's own
camera projects it: the housings' red at the modules, the floor's grey under them. The
same check on the same view without the robot fails, so an empty scene cannot pass.
"""

import numpy as np
import pytest

from seasnake_edu.description import snake
from seasnake_edu.kinematics import SnakeKinematics
from seasnake_edu.viz import OfflineViewer, snake_html

from .browser import screenshot
from .page_camera import camera_of, floor_grey, near, project, robot_red

SIZE = (480, 320)


def _robot_shown(img, html, module_centres, ground):
    """Red where the modules project, floor grey under them: (shown, why not)."""
    position, target = camera_of(html)
    pix = project(module_centres, position, target, *SIZE)
    inside = (pix[:, 0] >= 0) & (pix[:, 0] < SIZE[0]) & (pix[:, 1] >= 0) & (pix[:, 1] < SIZE[1])
    if not inside.all():
        return False, f"{(~inside).sum()} module(s) project outside the view"
    red = near(robot_red(img), pix, radius=3)
    if red.mean() < 0.9:
        return False, f"red found at only {red.sum()} of {len(red)} modules' projections"
    floor = np.c_[module_centres[:, :2], np.full(len(module_centres), ground)]
    under = near(floor_grey(img) | robot_red(img), project(floor, position, target, *SIZE), 2)
    if under.mean() < 0.9:
        return False, f"no floor under {(~under).sum()} of {len(under)} modules"
    return True, ""


@pytest.fixture(scope="module")
def pose():
    q = 0.5 * np.sin(0.9 * np.arange(8))
    frames = SnakeKinematics(snake(8)).body_frames(q)
    return frames, frames[:, :3, 3].min(axis=0)[2] - 0.0255


def test_the_lab_view_shows_the_snake_on_its_floor(tmp_path, pose):
    frames, ground = pose
    html = snake_html(frames)
    page = tmp_path / "snake.html"
    page.write_text(html)
    img = screenshot(page, tmp_path / "snake.png", SIZE)
    shown, why = _robot_shown(img, html, frames[:, :3, 3], ground)
    assert shown, why
    # the camera is framed on the snake: the red spans a good part of the picture's width
    cols = np.nonzero(robot_red(img).any(axis=0))[0]
    assert np.ptp(cols) > 0.4 * SIZE[0], f"the snake spans {np.ptp(cols)} of {SIZE[0]} pixels"
    # ... and the floor is under it, to the bottom of the picture (no sky below the robot)
    assert floor_grey(img[-10:, SIZE[0] // 3 : 2 * SIZE[0] // 3]).mean() > 0.6


def test_an_empty_scene_fails_the_check(tmp_path, pose):
    frames, ground = pose
    viewer = OfflineViewer()  # the same camera and floor, no robot
    viewer.frame(np.concatenate([frames[:, :3, 3], np.zeros((1, 3))]), ground=ground)
    html = viewer.html()
    page = tmp_path / "empty.html"
    page.write_text(html)
    img = screenshot(page, tmp_path / "empty.png", SIZE)
    shown, why = _robot_shown(img, html, frames[:, :3, 3], ground)
    assert not shown and "red found at only 0" in why, why
    assert floor_grey(img).mean() > 0.3, "the floor is drawn"
