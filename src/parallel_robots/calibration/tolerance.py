"""Tolerance analysis: the pose error of robots as built, before and after calibration (beyond the book: issue 18).

Manufacturing tolerances perturb the geometric parameters θ = θ₀ + δθ (`parameters.ParameterModel`:
joint centres ᴬaᵢ, ᴮbᵢ, joint offsets δᵢ, optionally the tracker and tool frames; Taghirad §3.3 eq. 13).
A Monte Carlo over δθ, drawn from the per-parameter distributions of a spec file, gives the distribution of
the tool pose error over a set of workspace poses, with the standard first-order (linearised) error model
on the engine's Jacobians:

* **before calibration** — the controller commands the nominal readings r = q(x; θ₀) − δ₀, the robot
  goes to FK(r; θ): eₖ = Sₖ δθ, Sₖ = ∂(ᵂG_T)/∂θ at fixed readings (`identify.pose_sensitivity`, rows
  [δp (m); δω (rad)] in the tracker's frame {W}) at the evaluation pose k;
* **after calibration** — the parameters are identified from noisy measurements at ``poses`` planned
  poses (`planning.plan_poses`) by linear least squares in the whitened scaled problem: with A the
  whitened scaled identification Jacobian at θ₀ (`identify.identification_jacobian`), A⁺ its truncated
  pseudo-inverse (`observability.Observability`: directions below ``rank_tol`` σ₁ are not identified,
  the minimum-norm solution across them) and ν the whitened measurement noise,
  δθ_after = (I − A⁺A) δθ + A⁺ ν, then eₖ = Sₖ δθ_after (the sign of ν follows the engine's residuals:
  e(θ₀) ≈ D ν − A δθ, D = ∂e/∂(noise), one Gauss–Newton step θ̂ = θ₀ − A⁺ e(θ₀)).

The noise ν is drawn per measurement in the engine's own coordinates (`identify.synthetic_measurements`:
position + ε_p in {W}, rotation exp([ε_r]×) R, readings + ε_q), mapped to the residuals by D (central
differences of the engine's residual), so that the linear model and the exact one see the same noise.
``exact`` samples validate the linearisation: perturbed robots, forward kinematics at the evaluation poses
from the nominal readings (before) and from the calibrated model's readings (after), and a real
`calibrate` (min-norm on redundant combinations, no outlier rejection) from those noisy measurements.

The samples run in chunks (``chunk`` samples each, random streams ``SeedSequence(seed, spawn_key=(2, c))``)
on an executor (`parallel_robots.executors`: local, or Dask with a scheduler address); the numbers do not
depend on the executor.

Spec file (`load_tolerance_spec`; every key is checked, unknown keys are errors)::

    name = "hexapod-0.1mm"            # optional
    robot = "robot.toml"              # relative to the spec file; default: the embedded hexapod
    samples = 10000                   # Monte Carlo samples
    seed = 0
    chunk = 500                       # samples per task
    exact = 0                         # samples also computed exactly (validation of the linear model)

    [tolerances]                      # per group: normal (sigma) or uniform (half_width), m or rad
    base_joint = { distribution = "normal", sigma = 1e-4 }        # ᴬaᵢ, every component
    platform_joint = { distribution = "uniform", half_width = 1e-4 }  # ᴮbᵢ
    joint_offset = { distribution = "normal", sigma = 2e-4 }      # δᵢ
    tracker_position = { ... }   tracker_rotation = { ... }       # optional frames (they are then identified)
    tool_position = { ... }      tool_rotation = { ... }
    [tolerances.parameters]           # overrides by parameter name
    "a3.x" = { distribution = "normal", sigma = 5e-4 }

    [measurement]                     # the calibration
    position = 1e-5                   # σ of each measured position coordinate, m
    rotation = 2e-5                   # σ of each orientation component, rad
    joint = 0.0                       # σ of each joint reading, m or rad
    poses = 40                        # planned measurement poses
    method = "inverse"                # or "forward"
    index = "O1"                      # planner criterion, O1..O5
    candidates = 2000                 # planner candidates

    [workspace]                       # evaluation poses: random feasible poses around home
    poses = 1000
    translation = [0.1, 0.1, 0.1]     # half-widths of the box, m (default: the planner's box)
    rotation = [0.1, 0.1, 0.1]        # half-widths of the rotation-vector box, rad

The measurement poses are planned for the limb parameters; frame parameters are identified with them, and
their redundant combinations with the joints (a rigid motion of every base joint against the tracker
frame) are solved at their least change, which moves no tool pose in {W}.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
from pathlib import Path

import numpy as np

from ..exceptions import InvalidInputError
from ..mechanism.pose_space import PoseSpace
from .identify import Noise, identification_jacobian, pose_sensitivity
from .observability import INDICES, observability
from .parameters import FRAME_SLOTS, ParameterModel, parameter_model

__all__ = ["ToleranceSpecError", "ToleranceSpec", "ToleranceResult", "ExactComparison", "load_tolerance_spec",
           "tolerance_spec_from_dict", "tolerance_analysis", "write_tolerance", "TOLERANCE_FILES", "PERCENTILES",
           "GROUPS"]

#: the files `write_tolerance` writes (summary.json, which marks a complete set, last)
TOLERANCE_FILES = ("samples.csv", "per_pose.csv", "histogram.png", "summary.json")
#: percentiles of the per-sample errors in `ToleranceResult.summary`
PERCENTILES = (50, 95, 99)
#: the tolerance groups: name → (frame or None, what selects its parameters)
GROUPS = ("base_joint", "platform_joint", "joint_offset", "tracker_position", "tracker_rotation", "tool_position",
          "tool_rotation")
#: per-sample statistics, in the column order of samples.csv
STATS = ("position_max", "position_rms", "rotation_max", "rotation_rms")
_NONE, _NORMAL, _UNIFORM = 0, 1, 2
_MAX_CELLS = 50_000_000  # samples × workspace poses (the per-pose maps hold 4 float32 per cell: 800 MB)


class ToleranceSpecError(InvalidInputError):
    """A tolerance spec is wrong; the message names the file, the key, what was wrong and what is allowed."""


@dataclasses.dataclass(frozen=True, eq=False)
class ToleranceSpec:
    """A validated tolerance spec (module docstring).

    Attributes
    ----------
    source : str
    name : str
    robot : model of a registered family
    robot_path : str or None
    parameters : ParameterModel
        Limb parameters and the frames that have tolerances; all free.
    kind : ndarray (P,) int
        0 no tolerance, 1 normal, 2 uniform.
    width : ndarray (P,)
        σ (normal) or half-width (uniform), m or rad.
    noise : Noise
    poses, candidates : int
    method, index : str
    workspace_poses : int
    workspace_bounds : ndarray (k, 2) or None
        Offsets [lo, hi] from home (m, rad); None = the planner's default box.
    samples, seed, chunk, exact : int
    """

    source: str
    name: str
    robot: object
    robot_path: str | None
    parameters: ParameterModel
    kind: np.ndarray
    width: np.ndarray
    noise: Noise
    poses: int
    candidates: int
    method: str
    index: str
    workspace_poses: int
    workspace_bounds: np.ndarray | None
    samples: int
    seed: int
    chunk: int
    exact: int

    @property
    def std(self) -> np.ndarray:
        """(P,) standard deviation of each parameter error: σ, or half-width/√3 (uniform)."""
        return np.where(self.kind == _UNIFORM, self.width / math.sqrt(3.0), np.where(self.kind == _NORMAL,
                                                                                      self.width, 0.0))

    def tolerances(self) -> list:
        """The non-zero tolerances as JSON rows (name, unit, distribution, sigma or half_width)."""
        pm = self.parameters
        out = []
        for i in np.flatnonzero(self.kind != _NONE):
            d = "normal" if self.kind[i] == _NORMAL else "uniform"
            out.append({"name": pm.names[i], "unit": pm.units[i], "distribution": d,
                        ("sigma" if d == "normal" else "half_width"): float(self.width[i])})
        return out


def load_tolerance_spec(path) -> ToleranceSpec:
    """Read and validate a tolerance SPEC.toml (module docstring; a relative ``robot`` resolves beside it).

    Raises
    ------
    ToleranceSpecError
        A missing or unreadable file, bytes that are not UTF-8, a TOML syntax error, or an invalid spec;
        the message names the file and the key.
    """
    from .._schema import read_toml

    p = Path(path)
    return tolerance_spec_from_dict(read_toml(p, ToleranceSpecError, "tolerance spec"), source=str(p),
                                    base_dir=p.parent)


_TOP = {"name", "robot", "samples", "seed", "chunk", "exact", "tolerances", "measurement", "workspace"}
_MEAS = {"position", "rotation", "joint", "poses", "method", "index", "candidates"}
_WS = {"poses", "translation", "rotation"}


def _group_members(pm: ParameterModel, group: str) -> np.ndarray:
    """Indices of the parameters of a tolerance group in θ."""
    names = pm.names
    if group in ("base_joint", "platform_joint"):
        pre = "a" if group == "base_joint" else "b"
        slots = [s for s, nm in enumerate(pm.hook.slots) if nm.startswith(pre + ".")]
        return np.flatnonzero((pm.limb >= 0) & np.isin(pm.slot, slots))
    if group == "joint_offset":
        return np.flatnonzero((pm.limb >= 0) & (pm.slot == pm.hook.offset_slot))
    frame, part = group.split("_")
    comps = FRAME_SLOTS[:3] if part == "position" else FRAME_SLOTS[3:]
    return np.array([names.index(f"{frame}.{c}") for c in comps], dtype=int)


def tolerance_spec_from_dict(d: dict, *, source: str = "<tolerance spec>", base_dir=None) -> ToleranceSpec:
    """A `ToleranceSpec` from the parsed TOML ``d`` (see `load_tolerance_spec`)."""
    from .._schema import Fields
    from ..model import default_hexapod
    from .planning import MAX_CANDIDATES

    F = Fields(source, ToleranceSpecError)
    F.table(d, "", allowed=_TOP)
    name = F.string(d.get("name", "tolerance"), "name", nonempty=True)
    robot_path = None
    if "robot" in d:
        rp = F.string(d["robot"], "robot", nonempty=True)
        robot_path = str(Path(base_dir or ".") / rp) if not Path(rp).is_absolute() else rp
        from ..model import load_robot

        try:
            robot = load_robot(robot_path)
        except (InvalidInputError, OSError, ValueError) as exc:
            raise F.err("robot", f"cannot use the robot file {robot_path}: {' '.join(str(exc).split())}") from None
    else:
        robot = default_hexapod()
    tol = F.table(d.get("tolerances", {}), "tolerances", allowed=set(GROUPS) | {"parameters"})
    over = F.table(tol.get("parameters", {}), "tolerances.parameters")
    frames = []
    for f in ("tracker", "tool"):
        if any(g.startswith(f + "_") for g in tol) or any(str(k).startswith(f + ".") for k in over):
            frames.append(f)
    prior = None
    if robot_path is not None:  # a calibrated robot file: its offsets and frames are the nominal ones
        from .robotfile import load_calibration

        try:
            prior = load_calibration(robot_path)
        except (InvalidInputError, OSError, ValueError) as exc:
            raise F.err("robot", f"cannot use the robot file {robot_path}: {' '.join(str(exc).split())}") from None
    try:
        pm = parameter_model(robot, frames=frames, tracker=None if prior is None else prior.tracker_frame,
                             tool=None if prior is None else prior.tool_frame,
                             offsets=None if prior is None else prior.joint_offset)
    except InvalidInputError as exc:
        raise F.err("robot", " ".join(str(exc).split())) from None
    L = pm.mechanism.length_scale
    P = pm.size
    kind = np.zeros(P, dtype=int)
    width = np.zeros(P)

    def entry(v, key, unit):
        t = F.table(v, key, allowed={"distribution", "sigma", "half_width"})
        dist = F.string(t.get("distribution", "normal"), f"{key}.distribution", ("normal", "uniform"))
        want = "sigma" if dist == "normal" else "half_width"
        other = "half_width" if dist == "normal" else "sigma"
        if other in t:
            raise F.err(f"{key}.{other}", f"does not apply to a {dist} distribution; give {want}")
        if want not in t:
            raise F.err(key, f"a {dist} tolerance needs {want} ({unit})")
        hi = 0.1 * L if unit == "m" else 0.1
        w = F.number(t[want], f"{key}.{want}", lo=0.0, hi=hi, unit=unit,
                     what=f"a number in [0, {hi:g}] {unit} (the first-order model needs small tolerances)")
        return (_NORMAL if dist == "normal" else _UNIFORM), w

    for g in GROUPS:
        if g not in tol:
            continue
        idx = _group_members(pm, g)
        if idx.size == 0:
            raise F.err(f"tolerances.{g}", f"the {pm.mechanism.architecture} has no such parameters; give them by "
                                           "name in [tolerances.parameters]")
        unit = pm.units[idx[0]]
        k, w = entry(tol[g], f"tolerances.{g}", unit)
        kind[idx], width[idx] = k, w
    for nm, v in over.items():
        if nm not in pm.names:
            raise F.err(f"tolerances.parameters.{nm}", f"unknown parameter; the parameters are "
                                                       f"{', '.join(pm.names[:9])}, ... ({P} in all)")
        i = pm.names.index(nm)
        kind[i], width[i] = entry(v, f"tolerances.parameters.{nm}", pm.units[i])
    kind[width == 0.0] = _NONE
    if not np.any(kind != _NONE):
        raise F.err("tolerances", "no tolerance is given (or all are 0): give at least one group or parameter")

    meas = F.table(d.get("measurement", {}), "measurement", allowed=_MEAS)
    se3 = pm.mechanism.pose_space is PoseSpace.SE3
    sp = F.number(meas.get("position", 1e-5), "measurement.position", lo=0.0, lo_open=True, hi=0.1 * L, unit="m")
    if se3:
        sr = F.number(meas.get("rotation", 2e-5), "measurement.rotation", lo=0.0, lo_open=True, hi=0.1, unit="rad")
    else:
        if "rotation" in meas:
            raise F.err("measurement.rotation", f"the {pm.mechanism.architecture} has no orientation to measure")
        sr = 0.0
    sq = F.number(meas.get("joint", 0.0), "measurement.joint", lo=0.0, hi=0.1, unit="m or rad")
    method = F.string(meas.get("method", "inverse"), "measurement.method", ("inverse", "forward"))
    index = F.string(meas.get("index", "O1"), "measurement.index", INDICES)
    r = pm.n_limbs if method == "inverse" else pm.mechanism.m
    n_limb = pm.n_limb_parameters
    need = math.ceil(n_limb / r)
    poses = F.integer(meas.get("poses", max(40, need)), "measurement.poses", lo=need, hi=10_000,
                      what=f"an integer in [{need}, 10000] (the {n_limb} limb parameters need ≥ {need} poses of {r} "
                           "equations)")
    cand = F.integer(meas.get("candidates", max(2000, poses)), "measurement.candidates", lo=poses,
                     hi=MAX_CANDIDATES, what=f"an integer in [{poses} (measurement.poses), {MAX_CANDIDATES}]")

    ws = F.table(d.get("workspace", {}), "workspace", allowed=_WS)
    wposes = F.integer(ws.get("poses", 1000), "workspace.poses", lo=1, hi=1_000_000)
    bounds = None
    if "translation" in ws or "rotation" in ws:
        from .planning import default_bounds

        bounds = default_bounds(pm.mechanism)
        if "translation" in ws:
            h = F.vector(ws["translation"], "workspace.translation", 3, lo=0.0, unit="m", scalar_ok=True)
            if np.any(h > L):
                raise F.err("workspace.translation", f"half-widths must be ≤ the length scale {L:g} m; got "
                                                     f"{h.tolist()}")
            bounds[:3] = np.column_stack([-h, h])
        if "rotation" in ws:
            if not se3:
                raise F.err("workspace.rotation", f"the {pm.mechanism.architecture} only translates")
            h = F.vector(ws["rotation"], "workspace.rotation", 3, lo=0.0, unit="rad", scalar_ok=True)
            if np.any(h > math.pi / 2):
                raise F.err("workspace.rotation", f"half-widths must be ≤ π/2 rad; got {h.tolist()}")
            bounds[3:] = np.column_stack([-h, h])
    samples = F.integer(d.get("samples", 10_000), "samples", lo=1, hi=10_000_000)
    if samples * wposes > _MAX_CELLS:
        raise F.err("samples", f"samples × workspace.poses = {samples * wposes:.3g} exceeds {_MAX_CELLS:.0e} (the "
                               "per-pose maps would not fit in memory): lower one of them")
    seed = F.integer(d.get("seed", 0), "seed", lo=0, hi=2**63 - 1)
    chunk = F.integer(d.get("chunk", 500), "chunk", lo=1, hi=100_000)
    exact = F.integer(d.get("exact", 0), "exact", lo=0, hi=min(chunk, samples, 1000),
                      what=f"an integer in [0, {min(chunk, samples, 1000)}] (at most chunk and samples)")
    pm = pm.with_free(np.ones(P, dtype=bool))
    kind.setflags(write=False)
    width.setflags(write=False)
    return ToleranceSpec(source, name, robot, robot_path, pm, kind, width, Noise(sp, sr, sq), poses, cand, method,
                         index, wposes, bounds, samples, seed, chunk, exact)


# ----------------------------------------------------------------------------- the linear model
@dataclasses.dataclass(frozen=True, eq=False)
class _Chunks:
    """What a chunk task needs (picklable): the maps of the linear model and the distributions."""

    S2: np.ndarray  # (Nw·r6, P) pose sensitivity, rows pose-major
    T: np.ndarray  # (P, P) δθ → δθ_after (noise-free part)
    N: np.ndarray  # (P, Nq) standard-normal measurement noise → δθ_after
    kind: np.ndarray
    width: np.ndarray
    r6: int
    n_rot: int
    seed: int
    chunk: int
    samples: int


def _draw(task: _Chunks, c: int):
    """δθ (cs, P) and the standard-normal measurement noise z (cs, Nq) of chunk c."""
    cs = min(task.chunk, task.samples - c * task.chunk)
    g = np.random.default_rng(np.random.SeedSequence(task.seed, spawn_key=(2, c)))
    P = task.kind.size
    x = np.zeros((cs, P))
    nrm = task.kind == _NORMAL
    uni = task.kind == _UNIFORM
    if nrm.any():
        x[:, nrm] = g.standard_normal((cs, int(nrm.sum()))) * task.width[nrm]
    if uni.any():
        x[:, uni] = g.uniform(-1.0, 1.0, (cs, int(uni.sum()))) * task.width[uni]
    z = g.standard_normal((cs, task.N.shape[1]))
    return x, z


def _errors(task: _Chunks, dtheta, z):
    """Pose error norms (2, cs, Nw, 2) before/after: [..., 0] position (m), [..., 1] orientation (rad)."""
    after = dtheta @ task.T.T + z @ task.N.T
    cs = dtheta.shape[0]
    E = (np.concatenate([dtheta, after]) @ task.S2.T).reshape(2, cs, -1, task.r6)
    pos = np.sqrt(np.einsum("abki,abki->abk", E[..., :3], E[..., :3]))
    rot = np.sqrt(np.einsum("abki,abki->abk", E[..., 3:], E[..., 3:])) if task.n_rot else np.zeros_like(pos)
    return np.stack([pos, rot], axis=-1)


def _run_chunk(task: _Chunks, c: int):
    """Per-sample statistics (cs, 8) and per-pose errors (cs, Nw, 4) float32 of chunk c."""
    x, z = _draw(task, c)
    e = _errors(task, x, z)  # (2, cs, Nw, 2)
    st = []
    for b in range(2):
        for q in range(2):
            v = e[b, :, :, q]
            st += [v.max(axis=1), np.sqrt(np.mean(v * v, axis=1))]
    per_pose = np.concatenate([e[0], e[1]], axis=-1).astype(np.float32)  # pos_b, rot_b, pos_a, rot_a
    return np.column_stack(st), per_pose


@dataclasses.dataclass(frozen=True, eq=False)
class _Linear:
    task: _Chunks
    S: np.ndarray  # (Nw, r6, P)
    A_s: np.ndarray  # (M, P) whitened scaled identification Jacobian
    Wd: np.ndarray  # (M, Nq) standard-normal noise → whitened residual
    G: np.ndarray  # (P, M) truncated pseudo-inverse (scaled)
    rank: int
    obs: object
    q_coords: int  # noise coordinates per measurement


def _noise_coordinates(pm, noise):
    """Per measurement: the noise coordinates (position 3, rotation 3 on SE(3), joints n if σ_q > 0) and σ."""
    se3 = pm.mechanism.pose_space is PoseSpace.SE3
    sig = [noise.position] * 3 + ([noise.rotation] * 3 if se3 else [])
    if noise.joint > 0:
        sig += [noise.joint] * pm.n_limbs
    return np.array(sig)


def _noisy(pm, ms, sig_z):
    """``ms`` with noise σ·z (N, q) in the engine's coordinates (`synthetic_measurements`)."""
    from ..spatial import so3
    from .identify import MeasurementSet

    se3 = pm.mechanism.pose_space is PoseSpace.SE3
    pos = ms.position + sig_z[:, :3]
    rot = ms.rotation
    k = 3
    if se3:
        rot = so3.exp(sig_z[:, 3:6]) @ ms.rotation
        k = 6
    rd = ms.readings + sig_z[:, k:] if sig_z.shape[1] > k else ms.readings
    return MeasurementSet(np.ascontiguousarray(rd), np.ascontiguousarray(pos),
                          None if rot is None else np.ascontiguousarray(rot), ms.labels, ms.lines)


def _noise_map(pm, ms, method, sig):
    """D diag(σ) (N, r, q): the raw residual per standard-normal noise coordinate, by central differences."""
    from .identify import _residual_only

    N, q = len(ms), sig.size
    cols = []
    for j in range(q):
        h = 1e-3  # in units of σ (1e-8 m for 10 µm): round-off ~1e-16 m / 1e-8 m, truncation ~h² of a smooth map
        zp = np.zeros((N, q))
        zp[:, j] = h * sig[j]
        ep, _, _ = _residual_only(pm, pm.nominal, _noisy(pm, ms, zp), method)
        em, _, _ = _residual_only(pm, pm.nominal, _noisy(pm, ms, -zp), method)
        cols.append((ep - em) / (2.0 * h))
    return np.stack(cols, axis=-1)


def _linear_model(spec: ToleranceSpec, plan, p_w, R_w) -> _Linear:
    pm = spec.parameters
    theta0 = np.array(pm.nominal)
    S = pose_sensitivity(pm, theta0, p_w, R_w)  # (Nw, r6, P)
    ms = plan.measurements()
    kw = {"p_AB": plan.position, "R_AB": plan.rotation} if spec.method == "forward" else {}
    _, A, W = identification_jacobian(pm, theta0, ms, method=spec.method, noise=spec.noise, **kw)
    A_s = np.einsum("kij,kjp->kip", W, A * pm.scale).reshape(-1, pm.size)
    obs = observability(pm, A_s)
    L = obs.rank
    G = obs.V[:, :L] @ (obs.U[:, :L].T / obs.singular_values[:L, None])  # (P, M) scaled
    sig = _noise_coordinates(pm, spec.noise)
    D = _noise_map(pm, ms, spec.method, sig)  # (N, r, q)
    WD = W @ D  # (N, r, q)
    N, r, q = WD.shape
    Wd = np.zeros((N * r, N * q))
    for k in range(N):
        Wd[k * r:(k + 1) * r, k * q:(k + 1) * q] = WD[k]
    sc = np.asarray(pm.scale)
    T = np.eye(pm.size) - sc[:, None] * (G @ A_s) / sc[None, :]
    Nmap = sc[:, None] * (G @ Wd)
    r6 = S.shape[1]
    task = _Chunks(np.ascontiguousarray(S.reshape(-1, pm.size)), T, Nmap, np.asarray(spec.kind),
                   np.asarray(spec.width), r6, r6 - 3, spec.seed, spec.chunk, spec.samples)
    return _Linear(task, S, A_s, Wd, G, L, obs, q)


# ----------------------------------------------------------------------------- exact validation
@dataclasses.dataclass(frozen=True, eq=False)
class ExactComparison:
    """The first ``k`` Monte Carlo samples computed exactly and by the linear model.

    Attributes
    ----------
    exact, linear : ndarray (k, Nw, 4)
        Position (m) and orientation (rad) error norms at every evaluation pose: before (columns 0, 1)
        and after calibration (2, 3).
    status : list of str
        The calibration status of each sample.
    """

    exact: np.ndarray
    linear: np.ndarray
    status: list

    def relative_difference(self) -> dict:
        """max |exact − linear| / max |linear| over samples and poses, per column (JSON-ready; None for a column
        whose exact values all failed, the samples of a failed calibration are left out)."""
        out = {}
        for j, nm in enumerate(("position_before", "rotation_before", "position_after", "rotation_after")):
            ok = np.isfinite(self.exact[..., j])
            den = float(np.max(np.abs(self.linear[..., j][ok]))) if ok.any() else 0.0
            out[nm] = (float(np.max(np.abs(self.exact[..., j][ok] - self.linear[..., j][ok])) / den)
                       if den > 0 else (0.0 if ok.any() else None))
        return out


def _pose_error(pm, theta_true, readings, guess, pos_d, rot_d):
    """(Nw, 2) position / orientation error of the robot θ_true at ``readings`` against the tool pose (pos_d, rot_d)."""
    from ..spatial import so3
    from . import _kernels as K
    from .identify import MeasurementSet, forward_platform, predicted_poses

    ms = MeasurementSet(readings, pos_d, rot_d)
    P, R, st = forward_platform(pm, theta_true, ms, guess=guess)
    if np.any(st != K.FK_OK):
        raise InvalidInputError("exact tolerance analysis: forward kinematics failed at an evaluation pose of a "
                                "perturbed robot (tolerances too large for this workspace)")
    pos, rot = predicted_poses(pm, theta_true, P, R)
    out = np.zeros((readings.shape[0], 2))
    out[:, 0] = np.linalg.norm(pos - pos_d, axis=1)
    if pm.mechanism.pose_space is PoseSpace.SE3:
        out[:, 1] = np.linalg.norm(so3.log(rot @ rot_d.transpose(0, 2, 1)), axis=1)
    return out


def _exact(spec, lin: _Linear, plan, p_w, R_w) -> ExactComparison:
    from .identify import _ik, calibrate, derived_poses, predicted_poses, synthetic_measurements

    pm = spec.parameters
    theta0 = np.array(pm.nominal)
    k = spec.exact
    x, z = _draw(lin.task, 0)
    x, z = x[:k], z[:k]
    lin_e = _errors(lin.task, x, z)  # (2, k, Nw, 2)
    linear = np.concatenate([lin_e[0], lin_e[1]], axis=-1)
    pos_d, rot_d = predicted_poses(pm, theta0, p_w, R_w)
    se3 = pm.mechanism.pose_space is PoseSpace.SE3
    if not se3:
        rot_d = None
    Q0, _ = _ik(pm, theta0, p_w, R_w)
    r0 = Q0 - pm.offsets(theta0)
    sig = _noise_coordinates(pm, spec.noise)
    N = len(plan)
    exact = np.zeros_like(linear)
    status = []
    for s in range(k):
        th = theta0 + x[s]
        exact[s, :, 0:2] = _pose_error(pm, th, r0, (p_w, R_w), pos_d, rot_d)
        ms = synthetic_measurements(pm, th, plan.position, plan.rotation)
        ms = _noisy(pm, ms, sig * z[s].reshape(N, sig.size))
        res = calibrate(pm, ms, method=spec.method, noise=spec.noise, redundancy="min-norm", outlier_alpha=None)
        status.append(str(res.status))
        if not res.converged:
            exact[s, :, 2:4] = np.nan
            continue
        pc, Rc = derived_poses(pm, res.theta, pos_d, rot_d)
        Qc, ok = _ik(pm, res.theta, pc, Rc)
        if not ok.all():
            exact[s, :, 2:4] = np.nan
            continue
        exact[s, :, 2:4] = _pose_error(pm, th, Qc - pm.offsets(res.theta), (p_w, R_w), pos_d, rot_d)
    return ExactComparison(exact, linear, status)


# ----------------------------------------------------------------------------- the analysis
@dataclasses.dataclass(frozen=True, eq=False)
class ToleranceResult:
    """Result record of `tolerance_analysis`.

    Attributes
    ----------
    spec : ToleranceSpec
    plan : planning.PosePlan
        The measurement poses of the calibration.
    position, rotation : ndarray (Nw, 3), (Nw, 3, 3)
        The evaluation poses (O_B in {A}, m; ᴬR_B).
    samples : ndarray (Ns, 8)
        Per sample, over the evaluation poses: max and RMS position error (m), max and RMS orientation error
        (rad) before calibration, then the same after (columns `STATS` × before/after).
    per_pose_p95 : ndarray (Nw, 4)
        95th percentile over the samples at each evaluation pose: position (m) and orientation (rad) before,
        then after.
    predicted_rms : dict
        The linear model's RMS errors from the covariances, no sampling: √(mean over poses of tr(Sₖ Σ Sₖᵀ)),
        Σ the parameter-error covariance before (the tolerances) and after (the identification).
    identified_rank : int
        Identifiable directions of the calibration (of P parameters).
    exact : ExactComparison or None
    """

    spec: ToleranceSpec
    plan: object
    position: np.ndarray
    rotation: np.ndarray
    samples: np.ndarray
    per_pose_p95: np.ndarray
    predicted_rms: dict
    identified_rank: int
    exact: ExactComparison | None

    def column(self, stat: str, when: str) -> np.ndarray:
        """Per-sample statistic ``stat`` (one of `STATS`) ``when`` = "before" or "after", (Ns,)."""
        return self.samples[:, STATS.index(stat) + (0 if when == "before" else 4)]

    def summary(self) -> dict:
        """JSON-ready summary: percentiles of every per-sample statistic before and after, the ratios, the
        linear prediction, the calibration plan and the exact validation."""
        sp = self.spec
        stats = {}
        for when in ("before", "after"):
            stats[when] = {}
            for st in STATS:
                v = self.column(st, when)
                stats[when][st] = {"mean": float(np.mean(v)), **{f"p{q}": float(np.percentile(v, q))
                                                                 for q in PERCENTILES}}
        ratio = {st: (stats["before"][st]["p95"] / stats["after"][st]["p95"]
                      if stats["after"][st]["p95"] > 0 else None) for st in STATS}
        pm = sp.parameters
        return {
            "name": sp.name, "spec": sp.source, "robot": sp.robot_path or "<embedded default hexapod>",
            "architecture": pm.mechanism.architecture, "samples": sp.samples, "seed": sp.seed,
            "workspace_poses": int(self.position.shape[0]),
            "units": {"position": "m", "rotation": "rad"},
            "tolerances": sp.tolerances(), "parameters": pm.size, "identified_rank": self.identified_rank,
            "measurement": {"noise": dataclasses.asdict(sp.noise), "method": sp.method, "poses": len(self.plan),
                            "plan": self.plan.summary()},
            "errors": stats, "ratio_before_to_after_p95": ratio, "predicted_rms": dict(self.predicted_rms),
            "per_pose_p95_max": {nm: float(np.max(self.per_pose_p95[:, j])) for j, nm in
                                 enumerate(("position_before", "rotation_before", "position_after",
                                            "rotation_after"))},
            "exact": None if self.exact is None else {"samples": int(self.exact.exact.shape[0]),
                                                      "status": list(self.exact.status),
                                                      "relative_difference": self.exact.relative_difference()},
        }


def _predicted(lin: _Linear, spec):
    """√(mean tr(S Σ Sᵀ)) before and after, position and orientation rows."""
    std = spec.std
    Cb = np.diag(std * std)
    T, N = lin.task.T, lin.task.N
    Ca = T @ Cb @ T.T + N @ N.T
    out = {}
    for when, C in (("before", Cb), ("after", Ca)):
        SC = np.einsum("kip,pq,kiq->ki", lin.S, C, lin.S)  # (Nw, r6) diagonal of S C Sᵀ
        out[when] = {"position_rms": float(np.sqrt(np.mean(np.sum(SC[:, :3], axis=1)))),
                     "rotation_rms": float(np.sqrt(np.mean(np.sum(SC[:, 3:], axis=1)))) if SC.shape[1] > 3 else 0.0}
    return out


def tolerance_analysis(spec: ToleranceSpec, *, executor=None, progress=None) -> ToleranceResult:
    """Monte Carlo of the pose error over the workspace before and after calibration (module docstring).

    Parameters
    ----------
    spec : ToleranceSpec
        From `load_tolerance_spec` or `tolerance_spec_from_dict`.
    executor : Executor, str or None, keyword-only
        Where the chunks run (`executors.get_executor`: None local, a Dask scheduler address, or an
        executor); the results do not depend on it.
    progress : callable, optional, keyword-only
        ``progress(done, total)`` after each chunk.

    Returns
    -------
    ToleranceResult

    Raises
    ------
    InvalidInputError
        The planner cannot find the poses (`planning.plan_poses`), no evaluation pose is feasible, or an
        exact sample fails.

    Notes
    -----
    Cost: one matrix product (2 · chunk, P) × (P, 6 Nw) per chunk and the norms; 10⁴ samples × 10³ poses
    take ~2–3 s on one core (benchmarks/calibration.py).  The per-pose percentiles keep 4 float32 per
    sample and pose (160 MB at 10⁴ × 10³).

    References
    ----------
    Taghirad §3.3 eq. (13) and §4.3 eq. (25) (the kinematics and Jacobians behind S and A); beyond the book:
    issue 18 (the linearised error model of kinematic calibration).
    """
    from ..executors import Executor, get_executor
    from .planning import plan_poses, sample_feasible_poses

    if not isinstance(spec, ToleranceSpec):
        raise InvalidInputError(f"spec must be a ToleranceSpec (load_tolerance_spec); got {type(spec).__name__}")
    pm = spec.parameters
    limb_only = pm.with_free(np.asarray(pm.limb) >= 0)
    plan = plan_poses(limb_only, spec.poses, candidates=spec.candidates, index=spec.index, method=spec.method,
                      noise=spec.noise, rng=np.random.default_rng(np.random.SeedSequence(spec.seed, spawn_key=(0,))))
    p_w, R_w, draws = sample_feasible_poses(pm.mechanism, spec.workspace_poses, bounds=spec.workspace_bounds,
                                            rng=np.random.default_rng(np.random.SeedSequence(spec.seed,
                                                                                             spawn_key=(1,))))
    if p_w.shape[0] < spec.workspace_poses:
        raise InvalidInputError(f"{spec.source}: workspace: only {p_w.shape[0]} of {draws} random poses are feasible, "
                                f"fewer than workspace.poses = {spec.workspace_poses}: widen the box")
    lin = _linear_model(spec, plan, p_w, R_w)
    n_chunks = -(-spec.samples // spec.chunk)
    own = not isinstance(executor, Executor)
    ex = get_executor(executor)
    stats = [None] * n_chunks
    maps = [None] * n_chunks
    try:
        done = 0
        for c, (st, mp) in ex.as_completed(functools.partial(_run_chunk, lin.task), list(range(n_chunks))):
            stats[c], maps[c] = st, mp
            done += 1
            if progress is not None:
                progress(done, n_chunks)
    finally:
        if own and executor is not None:
            ex.close()
    samples = np.concatenate(stats)
    per = np.concatenate(maps)  # (Ns, Nw, 4) float32
    p95 = np.percentile(per, 95, axis=0).astype(float)
    del per, maps
    exact = _exact(spec, lin, plan, p_w, R_w) if spec.exact else None
    return ToleranceResult(spec, plan, p_w, R_w, samples, p95, _predicted(lin, spec), lin.rank, exact)


# ----------------------------------------------------------------------------- output
def _histogram(res: ToleranceResult, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    se3 = res.spec.parameters.mechanism.pose_space is PoseSpace.SE3
    panels = [("position_max", "max position error over the workspace (µm)", 1e6)]
    if se3:
        panels.append(("rotation_max", "max orientation error over the workspace (µrad)", 1e6))
    fig, axes = plt.subplots(1, len(panels), figsize=(6 * len(panels), 4.2), squeeze=False)
    for ax, (st, label, k) in zip(axes[0], panels, strict=True):
        b = k * res.column(st, "before")
        a = k * res.column(st, "after")
        lo = max(min(float(np.min(a)), float(np.min(b))), 1e-12)
        hi = max(float(np.max(a)), float(np.max(b)), lo * 10)
        bins = np.geomspace(lo, hi, 60)
        ax.hist(b, bins=bins, alpha=0.6, label="before calibration")
        ax.hist(a, bins=bins, alpha=0.6, label="after calibration")
        ax.set_xscale("log")
        ax.set_xlabel(label)
        ax.set_ylabel("samples")
        ax.legend(loc="best")
    fig.suptitle(f"tolerance analysis '{res.spec.name}': {res.spec.samples} robots, "
                 f"{res.position.shape[0]} workspace poses, {len(res.plan)} measurement poses")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return Path(path)


def write_tolerance(res: ToleranceResult, folder) -> list:
    """Write `TOLERANCE_FILES` into ``folder``: samples.csv (per-sample errors, m and rad), per_pose.csv (each
    evaluation pose: x, y, z (m), rx, ry, rz (rad, rotation vector in {A}) and its 95th-percentile errors),
    histogram.png (before vs after) and summary.json (last).  Returns the paths."""
    from ..spatial import so3

    folder = Path(folder)
    cols = ["sample"] + [f"{s}_{w}" for w in ("before", "after") for s in STATS]
    with open(folder / "samples.csv", "w", encoding="utf-8", newline="") as fh:
        fh.write("# per-sample pose errors over the workspace poses: position in m, rotation in rad\n")
        fh.write(",".join(cols) + "\n")
        for i, row in enumerate(res.samples):
            fh.write(f"{i}," + ",".join(f"{x:.9g}" for x in row) + "\n")
    rv = so3.log(res.rotation)
    with open(folder / "per_pose.csv", "w", encoding="utf-8", newline="") as fh:
        fh.write("# evaluation poses (O_B in {A}, m; rotation vector of ᴬR_B, rad) and the 95th percentile over the "
                 "samples of the pose error there (m, rad)\n")
        fh.write("x,y,z,rx,ry,rz,position_p95_before,rotation_p95_before,position_p95_after,rotation_p95_after\n")
        for p, w, e in zip(res.position, rv, res.per_pose_p95, strict=True):
            fh.write(",".join(f"{x:.9g}" for x in (*p, *w, *e)) + "\n")
    paths = [folder / "samples.csv", folder / "per_pose.csv", _histogram(res, folder / "histogram.png")]
    s = folder / "summary.json"
    s.write_text(json.dumps(res.summary(), indent=2, allow_nan=False) + "\n", encoding="utf-8")
    return paths + [s]
