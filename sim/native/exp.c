/* The C library's exp, many at a time: for the policy gradient's float64 network, which the reference (numba,
 * error_model "numpy", no fastmath) evaluates with one call of the C library's exp per hidden unit and path.
 *
 * glibc's exp (since 2.28) is the table-driven algorithm of Szabolcs Nagy (ARM optimized-routines):
 * x = k ln2/N + r with N = 128, exp(x) = 2^(k/N) exp(r), 2^(k/N) from a table and exp(r) - 1 - r a degree-5
 * polynomial. Written here as a loop the compiler can vectorise, and with its multiply-adds fused as the
 * library's FMA build (the one glibc picks on a CPU with FMA) fuses them; on a CPU without, unfused. Only the
 * algorithm's main range (2^-54 <= |x| < 512) is done here; any other element goes to the library's exp.
 *
 * That this is the library's exp to the bit is checked, not assumed: exp_init compares it with the C library's
 * exp on thousands of arguments across the range when the module loads, and when they differ anywhere (another
 * C library, another version) every element goes to the library's exp. The tests compare them on millions.
 */
#include "engine.h"

#include <string.h>

#include "exp_table.h"

#define EXP_N 128
static const double INV_LN2_N = 0x1.71547652b82fep0 * EXP_N;
static const double SHIFT = 0x1.8p52;
static const double NEG_LN2_HI_N = -0x1.62e42fefa0000p-8;
static const double NEG_LN2_LO_N = -0x1.cf79abc9e3b3ap-47;
static const double C2 = 0x1.ffffffffffdbdp-2, C3 = 0x1.555555555543cp-3, C4 = 0x1.55555cf172b91p-5,
                    C5 = 0x1.1111167a4d017p-7;

static inline uint64_t as_bits(double x) {
    uint64_t u;
    memcpy(&u, &x, sizeof u);
    return u;
}
static inline double as_double(uint64_t u) {
    double x;
    memcpy(&x, &u, sizeof x);
    return x;
}

/* 0: the C library's exp for every element; 1: this, unfused; 2: this, fused. Set once by exp_init. */
static int exp_mode = 0;

static inline int in_main_range(double x) {
    uint64_t top = (as_bits(x) >> 52) & 0x7ff;
    return top - 0x3c9 < 0x408 - 0x3c9; /* 2^-54 <= |x| < 512 */
}

AVX2_FMA_CODE
static void exp_fused(const double *x, double *out, Py_ssize_t n) {
    for (Py_ssize_t i = 0; i < n; i++) {
        double kd = INV_LN2_N * x[i] + SHIFT;
        uint64_t ki = as_bits(kd);
        kd -= SHIFT;
        double r = fma(kd, NEG_LN2_LO_N, fma(kd, NEG_LN2_HI_N, x[i]));
        uint64_t idx = 2 * (ki % EXP_N);
        double tail = as_double(EXP_TABLE[idx]);
        double scale = as_double(EXP_TABLE[idx + 1] + (ki << (52 - 7)));
        double r2 = r * r;
        double tmp = fma(r2 * r2, fma(r, C5, C4), fma(r2, fma(r, C3, C2), tail + r));
        out[i] = fma(scale, tmp, scale);
    }
}

static void exp_plain(const double *x, double *out, Py_ssize_t n) {
    for (Py_ssize_t i = 0; i < n; i++) {
        double kd = INV_LN2_N * x[i] + SHIFT;
        uint64_t ki = as_bits(kd);
        kd -= SHIFT;
        double r = x[i] + kd * NEG_LN2_HI_N + kd * NEG_LN2_LO_N;
        uint64_t idx = 2 * (ki % EXP_N);
        double tail = as_double(EXP_TABLE[idx]);
        double scale = as_double(EXP_TABLE[idx + 1] + (ki << (52 - 7)));
        double r2 = r * r;
        double tmp = tail + r + r2 * (C2 + r * C3) + r2 * r2 * (C4 + r * C5);
        out[i] = scale + scale * tmp;
    }
}

static void exp_in_mode(int mode, const double *x, double *out, Py_ssize_t n);

static inline void exp_some(const double *x, double *out, Py_ssize_t n) { exp_in_mode(exp_mode, x, out, n); }

/* Whether x[0..n) are all in the main range: 2^-54 <= |x| < 512 as comparisons of doubles (a NaN fails both),
 * four at a time into 64-bit masks (an int's worth of answer per element made the compiler narrow every
 * mask: most of this loop's time went to shuffles). */
typedef double v4d __attribute__((vector_size(32)));
typedef int64_t v4i __attribute__((vector_size(32)));

AVX2_CODE
static int all_in_main_range(const double *x, Py_ssize_t n) {
    Py_ssize_t i = 0;
    v4i inside = {-1, -1, -1, -1};
    const v4d sign = {-0.0, -0.0, -0.0, -0.0}, low = {0x1p-54, 0x1p-54, 0x1p-54, 0x1p-54},
              high = {512.0, 512.0, 512.0, 512.0};
    for (; i + 4 <= n; i += 4) {
        v4d v;
        memcpy(&v, x + i, sizeof v);
        v4i bits;
        memcpy(&bits, &v, sizeof bits);
        v4i magnitude_bits = bits & ~(v4i)sign;
        v4d a;
        memcpy(&a, &magnitude_bits, sizeof a);
        inside &= (a >= low) & (a < high);
    }
    int ok = (inside[0] & inside[1] & inside[2] & inside[3]) != 0;
    for (; i < n; i++) ok &= in_main_range(x[i]);
    return ok;
}

/* An element outside the main range (the softmax's exp(0) at its greatest quality, every step) sends its block
 * of EXP_BLOCK to the library one element at a time, not the whole array. */
#define EXP_BLOCK 16

void exp_array(const double *x, double *out, Py_ssize_t n) {
    if (exp_mode != 0 && all_in_main_range(x, n)) {
        exp_some(x, out, n);
        return;
    }
    for (Py_ssize_t b = 0; b < n; b += EXP_BLOCK) {
        Py_ssize_t m = n - b < EXP_BLOCK ? n - b : EXP_BLOCK;
        if (exp_mode != 0 && all_in_main_range(x + b, m)) {
            exp_some(x + b, out + b, m);
            continue;
        }
        for (Py_ssize_t i = b; i < b + m; i++) { /* one at a time: out may be x */
            double xi = x[i];
            if (exp_mode != 0 && in_main_range(xi))
                exp_some(&xi, &out[i], 1);
            else
                out[i] = exp(xi);
        }
    }
}

static void exp_in_mode(int mode, const double *x, double *out, Py_ssize_t n) {
    if (mode == 2)
        exp_fused(x, out, n);
    else
        exp_plain(x, out, n);
}

/* Compare the forms this CPU can run with the C library on arguments across the main range, fused first, and
 * keep the first that agrees. */
int exp_init(void) {
    enum { COUNT = 6000 };
    static double x[COUNT], mine[COUNT];
    uint64_t state = 0x9e3779b97f4a7c15ull;
    for (int i = 0; i < COUNT; i++) {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        double u = (double)(state >> 11) * 0x1p-53;
        /* a third over the whole range, a third where the networks' arguments lie, a third small */
        x[i] = i % 3 == 0 ? u * 1020.0 - 510.0 : i % 3 == 1 ? u * 80.0 - 60.0 : (u - 0.5) * 0x1p-20;
    }
    int modes[2], n_modes = 0;
    if (cpu_has_fma()) modes[n_modes++] = 2; /* (a C library fuses its exp only on a CPU with FMA) */
    modes[n_modes++] = 1;
    for (int k = 0; k < n_modes; k++) {
        /* odd lengths and offsets too: the vector loops' remainders are checked as well as their bodies */
        exp_in_mode(modes[k], x, mine, COUNT - 3);
        exp_in_mode(modes[k], x + COUNT - 3, mine + COUNT - 3, 3);
        int same = 1;
        for (int i = 0; i < COUNT && same; i++) same = as_bits(mine[i]) == as_bits(exp(x[i]));
        if (same) {
            exp_mode = modes[k];
            return exp_mode;
        }
    }
    exp_mode = 0;
    return exp_mode;
}
