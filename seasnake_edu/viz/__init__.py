"""Views of the robot: meshcat scenes, self-contained HTML animations, matplotlib figures.

A live viewer (``live_viewer()``) starts meshcat's server on the loopback interface, stopped
when the process that started it ends; everything else works offline:
:class:`OfflineViewer` records a scene and writes it as one HTML page, with the camera aimed
at the robot and a floor under it (:mod:`.framing`).

Examples
--------
>>> from seasnake_edu.viz import OfflineViewer
>>> viewer = OfflineViewer()          # no server, no network: records the scene
>>> html = viewer.html()              # a self-contained page with meshcat's viewer inlined
"""

from .body_frames import show_snake, snake_html, snake_viewer
from .frame_sets import draw_frames, frames_side_by_side, input_frames_of
from .live import MeshcatServer, live_viewer
from .meshcat_html import OfflineViewer
from .meshcat_scene import animation_html
from .plots import plot_run
from .scene import RobotScene

__all__ = [
    "MeshcatServer",
    "OfflineViewer",
    "RobotScene",
    "animation_html",
    "draw_frames",
    "frames_side_by_side",
    "input_frames_of",
    "live_viewer",
    "plot_run",
    "show_snake",
    "snake_html",
    "snake_viewer",
]
