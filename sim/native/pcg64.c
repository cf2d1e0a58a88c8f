/* The random driver's 360 draws a step without 360 calls through the bit generator: numpy's PCG64 inline.
 *
 * learners.algorithms.random_driver.RandomPolicy fills its qualities with Generator.random(out=q), which calls the bit
 * generator's next_double once per element: for PCG64, one step of its 128-bit LCG (state = state * M + inc),
 * the XSL-RR output of the new state, and (out >> 11) * 2^-53. An indirect call per draw is most of the random
 * driver's policy; here the same arithmetic runs in a loop, on two interleaved streams (the LCG jumped ahead
 * two steps at a time, exact in 128-bit arithmetic), and the argmax is taken on the 53-bit integers, which the
 * conversion to double maps in order and exactly.
 *
 * Where numpy keeps the state is an implementation detail (numpy/random/src/pcg64/pcg64.h: bitgen_t.state ->
 * pcg64_state {pcg64_random_t *pcg_state; int has_uint32; uint32_t uinteger}, pcg_state -> {pcg128_t state,
 * inc}), so it is checked, not assumed: pcg64_probe drives a PCG64 both ways when an Engine is made and
 * compares every draw and the state left behind. A generator is drawn inline only when that check passed and
 * its next_double is the very function the probe's was (another bit generator, or a PCG64 of another numpy,
 * goes through its own next_double, one call per draw). next_double never touches the buffered 32-bit draw (has_uint32,
 * uinteger), and neither does this.
 */
#include "engine.h"

#include <string.h>

typedef unsigned __int128 u128;

typedef struct {
    void *pcg_state; /* -> {u128 state, inc}, read and written with memcpy (its alignment is numpy's) */
    int has_uint32;
    uint32_t uinteger;
} Pcg64State;

#define PCG_MULT ((((u128)2549297995355413924ULL) << 64) | 4865540595714422341ULL)

static inline uint64_t xsl_rr(u128 s) {
    uint64_t value = (uint64_t)(s >> 64) ^ (uint64_t)s;
    unsigned rot = (unsigned)(s >> 122);
    return (value >> rot) | (value << ((-rot) & 63u));
}

static void load(const bitgen_t *b, u128 *state, u128 *inc) {
    const char *p = ((const Pcg64State *)b->state)->pcg_state;
    memcpy(state, p, sizeof *state);
    memcpy(inc, p + sizeof(u128), sizeof *inc);
}

static void store_state(bitgen_t *b, u128 state) { memcpy(((Pcg64State *)b->state)->pcg_state, &state, sizeof state); }

/* The N_PATHS draws as 53-bit integers (next_double is draw * 2^-53), from `*state` on, leaving in `*state` the
 * state after the last: draw k is the output of the state after k + 1 steps. Two streams, one making the even
 * draws and one the odd, each jumping two steps at a time, so that one's multiplication overlaps the other's
 * (more streams measured no faster: the multiplications' throughput, not their latency, is then the limit). */
_Static_assert(N_PATHS % 2 == 0, "the draws are made two at a time");
static void draws53(u128 *state, u128 inc, uint64_t *out) {
    const u128 m2 = PCG_MULT * PCG_MULT, inc2 = inc * (1 + PCG_MULT); /* two steps: s M^2 + inc (1 + M) */
    u128 even = *state * PCG_MULT + inc, odd = even * PCG_MULT + inc, last = odd;
    for (int k = 0; k < N_PATHS; k += 2) {
        last = odd; /* the state after draw k + 1 */
        out[k] = xsl_rr(even) >> 11;
        out[k + 1] = xsl_rr(odd) >> 11;
        even = even * m2 + inc2;
        odd = odd * m2 + inc2;
    }
    *state = last;
}

/* np.argmax of the doubles draw * 2^-53: the first greatest draw (the conversion is exact and in order). */
static int argmax_u64(const uint64_t *d) {
    int best = 0;
    uint64_t m = d[0];
    for (int i = 1; i < N_PATHS; i++) {
        if (d[i] > m) {
            m = d[i];
            best = i;
        }
    }
    return best;
}

int pcg64_choose_uniform(bitgen_t *b, double *quality, double *qualities) {
    u128 state, inc;
    uint64_t d[N_PATHS];
    load(b, &state, &inc);
    draws53(&state, inc, d);
    store_state(b, state);
    if (qualities)
        for (int i = 0; i < N_PATHS; i++) qualities[i] = (double)d[i] * (1.0 / 9007199254740992.0);
    int i = argmax_u64(d);
    *quality = (double)d[i] * (1.0 / 9007199254740992.0);
    return i;
}

/* Whether `probe` (a PCG64, seeded by the caller) draws inline exactly as through its next_double: three
 * rounds of N_PATHS draws both ways on the same state, every draw and the state after compared, and the
 * buffered 32-bit draw left alone. */
int pcg64_probe(bitgen_t *probe) {
    if (!probe || !probe->state || !probe->next_double) return 0;
    Pcg64State *st = probe->state;
    if (!st->pcg_state) return 0;
    int has_uint32 = st->has_uint32;
    uint32_t uinteger = st->uinteger;
    for (int round = 0; round < 3; round++) {
        u128 start, inc, inline_state, after, inc_after;
        uint64_t d[N_PATHS];
        load(probe, &start, &inc);
        inline_state = start;
        draws53(&inline_state, inc, d);
        for (int i = 0; i < N_PATHS; i++)
            if (probe->next_double(probe->state) != (double)d[i] * (1.0 / 9007199254740992.0)) return 0;
        load(probe, &after, &inc_after);
        if (after != inline_state || inc_after != inc) return 0;
        if (st->has_uint32 != has_uint32 || st->uinteger != uinteger) return 0;
    }
    return 1;
}
