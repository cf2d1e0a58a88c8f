/* The engine's fixed world from sim.engine_contract.EngineContract, read field by field by name, and the
 * functions it calls from the links (sim/native/__init__.py's Links): Chipmunk's, by their names in
 * sim/chipmunk.py, and numpy's ufunc loops. */
#include "face.h"

#include <stddef.h>

#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/ndarraytypes.h>
#include <numpy/ufuncobject.h>

PyObject *field(PyObject *obj, const char *where, const char *name) {
    PyObject *v = PyObject_GetAttrString(obj, name);
    if (!v) {
        PyErr_Clear();
        PyErr_Format(PyExc_AttributeError, "the native engine reads %s.%s: missing", where, name);
    }
    return v;
}

int field_double(PyObject *obj, const char *where, const char *name, double *out) {
    PyObject *v = field(obj, where, name);
    if (!v) return -1;
    *out = PyFloat_AsDouble(v);
    Py_DECREF(v);
    return (*out == -1.0 && PyErr_Occurred()) ? -1 : 0;
}

int field_int64(PyObject *obj, const char *where, const char *name, int64_t *out) {
    PyObject *v = field(obj, where, name);
    if (!v) return -1;
    long long x = PyLong_AsLongLong(v);
    Py_DECREF(v);
    if (x == -1 && PyErr_Occurred()) return -1;
    *out = (int64_t)x;
    return 0;
}

int field_flag(PyObject *obj, const char *where, const char *name, int *out) {
    PyObject *v = field(obj, where, name);
    if (!v) return -1;
    *out = PyObject_IsTrue(v);
    Py_DECREF(v);
    return *out < 0 ? -1 : 0;
}

static int field_int(PyObject *obj, const char *where, const char *name, int *out) {
    int64_t v;
    if (field_int64(obj, where, name, &v) < 0) return -1;
    *out = (int)v;
    return 0;
}

static int field_indices(PyObject *obj, const char *where, const char *name, int *out, int *n) {
    PyObject *v = field(obj, where, name);
    if (!v) return -1;
    PyObject *fast = PySequence_Fast(v, name);
    Py_DECREF(v);
    if (!fast) return -1;
    Py_ssize_t len = PySequence_Fast_GET_SIZE(fast);
    if (len > MAX_SONARS) {
        Py_DECREF(fast);
        PyErr_Format(PyExc_ValueError, "%s.%s: at most %d sonars", where, name, MAX_SONARS);
        return -1;
    }
    for (Py_ssize_t k = 0; k < len; k++) {
        long x = PyLong_AsLong(PySequence_Fast_GET_ITEM(fast, k));
        if (x == -1 && PyErr_Occurred()) {
            Py_DECREF(fast);
            return -1;
        }
        out[k] = (int)x;
    }
    *n = (int)len;
    Py_DECREF(fast);
    return 0;
}

/* A copy of obj.name, a float64 array of rows of `columns` numbers. */
static int field_rows(PyObject *obj, const char *where, const char *name, Py_ssize_t columns, double **out,
                      Py_ssize_t *rows) {
    PyObject *a = field(obj, where, name);
    if (!a) return -1;
    Py_buffer v;
    int bad = get_buffer(a, &v, name, 'f', 8, -1, 0);
    Py_DECREF(a);
    if (bad) return -1;
    Py_ssize_t n = v.len / 8;
    if (n % columns) {
        PyBuffer_Release(&v);
        PyErr_Format(PyExc_ValueError, "%s.%s: expected rows of %zd numbers", where, name, columns);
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

/* contract.geometry: sim.engine_contract.WorldGeometry */
static int read_geometry(Geometry *g, PyObject *geometry) {
    PyObject *ob = field(geometry, "geometry", "obstacles");
    if (!ob) return -1;
    int bad = field_rows(ob, "geometry.obstacles", "circles", 3, &g->circles, &g->n_circles) < 0 ||
              field_rows(ob, "geometry.obstacles", "squares", 4, &g->squares, &g->n_squares) < 0 ||
              field_double(ob, "geometry.obstacles", "width", &g->width) < 0 ||
              field_double(ob, "geometry.obstacles", "height", &g->height) < 0;
    Py_DECREF(ob);
    if (bad || field_double(geometry, "geometry", "range_m", &g->range_m) < 0) return -1;

    PyObject *ring = field(geometry, "geometry", "ring");
    if (!ring) return -1;
    Py_buffer v;
    bad = get_buffer(ring, &v, "geometry.ring", 'f', 8, -1, 0);
    Py_DECREF(ring);
    if (bad) return -1;
    Py_ssize_t n = v.len / 8 / 6;
    if (v.len != n * 6 * 8 || n < 1 || n > MAX_SONARS) {
        PyBuffer_Release(&v);
        PyErr_SetString(PyExc_ValueError, "geometry.ring: expected a (6, n_sonars) float64 array, 1 to 64 sonars");
        return -1;
    }
    g->n_sonars = (int)n;
    for (int row = 0; row < 6; row++)
        for (int i = 0; i < n; i++) g->ring[row][i] = ((double *)v.buf)[row * n + i];
    PyBuffer_Release(&v);

    PyObject *paths = field(geometry, "geometry", "path_sonar");
    if (!paths) return -1;
    bad = get_buffer(paths, &v, "geometry.path_sonar", 'i', 8, N_PATHS, 0);
    Py_DECREF(paths);
    if (bad) return -1;
    memcpy(g->path_sonar, v.buf, sizeof(g->path_sonar));
    PyBuffer_Release(&v);
    for (int i = 0; i < N_PATHS; i++) {
        if (g->path_sonar[i] < 0 || g->path_sonar[i] >= n) {
            PyErr_SetString(PyExc_ValueError, "geometry.path_sonar: a sonar index out of range");
            return -1;
        }
    }
    g->n_sectors = 0;
    for (int i = 0; i < N_PATHS; i++) {
        if (i == 0 || g->path_sonar[i] != g->path_sonar[i - 1]) g->sector_lo[g->n_sectors++] = (int16_t)i;
        g->sector_hi[g->n_sectors - 1] = (int16_t)i;
    }
    return 0;
}

/* contract.drive: DriveLimits */
static int read_drive(Robot *r, PyObject *d) {
    const char *w = "drive";
    return field_double(d, w, "dt", &r->dt) < 0 || field_double(d, w, "max_speed", &r->max_speed) < 0 ||
                   field_double(d, w, "max_turn", &r->max_turn) < 0 ||
                   field_double(d, w, "half_axle", &r->half_axle) < 0 ||
                   field_double(d, w, "accel_step", &r->accel_step) < 0 ||
                   field_double(d, w, "decel_step", &r->decel_step) < 0 ||
                   field_double(d, w, "turn_time_s", &r->turn_time_s) < 0 ||
                   field_double(d, w, "forward_cone_rad", &r->forward_cone_rad) < 0 ||
                   field_double(d, w, "full_speed_quality", &r->full_speed_quality) < 0 ||
                   field_double(d, w, "map_speed", &r->map_speed) < 0
               ? -1
               : 0;
}

/* contract.recovery: RecoveryRule */
static int read_recovery(Robot *r, PyObject *c) {
    const char *w = "recovery";
    if (field_indices(c, w, "front", r->front, &r->n_front) < 0 ||
        field_indices(c, w, "left", r->left, &r->n_left) < 0 ||
        field_indices(c, w, "right", r->right, &r->n_right) < 0 || field_double(c, w, "stop", &r->stop) < 0 ||
        field_double(c, w, "half_over_decel", &r->half_over_decel) < 0 ||
        field_double(c, w, "release", &r->release) < 0 || field_double(c, w, "turn", &r->turn) < 0 ||
        field_int64(c, w, "max_steps", &r->recovery_max_steps) < 0)
        return -1;
    if (r->n_front < 1) {
        PyErr_SetString(PyExc_ValueError, "recovery.front: at least one sonar");
        return -1;
    }
    return 0;
}

/* contract.stepping: BodyStepping */
static int read_stepping(Robot *r, PyObject *s) {
    const char *w = "stepping";
    return field_double(s, w, "reach", &r->reach) < 0 || field_double(s, w, "turn_sweep", &r->turn_sweep) < 0 ||
                   field_double(s, w, "substep_travel_m", &r->substep_travel_m) < 0 ||
                   field_int64(s, w, "max_substeps", &r->max_substeps) < 0 ||
                   field_double(s, w, "contact_check_m", &r->contact_check_m) < 0
               ? -1
               : 0;
}

/* contract.task: Task (destination a pair) */
static int read_task(Robot *r, PyObject *t) {
    PyObject *dest = field(t, "task", "destination");
    if (!dest) return -1;
    int ok = PyArg_ParseTuple(dest, "dd", &r->dest_x, &r->dest_y);
    Py_DECREF(dest);
    if (!ok) return -1;
    return field_double(t, "task", "goal_radius", &r->goal_radius) < 0 ||
                   field_int64(t, "task", "max_steps", &r->max_steps) < 0
               ? -1
               : 0;
}

/* contract.noise: NoiseModel */
static int read_noise(Robot *r, PyObject *n) {
    const char *w = "noise";
    return field_double(n, w, "sonar_gain", &r->sonar_gain) < 0 ||
                   field_double(n, w, "actuator_gain", &r->actuator_gain) < 0 ||
                   field_double(n, w, "odometry_gain", &r->odometry_gain) < 0 ||
                   field_flag(n, w, "odometry_accumulates", &r->odometry_accumulates) < 0 ||
                   field_flag(n, w, "relative", &r->relative) < 0 || field_flag(n, w, "uniform", &r->uniform) < 0
               ? -1
               : 0;
}

int read_contract(EngineObject *self, PyObject *contract) {
    static const char *groups[] = {"geometry", "drive", "recovery", "stepping", "task", "noise"};
    PyObject *g[6] = {NULL};
    int rc = -1;
    for (int k = 0; k < 6; k++)
        if (!(g[k] = field(contract, "contract", groups[k]))) goto done;
    if (read_geometry(&self->g, g[0]) < 0 || read_drive(&self->r, g[1]) < 0 || read_recovery(&self->r, g[2]) < 0 ||
        read_stepping(&self->r, g[3]) < 0 || read_task(&self->r, g[4]) < 0 || read_noise(&self->r, g[5]) < 0)
        goto done;
    rc = 0;
done:
    for (int k = 0; k < 6; k++) Py_XDECREF(g[k]);
    return rc;
}

/* ---- the links --------------------------------------------------------------------------------------- */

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

static int ufunc_loop(PyObject *links, const char *name, const char *types, Loop *out) {
    PyObject *u = field(links, "links", name);
    if (!u) return -1;
    int rc = find_loop(u, types, out);
    Py_DECREF(u);
    return rc;
}

static int chipmunk_function(PyObject *functions, const char *name, void **out) {
    PyObject *v = PyDict_GetItemString(functions, name); /* borrowed */
    if (!v) {
        PyErr_Format(PyExc_KeyError, "links.chipmunk: no address of %s (sim/chipmunk.py's ENGINE_FUNCTIONS)", name);
        return -1;
    }
    return as_pointer(v, out);
}

/* engine.h's copy of cpContactPointSet against pymunk's layout of it (sim/chipmunk.py). */
static int check_contact_layout(PyObject *layout) {
    struct { const char *name; Py_ssize_t here; } want[] = {
        {"size", sizeof(cpContactPointSet)},
        {"normal", offsetof(cpContactPointSet, normal)},
        {"points", offsetof(cpContactPointSet, points)},
        {"point_size", sizeof(((cpContactPointSet *)0)->points[0])},
        {"point_b", offsetof(cpContactPointSet, points[0].pointB) - offsetof(cpContactPointSet, points[0])},
        {"point_distance", offsetof(cpContactPointSet, points[0].distance) - offsetof(cpContactPointSet, points[0])},
    };
    for (size_t k = 0; k < sizeof(want) / sizeof(want[0]); k++) {
        PyObject *v = PyDict_GetItemString(layout, want[k].name); /* borrowed */
        Py_ssize_t there = v ? PyLong_AsSsize_t(v) : -1;
        if (there == -1 && PyErr_Occurred()) return -1;
        if (there != want[k].here) {
            PyErr_Format(PyExc_RuntimeError,
                         "cpContactPointSet: engine.h's copy has %s %zd, pymunk's Chipmunk %zd: adapt engine.h",
                         want[k].name, want[k].here, there);
            return -1;
        }
    }
    return 0;
}

int read_links(EngineObject *self, PyObject *links) {
    PyObject *functions = field(links, "links", "chipmunk");
    if (!functions) return -1;
    void *fns[8];
    static const char *names[8] = {"cpSpaceStep", "cpBodyGetAngle", "cpBodySetVelocity", "cpBodySetAngularVelocity",
                                   "cpBodyGetPosition", "cpShapesCollide", "cpSpaceShapeQuery",
                                   "cpShapeGetCollisionType"};
    int bad = !PyDict_Check(functions);
    if (bad) PyErr_SetString(PyExc_TypeError, "links.chipmunk: expected a dict of addresses by name");
    for (int k = 0; !bad && k < 8; k++) bad = chipmunk_function(functions, names[k], &fns[k]) < 0;
    Py_DECREF(functions);
    if (bad) return -1;
    self->cp.space_step = (void (*)(void *, double))fns[0];
    self->cp.body_get_angle = (double (*)(void *))fns[1];
    self->cp.body_set_velocity = (void (*)(void *, cpVect))fns[2];
    self->cp.body_set_angular_velocity = (void (*)(void *, double))fns[3];
    self->cp.body_get_position = (cpVect (*)(void *))fns[4];
    self->cp.shapes_collide = (cpContactPointSet (*)(void *, void *))fns[5];
    self->cp.space_shape_query = (unsigned char (*)(void *, void *, cpShapeQueryFunc, void *))fns[6];
    self->cp.shape_get_collision_type = (uintptr_t (*)(void *))fns[7];

    PyObject *layout = field(links, "links", "contact_point_set");
    if (!layout) return -1;
    bad = !PyDict_Check(layout) ? (PyErr_SetString(PyExc_TypeError, "links.contact_point_set: a dict"), 1)
                                : check_contact_layout(layout) < 0;
    Py_DECREF(layout);
    if (bad) return -1;

    PyObject *space = field(links, "links", "space");
    if (!space) return -1;
    bad = as_pointer(space, &self->phys.space) < 0;
    Py_DECREF(space);
    if (bad) return -1;
    PyObject *parts = field(links, "links", "parts");
    if (!parts) return -1;
    PyObject *fast = PySequence_Fast(parts, "links.parts");
    Py_DECREF(parts);
    if (!fast) return -1;
    Py_ssize_t n_parts = PySequence_Fast_GET_SIZE(fast);
    if (n_parts != 4 + self->g.n_circles + self->g.n_squares || n_parts > 4 + 4096) {
        Py_DECREF(fast);
        PyErr_SetString(PyExc_ValueError, "links.parts: one shape per wall, circle and square");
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

    const char f32[2] = {NPY_FLOAT, NPY_FLOAT}, f64[2] = {NPY_DOUBLE, NPY_DOUBLE};
    const char pow64[3] = {NPY_DOUBLE, NPY_DOUBLE, NPY_DOUBLE};
    if (ufunc_loop(links, "exp", f32, &self->np.exp_f32) < 0 || ufunc_loop(links, "exp", f64, &self->np.exp_f64) < 0 ||
        ufunc_loop(links, "cos", f64, &self->np.cos_f64) < 0 || ufunc_loop(links, "power", pow64, &self->np.power_f64) < 0)
        return -1;
    PyObject *hypot = field(links, "links", "hypot");
    if (!hypot) return -1;
    Py_XSETREF(self->hypot, hypot);
    PyObject *probe = field(links, "links", "pcg64");
    if (!probe) return -1;
    bitgen_t *b = as_bitgen(probe);
    if (!b) {
        Py_DECREF(probe);
        return -1;
    }
    self->pcg64_next_double = pcg64_probe(b) ? (void *)b->next_double : NULL;
    Py_DECREF(probe);
    return 0;
}
