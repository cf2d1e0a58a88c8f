/* sim.native._engine: the CPython face of the native episode engine (sim/native/__init__.py drives it).
 *
 * An Engine holds one Simulator's fixed world (geometry, robot, navigation constants, the Chipmunk space and
 * its static shapes) and the functions it calls: Chipmunk's, reached through pymunk's compiled library;
 * numpy's ufunc loops for exp, cos and power, found in the ufunc objects themselves; CPython's math.hypot.
 * Arrays cross as buffers (numpy arrays from the Python side), pointers as integers.
 */
#include "engine.h"

#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/ndarraytypes.h>
#include <numpy/ufuncobject.h>

typedef struct {
    PyObject_HEAD
    Geometry g;
    Robot r;
    Physics phys;
    Chipmunk cp;
    NumpyLoops np;
    void *parts[4 + 4096];
    PyObject *hypot;
    int fused;
    void *pcg64_next_double; /* the next_double of numpy's PCG64 when pcg64_probe passed, else NULL */
    double checked_exponent; /* the last direct_exponent sector_loops_elementwise was asked about, and its answer */
    int exponent_elementwise;
} EngineObject;

/* ---- small helpers ---------------------------------------------------------------------------------- */

static int get_buffer(PyObject *obj, Py_buffer *view, const char *what, char kind, Py_ssize_t itemsize,
                      Py_ssize_t count, int writable) {
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, view, flags) < 0) return -1;
    const char *fmt = view->format ? view->format : "B";
    if (fmt[0] == '<' || fmt[0] == '=' || fmt[0] == '@') fmt++;
    int ok = view->itemsize == itemsize && (count < 0 || view->len == count * itemsize);
    if (ok) {
        if (kind == 'f') ok = fmt[0] == (itemsize == 4 ? 'f' : 'd');
        else if (kind == 'i') ok = fmt[0] == 'l' || fmt[0] == 'q' || (itemsize == 2 && fmt[0] == 'h');
        else if (kind == 'b') ok = fmt[0] == '?' || fmt[0] == 'B';
    }
    if (!ok) {
        PyErr_Format(PyExc_ValueError, "%s: expected a C-contiguous buffer of %zd items of %zd bytes ('%c'), got %zd bytes",
                     what, count, itemsize, kind, view->len);
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

static int as_pointer(PyObject *obj, void **out) {
    *out = PyLong_AsVoidPtr(obj);
    return (*out == NULL && PyErr_Occurred()) ? -1 : 0;
}

static bitgen_t *as_bitgen(PyObject *capsule) {
    bitgen_t *b = PyCapsule_GetPointer(capsule, "BitGenerator");
    if (!b && !PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "not a numpy BitGenerator capsule");
    return b;
}

/* The inner loop ufunc `obj` uses for the given operand types (numpy's NPY_TYPES codes). */
static int find_loop(PyObject *obj, const char *types, Loop *out) {
    if (strcmp(Py_TYPE(obj)->tp_name, "numpy.ufunc") != 0) {
        PyErr_SetString(PyExc_TypeError, "expected a numpy ufunc");
        return -1;
    }
    PyUFuncObject *u = (PyUFuncObject *)obj;
    for (int k = 0; k < u->ntypes; k++) {
        if (memcmp(u->types + (Py_ssize_t)k * u->nargs, types, (size_t)u->nargs) == 0) {
            out->fn = (UfuncLoop)u->functions[k];
            out->data = u->data ? u->data[k] : NULL;
            if (out->fn) return 0;
        }
    }
    PyErr_Format(PyExc_RuntimeError, "numpy ufunc %s has no loop for the types wanted", u->name);
    return -1;
}

static int tuple_of_ints(PyObject *seq, int *out, int max, int *n, const char *what) {
    PyObject *fast = PySequence_Fast(seq, what);
    if (!fast) return -1;
    Py_ssize_t len = PySequence_Fast_GET_SIZE(fast);
    if (len > max) {
        Py_DECREF(fast);
        PyErr_Format(PyExc_ValueError, "%s: at most %d entries", what, max);
        return -1;
    }
    for (Py_ssize_t k = 0; k < len; k++) {
        long v = PyLong_AsLong(PySequence_Fast_GET_ITEM(fast, k));
        if (v == -1 && PyErr_Occurred()) {
            Py_DECREF(fast);
            return -1;
        }
        out[k] = (int)v;
    }
    *n = (int)len;
    Py_DECREF(fast);
    return 0;
}

/* ---- Engine(...) ------------------------------------------------------------------------------------ */

static void engine_dealloc(EngineObject *self) {
    PyMem_Free(self->g.circles);
    PyMem_Free(self->g.squares);
    Py_XDECREF(self->hypot);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static int copy_rows(PyObject *obj, Py_ssize_t columns, double **out, Py_ssize_t *rows, const char *what) {
    Py_buffer v;
    if (get_buffer(obj, &v, what, 'f', 8, -1, 0) < 0) return -1;
    Py_ssize_t n = v.len / 8;
    if (n % columns) {
        PyBuffer_Release(&v);
        PyErr_Format(PyExc_ValueError, "%s: expected rows of %zd numbers", what, columns);
        return -1;
    }
    *rows = n / columns;
    *out = PyMem_Malloc(v.len ? (size_t)v.len : 1);
    if (!*out) {
        PyBuffer_Release(&v);
        PyErr_NoMemory();
        return -1;
    }
    memcpy(*out, v.buf, (size_t)v.len);
    PyBuffer_Release(&v);
    return 0;
}

/* Engine(circles, squares, width, height, ring, range_m, path_sonar, robot, front, left, right,
 *        space, parts, chipmunk, exp, cos, power, hypot, pcg64)
 * robot: (dt, max_speed, max_turn, half_axle, accel_step, decel_step, turn_time_s, forward_cone_rad,
 *         full_speed_quality, map_speed, stop, half_over_decel, release, turn, recovery_max_steps, reach, turn_sweep,
 *         substep_travel_m, max_substeps, contact_check_m, dest_x, dest_y, goal_radius, max_steps,
 *         sonar_gain, actuator_gain, odometry_gain, odometry_accumulates, relative, uniform)
 * chipmunk: the addresses of cpSpaceStep, cpBodyGetAngle, cpBodySetVelocity, cpBodySetAngularVelocity,
 *           cpBodyGetPosition, cpShapesCollide, cpSpaceShapeQuery, cpShapeGetCollisionType
 * pcg64: the capsule of a seeded numpy PCG64 (kept alive by the caller), the probe of pcg64.c */
static int engine_init(EngineObject *self, PyObject *args, PyObject *kwds) {
    PyObject *circles, *squares, *ring, *path_sonar, *robot, *front, *left, *right, *space, *parts, *chipmunk;
    PyObject *np_exp, *np_cos, *np_power, *hypot, *pcg64;
    double width, height, range_m;
    if (!PyArg_ParseTuple(args, "OOddOdOOOOOOOOOOOOO", &circles, &squares, &width, &height, &ring, &range_m,
                          &path_sonar, &robot, &front, &left, &right, &space, &parts, &chipmunk, &np_exp,
                          &np_cos, &np_power, &hypot, &pcg64))
        return -1;
    Geometry *g = &self->g;
    if (copy_rows(circles, 3, &g->circles, &g->n_circles, "circles") < 0) return -1;
    if (copy_rows(squares, 4, &g->squares, &g->n_squares, "squares") < 0) return -1;
    g->width = width;
    g->height = height;
    g->range_m = range_m;
    Py_buffer v;
    if (get_buffer(ring, &v, "ring", 'f', 8, -1, 0) < 0) return -1;
    Py_ssize_t n = v.len / 8 / 6;
    if (v.len != n * 6 * 8 || n < 1 || n > MAX_SONARS) {
        PyBuffer_Release(&v);
        PyErr_SetString(PyExc_ValueError, "ring: expected a (6, n_sonars) float64 array, 1 to 64 sonars");
        return -1;
    }
    g->n_sonars = (int)n;
    for (int row = 0; row < 6; row++)
        for (int i = 0; i < n; i++) g->ring[row][i] = ((double *)v.buf)[row * n + i];
    PyBuffer_Release(&v);
    if (get_buffer(path_sonar, &v, "path_sonar", 'i', 8, N_PATHS, 0) < 0) return -1;
    memcpy(g->path_sonar, v.buf, sizeof(g->path_sonar));
    PyBuffer_Release(&v);
    for (int i = 0; i < N_PATHS; i++) {
        if (g->path_sonar[i] < 0 || g->path_sonar[i] >= n) {
            PyErr_SetString(PyExc_ValueError, "path_sonar: a sonar index out of range");
            return -1;
        }
    }
    g->n_sectors = 0;
    for (int i = 0; i < N_PATHS; i++) {
        if (i == 0 || g->path_sonar[i] != g->path_sonar[i - 1]) g->sector_lo[g->n_sectors++] = (int16_t)i;
        g->sector_hi[g->n_sectors - 1] = (int16_t)i;
    }

    Robot *r = &self->r;
    if (!PyArg_ParseTuple(robot, "ddddddddddddddLdddLddddLdddiii", &r->dt, &r->max_speed, &r->max_turn, &r->half_axle,
                          &r->accel_step, &r->decel_step, &r->turn_time_s, &r->forward_cone_rad,
                          &r->full_speed_quality, &r->map_speed, &r->stop, &r->half_over_decel, &r->release, &r->turn,
                          &r->recovery_max_steps, &r->reach, &r->turn_sweep, &r->substep_travel_m,
                          &r->max_substeps, &r->contact_check_m, &r->dest_x, &r->dest_y, &r->goal_radius,
                          &r->max_steps, &r->sonar_gain, &r->actuator_gain, &r->odometry_gain,
                          &r->odometry_accumulates, &r->relative, &r->uniform))
        return -1;
    if (tuple_of_ints(front, r->front, MAX_SONARS, &r->n_front, "front") < 0) return -1;
    if (tuple_of_ints(left, r->left, MAX_SONARS, &r->n_left, "left") < 0) return -1;
    if (tuple_of_ints(right, r->right, MAX_SONARS, &r->n_right, "right") < 0) return -1;
    if (r->n_front < 1) {
        PyErr_SetString(PyExc_ValueError, "front: at least one sonar");
        return -1;
    }

    void *fns[8];
    if (!PyArg_ParseTuple(chipmunk, "OOOOOOOO", &fns[0], &fns[1], &fns[2], &fns[3], &fns[4], &fns[5], &fns[6],
                          &fns[7]))
        return -1;
    for (int k = 0; k < 8; k++)
        if (as_pointer((PyObject *)fns[k], &fns[k]) < 0) return -1;
    self->cp.space_step = (void (*)(void *, double))fns[0];
    self->cp.body_get_angle = (double (*)(void *))fns[1];
    self->cp.body_set_velocity = (void (*)(void *, cpVect))fns[2];
    self->cp.body_set_angular_velocity = (void (*)(void *, double))fns[3];
    self->cp.body_get_position = (cpVect (*)(void *))fns[4];
    self->cp.shapes_collide = (cpContactPointSet (*)(void *, void *))fns[5];
    self->cp.space_shape_query = (unsigned char (*)(void *, void *, cpShapeQueryFunc, void *))fns[6];
    self->cp.shape_get_collision_type = (uintptr_t (*)(void *))fns[7];

    PyObject *fast = PySequence_Fast(parts, "parts");
    if (!fast) return -1;
    Py_ssize_t n_parts = PySequence_Fast_GET_SIZE(fast);
    if (n_parts != 4 + g->n_circles + g->n_squares || n_parts > 4 + 4096) {
        Py_DECREF(fast);
        PyErr_SetString(PyExc_ValueError, "parts: one shape per wall, circle and square");
        return -1;
    }
    for (Py_ssize_t k = 0; k < n_parts; k++) {
        if (as_pointer(PySequence_Fast_GET_ITEM(fast, k), &self->parts[k]) < 0) {
            Py_DECREF(fast);
            return -1;
        }
    }
    Py_DECREF(fast);
    self->phys.cp = &self->cp;
    self->phys.parts = self->parts;
    if (as_pointer(space, &self->phys.space) < 0) return -1;

    const char f32[2] = {NPY_FLOAT, NPY_FLOAT}, f64[2] = {NPY_DOUBLE, NPY_DOUBLE};
    const char pow64[3] = {NPY_DOUBLE, NPY_DOUBLE, NPY_DOUBLE};
    if (find_loop(np_exp, f32, &self->np.exp_f32) < 0 || find_loop(np_exp, f64, &self->np.exp_f64) < 0 ||
        find_loop(np_cos, f64, &self->np.cos_f64) < 0 || find_loop(np_power, pow64, &self->np.power_f64) < 0)
        return -1;
    Py_INCREF(hypot);
    Py_XSETREF(self->hypot, hypot);
    self->fused = cpu_has_fma();
    bitgen_t *probe = as_bitgen(pcg64);
    if (!probe) return -1;
    self->pcg64_next_double = pcg64_probe(probe) ? (void *)probe->next_double : NULL;
    self->checked_exponent = NAN;
    return 0;
}

/* ---- policies from Python tuples ------------------------------------------------------------------- */

static int softmax_rows_ok = 0; /* softmax_by_rows_available(), set when the module loads */

typedef struct {
    Policy p;
    Py_buffer views[5];
    int n_views;
} HeldPolicy;

static void release_policy(HeldPolicy *hp) {
    for (int k = 0; k < hp->n_views; k++) PyBuffer_Release(&hp->views[k]);
    hp->n_views = 0;
    PyMem_Free(hp->p.rows);
    hp->p.rows = NULL;
}

static int hold(HeldPolicy *hp, PyObject *obj, const char *what, Py_ssize_t itemsize, Py_ssize_t count,
                int writable, void **out) {
    if (get_buffer(obj, &hp->views[hp->n_views], what, 'f', itemsize, count, writable) < 0) return -1;
    *out = hp->views[hp->n_views].buf;
    hp->n_views++;
    return 0;
}

/* Whether the rule-based navigator with this exponent may take sectors.c's shortcut (the answer of the check
 * for the last exponent asked about is kept: a run asks about the same one every episode). */
static int sector_shortcut(EngineObject *self, double exponent) {
    if (!(exponent == self->checked_exponent)) {
        self->checked_exponent = exponent;
        self->exponent_elementwise = sector_loops_elementwise(&self->np, exponent);
    }
    return self->exponent_elementwise;
}

/* (0, hidden, packed f32, work f32) | (1, direct_exponent, safe_min_m, safe_full_m) | (2, bitgen capsule)
 * | (3,) | (4, hidden, params f64, hidden f64, q f64, trace f64, inv_scale, temperature, decay, capsule) */
static int parse_policy(EngineObject *self, PyObject *spec, HeldPolicy *hp) {
    memset(hp, 0, sizeof(*hp));
    Policy *p = &hp->p;
    p->np = &self->np;
    p->fused = self->fused;
    p->n_sectors = self->g.n_sectors;
    p->sector_lo = self->g.sector_lo;
    p->sector_hi = self->g.sector_hi;
    if (!PyTuple_Check(spec) || PyTuple_GET_SIZE(spec) < 1) {
        PyErr_SetString(PyExc_TypeError, "policy: expected a tuple (kind, ...)");
        return -1;
    }
    long kind = PyLong_AsLong(PyTuple_GET_ITEM(spec, 0));
    if (kind == -1 && PyErr_Occurred()) return -1;
    PyObject *a, *b, *c, *d, *cap;
    int h;
    long ignored;
    void *ptr;
    switch (kind) {
    case POLICY_MLP:
        if (!PyArg_ParseTuple(spec, "liOO", &ignored, &h, &a, &b)) return -1;
        if (h < 1 || h > 1024) break;
        p->hidden = h;
        if (hold(hp, a, "packed", 4, 4 * h + 2, 0, &ptr) < 0) goto fail;
        p->packed = ptr;
        if (hold(hp, b, "work", 4, (Py_ssize_t)(h + 3) * N_PATHS, 1, &ptr) < 0) goto fail;
        p->work = ptr;
        break;
    case POLICY_RULE_BASED:
        if (!PyArg_ParseTuple(spec, "lddd", &ignored, &p->direct_exponent, &p->safe_min_m, &p->safe_full_m)) return -1;
        p->sector_loops_ok = sector_shortcut(self, p->direct_exponent);
        break;
    case POLICY_UNIFORM:
        if (!PyArg_ParseTuple(spec, "lO", &ignored, &cap)) return -1;
        if (!(p->rng = as_bitgen(cap))) return -1;
        p->rng_inline = self->pcg64_next_double && (void *)p->rng->next_double == self->pcg64_next_double;
        break;
    case POLICY_GOAL_SEEKING:
        break;
    case POLICY_SOFTMAX_MLP:
        if (!PyArg_ParseTuple(spec, "liOOOOdddO", &ignored, &h, &a, &b, &c, &d, &p->inv_scale, &p->temperature,
                              &p->trace_decay, &cap))
            return -1;
        if (h < 1 || h > 1024) break;
        p->hidden = h;
        if (hold(hp, a, "params", 8, 4 * h + 1, 0, &ptr) < 0) goto fail;
        p->params = ptr;
        if (hold(hp, b, "hidden", 8, (Py_ssize_t)N_PATHS * h, 1, &ptr) < 0) goto fail;
        p->hidden_buf = ptr;
        if (hold(hp, c, "q", 8, N_PATHS, 1, &ptr) < 0) goto fail;
        p->q = ptr;
        if (hold(hp, d, "trace", 8, 4 * h + 1, 1, &ptr) < 0) goto fail;
        p->trace = ptr;
        if (!(p->rng = as_bitgen(cap))) goto fail;
        if (softmax_rows_ok) { /* zeroed: the padding rows are read, never written */
            p->rows = PyMem_Calloc((size_t)softmax_rows_size(h), sizeof(double));
            if (!p->rows) {
                PyErr_NoMemory();
                goto fail;
            }
        }
        break;
    default:
        PyErr_Format(PyExc_ValueError, "policy: unknown kind %ld", kind);
        return -1;
    }
    if ((kind == POLICY_MLP || kind == POLICY_SOFTMAX_MLP) && p->hidden == 0) {
        PyErr_SetString(PyExc_ValueError, "policy: hidden must be 1 to 1024");
        goto fail;
    }
    p->kind = (enum PolicyKind)kind;
    return 0;
fail:
    release_policy(hp);
    return -1;
}

/* ---- Engine.run ------------------------------------------------------------------------------------- */

/* run(policy, noise_rng, noise, x, y, heading, body, shape, recording or None, plain=0) ->
 *     (steps, recovery_steps, contact_steps, collision_steps, path_length, reached,
 *      x, y, heading, estimate x, y, heading, drive speed); plain: none of the shortcuts (Policy.plain) */
static PyObject *engine_run(EngineObject *self, PyObject *args) {
    PyObject *spec, *capsule, *body, *shape, *recording;
    double noise;
    Pose start;
    int plain = 0;
    if (!PyArg_ParseTuple(args, "OOddddOOO|p", &spec, &capsule, &noise, &start.x, &start.y, &start.heading, &body,
                          &shape, &recording, &plain))
        return NULL;
    bitgen_t *rng = as_bitgen(capsule);
    if (!rng) return NULL;
    Physics phys = self->phys;
    if (as_pointer(body, &phys.body) < 0 || as_pointer(shape, &phys.shape) < 0) return NULL;
    HeldPolicy hp;
    if (parse_policy(self, spec, &hp) < 0) return NULL;
    hp.p.plain = plain;

    Recording rec, *recp = NULL;
    Py_buffer views[8];
    int n_views = 0;
    PyObject *result = NULL;
    if (recording != Py_None) {
        PyObject *bufs[8];
        if (!PyArg_ParseTuple(recording, "OOOOOOOO", &bufs[0], &bufs[1], &bufs[2], &bufs[3], &bufs[4], &bufs[5],
                              &bufs[6], &bufs[7]))
            goto done;
        Py_ssize_t t = self->r.max_steps;
        struct { const char *what; char kind; Py_ssize_t size, count; } want[8] = {
            {"true_pose", 'f', 8, (t + 1) * 3}, {"estimated_pose", 'f', 8, (t + 1) * 3},
            {"sonar", 'f', 8, t * self->g.n_sonars}, {"quality", 'f', 4, t * N_PATHS},
            {"path", 'i', 2, t}, {"speed", 'f', 8, t}, {"recovering", 'b', 1, t}, {"contact", 'b', 1, t}};
        for (int k = 0; k < 8; k++) {
            if (get_buffer(bufs[k], &views[k], want[k].what, want[k].kind, want[k].size, want[k].count, 1) < 0) goto done;
            n_views++;
        }
        rec.true_pose = views[0].buf;
        rec.est_pose = views[1].buf;
        rec.sonar = views[2].buf;
        rec.quality = views[3].buf;
        rec.path = views[4].buf;
        rec.speed = views[5].buf;
        rec.recovering = views[6].buf;
        rec.contact = views[7].buf;
        recp = &rec;
    }
    EpisodeOutcome out;
    if (run_episode(&self->g, &self->r, &phys, &hp.p, rng, noise, start, recp, self->hypot, &out) < 0) goto done;
    result = Py_BuildValue("(LLLLdNddddddd)", (long long)out.steps, (long long)out.recovery_steps,
                           (long long)out.contact_steps, (long long)out.collision_steps, out.path_length,
                           PyBool_FromLong(out.reached), out.end.x, out.end.y, out.end.heading, out.estimate.x,
                           out.estimate.y, out.estimate.heading, out.drive_v);
done:
    for (int k = 0; k < n_views; k++) PyBuffer_Release(&views[k]);
    release_policy(&hp);
    return result;
}

/* ---- the parts, for the tests that pin each to the reference --------------------------------------- */

static PyObject *engine_sonar(EngineObject *self, PyObject *args) {
    double x, y, h, out[MAX_SONARS];
    if (!PyArg_ParseTuple(args, "ddd", &x, &y, &h)) return NULL;
    sonar_read(&self->g, x, y, h, out);
    PyObject *list = PyList_New(self->g.n_sonars);
    for (int i = 0; list && i < self->g.n_sonars; i++) PyList_SET_ITEM(list, i, PyFloat_FromDouble(out[i]));
    return list;
}

static PyObject *engine_clearance(EngineObject *self, PyObject *args) {
    double x, y;
    if (!PyArg_ParseTuple(args, "dd", &x, &y)) return NULL;
    return PyFloat_FromDouble(clearance_at(&self->g, x, y));
}

static PyObject *engine_nearest(EngineObject *self, PyObject *args) {
    double x, y, second;
    Py_ssize_t part;
    if (!PyArg_ParseTuple(args, "dd", &x, &y)) return NULL;
    double best = nearest_parts(&self->g, x, y, &part, &second);
    return Py_BuildValue("(dnd)", best, part, second);
}

/* choose(policy, distance f64[360], heading_diff f64[360], qualities f64[360] or None, plain=0)
 *     -> (path, quality); plain: none of the shortcuts (Policy.plain) */
static PyObject *engine_choose(EngineObject *self, PyObject *args) {
    PyObject *spec, *dist, *hd, *qual;
    int plain = 0;
    if (!PyArg_ParseTuple(args, "OOOO|p", &spec, &dist, &hd, &qual, &plain)) return NULL;
    PathState st;
    st.from_bearing = 0; /* any arrays: nothing known of their shape */
    Py_buffer v;
    if (get_buffer(dist, &v, "distance", 'f', 8, N_PATHS, 0) < 0) return NULL;
    memcpy(st.distance, v.buf, sizeof(st.distance));
    PyBuffer_Release(&v);
    if (get_buffer(hd, &v, "heading_diff", 'f', 8, N_PATHS, 0) < 0) return NULL;
    memcpy(st.heading_diff, v.buf, sizeof(st.heading_diff));
    PyBuffer_Release(&v);
    Py_buffer qv;
    double *q = NULL;
    if (qual != Py_None) {
        if (get_buffer(qual, &qv, "qualities", 'f', 8, N_PATHS, 1) < 0) return NULL;
        q = qv.buf;
    }
    HeldPolicy hp;
    PyObject *result = NULL;
    if (parse_policy(self, spec, &hp) == 0) {
        hp.p.plain = plain;
        double quality;
        int i = policy_choose(&hp.p, &st, &quality, q);
        result = Py_BuildValue("(id)", i, quality);
        release_policy(&hp);
    }
    if (q) PyBuffer_Release(&qv);
    return result;
}

/* choose_at(policy, readings f64[n_sonars], x, y, heading, qualities f64[360] or None, plain=0)
 *     -> (path, quality): the state path_state makes of the readings and the estimated pose, then choose */
static PyObject *engine_choose_at(EngineObject *self, PyObject *args) {
    PyObject *spec, *readings, *qual;
    double x, y, h;
    int plain = 0;
    if (!PyArg_ParseTuple(args, "OOdddO|p", &spec, &readings, &x, &y, &h, &qual, &plain)) return NULL;
    Py_buffer rv, qv;
    if (get_buffer(readings, &rv, "readings", 'f', 8, self->g.n_sonars, 0) < 0) return NULL;
    PathState st;
    path_state(&self->g, rv.buf, x, y, h, self->r.dest_x, self->r.dest_y, &st);
    PyBuffer_Release(&rv);
    double *q = NULL;
    if (qual != Py_None) {
        if (get_buffer(qual, &qv, "qualities", 'f', 8, N_PATHS, 1) < 0) return NULL;
        q = qv.buf;
    }
    HeldPolicy hp;
    PyObject *result = NULL;
    if (parse_policy(self, spec, &hp) == 0) {
        hp.p.plain = plain;
        double quality;
        int i = policy_choose(&hp.p, &st, &quality, q);
        result = Py_BuildValue("(id)", i, quality);
        release_policy(&hp);
    }
    if (q) PyBuffer_Release(&qv);
    return result;
}

/* path_state(readings f64[n_sonars], x, y, heading, distance out f64[360], heading_diff out f64[360]) */
static PyObject *engine_path_state(EngineObject *self, PyObject *args) {
    PyObject *readings, *dist, *hd;
    double x, y, h;
    if (!PyArg_ParseTuple(args, "OdddOO", &readings, &x, &y, &h, &dist, &hd)) return NULL;
    Py_buffer rv, dv, hv;
    if (get_buffer(readings, &rv, "readings", 'f', 8, self->g.n_sonars, 0) < 0) return NULL;
    if (get_buffer(dist, &dv, "distance", 'f', 8, N_PATHS, 1) < 0) {
        PyBuffer_Release(&rv);
        return NULL;
    }
    if (get_buffer(hd, &hv, "heading_diff", 'f', 8, N_PATHS, 1) < 0) {
        PyBuffer_Release(&rv);
        PyBuffer_Release(&dv);
        return NULL;
    }
    PathState st;
    path_state(&self->g, rv.buf, x, y, h, self->r.dest_x, self->r.dest_y, &st);
    memcpy(dv.buf, st.distance, sizeof(st.distance));
    memcpy(hv.buf, st.heading_diff, sizeof(st.heading_diff));
    PyBuffer_Release(&rv);
    PyBuffer_Release(&dv);
    PyBuffer_Release(&hv);
    Py_RETURN_NONE;
}

/* draws_inline(bitgen capsule) -> whether the random driver draws from it inline (pcg64.c) */
static PyObject *engine_draws_inline(EngineObject *self, PyObject *capsule) {
    bitgen_t *b = as_bitgen(capsule);
    if (!b) return NULL;
    return PyBool_FromLong(self->pcg64_next_double && (void *)b->next_double == self->pcg64_next_double);
}

/* sector_shortcut(direct_exponent) -> whether the rule-based navigator may take sectors.c's shortcut */
static PyObject *engine_sector_shortcut(EngineObject *self, PyObject *arg) {
    double e = PyFloat_AsDouble(arg);
    if (e == -1.0 && PyErr_Occurred()) return NULL;
    return PyBool_FromLong(sector_shortcut(self, e));
}

static PyMethodDef engine_methods[] = {
    {"sector_shortcut", (PyCFunction)engine_sector_shortcut, METH_O, "sector_shortcut(exponent) -> bool (sectors.c)"},
    {"draws_inline", (PyCFunction)engine_draws_inline, METH_O, "draws_inline(capsule) -> bool (pcg64.c)"},
    {"run", (PyCFunction)engine_run, METH_VARARGS, "Drive one episode (see sim/native/__init__.py)."},
    {"sonar", (PyCFunction)engine_sonar, METH_VARARGS, "sonar(x, y, heading) -> the ring's readings"},
    {"clearance", (PyCFunction)engine_clearance, METH_VARARGS, "clearance(x, y) -> sim.sonar.nearest_clearance"},
    {"nearest", (PyCFunction)engine_nearest, METH_VARARGS, "nearest(x, y) -> ClearanceQuery.nearest"},
    {"choose", (PyCFunction)engine_choose, METH_VARARGS, "choose(policy, distance, heading_diff, qualities)"},
    {"choose_at", (PyCFunction)engine_choose_at, METH_VARARGS, "choose_at(policy, readings, x, y, h, qualities)"},
    {"path_state", (PyCFunction)engine_path_state, METH_VARARGS, "path_state(readings, x, y, h, distance, hd)"},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject EngineType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "sim.native." ENGINE_BUILD_NAME ".Engine",
    .tp_basicsize = sizeof(EngineObject),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "One Simulator's world for the native episode engine.",
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)engine_init,
    .tp_dealloc = (destructor)engine_dealloc,
    .tp_methods = engine_methods,
};

static PyObject *module_cpu_has_fma(PyObject *self, PyObject *unused) { return PyBool_FromLong(cpu_has_fma()); }

/* cpu_features() -> {"avx2": ..., "fma": ...}: whether this CPU can run the AVX2 build (sim/native/build.py) */
static PyObject *module_cpu_features(PyObject *self, PyObject *unused) {
    return Py_BuildValue("{s:O,s:O}", "avx2", cpu_has_avx2() ? Py_True : Py_False, "fma",
                         cpu_has_fma() ? Py_True : Py_False);
}

static const char *EXP_MODES[] = {"the C library's", "vectorised, unfused", "vectorised, fused"};
static int exp_mode_chosen = 0;

static PyObject *module_exp_mode(PyObject *self, PyObject *unused) {
    return PyUnicode_FromString(EXP_MODES[exp_mode_chosen]);
}

/* exp(x, out): exp_array over float64 buffers, for the tests that hold it to the C library's exp. */
static PyObject *module_exp(PyObject *self, PyObject *args) {
    PyObject *x, *out;
    if (!PyArg_ParseTuple(args, "OO", &x, &out)) return NULL;
    Py_buffer xv, ov;
    if (get_buffer(x, &xv, "x", 'f', 8, -1, 0) < 0) return NULL;
    if (get_buffer(out, &ov, "out", 'f', 8, xv.len / 8, 1) < 0) {
        PyBuffer_Release(&xv);
        return NULL;
    }
    exp_array(xv.buf, ov.buf, xv.len / 8);
    PyBuffer_Release(&xv);
    PyBuffer_Release(&ov);
    Py_RETURN_NONE;
}

/* sector_counts(reset) -> (answered, declined): how often sectors.c's shortcut chose, and left it to every path */
static PyObject *module_sector_counts(PyObject *self, PyObject *args) {
    int reset = 0;
    if (!PyArg_ParseTuple(args, "|p", &reset)) return NULL;
    long long answered, declined;
    sector_counts(&answered, &declined, reset);
    return Py_BuildValue("(LL)", answered, declined);
}

/* arrived(hypot, dx, dy, goal_radius) -> episode.c's arrival test, for the tests that hold it to math.hypot */
static PyObject *module_arrived(PyObject *self, PyObject *args) {
    PyObject *fn;
    double dx, dy, radius;
    if (!PyArg_ParseTuple(args, "Oddd", &fn, &dx, &dy, &radius)) return NULL;
    int r = arrived(fn, dx, dy, radius);
    if (r < 0) return NULL;
    return PyBool_FromLong(r);
}

static PyMethodDef module_methods[] = {
    {"arrived", module_arrived, METH_VARARGS, "arrived(hypot, dx, dy, goal_radius) -> bool (episode.c)"},
    {"sector_counts", module_sector_counts, METH_VARARGS, "sector_counts(reset=False) -> (answered, declined)"},
    {"cpu_has_fma", module_cpu_has_fma, METH_NOARGS, "Whether the network kernel fuses (see policies.c)."},
    {"cpu_features", module_cpu_features, METH_NOARGS, "This CPU's AVX2 and FMA (which build it can run)."},
    {"exp_mode", module_exp_mode, METH_NOARGS, "How the float64 network's exp is computed (see exp.c)."},
    {"exp", module_exp, METH_VARARGS, "exp(x, out): the C library's exp over an array (see exp.c)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef engine_module = {
    PyModuleDef_HEAD_INIT, "sim.native." ENGINE_BUILD_NAME, "The native episode engine (sim/native/).", -1,
    module_methods,
};

PyMODINIT_FUNC ENGINE_INIT(void) {
    if (PyType_Ready(&EngineType) < 0) return NULL;
    exp_mode_chosen = exp_init();
    softmax_rows_ok = softmax_by_rows_available();
    PyObject *m = PyModule_Create(&engine_module);
    if (!m) return NULL;
    Py_INCREF(&EngineType);
    if (PyModule_AddObject(m, "Engine", (PyObject *)&EngineType) < 0) {
        Py_DECREF(&EngineType);
        Py_DECREF(m);
        return NULL;
    }
    if (PyModule_AddStringConstant(m, "BUILD", ENGINE_BUILD) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
