/* One episode: sim.episode.Simulator.run_episode with its reset, _observe and step, in one C loop.
 *
 * The start is drawn and the body placed by the Simulator (Python) before this runs; the objective is
 * computed by the Simulator from what this returns. Everything between is here, in the reference's order:
 * the noise draws in particular come from the episode's generator in exactly the reference's sequence
 * (the sonar's n_sonars at every observation, five per step for the actuators and the odometry).
 */
#include "engine.h"

#include <numpy/random/distributions.h>

typedef struct {
    const Geometry *g;
    const Robot *r;
    const Physics *phys;
    bitgen_t *noise_rng;
    double noise;
    int needs_state; /* 0: the policy reads no path state (the random driver's draws), so none is made */
    double true_reading[MAX_SONARS];
    double measured[MAX_SONARS];
    PathState state;
} Observer;

/* sim.episode.Simulator._unit_draws: mean 0, standard deviation 1, as numpy's generator draws them */
static double unit_draw(bitgen_t *rng, int uniform) {
    if (!uniform) return random_standard_normal(rng);
    const double sqrt3 = 1.7320508075688772; /* sim.noise.SQRT3, math.sqrt(3.0) */
    double u = random_standard_uniform(rng);  /* Generator.random: next_double */
    u *= 2.0;
    u -= 1.0;
    return u * sqrt3;
}

/* sim.episode.Simulator._observe */
static void observe(Observer *o, Pose pose, Pose estimate) {
    const Geometry *g = o->g;
    double *m = o->measured;
    if (o->noise > 0.0) {
        sonar_read(g, pose.x, pose.y, pose.heading, o->true_reading);
        for (int k = 0; k < g->n_sonars; k++) {
            double factor = unit_draw(o->noise_rng, o->r->uniform);
            double v;
            if (o->r->relative) {
                factor *= o->noise * o->r->sonar_gain;
                factor += 1.0;
                v = o->true_reading[k] * factor;
            } else {
                factor *= o->noise * o->r->sonar_gain * g->range_m;
                v = o->true_reading[k] + factor;
            }
            /* np.clip(m, 0.0, range): the NaN-propagating max, then min */
            v = isnan(v) ? v : (v > 0.0 ? v : 0.0);
            m[k] = isnan(v) ? v : (v < g->range_m ? v : g->range_m);
        }
    } else {
        sonar_read(g, pose.x, pose.y, pose.heading, m);
    }
    if (o->needs_state)
        path_state(g, m, estimate.x, estimate.y, estimate.heading, o->r->dest_x, o->r->dest_y, &o->state);
}

/* CPython's math.hypot, called as the reference calls it (its algorithm differs between Python versions). */
static int py_hypot(PyObject *hypot, double x, double y, double *out) {
    PyObject *args[2] = {PyFloat_FromDouble(x), PyFloat_FromDouble(y)};
    PyObject *r = NULL;
    if (args[0] && args[1]) r = PyObject_Vectorcall(hypot, args, 2, NULL);
    Py_XDECREF(args[0]);
    Py_XDECREF(args[1]);
    if (!r) return -1;
    *out = PyFloat_AsDouble(r);
    Py_DECREF(r);
    return 0;
}

/* Whether the robot has arrived: math.hypot(dx, dy) <= goal_radius, as the reference asks it. Only the answer is
 * used, so the C library's hypot (within an ulp of the true distance, as CPython's is) settles it when the two
 * sides are apart by far more than their errors; only a distance within 2^-40 (relative) of the radius is
 * asked of math.hypot itself. Returns 0 or 1, or -1 with a Python exception set. */
int arrived(PyObject *py_hypot_fn, double dx, double dy, double goal_radius) {
    double approx = hypot(dx, dy), margin = (approx > goal_radius ? approx : goal_radius) * 0x1p-40;
    if (approx > goal_radius + margin) return 0;
    if (approx < goal_radius - margin) return 1;
    double to_goal;
    if (py_hypot(py_hypot_fn, dx, dy, &to_goal) < 0) return -1;
    return to_goal <= goal_radius;
}

static void record_pose(double *row, Pose p) {
    row[0] = p.x;
    row[1] = p.y;
    row[2] = p.heading;
}

int run_episode(const Geometry *g, const Robot *r, const Physics *phys, Policy *policy, bitgen_t *noise_rng,
                double noise, Pose start, Recording *rec, PyObject *hypot, EpisodeOutcome *out) {
    /* Simulator.reset */
    Pose pose = start, odo = start;
    Drive drive = {0.0};
    Recovery recovery = {0, 1.0, 0};
    int64_t t_steps = 0, recovery_steps = 0, contact_steps = 0, collision_steps = 0;
    double path_length = 0.0;
    int reached = 0, done = 0;
    double contact = NAN; /* the reference's self._contact: None */
    Py_ssize_t nearest;
    double second;
    double free_space = nearest_parts(g, start.x, start.y, &nearest, &second) - r->reach;
    Observer o = {g, r, phys, noise_rng, noise, policy->kind != POLICY_UNIFORM || policy->plain};
    observe(&o, pose, odo);
    if (rec) {
        record_pose(rec->true_pose, pose);
        record_pose(rec->est_pose, odo);
    }
    double qualities[N_PATHS];
    /* sim.odometry.Odometry's scale: a step at full speed and full turn rate */
    const double odo_scale[3] = {r->max_speed * r->dt, r->max_speed * r->dt, r->max_turn * r->dt};

    while (!done) {
        double quality;
        int path = policy_choose(policy, &o.state, &quality, rec ? qualities : NULL);

        /* Simulator.step */
        double path_rad = py_radians((double)(((path + 180) % 360 + 360) % 360 - 180));
        double speed = speed_from_quality(quality, r->map_speed, r->full_speed_quality);
        double target, omega;
        drive_plan(r, path_rad, speed, &target, &omega);
        double turn;
        int recovering = recovery_override(r, &recovery, o.measured, target, drive.v, contact, &turn);
        if (recovering) {
            target = 0.0;
            omega = turn;
        }
        double v = drive_limit(r, &drive, target);
        omega = drive_turn_within_wheels(r, omega, v);
        double e[5];
        const double *odo_noise = NULL;
        if (noise > 0.0) {
            for (int k = 0; k < 5; k++) e[k] = noise * unit_draw(noise_rng, r->uniform);
            if (r->relative) {
                v *= 1.0 + e[0] * r->actuator_gain;
                omega *= 1.0 + e[1] * r->actuator_gain;
            } else {
                v += e[0] * r->actuator_gain * r->max_speed;
                omega += e[1] * r->actuator_gain * r->max_turn;
            }
            for (int k = 2; k < 5; k++) e[k] *= r->odometry_gain;
            odo_noise = e + 2;
        }

        Pose before = pose;
        Pose after = physics_advance(r, phys, v, omega, free_space);
        pose = after;
        double moved;
        if (py_hypot(hypot, after.x - before.x, after.y - before.y, &moved) < 0) return -1;
        path_length += moved;
        if (r->odometry_accumulates)
            odometry_update(&odo, before, after, odo_noise, r->relative ? NULL : odo_scale);
        else
            odometry_read(&odo, after, r->dest_x, r->dest_y, odo_noise);

        double clearance = nearest_parts(g, after.x, after.y, &nearest, &second);
        free_space = clearance - r->reach;
        double bearing = NAN;
        if (clearance - r->reach < r->contact_check_m) {
            Py_ssize_t only = second - r->reach >= r->contact_check_m ? nearest : -1;
            bearing = physics_contact_bearing(phys, after, only);
        }
        contact = bearing;
        int touching = !isnan(bearing);
        t_steps += 1;
        recovery_steps += recovering;
        contact_steps += touching;
        collision_steps += recovering || touching;

        if (policy->plain) { /* every shortcut off: math.hypot asked every step, as the reference asks it */
            double to_goal;
            if (py_hypot(hypot, after.x - r->dest_x, after.y - r->dest_y, &to_goal) < 0) return -1;
            reached = to_goal <= r->goal_radius;
        } else {
            reached = arrived(hypot, after.x - r->dest_x, after.y - r->dest_y, r->goal_radius);
            if (reached < 0) return -1;
        }
        done = reached || t_steps >= r->max_steps;
        observe(&o, pose, odo);
        if (rec) {
            int64_t k = t_steps - 1;
            record_pose(rec->true_pose + 3 * (k + 1), after);
            record_pose(rec->est_pose + 3 * (k + 1), odo);
            for (int s = 0; s < g->n_sonars; s++) rec->sonar[k * g->n_sonars + s] = o.measured[s];
            for (int i = 0; i < N_PATHS; i++) rec->quality[k * N_PATHS + i] = (float)qualities[i];
            rec->path[k] = (int16_t)path;
            rec->speed[k] = speed;
            rec->recovering[k] = (uint8_t)recovering;
            rec->contact[k] = (uint8_t)touching;
        }
    }
    out->steps = t_steps;
    out->recovery_steps = recovery_steps;
    out->contact_steps = contact_steps;
    out->collision_steps = collision_steps;
    out->path_length = path_length;
    out->reached = reached;
    out->end = pose;
    out->estimate = odo;
    out->drive_v = drive.v;
    return 0;
}
