"""The planner's validity check and step in C: added to the native engine's translation unit (in
the place of its action functions, after them), so that one ctypes call propagates a planner's
step through its RK4 substeps and judges every substep — the algebraic configurations' bounds,
the obstacles with the robot's radius and the extra constraints, the same rules as
`Problem.valid` (which the independent check uses, and a test compares with this).

Defines `dcml_plan_valid(p, y, margin)` (0: allowed) and `dcml_plan_step(p, z, u, dt, substeps,
margin, traj)` (0: every substep allowed; else the first refused substep, 1-based).
"""

from __future__ import annotations

from ..simulation import exprs
from .problem import Problem, resolver

_COMMON = r"""
void dcml_propagate(const double *p, long n_states, const double *X0, const double *U, int per_step, double dt,
                    long steps, int method, int keep, double *out);

static double plan_box(double x0, double y0, double x1, double y1, double x, double y)
{
    double dx = fmax(fmax(x0 - x, 0.0), x - x1), dy = fmax(fmax(y0 - y, 0.0), y - y1);
    if (dx == 0.0 && dy == 0.0) return -fmin(fmin(x - x0, x1 - x), fmin(y - y0, y1 - y));
    return hypot(dx, dy);
}

static double plan_polygon(const double *xs, const double *ys, int n, double x, double y)
{
    int inside = 0;
    double nearest = HUGE_VAL;
    for (int i = 0; i < n; i++) {
        int j = (i + 1) % n;
        double ax = xs[i], ay = ys[i], bx = xs[j], by = ys[j];
        if (((ay > y) != (by > y)) && x < ax + (y - ay) * (bx - ax) / (by - ay)) inside = !inside;
        double ex = bx - ax, ey = by - ay, length2 = ex * ex + ey * ey;
        double s = length2 == 0 ? 0.0 : fmin(1.0, fmax(0.0, ((x - ax) * ex + (y - ay) * ey) / length2));
        nearest = fmin(nearest, hypot(x - ax - s * ex, y - ay - s * ey));
    }
    return inside ? -nearest : nearest;
}
"""

_FUNCTIONS = r"""
int dcml_plan_valid(const double *p, const double *y, double margin)
{
    for (int i = 0; i < NX; i++)
        if (!isfinite(y[i])) return 4;
    (void)p;
    (void)margin;
@BODY@
    return 0;
}

int dcml_plan_step(const double *p, const double *z, const double *u, double dt, long substeps, double margin,
                   double *traj)
{
    double x[NX];
    memset(x, 0, sizeof x);
    for (int k = 0; k < ND_; k++) x[DIFF[k]] = z[k];
    dcml_propagate(p, 1, x, u, 0, dt / (double)substeps, substeps, METHOD_RK4, 1, traj);
    for (long s = 1; s <= substeps; s++)
        if (dcml_plan_valid(p, traj + s * NX, margin)) return (int)s;
    return 0;
}
"""


def source(problem: Problem) -> str:
    """The C text for this problem (numbers and checked names only, never text of the scenario)."""
    c = exprs.c_double
    lines = []
    for i, low, high in problem.checked_bounds:
        lines.append(f"    if (!(y[{i}] >= {c(low)} + margin && y[{i}] <= {c(high)} - margin)) return 1;")
    radius = problem.table.robot_radius
    tables = []
    for k, (obstacle, (cx, cy, reach)) in enumerate(zip(problem.table.obstacles, problem.reaches_of, strict=True)):
        if obstacle.kind == "circle":
            ox, oy, r = obstacle.data
            distance = f"hypot(px - {c(ox)}, py - {c(oy)}) - {c(r)}"
        elif obstacle.kind == "box":
            distance = "plan_box({}, {}, {}, {}, px, py)".format(*map(c, obstacle.data))
        else:
            xs = ", ".join(c(x) for x, _ in obstacle.data)
            ys = ", ".join(c(y) for _, y in obstacle.data)
            tables.append(f"static const double PLAN_X{k}[] = {{{xs}}}, PLAN_Y{k}[] = {{{ys}}};")
            distance = f"plan_polygon(PLAN_X{k}, PLAN_Y{k}, {len(obstacle.data)}, px, py)"
        for ix, iy in problem.points:
            lines.append(
                f"    {{ double px = y[{ix}], py = y[{iy}], r = {c(radius)} + margin;\n"
                f"      double dx = px - {c(cx)}, dy = py - {c(cy)};\n"
                f"      if (dx * dx + dy * dy <= ({c(reach)} + r) * ({c(reach)} + r) && {distance} <= r) return 2; }}"
            )
    names = problem.config_names
    for constraint, _ in problem.constraints:
        tree = exprs.parse(constraint.text)
        text = exprs.to_c(tree, resolver(names, problem.params))
        lines.append(
            f"    {{ double v = {text};\n"
            f"      if (!(v >= {c(constraint.low)} + margin && v <= {c(constraint.high)} - margin)) return 3; }}"
        )
    return _COMMON + "\n".join(tables) + "\n" + _FUNCTIONS.replace("@BODY@", "\n".join(lines))
