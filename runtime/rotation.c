/* rotation.c - orientations: (roll, yaw, pitch) <-> unit quaternion, rotation matrices, and
 * rotating vectors, for the API and the constraint pass (the step's kernels inline their own).
 * Convention (formats/npsoff.md section 6): R = R_Y(yaw) R_Z(pitch) R_X(roll), world from
 * object; the quaternion is (w, x, y, z) with R v = q v q*. */
#include <math.h>

#include "../common/inertia.h"
#include "rt_internal.h"

/* q = q_Y(yaw) * q_Z(pitch) * q_X(roll), multiplied out. */
void npsoff_quat_from_euler(const double rollyawpitch[3], double q[4]) {
    double hr = 0.5 * rollyawpitch[0], hy = 0.5 * rollyawpitch[1], hp = 0.5 * rollyawpitch[2];
    double cr = cos(hr), sr = sin(hr), cy = cos(hy), sy = sin(hy), cp = cos(hp), sp = sin(hp);
    q[0] = cr * cy * cp - sr * sy * sp;
    q[1] = sr * cy * cp + cr * sy * sp;
    q[2] = cr * sy * cp + sr * cy * sp;
    q[3] = cr * cy * sp - sr * sy * cp;
}

void rt_quat_to_matrix(const double q[4], double r[3][3]) {
    double w = q[0], x = q[1], y = q[2], z = q[3];
    r[0][0] = 1 - 2 * (y * y + z * z);
    r[0][1] = 2 * (x * y - w * z);
    r[0][2] = 2 * (x * z + w * y);
    r[1][0] = 2 * (x * y + w * z);
    r[1][1] = 1 - 2 * (x * x + z * z);
    r[1][2] = 2 * (y * z - w * x);
    r[2][0] = 2 * (x * z - w * y);
    r[2][1] = 2 * (y * z + w * x);
    r[2][2] = 1 - 2 * (x * x + y * y);
}

/* From R = R_Y R_Z R_X: R[1][0] = sin(pitch); R[0][0] = cos(yaw) cos(pitch), R[2][0] =
 * -sin(yaw) cos(pitch); R[1][1] = cos(pitch) cos(roll), R[1][2] = -cos(pitch) sin(roll).
 * Pitch comes from atan2 rather than asin, which loses half the digits near +-pi/2.  At
 * gimbal lock (cos(pitch) = 0) only yaw +- roll is defined: roll is reported as 0. */
void npsoff_euler_from_quat(const double q[4], double rollyawpitch[3]) {
    double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    double u[4] = {1, 0, 0, 0};
    if (n > 0 && isfinite(n))
        for (int i = 0; i < 4; i++)
            u[i] = q[i] / n;
    double r[3][3];
    rt_quat_to_matrix(u, r);
    double cp = sqrt(r[0][0] * r[0][0] + r[2][0] * r[2][0]);
    double roll, yaw, pitch = atan2(r[1][0], cp);
    if (cp > 1e-12) {
        yaw = atan2(-r[2][0], r[0][0]);
        roll = atan2(-r[1][2], r[1][1]);
    } else {
        /* sin(pitch) = +1: R[2][1] = sin(yaw + roll), R[2][2] = cos(yaw + roll);
         * sin(pitch) = -1: R[2][1] = sin(roll - yaw), R[2][2] = cos(roll - yaw). */
        roll = 0;
        yaw = r[1][0] > 0 ? atan2(r[2][1], r[2][2]) : atan2(-r[2][1], r[2][2]);
    }
    /* atan2 gives [-pi, pi]; the documented range is (-pi, pi]. */
    if (roll == -RT_PI) roll = RT_PI;
    if (yaw == -RT_PI) yaw = RT_PI;
    rollyawpitch[0] = roll;
    rollyawpitch[1] = yaw;
    rollyawpitch[2] = pitch;
}

void rt_quat_normalize(double q[4]) {
    double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (int i = 0; i < 4; i++)
        q[i] /= n;
}

/* R v = v + 2 w (u x v) + 2 u x (u x v), u the vector part: 15 multiplies, no matrix. */
void rt_rotate(const double q[4], const double v[3], double out[3]) {
    double w = q[0], ux = q[1], uy = q[2], uz = q[3];
    double tx = 2 * (uy * v[2] - uz * v[1]);
    double ty = 2 * (uz * v[0] - ux * v[2]);
    double tz = 2 * (ux * v[1] - uy * v[0]);
    out[0] = v[0] + w * tx + (uy * tz - uz * ty);
    out[1] = v[1] + w * ty + (uz * tx - ux * tz);
    out[2] = v[2] + w * tz + (ux * ty - uy * tx);
}

void rt_rotate_inv(const double q[4], const double v[3], double out[3]) {
    const double c[4] = {q[0], -q[1], -q[2], -q[3]};
    rt_rotate(c, v, out);
}

void rt_quat_mul(const double a[4], const double b[4], double out[4]) {
    double w = a[0] * b[0] - (a[1] * b[1] + a[2] * b[2] + a[3] * b[3]);
    double x = a[0] * b[1] + a[1] * b[0] + (a[2] * b[3] - a[3] * b[2]);
    double y = a[0] * b[2] + a[2] * b[0] + (a[3] * b[1] - a[1] * b[3]);
    double z = a[0] * b[3] + a[3] * b[0] + (a[1] * b[2] - a[2] * b[1]);
    out[0] = w, out[1] = x, out[2] = y, out[3] = z;
}

static const rt_object *object_at(const npsoff_env *env, uint32_t d) {
    return &env->objects[env->dense_slot[d]];
}

/* world from object = (world from principal) (principal from object) = q_hot axes*. */
void rt_quat_get(const npsoff_env *env, uint32_t d, double q[4]) {
    double h[4];
    for (int k = 0; k < 4; k++)
        h[k] = *rt_hot(env, RT_QW + k, d);
    const rt_object *o = object_at(env, d);
    if (o->flags & RT_TURNED) {
        const double c[4] = {o->axes[0], -o->axes[1], -o->axes[2], -o->axes[3]};
        rt_quat_mul(h, c, q);
    } else {
        for (int k = 0; k < 4; k++)
            q[k] = h[k];
    }
}

void rt_quat_put(npsoff_env *env, uint32_t d, const double q[4]) {
    double h[4];
    const rt_object *o = object_at(env, d);
    if (o->flags & RT_TURNED)
        rt_quat_mul(q, o->axes, h);
    else
        for (int k = 0; k < 4; k++)
            h[k] = q[k];
    for (int k = 0; k < 4; k++)
        *rt_hot(env, RT_QW + k, d) = h[k];
}

void rt_omega_get(const npsoff_env *env, uint32_t d, double w[3]) {
    double h[3];
    for (int k = 0; k < 3; k++)
        h[k] = *rt_hot(env, RT_WX + k, d);
    const rt_object *o = object_at(env, d);
    if (o->flags & RT_TURNED)
        rt_rotate(o->axes, h, w);
    else
        for (int k = 0; k < 3; k++)
            w[k] = h[k];
}

void rt_omega_put(npsoff_env *env, uint32_t d, const double w[3]) {
    double h[3];
    const rt_object *o = object_at(env, d);
    if (o->flags & RT_TURNED)
        rt_rotate_inv(o->axes, w, h);
    else
        for (int k = 0; k < 3; k++)
            h[k] = w[k];
    for (int k = 0; k < 3; k++)
        *rt_hot(env, RT_WX + k, d) = h[k];
}

/* ---- principal axes ---- */

/* The unit quaternion of a rotation matrix, from its largest diagonal combination (so the
 * divisor is at least 1/2), with w >= 0. */
static void quat_from_matrix(const double r[3][3], double q[4]) {
    double tr = r[0][0] + r[1][1] + r[2][2];
    if (tr >= r[0][0] && tr >= r[1][1] && tr >= r[2][2]) {
        double w = 0.5 * sqrt(1 + tr), k = 0.25 / w;
        q[0] = w, q[1] = (r[2][1] - r[1][2]) * k, q[2] = (r[0][2] - r[2][0]) * k,
        q[3] = (r[1][0] - r[0][1]) * k;
    } else if (r[0][0] >= r[1][1] && r[0][0] >= r[2][2]) {
        double x = 0.5 * sqrt(1 + r[0][0] - r[1][1] - r[2][2]), k = 0.25 / x;
        q[0] = (r[2][1] - r[1][2]) * k, q[1] = x, q[2] = (r[0][1] + r[1][0]) * k,
        q[3] = (r[0][2] + r[2][0]) * k;
    } else if (r[1][1] >= r[2][2]) {
        double y = 0.5 * sqrt(1 - r[0][0] + r[1][1] - r[2][2]), k = 0.25 / y;
        q[0] = (r[0][2] - r[2][0]) * k, q[1] = (r[0][1] + r[1][0]) * k, q[2] = y,
        q[3] = (r[1][2] + r[2][1]) * k;
    } else {
        double z = 0.5 * sqrt(1 - r[0][0] - r[1][1] + r[2][2]), k = 0.25 / z;
        q[0] = (r[1][0] - r[0][1]) * k, q[1] = (r[0][2] + r[2][0]) * k, q[2] = (r[1][2] + r[2][1]) * k,
        q[3] = z;
    }
    if (q[0] < 0)
        for (int i = 0; i < 4; i++)
            q[i] = -q[i];
    rt_quat_normalize(q);
}

/* The principal frame of an inertia tensor: common/inertia.c's Jacobi decomposition (the one
 * the compiler's rule uses), its eigenvectors turned into a quaternion. */
bool rt_principal(const double s[6], double axes[4], double moment[3]) {
    double v[3][3];
    bool settled = common_sym3_eigen(s, moment, v);
    if (!settled) return false;
    for (int k = 0; k < 3; k++)
        if (!(moment[k] > 0) || !isfinite(moment[k])) return false;
    if (v[0][1] == 0 && v[0][2] == 0 && v[1][0] == 0 && v[1][2] == 0 && v[2][0] == 0 && v[2][1] == 0) {
        axes[0] = 1, axes[1] = axes[2] = axes[3] = 0; /* no turn: the object's own axes, exactly */
        return true;
    }
    /* Jacobi rotations are proper: det v = +1 up to rounding. */
    quat_from_matrix((const double(*)[3])v, axes);
    return true;
}

/* ---- the object's transforms, for a renderer ---- */

/* World from object: [R | o] with o the origin's world position (not the centre of mass). */
npsoff_status npsoff_object_matrix(const npsoff_env *env, npsoff_object_id id, double m[16]) {
    const rt_object *o = rt_object_get(env, id);
    if (!o) return rt_stale("object");
    if (!m) return rt_null("the matrix");
    double q[4], r[3][3], rc[3];
    rt_quat_get(env, o->dense, q);
    rt_quat_to_matrix(q, r);
    rt_rotate(q, o->com, rc);
    for (int col = 0; col < 3; col++) {
        for (int row = 0; row < 3; row++)
            m[col * 4 + row] = r[row][col];
        m[col * 4 + 3] = 0;
        m[12 + col] = *rt_hot(env, RT_PX + col, o->dense) - rc[col];
    }
    m[15] = 1;
    return NPSOFF_OK;
}

/* Eye from world, for a camera at the viewpoint looking along the object's +X, +Y up.  The
 * eye frame is OpenGL's (looking down -Z): eye = C R^T (x - e), where e is the viewpoint in
 * the world and C takes object +X to -Z, +Y to +Y, +Z to +X, so the rows of C R^T are the
 * world directions of object +Z, +Y and -X. */
npsoff_status npsoff_object_view_matrix(const npsoff_env *env, npsoff_object_id id, double m[16]) {
    const rt_object *o = rt_object_get(env, id);
    if (!o) return rt_stale("object");
    if (!m) return rt_null("the matrix");
    double q[4], r[3][3], rel[3], e[3];
    rt_quat_get(env, o->dense, q);
    rt_quat_to_matrix(q, r);
    for (int k = 0; k < 3; k++)
        rel[k] = o->viewpoint[k] - o->com[k];
    rt_rotate(q, rel, e);
    for (int k = 0; k < 3; k++)
        e[k] += *rt_hot(env, RT_PX + k, o->dense);
    double rows[3][3];
    for (int k = 0; k < 3; k++) {
        rows[0][k] = r[k][2];
        rows[1][k] = r[k][1];
        rows[2][k] = -r[k][0];
    }
    for (int row = 0; row < 3; row++) {
        for (int col = 0; col < 3; col++)
            m[col * 4 + row] = rows[row][col];
        m[12 + row] = -(rows[row][0] * e[0] + rows[row][1] * e[1] + rows[row][2] * e[2]);
        m[row * 4 + 3] = 0;
    }
    m[15] = 1;
    return NPSOFF_OK;
}
