/* frame.c - axes, units, rotations and tensors between another format's frame and NPSOFF's
 * (frame.h). */
#include "frame.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

static const struct unit {
    const char *names[4];
    double metres;
} units[] = {
    {{"meters", "metres", "meter", "m"}, 1},
    {{"millimeters", "millimetres", "millimeter", "mm"}, 0.001},
    {{"centimeters", "centimetres", "centimeter", "cm"}, 0.01},
    {{"decimeters", "decimetres", "decimeter", "dm"}, 0.1},
    {{"kilometers", "kilometres", "kilometer", "km"}, 1000},
    {{"inches", "inch", "in", NULL}, 0.0254},
    {{"feet", "foot", "ft", NULL}, 0.3048},
    {{"yards", "yard", "yd", NULL}, 0.9144},
    {{"miles", "mile", "mi", NULL}, 1609.344},
};

double npsoff_length_unit(const char *word) {
    if (!word) return 0;
    for (size_t i = 0; i < sizeof units / sizeof units[0]; i++)
        for (int k = 0; k < 4 && units[i].names[k]; k++)
            if (strcasecmp(word, units[i].names[k]) == 0) return units[i].metres;
    return 0;
}

npsoff_axis npsoff_axis_parse(const char *w) {
    if (!w) return NPSOFF_AXIS_DEFAULT;
    int sign = 1;
    if (*w == '+' || *w == '-') sign = *w++ == '-' ? -1 : 1;
    if (w[0] == '\0' || w[1] != '\0') return NPSOFF_AXIS_DEFAULT;
    char c = w[0] | 0x20;
    int axis = c == 'x' ? 0 : c == 'y' ? 1 : c == 'z' ? 2 : -1;
    if (axis < 0) return NPSOFF_AXIS_DEFAULT;
    return (npsoff_axis)(NPSOFF_AXIS_POS_X + 2 * axis + (sign < 0));
}

static void axis_vec(npsoff_axis a, double v[3]) {
    v[0] = v[1] = v[2] = 0;
    int i = ((int)a - (int)NPSOFF_AXIS_POS_X) / 2;
    v[i] = ((int)a - (int)NPSOFF_AXIS_POS_X) % 2 ? -1 : 1;
}

bool frame_make(frame *f, const npsoff_interop_options *o, npsoff_axis def_up, npsoff_axis def_fwd,
                const char *def_unit, char *why, size_t why_size) {
    static const npsoff_interop_options none = {0};
    if (!o) o = &none;
    npsoff_axis up = o->up ? o->up : def_up, fwd = o->forward ? o->forward : def_fwd;
    if (((int)up - 1) / 2 == ((int)fwd - 1) / 2) {
        snprintf(why, why_size, "the up and forward axes must be two different axes (both are along %c)",
                 "xyz"[((int)up - 1) / 2]);
        return false;
    }
    const char *unit = o->units ? o->units : def_unit;
    double metres = npsoff_length_unit(unit);
    if (metres == 0) {
        snprintf(
            why, why_size,
            "'%s' is not a length unit offc knows (meters, centimeters, millimeters, kilometers, inches, "
            "feet, yards, miles, or m, cm, mm, km, in, ft, yd, mi)",
            unit);
        return false;
    }
    double scale = o->scale != 0 ? o->scale : 1;
    if (!(scale > 0) || !isfinite(scale)) {
        snprintf(why, why_size, "the scale must be a positive number");
        return false;
    }
    double F[3], U[3];
    axis_vec(fwd, F);
    axis_vec(up, U);
    double R[3] = {F[1] * U[2] - F[2] * U[1], F[2] * U[0] - F[0] * U[2], F[0] * U[1] - F[1] * U[0]};
    memcpy(f->m[0], F, sizeof F);
    memcpy(f->m[1], U, sizeof U);
    memcpy(f->m[2], R, sizeof R);
    f->factor = metres * scale;
    return true;
}

void frame_dir_in(const frame *f, const double p[3], double out[3]) {
    double r[3];
    for (int i = 0; i < 3; i++)
        r[i] = f->m[i][0] * p[0] + f->m[i][1] * p[1] + f->m[i][2] * p[2];
    memcpy(out, r, sizeof r);
}

void frame_dir_out(const frame *f, const double p[3], double out[3]) {
    double r[3];
    for (int i = 0; i < 3; i++)
        r[i] = f->m[0][i] * p[0] + f->m[1][i] * p[1] + f->m[2][i] * p[2];
    memcpy(out, r, sizeof r);
}

void frame_point_in(const frame *f, const double p[3], double out[3]) {
    frame_dir_in(f, p, out);
    for (int i = 0; i < 3; i++)
        out[i] *= f->factor;
}

void frame_point_out(const frame *f, const double p[3], double out[3]) {
    frame_dir_out(f, p, out);
    for (int i = 0; i < 3; i++)
        out[i] /= f->factor;
}

static void mul(const double a[3][3], const double b[3][3], double c[3][3]) {
    double t[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            t[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
    memcpy(c, t, sizeof t);
}

static void transpose(const double a[3][3], double t[3][3]) {
    double r[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            r[i][j] = a[j][i];
    memcpy(t, r, sizeof r);
}

void frame_euler_to_matrix(const double rpy[3], double r[3][3]) {
    double cr = cos(rpy[0]), sr = sin(rpy[0]), cy = cos(rpy[1]), sy = sin(rpy[1]), cp = cos(rpy[2]),
           sp = sin(rpy[2]);
    double rx[3][3] = {{1, 0, 0}, {0, cr, -sr}, {0, sr, cr}};
    double ry[3][3] = {{cy, 0, sy}, {0, 1, 0}, {-sy, 0, cy}};
    double rz[3][3] = {{cp, -sp, 0}, {sp, cp, 0}, {0, 0, 1}};
    double t[3][3];
    mul(FRAME_C3(rz), FRAME_C3(rx), t);
    mul(FRAME_C3(ry), FRAME_C3(t), r);
}

void frame_matrix_to_euler(const double r[3][3], double rpy[3]) {
    double s = r[1][0] > 1 ? 1 : r[1][0] < -1 ? -1 : r[1][0];
    rpy[2] = asin(s);
    if (fabs(s) < 1 - 1e-12) {
        rpy[0] = atan2(-r[1][2], r[1][1]);
        rpy[1] = atan2(-r[2][0], r[0][0]);
    } else {
        rpy[0] = 0;
        rpy[1] = atan2(r[0][2], r[2][2]);
    }
    for (int i = 0; i < 3; i++)
        if (rpy[i] == 0) rpy[i] = 0; /* no -0 */
}

void frame_quat_to_matrix(const double q_in[4], double r[3][3]) {
    double n = sqrt(q_in[0] * q_in[0] + q_in[1] * q_in[1] + q_in[2] * q_in[2] + q_in[3] * q_in[3]);
    double x = q_in[0] / n, y = q_in[1] / n, z = q_in[2] / n, w = q_in[3] / n;
    r[0][0] = 1 - 2 * (y * y + z * z);
    r[0][1] = 2 * (x * y - z * w);
    r[0][2] = 2 * (x * z + y * w);
    r[1][0] = 2 * (x * y + z * w);
    r[1][1] = 1 - 2 * (x * x + z * z);
    r[1][2] = 2 * (y * z - x * w);
    r[2][0] = 2 * (x * z - y * w);
    r[2][1] = 2 * (y * z + x * w);
    r[2][2] = 1 - 2 * (x * x + y * y);
}

void frame_matrix_to_quat(const double r[3][3], double q[4]) {
    double tr = r[0][0] + r[1][1] + r[2][2];
    if (tr > 0) {
        double s = sqrt(tr + 1) * 2;
        q[3] = s / 4;
        q[0] = (r[2][1] - r[1][2]) / s;
        q[1] = (r[0][2] - r[2][0]) / s;
        q[2] = (r[1][0] - r[0][1]) / s;
    } else if (r[0][0] > r[1][1] && r[0][0] > r[2][2]) {
        double s = sqrt(1 + r[0][0] - r[1][1] - r[2][2]) * 2;
        q[3] = (r[2][1] - r[1][2]) / s;
        q[0] = s / 4;
        q[1] = (r[0][1] + r[1][0]) / s;
        q[2] = (r[0][2] + r[2][0]) / s;
    } else if (r[1][1] > r[2][2]) {
        double s = sqrt(1 + r[1][1] - r[0][0] - r[2][2]) * 2;
        q[3] = (r[0][2] - r[2][0]) / s;
        q[0] = (r[0][1] + r[1][0]) / s;
        q[1] = s / 4;
        q[2] = (r[1][2] + r[2][1]) / s;
    } else {
        double s = sqrt(1 + r[2][2] - r[0][0] - r[1][1]) * 2;
        q[3] = (r[1][0] - r[0][1]) / s;
        q[0] = (r[0][2] + r[2][0]) / s;
        q[1] = (r[1][2] + r[2][1]) / s;
        q[2] = s / 4;
    }
    if (q[3] < 0)
        for (int i = 0; i < 4; i++)
            q[i] = -q[i];
    double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (int i = 0; i < 4; i++)
        q[i] = q[i] / n == 0 ? 0.0 : q[i] / n;
}

void frame_conjugate(const double m[3][3], const double b[3][3], double a[3][3]) {
    double mt[3][3], t[3][3];
    transpose(m, mt);
    mul(b, FRAME_C3(mt), t);
    mul(m, FRAME_C3(t), a);
}

void frame_conjugate_t(const double m[3][3], const double b[3][3], double a[3][3]) {
    double mt[3][3], t[3][3];
    transpose(m, mt);
    mul(b, m, t);
    mul(FRAME_C3(mt), FRAME_C3(t), a);
}

void frame_eigen(const double a_in[3][3], double d[3], double v[3][3]) {
    double a[3][3];
    memcpy(a, a_in, sizeof a);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            v[i][j] = i == j;
    for (int sweep = 0; sweep < 64; sweep++) {
        double off = fabs(a[0][1]) + fabs(a[0][2]) + fabs(a[1][2]);
        double scale = fabs(a[0][0]) + fabs(a[1][1]) + fabs(a[2][2]);
        if (off <= 1e-300 || off <= scale * 1e-17) break;
        for (int p = 0; p < 2; p++)
            for (int q = p + 1; q < 3; q++) {
                if (a[p][q] == 0) continue;
                double theta = (a[q][q] - a[p][p]) / (2 * a[p][q]);
                double t = (theta >= 0 ? 1 : -1) / (fabs(theta) + sqrt(theta * theta + 1));
                double c = 1 / sqrt(t * t + 1), s = t * c;
                for (int k = 0; k < 3; k++) {
                    double akp = a[k][p], akq = a[k][q];
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for (int k = 0; k < 3; k++) {
                    double apk = a[p][k], aqk = a[q][k];
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                for (int k = 0; k < 3; k++) {
                    double vkp = v[k][p], vkq = v[k][q];
                    v[k][p] = c * vkp - s * vkq;
                    v[k][q] = s * vkp + c * vkq;
                }
            }
    }
    for (int i = 0; i < 3; i++)
        d[i] = a[i][i];
    double det = v[0][0] * (v[1][1] * v[2][2] - v[1][2] * v[2][1]) -
                 v[0][1] * (v[1][0] * v[2][2] - v[1][2] * v[2][0]) +
                 v[0][2] * (v[1][0] * v[2][1] - v[1][1] * v[2][0]);
    if (det < 0)
        for (int k = 0; k < 3; k++)
            v[k][2] = -v[k][2];
}

static const frame_convention conventions[] = {
    {"gltf", NPSOFF_AXIS_POS_Y, NPSOFF_AXIS_POS_Z, "meters"},
    {"glb", NPSOFF_AXIS_POS_Y, NPSOFF_AXIS_POS_Z, "meters"},
    {"obj", NPSOFF_AXIS_POS_Y, NPSOFF_AXIS_NEG_Z, "meters"},
    {"stl", NPSOFF_AXIS_POS_Z, NPSOFF_AXIS_POS_Y, "millimeters"},
    {"ply", NPSOFF_AXIS_POS_Z, NPSOFF_AXIS_POS_Y, "meters"},
    {"off", NPSOFF_AXIS_POS_Y, NPSOFF_AXIS_NEG_Z, "meters"},
    {"fbx", NPSOFF_AXIS_POS_Y, NPSOFF_AXIS_POS_Z, "centimeters"},
};
static const frame_convention other = {"", NPSOFF_AXIS_POS_Y, NPSOFF_AXIS_POS_Z, "meters"};

const frame_convention *frame_convention_of(const char *ext) {
    for (size_t i = 0; i < sizeof conventions / sizeof conventions[0]; i++)
        if (strcasecmp(ext, conventions[i].ext) == 0) return &conventions[i];
    return &other;
}

const char *frame_extension(const char *path) {
    const char *slash = strrchr(path, '/'), *dot = strrchr(path, '.');
    return dot && (!slash || dot > slash) ? dot + 1 : "";
}
