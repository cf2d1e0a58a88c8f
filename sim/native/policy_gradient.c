/* The policy gradient's step (learners.algorithms.policy_gradient._sample_and_trace) laid out for SIMD: the numbers of
 * policies.c's choose_softmax, each computed by the same operations in the same order, only in another order
 * of elements.
 *
 * choose_softmax keeps the hidden layer as the kernel does, a row a path (360 x H). Every per-path sum then runs
 * along a row, so the pre-activations and the output layer were scalar loops, and they were half of the step.
 * Here the hidden layer is a row a hidden unit (H x 360, `rows`): the pre-activations, the exponentials, the
 * sigmoids and the output layer's sum (b2 + w2_0 h_0 + w2_1 h_1 + ..., unit by unit as the kernel adds them)
 * are each one loop across paths, four paths at a time, and a unit's row stays in the L1 cache from its
 * pre-activations to its output term. The eligibility trace sums over paths k in order, independently for each
 * unit, so it runs four units at a time along k, on 4 x 4 blocks of `rows` transposed in registers.
 *
 * Two more things the kernel does that change no number: it computes each softmax weight three times (once
 * computed here), and it sums the same weights twice from 0.0, once for the total and once for the sample's
 * running sum, so the running sums are the total's prefixes (kept here, and the sample is a search of them).
 *
 * It does not write the policy's (360, H) hidden buffer, a work buffer nobody reads; it writes the qualities
 * and the trace, as the kernel does. Off with the shortcuts (Policy.plain): then choose_softmax runs.
 * x86-64 with AVX2 only (softmax_by_rows_available); elsewhere choose_softmax runs.
 */
#include "engine.h"

/* hp = H rounded up to 4 rows of 360 (the last hp - H zero), then the trace's four parts and w2, hp each */
Py_ssize_t softmax_rows_size(int hidden) {
    Py_ssize_t hp = (hidden + 3) & ~3;
    return hp * N_PATHS + 5 * hp;
}

#if defined(__x86_64__)
#include <immintrin.h>

int softmax_by_rows_available(void) { return cpu_has_avx2(); }

static inline double nmin(double a, double b) { return b < a ? b : a; }
static inline double nmax(double a, double b) { return b > a ? b : a; }

/* Unit j's row: pre-activations, exp, sigmoid, and its term added to every path's output sum s. */
__attribute__((target("avx2"))) static void hidden_row(const double *restrict params, int h, int j,
                                                       const double *restrict x0, const double *restrict x1,
                                                       double *restrict row, double *restrict s) {
    double w0 = params[j], w1 = params[h + j], b = params[2 * h + j], w2 = params[3 * h + j];
    for (int i = 0; i < N_PATHS; i++) row[i] = -(w0 * x0[i] + w1 * x1[i] + b);
    exp_array(row, row, N_PATHS);
    for (int i = 0; i < N_PATHS; i++) {
        row[i] = 1.0 / (1.0 + row[i]);
        s[i] += w2 * row[i];
    }
}

/* The trace's sums over paths k (in order; c_k == 0 skipped, as the kernel skips it) for units j0..j0+3, their
 * hidden values read from rows j0..j0+3 four paths at a time and transposed. tr: the trace's four parts for
 * these units (input weights x0, x1, bias, output weight), padded. Returns the output bias's sum, which every
 * block computes alike. */
__attribute__((target("avx2"))) static double trace_block(double *restrict tr[4], const double *restrict w2,
                                                          const double *restrict rows, int j0,
                                                          const double *restrict c_k, const double *restrict x0,
                                                          const double *restrict x1, double tb) {
    __m256d t0 = _mm256_loadu_pd(tr[0] + j0), t1 = _mm256_loadu_pd(tr[1] + j0);
    __m256d t2 = _mm256_loadu_pd(tr[2] + j0), t3 = _mm256_loadu_pd(tr[3] + j0);
    const __m256d w = _mm256_loadu_pd(w2 + j0), one = _mm256_set1_pd(1.0);
    const double *r0 = rows + (Py_ssize_t)j0 * N_PATHS, *r1 = r0 + N_PATHS, *r2 = r1 + N_PATHS, *r3 = r2 + N_PATHS;
    for (int k0 = 0; k0 < N_PATHS; k0 += 4) {
        __m256d a0 = _mm256_loadu_pd(r0 + k0), a1 = _mm256_loadu_pd(r1 + k0);
        __m256d a2 = _mm256_loadu_pd(r2 + k0), a3 = _mm256_loadu_pd(r3 + k0);
        __m256d lo01 = _mm256_unpacklo_pd(a0, a1), hi01 = _mm256_unpackhi_pd(a0, a1);
        __m256d lo23 = _mm256_unpacklo_pd(a2, a3), hi23 = _mm256_unpackhi_pd(a2, a3);
        __m256d hk[4] = {
            _mm256_permute2f128_pd(lo01, lo23, 0x20), /* path k0: units j0..j0+3 */
            _mm256_permute2f128_pd(hi01, hi23, 0x20), /* k0 + 1 */
            _mm256_permute2f128_pd(lo01, lo23, 0x31), /* k0 + 2 */
            _mm256_permute2f128_pd(hi01, hi23, 0x31), /* k0 + 3 */
        };
        for (int m = 0; m < 4; m++) {
            int k = k0 + m;
            double c = c_k[k];
            if (c == 0.0) continue;
            tb += c;
            __m256d hj = hk[m], cv = _mm256_set1_pd(c);
            t3 = _mm256_add_pd(t3, _mm256_mul_pd(cv, hj));
            /* d = c * w2_j * hj * (1 - hj), left to right */
            __m256d d = _mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(cv, w), hj), _mm256_sub_pd(one, hj));
            t2 = _mm256_add_pd(t2, d);
            t0 = _mm256_add_pd(t0, _mm256_mul_pd(d, _mm256_set1_pd(x0[k])));
            t1 = _mm256_add_pd(t1, _mm256_mul_pd(d, _mm256_set1_pd(x1[k])));
        }
    }
    _mm256_storeu_pd(tr[0] + j0, t0);
    _mm256_storeu_pd(tr[1] + j0, t1);
    _mm256_storeu_pd(tr[2] + j0, t2);
    _mm256_storeu_pd(tr[3] + j0, t3);
    return tb;
}

__attribute__((target("avx2"))) int softmax_by_rows(Policy *p, const PathState *st, double *quality,
                                                     double *qualities) {
    double u = p->rng->next_double(p->rng->state); /* self.rng.random(), drawn before the kernel */
    const double *restrict params = p->params;
    double *restrict q = p->q, *restrict trace = p->trace;
    int h = p->hidden, hp = (h + 3) & ~3;
    double *restrict rows = p->rows, *restrict pad = rows + (Py_ssize_t)hp * N_PATHS;
    double x0[N_PATHS], x1[N_PATHS], s[N_PATHS], z[N_PATHS], prefix[N_PATHS], c_k[N_PATHS];
    for (int i = 0; i < N_PATHS; i++) {
        x0[i] = nmin(nmax(st->distance[i] * p->inv_scale, 0.0), 1.0);
        x1[i] = nmin(fabs(st->heading_diff[i]) / 180.0, 1.0);
    }
    double b2 = params[4 * h];
    for (int i = 0; i < N_PATHS; i++) s[i] = b2;
    for (int j = 0; j < h; j++) hidden_row(params, h, j, x0, x1, rows + (Py_ssize_t)j * N_PATHS, s);
    for (int i = 0; i < N_PATHS; i++) q[i] = -s[i];
    exp_array(q, q, N_PATHS);
    for (int i = 0; i < N_PATHS; i++) q[i] = 1.0 / (1.0 + q[i]);
    double top = q[0];
    for (int i = 1; i < N_PATHS; i++)
        if (q[i] > top) top = q[i];
    double t = p->temperature, total = 0.0;
    for (int i = 0; i < N_PATHS; i++) z[i] = (q[i] - top) / t;
    exp_array(z, z, N_PATHS);
    for (int i = 0; i < N_PATHS; i++) {
        total += z[i];
        prefix[i] = total; /* the kernel's running sum `acc` after path i */
    }
    double target = u * total;
    int chosen = N_PATHS - 1;
    for (int i = 0; i < N_PATHS; i++)
        if (prefix[i] > target) {
            chosen = i;
            break;
        }
    int n_params = 4 * h + 1;
    for (int k = 0; k < n_params; k++) trace[k] *= p->trace_decay;
    double inv_t = 1.0 / t;
    for (int k = 0; k < N_PATHS; k++) c_k[k] = -(z[k] / total) * q[k] * (1.0 - q[k]) * inv_t;
    c_k[chosen] += q[chosen] * (1.0 - q[chosen]) * inv_t;
    double *tr[4] = {pad, pad + hp, pad + 2 * hp, pad + 3 * hp}, *w2 = pad + 4 * hp;
    for (int part = 0; part < 4; part++) memcpy(tr[part], trace + part * h, sizeof(double) * h);
    memcpy(w2, params + 3 * h, sizeof(double) * h);
    double tb = trace[4 * h]; /* the output bias's sum: each block computes it alike (one more chain, no cost) */
    for (int j0 = 0; j0 < hp; j0 += 4) tb = trace_block(tr, w2, rows, j0, c_k, x0, x1, trace[4 * h]);
    trace[4 * h] = tb;
    for (int part = 0; part < 4; part++) memcpy(trace + part * h, tr[part], sizeof(double) * h);
    if (qualities) memcpy(qualities, q, sizeof(double) * N_PATHS);
    *quality = q[chosen];
    return chosen;
}

#else
int softmax_by_rows_available(void) { return 0; }
int softmax_by_rows(Policy *p, const PathState *st, double *quality, double *qualities) {
    (void)p, (void)st, (void)quality, (void)qualities;
    return -1;
}
#endif
