/* test_script.c - drive scripts (include/npsoff/script.h, runtime/script.c, script_play.c;
 * docs/drive-script.md): every kind of malformed line is refused with its line and a clear
 * message, every error of a file is reported, a script written and read back is the same bit
 * for bit, the player finds its targets (with did-you-means when it cannot) and applies each
 * kind of event as the runtime's own calls would, a grab pulls with its spring, and the trace
 * writer prints what offc sim prints. */
#include "testutil.h"

#include <math.h>
#include <stdbool.h>
#include <stdlib.h>

#include "npsoff/compiler.h"
#include "npsoff/runtime.h"
#include "npsoff/script.h"
#include "npsoff/trace.h"

/* ---- helpers ---- */

typedef struct buf {
    char *p;
    size_t n, cap;
} buf;

static void buf_write(void *user, const char *bytes, size_t n) {
    buf *b = user;
    if (b->n + n + 1 > b->cap) {
        b->cap = (b->n + n + 1) * 2;
        b->p = realloc(b->p, b->cap);
        assert_non_null(b->p);
    }
    memcpy(b->p + b->n, bytes, n);
    b->n += n;
    b->p[b->n] = '\0';
}

static npsoff_sink sink_of(buf *b) { return (npsoff_sink){buf_write, b}; }

static const char HEAD[] = "offc-drive 1\ndt 0.01\nobject jet\nsteps 100\n";

/* The errors of text, one per line of the result ("LINE: message\n"). */
static char *errors_of(const char *text) {
    npsoff_script s;
    npsoff_script_errors *e = calloc(1, sizeof *e);
    assert_non_null(e);
    npsoff_status st = npsoff_script_parse(text, strlen(text), &s, e);
    buf b = {0};
    buf_write(&b, "", 0);
    for (size_t i = 0; i < e->n; i++) {
        char line[400];
        snprintf(line, sizeof line, "%u: %s\n", e->items[i].line, e->items[i].message);
        buf_write(&b, line, strlen(line));
    }
    assert_int_equal(st, e->total ? NPSOFF_ERR_INVALID : NPSOFF_OK);
    if (st == NPSOFF_OK) npsoff_script_release(&s);
    free(e);
    return b.p;
}

/* Exactly one error, at `line`, whose message contains `want`. */
static void expect_error(const char *text, unsigned line, const char *want) {
    char *got = errors_of(text);
    char prefix[32];
    snprintf(prefix, sizeof prefix, "%u: ", line);
    size_t lines = 0;
    for (const char *p = got; *p; p++)
        lines += *p == '\n';
    if (lines != 1 || strncmp(got, prefix, strlen(prefix)) != 0 || !strstr(got, want))
        fail_msg("for:\n%s\nexpected one error at line %u containing '%s'; got:\n%s", text, line, want, got);
    free(got);
}

/* HEAD then one more line (line 5). */
static void expect_event_error(const char *event, const char *want) {
    char text[2048];
    snprintf(text, sizeof text, "%s%s\n", HEAD, event);
    expect_error(text, 5, want);
}

static npsoff_script parse_ok(const char *text) {
    npsoff_script s;
    npsoff_script_errors *e = calloc(1, sizeof *e);
    assert_non_null(e);
    npsoff_status st = npsoff_script_parse(text, strlen(text), &s, e);
    if (st != NPSOFF_OK) fail_msg("%s\n-> %u: %s", text, e->items[0].line, e->items[0].message);
    free(e);
    return s;
}

/* ---- reading: the file ---- */

static void test_header(void **state) {
    (void)state;
    expect_error("", 0, "an empty file: a drive script starts 'offc-drive 1'");
    expect_error("# only a comment\n\n", 0, "an empty file");
    expect_error("dt 0.01\n", 1, "not a drive script: its first line must be 'offc-drive 1'");
    expect_error("offc-drive 2\n", 1, "a drive script of version 2: this offc reads version 1");
    expect_error("offc-drive\n", 1, "'offc-drive' takes the format's version, a whole number");
    expect_error("offc-drive 1.5\n", 1, "'offc-drive' takes the format's version");
    /* the settings a script must give, checked at its end */
    char *got = errors_of("offc-drive 1\n");
    assert_string_equal(got, "0: no 'dt' line: a script gives its time step (dt SECONDS)\n"
                             "0: no 'steps' line: a script gives its length (steps N)\n"
                             "0: no 'object' line: a script names the objects it drives, in order\n");
    free(got);
    expect_error("offc-drive 1\ndt 0.01\nobject jet\nsteps 100\noffc-drive 1\n", 5, "'offc-drive' again");
}

static void test_settings(void **state) {
    (void)state;
    char *got;
    expect_error("offc-drive 1\ndt 0.01\ndt 0.02\nobject jet\nsteps 5\n", 3,
                 "'dt' given twice (first at line 2)");
    expect_error("offc-drive 1\ndt zero\nobject jet\nsteps 5\n", 2, "dt: 'zero' is not a finite number");
    expect_error("offc-drive 1\ndt -0.01\nobject jet\nsteps 5\n", 2, "dt must be > 0 s");
    expect_error("offc-drive 1\ndt 0.01 0.02\nobject jet\nsteps 5\n", 2,
                 "dt: unexpected '0.02' after its values");
    expect_error("offc-drive 1\ndt 0.01\nintegrator rk5\nobject jet\nsteps 5\n", 3,
                 "unknown integrator 'rk5'; did you mean 'rk4'? (rk4, semi-implicit, paper)");
    expect_error("offc-drive 1\ndt 0.01\ngravity down\nobject jet\nsteps 5\n", 3,
                 "gravity takes 'files' (the files' own global forces) or m/s^2 >= 0");
    expect_error("offc-drive 1\ndt 0.01\ngravity -9.8\nobject jet\nsteps 5\n", 3, "gravity takes 'files'");
    expect_error("offc-drive 1\ndt 0.01\nobject jet\nobject jet\nsteps 5\n", 4,
                 "object 'jet' given twice (first at line 3): labels are unique");
    expect_error("offc-drive 1\ndt 0.01\nobject jet crc32 12345\nsteps 5\n", 3,
                 "only 'crc32' and 8 hexadecimal");
    expect_error("offc-drive 1\ndt 0.01\nobject jet crc32 1234567G\nsteps 5\n", 3,
                 "crc32 takes 8 lower-case hexadecimal digits, not '1234567G'");
    expect_error("offc-drive 1\ndt 0.01\nobject\nsteps 5\n", 3, "object: a label is missing");
    expect_error("offc-drive 1\ndt 0.01\nobject jet\nsteps 2.5\n", 4,
                 "steps must be a whole number from 1 to");
    expect_error("offc-drive 1\ndt 0.01\nobject jet\nsteps 0\n", 4, "steps must be a whole number");
    expect_error("offc-drive 1\ndt 0.01\nobject jet\nsteps 5\nstepz 4\n", 5,
                 "unknown line 'stepz'; did you mean 'steps'?");
    expect_error("offc-drive 1\ndt 0.01\nobject jet\nsteps 5\n@0 wake jet\nintegrator paper\n", 6,
                 "'integrator' after the first event (line 5): the settings come before the events");
    expect_error("offc-drive 1\ndt 0.01\nobject jet\nsteps 5\n@0 wake jet\nobject cube\n", 6,
                 "'object' after the first event (line 5)");
    got = errors_of("offc-drive 1\ndt 0.01\nobject jet\n@0 wake jet\nsteps 5\n");
    assert_string_equal(
        got, "4: an event before 'steps': the settings (dt, steps, objects) come before the events\n"
             "5: 'steps' after the first event (line 4): the settings come before the events\n");
    free(got);
    /* numbers are decimal, finite, and nothing else */
    expect_error("offc-drive 1\ndt 0x1p-7\nobject jet\nsteps 5\n", 2, "'0x1p-7' is not a finite number");
    expect_error("offc-drive 1\ndt nan\nobject jet\nsteps 5\n", 2, "'nan' is not a finite number");
    expect_error("offc-drive 1\ndt 1e999\nobject jet\nsteps 5\n", 2, "'1e999' is not a finite number");
    expect_error("offc-drive 1\ndt inf\nobject jet\nsteps 5\n", 2, "'inf' is not a finite number");
    /* bytes a text does not hold, and a line too long */
    expect_error("offc-drive 1\ndt 0.01\x01\nobject jet\nsteps 5\n", 2,
                 "a control character (byte 0x01) at column 8");
    const char nul[] = "offc-drive 1\ndt 0.01\nobj\0ect jet\nsteps 5\n";
    npsoff_script s;
    npsoff_script_errors *e = calloc(1, sizeof *e);
    assert_int_equal(npsoff_script_parse(nul, sizeof nul - 1, &s, e), NPSOFF_ERR_INVALID);
    assert_int_equal(e->items[0].line, 3);
    assert_string_equal(e->items[0].message, "a NUL byte at column 4: a script is text");
    size_t n = 70000;
    char *long_line = malloc(n + 64);
    strcpy(long_line, "offc-drive 1\n# ");
    memset(long_line + 15, 'x', n);
    strcpy(long_line + 15 + n, "\ndt 0.01\nobject jet\nsteps 5\n");
    expect_error(long_line, 2, "the line has 70002 bytes; at most 65536");
    free(long_line);
    free(e);
    /* CRLF line ends, comments, blank lines and tabs are fine */
    npsoff_script ok = parse_ok("# a drive\r\noffc-drive 1\r\n\r\ndt\t0.01\r\ngravity 9.80665\r\nobject jet "
                                "crc32 0a1b2c3d\r\nsteps 5\r\n");
    assert_true(ok.dt == 0.01 && ok.steps == 5 && ok.gravity_mode == NPSOFF_SCRIPT_GRAVITY_VALUE &&
                ok.gravity == 9.80665);
    assert_true(ok.nobjects == 1 && ok.objects[0].has_crc && ok.objects[0].crc == 0x0a1b2c3du);
    assert_string_equal(ok.objects[0].label, "jet");
    npsoff_script_release(&ok);
}

/* ---- reading: the events ---- */

static void test_event_times(void **state) {
    (void)state;
    expect_event_error("@soon control jet/stick rotation 0 0 0", "'@soon' is not a time");
    expect_event_error("@-1 wake jet", "'@-1' is not a time");
    expect_event_error("@ wake jet", "'@' is not a time");
    expect_event_error("@1.001 wake jet",
                       "@1.001 is after the drive's end (100 steps end at 1 s): it would never act");
    expect_event_error("@0.5", "@0.5: what happens then is missing");
    expect_error("offc-drive 1\ndt 0.01\nobject jet\nsteps 100\n@0.5 wake jet\n@0.25 wake jet\n", 6,
                 "@0.25 is before the event above it: events are in the order of their times");
    expect_event_error("@0 contorl jet/stick rotation 0 0 0",
                       "unknown event 'contorl'; did you mean 'control'?");
    /* a time between steps is applied at the first step that starts at or after it */
    npsoff_script s =
        parse_ok("offc-drive 1\ndt 0.01\nobject jet\nsteps 100\n@0.5 wake jet\n@0.505 wake jet\n"
                 "@0.99 wake jet\n");
    assert_int_equal(s.nevents, 3);
    assert_int_equal(s.events[0].step, 50);
    assert_int_equal(s.events[1].step, 51);
    assert_int_equal(s.events[2].step, 99);
    assert_int_equal(s.events[2].line, 7);
    npsoff_script_release(&s);
    /* at the drive's end: it acts before the last sample (an input given while paused there) */
    s = parse_ok("offc-drive 1\ndt 0.01\nobject jet\nsteps 100\n@0.99 wake jet\n@1 set jet linear 1 2 3\n"
                 "@1 control jet/stick rotation 0 0 0.1\n");
    assert_int_equal(s.nevents, 3);
    assert_int_equal(s.events[1].step, 100);
    assert_int_equal(s.events[2].step, 100);
    assert_int_equal(s.events[2].kind, NPSOFF_EVENT_CONTROL);
    npsoff_script_release(&s);
}

static void test_event_forms(void **state) {
    (void)state;
    /* control */
    expect_event_error("@0 control", "'control' needs OBJECT/NAME");
    expect_event_error("@0 control jet/stick",
                       "control: say what moves: translation X Y Z (m) and/or rotation");
    expect_event_error("@0 control jet/stick rotatoin 0 0 0",
                       "unknown part 'rotatoin'; did you mean 'rotation'?");
    expect_event_error("@0 control jet/stick rotation 0 0", "rotation takes 3 numbers; the line has 2");
    expect_event_error("@0 control jet/stick rotation 0 0 x", "rotation: 'x' is not a finite number");
    expect_event_error("@0 control jet/stick rotation 0 0 0 rotation 1 1 1",
                       "control: 'rotation' given twice");
    /* explode */
    expect_event_error("@0 explode 1 2 3", "explode (X Y Z MAGNITUDE) takes 4 numbers; the line has 3");
    expect_event_error("@0 explode 1 2 3 4 duration 0", "explode: duration must be > 0 s");
    expect_event_error("@0 explode 1 2 3 4 shard_max_edge -1", "shard_max_edge must be >= 0 m");
    expect_event_error("@0 explode 1 2 3 4 duraton 1", "unknown option 'duraton'; did you mean 'duration'?");
    expect_event_error("@0 explode 1 2 3 4 duration 1 duration 2", "explode: 'duration' given twice");
    /* force */
    expect_event_error("@0 force jet/left_engine", "force: a field is missing");
    expect_event_error("@0 force jet/left_engine magnitdue 5",
                       "unknown field 'magnitdue'; did you mean 'magnitude'?");
    expect_event_error("@0 force jet/left_engine magnitude", "magnitude takes 1 number; the line has 0");
    expect_event_error("@0 force jet/left_engine magnitude 5 6", "force: unexpected '6' after its values");
    expect_event_error("@0 force jet/left_engine asleep maybe", "force asleep takes yes or no");
    expect_event_error("@0 force jet/left_engine type bendy", "force type takes deforming or non-deforming");
    expect_event_error("@0 force jet/left_engine magnitude_range 5 1", "the low end is above the high end");
    expect_event_error("@0 force jet/left_engine origin_range 0 0 0 1 -1 1", "low y is above high y");
    expect_event_error("@0 force jet/left_engine direction 0 0 0", "the zero vector has no direction");
    /* object events */
    expect_event_error("@0 mass jet 0 0 0 0", "mass: must be > 0 kg");
    expect_event_error("@0 mass jet 16000", "mass (M CX CY CZ) takes 4 numbers; the line has 1");
    expect_event_error("@0 inertia jet 1 2 3", "inertia (IXX IYY IZZ IXY IXZ IYZ) takes 6 numbers");
    expect_event_error("@0 elasticity jet 1.5", "elasticity: must be from 0 to 1");
    expect_event_error("@0 set jet", "set: a parameter is missing");
    expect_event_error("@0 set jet lineer 1 2 3", "unknown parameter 'lineer'; did you mean 'linear'?");
    expect_event_error("@0 set jet linear inf 0 0", "linear: 'inf' is not a finite number");
    expect_event_error("@0 wake jet now", "wake: unexpected 'now' after its values");
    expect_event_error("@0 suspend", "'suspend' needs OBJECT");
    expect_event_error("@0 grab jet 1 2 3",
                       "grab: expected OBJECT point PX PY PZ target TX TY TZ stiffness K damping C");
    expect_event_error("@0 grab jet point 0 0 0 target 1 1 1 stiffness 0 damping 1",
                       "the stiffness must be > 0 N/m and the damping >= 0 N s/m");
    expect_event_error("@0 drag jet 1 2 3", "drag: expected OBJECT target TX TY TZ");
    /* mapping */
    expect_event_error("@0 mapping jet/stick_pitch", "mapping: a matrix");
    expect_event_error("@0 mapping jet/stick_pitch rot_to_force_vectr 0 0 0 0 0 0 0 0 0",
                       "unknown field 'rot_to_force_vectr'; did you mean 'rot_to_force_vector'?");
    expect_event_error("@0 mapping jet/stick_pitch rot_to_force_vector 0 0 0 0 0 0 0 0",
                       "rot_to_force_vector takes 9 numbers; the line has 8");
    expect_event_error("@0 mapping jet/m keys spin 2 0 0 0 0 0 0 0 1 0 0 0 0 0 0",
                       "the axis must be roll, yaw, pitch, x, y or z");
    expect_event_error("@0 mapping jet/m keys roll 1 0 0 0 0 0 0 0", "a whole number from 2 to 256");
    expect_event_error("@0 mapping jet/m keys roll 2 0 0 0 0 0 0 0", "2 key poses take 14 numbers");
    expect_event_error("@0 mapping jet/m keys roll 2 1 0 0 0 0 0 0 1 0 0 0 0 0 0",
                       "key pose 2's value is not above the one before it");
    /* names */
    char name[400];
    memset(name, 'n', 300);
    name[300] = '\0';
    char line[600];
    snprintf(line, sizeof line, "@0 wake %s", name);
    expect_event_error(line, "'wake': the name is 300 bytes long; at most 255");
    /* set bounds may be unbounded */
    npsoff_script s =
        parse_ok("offc-drive 1\ndt 0.01\nobject jet\nsteps 100\n@0 set jet linear_upper inf 5 -inf\n");
    assert_true(isinf(s.events[0].v[0]) && s.events[0].v[1] == 5 && s.events[0].v[2] == -INFINITY);
    assert_int_equal(s.events[0].field, NPSOFF_LINEAR_VELOCITY_UPPER);
    npsoff_script_release(&s);
}

/* Every malformed line of a file is reported, each at its own line, and the good ones are not. */
static void test_all_errors(void **state) {
    (void)state;
    char *got = errors_of("offc-drive 1\n"
                          "dt 0.01\n"
                          "integrator rk3\n"
                          "object jet\n"
                          "steps 100\n"
                          "@0 control jet/stick rotation 0 0 0.1\n"
                          "@0.1 explode 1 2\n"
                          "@0.2 force jet/drag magnitude 1\n"
                          "@0.3 bogus\n"
                          "@0.4 mass jet -1 0 0 0\n");
    assert_string_equal(
        got, "3: unknown integrator 'rk3'; did you mean 'rk4'? (rk4, semi-implicit, paper)\n"
             "7: explode (X Y Z MAGNITUDE) takes 4 numbers; the line has 2\n"
             "9: unknown event 'bogus' (control, explode, force, mass, inertia, elasticity, mapping, "
             "set, suspend, wake, grab, drag, release)\n"
             "10: mass: must be > 0 kg\n");
    free(got);
    /* past the errors kept, they are still counted */
    buf b = {0};
    buf_write(&b, HEAD, strlen(HEAD));
    for (int i = 0; i < 150; i++)
        buf_write(&b, "@0 nope\n", 8);
    npsoff_script s;
    npsoff_script_errors *e = calloc(1, sizeof *e);
    assert_int_equal(npsoff_script_parse(b.p, b.n, &s, e), NPSOFF_ERR_INVALID);
    assert_int_equal(e->n, NPSOFF_SCRIPT_MAX_ERRORS);
    assert_int_equal(e->total, 150);
    assert_int_equal(e->items[99].line, 104);
    free(e);
    free(b.p);
}

/* ---- writing ---- */

/* A script of every kind of event, with numbers that need all 17 digits, written and read back:
 * the same text again, and every double the same. */
static void test_write_read(void **state) {
    (void)state;
    npsoff_script s;
    npsoff_script_init(&s);
    s.dt = 0.03;
    s.steps = 1000;
    s.integrator = NPSOFF_INTEGRATOR_PAPER;
    s.gravity_mode = NPSOFF_SCRIPT_GRAVITY_VALUE;
    s.gravity = 9.80665;
    assert_true(npsoff_script_add_object(&s, "jet", true, 0xdeadbeefu));
    assert_true(npsoff_script_add_object(&s, "jet#2", false, 0));
    npsoff_mapping_key keys[2] = {{-0.1, {1, 2, 3}, {4, 5, 6}},
                                  {0.2, {0.1, 0.2, 0.30000000000000004}, {7, 8, 9}}};
    npsoff_script_event ev[] = {
        {.step = 0,
         .kind = NPSOFF_EVENT_CONTROL,
         .target = "jet/stick",
         .field = NPSOFF_CONTROL_ROTATION,
         .v = {0, 0, 0, 0.1, 0, 0.3490658503988659}},
        {.step = 1,
         .kind = NPSOFF_EVENT_CONTROL,
         .target = "jet/throttle",
         .field = NPSOFF_CONTROL_TRANSLATION | NPSOFF_CONTROL_ROTATION,
         .v = {0.1, 0, 0, 1e-300, -0.0, 5e-324}},
        {.step = 2, .kind = NPSOFF_EVENT_EXPLODE, .v = {1, 2, 3, 1000, 0.25, 0.5}},
        {.step = 2, .kind = NPSOFF_EVENT_EXPLODE, .v = {-1, -2, -3, 1e6}},
        {.step = 3,
         .kind = NPSOFF_EVENT_FORCE,
         .target = "jet/left_engine",
         .field = NPSOFF_FF_MAGNITUDE,
         .v = {80000}},
        {.step = 3,
         .kind = NPSOFF_EVENT_FORCE,
         .target = "jet/left_engine",
         .field = NPSOFF_FF_ORIGIN_RANGE,
         .v = {-6, -1, -1, -5, 1, 1}},
        {.step = 3, .kind = NPSOFF_EVENT_FORCE, .target = "jet/drag", .field = NPSOFF_FF_ASLEEP, .v = {1}},
        {.step = 3, .kind = NPSOFF_EVENT_FORCE, .target = "jet/drag", .field = NPSOFF_FF_TYPE, .v = {1}},
        {.step = 4, .kind = NPSOFF_EVENT_MASS, .target = "jet", .v = {17000.5, 0.1, 0, -0.1}},
        {.step = 4, .kind = NPSOFF_EVENT_INERTIA, .target = "jet", .v = {35000, 210000, 185000, 1500, 0, 0}},
        {.step = 4, .kind = NPSOFF_EVENT_ELASTICITY, .target = "jet#2", .v = {0.7}},
        {.step = 5,
         .kind = NPSOFF_EVENT_MAPPING,
         .target = "jet/stick_pitch",
         .field = NPSOFF_MF_ROT_TO_FORCE_VECTOR,
         .v = {0, 0, 0, 0, 0, -14323.944878270580, 0, 0, 0}},
        {.step = 5,
         .kind = NPSOFF_EVENT_MAPPING,
         .target = "jet/m",
         .field = NPSOFF_MF_KEYS,
         .key_axis = NPSOFF_KEY_ROT_PITCH,
         .nkeys = 2,
         .keys = keys},
        {.step = 6,
         .kind = NPSOFF_EVENT_SET,
         .target = "jet",
         .field = NPSOFF_LINEAR_VELOCITY,
         .v = {150, 0, 0}},
        {.step = 6,
         .kind = NPSOFF_EVENT_SET,
         .target = "jet",
         .field = NPSOFF_POSITION_UPPER,
         .v = {INFINITY, 1, -INFINITY}},
        {.step = 7, .kind = NPSOFF_EVENT_SUSPEND, .target = "jet#2"},
        {.step = 8, .kind = NPSOFF_EVENT_WAKE, .target = "jet#2"},
        {.step = 9, .kind = NPSOFF_EVENT_GRAB, .target = "jet", .v = {1, 2, 3, 4, 5, 6, 1e5, 2e3}},
        {.step = 10, .kind = NPSOFF_EVENT_DRAG, .target = "jet", .v = {7, 8, 9}},
        {.step = 999, .kind = NPSOFF_EVENT_RELEASE, .target = "jet"},
    };
    for (size_t i = 0; i < sizeof ev / sizeof ev[0]; i++)
        assert_true(npsoff_script_add_event(&s, &ev[i]));
    buf a = {0};
    npsoff_script_write(&s, sink_of(&a));
    /* the head as the format documents it */
    const char *head =
        "offc-drive 1\n# written by offc " NPSOFF_VERSION_STRING " (docs/drive-script.md)\n"
        "dt 0.03\nintegrator paper\ngravity 9.80665\nobject jet crc32 deadbeef\nobject jet#2\n"
        "steps 1000\n@0 control jet/stick rotation 0.1 0 0.3490658503988659\n"
        "@0.03 control jet/throttle translation 0.1 0 0 rotation 1e-300 -0 4.94065645841247e-324\n"
        "@0.06 explode 1 2 3 1000 duration 0.25 shard_max_edge 0.5\n@0.06 explode -1 -2 -3 1000000\n";
    if (strncmp(a.p, head, strlen(head)) != 0) fail_msg("the head:\n%s", a.p);
    assert_non_null(strstr(a.p, "\n@0.18 set jet location_upper inf 1 -inf\n"));
    assert_non_null(strstr(a.p, "\n@0.15 mapping jet/m keys pitch 2  -0.1 1 2 3 4 5 6  0.2 0.1 0.2 "
                                "0.30000000000000004 7 8 9\n"));
    assert_non_null(strstr(a.p, "\n@29.97 release jet\n"));
    npsoff_script r = parse_ok(a.p);
    buf b = {0};
    npsoff_script_write(&r, sink_of(&b));
    assert_string_equal(a.p, b.p);
    assert_int_equal(r.nevents, s.nevents);
    for (size_t i = 0; i < s.nevents; i++) {
        const npsoff_script_event *x = &s.events[i], *y = &r.events[i];
        assert_int_equal(x->step, y->step);
        assert_int_equal(x->kind, y->kind);
        assert_int_equal(x->field, y->field);
        assert_memory_equal(x->v, y->v, sizeof x->v); /* bit for bit, -0 too */
        if (x->target) assert_string_equal(x->target, y->target);
        assert_int_equal(x->nkeys, y->nkeys);
        if (x->nkeys) assert_memory_equal(x->keys, y->keys, x->nkeys * sizeof *x->keys);
    }
    assert_true(r.dt == 0.03 && r.steps == 1000 && r.integrator == NPSOFF_INTEGRATOR_PAPER);
    /* truncating at a step drops the events from it on */
    npsoff_script_truncate(&r, 5);
    assert_int_equal(r.nevents, 11);
    npsoff_script_release(&r);
    npsoff_script_release(&s);
    free(a.p);
    free(b.p);
}

/* An event at the drive's end is written as any other, and reads back at that step; one after
 * the end (which only a program can make: the reader refuses it) is written as a comment, so
 * that what is written still reads. */
static void test_write_at_the_end(void **state) {
    (void)state;
    npsoff_script s;
    npsoff_script_init(&s);
    s.steps = 10;
    assert_true(npsoff_script_add_object(&s, "jet", false, 0));
    const npsoff_script_event ev[] = {
        {.step = 10,
         .kind = NPSOFF_EVENT_SET,
         .target = "jet",
         .field = NPSOFF_LINEAR_VELOCITY,
         .v = {1, -0.0, 3}},
        {.step = 10, .kind = NPSOFF_EVENT_WAKE, .target = "jet"},
        {.step = 11, .kind = NPSOFF_EVENT_SUSPEND, .target = "jet"},
    };
    for (size_t i = 0; i < sizeof ev / sizeof ev[0]; i++)
        assert_true(npsoff_script_add_event(&s, &ev[i]));
    buf a = {0};
    npsoff_script_write(&s, sink_of(&a));
    assert_non_null(strstr(a.p, "\nsteps 10\n@0.1 set jet linear 1 -0 3\n@0.1 wake jet\n"
                                "# after the drive's end, never acted: @0.11 suspend jet\n"));
    npsoff_script r = parse_ok(a.p);
    assert_int_equal(r.nevents, 2);
    assert_int_equal(r.events[0].step, 10);
    assert_int_equal(r.events[0].field, NPSOFF_LINEAR_VELOCITY);
    assert_memory_equal(r.events[0].v, ev[0].v, 3 * sizeof(double));
    assert_int_equal(r.events[1].step, 10);
    npsoff_script_release(&r);
    npsoff_script_release(&s);
    free(a.p);
}

/* ---- playing ---- */

static npsoff_env *jet_env(npsoff_object_id *ids, size_t n, npsoff_labels *labels, npsoff_player_object *po) {
    npsoff_env_def d = npsoff_env_default_def();
    d.threads = 1;
    npsoff_env *env = NULL;
    assert_int_equal(npsoff_env_create(&d, &env), NPSOFF_OK);
    for (size_t i = 0; i < n; i++) {
        npsoff_diags *sink = npsoff_diags_new(0);
        npsoff_ir *ir = NULL;
        assert_int_equal(npsoff_compile_file("examples/jet.off", NULL, sink, &ir), NPSOFF_OK);
        npsoff_diags_free(sink);
        assert_int_equal(npsoff_env_add_ir(env, ir, NPSOFF_ADD_GLOBAL_FORCES, &ids[i]), NPSOFF_OK);
        po[i].id = ids[i];
        po[i].label = npsoff_labels_take_object(labels, env, ids[i], "examples/jet.off");
    }
    return env;
}

/* What the player refuses before it plays, each with the event's line and a did-you-mean. */
static void test_player_check(void **state) {
    (void)state;
    npsoff_object_id ids[2];
    npsoff_player_object po[2];
    npsoff_labels *labels = npsoff_labels_new();
    npsoff_env *env = jet_env(ids, 2, labels, po);
    assert_string_equal(po[0].label, "jet");
    assert_string_equal(po[1].label, "jet#2");
    npsoff_script s = parse_ok("offc-drive 1\ndt 0.01\nobject jet\nobject jet#3\nsteps 100\n"
                               "@0 control stick rotation 0 0 0.1\n"      /* on both */
                               "@0 control jet/stik rotation 0 0 0.1\n"   /* misspelt */
                               "@0 control jett/stick rotation 0 0 0.1\n" /* no such object */
                               "@0 force jet/rudder magnitude 10\n"       /* fine */
                               "@0 force jet#2/ruder magnitude 10\n"      /* misspelt */
                               "@0 mapping jet/stick_pich rot_to_force_vector 0 0 0 0 0 0 0 0 0\n"
                               "@0 mapping jet/stick_pitch keys roll 2 0 0 0 0 0 0 0 1 0 0 0 0 0 0\n"
                               "@0 mass jte 1 0 0 0\n"
                               "@0 explode 0 0 0 1\n");
    npsoff_player p;
    assert_int_equal(npsoff_player_init(&p, env, po, 2, &s), NPSOFF_OK);
    npsoff_script_errors *e = calloc(1, sizeof *e);
    assert_false(npsoff_player_check(&p, e));
    buf b = {0};
    for (size_t i = 0; i < e->n; i++) {
        char line[400];
        snprintf(line, sizeof line, "%u: %s\n", e->items[i].line, e->items[i].message);
        buf_write(&b, line, strlen(line));
    }
    assert_string_equal(
        b.p, "4: object 2 is 'jet#3' in the script, but 'jet#2' here (give the files in the order the "
             "drive loaded them)\n"
             "6: control 'stick' is on objects 'jet' and 'jet#2': write OBJECT/stick\n"
             "7: control 'jet/stik': object 'jet' has no control 'stik'; did you mean 'stick'?\n"
             "8: control 'jett/stick': no object 'jett'; did you mean 'jet'?\n"
             "10: force 'jet#2/ruder': object 'jet#2' has no force 'ruder'; did you mean 'rudder'?\n"
             "11: mapping 'jet/stick_pich': object 'jet' has no mapping 'stick_pich'; did you mean "
             "'stick_pitch'?\n"
             "12: mapping 'jet/stick_pitch' gives matrices: it has no key poses to set\n"
             "13: no object 'jte'; did you mean 'jet'?\n");
    free(b.p);
    free(e);
    npsoff_player_release(&p);
    npsoff_script_release(&s);
    npsoff_env_destroy(env);
    npsoff_labels_free(labels);
}

/* Two jets, one driven by a script through the player and one by the runtime's calls made by
 * hand in the same order: every state the same, bit for bit, through control moves, a force
 * and a mapping edited, a mass changed, a velocity set, a suspension and an explosion. */
static void test_player_equals_calls(void **state) {
    (void)state;
    npsoff_object_id a[1], b[1];
    npsoff_player_object pa[1], pb[1];
    npsoff_labels *la = npsoff_labels_new(), *lb = npsoff_labels_new();
    npsoff_env *ea = jet_env(a, 1, la, pa), *eb = jet_env(b, 1, lb, pb);
    npsoff_script s = parse_ok("offc-drive 1\ndt 0.01\nobject jet\nsteps 300\n"
                               "@0.1 control jet/stick rotation 0 0 0.1\n"
                               "@0.2 control throttle translation 0.1 0 0\n"
                               "@0.5 force jet/drag magnitude 90000\n"
                               "@0.6 mapping stick_pitch rot_to_force_vector 0 0 0 0 0 -20000 0 0 0\n"
                               "@0.7 mass jet 17000 0 0 0\n"
                               "@0.7 inertia jet 35000 210000 185000 1500 0 0\n"
                               "@1 set jet angular 0.1 0 0\n"
                               "@1.5 suspend jet\n"
                               "@2 wake jet\n"
                               "@2.5 explode 0 0 0 1000000\n");
    npsoff_player p;
    assert_int_equal(npsoff_player_init(&p, ea, pa, 1, &s), NPSOFF_OK);
    npsoff_script_errors *errs = calloc(1, sizeof *errs);
    assert_true(npsoff_player_check(&p, errs));
    free(errs);
    npsoff_control_id stick = npsoff_object_find_control(eb, b[0], "stick");
    npsoff_control_id throttle = npsoff_object_find_control(eb, b[0], "throttle");
    npsoff_mapping_id pitch = npsoff_control_next_mapping(eb, stick, NPSOFF_NULL_MAPPING);
    pitch = npsoff_control_next_mapping(eb, stick, pitch);
    pitch = npsoff_control_next_mapping(eb, stick, pitch); /* stick_roll_left, _right, stick_pitch */
    for (uint64_t k = 0; k < s.steps; k++) {
        assert_int_equal(npsoff_player_step(&p), NPSOFF_OK);
        double r[3] = {0, 0, 0.1}, t[3] = {0.1, 0, 0};
        if (k == 10) npsoff_control_set_pose(eb, stick, NULL, r, NULL);
        if (k == 20) npsoff_control_set_pose(eb, throttle, t, NULL, NULL);
        if (k == 50) npsoff_force_set_magnitude(eb, npsoff_object_find_force(eb, b[0], "drag"), 90000);
        if (k == 60) {
            npsoff_mapping_def d;
            assert_int_equal(npsoff_mapping_get_def(eb, pitch, &d), NPSOFF_OK);
            d.rot_to_force_vector[5] = -20000;
            assert_int_equal(npsoff_mapping_set_def(eb, pitch, &d), NPSOFF_OK);
        }
        if (k == 70) {
            double c[3] = {0, 0, 0};
            static const double in[3][3] = {{35000, 1500, 0}, {1500, 210000, 0}, {0, 0, 185000}};
            npsoff_object_set_mass(eb, b[0], 17000, c);
            npsoff_object_set_inertia(eb, b[0], in);
        }
        if (k == 100) {
            double w[3] = {0.1, 0, 0};
            npsoff_object_set(eb, b[0], NPSOFF_ANGULAR_VELOCITY, w);
        }
        if (k == 150) npsoff_object_suspend(eb, b[0]);
        if (k == 200) npsoff_object_wake(eb, b[0]);
        if (k == 250) {
            npsoff_explosion_def x = npsoff_explosion_default_def();
            x.magnitude = 1000000;
            npsoff_env_explode(eb, &x, NULL);
        }
        assert_int_equal(npsoff_env_step(eb, 0.01), NPSOFF_OK);
        npsoff_sample sa, sb;
        assert_int_equal(npsoff_sample_take(ea, a[0], &sa), NPSOFF_OK);
        assert_int_equal(npsoff_sample_take(eb, b[0], &sb), NPSOFF_OK);
        if (memcmp(&sa, &sb, sizeof sa) != 0)
            fail_msg("the states differ after step %llu", (unsigned long long)k + 1);
    }
    assert_int_equal(p.step, 300);
    assert_true(s.events[0].played && s.events[9].played);
    assert_int_equal(s.events[9].report.pushed, 155); /* the jet's polygons, pushed */
    /* the mapping was changed in place: the stick's pitch now gives 20000 N/rad */
    double o[3], v[3];
    assert_int_equal(npsoff_force_applied(ea, npsoff_object_find_force(ea, a[0], "stabilizer"), o, v),
                     NPSOFF_OK);
    assert_true(fabs(v[1] - (-7500 - 2000)) < 1e-9);
    npsoff_player_release(&p);
    npsoff_script_release(&s);
    npsoff_env_destroy(ea);
    npsoff_env_destroy(eb);
    npsoff_labels_free(la);
    npsoff_labels_free(lb);
}

/* A control moved past its range is applied clamped, and the event says so. */
static void test_player_clamped(void **state) {
    (void)state;
    npsoff_object_id a[1];
    npsoff_player_object pa[1];
    npsoff_labels *la = npsoff_labels_new();
    npsoff_env *ea = jet_env(a, 1, la, pa);
    npsoff_script s =
        parse_ok("offc-drive 1\ndt 0.01\nobject jet\nsteps 10\n"
                 "@0 control jet/stick rotation 0 0 1\n@0.01 control jet/stick rotation 0 0 0.1\n");
    npsoff_player p;
    assert_int_equal(npsoff_player_init(&p, ea, pa, 1, &s), NPSOFF_OK);
    assert_int_equal(npsoff_player_apply_due(&p, 0), NPSOFF_OK);
    assert_true(s.events[0].played && s.events[0].clamped && !s.events[1].played);
    double r[3];
    npsoff_control_get_pose(ea, npsoff_object_find_control(ea, a[0], "stick"), NULL, r);
    assert_true(fabs(r[2] - 20 * 3.14159265358979323846 / 180) < 1e-15);
    assert_int_equal(npsoff_player_apply_due(&p, 1), NPSOFF_OK);
    assert_false(s.events[1].clamped);
    npsoff_player_release(&p);
    npsoff_script_release(&s);
    npsoff_env_destroy(ea);
    npsoff_labels_free(la);
}

/* A grab is a spring at the grabbed point: F = k (target - p) - c v_p.  A 1 kg point-like body
 * (inertia 1) at rest, grabbed at its centre of mass and pulled 1 m along +X with k = 100 N/m:
 * the first semi-implicit step gives v = F / m dt = 1 m/s.  A drag moves the target, a release
 * removes the spring's force. */
static void test_grab(void **state) {
    (void)state;
    npsoff_env_def d = npsoff_env_default_def();
    d.integrator = NPSOFF_INTEGRATOR_SEMI_IMPLICIT;
    d.threads = 1;
    npsoff_env *env = NULL;
    assert_int_equal(npsoff_env_create(&d, &env), NPSOFF_OK);
    npsoff_object_def od = npsoff_object_default_def();
    od.name = "ball";
    npsoff_object_id id;
    assert_int_equal(npsoff_env_add_object(env, &od, &id), NPSOFF_OK);
    npsoff_player_object po = {id, "ball"};
    npsoff_script s = parse_ok("offc-drive 1\ndt 0.01\nobject ball\nsteps 100\n"
                               "@0 grab ball point 0 0 0 target 1 0 0 stiffness 100 damping 0\n"
                               "@0.01 drag ball target 0 2 0\n@0.02 release ball\n");
    npsoff_player p;
    assert_int_equal(npsoff_player_init(&p, env, &po, 1, &s), NPSOFF_OK);
    assert_int_equal(npsoff_player_step(&p), NPSOFF_OK);
    double v[3];
    npsoff_object_get(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, v);
    assert_true(v[0] == 100 * 1.0 * 0.01 && v[1] == 0 && v[2] == 0);
    npsoff_env_stats st;
    npsoff_env_stats_get(env, &st);
    assert_int_equal(st.forces, 1);
    /* dragged to (0, 2, 0): the pull is k (target - p), p = (0.01, 0, 0) after the first step */
    double x[3];
    npsoff_object_get(env, id, NPSOFF_POSITION, x);
    assert_int_equal(npsoff_player_step(&p), NPSOFF_OK);
    double v2[3];
    npsoff_object_get(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, v2);
    assert_true(fabs(v2[0] - (v[0] + 100 * (0 - x[0]) * 0.01)) < 1e-15);
    assert_true(fabs(v2[1] - 100 * 2 * 0.01) < 1e-15);
    assert_int_equal(npsoff_player_step(&p), NPSOFF_OK);
    npsoff_env_stats_get(env, &st);
    assert_int_equal(st.forces, 0); /* released */
    npsoff_player_release(&p);
    npsoff_script_release(&s);
    npsoff_env_destroy(env);
}

/* ---- the trace and its rules ---- */

static void test_clock_and_numbers(void **state) {
    (void)state;
    char b[NPSOFF_TIME_CHARS];
    npsoff_clock c;
    npsoff_clock_init(&c, 0.01);
    npsoff_clock_format(&c, 2999, b);
    assert_string_equal(b, "29.99"); /* the double 2999 x 0.01 is 29.990000000000002 */
    npsoff_clock_format(&c, 0, b);
    assert_string_equal(b, "0");
    assert_int_equal(npsoff_clock_step_at(&c, 29.99), 2999);
    npsoff_clock_init(&c, 0.03);
    npsoff_clock_format(&c, 1000, b);
    assert_string_equal(b, "30");
    npsoff_clock_init(&c, 0.01);
    assert_int_equal(npsoff_clock_step_at(&c, 0.5), 50);
    assert_int_equal(npsoff_clock_step_at(&c, 0.505), 51);
    for (uint64_t k = 0; k < 100000; k += 7) { /* every time written reads back to its step */
        npsoff_clock_format(&c, k, b);
        assert_int_equal(npsoff_clock_step_at(&c, strtod(b, NULL)), k);
    }
    char n[NPSOFF_NUMBER_CHARS];
    npsoff_trace_number(0.1, n);
    assert_string_equal(n, "0.1");
    npsoff_trace_number(0.30000000000000004, n);
    assert_string_equal(n, "0.30000000000000004");
    npsoff_trace_number(INFINITY, n);
    assert_string_equal(n, "null");
    npsoff_labels *l = npsoff_labels_new();
    assert_string_equal(npsoff_labels_take(l, "a"), "a");
    assert_string_equal(npsoff_labels_take(l, "a#2"), "a#2");
    assert_string_equal(npsoff_labels_take(l, "a"), "a#3"); /* a#2 is taken by an object's own name */
    assert_string_equal(npsoff_labels_take(l, "a"), "a#4");
    npsoff_labels_free(l);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_header),
        cmocka_unit_test(test_settings),
        cmocka_unit_test(test_event_times),
        cmocka_unit_test(test_event_forms),
        cmocka_unit_test(test_all_errors),
        cmocka_unit_test(test_write_read),
        cmocka_unit_test(test_write_at_the_end),
        cmocka_unit_test(test_player_check),
        cmocka_unit_test(test_player_equals_calls),
        cmocka_unit_test(test_player_clamped),
        cmocka_unit_test(test_grab),
        cmocka_unit_test(test_clock_and_numbers),
    };
    return cmocka_run_group_tests_name("script", tests, NULL, NULL);
}
