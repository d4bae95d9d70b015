"""Shared fixtures and independent helpers for the model / kinematics / differential /
statics / stiffness tests (STYLE B9.1).

The helpers use numpy and scipy only (``scipy.linalg.expm`` for rotations), never
``parallel_robots.spatial``, so that they are an independent reference.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

import parallel_robots as pr
from parallel_robots.exceptions import GeometryError

# When a property test fails, Hypothesis' pytest plugin imports libcst (to suggest an
# @example patch), and the installed libcst emits a DeprecationWarning on import; with
# ``filterwarnings = error`` that turns the failure into an INTERNALERROR that hides it.
# Import it once here, quietly, so a failing property test is reported normally.
with warnings.catch_warnings():
    warnings.simplefilter("ignore", DeprecationWarning)
    try:
        import hypothesis.extra._patching  # noqa: F401
    except ImportError:
        pass


# Numba compiles a kernel on its first call (seconds on a cold cache, as in CI): Hypothesis'
# 200 ms deadline would turn that into a spurious failure, so no test of ours has a deadline.
from hypothesis import settings as _hyp_settings  # noqa: E402

_hyp_settings.register_profile("parallel-robots", deadline=None)
_hyp_settings.load_profile("parallel-robots")


# Longest files first (pytest-xdist hands out whole files, in collection order with --no-loadscope-reorder,
# pyproject's addopts): a long file left for the end keeps one worker busy after the other has finished (68 s
# apart in a cold CI run of 2026-12-25, the busy-machine test starting last).  Seconds per file measured in that
# run (fresh clone, empty numba cache, 2 workers); a scheduling hint only: a wrong or missing entry costs balance,
# never a result.  The other files keep their order.  The busy-machine test is left out on purpose: run first,
# its CPU hogs slowed the other worker's cold compiles and its own sub-tests compiled under them (104 s against
# 74 s, the whole run 613 s against 584 s); in collection order it runs after the heavy files, on a warm cache.
_FILE_SECONDS = {
    "tests/cli/test_exit_status.py": 83, "tests/report/test_browser.py": 60,
    "tests/mechanism/test_control.py": 59, "tests/cueing/test_server.py": 51, "tests/meta/test_docstrings.py": 48,
    "tests/mujoco/test_arch_mjcf.py": 47, "tests/mechanism/test_laws.py": 46,
    "tests/control/test_force_scenario.py": 45, "tests/cueing/test_mpc.py": 44, "tests/test_examples.py": 43,
    "tests/control/test_force_control.py": 37,
    "tests/mechanism/test_cli_simulate.py": 34, "tests/design/test_design.py": 29, "tests/cueing/test_stream.py": 26,
    "tests/cli/test_kill.py": 26, "tests/workspace/test_sweep.py": 20,
}


def pytest_collection_modifyitems(config, items):
    """Order the collected tests by file, longest files first (`_FILE_SECONDS`); stable otherwise."""
    root = config.rootpath

    def seconds(item):
        try:
            return _FILE_SECONDS.get(item.path.relative_to(root).as_posix(), 0)
        except ValueError:
            return 0

    items.sort(key=lambda item: -seconds(item))


@pytest.fixture
def rng():
    """Seeded generator: every random test is reproducible."""
    return np.random.default_rng(0)


@pytest.fixture(scope="session")
def robot():
    """The embedded default hexapod (radii 1.0 / 0.6 m, ±15°, home height 1.0 m)."""
    return pr.default_hexapod()


@pytest.fixture(scope="session")
def home(robot):
    """Home pose ``(p, R)`` of the default hexapod (writable copies)."""
    return np.array(robot.home_position), np.array(robot.home_rotation)


# --------------------------------------------------------------------------- helpers
def skew(w):
    """[w]× for a single 3-vector."""
    x, y, z = w
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def perturb(p, R, xi, h):
    """Pose moved by the twist ``h·xi`` on the manifold: p + h v, exp(h [ω]×) R (ω spatial)."""
    xi = np.asarray(xi, dtype=float)
    return np.asarray(p) + h * xi[:3], expm(h * skew(xi[3:])) @ np.asarray(R)


def legs_ref(robot, p, R):
    """Leg vectors and lengths written independently: d = p + R b − a, l = ‖d‖ (batched)."""
    p = np.asarray(p, dtype=float)
    R = np.asarray(R, dtype=float)
    d = p[..., None, :] + np.einsum("...ij,nj->...ni", R, robot.b_B) - robot.a_A
    return d, np.linalg.norm(d, axis=-1)


def jacobian_ref(robot, p, R):
    """Rows [ŝᵀ, (R b × ŝ)ᵀ] (errata C-7), written independently, single pose."""
    d, l = legs_ref(robot, p, R)
    s = d / l[:, None]
    bA = np.asarray(R) @ robot.b_B.T
    return np.hstack([s, np.cross(bA.T, s)])


def poses_near(robot, rng, n, max_trans=0.15, max_angle_deg=15.0):
    """``n`` random poses around home: translations ±max_trans, rotation vectors up to max_angle."""
    p = robot.home_position + rng.uniform(-max_trans, max_trans, (n, 3))
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    ang = rng.uniform(0.0, np.radians(max_angle_deg), (n, 1))
    R = Rotation.from_rotvec(axis * ang).as_matrix() @ robot.home_rotation
    return p, R


def reachable_poses(robot, rng, n, **kw):
    """``n`` random poses near home that pass `feasibility` (stroke, cones, collisions)."""
    p, R = poses_near(robot, rng, 4 * n + 20, **kw)
    ok = pr.feasibility(robot, p, R).feasible
    assert ok.sum() >= n, "too few feasible poses drawn; widen the sample"
    return p[ok][:n], R[ok][:n]


def general_robot(seed, *, min_dexterity=0.05):
    """A random general 6-6 geometry, or None when it is invalid or badly conditioned.

    Base points on a circle of radius 0.8-1.2 m at random angles, platform points on a
    circle of radius 0.3-0.7 m at random angles, home height 0.8-1.2 m (O_B on the base
    axis, identity rotation), stroke ±40 % around the home legs, per-leg random stiffness
    and force limits.  Geometries whose length-scaled home Jacobian has
    σ_min/σ_max < ``min_dexterity`` (checked with numpy) are discarded: the finite
    difference and Newton tolerances of the tests assume a well-conditioned J.
    """
    g = np.random.default_rng(seed)
    rb, rp, h = g.uniform(0.8, 1.2), g.uniform(0.3, 0.7), g.uniform(0.8, 1.2)
    ta, tb = g.uniform(0.0, 2 * np.pi, 6), g.uniform(0.0, 2 * np.pi, 6)
    a = np.c_[rb * np.cos(ta), rb * np.sin(ta), np.zeros(6)]
    b = np.c_[rp * np.cos(tb), rp * np.sin(tb), np.zeros(6)]
    p0 = np.array([0.0, 0.0, h])
    lh = np.linalg.norm(p0 + b - a, axis=1)
    try:
        r = pr.from_points(
            a, b, leg_length=(0.6 * lh.min(), 1.4 * lh.max()), home_position=p0,
            stiffness=g.uniform(1e6, 1e7, 6), force=np.c_[-g.uniform(1e3, 5e3, 6), g.uniform(1e3, 5e3, 6)],
            name=f"general-{seed}",
        )
    except GeometryError:
        return None
    J = jacobian_ref(r, r.home_position, r.home_rotation)
    J[:, 3:] /= r.characteristic_length
    sv = np.linalg.svd(J, compute_uv=False)
    return r if sv[-1] / sv[0] >= min_dexterity else None


def general_robots(count, start=0):
    """The first ``count`` valid `general_robot` geometries from seed ``start`` on."""
    out, seed = [], start
    while len(out) < count:
        r = general_robot(seed)
        if r is not None:
            out.append(r)
        seed += 1
    return out


def _same(x, y):
    if dataclasses.is_dataclass(x) and dataclasses.is_dataclass(y):
        return type(x) is type(y) and all(_same(getattr(x, f.name), getattr(y, f.name)) for f in dataclasses.fields(x))
    if isinstance(x, np.ndarray | list | tuple | float | int) and not isinstance(x, bool):
        return np.shape(x) == np.shape(y) and np.array_equal(x, y)
    return x == y


def robot_differences(r1, r2):
    """Names of the attributes in which two robots differ (for assertion messages)."""
    out = []
    for k in sorted(set(vars(r1)) | set(vars(r2))):
        x, y = getattr(r1, k, None), getattr(r2, k, None)
        if not _same(x, y):
            extra = ""
            if isinstance(x, np.ndarray) and isinstance(y, np.ndarray) and x.shape == y.shape:
                extra = f" (max |Δ| = {np.max(np.abs(x - y)):.3g})"
            out.append(k + extra)
    return out


@pytest.fixture(scope="module")
def dask_client():
    """A dask.distributed client on an in-process LocalCluster (2 workers × 1 thread).

    ``processes=False`` starts in < 1 s; the tasks still go through the scheduler, are pickled
    by key and come back in completion order.  The cluster start is retried twice: on this
    shared CI machine a start has been seen to time out once ("Cluster closed without starting
    up") — an environment hiccup, not a property of our code, which these tests examine after
    the start.  dask is in the ``test`` extra, so a missing install fails rather than skips.
    """
    import distributed

    last = None
    for _ in range(3):
        try:
            cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                               dashboard_address=":0")
        except Exception as exc:  # noqa: BLE001 - retried, then re-raised
            last = exc
            _collect_half_built_clusters()
            continue
        with cluster, distributed.Client(cluster) as client:
            yield client
        del cluster
        _collect_half_built_clusters()
        return
    raise last


def _collect_half_built_clusters():
    """Collect now, warnings off, any cluster whose start failed under load: its ``__del__`` warns
    "unclosed cluster" (ResourceWarning), and with ``filterwarnings = error`` that would fail whichever
    later test happened to be running when the garbage collector reached it."""
    import gc
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ResourceWarning)
        gc.collect()
