/* inertia.c - the rule for a possible inertia tensor and the principal axes (inertia.h). */
#include "inertia.h"

#include <math.h>
#include <stdio.h>

/* Cyclic Jacobi: each rotation in the (p, q) plane zeroes a[p][q]; the product of the
 * rotations, v, has the eigenvectors for columns, so a = v diag v^T.  A 3x3 settles in a
 * handful of sweeps; an off-diagonal under 1e-17 of the diagonal counts as zero.  (The
 * runtime's principal frame is built from this: its arithmetic decides the bits of every
 * trajectory of a body with products of inertia.) */
bool common_sym3_eigen(const double s[6], double values[3], double v[3][3]) {
    for (int k = 0; k < 6; k++)
        if (!isfinite(s[k])) return false;
    double a[3][3] = {{s[0], s[1], s[2]}, {s[1], s[3], s[4]}, {s[2], s[4], s[5]}};
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            v[i][j] = i == j ? 1 : 0;
    static const int plane[3][2] = {{0, 1}, {0, 2}, {1, 2}};
    bool settled = false;
    for (int sweep = 0; sweep < 32 && !settled; sweep++) {
        double diag = fabs(a[0][0]) + fabs(a[1][1]) + fabs(a[2][2]);
        settled = true;
        for (int k = 0; k < 3; k++) {
            int p = plane[k][0], q = plane[k][1];
            double apq = a[p][q];
            if (fabs(apq) <= 1e-17 * diag) {
                a[p][q] = a[q][p] = 0;
                continue;
            }
            settled = false;
            /* tan of the turn: the smaller root of t^2 + 2 theta t - 1 = 0 */
            double theta = (a[q][q] - a[p][p]) / (2 * apq);
            double t = fabs(theta) > 1e150 ? 0.5 / fabs(theta) : 1 / (fabs(theta) + sqrt(theta * theta + 1));
            if (theta < 0) t = -t;
            double c = 1 / sqrt(t * t + 1), sn = t * c;
            for (int i = 0; i < 3; i++) {
                double x = a[i][p], y = a[i][q];
                a[i][p] = c * x - sn * y;
                a[i][q] = sn * x + c * y;
            }
            for (int i = 0; i < 3; i++) {
                double x = a[p][i], y = a[q][i];
                a[p][i] = c * x - sn * y;
                a[q][i] = sn * x + c * y;
            }
            a[p][q] = a[q][p] = 0;
            for (int i = 0; i < 3; i++) {
                double x = v[i][p], y = v[i][q];
                v[i][p] = c * x - sn * y;
                v[i][q] = sn * x + c * y;
            }
        }
    }
    for (int k = 0; k < 3; k++)
        values[k] = a[k][k];
    return settled;
}

common_inertia_verdict common_inertia_check(const double in[3][3], double tol, double *moments) {
    double m[3] = {NAN, NAN, NAN};
    common_inertia_verdict verdict = COMMON_INERTIA_OK;
    double scale = 0;
    for (int i = 0; i < 3 && verdict == COMMON_INERTIA_OK; i++)
        for (int j = 0; j < 3; j++) {
            if (!isfinite(in[i][j])) {
                verdict = COMMON_INERTIA_NOT_FINITE;
                break;
            }
            if (fabs(in[i][j]) > scale) scale = fabs(in[i][j]);
        }
    for (int i = 0; i < 3 && verdict == COMMON_INERTIA_OK; i++)
        for (int j = i + 1; j < 3; j++)
            if (fabs(in[i][j] - in[j][i]) > tol * scale) verdict = COMMON_INERTIA_NOT_SYMMETRIC;
    if (verdict == COMMON_INERTIA_OK) {
        const double s[6] = {in[0][0], 0.5 * (in[0][1] + in[1][0]), 0.5 * (in[0][2] + in[2][0]),
                             in[1][1], 0.5 * (in[1][2] + in[2][1]), in[2][2]};
        double v[3][3], e[3];
        if (!common_sym3_eigen(s, e, v)) {
            verdict = COMMON_INERTIA_DEGENERATE; /* finite, yet the sweeps did not settle */
        } else {
            /* ascending */
            for (int i = 0; i < 3; i++)
                for (int j = i + 1; j < 3; j++)
                    if (e[j] < e[i]) {
                        double t = e[i];
                        e[i] = e[j];
                        e[j] = t;
                    }
            for (int k = 0; k < 3; k++)
                m[k] = e[k];
            double slack = tol * (fabs(e[0]) + fabs(e[1]) + fabs(e[2]));
            if (e[0] < -slack)
                verdict = COMMON_INERTIA_NOT_POSITIVE;
            else if (e[2] > e[0] + e[1] + slack)
                verdict = COMMON_INERTIA_TRIANGLE;
            else if (!(e[0] > slack) || !isfinite(1 / e[0]))
                verdict = COMMON_INERTIA_DEGENERATE;
        }
    }
    if (moments)
        for (int k = 0; k < 3; k++)
            moments[k] = m[k];
    return verdict;
}

void common_inertia_describe(common_inertia_verdict verdict, const double in[3][3], const double moments[3],
                             char *buf, size_t size) {
    if (!buf || size == 0) return;
    char t[192];
    snprintf(t, sizeof t, "inertia (%g, %g, %g; %g, %g, %g) kg m^2", in[0][0], in[1][1], in[2][2], in[0][1],
             in[0][2], in[1][2]);
    switch (verdict) {
    case COMMON_INERTIA_OK: snprintf(buf, size, "%s is possible", t); break;
    case COMMON_INERTIA_NOT_FINITE: snprintf(buf, size, "%s has an entry that is not finite", t); break;
    case COMMON_INERTIA_NOT_SYMMETRIC:
        snprintf(buf, size, "%s is not symmetric: (%g, %g, %g) below the diagonal", t, in[1][0], in[2][0],
                 in[2][1]);
        break;
    case COMMON_INERTIA_NOT_POSITIVE:
        if (isnan(moments[0]))
            snprintf(buf, size, "%s is not positive definite", t);
        else
            snprintf(buf, size, "%s is not positive definite: principal moments (%g, %g, %g)", t, moments[0],
                     moments[1], moments[2]);
        break;
    case COMMON_INERTIA_DEGENERATE:
        if (isnan(moments[0]))
            snprintf(buf, size,
                     "%s is not positive definite: it has no principal axes (the rotations did not settle)",
                     t);
        else if (!(moments[2] > 0))
            snprintf(buf, size,
                     "%s is not positive definite: it is zero, as of a point mass, which no torque can turn",
                     t);
        else
            snprintf(buf, size,
                     "%s is not positive definite: principal moments (%g, %g, %g), the smallest zero within "
                     "rounding, as of a body along a line, which no torque can turn about that axis",
                     t, moments[0], moments[1], moments[2]);
        break;
    case COMMON_INERTIA_TRIANGLE:
        snprintf(
            buf, size,
            "%s breaks the triangle inequality: principal moment %g exceeds the sum of the other two, %g "
            "(no distribution of mass has it)",
            t, moments[2], moments[0] + moments[1]);
        break;
    }
}
