/* runtime_demo.c - the paper's "Off File Integration Sample", call by call, on the public API:
 * an environment, gravity, an object compiled from text and the same object loaded from
 * .offb, every object and force parameter the sample modifies, suspend and wake, a step of
 * the environment and of one object, the object and view matrices, and the deletions.
 *
 *   runtime_demo OBJECT.off SCRATCH.offb
 *
 * It checks every status and a few outcomes (a probe falls as gravity says, a clamped force
 * applies its limit, a suspended object coasts, a deleted handle is stale), and exits 1 on
 * any failure, so `make check` runs it as a test.  Only include/npsoff/ is on its include
 * path: this is what a simulator may use. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <npsoff/compiler.h>
#include <npsoff/formats.h>
#include <npsoff/runtime.h>

static int failures;

/* Every call's status is checked: a failure is reported with the call's text and ends the run. */
#define CHECK(call)                                                                                          \
    do {                                                                                                     \
        npsoff_status st_ = (call);                                                                          \
        if (st_ != NPSOFF_OK) {                                                                              \
            fprintf(stderr, "runtime_demo:%d: %s: %s\n", __LINE__, #call, npsoff_status_string(st_));        \
            exit(1);                                                                                         \
        }                                                                                                    \
    } while (0)

/* An outcome the demo asserts; all are counted, and any failure fails the run at the end. */
#define EXPECT(cond, ...)                                                                                    \
    do {                                                                                                     \
        if (!(cond)) {                                                                                       \
            fprintf(stderr, "runtime_demo:%d: expected %s: ", __LINE__, #cond);                              \
            fprintf(stderr, __VA_ARGS__);                                                                    \
            fputc('\n', stderr);                                                                             \
            failures++;                                                                                      \
        }                                                                                                    \
    } while (0)

static const double PI = 3.14159265358979323846;
static const double DEG = 0.017453292519943295; /* radians per degree */

/* For printing: a rounding residue (1e-14 of a frame change) or a -0 shows as 0. */
static double tidy(double v) { return fabs(v) < 1e-9 ? 0.0 : v; }

static bool near3(const double a[3], double x, double y, double z, double tol) {
    return fabs(a[0] - x) <= tol && fabs(a[1] - y) <= tol && fabs(a[2] - z) <= tol;
}

/* Sets one three-vector parameter and reads it back: what was set is what is kept. */
static void set_and_check(npsoff_env *env, npsoff_object_id obj, npsoff_object_param param, const char *paper,
                          double x, double y, double z) {
    const double v[3] = {x, y, z};
    double back[3];
    CHECK(npsoff_object_set(env, obj, param, v));
    CHECK(npsoff_object_get(env, obj, param, back));
    printf("  %-40s %g %g %g\n", paper, tidy(back[0]), tidy(back[1]), tidy(back[2]));
    EXPECT(near3(back, x, y, z, 1e-12), "%s read back as %g %g %g", paper, back[0], back[1], back[2]);
}

/* out = m (column-major 4x4) times the point p. */
static void transform(const double m[16], const double p[3], double out[3]) {
    for (int r = 0; r < 3; r++)
        out[r] = m[r] * p[0] + m[4 + r] * p[1] + m[8 + r] * p[2] + m[12 + r];
}

/* Writes the compiled object as .offb, as `offc convert` would, for the loader to read back. */
static void write_offb(const npsoff_ir *ir, const char *path) {
    void *data = NULL;
    size_t size = 0;
    CHECK(npsoff_write_binary(ir, NULL, &data, &size, NULL, NULL));
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(data, 1, size, f) != size || fclose(f) != 0) {
        fprintf(stderr, "runtime_demo: cannot write '%s'\n", path);
        exit(1);
    }
    npsoff_free(data);
    printf("  wrote %s (%zu bytes)\n", path, size);
}

int main(int argc, char **argv) {
    if (argc != 3) {
        fputs("usage: runtime_demo OBJECT.off SCRATCH.offb\n", stderr);
        return 2;
    }
    const char *source = argv[1], *binary = argv[2];

    /* initialize_environment(); */
    puts("initialize_environment()");
    npsoff_env *env = NULL;
    CHECK(npsoff_env_create(NULL, &env));

    /* add_global_force(); strcpy(name, "gravity"); modify_force_direction(0, -1, 0): the paper's
     * gravity is a global force with a name and a direction (its origin means nothing to a
     * field that acts on every object alike, so the runtime has none). */
    puts("add_global_force(): gravity");
    npsoff_global_def gravity = npsoff_global_default_def();
    gravity.name = "gravity";
    npsoff_global_id gravity_id;
    CHECK(npsoff_env_add_global(env, &gravity, &gravity_id));
    gravity.direction[0] = 0, gravity.direction[1] = -1,
    gravity.direction[2] = 0; /* modify_force_direction() */
    CHECK(npsoff_global_set_def(env, gravity_id, &gravity));
    EXPECT(!npsoff_global_is_null(npsoff_env_find_global(env, "gravity")), "gravity to be found by name");

    /* A probe of 1 kg, made by hand, to see gravity act alone. */
    npsoff_object_def probe_def = npsoff_object_default_def();
    probe_def.name = "probe";
    probe_def.position[1] = 1000;
    npsoff_object_id probe;
    CHECK(npsoff_env_add_object(env, &probe_def, &probe));

    /* objectptr = read_object("sample_filename"); add_object_to_environment(objectptr);
     * ready_object_for_display() is the graphics program's business: the geometry stays
     * readable through npsoff_object_ir(). */
    printf("read_object(\"%s\"), add_object_to_environment()\n", source);
    npsoff_diags *sink = npsoff_diags_new(0);
    npsoff_ir *ir = NULL;
    npsoff_status st = npsoff_compile_file(source, NULL, sink, &ir);
    if (st != NPSOFF_OK) {
        fprintf(stderr, "runtime_demo: '%s' does not compile (%s, %u errors): run offc lint on it\n", source,
                npsoff_status_string(st), (unsigned)npsoff_diags_errors(sink));
        npsoff_diags_free(sink);
        return 1;
    }
    npsoff_diags_free(sink);
    write_offb(ir, binary); /* before the environment takes the IR */
    npsoff_object_id obj;
    /* Flags 0: the file's own global forces stay out, so the environment is the demo's alone. */
    st = npsoff_env_add_ir(env, ir, 0, &obj);
    if (st != NPSOFF_OK) npsoff_ir_free(ir); /* the environment owns it only on success */
    CHECK(st);
    const npsoff_ir *geometry = npsoff_object_ir(env, obj);
    EXPECT(geometry != NULL, "the object's IR to stay readable");
    printf("  %zu polygons, %zu local forces\n", geometry ? geometry->npolygons : 0,
           geometry ? geometry->nforces : 0);

    /* The same object read from its binary form, as a simulator that links only the runtime
     * would read it. */
    printf("read_object(\"%s\"): the .offb form\n", binary);
    npsoff_load_error lerr;
    npsoff_object_id loaded;
    st = npsoff_env_load_file(env, binary, 0, &loaded, &lerr);
    if (st != NPSOFF_OK) fprintf(stderr, "runtime_demo: %s\n", lerr.message);
    CHECK(st);
    double m1 = 0, m2 = 0;
    CHECK(npsoff_object_mass(env, obj, &m1));
    CHECK(npsoff_object_mass(env, loaded, &m2));
    EXPECT(m1 == m2 && m1 > 0, "the text and the binary to give one mass (%g, %g)", m1, m2);

    /* The sample's object modifications, each read back. */
    puts("modifying the object");
    set_and_check(env, obj, NPSOFF_POSITION, "modify_object_position()", 0, 500, 0);
    set_and_check(env, obj, NPSOFF_POSITION_LOWER, "modify_object_position_lower()", -1e5, -500, -1e5);
    set_and_check(env, obj, NPSOFF_POSITION_UPPER, "modify_object_position_upper()", 1e5, 1e4, 1e5);
    set_and_check(env, obj, NPSOFF_ORIENTATION, "modify_object_rotation()", 0, 90 * DEG, 0);
    set_and_check(env, obj, NPSOFF_ORIENTATION_LOWER, "modify_object_rotation_lower()", -PI, -PI, -PI / 2);
    set_and_check(env, obj, NPSOFF_ORIENTATION_UPPER, "modify_object_rotation_upper()", PI, PI, PI / 2);
    set_and_check(env, obj, NPSOFF_LINEAR_VELOCITY, "modify_object_linear_velocity()", 120, 0, 0);
    set_and_check(env, obj, NPSOFF_LINEAR_VELOCITY_LOWER, "modify_object_linear_velocity_lower()", 0, -200,
                  -50);
    set_and_check(env, obj, NPSOFF_LINEAR_VELOCITY_UPPER, "modify_object_linear_velocity_upper()", 600, 200,
                  50);
    set_and_check(env, obj, NPSOFF_ANGULAR_VELOCITY, "modify_object_angular_velocity()", 0, 0, 0);
    set_and_check(env, obj, NPSOFF_ANGULAR_VELOCITY_LOWER, "modify_object_angular_velocity_lower()", -3, -0.5,
                  -1);
    set_and_check(env, obj, NPSOFF_ANGULAR_VELOCITY_UPPER, "modify_object_angular_velocity_upper()", 3, 0.5,
                  1);

    /* modify_object_mass(objectptr, mass, mx, my, mz); */
    const double com[3] = {0.1, 0, 0};
    CHECK(npsoff_object_set_mass(env, obj, 18000, com));
    double mass = 0, com_back[3];
    CHECK(npsoff_object_mass(env, obj, &mass));
    CHECK(npsoff_object_get(env, obj, NPSOFF_CENTER_OF_MASS, com_back));
    printf("  %-40s %g kg at %g %g %g\n", "modify_object_mass()", mass, com_back[0], com_back[1],
           com_back[2]);
    EXPECT(mass == 18000 && near3(com_back, 0.1, 0, 0, 1e-12), "the new mass and centre (%g)", mass);

    /* modify_object_bounds(objectptr, radius, latitude, longitude, vertical); */
    CHECK(npsoff_object_set_bounds(env, obj, 11, 10.5, 20, 7.5));
    double radius, latitude, longitude, vertical;
    CHECK(npsoff_object_bounds(env, obj, &radius, &latitude, &longitude, &vertical));
    printf("  %-40s radius %g, latitude %g, longitude %g, vertical %g\n", "modify_object_bounds()", radius,
           latitude, longitude, vertical);
    EXPECT(radius == 11 && latitude == 10.5 && longitude == 20 && vertical == 7.5, "the bounds as set");

    /* suspend_object(objectptr); wakeup_object(objectptr); */
    puts("suspend_object(), wakeup_object()");
    CHECK(npsoff_object_suspend(env, obj));
    EXPECT(npsoff_object_flags_get(env, obj) & NPSOFF_OBJECT_ASLEEP, "the object to be asleep");
    /* Suspended, it ignores gravity and coasts: update_only_this_object() keeps its velocity. */
    double v0[3], v1[3];
    CHECK(npsoff_object_get(env, obj, NPSOFF_WORLD_LINEAR_VELOCITY, v0));
    CHECK(npsoff_object_step(env, obj, 0.5));
    CHECK(npsoff_object_get(env, obj, NPSOFF_WORLD_LINEAR_VELOCITY, v1));
    EXPECT(near3(v1, v0[0], v0[1], v0[2], 1e-9), "a suspended object to coast (vy %g)", v1[1]);
    CHECK(npsoff_object_wake(env, obj));
    EXPECT(!(npsoff_object_flags_get(env, obj) & NPSOFF_OBJECT_ASLEEP), "the object to be awake");

    /* add_local_force(objectptr); and its modifications. */
    puts("add_local_force(), then modifying it");
    npsoff_force_def fdef = npsoff_force_default_def();
    fdef.name = "tow";
    npsoff_force_id force;
    CHECK(npsoff_object_add_force(env, obj, &fdef, &force));
    const double origin[3] = {2, 0, 0}, lo[3] = {-1, -1, -1}, hi[3] = {1, 1, 1}, dir[3] = {0, 0, 2};
    CHECK(npsoff_force_set_origin(env, force, origin));             /* modify_force_origin() */
    CHECK(npsoff_force_set_origin_range(env, force, lo, hi));       /* _origin_lower(), _origin_upper() */
    CHECK(npsoff_force_set_direction(env, force, dir));             /* modify_force_direction() */
    CHECK(npsoff_force_set_magnitude(env, force, 90000));           /* modify_force_magnitude() */
    CHECK(npsoff_force_set_magnitude_range(env, force, 0, 80000));  /* modify_force_magnitude_constraints() */
    CHECK(npsoff_force_set_type(env, force, NPSOFF_NON_DEFORMING)); /* modify_force_type() */
    double applied_origin[3], applied[3];
    CHECK(npsoff_force_applied(env, force, applied_origin, applied));
    printf("  applies %g %g %g N at %g %g %g (object frame)\n", applied[0], applied[1], applied[2],
           applied_origin[0], applied_origin[1], applied_origin[2]);
    EXPECT(near3(applied, 0, 0, 80000, 1e-9), "the magnitude clamped to 80000 N along +Z");
    EXPECT(near3(applied_origin, 1, 0, 0, 1e-12), "the origin clamped to x = 1");

    /* suspend_force(forceptr); wakeup_force(forceptr); */
    puts("suspend_force(), wakeup_force()");
    CHECK(npsoff_force_suspend(env, force));
    EXPECT(npsoff_force_asleep(env, force), "the force to be asleep");
    CHECK(npsoff_force_wake(env, force));
    EXPECT(!npsoff_force_asleep(env, force), "the force to be awake");

    /* add_global_force(): a steady wind of 2 N along +Z on every object. */
    puts("add_global_force(): wind");
    npsoff_global_def wind = npsoff_global_default_def();
    wind.name = "wind";
    wind.type = NPSOFF_CONSTANT;
    wind.direction[0] = 0, wind.direction[1] = 0, wind.direction[2] = 1;
    wind.magnitude = 2;
    npsoff_global_id wind_id;
    CHECK(npsoff_env_add_global(env, &wind, &wind_id));

    /* update_environment(): 100 steps of 0.01 s.  The probe, 1 kg at rest, falls g t^2 / 2 and
     * drifts with the wind a t^2 / 2 = 1 m (RK4 is exact for constant acceleration). */
    puts("update_environment() x 100, dt 0.01 s");
    for (int i = 0; i < 100; i++)
        CHECK(npsoff_env_step(env, 0.01));
    double p[3];
    CHECK(npsoff_object_get(env, probe, NPSOFF_POSITION, p));
    printf("  the probe is at %.9f %.9f %.9f\n", p[0], p[1], p[2]);
    EXPECT(near3(p, 0, 1000 - 9.80665 / 2, 1, 1e-9), "the probe to fall 4.903325 m and drift 1 m");
    npsoff_env_stats stats;
    npsoff_env_stats_get(env, &stats);
    EXPECT(stats.steps == 100 && stats.objects == 3 && stats.global_forces == 2 && stats.frozen_objects == 0,
           "100 steps, 3 objects, 2 global forces (%llu, %zu, %zu)", (unsigned long long)stats.steps,
           stats.objects, stats.global_forces);

    /* update_only_this_object(objectptr); */
    puts("update_only_this_object()");
    double before[3], after[3], probe_before[3], probe_after[3];
    CHECK(npsoff_object_get(env, loaded, NPSOFF_POSITION, before));
    CHECK(npsoff_object_get(env, probe, NPSOFF_POSITION, probe_before));
    CHECK(npsoff_object_step(env, loaded, 0.01));
    CHECK(npsoff_object_get(env, loaded, NPSOFF_POSITION, after));
    CHECK(npsoff_object_get(env, probe, NPSOFF_POSITION, probe_after));
    EXPECT(after[0] != before[0], "the stepped object to move");
    EXPECT(near3(probe_after, probe_before[0], probe_before[1], probe_before[2], 0), "the others to stay");

    /* objmatrixptr = object_matrix(objectptr); and the view from its viewpoint. */
    puts("object_matrix(), and the view matrix from the object's viewpoint");
    const double level[3] = {0, 90 * DEG, 0}, still[3] = {0, 0, 0};
    CHECK(npsoff_object_set(env, obj, NPSOFF_ORIENTATION, level));
    CHECK(npsoff_object_set(env, obj, NPSOFF_ANGULAR_VELOCITY, still));
    double m[16], view[16], pos[3];
    CHECK(npsoff_object_matrix(env, obj, m));
    CHECK(npsoff_object_view_matrix(env, obj, view));
    CHECK(npsoff_object_get(env, obj, NPSOFF_POSITION, pos));
    printf("  object X axis in the world: %g %g %g; origin %.3f %.3f %.3f\n", tidy(m[0]), tidy(m[1]),
           tidy(m[2]), m[12], m[13], m[14]);
    /* Yawed 90 degrees (nose left), the nose points along world -Z. */
    EXPECT(near3(m, 0, 0, -1, 1e-12), "the nose along -Z (%g %g %g)", m[0], m[1], m[2]);
    EXPECT(near3(m + 12, pos[0], pos[1], pos[2], 1e-9), "the translation to be the position");
    double vp[3], ahead[3], world[3], eye[3];
    CHECK(npsoff_object_get(env, obj, NPSOFF_VIEWPOINT, vp));
    transform(m, vp, world);
    transform(view, world, eye);
    EXPECT(near3(eye, 0, 0, 0, 1e-9), "the viewpoint at the eye (%g %g %g)", eye[0], eye[1], eye[2]);
    ahead[0] = vp[0] + 1, ahead[1] = vp[1], ahead[2] = vp[2];
    transform(m, ahead, world);
    transform(view, world, eye);
    EXPECT(near3(eye, 0, 0, -1, 1e-9), "the object's +X ahead, along eye -Z (%g %g %g)", eye[0], eye[1],
           eye[2]);

    /* delete_local_force(); delete_global_force(); delete_object_from_environment(); */
    puts("delete_local_force(), delete_global_force(), delete_object_from_environment()");
    CHECK(npsoff_object_remove_force(env, force));
    EXPECT(npsoff_force_set_magnitude(env, force, 1) == NPSOFF_ERR_STALE,
           "a deleted force's handle to be stale");
    CHECK(npsoff_env_remove_global(env, wind_id));
    EXPECT(!npsoff_global_valid(env, wind_id), "a deleted global force's handle to be stale");
    CHECK(npsoff_env_remove_object(env, obj));
    EXPECT(npsoff_object_step(env, obj, 0.01) == NPSOFF_ERR_STALE, "a deleted object's handle to be stale");
    EXPECT(!npsoff_object_valid(env, obj), "the deleted object to be gone");
    EXPECT(npsoff_object_valid(env, loaded) && npsoff_object_valid(env, probe), "the others to remain");

    npsoff_env_destroy(env);
    npsoff_shutdown();
    if (failures) {
        fprintf(stderr, "runtime_demo: %d expectation%s failed\n", failures, failures == 1 ? "" : "s");
        return 1;
    }
    puts("runtime_demo: every call succeeded and every outcome was as expected");
    return 0;
}
