/* The limit for the fast engine: a minimal compiled loop doing the same arithmetic.
 *
 * One chain, default capillary law (Bagheri), two-sided front criterion, no
 * re-forming, no event or snapshot buffers: per step the gaps, the capillary
 * force (contact value for S <= 0), rupture with its interpolated time, the
 * front test for every eps (one division per bridge), the clipped viscoelastic
 * Hertz force, the end test, and YADE's leapfrog for the interior spheres.
 * The operations are those of fast_engine/fastchain.py in the same order, so
 * a run gives bit-identical positions and velocities (bench.py checks this);
 * the force laws are restated here only because this is C: the project's
 * single source stays contact-laws/ (bench/reference_numba.py uses it).
 *
 * Build: gcc -O3 -march=native -ffp-contract=off -shared -fPIC (no FMA
 * contraction, so that the rounding is numpy's and numba's).
 */
#include <math.h>

enum { P_DT, P_TWO_R, P_S_R, P_CONTACT, P_MASS, P_RHO, P_DAMP, P_T_MAX, P_OVERLAP,
       P_C0, P_C1, P_C2, P_C3, P_C4, N_PAR };

/* Runs until the chain collapses, reaches t_max or max_steps. Returns the last
 * step k (the step at which it ended), or -1 on a numerical guard. */
long reference_run(long n, double *x, double *v, unsigned char *intact, double *s_prev,
                   double *f0, double *S, double *force, unsigned char *reached,
                   double *front_t, double *rupture_t, const double *eps, long n_eps,
                   const double *par, long max_steps)
{
    const double dt = par[P_DT], two_r = par[P_TWO_R], s_r = par[P_S_R];
    const double f_contact = par[P_CONTACT], mass = par[P_MASS], rho = par[P_RHO];
    const double damp = par[P_DAMP], t_max = par[P_T_MAX], overlap = par[P_OVERLAP];
    const double c0 = par[P_C0], c1 = par[P_C1], c2 = par[P_C2], c3 = par[P_C3], c4 = par[P_C4];
    const long nb = n - 1;
    long left = nb;  /* bridges not yet reached at the last eps */
    for (long k = 0; k < max_steps; k++) {
        const double t = k * dt;
        int bad = 0;
        for (long i = 0; i < nb; i++) {
            S[i] = x[i + 1] - x[i] - two_r;
            bad |= !isfinite(S[i]) || -S[i] > overlap;
        }
        if (bad)
            return -1;
        if (k == 0)
            for (long i = 0; i < nb; i++)
                s_prev[i] = S[i];
        int finished = 1;
        for (long i = 0; i < nb; i++) {
            const double s_i = S[i];
            double fc;
            if (s_i > 0) {
                const double s = s_i / c1;
                fc = c0 * (1.0 + c2 * s) / (1.0 + c3 * s + c4 * s * s);
            } else {
                fc = f_contact;
            }
            if (k == 0)
                f0[i] = fc;
            if (intact[i] && s_i > s_r) {
                rupture_t[i] = k > 0 ? (k - 1 + (s_r - s_prev[i]) / (s_i - s_prev[i])) * dt : 0.0;
                intact[i] = 0;
            }
            if (!intact[i])
                fc = 0.0;
            if (left > 0 && !reached[(n_eps - 1) * nb + i]) {
                const double dev = fabs(fc / f0[i] - 1.0);
                for (long e = 0; e < n_eps; e++) {
                    if (!reached[e * nb + i] && dev > eps[e]) {
                        reached[e * nb + i] = 1;
                        front_t[e * nb + i] = t;
                        if (e == n_eps - 1)
                            left--;
                    }
                }
            }
            if (s_i <= 0) {
                const double xi = -s_i;
                const double xi_dot = -(v[i + 1] - v[i]);
                const double root = sqrt(xi);
                const double h = -(rho * xi * root) - damp * root * xi_dot;
                fc = fc + (0.0 < h ? 0.0 : h);  /* np.minimum(0.0, h) */
            }
            force[i] = fc;
            finished &= !(intact[i] && s_i > 0);
        }
        if (finished || t >= t_max)
            return k;
        for (long j = 1; j < n - 1; j++) {
            const double f = force[j] - force[j - 1];
            if (f != 0.0)
                v[j] = v[j] + dt * (f / mass);
            x[j] = x[j] + v[j] * dt;
        }
        for (long i = 0; i < nb; i++)
            s_prev[i] = S[i];
    }
    return max_steps;
}
