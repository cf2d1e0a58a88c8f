/* The CPython face of the native engine, shared by its files: module.c (the Engine type, the production face),
 * contract.c (sim.engine_contract's fields), policy_spec.c (sim/native/policies.py's specs) and testing.c (the
 * parts one by one, for the tests: sim/native/testing.py). */
#ifndef EVONAV_NATIVE_FACE_H
#define EVONAV_NATIVE_FACE_H

#include "engine.h"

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
    int plain;               /* 1: none of the shortcuts (Policy.plain); set only through the testing face */
    void *pcg64_next_double; /* the next_double of numpy's PCG64 when pcg64_probe passed, else NULL */
    double checked_exponent; /* the last direct_exponent sector_loops_elementwise was asked about, and its answer */
    int exponent_elementwise;
} EngineObject;

extern PyTypeObject EngineType;

/* A C-contiguous buffer of `count` items (-1: any) of `itemsize` bytes of kind 'f' (float), 'i' (integer) or 'b'
 * (bool), writable if asked; 0, or -1 with a ValueError naming `what`. */
int get_buffer(PyObject *obj, Py_buffer *view, const char *what, char kind, Py_ssize_t itemsize, Py_ssize_t count,
               int writable);
int as_pointer(PyObject *obj, void **out);
bitgen_t *as_bitgen(PyObject *capsule);

/* Fields by name: a new reference to obj.name, or NULL with an AttributeError naming where it was looked for. */
PyObject *field(PyObject *obj, const char *where, const char *name);
int field_double(PyObject *obj, const char *where, const char *name, double *out);
int field_int64(PyObject *obj, const char *where, const char *name, int64_t *out);
int field_flag(PyObject *obj, const char *where, const char *name, int *out);

/* contract.c: the engine's fixed world from an EngineContract, and Chipmunk's and numpy's functions from the
 * links (sim/native/__init__.py's Links). */
int read_contract(EngineObject *self, PyObject *contract);
int read_links(EngineObject *self, PyObject *links);

/* policy_spec.c: a policy spec (sim/native/policies.py) held for one call. */
typedef struct {
    Policy p;
    Py_buffer views[5];
    int n_views;
} HeldPolicy;
extern int softmax_rows_ok; /* softmax_by_rows_available(), set when the module loads */
int parse_policy(EngineObject *self, PyObject *spec, HeldPolicy *hp);
void release_policy(HeldPolicy *hp);
int sector_shortcut(EngineObject *self, double exponent);

/* testing.c: the module sim.native._engine.testing */
PyObject *testing_module(void);
extern int exp_mode_chosen;

#endif
