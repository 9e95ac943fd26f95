/* frame.h - from another format's axes and units to NPSOFF's (X forward, Y up, Z right,
 * metres) and back, and the rotations and tensors that go with them. */
#ifndef INTEROP_FRAME_H
#define INTEROP_FRAME_H

#include <stdbool.h>
#include <stddef.h>

#include "npsoff/interop.h"

/* The map from the other frame to NPSOFF's: n = factor * (m * p), m a proper rotation whose
 * rows are the other frame's forward, up and right (= forward x up) axes. */
typedef struct frame {
    double m[3][3];
    double factor; /* metres per unit, times the scale */
} frame;

/* Fills f from options and the format's defaults (up, forward, unit word).  False with why[]
 * for an unknown unit or up and forward on one axis. */
bool frame_make(frame *f, const npsoff_interop_options *options, npsoff_axis default_up,
                npsoff_axis default_forward, const char *default_unit, char *why, size_t why_size);

void frame_point_in(const frame *f, const double p[3], double out[3]);  /* other -> NPSOFF, scaled */
void frame_point_out(const frame *f, const double p[3], double out[3]); /* NPSOFF -> other, scaled */
void frame_dir_in(const frame *f, const double p[3], double out[3]);    /* rotation only */
void frame_dir_out(const frame *f, const double p[3], double out[3]);

/* R = R_Y(yaw) R_Z(pitch) R_X(roll) from (roll, yaw, pitch), and back. */
void frame_euler_to_matrix(const double rpy[3], double r[3][3]);
void frame_matrix_to_euler(const double r[3][3], double rpy[3]);
/* Unit quaternion (x, y, z, w) and rotation matrix. */
void frame_quat_to_matrix(const double q[4], double r[3][3]);
void frame_matrix_to_quat(const double r[3][3], double q[4]);
/* A non-const 3x3 matrix where a const one is taken (C11 wants the cast). */
#define FRAME_C3(x) ((const double(*)[3])(x))

/* a = m b m^T for 3x3 matrices; a = m^T b m. */
void frame_conjugate(const double m[3][3], const double b[3][3], double a[3][3]);
void frame_conjugate_t(const double m[3][3], const double b[3][3], double a[3][3]);
/* The eigenvalues d and eigenvectors (the columns of v, a proper rotation) of symmetric a
 * (Jacobi's method: deterministic). */
void frame_eigen(const double a[3][3], double d[3], double v[3][3]);

/* A format's own up and forward axes and length unit (docs/interop.md, "Axes and units"), by
 * its file extension (any case); formats not listed: +Y up, +Z forward, metres. */
typedef struct frame_convention {
    const char *ext;
    npsoff_axis up, forward;
    const char *unit;
} frame_convention;
const frame_convention *frame_convention_of(const char *ext);
/* The extension of a path ("obj"), or "". */
const char *frame_extension(const char *path);

#endif
