"""``seasnake-edu course``: the course's own files, built from the library.

``seasnake-edu course figures DIR`` draws the lecture notes' figures into ``DIR`` (the
notes link to ``course/notes/figures/``). ``seasnake-edu course site DIR`` builds a static
course site: the syllabus as its front page, every lecture note, and every student notebook
run top to bottom and converted with nbconvert (the unanswered questions show the starter
code's ``NotImplementedError``; no solution is ever in the site).
"""

from __future__ import annotations

import argparse
from pathlib import Path


def register(sub):
    p = sub.add_parser(
        "course",
        help="build the course's files: the lecture notes' figures",
        description="Build the course's files from the library.",
    )
    tasks = p.add_subparsers(dest="task", metavar="TASK")
    f = tasks.add_parser(
        "figures",
        help="draw the lecture notes' figures (PNG) into a folder",
        description=(
            "Draw the lecture notes' figures from the library's models (module frames, the "
            "virtual chassis, the SEA model, HEBI's control strategies, the estimator's data "
            "flow, gait shapes) and save them as PNGs. The notes link to "
            "course/notes/figures/."
        ),
    )
    f.add_argument("dir", type=Path, help="folder to write into, e.g. course/notes/figures")
    f.add_argument(
        "--only", nargs="+", metavar="NAME", help="draw only these figures (default: all)"
    )
    f.set_defaults(func=run_figures)
    site = tasks.add_parser(
        "site",
        help="build a static course site (HTML) from the syllabus, the notes and the labs",
        description=(
            "Write a static HTML site: the syllabus as index.html, each lecture note (with its "
            "figures) and each student notebook, executed (errors of unanswered questions "
            "kept) and converted with nbconvert. Open DIR/index.html in a browser."
        ),
    )
    site.add_argument("dir", type=Path, help="folder to write the site into")
    site.add_argument(
        "--course", type=Path, default=Path("course"), help="the course folder (default course)"
    )
    site.add_argument(
        "--labs", type=Path, default=Path("labs"), help="student notebooks (default labs)"
    )
    site.add_argument(
        "--no-execute",
        dest="execute",
        action="store_false",
        help="convert the notebooks as stored, without running them",
    )
    site.add_argument(
        "--timeout", type=int, default=600, help="seconds a notebook cell may run (default 600)"
    )
    site.set_defaults(func=run_site)
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])


def run_figures(args: argparse.Namespace) -> int:
    from ..viz.course_figures import write_figures

    for path in write_figures(args.dir, names=args.only):
        print(f"wrote {path}")
    return 0


_PAGE = """<!DOCTYPE html>
<html lang="en">
<head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ font-family: system-ui, sans-serif; max-width: 56rem; margin: 2rem auto;
       padding: 0 1rem; line-height: 1.5; color: #1d1d1d; }}
nav {{ border-bottom: 1px solid #ccc; padding-bottom: .5rem; margin-bottom: 1.5rem; }}
nav a {{ margin-right: 1rem; }}
table {{ border-collapse: collapse; margin: 1rem 0; }}
td, th {{ border: 1px solid #ccc; padding: .25rem .5rem; vertical-align: top; }}
code, pre {{ background: #f4f4f4; }}
pre {{ padding: .5rem; overflow-x: auto; }}
img {{ max-width: 100%; }}
</style>
</head>
<body>
<nav>{nav}</nav>
{body}
</body>
</html>
"""


def _markdown():
    from markdown_it import MarkdownIt

    return MarkdownIt("commonmark", {"html": False}).enable("table")


def _local_links(html: str, mapping: dict) -> str:
    """Rewrite links to the course's Markdown files and notebooks to their pages."""
    import re

    def fix(match):
        target = match.group(2)
        name = target.rsplit("/", 1)[-1]
        return f'{match.group(1)}"{mapping.get(name, target)}"'

    return re.sub(r'(href=)"([^"#:]+)"', fix, html)


def build_site(out, course=Path("course"), labs=Path("labs"), execute=True, timeout=600):
    """Write the course site into ``out``; returns the pages written (index first).

    Parameters
    ----------
    out : path
        Folder of the site (created; existing pages are overwritten).
    course, labs : path
        The course folder (``syllabus.md``, ``notes/*.md``, ``notes/figures/``) and the
        folder of student notebooks (``*.ipynb``).
    execute : bool
        Run each notebook top to bottom first (errors kept in the page, each cell
        limited to ``timeout`` seconds).
    """
    import html as html_lib
    import shutil

    import nbformat
    from nbconvert import HTMLExporter

    out, course, labs = Path(out), Path(course), Path(labs)
    syllabus = course / "syllabus.md"
    if not syllabus.is_file():
        raise FileNotFoundError(f"no syllabus at {syllabus}")
    notes = sorted((course / "notes").glob("*.md"))
    notebooks = sorted(labs.glob("*.ipynb"))
    (out / "notes").mkdir(parents=True, exist_ok=True)
    (out / "labs").mkdir(parents=True, exist_ok=True)
    figures = course / "notes" / "figures"
    if figures.is_dir():
        shutil.copytree(figures, out / "notes" / "figures", dirs_exist_ok=True)
    mapping = {"syllabus.md": "index.html"}
    mapping.update({n.name: f"notes/{n.stem}.html" for n in notes})
    mapping.update({b.name: f"labs/{b.stem}.html" for b in notebooks})

    def nav(prefix):
        links = [f'<a href="{prefix}index.html">Syllabus</a>']
        links += [f'<a href="{prefix}notes/{n.stem}.html">Note {n.stem[:2]}</a>' for n in notes]
        links += [f'<a href="{prefix}labs/{b.stem}.html">Lab {b.stem[3:5]}</a>' for b in notebooks]
        return " ".join(links)

    md = _markdown()
    written = []

    def page(path, title, body, prefix):
        relative = {k: prefix + v for k, v in mapping.items()}
        text = _PAGE.format(
            title=html_lib.escape(title), nav=nav(prefix), body=_local_links(body, relative)
        )
        path.write_text(text, encoding="utf-8")
        written.append(path)

    page(out / "index.html", "Syllabus", md.render(syllabus.read_text(encoding="utf-8")), "")
    for n in notes:
        text = n.read_text(encoding="utf-8")
        title = text.splitlines()[0].lstrip("# ").strip() if text else n.stem
        page(out / "notes" / f"{n.stem}.html", title, md.render(text), "../")
    exporter = HTMLExporter(template_name="lab")
    for b in notebooks:
        nb = nbformat.read(b, as_version=4)
        if execute:
            from nbclient import NotebookClient

            NotebookClient(
                nb,
                timeout=timeout,
                allow_errors=True,
                kernel_name="python3",
                resources={"metadata": {"path": str(b.parent.resolve())}},
            ).execute()
        body, _ = exporter.from_notebook_node(nb)
        # nbconvert writes a whole page; the course's navigation goes on top of it
        links = nav("../").replace("</a> <a", "</a> · <a")
        style = "padding:.5rem 1rem; border-bottom:1px solid #ccc; font-family:system-ui,sans-serif"
        bar = f'<nav style="{style}">{links}</nav>'
        opening = body.find(">", body.find("<body")) + 1  # just inside <body ...>
        body = body[:opening] + bar + body[opening:]
        path = out / "labs" / f"{b.stem}.html"
        path.write_text(_local_links(body, {k: "../" + v for k, v in mapping.items()}))
        written.append(path)
    return written


def run_site(args: argparse.Namespace) -> int:
    if args.timeout <= 0:
        raise ValueError(f"--timeout must be positive, got {args.timeout}")
    pages = build_site(args.dir, args.course, args.labs, args.execute, args.timeout)
    for path in pages:
        print(f"wrote {path}")
    print(f"open {pages[0]} in a browser")
    return 0
