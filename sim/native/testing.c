/* sim.native._engine.testing: the engine's parts one by one, for the tests that pin each to the reference (and
 * the benchmarks that time the engine without its shortcuts). Nothing in an episode calls these; they are
 * reached through sim/native/testing.py only. Each takes the Engine whose world it asks about first. */
#include "face.h"

int exp_mode_chosen = 0;
static const char *EXP_MODES[] = {"the C library's", "vectorised, unfused", "vectorised, fused"};

static EngineObject *as_engine(PyObject *obj) {
    if (!PyObject_TypeCheck(obj, &EngineType)) {
        PyErr_SetString(PyExc_TypeError, "expected the native engine's Engine");
        return NULL;
    }
    return (EngineObject *)obj;
}

/* sonar(engine, x, y, heading) -> the ring's readings (sim.sonar.FastSonar.read) */
static PyObject *testing_sonar(PyObject *unused, PyObject *args) {
    PyObject *e;
    double x, y, h, out[MAX_SONARS];
    if (!PyArg_ParseTuple(args, "Oddd", &e, &x, &y, &h)) return NULL;
    EngineObject *self = as_engine(e);
    if (!self) return NULL;
    sonar_read(&self->g, x, y, h, out);
    PyObject *list = PyList_New(self->g.n_sonars);
    for (int i = 0; list && i < self->g.n_sonars; i++) PyList_SET_ITEM(list, i, PyFloat_FromDouble(out[i]));
    return list;
}

/* nearest(engine, x, y) -> sim.sonar.ClearanceQuery.nearest */
static PyObject *testing_nearest(PyObject *unused, PyObject *args) {
    PyObject *e;
    double x, y, second;
    Py_ssize_t part;
    if (!PyArg_ParseTuple(args, "Odd", &e, &x, &y)) return NULL;
    EngineObject *self = as_engine(e);
    if (!self) return NULL;
    double best = nearest_parts(&self->g, x, y, &part, &second);
    return Py_BuildValue("(dnd)", best, part, second);
}

/* The state `st` of a path state (distance f64[360], heading_diff f64[360]), nothing known of its shape, or of
 * (readings f64[n_sonars], x, y, heading): path_state's at the estimated pose, as an episode makes it. */
static int read_state(EngineObject *self, PyObject *state, PathState *st) {
    if (!PyTuple_Check(state) || (PyTuple_GET_SIZE(state) != 2 && PyTuple_GET_SIZE(state) != 4)) {
        PyErr_SetString(PyExc_TypeError, "state: (distance, heading_diff) or (readings, x, y, heading)");
        return -1;
    }
    Py_buffer v;
    if (PyTuple_GET_SIZE(state) == 4) {
        PyObject *readings;
        double x, y, h;
        if (!PyArg_ParseTuple(state, "Oddd", &readings, &x, &y, &h)) return -1;
        if (get_buffer(readings, &v, "readings", 'f', 8, self->g.n_sonars, 0) < 0) return -1;
        path_state(&self->g, v.buf, x, y, h, self->r.dest_x, self->r.dest_y, st);
        PyBuffer_Release(&v);
        return 0;
    }
    st->from_bearing = 0;
    if (get_buffer(PyTuple_GET_ITEM(state, 0), &v, "distance", 'f', 8, N_PATHS, 0) < 0) return -1;
    memcpy(st->distance, v.buf, sizeof(st->distance));
    PyBuffer_Release(&v);
    if (get_buffer(PyTuple_GET_ITEM(state, 1), &v, "heading_diff", 'f', 8, N_PATHS, 0) < 0) return -1;
    memcpy(st->heading_diff, v.buf, sizeof(st->heading_diff));
    PyBuffer_Release(&v);
    return 0;
}

/* choose(engine, policy, state, qualities f64[360] or None, plain) -> (path, quality); state as read_state
 * takes it; plain: none of the shortcuts (Policy.plain) */
static PyObject *testing_choose(PyObject *unused, PyObject *args) {
    PyObject *e, *spec, *state, *qual;
    int plain = 0;
    if (!PyArg_ParseTuple(args, "OOOOp", &e, &spec, &state, &qual, &plain)) return NULL;
    EngineObject *self = as_engine(e);
    if (!self) return NULL;
    PathState st;
    if (read_state(self, state, &st) < 0) return NULL;
    Py_buffer qv;
    double *q = NULL;
    if (qual != Py_None) {
        if (get_buffer(qual, &qv, "qualities", 'f', 8, N_PATHS, 1) < 0) return NULL;
        q = qv.buf;
    }
    HeldPolicy hp;
    PyObject *result = NULL;
    if (parse_policy(self, spec, &hp) == 0) {
        hp.p.plain |= plain;
        double quality;
        int i = policy_choose(&hp.p, &st, &quality, q);
        result = Py_BuildValue("(id)", i, quality);
        release_policy(&hp);
    }
    if (q) PyBuffer_Release(&qv);
    return result;
}

/* path_state(engine, readings f64[n_sonars], x, y, heading, distance out f64[360], heading_diff out f64[360]) */
static PyObject *testing_path_state(PyObject *unused, PyObject *args) {
    PyObject *e, *readings, *dist, *hd;
    double x, y, h;
    if (!PyArg_ParseTuple(args, "OOdddOO", &e, &readings, &x, &y, &h, &dist, &hd)) return NULL;
    EngineObject *self = as_engine(e);
    if (!self) return NULL;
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

/* set_plain(engine, plain): 1, the engine's episodes take none of its shortcuts from now on */
static PyObject *testing_set_plain(PyObject *unused, PyObject *args) {
    PyObject *e;
    int plain;
    if (!PyArg_ParseTuple(args, "Op", &e, &plain)) return NULL;
    EngineObject *self = as_engine(e);
    if (!self) return NULL;
    self->plain = plain;
    Py_RETURN_NONE;
}

/* draws_inline(engine, bitgen capsule) -> whether the random driver draws from it inline (pcg64.c) */
static PyObject *testing_draws_inline(PyObject *unused, PyObject *args) {
    PyObject *e, *capsule;
    if (!PyArg_ParseTuple(args, "OO", &e, &capsule)) return NULL;
    EngineObject *self = as_engine(e);
    bitgen_t *b = self ? as_bitgen(capsule) : NULL;
    if (!b) return NULL;
    return PyBool_FromLong(self->pcg64_next_double && (void *)b->next_double == self->pcg64_next_double);
}

/* sector_shortcut(engine, direct_exponent) -> whether the rule-based navigator may take sectors.c's shortcut */
static PyObject *testing_sector_shortcut(PyObject *unused, PyObject *args) {
    PyObject *e;
    double exponent;
    if (!PyArg_ParseTuple(args, "Od", &e, &exponent)) return NULL;
    EngineObject *self = as_engine(e);
    if (!self) return NULL;
    return PyBool_FromLong(sector_shortcut(self, exponent));
}

/* sector_counts(reset) -> (answered, declined): how often sectors.c's shortcut chose, and left it to every path */
static PyObject *testing_sector_counts(PyObject *unused, PyObject *args) {
    int reset = 0;
    if (!PyArg_ParseTuple(args, "|p", &reset)) return NULL;
    long long answered, declined;
    sector_counts(&answered, &declined, reset);
    return Py_BuildValue("(LL)", answered, declined);
}

/* arrived(hypot, dx, dy, goal_radius) -> episode.c's arrival test, for the tests that hold it to math.hypot */
static PyObject *testing_arrived(PyObject *unused, PyObject *args) {
    PyObject *fn;
    double dx, dy, radius;
    if (!PyArg_ParseTuple(args, "Oddd", &fn, &dx, &dy, &radius)) return NULL;
    int r = arrived(fn, dx, dy, radius);
    if (r < 0) return NULL;
    return PyBool_FromLong(r);
}

/* exp(x, out): exp_array over float64 buffers, for the tests that hold it to the C library's exp. */
static PyObject *testing_exp(PyObject *unused, PyObject *args) {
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

static PyObject *testing_exp_mode(PyObject *unused, PyObject *noargs) {
    return PyUnicode_FromString(EXP_MODES[exp_mode_chosen]);
}

static PyMethodDef testing_methods[] = {
    {"sonar", testing_sonar, METH_VARARGS, "sonar(engine, x, y, heading) -> the ring's readings"},
    {"nearest", testing_nearest, METH_VARARGS, "nearest(engine, x, y) -> ClearanceQuery.nearest"},
    {"choose", testing_choose, METH_VARARGS, "choose(engine, policy, state, qualities, plain) -> (path, quality)"},
    {"path_state", testing_path_state, METH_VARARGS, "path_state(engine, readings, x, y, h, distance, hd)"},
    {"set_plain", testing_set_plain, METH_VARARGS, "set_plain(engine, plain): episodes without the shortcuts"},
    {"draws_inline", testing_draws_inline, METH_VARARGS, "draws_inline(engine, capsule) -> bool (pcg64.c)"},
    {"sector_shortcut", testing_sector_shortcut, METH_VARARGS, "sector_shortcut(engine, exponent) -> bool"},
    {"sector_counts", testing_sector_counts, METH_VARARGS, "sector_counts(reset=False) -> (answered, declined)"},
    {"arrived", testing_arrived, METH_VARARGS, "arrived(hypot, dx, dy, goal_radius) -> bool (episode.c)"},
    {"exp", testing_exp, METH_VARARGS, "exp(x, out): the C library's exp over an array (see exp.c)."},
    {"exp_mode", testing_exp_mode, METH_NOARGS, "How the float64 network's exp is computed (see exp.c)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef testing_def = {
    PyModuleDef_HEAD_INIT, "sim.native." ENGINE_BUILD_NAME ".testing",
    "The native engine's parts one by one, for the tests (sim/native/testing.py).", -1, testing_methods,
};

PyObject *testing_module(void) { return PyModule_Create(&testing_def); }
