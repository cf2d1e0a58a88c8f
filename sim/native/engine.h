/* The native episode engine: the control loop of sim/episode.py in C, step for step.
 *
 * Every function here is a transcription of a Python or numba function of the reference engine, with the
 * same floating-point operations in the same order, so that an episode gives the same arrays bit for bit.
 * The file and function each one mirrors is named beside it. Where the reference calls compiled code
 * (pymunk's Chipmunk, numpy's ufunc loops, numpy's random distributions, CPython's math.hypot), this calls
 * the very same functions through pointers, so no transcription can drift from them.
 *
 * Built with -ffp-contract=off and without -ffast-math: the compiler must not fuse or reorder arithmetic.
 * The one place the reference fuses (numba's fastmath network kernel) is fused explicitly with fmaf().
 */
#ifndef EVONAV_NATIVE_ENGINE_H
#define EVONAV_NATIVE_ENGINE_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <math.h>

#include <numpy/random/bitgen.h>

/* ---- the two builds ----------------------------------------------------------------------------------
 * setup.py builds these sources twice on x86-64: `_engine`, for the baseline every x86-64 runs, and
 * `_engine_avx2` (ENGINE_AVX2), in which the loops marked AVX2_CODE are compiled for AVX2 and those marked
 * AVX2_FMA_CODE (the ones that call fma()) for AVX2 with FMA; sim/native/build.py loads it on a CPU that has
 * both. Only those loops, because they are where vectors pay: compiling everything for AVX2 (-mavx2 -mfma)
 * made the network's step slower when measured (docs/benchmarks.md, "Any x86-64 CPU: a baseline build beside
 * the AVX2 one"). The builds give the same numbers: vector arithmetic is IEEE arithmetic element by element, the compiler fuses nothing
 * (-ffp-contract=off), and the one fusing is explicit fma(), exact wherever it runs (an instruction, or the C
 * library's). ENGINE_BUILD names the build: "avx2" or "baseline". */
#if !defined(ENGINE_BUILD) || !defined(ENGINE_BUILD_NAME) || !defined(ENGINE_INIT)
#error "setup.py defines ENGINE_BUILD, ENGINE_BUILD_NAME and ENGINE_INIT for each build"
#endif
#if defined(ENGINE_AVX2) && defined(__x86_64__)
#define AVX2_CODE __attribute__((target("avx2")))
#define AVX2_FMA_CODE __attribute__((target("avx2,fma")))
#else
#define AVX2_CODE
/* The baseline's fused kernels run where the CPU has FMA (but no AVX2, as AMD's Piledriver): there, fma() as
 * a call to the C library's made a policy-gradient step six times slower, so they get an FMA clone the loader
 * picks on such a CPU (an ifunc: GCC's and Clang's target_clones, with glibc). */
#if defined(__x86_64__) && defined(__GLIBC__) && \
    ((defined(__clang__) && __clang_major__ >= 14) || (!defined(__clang__) && __GNUC__ >= 6))
#define AVX2_FMA_CODE __attribute__((target_clones("fma", "default")))
#else
#define AVX2_FMA_CODE
#endif
#endif

#define N_PATHS 360
#define MAX_SONARS 64 /* sim.platform.SonarRing: at most 64 sonars */

/* ---- Chipmunk, reached through pymunk's own compiled library (pymunk._chipmunk) ---------------------- */

typedef struct { double x, y; } cpVect;
typedef struct {
    int count;
    cpVect normal;
    struct { cpVect pointA, pointB; double distance; } points[2];
} cpContactPointSet;
typedef void (*cpShapeQueryFunc)(void *shape, cpContactPointSet *points, void *data);

typedef struct {
    void (*space_step)(void *space, double dt);
    double (*body_get_angle)(void *body);
    void (*body_set_velocity)(void *body, cpVect v);
    void (*body_set_angular_velocity)(void *body, double w);
    cpVect (*body_get_position)(void *body);
    cpContactPointSet (*shapes_collide)(void *a, void *b);
    unsigned char (*space_shape_query)(void *space, void *shape, cpShapeQueryFunc func, void *data);
    uintptr_t (*shape_get_collision_type)(void *shape);
} Chipmunk;

/* ---- numpy's ufunc inner loops (the ones np.exp, np.cos, np.power dispatch to on this CPU) ---------- */

typedef void (*UfuncLoop)(char **args, const Py_ssize_t *dimensions, const Py_ssize_t *steps, void *data);
typedef struct { UfuncLoop fn; void *data; } Loop;
typedef struct { Loop exp_f32, exp_f64, cos_f64, power_f64; } NumpyLoops;

/* out[i] = f(in[i]) for n contiguous elements of `size` bytes (in == out allowed, as numpy allows). */
void loop_unary(const Loop *loop, const void *in, void *out, Py_ssize_t n, Py_ssize_t size);
/* x[i] = x[i] ** exponent over n float64, as np.power(array, python_float, out=array) calls its loop. */
void loop_power_scalar(const Loop *loop, double *x, double exponent, Py_ssize_t n);

/* np.radians of a float64: one product with pi / 180 */
static inline double np_radians(double deg) { return deg * (3.141592653589793238462643383279502884 / 180.0); }

/* numpy's clip of a float64 (the NaN-propagating max, then min) */
static inline double np_clip(double x, double lo, double hi) {
    double t = isnan(x) ? x : (x > lo ? x : lo);
    return isnan(t) ? t : (t < hi ? t : hi);
}

/* ---- the world, the robot and the navigation layer: fixed for a Simulator ------------------------- */

typedef struct {
    /* sim.sonar.ObstacleArrays */
    Py_ssize_t n_circles, n_squares;
    double *circles; /* (n, 3) x, y, radius */
    double *squares; /* (n, 4) x_min, y_min, x_max, y_max */
    double width, height;
    /* sim.sonar.FastSonar: rows mount x, mount y, e1x, e1y, e2x, e2y in the robot frame, one column a sonar */
    int n_sonars;
    double ring[6][MAX_SONARS];
    double range_m;
    int64_t path_sonar[N_PATHS]; /* sim.state.path_sonars */
    int n_sectors;               /* maximal runs of consecutive paths on one sonar (the wrap at 0 splits one) */
    int16_t sector_lo[N_PATHS], sector_hi[N_PATHS];
} Geometry;

typedef struct {
    /* sim.drive.Drive */
    double dt, max_speed, max_turn, half_axle, accel_step, decel_step;
    double turn_time_s, forward_cone_rad, full_speed_quality, map_speed; /* F: full at this quality, this speed */
    /* sim.recovery.CollisionRecovery */
    int n_front, n_left, n_right;
    int front[MAX_SONARS], left[MAX_SONARS], right[MAX_SONARS];
    double stop, half_over_decel, release, turn;
    int64_t recovery_max_steps;
    /* sim.physics.World */
    double reach, turn_sweep, substep_travel_m, contact_check_m;
    int64_t max_substeps;
    /* sim.episode.Simulator */
    double dest_x, dest_y, goal_radius;
    int64_t max_steps;
    double sonar_gain, actuator_gain, odometry_gain; /* each signal's noise as a multiple of the level */
    int odometry_accumulates;                        /* 1: odometry_update (dead reckoning), 0: odometry_read */
    int relative;                                    /* 1: noise x the value, 0: noise x the signal's full scale */
    int uniform;                                     /* 1: uniform draws of unit variance, 0: Gaussian */
} Robot;

/* ---- the parts of one control step (geometry.c, navigation.c, physics.c) -------------------------- */

void sonar_read(const Geometry *g, double x, double y, double heading, double *out);
double clearance_at(const Geometry *g, double x, double y);
double nearest_parts(const Geometry *g, double x, double y, Py_ssize_t *nearest, double *second);

double py_mod(double a, double b); /* Python's float %, as CPython's float_rem computes it */
double py_degrees(double rad);
double py_radians(double deg);

typedef struct {
    double distance[N_PATHS];     /* metres, path i */
    double heading_diff[N_PATHS]; /* degrees, path i minus the destination bearing */
    double bearing;               /* the destination bearing, degrees, when from_bearing */
    int from_bearing;             /* 1: heading_diff is path_state's, from `bearing` (its shape is known) */
} PathState;
void path_state(const Geometry *g, const double *readings, double ex, double ey, double eh, double dest_x,
                double dest_y, PathState *state);

typedef struct { double v; } Drive;
double speed_from_quality(double quality, double max_speed, double full_speed_quality);
void drive_plan(const Robot *r, double path_rad, double speed, double *target, double *omega);
double drive_limit(const Robot *r, Drive *d, double target);
double drive_turn_within_wheels(const Robot *r, double omega, double v);

typedef struct { int active; double direction; int64_t steps; } Recovery;
/* Returns 1 and sets *turn when recovery overrides the navigation layer; `contact` NAN for no contact. */
int recovery_override(const Robot *r, Recovery *rec, const double *readings, double target, double v,
                      double contact, double *turn);

typedef struct { double x, y, heading; } Pose;
void odometry_update(Pose *odo, Pose before, Pose after, const double *noise /* 3 or NULL */,
                     const double *scale /* 3: absolute noise's full scale, or NULL: relative */);
void odometry_read(Pose *odo, Pose truth, double dest_x, double dest_y, const double *noise /* 3 or NULL */);

typedef struct {
    const Chipmunk *cp;
    void *space, *body, *shape;
    void **parts; /* sim.physics.World.parts: walls x=0, x=w, y=0, y=h, then circles, then squares */
} Physics;
Pose physics_advance(const Robot *r, const Physics *p, double v, double omega, double clearance);
/* The contact's bearing from the nose in [-pi, pi), or NAN when the body touches nothing. */
double physics_contact_bearing(const Physics *p, Pose pose, Py_ssize_t only /* -1: ask the space */);

/* ---- policies (policies.c) ----------------------------------------------------------------------- */

enum PolicyKind { POLICY_MLP, POLICY_RULE_BASED, POLICY_UNIFORM, POLICY_GOAL_SEEKING, POLICY_SOFTMAX_MLP };

typedef struct {
    enum PolicyKind kind;
    const NumpyLoops *np;
    int fused;       /* cpu_has_fma(): whether numba fused the network's hidden layer (see policies.c) */
    int plain;       /* 1: none of the shortcuts, every path evaluated, every draw and every math.hypot made as
                      * the reference does (the tests and benchmarks compare the two) */
    int n_sectors;   /* Geometry's sectors, for the bounds */
    const int16_t *sector_lo, *sector_hi;
    /* POLICY_MLP: learners.algorithms.mlp.MLPPolicy's packed float32 parameters and work buffer */
    int hidden;
    const float *packed; /* 4H + 2: the flat layout, then 1 / distance_scale_m */
    float *work;         /* (H + 3, 360) */
    /* POLICY_RULE_BASED: learners.algorithms.rule_based.RuleBasedParams */
    double direct_exponent, safe_min_m, safe_full_m;
    int sector_loops_ok; /* numpy's cos and power loops (this exponent) are elementwise: sectors.c may shortcut */
    /* POLICY_UNIFORM, POLICY_SOFTMAX_MLP: the generator the policy draws from */
    bitgen_t *rng;
    int rng_inline; /* POLICY_UNIFORM: rng is numpy's PCG64 as pcg64_probe found it, drawn inline (pcg64.c) */
    /* POLICY_SOFTMAX_MLP: learners.algorithms.policy_gradient.StochasticPathPolicy */
    const double *params; /* 4H + 1, float64 */
    double *hidden_buf;   /* (360, H) */
    double *q;            /* (360,) */
    double *trace;        /* (4H + 1,) */
    double inv_scale, temperature, trace_decay;
    double *rows; /* policy_gradient.c's work buffer (its shortcut), or NULL: choose_softmax */
    /* scratch */
    double scratch_a[N_PATHS], scratch_b[N_PATHS], scratch_q[N_PATHS];
} Policy;

int cpu_has_fma(void);
int cpu_has_avx2(void);

/* exp.c: the C library's exp over an array (out may be x); exp_init picks the form that agrees with it. */
void exp_array(const double *x, double *out, Py_ssize_t n);
int exp_init(void);
/* policy_gradient.c: the policy gradient's step with the hidden layer a row a unit (the same numbers as
 * policies.c's choose_softmax), on x86-64 with AVX2; its work buffer's size in doubles for H hidden units. */
int softmax_by_rows_available(void);
Py_ssize_t softmax_rows_size(int hidden);
int softmax_by_rows(Policy *p, const PathState *s, double *quality, double *qualities);
/* The chosen path and its quality; `qualities` (360 doubles or NULL) receives what the choice was made from. */
int policy_choose(Policy *p, const PathState *s, double *quality, double *qualities);

/* sectors.c: the rule-based navigator's argmax and quality from a few paths a sonar sector, exactly the
 * reference's, or -1 when that cannot be shown (then every path is computed); and whether numpy's cos and
 * power (this exponent; 1: cos alone) loops compute each element alike wherever it stands in the array. */
int rule_based_by_sectors(Policy *p, const PathState *s, double *quality);
int sector_loops_elementwise(const NumpyLoops *np, double exponent);
void sector_counts(long long *answered, long long *declined, int reset);

/* pcg64.c: whether `probe` (a PCG64) draws inline exactly as through its next_double; and the random driver's
 * choice made from a generator that passed (its state advanced by N_PATHS draws, as next_double would). */
int pcg64_probe(bitgen_t *probe);
int pcg64_choose_uniform(bitgen_t *b, double *quality, double *qualities);

/* ---- one episode (episode.c) ---------------------------------------------------------------------- */

typedef struct {
    double *true_pose;  /* (T + 1, 3) */
    double *est_pose;   /* (T + 1, 3) */
    double *sonar;      /* (T, n_sonars) */
    float *quality;     /* (T, 360) */
    int16_t *path;      /* (T,) */
    double *speed;      /* (T,) */
    uint8_t *recovering; /* (T,) */
    uint8_t *contact;   /* (T,) */
} Recording;

typedef struct {
    int64_t steps, recovery_steps, contact_steps, collision_steps;
    double path_length;
    int reached;
    Pose end, estimate;
    double drive_v;
} EpisodeOutcome;

/* math.hypot(dx, dy) <= goal_radius (math.hypot only when the C library's hypot cannot settle it): 0 or 1, or
 * -1 with a Python exception set. */
int arrived(PyObject *py_hypot_fn, double dx, double dy, double goal_radius);

/* Returns 0, or -1 with a Python exception set (a failing math.hypot call). */
int run_episode(const Geometry *g, const Robot *r, const Physics *phys, Policy *policy, bitgen_t *noise_rng,
                double noise, Pose start, Recording *rec, PyObject *hypot, EpisodeOutcome *out);

#endif
