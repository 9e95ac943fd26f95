/* trace.h - a run's samples as `offc sim` prints them, for every program that must print the
 * same bytes: `offc sim` itself and the Mover Tool's export of a drive.  Part of
 * libnpsoffrt.a: it needs only the runtime.  The rules it shares with them: how a number is
 * written (the shortest form that reads back to the same double), the time of a step (k x dt
 * in decimal), and how an object is named in the output (its label).
 *
 * Nothing here prints: every writer hands its bytes to a sink the caller gives. */
#ifndef NPSOFF_TRACE_H
#define NPSOFF_TRACE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "npsoff.h"
#include "runtime.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Where a writer's bytes go (a FILE, a growing buffer, a socket...). */
typedef void (*npsoff_sink_fn)(void *user, const char *bytes, size_t n);

typedef struct npsoff_sink {
    npsoff_sink_fn write;
    void *user;
} npsoff_sink;

/* ---- numbers ---- */

/* Room for any number npsoff_trace_number writes, with its NUL ("-2.2250738585072014e-308"). */
#define NPSOFF_NUMBER_CHARS 32

/* The shortest of %.15g, %.16g and %.17g that reads back to v, into buf; "null" for NaN and
 * the infinities (JSON has neither).  -0 is written "-0": callers that mean no sign add 0.0
 * first.  Returns the length. */
size_t npsoff_trace_number(double v, char buf[NPSOFF_NUMBER_CHARS]);

/* ---- time ---- */

/* The time of step k is k dt worked out in decimal from dt's shortest form ("0.03"): 1000 steps
 * of 0.03 s are 29.99 s, not the double 29.990000000000002 that multiplying in binary gives.
 * The runtime steps the double nearest dt, so the two differ only beyond the digits a double
 * holds.  When k times dt's digits passes 2^64, or dt has more than 19 decimals, the time is
 * the double k dt in its shortest form instead. */
typedef struct npsoff_clock {
    double dt;
    uint64_t digits; /* dt = digits / 10^decimals, as its shortest form reads */
    int decimals;    /* 0 .. 19; -1 when dt has no such form */
} npsoff_clock;

#define NPSOFF_TIME_CHARS 48 /* room for any time npsoff_clock_format writes, with its NUL */

void npsoff_clock_init(npsoff_clock *clock, double dt);
/* The time of step k into buf; returns its length. */
size_t npsoff_clock_format(const npsoff_clock *clock, uint64_t k, char buf[NPSOFF_TIME_CHARS]);
/* The first step that starts at or after t seconds (t >= 0): ceil(t / dt), except that a
 * quotient within 1e-9 of a whole number is that number (0.5 s of 0.01 s steps is step 50, not
 * 51), so every time npsoff_clock_format writes reads back to its step.  UINT64_MAX when the
 * step does not fit. */
uint64_t npsoff_clock_step_at(const npsoff_clock *clock, double t);
/* Whether t / dt is within rounding of a whole number (10 s of 0.01 s steps is 1000). */
bool npsoff_clock_whole(double t, double dt);

/* ---- names ---- */

/* The names of the objects in a run, each unique: a name already taken becomes "name#2",
 * "name#3", ... (skipping any an object is literally named). */
typedef struct npsoff_labels npsoff_labels;

npsoff_labels *npsoff_labels_new(void);
void npsoff_labels_free(npsoff_labels *labels);
/* A unique label for `name`, owned by the table (valid until it is freed); NULL when memory
 * runs out. */
const char *npsoff_labels_take(npsoff_labels *labels, const char *name);
/* The label `offc sim` gives an object: its defphysics name, else the stem of the file it was
 * compiled from (the IR's path, else `path`: "examples/jet.off" is "jet"), made unique. */
const char *npsoff_labels_take_object(npsoff_labels *labels, const npsoff_env *env, npsoff_object_id id,
                                      const char *path);

/* ---- samples ---- */

/* One object's state as a run prints it: the world position of its origin (m), its roll, yaw
 * and pitch (degrees), the velocity of its centre of mass in the world frame (m/s) and its
 * angular velocity in the object frame (rad/s). */
typedef struct npsoff_sample {
    double position[3], orientation_deg[3], velocity[3], angular[3];
} npsoff_sample;

npsoff_status npsoff_sample_take(const npsoff_env *env, npsoff_object_id id, npsoff_sample *out);

typedef enum npsoff_trace_format { NPSOFF_TRACE_CSV = 0, NPSOFF_TRACE_JSON = 1 } npsoff_trace_format;

/* An object of the run: its handle, its label and the file it came from. */
typedef struct npsoff_trace_object {
    npsoff_object_id id;
    const char *label;
    const char *source;
} npsoff_trace_object;

/* How the run was set up, as the JSON document's head says it. */
typedef struct npsoff_trace_settings {
    npsoff_integrator integrator;
    double dt, duration;
    uint64_t steps;
    unsigned long every;
    bool has_gravity; /* --gravity (the files' own gravities replaced) */
    double gravity;
} npsoff_trace_settings;

/* A writer of one run's output, in this order:
 *   npsoff_trace_begin             the CSV header row, or the JSON head to "objects"'s end
 *   (any JSON of the caller's own: the --control schedule)
 *   npsoff_trace_samples_open      JSON: ',\n"samples":['
 *   npsoff_trace_row ...           one per object per sample
 *   npsoff_trace_samples_close     JSON: '],\n"frozen":[...]'
 *   (any JSON of the caller's own: the explosions, the script's events)
 *   npsoff_trace_end               JSON: '}\n'
 * The head's objects and global forces are read from env when npsoff_trace_begin runs: call it
 * before the run (as offc sim does), or npsoff_trace_write_world on a copy kept from then. */
typedef struct npsoff_trace {
    npsoff_trace_format format;
    npsoff_sink sink;
    npsoff_clock clock;
    bool first; /* no sample written yet */
} npsoff_trace;

void npsoff_trace_init(npsoff_trace *t, npsoff_trace_format format, double dt, npsoff_sink sink);
/* The CSV header, or the JSON head: '{"integrator":...' through "global_forces". */
void npsoff_trace_begin(npsoff_trace *t, const npsoff_trace_settings *settings, const npsoff_env *env,
                        const npsoff_trace_object *objects, size_t nobjects);
/* The JSON head in two parts, for a writer that keeps the second from the run's start (the
 * objects' masses and the global forces then): the settings, and the rest. */
void npsoff_trace_write_settings(npsoff_trace *t, const npsoff_trace_settings *settings);
void npsoff_trace_write_world(npsoff_sink sink, const npsoff_env *env, const npsoff_trace_object *objects,
                              size_t nobjects);
void npsoff_trace_samples_open(npsoff_trace *t);
/* One object's sample after step `step` (a CSV row, or an element of "samples"). */
void npsoff_trace_row(npsoff_trace *t, uint64_t step, const char *label, const npsoff_sample *s);
/* An object that froze, and the step it froze at (for "frozen"). */
typedef struct npsoff_trace_frozen {
    const char *label;
    uint64_t step;
} npsoff_trace_frozen;
void npsoff_trace_samples_close(npsoff_trace *t, const npsoff_trace_frozen *frozen, size_t nfrozen);
void npsoff_trace_end(npsoff_trace *t);

/* Small writers for a caller's own JSON, in the trace's style. */
void npsoff_sink_puts(npsoff_sink sink, const char *s);
void npsoff_sink_number(npsoff_sink sink, double v);      /* -0 as 0; null for NaN, infinities */
void npsoff_sink_string(npsoff_sink sink, const char *s); /* a JSON string, escaped */
void npsoff_sink_time(npsoff_sink sink, const npsoff_clock *clock, uint64_t step);

#ifdef __cplusplus
}
#endif
#endif
