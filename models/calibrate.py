"""Calibrate the DC joints of ``models/tasrobot0.xml`` to the thesis (§4.1, §5.2, §5.4).

Run by hand (not by the test suite), from the repository root::

    .venv/bin/python models/calibrate.py            # report only
    .venv/bin/python models/calibrate.py --write    # rewrite the three DC dcmotors

What it does (models/README.md, "DC joints", explains every choice):

1. The assumptions: resistance R, gear N, viscous ratio β = B/J, and the friction as
   armature-voltage equivalents at stall — Coulomb level, base static level, the static
   level of the tight spot and its place (fractions of the half-range about mid-range),
   Stribeck velocity (joint side) and LuGre pre-sliding displacement.
2. Analytic inversion of eq 4.2-1, y/V = K'/(s(s² + a s + b)), for a design (k, T3, T4)
   with real poles: a = 1/T3 + 1/T4, b = 1/(T3 T4), L = R/(a − β),
   N K = (Kp/k)(bL − Rβ)/(bL), J = (N K)²/(bL − Rβ), B = βJ; rotor armature
   (J − J_link)/N², motor damping B/N²; J_link from ``mj_fullM`` at the test pose.
3. A fixed-point correction of the design (k, T3, T4), a few iterations, on the two
   experiments with which the thesis measured the plant: the step test of §5.2
   (``twin.measure.step_test``: fixture on, Table 5.2-2 saturation from rest at 10 % of
   the range), which gave the thesis its k, and the PRBS identification of §4.7
   (``identification.workflow.identify_joint``, the thesis's settings), which gave it
   T3 and T4. The design k is scaled by thesis/step-test k. Friction biases the two
   experiments' time constants in opposite directions (the step test's start from rest
   lengthens them, the reversals of the PRBS shorten them), so each design time constant
   is scaled by thesis/mean(step test, identification): the two then miss the thesis's
   by equal and opposite amounts. ``POLE_BAND`` bounds how far the design may move.
4. The tight spot's static level is scaled so that the largest breakaway voltage that
   ``twin.measure.breakaway_voltages`` finds equals Table 5.4-1's.
"""

from __future__ import annotations

import argparse
import re
import sys
import tempfile
from pathlib import Path

import mujoco
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from identification.workflow import identify_joint  # noqa: E402
from twin.arm import DC_JOINTS, Arm  # noqa: E402
from twin.measure import THESIS, breakaway_voltages, step_test  # noqa: E402
from twin.system import Twin  # noqa: E402

XML = ROOT / "models" / "tasrobot0.xml"
SCENE = ROOT / "models" / "scene.xml"

#: Assumptions (models/README.md): R ohm, gear N, beta = B/J 1/s; friction in volts at
#: stall: Coulomb fc, base static fs; the tight spot's static peak starts at the thesis's
#: dead-space D (Table 5.4-1) and is calibrated from there. The tight spot's centre,
#: plateau half-width and flank are fractions of the half-range about mid-range.
DESIGN: dict[str, dict[str, float]] = {
    "body": dict(R=20.0, N=500, beta=1.0, fc=0.3, fs=2.0),
    "shoulder": dict(R=26.0, N=400, beta=1.0, fc=0.15, fs=2.9),
    "elbow": dict(R=22.0, N=300, beta=1.0, fc=0.15, fs=2.0),
}  # fmt: skip
SPOT_CENTRE, SPOT_HALF, SPOT_FLANK = -0.55, 0.10, 0.14
PRESLIDE_RAD = 5e-5  # joint-side pre-sliding displacement at the base static level
STRIBECK_RAD_S = 0.06  # joint-side Stribeck velocity
#: LuGre bristle damping sigma1 as a fraction of sqrt(sigma0 J): 1 (critical for the
#: pre-sliding mode) lags the sliding start by several ms and splits the shoulder's close
#: time constants by -18/+51 %; with the drive hold, 0.1 and 0.4 put the shoulder's
#: step-test T3/T4 at +26/-11 % and +28/-9 % of the linear plant against +21/0 % at 0.25.
BRISTLE_DAMPING = 0.25
POLE_BAND = 0.15  # design T3, T4 kept within 15 % of the thesis's
PLACES = 6


def link_inertia(joint: str) -> float:
    """Link inertia about ``joint`` at the step test's start pose, rotor armature zeroed."""
    arm = Arm()
    m = arm.model
    m.actuator_armature[:] = 0.0
    lo, hi = arm.joint_range(joint)
    arm.reset("home")
    arm.set_joint_angles({joint: lo + 0.1 * (hi - lo)})
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, arm.data, full)
    dof = int(m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, joint)])
    return float(full[dof, dof])


def derive(joint: str, k: float, t3: float, t4: float, j_link: float, peak: float) -> dict:
    """dcmotor parameters for design (k, T3, T4) and the friction of `DESIGN`."""
    p = DESIGN[joint]
    r, n, beta = p["R"], p["N"], p["beta"]
    arm = Arm()
    lo, hi = arm.joint_range(joint)
    half = (hi - lo) / 2  # the joint ranges and the pot span are the model's inputs
    kp = arm.pot_v_per_rad(DC_JOINTS.index(joint))
    a, b = 1 / t3 + 1 / t4, 1 / (t3 * t4)
    ind = r / (a - beta)
    nk = kp / k * (b * ind - r * beta) / (b * ind)
    j = nk**2 / (b * ind - r * beta)
    per_volt = nk / r  # joint torque per stall volt
    fs, fc, pk = (x * per_volt for x in (p["fs"], p["fc"], peak))
    s0 = fs / PRESLIDE_RAD
    s1 = BRISTLE_DAMPING * np.sqrt(s0 * j)
    return dict(
        R=r, N=n, K=nk / n, L=ind, armature=(j - j_link) / n**2, damping=beta * j / n**2,
        s0=s0 / n**2, s1=s1 / n**2, fc=fc / n, fs=fs / n, vs=STRIBECK_RAD_S * n,
        peak=pk / n, centre=SPOT_CENTRE * half, half=SPOT_HALF * half,
        flank=SPOT_FLANK * half, J=j, NK=nk, L_over_R=ind / r,
    )  # fmt: skip


def render(text: str, joint: str, q: dict) -> str:
    """``text`` with ``joint``'s dcmotor and static profile replaced by ``q``."""
    motor = (
        f'<dcmotor name="{joint}" ctrlrange="-12.8 12.8" joint="{joint}" gear="{q["N"]}" '
        f'resistance="{q["R"]:.6g}"\n             motorconst="{q["K"]:.{PLACES}g} '
        f'{q["K"]:.{PLACES}g}" inductance="{q["L"]:.{PLACES}g} 0"\n'
        f'             armature="{q["armature"]:.{PLACES}g}" '
        f'damping="{q["damping"]:.{PLACES}g}"\n'
        f'             lugre="{q["s0"]:.{PLACES}g} {q["s1"]:.{PLACES}g} {q["fc"]:.{PLACES}g} '
        f'{q["fs"]:.{PLACES}g} {q["vs"]:.{PLACES}g}"/>'
    )
    text, n = re.subn(rf'<dcmotor name="{joint}" .*?/>', motor, text, flags=re.S)
    if n != 1:
        raise ValueError(f"no dcmotor {joint} in {XML}")
    numeric = (
        f'<numeric name="static_profile_{joint}" data="{q["centre"]:.{PLACES}g} '
        f'{q["half"]:.{PLACES}g} {q["flank"]:.{PLACES}g} {q["peak"]:.{PLACES}g}"/>'
    )
    text, n = re.subn(rf'<numeric name="static_profile_{joint}" [^>]*/>', numeric, text)
    if n != 1:
        raise ValueError(f"no <numeric name='static_profile_{joint}'> in {XML}")
    return text


def _arm(text: str, tmp: Path) -> Arm:
    (tmp / "tasrobot0.xml").write_text(text)
    (tmp / "scene.xml").write_text(SCENE.read_text())
    return Arm(tmp / "scene.xml")


def calibrate(joint: str, text: str, tmp: Path, iterations: int = 6) -> tuple[str, dict]:
    """Calibrate one joint in ``text``; returns the new text and a report."""
    th = THESIS[joint]
    target = np.array([th["k"], th["T3"], th["T4"]])
    q_fc = DESIGN[joint]["fc"]
    design = target * np.array([12.0 / (12.0 - q_fc), 1.0, 1.0])
    peak = THESIS[joint]["breakaway_v_max"]
    j_link = link_inertia(joint)
    for it in range(iterations):
        q = derive(joint, *design, j_link, peak)
        text = render(text, joint, q)
        st = step_test(_arm(text, tmp), joint)
        ident = identify_joint(Twin(tmp / "scene.xml"), joint, step_test=False).form
        step = np.array([st.k, st.T3, st.T4])
        both = np.array([st.k, 0.5 * (st.T3 + ident.T3), 0.5 * (st.T4 + ident.T4)])
        print(f"{joint} it {it}: design {design} -> step test {step} "
              f"({100 * (step / target - 1)} %), identified T3, T4 {ident.T3, ident.T4} "
              f"({100 * (ident.T3 / target[1] - 1)}, {100 * (ident.T4 / target[2] - 1)} %)",
              flush=True)  # fmt: skip
        if np.max(np.abs(both / target - 1)) < 0.005 or it == iterations - 1:
            break
        design = design * target / both
        design[1:] = np.clip(design[1:], target[1:] * (1 - POLE_BAND), target[1:] * (1 + POLE_BAND))
    for _ in range(4):  # the tight spot's level: largest breakaway = Table 5.4-1
        qs, pos, neg = breakaway_voltages(_arm(text, tmp), joint)
        d_max = float(np.nanmax(np.concatenate([pos, neg])))
        print(f"{joint}: breakaway max {d_max:.3f} V (peak static {peak:.3f} V)", flush=True)
        if abs(d_max / th["breakaway_v_max"] - 1) < 0.01:
            break
        peak *= th["breakaway_v_max"] / d_max
        q = derive(joint, *design, j_link, peak)
        text = render(text, joint, q)
    report = dict(design=design.tolist(), measured=[st.k, st.T3, st.T4],
                  identified=[ident.T3, ident.T4], params=q, peak_v=peak,
                  breakaway_max=d_max, j_link=j_link)  # fmt: skip
    return text, report


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="rewrite models/tasrobot0.xml")
    ap.add_argument("joints", nargs="*", default=list(DC_JOINTS))
    args = ap.parse_args()
    text = XML.read_text()
    with tempfile.TemporaryDirectory() as d:
        for joint in args.joints:
            text, rep = calibrate(joint, text, Path(d))
            print(joint, rep, flush=True)
    if args.write:  # --write is the explicit flag; written whole, renamed into place
        from twin.files import write_text

        write_text(XML, text, overwrite=True, what="MJCF")
        print(f"wrote {XML}")


if __name__ == "__main__":
    main()
