"""The thesis' chapter 3 numbers from our model: Tables 3-1…3-3, eqs. (65)–(66) and (68).

Every number is computed from a loaded model (:func:`youbot_model.load`), for the parameter sets
``thesis`` (the thesis' Tables 3-1…3-3, masses from KUKA) and ``kuka`` (youbot_description), and
set beside the thesis' own (:mod:`control.experiments.reproduction.thesis`).  Units: the thesis'
(mm, kg·mm²) in the twist and inertia tables, N·m for gravity; platform frame ``base_link``, arm
at the kinematic zero (``POSES["candle"]``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pinocchio as pin

import youbot_model as ym
from control.experiments.reproduction import thesis
from control.experiments.reproduction.entry import Entry
from youbot_model import poe
from youbot_model.params import ARM_LINK_NAMES, load_params
from youbot_model.validate import gravity_coefficients

__all__ = [
    "GRAVITY_TERMS",
    "TWIST_JOINTS",
    "eq66_entry",
    "eq68_entry",
    "format_vector",
    "implied_masses",
    "link_centres_mm",
    "link_inertias_kg_mm2",
    "platform_twists_mm",
    "projector_at_capture_start",
    "table_3_1_entry",
    "table_3_2_entry",
    "table_3_3_entry",
]

#: The columns of Table 3-1, base to wrist.
TWIST_JOINTS = ("base_x", "base_y", "base_yaw", *ym.ARM_JOINTS)
#: Eq. (65)'s basis functions (thesis convention θ).
GRAVITY_TERMS = ("sin(θ2+θ3+θ4)", "sin(θ2+θ3)", "sin(θ2)")


def format_vector(v: np.ndarray, digits: int = 6) -> str:
    """``[a, b, …]`` with ``digits`` significant digits, ``-0`` printed as ``0``."""
    return "[" + ", ".join(f"{(0.0 if abs(x) < 1e-12 else float(x)):.{digits}g}" for x in v) + "]"


def platform_twists_mm(params: str) -> tuple[np.ndarray, np.ndarray]:
    """The twists of the planar youBot (8 joints) at the kinematic zero in the platform frame,
    with the thesis' joint signs, as Table 3-1 gives them: ``(ξ (6, 8) [mm, 1], tool point (3,)
    [mm])`` (``v`` of revolute joints in mm, prismatic base joints unit directions)."""
    model = ym.load("planar", params).model
    pm = poe.extract(model, ym.TOOL_FRAME, q_ref=ym.pose("candle", model), base_frame="base_link")
    signs = np.ones(model.nv)
    for i, name in enumerate(ym.ARM_JOINTS):
        signs[model.joints[model.getJointId(name)].idx_v] = ym.THESIS_SIGNS[i]
    xi = pm.twists * signs
    revolute = np.linalg.norm(xi[3:], axis=0) > 0.5
    xi[:3, revolute] *= 1e3
    return xi, pm.g_st0[:3, 3] * 1e3


def table_3_1_entry() -> Entry:
    """Table 3-1, the twists ξ of the complete youBot, ours beside the thesis'."""
    ours = {p: platform_twists_mm(p) for p in ("thesis", "kuka")}
    rows: list[tuple[Any, ...]] = []
    for j, name in enumerate(TWIST_JOINTS):
        t = thesis.TABLE_3_1_XI_MM[:, j]
        a, b = ours["thesis"][0][:, j], ours["kuka"][0][:, j]
        rows.append(
            (
                name,
                format_vector(t),
                format_vector(a),
                float(np.abs(a - t).max()),
                format_vector(b, 4),
                float(np.abs(b - t).max()),
            )
        )
    ta, tk = ours["thesis"][1], ours["kuka"][1]
    rows.append(
        (
            "tool g_st(0) [mm]",
            format_vector(thesis.TABLE_3_1_TOOL_MM),
            format_vector(ta),
            float(np.abs(ta - thesis.TABLE_3_1_TOOL_MM).max()),
            format_vector(tk, 4),
            float(np.abs(tk - thesis.TABLE_3_1_TOOL_MM).max()),
        )
    )
    worst_t = max(r[3] for r in rows)
    return Entry(
        "Table 3-1",
        "the twists ξ of the complete youBot",
        "eight twists ξ = [v; ω] at the extended arm (mm), e.g. arm joint 2 = [−267, 0, 193, 0, 1, 0]; "
        "tool at (193, 0, 724) mm (Appendix A).",
        ("joint", "thesis ξ [mm]", "ours, params=thesis", "max diff", "ours, params=kuka", "max diff (kuka)"),
        rows,
        "reproduced",
        f"params=thesis gives every column to {worst_t:.1e} mm; params=kuka (the URDF) has the same axes to "
        "within the mount's 1° turn but other axis points (joint 1 at 167 mm fore, the arm 106 mm lower: "
        "the thesis measured from another origin height).",
    )


def _platform_model(params: str) -> tuple[pin.Model, pin.Data, pin.SE3]:
    model = ym.load("planar", params, gripper=False).model
    data = model.createData()
    pin.forwardKinematics(model, data, ym.pose("candle", model))
    pin.updateFramePlacements(model, data)
    return model, data, data.oMf[model.getFrameId("base_link")].inverse()


def link_centres_mm(params: str) -> np.ndarray:
    """Centres of mass of arm links 1..5 (5, 3) [mm], platform frame, arm extended (no gripper)."""
    model, data, B = _platform_model(params)
    out: list[tuple[Any, ...]] = []
    for name in ym.ARM_JOINTS:
        jid = model.getJointId(name)
        out.append(B.act(data.oMi[jid].act(model.inertias[jid].lever)) * 1e3)
    return np.array(out)


def link_inertias_kg_mm2(params: str) -> np.ndarray:
    """Inertias of arm links 1..5 about their centres (5, 3) [kg·mm²]: the diagonal in platform
    axes, arm extended (no gripper), the thesis' [longitudinal x, lateral y, vertical z]."""
    model, data, B = _platform_model(params)
    out: list[tuple[Any, ...]] = []
    for name in ym.ARM_JOINTS:
        jid = model.getJointId(name)
        R = B.rotation @ data.oMi[jid].rotation
        out.append(np.diag(R @ model.inertias[jid].inertia @ R.T) * 1e6)
    return np.array(out)


def table_3_2_entry() -> Entry:
    """Table 3-2, the link centres of mass in the platform frame."""
    ct, ck = link_centres_mm("thesis"), link_centres_mm("kuka")
    rows = [
        (
            f"arm_link_{i + 1}",
            format_vector(thesis.TABLE_3_2_COM_MM[i], 4),
            format_vector(ct[i], 6),
            float(np.abs(ct[i] - thesis.TABLE_3_2_COM_MM[i]).max()),
            format_vector(ck[i], 4),
            float(np.abs(ck[i] - thesis.TABLE_3_2_COM_MM[i]).max()),
        )
        for i in range(5)
    ]
    return Entry(
        "Table 3-2",
        "link centres of mass in the platform frame",
        "five centres [fore, left, up] in mm at the extended arm, e.g. link 2 at (193, −30, 395) mm, "
        '"near its volumetric centre".',
        ("link", "thesis [mm]", "ours, params=thesis", "max diff", "ours, params=kuka", "max diff (kuka)"),
        rows,
        "reproduced",
        f"params=thesis places every centre to {max(r[3] for r in rows):.1e} mm through the kinematic chain; "
        f"the KUKA centres differ by up to {max(r[5] for r in rows):.0f} mm (other estimates, and the "
        "KUKA arm sits lower on the platform).",
    )


def table_3_3_entry() -> Entry:
    """Table 3-3, the link inertias."""
    it, ik = link_inertias_kg_mm2("thesis"), link_inertias_kg_mm2("kuka")
    T = thesis.TABLE_3_3_INERTIA_KG_MM2
    rows = [
        (
            f"arm_link_{i + 1}",
            format_vector(T[i], 4),
            format_vector(it[i], 6),
            float(np.abs(it[i] - T[i]).max()),
            format_vector(ik[i], 4),
            float(np.abs(ik[i] / T[i] - 1.0).max()),
        )
        for i in range(5)
    ]
    return Entry(
        "Table 3-3",
        "link inertias",
        "principal inertias [longitudinal, lateral, vertical] in kg·mm², e.g. link 1 (6200, 6400, 3900), "
        '"proportional to its prismatic dimensions".',
        (
            "link",
            "thesis [kg·mm²]",
            "ours, params=thesis",
            "max diff",
            "ours, params=kuka",
            "max rel. diff (kuka)",
        ),
        rows,
        "reproduced",
        "params=thesis carries Table 3-3 unchanged into the model (its links' principal axes are the "
        "platform's at the extended arm); the KUKA data are other estimates, up to "
        f"{max(r[5] for r in rows) * 100:.0f} % apart.",
    )


def _arm_mass() -> float:
    """Mass of arm links 0..5 of params=kuka [kg] (no gripper)."""
    links = load_params("kuka")["links"]
    return float(sum(links[name]["mass"] for name in ARM_LINK_NAMES))


def implied_masses(weights: np.ndarray, gravity: float = 9.81) -> tuple[float, float, float]:
    """The masses [kg] that gravity weights of arm joint 2 imply with Table 3-2's centres.

    ``weights`` (3,) [N·m]: the coefficients of [sin(θ2+θ3+θ4), sin(θ2+θ3), sin(θ2)] on arm joint
    2 (eq. (66)'s first non-zero row).  With the levers at the extended arm (mm from the joint
    axis up to the centre of mass, Table 3-2 minus the axis heights of Table 3-1) and the link
    lengths L3 = 135 mm, L2 = 155 mm::

        w1 = −g m45 h45,   w2 = −g (m3 h3 + m45 L3),   w3 = −g (m2 h2 + (m3 + m45) L2)

    where links 4, 5 and the gripper (m45) keep the centre of params=thesis' model (h45).

    Returns:
        ``(m45, m3, m2)`` [kg].
    """
    model = ym.load("fixed", "thesis").model
    data = model.createData()
    pin.forwardKinematics(model, data, ym.pose("candle", model))
    j4 = model.getJointId("arm_joint_4")
    z4 = data.oMi[j4].translation[2]
    m45 = sum(model.inertias[j].mass for j in range(j4, model.njoints))
    h45 = (
        sum(
            model.inertias[j].mass * (data.oMi[j].act(model.inertias[j].lever)[2] - z4)
            for j in range(j4, model.njoints)
        )
        / m45
    )
    com, axis = thesis.TABLE_3_2_COM_MM * 1e-3, -thesis.TABLE_3_1_XI_MM[0, 4:7] * 1e-3  # axis heights [m]
    h3, h2 = com[2, 2] - axis[1], com[1, 2] - axis[0]
    L3, L2 = axis[2] - axis[1], axis[1] - axis[0]
    w = -np.asarray(weights, dtype=float) / gravity
    M45 = w[0] / h45
    M3 = (w[1] - M45 * L3) / h3
    M2 = (w[2] - (M3 + M45) * L2) / h2
    return float(M45), float(M3), float(M2)


def eq66_entry() -> Entry:
    """Eqs. (65)–(66): the gravity basis and its weights, ours beside the thesis' and the hardware's."""
    fits = {
        p: gravity_coefficients(ym.load("yaw", p).model, n_samples=80, seed=3) for p in ("thesis", "kuka")
    }
    rows: list[tuple[Any, ...]] = []
    for r, joint in enumerate(("arm_joint_2", "arm_joint_3", "arm_joint_4")):
        for c, term in enumerate(GRAVITY_TERMS):
            if thesis.EQ66_NM[r, c] == 0.0:
                continue
            rows.append(
                (
                    joint,
                    term,
                    float(thesis.EQ66_NM[r, c]),
                    float(thesis.HARDWARE_GRAVITY_NM[r, c]),
                    float(fits["thesis"].W[r, c]),
                    float(fits["kuka"].W[r, c]),
                )
            )
    ours = fits["thesis"].W[0]
    ratio = thesis.EQ66_NM[0] / ours
    implied, kuka_m = implied_masses(thesis.EQ66_NM[0]), implied_masses(ours)
    notes = (
        f"The basis is exact for params=thesis (fit residual {fits['thesis'].residual:.1e} N·m, "
        f"|g| on the vertical axes {fits['thesis'].other_joints:.1e} N·m: eq. (66)'s zero rows); for "
        f"params=kuka the centres lie off the arm plane and eq. (65) leaves {fits['kuka'].residual:.2f} N·m "
        "unexplained (cosine terms).\n\n"
        "**The missing masses.** The thesis lists no link masses (Tables 3-2 and 3-3 give centres and "
        "inertias only), so ours are KUKA's. With them the three terms of joint 2 are "
        f"{ours[0]:.2f} / {ours[1]:.2f} / {ours[2]:.2f} N·m; eq. (66) is "
        f"{ratio[0]:.2f}×, {ratio[1]:.2f}× and {ratio[2]:.2f}× that. Table 3-2's centres fix the levers "
        "(Table 3-1 the link lengths), so eq. (66) can be solved for the masses it implies: links 4–5 with "
        f"the gripper {implied[0]:.2f} kg, link 3 {implied[1]:.2f} kg, link 2 {implied[2]:.1f} kg — against "
        f"KUKA's {kuka_m[0]:.2f}, {kuka_m[1]:.2f} and {kuka_m[2]:.2f} kg. The first two are estimates "
        f"{(implied[0] / kuka_m[0] - 1) * 100:.0f} % and {(implied[1] / kuka_m[1] - 1) * 100:.0f} % heavier "
        f"than KUKA's; a link 2 of {implied[2]:.0f} kg is not an estimate of this arm (its six links "
        f"weigh {_arm_mass():.1f} kg together), and the hardware's own "
        "constant for that term (−4.94 N·m) is within 0.4 N·m of ours: the sin(θ2) weight of eq. (66) "
        "is an outlier of the thesis' symbolic model, not a property of the arm."
    )
    return Entry(
        "Eq. (66)",
        "gravity weights on the basis of eq. (65)",
        "φ_g = [sin(θ3+θ4+θ5), sin(θ3+θ4), sin(θ3)] (six-joint numbering) with Wg = 1e7·[−.2531, −.4442, "
        "−3.0232; …] kg·mm²/s² = −2.53 / −4.44 / −30.2 N·m on arm joint 2; the hardware listing uses "
        "−1.56 / −2.77 / −4.94 N·m; no torque on joints 1, 2 and 6.",
        (
            "joint",
            "term",
            "thesis eq. (66) [N·m]",
            "hardware [N·m]",
            "ours, params=thesis",
            "ours, params=kuka",
        ),
        rows,
        "differs",
        "the structure is reproduced exactly (same basis, same zero rows, the same weight down each column), "
        "the magnitudes are not: ours lie near the hardware's constants while eq. (66) is 1.3–5.7× larger, "
        "which the masses of the real arm cannot explain.",
        notes=notes,
    )


def projector_at_capture_start(params: str) -> np.ndarray:
    """``J J⁺`` (6, 6) of the 5-joint arm at ``POSES["capture_start"]`` (world-aligned task
    ``[v; ω]`` at the tool, thesis eq. (68))."""
    model = ym.load("fixed", params).model
    data = model.createData()
    J = pin.computeFrameJacobian(
        model,
        data,
        ym.pose("capture_start", model),
        model.getFrameId(ym.TOOL_FRAME),
        pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
    )
    return J @ np.linalg.pinv(J)


def eq68_entry() -> Entry:
    """Eq. (68): J J⁻¹ at the line's start, ours beside the thesis'."""
    P = {p: projector_at_capture_start(p) for p in ("thesis", "kuka")}
    rows: list[tuple[Any, ...]] = []
    for i, axis in enumerate(("ωx", "ωy", "ωz")):
        rows.append(
            (
                axis,
                format_vector(thesis.EQ68_ROTATION_BLOCK[i], 3),
                format_vector(P["thesis"][3 + i, 3:], 3),
                format_vector(P["kuka"][3 + i, 3:], 3),
            )
        )
    rows.append(
        (
            "position block − I (max)",
            "0",
            float(np.abs(P["thesis"][:3, :3] - np.eye(3)).max()),
            float(np.abs(P["kuka"][:3, :3] - np.eye(3)).max()),
        )
    )

    def heading(B: np.ndarray) -> float:  # the lost rotation axis b: B = I − b bᵀ in the x-y block
        return math.degrees(math.atan2(1.0 - B[1, 1], -B[0, 1])) % 180.0

    angles = {p: heading(P[p][3:, 3:]) for p in P}
    rows.append(
        (
            "lost rotation axis b [deg from x]",
            f"{heading(thesis.EQ68_ROTATION_BLOCK):.1f}",
            f"{angles['thesis']:.1f}",
            f"{angles['kuka']:.1f}",
        )
    )
    return Entry(
        "Eq. (68)",
        "J J⁻¹ at the start of the line",
        "J J⁻¹ ≅ identity on position and on z rotation, and the block [[.25, −.433], [−.433, .75]] "
        "on the x, "
        'y rotations: "the x and y rotations are coupled".',
        ("row", "thesis", "ours, params=thesis", "ours, params=kuka"),
        rows,
        "reproduced",
        "the same shape: a rank-5 projector whose rotation block is I − b bᵀ, b the horizontal axis from "
        "joint 1 to the tool that five joints cannot turn the pointing-down tool about; b lies at "
        f"{angles['thesis']:.0f}° instead of the thesis' 30° because our start pose (beside the platform: "
        "150 mm fore and 250 mm left of joint 1) is not the thesis' (unstated; its b says 30° off the "
        "platform's axis).",
    )
