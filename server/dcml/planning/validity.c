/* The planner's validity checker and step: fixed C, the same for every model and scenario. Everything
   it judges is data in a `dcml_plan_t` filled by `dcml.planning.rules` — the model's propagator (the
   model library's `dcml_propagate`, by address), the algebraic configurations' bounds, the robot's
   discs, the obstacles with a uniform grid over their bounding circles, and the limits of the extra
   constraints, whose values `dcml_plan_constraints` (generated per model and constraint text, in the
   same library) computes. The rules are those of `PlanningProblem.valid`, which a test compares with these. */

#include <math.h>
#include <stdint.h>
#include <string.h>

typedef void (*dcml_propagate_t)(const double *p, long n_states, const double *X0, const double *U, int per_step,
                                 double dt, long steps, int method, int keep, double *out);

enum { PLAN_CIRCLE = 0, PLAN_BOX = 1, PLAN_POLYGON = 2 };
/* The robot's footprint: a disc of `radius` at each point. A polygon footprint is to come as another
   code: its corners (body frame) in `footprint_data`, turned by the configuration `footprint_heading`,
   its bounding circle's radius as `radius` (so the grid query stays as it is), and its exact test
   against each candidate obstacle in `plan_touches`. */
enum { PLAN_DISCS = 0 };

typedef struct {
    dcml_propagate_t propagate;
    const double *p;           /* the parameters' values */
    int32_t nx, nd, method;    /* configurations, differential ones, dcml_propagate's integrator code */
    const int32_t *diff;       /* nd: the differential configurations' indices */
    int32_t nbounds;           /* bounds of algebraic configurations: index, low, high */
    const int32_t *bound_index;
    const double *bound_low, *bound_high;
    int32_t footprint, npoints; /* PLAN_DISCS; the points: (x, y) index pairs */
    const int32_t *points;
    double radius;
    int32_t nfootprint, footprint_heading; /* a footprint's data (none for discs) and its heading's index */
    const double *footprint_data;
    int64_t nobstacles;
    const int32_t *kind;       /* PLAN_CIRCLE (cx, cy, r), PLAN_BOX (x0, y0, x1, y1), PLAN_POLYGON (x, y pairs) */
    const int64_t *offset;     /* where each obstacle's numbers start in `data` */
    const int32_t *size;       /* how many numbers it has */
    const double *data;
    const double *reach;       /* (cx, cy, r) per obstacle: its bounding circle */
    const int32_t *cells;      /* (i0, j0, i1, j1) per obstacle: the grid cells its bounding box covers */
    double gx0, gy0, cell;     /* the grid: origin and cell size */
    int64_t gnx, gny;
    const int64_t *cell_start; /* gnx * gny + 1: cell k holds cell_items[cell_start[k] .. cell_start[k + 1]) */
    const int32_t *cell_items;
    int32_t nconstraints;
    const double *c_low, *c_high;
} dcml_plan_t;

/* The struct's size, which `native_checker.Rules` (its ctypes twin) must have. */
long dcml_plan_size(void) { return (long)sizeof(dcml_plan_t); }

/* 3 when constraint k's value is outside [low[k] + margin, high[k] - margin] for some k, else 0. */
int dcml_plan_constraints(const double *y, const double *p, const double *low, const double *high, double margin);

static double plan_box(const double *b, double x, double y)
{
    double x0 = b[0], y0 = b[1], x1 = b[2], y1 = b[3];
    double dx = fmax(fmax(x0 - x, 0.0), x - x1), dy = fmax(fmax(y0 - y, 0.0), y - y1);
    if (dx == 0.0 && dy == 0.0) return -fmin(fmin(x - x0, x1 - x), fmin(y - y0, y1 - y));
    return hypot(dx, dy);
}

static double plan_polygon(const double *xy, int n, double x, double y)
{
    int inside = 0;
    double nearest = HUGE_VAL;
    for (int i = 0; i < n; i++) {
        int j = (i + 1) % n;
        double ax = xy[2 * i], ay = xy[2 * i + 1], bx = xy[2 * j], by = xy[2 * j + 1];
        if (((ay > y) != (by > y)) && x < ax + (y - ay) * (bx - ax) / (by - ay)) inside = !inside;
        double ex = bx - ax, ey = by - ay, length2 = ex * ex + ey * ey;
        double s = length2 == 0 ? 0.0 : fmin(1.0, fmax(0.0, ((x - ax) * ex + (y - ay) * ey) / length2));
        nearest = fmin(nearest, hypot(x - ax - s * ex, y - ay - s * ey));
    }
    return inside ? -nearest : nearest;
}

/* Whether the disc of radius r at (px, py) touches obstacle k (its bounding circle first). */
static int plan_touches(const dcml_plan_t *c, int64_t k, double px, double py, double r)
{
    const double *reach = c->reach + 3 * k;
    double dx = px - reach[0], dy = py - reach[1], far = reach[2] + r;
    if (!(dx * dx + dy * dy <= far * far)) return 0;
    const double *d = c->data + c->offset[k];
    double distance;
    if (c->kind[k] == PLAN_CIRCLE)
        distance = hypot(px - d[0], py - d[1]) - d[2];
    else if (c->kind[k] == PLAN_BOX)
        distance = plan_box(d, px, py);
    else
        distance = plan_polygon(d, c->size[k] / 2, px, py);
    return distance <= r;
}

/* The first and last grid cell along one axis that a span [low, high] covers, clamped; 0 if none. */
static int plan_span(double low, double high, double origin, double cell, int64_t count, int64_t *first,
                     int64_t *last)
{
    double a = floor((low - origin) / cell), b = floor((high - origin) / cell);
    if (!(b >= 0.0) || !(a < (double)count)) return 0;
    *first = a < 0.0 ? 0 : (int64_t)a;
    *last = b >= (double)count ? count - 1 : (int64_t)b;
    return 1;
}

/* Whether the disc touches any obstacle: the obstacles of the grid cells its box covers, each judged
   once (in the first of those cells that it covers too). */
static int plan_collides(const dcml_plan_t *c, double px, double py, double r)
{
    int64_t i0, i1, j0, j1;
    if (!plan_span(px - r, px + r, c->gx0, c->cell, c->gnx, &i0, &i1)) return 0;
    if (!plan_span(py - r, py + r, c->gy0, c->cell, c->gny, &j0, &j1)) return 0;
    for (int64_t j = j0; j <= j1; j++)
        for (int64_t i = i0; i <= i1; i++) {
            int64_t cell = j * c->gnx + i;
            for (int64_t e = c->cell_start[cell]; e < c->cell_start[cell + 1]; e++) {
                int32_t k = c->cell_items[e];
                const int32_t *box = c->cells + 4 * (int64_t)k;
                if (i != (box[0] > i0 ? box[0] : i0) || j != (box[1] > j0 ? box[1] : j0)) continue;
                if (plan_touches(c, k, px, py, r)) return 1;
            }
        }
    return 0;
}

/* 0: the configuration y is allowed; 1: an algebraic configuration out of bounds; 2: a collision;
   3: a constraint broken; 4: not finite. */
int dcml_plan_valid(const dcml_plan_t *c, const double *y, double margin)
{
    for (int i = 0; i < c->nx; i++)
        if (!isfinite(y[i])) return 4;
    for (int k = 0; k < c->nbounds; k++) {
        double v = y[c->bound_index[k]];
        if (!(v >= c->bound_low[k] + margin && v <= c->bound_high[k] - margin)) return 1;
    }
    if (c->nobstacles > 0) {
        double r = c->radius + margin;
        for (int k = 0; k < c->npoints; k++)
            if (plan_collides(c, y[c->points[2 * k]], y[c->points[2 * k + 1]], r)) return 2;
    }
    if (c->nconstraints > 0) return dcml_plan_constraints(y, c->p, c->c_low, c->c_high, margin);
    return 0;
}

/* A planner's step: from the differential configurations z under u for dt, in `substeps` steps of the
   model's integrator, every configuration after each written into traj ((substeps + 1) * nx, the start
   first); 0: every substep allowed, else the first refused one (1-based). */
int dcml_plan_step(const dcml_plan_t *c, const double *z, const double *u, double dt, long substeps, double margin,
                   double *traj)
{
    double x[c->nx > 0 ? c->nx : 1];
    memset(x, 0, sizeof x);
    for (int k = 0; k < c->nd; k++) x[c->diff[k]] = z[k];
    c->propagate(c->p, 1, x, u, 0, dt / (double)substeps, substeps, c->method, 1, traj);
    for (long s = 1; s <= substeps; s++)
        if (dcml_plan_valid(c, traj + s * c->nx, margin)) return (int)s;
    return 0;
}
