/* The native engine's integrators around one model's generated C (see dcml/simulation/native_source.py, which
   writes the two files included here for each model):

   dcml_model.h: the model's generated header, NX (configurations), NU_ (actions), ND_ (differential
   configurations) and DIFF (their indices), RHS, PROJECT, STEP_RK4 and STEP_EULER (the generated
   kernels), the METHOD_* codes (dcml/simulation/methods.py), MAX_ROWS and MAX_STEPS, and
   `dcml_actions` (the action expressions).
   dcml_steps.h: `fixed_rk4`, the generated RK4 step over the differential configurations with the
   rates of `eval_f` (actions of time and state at every stage), included where eval_f is defined.

   It defines:
   * `dcml_simulate`: the whole simulation in one call — the start projected, then Dormand–Prince 5(4)
     (RK45) or Hairer's DOP853, both with exactly SciPy's step control (initial step selection, safety 0.9,
     factors 0.2…10, error exponent -1/(q + 1), RMS error norm, minimum step 10 ulp, restart at every
     switch), or fixed-step RK4; only the differential configurations are integrated; an adaptive method
     takes its own steps and interpolates each requested output time with its dense output (SciPy's: RK45's
     free quartic, DOP853's 7th-order polynomial with its three extra stages), or with `dense` 0 lands a
     step exactly on each one (the step size reached is carried on), as RK4 always does (its step is the
     output step); f not finite stops the run with the time, state and actions; the outputs come back as
     `simulate` reports them (each with its actions, projected with them).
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

/* The adaptive methods: two embedded Runge–Kutta pairs under one step control, SciPy's (`RungeKutta._step_impl`
   and `select_initial_step`: safety 0.9, factors 0.2…10, error exponent -1/(q + 1) for an error estimator of
   order q, RMS error norm, minimum step 10 ulp), each with its dense output. A step's stages are kept in
   K (NK rows): f at the step's start, the method's stages, f at its end, then those only the interpolant
   needs; F holds the interpolant's coefficients (up to 7 rows). */
#define NK 16
#define NF 7

/* The order of a method's error estimator (the step control's exponent), and the row of K that holds f
   at the end of an accepted step (the next step's first stage). */
#define ERR_ORDER(method) ((method) == METHOD_DOP853 ? 7 : 4)
#define F_END(method) ((method) == METHOD_DOP853 ? 12 : 6)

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

/* One try of a step hs from (t, z), f at t in K[0]: the new state into yn, the stages into K[1..6] (K[6]
   is f at t + hs); the error's RMS norm against atol + rtol max(|z|, |yn|), or -1 when f is not finite. */
static double rk45_try(ctx_t *c, double t, const double *z, double hs, double K[NK][ND], double *yn, double rtol,
                       double atol)
{
    const double *f = K[0];
    double *k2 = K[1], *k3 = K[2], *k4 = K[3], *k5 = K[4], *k6 = K[5], *k7 = K[6];
    double yt[ND], err[ND];
    for (int i = 0; i < ND_; i++) yt[i] = z[i] + (f[i] * A21) * hs;
    if (eval_f(c, t + C2 * hs, yt, k2)) return -1.0;
    for (int i = 0; i < ND_; i++) yt[i] = z[i] + (f[i] * A31 + k2[i] * A32) * hs;
    if (eval_f(c, t + C3 * hs, yt, k3)) return -1.0;
    for (int i = 0; i < ND_; i++) yt[i] = z[i] + (f[i] * A41 + k2[i] * A42 + k3[i] * A43) * hs;
    if (eval_f(c, t + C4 * hs, yt, k4)) return -1.0;
    for (int i = 0; i < ND_; i++) yt[i] = z[i] + (f[i] * A51 + k2[i] * A52 + k3[i] * A53 + k4[i] * A54) * hs;
    if (eval_f(c, t + C5 * hs, yt, k5)) return -1.0;
    for (int i = 0; i < ND_; i++)
        yt[i] = z[i] + (f[i] * A61 + k2[i] * A62 + k3[i] * A63 + k4[i] * A64 + k5[i] * A65) * hs;
    if (eval_f(c, t + hs, yt, k6)) return -1.0;
    for (int i = 0; i < ND_; i++)
        yn[i] = z[i] + hs * (f[i] * B1 + k3[i] * B3 + k4[i] * B4 + k5[i] * B5 + k6[i] * B6);
    if (eval_f(c, t + hs, yn, k7)) return -1.0;
    for (int i = 0; i < ND_; i++) {
        double scale = atol + fmax(fabs(z[i]), fabs(yn[i])) * rtol;
        err[i] = (f[i] * E1 + k3[i] * E3 + k4[i] * E4 + k5[i] * E5 + k6[i] * E6 + k7[i] * E7) * hs / scale;
    }
    return rms(err);
}

/* DOP853: Hairer's explicit Runge–Kutta pair of order 8 with its 5th- and 3rd-order error estimates and
   7th-order dense output (Hairer, Nørsett & Wanner, Solving ODEs I, II.5 and II.6; the coefficients of
   dop853.f, as scipy.integrate.DOP853). C: the nodes; A: the stages (rows 13–15: the interpolant's three
   extra stages); B: the weights (A's row 12); E5 and E3: the two error estimates' weights; D: the
   interpolant's coefficients of the 4th to 7th powers. */
static const double D8C[16] = {0.0, 0.526001519587677318785587544488e-01, 0.789002279381515978178381316732e-01,
    0.118350341907227396726757197510, 0.281649658092772603273242802490, 0.333333333333333333333333333333, 0.25,
    0.307692307692307692307692307692, 0.651282051282051282051282051282, 0.6, 0.857142857142857142857142857142, 1.0,
    1.0, 0.1, 0.2, 0.777777777777777777777777777778};
static const double D8A[16][16] = {
    {0},
    {[0] = 5.26001519587677318785587544488e-2},
    {[0] = 1.97250569845378994544595329183e-2, [1] = 5.91751709536136983633785987549e-2},
    {[0] = 2.95875854768068491816892993775e-2, [2] = 8.87627564304205475450678981324e-2},
    {[0] = 2.41365134159266685502369798665e-1, [2] = -8.84549479328286085344864962717e-1,
     [3] = 9.24834003261792003115737966543e-1},
    {[0] = 3.7037037037037037037037037037e-2, [3] = 1.70828608729473871279604482173e-1,
     [4] = 1.25467687566822425016691814123e-1},
    {[0] = 3.7109375e-2, [3] = 1.70252211019544039314978060272e-1, [4] = 6.02165389804559606850219397283e-2,
     [5] = -1.7578125e-2},
    {[0] = 3.70920001185047927108779319836e-2, [3] = 1.70383925712239993810214054705e-1,
     [4] = 1.07262030446373284651809199168e-1, [5] = -1.53194377486244017527936158236e-2,
     [6] = 8.27378916381402288758473766002e-3},
    {[0] = 6.24110958716075717114429577812e-1, [3] = -3.36089262944694129406857109825,
     [4] = -8.68219346841726006818189891453e-1, [5] = 2.75920996994467083049415600797e1,
     [6] = 2.01540675504778934086186788979e1, [7] = -4.34898841810699588477366255144e1},
    {[0] = 4.77662536438264365890433908527e-1, [3] = -2.48811461997166764192642586468,
     [4] = -5.90290826836842996371446475743e-1, [5] = 2.12300514481811942347288949897e1,
     [6] = 1.52792336328824235832596922938e1, [7] = -3.32882109689848629194453265587e1,
     [8] = -2.03312017085086261358222928593e-2},
    {[0] = -9.3714243008598732571704021658e-1, [3] = 5.18637242884406370830023853209,
     [4] = 1.09143734899672957818500254654, [5] = -8.14978701074692612513997267357,
     [6] = -1.85200656599969598641566180701e1, [7] = 2.27394870993505042818970056734e1,
     [8] = 2.49360555267965238987089396762, [9] = -3.0467644718982195003823669022},
    {[0] = 2.27331014751653820792359768449, [3] = -1.05344954667372501984066689879e1,
     [4] = -2.00087205822486249909675718444, [5] = -1.79589318631187989172765950534e1,
     [6] = 2.79488845294199600508499808837e1, [7] = -2.85899827713502369474065508674,
     [8] = -8.87285693353062954433549289258, [9] = 1.23605671757943030647266201528e1,
     [10] = 6.43392746015763530355970484046e-1},
    {[0] = 5.42937341165687622380535766363e-2, [5] = 4.45031289275240888144113950566,
     [6] = 1.89151789931450038304281599044, [7] = -5.8012039600105847814672114227,
     [8] = 3.1116436695781989440891606237e-1, [9] = -1.52160949662516078556178806805e-1,
     [10] = 2.01365400804030348374776537501e-1, [11] = 4.47106157277725905176885569043e-2},
    {[0] = 5.61675022830479523392909219681e-2, [6] = 2.53500210216624811088794765333e-1,
     [7] = -2.46239037470802489917441475441e-1, [8] = -1.24191423263816360469010140626e-1,
     [9] = 1.5329179827876569731206322685e-1, [10] = 8.20105229563468988491666602057e-3,
     [11] = 7.56789766054569976138603589584e-3, [12] = -8.298e-3},
    {[0] = 3.18346481635021405060768473261e-2, [5] = 2.83009096723667755288322961402e-2,
     [6] = 5.35419883074385676223797384372e-2, [7] = -5.49237485713909884646569340306e-2,
     [10] = -1.08347328697249322858509316994e-4, [11] = 3.82571090835658412954920192323e-4,
     [12] = -3.40465008687404560802977114492e-4, [13] = 1.41312443674632500278074618366e-1},
    {[0] = -4.28896301583791923408573538692e-1, [5] = -4.69762141536116384314449447206,
     [6] = 7.68342119606259904184240953878, [7] = 4.06898981839711007970213554331,
     [8] = 3.56727187455281109270669543021e-1, [12] = -1.39902416515901462129418009734e-3,
     [13] = 2.9475147891527723389556272149, [14] = -9.15095847217987001081870187138},
};
static const double D8E5[12] = {[0] = 0.1312004499419488073250102996e-1, [5] = -0.1225156446376204440720569753e+1,
    [6] = -0.4957589496572501915214079952, [7] = 0.1664377182454986536961530415e+1,
    [8] = -0.3503288487499736816886487290, [9] = 0.3341791187130174790297318841,
    [10] = 0.8192320648511571246570742613e-1, [11] = -0.2235530786388629525884427845e-1};
static const double D8D[4][16] = {
    {[0] = -0.84289382761090128651353491142e+1, [5] = 0.56671495351937776962531783590,
     [6] = -0.30689499459498916912797304727e+1, [7] = 0.23846676565120698287728149680e+1,
     [8] = 0.21170345824450282767155149946e+1, [9] = -0.87139158377797299206789907490,
     [10] = 0.22404374302607882758541771650e+1, [11] = 0.63157877876946881815570249290,
     [12] = -0.88990336451333310820698117400e-1, [13] = 0.18148505520854727256656404962e+2,
     [14] = -0.91946323924783554000451984436e+1, [15] = -0.44360363875948939664310572000e+1},
    {[0] = 0.10427508642579134603413151009e+2, [5] = 0.24228349177525818288430175319e+3,
     [6] = 0.16520045171727028198505394887e+3, [7] = -0.37454675472269020279518312152e+3,
     [8] = -0.22113666853125306036270938578e+2, [9] = 0.77334326684722638389603898808e+1,
     [10] = -0.30674084731089398182061213626e+2, [11] = -0.93321305264302278729567221706e+1,
     [12] = 0.15697238121770843886131091075e+2, [13] = -0.31139403219565177677282850411e+2,
     [14] = -0.93529243588444783865713862664e+1, [15] = 0.35816841486394083752465898540e+2},
    {[0] = 0.19985053242002433820987653617e+2, [5] = -0.38703730874935176555105901742e+3,
     [6] = -0.18917813819516756882830838328e+3, [7] = 0.52780815920542364900561016686e+3,
     [8] = -0.11573902539959630126141871134e+2, [9] = 0.68812326946963000169666922661e+1,
     [10] = -0.10006050966910838403183860980e+1, [11] = 0.77771377980534432092869265740,
     [12] = -0.27782057523535084065932004339e+1, [13] = -0.60196695231264120758267380846e+2,
     [14] = 0.84320405506677161018159903784e+2, [15] = 0.11992291136182789328035130030e+2},
    {[0] = -0.25693933462703749003312586129e+2, [5] = -0.15418974869023643374053993627e+3,
     [6] = -0.23152937917604549567536039109e+3, [7] = 0.35763911791061412378285349910e+3,
     [8] = 0.93405324183624310003907691704e+2, [9] = -0.37458323136451633156875139351e+2,
     [10] = 0.10409964950896230045147246184e+3, [11] = 0.29840293426660503123344363579e+2,
     [12] = -0.43533456590011143754432175058e+2, [13] = 0.96324553959188282948394950600e+2,
     [14] = -0.39177261675615439165231486172e+2, [15] = -0.14972683625798562581422125276e+3},
};
#define D8B D8A[12]
/* E3: the 8th-order weights (B) less those of the embedded 3rd-order formula */
static const double D8E3[12] = {[0] = 5.42937341165687622380535766363e-2 - 0.244094488188976377952755905512,
    [5] = 4.45031289275240888144113950566, [6] = 1.89151789931450038304281599044,
    [7] = -5.8012039600105847814672114227,
    [8] = 3.1116436695781989440891606237e-1 - 0.733846688281611857341361741547,
    [9] = -1.52160949662516078556178806805e-1, [10] = 2.01365400804030348374776537501e-1,
    [11] = 4.47106157277725905176885569043e-2 - 0.220588235294117647058823529412e-1};

/* rk45_try for DOP853: the stages into K[1..12] (K[12] is f at t + hs); the error norm is SciPy's
   combination of the two estimates, |hs| e5^2 / sqrt((e5^2 + 0.01 e3^2) n) with e5, e3 their 2-norms
   (scaled), which is 0 when both are. */
static double dop853_try(ctx_t *c, double t, const double *z, double hs, double K[NK][ND], double *yn, double rtol,
                         double atol)
{
    double yt[ND];
    for (int i = 0; i < ND_; i++)
        yt[i] = z[i] + (K[0][i] * D8A[1][0]) * hs;
    if (eval_f(c, t + D8C[1] * hs, yt, K[1])) return -1.0;
    for (int i = 0; i < ND_; i++)
        yt[i] = z[i] + (K[0][i] * D8A[2][0] + K[1][i] * D8A[2][1]) * hs;
    if (eval_f(c, t + D8C[2] * hs, yt, K[2])) return -1.0;
    for (int i = 0; i < ND_; i++)
        yt[i] = z[i] + (K[0][i] * D8A[3][0] + K[2][i] * D8A[3][2]) * hs;
    if (eval_f(c, t + D8C[3] * hs, yt, K[3])) return -1.0;
    for (int i = 0; i < ND_; i++)
        yt[i] = z[i] + (K[0][i] * D8A[4][0] + K[2][i] * D8A[4][2] + K[3][i] * D8A[4][3]) * hs;
    if (eval_f(c, t + D8C[4] * hs, yt, K[4])) return -1.0;
    for (int i = 0; i < ND_; i++)
        yt[i] = z[i] + (K[0][i] * D8A[5][0] + K[3][i] * D8A[5][3] + K[4][i] * D8A[5][4]) * hs;
    if (eval_f(c, t + D8C[5] * hs, yt, K[5])) return -1.0;
    for (int i = 0; i < ND_; i++)
        yt[i] = z[i] + (K[0][i] * D8A[6][0] + K[3][i] * D8A[6][3] + K[4][i] * D8A[6][4] + K[5][i] * D8A[6][5]) * hs;
    if (eval_f(c, t + D8C[6] * hs, yt, K[6])) return -1.0;
    for (int i = 0; i < ND_; i++)
        yt[i] = z[i] + (K[0][i] * D8A[7][0] + K[3][i] * D8A[7][3] + K[4][i] * D8A[7][4] + K[5][i] * D8A[7][5] +
                           K[6][i] * D8A[7][6]) * hs;
    if (eval_f(c, t + D8C[7] * hs, yt, K[7])) return -1.0;
    for (int i = 0; i < ND_; i++)
        yt[i] = z[i] + (K[0][i] * D8A[8][0] + K[3][i] * D8A[8][3] + K[4][i] * D8A[8][4] + K[5][i] * D8A[8][5] +
                           K[6][i] * D8A[8][6] + K[7][i] * D8A[8][7]) * hs;
    if (eval_f(c, t + D8C[8] * hs, yt, K[8])) return -1.0;
    for (int i = 0; i < ND_; i++)
        yt[i] = z[i] + (K[0][i] * D8A[9][0] + K[3][i] * D8A[9][3] + K[4][i] * D8A[9][4] + K[5][i] * D8A[9][5] +
                           K[6][i] * D8A[9][6] + K[7][i] * D8A[9][7] + K[8][i] * D8A[9][8]) * hs;
    if (eval_f(c, t + D8C[9] * hs, yt, K[9])) return -1.0;
    for (int i = 0; i < ND_; i++)
        yt[i] = z[i] + (K[0][i] * D8A[10][0] + K[3][i] * D8A[10][3] + K[4][i] * D8A[10][4] + K[5][i] * D8A[10][5] +
                           K[6][i] * D8A[10][6] + K[7][i] * D8A[10][7] + K[8][i] * D8A[10][8] + K[9][i] *
                           D8A[10][9]) * hs;
    if (eval_f(c, t + D8C[10] * hs, yt, K[10])) return -1.0;
    for (int i = 0; i < ND_; i++)
        yt[i] = z[i] + (K[0][i] * D8A[11][0] + K[3][i] * D8A[11][3] + K[4][i] * D8A[11][4] + K[5][i] * D8A[11][5] +
                           K[6][i] * D8A[11][6] + K[7][i] * D8A[11][7] + K[8][i] * D8A[11][8] + K[9][i] * D8A[11][9]
                           + K[10][i] * D8A[11][10]) * hs;
    if (eval_f(c, t + D8C[11] * hs, yt, K[11])) return -1.0;
    for (int i = 0; i < ND_; i++)
        yn[i] = z[i] + hs * (K[0][i] * D8B[0] + K[5][i] * D8B[5] + K[6][i] * D8B[6] + K[7][i] * D8B[7] + K[8][i] *
                            D8B[8] + K[9][i] * D8B[9] + K[10][i] * D8B[10] + K[11][i] * D8B[11]);
    if (eval_f(c, t + hs, yn, K[12])) return -1.0;
    double e5 = 0.0, e3 = 0.0;
    for (int i = 0; i < ND_; i++) {
        double scale = atol + fmax(fabs(z[i]), fabs(yn[i])) * rtol;
        double v5 = (K[0][i] * D8E5[0] + K[5][i] * D8E5[5] + K[6][i] * D8E5[6] + K[7][i] * D8E5[7] + K[8][i] *
                      D8E5[8] + K[9][i] * D8E5[9] + K[10][i] * D8E5[10] + K[11][i] * D8E5[11]) / scale;
        double v3 = (K[0][i] * D8E3[0] + K[5][i] * D8E3[5] + K[6][i] * D8E3[6] + K[7][i] * D8E3[7] + K[8][i] *
                      D8E3[8] + K[9][i] * D8E3[9] + K[10][i] * D8E3[10] + K[11][i] * D8E3[11]) / scale;
        e5 += v5 * v5;
        e3 += v3 * v3;
    }
    if (e5 == 0.0 && e3 == 0.0) return 0.0;
    return fabs(hs) * e5 / sqrt((e5 + 0.01 * e3) * (double)ND);
}

static double initial_step(ctx_t *c, double t0, const double *y0, const double *f0, double bound, double rtol,
                           double atol, int order, int *fail)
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
        h1 = pow(0.01 / fmax(d1, d2), 1.0 / (order + 1));
    return fmin(fmin(100 * h0, h1), interval);
}

/* One accepted step of `method` (METHOD_RK45 or METHOD_DOP853) from t towards bound (scipy's
   RungeKutta._step_impl); z and f updated in place, the step's stages left in K for the interpolant. */
static int adaptive_step(ctx_t *c, int method, double *t, double *z, double *f, double *h_abs, double bound,
                         double rtol, double atol, double K[NK][ND])
{
    double yn[ND];
    const double exponent = -1.0 / (ERR_ORDER(method) + 1);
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
        double norm = method == METHOD_DOP853 ? dop853_try(c, *t, z, hs, K, yn, rtol, atol)
                                              : rk45_try(c, *t, z, hs, K, yn, rtol, atol);
        if (norm < 0) return NONFINITE;
        if (norm < 1) {
            double factor = norm == 0 ? 10.0 : fmin(10.0, 0.9 * pow(norm, exponent));
            if (rejected) factor = fmin(1.0, factor);
            h *= factor;
            *t = t_new;
            memcpy(z, yn, sizeof yn);
            memcpy(f, K[F_END(method)], sizeof(double) * ND);
            *h_abs = h;
            return OK;
        }
        h *= fmax(0.2, 0.9 * pow(norm, exponent));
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

/* The interpolant of the step just accepted, from (t0, z0) of length h to z (f there: f), into F: RK45's
   Q_j (rows 0..3); DOP853's F_0..F_6 as scipy's Dop853DenseOutput, after its three extra stages
   (evaluations of f, so 0 or -1 when f is not finite). */
static int dense_coeffs(ctx_t *c, int method, double t0, double h, const double *z0, const double *z, const double *f,
                        double K[NK][ND], double F[NF][ND])
{
    if (method != METHOD_DOP853) {
        for (int i = 0; i < ND_; i++)
            for (int j = 0; j < 4; j++) {
                double q = 0.0;
                for (int s = 0; s < 7; s++) q += K[s][i] * P[s][j];
                F[j][i] = q;
            }
        return 0;
    }
    double yt[ND];
    for (int i = 0; i < ND_; i++)
        yt[i] = z0[i] + (K[0][i] * D8A[13][0] + K[6][i] * D8A[13][6] + K[7][i] * D8A[13][7] + K[8][i] * D8A[13][8] +
                            K[9][i] * D8A[13][9] + K[10][i] * D8A[13][10] + K[11][i] * D8A[13][11] + K[12][i] *
                            D8A[13][12]) * h;
    if (eval_f(c, t0 + D8C[13] * h, yt, K[13])) return -1;
    for (int i = 0; i < ND_; i++)
        yt[i] = z0[i] + (K[0][i] * D8A[14][0] + K[5][i] * D8A[14][5] + K[6][i] * D8A[14][6] + K[7][i] * D8A[14][7] +
                            K[10][i] * D8A[14][10] + K[11][i] * D8A[14][11] + K[12][i] * D8A[14][12] + K[13][i] *
                            D8A[14][13]) * h;
    if (eval_f(c, t0 + D8C[14] * h, yt, K[14])) return -1;
    for (int i = 0; i < ND_; i++)
        yt[i] = z0[i] + (K[0][i] * D8A[15][0] + K[5][i] * D8A[15][5] + K[6][i] * D8A[15][6] + K[7][i] * D8A[15][7] +
                            K[8][i] * D8A[15][8] + K[12][i] * D8A[15][12] + K[13][i] * D8A[15][13] + K[14][i] *
                            D8A[15][14]) * h;
    if (eval_f(c, t0 + D8C[15] * h, yt, K[15])) return -1;
    for (int i = 0; i < ND_; i++) {
        double dy = z[i] - z0[i];
        F[0][i] = dy;
        F[1][i] = h * K[0][i] - dy;
        F[2][i] = 2 * dy - h * (f[i] + K[0][i]);
        F[3][i] = h * (K[0][i] * D8D[0][0] + K[5][i] * D8D[0][5] + K[6][i] * D8D[0][6] + K[7][i] * D8D[0][7] +
                        K[8][i] * D8D[0][8] + K[9][i] * D8D[0][9] + K[10][i] * D8D[0][10] + K[11][i] * D8D[0][11] +
                        K[12][i] * D8D[0][12] + K[13][i] * D8D[0][13] + K[14][i] * D8D[0][14] + K[15][i] *
                        D8D[0][15]);
        F[4][i] = h * (K[0][i] * D8D[1][0] + K[5][i] * D8D[1][5] + K[6][i] * D8D[1][6] + K[7][i] * D8D[1][7] +
                        K[8][i] * D8D[1][8] + K[9][i] * D8D[1][9] + K[10][i] * D8D[1][10] + K[11][i] * D8D[1][11] +
                        K[12][i] * D8D[1][12] + K[13][i] * D8D[1][13] + K[14][i] * D8D[1][14] + K[15][i] *
                        D8D[1][15]);
        F[5][i] = h * (K[0][i] * D8D[2][0] + K[5][i] * D8D[2][5] + K[6][i] * D8D[2][6] + K[7][i] * D8D[2][7] +
                        K[8][i] * D8D[2][8] + K[9][i] * D8D[2][9] + K[10][i] * D8D[2][10] + K[11][i] * D8D[2][11] +
                        K[12][i] * D8D[2][12] + K[13][i] * D8D[2][13] + K[14][i] * D8D[2][14] + K[15][i] *
                        D8D[2][15]);
        F[6][i] = h * (K[0][i] * D8D[3][0] + K[5][i] * D8D[3][5] + K[6][i] * D8D[3][6] + K[7][i] * D8D[3][7] +
                        K[8][i] * D8D[3][8] + K[9][i] * D8D[3][9] + K[10][i] * D8D[3][10] + K[11][i] * D8D[3][11] +
                        K[12][i] * D8D[3][12] + K[13][i] * D8D[3][13] + K[14][i] * D8D[3][14] + K[15][i] *
                        D8D[3][15]);
    }
    return 0;
}

/* The state at t in that step (t0 < t < t0 + h), into z. */
static void dense_at(int method, double t0, double h, const double *z0, double F[NF][ND], double t, double *z)
{
    double x = (t - t0) / h;
    if (method != METHOD_DOP853) {
        double x2 = x * x, x3 = x2 * x, x4 = x3 * x;
        for (int i = 0; i < ND_; i++) z[i] = z0[i] + h * (F[0][i] * x + F[1][i] * x2 + F[2][i] * x3 + F[3][i] * x4);
        return;
    }
    double x1 = 1 - x; /* scipy's nested form: the powers alternate x and 1 - x from F_6 down */
    for (int i = 0; i < ND_; i++) {
        double y = F[6][i] * x;
        y = (y + F[5][i]) * x1;
        y = (y + F[4][i]) * x;
        y = (y + F[3][i]) * x1;
        y = (y + F[2][i]) * x;
        y = (y + F[1][i]) * x1;
        y = (y + F[0][i]) * x;
        z[i] = y + z0[i];
    }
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
   times (sorted), or nreq = 0 for every step. method: METHOD_RK45, METHOD_DOP853 or METHOD_RK4 (step hfix). */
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
    /* an adaptive method with requested times: 1 takes its steps towards the piece's end and interpolates each output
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
    double K[NK][ND], F[NF][ND], z_old[ND], z_out[ND];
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
                    h_abs = initial_step(&c, t, z, f, bound, rtol, atol, ERR_ORDER(method), &bad);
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
                    status = adaptive_step(&c, method, &t, z, f, &h_abs, bound, rtol, atol, K);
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
                        int have_f = 0;
                        for (; dense && (status == OK || status == LIMIT) && k < nreq && req[k] <= t; k++) {
                            if (req[k] < t) {
                                if (!have_f && dense_coeffs(&c, method, t_old, t - t_old, z_old, z, f, K, F)) {
                                    if (status == OK) status = NONFINITE; /* a limit left first stays the cause */
                                    break;
                                }
                                have_f = 1;
                                dense_at(method, t_old, t - t_old, z_old, F, req[k], z_out);
                                set_state(&c, z_out);
                            } else {
                                set_state(&c, z);
                            }
                            int pushed = push(outs, req[k], c.y);
                            if (pushed != OK) status = pushed;
                        }
                        if (status != NONFINITE) set_state(&c, z); /* else c.y is where f failed */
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
