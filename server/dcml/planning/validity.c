/* The planner's validity checker and step: fixed C, the same for every model and scenario. Everything
   it judges is data in a `dcml_plan_t` filled by `dcml.planning.rules` — the model's propagator (the
   model library's `dcml_propagate`, by address), the algebraic configurations' bounds, the robot's
   discs, the obstacles with a hashed grid of levels over their bounding circles (`obstacles.py`),
   and the limits of the extra constraints, whose values `dcml_plan_constraints` (generated per
   model and constraint text, in the same library) computes. The rules are those of
   `PlanningProblem.valid`, which a test compares with these. */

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
    const int64_t *first;      /* (i, j) per obstacle: the first cell its bounding box covers, on its level */
    double gx0, gy0, cell;     /* the cells' origin, level 0's side (level L's: cell * 2^L) */
    int32_t nlevels;
    const int32_t *levels;       /* the occupied levels, ascending */
    const int64_t *level_range;  /* (i0, j0, i1, j1) per level: the span of its occupied cells */
    const int64_t *level_cells;  /* nlevels + 1: level l's cells are level_cells[l] .. level_cells[l + 1]) */
    const int64_t *cell_key;     /* (i, j) per cell */
    const int64_t *cell_start;   /* cell e holds cell_items[cell_start[e] .. cell_start[e + 1]) */
    const int32_t *cell_items;
    int64_t mask;                /* buckets - 1 (buckets: a power of two) */
    const int64_t *bucket_start; /* bucket b holds bucket_cells[bucket_start[b] .. bucket_start[b + 1]) */
    const int32_t *bucket_cells;
    int64_t *examined;           /* when not NULL: counts the candidates judged (for the tests) */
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

/* The first and last cell along one axis that a span [low, high] covers, clamped to [lo, hi]; 0 if none
   (as `_span` in obstacles.py). */
static int plan_span(double low, double high, double origin, double cell, int64_t lo, int64_t hi, int64_t *first,
                     int64_t *last)
{
    double a = floor((low - origin) / cell), b = floor((high - origin) / cell);
    if (!(b >= (double)lo) || !(a <= (double)hi)) return 0;
    *first = a < (double)lo ? lo : (int64_t)a;
    *last = b > (double)hi ? hi : (int64_t)b;
    return 1;
}

/* Cell (i, j) of level l's bucket (as `_buckets` in obstacles.py). */
static int64_t plan_hash(const dcml_plan_t *c, int32_t level, int64_t i, int64_t j)
{
    uint64_t h = (uint64_t)level * 0x165667B19E3779F9u + (uint64_t)i * 0x9E3779B97F4A7C15u +
                 (uint64_t)j * 0xC2B2AE3D27D4EB4Fu;
    return (int64_t)((h ^ (h >> 31)) & (uint64_t)c->mask);
}

/* The number of cell (i, j) of level l, or -1 when no obstacle is in it. */
static int64_t plan_find(const dcml_plan_t *c, int32_t l, int64_t i, int64_t j)
{
    int64_t b = plan_hash(c, c->levels[l], i, j), begin = c->level_cells[l], end = c->level_cells[l + 1];
    for (int64_t e = c->bucket_start[b]; e < c->bucket_start[b + 1]; e++) {
        int64_t cell = c->bucket_cells[e];
        if (cell >= begin && cell < end && c->cell_key[2 * cell] == i && c->cell_key[2 * cell + 1] == j) return cell;
    }
    return -1;
}

/* Whether the disc touches an obstacle of cell e (i, j), judging those whose first cell in the disc's box
   (which starts at i0, j0) it is: each candidate once. */
static int plan_cell(const dcml_plan_t *c, int64_t e, int64_t i, int64_t j, int64_t i0, int64_t j0, double px,
                     double py, double r)
{
    for (int64_t m = c->cell_start[e]; m < c->cell_start[e + 1]; m++) {
        int32_t k = c->cell_items[m];
        const int64_t *first = c->first + 2 * (int64_t)k;
        if (i != (first[0] > i0 ? first[0] : i0) || j != (first[1] > j0 ? first[1] : j0)) continue;
        if (c->examined) ++*c->examined;
        if (plan_touches(c, k, px, py, r)) return 1;
    }
    return 0;
}

/* Whether the disc touches any obstacle: on each level, those of the cells its box covers (or of the
   level's cells inside the box, when they are fewer). */
static int plan_collides(const dcml_plan_t *c, double px, double py, double r)
{
    for (int32_t l = 0; l < c->nlevels; l++) {
        const int64_t *range = c->level_range + 4 * l;
        double side = ldexp(c->cell, c->levels[l]);
        int64_t i0, i1, j0, j1;
        if (!plan_span(px - r, px + r, c->gx0, side, range[0], range[2], &i0, &i1)) continue;
        if (!plan_span(py - r, py + r, c->gy0, side, range[1], range[3], &j0, &j1)) continue;
        int64_t begin = c->level_cells[l], end = c->level_cells[l + 1];
        if ((double)(i1 - i0 + 1) * (double)(j1 - j0 + 1) > (double)(end - begin)) {
            for (int64_t e = begin; e < end; e++) {
                int64_t i = c->cell_key[2 * e], j = c->cell_key[2 * e + 1];
                if (i >= i0 && i <= i1 && j >= j0 && j <= j1 && plan_cell(c, e, i, j, i0, j0, px, py, r)) return 1;
            }
            continue;
        }
        for (int64_t j = j0; j <= j1; j++)
            for (int64_t i = i0; i <= i1; i++) {
                int64_t e = plan_find(c, l, i, j);
                if (e >= 0 && plan_cell(c, e, i, j, i0, j0, px, py, r)) return 1;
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
