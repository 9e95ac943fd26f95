/* test_mover_drive.c - the Mover Tool's test drive through its message handler (no sockets;
 * time given to it): play, pause, step, reset and speed keep simulated time exact; inputs are
 * recorded as a drive script whose replay through the player gives every recorded state bit
 * for bit; seeking back replays; live edits become inputs; the state and history frames say
 * what the drive holds; the testbed; exports; and bad drive messages change nothing. */
#include <jansson.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmocka.h>

#include "app.h"
#include "doc.h"
#include "drive.h"
#include "drive_frames.h"
#include "npsoff/compiler.h"
#include "npsoff/formats.h"
#include "npsoff/script.h"
#include "testutil.h"

#define S_NS 1000000000LL

static char dir[256];

static void write_file(const char *p, const char *text, size_t n) {
    FILE *f = fopen(p, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(text, 1, n, f), n);
    fclose(f);
}

/* The jet and the breakable cube, copied to a scratch folder, opened in an app. */
static int setup(void **state) {
    static mover_app app;
    snprintf(dir, sizeof dir, "/tmp/offc-mover-drive-XXXXXX");
    if (!mkdtemp(dir)) return -1;
    static const char *const files[2] = {"examples/jet.off", "examples/breakable_cube.off"};
    mover_doc **docs = calloc(2, sizeof *docs);
    for (int i = 0; i < 2; i++) {
        size_t n;
        char *text = tu_read_file(files[i], &n), path[400], why[256];
        snprintf(path, sizeof path, "%s/%s", dir, strrchr(files[i], '/') + 1);
        write_file(path, text, n);
        free(text);
        docs[i] = mover_doc_open(path, why, sizeof why);
        if (!docs[i]) return -1;
    }
    mover_app_init(&app, docs, 2);
    if (!app.drive || !app.drive->env) return -1;
    /* The tests set the time themselves: no wall-clock budget may cut an advance short (under
     * load, a budget of 50 ms took 64 steps of 100; test_step_budget tests the budget). */
    app.drive->budget_ns = 0;
    *state = &app;
    return 0;
}

static int teardown(void **state) {
    mover_app_release(*state);
    char cmd[400];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    return system(cmd) == 0 ? 0 : -1;
}

/* Sends one message from client 1 at time now; the replies. */
static mover_replies at(mover_app *app, int64_t now, const char *msg) {
    mover_replies r = {0};
    mover_handle_client(app, 1, now, (const unsigned char *)msg, strlen(msg), false, &r);
    assert_false(r.nomem);
    return r;
}

static json_t *reply_json(const mover_replies *r, size_t k) {
    assert_true(k < r->n);
    assert_false(r->items[k].binary);
    json_error_t e;
    json_t *j = json_loadb((const char *)r->items[k].data, r->items[k].len, 0, &e);
    assert_non_null(j);
    return j;
}

/* The first reply: ok, or a failure naming the error. */
static json_t *ok(mover_app *app, int64_t now, const char *msg) {
    mover_replies r = at(app, now, msg);
    json_t *j = reply_json(&r, 0);
    if (strcmp(json_string_value(json_object_get(j, "type")), "reply") != 0)
        fail_msg("%s -> %s: %s", msg, json_string_value(json_object_get(j, "code")),
                 json_string_value(json_object_get(j, "message")));
    mover_replies_free(&r);
    return j;
}

static void ok0(mover_app *app, int64_t now, const char *msg) { json_decref(ok(app, now, msg)); }

/* One error reply with this code. */
static void refused(mover_app *app, const char *msg, const char *code) {
    mover_drive *d = app->drive;
    uint64_t step = d->step;
    size_t events = d->script.nevents;
    mover_replies r = at(app, 0, msg);
    json_t *j = reply_json(&r, 0);
    if (strcmp(json_string_value(json_object_get(j, "type")), "error") != 0 ||
        strcmp(json_string_value(json_object_get(j, "code")), code) != 0)
        fail_msg("%s: expected the error %s, got %s", msg, code, (const char *)r.items[0].data);
    assert_int_equal(r.n, 1);
    json_decref(j);
    mover_replies_free(&r);
    assert_int_equal(d->step, step);
    assert_int_equal(d->script.nevents, events);
}

static void tick(mover_app *app, int64_t now) {
    mover_replies r = {0};
    mover_tick_drive(app, now, &r);
    mover_replies_free(&r);
}

static npsoff_sample sample_of(const mover_drive *d, size_t obj) {
    npsoff_sample s;
    assert_int_equal(npsoff_sample_take(d->env, d->objects[obj].id, &s), NPSOFF_OK);
    return s;
}

/* ---- the clock ---- */

/* The wall-clock budget of one advance: with 1 ns, the advance stops at its first check (16
 * steps), says it fell behind, and plays on from there as if no time had passed; with none, a
 * second is 100 steps. */
static void test_step_budget(void **state) {
    mover_app *app = *state;
    mover_drive *d = app->drive;
    ok0(app, 0, "{\"type\":\"reset\"}");
    assert_int_equal(d->budget_ns, 0);
    d->budget_ns = 1;
    ok0(app, 5 * S_NS, "{\"type\":\"play\"}");
    tick(app, 6 * S_NS);
    assert_int_equal(d->step, 16);
    assert_true(d->behind);
    assert_int_equal(d->anchor_step, 16);
    d->budget_ns = 0;
    tick(app, 7 * S_NS);
    assert_int_equal(d->step, 116);
    ok0(app, 7 * S_NS, "{\"type\":\"pause\"}");
    ok0(app, 0, "{\"type\":\"reset\"}");
    assert_int_equal(d->step, 0);
    assert_int_equal(d->budget_ns, 0);
    mover_drive *fresh = mover_drive_new(app->docs, app->ndocs, NULL);
    assert_non_null(fresh);
    assert_int_equal(fresh->budget_ns, MOVER_STEP_BUDGET_NS);
    mover_drive_free(fresh);
}

static void test_time_is_exact(void **state) {
    mover_app *app = *state;
    ok0(app, 0, "{\"type\":\"reset\"}");
    mover_drive *d = app->drive;
    assert_int_equal(d->step, 0);
    assert_false(d->playing);
    /* 1 s of play at 1x with dt 0.01: 100 steps, whatever the ticks in between */
    ok0(app, 5 * S_NS, "{\"type\":\"play\"}");
    for (int k = 1; k <= 7; k++)
        tick(app, 5 * S_NS + k * (S_NS / 7));
    tick(app, 6 * S_NS);
    assert_int_equal(d->step, 100);
    /* 0.5 s more at 2x: 100 more */
    ok0(app, 6 * S_NS, "{\"type\":\"speed\",\"speed\":2}");
    tick(app, 6 * S_NS + S_NS / 4);
    assert_int_equal(d->step, 150);
    tick(app, 6 * S_NS + S_NS / 2);
    assert_int_equal(d->step, 200);
    /* 0.1x: 1 s is 10 steps */
    ok0(app, 6 * S_NS + S_NS / 2, "{\"type\":\"speed\",\"speed\":0.1}");
    tick(app, 7 * S_NS + S_NS / 2);
    assert_int_equal(d->step, 210);
    /* paused, time passes and nothing moves */
    ok0(app, 7 * S_NS + S_NS / 2, "{\"type\":\"pause\"}");
    npsoff_sample before = sample_of(d, 0);
    tick(app, 100 * S_NS);
    assert_int_equal(d->step, 210);
    npsoff_sample after = sample_of(d, 0);
    assert_memory_equal(&before, &after, sizeof before);
    npsoff_env_stats st;
    npsoff_env_stats_get(d->env, &st);
    assert_true(st.time == 210 * 0.01 || fabs(st.time - 2.1) < 1e-12);
    /* single steps */
    json_t *j = ok(app, 0, "{\"type\":\"step\",\"n\":7}");
    assert_int_equal(json_integer_value(json_object_get(j, "step")), 217);
    json_decref(j);
    ok0(app, 0, "{\"type\":\"step\"}");
    assert_int_equal(d->step, 218);
    /* the trimmed jet flies level: after 2.18 s at 150 m/s, straight on */
    npsoff_sample s = sample_of(d, 0);
    assert_true(fabs(s.position[0] - 327) < 1e-6 && fabs(s.position[1]) < 1e-9);
    /* reset: the initial state, step 0 */
    ok0(app, 0, "{\"type\":\"reset\"}");
    assert_int_equal(d->step, 0);
    assert_int_equal(d->end_step, 0);
    s = sample_of(d, 0);
    assert_true(s.position[0] == 0 && s.velocity[0] == 150 && s.orientation_deg[2] == 0);
    /* a drive kept from playing for a minute catches up no more than a second of it */
    ok0(app, 0, "{\"type\":\"speed\",\"speed\":1}");
    ok0(app, 0, "{\"type\":\"play\"}");
    tick(app, 60 * S_NS);
    assert_int_equal(d->step, 100);
    assert_true(d->behind);
    ok0(app, 0, "{\"type\":\"pause\"}");
}

/* ---- inputs, the script, and its replay ---- */

typedef struct text {
    char *p;
    size_t n, cap;
} text;

static void text_write(void *user, const char *bytes, size_t n) {
    text *t = user;
    if (t->n + n + 1 > t->cap) {
        t->cap = (t->n + n + 1) * 2;
        t->p = realloc(t->p, t->cap);
        assert_non_null(t->p);
    }
    memcpy(t->p + t->n, bytes, n);
    t->n += n;
    t->p[t->n] = '\0';
}

static char *export_of(const mover_drive *d, int format, unsigned long every) {
    text t = {0};
    char why[320];
    if (!mover_drive_export(d, format, every, (npsoff_sink){text_write, &t}, why, sizeof why))
        fail_msg("%s", why);
    return t.p;
}

/* The script of the drive replayed through a player over the files (as offc sim --script does):
 * every step's state equals the recording's, bit for bit. */
static void check_replay(const mover_drive *d, const char *const *paths, size_t n) {
    char *script = export_of(d, MOVER_EXPORT_SCRIPT, 1);
    npsoff_script s;
    npsoff_script_errors *errs = calloc(1, sizeof *errs);
    if (npsoff_script_parse(script, strlen(script), &s, errs) != NPSOFF_OK)
        fail_msg("%u: %s\n%s", errs->items[0].line, errs->items[0].message, script);
    npsoff_env_def def = npsoff_env_default_def();
    def.threads = 1;
    def.integrator = s.integrator;
    npsoff_env *env = NULL;
    assert_int_equal(npsoff_env_create(&def, &env), NPSOFF_OK);
    npsoff_labels *labels = npsoff_labels_new();
    npsoff_player_object po[8];
    for (size_t i = 0; i < n; i++) {
        npsoff_diags *sink = npsoff_diags_new(0);
        npsoff_ir *ir = NULL;
        assert_int_equal(npsoff_compile_file(paths[i], NULL, sink, &ir), NPSOFF_OK);
        npsoff_diags_free(sink);
        if (s.gravity_mode == NPSOFF_SCRIPT_GRAVITY_VALUE) { /* as offc sim --gravity */
            size_t kept = 0;
            for (size_t g = 0; g < ir->nglobal_forces; g++)
                if (ir->global_forces[g].type != NPSOFF_GRAVITY)
                    ir->global_forces[kept++] = ir->global_forces[g];
            ir->nglobal_forces = kept;
        }
        assert_int_equal(npsoff_env_add_ir(env, ir, NPSOFF_ADD_GLOBAL_FORCES, &po[i].id), NPSOFF_OK);
        po[i].label = npsoff_labels_take_object(labels, env, po[i].id, paths[i]);
    }
    if (s.gravity_mode == NPSOFF_SCRIPT_GRAVITY_VALUE && s.gravity > 0) {
        npsoff_global_def g = npsoff_global_default_def();
        g.name = "gravity";
        g.acceleration = s.gravity;
        assert_int_equal(npsoff_env_add_global(env, &g, NULL), NPSOFF_OK);
    }
    npsoff_player p;
    assert_int_equal(npsoff_player_init(&p, env, po, n, &s), NPSOFF_OK);
    assert_true(npsoff_player_check(&p, errs));
    assert_int_equal(s.steps, d->end_step);
    for (uint64_t k = 0; k <= s.steps; k++) {
        if (k > 0) assert_int_equal(npsoff_player_step(&p), NPSOFF_OK);
        /* the events at k act before k's sample, at the drive's end too */
        assert_int_equal(npsoff_player_apply_due(&p, k), NPSOFF_OK);
        const double *rec = mover_drive_recorded(d, k);
        assert_non_null(rec);
        for (size_t i = 0; i < n; i++) {
            npsoff_sample a;
            npsoff_sample_take(env, po[i].id, &a);
            const double *x = rec + d->objects[i].rec_offset;
            double b[12];
            memcpy(b, x, sizeof b);
            if (memcmp(&a, b, sizeof b) != 0)
                fail_msg("object %zu differs from the recording at step %llu", i, (unsigned long long)k);
        }
    }
    npsoff_player_release(&p);
    npsoff_script_release(&s);
    npsoff_env_destroy(env);
    npsoff_labels_free(labels);
    free(errs);
    free(script);
}

static void test_inputs_and_replay(void **state) {
    mover_app *app = *state;
    mover_drive *d = app->drive;
    ok0(app, 0, "{\"type\":\"reset\"}");
    /* full throttle and the stick back, by the protocol's control message */
    json_t *j = ok(app, 0, "{\"type\":\"set_control\",\"control\":\"throttle\",\"translation\":[0.1,0,0]}");
    assert_false(json_is_true(json_object_get(j, "clamped")));
    json_decref(j);
    ok0(app, 0, "{\"type\":\"step\",\"n\":50}");
    j = ok(app, 0,
           "{\"type\":\"set_control\",\"object\":\"jet\",\"control\":\"stick\",\"rotation\":[0,0,0.5]}");
    assert_true(json_is_true(json_object_get(j, "clamped"))); /* past its 20 degrees */
    json_decref(j);
    ok0(app, 0, "{\"type\":\"step\",\"n\":30}");
    ok0(app, 0, "{\"type\":\"set_control\",\"control\":\"stick\",\"rotation\":[0,0,0]}");
    /* the lowest layer: a velocity set directly, a push with the mouse's spring */
    ok0(app, 0, "{\"type\":\"set_state\",\"angular\":[0.01,0,0]}");
    ok0(app, 0, "{\"type\":\"grab\",\"point\":[5,0,0],\"target\":[150,20,0]}");
    ok0(app, 0, "{\"type\":\"step\",\"n\":10}");
    ok0(app, 0, "{\"type\":\"drag\",\"target\":[160,25,0]}");
    ok0(app, 0, "{\"type\":\"step\",\"n\":10}");
    ok0(app, 0, "{\"type\":\"release\"}");
    ok0(app, 0, "{\"type\":\"kinematic\",\"on\":true}");
    ok0(app, 0, "{\"type\":\"step\",\"n\":5}");
    ok0(app, 0, "{\"type\":\"kinematic\",\"on\":false}");
    ok0(app, 0, "{\"type\":\"step\",\"n\":15}");
    assert_int_equal(d->step, 120);
    assert_int_equal(d->end_step, 120);
    assert_int_equal(d->script.nevents, 9);
    assert_int_equal(d->script.events[1].step, 50);
    assert_string_equal(d->script.events[1].target, "jet/stick");
    assert_true(d->script.events[1].clamped);
    /* the script says it all */
    char *script = export_of(d, MOVER_EXPORT_SCRIPT, 1);
    assert_non_null(strstr(script, "\ndt 0.01\nintegrator rk4\ngravity files\nobject jet crc32 "));
    assert_non_null(strstr(
        script, "\nsteps 120\n@0 control jet/throttle translation 0.1 0 0\n"
                "@0.5 control jet/stick rotation 0 0 0.5\n@0.8 control jet/stick rotation 0 0 0\n"
                "@0.8 set jet angular 0.01 0 0\n@0.8 grab jet point 5 0 0 target 150 20 0 stiffness "));
    assert_non_null(
        strstr(script, "\n@0.9 drag jet target 160 25 0\n@1 release jet\n@1 suspend jet\n@1.05 wake jet\n"));
    free(script);
    char path[400];
    snprintf(path, sizeof path, "%s/jet.off", dir);
    const char *paths[] = {path};
    check_replay(d, paths, 1);
    /* the CSV export is offc sim's CSV of the same drive: its head, and a row per 10 steps */
    char *csv = export_of(d, MOVER_EXPORT_CSV, 10);
    static const char head[] =
        "t,object,x,y,z,roll_deg,yaw_deg,pitch_deg,vx_world,vy_world,vz_world,wx_object,"
        "wy_object,wz_object\n0,jet,0,0,0,0,0,0,150,0,0,0,0,0\n0.1,jet,";
    assert_memory_equal(csv, head, sizeof head - 1);
    size_t rows = 0;
    for (const char *p = csv; *p; p++)
        rows += *p == '\n';
    assert_int_equal(rows, 1 + 13);
    assert_non_null(strstr(csv, "\n1.2,jet,"));
    free(csv);
    char *json = export_of(d, MOVER_EXPORT_JSON, 60);
    assert_non_null(strstr(json,
                           "{\"integrator\":\"rk4\",\"dt\":0.01,\"duration\":1.2,\"steps\":120,\"every\":60,"
                           "\"gravity\":null,\n\"units\":"));
    assert_non_null(strstr(json, "\n\"events\":[\n{\"t\":0,\"type\":\"control\",\"target\":\"jet/throttle\","
                                 "\"translation\":[0.1,0,0],\"clamped\":false},"));
    free(json);
    /* A control given while the drive is paused at its end acts there, before the last sample,
     * as an event at any step does before its own (test_inputs_at_the_end has more). */
    ok0(app, 0, "{\"type\":\"set_control\",\"control\":\"throttle\",\"translation\":[0.05,0,0]}");
    assert_int_equal(d->script.nevents, 10);
    script = export_of(d, MOVER_EXPORT_SCRIPT, 1);
    assert_non_null(strstr(script, "\n@1.05 wake jet\n@1.2 control jet/throttle translation 0.05 0 0\n"));
    free(script);
    check_replay(d, paths, 1);
    ok0(app, 0, "{\"type\":\"reset\"}");
}

static void test_seek_and_take_over(void **state) {
    mover_app *app = *state;
    mover_drive *d = app->drive;
    ok0(app, 0, "{\"type\":\"reset\"}");
    ok0(app, 0, "{\"type\":\"set_control\",\"control\":\"stick\",\"rotation\":[0.2,0,0.1]}");
    ok0(app, 0, "{\"type\":\"step\",\"n\":40}");
    ok0(app, 0, "{\"type\":\"set_control\",\"control\":\"stick\",\"rotation\":[0,0,0]}");
    ok0(app, 0, "{\"type\":\"step\",\"n\":60}");
    npsoff_sample at100 = sample_of(d, 0);
    /* back to step 30: made again and replayed, its state the recorded one */
    json_t *j = ok(app, 0, "{\"type\":\"seek\",\"step\":30}");
    assert_int_equal(json_integer_value(json_object_get(j, "step")), 30);
    json_decref(j);
    assert_int_equal(d->step, 30);
    assert_int_equal(d->end_step, 100);
    npsoff_sample s = sample_of(d, 0);
    assert_memory_equal(&s, mover_drive_recorded(d, 30), sizeof s);
    /* and on to the end of the recording, the inputs coming from it */
    ok0(app, 0, "{\"type\":\"seek\",\"step\":100}");
    s = sample_of(d, 0);
    assert_memory_equal(&s, &at100, sizeof s);
    /* played back in real time, a replay takes no new inputs of its own */
    ok0(app, 0, "{\"type\":\"seek\",\"step\":50}");
    ok0(app, 0, "{\"type\":\"play\"}");
    tick(app, S_NS / 2); /* 50 steps: to the end of the recording */
    assert_int_equal(d->step, 100);
    ok0(app, 0, "{\"type\":\"pause\"}");
    s = sample_of(d, 0);
    assert_memory_equal(&s, &at100, sizeof s);
    assert_int_equal(d->script.nevents, 2);
    /* taken over at step 20: what was recorded after it goes, the new input stays */
    ok0(app, 0, "{\"type\":\"seek\",\"step\":20}");
    ok0(app, 0, "{\"type\":\"set_control\",\"control\":\"pedals\",\"rotation\":[0,0.1,0]}");
    assert_int_equal(d->end_step, 20);
    assert_int_equal(d->script.nevents, 2);
    assert_int_equal(d->script.events[1].step, 20);
    assert_string_equal(d->script.events[1].target, "jet/pedals");
    ok0(app, 0, "{\"type\":\"step\",\"n\":30}");
    char path[400];
    snprintf(path, sizeof path, "%s/jet.off", dir);
    const char *paths[] = {path};
    check_replay(d, paths, 1);
    ok0(app, 0, "{\"type\":\"reset\"}");
}

/* ---- live edits ---- */

static void test_live_edits(void **state) {
    mover_app *app = *state;
    mover_drive *d = app->drive;
    ok0(app, 0, "{\"type\":\"reset\"}");
    ok0(app, 0, "{\"type\":\"step\",\"n\":10}");
    /* a force's magnitude: applied at once through the runtime's setter, recorded */
    ok0(app, 0,
        "{\"type\":\"edit\",\"doc\":0,\"edits\":[{\"op\":\"set\",\"block\":\"defforce\",\"name\":\"drag\","
        "\"field\":\"force_magnitude\",\"args\":[90000]}]}");
    assert_int_equal(d->script.nevents, 1);
    const npsoff_script_event *e = &d->script.events[0];
    assert_int_equal(e->kind, NPSOFF_EVENT_FORCE);
    assert_int_equal(e->field, NPSOFF_FF_MAGNITUDE);
    assert_int_equal(e->step, 10);
    assert_true(e->v[0] == 90000);
    assert_string_equal(e->target, "jet/drag");
    double o[3], v[3];
    npsoff_force_applied(d->env, npsoff_object_find_force(d->env, d->objects[0].id, "drag"), o, v);
    assert_true(v[0] == -90000);
    /* the mass (the inertia, which the file gives, stays as given) */
    ok0(app, 0,
        "{\"type\":\"edit\",\"doc\":0,\"edits\":[{\"op\":\"set\",\"block\":\"defphysics\","
        "\"field\":\"mass_amount\",\"args\":[17000]}]}");
    assert_int_equal(d->script.nevents, 3);
    assert_int_equal(d->script.events[1].kind, NPSOFF_EVENT_MASS);
    assert_int_equal(d->script.events[2].kind, NPSOFF_EVENT_INERTIA);
    double mass, in[3][3];
    npsoff_object_mass(d->env, d->objects[0].id, &mass);
    npsoff_object_inertia(d->env, d->objects[0].id, in);
    assert_true(mass == 17000 && in[0][0] == 35000 && in[2][2] == 185000);
    /* a mapping's matrix */
    ok0(app, 0,
        "{\"type\":\"edit\",\"doc\":0,\"edits\":[{\"op\":\"set\",\"block\":\"defmapping\",\"name\":\"stick_"
        "pitch\","
        "\"field\":\"rot_to_force_vector\",\"args\":[0,0,0,0,0,-500,0,0,0]}]}");
    assert_int_equal(d->script.nevents, 4);
    assert_int_equal(d->script.events[3].kind, NPSOFF_EVENT_MAPPING);
    ok0(app, 0, "{\"type\":\"set_control\",\"control\":\"stick\",\"rotation\":[0,0,0.1]}");
    npsoff_force_applied(d->env, npsoff_object_find_force(d->env, d->objects[0].id, "stabilizer"), o, v);
    /* -500 N/rad (the message is SI), times 0.1 rad, on the 7.5 kN down */
    assert_true(fabs(v[1] - (-7500 - 50)) < 1e-9);
    /* an initial state does not move the drive; a new force waits for the reset */
    ok0(app, 0,
        "{\"type\":\"edit\",\"doc\":0,\"edits\":[{\"op\":\"set\",\"block\":\"defphysics\","
        "\"field\":\"location\",\"args\":[0,500,0]},{\"op\":\"add_block\",\"block\":\"defforce\",\"name\":"
        "\"flaps\","
        "\"fields\":[{\"field\":\"force_direction\",\"args\":[0,1,0]}]}]}");
    assert_int_equal(d->script.nevents, 5);
    assert_non_null(
        strstr(d->pending, "forces were added, removed or renamed: it takes effect at the next reset"));
    ok0(app, 0, "{\"type\":\"step\",\"n\":10}");
    char path[400];
    snprintf(path, sizeof path, "%s/jet.off", dir);
    const char *paths[] = {path};
    check_replay(d, paths, 1); /* the file on disk is the one the drive began from */
    /* reset: the edited text, from its initial state (now 500 m up) */
    ok0(app, 0, "{\"type\":\"reset\"}");
    assert_string_equal(d->pending, "");
    npsoff_sample s = sample_of(d, 0);
    assert_true(s.position[1] == 500);
    assert_int_equal(d->objects[0].nforces, 9);
    /* undo everything, for the tests after */
    for (int k = 0; k < 4; k++)
        ok0(app, 0, "{\"type\":\"undo\",\"doc\":0}");
    ok0(app, 0, "{\"type\":\"reset\"}");
    assert_int_equal(d->objects[0].nforces, 8);
}

/* The drive's object is the document's compiled object, shared (no second compile, no copy of
 * the geometry), and bit for bit what compiling the text gives; an edit of the document leaves
 * it as it was (the document's own object goes, the drive's stays whole) until the reset. */
static char *binary_of(const npsoff_ir *ir, size_t *size) {
    void *data = NULL;
    assert_int_equal(npsoff_write_binary(ir, NULL, &data, size, NULL, NULL), NPSOFF_OK);
    char *copy = malloc(*size);
    memcpy(copy, data, *size);
    npsoff_free(data);
    return copy;
}

static char *compiled_binary(const mover_doc *doc, size_t *size) {
    npsoff_diags *s = npsoff_diags_new(0);
    npsoff_ir *ir = NULL;
    assert_int_equal(npsoff_compile_buffer(doc->path, doc->text, doc->len, NULL, s, &ir), NPSOFF_OK);
    char *b = binary_of(ir, size);
    npsoff_ir_free(ir);
    npsoff_diags_free(s);
    return b;
}

static void assert_drive_object(const mover_drive *d, const char *want, size_t nwant) {
    size_t n = 0;
    char *got = binary_of(npsoff_object_ir(d->env, d->objects[0].id), &n);
    assert_int_equal(n, nwant);
    assert_memory_equal(got, want, n);
    free(got);
}

static void test_drive_shares_the_object(void **state) {
    mover_app *app = *state;
    mover_drive *d = app->drive;
    mover_doc *doc = app->docs[0];
    ok0(app, 0, "{\"type\":\"reset\"}");
    size_t n0 = 0;
    char *before = compiled_binary(doc, &n0);
    assert_drive_object(d, before, n0);
    const npsoff_ir *mine = npsoff_object_ir(d->env, d->objects[0].id);
    assert_ptr_equal(mine->vertices, mover_doc_ir(doc)->vertices);
    assert_ptr_equal(mine->polygons, mover_doc_ir(doc)->polygons);
    assert_non_null(d->start_ir[0]);
    assert_null(d->start_text[0]);
    /* an edit the drive cannot take live (the initial position), then a step: the document has
     * a new object, its old one is gone, the drive's is still the one it began from */
    ok0(app, 0,
        "{\"type\":\"edit\",\"doc\":0,\"edits\":[{\"op\":\"set\",\"block\":\"defphysics\","
        "\"field\":\"location\",\"args\":[0,750,0]}]}");
    assert_ptr_not_equal(mover_doc_ir(doc), mine);
    ok0(app, 0, "{\"type\":\"step\",\"n\":3}");
    assert_drive_object(d, before, n0);
    assert_true(npsoff_object_ir(d->env, d->objects[0].id)->physics.location[1] != 750);
    /* seeking back rebuilds from the object the drive began from */
    ok0(app, 0, "{\"type\":\"seek\",\"step\":1}");
    assert_drive_object(d, before, n0);
    /* the reset takes the edited document's object */
    ok0(app, 0, "{\"type\":\"reset\"}");
    size_t n1 = 0;
    char *after = compiled_binary(doc, &n1);
    assert_drive_object(d, after, n1);
    assert_true(npsoff_object_ir(d->env, d->objects[0].id)->physics.location[1] == 750);
    /* a text with errors: the drive takes the text and compiles it to say why it cannot drive it */
    size_t len = doc->len;
    char *bad = malloc(len + 16);
    memcpy(bad, doc->text, len);
    memcpy(bad + len, "\ndefpolx 1 2\n", 14);
    assert_true(mover_doc_set_text(doc, bad, len + 14, true));
    free(bad);
    assert_true(doc->stale);
    assert_false(mover_drive_reset(d, app->docs, app->ndocs));
    assert_null(d->env);
    assert_null(d->start_ir[0]);
    assert_non_null(d->start_text[0]);
    assert_non_null(strstr(d->error, "has errors: fix them to drive it"));
    /* undone twice: the text the drive began from, its object again */
    assert_true(mover_doc_undo(doc));
    assert_true(mover_doc_undo(doc));
    assert_true(mover_drive_reset(d, app->docs, app->ndocs));
    assert_drive_object(d, before, n0);
    free(before);
    free(after);
}

/* Set initial state from now: the pose and velocity go into the file's initial conditions. */
static void test_set_initial(void **state) {
    mover_app *app = *state;
    mover_drive *d = app->drive;
    ok0(app, 0, "{\"type\":\"reset\"}");
    ok0(app, 0, "{\"type\":\"set_control\",\"control\":\"stick\",\"rotation\":[0,0,0.2]}");
    ok0(app, 0, "{\"type\":\"step\",\"n\":100}");
    npsoff_sample now = sample_of(d, 0);
    double w[3];
    npsoff_object_get(d->env, d->objects[0].id, NPSOFF_ANGULAR_VELOCITY, w);
    uint64_t rev = app->docs[0]->revision;
    ok0(app, 0, "{\"type\":\"set_initial\"}");
    assert_true(app->docs[0]->revision > rev);
    const npsoff_ir *ir = mover_doc_ir(app->docs[0]);
    for (int k = 0; k < 3; k++) {
        assert_true(fabs(ir->physics.location[k] - now.position[k]) < 1e-9 * fmax(1, fabs(now.position[k])));
        assert_true(fabs(ir->physics.angular[k] - w[k]) < 1e-12);
    }
    assert_true(fabs(ir->physics.orientation[2] - now.orientation_deg[2] * 3.14159265358979323846 / 180) <
                1e-12);
    /* the drive went on as it was; a reset starts from there */
    assert_int_equal(d->step, 100);
    ok0(app, 0, "{\"type\":\"reset\"}");
    npsoff_sample s = sample_of(d, 0);
    assert_true(fabs(s.position[0] - now.position[0]) < 1e-6);
    ok0(app, 0, "{\"type\":\"undo\",\"doc\":0}");
    ok0(app, 0, "{\"type\":\"reset\"}");
}

/* ---- frames ---- */

static void test_frames(void **state) {
    mover_app *app = *state;
    mover_drive *d = app->drive;
    ok0(app, 0, "{\"type\":\"reset\"}");
    mover_replies r = at(app, 0, "{\"type\":\"subscribe\",\"rate\":30}");
    assert_int_equal(r.n, 2); /* the reply, and a frame at once */
    assert_true(r.items[1].binary && r.items[1].to == MOVER_TO_CLIENT && r.items[1].client == 1);
    mover_replies_free(&r);
    ok0(app, 0, "{\"type\":\"set_control\",\"id\":42,\"control\":\"throttle\",\"translation\":[0.2,0,0]}");
    ok0(app, 0, "{\"type\":\"step\",\"n\":3}");
    mover_replies t = {0};
    mover_tick_drive(app, 1, &t);
    assert_int_equal(t.n, 1); /* the step's frame */
    const unsigned char *f = t.items[0].data;
    uint32_t h[16];
    memcpy(h, f, sizeof h);
    assert_int_equal(h[0], MOVER_STATE_MAGIC);
    assert_int_equal(h[1], 2);   /* version 2: the DIS ghosts at the end */
    assert_int_equal(h[4], 3);   /* step */
    assert_int_equal(h[6], 3);   /* end */
    assert_int_equal(h[8], 1);   /* objects */
    assert_int_equal(h[9], 64);  /* precision */
    assert_int_equal(h[10], 1);  /* detailed objects */
    assert_int_equal(h[14], 42); /* the last input's id */
    double time, pos[3], q[4];
    memcpy(&time, f + 64, 8);
    assert_true(time == 3 * 0.01);
    memcpy(pos, f + 80, sizeof pos);
    memcpy(q, f + 104, sizeof q);
    npsoff_sample s = sample_of(d, 0);
    assert_memory_equal(pos, s.position, sizeof pos);
    double want_q[4];
    assert_int_equal(npsoff_object_get_quaternion(d->env, d->objects[0].id, want_q), NPSOFF_OK);
    assert_memory_equal(q, want_q, sizeof q);
    size_t off = 80 + 56; /* the detail: index, forces, controls, flags */
    uint32_t det[4];
    memcpy(det, f + off, sizeof det);
    assert_int_equal(det[0], 0);
    assert_int_equal(det[1], 8);
    assert_int_equal(det[2], 3);
    off += 16 + 20 * 8;
    /* force 0, the left engine at full throttle: 80 kN, at its limit */
    double force[8];
    memcpy(force, f + off, sizeof force);
    assert_true(force[3] == 80000 && force[6] == 80000 && force[7] == 2);
    off += 8 * 8 * 8;
    double control[7];
    memcpy(control, f + off + 7 * 8, sizeof control);  /* the second control, the throttle */
    assert_true(control[0] == 0.1 && control[6] == 1); /* clamped */
    off += 3 * 7 * 8;
    /* no shards, no polygons; the ghosts' section (offc mover --dis): none here */
    uint32_t ghosts[2];
    memcpy(ghosts, f + off, sizeof ghosts);
    assert_int_equal(ghosts[0], 0);
    assert_int_equal(ghosts[1], 0);
    assert_int_equal(t.items[0].len, off + 8);
    mover_replies_free(&t);
    /* no change, no frame; an unsubscribed client gets none */
    mover_tick_drive(app, 2 * S_NS, &t);
    assert_int_equal(t.n, 0);
    mover_client_gone(app, 1);
    ok0(app, 0, "{\"type\":\"step\"}");
    mover_tick_drive(app, 3 * S_NS, &t);
    assert_int_equal(t.n, 0);
    /* the history: every step recorded */
    r = at(app, 0, "{\"type\":\"history\",\"from\":0,\"every\":2,\"objects\":[0]}");
    assert_int_equal(r.n, 2);
    assert_true(r.items[1].binary);
    memcpy(h, r.items[1].data, sizeof h);
    assert_int_equal(h[0], MOVER_HISTORY_MAGIC);
    assert_int_equal(h[5], 3); /* steps 0, 2, 4 */
    assert_int_equal(h[8], 12 + 3 + 8 + 18);
    double x[12];
    memcpy(x, r.items[1].data + 72 + 2 * h[8] * 8, sizeof x);
    s = sample_of(d, 0);
    assert_memory_equal(x, &s, sizeof x); /* step 4 is now */
    mover_replies_free(&r);
    ok0(app, 0, "{\"type\":\"reset\"}");
}

/* An explosion on the breakable cube: polygons break, shards fly, the frame carries them. */
static void test_explosion(void **state) {
    mover_app *app = *state;
    mover_drive *d = app->drive;
    ok0(app, 0, "{\"type\":\"drive\",\"doc\":1,\"gravity\":9.80665}");
    assert_true(d->env != NULL);
    assert_string_equal(d->objects[0].label, "breakable_cube");
    json_t *j = ok(app, 0, "{\"type\":\"explode\",\"origin\":[2,0,0],\"magnitude\":1000}");
    json_t *rep = json_object_get(j, "report");
    assert_int_equal(json_integer_value(json_object_get(rep, "broke")), 1);
    assert_int_equal(json_integer_value(json_object_get(rep, "shards_made")), 32);
    json_decref(j);
    ok0(app, 0, "{\"type\":\"step\",\"n\":20}");
    mover_subscription sub = {.client = 9, .rate = 60, .precision = 32, .ndetail = 1};
    size_t len;
    unsigned char *f = mover_state_frame(d, &sub, 1, &len);
    uint32_t h[16];
    memcpy(h, f, sizeof h);
    assert_int_equal(h[9], 32);
    /* the pose as float32: position x y z, quaternion w x y z, each the value rounded */
    double pv[7];
    assert_int_equal(npsoff_object_get(d->env, d->objects[0].id, NPSOFF_POSITION, pv), NPSOFF_OK);
    assert_int_equal(npsoff_object_get_quaternion(d->env, d->objects[0].id, pv + 3), NPSOFF_OK);
    float pf[7], want_f[7];
    memcpy(pf, f + 80, sizeof pf);
    for (int c = 0; c < 7; c++)
        want_f[c] = (float)pv[c];
    assert_memory_equal(pf, want_f, sizeof pf);
    assert_int_equal(h[11], 32); /* shards */
    assert_int_equal(h[12], 1);  /* one broken polygon */
    uint32_t deform[3];
    memcpy(deform, f + len - 8 - 24, sizeof deform); /* before the (empty) DIS ghosts' section */
    assert_true(deform[0] == 0 && deform[1] == 5 && deform[2] == NPSOFF_POLYGON_BROKEN);
    free(f);
    const char *paths[1];
    char path[400];
    snprintf(path, sizeof path, "%s/breakable_cube.off", dir);
    paths[0] = path;
    check_replay(d, paths, 1);
    char *json = export_of(d, MOVER_EXPORT_JSON, 10);
    assert_non_null(strstr(json, "\"gravity\":9.80665,"));
    assert_non_null(strstr(
        json, "{\"t\":0,\"type\":\"explode\",\"origin\":[2,0,0],\"magnitude\":1000,\"fired\":true,"
              "\"broke\":1,\"bent\":0,\"pushed\":5,\"refused\":0,\"shards_made\":32,\"shards_pushed\":0}"));
    free(json);
    ok0(app, 0, "{\"type\":\"drive\",\"doc\":0,\"gravity\":\"files\"}");
}

/* ---- the testbed ---- */

/* Many copies: the JSON head's world (every object as offc sim prints it) is written a few
 * bytes at a time, and its buffer grew by each write's bytes, a realloc every few bytes: the
 * add of 10,000 copies took seconds (minutes under ASan), the bench's client timed out.  It
 * doubles now: a few dozen growths for any number of objects. */
static void test_many_copies(void **state) {
    mover_app *app = *state;
    mover_drive *d = app->drive;
    ok0(app, 0,
        "{\"type\":\"add_object\",\"doc\":1,\"copies\":3000,\"location\":[0,1000,1000],\"spacing\":[3,0,3]}");
    assert_int_equal(d->nobjects, 3001);
    assert_non_null(d->world);
    assert_true(d->world_len > 3000 * 20 && d->world_len < d->world_cap);
    assert_int_equal(strlen(d->world), d->world_len);
    assert_non_null(strstr(d->world, "breakable_cube#3000"));
    if (d->world_grows > 32)
        fail_msg("the world's buffer grew %u times for %zu bytes", d->world_grows, d->world_len);
    ok0(app, 0, "{\"type\":\"remove_object\",\"all\":true}");
    assert_int_equal(d->nobjects, 1);
}

static void test_testbed(void **state) {
    mover_app *app = *state;
    mover_drive *d = app->drive;
    ok0(app, 0, "{\"type\":\"reset\"}");
    ok0(app, 0,
        "{\"type\":\"add_object\",\"doc\":1,\"copies\":3,\"location\":[0,10,30],\"spacing\":[5,0,5]}");
    assert_int_equal(d->nobjects, 4);
    assert_string_equal(d->objects[1].label, "breakable_cube");
    assert_string_equal(d->objects[3].label, "breakable_cube#3");
    npsoff_sample s = sample_of(d, 2);
    assert_true(s.position[0] == 5 && s.position[1] == 10 && s.position[2] == 30);
    s = sample_of(d, 3);
    assert_true(s.position[0] == 0 && s.position[2] == 35);
    /* under the jet's gravity: a cube falls, the jet flies on */
    ok0(app, 0, "{\"type\":\"step\",\"n\":100}");
    s = sample_of(d, 1);
    assert_true(fabs(s.position[1] - (10 - 0.5 * 9.80665)) < 0.01);
    s = sample_of(d, 0);
    assert_true(fabs(s.position[1]) < 1e-9);
    /* the bundled examples */
    json_t *j = ok(app, 0, "{\"type\":\"examples\"}");
    json_t *names = json_object_get(j, "examples");
    bool cube = false;
    size_t i;
    json_t *v;
    json_array_foreach(names, i, v) cube |= strcmp(json_string_value(v), "cube.off") == 0;
    assert_true(cube);
    json_decref(j);
    j = ok(app, 0, "{\"type\":\"open_example\",\"name\":\"cube.off\"}");
    size_t doc = (size_t)json_integer_value(json_object_get(j, "doc"));
    json_decref(j);
    assert_int_equal(doc, 2);
    assert_true(app->docs[2]->builtin);
    assert_string_equal(app->docs[2]->path, "examples/cube.off");
    refused(app, "{\"type\":\"open_example\",\"name\":\"../jet.off\"}", "no-example");
    refused(app, "{\"type\":\"save\",\"doc\":2}", "read-only");
    ok0(app, 0, "{\"type\":\"add_object\",\"doc\":2,\"location\":[0,0,-30]}");
    assert_int_equal(d->nobjects, 5);
    assert_string_equal(d->objects[4].label, "cube");
    /* placed again at step 0: kept across a reset */
    ok0(app, 0, "{\"type\":\"place_object\",\"object\":\"cube\",\"location\":[1,2,3]}");
    ok0(app, 0, "{\"type\":\"reset\"}");
    s = sample_of(d, 4);
    assert_true(s.position[0] == 1 && s.position[1] == 2 && s.position[2] == 3);
    ok0(app, 0, "{\"type\":\"step\",\"n\":10}");
    const char *paths[5];
    char p0[400], p1[400];
    snprintf(p0, sizeof p0, "%s/jet.off", dir);
    snprintf(p1, sizeof p1, "%s/breakable_cube.off", dir);
    paths[0] = p0, paths[1] = paths[2] = paths[3] = p1, paths[4] = "examples/cube.off";
    check_replay(d, paths, 5);
    refused(app, "{\"type\":\"remove_object\",\"object\":0}", "bad-message");
    ok0(app, 0, "{\"type\":\"remove_object\",\"all\":true}");
    assert_int_equal(d->nobjects, 1);
}

/* Runs a command; its standard output (NULL when it failed). */
static char *run_cmd(const char *cmd) {
    FILE *p = popen(cmd, "r");
    assert_non_null(p);
    text t = {0};
    char buf[65536];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, p)) > 0)
        text_write(&t, buf, n);
    int rc = pclose(p);
    if (rc != 0) {
        free(t.p);
        fail_msg("'%s' exited with %d", cmd, rc);
    }
    return t.p ? t.p : calloc(1, 1);
}

/* The drive's script replayed by `offc sim --script` over the scratch jet (and the breakable
 * cube, when it is in the drive): its CSV of every step and its JSON document (every 5) are the
 * tool's exports, byte for byte.  Returns the CSV, which the caller frees. */
static char *offc_sim_equals_exports(const mover_drive *d, bool with_cube) {
    char *script = export_of(d, MOVER_EXPORT_SCRIPT, 1), *csv = export_of(d, MOVER_EXPORT_CSV, 1),
         *json = export_of(d, MOVER_EXPORT_JSON, 5);
    char sp[400], files[1000], cmd[2000];
    snprintf(sp, sizeof sp, "%s/drive.offdrive", dir);
    write_file(sp, script, strlen(script));
    if (with_cube)
        snprintf(files, sizeof files, "'%s/jet.off' '%s/breakable_cube.off'", dir, dir);
    else
        snprintf(files, sizeof files, "'%s/jet.off'", dir);
    snprintf(cmd, sizeof cmd, "build/offc sim --script '%s' --every 1 %s 2>/dev/null", sp, files);
    char *out = run_cmd(cmd);
    if (strcmp(out, csv) != 0) fail_msg("offc sim's CSV is not the tool's, for:\n%s", script);
    free(out);
    snprintf(cmd, sizeof cmd, "build/offc sim --script '%s' --every 5 --format=json %s 2>/dev/null", sp,
             files);
    out = run_cmd(cmd);
    if (strcmp(out, json) != 0) fail_msg("offc sim's JSON is not the tool's, for:\n%s", script);
    free(out);
    free(script);
    free(json);
    return csv;
}

/* A drive through the message handler, with every kind of input, and `offc sim --script`
 * replaying its script: the CSV and the JSON document of every step are the ones the tool
 * exports from what it streamed, byte for byte. */
static void test_offc_sim_replays_it(void **state) {
    mover_app *app = *state;
    mover_drive *d = app->drive;
    ok0(app, 0, "{\"type\":\"reset\"}");
    ok0(app, 0, "{\"type\":\"add_object\",\"doc\":1,\"location\":[12,0,0]}");
    ok0(app, 0, "{\"type\":\"set_control\",\"control\":\"throttle\",\"translation\":[0.09,0,0]}");
    ok0(app, 0, "{\"type\":\"play\"}");
    tick(app, S_NS / 4);
    ok0(app, 0, "{\"type\":\"pause\"}");
    ok0(app, 0, "{\"type\":\"set_control\",\"control\":\"stick\",\"rotation\":[0.05,0,0.3]}");
    ok0(app, 0, "{\"type\":\"grab\",\"object\":\"breakable_cube\",\"point\":[1,1,0],\"target\":[14,2,0]}");
    ok0(app, 0, "{\"type\":\"step\",\"n\":20}");
    ok0(app, 0, "{\"type\":\"release\",\"object\":\"breakable_cube\"}");
    ok0(app, 0, "{\"type\":\"explode\",\"origin\":[14,0,0],\"magnitude\":2000}");
    ok0(app, 0,
        "{\"type\":\"edit\",\"doc\":0,\"edits\":[{\"op\":\"set\",\"block\":\"defforce\",\"name\":\"wing_"
        "lift\","
        "\"field\":\"force_magnitude\",\"args\":[150000]}]}");
    ok0(app, 0, "{\"type\":\"step\",\"n\":40}");
    assert_int_equal(d->end_step, 85);
    free(offc_sim_equals_exports(d, true));
    ok0(app, 0, "{\"type\":\"undo\",\"doc\":0}");
    ok0(app, 0, "{\"type\":\"remove_object\",\"all\":true}");
}

/* The last row of a CSV of one object: its 12 numbers. */
static void last_row(const char *csv, double v[12]) {
    size_t n = strlen(csv);
    assert_true(n > 1 && csv[n - 1] == '\n');
    const char *p = csv + n - 1;
    while (p > csv && p[-1] != '\n')
        p--;
    p = strchr(strchr(p, ',') + 1, ','); /* past t and the object */
    for (int k = 0; k < 12; k++) {
        assert_non_null(p);
        char *end;
        v[k] = strtod(p + 1, &end);
        p = *end == ',' ? end : NULL;
    }
}

/* What the tool streams now (a state frame at full precision, the jet in detail): its position
 * and its velocities (world linear, object angular) are the row's, bit for bit. */
static void streamed_is_row(const mover_drive *d, const double row[12]) {
    mover_subscription sub = {.client = 9, .rate = 60, .precision = 64, .ndetail = 1};
    size_t len;
    unsigned char *f = mover_state_frame(d, &sub, 1, &len);
    assert_non_null(f);
    assert_true(len > 152 + 72);
    double pos[3], vel[6];
    memcpy(pos, f + 80, sizeof pos);       /* the pose: after the 64-byte head, time and speed */
    memcpy(vel, f + 152 + 24, sizeof vel); /* the detail: 16 bytes, the orientation, v, w */
    free(f);
    assert_memory_equal(pos, row, sizeof pos);
    assert_memory_equal(vel, row + 6, sizeof vel);
}

/* A set and a control given while the drive is paused, at its end and after a seek back into
 * it: one rule for every step, the events at k acting before k's sample.  The tool records and
 * streams the state the set made at once; `offc sim --script` gives that state at k, bit for
 * bit, whether the drive ends there or goes on. */
static void test_inputs_at_the_end(void **state) {
    mover_app *app = *state;
    mover_drive *d = app->drive;
    ok0(app, 0, "{\"type\":\"reset\"}");
    ok0(app, 0, "{\"type\":\"set_control\",\"control\":\"throttle\",\"translation\":[0.1,0,0]}");
    ok0(app, 0, "{\"type\":\"step\",\"n\":30}");
    /* paused at its end, step 30: a set and a control */
    ok0(app, 0, "{\"type\":\"set_state\",\"location\":[1,2,3],\"linear_world\":[140,5,0]}");
    ok0(app, 0, "{\"type\":\"set_control\",\"control\":\"stick\",\"rotation\":[0,0,0.2]}");
    assert_int_equal(d->end_step, 30);
    npsoff_sample now = sample_of(d, 0);
    assert_true(now.position[0] == 1 && now.position[1] == 2 && now.position[2] == 3);
    assert_memory_equal(&now, mover_drive_recorded(d, 30), 12 * sizeof(double));
    char *script = export_of(d, MOVER_EXPORT_SCRIPT, 1);
    assert_non_null(strstr(script, "\nsteps 30\n@0 control jet/throttle translation 0.1 0 0\n"
                                   "@0.3 set jet location 1 2 3\n@0.3 set jet linear_world 140 5 0\n"
                                   "@0.3 control jet/stick rotation 0 0 0.2\n"));
    assert_null(strstr(script, "never acted"));
    free(script);
    char *csv = offc_sim_equals_exports(d, false);
    double row[12];
    last_row(csv, row);
    assert_true(row[0] == 1 && row[1] == 2 && row[2] == 3 && row[6] == 140 && row[7] == 5);
    streamed_is_row(d, row);
    free(csv);
    /* on from there: the same events, now inside the drive */
    ok0(app, 0, "{\"type\":\"step\",\"n\":20}");
    csv = offc_sim_equals_exports(d, false);
    assert_non_null(strstr(csv, "\n0.3,jet,1,2,3,"));
    last_row(csv, row);
    streamed_is_row(d, row);
    free(csv);
    /* paused after a seek back to step 40: the input takes the drive over there, and is again
     * at its end */
    ok0(app, 0, "{\"type\":\"seek\",\"step\":40}");
    ok0(app, 0, "{\"type\":\"set_state\",\"angular\":[0.1,0,0.05]}");
    ok0(app, 0, "{\"type\":\"set_control\",\"control\":\"throttle\",\"translation\":[0,0,0]}");
    assert_int_equal(d->end_step, 40);
    csv = offc_sim_equals_exports(d, false);
    last_row(csv, row);
    /* the set's angular velocity, to the rounding of its turn into the world frame and back */
    if (!(fabs(row[9] - 0.1) < 1e-12 && fabs(row[10]) < 1e-12 && fabs(row[11] - 0.05) < 1e-12))
        fail_msg("angular %.17g %.17g %.17g", row[9], row[10], row[11]);
    streamed_is_row(d, row);
    free(csv);
    char path[400];
    snprintf(path, sizeof path, "%s/jet.off", dir);
    const char *paths[] = {path};
    check_replay(d, paths, 1); /* the player, every step */
    ok0(app, 0, "{\"type\":\"step\",\"n\":10}");
    csv = offc_sim_equals_exports(d, false);
    last_row(csv, row);
    streamed_is_row(d, row);
    free(csv);
    ok0(app, 0, "{\"type\":\"reset\"}");
}

/* The setup as in offc sim: another integrator and dt, kept exact at 10x; the state frames at
 * the subscription's rate (at most 60 a second) however often the server ticks; the CSV the
 * tool exports is `offc sim --integrator semi-implicit --dt 0.02`'s, from the options alone. */
static void test_setup_and_rate(void **state) {
    mover_app *app = *state;
    mover_drive *d = app->drive;
    ok0(app, 0, "{\"type\":\"drive\",\"integrator\":\"semi-implicit\",\"dt\":0.02}");
    ok0(app, 0, "{\"type\":\"subscribe\",\"rate\":60}");
    ok0(app, 0, "{\"type\":\"speed\",\"speed\":10}");
    ok0(app, 0, "{\"type\":\"play\"}");
    /* 0.2 s of real time at 10x, ticked 1000 times a second: 2 s simulated, 100 steps of 0.02 s,
     * and 12 frames (60 a second), each with a step further on */
    size_t frames = 0;
    uint64_t last = 0;
    for (int k = 1; k <= 200; k++) {
        mover_replies r = {0};
        mover_tick_drive(app, k * (S_NS / 1000), &r);
        for (size_t i = 0; i < r.n; i++)
            if (r.items[i].binary) {
                uint32_t h[6];
                memcpy(h, r.items[i].data, sizeof h);
                uint64_t step = h[4] | (uint64_t)h[5] << 32;
                assert_true(frames == 0 || step > last);
                last = step;
                frames++;
            }
        mover_replies_free(&r);
    }
    assert_int_equal(d->step, 100);
    if (frames < 11 || frames > 13) fail_msg("%zu frames in 0.2 s at 60 a second", frames);
    ok0(app, 0, "{\"type\":\"pause\"}");
    char *csv = export_of(d, MOVER_EXPORT_CSV, 5), *script = export_of(d, MOVER_EXPORT_SCRIPT, 1);
    assert_non_null(strstr(script, "\ndt 0.02\nintegrator semi-implicit\n"));
    char cmd[1000];
    snprintf(
        cmd, sizeof cmd,
        "build/offc sim --integrator semi-implicit --dt 0.02 --duration 2 --every 5 '%s/jet.off' 2>/dev/null",
        dir);
    char *out = run_cmd(cmd);
    assert_string_equal(out, csv);
    free(out);
    free(csv);
    free(script);
    ok0(app, 0, "{\"type\":\"speed\",\"speed\":1}");
    ok0(app, 0, "{\"type\":\"drive\",\"integrator\":\"rk4\",\"dt\":0.01}");
    ok0(app, 0, "{\"type\":\"unsubscribe\"}");
}

/* The frames keep their rate when the server's ticks come late: a loaded machine wakes the
 * timer a little after the time asked for (here always 3 ms late), and a frame's time is a
 * grid of the rate's period, not "a period after the last frame", which streamed about 55
 * frames a second at 60 (the drive benchmark's frames lost).  Never more than the rate. */
static void test_rate_with_late_ticks(void **state) {
    mover_app *app = *state;
    const int64_t t0 = 100 * S_NS, late = 3000000;
    ok0(app, t0, "{\"type\":\"drive\",\"dt\":0.01}");
    ok0(app, t0, "{\"type\":\"subscribe\",\"rate\":60}");
    ok0(app, t0, "{\"type\":\"play\"}");
    size_t frames = 0, ticks = 0;
    int64_t now = t0, last = 0, min_gap = S_NS;
    while (now < t0 + 3 * S_NS) {
        mover_replies r = {0};
        int64_t next = mover_tick_drive(app, now, &r);
        for (size_t i = 0; i < r.n; i++)
            if (r.items[i].binary && now >= t0 + S_NS && now < t0 + 3 * S_NS) {
                if (frames && now - last < min_gap) min_gap = now - last;
                last = now;
                frames++;
            }
        mover_replies_free(&r);
        assert_true(next > now);
        now = next + late;
        ticks++;
    }
    /* 2 s: 120 frames (one either way at the window's edges), none closer than the 10 ms step */
    if (frames < 119 || frames > 121) fail_msg("%zu frames in 2 s at 60 a second (%zu ticks)", frames, ticks);
    assert_true(min_gap >= 10000000);
    /* the steps kept real time too: 3 s of 0.01 s steps, the last one taken at most a tick late */
    uint64_t step = app->drive->step;
    if (step < 299 || step > 300) fail_msg("%llu steps in 3 s", (unsigned long long)step);
    ok0(app, now, "{\"type\":\"pause\"}");
    ok0(app, now, "{\"type\":\"unsubscribe\"}");
}

/* ---- bad messages ---- */

static void test_bad_drive_messages(void **state) {
    mover_app *app = *state;
    ok0(app, 0, "{\"type\":\"reset\"}");
    refused(app, "{\"type\":\"play\",\"speed\":20}", "bad-message");
    refused(app, "{\"type\":\"play\",\"sped\":2}", "bad-message");
    refused(app, "{\"type\":\"speed\",\"speed\":0.01}", "bad-message");
    refused(app, "{\"type\":\"speed\"}", "bad-message");
    refused(app, "{\"type\":\"step\",\"n\":0}", "bad-message");
    refused(app, "{\"type\":\"step\",\"n\":1.5}", "bad-message");
    refused(app, "{\"type\":\"step\",\"n\":1000000}", "bad-message");
    refused(app, "{\"type\":\"seek\"}", "bad-message");
    refused(app, "{\"type\":\"set_control\",\"control\":\"stick\"}", "bad-message");
    refused(app, "{\"type\":\"set_control\",\"control\":\"stick\",\"rotation\":[0,0]}", "bad-message");
    refused(app, "{\"type\":\"set_control\",\"control\":\"stick\",\"rotation\":[0,0,null]}", "bad-message");
    refused(app, "{\"type\":\"set_control\",\"control\":\"stik\",\"rotation\":[0,0,0]}", "input-refused");
    refused(app, "{\"type\":\"set_control\",\"object\":7,\"control\":\"stick\",\"rotation\":[0,0,0]}",
            "bad-message");
    refused(app, "{\"type\":\"set_control\",\"object\":\"jte\",\"control\":\"stick\",\"rotation\":[0,0,0]}",
            "bad-message");
    refused(app, "{\"type\":\"set_state\"}", "bad-message");
    refused(app, "{\"type\":\"set_state\",\"linear\":[1,2,3],\"linear_world\":[1,2,3]}", "bad-message");
    refused(app, "{\"type\":\"grab\",\"point\":[0,0,0]}", "bad-message");
    refused(app, "{\"type\":\"grab\",\"point\":[0,0,0],\"target\":[1,1,1],\"stiffness\":0}", "bad-message");
    refused(app, "{\"type\":\"explode\",\"origin\":[0,0,0]}", "bad-message");
    refused(app, "{\"type\":\"explode\",\"origin\":[0,0,0],\"magnitude\":1,\"duration\":0}", "bad-message");
    refused(app, "{\"type\":\"kinematic\"}", "bad-message");
    refused(app, "{\"type\":\"drive\",\"integrator\":\"rk5\"}", "bad-message");
    refused(app, "{\"type\":\"drive\",\"gravity\":-1}", "bad-message");
    refused(app, "{\"type\":\"drive\",\"dt\":0}", "bad-message");
    refused(app, "{\"type\":\"drive\",\"doc\":9}", "bad-message");
    refused(app, "{\"type\":\"subscribe\",\"rate\":61}", "bad-message");
    refused(app, "{\"type\":\"subscribe\",\"precision\":16}", "bad-message");
    refused(app, "{\"type\":\"history\",\"objects\":[]}", "bad-message");
    refused(app, "{\"type\":\"history\",\"from\":5}", "no-history"); /* only step 0 is recorded */
    refused(app, "{\"type\":\"export\",\"format\":\"xml\"}", "bad-message");
    refused(app, "{\"type\":\"export\",\"format\":\"csv\"}", "no-export"); /* nothing to export yet */
    refused(app, "{\"type\":\"add_object\",\"doc\":1,\"copies\":0}", "bad-message");
    refused(app, "{\"type\":\"place_object\",\"object\":0}", "bad-message");
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_step_budget),
        cmocka_unit_test(test_time_is_exact),
        cmocka_unit_test(test_inputs_and_replay),
        cmocka_unit_test(test_seek_and_take_over),
        cmocka_unit_test(test_live_edits),
        cmocka_unit_test(test_set_initial),
        cmocka_unit_test(test_frames),
        cmocka_unit_test(test_explosion),
        cmocka_unit_test(test_testbed),
        cmocka_unit_test(test_offc_sim_replays_it),
        cmocka_unit_test(test_inputs_at_the_end),
        cmocka_unit_test(test_setup_and_rate),
        cmocka_unit_test(test_rate_with_late_ticks),
        cmocka_unit_test(test_bad_drive_messages),
        cmocka_unit_test(test_drive_shares_the_object),
        cmocka_unit_test(test_many_copies), /* last: a failure leaves the copies in the drive */
    };
    return cmocka_run_group_tests_name("mover drive", tests, setup, teardown);
}
