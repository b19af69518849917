/* The SIMD limit for the fast engine: the step of reference.c split into loops over
 * the bridges that the compiler vectorizes (gcc -O3 -march=native, see the
 * -fopt-info-vec report that reference.py can print), in the same arithmetic and the
 * same order of operations as fast-engine/kernel.py's `advance`:
 *
 *   gaps and the guard (one pass), rupture/contact flags (one pass), the Bagheri force
 *   as if intact with the contact value selected for S <= 0 (branch-free), the rare
 *   rupture pass, the intact mask and the end flag (one pass), the front test for every
 *   eps from the first bridge not reached at the last eps (scalar: one division per
 *   bridge whose force has left F(0)), the clipped Hertz force on the rare steps with a
 *   contact, YADE's leapfrog (branch-free: v + dt (0 / m) == v for v != -0.0) and the
 *   quiet tail of kernel._quiet_start (spheres at rest that feel exactly 0.0 are not
 *   evaluated until their neighbour moves; exact, so the same bits).
 *
 * One chain, Bagheri law, two-sided criterion, ascending eps, no re-forming, no event
 * or snapshot buffers (as reference.c). No -ffast-math, no FMA contraction
 * (-ffp-contract=off): every result is rounded as numpy and numba round it, so the
 * final state is bit-identical to the fast engine's (bench.py checks this).
 */
#include <math.h>
#include <string.h>

enum { P_DT, P_TWO_R, P_S_R, P_CONTACT, P_MASS, P_RHO, P_DAMP, P_T_MAX, P_OVERLAP,
       P_C0, P_C1, P_C2, P_C3, P_C4, N_PAR };

long reference_simd_run(long n, double *restrict x, double *restrict v,
                        unsigned char *restrict intact, double *restrict s_prev,
                        double *restrict f0, double *restrict S, double *restrict force,
                        unsigned char *restrict reached, double *restrict front_t,
                        double *restrict rupture_t, const double *restrict eps, long n_eps,
                        const double *restrict par, long max_steps)
{
    const double dt = par[P_DT], two_r = par[P_TWO_R], s_r = par[P_S_R];
    const double f_contact = par[P_CONTACT], mass = par[P_MASS], rho = par[P_RHO];
    const double damp = par[P_DAMP], t_max = par[P_T_MAX], overlap = par[P_OVERLAP];
    const double c0 = par[P_C0], c1 = par[P_C1], c2 = par[P_C2], c3 = par[P_C3], c4 = par[P_C4];
    const long nb = n - 1;
    const double eps_min = eps[0];
    unsigned char *restrict reached_last = reached + (n_eps - 1) * nb;
    long left = nb, first = 0;  /* bridges not reached at the last eps; the first of them */
    long q = n - 1;             /* spheres q..n-2 at rest (the quiet tail) */
    for (long k = 0; k < max_steps; k++) {
        const double t = k * dt;
        const long m = q + 1 < nb ? q + 1 : nb;
        int bad = 0;
        for (long i = 0; i < m; i++) {
            const double s = x[i + 1] - x[i] - two_r;
            S[i] = s;
            bad |= !((fabs(s) < INFINITY) & (-s <= overlap));
        }
        if (bad)
            return -1;
        if (k == 0)
            memcpy(s_prev, S, nb * sizeof(double));
        int breaking = 0, touching = 0;
        for (long i = 0; i < m; i++) {
            breaking |= intact[i] & (S[i] > s_r);
            touching |= S[i] <= 0;
        }
        for (long i = 0; i < m; i++) {
            const double s_i = S[i];
            const double s = s_i / c1;
            const double fb = c0 * (1.0 + c2 * s) / (1.0 + c3 * s + c4 * s * s);
            force[i] = s_i > 0 ? fb : f_contact;
        }
        if (k == 0)
            memcpy(f0, force, nb * sizeof(double));
        if (breaking)
            for (long i = 0; i < m; i++)
                if (intact[i] && S[i] > s_r) {
                    rupture_t[i] = k > 0 ? (k - 1 + (s_r - s_prev[i]) / (S[i] - s_prev[i])) * dt
                                         : 0.0;
                    intact[i] = 0;
                }
        int stretched = m < nb;
        for (long i = 0; i < m; i++) {
            force[i] = intact[i] ? force[i] : 0.0;
            stretched |= intact[i] & (S[i] > 0);
        }
        if (left > 0) {
            for (long i = first; i < m; i++) {
                const double fc = force[i];
                if (fc != f0[i] && !reached_last[i]) {
                    const double dev = fabs(fc / f0[i] - 1.0);
                    if (dev > eps_min)
                        for (long e = 0; e < n_eps; e++)
                            if (!reached[e * nb + i] && dev > eps[e]) {
                                reached[e * nb + i] = 1;
                                front_t[e * nb + i] = t;
                                if (e == n_eps - 1)
                                    left--;
                            }
                }
            }
            while (first < nb && reached_last[first])
                first++;
        }
        if (touching)
            for (long i = 0; i < m; i++)
                if (S[i] <= 0) {
                    const double xi = -S[i];
                    const double xi_dot = -(v[i + 1] - v[i]);
                    const double root = sqrt(xi);
                    const double h = -(rho * xi * root) - damp * root * xi_dot;
                    force[i] = force[i] + (0.0 < h ? 0.0 : h);  /* np.minimum(0.0, h) */
                }
        if (!stretched || t >= t_max)
            return k;
        if (k == 0) {  /* kernel._quiet_start */
            q = n - 1;
            for (long j = n - 2; j > 0; j--) {
                if (v[j] == 0.0 && force[j] - force[j - 1] == 0.0 && intact[j] && S[j] > 0.0
                        && S[j] <= s_r)
                    q = j;
                else
                    break;
            }
        }
        const long top = q + 1 < n - 1 ? q + 1 : n - 1;
        for (long j = 1; j < top; j++) {
            const double vj = v[j] + dt * ((force[j] - force[j - 1]) / mass);
            v[j] = vj;
            x[j] = x[j] + vj * dt;
        }
        if (q < n - 1 && v[q] != 0.0)
            q++;
        memcpy(s_prev, S, m * sizeof(double));
    }
    return max_steps;
}
