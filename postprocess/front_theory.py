"""The linear theory of the front for one chain: growth rates, fastest mode, spreading speed.

    /usr/bin/python3 postprocess/front_theory.py --alpha 2 [any chain option]

Linearizes the chain about its uniform state (gap S0) with F' = dF_c/dS at
S0 for the chosen capillary law and prints the fastest-growing mode (the
staggered (-1)^i "dimer" mode) and the linear spreading speed
v* = sinh(lambda*/2) w0 d of a front into the unstable state
(contact-laws/front_linear.py; derivation in docs/front-theory.md).
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # bootstrap: layout.py
import layout  # noqa: E402,F401  (puts the project's folders on sys.path)

import front_linear  # noqa: E402
from model import options, parameters  # noqa: E402
from errors import ParameterError  # noqa: E402

PROG = "postprocess/front_theory.py"


def theory(params, derived):
    """front_linear.LinearTheory of a chain (ChainParams, Derived)."""
    return front_linear.chain_linear_theory(derived.S0, derived.spacing, derived.mass,
                                            params.capillary, params.volume, params.radius,
                                            derived.theta, params.gamma, derived.table)


def describe(params, derived, lt):
    """The printed lines."""
    return "\n".join([
        f"chain: alpha = {derived.alpha:.9g}, S0 = {derived.S0:.6g} m, d = {derived.spacing:.6g} m,"
        f" {params.capillary} law, {params.rupture} rupture",
        f"F'(S0) = {lt.F_prime:.6g} N/m, w0 = sqrt(|F'|/m) = {lt.omega0:.6g} 1/s",
        f"fastest mode: q = pi (neighbours move oppositely: dimers), growth rate "
        f"sigma_max = 2 w0 = {lt.sigma_max:.6g} 1/s (growth time {lt.growth_time:.4g} s)",
        f"leading edge: (-1)^i exp(-lambda* i) with lambda* = {lt.lambda_star:.15g}",
        f"linear spreading speed v* = {lt.v_star:.6g} m/s "
        f"(= {front_linear.SPEED_COEFF:.12g} w0 d)",
    ])


def main(argv):
    try:
        params, _ = options.parse_args(argv, PROG, __doc__.split("\n\n")[2].replace("\n", " "))
        derived = parameters.derive(params)
        lt = theory(params, derived)
    except ParameterError as exc:
        options.fail(exc)
        return 2
    print(describe(params, derived, lt))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
