"""Decoupling by the Jacobian: the plant from a Cartesian wrench at a frame {D} to the motion of {D} (issue 17).

**The frame.**  {D} is fixed to the platform at a point d (m); its axes are those of {A}, so its motion
x_D = [δp_D; δθ] (m, rad) shares the rotation vector δθ of `linear.LinearModel` and moves the point:

    x_D = T x,      T = Sᵀ [[I, −[r]×], [0, I]] S,      r = d − O_B  (in {A}, at the linearisation pose),

with S the pose space's selection (`mechanism.PoseSpace`); δp_D = δp + δθ × r.  The wrench F_D = [f; n_D] applied
at d is the wrench F = Tᵀ F_D at O_B (n = n_D + r × f: equal power, Fᵀ ẋ = F_Dᵀ ẋ_D), so the Jacobian of {D} is

    J_D = J T⁻¹          (δq = J x = J_D x_D; Taghirad §4.3, eq. 25, with the platform's reference point at d),

and the mass and stiffness matrices seen at {D} are M_D = T⁻ᵀ M T⁻¹ and K_D = T⁻ᵀ K T⁻¹ (the congruence of the
change of coordinates).

**The decoupled plant.**  The strut actuators are driven with τ = J_D⁻ᵀ F_D (Jᵀ τ = Tᵀ F_D: the struts apply the
wrench F_D at d) and the strut elongation sensors are read as X_D = J_D⁻¹ δq (= x_D for a rigid platform), so

    G_D(s) = J_D⁻¹ G_{δq←τ}(s) J_D⁻ᵀ  =  T (M s² + C s + K)⁻¹ Tᵀ  =  (M_D s² + C_D s + K_D)⁻¹

for struts without a series sensor.  Its high-frequency (mass-line) part is −M_D⁻¹/ω² and its low-frequency
(stiffness-line) part K_D⁻¹; each is diagonal when the translation-rotation block of M_D (or of K_D) vanishes.

**The centres.**  For a symmetric matrix A (M or K) in pose coordinates, the coupling block of T⁻ᵀ A T⁻¹ is

    C_A(r) = A_tt H(r) + A_tr,        H(r) = [r]× restricted to translation rows and rotation columns,

linear in r.  The *centre* of A is the point r* that minimises ‖C_A(r)‖_F (linear least squares; the least-norm
r when a component does not enter, e.g. the height of a planar robot's centre).  For the mass matrix it is the
**centre of mass** of the moving bodies as the struts see them: for a platform on massless struts, whose M is a
rigid body's, it is the platform's CoM exactly, and C_M(r*) = 0; heavy struts add a non-rigid-body part and r*
is then the point of least mass coupling.  For K it is the **centre of stiffness** (Dehaeze's TDH "center of
stiffness"; the elastic centre of a suspension): the point where a force produces no rotation and a moment
no translation at low frequency.  On a symmetric hexapod (the symmetry group C₃ᵥ about the z axis) both lie on the
axis and the coupling vanishes exactly there.  `DecouplingFrame.residual` is ‖C_A(r*)‖_F / √(‖A_tt‖_F ‖A_rr‖_F)
(dimensionless, 0 when the centre decouples A exactly).

**Coupling across frequency.**  `coupling_ratio` is max_{i≠j} |H_ij| / √(|H_ii| |H_jj|) at each frequency: unlike
the ratio of `response.FRF.coupling` it does not depend on the units of the channels (m and rad, N and N·m),
since it is invariant under H → D H D for a diagonal D.

References
----------
Taghirad §4.3 (eq. 25, the Jacobian), §4.8 (K = Jᵀ𝒦J), §5 (M); A. Preumont, *Vibration Control of Active
Structures* (decentralised and centralised control, modal and Jacobian decoupling); T. Dehaeze, PhD thesis on the
nano-hexapod (TDH: decoupling of the Stewart platform by the Jacobian at the centre of mass and at the centre of
stiffness).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..exceptions import InvalidInputError, SingularityError
from .linear import LinearModel, require_control

__all__ = ["DecouplingFrame", "DecoupledPlant", "decoupling_frame", "centre_of_mass", "centre_of_stiffness",
           "decoupled_plant", "coupling_ratio", "coupling_comparison", "coupling_png", "FRAMES"]

#: The named frames of `decoupling_frame`: name → what it is.
FRAMES = {"com": "the centre of mass of the moving bodies (least mass coupling of M_D)",
          "stiffness": "the centre of stiffness (least stiffness coupling of K_D)",
          "origin": "the platform frame's origin O_B (the plant of `linearize`'s x)"}


def _skew(r):
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def _split(lin: LinearModel):
    """(translation positions, rotation positions) in the pose coordinates; both needed for a point to matter."""
    idx = lin.mech.pose_space.indices
    t = [j for j, i in enumerate(idx) if i < 3]
    w = [j for j, i in enumerate(idx) if i >= 3]
    if not t or not w:
        raise InvalidInputError(f"decoupling at a point needs a pose space with translations and rotations (SE(3), "
                                f"SE(2)); the {lin.mech.architecture}'s is {lin.mech.pose_space.label}, whose "
                                f"coordinates are the same at every point")
    return t, w


def transform(lin: LinearModel, r) -> np.ndarray:
    """T (m, m) with x_D = T x for the frame at offset ``r`` (3,) = d − O_B in {A}, m (module docstring)."""
    _split(lin)
    S = lin.mech.pose_space.selection
    T6 = np.eye(6)
    T6[:3, 3:] = -_skew(np.asarray(r, dtype=float))
    TS = T6 @ S
    leak = TS - S @ (S.T @ TS)
    if np.max(np.abs(leak)) > 1e-12 * max(1.0, float(np.max(np.abs(TS)))):
        raise InvalidInputError(f"the point {np.asarray(r).tolist()} (offset from O_B, m) moves out of the "
                                f"{lin.mech.pose_space.label} pose space (a planar robot's point must be offset in "
                                f"its plane)")
    return S.T @ TS


def _centre(lin: LinearModel, A) -> tuple:
    """(r*, residual) of the symmetric matrix A (module docstring, "The centres")."""
    t, w = _split(lin)
    idx = lin.mech.pose_space.indices
    Att, Atr, Arr = A[np.ix_(t, t)], A[np.ix_(t, w)], A[np.ix_(w, w)]
    rows = [idx[j] for j in t]
    cols = [idx[j] - 3 for j in w]
    # vec C(r) = Σ_k r_k vec(A_tt H(e_k)) + vec(A_tr)
    B = np.column_stack([(Att @ _skew(e)[np.ix_(rows, cols)]).ravel() for e in np.eye(3)])
    r, *_ = np.linalg.lstsq(B, -Atr.ravel(), rcond=1e-12)
    Ti = np.linalg.inv(transform(lin, r))
    AD = Ti.T @ A @ Ti
    C = AD[np.ix_(t, w)]
    scale = np.sqrt(np.linalg.norm(Att) * np.linalg.norm(AD[np.ix_(w, w)]))
    return r, float(np.linalg.norm(C) / scale) if scale > 0 else float(np.linalg.norm(C)), Arr


@dataclass(frozen=True)
class DecouplingFrame:
    """A frame {D} fixed to the platform, axes of {A}, and the Jacobian and matrices seen there.

    Attributes
    ----------
    name : str
        ``"com"``, ``"stiffness"``, ``"origin"`` (`FRAMES`) or ``"point"`` (a user point).
    point_A : ndarray (3,)
        d in {A} at the linearisation pose, m.
    point_B : ndarray (3,)
        d in {B}, m (ᴮd = ᴬR_Bᵀ (d − O_B)).
    offset : ndarray (3,)
        r = d − O_B in {A}, m.
    T : ndarray (m, m)
        x_D = T x (pose-space components, m and rad).
    J : ndarray (n, m)
        J_D = J T⁻¹ (δq = J_D x_D).
    mass, stiffness : ndarray (m, m)
        M_D = T⁻ᵀ M T⁻¹ (kg, kg·m, kg·m²) and K_D = T⁻ᵀ K T⁻¹ (N/m, N, N·m/rad).
    residual : float
        The coupling left at the centre that defines the frame (`decoupling_frame`); NaN for a user point.
    """

    name: str
    point_A: np.ndarray
    point_B: np.ndarray
    offset: np.ndarray
    T: np.ndarray
    J: np.ndarray
    mass: np.ndarray
    stiffness: np.ndarray
    residual: float

    def to_dict(self) -> dict:
        return {"frame": self.name, "point_A_m": self.point_A.tolist(), "point_B_m": self.point_B.tolist(),
                "residual_coupling": None if np.isnan(self.residual) else self.residual}


def decoupling_frame(lin: LinearModel, at="com") -> DecouplingFrame:
    """The frame {D} at ``at`` and its Jacobian J_D = J T⁻¹, M_D and K_D (module docstring).

    Parameters
    ----------
    lin : LinearModel
        Of a family with translations and rotations (SE(3) or SE(2) pose space).
    at : {"com", "stiffness", "origin"} or array_like (3,)
        ``"com"``: the centre of mass (the point of least translation-rotation coupling of M_D);
        ``"stiffness"``: the centre of stiffness (least coupling of K_D); ``"origin"``: O_B; or a point of the
        platform given in {B}, m.

    Returns
    -------
    DecouplingFrame
    """
    R, p = lin.R, lin.p
    residual = float("nan")
    if isinstance(at, str):
        if at not in FRAMES:
            raise InvalidInputError(f"at must be one of {sorted(FRAMES)} or a point (3,) in {{B}} (m); got {at!r}")
        if at == "origin":
            r = np.zeros(3)
            _split(lin)
        else:
            r, residual, _ = _centre(lin, lin.M if at == "com" else lin.K)
        name = at
    else:
        b = np.array(at, dtype=float)
        if b.shape != (3,) or not np.all(np.isfinite(b)):
            raise InvalidInputError(f"at must be a name {sorted(FRAMES)} or a finite point (3,) in {{B}} (m); got "
                                    f"{at!r}")
        r = R @ b
        name = "point"
    T = transform(lin, r)
    Ti = np.linalg.inv(T)
    if lin.J.shape[0] != lin.J.shape[1]:
        raise InvalidInputError(f"decoupling by the Jacobian needs as many struts as pose coordinates; the "
                                f"{lin.mech.architecture} has {lin.n} struts for {lin.m} coordinates")
    return DecouplingFrame(name, p + r, R.T @ r, r, T, lin.J @ Ti, Ti.T @ lin.M @ Ti, Ti.T @ lin.K @ Ti, residual)


def centre_of_mass(lin: LinearModel) -> np.ndarray:
    """The centre of mass of the moving bodies in {A} (m): the point of least coupling of M_D (module docstring)."""
    return decoupling_frame(lin, "com").point_A


def centre_of_stiffness(lin: LinearModel) -> np.ndarray:
    """The centre of stiffness in {A} (m): the point of least coupling of K_D = T⁻ᵀ K T⁻¹ (module docstring)."""
    return decoupling_frame(lin, "stiffness").point_A


@dataclass(frozen=True)
class DecoupledPlant:
    """The plant X_D ← F_D at a frame {D} (`decoupled_plant`).

    Attributes
    ----------
    frame : DecouplingFrame
    sys : control.StateSpace
        Inputs ``FD[j]`` (the wrench at d, N and N·m, {A} axes), outputs ``XD[j]`` (the motion of {D} read from
        the strut elongations, m and rad); named ``"decoupled_<frame>"``.
    """

    frame: DecouplingFrame
    sys: object

    @property
    def inputs(self) -> list:
        return list(self.sys.input_labels)

    @property
    def outputs(self) -> list:
        return list(self.sys.output_labels)


def decoupled_plant(lin: LinearModel, at="com", *, system=None) -> DecoupledPlant:
    """G_D = J_D⁻¹ G_{δq←τ} J_D⁻ᵀ: the plant from the wrench at {D} to the motion of {D} (module docstring).

    Built with ``control.interconnect`` by signal names: the static map τ = J_D⁻ᵀ F_D (``force_map``), the system,
    and the static map X_D = J_D⁻¹ δq (``motion_map``).

    Parameters
    ----------
    lin : LinearModel
    at : str or array_like (3,)
        See `decoupling_frame`.
    system : control.StateSpace, optional, keyword-only
        A system with the plant's signal names ``tau[i]`` → ``dq[i]``, e.g. the IFF-damped closed loop of
        `damping.active_damping` (``.closed``); default ``lin.sys`` (the undamped plant).

    Returns
    -------
    DecoupledPlant
    """
    control = require_control()
    fr = decoupling_frame(lin, at)
    try:
        JDi = np.linalg.inv(fr.J)
    except np.linalg.LinAlgError:
        raise SingularityError("J_D is singular at this pose (a singularity of the struts, §4.6)") from None
    n, m = lin.n, lin.m
    sys = lin.sys if system is None else system
    for lab in [f"tau[{i}]" for i in range(n)]:
        if lab not in sys.input_labels:
            raise InvalidInputError(f"system has no input {lab!r}: it must carry the plant's signal names")
    for lab in [f"dq[{i}]" for i in range(n)]:
        if lab not in sys.output_labels:
            raise InvalidInputError(f"system has no output {lab!r}: it must carry the plant's signal names")
    FD = [f"FD[{j}]" for j in range(m)]
    XD = [f"XD[{j}]" for j in range(m)]
    tau = [f"tau[{i}]" for i in range(n)]
    dq = [f"dq[{i}]" for i in range(n)]
    fmap = control.ss(np.zeros((0, 0)), np.zeros((0, m)), np.zeros((n, 0)), JDi.T, inputs=FD, outputs=tau,
                      name="force_map")
    xmap = control.ss(np.zeros((0, 0)), np.zeros((0, n)), np.zeros((m, 0)), JDi, inputs=dq, outputs=XD,
                      name="motion_map")
    conns = [[f"{sys.name}.{t}", f"force_map.{t}"] for t in tau] + [[f"motion_map.{d}", f"{sys.name}.{d}"]
                                                                     for d in dq]
    out = control.interconnect([fmap, sys, xmap], connections=conns, inplist=[f"force_map.{f}" for f in FD],
                               inputs=FD, outlist=[f"motion_map.{x}" for x in XD], outputs=XD,
                               name=f"decoupled_{fr.name}", check_unused=False)
    return DecoupledPlant(fr, out)


def coupling_ratio(H) -> np.ndarray:
    """(n_f,) max_{i≠j} |H_ij| / √(|H_ii| |H_jj|) of a square FRF block H (n, n, n_f) (module docstring).

    Invariant under H → D H D (D diagonal: the channels' units); 0 for a diagonal plant; inf where a diagonal
    term is 0.
    """
    H = np.asarray(H)
    if H.ndim != 3 or H.shape[0] != H.shape[1] or H.shape[0] < 2:
        raise InvalidInputError(f"H must be a square FRF block (n, n, n_f) with n ≥ 2; got shape {H.shape}")
    n = H.shape[0]
    mag = np.abs(H)
    d = np.einsum("iif->if", mag)
    with np.errstate(divide="ignore", invalid="ignore"):
        norm = mag / np.sqrt(d[:, None, :] * d[None, :, :])
    norm = np.where(np.eye(n, dtype=bool)[..., None], 0.0, norm)
    return np.max(np.nan_to_num(norm, nan=np.inf).reshape(n * n, -1), axis=0)


def coupling_comparison(lin: LinearModel, frequencies=None, *, system=None) -> dict:
    """The coupling (`coupling_ratio`) across frequency of the strut plant δq ← τ and of the plants decoupled at
    the centre of mass and at the centre of stiffness.

    Parameters
    ----------
    lin : LinearModel
    frequencies : array_like, Hz, optional
        Default `response.default_frequencies`.
    system : control.StateSpace, optional, keyword-only
        As `decoupled_plant` (e.g. the IFF-damped loop).

    Returns
    -------
    dict
        ``{"frequencies": (n_f,) Hz, "struts": (n_f,), "com": (n_f,), "stiffness": (n_f,),
        "frames": {name: DecouplingFrame}}``.
    """
    control = require_control()
    from .response import default_frequencies

    f = default_frequencies(lin) if frequencies is None else np.asarray(frequencies, dtype=float).ravel()
    if f.size == 0 or not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise InvalidInputError("frequencies must be positive finite numbers (Hz)")
    w = 2 * np.pi * f
    sys = lin.sys if system is None else system

    def resp(s):
        return np.asarray(control.frequency_response(s, w, squeeze=False).complex)

    out = {"frequencies": f,
           "struts": coupling_ratio(resp(sys[[f"dq[{i}]" for i in range(lin.n)], [f"tau[{i}]" for i in
                                                                                  range(lin.n)]])),
           "frames": {}}
    for name in ("com", "stiffness"):
        dp = decoupled_plant(lin, name, system=system)
        out[name] = coupling_ratio(resp(dp.sys))
        out["frames"][name] = dp.frame
    return out


def coupling_png(comparison: dict, path, title: str = "") -> None:
    """The curves of `coupling_comparison` against frequency (log-log) as a PNG (matplotlib Agg)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    f = comparison["frequencies"]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    labels = {"struts": "strut plant δq ← τ", "com": "decoupled at the centre of mass",
              "stiffness": "decoupled at the centre of stiffness"}
    floor = 1e-16
    for key, lab in labels.items():
        ax.loglog(f, np.maximum(comparison[key], floor), label=lab)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("max |H_ij| / √(|H_ii| |H_jj|), i ≠ j")
    ax.set_title(title or "coupling of the plant across frequency")
    ax.grid(True, which="both", lw=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
