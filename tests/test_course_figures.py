"""The lecture notes' figures: the command draws them all, and every image link resolves."""

import re
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from seasnake_edu.cli import main
from seasnake_edu.viz.course_figures import FIGURES, input_frames

ROOT = Path(__file__).resolve().parents[1]
NOTES = ROOT / "course" / "notes"


def test_the_command_draws_every_figure_the_notes_commit(tmp_path, capsys):
    assert main(["course", "figures", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    for name in FIGURES:
        drawn, committed = tmp_path / f"{name}.png", NOTES / "figures" / f"{name}.png"
        assert str(drawn) in out
        img = np.asarray(Image.open(drawn).convert("L"), dtype=float)
        assert img.std() > 10, f"{name}.png is blank"
        assert committed.exists(), f"{name}.png is not committed: run seasnake-edu course figures"
        assert Image.open(committed).size == Image.open(drawn).size, f"{name}.png is stale"
    assert main(["course", "figures", str(tmp_path), "--only", "nope"]) == 2
    assert "unknown figure" in capsys.readouterr().err


def test_every_image_link_of_the_notes_resolves():
    links = []
    for note in sorted(NOTES.glob("*.md")):
        for target in re.findall(r"!\[[^\]]*\]\(([^)\s]+)\)", note.read_text()):
            links.append((note.name, target))
            assert (note.parent / target).is_file(), f"{note.name} links to missing {target}"
    linked = {Path(t).stem for _, t in links}
    assert linked >= set(FIGURES), f"figures no note shows: {sorted(set(FIGURES) - linked)}"


def test_input_frames_follow_the_frame_convention(rng):
    from seasnake_edu.description import snake
    from seasnake_edu.kinematics import SnakeKinematics

    q = rng.uniform(-1, 1, 5)
    B = SnakeKinematics(snake(5)).body_frames(q)
    I = input_frames(B)
    for i in range(5):  # B_i = I_i · Trans(−0.0273, 0, 0) · Rot_y(θ_i)
        c, s = np.cos(q[i]), np.sin(q[i])
        step = np.array([[c, 0, s, -0.0273], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1]])
        np.testing.assert_allclose(I[i] @ step, B[i], atol=1e-9)


@pytest.mark.parametrize("name", ["sea_model"])
def test_a_figure_shows_the_library_numbers(name):
    fig = FIGURES[name]()
    text = " ".join(t.get_text() for ax in fig.axes for t in ax.texts) + fig.axes[0].get_title()
    assert "12 N·m/rad" in text and "349:1" in text  # the spring constant and the gear ratio
    assert "0.0183" in text  # N² J_m = 349² · 1.5e-7 kg·m²
