"""``seasnake-edu course site``: the notes and executed notebooks as pages a browser shows."""

import re
from pathlib import Path

import nbformat

from seasnake_edu.cli import main

from .browser import screenshot

ROOT = Path(__file__).resolve().parents[1]


def _tiny_lab(folder: Path) -> None:
    """A student notebook with an answered cell and an unanswered one (the starter's error)."""
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        nbformat.v4.new_markdown_cell(
            "# Lab 99 — a tiny lab\n\nSee the [syllabus](../course/syllabus.md)."
        ),
        nbformat.v4.new_code_cell("print('answer', 6 * 7)"),
        nbformat.v4.new_code_cell("raise NotImplementedError('YOUR CODE')"),
    ]
    folder.mkdir()
    nbformat.write(nb, folder / "lab99_tiny.ipynb")


def test_the_site_holds_every_note_and_executed_notebook_and_its_links_resolve(tmp_path, capsys):
    _tiny_lab(tmp_path / "labs")
    site = tmp_path / "site"
    code = main(["course", "site", str(site), "--course", str(ROOT / "course"),
                 "--labs", str(tmp_path / "labs"), "--timeout", "60"])  # fmt: skip
    assert code == 0, capsys.readouterr().err
    notes = sorted((ROOT / "course" / "notes").glob("*.md"))
    pages = [site / "index.html", site / "labs" / "lab99_tiny.html"]
    pages += [site / "notes" / f"{n.stem}.html" for n in notes]
    for page in pages:
        assert page.is_file(), page
        for target in re.findall(r'(?:href|src)="([^"#:]+)"', page.read_text()):
            assert (page.parent / target).is_file(), f"{page.name} links to missing {target}"
    lab = (site / "labs" / "lab99_tiny.html").read_text()
    assert "answer 42" in lab and "NotImplementedError" in lab, "the notebook was executed"
    assert 'href="../index.html"' in lab  # its link to the syllabus is the site's front page
    index = (site / "index.html").read_text()
    assert "Lab 1" in index and "lab06_kalman.ipynb" in index  # the syllabus' lab table
    img = screenshot(site / "notes" / "05_state_estimation.html", tmp_path / "note.png", (800, 600))
    dark = img.mean(axis=2) < 100  # text
    assert dark.mean() > 0.01, "the note's page shows no text"
    assert (img.std(axis=2) > 30).any(), "the navigation's coloured links are drawn"
