/* The part of a DCML FMU that FMI 3 and FMI 2 share (dcml_fmi3.c and dcml_fmi2.c include it after the
   native runtime, dcml_sim.c, and the model's dcml_fmu_model.h, written by dcml.fmu.sources):

   * one instance's values: the time, every configuration y (the differential ones are the FMU's
     continuous states, integrated as they are, never wrapped), the actions u (the inputs, held between
     the importer's calls), the parameters p, and the Co-Simulation settings;
   * the variables by value reference (VR_*), each read through `fmu_get` and written through `fmu_set`,
     which refuses (with a logged message) a value outside the model's limits;
   * f of the differential configurations, the directional derivatives from the generated Jacobians, and
     a Co-Simulation step: the native runtime's Dormand–Prince 5(4) (`dcml_simulate` over one piece with
     the actions held) or its fixed-step RK4 (`fixed_rk4`, the registered tableau's step).

   Every entry returns 0 when done and -1 after logging why not; nothing here aborts. */

#include <stdarg.h>
#include <stdio.h>

enum { MODE_INSTANTIATED, MODE_INIT, MODE_EVENT, MODE_CONTINUOUS, MODE_STEP, MODE_TERMINATED };
enum { SOLVER_DOPRI = 1, SOLVER_RK4 = 2 };

typedef struct fmu fmu_t;
struct fmu {
    void (*emit)(fmu_t *m, int error, const char *text); /* the FMI version's logger */
    int cs;                                               /* a Co-Simulation instance */
    int mode;
    int logging;
    double t;
    double y[NX];
    double u[NU];
    double p[NPP];
    int solver;
    double rtol, atol, step;
    int tolerance_defined;
    double tolerance;
};

static void fmu_log(fmu_t *m, int error, const char *format, ...)
{
    char text[512];
    va_list args;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    if (m->emit) m->emit(m, error, text);
}

/* A function or a use of one this FMU does not provide (the caller returns the version's error). */
static int fmu_unsupported(fmu_t *m, const char *what)
{
    fmu_log(m, 1, "%s: this FMU does not provide it", what);
    return -1;
}

static void fmu_reset(fmu_t *m)
{
    m->mode = MODE_INSTANTIATED;
    m->t = 0.0;
    for (int i = 0; i < NX; i++) m->y[i] = Y_START[i];
    for (int k = 0; k < NU_; k++) m->u[k] = U_START[k];
    for (int j = 0; j < NP_; j++) m->p[j] = P_DEFAULT[j];
    m->solver = SOLVER_DOPRI;
    m->rtol = CS_RTOL;
    m->atol = CS_ATOL;
    m->step = 0.0;
    m->tolerance_defined = 0;
}

/* A new instance (its version's part and emit already set): refused, with the reason logged, when the
   importer's token (`token_word`: FMI 2's GUID, FMI 3's instantiation token) is not this FMU's or the
   interface was not exported; else reset to its start values. */
static int fmu_start(fmu_t *m, const char *token, const char *token_word)
{
    if (token == NULL || strcmp(token, FMU_TOKEN) != 0) {
        fmu_log(m, 1, "%s %s is not this FMU's (%s): the binary and the model description differ", token_word,
                token ? token : "(none)", FMU_TOKEN);
        return -1;
    }
    if ((m->cs && !HAS_CS) || (!m->cs && !HAS_ME)) {
        fmu_log(m, 1, "this FMU was exported without %s", m->cs ? "Co-Simulation" : "Model Exchange");
        return -1;
    }
    fmu_reset(m);
    return 0;
}

/* The experiment's tolerance and start time (FMI 2's fmi2SetupExperiment, FMI 3's
   fmi3EnterInitializationMode). */
static int fmu_setup(fmu_t *m, int tolerance_defined, double tolerance, double start)
{
    if (tolerance_defined && !(tolerance > 0.0 && tolerance < 1.0)) {
        fmu_log(m, 1, "tolerance %g is out of range: give a relative tolerance in (0, 1)", tolerance);
        return -1;
    }
    m->tolerance_defined = tolerance_defined ? 1 : 0;
    m->tolerance = tolerance;
    m->t = start;
    return 0;
}

static void fmu_exit_initialization(fmu_t *m) { m->mode = m->cs ? MODE_STEP : MODE_EVENT; }

/* y with its algebraic configurations computed and the periodic ones wrapped (as `simulate` reports
   them). */
static void fmu_projected(const fmu_t *m, double *ys)
{
    memcpy(ys, m->y, sizeof m->y);
    PROJECT(ys, m->u, m->p);
}

/* y as f reads it: the algebraic configurations computed, the differential ones as integrated. */
static void fmu_evaluated(const fmu_t *m, double *ys)
{
    fmu_projected(m, ys);
    for (int i = 0; i < ND_; i++) ys[DIFF[i]] = m->y[DIFF[i]];
}

static int fmu_get(fmu_t *m, unsigned vr, double *value)
{
    double ys[NX];
    if (vr == VR_TIME) {
        *value = m->t;
    } else if (vr >= VR_Y && vr < VR_Y + NX) {
        unsigned i = vr - VR_Y;
        if (IS_DIFF[i]) {
            *value = m->y[i];
        } else {
            fmu_projected(m, ys);
            *value = ys[i];
        }
    } else if (vr >= VR_DER && vr < VR_DER + NX && IS_DIFF[vr - VR_DER]) {
        double f[NX];
        fmu_evaluated(m, ys);
        RHS(ys, m->u, m->p, f);
        *value = f[vr - VR_DER];
    } else if (vr >= VR_WRAP && vr < VR_WRAP + NX && IS_DIFF[vr - VR_WRAP] && Y_PERIODIC[vr - VR_WRAP]) {
        fmu_projected(m, ys);
        *value = ys[vr - VR_WRAP];
    } else if (vr >= VR_U && vr < VR_U + NU_) {
        *value = m->u[vr - VR_U];
    } else if (vr >= VR_P && vr < VR_P + NP_) {
        *value = m->p[vr - VR_P];
    } else if (HAS_CS && vr == VR_CS_RTOL) {
        *value = m->rtol;
    } else if (HAS_CS && vr == VR_CS_ATOL) {
        *value = m->atol;
    } else if (HAS_CS && vr == VR_CS_STEP) {
        *value = m->step;
    } else {
        fmu_log(m, 1, "no real variable has value reference %u", vr);
        return -1;
    }
    return 0;
}

/* A value within [lo, hi] (both included; NaN never is). */
static int within(double v, double lo, double hi) { return v >= lo && v <= hi; }

static int fmu_set(fmu_t *m, unsigned vr, double value)
{
    if (vr >= VR_Y && vr < VR_Y + NX && IS_DIFF[vr - VR_Y]) {
        unsigned i = vr - VR_Y;
        if (!isfinite(value)) {
            fmu_log(m, 1, "configuration %s = %g is not finite; it keeps %g", Y_NAMES[i], value, m->y[i]);
            return -1;
        }
        m->y[i] = value;
    } else if (vr >= VR_U && vr < VR_U + NU_) {
        unsigned k = vr - VR_U;
        if (!within(value, U_LO[k], U_HI[k])) {
            fmu_log(m, 1, "action %s = %g is out of its limits [%g, %g]; it keeps %g", U_NAMES[k], value, U_LO[k],
                    U_HI[k], m->u[k]);
            return -1;
        }
        m->u[k] = value;
    } else if (vr >= VR_P && vr < VR_P + NP_) {
        unsigned j = vr - VR_P;
        if (!within(value, P_LO[j], P_HI[j]) || !isfinite(value)) {
            fmu_log(m, 1, "parameter %s = %g is out of its limits [%g, %g]; it keeps %g", P_NAMES[j], value, P_LO[j],
                    P_HI[j], m->p[j]);
            return -1;
        }
        m->p[j] = value;
    } else if (HAS_CS && (vr == VR_CS_RTOL || vr == VR_CS_ATOL || vr == VR_CS_STEP)) {
        const char *name = vr == VR_CS_RTOL ? "cs.rtol" : vr == VR_CS_ATOL ? "cs.atol" : "cs.step";
        int ok = vr == VR_CS_RTOL ? (value > 0.0 && value < 1.0) : vr == VR_CS_ATOL ? (value > 0.0 && isfinite(value))
                                                                                    : (value >= 0.0 && isfinite(value));
        if (!ok) {
            fmu_log(m, 1, "%s = %g is out of range (%s)", name, value,
                    vr == VR_CS_RTOL ? "0 < cs.rtol < 1" : vr == VR_CS_ATOL ? "cs.atol > 0" : "cs.step >= 0");
            return -1;
        }
        if (m->mode != MODE_INSTANTIATED && m->mode != MODE_INIT) {
            fmu_log(m, 1, "%s is a fixed parameter: set it before fmiExitInitializationMode", name);
            return -1;
        }
        if (vr == VR_CS_RTOL) m->rtol = value;
        else if (vr == VR_CS_ATOL) m->atol = value;
        else m->step = value;
    } else {
        fmu_log(m, 1, "value reference %u is not a real variable that can be set", vr);
        return -1;
    }
    return 0;
}

/* fmu_get and fmu_set over an importer's arrays: the first refused value reference stops the call. */
static int fmu_get_reals(fmu_t *m, const unsigned *vr, size_t n, double *values)
{
    for (size_t i = 0; i < n; i++)
        if (fmu_get(m, vr[i], &values[i])) return -1;
    return 0;
}

static int fmu_set_reals(fmu_t *m, const unsigned *vr, size_t n, const double *values)
{
    for (size_t i = 0; i < n; i++)
        if (fmu_set(m, vr[i], values[i])) return -1;
    return 0;
}

static int fmu_get_int(fmu_t *m, unsigned vr, int *value)
{
    if (HAS_CS && vr == VR_CS_SOLVER) {
        *value = m->solver;
        return 0;
    }
    fmu_log(m, 1, "no integer variable has value reference %u", vr);
    return -1;
}

static int fmu_set_int(fmu_t *m, unsigned vr, int value)
{
    if (HAS_CS && vr == VR_CS_SOLVER) {
        if (value != SOLVER_DOPRI && value != SOLVER_RK4) {
            fmu_log(m, 1, "cs.solver = %d is out of range: 1 (Dormand-Prince 5(4)) or 2 (fixed-step RK4)", value);
            return -1;
        }
        if (m->mode != MODE_INSTANTIATED && m->mode != MODE_INIT) {
            fmu_log(m, 1, "cs.solver is a fixed parameter: set it before fmiExitInitializationMode");
            return -1;
        }
        m->solver = value;
        return 0;
    }
    fmu_log(m, 1, "value reference %u is not an integer variable that can be set", vr);
    return -1;
}

/* The derivatives of the n continuous states (the differential configurations, in order). */
static int fmu_derivatives(fmu_t *m, double *dx, size_t n)
{
    double ys[NX], f[NX];
    if (n != (size_t)ND_) {
        fmu_log(m, 1, "%lu derivatives asked for; the model has %d states", (unsigned long)n, ND_);
        return -1;
    }
    fmu_evaluated(m, ys);
    RHS(ys, m->u, m->p, f);
    for (int i = 0; i < ND_; i++) dx[i] = f[DIFF[i]];
    return 0;
}

/* The states' nominals: 1 each (the model gives no scale). */
static int fmu_nominals(fmu_t *m, double *nominals, size_t n)
{
    if (n != (size_t)ND_) return fmu_unsupported(m, "nominals of another number of states");
    for (size_t i = 0; i < n; i++) nominals[i] = 1.0;
    return 0;
}

static int fmu_set_states(fmu_t *m, const double *x, size_t n)
{
    if (n != (size_t)ND_) {
        fmu_log(m, 1, "%lu continuous states given; the model has %d", (unsigned long)n, ND_);
        return -1;
    }
    for (int i = 0; i < ND_; i++) m->y[DIFF[i]] = x[i];
    return 0;
}

static int fmu_get_states(fmu_t *m, double *x, size_t n)
{
    if (n != (size_t)ND_) {
        fmu_log(m, 1, "%lu continuous states asked for; the model has %d", (unsigned long)n, ND_);
        return -1;
    }
    for (int i = 0; i < ND_; i++) x[i] = m->y[DIFF[i]];
    return 0;
}

/* sensitivity = d unknowns / d knowns * seed, from the generated df/dy, df/du and d project/dy. Knowns:
   continuous states and inputs; unknowns: state derivatives and configurations (a wrapped output's
   derivative is its state's: a wrap counts 1). */
static int fmu_directional(fmu_t *m, const unsigned *unknowns, size_t n_unknowns, const unsigned *knowns,
                           size_t n_knowns, const double *seed, double *sensitivity)
{
#if DIRECTIONAL
    double jx[NX * NX], ju[NX * NU], jp[NX * NX];
    double ys[NX];
    for (size_t k = 0; k < n_knowns; k++) {
        unsigned vr = knowns[k];
        int state = vr >= VR_Y && vr < VR_Y + NX && IS_DIFF[vr - VR_Y];
        if (!state && !(vr >= VR_U && vr < VR_U + NU_)) {
            fmu_log(m, 1, "directional derivative: known %u is neither a continuous state nor an input", vr);
            return -1;
        }
    }
    fmu_evaluated(m, ys);
    JAC_X(ys, m->u, m->p, jx);
    JAC_U(ys, m->u, m->p, ju);
    JAC_PROJECT(m->y, m->u, m->p, jp);
    for (size_t r = 0; r < n_unknowns; r++) {
        unsigned vr = unknowns[r];
        double s = 0.0;
        if (vr >= VR_DER && vr < VR_DER + NX && IS_DIFF[vr - VR_DER]) {
            unsigned i = vr - VR_DER;
            for (size_t k = 0; k < n_knowns; k++) {
                unsigned v = knowns[k];
                s += (v >= VR_U ? ju[i * NU_ + (v - VR_U)] : jx[i * NX + (v - VR_Y)]) * seed[k];
            }
        } else if ((vr >= VR_Y && vr < VR_Y + NX) || (vr >= VR_WRAP && vr < VR_WRAP + NX && IS_DIFF[vr - VR_WRAP]
                                                        && Y_PERIODIC[vr - VR_WRAP])) {
            unsigned i = vr >= VR_WRAP ? vr - VR_WRAP : vr - VR_Y;
            for (size_t k = 0; k < n_knowns; k++) {
                unsigned v = knowns[k];
                if (v >= VR_U) continue; /* no configuration reads an action (else DIRECTIONAL is 0) */
                unsigned j = v - VR_Y;
                s += (IS_DIFF[i] ? (i == j ? 1.0 : 0.0) : jp[i * NX + j]) * seed[k];
            }
        } else {
            fmu_log(m, 1, "directional derivative: unknown %u is neither a state derivative nor a configuration", vr);
            return -1;
        }
        sensitivity[r] = s;
    }
    return 0;
#else
    (void)unknowns, (void)n_unknowns, (void)knowns, (void)n_knowns, (void)seed, (void)sensitivity;
    fmu_log(m, 1, "this FMU provides no directional derivatives (an algebraic configuration reads an action)");
    return -1;
#endif
}

static const char *failure(int status)
{
    switch (status) {
    case NONFINITE: return "f or an action is not finite";
    case TOO_SMALL: return "the step size fell below its minimum";
    case NO_MEMORY: return "out of memory";
    case TOO_LONG: return "too many steps";
    default: return "the integrator failed";
    }
}

/* One communication step from t to t + h, the actions held: the states move, the time with them. */
static int fmu_do_step(fmu_t *m, double t, double h)
{
    double z[ND];
    if (!(h > 0.0) || !isfinite(h)) {
        fmu_log(m, 1, "communication step size %g: give a finite step > 0", h);
        return -1;
    }
    if (m->solver == SOLVER_RK4) {
        ctx_t c;
        memset(&c, 0, sizeof c);
        c.p = m->p;
        c.useg = m->u;
        memcpy(c.y, m->y, sizeof c.y);
        for (int i = 0; i < ND_; i++) z[i] = m->y[DIFF[i]];
        double steps = m->step > 0.0 && m->step < h ? ceil(h / m->step - 1e-9) : 1.0;
        if (steps > (double)MAX_STEPS) {
            fmu_log(m, 1, "RK4: %g steps of cs.step = %g in a communication step of %g (at most %ld)", steps, m->step,
                    h, MAX_STEPS);
            return -1;
        }
        long n = (long)steps;
        for (long s = 0; s < n; s++) {
            int status = fixed_rk4(&c, t + (double)s * (h / (double)n), z, h / (double)n);
            if (status != OK) {
                fmu_log(m, 1, "RK4 step at t = %.17g: %s", c.bad_t, failure(status));
                return -1;
            }
        }
        for (int i = 0; i < ND_; i++) m->y[DIFF[i]] = z[i];
    } else {
        dcml_sim_t s;
        double start = t, end = t + h, until = HUGE_VAL, req = t + h;
        int seg = 0;
        double y0[NX], fail[1 + NX + NU], out[2 * (1 + NX + NU)], rec[1];
        double *block = NULL;
        long counts[3];
        memset(&s, 0, sizeof s);
        s.p = m->p;
        s.piece_start = &start;
        s.piece_end = &end;
        s.piece_seg = &seg;
        s.useg = m->u;
        s.until = &until;
        s.req = &req;
        s.rtol = m->tolerance_defined ? m->tolerance : m->rtol;
        s.atol = m->atol;
        s.npieces = 1;
        s.nseg = 1;
        s.method = METHOD_RK45;
        s.nreq = 1;
        memcpy(y0, m->y, sizeof y0);
        int status = dcml_simulate(&s, 0, y0, fail, out, (long)(sizeof out / sizeof out[0]), &block, counts, rec);
        double *rows = block ? block : out;
        if (status != OK || counts[0] < 2) {
            fmu_log(m, 1, "Dormand-Prince step from t = %.17g: %s", status == NONFINITE ? fail[0] : t, failure(status));
            if (block) dcml_free(block);
            return -1;
        }
        const double *last = rows + counts[0] + (counts[0] - 1) * NX;
        for (int i = 0; i < ND_; i++) m->y[DIFF[i]] = last[DIFF[i]];
        if (block) dcml_free(block);
    }
    m->t = t + h;
    return 0;
}
