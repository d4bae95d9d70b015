"""HTML-report benchmark (issue 9): building the report of the default scenario.

Ours: `parallel_robots.report.build_report` on the result of the embedded default scenario
(10 s at 1 kHz, 10 001 samples; 200 animation frames, time plots decimated to 2000 points per
line, 36³ workspace grid).  Baseline measured in the same run: `run_scenario` of that
scenario, i.e. the rest of what ``parallel-robots simulate`` does, so the ratio says how much
of the main job the report costs.  The page size and the animation's bytes per frame are
reported with the row (issue 9: "state size measured").

A second row (issue 17): the vibration section alone (`report.html.section_vibration`: modal analysis, the
mode-shape animation of 6 modes × 16 frames and the two Bode plots of 200 frequencies) of
``examples/isolation_hexapod.toml`` with its ``[flexibility]`` table, against the whole default report above
(measured in the same run), with the section's bytes.
"""

from __future__ import annotations

REPORT_REPEATS = 5


class ReportBenchmarks:
    def bench_report(self) -> None:
        from parallel_robots.control.scenario import run_scenario, scenario_from_dict, scenario_robot
        from parallel_robots.report import animation_figure, build_report, figure_size

        scn = scenario_from_dict({}, source="<embedded default>")
        res, settings = run_scenario(scn)
        robot = scenario_robot(scn)
        if res.status.name != "COMPLETED":
            raise RuntimeError(f"default scenario stopped early: {res.message}")

        def run():
            return build_report(robot, res, settings=settings)

        rep = run()
        if rep.sections != ("robot", "analysis", "workspace", "orientation", "maps", "vibration", "motion",
                            "simulation") or \
                rep.animation_frames != 200:
            raise RuntimeError(f"unexpected report: sections {rep.sections}, {rep.animation_frames} frames")
        per_frame = (figure_size(animation_figure(robot, res, max_frames=200))
                     - figure_size(animation_figure(robot, res, max_frames=100))) / 100
        base = self._time_reps(lambda: run_scenario(scn), REPORT_REPEATS)
        st = self._time_reps(run, REPORT_REPEATS)
        self._row(name="REPORT build_report, default scenario (200 frames)", key="report_default", stats=st, n=1,
                  poses_per_call=1, baseline=base, baseline_name="run_scenario of the same scenario",
                  baseline_n=1, baseline_poses_per_call=1,
                  checks={"page_bytes": rep.sizes["total"], "plotly_js_bytes": rep.sizes["plotly.js"],
                          "animation_bytes": rep.sizes["figure:animation"], "bytes_per_frame": per_frame},
                  table="dynamics")
        self._bench_vibration_section(st)

    def _bench_vibration_section(self, report_stats) -> None:
        from pathlib import Path

        import parallel_robots as pr
        from parallel_robots.report.html import build_report, section_vibration
        from parallel_robots.vibration import load_flexibility

        src = Path(__file__).resolve().parents[1] / "examples" / "isolation_hexapod.toml"
        robot, flex = pr.load_robot(src), load_flexibility(src, 6)

        def run():
            return build_report(robot, sections=(section_vibration,), flexibility=flex)

        rep = run()
        if rep.sections != ("vibration",) or "figure:modes" not in rep.sizes:
            raise RuntimeError(f"unexpected vibration section: {rep.sections}, {sorted(rep.sizes)}")
        st = self._time_reps(run, REPORT_REPEATS)
        self._row(name="REPORT vibration section, isolation hexapod (6 modes, 2 Bode plots)", key="report_vibration",
                  stats=st, n=1, poses_per_call=1, baseline=report_stats,
                  baseline_name="build_report of the default scenario (above)", baseline_n=1,
                  baseline_poses_per_call=1,
                  checks={"modes_bytes": rep.sizes["figure:modes"], "compliance_bytes": rep.sizes["figure:compliance"],
                          "plant_bytes": rep.sizes["figure:strut-plant"],
                          "section_bytes": rep.sizes["total"] - rep.sizes["plotly.js"]},
                  table="dynamics")
