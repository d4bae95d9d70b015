"""The nonlinear flexible-strut model in the one compiled closed loop, with IFF and DVF (issue 17).

`simulate_flexible` runs the platform on its flexible struts without linearising anything: the struts are an
*environment* of the compiled closed loop (`mechanism.motion.run_closed_loop`, `mechanism._loop`), a wrench
evaluated at every RKMK4 stage of the one integrator,

    M(X) V̇ + h(X, V) = J_xᵀ J_q⁻ᵀ (τ + f₀ − k (q − q₀) − c q̇) + F          (Taghirad §4.3 eq. 25, §5),

with q = IK(X), q̇ = J_q⁻¹ J_x V, q₀ = IK(X₀) the springs' rest lengths and f₀ = J⁻ᵀ G(X₀) the preload of the
static pose X₀ (`linear`, §4.7 eq. 35).  X₀ is an equilibrium, and this model's linearisation about it is
exactly `linear.LinearModel`.  The actuator effort τ is the output of a sampled law (zero-order hold at the
loop period T), registered in the motion-law registry `mechanism.laws.LAWS` by this module (two names of one
compiled function, `_flex_kernels.strut_feedback`, so the loop is compiled once per family for both):

* ``strut_iff`` — integral force feedback τ = −g ∫ (f_s − f₀) dt with the leak ω_c of `damping.controller`
  ("modified IFF"), discretised exactly for the sensor held over T; the force sensor is ideal and reads what
  the strut transmits at t_k⁻, f_s = τ_{k−1} + f₀ − k (q − q₀) − c q̇ (the previous τ is kept in the law
  state);
* ``strut_dvf`` — direct velocity feedback τ = −g q̇ (q̇ the strut's relative velocity).

Both add a sinusoidal command a sin(2π f t_k) (the ``excitation``), with the sample count in the law state.  The
excitation is sampled with the law (held over T) rather than evaluated per stage, so the exact linear
counterpart of a simulation is the linear model discretised with a zero-order hold at T
(``control.c2d(lin.sys, T, "zoh")``, outputs read at the samples t_k): that is the comparison the tests make.
Laws and sensors at the samples and the plant continuous is also what a real digital controller does.

**The series force sensor.**  A finite sensor stiffness k_s adds an internal state per strut (the active part's
elongation u, c u̇ = τ − (k + k_s) u + k_s δq, `flexibility`), and a wrench that is a function of the platform
state cannot carry it; its relaxation time c/(k + k_s) (4·10⁻⁷ s for the example isolation hexapod) would also
need steps far below the loop period.  `simulate_flexible` therefore refuses k_s < inf with a named error; the
sensor's compliance is not modelled (for k_s = 500 k it moves the suspension modes by 0.1 %).

Details of the kernels: `vibration._flex_kernels`.

References
----------
Taghirad §4.3 (eq. 25), §4.7 (eq. 35), §5 (task-space dynamics), errata 5.28 (RKMK4); A. Preumont, *Vibration
Control of Active Structures* (IFF with a leak, DVF, collocated struts); T. Dehaeze's thesis (TDH).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._arrays import kernel_array
from ..exceptions import InvalidInputError
from ..mechanism import laws
from ..mechanism.motion import MotionReference, run_closed_loop
from ..spatial import so3
from . import _flex_kernels as FK
from .linear import LinearModel, _embed, linearize
from .modal import _undamped

__all__ = ["FlexibleSimulation", "simulate_flexible", "register_strut_laws", "STRUT_LAWS", "MAX_STEP_ANGLE"]

#: ``damping`` of `simulate_flexible` → the registered law.
STRUT_LAWS = {"iff": "strut_iff", "dvf": "strut_dvf"}
#: Default plant step: ω_max dt ≤ this (rad) for the highest undamped mode (RKMK4's frequency error is then
#: ~(ω dt)⁴/120 ≈ 1e-6 relative).
MAX_STEP_ANGLE = 0.1
_MAX_SAMPLES = 10_000_000


# ----------------------------------------------------------------------------- the laws' setups
def _vector(options, key, n, *, default, what):
    """options[key] as (n,) finite floats (a number broadcast; ``default`` if absent), or a named error."""
    if key not in options:
        return np.array(np.broadcast_to(np.asarray(default, dtype=float), (n,)))
    x = options[key]
    try:
        a = np.array(x, dtype=float)
    except (TypeError, ValueError):
        a = None
    if a is not None and a.ndim == 0:
        a = np.full(n, float(a))
    if a is None or a.shape != (n,) or not np.all(np.isfinite(a)):
        raise InvalidInputError(f"options['{key}'] must be a number or {n} finite numbers{what}; got {x!r}")
    return a


def _nonneg(options, key, n, what, default=0.0):
    a = _vector(options, key, n, default=default, what=f" ≥ 0 ({what})")
    if np.any(a < 0):
        raise InvalidInputError(f"options['{key}'] must be a number or {n} finite numbers ≥ 0 ({what}); got "
                                f"{options[key]!r}")
    return a


def _frequency(options, key):
    """options[key] as a finite frequency ≥ 0 (Hz; default 0), or a named error."""
    x = options.get(key, 0.0)
    try:
        v = float(x)
    except (TypeError, ValueError):
        v = None
    if isinstance(x, bool) or v is None or not (math.isfinite(v) and v >= 0):
        raise InvalidInputError(f"options['{key}'] must be a finite frequency ≥ 0 (Hz); got {x!r}")
    return v


def _excitation_options(options, n, period):
    amp = _vector(options, "excitation_amplitude", n, default=0.0, what=" (N or N·m)")
    f = _frequency(options, "excitation_hz")
    if f >= 0.5 / period:
        raise InvalidInputError(f"options['excitation_hz'] = {f:g} Hz must be below the Nyquist frequency "
                                f"{0.5 / period:g} Hz of the control period {period:g} s")
    return amp, 2 * math.pi * f * period


def _iff_setup(mech, Kp, Kd, options, period):
    n = mech.n_actuators
    g = _nonneg(options, "gain", n, "IFF gain, 1/s")
    wc = 2 * math.pi * _frequency(options, "cutoff_hz")
    k = _nonneg(options, "stiffness", n, "strut stiffness k")
    c = _nonneg(options, "damping", n, "strut damping c")
    if "rest_lengths" in options:
        q0 = _vector(options, "rest_lengths", n, default=0.0, what=" (the springs' rest lengths q₀)")
    else:
        q0, ok = mech.joints_at(*mech.home_embedded)
        if not ok:
            raise InvalidInputError("options['rest_lengths'] is needed: a limb does not close at home")
    f0 = _vector(options, "preload", n, default=0.0, what=" (the strut preload f₀)")
    amp, wT = _excitation_options(options, n, period)
    xi0 = _vector(options, "state0", n, default=0.0, what=" (the integrators' initial state, N·s)")
    a = math.exp(-wc * period)
    b = period if wc == 0.0 else -math.expm1(-wc * period) / wc
    c_ = kernel_array
    gains = FK.StrutFeedback(c_(g), np.zeros(n), a, b, c_(k), c_(c), c_(np.asarray(q0, dtype=float)), c_(f0),
                             c_(amp), wT)
    return gains, np.concatenate([xi0, -g * xi0, [0.0]])


def _dvf_setup(mech, Kp, Kd, options, period):
    n = mech.n_actuators
    g = _nonneg(options, "gain", n, "DVF gain, N·s/m or N·m·s/rad")
    amp, wT = _excitation_options(options, n, period)
    zero = np.zeros(n)
    gains = FK.StrutFeedback(zero, kernel_array(g), 1.0, 0.0, zero, zero, zero, zero, kernel_array(amp), wT)
    return gains, np.zeros(2 * n + 1)


_IFF_OPTIONS = ("gain", "cutoff_hz", "stiffness", "damping", "rest_lengths", "preload", "state0",
                "excitation_amplitude", "excitation_hz")
_DVF_OPTIONS = ("gain", "excitation_amplitude", "excitation_hz")

_REFERENCES = {"strut_iff": "integral force feedback with a leak (Preumont; issue 17, beyond the book): a vibration "
                            "law, it holds no pose; Kp, Kd unused",
               "strut_dvf": "direct velocity feedback (Preumont; issue 17, beyond the book): a vibration law, it holds "
                            "no pose; Kp, Kd unused"}


def register_strut_laws() -> None:
    """Register ``strut_iff`` and ``strut_dvf`` in `mechanism.laws.LAWS` (done on import; idempotent)."""
    for name, opts, setup in (("strut_iff", _IFF_OPTIONS, _iff_setup), ("strut_dvf", _DVF_OPTIONS, _dvf_setup)):
        if name not in laws.LAWS:
            laws.register(name, FK.StrutFeedback, FK.strut_feedback, space="joint", idc_like=False, options=opts,
                          setup=setup, reference=_REFERENCES[name], motion=False)


register_strut_laws()


# ----------------------------------------------------------------------------- the result
@dataclass(frozen=True)
class FlexibleSimulation:
    """A simulation of the nonlinear flexible-strut model (`simulate_flexible`), at the K control samples.

    Attributes
    ----------
    t : ndarray (K,)
        t_k = k T, s.
    x : ndarray (K, m)
        Pose deviation from the static pose X₀ in the pose-space components `coordinates` (m, rad): the
        pose-space part of [p − p₀; log(R R₀ᵀ)^∨], the coordinates of `linear.LinearModel`.
    p, R : ndarray (K, 3), (K, 3, 3)
        The embedded pose (O_B in {A}, m; ᴬR_B).
    V : ndarray (K, m)
        Pose-space twist (m/s, rad/s).
    q, qdot : ndarray (K, n)
        Actuated joints (strut lengths, m or rad) and their rates q̇ = J_q⁻¹ J_x V.
    spring_force : ndarray (K, n)
        The passive strut force f₀ − k (q − q₀) − c q̇ at t_k (N or N·m, > 0 pushes the platform).
    tau : ndarray (K, n)
        The actuator force held over [t_k, t_{k+1}) (the law's output: feedback + excitation).
    law : str
        The registered law that ran (``strut_iff`` or ``strut_dvf``; ``strut_dvf`` with g = 0 without damping).
    law_state : ndarray (K, nz)
        Its state after each sample: [ξ (n), the IFF integrators (N·s; 0 for DVF); τ (n); the sample count].
    status : dynamics.SimulationStatus
    message : str
    linear : LinearModel
        The linearisation about X₀ (its J, f₀ and the strut model are those simulated).
    period : float
        T, s.
    dt : float
        The plant step, s.
    excitation : tuple or None
        (amplitude (n,), frequency Hz) of the sinusoidal actuator command a sin(2π f t_k).
    """

    t: np.ndarray
    x: np.ndarray
    p: np.ndarray
    R: np.ndarray
    V: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    spring_force: np.ndarray
    tau: np.ndarray
    law: str
    law_state: np.ndarray
    status: object
    message: str
    linear: LinearModel
    period: float
    dt: float
    excitation: tuple | None

    @property
    def coordinates(self) -> tuple:
        return self.linear.coordinates

    @property
    def strut_force(self) -> np.ndarray:
        """(K, n) spring_force + tau: the whole force each strut transmits over [t_k, t_{k+1}) at t_k⁺."""
        return self.spring_force + self.tau

    def harmonic(self, values, frequency_hz=None, *, after=0.0) -> np.ndarray:
        """Complex amplitudes Y of a recorded signal at one frequency, by least squares over t ≥ ``after``.

        Fits values(t) ≈ c + Re(Y e^{jωt}) column by column (a constant offset c and the sinusoid; choose a
        record of whole periods, after the transient has decayed).  With the excitation a sin(ωt) = Re(−j a
        e^{jωt}) the frequency response from strut i is Y / (−j aᵢ).

        Parameters
        ----------
        values : ndarray (K,) or (K, j)
            A recorded signal (``x``, ``q``, ``spring_force``, ...).
        frequency_hz : float, optional
            Default: the excitation's.
        after : float
            Start of the fitted record, s.

        Returns
        -------
        ndarray complex (j,) (or a scalar for a (K,) signal)
        """
        if frequency_hz is None:
            if self.excitation is None:
                raise InvalidInputError("frequency_hz is needed: this simulation has no excitation")
            frequency_hz = self.excitation[1]
        y = np.asarray(values, dtype=float)
        if y.shape[:1] != self.t.shape:
            raise InvalidInputError(f"values must have {self.t.size} rows (one per sample); got shape {y.shape}")
        sel = self.t >= after
        if np.count_nonzero(sel) < 3:
            raise InvalidInputError(f"after = {after!r} s leaves fewer than 3 samples")
        w = 2 * np.pi * float(frequency_hz)
        t = self.t[sel]
        A = np.column_stack([np.ones_like(t), np.cos(w * t), np.sin(w * t)])
        coef = np.linalg.lstsq(A, y[sel].reshape(t.size, -1), rcond=None)[0]
        Y = coef[1] - 1j * coef[2]  # Re(Y e^{jωt}) = Re Y cos ωt − Im Y sin ωt
        return Y[0] if y.ndim == 1 else Y


# ----------------------------------------------------------------------------- the simulation
def _finite_vector(x, name, size, what):
    try:
        a = np.array(x, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} must be {size} finite numbers ({what}); got {x!r}") from None
    if a.shape != (size,) or not np.all(np.isfinite(a)):
        raise InvalidInputError(f"{name} must be {size} finite numbers ({what}); got shape {a.shape}"
                                + ("" if a.shape != (size,) else " with a non-finite entry"))
    return a


def _positive(x, name, what):
    try:
        v = float(x)
    except (TypeError, ValueError):
        v = None
    if isinstance(x, bool) or v is None or not (math.isfinite(v) and v > 0):
        raise InvalidInputError(f"{name} must be a finite number > 0 ({what}); got {x!r}")
    return v


def _excitation(excitation, n):
    if excitation is None:
        return None
    if not (isinstance(excitation, tuple | list) and len(excitation) == 2):
        raise InvalidInputError("excitation must be (amplitude, frequency_hz): amplitude a number or one per strut "
                                f"(N or N·m), frequency in Hz; got {excitation!r}")
    amp, f = excitation
    try:
        a = np.array(amp, dtype=float)
    except (TypeError, ValueError):
        a = None
    if a is not None and a.ndim == 0:
        a = np.full(n, float(a))
    if a is None or a.shape != (n,) or not np.all(np.isfinite(a)):
        raise InvalidInputError(f"excitation amplitude must be a number or {n} finite numbers (N or N·m); got {amp!r}")
    try:
        fv = float(f)
    except (TypeError, ValueError):
        fv = None
    if isinstance(f, bool) or fv is None or not (math.isfinite(fv) and fv >= 0):
        raise InvalidInputError(f"excitation frequency must be a finite number ≥ 0 (Hz); got {f!r}")
    return a, fv


def simulate_flexible(robot, flexibility=None, pose=None, *, duration, period=1e-3, dt=None, x0=None, V0=None,
                      excitation=None, damping=None, gain=None, cutoff_hz=0.0, iff_state0=None,
                      check_limits=True) -> FlexibleSimulation:
    """Simulate the platform on its nonlinear flexible struts in the compiled closed loop (module docstring).

    The struts (spring k ∥ damper c ∥ actuator, about the preload f₀ of the static pose X₀) are evaluated at
    every RKMK4 stage; the actuator force τ is a sampled law held over the period: IFF or DVF on every strut
    (``damping``), plus an optional sinusoidal command.  Without ``x0``, ``V0`` or an excitation the platform
    stays at X₀ (an equilibrium).

    Parameters
    ----------
    robot : model of any family with dynamics, Mechanism, or a `linear.LinearModel`
        With a LinearModel its pose, strut model, J and f₀ are used (then give no flexibility or pose).
    flexibility : StrutFlexibility, optional
        As `linear.linearize`; its series stiffness must be inf (module docstring).
    pose : native pose, optional
        The static pose X₀ (default home).
    duration : float
        s; the record has K = round(duration / period) + 1 samples, t_k = k T.
    period : float
        The control period T, s (the law and the excitation are sampled and held over it).
    dt : float, optional
        Plant step, s; T must be an integer multiple.  Default: the largest T / N with ω_max dt ≤
        `MAX_STEP_ANGLE` for the highest undamped mode ω_max of the linear model.
    x0 : array_like (m,), optional
        Initial pose deviation from X₀ in the pose-space components (m, rad; the `linear.LinearModel` x:
        p = p₀ + δp, R = exp([δθ]×) R₀).
    V0 : array_like (m,), optional
        Initial pose-space twist (m/s, rad/s).
    excitation : (amplitude, frequency_hz), optional
        The sinusoidal actuator command a sin(2π f t_k): a number or one amplitude per strut (N or N·m), the
        frequency in Hz, below the Nyquist frequency 1/(2T).
    damping : {None, "iff", "dvf"}
        The decentralised law on every strut (`STRUT_LAWS`); None: none (τ is the excitation alone).
    gain : float or array_like (n,)
        g ≥ 0 per strut: IFF 1/s, DVF N·s/m (N·m·s/rad for revolute struts).  Required with ``damping``.
    cutoff_hz : float
        IFF only: the leak ω_c = 2π cutoff_hz of the integrator g/(s + ω_c), Hz (`damping.controller`).
    iff_state0 : array_like (n,), optional
        IFF only: the integrators' initial state ξ (N·s); the actuator force before t₀ is −g ξ.
    check_limits : bool
        End the run (status STROKE_LIMIT) when an actuated joint leaves its range.

    Returns
    -------
    FlexibleSimulation

    Raises
    ------
    InvalidInputError
        A finite series stiffness k_s, a bad argument (named), and the errors of `linear.linearize` (no
        flexibility, no dynamics, an unreachable pose).
    SingularityError
        J_q or J_x singular at X₀.

    Notes
    -----
    M(X) V̇ + h(X, V) = J_xᵀ J_q⁻ᵀ (τ + f₀ − k (q − q₀) − c q̇) + F (Taghirad §4.3 eq. 25, §5), integrated by
    RKMK4 on R³ × SO(3) (errata 5.28) with the strut wrench evaluated per stage; τ from the law at t_k, held.

    References
    ----------
    Taghirad §4.3 (eq. 25), §4.7 (eq. 35), §5; errata 5.28; Preumont (IFF, DVF).
    """
    if isinstance(robot, LinearModel):
        if flexibility is not None or pose is not None:
            raise InvalidInputError("simulate_flexible of a LinearModel takes no flexibility or pose (they are the "
                                    "model's)")
        lin = robot
    else:
        lin = linearize(robot, flexibility, pose)
    flex = lin.flexibility
    if np.any(np.isfinite(flex.k_s)):
        raise InvalidInputError(
            "simulate_flexible models rigid force sensors only (series_stiffness = inf): a finite series stiffness "
            "k_s adds an internal state per strut (c u̇ = τ − (k + k_s) u + k_s δq) that the strut wrench, a function "
            f"of the platform state, cannot carry (got series_stiffness {flex.k_s.tolist()}); use "
            "StrutFlexibility(stiffness, damping) (series_stiffness=inf)")
    mech = lin.mech
    n, m = lin.n, lin.m
    duration = _positive(duration, "duration", "s")
    period = _positive(period, "period", "the control period, s")
    K = int(round(duration / period)) + 1
    if K < 2:
        raise InvalidInputError(f"duration ({duration:g} s) must be at least one period ({period:g} s)")
    if K > _MAX_SAMPLES:
        raise InvalidInputError(f"duration / period = {K - 1} samples; at most {_MAX_SAMPLES} are allowed")
    if dt is None:
        w_max = float(np.sqrt(np.max(np.abs(_undamped(lin.M, lin.K)[0]))))
        dt = period / max(1, math.ceil(w_max * period / MAX_STEP_ANGLE))
    else:
        dt = _positive(dt, "dt", "the plant step, s")
    x0 = np.zeros(m) if x0 is None else _finite_vector(x0, "x0", m, f"the initial pose deviation {lin.coordinates}")
    V0 = np.zeros(m) if V0 is None else _finite_vector(V0, "V0", m, "the initial twist")
    exc = _excitation(excitation, n)
    if exc is not None and exc[1] >= 0.5 / period:
        raise InvalidInputError(f"excitation frequency {exc[1]:g} Hz must be below the Nyquist frequency "
                                f"{0.5 / period:g} Hz of the period {period:g} s")
    if damping is not None and damping not in STRUT_LAWS:
        raise InvalidInputError(f"damping must be None or one of {sorted(STRUT_LAWS)}; got {damping!r}")
    if damping is None and gain is not None:
        raise InvalidInputError("gain needs damping='iff' or 'dvf'")
    if damping is not None and gain is None:
        raise InvalidInputError(f"damping={damping!r} needs a gain (a number or one per strut, ≥ 0)")
    if damping != "iff" and (cutoff_hz != 0.0 or iff_state0 is not None):
        raise InvalidInputError("cutoff_hz and iff_state0 are options of damping='iff' only")
    options = {"gain": 0.0 if gain is None else gain}
    if exc is not None:
        options.update(excitation_amplitude=exc[0], excitation_hz=exc[1])
    if damping == "iff":
        q0, _ = mech.joints_at(lin.p, lin.R)
        options.update(cutoff_hz=cutoff_hz, stiffness=flex.k, damping=flex.c, rest_lengths=q0, preload=lin.f0)
        if iff_state0 is not None:
            options["state0"] = iff_state0
    name = STRUT_LAWS.get(damping, "strut_dvf")
    register_strut_laws()
    try:
        laws.prepare(mech, name, Kp=0.0, Kd=0.0, options=options, period=period)
    except InvalidInputError as exc_:  # the option names are this function's arguments
        msg = str(exc_)
        for key, arg in (("options['gain']", "gain"), ("options['cutoff_hz']", "cutoff_hz"),
                         ("options['state0']", "iff_state0")):
            msg = msg.replace(key, arg)
        raise InvalidInputError(msg) from None
    q0 = mech.joints_at(lin.p, lin.R)[0]  # the pose is reachable: `linearize` checked it
    env = FK.FlexStruts(mech._desc, kernel_array(flex.k, dtype=float), kernel_array(flex.c, dtype=float),
                        kernel_array(q0, dtype=float), kernel_array(lin.f0, dtype=float))
    t = np.arange(K) * period
    ref = MotionReference(t, np.repeat(lin.p[None], K, axis=0), np.repeat(lin.R[None], K, axis=0), np.zeros((K, m)),
                          np.zeros((K, m)))
    p_start, R_start = _embed(mech.pose_space, lin.p, lin.R, x0)
    res = run_closed_loop(mech, ref, controller=name, Kp=0.0, Kd=0.0, options=options, dt=dt, saturate=False,
                          check_limits=check_limits, pose0=mech.pose_space.from_embedded(p_start, R_start), V0=V0,
                          environment=env)
    P, R, V = (kernel_array(a, dtype=float) for a in (res.p, res.R, res.V))
    qd = np.empty((P.shape[0], n))
    f = np.empty((P.shape[0], n))
    FK.strut_states(env, P, R, V, qd, f)
    d6 = np.concatenate([P - lin.p, so3.log(R @ lin.R.T)], axis=-1)
    x = d6[:, list(mech.pose_space.indices)]
    return FlexibleSimulation(res.t, x, P, R, V, res.q, qd, f, res.tau, name, res.law_state, res.status, res.message,
                              lin, period, float(dt), exc)
