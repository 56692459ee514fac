"""Fig. 7 from the simulation: relaxation, hysteresis and long-term drift of joint 1.

Reproduces the three panels of Schulten & Zeller's Fig. 7 (Hesselroth et al. 1994) on
the simulated SoftArm's joint 1 (shoulder yaw, no gravity load):
(top) slow relaxation after a pressure-difference step (creep on vs off),
(middle) hysteresis when the pressure difference is stepped by a constant
increment to the extremes and back (Maxwell-slip friction on vs off),
(bottom) long-term drift while the total pressure alternates by +-1 %
(drift on vs off).  Writes ``<out>/fig7_characteristics.png`` and its JSON record
with the measured numbers.  Takes ~1 minute on one core.

    python figures/fig7_characteristics.py [--preset P] [--seed S] [--drift-minutes 20] [--quick] [--out DIR]
"""

from __future__ import annotations

import copy
import sys
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from cortexsim.robot import SoftArm
from cortexsim.robot.characteristics import drift_run, pressure_sweep, step_response
from cortexsim.robot.scene import DEFAULT_PRESET, load_preset
from cortexsim.viz.figure_output import figure_name, figure_parser, save

NAME = figure_name(__file__)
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
    ap = figure_parser(__file__, __doc__, "a 5 s step, one hysteresis cycle, 1 minute of drift")
    ap.add_argument("--preset", default=str(DEFAULT_PRESET))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--drift-minutes", type=float, default=20.0)
    args = ap.parse_args(argv)
    step_s, cycles = (5.0, 1) if args.quick else (30.0, 2)
    if args.quick:
        args.drift_minutes = 1.0
    preset = load_preset(args.preset)
    record: dict = {"joint": JOINT}
    fig, (ax1, ax2, ax3) = plt.subplots(3, 1, figsize=(6.4, 9.0), constrained_layout=True)

    # (top) relaxation after a step of 1.5 bar
    for creep, style in ((True, "-"), (False, "--")):
        t, q = step_response(_arm(preset, args.seed, pressure_dynamics=creep), JOINT, 1.5, duration=step_s)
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
                               amplitude=2.5, increment=0.25, dwell=1.0, cycles=cycles)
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
    fig.suptitle("SoftArm joint 1 characteristics from the simulation (cf. Schulten & Zeller Fig. 7)", fontsize=10)
    save(fig, NAME, {"config": {"preset": str(Path(args.preset).resolve()), "step_s": step_s,
                                "hysteresis_cycles": cycles, "drift_minutes": args.drift_minutes},
                     "seed": args.seed, **record}, args.out, dpi=120)
    print(f"wrote {args.out / NAME}.png: {record}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
