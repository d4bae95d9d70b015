"""Reports and drawings: the offline HTML report, plotly figures, matplotlib drawings and animations.

- `build_report` / `write_report`: one self-contained HTML file (plotly.js inlined, no
  network) with the robot, the analysis at home, workspace slices, performance maps, the
  simulation plots and an interactive 3D animation; sections are pluggable
  (`DEFAULT_SECTIONS`, `Section`, `ReportContext`).
- `draw_robot`: the robot at a pose on a matplotlib 3D axes; `animate`: a motion to GIF
  (Pillow) or MP4 (ffmpeg).
- `robot_figure`, `animation_figure`, `time_series_figure`, `workspace_slice_figure`,
  `orientation_workspace_figure`, `workspace_maps_figure` (of `workspace.workspace_maps`):
  the plotly figures on their own.
- `vibration_html`, `vibration_figures` (`report.modes`): the vibration section of any family
  with a strut flexibility: modes table, animated mode shapes, compliance and strut-plant Bode plots.
- `robot_points`, `frame_indices`: the shared geometry and frame decimation.
- `display_unit`: m/mm/µm or rad/mrad/µrad picked from the data's magnitude (every plot).

The CLI: ``parallel-robots report [ROBOT.toml] [SCENARIO.toml] -o report.html``; ``simulate``
writes ``report.html`` next to its other outputs.  See ``docs/report.md``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import attach

if TYPE_CHECKING:  # the names below are imported on first use (issue 15: `_lazy`)
    from .drawing import ANIMATION_WRITERS, DEFAULT_GIF_FRAMES, animate, draw_robot
    from .figures import (
        DEFAULT_MAX_FRAMES,
        DEFAULT_MAX_POINTS,
        animation_figure,
        decimate,
        figure_size,
        orientation_workspace_figure,
        robot_figure,
        time_series_figure,
        workspace_maps_figure,
        workspace_slice_figure,
    )
    from .geometry import RobotPoints, frame_indices, motion_samples, polygon_order, robot_points
    from .html import (
        DEFAULT_SECTIONS,
        FORCE_METRICS,
        MAP_FORCE_DIRECTION,
        MEASURED_WRENCH,
        PLOTLY_CONFIG,
        Report,
        ReportContext,
        Section,
        build_report,
        write_report,
    )
    from .modes import vibration_figures, vibration_html
    from .units import display_unit

__all__ = [
    "build_report",
    "write_report",
    "Report",
    "ReportContext",
    "Section",
    "DEFAULT_SECTIONS",
    "FORCE_METRICS",
    "MEASURED_WRENCH",
    "MAP_FORCE_DIRECTION",
    "PLOTLY_CONFIG",
    "draw_robot",
    "animate",
    "ANIMATION_WRITERS",
    "DEFAULT_GIF_FRAMES",
    "DEFAULT_MAX_FRAMES",
    "DEFAULT_MAX_POINTS",
    "robot_figure",
    "animation_figure",
    "time_series_figure",
    "workspace_slice_figure",
    "orientation_workspace_figure",
    "workspace_maps_figure",
    "decimate",
    "figure_size",
    "robot_points",
    "RobotPoints",
    "polygon_order",
    "frame_indices",
    "motion_samples",
    "display_unit",
    "vibration_html",
    "vibration_figures",
]

_LAZY = {
    "ANIMATION_WRITERS": ".drawing", "DEFAULT_GIF_FRAMES": ".drawing", "animate": ".drawing",
    "draw_robot": ".drawing",
    "DEFAULT_MAX_FRAMES": ".figures", "DEFAULT_MAX_POINTS": ".figures", "animation_figure": ".figures",
    "decimate": ".figures", "figure_size": ".figures", "orientation_workspace_figure": ".figures",
    "robot_figure": ".figures", "time_series_figure": ".figures", "workspace_maps_figure": ".figures",
    "workspace_slice_figure": ".figures",
    "RobotPoints": ".geometry", "frame_indices": ".geometry", "motion_samples": ".geometry",
    "polygon_order": ".geometry", "robot_points": ".geometry",
    "DEFAULT_SECTIONS": ".html", "FORCE_METRICS": ".html", "MAP_FORCE_DIRECTION": ".html",
    "MEASURED_WRENCH": ".html", "PLOTLY_CONFIG": ".html", "Report": ".html", "ReportContext": ".html",
    "Section": ".html", "build_report": ".html", "write_report": ".html",
    "display_unit": ".units",
    "vibration_html": ".modes", "vibration_figures": ".modes",
}
__getattr__, __dir__ = attach(__name__, _LAZY, ())
