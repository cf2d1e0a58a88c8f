/* The path-quality policies the native engine drives: each the transcription of its Python policy.
 *
 * - POLICY_MLP: learners.algorithms.mlp.MLPPolicy.choose_path (its two numba kernels around numpy's float32 exp);
 * - POLICY_RULE_BASED: learners.algorithms.rule_based.RuleBasedPolicy (figure 2), argmax as PathQualityPolicy does (from a
 *   few paths a sonar sector when that is shown to give the same: sectors.c);
 * - POLICY_UNIFORM: learners.algorithms.random_driver.RandomPolicy (Generator.random(out=...); numpy's PCG64 drawn inline,
 *   the same draws: pcg64.c);
 * - POLICY_GOAL_SEEKING: sim.goal_seeking.GoalSeekingPolicy;
 * - POLICY_SOFTMAX_MLP: learners.algorithms.policy_gradient.StochasticPathPolicy (learners.algorithms.policy_gradient._sample_and_trace).
 * Transcendental functions on whole arrays go through numpy's own ufunc loops (NumpyLoops).
 */
#include "engine.h"

#include <float.h>

void loop_unary(const Loop *loop, const void *in, void *out, Py_ssize_t n, Py_ssize_t size) {
    char *args[2] = {(char *)in, (char *)out};
    Py_ssize_t steps[2] = {size, size};
    loop->fn(args, &n, steps, loop->data);
}

/* out[i] = in[i] ** exponent, as np.power(array, python_float, out=...) calls its loop: the scalar as a
 * stride-0 operand. */
void loop_power_scalar(const Loop *loop, double *inout, double exponent, Py_ssize_t n) {
    char *args[3] = {(char *)inout, (char *)&exponent, (char *)inout};
    Py_ssize_t steps[3] = {sizeof(double), 0, sizeof(double)};
    loop->fn(args, &n, steps, loop->data);
}

/* np.argmax on float64: the first maximum (a NaN, if any, wins at its first place) */
static int argmax_f64(const double *q) {
    int best = 0;
    double m = q[0];
    if (isnan(m)) return 0;
    for (int i = 1; i < N_PATHS; i++) {
        if (isnan(q[i])) return i;
        if (q[i] > m) {
            m = q[i];
            best = i;
        }
    }
    return best;
}

/* ---- the network (learners.algorithms.mlp) ----------------------------------------------------------------------
 * numba compiles _hidden_kernel with fastmath "contract" and "reassoc" for the host CPU. On a CPU with FMA
 * it computes a = -(w0 x0 + w1 x1 + b) as -fma(w1, x1, fma(w0, x0, b)) (read off its machine code; the
 * tests compare the two kernels bit for bit). Without FMA nothing is fused. */

int cpu_has_fma(void) {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_cpu_init();
    return __builtin_cpu_supports("fma");
#else
    return 1;
#endif
}

/* Whether this CPU runs AVX2: the AVX2 build (sim/native/build.py) and the policy gradient's rows kernel. */
int cpu_has_avx2(void) {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2");
#else
    return 0;
#endif
}

/* learners.algorithms.mlp_kernels.hidden_kernel's two inputs of path i (numba's min(a, b) is `b < a ? b : a`, its
 * max(a, b) `b > a ? b : a`). */
static inline float input_x0(const PathState *s, float inv_scale, int i) {
    float a = (float)(s->distance[i] * (double)inv_scale);
    a = 0.0f > a ? 0.0f : a;
    return 1.0f < a ? 1.0f : a;
}
static inline float input_x1(const PathState *s, int i) {
    float b = (float)(fabs(s->heading_diff[i]) * (1.0 / 180.0));
    return 1.0f < b ? 1.0f : b;
}

AVX2_CODE
static void mlp_inputs(const PathState *s, const float *p, int h, float *work) {
    float inv_scale = p[4 * h + 1];
    float *x0 = work + (Py_ssize_t)(h + 1) * N_PATHS, *x1 = work + (Py_ssize_t)(h + 2) * N_PATHS;
    for (int i = 0; i < N_PATHS; i++) {
        /* numba's min(a, b) is `b < a ? b : a`, max(a, b) `b > a ? b : a` */
        float a = (float)(s->distance[i] * (double)inv_scale);
        a = 0.0f > a ? 0.0f : a;
        x0[i] = 1.0f < a ? 1.0f : a;
        float b = (float)(fabs(s->heading_diff[i]) * (1.0 / 180.0));
        x1[i] = 1.0f < b ? 1.0f : b;
    }
}

AVX2_FMA_CODE
static void mlp_hidden_fused(const float *p, int h, float *work) {
    const float *x0 = work + (Py_ssize_t)(h + 1) * N_PATHS, *x1 = work + (Py_ssize_t)(h + 2) * N_PATHS;
    for (int j = 0; j < h; j++) {
        float w0 = p[j], w1 = p[h + j], b = p[2 * h + j];
        float *row = work + (Py_ssize_t)j * N_PATHS;
        for (int i = 0; i < N_PATHS; i++) {
            float a = -fmaf(w1, x1[i], fmaf(w0, x0[i], b));
            a = -80.0f > a ? -80.0f : a;
            row[i] = 80.0f < a ? 80.0f : a;
        }
    }
}

static void mlp_hidden_plain(const float *p, int h, float *work) {
    const float *x0 = work + (Py_ssize_t)(h + 1) * N_PATHS, *x1 = work + (Py_ssize_t)(h + 2) * N_PATHS;
    for (int j = 0; j < h; j++) {
        float w0 = p[j], w1 = p[h + j], b = p[2 * h + j];
        float *row = work + (Py_ssize_t)j * N_PATHS;
        for (int i = 0; i < N_PATHS; i++) {
            float a = -((w0 * x0[i] + b) + w1 * x1[i]);
            a = -80.0f > a ? -80.0f : a;
            row[i] = 80.0f < a ? 80.0f : a;
        }
    }
}

AVX2_CODE
static int mlp_output(const float *p, int h, float *work) {
    float *s = work + (Py_ssize_t)h * N_PATHS;
    float b2 = p[4 * h];
    for (int i = 0; i < N_PATHS; i++) s[i] = b2;
    for (int j = 0; j < h; j++) {
        float w = p[3 * h + j];
        const float *row = work + (Py_ssize_t)j * N_PATHS;
        for (int i = 0; i < N_PATHS; i++) s[i] += w / (1.0f + row[i]);
    }
    int best = 0;
    float best_s = s[0];
    for (int i = 1; i < N_PATHS; i++) {
        if (s[i] > best_s) {
            best_s = s[i];
            best = i;
        }
    }
    return best;
}

/* learners.algorithms.mlp._sigmoid_scalar (Python floats and math.exp) */
static double sigmoid_scalar(double s) {
    if (s >= 0.0) return 1.0 / (1.0 + exp(-s));
    double e = exp(s);
    return e / (1.0 + e);
}

/* ---- the argmax without every path: exact, by bounds ---------------------------------------------------
 * The reference evaluates all 360 paths (3600 exponentials for H = 10). Only the best needs its exact s; every
 * other path only needs to be shown not to beat it. The paths a sonar covers share x0 (one reading), and for a
 * fixed x0 each hidden unit's pre-activation a = -fma(w1, x1, fma(w0, x0, b)) is monotone in x1 (a correctly
 * rounded fma is monotone in each argument), so each output term w2 / (1 + exp(a)) is monotone in x1 too, up to
 * rounding and numpy's exp error. Over any set of such paths, then, each term lies between its values at the
 * set's smallest and largest x1. Where those are needs no search: x1 = |heading difference| / 180 falls towards
 * the destination bearing b and rises away from it, so over a range of consecutive paths its extremes are at
 * the range's ends or next to the paths at b and b + 180 (the "turns"). Those candidates are evaluated exactly
 * (they may be the best themselves); their terms bound every path of the range. A range whose bound is below
 * the best exact s cannot hold the argmax; the others are split and bounded again, then evaluated whole.
 * Every s that decides anything is computed exactly as the reference computes it (the same operations per path,
 * numpy's own exp), so the choice and its quality are the reference's, ties included.
 *
 * The slack: numpy's float32 exp is within a few ulp (its SIMD loops document < 3 ulp), and the division and
 * the addition after it round once each, so a computed term is within about 6 ulp (6 x 2^-24, relative) of the
 * exact function; between a candidate's computed term and a path's computed term that is 12 ulp at most. Each
 * term is given 64 ulp (2^-18, relative), and the H + 1 roundings of the float32 sum (H + 1) x 2^-23 of the sum
 * of the terms' magnitudes. */

#define CHUNK 8
#define MAX_NODES N_PATHS

typedef struct {
    int16_t lo, hi; /* the paths lo..hi (consecutive, one sonar); node r's paths of least and greatest x1 are
                     * batch slots 2r and 2r + 1 (the same path twice when they are one) */
} Node;

/* The exact s of paths idx[0..m): hidden pre-activations into buf (H x m, path-minor), numpy's exp over them in
 * place, then the output sum, each element by the reference's own operations (mlp_hidden_*, mlp_output). Each
 * term w2_j / (1 + e) replaces its e in buf, for the bounds. */
AVX2_FMA_CODE
static void pre_fused(const float *p, int h, const float *g0, const float *g1, int m, float *buf) {
    for (int j = 0; j < h; j++) {
        float w0 = p[j], w1 = p[h + j], b = p[2 * h + j];
        float *row = buf + (Py_ssize_t)j * m;
        for (int k = 0; k < m; k++) {
            float a = -fmaf(w1, g1[k], fmaf(w0, g0[k], b));
            a = -80.0f > a ? -80.0f : a;
            row[k] = 80.0f < a ? 80.0f : a;
        }
    }
}

static void pre_plain(const float *p, int h, const float *g0, const float *g1, int m, float *buf) {
    for (int j = 0; j < h; j++) {
        float w0 = p[j], w1 = p[h + j], b = p[2 * h + j];
        float *row = buf + (Py_ssize_t)j * m;
        for (int k = 0; k < m; k++) {
            float a = -((w0 * g0[k] + b) + w1 * g1[k]);
            a = -80.0f > a ? -80.0f : a;
            row[k] = 80.0f < a ? 80.0f : a;
        }
    }
}

AVX2_CODE
static void output_terms(const float *p, int h, int m, float *buf, float *s) {
    float b2 = p[4 * h];
    for (int k = 0; k < m; k++) s[k] = b2;
    for (int j = 0; j < h; j++) {
        float w = p[3 * h + j];
        float *row = buf + (Py_ssize_t)j * m;
        for (int k = 0; k < m; k++) {
            float t = w / (1.0f + row[k]);
            row[k] = t;
            s[k] += t;
        }
    }
}

static void evaluate_paths(Policy *p, const PathState *st, const int16_t *idx, int m, float *buf, float *s) {
    float g0[N_PATHS], g1[N_PATHS];
    int h = p->hidden;
    float inv_scale = p->packed[4 * h + 1];
    for (int k = 0; k < m; k++) {
        g0[k] = input_x0(st, inv_scale, idx[k]);
        g1[k] = input_x1(st, idx[k]);
    }
    if (p->fused)
        pre_fused(p->packed, h, g0, g1, m, buf);
    else
        pre_plain(p->packed, h, g0, g1, m, buf);
    loop_unary(&p->np->exp_f32, buf, buf, (Py_ssize_t)h * m, sizeof(float));
    output_terms(p->packed, h, m, buf, s);
}

/* Better in the reference's argmax: a greater s, or the same s at a lower index. */
static inline int beats(float s, int i, float best_s, int best) { return s > best_s || (s == best_s && i < best); }

typedef struct {
    int16_t idx[N_PATHS];
    float s[N_PATHS];
    int m;
} Batch;

/* Node [lo, hi] and its paths of least and greatest x1 into the batch: found among its ends and the turns
 * inside it, by comparing x1 (no evaluation needed to find them). */
static int add_node(Node *node, int lo, int hi, const int16_t *turns, const PathState *st, Batch *b) {
    if (b->m + 2 > N_PATHS) return -1;
    int low = lo, high = lo;
    float x_low = input_x1(st, lo), x_high = x_low;
    int cand[10], n = 0;
    cand[n++] = hi;
    for (int k = 0; k < 8; k++)
        if (turns[k] > lo && turns[k] < hi) cand[n++] = turns[k];
    for (int k = 0; k < n; k++) {
        float x = input_x1(st, cand[k]);
        if (x < x_low) {
            x_low = x;
            low = cand[k];
        }
        if (x > x_high) {
            x_high = x;
            high = cand[k];
        }
    }
    node->lo = (int16_t)lo;
    node->hi = (int16_t)hi;
    /* Always two slots, so that might_beat reads each node's terms as a contiguous pair, not by a gather: a
     * one-path node is evaluated twice, the same numbers (rare: a chunk of one path). */
    b->idx[b->m++] = (int16_t)low;
    b->idx[b->m++] = (int16_t)high;
    return 0;
}

static void take_best(const Batch *b, float *best_s, int *best) {
    for (int k = 0; k < b->m; k++)
        if (beats(b->s[k], b->idx[k], *best_s, *best)) {
            *best_s = b->s[k];
            *best = b->idx[k];
        }
}

/* Keep the nodes that might hold a path better than best_s: each term of each of their paths lies between its
 * values at the node's least and greatest x1 (in buf, a batch of m), give or take the slack. */
AVX2_CODE
static int might_beat(const Policy *p, Node *nodes, int n, const float *buf, int m, float best_s) {
    int h = p->hidden;
    double b2 = p->packed[4 * h];
    double top[MAX_NODES], size[MAX_NODES];
    for (int r = 0; r < n; r++) {
        top[r] = b2;
        size[r] = fabs(b2);
    }
    for (int j = 0; j < h; j++) {
        const float *terms = buf + (Py_ssize_t)j * m;
        for (int r = 0; r < n; r++) {
            double a = terms[2 * r], b = terms[2 * r + 1];
            top[r] += a > b ? a : b;
            size[r] += fabs(a) > fabs(b) ? fabs(a) : fabs(b);
        }
    }
    int kept = 0;
    for (int r = 0; r < n; r++) {
        double bound = top[r] + size[r] * (0x1p-18 + (h + 1) * 0x1p-23 * (1.0 + 0x1p-18));
        if (bound >= (double)best_s) nodes[kept++] = nodes[r];
    }
    return kept;
}

/* Returns the argmax and its s, or -1 when the state's shape is unknown (then every path is evaluated). */
static int argmax_by_bounds(Policy *p, const PathState *st, float *best_s_out) {
    if (!st->from_bearing) return -1;
    float *buf = p->work; /* rows [0, H) of the work buffer: room for H x 360 */
    int16_t turns[8];
    int k0 = (int)floor(st->bearing);
    for (int d = 0; d < 4; d++) {
        turns[d] = (int16_t)(((k0 - 1 + d) % N_PATHS + N_PATHS) % N_PATHS);
        turns[4 + d] = (int16_t)(((k0 + 179 + d) % N_PATHS + N_PATHS) % N_PATHS);
    }
    Node nodes[MAX_NODES], chunks[MAX_NODES];
    Batch batch;
    int best = 0;
    float best_s = -INFINITY;

    /* Level 0: one node a sonar sector. */
    batch.m = 0;
    int n = p->n_sectors;
    for (int k = 0; k < n; k++)
        if (add_node(&nodes[k], p->sector_lo[k], p->sector_hi[k], turns, st, &batch) < 0) return -1;
    evaluate_paths(p, st, batch.idx, batch.m, buf, batch.s);
    take_best(&batch, &best_s, &best);
    n = might_beat(p, nodes, n, buf, batch.m, best_s);

    /* Level 1: the sectors that might beat it, in chunks. */
    batch.m = 0;
    int n_chunks = 0;
    for (int k = 0; k < n; k++)
        for (int lo = nodes[k].lo; lo <= nodes[k].hi; lo += CHUNK, n_chunks++) {
            int hi = lo + CHUNK - 1 < nodes[k].hi ? lo + CHUNK - 1 : nodes[k].hi;
            if (add_node(&chunks[n_chunks], lo, hi, turns, st, &batch) < 0) return -1;
        }
    if (batch.m) {
        evaluate_paths(p, st, batch.idx, batch.m, buf, batch.s);
        take_best(&batch, &best_s, &best);
        n_chunks = might_beat(p, chunks, n_chunks, buf, batch.m, best_s);
    }

    /* Level 2: every path of the chunks that might still beat it. */
    batch.m = 0;
    for (int k = 0; k < n_chunks; k++)
        for (int i = chunks[k].lo; i <= chunks[k].hi; i++) batch.idx[batch.m++] = (int16_t)i;
    if (batch.m) {
        evaluate_paths(p, st, batch.idx, batch.m, buf, batch.s);
        take_best(&batch, &best_s, &best);
    }
    *best_s_out = best_s;
    return best;
}

static int choose_mlp(Policy *p, const PathState *s, double *quality, double *qualities) {
    int h = p->hidden;
    if (!qualities && !p->plain) {
        float best_s;
        int i = argmax_by_bounds(p, s, &best_s);
        if (i >= 0) {
            *quality = sigmoid_scalar((double)best_s);
            return i;
        }
    }
    mlp_inputs(s, p->packed, h, p->work);
    if (p->fused)
        mlp_hidden_fused(p->packed, h, p->work);
    else
        mlp_hidden_plain(p->packed, h, p->work);
    loop_unary(&p->np->exp_f32, p->work, p->work, (Py_ssize_t)h * N_PATHS, sizeof(float));
    int i = mlp_output(p->packed, h, p->work);
    const float *pre = p->work + (Py_ssize_t)h * N_PATHS;
    if (qualities) {
        /* learners.algorithms.mlp.sigmoid(work[h].astype(np.float64)): e = np.exp(-np.abs(a)), then np.where */
        double *a = p->scratch_a, *neg = p->scratch_b, *e = p->scratch_q;
        for (int k = 0; k < N_PATHS; k++) {
            a[k] = (double)pre[k];
            neg[k] = -fabs(a[k]);
        }
        loop_unary(&p->np->exp_f64, neg, e, N_PATHS, sizeof(double));
        for (int k = 0; k < N_PATHS; k++) qualities[k] = a[k] >= 0 ? 1.0 / (1.0 + e[k]) : e[k] / (1.0 + e[k]);
    }
    *quality = sigmoid_scalar((double)pre[i]);
    return i;
}

/* ---- fixed navigators ---------------------------------------------------------------------------- */

/* learners.algorithms.rule_based.RuleBasedPolicy.p_direct and sim.goal_seeking: ((1 + cos(radians(hd))) / 2) ** e */
static void p_direct(Policy *p, const PathState *s, double exponent, double *out) {
    double *rad = p->scratch_a;
    for (int i = 0; i < N_PATHS; i++) rad[i] = np_radians(s->heading_diff[i]);
    loop_unary(&p->np->cos_f64, rad, out, N_PATHS, sizeof(double));
    for (int i = 0; i < N_PATHS; i++) out[i] += 1.0;
    for (int i = 0; i < N_PATHS; i++) out[i] *= 0.5;
    if (exponent != 1.0) loop_power_scalar(&p->np->power_f64, out, exponent, N_PATHS);
}

static int choose_rule_based(Policy *p, const PathState *s, double *quality, double *qualities) {
    if (!qualities && !p->plain && p->sector_loops_ok) {
        int i = rule_based_by_sectors(p, s, quality);
        if (i >= 0) return i;
    }
    double *q = p->scratch_q, *safe = p->scratch_b;
    p_direct(p, s, p->direct_exponent, q);
    double scale = 1.0 / (p->safe_full_m - p->safe_min_m);
    for (int i = 0; i < N_PATHS; i++) safe[i] = s->distance[i] - p->safe_min_m;
    for (int i = 0; i < N_PATHS; i++) safe[i] *= scale;
    for (int i = 0; i < N_PATHS; i++) safe[i] = np_clip(safe[i], 0.0, 1.0);
    for (int i = 0; i < N_PATHS; i++) q[i] *= safe[i];
    if (qualities) memcpy(qualities, q, sizeof(double) * N_PATHS);
    int i = argmax_f64(q);
    *quality = q[i];
    return i;
}

static int choose_goal_seeking(Policy *p, const PathState *s, double *quality, double *qualities) {
    double *q = p->scratch_q;
    p_direct(p, s, 1.0, q);
    if (qualities) memcpy(qualities, q, sizeof(double) * N_PATHS);
    int i = argmax_f64(q);
    *quality = q[i];
    return i;
}

static int choose_uniform(Policy *p, double *quality, double *qualities) {
    if (p->rng_inline && !p->plain) return pcg64_choose_uniform(p->rng, quality, qualities);
    double *q = p->scratch_q;
    for (int i = 0; i < N_PATHS; i++) q[i] = p->rng->next_double(p->rng->state);
    if (qualities) memcpy(qualities, q, sizeof(double) * N_PATHS);
    int i = argmax_f64(q);
    *quality = q[i];
    return i;
}

/* ---- the policy gradient's stochastic policy: learners.algorithms.policy_gradient._sample_and_trace ------------ */

static inline double nmin(double a, double b) { return b < a ? b : a; }
static inline double nmax(double a, double b) { return b > a ? b : a; }

/* The eligibility trace's update for every path k in order (a path with c_k == 0 changes nothing, as in the
 * kernel, where it is skipped), four hidden units at a time: each trace element is still the sum over k in
 * order, and the units are independent, so only the bookkeeping is vectorised. */
typedef double v4d __attribute__((vector_size(32)));

static inline __attribute__((always_inline)) v4d load4(const double *p) {
    v4d v;
    memcpy(&v, p, sizeof v);
    return v;
}
static inline __attribute__((always_inline)) void store4(double *p, v4d v) { memcpy(p, &v, sizeof v); }

AVX2_CODE
static inline __attribute__((always_inline)) void trace_update(double *restrict trace, const double *restrict params, const double *restrict hidden,
                         const double *restrict x0, const double *restrict x1, const double *restrict c_k, int h) {
    int j = 0;
    for (; j + 4 <= h; j += 4) {
        v4d t3 = load4(trace + 3 * h + j), t2 = load4(trace + 2 * h + j), t0 = load4(trace + j);
        v4d t1 = load4(trace + h + j), w = load4(params + 3 * h + j), one = {1.0, 1.0, 1.0, 1.0};
        for (int k = 0; k < N_PATHS; k++) {
            double c = c_k[k];
            if (c == 0.0) continue;
            v4d hj = load4(hidden + (Py_ssize_t)k * h + j);
            t3 += c * hj;
            v4d d = c * w * hj * (one - hj);
            t2 += d;
            t0 += d * x0[k];
            t1 += d * x1[k];
        }
        store4(trace + 3 * h + j, t3);
        store4(trace + 2 * h + j, t2);
        store4(trace + j, t0);
        store4(trace + h + j, t1);
    }
    for (int k = 0; k < N_PATHS; k++) {
        double c = c_k[k];
        if (c == 0.0) continue;
        trace[4 * h] += c;
        for (int jj = j; jj < h; jj++) {
            double hj = hidden[(Py_ssize_t)k * h + jj];
            trace[3 * h + jj] += c * hj;
            double d = c * params[3 * h + jj] * hj * (1.0 - hj);
            trace[2 * h + jj] += d;
            trace[jj] += d * x0[k];
            trace[h + jj] += d * x1[k];
        }
    }
}

/* The same numbers as the kernel, reordered so the exponentials come in arrays (exp.c): each exp(-a) is the
 * kernel's, each softmax weight exp((q - top) / T) is computed once (the kernel computes it three times, the
 * same number each time), and every sum is taken in the kernel's order. */
AVX2_CODE
static int choose_softmax(Policy *p, const PathState *s, double *quality, double *qualities) {
    if (!p->plain && p->rows) return softmax_by_rows(p, s, quality, qualities);
    double u = p->rng->next_double(p->rng->state); /* self.rng.random(), drawn before the kernel */
    /* distinct buffers (restrict), so that the loops over hidden units vectorise */
    const double *restrict params = p->params;
    double *restrict hidden = p->hidden_buf, *restrict q = p->q, *restrict trace = p->trace;
    double *restrict x0 = p->scratch_a, *restrict x1 = p->scratch_b, *restrict z = p->scratch_q;
    int h = p->hidden, n = N_PATHS;
    for (int i = 0; i < n; i++) {
        x0[i] = nmin(nmax(s->distance[i] * p->inv_scale, 0.0), 1.0);
        x1[i] = nmin(fabs(s->heading_diff[i]) / 180.0, 1.0);
    }
    for (int i = 0; i < n; i++)
        for (int j = 0; j < h; j++)
            hidden[(Py_ssize_t)i * h + j] = -(params[j] * x0[i] + params[h + j] * x1[i] + params[2 * h + j]);
    exp_array(hidden, hidden, (Py_ssize_t)n * h);
    for (Py_ssize_t k = 0; k < (Py_ssize_t)n * h; k++) hidden[k] = 1.0 / (1.0 + hidden[k]);
    double b2 = params[4 * h];
    for (int i = 0; i < n; i++) {
        double sum = b2;
        for (int j = 0; j < h; j++) sum += params[3 * h + j] * hidden[(Py_ssize_t)i * h + j];
        q[i] = -sum;
    }
    exp_array(q, q, n);
    for (int i = 0; i < n; i++) q[i] = 1.0 / (1.0 + q[i]);
    double top = q[0];
    for (int i = 1; i < n; i++)
        if (q[i] > top) top = q[i];
    double t = p->temperature, total = 0.0;
    for (int i = 0; i < n; i++) z[i] = (q[i] - top) / t;
    exp_array(z, z, n);
    for (int i = 0; i < n; i++) total += z[i];
    double target = u * total;
    int chosen = n - 1;
    double acc = 0.0;
    for (int i = 0; i < n; i++) {
        acc += z[i];
        if (acc > target) {
            chosen = i;
            break;
        }
    }
    int n_params = 4 * h + 1;
    for (int k = 0; k < n_params; k++) trace[k] *= p->trace_decay;
    double inv_t = 1.0 / t;
    double c_k[N_PATHS];
    for (int k = 0; k < n; k++) {
        double pk = z[k] / total;
        double c = -pk * q[k] * (1.0 - q[k]) * inv_t;
        if (k == chosen) c += q[k] * (1.0 - q[k]) * inv_t;
        c_k[k] = c;
    }
    trace_update(trace, params, hidden, x0, x1, c_k, h);
    if (qualities) memcpy(qualities, q, sizeof(double) * N_PATHS);
    *quality = q[chosen];
    return chosen;
}

int policy_choose(Policy *p, const PathState *s, double *quality, double *qualities) {
    switch (p->kind) {
    case POLICY_MLP: return choose_mlp(p, s, quality, qualities);
    case POLICY_RULE_BASED: return choose_rule_based(p, s, quality, qualities);
    case POLICY_UNIFORM: return choose_uniform(p, quality, qualities);
    case POLICY_GOAL_SEEKING: return choose_goal_seeking(p, s, quality, qualities);
    case POLICY_SOFTMAX_MLP: return choose_softmax(p, s, quality, qualities);
    }
    return 0;
}
