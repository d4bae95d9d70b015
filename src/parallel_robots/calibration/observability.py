"""Identifiability and observability of the calibration parameters (beyond the book: issue 18).

The whitened, scaled identification Jacobian A (M × F: M whitened residuals, F free parameters
in the scaled units of `ParameterModel.scale`) has the SVD A = U Σ Vᵀ, σ₁ ≥ … ≥ σ_F.  Then

* a direction vⱼ with σⱼ < ``rank_tol`` σ₁ cannot be identified from the data: a parameter with a
  (numerically) zero column has *no effect* on the measurements, and the null-space vectors that
  mix several parameters are *redundant combinations* (e.g. the tracker frame's pose against a
  rigid motion of all the base joints).  Both are named;
* the covariance of the scaled parameters is V Σ⁻² Vᵀ on the identifiable subspace (unit-variance
  whitened residuals);
* the observability indices of the literature, as collected by Sun & Hollerbach (ICRA 2008,
  "Observability index selection for robot calibration"), on the singular values of the
  identifiable subspace (L = rank, M rows):

  ====  ===========================================  ==============================
  O1    (σ₁ σ₂ … σ_L)^{1/L} / √M                     Borm & Menq 1991
  O2    σ_L / σ₁  (inverse condition number)          Driels & Pathre 1990
  O3    σ_L  (minimum singular value)                  Nahvi, Hollerbach & Hayward 1994
  O4    σ_L² / σ₁  (noise amplification index)         Nahvi & Hollerbach 1996
  O5    1 / (1/σ₁ + … + 1/σ_L)                         Sun & Hollerbach 2008
  ====  ===========================================  ==============================

  With whitened rows, O3 = 1 / (largest standard deviation of a scaled parameter combination).
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["Observability", "observability", "INDICES", "indices_of"]

#: the observability indices (`Observability.indices`)
INDICES = ("O1", "O2", "O3", "O4", "O5")


def indices_of(s, M: int) -> dict:
    """O1–O5 of the singular values ``s`` (L,) > 0 of an M-row Jacobian (module docstring table)."""
    s = np.sort(np.asarray(s, dtype=float))[::-1]
    if s.size == 0 or not s[-1] > 0:
        return dict.fromkeys(INDICES, 0.0)
    L = s.size
    return {"O1": float(np.exp(np.mean(np.log(s))) / np.sqrt(M)), "O2": float(s[-1] / s[0]), "O3": float(s[-1]),
            "O4": float(s[-1] ** 2 / s[0]), "O5": float(1.0 / np.sum(1.0 / s))} if L else dict.fromkeys(INDICES, 0.0)


@dataclasses.dataclass(frozen=True, eq=False)
class Observability:
    """SVD of the identification Jacobian and what it says (module docstring).

    Attributes
    ----------
    names : tuple of str (F,)
        The free parameters, in the Jacobian's column order.
    singular_values : ndarray (F,)
        All σ, descending (the unidentifiable ones included).
    V : ndarray (F, F)
        Right singular vectors (columns).
    rank : int
        Number of identifiable directions.
    rows : int
        M, the whitened residuals.
    no_effect : tuple of str
        Parameters that do not change any residual.
    combinations : tuple of dict
        One per null-space direction that mixes parameters: ``{"parameters": [...], "coefficients":
        [...]}`` (the entries above 1e-6 of the largest, in scaled units), from a basis of the null space in
        reduced row echelon form (one pivot parameter per combination, so that they read simply).
    indices : dict
        O1–O5 on the identifiable subspace, and ``condition`` = σ₁ / σ_L.
    """

    names: tuple
    singular_values: np.ndarray
    V: np.ndarray
    U: np.ndarray
    rank: int
    rows: int
    no_effect: tuple
    combinations: tuple
    indices: dict

    @classmethod
    def empty(cls, pm):
        names = tuple(np.asarray(pm.names, dtype=object)[pm.free])
        F = len(names)
        return cls(names, np.zeros(F), np.eye(F), np.zeros((0, F)), 0, 0, (), (),
                   dict(dict.fromkeys(INDICES, 0.0), condition=float("inf")))

    @property
    def redundant(self) -> bool:
        """Some direction cannot be identified."""
        return self.rank < len(self.names)

    def solve(self, r):
        """Least-squares x of A x ≈ r on the identifiable subspace (minimum norm across the rest)."""
        L = self.rank
        s = self.singular_values[:L]
        return self.V[:, :L] @ ((self.U[:, :L].T @ r) / s)

    def covariance_scaled(self):
        """V Σ⁻² Vᵀ on the identifiable subspace (F, F), scaled units, unit-variance rows."""
        L = self.rank
        Vl = self.V[:, :L]
        return (Vl / self.singular_values[:L] ** 2) @ Vl.T

    def redundancy_text(self) -> str:
        """One line naming what cannot be identified."""
        parts = []
        if self.no_effect:
            parts.append("no effect on the measurements: " + ", ".join(self.no_effect))
        if self.combinations:
            inv = sorted({p for c in self.combinations for p in c["parameters"]}, key=self.names.index)
            parts.append(f"{len(self.combinations)} redundant combination(s) among: " + ", ".join(inv))
        return "; ".join(parts) if parts else "none"

    def summary(self) -> dict:
        return {"rank": self.rank, "free": len(self.names), "rows": self.rows,
                "singular_values": [float(s) for s in self.singular_values], "indices": dict(self.indices),
                "no_effect": list(self.no_effect), "redundant_combinations": [dict(c) for c in self.combinations],
                "identifiable": not self.redundant}


def _sparse_basis(N, tol=1e-8):
    """Rows spanning the columns of the null-space basis N (F, k), in reduced row echelon form (Gauss–Jordan
    with partial pivoting), each scaled to a largest coefficient of 1: the SVD's basis is an arbitrary
    rotation of the null space, this one reads as "a1.x + e1.x" (one pivot parameter per combination)."""
    B = np.array(N.T, dtype=float)  # (k, F)
    k, F = B.shape
    row = 0
    for c in range(F):
        if row == k:
            break
        piv = row + int(np.argmax(np.abs(B[row:, c])))
        if abs(B[piv, c]) < tol:
            continue
        B[[row, piv]] = B[[piv, row]]
        B[row] /= B[row, c]
        others = np.arange(k) != row
        B[others] -= np.outer(B[others, c], B[row])
        row += 1
    B = B[:row]
    B[np.abs(B) < tol] = 0.0
    return B / np.max(np.abs(B), axis=1, keepdims=True) if row else B


def observability(pm, A, *, rank_tol: float = 1e-9) -> Observability:
    """The `Observability` of a whitened scaled identification Jacobian A (M, F) of ``pm``'s free parameters."""
    A = np.asarray(A, dtype=float)
    names = tuple(np.asarray(pm.names, dtype=object)[pm.free])
    M, F = A.shape
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    V = Vt.T
    if s.size < F:  # fewer rows than parameters
        s = np.concatenate([s, np.zeros(F - s.size)])
        V = np.linalg.svd(np.vstack([A, np.zeros((F - M, F))]))[2].T
        U = np.hstack([U, np.zeros((M, F - U.shape[1]))])
    smax = float(s[0]) if s.size else 0.0
    rank = int(np.sum(s > rank_tol * smax)) if smax > 0 else 0
    col = np.linalg.norm(A, axis=0)
    cmax = float(col.max()) if col.size else 0.0
    no_eff = tuple(names[i] for i in range(F) if not col[i] > rank_tol * cmax)
    combos = []
    eff = np.array([names[i] not in no_eff for i in range(F)])
    for v in _sparse_basis(V[:, rank:][eff]):
        full = np.zeros(F)
        full[eff] = v
        big = np.abs(full) > 1e-6 * np.max(np.abs(full))
        involved = list(np.flatnonzero(big))
        if len(involved) >= 2:
            combos.append({"parameters": [names[i] for i in involved],
                           "coefficients": [float(full[i]) for i in involved]})
    idx = indices_of(s[:rank], M)
    idx["condition"] = float(s[0] / s[rank - 1]) if rank else float("inf")
    return Observability(names, s, V, U, rank, M, no_eff, tuple(combos), idx)
