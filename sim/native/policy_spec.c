/* A policy spec (sim/native/policies.py) into a Policy for one call: its kind, then its fields by name. The
 * arrays are the policy's own, held (not copied) while the call runs. */
#include "face.h"

int softmax_rows_ok = 0;

void release_policy(HeldPolicy *hp) {
    for (int k = 0; k < hp->n_views; k++) PyBuffer_Release(&hp->views[k]);
    hp->n_views = 0;
    PyMem_Free(hp->p.rows);
    hp->p.rows = NULL;
}

/* spec.name, a float array of `count` items of `itemsize` bytes, held in hp. */
static int hold(HeldPolicy *hp, PyObject *spec, const char *name, Py_ssize_t itemsize, Py_ssize_t count,
                int writable, void **out) {
    PyObject *a = field(spec, "policy", name);
    if (!a) return -1;
    int bad = get_buffer(a, &hp->views[hp->n_views], name, 'f', itemsize, count, writable);
    Py_DECREF(a);
    if (bad) return -1;
    *out = hp->views[hp->n_views].buf;
    hp->n_views++;
    return 0;
}

static bitgen_t *field_bitgen(PyObject *spec) {
    PyObject *cap = field(spec, "policy", "rng");
    if (!cap) return NULL;
    bitgen_t *b = as_bitgen(cap);
    Py_DECREF(cap); /* the spec holds the capsule, and the policy its generator, for the call */
    return b;
}

static int field_hidden(PyObject *spec, int *hidden) {
    int64_t h;
    if (field_int64(spec, "policy", "hidden", &h) < 0) return -1;
    if (h < 1 || h > 1024) {
        PyErr_SetString(PyExc_ValueError, "policy: hidden must be 1 to 1024");
        return -1;
    }
    *hidden = (int)h;
    return 0;
}

/* Whether the rule-based navigator with this exponent may take sectors.c's shortcut (the answer of the check
 * for the last exponent asked about is kept: a run asks about the same one every episode). */
int sector_shortcut(EngineObject *self, double exponent) {
    if (!(exponent == self->checked_exponent)) {
        self->checked_exponent = exponent;
        self->exponent_elementwise = sector_loops_elementwise(&self->np, exponent);
    }
    return self->exponent_elementwise;
}

int parse_policy(EngineObject *self, PyObject *spec, HeldPolicy *hp) {
    memset(hp, 0, sizeof(*hp));
    Policy *p = &hp->p;
    p->np = &self->np;
    p->fused = self->fused;
    p->plain = self->plain;
    p->n_sectors = self->g.n_sectors;
    p->sector_lo = self->g.sector_lo;
    p->sector_hi = self->g.sector_hi;
    int64_t kind;
    if (field_int64(spec, "policy", "kind", &kind) < 0) return -1;
    void *ptr;
    switch (kind) {
    case POLICY_MLP:
        if (field_hidden(spec, &p->hidden) < 0) return -1;
        if (hold(hp, spec, "packed", 4, 4 * p->hidden + 2, 0, &ptr) < 0) goto fail;
        p->packed = ptr;
        if (hold(hp, spec, "work", 4, (Py_ssize_t)(p->hidden + 3) * N_PATHS, 1, &ptr) < 0) goto fail;
        p->work = ptr;
        break;
    case POLICY_RULE_BASED:
        if (field_double(spec, "policy", "direct_exponent", &p->direct_exponent) < 0 ||
            field_double(spec, "policy", "safe_min_m", &p->safe_min_m) < 0 ||
            field_double(spec, "policy", "safe_full_m", &p->safe_full_m) < 0)
            return -1;
        p->sector_loops_ok = sector_shortcut(self, p->direct_exponent);
        break;
    case POLICY_UNIFORM:
        if (!(p->rng = field_bitgen(spec))) return -1;
        p->rng_inline = self->pcg64_next_double && (void *)p->rng->next_double == self->pcg64_next_double;
        break;
    case POLICY_GOAL_SEEKING:
        break;
    case POLICY_SOFTMAX_MLP:
        if (field_hidden(spec, &p->hidden) < 0 || field_double(spec, "policy", "inv_scale", &p->inv_scale) < 0 ||
            field_double(spec, "policy", "temperature", &p->temperature) < 0 ||
            field_double(spec, "policy", "trace_decay", &p->trace_decay) < 0)
            return -1;
        if (hold(hp, spec, "params", 8, 4 * p->hidden + 1, 0, &ptr) < 0) goto fail;
        p->params = ptr;
        if (hold(hp, spec, "hidden_buffer", 8, (Py_ssize_t)N_PATHS * p->hidden, 1, &ptr) < 0) goto fail;
        p->hidden_buf = ptr;
        if (hold(hp, spec, "qualities", 8, N_PATHS, 1, &ptr) < 0) goto fail;
        p->q = ptr;
        if (hold(hp, spec, "trace", 8, 4 * p->hidden + 1, 1, &ptr) < 0) goto fail;
        p->trace = ptr;
        if (!(p->rng = field_bitgen(spec))) goto fail;
        if (softmax_rows_ok) { /* zeroed: the padding rows are read, never written */
            p->rows = PyMem_Calloc((size_t)softmax_rows_size(p->hidden), sizeof(double));
            if (!p->rows) {
                PyErr_NoMemory();
                goto fail;
            }
        }
        break;
    default:
        PyErr_Format(PyExc_ValueError, "policy: unknown kind %lld", (long long)kind);
        return -1;
    }
    p->kind = (enum PolicyKind)kind;
    return 0;
fail:
    release_policy(hp);
    return -1;
}
