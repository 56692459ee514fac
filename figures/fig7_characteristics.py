"""Fig. 7 from the simulation: relaxation, hysteresis and long-term drift of joint 1.

Reproduces the three panels of the seed's Fig. 7 (Hesselroth et al. 1994) on
the simulated SoftArm's joint 1 (shoulder yaw, no gravity load):
(top) slow relaxation after a pressure-difference step (creep on vs off),
(middle) hysteresis when the pressure difference is stepped by a constant
increment to the extremes and back (Maxwell-slip friction on vs off),
(bottom) long-term drift while the total pressure alternates by +-1 %
(drift on vs off).  Writes ``figures/output/fig7_characteristics.png`` and a
JSON sidecar with the measured numbers.  Takes ~1 minute on one core.
"""

from __future__ import annotations

import argparse
import copy
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from robot import SoftArm  # noqa: E402
from robot.characteristics import drift_run, pressure_sweep, step_response  # noqa: E402
from robot.output import write_atomic, write_sidecar  # noqa: E402
from robot.scene import DEFAULT_PRESET, load_preset  # noqa: E402

OUT = Path(__file__).resolve().parent / "output" / "fig7_characteristics.png"
JOINT = "shoulder_yaw"


def _arm(preset: dict, seed: int, **off: bool) -> SoftArm:
    p = copy.deepcopy(preset)
    for section, enabled in off.items():
        key = "creep" if section == "pressure_dynamics" else "enabled"
        p[section][key] = enabled
    arm = SoftArm(p)
    arm.reset(seed)
    return arm


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default=str(DEFAULT_PRESET))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--drift-minutes", type=float, default=20.0)
    ap.add_argument("--out", default=str(OUT))
    args = ap.parse_args(argv)
    preset = load_preset(args.preset)
    record: dict = {"figure": "fig7_characteristics", "preset": str(Path(args.preset).resolve()),
                    "seed": args.seed, "joint": JOINT}
    fig, (ax1, ax2, ax3) = plt.subplots(3, 1, figsize=(6.4, 9.0), constrained_layout=True)

    # (top) relaxation after a step of 1.5 bar
    for creep, style in ((True, "-"), (False, "--")):
        t, q = step_response(_arm(preset, args.seed, pressure_dynamics=creep), JOINT, 1.5, duration=30.0)
        ax1.plot(t, np.degrees(q), style, label="creep on (default)" if creep else "creep off")
        if creep:
            q0, qf = q[t < 0][-1], q[-1]
            record["relaxation_fraction_at_1s"] = float((q[np.searchsorted(t, 1.0)] - q0) / (qf - q0))
    ax1.set(xlabel="time after the step (s)", ylabel="joint 1 angle (deg)",
            title="Slow relaxation after a pressure-difference step of 1.5 bar")
    ax1.legend(fontsize=8)

    # (middle) hysteresis: constant increments of 0.25 bar to +-2.5 bar and back, 1 s each
    for hyst, style in ((True, ".-"), (False, ".--")):
        sweep = pressure_sweep(_arm(preset, args.seed, hysteresis=hyst, drift=False), JOINT,
                               amplitude=2.5, increment=0.25, dwell=1.0, cycles=2)
        keep = sweep.branch > 0
        ax2.plot(sweep.pressure_difference[keep], np.degrees(sweep.angle[keep]), style, ms=3,
                 label=f"hysteresis {'on' if hyst else 'off'}{'' if hyst else ' (creep lag only)'}: loop width "
                       f"{np.degrees(sweep.loop_width()):.1f} deg")
        record[f"loop_width_rad_hysteresis_{'on' if hyst else 'off'}"] = sweep.loop_width()
    ax2.set(xlabel="pressure difference dp (bar), mean 3 bar", ylabel="joint 1 angle (deg)",
            title="Hysteresis: dp stepped by 0.25 bar to the extremes and back")
    ax2.legend(fontsize=8)

    # (bottom) drift while the total pressure alternates by +-1 %
    duration = 60.0 * args.drift_minutes
    for drift, colour in ((True, "C0"), (False, "C7")):
        t, q, phase = drift_run(_arm(preset, args.seed, drift=drift), JOINT, duration, period=10.0,
                                 pressure_difference=1.5)
        for sign, marker in ((1, "^"), (-1, "v")):
            sel = (phase == sign) & (t > 20.0)  # after the initial step has settled
            ax3.plot(t[sel] / 60, np.degrees(q[sel]), marker, ms=2.5, color=colour,
                     label=f"drift {'on' if drift else 'off'}, total pressure {'+' if sign > 0 else '-'}1 %")
        if drift:
            record["drift_range_deg"] = float(np.degrees(np.ptp(q)))
    ax3.set(xlabel="time (min)", ylabel="joint 1 angle (deg)",
            title="Long-term drift (dp = 1.5 bar, total pressure +-1 % every 5 s)")
    ax3.legend(fontsize=7, ncol=2)
    fig.suptitle("SoftArm joint 1 characteristics from the simulation (cf. seed Fig. 7)", fontsize=10)
    write_atomic(args.out, lambda tmp: fig.savefig(tmp, dpi=120))
    write_sidecar(args.out, record)
    print(f"wrote {args.out}: {record}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
