"""Mechanical energy of a chain of spheres joined by bridges: the --end settled rule.

Written as plain loops on scalars, so the fast engine compiles this very
function with numba and the YADE plugin calls it as it is (one source).
SI units; bridge k joins spheres k and k+1 (0-based).
"""


def mechanical_energy(S, v, intact, mass, rho, f_contact, potential, s_r):
    """E = kinetic + capillary + Hertz elastic energy (J) of a chain.

    S: gaps (m); v: sphere velocities (m/s); intact: bridge states;
    potential: U(S) = integral of F_c from 0 to S on a uniform grid of
    [0, s_r] (J). An intact bridge stores U(S) for S > 0 and F_c(0) S for
    S <= 0 (the frozen contact value, SPEC.md section 6); every bridge in
    contact stores (2/5) rho xi^(5/2), xi = -S (Hertz). E never grows
    (the dashpot dissipates) and a rupture needs one bridge at U(S_r) = W.
    """
    energy = 0.0
    for j in range(v.size):
        energy += 0.5 * mass * v[j] * v[j]
    last = potential.size - 1
    h = s_r / last
    for k in range(S.size):
        s = S[k]
        if intact[k]:
            if s > 0.0:
                pos = s / h
                j = int(pos)
                if j >= last:
                    energy += potential[last]
                else:
                    energy += potential[j] + (pos - j) * (potential[j + 1] - potential[j])
            else:
                energy += f_contact * s
        if s < 0.0:
            energy += 0.4 * rho * (-s) ** 2.5
    return energy


def settled(energy, work, u_min, n_bridges, margin):
    """No bridge can break any more: E < margin W - n_bridges |U_min| (U_min < 0 is
    the least energy a collapsed bridge can hold)."""
    return energy < margin * work + n_bridges * u_min
