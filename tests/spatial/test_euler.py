"""Tests of spatial.euler: all 12 sequences, intrinsic/extrinsic, branches, gimbal lock (errata 2.4-2.8)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from parallel_robots.conventions import BOOK_EULER_NAMES, EULER_SEQUENCES
from parallel_robots.exceptions import ConventionError, GimbalLockWarning, InvalidInputError
from parallel_robots.spatial import euler_to_matrix, matrix_to_euler, rot_x, rot_y, rot_z

from .helpers import random_rotations

ALL_SEQS = [s for s in EULER_SEQUENCES] + [s.lower() for s in EULER_SEQUENCES]
PROPER = {s for s in ALL_SEQS if s[0].lower() == s[2].lower()}


def _angles(rng, n, seq):
    """Random angles away from gimbal lock (middle angle in the principal range)."""
    a = rng.uniform(-np.pi, np.pi, (n, 3))
    if seq in PROPER:
        a[:, 1] = rng.uniform(0.05, np.pi - 0.05, n)
    else:
        a[:, 1] = rng.uniform(-np.pi / 2 + 0.05, np.pi / 2 - 0.05, n)
    return a


@pytest.mark.parametrize("seq", ALL_SEQS)
def test_euler_to_matrix_matches_scipy(rng, seq):
    ang = rng.uniform(-4, 4, (50, 3))
    np.testing.assert_allclose(euler_to_matrix(ang, seq), Rotation.from_euler(seq, ang).as_matrix(), atol=1e-15)
    deg = np.rad2deg(ang)
    np.testing.assert_allclose(euler_to_matrix(deg, seq, degrees=True), euler_to_matrix(ang, seq), atol=1e-15)


@pytest.mark.parametrize("seq", ALL_SEQS)
@pytest.mark.parametrize("branch", [0, 1])
def test_matrix_to_euler_round_trip(rng, seq, branch):
    R = random_rotations(rng, 200)
    ang = matrix_to_euler(R, seq, branch=branch)
    np.testing.assert_allclose(Rotation.from_euler(seq, ang).as_matrix(), R, atol=1e-14)
    mid = ang[:, 1]
    if seq in PROPER:
        assert np.all((mid >= 0) & (mid <= np.pi)) if branch == 0 else np.all((mid <= 0) & (mid >= -np.pi))
    else:
        inside = (mid >= -np.pi / 2) & (mid <= np.pi / 2)
        assert np.all(inside) if branch == 0 else not np.any(inside)
    assert np.all(np.abs(ang) <= np.pi + 1e-15)


@pytest.mark.parametrize("seq", ALL_SEQS)
def test_branch0_equals_scipy_as_euler(rng, seq):
    # scipy puts the middle angle in the same principal ranges as branch 0
    R = random_rotations(rng, 100)
    ref = Rotation.from_matrix(R).as_euler(seq)
    np.testing.assert_allclose(matrix_to_euler(R, seq), ref, atol=1e-12)


@pytest.mark.parametrize("seq", ALL_SEQS)
def test_branches_are_the_two_solutions(rng, seq):
    ang = _angles(rng, 50, seq)
    R = euler_to_matrix(ang, seq)
    a0 = matrix_to_euler(R, seq, branch=0)
    a1 = matrix_to_euler(R, seq, branch=1)
    np.testing.assert_allclose(a0, ang, atol=1e-12)
    wrap = lambda x: np.angle(np.exp(1j * x))
    if seq in PROPER:
        expect = np.stack([ang[:, 0] + np.pi, -ang[:, 1], ang[:, 2] + np.pi], -1)
    else:
        expect = np.stack([ang[:, 0] + np.pi, np.pi - ang[:, 1], ang[:, 2] + np.pi], -1)
    np.testing.assert_allclose(wrap(a1 - expect), 0.0, atol=1e-12)


@pytest.mark.parametrize("seq", EULER_SEQUENCES)
def test_intrinsic_equals_reversed_extrinsic(rng, seq):
    ang = rng.uniform(-np.pi, np.pi, (30, 3))
    np.testing.assert_allclose(euler_to_matrix(ang, seq), euler_to_matrix(ang[:, ::-1], seq[::-1].lower()), atol=1e-15)
    R = random_rotations(rng, 30)
    np.testing.assert_allclose(matrix_to_euler(R, seq), matrix_to_euler(R, seq[::-1].lower())[:, ::-1], atol=1e-12)


def test_book_alias_formulas(rng):
    a, b, c = rng.uniform(-np.pi, np.pi, 3)
    b_tb = 0.7
    # §2.1c: R_PRY(α, β, γ) = R_z(γ) R_y(β) R_x(α)
    for name in ("pitch-roll-yaw", "Pitch-Roll-Yaw", "fixed-xyz", " FIXED-XYZ "):
        np.testing.assert_allclose(euler_to_matrix([a, b_tb, c], name), rot_z(c) @ rot_y(b_tb) @ rot_x(a), atol=1e-15)
    # §2.1d: u-v-w = R_x(α) R_y(β) R_z(γ)
    np.testing.assert_allclose(euler_to_matrix([a, b_tb, c], "u-v-w"), rot_x(a) @ rot_y(b_tb) @ rot_z(c), atol=1e-15)
    # §2.1e: w-v-w = R_z R_y R_z;  §2.1f: w-u-w = R_z R_x R_z
    np.testing.assert_allclose(euler_to_matrix([a, 1.1, c], "w-v-w"), rot_z(a) @ rot_y(1.1) @ rot_z(c), atol=1e-15)
    np.testing.assert_allclose(euler_to_matrix([a, 1.1, c], "W-U-W"), rot_z(a) @ rot_x(1.1) @ rot_z(c), atol=1e-15)
    assert set(BOOK_EULER_NAMES) == {"pitch-roll-yaw", "fixed-xyz", "u-v-w", "w-v-w", "w-u-w"}


def _r(R, i, j):
    """Book 1-based element r_ij."""
    return R[..., i - 1, j - 1]


def test_book_inverse_formulas(rng):
    # the book's inverse solutions (§2.1c-f, + branch), verified correct by errata 2.5-2.8
    R = random_rotations(rng, 100)
    # pitch-roll-yaw
    beta = np.arctan2(-_r(R, 3, 1), np.hypot(_r(R, 1, 1), _r(R, 2, 1)))
    cb = np.cos(beta)
    ref = np.stack(
        [np.arctan2(_r(R, 3, 2) / cb, _r(R, 3, 3) / cb), beta, np.arctan2(_r(R, 2, 1) / cb, _r(R, 1, 1) / cb)], -1
    )
    np.testing.assert_allclose(matrix_to_euler(R, "pitch-roll-yaw"), ref, atol=1e-12)
    # u-v-w
    beta = np.arctan2(_r(R, 1, 3), np.hypot(_r(R, 1, 1), _r(R, 1, 2)))
    cb = np.cos(beta)
    ref = np.stack(
        [np.arctan2(-_r(R, 2, 3) / cb, _r(R, 3, 3) / cb), beta, np.arctan2(-_r(R, 1, 2) / cb, _r(R, 1, 1) / cb)], -1
    )
    np.testing.assert_allclose(matrix_to_euler(R, "u-v-w"), ref, atol=1e-12)
    # w-v-w
    beta = np.arctan2(np.hypot(_r(R, 3, 1), _r(R, 3, 2)), _r(R, 3, 3))
    sb = np.sin(beta)
    ref = np.stack(
        [np.arctan2(_r(R, 2, 3) / sb, _r(R, 1, 3) / sb), beta, np.arctan2(_r(R, 3, 2) / sb, -_r(R, 3, 1) / sb)], -1
    )
    np.testing.assert_allclose(matrix_to_euler(R, "w-v-w"), ref, atol=1e-12)
    # w-u-w
    ref = np.stack(
        [np.arctan2(_r(R, 1, 3) / sb, -_r(R, 2, 3) / sb), beta, np.arctan2(_r(R, 3, 1) / sb, _r(R, 3, 2) / sb)], -1
    )
    np.testing.assert_allclose(matrix_to_euler(R, "w-u-w"), ref, atol=1e-12)


def _lock_values(seq):
    return (0.0, np.pi) if seq in PROPER else (np.pi / 2, -np.pi / 2)


@pytest.mark.parametrize("seq", ALL_SEQS)
def test_gimbal_lock_fallback_round_trip(rng, seq):
    for beta in _lock_values(seq):
        ang = rng.uniform(-np.pi, np.pi, (20, 3))
        ang[:, 1] = beta
        R = euler_to_matrix(ang, seq)
        with pytest.warns(GimbalLockWarning, match="gimbal lock in 20 of 20"):
            got = matrix_to_euler(R, seq)
        np.testing.assert_array_equal(got[:, 0], 0.0)  # the first angle is set to 0
        np.testing.assert_allclose(euler_to_matrix(got, seq), R, atol=1e-14)
        prev = rng.uniform(-np.pi, np.pi, (20, 3))
        with pytest.warns(GimbalLockWarning, match="first angle of previous"):
            got = matrix_to_euler(R, seq, previous=prev)
        np.testing.assert_array_equal(got[:, 0], prev[:, 0])  # ... or to the previous first angle
        np.testing.assert_allclose(euler_to_matrix(got, seq), R, atol=1e-14)


def test_gimbal_lock_only_flagged_samples(rng):
    ang = np.array([[0.3, np.pi / 2, 0.4], [0.3, 0.2, 0.4]])
    R = euler_to_matrix(ang, "XYZ")
    with pytest.warns(GimbalLockWarning, match="1 of 2"):
        got = matrix_to_euler(R, "XYZ")
    np.testing.assert_allclose(got[1], ang[1], atol=1e-14)
    np.testing.assert_allclose(got[0], [0.0, np.pi / 2, 0.7], atol=1e-14)  # α + γ preserved


def test_near_gimbal_lock_round_trip_is_exact(rng):
    # just above the threshold the generic formulas + residual angle keep the matrix exact
    for cb in (1e-9, 1e-7, 1e-5):
        ang = np.array([[0.4, np.pi / 2 - cb, -1.1]])
        R = euler_to_matrix(ang, "zyx")
        got = matrix_to_euler(R, "zyx")
        np.testing.assert_allclose(euler_to_matrix(got, "zyx"), R, atol=2e-15)


def _errata_fallbacks():
    """(book name, lock values of β, γ-formula) from errata 2.5-2.8 (α = 0 in all four)."""
    return [
        ("pitch-roll-yaw", (np.pi / 2, -np.pi / 2), lambda R: np.arctan2(-_r(R, 1, 2), _r(R, 2, 2))),  # 2.5
        ("u-v-w", (np.pi / 2, -np.pi / 2), lambda R: np.arctan2(_r(R, 2, 1), _r(R, 2, 2))),  # 2.6
        ("w-v-w", (0.0, np.pi), lambda R: np.arctan2(_r(R, 2, 1), _r(R, 2, 2))),  # 2.7
        ("w-u-w", (0.0, np.pi), lambda R: np.arctan2(-_r(R, 1, 2), _r(R, 1, 1))),  # 2.8
    ]


@pytest.mark.parametrize(("name", "betas", "gamma_formula"), _errata_fallbacks())
def test_errata_fallback_formulas(rng, name, betas, gamma_formula):
    for beta in betas:
        ang = rng.uniform(-np.pi, np.pi, (30, 3))
        ang[:, 1] = beta
        R = euler_to_matrix(ang, name)
        with pytest.warns(GimbalLockWarning):
            got = matrix_to_euler(R, name)
        np.testing.assert_array_equal(got[:, 0], 0.0)
        np.testing.assert_allclose(got[:, 1], beta, atol=1e-7)
        np.testing.assert_allclose(np.angle(np.exp(1j * (got[:, 2] - gamma_formula(R)))), 0.0, atol=1e-14)


def test_errata_2_8_note_w_u_w():
    # errata 2.8: atan2(r21, r22) fails for w-u-w at β = π; atan2(−r12, r11) (our result) is right
    R = euler_to_matrix([0.0, np.pi, 0.8], "w-u-w")
    with pytest.warns(GimbalLockWarning):
        got = matrix_to_euler(R, "w-u-w")
    np.testing.assert_allclose(got[2], 0.8, atol=1e-14)
    assert not np.isclose(np.arctan2(_r(R, 2, 1), _r(R, 2, 2)), 0.8)


@pytest.mark.parametrize("seq", ["XYZ", "zyx", "ZXZ", "yzy"])
@pytest.mark.parametrize("region", [0, 1])
def test_previous_gives_continuity(rng, seq, region):
    # smooth path whose outer angles cross the ±π wrap; the middle angle stays on branch `region`
    t = np.linspace(0.0, 1.0, 400)
    phase = rng.uniform(0, 2 * np.pi, 3)
    if seq in PROPER:
        mid = (1.5 if region == 0 else -1.5) + 0.8 * np.sin(2 * np.pi * t + phase[1])
    else:
        mid = (0.4 if region == 0 else 2.2) + 0.5 * np.sin(2 * np.pi * t + phase[1])
    path = np.stack([2.5 + 2.0 * t + 0.3 * np.sin(5 * t + phase[0]), mid, -2.9 - 1.5 * t + 0.2 * np.cos(3 * t)], -1)
    R = euler_to_matrix(path, seq)
    out = np.empty_like(path)
    out[0] = path[0]
    for n in range(1, t.size):
        out[n] = matrix_to_euler(R[n], seq, previous=out[n - 1])
    np.testing.assert_allclose(out, path, atol=1e-10)
    assert np.max(np.abs(np.diff(out, axis=0))) < 0.05
    plain = matrix_to_euler(R, seq)
    if region == 0:
        # without previous the principal angles jump by ~2π at the wrap
        assert np.max(np.abs(np.diff(plain, axis=0))) > 3.0
    else:
        # without previous branch 0 is returned, not the path's branch
        assert np.min(np.abs(plain[:, 1] - path[:, 1])) > 0.1
    # batched previous: one call with previous = the path shifted by one sample
    batched = matrix_to_euler(R[1:], seq, previous=path[:-1])
    np.testing.assert_allclose(batched, path[1:], atol=1e-10)


def test_previous_in_degrees(rng):
    ang = np.array([170.0, 30.0, -175.0])
    R = euler_to_matrix(ang, "ZYX", degrees=True)
    got = matrix_to_euler(R, "ZYX", degrees=True, previous=[-185.0, 31.0, 178.0])
    np.testing.assert_allclose(got, [-190.0, 30.0, 185.0], atol=1e-10)


def test_degrees_output(rng):
    R = random_rotations(rng, 10)
    np.testing.assert_allclose(
        matrix_to_euler(R, "xyz", degrees=True), np.rad2deg(matrix_to_euler(R, "xyz")), atol=1e-12
    )


@pytest.mark.parametrize("bad", ["XYQ", "XXY", "XY", "XYZX", "", "pitch-yaw-roll", "x-y-z"])
def test_unknown_seq(bad):
    with pytest.raises(ConventionError, match="seq must"):
        euler_to_matrix([0, 0, 0], bad)
    with pytest.raises(ConventionError, match="seq must"):
        matrix_to_euler(np.eye(3), bad)


@pytest.mark.parametrize("bad", ["XyZ", "zYz", "xYZ"])
def test_mixed_case_seq(bad):
    with pytest.raises(ConventionError, match="never mixed"):
        euler_to_matrix([0, 0, 0], bad)
    with pytest.raises(ConventionError, match="never mixed"):
        matrix_to_euler(np.eye(3), bad)


def test_intrinsic_keyword():
    np.testing.assert_allclose(
        euler_to_matrix([0.1, 0.2, 0.3], "XYZ", intrinsic=True), euler_to_matrix([0.1, 0.2, 0.3], "XYZ")
    )
    euler_to_matrix([0.1, 0.2, 0.3], "pitch-roll-yaw", intrinsic=False)
    with pytest.raises(ConventionError, match="contradicts"):
        euler_to_matrix([0.1, 0.2, 0.3], "XYZ", intrinsic=False)
    with pytest.raises(ConventionError, match="contradicts"):
        matrix_to_euler(np.eye(3), "zyz", intrinsic=True)
    with pytest.raises(ConventionError, match="contradicts"):
        matrix_to_euler(np.eye(3), "u-v-w", intrinsic=False)
    with pytest.raises(ConventionError, match="intrinsic must be"):
        euler_to_matrix([0.1, 0.2, 0.3], "XYZ", intrinsic="yes")
    with pytest.raises(ConventionError, match="seq must be a string"):
        euler_to_matrix([0.1, 0.2, 0.3], 123)


def test_branch_validation():
    with pytest.raises(InvalidInputError, match="branch must be 0 or 1"):
        matrix_to_euler(np.eye(3), "XYZ", branch=2)
    with pytest.raises(InvalidInputError, match="either branch or previous"):
        matrix_to_euler(np.eye(3), "XYZ", branch=1, previous=[0, 0, 0])
    with pytest.raises(InvalidInputError, match="gimbal_tol"):
        matrix_to_euler(np.eye(3), "XYZ", gimbal_tol=-1.0)
