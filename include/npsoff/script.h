/* script.h - drive scripts: the timestamped control moves, explosions, edits and pushes of a
 * test drive, in the small text format of docs/drive-script.md, and the player that replays
 * them into an environment.  The Mover Tool records every drive as a script and plays its own
 * inputs through this player; `offc sim --script FILE` reads the file and plays it through the
 * same code, so the replay takes the same steps with the same calls and gives the same states,
 * bit for bit: a test drive becomes a regression test.  Part of libnpsoffrt.a (it needs only
 * the runtime).  Nothing here prints: errors are records with the line they are about. */
#ifndef NPSOFF_SCRIPT_H
#define NPSOFF_SCRIPT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "npsoff.h"
#include "runtime.h"
#include "trace.h"

#ifdef __cplusplus
extern "C" {
#endif

#define NPSOFF_SCRIPT_VERSION 1
/* The limits of docs/drive-script.md. */
#define NPSOFF_SCRIPT_MAX_BYTES ((size_t)1 << 30) /* a file */
#define NPSOFF_SCRIPT_MAX_LINE 65536              /* bytes in one line */
#define NPSOFF_SCRIPT_MAX_NAME 255                /* bytes in a name (label, OBJECT/NAME) */
#define NPSOFF_SCRIPT_MAX_STEPS 100000000ull      /* steps in a drive (offc sim's limit) */
#define NPSOFF_SCRIPT_MAX_KEYS 256                /* key poses in one mapping event */
#define NPSOFF_SCRIPT_MAX_ERRORS 100              /* errors kept; the count goes on */

/* What an event does (docs/drive-script.md, "Events"). */
typedef enum npsoff_event_kind {
    NPSOFF_EVENT_CONTROL = 0, /* control OBJECT/NAME [translation X Y Z] [rotation R Y P] */
    NPSOFF_EVENT_EXPLODE,     /* explode X Y Z MAGNITUDE [duration S] [shard_max_edge M] */
    NPSOFF_EVENT_FORCE,       /* force OBJECT/NAME FIELD VALUE... */
    NPSOFF_EVENT_MASS,        /* mass OBJECT M CX CY CZ */
    NPSOFF_EVENT_INERTIA,     /* inertia OBJECT IXX IYY IZZ IXY IXZ IYZ */
    NPSOFF_EVENT_ELASTICITY,  /* elasticity OBJECT E */
    NPSOFF_EVENT_MAPPING, /* mapping OBJECT/NAME MATRIX 9 numbers | keys AXIS N (V OX OY OZ FX FY FZ)... */
    NPSOFF_EVENT_SET,     /* set OBJECT PARAM X Y Z */
    NPSOFF_EVENT_SUSPEND, /* suspend OBJECT: it ignores every force and coasts */
    NPSOFF_EVENT_WAKE,    /* wake OBJECT */
    NPSOFF_EVENT_GRAB,    /* grab OBJECT point PX PY PZ target TX TY TZ stiffness K damping C */
    NPSOFF_EVENT_DRAG,    /* drag OBJECT target TX TY TZ */
    NPSOFF_EVENT_RELEASE, /* release OBJECT */
    NPSOFF_EVENT_KIND_COUNT
} npsoff_event_kind;

/* The fields a force event sets (its `field`). */
typedef enum npsoff_force_field {
    NPSOFF_FF_MAGNITUDE = 0,   /* magnitude N */
    NPSOFF_FF_MAGNITUDE_RANGE, /* magnitude_range LOW HIGH (N) */
    NPSOFF_FF_ORIGIN,          /* origin X Y Z (m, object frame) */
    NPSOFF_FF_ORIGIN_RANGE,    /* origin_range LX LY LZ HX HY HZ */
    NPSOFF_FF_DIRECTION,       /* direction X Y Z (any non-zero length) */
    NPSOFF_FF_ASLEEP,          /* asleep yes|no */
    NPSOFF_FF_TYPE,            /* type deforming|non-deforming */
    NPSOFF_FF_COUNT
} npsoff_force_field;

/* The four matrices of a mapping event (its `field`), and keys. */
typedef enum npsoff_mapping_field {
    NPSOFF_MF_ROT_TO_FORCE_ORIGIN = 0,
    NPSOFF_MF_ROT_TO_FORCE_VECTOR,
    NPSOFF_MF_TRANS_TO_FORCE_ORIGIN,
    NPSOFF_MF_TRANS_TO_FORCE_VECTOR,
    NPSOFF_MF_KEYS,
    NPSOFF_MF_COUNT
} npsoff_mapping_field;

/* The control event's parts (its `field`, a mask). */
#define NPSOFF_CONTROL_TRANSLATION 1
#define NPSOFF_CONTROL_ROTATION 2

/* A set event's parameter (its `field`) is an npsoff_object_param: location, location_lower,
 * location_upper, orientation(_lower|_upper), linear(_lower|_upper), angular(_lower|_upper),
 * linear_world, mass_center.  The words: npsoff_script_param_name. */

typedef struct npsoff_script_event {
    uint64_t step; /* applied before the step that starts at step x dt */
    double time;   /* the time as written, s */
    uint32_t line; /* its line in the file; 0 for an event a program made */
    npsoff_event_kind kind;
    int field;          /* force field, mapping matrix, set parameter, control mask */
    const char *target; /* OBJECT, or OBJECT/NAME (or NAME alone when one object has it); NULL
                           for explode.  Owned by the script. */
    double v[12];       /* the numbers, in the order the line gives them (SI) */
    uint32_t nkeys;     /* a mapping's key poses (field NPSOFF_MF_KEYS) */
    npsoff_key_axis key_axis;
    npsoff_mapping_key *keys;       /* owned by the script */
    npsoff_explosion_report report; /* what an explosion did, once played */
    bool played;                    /* applied by a player */
    bool clamped;                   /* a control move the control clamped into its range, once played */
} npsoff_script_event;

typedef enum npsoff_script_gravity {
    NPSOFF_SCRIPT_GRAVITY_FILES = 0, /* the files' own global forces (offc sim without --gravity) */
    NPSOFF_SCRIPT_GRAVITY_VALUE = 1  /* every gravity replaced by `gravity` m/s^2 along -Y */
} npsoff_script_gravity;

/* One object of the drive's environment, in the order they were added. */
typedef struct npsoff_script_object {
    const char *label; /* owned by the script */
    bool has_crc;
    uint32_t crc; /* CRC-32 (zlib's) of the file's bytes the drive began from */
    uint32_t line;
} npsoff_script_object;

typedef struct npsoff_script {
    double dt;
    npsoff_integrator integrator;
    npsoff_script_gravity gravity_mode;
    double gravity;
    uint64_t steps; /* the drive's length */
    npsoff_script_object *objects;
    size_t nobjects, objects_cap;
    npsoff_script_event *events; /* in the order they are applied: by step, then as written */
    size_t nevents, events_cap;
    char **names; /* every name, once (events point at them) */
    size_t nnames, names_cap;
    uint32_t *name_slots; /* open addressing over names: index + 1, 0 empty */
    size_t nslots;
    /* Lines of the header, for the errors a program finds when it binds the script. */
    uint32_t dt_line, integrator_line, gravity_line, steps_line;
} npsoff_script;

/* An error with its line (0: the file as a whole). */
typedef struct npsoff_script_error {
    uint32_t line;
    char message[320];
} npsoff_script_error;

typedef struct npsoff_script_errors {
    npsoff_script_error items[NPSOFF_SCRIPT_MAX_ERRORS];
    size_t n;     /* kept */
    size_t total; /* found (more than kept when there were many) */
} npsoff_script_errors;

/* An empty script: dt 0.01, rk4, the files' gravity, no objects, no events, 0 steps. */
void npsoff_script_init(npsoff_script *s);
void npsoff_script_release(npsoff_script *s);

/* Reads a script.  Every malformed line is reported (up to NPSOFF_SCRIPT_MAX_ERRORS kept) with
 * its line and a message that says what is wrong and what was expected; the file's required
 * settings are checked at its end.  NPSOFF_OK, or NPSOFF_ERR_INVALID when errs->total > 0 (s is
 * then released), NPSOFF_ERR_NOMEM. */
npsoff_status npsoff_script_parse(const char *text, size_t len, npsoff_script *s, npsoff_script_errors *errs);

/* Writes the script as its text (the inverse of npsoff_script_parse: numbers in their shortest
 * exact form, so what is read back is every double bit for bit). */
void npsoff_script_write(const npsoff_script *s, npsoff_sink sink);

/* Builders, for a program that records a drive.  The name is copied.  False when memory runs
 * out (nothing changed). */
bool npsoff_script_add_object(npsoff_script *s, const char *label, bool has_crc, uint32_t crc);
/* Appends an event (its target copied; its keys copied).  Events must come in step order. */
bool npsoff_script_add_event(npsoff_script *s, const npsoff_script_event *e);
/* Drops the events at or after `step` (a drive taken over at `step`). */
void npsoff_script_truncate(npsoff_script *s, uint64_t step);

/* The words of the format, for messages and writers. */
const char *npsoff_script_kind_name(npsoff_event_kind kind);
const char *npsoff_script_force_field_name(npsoff_force_field f);
const char *npsoff_script_mapping_field_name(npsoff_mapping_field f);
/* The word of a set event's parameter; NULL for one a script cannot set. */
const char *npsoff_script_param_name(npsoff_object_param p);

/* ---- the player ---- */

/* The objects the player drives: their handles and labels, in the script's order. */
typedef struct npsoff_player_object {
    npsoff_object_id id;
    const char *label;
} npsoff_player_object;

/* A spring grab in force: the point of the object it holds (object frame), where it pulls it
 * (world), and the force it adds (a local force of the object, made by the player). */
typedef struct npsoff_player_grab {
    npsoff_object_id object;
    npsoff_force_id force;
    double point[3], target[3], stiffness, damping;
    bool active;
} npsoff_player_grab;

typedef struct npsoff_player {
    npsoff_env *env;
    const npsoff_player_object *objects;
    size_t nobjects;
    npsoff_script *script;
    size_t next;               /* the next event to apply */
    uint64_t step;             /* steps taken */
    npsoff_player_grab *grabs; /* one per object, by index */
    uint32_t *slots;           /* the objects by label: open addressing, index + 1, 0 empty */
    size_t nslots;
} npsoff_player;

/* A player for script over env (whose objects are `objects`, in order, which stay valid as long
 * as the player).  NPSOFF_ERR_NOMEM, else NPSOFF_OK. */
npsoff_status npsoff_player_init(npsoff_player *p, npsoff_env *env, const npsoff_player_object *objects,
                                 size_t nobjects, npsoff_script *script);
void npsoff_player_release(npsoff_player *p);

/* Whether every event's target is there (objects, controls, forces, mappings) and its values are
 * ones the runtime takes, before anything is played: each that is not goes in errs with its line
 * and a did-you-mean.  The script's objects are checked against the player's too (their number
 * and labels).  True when there were none. */
bool npsoff_player_check(const npsoff_player *p, npsoff_script_errors *errs);

/* Checks one event (a program's live input, before it appends it): as npsoff_player_check
 * does.  False with why[] filled. */
bool npsoff_player_check_event(const npsoff_player *p, const npsoff_script_event *e, char *why, size_t nwhy);

/* Applies every event not yet applied whose step is at or before `step`, in order (an
 * explosion's report goes in its event).  NPSOFF_OK, or the runtime's refusal (see
 * npsoff_runtime_error) at the first event it refused, which stays unapplied. */
npsoff_status npsoff_player_apply_due(npsoff_player *p, uint64_t step);

/* One step of the drive: the events due now, the grabs' springs for the state as it stands,
 * then npsoff_env_step(dt).  NPSOFF_OK, or what failed.  A replay takes step k's sample after
 * npsoff_player_apply_due(p, k), for every k from 0 to the drive's `steps`: the events at k act
 * before its sample (docs/drive-script.md), those at the drive's end too. */
npsoff_status npsoff_player_step(npsoff_player *p);

/* The JSON of the events as played, for a run's document: ',\n"events":[...]'. */
void npsoff_script_events_json(const npsoff_script *s, const npsoff_clock *clock, npsoff_sink sink);

#ifdef __cplusplus
}
#endif
#endif
