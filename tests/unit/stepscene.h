/* stepscene.h - the scene the step's byte-for-byte tests share (test_simd.c, test_single.c):
 * objects with full (turned) tensors, random states and two forces each, a few asleep (the
 * coasting run), one that a huge force on a tiny mass freezes, and the global forces of a mode
 * (gravity only; plus wind and linear drag; plus quadratic drag).  Each test makes its own
 * environment (its integrator, precision, SIMD variant, threads) and fills it here, so the
 * objects and forces are the same values in both.  Include after testutil.h. */
#ifndef TESTS_STEPSCENE_H
#define TESTS_STEPSCENE_H

#include <stdint.h>
#include <string.h>

#include "npsoff/runtime.h"

/* A small deterministic generator, so every variant gets the same scene. */
static double uniform(uint64_t *s, double lo, double hi) {
    *s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
    return lo + (hi - lo) * (double)(*s >> 11) * 0x1.0p-53;
}

typedef enum globals_mode { G_FREE, G_LINEAR, G_QUADRATIC, G_COUNT } globals_mode;

/* Adds the globals of mode gm and nobj objects (their ids in ids[0..nobj)) to env.  Object 20,
 * when there is one, is the tiny mass under the huge force. */
static void stepscene_fill(npsoff_env *env, globals_mode gm, int nobj, npsoff_object_id *ids) {
    npsoff_global_def g = npsoff_global_default_def();
    assert_int_equal(npsoff_env_add_global(env, &g, NULL), NPSOFF_OK);
    if (gm != G_FREE) {
        npsoff_global_def w = npsoff_global_default_def();
        w.type = NPSOFF_CONSTANT;
        w.direction[0] = 1, w.direction[1] = 0.5, w.direction[2] = 0;
        w.magnitude = 3;
        assert_int_equal(npsoff_env_add_global(env, &w, NULL), NPSOFF_OK);
        npsoff_global_def d = npsoff_global_default_def();
        d.type = NPSOFF_DRAG;
        d.linear_drag = 0.4;
        d.quadratic_drag = gm == G_QUADRATIC ? 0.05 : 0;
        assert_int_equal(npsoff_env_add_global(env, &d, NULL), NPSOFF_OK);
    }
    uint64_t seed = 12345;
    for (int i = 0; i < nobj; i++) {
        npsoff_object_def od = npsoff_object_default_def();
        od.mass = i == 20 ? 1e-300 : uniform(&seed, 1, 10);
        double a = uniform(&seed, 1, 2), b = uniform(&seed, 1, 2), c = uniform(&seed, 1, 2);
        double xy = uniform(&seed, -0.2, 0.2), yz = uniform(&seed, -0.2, 0.2);
        double t[3][3] = {{a + b, xy, 0}, {xy, b + c, yz}, {0, yz, a + c}};
        memcpy(od.inertia, t, sizeof t);
        assert_int_equal(npsoff_env_add_object(env, &od, &ids[i]), NPSOFF_OK);
        npsoff_object_state s;
        for (int k = 0; k < 3; k++) {
            s.position[k] = uniform(&seed, -10, 10);
            s.linear_velocity[k] = uniform(&seed, -5, 5);
            s.angular_velocity[k] = uniform(&seed, -2, 2);
        }
        for (int k = 0; k < 4; k++)
            s.orientation[k] = uniform(&seed, -1, 1);
        assert_int_equal(npsoff_object_set_state(env, ids[i], &s), NPSOFF_OK);
        for (int f = 0; f < 2; f++) {
            npsoff_force_def fd = npsoff_force_default_def();
            for (int k = 0; k < 3; k++) {
                fd.origin[k] = uniform(&seed, -1, 1);
                fd.direction[k] = uniform(&seed, -1, 1);
            }
            fd.magnitude = i == 20 ? 1e308 : uniform(&seed, -50, 50);
            assert_int_equal(npsoff_object_add_force(env, ids[i], &fd, NULL), NPSOFF_OK);
        }
        if (i % 9 == 4) assert_int_equal(npsoff_object_suspend(env, ids[i]), NPSOFF_OK);
    }
}

#endif
