/* The closed loop of a tracking law around one model's generated C (see dcml/control/native_loop.py,
   which writes the header included here for each model):

   dcml_track_model.h: the model's generated header, NX (configurations), NU_ (actions) and STEP_RK4
   (the generated RK4 step with its sensitivities, which projects after the step).

   It defines `dcml_track_run`: `runs` closed loops of `steps` control steps of `dt` each. At step k the
   law (dcml/control/law.py, whose arithmetic it repeats) gives the actions from the state x:

       e = x - x_ref[min(k, N)]   (a periodic configuration's error wrapped into [-period/2, period/2))
       u = clip(u_ref[j] - K[j] e, u_low, u_high),   j = min(k, N - 1)

   and the model moves `substeps` RK4 steps of dt / substeps with u held. The law is data (the reference,
   the gains, the limits), so one library per model serves every law. Run r starts from X[r][0] (already
   projected by the caller) with the parameters p + r * p_stride (p_stride 0: one set for every run), and
   writes its states X[r][k] (k = 0..steps) and actions U[r][k] (k < steps), row-major. The states after a
   non-finite value stay non-finite; the caller reports them. */

#include <math.h>
#include <string.h>
#include "dcml_track_model.h"

#define NU (NU_ > 0 ? NU_ : 1)

/* NumPy's float remainder (npy_divmod): the sign of the divisor, 0 with the divisor's sign. */
static double remainder_of(double a, double b)
{
    double mod = fmod(a, b);
    if (mod != 0.0) {
        if ((b < 0.0) != (mod < 0.0)) mod += b;
    } else {
        mod = copysign(0.0, b);
    }
    return mod;
}

static void law(long k, const double *x, const double *xref, const double *uref, const double *K,
                const double *period, const double *ulo, const double *uhi, long N, double *u)
{
    long kx = k < 0 ? 0 : (k > N ? N : k);
    long ku = k < 0 ? 0 : (k > N - 1 ? N - 1 : k);
    const double *xr = xref + kx * NX;
    double e[NX];
    for (int i = 0; i < NX; i++) {
        double d = x[i] - xr[i];
        if (period[i] > 0.0) d = remainder_of(d + period[i] / 2.0, period[i]) - period[i] / 2.0;
        e[i] = d;
    }
    for (int a = 0; a < NU_; a++) {
        const double *row = K + (ku * NU_ + a) * NX;
        double acc = 0.0;
        for (int i = 0; i < NX; i++) acc += row[i] * e[i];
        double v = uref[ku * NU_ + a] - acc;
        v = v < ulo[a] ? ulo[a] : v;
        u[a] = v > uhi[a] ? uhi[a] : v;
    }
}

void dcml_track_law(long k, const double *x, const double *xref, const double *uref, const double *K,
                    const double *period, const double *ulo, const double *uhi, long N, double *u)
{
    law(k, x, xref, uref, K, period, ulo, uhi, N, u);
}

void dcml_track_run(const double *p, long p_stride, const double *xref, const double *uref, const double *K,
                    const double *period, const double *ulo, const double *uhi, long N, double dt, int substeps,
                    long steps, long runs, double *X, double *U)
{
    const double h = dt / (double)substeps;
    for (long r = 0; r < runs; r++) {
        const double *pr = p + r * p_stride;
        double *Xr = X + r * (steps + 1) * NX;
        double *Ur = U + r * steps * NU_;
        double x[NX], u[NU];
        memcpy(x, Xr, sizeof x);
        for (long k = 0; k < steps; k++) {
            law(k, x, xref, uref, K, period, ulo, uhi, N, u);
            for (int s = 0; s < substeps; s++) STEP_RK4(x, u, pr, h, x, NULL, NULL);
            memcpy(Xr + (k + 1) * NX, x, sizeof x);
            if (NU_ > 0) memcpy(Ur + k * NU_, u, NU_ * sizeof(double));
        }
    }
}
