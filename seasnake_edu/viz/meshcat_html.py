"""A meshcat viewer that needs no server: it records the scene and writes it as one HTML file.

meshcat's own ``Visualizer.static_html()`` asks its ZMQ server for the scene,
so it needs a server process. :class:`OfflineViewer` instead hands meshcat's
``Visualizer`` a window object that keeps the packed commands; the page it
writes inlines meshcat's viewer script and replays them, so it opens offline
in any browser (and in a notebook through :meth:`OfflineViewer.show`).
"""

from __future__ import annotations

import base64
import html as html_lib
from pathlib import Path

_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>{viewer_js}</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var commands = [{commands}];
// Decoded and replayed at once, in order: no fetch, so the scene is complete when the page
// has loaded (a browser, a notebook's iframe or a headless screenshot all see the same).
function bytesOf(b64) {{
  const text = atob(b64);
  const bytes = new Uint8Array(text.length);
  for (let i = 0; i < text.length; i++) bytes[i] = text.charCodeAt(i);
  return bytes;
}}
for (const c of commands) {{
  viewer.handle_command_bytearray(bytesOf(c));
}}
document.body.setAttribute("data-commands-replayed", String(commands.length));
</script>
</body>
</html>
"""


class _RecordingWindow:
    """Takes the place of meshcat's ``ViewerWindow``: keeps each command, sends nothing."""

    def __init__(self):
        self.commands: list[bytes] = []
        self.web_url = None

    def send(self, command):
        import umsgpack

        self.commands.append(umsgpack.packb(command.lower()))

    def close(self):
        pass


class OfflineViewer:
    """meshcat's ``Visualizer`` API, recorded to a self-contained HTML page.

    Index it like a meshcat ``Visualizer`` (``viewer["robot/head"].set_object(...)``,
    ``set_transform``, ``set_animation``, ``delete``), then :meth:`save` or
    :meth:`html`.
    """

    def __init__(self, title: str = "seasnake_edu"):
        import meshcat

        self._window = _RecordingWindow()
        self.visualizer = meshcat.Visualizer(window=self._window)
        self.title = title

    def __getitem__(self, path):
        return self.visualizer[path]

    def set_camera(self, position, target=(0.0, 0.0, 0.0)):
        """Put the default camera at ``position`` (world x, y, z; z up), looking at ``target``.

        See :func:`seasnake_edu.viz.framing.set_camera` (the scene is shifted so that the
        orbit controls turn about the target).
        """
        from .framing import set_camera

        set_camera(self.visualizer, position, target)

    def frame(self, points, ground: float | None = 0.0, **camera):
        """Aim the camera at ``points`` and lay a floor under them at z = ``ground``.

        See :func:`seasnake_edu.viz.framing.frame_view`; returns the camera's position and
        target.
        """
        from .framing import frame_view

        return frame_view(self.visualizer, points, ground=ground, **camera)

    @property
    def n_commands(self) -> int:
        return len(self._window.commands)

    def html(self) -> str:
        """The page: meshcat's viewer script inlined, then every recorded command."""
        import meshcat

        viewer_js = (Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js").read_text()
        commands = ",\n".join(
            f'"{base64.b64encode(c).decode("ascii")}"' for c in self._window.commands
        )
        return _PAGE.format(
            title=html_lib.escape(self.title), viewer_js=viewer_js, commands=commands
        )

    def save(self, path) -> Path:
        """Write the page to ``path`` (parent folders are created) and return the path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(self.html(), encoding="utf-8")
        return path

    def show(self, height: int = 400):
        """Display the page inline in a Jupyter notebook (an iframe with the page as srcdoc)."""
        from IPython.display import HTML

        doc = html_lib.escape(self.html(), quote=True)
        # wrapped in a div: IPython warns about bare iframes in HTML output
        return HTML(
            f'<div style="width:100%; height:{height}px"><iframe srcdoc="{doc}" '
            'style="width:100%; height:100%; border:none"></iframe></div>'
        )
