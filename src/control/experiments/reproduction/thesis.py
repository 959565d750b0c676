"""The thesis' own numbers that the reproduction compares against (chapters 3 and 4).

Copied from the thesis' text, in its units unless a name says otherwise: millimetres for the
twists and centres of mass (Tables 3-1, 3-2), kg·mm² for the inertias (Table 3-3), N·m for the
gravity coefficients (eq. (66) converted: its unit is kg·mm²/s² × 1e7, 1e6 of them = 1 N·m).
Frames: the thesis' mobile platform frame (x fore, y left, z up, origin at the base centre), the
arm at its kinematic zero (extended straight up).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "EQ66_NM",
    "EQ68_ROTATION_BLOCK",
    "EQ72_K",
    "HARDWARE_GRAVITY_NM",
    "TABLE_3_1_TOOL_MM",
    "TABLE_3_1_XI_MM",
    "TABLE_3_2_COM_MM",
    "TABLE_3_3_INERTIA_KG_MM2",
]

#: Table 3-1: the twists ξ = [v; ω] (6, 8) [mm, 1], columns the joints: base x, base y, base yaw,
#: arm joints 1..5 (thesis signs and zero).
TABLE_3_1_XI_MM = np.array(
    [
        [1, 0, 0, 0, -267, -422, -557, 0],
        [0, 1, 0, -160, 0, 0, 0, -193],
        [0, 0, 0, 0, 193, 193, 193, 0],
        [0, 0, 0, 0, 0, 0, 0, 0],
        [0, 0, 0, 0, 1, 1, 1, 0],
        [0, 0, 1, 1, 0, 0, 0, 1],
    ],
    dtype=float,
)

#: Appendix A: the tool point g_st(0) at the kinematic zero [mm], platform frame.
TABLE_3_1_TOOL_MM = np.array([193.0, 0.0, 724.0])

#: Table 3-2: centres of mass of arm links 1..5 (5, 3) [mm], platform frame, kinematic zero.
TABLE_3_2_COM_MM = np.array(
    [[160, 10, 300], [193, -30, 395], [193, 20, 540], [193, -12, 645], [193, 0, 730]], dtype=float
)

#: Table 3-3: principal inertias of arm links 1..5 about their centres of mass (5, 3) [kg·mm²],
#: [longitudinal x, lateral y, vertical z].
TABLE_3_3_INERTIA_KG_MM2 = np.array(
    [[6200, 6400, 3900], [4400, 4400, 820], [2600, 2500, 540], [1200, 1100, 870], [340, 280, 160]],
    dtype=float,
)

#: Eq. (66) in N·m: rows arm joints 2, 3, 4 (the six-joint simulation's joints 3..5), columns the
#: coefficients of eq. (65)'s [sin(θ2+θ3+θ4), sin(θ2+θ3), sin(θ2)].
EQ66_NM = np.array([[-2.531, -4.442, -30.232], [-2.531, -4.442, 0.0], [-2.531, 0.0, 0.0]])

#: The hardware's gravity-only torque mode (ch. 4 C++ listing) [N·m], the same layout.
HARDWARE_GRAVITY_NM = np.array(
    [
        [-77970861 / 50000000, -692273061 / 250000000, -493626447 / 100000000],
        [-77970861 / 50000000, -692273061 / 250000000, 0.0],
        [-77970861 / 50000000, 0.0, 0.0],
    ]
)

#: Eq. (68): the rotation block (world x, y, z rotation rows) of J J⁻¹ at the start of the line.
EQ68_ROTATION_BLOCK = np.array([[0.25, -0.433, 0.0], [-0.433, 0.75, 0.0], [0.0, 0.0, 1.0]])

#: Eq. (72)'s k, K = diag(1, 1, 1, 1, k, 1): the two values the thesis tried.
EQ72_K = (0.0, -(2.0**-27))
