"""This project's suction-controlled bridges against YADE's own Young-Laplace solver.

    /usr/bin/python3 postprocess/capillary_oracle.py [--oracle PATH] [--delta-z DZ ...]
    make yade-capillary-oracle

YADE ships, with its capillary law, a Python solver of one liquid bridge
(examples/capillaryLaplaceYoung/solveLiqBridge.py, J. Duriez; Debian's yade
installs it under /usr/share/doc/yade/examples/): Lian's finite-difference
marching of the profile with a step deltaZ from the smaller sphere's contact
line, at a given radius ratio, contact angle, suction and filling angle. It is
an independent method (contact-laws/suction_bridge.py integrates the first
integral in the profile's angle by Gauss-Legendre quadrature). This script
loads it from where YADE installed it (it is read, never copied into this
project), runs it at a few bridges and prints the relative differences of the
gap, volume, force, filling angle on the larger sphere and the n n integrals.
Its own error: first order in deltaZ, and its stopping rule (rho >= 1.00001
rho_right) overshoots the contact line by ~1e-5 in rho.
"""
import argparse
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # bootstrap: layout.py
import layout  # noqa: E402,F401  (puts the project's folders on sys.path)

import numpy as np  # noqa: E402

import suction_bridge as sb  # noqa: E402
from errors import ParameterError  # noqa: E402

ORACLE = Path("/usr/share/doc/yade/examples/capillaryLaplaceYoung/solveLiqBridge.py")
# (r = R2/R1, theta deg, u*, delta1 deg): equal and unequal spheres, three angles, zero to
# high suction, and one bridge that wraps the smaller sphere beyond delta1 + theta = 90 deg
CASES = ((1.0, 27.5, 0.8, 20.0), (1.0, 0.0, 0.0, 30.0), (1.5, 27.5, 1.0, 25.0),
         (10.0, 27.5, 5.0, 40.0), (10.0, 27.5, 0.5, 70.0), (1.0, 60.0, 2.0, 15.0),
         (3.0, 10.0, 100.0, 5.0))
QUANTITIES = ("D", "V", "F", "delta2", "nn11", "nn33")


def load(path=ORACLE):
    """YADE's solveLiqBridge function, from its file (exec'd in a namespace of its own
    holding the names a YADE session gives it: numpy and math's functions)."""
    path = Path(path)
    try:
        source = path.read_text()
    except OSError as exc:
        raise ParameterError("--oracle", f"cannot read {path}: {exc.strerror or exc}",
                             "YADE's examples/capillaryLaplaceYoung/solveLiqBridge.py "
                             "(Debian's yade installs it)") from None
    names = {"numpy": np, "__name__": "solveLiqBridge"}
    for name in ("sin", "cos", "tan", "sqrt", "pi", "radians", "degrees"):
        names[name] = getattr(math, name)
    exec(compile(source, str(path), "exec"), names)  # noqa: S102 (YADE's own example)
    return names["solveLiqBridge"]


def compare(solve, cases=CASES, delta_z=2e-6):
    """One dict per case: the case, YADE's values, ours, and the relative differences
    (delta2: in degrees, absolute)."""
    rows = []
    for r, theta_deg, u, d1 in cases:
        dist, vol, force, _, d2, _, nn11, nn33, reached = solve(r, theta_deg, u, d1, delta_z,
                                                               0, 0, 0)
        b = sb.bridges(r, math.radians(theta_deg), u, np.array([math.radians(d1)]))
        ours = {"D": b.D[0], "V": b.V[0], "F": b.F[0], "delta2": math.degrees(b.delta2[0]),
                "nn11": b.nn11[0], "nn33": b.nn33[0]}
        yade = {"D": dist, "V": vol, "F": force, "delta2": d2, "nn11": nn11, "nn33": nn33}
        diff = {q: (yade[q] - ours[q]) if q == "delta2" else yade[q] / ours[q] - 1.0
                for q in QUANTITIES}
        rows.append({"r": r, "theta_deg": theta_deg, "u_star": u, "delta1_deg": d1,
                     "delta_z": delta_z, "yade_neck_reached": int(reached), "yade": yade,
                     "ours": ours, "diff": diff})
    return rows


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[1])
    p.add_argument("--oracle", default=str(ORACLE), help="path of YADE's solveLiqBridge.py "
                   f"(default {ORACLE})")
    p.add_argument("--delta-z", nargs="+", type=float, default=[1e-5, 2e-6],
                   help="YADE's finite-difference steps to run (default 1e-5 2e-6; YADE "
                   "recommends 2e-6)")
    args = p.parse_args(argv)
    try:
        solve = load(args.oracle)
    except ParameterError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print("relative differences YADE solveLiqBridge / contact-laws/suction_bridge.py "
          "(delta2: YADE - ours, degrees)")
    print(f"{'r':>5} {'theta':>6} {'u*':>7} {'delta1':>7} {'deltaZ':>7}  "
          + "  ".join(f"{q:>9}" for q in QUANTITIES) + "  neck")
    worst = {}
    for dz in args.delta_z:
        for row in compare(solve, CASES, dz):
            print(f"{row['r']:5g} {row['theta_deg']:6g} {row['u_star']:7g} "
                  f"{row['delta1_deg']:7g} {dz:7.0e}  "
                  + "  ".join(f"{row['diff'][q]:9.2e}" for q in QUANTITIES)
                  + f"  {row['yade_neck_reached']}")
            for q in QUANTITIES:
                worst[(dz, q)] = max(worst.get((dz, q), 0.0), abs(row["diff"][q]))
    for dz in args.delta_z:
        print(f"largest |difference| at deltaZ = {dz:g}: "
              + ", ".join(f"{q} {worst[(dz, q)]:.2g}" for q in QUANTITIES))
    return 0


if __name__ == "__main__":
    sys.exit(main())
