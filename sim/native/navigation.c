/* The navigation layer's arithmetic: sim/state.py, sim/drive.py, sim/recovery.py and sim/odometry.py.
 *
 * The reference runs these in Python floats (IEEE doubles) and CPython's math module, which calls the C
 * library for cos, sin and atan2; the same calls here give the same numbers. Python's `%` on floats and
 * math.degrees / math.radians are reproduced from CPython's own definitions.
 */
#include "engine.h"

/* CPython's float_rem (Objects/floatobject.c): fmod, then the sign of the divisor. */
double py_mod(double vx, double wx) {
    double mod = fmod(vx, wx);
    if (mod) {
        if ((wx < 0) != (mod < 0)) mod += wx;
    } else {
        mod = copysign(0.0, wx);
    }
    return mod;
}

/* CPython's math.degrees and math.radians: one product with a constant folded from Py_MATH_PI. */
static const double RAD_TO_DEG = 180.0 / 3.14159265358979323846264338327950288;
static const double DEG_TO_RAD = 3.14159265358979323846264338327950288 / 180.0;
double py_degrees(double rad) { return rad * RAD_TO_DEG; }
double py_radians(double deg) { return deg * DEG_TO_RAD; }

/* sim.state.PathStateBuilder.update and sim.state._fill */
AVX2_CODE
void path_state(const Geometry *g, const double *readings, double ex, double ey, double eh, double dest_x,
                double dest_y, PathState *st) {
    double dx = dest_x - ex, dy = dest_y - ey;
    double bearing = py_degrees(atan2(dy, dx) - eh);
    bearing = py_mod(bearing + 180.0, 360.0) - 180.0;
    st->bearing = bearing;
    st->from_bearing = 1;
    /* distance[i] = readings[path_sonar[i]], a sector (a run of paths on one sonar) at a time: a fill the
     * compiler vectorises, where the gather path by path stalled on its loads */
    for (int k = 0; k < g->n_sectors; k++) {
        double d = readings[g->path_sonar[g->sector_lo[k]]];
        for (int i = g->sector_lo[k]; i <= g->sector_hi[k]; i++) st->distance[i] = d;
    }
    if (-180.0 <= bearing && bearing <= 180.0) {
        for (int i = 0; i < N_PATHS; i++) {
            double a = (double)i - bearing + 180.0;
            st->heading_diff[i] = (a >= 360.0 ? a - 360.0 : a) - 180.0;
        }
    } else {
        for (int i = 0; i < N_PATHS; i++) st->heading_diff[i] = py_mod((double)i - bearing + 180.0, 360.0) - 180.0;
    }
}

/* sim.drive.speed_from_quality */
double speed_from_quality(double quality, double max_speed, double full_speed_quality) {
    double q = quality > 0.0 ? quality : 0.0;
    double f = q / full_speed_quality;
    return max_speed * (f < 1.0 ? f : 1.0);
}

/* sim.drive.Drive.plan */
void drive_plan(const Robot *r, double path_rad, double speed, double *target, double *omega) {
    double turn = r->max_turn;
    double w = path_rad / r->turn_time_s;
    w = w < turn ? w : turn;
    w = w > -turn ? w : -turn;
    double t = fabs(path_rad) < r->forward_cone_rad ? speed * cos(path_rad) : 0.0;
    double wheel = r->max_speed - fabs(w) * r->half_axle;
    *target = wheel < t ? wheel : t;
    *omega = w;
}

/* sim.drive.Drive.turn_within_wheels */
double drive_turn_within_wheels(const Robot *r, double omega, double v) {
    double cap = (r->max_speed - v) / r->half_axle;
    return (-cap <= omega && omega <= cap) ? omega : (omega > 0 ? cap : -cap);
}

/* sim.drive.Drive.limit */
double drive_limit(const Robot *r, Drive *d, double target) {
    double v = d->v;
    if (target >= v) {
        double up = v + r->accel_step;
        v = up < target ? up : target;
    } else {
        double down = v - r->decel_step;
        v = down > target ? down : target;
    }
    d->v = v > 0.0 ? v : 0.0;
    return d->v;
}

/* numpy's pairwise summation (DOUBLE_pairwise_sum), as np.add.reduce uses it for a small float64 array:
 * the first element, plus the pairwise sum of the rest. */
static double pairwise_sum(const double *a, int n) {
    if (n < 8) {
        double res = 0.;
        for (int i = 0; i < n; i++) res += a[i];
        return res;
    }
    if (n <= 128) {
        double r[8];
        for (int k = 0; k < 8; k++) r[k] = a[k];
        int i;
        for (i = 8; i < n - (n % 8); i += 8)
            for (int k = 0; k < 8; k++) r[k] += a[i + k];
        double res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for (; i < n; i++) res += a[i];
        return res;
    }
    int n2 = n / 2;
    n2 -= n2 % 8;
    return pairwise_sum(a, n2) + pairwise_sum(a + n2, n - n2);
}

/* sim.recovery._mean: float(np.add.reduce(readings[indices])) / indices.size */
static double mean_of(const double *readings, const int *indices, int n) {
    if (n == 0) return 0.0;
    double picked[MAX_SONARS];
    for (int k = 0; k < n; k++) picked[k] = readings[indices[k]];
    return (picked[0] + pairwise_sum(picked + 1, n - 1)) / (double)n;
}

/* sim.recovery.CollisionRecovery.override */
int recovery_override(const Robot *r, Recovery *rec, const double *readings, double target, double v,
                      double contact, double *turn) {
    double front = readings[r->front[0]]; /* Python's min(): the first of equals */
    for (int k = 1; k < r->n_front; k++)
        if (readings[r->front[k]] < front) front = readings[r->front[k]];
    int touching = !isnan(contact);
    int blocked = touching && fabs(contact) < 3.14159265358979323846 / 2;
    if (!rec->active) {
        if (target <= 0.0 || (front >= r->stop + v * v * r->half_over_decel && !blocked)) return 0;
        rec->active = 1;
        rec->steps = 0;
        if (blocked && fabs(contact) > 1e-3) {
            rec->direction = contact > 0 ? -1.0 : 1.0;
        } else {
            double left = mean_of(readings, r->left, r->n_left);
            double right = mean_of(readings, r->right, r->n_right);
            rec->direction = left >= right ? 1.0 : -1.0;
        }
    } else if ((front > r->release && !blocked) || rec->steps >= r->recovery_max_steps) {
        rec->active = 0;
        return 0;
    }
    rec->steps += 1;
    *turn = rec->direction * r->turn;
    return 1;
}

/* sim.odometry.Odometry.update */
void odometry_update(Pose *odo, Pose before, Pose after, const double *noise, const double *scale) {
    double dx = after.x - before.x, dy = after.y - before.y;
    double c = cos(before.heading), s = sin(before.heading);
    double forward = c * dx + s * dy;
    double side = -s * dx + c * dy;
    double turn = after.heading - before.heading;
    if (noise && !scale) {
        forward *= 1.0 + noise[0];
        side *= 1.0 + noise[1];
        turn *= 1.0 + noise[2];
    } else if (noise) {
        forward += noise[0] * scale[0];
        side += noise[1] * scale[1];
        turn += noise[2] * scale[2];
    }
    c = cos(odo->heading);
    s = sin(odo->heading);
    odo->x += c * forward - s * side;
    odo->y += s * forward + c * side;
    odo->heading += turn;
}

/* sim.odometry.Odometry.read: the pose read afresh, its destination distance and bearing disturbed */
void odometry_read(Pose *odo, Pose truth, double dest_x, double dest_y, const double *noise) {
    if (!noise) {
        *odo = truth;
        return;
    }
    double dx = dest_x - truth.x, dy = dest_y - truth.y;
    const double pi = 3.141592653589793; /* Python's math.pi; -std=c11 has no M_PI */
    double bearing = py_mod(atan2(dy, dx) - truth.heading + pi, 2.0 * pi) - pi;
    double k = 1.0 + noise[0];
    odo->x = dest_x - k * dx;
    odo->y = dest_y - k * dy;
    odo->heading = truth.heading - bearing * noise[1];
}
