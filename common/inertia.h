/* inertia.h - which inertia tensors a body can have, and the principal axes of one.  One rule
 * for every stage: the compiler reports a tensor that breaks it as `impossible-inertia`
 * (compiler/defaults.c), and the runtime refuses it, with the same words, wherever a tensor
 * comes in (npsoff_env_add_object, npsoff_env_add_ir, npsoff_object_set_inertia,
 * npsoff_object_set_mass).  formats/lint-rules.md and docs/runtime.md state the rule. */
#ifndef OFFC_INERTIA_H
#define OFFC_INERTIA_H

#include <stdbool.h>
#include <stddef.h>

/* Relative tolerance of the symmetry and triangle-inequality tests: far above the rounding of
 * a tensor computed in floating point (1e-15), far below any real mistake. */
#define COMMON_INERTIA_TOLERANCE 1e-9

typedef enum common_inertia_verdict {
    COMMON_INERTIA_OK = 0,
    COMMON_INERTIA_NOT_FINITE,    /* an entry is NaN or infinite */
    COMMON_INERTIA_NOT_SYMMETRIC, /* I[i][j] and I[j][i] differ by more than the tolerance */
    COMMON_INERTIA_NOT_POSITIVE,  /* a principal moment is negative beyond the tolerance: not
                                   positive definite, no body has it */
    COMMON_INERTIA_TRIANGLE,      /* a principal moment exceeds the sum of the other two beyond
                                   the tolerance: no body has it */
    COMMON_INERTIA_DEGENERATE     /* possible only in the limit: a principal moment is zero (within
                                   the tolerance), or so small its inverse overflows, as for a
                                   body along a line.  Nothing can be turned about that axis:
                                   the runtime refuses it, as the compiler does a stated one */
} common_inertia_verdict;

/* A body can have the tensor I (about its centre of mass) exactly when I is symmetric and
 * its principal moments are positive and satisfy the triangle inequality (none larger than
 * the sum of the other two): then S = tr(I)/2 E - I, the second moment of the mass, is
 * positive semi-definite.  Both tests allow tol times the sum of the moments' magnitudes, for
 * rounding; a moment within that of zero (or not positive) is COMMON_INERTIA_DEGENERATE.  The
 * first failing test is the verdict, in the order of the enum.  moments (3 doubles, or NULL) gets
 * the principal moments of the symmetrised tensor, ascending, when they could be found (else
 * NaN). */
common_inertia_verdict common_inertia_check(const double in[3][3], double tol, double *moments);

/* Whether a verdict means that no body has the tensor (as opposed to OK or DEGENERATE). */
static inline bool common_inertia_impossible(common_inertia_verdict v) {
    return v != COMMON_INERTIA_OK && v != COMMON_INERTIA_DEGENERATE;
}

/* One line saying what is wrong with `in` (the verdict and moments common_inertia_check gave),
 * naming the tensor as a file writes it, "inertia (Ixx, Iyy, Izz; Ixy, Ixz, Iyz)", with its
 * values in kg m^2.  Writes at most size bytes, always terminated. */
void common_inertia_describe(common_inertia_verdict verdict, const double in[3][3], const double moments[3],
                             char *buf, size_t size);

/* The eigen-decomposition of a symmetric 3x3 s = (xx, xy, xz, yy, yz, zz) by cyclic Jacobi
 * rotations: s = v diag(values) v^T, v's columns the eigenvectors (a proper rotation), values
 * in the order the rotations leave them (v is exactly the identity for a diagonal s).  false
 * if an entry is not finite or the sweeps do not settle. */
bool common_sym3_eigen(const double s[6], double values[3], double v[3][3]);

#endif
