/* The path-quality policies the native engine drives: each the transcription of its Python policy.
 *
 * - POLICY_MLP: learners.mlp.MLPPolicy.choose_path (its two numba kernels around numpy's float32 exp);
 * - POLICY_RULE_BASED: learners.rule_based.RuleBasedPolicy (figure 2), argmax as PathQualityPolicy does;
 * - POLICY_UNIFORM: learners.random_driver.RandomPolicy (Generator.random(out=...));
 * - POLICY_GOAL_SEEKING: sim.goal_seeking.GoalSeekingPolicy;
 * - POLICY_SOFTMAX_MLP: learners.policy_gradient.StochasticPathPolicy (learners.policy_gradient._sample_and_trace).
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
static void loop_power_scalar(const Loop *loop, double *inout, double exponent, Py_ssize_t n) {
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

/* ---- the network (learners.mlp) ----------------------------------------------------------------------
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

#if defined(__x86_64__)
__attribute__((target("avx2,fma")))
#endif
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

#if defined(__x86_64__)
__attribute__((target("avx2")))
#endif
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

/* learners.mlp._sigmoid_scalar (Python floats and math.exp) */
static double sigmoid_scalar(double s) {
    if (s >= 0.0) return 1.0 / (1.0 + exp(-s));
    double e = exp(s);
    return e / (1.0 + e);
}

static int choose_mlp(Policy *p, const PathState *s, double *quality, double *qualities) {
    int h = p->hidden;
    mlp_inputs(s, p->packed, h, p->work);
    if (p->fused)
        mlp_hidden_fused(p->packed, h, p->work);
    else
        mlp_hidden_plain(p->packed, h, p->work);
    loop_unary(&p->np->exp_f32, p->work, p->work, (Py_ssize_t)h * N_PATHS, sizeof(float));
    int i = mlp_output(p->packed, h, p->work);
    const float *pre = p->work + (Py_ssize_t)h * N_PATHS;
    if (qualities) {
        /* learners.mlp.sigmoid(work[h].astype(np.float64)): e = np.exp(-np.abs(a)), then np.where */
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

/* learners.rule_based.RuleBasedPolicy.p_direct and sim.goal_seeking: ((1 + cos(radians(hd))) / 2) ** e */
static void p_direct(Policy *p, const PathState *s, double exponent, double *out) {
    double *rad = p->scratch_a;
    for (int i = 0; i < N_PATHS; i++) rad[i] = s->heading_diff[i] * (3.141592653589793238462643383279502884 / 180.0);
    loop_unary(&p->np->cos_f64, rad, out, N_PATHS, sizeof(double));
    for (int i = 0; i < N_PATHS; i++) out[i] += 1.0;
    for (int i = 0; i < N_PATHS; i++) out[i] *= 0.5;
    if (exponent != 1.0) loop_power_scalar(&p->np->power_f64, out, exponent, N_PATHS);
}

/* numpy's clip of a float64 (the NaN-propagating max, then min) */
static inline double np_clip(double x, double lo, double hi) {
    double t = isnan(x) ? x : (x > lo ? x : lo);
    return isnan(t) ? t : (t < hi ? t : hi);
}

static int choose_rule_based(Policy *p, const PathState *s, double *quality, double *qualities) {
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
    double *q = p->scratch_q;
    for (int i = 0; i < N_PATHS; i++) q[i] = p->rng->next_double(p->rng->state);
    if (qualities) memcpy(qualities, q, sizeof(double) * N_PATHS);
    int i = argmax_f64(q);
    *quality = q[i];
    return i;
}

/* ---- the policy gradient's stochastic policy: learners.policy_gradient._sample_and_trace ------------ */

static inline double nmin(double a, double b) { return b < a ? b : a; }
static inline double nmax(double a, double b) { return b > a ? b : a; }

static int choose_softmax(Policy *p, const PathState *s, double *quality, double *qualities) {
    double u = p->rng->next_double(p->rng->state); /* self.rng.random(), drawn before the kernel */
    const double *params = p->params;
    double *hidden = p->hidden_buf, *q = p->q, *trace = p->trace;
    int h = p->hidden, n = N_PATHS;
    double b2 = params[4 * h];
    for (int i = 0; i < n; i++) {
        double x0 = nmin(nmax(s->distance[i] * p->inv_scale, 0.0), 1.0);
        double x1 = nmin(fabs(s->heading_diff[i]) / 180.0, 1.0);
        double sum = b2;
        for (int j = 0; j < h; j++) {
            double a = params[j] * x0 + params[h + j] * x1 + params[2 * h + j];
            double hj = 1.0 / (1.0 + exp(-a));
            hidden[(Py_ssize_t)i * h + j] = hj;
            sum += params[3 * h + j] * hj;
        }
        q[i] = 1.0 / (1.0 + exp(-sum));
    }
    double top = q[0];
    for (int i = 1; i < n; i++)
        if (q[i] > top) top = q[i];
    double t = p->temperature, total = 0.0;
    for (int i = 0; i < n; i++) total += exp((q[i] - top) / t);
    double target = u * total;
    int chosen = n - 1;
    double acc = 0.0;
    for (int i = 0; i < n; i++) {
        acc += exp((q[i] - top) / t);
        if (acc > target) {
            chosen = i;
            break;
        }
    }
    int n_params = 4 * h + 1;
    for (int k = 0; k < n_params; k++) trace[k] *= p->trace_decay;
    double inv_t = 1.0 / t;
    for (int k = 0; k < n; k++) {
        double pk = exp((q[k] - top) / t) / total;
        double c = -pk * q[k] * (1.0 - q[k]) * inv_t;
        if (k == chosen) c += q[k] * (1.0 - q[k]) * inv_t;
        if (c == 0.0) continue;
        double x0 = nmin(nmax(s->distance[k] * p->inv_scale, 0.0), 1.0);
        double x1 = nmin(fabs(s->heading_diff[k]) / 180.0, 1.0);
        trace[4 * h] += c;
        for (int j = 0; j < h; j++) {
            double hj = hidden[(Py_ssize_t)k * h + j];
            trace[3 * h + j] += c * hj;
            double d = c * params[3 * h + j] * hj * (1.0 - hj);
            trace[2 * h + j] += d;
            trace[j] += d * x0;
            trace[h + j] += d * x1;
        }
    }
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
