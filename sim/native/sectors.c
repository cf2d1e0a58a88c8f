/* The rule-based navigator's argmax without computing all 360 qualities: exact, by bounds.
 *
 * The reference (learners.algorithms.rule_based, through numpy) computes q_i = P_direct(hd_i) * P_safe(d_i) on every path:
 * 360 cosines a step (and 360 powers when direct_exponent != 1), then np.argmax. But P_safe takes one value a
 * sonar sector (the paths a sonar covers share its reading), and P_direct = ((1 + cos hd) / 2) ** e falls as
 * |hd| grows. So in a sector, the paths of least |hd| are the only ones that can win; the rest are bounded by
 * the value at the least |hd| among them. Here each sector's three paths of least |hd| are computed exactly (the
 * reference's operations, numpy's own cos and power loops) and every other path of the sector is bounded above
 * by the third's P_direct, widened for the loops' rounding (below). The answer stands only when every bound is
 * strictly below the best exact quality, so that no path left out can equal or beat it: then the argmax (the
 * first greatest, as np.argmax picks) and its quality are the reference's, ties included. Otherwise, and on
 * anything unusual (a NaN, a best quality of 0, a state not made by path_state), every path is computed.
 *
 * The three: on a sector's paths |hd| is |i - bearing| up to the wrap, so the third least is at least the least
 * plus one degree, where P_direct is well below; the bound almost never fails on a state an episode makes.
 *
 * The slack. numpy's cos is assumed within DELTA (2^-46, some 64 ulp of 1) of the true cos, its power within
 * 2^-44 relative of the true power (glibc's and SVML's are within a few ulp): no monotonicity at the ulp level
 * is assumed. For a path j of the sector with |hd_j| >= |hd_a| (a the third), cos_j <= cos_a + 2 DELTA, so
 * 1 + cos_j <= fl(1 + cos_a) + 2^-44 (the roundings of the sums included), whose power bounds P_j to within
 * the power's error; the bound adds 2^-40 relative and 2^-1000 absolute (subnormal powers) on top. The other
 * assumption, that a loop gives an element the same number wherever the element stands in the array (true of
 * numpy's scalar loops and of SIMD loops whose tail runs the same algorithm masked), is checked on this
 * machine's loops, for the policy's exponent, by sector_loops_elementwise before the shortcut is used.
 */
#include "engine.h"

#define DELTA_UP 0x1p-44      /* 2 DELTA and the sums' roundings, added to fl(1 + cos_a) */
#define BOUND_REL 0x1p-40     /* the power's and the products' rounding */
#define BOUND_ABS 0x1p-1000   /* powers in the subnormal range, whose relative error is large */
#define PER_SECTOR 3

typedef struct {
    double safe;  /* the sector's P_safe */
    int first;    /* its exact paths are batch slots first .. first + n - 1 */
    int n;
    int bounded;  /* 1: the sector has paths beyond those; slot `bound` holds the bound's (1 + cos_a) / 2 */
    int bound;
} SectorPlan;

/* Insert path i into idx[0..*n) (ordered by |hd|, at most PER_SECTOR kept, the greatest dropped when full). */
static inline void keep_least(const double *hd, int i, int16_t *idx, int *n) {
    double a = fabs(hd[i]);
    for (int k = 0; k < *n; k++)
        if (idx[k] == i) return;
    if (*n == PER_SECTOR && a >= fabs(hd[idx[*n - 1]])) return;
    int k = *n < PER_SECTOR ? (*n)++ : *n - 1;
    while (k > 0 && fabs(hd[idx[k - 1]]) > a) {
        idx[k] = idx[k - 1];
        k--;
    }
    idx[k] = (int16_t)i;
}

/* How many of the paths lo..hi have |hd| below `third` (a loop the compiler vectorises). */
AVX2_CODE
static int count_below(const double *hd, int lo, int hi, double third) {
    long long below = 0;
    for (int i = lo; i <= hi; i++) below += fabs(hd[i]) < third;
    return (int)below;
}

/* The PER_SECTOR paths of least |hd| in lo..hi into idx (all of them when there are no more), the one of
 * greatest |hd| last; returns how many. They are looked for where they should be (|hd| is the distance round
 * the circle from the bearing b, least at the paths next to b or at the sector's ends), then checked: no
 * other path of the sector may have a |hd| below the last's. Where that fails, every path is looked at. */
static int least_hd(const double *hd, int lo, int hi, double bearing, int16_t *idx) {
    int n = 0;
    if (hi - lo + 1 <= PER_SECTOR) {
        for (int i = lo; i <= hi; i++) keep_least(hd, i, idx, &n);
        return n;
    }
    int near = (int)floor(bearing);
    near = ((near % N_PATHS) + N_PATHS) % N_PATHS;
    int guess[10] = {lo, lo + 1, lo + 2, hi - 2, hi - 1, hi, near - 1, near, near + 1, near + 2};
    for (int k = 0; k < 10; k++)
        if (guess[k] >= lo && guess[k] <= hi) keep_least(hd, guess[k], idx, &n);
    double third = fabs(hd[idx[n - 1]]);
    int below = count_below(hd, lo, hi, third); /* must be the two kept before the third, if they are below */
    int kept_below = (fabs(hd[idx[0]]) < third) + (fabs(hd[idx[1]]) < third);
    if (below == kept_below) return n;
    n = 0;
    for (int i = lo; i <= hi; i++) keep_least(hd, i, idx, &n);
    return n;
}

/* How often the shortcut answered and how often it left the choice to every path (for the tests, which check
 * that they exercised it; one process, one count). */
static long long sector_answers[2];

void sector_counts(long long *answered, long long *declined, int reset) {
    *answered = sector_answers[0];
    *declined = sector_answers[1];
    if (reset) sector_answers[0] = sector_answers[1] = 0;
}

static int by_sectors(Policy *p, const PathState *s, double *quality);

int rule_based_by_sectors(Policy *p, const PathState *s, double *quality) {
    int i = by_sectors(p, s, quality);
    sector_answers[i < 0]++;
    return i;
}

static int by_sectors(Policy *p, const PathState *s, double *quality) {
    if (!s->from_bearing || !isfinite(s->bearing)) return -1;
    double scale = 1.0 / (p->safe_full_m - p->safe_min_m);

    /* The exact paths of every sector that can hold a positive quality, then the bounds' slots. */
    SectorPlan plan[N_PATHS];
    int16_t idx[N_PATHS];
    double x[2 * N_PATHS];
    int m = 0, n_plan = 0;
    for (int k = 0; k < p->n_sectors; k++) {
        int lo = p->sector_lo[k], hi = p->sector_hi[k];
        double safe = np_clip((s->distance[lo] - p->safe_min_m) * scale, 0.0, 1.0); /* as p_safe computes it */
        if (isnan(safe)) return -1;
        if (safe == 0.0) continue; /* every quality of the sector is 0: below any positive best */
        SectorPlan *sp = &plan[n_plan++];
        sp->safe = safe;
        sp->first = m;
        sp->n = least_hd(s->heading_diff, lo, hi, s->bearing, idx + m);
        sp->bounded = sp->n < hi - lo + 1;
        m += sp->n;
    }
    if (n_plan == 0) return -1;
    for (int k = 0; k < m; k++) x[k] = np_radians(s->heading_diff[idx[k]]);
    int n_x = m;
    for (int r = 0; r < n_plan; r++)
        if (plan[r].bounded) plan[r].bound = n_x++;
    /* cos of the exact paths first: the bounds need the cos of each sector's last exact path */
    loop_unary(&p->np->cos_f64, x, x, m, sizeof(double));
    for (int r = 0; r < n_plan; r++)
        if (plan[r].bounded) x[plan[r].bound] = ((1.0 + x[plan[r].first + plan[r].n - 1]) + DELTA_UP) * 0.5;
    for (int k = 0; k < m; k++) x[k] += 1.0;
    for (int k = 0; k < m; k++) x[k] *= 0.5;
    if (p->direct_exponent != 1.0) loop_power_scalar(&p->np->power_f64, x, p->direct_exponent, n_x);

    /* The best exact quality, the first of equals as np.argmax takes it ... */
    int best = -1;
    double best_q = 0.0;
    for (int r = 0; r < n_plan; r++) {
        for (int k = plan[r].first; k < plan[r].first + plan[r].n; k++) {
            double q = x[k] * plan[r].safe;
            if (isnan(q)) return -1;
            if (best < 0 || q > best_q || (q == best_q && idx[k] < best)) {
                best_q = q;
                best = idx[k];
            }
        }
    }
    if (!(best_q > 0.0)) return -1;
    /* ... and no path left out that could reach it. */
    for (int r = 0; r < n_plan; r++) {
        if (!plan[r].bounded) continue;
        double bound = x[plan[r].bound] * plan[r].safe * (1.0 + BOUND_REL) + BOUND_ABS;
        if (!(bound < best_q)) return -1;
    }
    *quality = best_q;
    return best;
}

/* ---- the check that the loops are elementwise ------------------------------------------------------ */

/* Angles as path_state makes them (one bearing's 360 heading differences, in radians) and values between. */
static void probe_angles(double *rad) {
    for (int i = 0; i < N_PATHS; i++) {
        double a = (double)i - 123.37 + 180.0;
        rad[i] = np_radians((a >= 360.0 ? a - 360.0 : a) - 180.0 + (i % 7) * 0.013);
    }
}

/* Whether loop `f` (cos when exponent is NAN, else power with this exponent) gives each of `in`'s N_PATHS
 * elements the same number in one call over all of them as in calls over short runs starting anywhere. */
static int elementwise(const NumpyLoops *np, double exponent, const double *in) {
    double whole[N_PATHS], part[64];
    memcpy(whole, in, sizeof whole);
    if (isnan(exponent))
        loop_unary(&np->cos_f64, whole, whole, N_PATHS, sizeof(double));
    else
        loop_power_scalar(&np->power_f64, whole, exponent, N_PATHS);
    for (int len = 1; len <= 64; len++) {
        for (int start = 0; start + len <= N_PATHS; start += 29 + len) {
            memcpy(part, in + start, sizeof(double) * (size_t)len);
            if (isnan(exponent))
                loop_unary(&np->cos_f64, part, part, len, sizeof(double));
            else
                loop_power_scalar(&np->power_f64, part, exponent, len);
            if (memcmp(part, whole + start, sizeof(double) * (size_t)len) != 0) return 0;
        }
    }
    return 1;
}

int sector_loops_elementwise(const NumpyLoops *np, double exponent) {
    double rad[N_PATHS], y[N_PATHS];
    probe_angles(rad);
    if (!elementwise(np, NAN, rad)) return 0;
    if (exponent == 1.0) return 1;
    loop_unary(&np->cos_f64, rad, y, N_PATHS, sizeof(double));
    for (int i = 0; i < N_PATHS; i++) y[i] = (y[i] + 1.0) * 0.5;
    return elementwise(np, exponent, y);
}
