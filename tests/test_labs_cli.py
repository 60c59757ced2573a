"""The `labs build` and `grade` commands: arguments, outputs, errors."""

from pathlib import Path

import pytest

from seasnake_edu.cli import main

ROOT = Path(__file__).resolve().parents[1]


def test_labs_build_writes_everything_asked_for(tmp_path, capsys):
    code = main(
        [
            "labs",
            "build",
            "--no-check",
            "--masters",
            str(ROOT / "solutions"),
            "--labs",
            str(tmp_path / "labs"),
            "--graders",
            str(tmp_path / "graders"),
            "--solutions",
            str(tmp_path / "solved"),
        ]
    )
    assert code == 0
    out = capsys.readouterr().out
    assert f"built {len(list((ROOT / 'solutions').glob('lab*.py')))} labs" in out
    for lab in ("lab01_kinematics", "lab02_virtual_chassis"):
        assert (tmp_path / "labs" / f"{lab}.ipynb").read_text() == (
            ROOT / "labs" / f"{lab}.ipynb"
        ).read_text()
        assert (tmp_path / "graders" / lab / "grader.json").is_file()
        assert (tmp_path / "graders" / f"{lab}_gradescope.zip").is_file()
        assert (tmp_path / "solved" / f"{lab}_solution.ipynb").is_file()


def test_labs_without_an_action_shows_help(capsys):
    assert main(["labs"]) == 2
    assert "build" in capsys.readouterr().out


def test_grade_reports_bad_arguments(tmp_path, capsys):
    nb = tmp_path / "a.ipynb"
    nb.write_text("{}")
    assert (
        main(
            [
                "grade",
                "lab99_nothing",
                str(nb),
                "--out",
                str(tmp_path / "o"),
                "--masters",
                str(ROOT / "solutions"),
            ]
        )
        == 2
    )
    assert "neither a grader bundle folder nor a lab master" in capsys.readouterr().err
    assert (
        main(
            [
                "grade",
                "lab01_kinematics",
                str(tmp_path / "missing.ipynb"),
                "--out",
                str(tmp_path / "o"),
            ]
        )
        == 2
    )
    assert "does not exist" in capsys.readouterr().err
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["grade", "lab01_kinematics", str(empty), "--out", str(tmp_path / "o")]) == 2
    assert "no notebooks" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["grade", "lab01_kinematics", str(nb)])  # --out is required
