"""``seasnake-edu demo``: runs, prints the distance, writes the animation and the figure;
the animation, opened in a browser, shows the snake on the floor where its camera looks."""

import contextlib
import io
import re

import numpy as np
import pytest

from seasnake_edu.cli import main

from .browser import screenshot
from .page_camera import camera_of, commands, floor_grey, project, robot_red


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo") / "out"
    text = io.StringIO()
    with contextlib.redirect_stdout(text):
        code = main(["demo", "--seconds", "3", "--modules", "8", "--out", str(out)])
    return code, text.getvalue(), out


def test_demo_writes_the_animation_and_the_figure(demo):
    code, text, out = demo
    assert code == 0, text
    assert "t =   1.0 s" in text, "progress is printed"
    m = re.search(r"distance travelled: ([0-9.]+) m", text)
    assert m and float(m.group(1)) > 0.05, text
    html, png = out / "demo.html", out / "demo.png"
    assert html.stat().st_size > 100_000 and "MeshCat.Viewer" in html.read_text()
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert str(html) in text and str(png) in text


def _link_tracks(html):
    """Every link's positions over the animation, (F * L, 3), from the page's own tracks."""
    (anim,) = [c for c in commands(html) if c["type"] == "set_animation"]
    points = []
    for a in anim["animations"]:
        if a["path"].count("/") == 3:  # /meshcat/robot/<link>
            track = next(t for t in a["clip"]["tracks"] if t["name"] == ".position")
            points += [k["value"] for k in track["keys"]]
    return np.array(points)


def test_the_animation_shows_the_snake_where_the_camera_looks(demo, tmp_path):
    _, _, out = demo
    html = (out / "demo.html").read_text()
    size = (480, 320)
    img = screenshot(out / "demo.html", tmp_path / "demo.png", size, wait_ms=2000)
    red = robot_red(img)
    assert red.mean() > 0.004, f"only {red.sum()} pixels of the housings' red: no snake in view"
    position, target = camera_of(html)
    links = _link_tracks(html)
    # the camera aims at the run: its target is the middle of the links' motion
    np.testing.assert_allclose(target[:2], (links.min(0) + links.max(0))[:2] / 2, atol=0.1)
    pix = project(links, position, target, *size)
    assert (pix >= 0).all() and (pix[:, 0] < size[0]).all() and (pix[:, 1] < size[1]).all()
    # every red pixel lies where the links' motion projects (with a housing's width around it)
    rows, cols = np.nonzero(red)
    lo, hi = pix.min(axis=0) - 40, pix.max(axis=0) + 40
    inside = (cols >= lo[0]) & (cols <= hi[0]) & (rows >= lo[1]) & (rows <= hi[1])
    assert inside.mean() > 0.99, "red outside the projection of the robot's motion"
    # the floor lies under the snake, to the bottom of the picture
    below = img[int(min(pix[:, 1].max() + 15, size[1] - 5)) :, size[0] // 3 : 2 * size[0] // 3]
    assert floor_grey(below).mean() > 0.6, "no floor under the snake"


def test_demo_refuses_bad_options(tmp_path, capsys):
    assert main(["demo", "--gait", "moonwalk", "--out", str(tmp_path)]) == 2
    assert "unknown gait" in capsys.readouterr().err
    assert main(["demo", "--seconds", "-1", "--out", str(tmp_path)]) == 2
    assert main(["demo", "--modules", "1", "--out", str(tmp_path)]) == 2


def test_the_other_variants_write_their_figures(tmp_path, capsys):
    out = tmp_path / "variants"
    assert main(["demo", "bench", "--seconds", "0.2", "--out", str(out)]) == 0
    assert main(["demo", "gaits", "--seconds", "0.3", "--modules", "4", "--out", str(out)]) == 0
    args = ["demo", "estimator", "--seconds", "0.6", "--modules", "4", "--out", str(out)]
    assert main(args) == 0
    text = capsys.readouterr().out
    for name in ("bench_step.png", "bench_stalls.png", "gaits.png", "estimator.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
        assert name in text
    assert "overshoot" in text and "lateral amplitude" in text and "while silent" in text
    assert main(["demo", "estimator", "--seconds", "0", "--out", str(out)]) == 2
