/* kinematic.c - objects the program moves rather than the forces (a dead-reckoned remote entity,
 * a replay), and the whole state of an object read and set in one call (runtime.h, "kinematic
 * objects").  A kinematic object lives in the frozen run of the hot record, which the step's
 * kernels never touch, so it costs the step nothing and the kernels need no flag. */
#include <math.h>
#include <string.h>

#include "rt_internal.h"

npsoff_status npsoff_object_set_kinematic(npsoff_env *env, npsoff_object_id id, bool kinematic) {
    rt_object *o = rt_object_get(env, id);
    if (!o) return rt_stale("object");
    if (kinematic == ((o->flags & RT_KINEMATIC) != 0)) return NPSOFF_OK;
    uint32_t slot = (uint32_t)(o - env->objects);
    if (kinematic) {
        o->flags |= RT_KINEMATIC;
        env->nkinematic++;
    } else {
        o->flags &= ~(uint32_t)RT_KINEMATIC;
        env->nkinematic--;
    }
    rt_place(env, slot);
    /* Its cached resultant is summed again when it moves with the forces once more. */
    rt_mark_dirty(env, slot);
    return NPSOFF_OK;
}

npsoff_status npsoff_object_get_state(const npsoff_env *env, npsoff_object_id id, npsoff_object_state *out) {
    if (!out) return rt_null("the state");
    npsoff_status st = npsoff_object_get(env, id, NPSOFF_POSITION, out->position);
    if (st == NPSOFF_OK) st = npsoff_object_get_quaternion(env, id, out->orientation);
    if (st == NPSOFF_OK) st = npsoff_object_get(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, out->linear_velocity);
    if (st == NPSOFF_OK) st = npsoff_object_get(env, id, NPSOFF_ANGULAR_VELOCITY, out->angular_velocity);
    return st;
}

npsoff_status npsoff_object_set_state(npsoff_env *env, npsoff_object_id id, const npsoff_object_state *s) {
    if (!rt_object_get(env, id)) return rt_stale("object");
    if (!s) return rt_null("the state");
    if (!rt_finite3(s->position)) return rt_fail(NPSOFF_ERR_ARGUMENT, "the state's position is not finite");
    if (!rt_finite3(s->linear_velocity))
        return rt_fail(NPSOFF_ERR_ARGUMENT, "the state's linear velocity is not finite");
    if (!rt_finite3(s->angular_velocity))
        return rt_fail(NPSOFF_ERR_ARGUMENT, "the state's angular velocity is not finite");
    const double *q = s->orientation;
    double n = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
    if (!isfinite(n) || !(n > 0))
        return rt_fail(NPSOFF_ERR_ARGUMENT, "the state's quaternion is zero or not finite");
    /* Every value is good, so none of the setters below can refuse: the orientation first (it
     * keeps the origin and moves the centre of mass), then the origin, then the velocities. */
    npsoff_status st = npsoff_object_set_quaternion(env, id, q);
    if (st == NPSOFF_OK) st = npsoff_object_set(env, id, NPSOFF_POSITION, s->position);
    if (st == NPSOFF_OK) st = npsoff_object_set(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, s->linear_velocity);
    if (st == NPSOFF_OK) st = npsoff_object_set(env, id, NPSOFF_ANGULAR_VELOCITY, s->angular_velocity);
    return st;
}
