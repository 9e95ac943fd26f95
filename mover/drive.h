/* drive.h - the test drive (docs/mover.md, "Test-driving"): one runtime environment holding the
 * driven document's object and the testbed objects, stepped at a fixed dt in real time (or step
 * by step), every input (control moves, pushes, explosions, live edits) recorded as a drive
 * script and played through the script player, and every step's state recorded for the
 * timeline, the plots and the exports.  Time comes in as a parameter: nothing here reads a
 * clock but to notice a step that falls behind real time, so the tests drive it exactly. */
#ifndef MOVER_DRIVE_H
#define MOVER_DRIVE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "doc.h"
#include "npsoff/script.h"
#include "npsoff/trace.h"

#define MOVER_MIN_SPEED 0.1
#define MOVER_MAX_SPEED 10.0
/* The recording's memory (states of every step, for the timeline, plots and exports). */
#define MOVER_RECORD_BYTES ((size_t)256 << 20)
/* Objects whose states are recorded (all of them in a drive of this many or fewer). */
#define MOVER_RECORD_OBJECTS 64
/* The most objects a drive holds (testbed copies included). */
#define MOVER_MAX_OBJECTS 200000
/* How far a drive may fall behind real time before it stops catching up (it then says so): a
 * process stopped for a while plays on from where it was, not at once through the time missed. */
#define MOVER_MAX_LAG_NS 1000000000LL
/* The wall time one advance may spend stepping before it lets the server breathe (a step slower
 * than real time cannot catch up; the drive then plays from there as if no time had passed). */
#define MOVER_STEP_BUDGET_NS 50000000LL

typedef struct mover_drive_setup {
    size_t doc; /* the driven document */
    double dt;
    npsoff_integrator integrator;
    bool has_gravity; /* every gravity replaced by `gravity` m/s^2 along -Y (offc sim --gravity) */
    double gravity;
    bool record; /* record every step's state (timeline, plots, exports) */
} mover_drive_setup;

/* A testbed object: which document, and where it starts (world frame; velocities object frame). */
typedef struct mover_testbed {
    size_t doc;
    double location[3], orientation[3], linear[3], angular[3];
} mover_testbed;

/* One object of the drive. */
typedef struct mover_drive_object {
    size_t doc;
    npsoff_object_id id;
    const char *label;  /* as offc sim names it (owned by the labels) */
    const char *source; /* the document's path when the drive began (owned by the drive) */
    uint32_t crc;       /* of the text the drive began from */
    size_t nforces, ncontrols;
    bool frozen;
    uint64_t frozen_at;
    size_t rec_offset; /* its place in a recorded step, or SIZE_MAX when not recorded */
} mover_drive_object;

/* What the live edits compare against: the values of the driven documents' forces, mappings and
 * physics that the environment now holds (docs/mover.md, "Live edits"). */
typedef struct mover_shadow mover_shadow;

/* A remote DIS entity in the drive's environment (drive_dis.c): a kinematic object the state
 * frames draw as a box of its extents, labelled with its marking. */
typedef struct mover_ghost {
    npsoff_object_id id;
    uint16_t site, application, entity;
    uint8_t force;
    uint8_t type[8]; /* kind, domain, country (low, high byte), category, subcategory, specific, extra */
    char marking[12];
    double extent[3]; /* X, Y, Z lengths of its box */
} mover_ghost;

typedef struct mover_drive {
    mover_drive_setup setup;
    mover_testbed *testbed;
    size_t ntestbed, testbed_cap;
    /* the environment, made from the documents' objects at the drive's start */
    npsoff_env *env;
    mover_drive_object *objects;
    npsoff_player_object *pobjects;
    size_t nobjects;
    npsoff_labels *labels;
    /* per document in the drive: its compiled object when the drive began, shared with the
     * document (npsoff_ir_share: no second compile, no copy of the geometry); or, when the
     * document's text had no object of its own then (errors), that text, compiled by the drive
     * to say why it cannot be driven.  Both NULL: not in the drive. */
    npsoff_ir **start_ir;
    char **start_text;
    size_t *start_len;
    char **start_path;   /* ... its path then */
    uint32_t *start_crc; /* ... and the CRC-32 the script names it by */
    size_t nstart;
    mover_shadow **shadow; /* per document in the drive */
    /* the recording of inputs, and its player */
    npsoff_script script;
    npsoff_player player;
    uint64_t step;     /* steps taken */
    uint64_t end_step; /* the recording's length: the steps taken before a seek back */
    /* real time */
    bool playing;
    double speed;
    int64_t anchor_ns;
    uint64_t anchor_step;
    bool behind;       /* could not keep up with real time (it then plays slower) */
    int64_t budget_ns; /* MOVER_STEP_BUDGET_NS; 0: none (a caller that sets the time itself) */
    /* the recording of states: per step, per recorded object, its sample and detail */
    double *rec;
    size_t rec_stride; /* doubles per step */
    uint64_t rec_steps, rec_cap;
    bool rec_full;    /* stopped at MOVER_RECORD_BYTES */
    bool rec_partial; /* more objects than MOVER_RECORD_OBJECTS: not all are recorded */
    /* the JSON head's objects and global forces as they were at the start */
    char *world;
    size_t world_len, world_cap;
    unsigned world_grows; /* times its buffer grew (geometrically: a few dozen at most) */
    char pending[320];    /* an edit that takes effect at the next reset, or "" */
    uint64_t revision;    /* counts the drive's rebuilds: the page starts its views again */
    uint64_t changes;     /* counts changes a state frame shows (steps, inputs) */
    uint64_t input_id;    /* the id of the last input message applied (for the latency benchmark) */
    char error[320];      /* why the drive could not be built, when env is NULL */
    /* the DIS ghosts in env now (drive_dis.c fills them; empty without --dis) */
    mover_ghost *ghosts;
    size_t nghosts, ghosts_cap;
} mover_drive;

mover_drive_setup mover_drive_default_setup(void);

/* A drive over the documents (setup.doc driven); NULL only when memory runs out.  A drive whose
 * objects cannot be made (the text has errors, global forces conflict) has env NULL and says
 * why in error[]. */
mover_drive *mover_drive_new(mover_doc *const *docs, size_t ndocs, const mover_drive_setup *setup);
void mover_drive_free(mover_drive *d);

/* A new setup, or a new testbed: the drive starts again from step 0 (the texts as they are now). */
bool mover_drive_restart(mover_drive *d, mover_doc *const *docs, size_t ndocs);
/* Back to the initial state: a new drive from the documents' current texts; the testbed stays
 * where it was placed, the recorded inputs go. */
bool mover_drive_reset(mover_drive *d, mover_doc *const *docs, size_t ndocs);
/* To a recorded step (0 .. end_step): the drive is made again from its start and replayed (its
 * inputs come from the recording); past end_step nothing changes.  False when a step failed. */
bool mover_drive_seek(mover_drive *d, uint64_t step);

/* Play (from now_ns at the speed), pause, and the speed (which keeps playing from where it is). */
void mover_drive_play(mover_drive *d, int64_t now_ns);
void mover_drive_pause(mover_drive *d);
void mover_drive_set_speed(mover_drive *d, double speed, int64_t now_ns);
/* n steps now (paused or not); false with why[] when a step failed. */
bool mover_drive_step(mover_drive *d, uint64_t n, char *why, size_t nwhy);
/* While playing: the steps real time asks for at now_ns.  Returns how many were taken. */
uint64_t mover_drive_advance(mover_drive *d, int64_t now_ns);

/* An input at the current step: checked against the drive, recorded (a replay taken over at
 * this step drops the rest of its recording) and applied at once.  False with why[] when it
 * is refused (nothing changed). */
bool mover_drive_input(mover_drive *d, const npsoff_script_event *e, char *why, size_t nwhy);

/* The driven document changed (an edit, undo, redo, reload): what the runtime's setters can
 * change is changed as inputs at the current step (forces, masses, mappings, bounds); the rest
 * is noted in pending[] for the next reset. */
void mover_drive_doc_changed(mover_drive *d, size_t doc, const mover_doc *dd);

/* The exports (docs/mover.md, "A drive is a test"): what `offc sim` prints for this drive's
 * script, every `every` steps (CSV or JSON), and the script itself.  The bytes go to sink;
 * false with why[] when there is nothing recorded or the recording cannot give it. */
bool mover_drive_export(const mover_drive *d, int format, unsigned long every, npsoff_sink sink, char *why,
                        size_t nwhy);
#define MOVER_EXPORT_CSV 0
#define MOVER_EXPORT_JSON 1
#define MOVER_EXPORT_SCRIPT 2

/* A recorded step's block (NULL when not recorded). */
const double *mover_drive_recorded(const mover_drive *d, uint64_t step);
/* The index of an object by its label, or SIZE_MAX. */
size_t mover_drive_find(const mover_drive *d, const char *label);

#endif
