/* The robot's body in pymunk's Chipmunk space: sim/physics.py's World.advance and World.contact_bearing.
 *
 * The same Chipmunk calls the reference makes through pymunk, in the same order, on the same space: the
 * world (its space, static shapes and the episode's body) is still built and placed by sim.physics.World.
 */
#include "engine.h"

static const double PI = 3.14159265358979323846;

static Pose body_pose(const Physics *p) {
    cpVect v = p->cp->body_get_position(p->body);
    Pose pose = {v.x, v.y, p->cp->body_get_angle(p->body)};
    return pose;
}

/* sim.physics.World.advance */
Pose physics_advance(const Robot *r, const Physics *p, double v, double omega, double clearance) {
    double dt = r->dt;
    double travel = fabs(v) * dt + fabs(omega) * dt * r->turn_sweep;
    int64_t substeps = 1;
    if (travel > 0 && clearance < travel + r->substep_travel_m) {
        int64_t n = (int64_t)ceil(travel / r->substep_travel_m);
        substeps = n < r->max_substeps ? n : r->max_substeps;
    }
    double h = dt / (double)substeps;
    double a = p->cp->body_get_angle(p->body);
    cpVect velocity = {v * cos(a), v * sin(a)};
    p->cp->body_set_velocity(p->body, velocity);
    p->cp->body_set_angular_velocity(p->body, omega);
    for (int64_t k = 0; k < substeps; k++) p->cp->space_step(p->space, h);
    return body_pose(p);
}

/* sim.physics.World._bearing */
static double bearing_from_nose(double px, double py, Pose pose) {
    return py_mod(atan2(py - pose.y, px - pose.x) - pose.heading + PI, 2 * PI) - PI;
}

typedef struct {
    const Physics *p;
    int found;
    double x, y;
} QueryHit;

/* pymunk's Space.shape_query lists the hits in Chipmunk's callback order; the reference takes the first
 * obstacle with contact points. */
static void on_hit(void *shape, cpContactPointSet *points, void *data) {
    QueryHit *hit = data;
    if (hit->found || shape == NULL) return;
    if (hit->p->cp->shape_get_collision_type(shape) != 2 /* sim.physics.OBSTACLE */) return;
    if (points->count <= 0) return;
    hit->found = 1;
    hit->x = points->points[0].pointA.x;
    hit->y = points->points[0].pointA.y;
}

/* sim.physics.World.contact_bearing */
double physics_contact_bearing(const Physics *p, Pose pose, Py_ssize_t only) {
    if (only >= 0) {
        cpContactPointSet contact = p->cp->shapes_collide(p->shape, p->parts[only]);
        if (!contact.count) return NAN;
        return bearing_from_nose(contact.points[0].pointA.x, contact.points[0].pointA.y, pose);
    }
    QueryHit hit = {p, 0, 0.0, 0.0};
    p->cp->space_shape_query(p->space, p->shape, on_hit, &hit);
    return hit.found ? bearing_from_nose(hit.x, hit.y, pose) : NAN;
}
