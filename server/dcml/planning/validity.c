/* The planner's validity checker and step: fixed C, the same for every model and scenario. Everything
   it judges is data in a `dcml_plan_t` filled by `dcml.planning.rules` — the model's propagator (the
   model library's `dcml_propagate`, by address), the algebraic configurations' bounds, the robot's
   discs and bodies (shapes in their own frames), the workspace, the obstacles with a hashed grid of
   levels over their bounding circles (`obstacles.py`), and the limits of the extra constraints, whose
   values `dcml_plan_constraints` — and the bodies' poses, `dcml_plan_poses` — (generated per model and
   expression text, in the same library) compute. The rules are those of `PlanningProblem.valid`, and
   between two substeps the clearance rule of `footprint.py`, which tests compare with these. */

#include <math.h>
#include <stdint.h>
#include <string.h>

typedef void (*dcml_propagate_t)(const double *p, long n_states, const double *X0, const double *U, int per_step,
                                 double dt, long steps, int method, int keep, double *out);

enum { PLAN_CIRCLE = 0, PLAN_BOX = 1, PLAN_POLYGON = 2 };
/* The robot: a disc of `radius` at each point, and each body (a circle, or a polygon: a box body comes as its
   four corners) in its own frame, placed by the pose (x, y, heading) that `dcml_plan_poses` (generated) computes. */
enum { PLAN_DISCS = 0, PLAN_BODIES = 1 };
/* A substep whose motion the clearance rule cannot clear is integrated again in 2, 4, … 2^PLAN_SPLITS pieces. */
enum { PLAN_SPLITS = 6 };
static const double PLAN_TAU = 6.283185307179586; /* 2 pi, as Python's math.tau */

typedef struct {
    dcml_propagate_t propagate;
    const double *p;           /* the parameters' values */
    int32_t nx, nd, method;    /* configurations, differential ones, dcml_propagate's integrator code */
    const int32_t *diff;       /* nd: the differential configurations' indices */
    int32_t nbounds;           /* bounds of algebraic configurations: index, low, high */
    const int32_t *bound_index;
    const double *bound_low, *bound_high;
    int32_t footprint, npoints; /* PLAN_DISCS, or PLAN_BODIES when there are bodies; the points: (x, y) index pairs */
    const int32_t *points;
    double radius;
    int32_t nbodies;            /* the bodies: */
    const int32_t *body_kind;   /* PLAN_CIRCLE (cx, cy, r) or PLAN_POLYGON (x, y pairs), in the body's frame */
    const int64_t *body_offset; /* where each body's numbers start in body_data */
    const int32_t *body_size;   /* how many numbers it has */
    const double *body_data;
    const double *body_reach;   /* (cx, cy, r, R) per body: its bounding circle in its frame, its farthest point */
    int32_t has_workspace, sweep; /* whether `workspace` holds; whether the motion between substeps is judged */
    double workspace[4];        /* x0, y0, x1, y1: every disc and body inside */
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
/* Each body's pose (x, y, heading) at y, into pose[3 k ..]. */
void dcml_plan_poses(const double *y, const double *p, double *pose);

/* What the grid is asked about: a disc (px, py, r: its radius with the margin) or a placed body (`shape`: a
   circle's cx, cy, r or a polygon's n corners), its query circle (qx, qy, qr); either whether it touches an
   obstacle, or (`measure`) its clearance: the least distance minus the margin, from a cap in `clearance` down. */
typedef struct {
    int body;
    int32_t kind, n;
    const double *shape;
    double px, py, r, margin;
    double qx, qy, qr;
    int measure;
    double clearance;
} plan_query_t;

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

/* Distance from (x, y) to the segment a-b (as geometry._segment). */
static double plan_segment(double ax, double ay, double bx, double by, double x, double y)
{
    double ex = bx - ax, ey = by - ay, length2 = ex * ex + ey * ey;
    double s = length2 == 0 ? 0.0 : fmin(1.0, fmax(0.0, ((x - ax) * ex + (y - ay) * ey) / length2));
    return hypot(x - ax - s * ex, y - ay - s * ey);
}

static double plan_cross(double ax, double ay, double bx, double by, double cx, double cy)
{
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
}

/* Distance between segments a-b and c-d, 0 when they cross (as geometry._segments). */
static double plan_segments(const double *a, const double *b, const double *c, const double *d)
{
    double d1 = plan_cross(a[0], a[1], b[0], b[1], c[0], c[1]), d2 = plan_cross(a[0], a[1], b[0], b[1], d[0], d[1]);
    double d3 = plan_cross(c[0], c[1], d[0], d[1], a[0], a[1]), d4 = plan_cross(c[0], c[1], d[0], d[1], b[0], b[1]);
    if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return 0.0;
    double m = fmin(plan_segment(c[0], c[1], d[0], d[1], a[0], a[1]), plan_segment(c[0], c[1], d[0], d[1], b[0], b[1]));
    m = fmin(m, plan_segment(a[0], a[1], b[0], b[1], c[0], c[1]));
    return fmin(m, plan_segment(a[0], a[1], b[0], b[1], d[0], d[1]));
}

static int plan_inside(const double *xy, int n, double x, double y)
{
    int inside = 0;
    for (int i = 0; i < n; i++) {
        int j = (i + 1) % n;
        double ax = xy[2 * i], ay = xy[2 * i + 1], bx = xy[2 * j], by = xy[2 * j + 1];
        if (((ay > y) != (by > y)) && x < ax + (y - ay) * (bx - ax) / (by - ay)) inside = !inside;
    }
    return inside;
}

/* Distance between two polygons, 0 when they cross or one holds the other (as geometry.polygons). */
static double plan_polygons(const double *a, int n, const double *b, int m)
{
    double nearest = HUGE_VAL;
    for (int i = 0; i < n; i++) {
        const double *p = a + 2 * i, *q = a + 2 * ((i + 1) % n);
        for (int j = 0; j < m; j++) {
            nearest = fmin(nearest, plan_segments(p, q, b + 2 * j, b + 2 * ((j + 1) % m)));
            if (nearest == 0.0) return 0.0;
        }
    }
    if (plan_inside(b, m, a[0], a[1]) || plan_inside(a, n, b[0], b[1])) return 0.0;
    return nearest;
}

/* Distance from a placed body to obstacle k (as geometry.shapes). */
static double plan_shapes(const dcml_plan_t *c, int64_t k, int32_t kind, int n, const double *shape)
{
    const double *d = c->data + c->offset[k];
    int32_t okind = c->kind[k];
    if (kind == PLAN_CIRCLE) {
        double distance;
        if (okind == PLAN_CIRCLE)
            distance = hypot(shape[0] - d[0], shape[1] - d[1]) - d[2];
        else if (okind == PLAN_BOX)
            distance = plan_box(d, shape[0], shape[1]);
        else
            distance = plan_polygon(d, c->size[k] / 2, shape[0], shape[1]);
        return distance - shape[2];
    }
    if (okind == PLAN_CIRCLE) return plan_polygon(shape, n, d[0], d[1]) - d[2];
    if (okind == PLAN_BOX) {
        double box[8] = {d[0], d[1], d[2], d[1], d[2], d[3], d[0], d[3]};
        return plan_polygons(shape, n, box, 4);
    }
    return plan_polygons(shape, n, d, c->size[k] / 2);
}

/* The least distance of a placed body (or a disc) from the workspace's sides (as geometry.inside_box). */
static double plan_inside_box(const double *w, int32_t kind, int n, const double *shape)
{
    if (kind == PLAN_CIRCLE)
        return fmin(fmin(shape[0] - w[0], w[2] - shape[0]), fmin(shape[1] - w[1], w[3] - shape[1])) - shape[2];
    double least = HUGE_VAL;
    for (int i = 0; i < n; i++) {
        double x = shape[2 * i], y = shape[2 * i + 1];
        least = fmin(least, fmin(fmin(x - w[0], w[2] - x), fmin(y - w[1], w[3] - y)));
    }
    return least;
}

/* Obstacle k against the query: 1 when it touches (collide mode) or the clearance reached 0 or less. */
static int plan_judge(const dcml_plan_t *c, int64_t k, plan_query_t *q)
{
    const double *reach = c->reach + 3 * k;
    double dx = q->qx - reach[0], dy = q->qy - reach[1], far = reach[2] + q->qr;
    if (!(dx * dx + dy * dy <= far * far)) return 0;
    if (!q->body) {
        const double *d = c->data + c->offset[k];
        double distance;
        if (c->kind[k] == PLAN_CIRCLE)
            distance = hypot(q->px - d[0], q->py - d[1]) - d[2];
        else if (c->kind[k] == PLAN_BOX)
            distance = plan_box(d, q->px, q->py);
        else
            distance = plan_polygon(d, c->size[k] / 2, q->px, q->py);
        if (!q->measure) return distance <= q->r;
        q->clearance = fmin(q->clearance, distance - q->r);
        return q->clearance <= 0;
    }
    double distance = plan_shapes(c, k, q->kind, q->n, q->shape);
    if (!q->measure) return distance <= q->margin;
    q->clearance = fmin(q->clearance, distance - q->margin);
    return q->clearance <= 0;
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

/* The query against the obstacles of cell e (i, j), judging those whose first cell in the query's box
   (which starts at i0, j0) it is: each candidate once; 1 when plan_judge says so. */
static int plan_cell(const dcml_plan_t *c, int64_t e, int64_t i, int64_t j, int64_t i0, int64_t j0, plan_query_t *q)
{
    for (int64_t m = c->cell_start[e]; m < c->cell_start[e + 1]; m++) {
        int32_t k = c->cell_items[m];
        const int64_t *first = c->first + 2 * (int64_t)k;
        if (i != (first[0] > i0 ? first[0] : i0) || j != (first[1] > j0 ? first[1] : j0)) continue;
        if (c->examined) ++*c->examined;
        if (plan_judge(c, k, q)) return 1;
    }
    return 0;
}

/* The query against the obstacles near its query circle: on each level, those of the cells its box covers (or
   of the level's cells inside the box, when they are fewer); 1 when one touches (or clearance reached 0). */
static int plan_collides(const dcml_plan_t *c, plan_query_t *q)
{
    double px = q->qx, py = q->qy, r = q->qr;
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
                if (i >= i0 && i <= i1 && j >= j0 && j <= j1 && plan_cell(c, e, i, j, i0, j0, q)) return 1;
            }
            continue;
        }
        for (int64_t j = j0; j <= j1; j++)
            for (int64_t i = i0; i <= i1; i++) {
                int64_t e = plan_find(c, l, i, j);
                if (e >= 0 && plan_cell(c, e, i, j, i0, j0, q)) return 1;
            }
    }
    return 0;
}

/* Body b placed at its pose: its kind, corners or circle into `shape` (2 n or 3 numbers), its query circle. */
static void plan_place(const dcml_plan_t *c, int32_t b, const double *pose, double *shape, plan_query_t *q)
{
    const double *d = c->body_data + c->body_offset[b], *reach = c->body_reach + 4 * b;
    double x = pose[3 * b], y = pose[3 * b + 1], h = pose[3 * b + 2], cs = cos(h), sn = sin(h);
    q->body = 1;
    q->kind = c->body_kind[b];
    q->shape = shape;
    if (q->kind == PLAN_CIRCLE) {
        q->n = 0;
        shape[0] = x + (cs * d[0] - sn * d[1]);
        shape[1] = y + (sn * d[0] + cs * d[1]);
        shape[2] = d[2];
    } else {
        q->n = c->body_size[b] / 2;
        for (int i = 0; i < q->n; i++) {
            shape[2 * i] = x + (cs * d[2 * i] - sn * d[2 * i + 1]);
            shape[2 * i + 1] = y + (sn * d[2 * i] + cs * d[2 * i + 1]);
        }
    }
    q->qx = x + (cs * reach[0] - sn * reach[1]);
    q->qy = y + (sn * reach[0] + cs * reach[1]);
    q->qr = reach[2];
}

static int plan_max_shape(const dcml_plan_t *c)
{
    int most = 3;
    for (int32_t b = 0; b < c->nbodies; b++)
        if (c->body_size[b] > most) most = c->body_size[b];
    return most;
}

/* 0: the configuration y is allowed; 1: an algebraic configuration out of bounds, or a part of the robot
   outside the workspace; 2: a collision; 3: a constraint broken; 4: not finite. */
int dcml_plan_valid(const dcml_plan_t *c, const double *y, double margin)
{
    for (int i = 0; i < c->nx; i++)
        if (!isfinite(y[i])) return 4;
    for (int k = 0; k < c->nbounds; k++) {
        double v = y[c->bound_index[k]];
        if (!(v >= c->bound_low[k] + margin && v <= c->bound_high[k] - margin)) return 1;
    }
    double pose[3 * (c->nbodies > 0 ? c->nbodies : 1)], shape[plan_max_shape(c)];
    if (c->nbodies > 0) dcml_plan_poses(y, c->p, pose);
    for (int32_t b = 0; b < c->nbodies; b++)
        if (!(isfinite(pose[3 * b]) && isfinite(pose[3 * b + 1]) && isfinite(pose[3 * b + 2]))) return 4;
    if (c->has_workspace) {
        for (int k = 0; k < c->npoints; k++) {
            double disc[3] = {y[c->points[2 * k]], y[c->points[2 * k + 1]], c->radius};
            if (!(plan_inside_box(c->workspace, PLAN_CIRCLE, 0, disc) >= margin)) return 1;
        }
        for (int32_t b = 0; b < c->nbodies; b++) {
            plan_query_t q;
            plan_place(c, b, pose, shape, &q);
            if (!(plan_inside_box(c->workspace, q.kind, q.n, shape) >= margin)) return 1;
        }
    }
    if (c->nobstacles > 0) {
        double r = c->radius + margin;
        for (int k = 0; k < c->npoints; k++) {
            double px = y[c->points[2 * k]], py = y[c->points[2 * k + 1]];
            plan_query_t q = {0, PLAN_CIRCLE, 0, NULL, px, py, r, margin, px, py, r, 0, 0.0};
            if (plan_collides(c, &q)) return 2;
        }
        for (int32_t b = 0; b < c->nbodies; b++) {
            plan_query_t q = {0};
            plan_place(c, b, pose, shape, &q);
            q.margin = margin;
            q.qr += margin;
            if (plan_collides(c, &q)) return 2;
        }
    }
    if (c->nconstraints > 0) return dcml_plan_constraints(y, c->p, c->c_low, c->c_high, margin);
    return 0;
}

/* Part k's clearance (discs first, then bodies) at y, up to cap: its least distance to an obstacle or the
   workspace's sides, less the margin (as footprint.clearances). */
static double plan_clearance(const dcml_plan_t *c, const double *y, const double *pose, int k, double margin,
                             double cap, double *shape)
{
    plan_query_t q = {0};
    double disc[3];
    if (k < c->npoints) {
        disc[0] = q.px = q.qx = y[c->points[2 * k]];
        disc[1] = q.py = q.qy = y[c->points[2 * k + 1]];
        disc[2] = c->radius;
        q.r = c->radius + margin;
        q.qr = q.r + cap;
        q.kind = PLAN_CIRCLE;
        q.shape = disc;
    } else {
        plan_place(c, k - c->npoints, pose, shape, &q);
        q.qr += margin + cap;
    }
    q.margin = margin;
    q.measure = 1;
    q.clearance = cap;
    if (c->has_workspace) q.clearance = fmin(q.clearance, plan_inside_box(c->workspace, q.kind, q.n, q.shape) - margin);
    if (c->nobstacles > 0 && q.clearance > 0) plan_collides(c, &q);
    return q.clearance;
}

/* The clearance rule (footprint.py's docstring): the motion from the allowed a to the allowed b is clear when
   every part's clearances at both ends add up to more than D, the bound on how far any of its points moves. */
static int plan_swept(const dcml_plan_t *c, const double *a, const double *b, double margin)
{
    int parts = c->npoints + c->nbodies;
    double pa[3 * (c->nbodies > 0 ? c->nbodies : 1)], pb[3 * (c->nbodies > 0 ? c->nbodies : 1)];
    double shape[plan_max_shape(c)];
    if (c->nbodies > 0) {
        dcml_plan_poses(a, c->p, pa);
        dcml_plan_poses(b, c->p, pb);
    }
    for (int k = 0; k < parts; k++) {
        double moved;
        if (k < c->npoints) {
            int32_t ix = c->points[2 * k], iy = c->points[2 * k + 1];
            moved = hypot(b[ix] - a[ix], b[iy] - a[iy]);
        } else {
            int32_t j = k - c->npoints;
            double turn = remainder(pb[3 * j + 2] - pa[3 * j + 2], PLAN_TAU);
            moved = hypot(pb[3 * j] - pa[3 * j], pb[3 * j + 1] - pa[3 * j + 1]) + c->body_reach[4 * j + 3] * fabs(turn);
        }
        if (moved == 0.0) continue;
        double ca = plan_clearance(c, a, pa, k, margin, moved, shape);
        if (ca >= moved) continue;
        double cb = plan_clearance(c, b, pb, k, margin, moved, shape);
        if (!(ca + cb > moved)) return 0;
    }
    return 1;
}

/* Whether the substep from `from` to `to` (just integrated, in traj) is allowed and, with the sweep judged, its
   motion clear; where the clearance rule does not clear it, integrated again in 2, 4, … 2^PLAN_SPLITS pieces until
   every piece is allowed and clear (`to` then the finer one's end: *changed = 1). 0: allowed. */
static int plan_substep(const dcml_plan_t *c, const double *from, const double *u, double h, double margin,
                        double *to, double *fine, int *changed)
{
    *changed = 0;
    if (dcml_plan_valid(c, to, margin)) return 1;
    if (!c->sweep || plan_swept(c, from, to, margin)) return 0;
    for (int level = 1; level <= PLAN_SPLITS; level++) {
        long pieces = 1L << level;
        c->propagate(c->p, 1, from, u, 0, h / (double)pieces, pieces, c->method, 1, fine);
        int clear = 1;
        for (long s = 1; s <= pieces && clear; s++)
            clear = !dcml_plan_valid(c, fine + s * c->nx, margin) &&
                    plan_swept(c, fine + (s - 1) * c->nx, fine + s * c->nx, margin);
        if (clear) {
            memcpy(to, fine + pieces * c->nx, sizeof(double) * (size_t)c->nx);
            *changed = 1;
            return 0;
        }
    }
    return 1;
}

/* A planner's step: from the differential configurations z under u for dt, in `substeps` steps of the
   model's integrator, every configuration after each written into traj ((substeps + 1) * nx, the start
   first); 0: every substep allowed (and, with `sweep`, the motion between them clear), else the first refused
   one (1-based). A substep integrated again more finely changes the rest, which is then integrated again from
   its end (in the model's substeps, as the Python propagator does them one by one). */
int dcml_plan_step(const dcml_plan_t *c, const double *z, const double *u, double dt, long substeps, double margin,
                   double *traj)
{
    double x[c->nx > 0 ? c->nx : 1];
    double fine[((1L << PLAN_SPLITS) + 1) * (c->nx > 0 ? c->nx : 1)];
    memset(x, 0, sizeof x);
    for (int k = 0; k < c->nd; k++) x[c->diff[k]] = z[k];
    double h = dt / (double)substeps;
    c->propagate(c->p, 1, x, u, 0, h, substeps, c->method, 1, traj);
    for (long s = 1; s <= substeps; s++) {
        int changed;
        if (plan_substep(c, traj + (s - 1) * c->nx, u, h, margin, traj + s * c->nx, fine, &changed)) return (int)s;
        if (changed && s < substeps)
            c->propagate(c->p, 1, traj + s * c->nx, u, 0, h, substeps - s, c->method, 1, traj + s * c->nx);
    }
    return 0;
}

/* One step of many runs at once (a Monte Carlo, `dcml.control.montecarlo`): rows of full configurations, run i from
   A[i] to B[i]. A row whose code[i] is not 0 is not judged (a run that failed before); the others get
   dcml_plan_valid's code of B[i], or 5 when B[i] is allowed but the clearance rule does not clear the motion from
   A[i] (then judged again more finely by the caller). */
void dcml_plan_judge_rows(const dcml_plan_t *c, long rows, const double *A, const double *B, double margin,
                          int32_t *code)
{
    for (long i = 0; i < rows; i++) {
        if (code[i]) continue;
        const double *a = A + i * c->nx, *b = B + i * c->nx;
        int found = dcml_plan_valid(c, b, margin);
        if (!found && c->sweep && !plan_swept(c, a, b, margin)) found = 5;
        code[i] = found;
    }
}
