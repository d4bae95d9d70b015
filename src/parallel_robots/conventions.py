"""The project's conventions, stated once (errata §0, STYLE B4).

============  ==========================================================================
Quantity      Convention
============  ==========================================================================
Frames        {A} fixed base, z up; {B} platform, origin O_B = P.  ``R_AB`` maps
              {B}-coordinates to {A}; ``p_AB`` is O_B in {A} (errata C-1).
Twist         ``V = [v; ω]`` (v: velocity of O_B, ω: spatial angular velocity in {A},
              Ṙ = [ω]× R) (C-5).  "Ẍ" is the twist derivative ``[a_p; ω̇]``.
Wrench        ``F = [f; n]``, n about O_B, in {A}.  Power = Fᵀ V (C-6).
Jacobian      ``q̇ = J V``; ``F = Jᵀ τ``; row i = [ŝᵢᵀ, (bᵢ × ŝᵢ)ᵀ], bᵢ = R ᴮbᵢ in {A} (C-3, C-7).
Leg force     τᵢ > 0 pushes the platform along +ŝᵢ (extends the leg).
Interaction   ``F_e`` is the wrench the robot applies to the environment (C-12).
Errors        ``e_x = x_d − x``; orientation ``e_o = log(R_d Rᵀ)^∨`` (C-11).
Gravity       ``g = [0, 0, −9.81]`` m/s² in {A} (C-9).
Quaternions   explicit ``scalar_first`` keyword; MuJoCo uses scalar-first.
Euler angles  scipy ``seq`` semantics: upper case = intrinsic (moving axes), lower
              case = extrinsic (fixed axes); see `BOOK_EULER_NAMES`.
Units         SI (m, kg, s, N), radians; degrees only through ``degrees=True``.
============  ==========================================================================
"""

from __future__ import annotations

__all__ = [
    "TWIST",
    "WRENCH",
    "GRAVITY",
    "BOOK_EULER_NAMES",
    "EULER_SEQUENCES",
]

#: Order of the twist components.
TWIST = ("v", "omega")
#: Order of the wrench components.
WRENCH = ("f", "n")
#: Gravity vector in {A}, m/s² (errata C-9).
GRAVITY = (0.0, 0.0, -9.81)

#: The 12 Euler / Tait-Bryan axis sequences (intrinsic spelling; lower case = extrinsic).
EULER_SEQUENCES = (
    "XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX",  # Tait-Bryan
    "XYX", "XZX", "YXY", "YZY", "ZXZ", "ZYZ",  # proper Euler
)

#: The book's names (§2.1c-f, errata 2.4-2.8) → scipy-style ``seq`` strings.
#: pitch-roll-yaw = fixed X-Y-Z: R = Rz(γ) Ry(β) Rx(α)  → extrinsic "xyz".
#: u-v-w = moving X-Y-Z: R = Ru(α) Rv(β) Rw(γ)          → intrinsic "XYZ".
#: w-v-w = moving Z-Y-Z;  w-u-w = moving Z-X-Z.
BOOK_EULER_NAMES = {
    "pitch-roll-yaw": "xyz",
    "fixed-xyz": "xyz",
    "u-v-w": "XYZ",
    "w-v-w": "ZYZ",
    "w-u-w": "ZXZ",
}
