/* The native engine's integrators around one model's generated C (see dcml/simulation/native_source.py, which
   writes the two files included here for each model):

   dcml_model.h: the model's generated header, NX (configurations), NU_ (actions), ND_ (differential
   configurations) and DIFF (their indices), RHS, PROJECT, STEP_RK4 and STEP_EULER (the generated
   kernels), the METHOD_* codes (dcml/simulation/methods.py), MAX_ROWS and MAX_STEPS, and
   `dcml_actions` (the action expressions).
   dcml_steps.h: `fixed_rk4`, the generated RK4 step over the differential configurations with the
   rates of `eval_f` (actions of time and state at every stage), included where eval_f is defined.

   It defines:
   * `dcml_simulate`: the whole simulation in one call — the start projected, Dormand–Prince 5(4) with
     exactly SciPy RK45's step control (initial step selection, safety 0.9, factors 0.2…10, error exponent
     -1/5, RMS error norm, minimum step 10 ulp, restart at every switch), or fixed-step RK4; only the
     differential configurations are integrated; RK45 takes its own steps and interpolates each requested
     output time with Dormand–Prince's free quartic interpolant (SciPy's RK45 dense output), or with
     `dense` 0 lands a step exactly on each one (the step size reached is carried on), as RK4 always does
     (its step is the output step); f not finite stops the run with the time, state and actions; the
     outputs come back as `simulate` reports them (each with its actions, projected with them).
   * `dcml_project_rows` and `dcml_step_rows`: N states projected, and moved in place through steps of
     the generated RK4 or Euler kernel on every configuration, which project after each step (the batch
     kernel of `propagate`, called once or in chunks: the same operations either way).
   * `dcml_project_rows_p`, `dcml_step_rows_p`: the same with parameters per state (Monte Carlo draws).
   * `dcml_propagate`: both in one call (N states x steps from their start; used by `dcml.planning`).
   * `dcml_free`: frees what `dcml_simulate` allocated for its outputs.

   The action expressions compute each stage from the state projected with the actions known so far,
   so an algebraic configuration that reads an action sees its value. */

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "dcml_model.h"

#define NU (NU_ > 0 ? NU_ : 1)
#define ND (ND_ > 0 ? ND_ : 1)
/* A run keeps at most MAX_ROWS outputs and takes at most MAX_STEPS steps; it asks `interrupted`
   every CHECK_EVERY steps whether to stop (Ctrl-C: Python's signal handlers run only between C calls). */
#define CHECK_EVERY 65536L

typedef struct {
    const double *p;
    int seg;
    const double *useg;   /* the segment's constant actions (NaN where an expression sets it) */
    double y[NX];         /* every configuration; the differential ones set from z before f */
    double u[NU];
    double f[NX];
    long nfev;
    int bad;
    double bad_t;
} ctx_t;

typedef struct {
    double *t, *y;
    long n, cap;
} out_t;

enum { OK = 0, NONFINITE = 1, TOO_SMALL = 2, NO_MEMORY = 3, SINGULAR = 4, TOO_MANY = 5, TOO_LONG = 6, STOPPED = 7,
       LIMIT = 8 };

static int push(out_t *o, double t, const double *y)
{
    if (o->n == o->cap) {
        if (o->n >= MAX_ROWS) return TOO_MANY;
        long cap = o->cap ? 2 * o->cap : 256;
        if (cap > MAX_ROWS) cap = MAX_ROWS;
        double *nt = (double *)realloc(o->t, (size_t)cap * sizeof(double));
        if (!nt) return NO_MEMORY;
        o->t = nt;
        double *ny = (double *)realloc(o->y, (size_t)cap * NX * sizeof(double));
        if (!ny) return NO_MEMORY;
        o->y = ny;
        o->cap = cap;
    }
    o->t[o->n] = t;
    memcpy(o->y + o->n * NX, y, NX * sizeof(double));
    o->n++;
    return OK;
}

static void set_state(ctx_t *c, const double *z)
{
    for (int i = 0; i < ND_; i++) c->y[DIFF[i]] = z[i];
}

/* dz = f restricted to the differential configurations; -1 when f or an action is not finite. */
static int eval_f(ctx_t *c, double t, const double *z, double *dz)
{
    set_state(c, z);
    for (int k = 0; k < NU_; k++) c->u[k] = c->useg[k];
    dcml_actions(c->seg, t, c->y, c->p, c->u);
    RHS(c->y, c->u, c->p, c->f);
    c->nfev++;
    int bad = 0; /* x - x is 0 for a finite x, NaN for inf or NaN; tests apart, not one chain of sums */
    for (int i = 0; i < NX; i++) bad |= !(c->f[i] - c->f[i] == 0.0);
    for (int k = 0; k < NU_; k++) bad |= !(c->u[k] - c->u[k] == 0.0);
    if (bad) {
        c->bad = 1;
        c->bad_t = t;
        return -1;
    }
    for (int i = 0; i < ND_; i++) dz[i] = c->f[DIFF[i]];
    return 0;
}

static double rms(const double *x)
{
    double s = 0.0;
    for (int i = 0; i < ND_; i++) s += x[i] * x[i];
    return sqrt(s) / sqrt((double)ND);
}

/* Dormand–Prince 5(4), as scipy.integrate.RK45. */
static const double C2 = 1.0 / 5, C3 = 3.0 / 10, C4 = 4.0 / 5, C5 = 8.0 / 9;
static const double A21 = 1.0 / 5;
static const double A31 = 3.0 / 40, A32 = 9.0 / 40;
static const double A41 = 44.0 / 45, A42 = -56.0 / 15, A43 = 32.0 / 9;
static const double A51 = 19372.0 / 6561, A52 = -25360.0 / 2187, A53 = 64448.0 / 6561, A54 = -212.0 / 729;
static const double A61 = 9017.0 / 3168, A62 = -355.0 / 33, A63 = 46732.0 / 5247, A64 = 49.0 / 176,
                    A65 = -5103.0 / 18656;
static const double B1 = 35.0 / 384, B3 = 500.0 / 1113, B4 = 125.0 / 192, B5 = -2187.0 / 6784, B6 = 11.0 / 84;
static const double E1 = -71.0 / 57600, E3 = 71.0 / 16695, E4 = -71.0 / 1920, E5 = 17253.0 / 339200,
                    E6 = -22.0 / 525, E7 = 1.0 / 40;

static double initial_step(ctx_t *c, double t0, const double *y0, const double *f0, double bound, double rtol,
                           double atol, int *fail)
{
    double interval = fabs(bound - t0);
    if (interval == 0.0) return 0.0;
    double s[ND], y1[ND], f1[ND];
    double d0 = 0, d1 = 0;
    for (int i = 0; i < ND_; i++) {
        double scale = atol + fabs(y0[i]) * rtol;
        d0 += (y0[i] / scale) * (y0[i] / scale);
        d1 += (f0[i] / scale) * (f0[i] / scale);
        s[i] = scale;
    }
    d0 = sqrt(d0) / sqrt((double)ND);
    d1 = sqrt(d1) / sqrt((double)ND);
    double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
    if (h0 > interval) h0 = interval;
    for (int i = 0; i < ND_; i++) y1[i] = y0[i] + h0 * f0[i];
    if (eval_f(c, t0 + h0, y1, f1)) {
        *fail = 1;
        return 0.0;
    }
    double d2 = 0;
    for (int i = 0; i < ND_; i++) {
        double v = (f1[i] - f0[i]) / s[i];
        d2 += v * v;
    }
    d2 = sqrt(d2) / sqrt((double)ND) / h0;
    double h1;
    if (d1 <= 1e-15 && d2 <= 1e-15)
        h1 = fmax(1e-6, h0 * 1e-3);
    else
        h1 = pow(0.01 / fmax(d1, d2), 1.0 / 5.0);
    return fmin(fmin(100 * h0, h1), interval);
}

/* One accepted step from t towards bound (scipy's RK45._step_impl); z and f updated in place, the
   step's stages (f at its start, then k2..k7, k7 being f at its end) left in K for the interpolant. */
static int dopri_step(ctx_t *c, double *t, double *z, double *f, double *h_abs, double bound, double rtol,
                      double atol, double K[7][ND])
{
    double *k2 = K[1], *k3 = K[2], *k4 = K[3], *k5 = K[4], *k6 = K[5], *k7 = K[6];
    double yt[ND], yn[ND], err[ND];
    double min_step = 10 * fabs(nextafter(*t, INFINITY) - *t);
    double h = *h_abs < min_step ? min_step : *h_abs;
    int rejected = 0;
    memcpy(K[0], f, sizeof(double) * ND);
    for (;;) {
        if (h < min_step) return TOO_SMALL;
        double t_new = *t + h;
        if (t_new - bound > 0) t_new = bound;
        double hs = t_new - *t;
        h = fabs(hs);
        for (int i = 0; i < ND_; i++) yt[i] = z[i] + (f[i] * A21) * hs;
        if (eval_f(c, *t + C2 * hs, yt, k2)) return NONFINITE;
        for (int i = 0; i < ND_; i++) yt[i] = z[i] + (f[i] * A31 + k2[i] * A32) * hs;
        if (eval_f(c, *t + C3 * hs, yt, k3)) return NONFINITE;
        for (int i = 0; i < ND_; i++) yt[i] = z[i] + (f[i] * A41 + k2[i] * A42 + k3[i] * A43) * hs;
        if (eval_f(c, *t + C4 * hs, yt, k4)) return NONFINITE;
        for (int i = 0; i < ND_; i++) yt[i] = z[i] + (f[i] * A51 + k2[i] * A52 + k3[i] * A53 + k4[i] * A54) * hs;
        if (eval_f(c, *t + C5 * hs, yt, k5)) return NONFINITE;
        for (int i = 0; i < ND_; i++)
            yt[i] = z[i] + (f[i] * A61 + k2[i] * A62 + k3[i] * A63 + k4[i] * A64 + k5[i] * A65) * hs;
        if (eval_f(c, *t + hs, yt, k6)) return NONFINITE;
        for (int i = 0; i < ND_; i++)
            yn[i] = z[i] + hs * (f[i] * B1 + k3[i] * B3 + k4[i] * B4 + k5[i] * B5 + k6[i] * B6);
        if (eval_f(c, *t + hs, yn, k7)) return NONFINITE;
        for (int i = 0; i < ND_; i++) {
            double scale = atol + fmax(fabs(z[i]), fabs(yn[i])) * rtol;
            err[i] = (f[i] * E1 + k3[i] * E3 + k4[i] * E4 + k5[i] * E5 + k6[i] * E6 + k7[i] * E7) * hs / scale;
        }
        double norm = rms(err);
        if (norm < 1) {
            double factor = norm == 0 ? 10.0 : fmin(10.0, 0.9 * pow(norm, -0.2));
            if (rejected) factor = fmin(1.0, factor);
            h *= factor;
            *t = t_new;
            memcpy(z, yn, sizeof yn);
            memcpy(f, k7, sizeof(double) * ND);
            *h_abs = h;
            return OK;
        }
        h *= fmax(0.2, 0.9 * pow(norm, -0.2));
        rejected = 1;
    }
}

/* Dormand–Prince's free quartic interpolant, as scipy's RK45 dense output (its P matrix; the
   stage of k2 has no weight): y(t0 + x h) = z0 + h * sum_j Q_j x^(j+1), Q = K^T P. */
static const double P[7][4] = {
    {1.0, -8048581381.0 / 2820520608, 8663915743.0 / 2820520608, -12715105075.0 / 11282082432},
    {0.0, 0.0, 0.0, 0.0},
    {0.0, 131558114200.0 / 32700410799, -68118460800.0 / 10900136933, 87487479700.0 / 32700410799},
    {0.0, -1754552775.0 / 470086768, 14199869525.0 / 1410260304, -10690763975.0 / 1880347072},
    {0.0, 127303824393.0 / 49829197408, -318862633887.0 / 49829197408, 701980252875.0 / 199316789632},
    {0.0, -282668133.0 / 205662961, 2019193451.0 / 616988883, -1453857185.0 / 822651844},
    {0.0, 40617522.0 / 29380423, -110615467.0 / 29380423, 69997945.0 / 29380423},
};

static void dense_q(double K[7][ND], double Q[ND][4])
{
    for (int i = 0; i < ND_; i++)
        for (int j = 0; j < 4; j++) {
            double q = 0.0;
            for (int s = 0; s < 7; s++) q += K[s][i] * P[s][j];
            Q[i][j] = q;
        }
}

/* The state at t in a step from (t0, z0) of length h (t0 < t < t0 + h), into z. */
static void dense_at(double t0, double h, const double *z0, double Q[ND][4], double t, double *z)
{
    double x = (t - t0) / h;
    double x2 = x * x, x3 = x2 * x, x4 = x3 * x;
    for (int i = 0; i < ND_; i++) z[i] = z0[i] + h * (Q[i][0] * x + Q[i][1] * x2 + Q[i][2] * x3 + Q[i][3] * x4);
}

#include "dcml_steps.h" /* fixed_rk4 */

void dcml_free(void *ptr) { free(ptr); }

/* The actions of segment seg at time t in state y (raw), into u. */
static void actions_at(int seg, double t, const double *y, const double *p, const double *useg, double *u)
{
    for (int k = 0; k < NU_; k++) u[k] = useg[(long)seg * NU_ + k];
    dcml_actions(seg, t, y, p, u);
}

/* Every output as `simulate` reports it: row r's actions (the segment holding at t[r]: the first whose
   `until` is later, else the last) into U, and the row projected with them (when project). */
static void report(const double *p, long rows, const double *t, double *Y, const double *useg, int nseg,
                   const double *until, int project, double *U)
{
    int seg = 0;
    for (long r = 0; r < rows; r++) {
        while (seg < nseg - 1 && t[r] >= until[seg]) seg++;
        double u[NU];
        actions_at(seg, t[r], Y + r * NX, p, useg, u);
        if (project) PROJECT(Y + r * NX, u, p);
        for (int k = 0; k < NU_; k++) U[r * NU_ + k] = u[k];
    }
}

/* One simulation's inputs but its start (made once by the caller, only read here). pieces: [start, end)
   of each stretch of one action segment (piece_seg: its row of useg, the segment's constant actions with
   NaN where an expression sets one); until: each of the nseg segments' end. req: the requested output
   times (sorted), or nreq = 0 for every step. method: METHOD_RK45 or METHOD_RK4 (step hfix). */
typedef struct {
    const double *p;
    const double *piece_start, *piece_end;
    const int *piece_seg;
    const double *useg;
    const double *until;
    const double *req;
    double rtol, atol, hfix;
    int npieces, nseg, method, nreq;
    /* the watched values (see `dcml.simulation.limits`): watch_idx[k] < NX a configuration (as
       reported: projected when watch_project), else the action watch_idx[k] - NX; inside when
       watch_lo[k] <= value <= watch_hi[k]. watch_stop: the run stops at the first one outside. */
    const int *watch_idx;
    const double *watch_lo, *watch_hi;
    int nwatch, watch_project, watch_stop;
    int (*interrupted)(void); /* nonzero: stop (may be NULL) */
    /* RK45 with requested times: 1 takes its steps towards the piece's end and interpolates each output
       (`dense_at`), 0 lands a step exactly on each one (the step size reached carried on) */
    int dense;
} dcml_sim_t;

#define WREC (3 + NX) /* a watch record: t before the step, t after it, the value, the raw state before */

/* Record each watched value outside its limits at (t, z) (segment seg) that has no record yet (its
   rec[0] is NaN), with the step's start (t0, y0 raw); the number recorded. */
static int watch(const dcml_sim_t *s, ctx_t *c, double t0, const double *y0, double t, const double *z,
                 double *rec)
{
    double u[NU], ys[NX];
    set_state(c, z);
    actions_at(c->seg, t, c->y, s->p, s->useg, u);
    memcpy(ys, c->y, sizeof ys);
    if (s->watch_project) PROJECT(ys, u, s->p);
    int found = 0;
    for (int k = 0; k < s->nwatch; k++) {
        double *r = rec + (long)k * WREC;
        if (r[0] == r[0]) continue; /* recorded before */
        int i = s->watch_idx[k];
        double v = i < NX ? ys[i] : u[i - NX];
        if ((v >= s->watch_lo[k] && v <= s->watch_hi[k]) || !isfinite(v)) continue; /* not finite: f's error */
        r[0] = t0;
        r[1] = t;
        r[2] = v;
        memcpy(r + 3, y0, NX * sizeof(double));
        found++;
    }
    return found;
}

/* After each accepted step: OK, or TOO_LONG past MAX_STEPS, or STOPPED when asked to. */
static int counted(const dcml_sim_t *s, long steps)
{
    if (steps >= MAX_STEPS) return TOO_LONG;
    if (steps % CHECK_EVERY == 0 && s->interrupted && s->interrupted()) return STOPPED;
    return OK;
}

/* y0: every configuration at t = 0; with project & 1 the algebraic ones are computed here (y0 is
   projected in place with the actions at t = 0), with project & 2 the outputs are projected.
   The outputs, from t = 0, are one array of counts[0] times, then the states (counts[0] x NX;
   projected, when OK), then the actions (counts[0] x NU_): written into out when they fit in its cap
   doubles (*block = NULL), else into *block (to free with dcml_free). counts[1], counts[2]: accepted
   steps, evaluations of f. fail (on error): t, then the state (NX) and the actions (NU) f was
   evaluated at. Returns OK, NONFINITE (f or an action not finite; at t = 0: a singular start),
   TOO_SMALL, NO_MEMORY, SINGULAR (the projected start is not finite: nothing integrated), TOO_MANY (more
   than MAX_ROWS outputs), TOO_LONG (MAX_STEPS steps) or STOPPED (fail[0] is then the time reached), or LIMIT
   (a watched value outside its limits with watch_stop, or at the start: its record in rec, nwatch records
   of WREC doubles whose first is NaN on entry; the outputs end before the step that left). */
int dcml_simulate(const dcml_sim_t *s, int project, double *y0, double *fail, double *out, long cap, double **block,
                  long *counts, double *rec)
{
    const double *p = s->p, *piece_start = s->piece_start, *piece_end = s->piece_end, *useg = s->useg;
    const double *until = s->until, *req = s->req;
    const int *piece_seg = s->piece_seg;
    const int npieces = s->npieces, nseg = s->nseg, method = s->method, nreq = s->nreq;
    const double rtol = s->rtol, atol = s->atol, hfix = s->hfix;
    const int dense = s->dense && nreq > 0 && method != METHOD_RK4;
    double K[7][ND], Q[ND][4], z_old[ND], z_out[ND];
    ctx_t c;
    memset(&c, 0, sizeof c);
    c.p = p;
    *block = NULL;
    counts[0] = counts[1] = counts[2] = 0;
    if ((project & 1) && npieces > 0) {
        actions_at(piece_seg[0], 0.0, y0, p, useg, c.u);
        PROJECT(y0, c.u, p);
        for (int i = 0; i < NX; i++)
            if (!isfinite(y0[i])) return SINGULAR;
    }
    memcpy(c.y, y0, sizeof c.y);
    double z[ND], f[ND], y_before[NX], t_before = 0.0;
    for (int i = 0; i < ND_; i++) z[i] = y0[DIFF[i]];
    if (s->nwatch > 0 && npieces > 0) {
        c.seg = piece_seg[0];
        if (watch(s, &c, 0.0, y0, 0.0, z, rec)) return LIMIT;
    }
    out_t rec_ = {0, 0, 0, 0};
    out_t *outs = &rec_;
    long steps = 0;
    int status = OK, k = 0;
    double reached = 0.0;
    status = push(outs, 0.0, c.y);
    for (int piece = 0; piece < npieces && status == OK; piece++) {
        double t = piece_start[piece], end = piece_end[piece];
        c.seg = piece_seg[piece];
        c.useg = useg + (long)c.seg * NU_;
        double h_abs = -1.0;
        if (s->nwatch > 0 && piece > 0) { /* the new segment's actions, from the piece's start */
            set_state(&c, z);
            memcpy(y_before, c.y, sizeof y_before);
            if (watch(s, &c, t, y_before, t, z, rec) && s->watch_stop) status = LIMIT;
        }
        while (t < end && status == OK) {
            while (k < nreq && req[k] <= t) k++;
            double bound = (k < nreq && req[k] < end && !dense) ? req[k] : end;
            if (method == METHOD_RK4) {
                while (t < bound && status == OK) {
                    double step = (t + hfix < bound - 1e-9 * hfix) ? hfix : bound - t;
                    if (s->nwatch > 0) {
                        set_state(&c, z);
                        memcpy(y_before, c.y, sizeof y_before);
                        t_before = t;
                    }
                    status = fixed_rk4(&c, t, z, step);
                    if (status == OK) {
                        t = (step == bound - t) ? bound : t + step;
                        reached = t;
                        status = counted(s, ++steps);
                        if (status == OK && s->nwatch > 0 && watch(s, &c, t_before, y_before, t, z, rec)
                            && s->watch_stop)
                            status = LIMIT;
                        set_state(&c, z);
                        if (status == OK && nreq == 0) status = push(outs, t, c.y);
                    }
                }
            } else {
                if (eval_f(&c, t, z, f)) {
                    status = NONFINITE;
                    break;
                }
                if (h_abs < 0) {
                    int bad = 0;
                    h_abs = initial_step(&c, t, z, f, bound, rtol, atol, &bad);
                    if (bad) {
                        status = NONFINITE;
                        break;
                    }
                } else if (h_abs > bound - t) {
                    h_abs = bound - t;
                }
                while (t < bound && status == OK) {
                    double t_old = t;
                    if (s->nwatch > 0) {
                        set_state(&c, z);
                        memcpy(y_before, c.y, sizeof y_before);
                        t_before = t;
                    }
                    if (dense) memcpy(z_old, z, sizeof z_old);
                    status = dopri_step(&c, &t, z, f, &h_abs, bound, rtol, atol, K);
                    if (status == OK) {
                        reached = t;
                        status = counted(s, ++steps);
                        if (status == OK && s->nwatch > 0 && watch(s, &c, t_before, y_before, t, z, rec)
                            && s->watch_stop)
                            status = LIMIT;
                        set_state(&c, z);
                        if (status == OK && nreq == 0) status = push(outs, t, c.y);
                        /* the outputs in (t_old, t], also after a step that left a limit (the caller keeps
                           those before the crossing it locates); one at the step's end is its state */
                        int have_q = 0;
                        for (; dense && (status == OK || status == LIMIT) && k < nreq && req[k] <= t; k++) {
                            if (req[k] < t) {
                                if (!have_q) dense_q(K, Q);
                                have_q = 1;
                                dense_at(t_old, t - t_old, z_old, Q, req[k], z_out);
                                set_state(&c, z_out);
                            } else {
                                set_state(&c, z);
                            }
                            int pushed = push(outs, req[k], c.y);
                            if (pushed != OK) status = pushed;
                        }
                        set_state(&c, z);
                    }
                }
            }
            if (status == OK && k < nreq && t >= req[k]) {
                set_state(&c, z);
                status = push(outs, t, c.y);
                k++;
            }
        }
    }
    if (status == NONFINITE || status == TOO_SMALL) {
        fail[0] = status == NONFINITE ? c.bad_t : 0.0;
        memcpy(fail + 1, c.y, NX * sizeof(double));
        for (int j = 0; j < NU_; j++) fail[1 + NX + j] = c.u[j];
    }
    counts[1] = steps;
    counts[2] = c.nfev;
    if (status == TOO_MANY || status == TOO_LONG || status == STOPPED) fail[0] = reached;
    if (status == NO_MEMORY || status == TOO_MANY || status == TOO_LONG || status == STOPPED) {
        free(outs->t);
        free(outs->y);
        return status;
    }
    size_t size = (size_t)outs->n * (1 + NX + NU_);
    double *all = cap > 0 && size <= (size_t)cap ? out : (double *)malloc(size * sizeof(double) + sizeof(double));
    if (!all) {
        free(outs->t);
        free(outs->y);
        return NO_MEMORY;
    }
    memcpy(all, outs->t, (size_t)outs->n * sizeof(double));
    memcpy(all + outs->n, outs->y, (size_t)outs->n * NX * sizeof(double));
    free(outs->t);
    free(outs->y);
    if (status == OK || status == LIMIT)
        report(p, outs->n, all, all + outs->n, useg, nseg, until, project & 2, all + outs->n * (1 + NX));
    *block = all == out ? NULL : all;
    counts[0] = outs->n;
    return status;
}

/* One step of dt (METHOD_RK4 or METHOD_EULER: the generated kernel) of every configuration of x, then
   x projected (the kernels project when the model has algebraic or periodic configurations; else
   PROJECT leaves x as it is). */
static void advance(double *x, const double *u, const double *p, double dt, int method)
{
    if (method == METHOD_EULER)
        STEP_EULER(x, u, p, dt, x, NULL, NULL);
    else
        STEP_RK4(x, u, p, dt, x, NULL, NULL);
}

/* X (n_states, NX) projected in place, state i with the actions at U + i * u_state. */
void dcml_project_rows(const double *p, long n_states, double *X, const double *U, long u_state)
{
    for (long i = 0; i < n_states; i++) PROJECT(X + i * NX, U + i * u_state, p);
}

/* X (n_states, NX) moved in place through `steps` steps of dt (METHOD_RK4 or METHOD_EULER); state i's
   action at step s is at U + i * u_state + s * u_step (u_step 0: held). traj (not NULL): state i
   after step s is written at traj + i * traj_state + s * NX. */
void dcml_step_rows(const double *p, long n_states, double *X, const double *U, long u_state, long u_step,
                    double dt, long steps, int method, double *traj, long traj_state)
{
    for (long i = 0; i < n_states; i++) {
        double x[NX];
        memcpy(x, X + i * NX, sizeof x);
        for (long s = 0; s < steps; s++) {
            advance(x, U + i * u_state + s * u_step, p, dt, method);
            if (traj) memcpy(traj + i * traj_state + s * NX, x, sizeof x);
        }
        memcpy(X + i * NX, x, sizeof x);
    }
}

/* `dcml_project_rows` and `dcml_step_rows` with parameters of their own for every state: state i's at
   P + i * p_state (a Monte Carlo over parameter draws; the same operations per state as the others). */
void dcml_project_rows_p(const double *P, long p_state, long n_states, double *X, const double *U, long u_state)
{
    for (long i = 0; i < n_states; i++) dcml_project_rows(P + i * p_state, 1, X + i * NX, U + i * u_state, u_state);
}

void dcml_step_rows_p(const double *P, long p_state, long n_states, double *X, const double *U, long u_state,
                      long u_step, double dt, long steps, int method, double *traj, long traj_state)
{
    for (long i = 0; i < n_states; i++)
        dcml_step_rows(P + i * p_state, 1, X + i * NX, U + i * u_state, u_state, u_step, dt, steps, method,
                       traj ? traj + i * traj_state : NULL, traj_state);
}

/* N states through `steps` steps of dt from X0 (projected first, with the first step's actions),
   out: (N, NX), or (N, steps + 1, NX) with keep (the start included). U: one row per state, or per
   state and step (per_step). */
void dcml_propagate(const double *p, long n_states, const double *X0, const double *U, int per_step, double dt,
                    long steps, int method, int keep, double *out)
{
    static const double zeros[NU] = {0};
    for (long i = 0; i < n_states; i++) {
        double x[NX];
        memcpy(x, X0 + i * NX, sizeof x);
        const double *u = per_step ? (steps > 0 ? U + (i * steps) * NU_ : zeros) : U + i * NU_;
        PROJECT(x, u, p);
        double *row = keep ? out + i * (steps + 1) * NX : out + i * NX;
        if (keep) memcpy(row, x, sizeof x);
        dcml_step_rows(p, 1, x, u, 0, per_step ? NU_ : 0, dt, steps, method, keep ? row + NX : NULL, 0);
        if (!keep) memcpy(row, x, sizeof x);
    }
}

/* -- the warm call's entry (`dcml.simulation.warm`) --------------------------------------------------
   `dcml_run`: `dcml_simulate` with every argument but `s` in one buffer of doubles, so that a warm call
   from Python passes two pointers and converts nothing. The caller writes buf[0] (the `project` flags),
   buf[1] (the room for outputs, in doubles) and the start's ND differential configurations from buf[2];
   then come, written here: the start (NX: the algebraic configurations computed when project & 1), the
   counts (outputs, accepted steps, evaluations of f), the failure record (1 + NX + NU_ doubles), the
   watch records (nwatch of WREC) and the outputs (as `dcml_simulate` lays them out). Returns
   `dcml_simulate`'s status; RUN_FOUND for OK with a watched value recorded outside its limits; RUN_OUTGREW
   when the outputs did not fit the room (nothing is kept: the caller's general path runs it again). */
enum { RUN_FOUND = 100, RUN_OUTGREW = 101 };

int dcml_run(const dcml_sim_t *s, double *buf)
{
    const int project = (int)buf[0];
    const long cap = (long)buf[1];
    const double *z0 = buf + 2;
    double *y0 = buf + 2 + ND_, *counts_out = y0 + NX, *fail = counts_out + 3, *rec = fail + 1 + NX + NU_;
    double *out = rec + (long)s->nwatch * WREC, *block = NULL;
    long counts[3];
    for (int i = 0; i < NX; i++) y0[i] = 0.0;
    for (int i = 0; i < ND_; i++) y0[DIFF[i]] = z0[i];
    for (int k = 0; k < s->nwatch; k++) rec[(long)k * WREC] = NAN;
    int status = dcml_simulate(s, project, y0, fail, out, cap, &block, counts, rec);
    for (int i = 0; i < 3; i++) counts_out[i] = (double)counts[i];
    if (block) {
        free(block);
        return RUN_OUTGREW;
    }
    for (int k = 0; status == OK && k < s->nwatch; k++)
        if (rec[(long)k * WREC] == rec[(long)k * WREC]) return RUN_FOUND;
    return status;
}
