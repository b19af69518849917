/* The SIMD limit for the fast engine: the step of reference.c as loops over the bridges
 * that the compiler vectorizes (gcc -O3 -march=native, see the -fopt-info-vec report
 * that reference.py can print), in the same arithmetic, the same order of operations
 * and the same structure as fast_engine/kernel.py's `advance`:
 *
 *   the common step (k > 0, no rupture) in two branch-free passes: gaps, guard and
 *   flags, and the first/last intact stretched bridge (kernel._gaps_and_flags); then
 *   the net bridge force (kernel._step_forces): the Bagheri law only from the first to
 *   the last intact stretched bridge, elsewhere the contact value or 0.0, plus the
 *   clipped Hertz force where S <= 0 (a select). Step 0 and a step with a rupture go
 *   pass by pass (flags, law, rupture, intact mask, Hertz). Then the front test for
 *   every eps from the first bridge not reached at the last eps (scalar: one division
 *   per bridge whose force has left F(0)), YADE's leapfrog (branch-free: v + dt (0 / m)
 *   == v for v != -0.0) and the quiet tail of kernel._quiet_start (spheres at rest that
 *   feel exactly 0.0 are not evaluated until their neighbour moves; exact).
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

/* kernel.hertz's contact_kernel: min(0, -(rho xi sqrt(xi)) - damp sqrt(xi) xi_dot) */
static inline double hertz(double xi, double xi_dot, double rho, double damp)
{
    const double root = sqrt(xi);
    const double h = -(rho * xi * root) - damp * root * xi_dot;
    return 0.0 < h ? 0.0 : h;  /* np.minimum(0.0, h) (h is never NaN where it is used) */
}

/* kernel._contact_only: bridges i0..i1-1, none intact and stretched */
static inline void contact_only(const double *restrict S, double *restrict force,
                                const unsigned char *restrict intact, const double *restrict v,
                                long i0, long i1, double f_contact, double rho, double damp)
{
    for (long i = i0; i < i1; i++) {
        const double s_i = S[i];
        const double fcap = intact[i] & (s_i <= 0) ? f_contact : 0.0;
        const double fh = fcap + hertz(-s_i, -(v[i + 1] - v[i]), rho, damp);
        force[i] = s_i <= 0 ? fh : fcap;
    }
}

/* kernel._with_law: bridges i0..i1-1 with the Bagheri law */
static inline void with_law(const double *restrict S, double *restrict force,
                            const unsigned char *restrict intact, const double *restrict v,
                            long i0, long i1, double f_contact, double rho, double damp,
                            double c0, double c1, double c2, double c3, double c4)
{
    for (long i = i0; i < i1; i++) {
        const double s_i = S[i];
        const double s = s_i / c1;
        const double fb = c0 * (1.0 + c2 * s) / (1.0 + c3 * s + c4 * s * s);
        double fcap = s_i > 0 ? fb : f_contact;
        fcap = intact[i] ? fcap : 0.0;
        const double fh = fcap + hertz(-s_i, -(v[i + 1] - v[i]), rho, damp);
        force[i] = s_i <= 0 ? fh : fcap;
    }
}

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
        int bad = 0, breaking = 0, stretched = m < nb;
        long lo = m, hi = -1;  /* the first and last intact stretched bridge */
        for (long i = 0; i < m; i++) {
            const double s = x[i + 1] - x[i] - two_r;
            S[i] = s;
            bad |= !((fabs(s) < INFINITY) & (-s <= overlap));
            breaking |= intact[i] & (s > s_r);
            const int pulls = intact[i] & (s > 0);
            stretched |= pulls;
            const long il = pulls ? i : m, ih = pulls ? i : -1;
            lo = il < lo ? il : lo;
            hi = ih > hi ? ih : hi;
        }
        if (bad)
            return -1;
        if (k > 0 && !breaking) {  /* the common step: kernel._step_forces */
            const long a = lo < m ? lo : m, b = hi + 1 > a ? hi + 1 : a;
            contact_only(S, force, intact, v, 0, a, f_contact, rho, damp);
            with_law(S, force, intact, v, a, b, f_contact, rho, damp, c0, c1, c2, c3, c4);
            contact_only(S, force, intact, v, b, m, f_contact, rho, damp);
        } else {  /* pass by pass */
            if (k == 0)
                memcpy(s_prev, S, nb * sizeof(double));
            int touching = 0;
            for (long i = 0; i < m; i++)
                touching |= S[i] <= 0;
            for (long i = 0; i < m; i++) {
                const double s_i = S[i];
                const double s = s_i / c1;
                const double fb = c0 * (1.0 + c2 * s) / (1.0 + c3 * s + c4 * s * s);
                force[i] = s_i > 0 ? fb : f_contact;
            }
            if (k == 0)
                memcpy(f0, force, nb * sizeof(double));
            for (long i = 0; i < m; i++)
                if (intact[i] && S[i] > s_r) {
                    rupture_t[i] = k > 0 ? (k - 1 + (s_r - s_prev[i]) / (S[i] - s_prev[i])) * dt
                                         : 0.0;
                    intact[i] = 0;
                }
            stretched = m < nb;
            for (long i = 0; i < m; i++) {
                force[i] = intact[i] ? force[i] : 0.0;
                stretched |= intact[i] & (S[i] > 0);
            }
            if (touching)
                for (long i = 0; i < m; i++) {
                    const double fh = force[i] + hertz(-S[i], -(v[i + 1] - v[i]), rho, damp);
                    force[i] = S[i] <= 0 ? fh : force[i];
                }
        }
        if (left > 0) {  /* the front, from the capillary force */
            for (long i = first; i < m; i++) {
                const double fc = S[i] > 0 ? force[i] : (intact[i] ? f_contact : 0.0);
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
