"""Mechanical impedance: desired, closed-loop (linearised), identified; classification and plot
(Taghirad §7.5, eqs. 114-116; errata 7.5-7.6, C-12).

* `desired_impedance` — Z_d(jω) = M_d jω + C_d + K_d/(jω).
* `closed_loop_impedance` — Z(jω) = F(jω)/v(jω) of the robot under a stiffness or impedance
  controller, linearised about a rest pose by central finite differences of the closed-loop
  dynamics (continuous-time law, ideal sensors).
* `fit_impedance` — least-squares M, C, K from a response (x, ẋ, ẍ, F).
* `classify_impedance` — the book's inductive / resistive / capacitive terminology.
* `plot_impedance` — magnitude/phase (Bode) plot next to Z_d, as a PNG.

Sign: the effort is the wrench **applied to the robot** by the environment, −F_e (C-12), at O_B,
and the flow is the platform twist V; with the impedance law M_d ë + C_d ė + K_d e = F_e and a fixed
X_d this gives −F_e = (M_d s + C_d + K_d/s) v, i.e. Z = Z_d.
"""

from __future__ import annotations

import numpy as np

from .._arrays import kernel_array
from .._validation import as_rotations
from ..dynamics.closed_form import forward_dynamics, pack_parameters
from ..exceptions import InvalidInputError
from ..kinematics.checks import check_robot
from . import _force_kernels as FK
from .motion import _gain

__all__ = ["desired_impedance", "closed_loop_impedance", "fit_impedance", "classify_impedance", "plot_impedance"]


def desired_impedance(M_d, C_d, K_d, omega):
    """Desired impedance Z_d(jω) = M_d jω + C_d + K_d/(jω) (§7.5b).

    Parameters
    ----------
    M_d, C_d, K_d : float or array_like (m, m)
        Desired inductive (kg), resistive (N·s/m) and capacitive (N/m) parts.
    omega : array_like (F,)
        Angular frequencies, rad/s (> 0).

    Returns
    -------
    Z : ndarray (F,) complex, or (F, m, m) for matrices

    References
    ----------
    Taghirad §7.5b (Z_d), eq. (116).

    Examples
    --------
    >>> float(abs(desired_impedance(1.0, 0.0, 4.0, [2.0])[0]))  # resonance: jω m + k/(jω) = 0 at ω = 2
    0.0
    """
    w = np.asarray(omega, float)
    if np.any(w <= 0):
        raise InvalidInputError("omega must be > 0 rad/s")
    s = 1j * w
    if np.ndim(M_d) == 0 and np.ndim(C_d) == 0 and np.ndim(K_d) == 0:
        return float(M_d) * s + float(C_d) + float(K_d) / s
    M, C, K = (np.atleast_2d(np.asarray(x, float)) for x in (M_d, C_d, K_d))
    return M[None] * s[:, None, None] + C[None] + K[None] / s[:, None, None]


def classify_impedance(Z, *, omega_low=1e-6):
    """The book's terminology: inductive if |Z(0)| = 0, resistive if |Z(0)| = R, capacitive if |Z(s)| → ∞ as s → 0.

    Decided from the low-frequency slope d log|Z| / d log ω at ``omega_low``: ≈ +1 inductive
    (|Z| → 0), ≈ 0 resistive (finite), ≈ −1 capacitive (→ ∞).

    Parameters
    ----------
    Z : callable or tuple
        ``Z(s)`` for complex s (scalar), or coefficients ``(M, C, K)`` of M s + C + K/s.
    omega_low : float
        rad/s, the "s → 0" frequency.

    Returns
    -------
    str
        ``"inductive"``, ``"resistive"`` or ``"capacitive"``.

    References
    ----------
    Taghirad §7.5a (impedance terminology); errata 7.5 (|K(s)| typo for |Z(s)|).

    Examples
    --------
    >>> [classify_impedance(c) for c in ((2.0, 0, 0), (2.0, 5.0, 0), (2.0, 5.0, 100.0))]
    ['inductive', 'resistive', 'capacitive']
    """
    if isinstance(Z, tuple):
        if len(Z) != 3:
            raise InvalidInputError("Z as a tuple must be (M, C, K)")
        M, C, K = (float(x) for x in Z)

        def Zf(s):
            return M * s + C + K / s
    elif callable(Z):
        Zf = Z
    else:
        raise InvalidInputError(f"Z must be a callable or an (M, C, K) tuple; got {type(Z).__name__}")
    w1, w2 = omega_low, 10 * omega_low
    a1, a2 = abs(complex(Zf(1j * w1))), abs(complex(Zf(1j * w2)))
    if a1 == 0 and a2 == 0:
        return "inductive"
    slope = (np.log(max(a2, 1e-300)) - np.log(max(a1, 1e-300))) / np.log(10.0)
    if slope > 0.5:
        return "inductive"
    if slope < -0.5:
        return "capacitive"
    return "resistive"


def _law_args(robot, controller, gains):
    G = np.zeros((5, 6, 6))
    if controller == "impedance":
        G[FK.G_KP] = _gain(gains["K_d"], "K_d", 6)
        G[FK.G_KD] = _gain(gains["C_d"], "C_d", 6)
        G[FK.G_MD] = _gain(gains["M_d"], "M_d", 6)
        return FK.F_IMPEDANCE, G
    if controller == "stiffness":
        G[FK.G_KP] = _gain(gains["Kp"], "Kp", 6)
        G[FK.G_KD] = _gain(gains["Kd"], "Kd", 6)
        return FK.F_STIFFNESS, G
    raise InvalidInputError("closed_loop_impedance supports the memoryless laws 'impedance' and 'stiffness'; "
                            f"got {controller!r}")


def closed_loop_impedance(robot, omega, *, controller="impedance", p=None, R=None, model=None, **gains):
    """Closed-loop mechanical impedance Z(jω) = F(jω)/v(jω), linearised about a rest pose (§7.5).

    Numerical linearisation: the state z = [δx; V] with p = p₀ + δp, R = exp([δθ]×)R₀, the input
    w = the wrench applied to the platform at O_B (= −F_e, C-12, measured by an ideal F/T sensor as
    F_m = −w); ż = f(z, w) with the continuous-time law of ``controller`` (no sampling, no sensor lag)
    and the forward dynamics.  A = ∂f/∂z and B = ∂f/∂w by central differences (h = 1e-6, error
    O(h²) ≈ 1e-12 relative, far below the 1e-3 scale of the comparisons), then the admittance
    Y(s) = [0 I](sI − A)⁻¹B and Z(s) = Y(s)⁻¹ (6 × 6).  The operating point is X_d = (p, R) at rest.

    Parameters
    ----------
    robot : ParallelRobot
        Plant.
    omega : array_like (F,)
        rad/s.
    controller : {"impedance", "stiffness"}
    p, R : optional
        Operating pose (default home), O_B in {A}, ᴬR_B.
    model : ParallelRobot, optional
        Controller's model (default the plant).
    **gains
        ``M_d, C_d, K_d`` (impedance) or ``Kp, Kd`` (stiffness); defaults of `default_force_gains`.

    Returns
    -------
    Z : ndarray (F, 6, 6) complex
        Wrench [N; N·m] at O_B per twist [m/s; rad/s], {A}.

    References
    ----------
    Taghirad §7.5a eq. (114), §7.5c; errata 7.5, 7.6, C-12.
    """
    from .force import default_force_gains

    check_robot(robot)
    model = robot if model is None else check_robot(model)
    dflt = default_force_gains(controller)
    g = {k: gains.get(k, dflt.get(k)) for k in (("M_d", "C_d", "K_d") if controller == "impedance" else ("Kp", "Kd"))}
    extra = set(gains) - set(g)
    if extra:
        raise InvalidInputError(f"unknown gains for {controller!r}: {sorted(extra)}")
    kind, G = _law_args(robot, controller, g)
    p0 = np.asarray(robot.home_position if p is None else p, float)
    R0 = kernel_array(as_rotations(robot.home_rotation if R is None else R, "R"), float).reshape(3, 3)
    a, b, par = model.a_A, model.b_B, pack_parameters(model)
    n = robot.n_legs
    from ..spatial import so3

    def f(z, w):
        dp, dth, V = z[:3], z[3:6], z[6:]
        pp = p0 + dp
        RR = so3.exp(dth) @ R0
        J = np.empty((n, 6))
        lq = np.empty(n)
        from ..kinematics._kernels import jacobian_rows as _jacobian_rows

        _jacobian_rows(robot.a_A, robot.b_B, kernel_array(pp), kernel_array(RR), J, lq)
        tau = np.empty(n)
        Fh = np.empty(6)
        FK.force_law(kind, a, b, par, kernel_array(pp), kernel_array(RR), kernel_array(V),
                     lq, J @ V, p0, R0, np.zeros(6), np.zeros(6), np.zeros(6), kernel_array(-w), np.zeros(n),
                     G, np.zeros(6), 1.0, True, tau, Fh)
        Vd = forward_dynamics(robot, pp, RR, V, tau, F_d=w)
        # d/dt of the chart coordinates: ṗ = v, d(δθ)/dt = J_l(δθ)⁻¹ ω (= ω at δθ = 0)
        return np.concatenate([V[:3], V[3:], Vd])

    h = 1e-6
    z0 = np.zeros(12)
    w0 = np.zeros(6)
    A = np.empty((12, 12))
    B = np.empty((12, 6))
    for j in range(12):
        dz = np.zeros(12)
        dz[j] = h
        A[:, j] = (f(z0 + dz, w0) - f(z0 - dz, w0)) / (2 * h)
    for j in range(6):
        dw = np.zeros(6)
        dw[j] = h * 1e3  # wrench scale: N
        B[:, j] = (f(z0, w0 + dw) - f(z0, w0 - dw)) / (2 * h * 1e3)
    w = np.asarray(omega, float)
    Cout = np.hstack([np.zeros((6, 6)), np.eye(6)])
    Z = np.empty((w.size, 6, 6), complex)
    for i, wi in enumerate(w):
        Y = Cout @ np.linalg.solve(1j * wi * np.eye(12) - A, B)
        Z[i] = np.linalg.inv(Y)
    return Z


def fit_impedance(t, x, F, *, v=None, a=None):
    """Least-squares M, C, K of F = M ẍ + C ẋ + K x from a response (one DOF).

    Parameters
    ----------
    t : array_like (K,)
        s.
    x : array_like (K,)
        Displacement from the equilibrium of the unloaded system, m (or rad).
    F : array_like (K,)
        Effort applied to the system (on the robot: −F_e, C-12), N (or N·m).
    v, a : array_like (K,), optional
        ẋ and ẍ if known; default second-order central differences (`numpy.gradient`).

    Returns
    -------
    dict
        ``M``, ``C``, ``K`` and the relative residual ``residual`` = ‖F − Φθ‖/‖F‖.

    References
    ----------
    Taghirad §7.5a eq. (116) (m ẍ + c ẋ + k x = f); errata 7.6.
    """
    t = np.asarray(t, float)
    x = np.asarray(x, float)
    F = np.asarray(F, float)
    if not (t.shape == x.shape == F.shape) or t.ndim != 1 or t.size < 5:
        raise InvalidInputError(f"t, x, F must be 1-D of one length (>= 5); got {t.shape}, {x.shape}, {F.shape}")
    v = np.gradient(x, t) if v is None else np.asarray(v, float)
    a = np.gradient(v, t) if a is None else np.asarray(a, float)
    Phi = np.column_stack([a, v, x])
    theta, *_ = np.linalg.lstsq(Phi, F, rcond=None)
    r = float(np.linalg.norm(F - Phi @ theta) / max(np.linalg.norm(F), 1e-300))
    return {"M": float(theta[0]), "C": float(theta[1]), "K": float(theta[2]), "residual": r}


def plot_impedance(path, omega, Z, Z_d=None, *, labels=None, title="mechanical impedance", overwrite=False):
    """Write a magnitude/phase plot of Z(jω) (and Z_d) to a PNG file, atomically.

    Parameters
    ----------
    path : path
        Output PNG (not replaced unless ``overwrite``).
    omega : array_like (F,)
        rad/s.
    Z : array_like (F,) or (F, k) complex
        Impedances to plot (k curves).
    Z_d : array_like, optional
        The desired impedance(s), same shape, drawn dashed.
    labels : list of str, optional
    title : str
    overwrite : bool

    Returns
    -------
    pathlib.Path

    References
    ----------
    Taghirad §7.5a (|Z| and ∠Z; errata 7.5: ∠Z = ∠F − ∠v, the effort leads the flow).
    """
    from pathlib import Path

    from .._files import atomic_write

    out = Path(path)
    if out.exists() and not overwrite:
        raise FileExistsError(f"{out} exists; pass overwrite=True")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    w = np.asarray(omega, float)
    Zc = np.asarray(Z, complex).reshape(w.size, -1)
    labels = labels or [f"Z{i}" for i in range(Zc.shape[1])]
    fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for i in range(Zc.shape[1]):
        line, = ax[0].loglog(w, np.abs(Zc[:, i]), label=f"{labels[i]} closed loop")
        ax[1].semilogx(w, np.degrees(np.angle(Zc[:, i])), color=line.get_color())
        if Z_d is not None:
            Zd = np.asarray(Z_d, complex).reshape(w.size, -1)
            ax[0].loglog(w, np.abs(Zd[:, i]), "--", color=line.get_color(), label=f"{labels[i]} desired")
            ax[1].semilogx(w, np.degrees(np.angle(Zd[:, i])), "--", color=line.get_color())
    ax[0].set_ylabel("|Z| [N·s/m]")
    ax[0].legend(fontsize=8)
    ax[1].set_ylabel("∠Z = ∠F − ∠v [deg]")
    ax[1].set_xlabel("ω [rad/s]")
    fig.suptitle(title)
    fig.tight_layout()
    atomic_write(out, lambda fh: fig.savefig(fh, format="png", dpi=100))
    plt.close(fig)
    return out
