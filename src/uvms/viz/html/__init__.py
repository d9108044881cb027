"""Interactive 3-D replays in one self-contained HTML file (three.js, inlined; no server).

- :func:`save_html_replay`: one run (``uvms run --html``, ``Result.save(html=True)``).
- :func:`save_html_comparison`: several methods' runs side by side, ghosted, on one timeline
  (``uvms compare --html``).
- :class:`SceneExtras` (:class:`Obstacle`, :class:`CameraCone`): the seabed, obstacles and the
  camera's view cone, drawn when given; :func:`scene_extras_from_mission` reads them from a
  mission.

See docs/replay.md.
"""

from uvms.viz.html.document import REPLAY_FILE, render_html, save_html_comparison, save_html_replay
from uvms.viz.html.extras import CameraCone, Obstacle, SceneExtras, scene_extras_from_mission
from uvms.viz.html.payload import replay_payload

__all__ = [
    "REPLAY_FILE",
    "CameraCone",
    "Obstacle",
    "SceneExtras",
    "render_html",
    "replay_payload",
    "save_html_comparison",
    "save_html_replay",
    "scene_extras_from_mission",
]
