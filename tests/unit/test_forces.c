/* test_forces.c - the local forces' storage (runtime/force.c, rt_internal.h "local forces"):
 * a force's values are split over a hot record, its magnitude, its shape and a cold record,
 * so these tests check through the API that what goes in comes back whole, that the step sums
 * an object's forces in creation order whatever slots they reuse, that a magnitude range
 * toggled between finite and infinite is applied as set, and that the arrays grow together
 * or not at all. */
#include "testutil.h"

#include <math.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

#include "npsoff/runtime.h"

static npsoff_env *env_new(void) {
    npsoff_env_def d = npsoff_env_default_def();
    d.threads = 1;
    npsoff_env *env = NULL;
    assert_int_equal(npsoff_env_create(&d, &env), NPSOFF_OK);
    return env;
}

static npsoff_object_id add_object(npsoff_env *env) {
    npsoff_object_def d = npsoff_object_default_def();
    npsoff_object_id id;
    assert_int_equal(npsoff_env_add_object(env, &d, &id), NPSOFF_OK);
    return id;
}

/* A force at the centre of mass along +X (no torque). */
static npsoff_force_id push_x(npsoff_env *env, npsoff_object_id obj, double magnitude) {
    npsoff_force_def f = npsoff_force_default_def();
    f.magnitude = magnitude;
    npsoff_force_id id;
    assert_int_equal(npsoff_object_add_force(env, obj, &f, &id), NPSOFF_OK);
    return id;
}

static double vx_after_step(npsoff_env *env, npsoff_object_id obj) {
    assert_int_equal(npsoff_env_step(env, 1.0), NPSOFF_OK);
    double v[3];
    assert_int_equal(npsoff_object_get(env, obj, NPSOFF_WORLD_LINEAR_VELOCITY, v), NPSOFF_OK);
    return v[0];
}

static void def_equal(const npsoff_force_def *a, const npsoff_force_def *b) {
    assert_ptr_equal(a->name, b->name);
    assert_int_equal(a->type, b->type);
    for (int k = 0; k < 3; k++) {
        assert_true(a->origin[k] == b->origin[k]);
        assert_true(a->origin_low[k] == b->origin_low[k]);
        assert_true(a->origin_high[k] == b->origin_high[k]);
        assert_true(a->direction[k] == b->direction[k]);
    }
    assert_true(a->magnitude == b->magnitude);
    assert_true(a->magnitude_low == b->magnitude_low);
    assert_true(a->magnitude_high == b->magnitude_high);
    assert_true(a->duration == b->duration);
    assert_int_equal(a->asleep, b->asleep);
}

/* 1e16 + 1 rounds back to 1e16, so (1e16 + 1) - 1e16 is 0 and (1e16 - 1e16) + 1 is 1: the
 * velocity after one step (unit mass, dt 1, RK4 sums a constant acceleration exactly) says in
 * which order the three forces were added up.  The last force takes the slot the removed one
 * freed, between the other two, and must still be summed last. */
static void test_creation_order_after_reuse(void **state) {
    (void)state;
    npsoff_env *env = env_new();
    npsoff_object_id obj = add_object(env);
    push_x(env, obj, 1e16);
    npsoff_force_id gone = push_x(env, obj, 7);
    push_x(env, obj, 1);
    assert_int_equal(npsoff_object_remove_force(env, gone), NPSOFF_OK);
    npsoff_force_id last = push_x(env, obj, -1e16);
    assert_int_equal(last.index1, gone.index1); /* the freed slot, reused */
    assert_int_not_equal(last.generation, gone.generation);
    assert_true(vx_after_step(env, obj) == 0);
    /* Removed and added again, 1 is now last: (1e16 - 1e16) + 1. */
    npsoff_force_id one =
        npsoff_object_next_force(env, obj, npsoff_object_next_force(env, obj, NPSOFF_NULL_FORCE));
    npsoff_force_def d;
    assert_int_equal(npsoff_force_get_def(env, one, &d), NPSOFF_OK);
    assert_true(d.magnitude == 1);
    assert_int_equal(npsoff_object_remove_force(env, one), NPSOFF_OK);
    push_x(env, obj, 1);
    assert_true(vx_after_step(env, obj) == 1);
    npsoff_env_destroy(env);
}

/* Every field set comes back as set, after every setter, and no setter moves another field. */
static void test_definition_round_trip(void **state) {
    (void)state;
    npsoff_env *env = env_new();
    npsoff_object_id obj = add_object(env);
    npsoff_force_def want = npsoff_force_default_def();
    want.name = "jet";
    want.type = NPSOFF_DEFORMING;
    for (int k = 0; k < 3; k++) {
        want.origin[k] = 0.25 * (k + 1);
        want.origin_low[k] = -2.0 - k;
        want.origin_high[k] = 3.0 + k;
    }
    want.direction[0] = 3, want.direction[1] = -4, want.direction[2] = 12;
    want.magnitude = -17.5;
    want.magnitude_low = -20, want.magnitude_high = 40;
    want.duration = 0.75;
    want.asleep = true;
    npsoff_force_id f;
    assert_int_equal(npsoff_object_add_force(env, obj, &want, &f), NPSOFF_OK);
    npsoff_force_def got;
    assert_int_equal(npsoff_force_get_def(env, f, &got), NPSOFF_OK);
    assert_string_equal(got.name, "jet");
    assert_ptr_not_equal(got.name, want.name); /* copied */
    want.name = got.name;
    def_equal(&got, &want);
    assert_string_equal(npsoff_force_name(env, f), "jet");
    assert_true(npsoff_force_asleep(env, f));

    const double o[3] = {9, -9, 1}, lo[3] = {-1, -1, -1}, hi[3] = {5, 5, 5}, dir[3] = {0, 0, -2};
    assert_int_equal(npsoff_force_set_origin(env, f, o), NPSOFF_OK);
    memcpy(want.origin, o, sizeof o);
    assert_int_equal(npsoff_force_get_def(env, f, &got), NPSOFF_OK);
    def_equal(&got, &want);
    assert_int_equal(npsoff_force_set_origin_range(env, f, lo, hi), NPSOFF_OK);
    memcpy(want.origin_low, lo, sizeof lo);
    memcpy(want.origin_high, hi, sizeof hi);
    assert_int_equal(npsoff_force_get_def(env, f, &got), NPSOFF_OK);
    def_equal(&got, &want);
    assert_int_equal(npsoff_force_set_direction(env, f, dir), NPSOFF_OK);
    memcpy(want.direction, dir, sizeof dir);
    assert_int_equal(npsoff_force_get_def(env, f, &got), NPSOFF_OK);
    def_equal(&got, &want);
    assert_int_equal(npsoff_force_set_magnitude(env, f, 33), NPSOFF_OK);
    want.magnitude = 33;
    assert_int_equal(npsoff_force_get_def(env, f, &got), NPSOFF_OK);
    def_equal(&got, &want);
    assert_int_equal(npsoff_force_set_magnitude_range(env, f, 1, 2), NPSOFF_OK);
    want.magnitude_low = 1, want.magnitude_high = 2;
    assert_int_equal(npsoff_force_get_def(env, f, &got), NPSOFF_OK);
    def_equal(&got, &want);
    assert_int_equal(npsoff_force_set_type(env, f, NPSOFF_NON_DEFORMING), NPSOFF_OK);
    want.type = NPSOFF_NON_DEFORMING;
    assert_int_equal(npsoff_force_get_def(env, f, &got), NPSOFF_OK);
    def_equal(&got, &want);
    assert_int_equal(npsoff_force_wake(env, f), NPSOFF_OK);
    want.asleep = false;
    assert_int_equal(npsoff_force_get_def(env, f, &got), NPSOFF_OK);
    def_equal(&got, &want);
    assert_false(npsoff_force_asleep(env, f));

    /* What it applies: the origin clamped into [-1, 5] per component, the magnitude to 2. */
    double at[3], v[3];
    assert_int_equal(npsoff_force_applied(env, f, at, v), NPSOFF_OK);
    assert_true(at[0] == 5 && at[1] == -1 && at[2] == 1);
    assert_true(v[0] == 0 && v[1] == 0 && v[2] == -2);
    npsoff_env_destroy(env);
}

/* A magnitude range made infinite stops clamping, made finite again clamps again: in what the
 * force reports and in what the step applies. */
static void test_range_toggles(void **state) {
    (void)state;
    npsoff_env *env = env_new();
    npsoff_object_id obj = add_object(env);
    npsoff_force_def d = npsoff_force_default_def();
    d.magnitude = 500;
    d.magnitude_low = 0, d.magnitude_high = 100;
    npsoff_force_id f;
    assert_int_equal(npsoff_object_add_force(env, obj, &d, &f), NPSOFF_OK);
    double at[3], v[3];
    assert_int_equal(npsoff_force_applied(env, f, at, v), NPSOFF_OK);
    assert_true(v[0] == 100);
    assert_true(vx_after_step(env, obj) == 100);
    assert_int_equal(npsoff_force_set_magnitude_range(env, f, -INFINITY, INFINITY), NPSOFF_OK);
    assert_int_equal(npsoff_force_applied(env, f, at, v), NPSOFF_OK);
    assert_true(v[0] == 500);
    assert_true(vx_after_step(env, obj) == 600);
    assert_int_equal(npsoff_force_set_magnitude_range(env, f, -INFINITY, 50), NPSOFF_OK);
    assert_true(vx_after_step(env, obj) == 650);
    assert_int_equal(npsoff_force_set_magnitude_range(env, f, 1000, INFINITY), NPSOFF_OK);
    assert_true(vx_after_step(env, obj) == 1650);
    assert_int_equal(npsoff_force_set_magnitude(env, f, 2000), NPSOFF_OK);
    assert_true(vx_after_step(env, obj) == 3650);
    npsoff_env_destroy(env);
}

/* The 17th force grows the arrays from 16 slots to 32.  Each allocation that makes refused
 * once in turn: the add fails with NPSOFF_ERR_NOMEM and changes nothing, and the next add
 * (nothing refused) succeeds, whichever arrays had grown already. */
static void test_growth_refused(void **state) {
    (void)state;
    unsigned long target;
    for (target = 1; target < 100; target++) {
        tu_oom_begin(false);
        npsoff_env *env = env_new();
        npsoff_object_id obj = add_object(env);
        npsoff_force_id ids[17];
        for (int i = 0; i < 16; i++)
            ids[i] = push_x(env, obj, i + 1);
        npsoff_force_def f = npsoff_force_default_def();
        f.magnitude = 17;
        tu_oom()->persistent = false;
        tu_oom_refuse_from(target);
        npsoff_status st = npsoff_object_add_force(env, obj, &f, &ids[16]);
        unsigned long calls = tu_oom()->calls;
        tu_oom()->target = 0;
        bool refused = calls >= target;
        if (refused) {
            assert_int_equal(calls, target); /* it stopped at the refusal */
            assert_int_equal(st, NPSOFF_ERR_NOMEM);
            assert_true(npsoff_force_is_null(ids[16]));
            npsoff_env_stats s;
            npsoff_env_stats_get(env, &s);
            assert_int_equal(s.forces, 16);
            assert_int_equal(npsoff_object_add_force(env, obj, &f, &ids[16]), NPSOFF_OK);
        } else {
            assert_int_equal(st, NPSOFF_OK);
        }
        for (int i = 0; i < 17; i++) {
            double at[3], v[3];
            assert_int_equal(npsoff_force_applied(env, ids[i], at, v), NPSOFF_OK);
            assert_true(v[0] == i + 1);
        }
        assert_true(vx_after_step(env, obj) == 17 * 18 / 2);
        npsoff_env_destroy(env);
        tu_oom_end("growth", target);
        if (!refused) break;
    }
    assert_true(target > 1 && target < 100);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_creation_order_after_reuse),
        cmocka_unit_test(test_definition_round_trip),
        cmocka_unit_test(test_range_toggles),
        cmocka_unit_test(test_growth_refused),
    };
    int rc = cmocka_run_group_tests_name("forces", tests, NULL, NULL);
    npsoff_shutdown();
    return rc;
}
