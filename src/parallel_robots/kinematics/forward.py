"""Forward kinematics by Newton-Raphson on SE(3) (Taghirad §3.3d; errata 3.7).

Functions: `forward_kinematics` (one solution from a guess, batched) and
`track_forward_kinematics` (a sequence of leg-length vectors with warm starts and
assembly-mode jump detection).  Both return result records with a `SolveStatus`.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from .._arrays import kernel_array
from .._status import StatusEnum
from .._validation import as_matrices, as_positive_scalar, as_rotations, as_vectors, broadcast_batch
from ..exceptions import AssemblyModeWarning, ConvergenceError, ConvergenceWarning, InvalidInputError
from ..model.robot import ParallelRobot
from . import _kernels as K
from ._common import F64, ND, SHAPE_P, SHAPE_R, check_robot

_INF = float("inf")
_new = object.__new__

__all__ = ["SolveStatus", "FKResult", "FKTrack", "forward_kinematics", "track_forward_kinematics"]


class SolveStatus(StatusEnum):  # prints as its name (`_status`)
    """Outcome of an iterative solve.  Only ``CONVERGED`` means the tolerance was met."""

    CONVERGED = K.ST_CONVERGED
    MAX_ITERATIONS = K.ST_MAX_ITER
    SINGULAR_JACOBIAN = K.ST_SINGULAR
    STALLED = K.ST_STALLED
    INVALID_LEGS = K.ST_BAD_LEGS
    INVALID_GUESS = K.ST_BAD_GUESS
    #: The iterate left float64 (inf/NaN pose or residual): never reported as converged.
    NON_FINITE = K.ST_NONFINITE


_STATUS = tuple(SolveStatus(i) for i in range(len(SolveStatus)))


class FKResult:
    """Result of `forward_kinematics` (arrays carry the batch shape of the input).

    Read-only record (a slotted class rather than a NamedTuple: it is built on every
    single-pose call, and this keeps the call within a few microseconds).

    Attributes
    ----------
    position : ndarray (..., 3)
        O_B in {A}, m.
    rotation : ndarray (..., 3, 3)
        ᴬR_B.
    status : SolveStatus or ndarray of int (...)
        `SolveStatus` for a single pose; an int array of its values for a batch.
    iterations : int or ndarray (...)
        Newton iterations used.
    residual : float or ndarray (...)
        max |l_meas,i − lᵢ(pose)| / l_meas,i at the returned pose.
    pivot_ratio : float or ndarray (...)
        Smallest |pivot| / largest |entry| of the LU factorisation of J at the last
        Newton step: a cheap conditioning indicator (0 = singular; see
        `differential.singularity_measures` for the real condition number).
    converged : bool or ndarray of bool (...)
        ``status == CONVERGED`` (residual ≤ tol).
    """

    __slots__ = ("_X", "_p", "_R", "_st", "_it", "_res", "_pv")


    def __init__(self, position, rotation, status, iterations, residual, pivot_ratio):
        self._X = None
        self._p = position
        self._R = rotation
        self._st = status
        self._it = iterations
        self._res = residual
        self._pv = pivot_ratio

    @classmethod
    def _packed(cls, X, status, iterations, residual, pivot_ratio):
        """Single-pose result from the kernel's packed (4, 3) array [p; R] (sliced on access)."""
        self = object.__new__(cls)
        self._X = X
        self._p = None
        self._R = None
        self._st = status
        self._it = iterations
        self._res = residual
        self._pv = pivot_ratio
        return self

    @property
    def position(self) -> np.ndarray:
        if self._p is None:
            self._p = self._X[0]
        return self._p

    @property
    def rotation(self) -> np.ndarray:
        if self._R is None:
            self._R = self._X[1:]
        return self._R

    @property
    def status(self):
        return self._st

    @property
    def iterations(self):
        return self._it

    @property
    def residual(self):
        return self._res

    @property
    def pivot_ratio(self):
        return self._pv

    @property
    def converged(self):
        """True where ``status == CONVERGED`` (residual ≤ tol)."""
        return self._st == SolveStatus.CONVERGED

    _fields = ("position", "rotation", "status", "iterations", "residual", "pivot_ratio")

    def _asdict(self) -> dict:
        """The fields as a dict (NamedTuple-compatible)."""
        return dict(zip(self._fields, self, strict=True))

    def __iter__(self):  # unpacking: p, R, status, iterations, residual, pivot_ratio = res
        return iter((self.position, self.rotation, self._st, self._it, self._res, self._pv))

    def __repr__(self) -> str:
        return (f"FKResult(position={self.position!r}, rotation={self.rotation!r}, status={self._st!r}, "
                f"iterations={self._it!r}, residual={self._res!r}, pivot_ratio={self._pv!r})")


def _guess(robot, p0, R0):
    p = robot.home_position if p0 is None else as_vectors(p0, "p0")
    R = robot.home_rotation if R0 is None else as_rotations(R0, "R0")
    return p, R


def _tol_iter(tol, max_iter):
    tol = as_positive_scalar(tol, "tol")
    if isinstance(max_iter, bool) or not isinstance(max_iter, int | np.integer) or max_iter < 1:
        raise InvalidInputError(f"max_iter must be a positive integer; got {max_iter!r}")
    return tol, int(max_iter)


def _raise_bad(st, l, p0, R0):
    if st == K.ST_BAD_LEGS:
        bad = [float(x) for x in np.ravel(l) if not (0 < x <= K.MAX_POSITION)]
        raise InvalidInputError(f"l must hold finite, positive leg lengths ≤ {K.MAX_POSITION:g} m; got {bad[0]!r}")
    raise InvalidInputError(f"the initial guess (p0, R0) must be finite, with |p0ᵢ| ≤ {K.MAX_POSITION:g} m "
                            "and R0 a rotation matrix")


def forward_kinematics(robot, l, *, p0=None, R0=None, tol=1e-12, max_iter=50, raise_on_failure=False) -> FKResult:
    """Pose of the platform from its leg lengths, one assembly mode (Taghirad §3.3d).

    Newton-Raphson on SE(3) from a guess (errata 3.7): r = L − L(p, R), solve
    J δX = r with δX = [δp; δθ], update p ← p + δp, R ← exp([δθ]×) R (never through
    Euler angles), with step halving when the residual would grow.

    Parameters
    ----------
    robot : ParallelRobot
    l : array_like, shape (..., n)
        Measured leg lengths, m: finite, > 0 and ≤ 1e9 m (`InvalidInputError` otherwise).
    p0 : array_like (..., 3), optional, keyword-only
        Initial guess of O_B in {A}; default the robot's home position.  |p0ᵢ| ≤ 1e9 m.
    R0 : array_like (..., 3, 3), optional, keyword-only
        Initial guess of ᴬR_B; default the home rotation.
    tol : float
        Convergence when max |rᵢ| / lᵢ ≤ tol (relative leg-length residual).
    max_iter : int
        Newton iterations at most.
    raise_on_failure : bool
        Raise `ConvergenceError` instead of warning when a solve fails.

    Returns
    -------
    FKResult
        ``position``, ``rotation``, ``status``, ``iterations``, ``residual``, ``pivot_ratio``.

    Warns
    -----
    ConvergenceWarning
        Some solve did not converge (and ``raise_on_failure`` is false).

    Notes
    -----
    The solution found is the assembly mode the iteration is attracted to from the
    guess; ``status`` is ``CONVERGED`` only if the residual meets ``tol`` at a finite
    pose (an iterate that overflows ends as ``NON_FINITE``, or ``STALLED``).  The single
    pose path is one compiled call: ~1-3 µs with a warm start (see ``benchmarks/``).

    References
    ----------
    Taghirad §3.3d; errata 3.7 (Newton-Raphson on the twist).

    Examples
    --------
    >>> import numpy as np
    >>> from parallel_robots import default_hexapod, leg_lengths, forward_kinematics
    >>> r = default_hexapod()
    >>> l = leg_lengths(r, [0.05, 0.0, 1.02], np.eye(3))
    >>> res = forward_kinematics(r, l)
    >>> bool(res.converged), res.position.round(6) + 0.0  # + 0.0 turns -0.0 into 0.0
    (True, array([0.05, 0.  , 1.02]))
    """
    # Fast path (one pose, float64 arrays, float tol, int max_iter): a single compiled call.
    # The kernel itself checks that l is finite and positive and that R0 is a rotation.
    # Exact type and dtype tests only (issue 15: the whole gate costs ~0.3 µs).
    if (type(l) is ND and type(robot) is ParallelRobot and type(tol) is float and type(max_iter) is int
            and l.dtype == F64 and l.shape == (robot.n_legs,)
            and (p0 is None or (type(p0) is ND and p0.dtype == F64 and p0.shape == SHAPE_P))
            and (R0 is None or (type(R0) is ND and R0.dtype == F64 and R0.shape == SHAPE_R))
            and 0.0 < tol < _INF and max_iter >= 1):
        # writable arrays only (`_arrays.kernel_array`: a read-only one would compile the kernel again)
        pg = robot._kernel_home_p if p0 is None else (p0 if p0.flags.writeable else p0.copy())
        Rg = robot._kernel_home_R if R0 is None else (R0 if R0.flags.writeable else R0.copy())
        X, st, it, res, pv = K.fk_single(robot._kernel_ab, l if l.flags.writeable else l.copy(), pg, Rg, tol,
                                         max_iter)
        out = _new(FKResult)
        out._X = X
        out._p = None
        out._R = None
        out._st = _STATUS[st]
        out._it = it
        out._res = res
        out._pv = pv
        if st != K.ST_CONVERGED:
            if K.ST_BAD_LEGS <= st <= K.ST_BAD_GUESS:
                _raise_bad(st, l, pg, Rg)
            _fail(out, raise_on_failure, tol)
        return out
    check_robot(robot)
    n = robot.n_legs
    tol, max_iter = _tol_iter(tol, max_iter)
    lf = as_vectors(l, "l", n, finite=False)
    if lf.ndim == 1:
        pg = robot.home_position if p0 is None else as_vectors(p0, "p0", finite=False)
        Rg = robot.home_rotation if R0 is None else as_matrices(R0, "R0", (3, 3), finite=False)
        if pg.shape == (3,) and Rg.shape == (3, 3):
            X, st, it, res, pv = K.fk_single(robot._kernel_ab, kernel_array(lf), kernel_array(pg),
                                             kernel_array(Rg), tol, max_iter)
            if K.ST_BAD_LEGS <= st <= K.ST_BAD_GUESS:
                _raise_bad(st, lf, pg, Rg)
            out = FKResult._packed(X, _STATUS[st], it, res, pv)
            if st != K.ST_CONVERGED:
                _fail(out, raise_on_failure, tol)
            return out
    # Batched path
    pg = robot.home_position if p0 is None else as_vectors(p0, "p0", finite=False)
    Rg = robot.home_rotation if R0 is None else as_matrices(R0, "R0", (3, 3), finite=False)
    batch, (lb, pb, Rb) = broadcast_batch((lf, 1, "l"), (np.asarray(pg, float), 1, "p0"),
                                          (np.asarray(Rg, float), 2, "R0"))
    N = int(np.prod(batch)) if batch else 1
    Lf = kernel_array(lb.reshape(N, n))
    P0 = kernel_array(pb.reshape(N, 3))
    RR0 = kernel_array(Rb.reshape(N, 3, 3))
    P = np.empty((N, 3))
    RR = np.empty((N, 3, 3))
    st = np.empty(N, dtype=np.int64)
    it = np.empty(N, dtype=np.int64)
    res = np.empty(N)
    pv = np.empty(N)
    K.fk_newton_batch(robot.a_A, robot.b_B, Lf, P0, RR0, tol, max_iter, P, RR, st, it, res, pv)
    bad_in = (st >= K.ST_BAD_LEGS) & (st <= K.ST_BAD_GUESS)
    if np.any(bad_in):
        k = int(np.argmax(bad_in))
        _raise_bad(int(st[k]), Lf[k], P0[k], RR0[k])
    out = FKResult(P.reshape(batch + (3,)), RR.reshape(batch + (3, 3)), st.reshape(batch), it.reshape(batch),
                   res.reshape(batch), pv.reshape(batch))
    if np.any(st != K.ST_CONVERGED):
        _fail(out, raise_on_failure, tol)
    return out


def _fail(res: FKResult, raise_on_failure: bool, tol: float) -> None:
    st = np.asarray(res.status)
    bad = int(np.count_nonzero(st != K.ST_CONVERGED))
    first = _STATUS[int(np.ravel(st)[np.argmax(np.ravel(st) != K.ST_CONVERGED)])]
    r = float(np.max(np.ravel(res.residual)[np.ravel(st) != K.ST_CONVERGED]))
    msg = (f"forward kinematics did not converge for {bad} of {st.size} pose(s) "
           f"(first status {first.name}, residual {r:.3g} > tol {tol:g}); "
           "try a guess closer to the solution (e.g. the previous sample) or check the leg lengths")
    if raise_on_failure:
        raise ConvergenceError(msg)
    warnings.warn(msg, ConvergenceWarning, stacklevel=3)


@dataclass(frozen=True)
class FKTrack:
    """Result of `track_forward_kinematics` for T samples.

    Attributes
    ----------
    position : ndarray (T, 3)
    rotation : ndarray (T, 3, 3)
    status : ndarray of int (T,)
        `SolveStatus` values.
    iterations : ndarray (T,)
    residual : ndarray (T,)
    det_J : ndarray (T,)
        det J at each solution (m³); a sign change means the path crossed between
        assembly modes (through or across a forward singularity, §4.5b).
    mode_jump : ndarray of bool (T,)
        Sample k is suspected to be on another assembly mode than sample k − 1: det J
        changed sign, or the pose step differs from the first-order prediction
        J⁻¹ ΔL by more than ``jump_ratio`` times the predicted step.
    """

    position: np.ndarray
    rotation: np.ndarray
    status: np.ndarray
    iterations: np.ndarray
    residual: np.ndarray
    det_J: np.ndarray
    mode_jump: np.ndarray

    @property
    def converged(self) -> np.ndarray:
        return self.status == SolveStatus.CONVERGED


def track_forward_kinematics(robot, L, *, p0=None, R0=None, tol=1e-12, max_iter=50, jump_ratio=0.5,
                             raise_on_failure=False) -> FKTrack:
    """Forward kinematics along a sequence of leg lengths, warm-started (errata 3.7).

    Sample k starts Newton's method from the solution of sample k − 1 (the first from
    ``p0, R0``, default home), so the solver follows one assembly mode along a smooth
    motion.

    Parameters
    ----------
    robot : ParallelRobot
    L : array_like, shape (T, n)
        Leg lengths at successive samples, m.
    p0, R0 : array_like (3,), (3, 3), optional, keyword-only
        Guess for the first sample; default the home pose.
    tol, max_iter, raise_on_failure
        As in `forward_kinematics`.
    jump_ratio : float
        Threshold of the jump test (see `FKTrack.mode_jump`); steps are compared in the
        scaled norm ‖[δp; L_c δθ]‖ with L_c the robot's characteristic length.

    Returns
    -------
    FKTrack

    Warns
    -----
    AssemblyModeWarning
        Some sample was flagged in ``mode_jump``.
    ConvergenceWarning
        Some sample did not converge.

    References
    ----------
    Taghirad §3.3d, §4.5b; errata 3.7.
    """
    check_robot(robot)
    n = robot.n_legs
    tol, max_iter = _tol_iter(tol, max_iter)
    jump_ratio = as_positive_scalar(jump_ratio, "jump_ratio")
    Lf = as_vectors(L, "L", n)
    if Lf.ndim != 2:
        raise InvalidInputError(f"L must have shape (T, {n}); got shape {Lf.shape}")
    if not np.all((Lf > 0) & (Lf <= K.MAX_POSITION)):
        raise InvalidInputError(f"L must hold positive leg lengths ≤ {K.MAX_POSITION:g} m")
    pg, Rg = _guess(robot, p0, R0)
    if pg.shape != (3,) or Rg.shape != (3, 3):
        raise InvalidInputError("p0 and R0 must be a single pose, shapes (3,) and (3, 3)")
    T = Lf.shape[0]
    Lc = kernel_array(Lf)
    P = np.empty((T, 3))
    RR = np.empty((T, 3, 3))
    st = np.empty(T, dtype=np.int64)
    it = np.empty(T, dtype=np.int64)
    res = np.empty(T)
    det = np.empty(T)
    jump = np.zeros(T, dtype=np.bool_)
    K.fk_track(robot.a_A, robot.b_B, Lc, kernel_array(pg), kernel_array(Rg), tol, max_iter,
               float(robot.characteristic_length), jump_ratio, P, RR, st, it, res, det, jump)
    out = FKTrack(P, RR, st, it, res, det, jump)
    if np.any(st != K.ST_CONVERGED):
        k = int(np.argmax(st != K.ST_CONVERGED))
        msg = (f"tracking forward kinematics failed at {int(np.sum(st != 0))} of {T} samples "
               f"(first at sample {k}: {_STATUS[int(st[k])].name}, residual {res[k]:.3g})")
        if raise_on_failure:
            raise ConvergenceError(msg)
        warnings.warn(msg, ConvergenceWarning, stacklevel=2)
    if np.any(jump):
        ks = np.nonzero(jump)[0]
        warnings.warn(f"forward kinematics may have jumped to another assembly mode at sample(s) {ks[:10].tolist()}"
                      " (det J sign change or unexpectedly large step)", AssemblyModeWarning, stacklevel=2)
    return out
