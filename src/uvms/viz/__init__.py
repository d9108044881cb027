"""Figures and animations of simulation results (headless: Agg, no pyplot state).

- :func:`save_mission_figures` / :func:`mission_figures`: the paper's Figs. 3-6 for a run
  (and :func:`figure_margins`, ``fig7_margins.png``, when the mission has inequality tasks).
- :func:`compare_figure`: task-error norms of several runs (e.g. one per priority method).
- :func:`save_replay` / :func:`save_snapshot`: an animated GIF / a PNG of the 3-D scene.
"""

from uvms.viz.figures import (
    FIGURE_FILES,
    MARGINS_FILE,
    compare_figure,
    figure_margins,
    mission_figures,
    save_mission_figures,
)
from uvms.viz.replay import save_replay, save_snapshot, scene_figure

__all__ = [
    "FIGURE_FILES",
    "MARGINS_FILE",
    "compare_figure",
    "figure_margins",
    "mission_figures",
    "save_mission_figures",
    "save_replay",
    "save_snapshot",
    "scene_figure",
]
