"""The calibration report: residuals before and after, the identifiability report, the summary (issue 18).

`write_report(result, folder, ...)` writes `REPORT_FILES` into a folder (the CLI's locked output
folder): ``residuals.csv`` (per measurement: label, line, used, the residual norm and the tool-pose
position and orientation errors before and after), ``residuals.png`` (those errors before and
after, per measurement, log scale), ``singular_values.png`` (the spectrum of the whitened scaled
identification Jacobian with the rank threshold), ``identifiability.txt`` (what can and cannot be
identified, the indices O1–O5, the identified corrections with σ) and ``summary.json`` (last).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

__all__ = ["REPORT_FILES", "write_report", "identifiability_text"]

REPORT_FILES = ("residuals.csv", "residuals.png", "singular_values.png", "identifiability.txt", "summary.json")


def identifiability_text(result) -> str:
    """The identifiability report of a `CalibrationResult` as plain text."""
    pm = result.parameters
    obs = result.observability
    lines = [f"calibration of '{getattr(pm.mechanism.model, 'name', '')}' ({pm.mechanism.architecture}), "
             f"{result.method} method: {result.status}", result.message, "",
             f"free parameters: {len(obs.names)} of {pm.size}; identifiable directions (rank): {obs.rank}"]
    if obs.no_effect:
        lines.append("parameters with no effect on these measurements: " + ", ".join(obs.no_effect))
    for j, c in enumerate(obs.combinations, 1):
        terms = " ".join(f"{v:+.3f}·{p}" for p, v in zip(c["parameters"], c["coefficients"], strict=True))
        lines.append(f"redundant combination {j}: {terms}")
    if not obs.redundant:
        lines.append("every free parameter is identifiable from these measurements")
    idx = obs.indices
    lines += ["", "observability of the whitened scaled identification Jacobian (Sun & Hollerbach 2008):",
              "  " + ", ".join(f"{k} = {idx[k]:.4g}" for k in ("O1", "O2", "O3", "O4", "O5")),
              f"  condition number = {idx['condition']:.4g}"]
    if result.dropped:
        lines += ["", f"measurements dropped as outliers ({len(result.dropped)}):"]
        lines += [f"  {d.label} (line {d.line}): squared Mahalanobis distance {d.distance2:.4g} > {d.threshold:.4g}"
                  for d in result.dropped]
    if result.converged:
        lines += ["", f"{'parameter':<12} {'nominal':>14} {'identified':>14} {'correction':>12} {'σ':>10}  unit"]
        for i in np.flatnonzero(pm.free):
            lines.append(f"{pm.names[i]:<12} {pm.nominal[i]:>14.9f} {result.theta[i]:>14.9f} "
                         f"{result.correction[i]:>12.3e} {result.std[i]:>10.2e}  {pm.units[i]}")
    return "\n".join(lines) + "\n"


def _csv(result, path):
    e0 = np.linalg.norm(result.residuals_before, axis=1)
    e1 = np.linalg.norm(result.residuals_after, axis=1)
    unit = "joint" if result.method == "inverse" else "pose"
    labels = result.labels
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["label", "line", "used", f"residual_before_{unit}", f"residual_after_{unit}",
                    "position_error_before_m", "position_error_after_m", "rotation_error_before_rad",
                    "rotation_error_after_rad"])
        for k in range(result.used.size):
            w.writerow([labels[k], int(result.lines[k]), int(result.used[k]), repr(float(e0[k])), repr(float(e1[k])),
                        repr(float(result.pose_error_before[k, 0])), repr(float(result.pose_error_after[k, 0])),
                        repr(float(result.pose_error_before[k, 1])), repr(float(result.pose_error_after[k, 1]))])
    return path


def _plots(result, folder: Path, rank_tol: float):
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    k = np.arange(1, result.used.size + 1)
    rows = 2 if result.parameters.mechanism.pose_space.has_rotation else 1
    fig = Figure(figsize=(9, 3.2 * rows), layout="constrained")
    axes = fig.subplots(rows, 1, squeeze=False)[:, 0]
    floor = 1e-16
    for ax, col, what in zip(axes, (0, 1), ("position error (m)", "orientation error (rad)"), strict=False):
        b = np.maximum(result.pose_error_before[:, col], floor)
        a = np.maximum(result.pose_error_after[:, col], floor)
        ax.semilogy(k, b, "o-", ms=3, label="before (nominal model)")
        ax.semilogy(k, a, "s-", ms=3, label="after (calibrated)")
        drop = ~result.used
        if drop.any():
            ax.semilogy(k[drop], b[drop], "rx", ms=9, label="dropped (outlier)")
        ax.set_ylabel(what)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    axes[-1].set_xlabel("measurement")
    fig.suptitle(f"tool-pose error at the measurements, {result.method} method ({result.status})")
    fig.savefig(folder / "residuals.png", dpi=110)
    s = result.observability.singular_values
    fig = Figure(figsize=(7, 3.5), layout="constrained")
    ax = fig.subplots()
    if s.size:
        ax.semilogy(np.arange(1, s.size + 1), np.maximum(s, floor * max(float(s[0]), 1.0)), "o")
        ax.axhline(rank_tol * float(s[0]), color="r", ls="--", label=f"rank threshold ({rank_tol:g} σ₁)")
        ax.legend(fontsize=8)
    ax.set_xlabel("index")
    ax.set_ylabel("singular value")
    ax.set_title("whitened scaled identification Jacobian")
    ax.grid(True, which="both", alpha=0.3)
    fig.savefig(folder / "singular_values.png", dpi=110)
    return [folder / "residuals.png", folder / "singular_values.png"]


def write_report(result, folder, *, extra: dict | None = None, rank_tol: float = 1e-9) -> list[Path]:
    """Write `REPORT_FILES` of a `CalibrationResult` into ``folder``; ``summary.json`` last (with ``extra``)."""
    folder = Path(folder)
    paths = [_csv(result, folder / "residuals.csv")]
    paths += _plots(result, folder, rank_tol)
    t = folder / "identifiability.txt"
    t.write_text(identifiability_text(result), encoding="utf-8")
    paths.append(t)
    data = result.summary()
    if extra:
        data.update(extra)
    s = folder / "summary.json"
    s.write_text(json.dumps(_finite(data), indent=2, allow_nan=False) + "\n", encoding="utf-8")
    return paths + [s]


def _finite(x):
    """NaN/inf → None, recursively (JSON has no NaN)."""
    if isinstance(x, float):
        return x if np.isfinite(x) else None
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_finite(v) for v in x]
    return x
