"""Dynamics of the Stewart-Gough platform (Taghirad Ch. 5, with errata §5).

`closed_form` (task-space M, C, G; inverse and forward dynamics).
"""

from .closed_form import DynamicsTerms, dynamics_terms, forward_dynamics, inverse_dynamics

__all__ = ["DynamicsTerms", "dynamics_terms", "inverse_dynamics", "forward_dynamics"]
