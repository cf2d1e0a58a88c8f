/* The sonar ring and the clearance queries: sim/sonar.py's numba kernels, operation for operation.
 *
 * numba's min(a, b) is `b < a ? b : a` and max(a, b) `b > a ? b : a` (Python's rule: ties keep the first);
 * its `x if c else y` on two computed values is a select, here a C conditional (both sides are pure).
 * The reference loops over obstacles outside and sonars inside; per sonar the minima are taken in the same
 * order (walls, then circles, then squares, each in array order), which is all that fixes the result.
 */
#include "engine.h"

static inline double nmin(double a, double b) { return b < a ? b : a; }
static inline double nmax(double a, double b) { return b > a ? b : a; }

/* sim.sonar._in_wedge */
static inline int in_wedge(double vx, double vy, double e1x, double e1y, double e2x, double e2y) {
    return (e1x * vy - e1y * vx >= 0.0) & (vx * e2y - vy * e2x >= 0.0);
}

/* sim.sonar._wall */
static inline double wall(double gap, double ux, double uy, double e1x, double e1y, double e2x, double e2y) {
    double seen = in_wedge(ux, uy, e1x, e1y, e2x, e2y) ? gap : INFINITY;
    double k1 = ux * e1x + uy * e1y;
    double k2 = ux * e2x + uy * e2y;
    seen = nmin(seen, k1 > 0.0 ? gap / k1 : INFINITY);
    seen = nmin(seen, k2 > 0.0 ? gap / k2 : INFINITY);
    return gap <= 0.0 ? 0.0 : seen;
}

/* sim.sonar._ray_disc */
static inline double ray_disc(double along, double across, double r) {
    double h2 = r * r - across * across;
    double t = along - sqrt(nmax(h2, 0.0));
    return ((along > 0.0) & (h2 >= 0.0)) ? t : INFINITY;
}

/* sim.sonar._disc */
static inline double disc(double dx, double dy, double r, double e1x, double e1y, double e2x, double e2y) {
    double near = sqrt(dx * dx + dy * dy) - r;
    double s1 = e1x * dy - e1y * dx;
    double s2 = dx * e2y - dy * e2x;
    double seen = ((s1 >= 0.0) & (s2 >= 0.0)) ? near : INFINITY;
    seen = nmin(seen, ray_disc(dx * e1x + dy * e1y, s1, r));
    seen = nmin(seen, ray_disc(dx * e2x + dy * e2y, s2, r));
    return near <= 0.0 ? 0.0 : seen;
}

/* sim.sonar._ray_box */
static inline double ray_box(double ox, double oy, double ex, double ey, double x0, double y0, double x1,
                             double y1) {
    ex = ex != 0.0 ? ex : 1e-300;
    ey = ey != 0.0 ? ey : 1e-300;
    double ax = (x0 - ox) / ex;
    double bx = (x1 - ox) / ex;
    double ay = (y0 - oy) / ey;
    double by = (y1 - oy) / ey;
    double t_in = nmax(nmax(nmin(ax, bx), nmin(ay, by)), 0.0);
    double t_out = nmin(nmax(ax, bx), nmax(ay, by));
    return t_in <= t_out ? t_in : INFINITY;
}

/* sim.sonar._box */
static inline double box(double ox, double oy, double x0, double y0, double x1, double y1, double e1x,
                         double e1y, double e2x, double e2y) {
    double vx = nmin(nmax(ox, x0), x1) - ox;
    double vy = nmin(nmax(oy, y0), y1) - oy;
    double dist = sqrt(vx * vx + vy * vy);
    double seen = in_wedge(vx, vy, e1x, e1y, e2x, e2y) ? dist : INFINITY;
    seen = nmin(seen, ray_box(ox, oy, e1x, e1y, x0, y0, x1, y1));
    seen = nmin(seen, ray_box(ox, oy, e2x, e2y, x0, y0, x1, y1));
    return dist == 0.0 ? 0.0 : seen;
}

/* sim.sonar._read_ring: the world frame of every sonar, then each obstacle against the whole ring (the inner
 * loops run across sonars, as numba's do, and vectorise: every helper above is select-only). */
AVX2_CODE
void sonar_read(const Geometry *g, double x, double y, double heading, double *out) {
    double c = cos(heading);
    double s = sin(heading);
    int n = g->n_sonars;
    double ox[MAX_SONARS], oy[MAX_SONARS], e1x[MAX_SONARS], e1y[MAX_SONARS], e2x[MAX_SONARS], e2y[MAX_SONARS];
    for (int i = 0; i < n; i++) {
        ox[i] = (c * g->ring[0][i] - s * g->ring[1][i]) + x;
        oy[i] = (s * g->ring[0][i] + c * g->ring[1][i]) + y;
        e1x[i] = c * g->ring[2][i] - s * g->ring[3][i];
        e1y[i] = s * g->ring[2][i] + c * g->ring[3][i];
        e2x[i] = c * g->ring[4][i] - s * g->ring[5][i];
        e2y[i] = s * g->ring[4][i] + c * g->ring[5][i];
    }
    for (int i = 0; i < n; i++) {
        double best = nmin(g->range_m, wall(ox[i], -1.0, 0.0, e1x[i], e1y[i], e2x[i], e2y[i]));
        best = nmin(best, wall(g->width - ox[i], 1.0, 0.0, e1x[i], e1y[i], e2x[i], e2y[i]));
        best = nmin(best, wall(oy[i], 0.0, -1.0, e1x[i], e1y[i], e2x[i], e2y[i]));
        out[i] = nmin(best, wall(g->height - oy[i], 0.0, 1.0, e1x[i], e1y[i], e2x[i], e2y[i]));
    }
    for (Py_ssize_t j = 0; j < g->n_circles; j++) {
        const double *cj = g->circles + 3 * j;
        double cx = cj[0], cy = cj[1], r = cj[2];
        for (int i = 0; i < n; i++) out[i] = nmin(out[i], disc(cx - ox[i], cy - oy[i], r, e1x[i], e1y[i], e2x[i], e2y[i]));
    }
    for (Py_ssize_t j = 0; j < g->n_squares; j++) {
        const double *sj = g->squares + 4 * j;
        double x0 = sj[0], y0 = sj[1], x1 = sj[2], y1 = sj[3];
        for (int i = 0; i < n; i++)
            out[i] = nmin(out[i], box(ox[i], oy[i], x0, y0, x1, y1, e1x[i], e1y[i], e2x[i], e2y[i]));
    }
}

/* sim.sonar._clearance */
double clearance_at(const Geometry *g, double x, double y) {
    double best = nmin(nmin(x, g->width - x), nmin(y, g->height - y));
    for (Py_ssize_t j = 0; j < g->n_circles; j++) {
        const double *cj = g->circles + 3 * j;
        best = nmin(best, hypot(x - cj[0], y - cj[1]) - cj[2]);
    }
    for (Py_ssize_t j = 0; j < g->n_squares; j++) {
        const double *sj = g->squares + 4 * j;
        double dx = nmax(sj[0] - x, x - sj[2]);
        double dy = nmax(sj[1] - y, y - sj[3]);
        double outside = hypot(nmax(dx, 0.0), nmax(dy, 0.0));
        best = nmin(best, outside + nmin(nmax(dx, dy), 0.0));
    }
    return best;
}

/* sim.sonar._part_clearance */
static double part_clearance(const Geometry *g, double x, double y, Py_ssize_t k) {
    switch (k) {
    case 0: return x;
    case 1: return g->width - x;
    case 2: return y;
    case 3: return g->height - y;
    }
    Py_ssize_t j = k - 4;
    if (j < g->n_circles) {
        const double *cj = g->circles + 3 * j;
        return hypot(x - cj[0], y - cj[1]) - cj[2];
    }
    j -= g->n_circles;
    const double *sj = g->squares + 4 * j;
    double dx = nmax(sj[0] - x, x - sj[2]);
    double dy = nmax(sj[1] - y, y - sj[3]);
    return hypot(nmax(dx, 0.0), nmax(dy, 0.0)) + nmin(nmax(dx, dy), 0.0);
}

/* sim.sonar._nearest_parts: the clearance, the nearest part's number, the second-nearest part's clearance */
double nearest_parts(const Geometry *g, double x, double y, Py_ssize_t *nearest, double *second) {
    double best = INFINITY, next = INFINITY;
    Py_ssize_t which = -1;
    Py_ssize_t n = 4 + g->n_circles + g->n_squares;
    for (Py_ssize_t k = 0; k < n; k++) {
        double d = part_clearance(g, x, y, k);
        if (d < best) {
            next = best;
            best = d;
            which = k;
        } else if (d < next) {
            next = d;
        }
    }
    *nearest = which;
    *second = next;
    return best;
}
