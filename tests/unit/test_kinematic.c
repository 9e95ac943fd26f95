/* test_kinematic.c - kinematic objects (runtime/kinematic.c): the step never moves them, no force,
 * global force, bound or explosion acts on them, they are counted apart from frozen ones, and
 * the whole state is set and read in one call, checked before anything changes. */
#include <math.h>

#include "testutil.h"

#include "npsoff/compiler.h"
#include "npsoff/runtime.h"

static npsoff_env *env_with_gravity(void) {
    npsoff_env *env;
    assert_int_equal(npsoff_env_create(NULL, &env), NPSOFF_OK);
    npsoff_global_def g = npsoff_global_default_def();
    assert_int_equal(npsoff_env_add_global(env, &g, NULL), NPSOFF_OK);
    return env;
}

static npsoff_object_id add(npsoff_env *env, const char *name) {
    npsoff_object_def d = npsoff_object_default_def();
    d.name = name;
    npsoff_object_id id;
    assert_int_equal(npsoff_env_add_object(env, &d, &id), NPSOFF_OK);
    return id;
}

static void test_step_leaves_it(void **state) {
    (void)state;
    npsoff_env *env = env_with_gravity();
    npsoff_object_id a = add(env, "a"), b = add(env, "b");
    npsoff_force_def f = npsoff_force_default_def();
    f.magnitude = 100;
    assert_int_equal(npsoff_object_add_force(env, b, &f, NULL), NPSOFF_OK);
    assert_int_equal(npsoff_object_set_kinematic(env, b, true), NPSOFF_OK);
    assert_true(npsoff_object_flags_get(env, b) & NPSOFF_OBJECT_KINEMATIC);
    assert_false(npsoff_object_flags_get(env, a) & NPSOFF_OBJECT_KINEMATIC);
    npsoff_object_state s = {{1, 2, 3}, {1, 0, 0, 0}, {10, 0, 0}, {0, 0.5, 0}};
    assert_int_equal(npsoff_object_set_state(env, b, &s), NPSOFF_OK);
    for (int k = 0; k < 100; k++)
        assert_int_equal(npsoff_env_step(env, 0.01), NPSOFF_OK);
    npsoff_object_state got;
    assert_int_equal(npsoff_object_get_state(env, b, &got), NPSOFF_OK);
    /* Exactly where it was put, with the velocities it was given. */
    assert_memory_equal(got.position, s.position, sizeof s.position);
    assert_memory_equal(got.linear_velocity, s.linear_velocity, sizeof s.linear_velocity);
    assert_memory_equal(got.angular_velocity, s.angular_velocity, sizeof s.angular_velocity);
    assert_true(got.orientation[0] == 1 && got.orientation[1] == 0);
    /* The other fell under gravity. */
    double p[3];
    assert_int_equal(npsoff_object_get(env, a, NPSOFF_POSITION, p), NPSOFF_OK);
    assert_true(fabs(p[1] + 0.5 * 9.80665) < 1e-9);
    npsoff_env_stats st;
    npsoff_env_stats_get(env, &st);
    assert_int_equal(st.kinematic_objects, 1);
    assert_int_equal(st.frozen_objects, 0);
    assert_int_equal(st.awake_objects, 1);
    /* One object's own step leaves it too. */
    assert_int_equal(npsoff_object_step(env, b, 0.1), NPSOFF_OK);
    assert_int_equal(npsoff_object_get_state(env, b, &got), NPSOFF_OK);
    assert_true(got.position[0] == 1);
    /* Let go, the forces move it again from where it stands. */
    assert_int_equal(npsoff_object_set_kinematic(env, b, false), NPSOFF_OK);
    assert_int_equal(npsoff_env_step(env, 0.01), NPSOFF_OK);
    assert_int_equal(npsoff_object_get_state(env, b, &got), NPSOFF_OK);
    assert_true(got.position[0] > 1.1 && got.linear_velocity[1] < 0);
    npsoff_env_stats_get(env, &st);
    assert_int_equal(st.kinematic_objects, 0);
    /* Removing a kinematic object keeps the count right. */
    assert_int_equal(npsoff_object_set_kinematic(env, a, true), NPSOFF_OK);
    assert_int_equal(npsoff_object_set_kinematic(env, a, true), NPSOFF_OK); /* twice is once */
    npsoff_env_stats_get(env, &st);
    assert_int_equal(st.kinematic_objects, 1);
    assert_int_equal(npsoff_env_remove_object(env, a), NPSOFF_OK);
    npsoff_env_stats_get(env, &st);
    assert_int_equal(st.kinematic_objects, 0);
    assert_int_equal(st.objects, 1);
    assert_int_equal(npsoff_object_set_kinematic(env, a, true), NPSOFF_ERR_STALE);
    npsoff_env_destroy(env);
}

/* Bounds do not act on it: a velocity past its bound stays as given (the same object moved by
 * the forces is clamped). */
static void test_bounds_do_not_act(void **state) {
    (void)state;
    for (int kinematic = 0; kinematic < 2; kinematic++) {
        npsoff_env *env = env_with_gravity();
        npsoff_object_id b = add(env, "b");
        double hi[3] = {1, 1, 1};
        assert_int_equal(npsoff_object_set(env, b, NPSOFF_LINEAR_VELOCITY_UPPER, hi), NPSOFF_OK);
        assert_int_equal(npsoff_object_set_kinematic(env, b, kinematic != 0), NPSOFF_OK);
        npsoff_object_state s = {{0, 0, 0}, {1, 0, 0, 0}, {100, 0, 0}, {0, 0, 0}};
        assert_int_equal(npsoff_object_set_state(env, b, &s), NPSOFF_OK);
        assert_int_equal(npsoff_env_step(env, 0.01), NPSOFF_OK);
        double v[3];
        assert_int_equal(npsoff_object_get(env, b, NPSOFF_LINEAR_VELOCITY, v), NPSOFF_OK);
        assert_true(kinematic ? v[0] == 100 : v[0] == 1);
        npsoff_env_destroy(env);
    }
}

static void test_set_state_checks_first(void **state) {
    (void)state;
    npsoff_env *env = env_with_gravity();
    npsoff_object_id b = add(env, "b");
    npsoff_object_state s = {{1, 2, 3}, {2, 0, 0, 2}, {4, 5, 6}, {0.1, 0.2, 0.3}};
    assert_int_equal(npsoff_object_set_state(env, b, &s), NPSOFF_OK);
    npsoff_object_state got;
    assert_int_equal(npsoff_object_get_state(env, b, &got), NPSOFF_OK);
    double r = sqrt(0.5);
    assert_true(fabs(got.orientation[0] - r) < 1e-15 && fabs(got.orientation[3] - r) < 1e-15);
    for (int k = 0; k < 3; k++) {
        assert_true(fabs(got.position[k] - s.position[k]) < 1e-12);
        assert_true(fabs(got.linear_velocity[k] - s.linear_velocity[k]) < 1e-12);
        assert_true(fabs(got.angular_velocity[k] - s.angular_velocity[k]) < 1e-12);
    }
    npsoff_object_state bad[4] = {s, s, s, s};
    bad[0].position[1] = NAN;
    bad[1].orientation[0] = bad[1].orientation[3] = 0;
    bad[2].linear_velocity[2] = INFINITY;
    bad[3].angular_velocity[0] = -NAN;
    for (int i = 0; i < 4; i++) {
        assert_int_equal(npsoff_object_set_state(env, b, &bad[i]), NPSOFF_ERR_ARGUMENT);
        npsoff_object_state again;
        assert_int_equal(npsoff_object_get_state(env, b, &again), NPSOFF_OK);
        assert_memory_equal(&again, &got, sizeof got);
    }
    assert_int_equal(npsoff_object_set_state(env, b, NULL), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_object_set_state(env, NPSOFF_NULL_OBJECT, &s), NPSOFF_ERR_STALE);
    assert_int_equal(npsoff_object_get_state(env, b, NULL), NPSOFF_ERR_ARGUMENT);
    npsoff_env_destroy(env);
}

/* A kinematic object's polygons are not broken by a blast that breaks them otherwise. */
static void test_explosions_leave_it(void **state) {
    (void)state;
    for (int kinematic = 0; kinematic < 2; kinematic++) {
        npsoff_diags *sink = npsoff_diags_new(0);
        npsoff_ir *ir = NULL;
        assert_int_equal(npsoff_compile_file("examples/breakable_cube.off", NULL, sink, &ir), NPSOFF_OK);
        npsoff_diags_free(sink);
        npsoff_env *env;
        assert_int_equal(npsoff_env_create(NULL, &env), NPSOFF_OK);
        npsoff_object_id id;
        assert_int_equal(npsoff_env_add_ir(env, ir, 0, &id), NPSOFF_OK);
        assert_int_equal(npsoff_object_set_kinematic(env, id, kinematic != 0), NPSOFF_OK);
        npsoff_explosion_def e = npsoff_explosion_default_def();
        e.origin[0] = 2;
        e.magnitude = 1000;
        npsoff_explosion_report rep;
        assert_int_equal(npsoff_env_explode(env, &e, &rep), NPSOFF_OK);
        assert_int_equal(rep.broke, kinematic ? 0 : 1);
        assert_int_equal(rep.objects, kinematic ? 0 : 1);
        npsoff_env_destroy(env);
    }
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_step_leaves_it),
        cmocka_unit_test(test_bounds_do_not_act),
        cmocka_unit_test(test_set_state_checks_first),
        cmocka_unit_test(test_explosions_leave_it),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
