/* sim.native._engine: the CPython face of the native episode engine (sim/native/__init__.py drives it).
 *
 * An Engine holds one Simulator's fixed world, read from its engine contract (sim/engine_contract.py, by field
 * name: contract.c), and the functions it calls, from the links: Chipmunk's, reached through pymunk's compiled
 * library (sim/chipmunk.py); numpy's ufunc loops for exp, cos and power, found in the ufunc objects themselves;
 * CPython's math.hypot. Its face is `run` and `clearance`; the parts one by one, for the tests, are the module's
 * `testing` (testing.c). Arrays cross as buffers (numpy arrays from the Python side), pointers as integers.
 */
#include "face.h"

/* ---- small helpers ---------------------------------------------------------------------------------- */

int get_buffer(PyObject *obj, Py_buffer *view, const char *what, char kind, Py_ssize_t itemsize, Py_ssize_t count,
               int writable) {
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

int as_pointer(PyObject *obj, void **out) {
    *out = PyLong_AsVoidPtr(obj);
    return (*out == NULL && PyErr_Occurred()) ? -1 : 0;
}

bitgen_t *as_bitgen(PyObject *capsule) {
    bitgen_t *b = PyCapsule_GetPointer(capsule, "BitGenerator");
    if (!b && !PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "not a numpy BitGenerator capsule");
    return b;
}

/* ---- Engine(contract, links) ------------------------------------------------------------------------ */

static void engine_dealloc(EngineObject *self) {
    PyMem_Free(self->g.circles);
    PyMem_Free(self->g.squares);
    Py_XDECREF(self->hypot);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

/* Engine(contract, links): contract a sim.engine_contract.EngineContract; links sim/native/__init__.py's Links
 * (the space and its static shapes, Chipmunk's functions by name and cpContactPointSet's layout, numpy's exp,
 * cos and power, math.hypot, and the capsule of a seeded PCG64, the probe of pcg64.c, kept alive by the caller) */
static int engine_init(EngineObject *self, PyObject *args, PyObject *kwds) {
    PyObject *contract, *links;
    if (!PyArg_ParseTuple(args, "OO", &contract, &links)) return -1;
    if (read_contract(self, contract) < 0 || read_links(self, links) < 0) return -1;
    self->fused = cpu_has_fma();
    self->plain = 0;
    self->checked_exponent = NAN;
    return 0;
}

/* ---- Engine.run ------------------------------------------------------------------------------------- */

static PyTypeObject OutcomeType;
static PyStructSequence_Field outcome_fields[] = {
    {"steps", NULL}, {"recovery_steps", NULL}, {"contact_steps", NULL}, {"collision_steps", NULL},
    {"path_length", NULL}, {"reached", NULL}, {"x", NULL}, {"y", NULL}, {"heading", NULL}, {NULL, NULL},
};
static PyStructSequence_Desc outcome_desc = {
    "sim.native." ENGINE_BUILD_NAME ".Outcome", "What one native episode counted, and where it ended.",
    outcome_fields, 9,
};

/* run(policy, noise_rng, noise, x, y, heading, body, shape, recording or None) -> Outcome */
static PyObject *engine_run(EngineObject *self, PyObject *args) {
    PyObject *spec, *capsule, *body, *shape, *recording;
    double noise;
    Pose start;
    if (!PyArg_ParseTuple(args, "OOddddOOO", &spec, &capsule, &noise, &start.x, &start.y, &start.heading, &body,
                          &shape, &recording))
        return NULL;
    bitgen_t *rng = as_bitgen(capsule);
    if (!rng) return NULL;
    Physics phys = self->phys;
    if (as_pointer(body, &phys.body) < 0 || as_pointer(shape, &phys.shape) < 0) return NULL;
    HeldPolicy hp;
    if (parse_policy(self, spec, &hp) < 0) return NULL;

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
    result = PyStructSequence_New(&OutcomeType);
    if (!result) goto done;
    PyObject *values[9] = {PyLong_FromLongLong(out.steps), PyLong_FromLongLong(out.recovery_steps),
                           PyLong_FromLongLong(out.contact_steps), PyLong_FromLongLong(out.collision_steps),
                           PyFloat_FromDouble(out.path_length), PyBool_FromLong(out.reached),
                           PyFloat_FromDouble(out.end.x), PyFloat_FromDouble(out.end.y),
                           PyFloat_FromDouble(out.end.heading)};
    for (int k = 0; k < 9; k++) {
        if (!values[k]) {
            for (int j = k + 1; j < 9; j++) Py_XDECREF(values[j]);
            Py_CLEAR(result);
            goto done;
        }
        PyStructSequence_SET_ITEM(result, k, values[k]);
    }
done:
    for (int k = 0; k < n_views; k++) PyBuffer_Release(&views[k]);
    release_policy(&hp);
    return result;
}

static PyObject *engine_clearance(EngineObject *self, PyObject *args) {
    double x, y;
    if (!PyArg_ParseTuple(args, "dd", &x, &y)) return NULL;
    return PyFloat_FromDouble(clearance_at(&self->g, x, y));
}

static PyMethodDef engine_methods[] = {
    {"run", (PyCFunction)engine_run, METH_VARARGS, "Drive one episode (see sim/native/__init__.py)."},
    {"clearance", (PyCFunction)engine_clearance, METH_VARARGS, "clearance(x, y) -> sim.sonar.nearest_clearance"},
    {NULL, NULL, 0, NULL},
};

PyTypeObject EngineType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "sim.native." ENGINE_BUILD_NAME ".Engine",
    .tp_basicsize = sizeof(EngineObject),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "One Simulator's world for the native episode engine.",
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)engine_init,
    .tp_dealloc = (destructor)engine_dealloc,
    .tp_methods = engine_methods,
};

/* cpu_features() -> {"avx2": ..., "fma": ...}: whether this CPU can run the AVX2 build (sim/native/build.py) */
static PyObject *module_cpu_features(PyObject *self, PyObject *unused) {
    return Py_BuildValue("{s:O,s:O}", "avx2", cpu_has_avx2() ? Py_True : Py_False, "fma",
                         cpu_has_fma() ? Py_True : Py_False);
}

static PyMethodDef module_methods[] = {
    {"cpu_features", module_cpu_features, METH_NOARGS, "This CPU's AVX2 and FMA (which build it can run)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef engine_module = {
    PyModuleDef_HEAD_INIT, "sim.native." ENGINE_BUILD_NAME, "The native episode engine (sim/native/).", -1,
    module_methods,
};

PyMODINIT_FUNC ENGINE_INIT(void) {
    if (PyType_Ready(&EngineType) < 0) return NULL;
    if (PyStructSequence_InitType2(&OutcomeType, &outcome_desc) < 0) return NULL;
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
    PyObject *testing = testing_module();
    if (!testing || PyModule_AddObject(m, "testing", testing) < 0) {
        Py_XDECREF(testing);
        Py_DECREF(m);
        return NULL;
    }
    if (PyModule_AddStringConstant(m, "BUILD", ENGINE_BUILD) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
