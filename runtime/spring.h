/* spring.h - the damped spring of a bent polygon (docs/deforming.md): the paper's
 *   F = -(k_s dp + k_d dv)
 * pulling the moving point of impact back to where the force struck it.  Internal to the
 * runtime (prefix spring_): pure functions on plain values, no allocation.
 *
 * The spring is spherical (the same in every direction), so each axis obeys the same linear
 * equation  m x'' + k_d x' + k_s x = 0  for the offset x = dp of the point from rest and its
 * velocity v = dv.  spring_transition solves it exactly over a step dt: the new (x, v) is a
 * fixed 2x2 matrix times the old, for any dt >= 0, so a step of any length is exact (to
 * rounding) and can never gain energy: the matrix's eigenvalues have modulus exp(-k_d dt / 2m)
 * <= 1.  There is no sub-stepping and no stability limit; a step of 1 s on a 100 Hz spring
 * gives the same state as a thousand steps of 1 ms. */
#ifndef OFFC_SPRING_H
#define OFFC_SPRING_H

#include "npsoff/defaults.h"
#include "npsoff/npsoff.h"

typedef struct spring_def {
    double mass; /* kg, > 0: the mass the spring moves (the bent polygon's) */
    double ks;   /* N/m, >= 0: the spring constant */
    double kd;   /* N s/m, >= 0: the damping constant */
} spring_def;

#define SPRING_DEFAULT_HZ (npsoff_default.bend_frequency)       /* the default natural frequency */
#define SPRING_DEFAULT_ZETA (npsoff_default.bend_damping_ratio) /* the default damping ratio: critical */

/* The constants a polygon of this mass gets when the file gives none: natural frequency
 * SPRING_DEFAULT_HZ, critically damped: ks = m (2 pi f)^2, kd = 2 m (2 pi f). */
spring_def spring_default_def(double mass);

typedef enum spring_regime {
    SPRING_UNDERDAMPED = 0, /* zeta < 1: oscillates at omega_d inside exp(-zeta omega_n t) */
    SPRING_CRITICAL = 1,    /* zeta = 1 (within 4 ulps): the fastest return without crossing */
    SPRING_OVERDAMPED = 2   /* zeta > 1: creeps back, never crossing */
} spring_regime;

/* The spring's modes: omega_n = sqrt(ks/m), zeta = kd / (2 sqrt(ks m)) (INFINITY when ks = 0
 * and kd > 0), decay = zeta omega_n = kd / 2m, omega_d = omega_n sqrt(1 - zeta^2) when
 * underdamped, else 0. */
typedef struct spring_modes {
    double omega_n, zeta, decay, omega_d; /* rad/s, 1, 1/s, rad/s */
    spring_regime regime;
} spring_modes;

/* NPSOFF_ERR_ARGUMENT for a non-positive or non-finite mass, a negative or non-finite constant,
 * or constants so large that omega_n or the decay overflow. */
npsoff_status spring_modes_get(const spring_def *def, spring_modes *out);

/* The exact step over dt: x' = xx x + xv v,  v' = vx x + vv v. */
typedef struct spring_transition {
    double xx, xv, vx, vv;
} spring_transition;

/* NPSOFF_ERR_ARGUMENT as spring_modes_get, or for dt negative or not finite.  dt = 0 is the
 * identity. */
npsoff_status spring_transition_get(const spring_def *def, double dt, spring_transition *out);

/* Applies one step to a point: offset x and velocity v, every axis alike. */
void spring_apply(const spring_transition *t, double x[3], double v[3]);

/* spring_transition_get then spring_apply, for one point. */
npsoff_status spring_advance(const spring_def *def, double dt, double x[3], double v[3]);

/* The paper's force on the point: F = -(ks x + kd v). */
void spring_force(const spring_def *def, const double x[3], const double v[3], double f[3]);

#endif
