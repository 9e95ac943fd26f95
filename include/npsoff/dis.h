/* dis.h - Distributed Interactive Simulation (IEEE 1278.1-2012, DIS version 7) for offc objects:
 * Entity State and Detonation PDUs, the geodesy between the runtime's world frame and DIS's
 * geocentric one, dead reckoning, the table of remote entities, ghosts in a runtime environment,
 * and UDP sockets.  Part of libnpsoffdis.a, which uses only the runtime's public API (runtime.h,
 * load.h, ir.h) and PROJ (geodesy); the runtime itself never sees a socket.  docs/dis.md explains
 * the frames, the algorithms, the defaults and their sources.
 *
 * Layers, each usable alone:
 * - the codec (npsoff_dis_encode_* / npsoff_dis_decode_*): bytes <-> structs, no allocation,
 *   every malformed PDU rejected with a reason (npsoff_dis_reason);
 * - the frame (npsoff_dis_frame): world (runtime) <-> geocentric WGS-84 <-> geodetic;
 * - dead reckoning (npsoff_dis_dr_*): the standard's algorithms 1-9, closed form;
 * - a published entity (npsoff_dis_local): when to send, and the PDU to send;
 * - the remote entities (npsoff_dis_table): what was heard, extrapolated, timed out;
 * - ghosts (npsoff_dis_ghosts): remote entities as kinematic objects of an environment, and
 *   Detonation PDUs as the runtime's explosions;
 * - a socket (npsoff_dis_socket) and a session (npsoff_dis_session) tying them together for a
 *   program that publishes some objects of its environment and shows the others.
 *
 * Like every offc library it never prints or exits: failures are statuses, with a message in a
 * caller's buffer where there is more to say.  It allocates (with the C library's malloc) only
 * when a frame, table, socket or session is made, an object published or a ghost added: sending
 * and receiving allocate nothing. */
#ifndef NPSOFF_DIS_H
#define NPSOFF_DIS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "npsoff.h"
#include "runtime.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- the protocol's numbers ---- */

enum {
    NPSOFF_DIS_VERSION = 7, /* IEEE 1278.1-2012 */
    NPSOFF_DIS_PORT = 3000, /* the customary UDP port */
    NPSOFF_DIS_HEADER_SIZE = 12,
    NPSOFF_DIS_ENTITY_STATE_SIZE = 144, /* without variable parameter records */
    NPSOFF_DIS_DETONATION_SIZE = 104,   /* without variable parameter records */
    NPSOFF_DIS_VP_SIZE = 16,            /* one variable parameter (articulation) record */
    NPSOFF_DIS_MAX_PDU = 8192,          /* MAX_PDU_SIZE_OCTETS */
    NPSOFF_DIS_MARKING_CHARS = 11,
    NPSOFF_DIS_PDU_ENTITY_STATE = 1,
    NPSOFF_DIS_PDU_FIRE = 2,
    NPSOFF_DIS_PDU_DETONATION = 3,
    NPSOFF_DIS_FAMILY_ENTITY_INFORMATION = 1,
    NPSOFF_DIS_FAMILY_WARFARE = 2
};

/* The Detonation PDU's descriptor, from bits 4-5 of its PDU status (the detonation type
 * indicator). */
typedef enum npsoff_dis_detonation_kind {
    NPSOFF_DIS_DETONATION_MUNITION = 0,   /* munition descriptor: warhead, fuse, quantity, rate */
    NPSOFF_DIS_DETONATION_EXPENDABLE = 1, /* expendable descriptor: the type only */
    NPSOFF_DIS_DETONATION_EXPLOSION = 2   /* explosion descriptor: material, explosive force */
} npsoff_dis_detonation_kind;

/* ---- records ---- */

typedef struct npsoff_dis_entity_id {
    uint16_t site, application, entity;
} npsoff_dis_entity_id;

/* SISO-REF-010's seven fields: kind, domain, country, category, subcategory, specific, extra. */
typedef struct npsoff_dis_entity_type {
    uint8_t kind, domain;
    uint16_t country;
    uint8_t category, subcategory, specific, extra;
} npsoff_dis_entity_type;

typedef struct npsoff_dis_header {
    uint8_t version, exercise, type, family;
    uint32_t timestamp; /* bit 0: 1 absolute, 0 relative; the rest 3600 s / 2^31 units */
    uint16_t length;    /* of the whole PDU, bytes */
    uint8_t status;     /* DIS 7's PDU status record (DIS 6: padding) */
    uint8_t padding;
} npsoff_dis_header;

/* The Entity State PDU, field by field as on the wire (so every field round-trips exactly). */
typedef struct npsoff_dis_entity_state {
    npsoff_dis_header header;
    npsoff_dis_entity_id id;
    uint8_t force; /* 0 other, 1 friendly, 2 opposing, 3 neutral */
    uint8_t nvp;   /* variable parameter records after the fixed part */
    npsoff_dis_entity_type type, alternative_type;
    float velocity[3];    /* m/s, geocentric */
    double location[3];   /* m, geocentric WGS-84 */
    float orientation[3]; /* psi, theta, phi: radians, relative to the geocentric axes */
    uint32_t appearance;
    uint8_t dr_algorithm; /* npsoff_dis_dr */
    uint8_t dr_parameters[15];
    float dr_acceleration[3];     /* m/s^2: geocentric for the W algorithms, body for the B ones */
    float dr_angular_velocity[3]; /* rad/s, body axes (x forward, y right, z down) */
    uint8_t marking_charset;      /* 1 = ASCII */
    char marking[NPSOFF_DIS_MARKING_CHARS + 1]; /* the 11 bytes as sent; [11] is always NUL */
    uint32_t capabilities;
    const uint8_t *vp; /* nvp records of 16 bytes: decode points into its input;
                          encode copies them (NULL with nvp 0) */
} npsoff_dis_entity_state;

typedef struct npsoff_dis_event_id {
    uint16_t site, application, number;
} npsoff_dis_event_id;

typedef struct npsoff_dis_detonation {
    npsoff_dis_header header; /* header.status bits 4-5: npsoff_dis_detonation_kind */
    npsoff_dis_entity_id firing, target, munition;
    npsoff_dis_event_id event;
    float velocity[3];  /* m/s, geocentric */
    double location[3]; /* m, geocentric */
    npsoff_dis_entity_type descriptor_type;
    uint16_t warhead, fuse, quantity, rate; /* a munition descriptor */
    uint16_t explosive_material;            /* an explosion descriptor */
    float explosive_force;                  /* kg of TNT equivalent (explosion descriptor) */
    float entity_location[3];               /* m, in the target's body frame */
    uint8_t result;
    uint8_t nvp;
    uint16_t padding;
    const uint8_t *vp;
} npsoff_dis_detonation;

/* ---- why a PDU was rejected ----
 * X(ID, "name", "what was wrong"): stable names, counted by the table and printed by offc. */
#define NPSOFF_DIS_REASONS(X)                                                                                \
    X(OK, "ok", "accepted")                                                                                  \
    X(TRUNCATED, "truncated", "shorter than the 12-byte PDU header")                                         \
    X(BAD_LENGTH, "bad-length", "the header's length is below 12 bytes or past the end of the datagram")     \
    X(BAD_VERSION, "bad-version", "a protocol version other than 6 or 7")                                    \
    X(BAD_FAMILY, "bad-family", "the protocol family is not the PDU type's")                                 \
    X(BAD_SIZE, "bad-size", "the length is not the PDU type's size with its variable parameter records")     \
    X(NON_FINITE, "non-finite", "a location, velocity, orientation or dead-reckoning value is not finite")   \
    X(BAD_ENTITY_ID, "bad-entity-id", "an entity ID with a 0 or 65535 field (no entity, or all)")            \
    X(BAD_DR, "bad-dead-reckoning", "a dead-reckoning algorithm above 9")                                    \
    X(BAD_DETONATION, "bad-detonation-type", "a detonation type indicator of 3 (undefined)")                 \
    X(TRAILING, "trailing-bytes", "bytes after the last PDU that are not padding")                           \
    X(WRONG_TYPE, "wrong-type", "a PDU of another type than the decoder called reads")

typedef enum npsoff_dis_reason {
#define NPSOFF_DIS_REASON_ENUM(id, name, what) NPSOFF_DIS_##id,
    NPSOFF_DIS_REASONS(NPSOFF_DIS_REASON_ENUM)
#undef NPSOFF_DIS_REASON_ENUM
        NPSOFF_DIS_REASON_COUNT
} npsoff_dis_reason;

const char *npsoff_dis_reason_name(npsoff_dis_reason reason);    /* "bad-length"; never NULL */
const char *npsoff_dis_reason_message(npsoff_dis_reason reason); /* "the header's length..." */

/* ---- the codec ----
 * Big-endian, as the standard says.  Decoding reads with memcpy and checks every length first;
 * it accepts DIS 6 and 7 (their Entity State and Detonation PDUs have the same layout). */

/* The header of the PDU at the start of buf (n bytes): TRUNCATED, BAD_LENGTH (length < 12 or
 * > n) or OK. */
npsoff_dis_reason npsoff_dis_decode_header(const void *buf, size_t n, npsoff_dis_header *out);

/* A datagram may hold several PDUs back to back (bundling).  Starting at
 * *offset, finds the next: OK with *pdu and *len set and *offset moved past it; BAD_LENGTH or
 * TRUNCATED for a malformed one (the rest of the datagram cannot be trusted: stop); TRAILING
 * for bytes left that are not all zero; NPSOFF_DIS_REASON_COUNT at the end. */
npsoff_dis_reason npsoff_dis_next_pdu(const void *buf, size_t n, size_t *offset, const uint8_t **pdu,
                                      size_t *len);

/* One Entity State PDU (n bytes, its header's length): every check of the reasons above.  On
 * OK, out->vp points into buf. */
npsoff_dis_reason npsoff_dis_decode_entity_state(const void *buf, size_t n, npsoff_dis_entity_state *out);
npsoff_dis_reason npsoff_dis_decode_detonation(const void *buf, size_t n, npsoff_dis_detonation *out);

/* Writes the PDU into buf (capacity cap); the header's type, family and length are set from the
 * PDU (the rest as given).  *written gets the size.  NPSOFF_ERR_LIMIT when cap is too small or
 * the PDU would pass NPSOFF_DIS_MAX_PDU; NPSOFF_ERR_ARGUMENT for NULL pointers or vp NULL with
 * records. */
npsoff_status npsoff_dis_encode_entity_state(const npsoff_dis_entity_state *es, void *buf, size_t cap,
                                             size_t *written);
npsoff_status npsoff_dis_encode_detonation(const npsoff_dis_detonation *d, void *buf, size_t cap,
                                           size_t *written);

/* A marking from a name: its first 11 bytes, the rest NUL; charset 1 (ASCII). */
void npsoff_dis_marking_set(npsoff_dis_entity_state *es, const char *name);

/* ---- timestamps ----
 * Units of 3600 s / 2^31 past the hour; bit 0 says absolute (synchronised to UTC) or relative
 * (the sender's own clock). */
uint32_t npsoff_dis_timestamp(double seconds, bool absolute); /* seconds taken modulo 3600 */
double npsoff_dis_timestamp_seconds(uint32_t timestamp);      /* in [0, 3600) */
static inline bool npsoff_dis_timestamp_absolute(uint32_t t) { return (t & 1u) != 0; }
/* b - a in seconds, the hour's wrap taken into account: in [-1800, 1800). */
double npsoff_dis_timestamp_diff(uint32_t a, uint32_t b);

/* ---- the frame: world <-> geocentric (docs/dis.md, "Frames") ----
 * The runtime's world frame is a local tangent plane at a geodetic origin: X north, Y up, Z east
 * (so X forward, Y up, Z lateral is a right-handed frame whose Z points to starboard when X
 * points north), its origin on the WGS-84 ellipsoid's normal through the origin's latitude and
 * longitude at its altitude.  The frame is a rigid transform of the geocentric frame (ECEF); PROJ
 * converts the origin and geodetic coordinates. */

typedef struct npsoff_dis_geodetic {
    double latitude, longitude; /* degrees, WGS-84; north and east positive */
    double altitude;            /* metres above the ellipsoid */
} npsoff_dis_geodetic;

typedef struct npsoff_dis_frame npsoff_dis_frame;

/* NPSOFF_ERR_ARGUMENT for a latitude outside [-90, 90], a longitude outside [-180, 360] or a
 * non-finite value; NPSOFF_ERR_IO when PROJ cannot be set up (msg, of cap bytes, says why). */
npsoff_status npsoff_dis_frame_create(const npsoff_dis_geodetic *origin, npsoff_dis_frame **out, char *msg,
                                      size_t cap);
void npsoff_dis_frame_destroy(npsoff_dis_frame *frame);
npsoff_dis_geodetic npsoff_dis_frame_origin(const npsoff_dis_frame *frame);

/* Positions (m) and free vectors (velocities, accelerations) between the frames. */
void npsoff_dis_world_to_geocentric(const npsoff_dis_frame *frame, const double world[3], double ecef[3]);
void npsoff_dis_geocentric_to_world(const npsoff_dis_frame *frame, const double ecef[3], double world[3]);
void npsoff_dis_world_vector_to_geocentric(const npsoff_dis_frame *frame, const double world[3],
                                           double ecef[3]);
void npsoff_dis_geocentric_vector_to_world(const npsoff_dis_frame *frame, const double ecef[3],
                                           double world[3]);

/* Orientations: the runtime's quaternion (w, x, y, z: world from object) <-> the rotation matrix
 * from DIS body axes to geocentric axes (row-major 3x3).  The object frame (X forward, Y up, Z
 * lateral) is DIS's body frame (x forward, y right, z down) as x = X, y = Z, z = -Y. */
void npsoff_dis_quat_to_geocentric(const npsoff_dis_frame *frame, const double q[4], double r[9]);
void npsoff_dis_geocentric_to_quat(const npsoff_dis_frame *frame, const double r[9], double q[4]);

/* Body-frame vectors (angular velocity): object (X, Y, Z) <-> DIS body (X, Z, -Y). */
void npsoff_dis_object_to_body(const double object[3], double body[3]);
void npsoff_dis_body_to_object(const double body[3], double object[3]);

/* DIS Euler angles (psi, theta, phi: about z, then the new y, then the new x) <-> the matrix
 * from body to geocentric axes, R = Rz(psi) Ry(theta) Rx(phi).  The inverse gives theta in
 * [-pi/2, pi/2], psi and phi in (-pi, pi]; at gimbal lock phi is 0. */
void npsoff_dis_euler_to_matrix(const double psi_theta_phi[3], double r[9]);
void npsoff_dis_matrix_to_euler(const double r[9], double psi_theta_phi[3]);

/* Geodetic <-> geocentric on WGS-84, by PROJ (the frame's own PROJ objects). */
npsoff_status npsoff_dis_geodetic_to_geocentric(const npsoff_dis_frame *frame, const npsoff_dis_geodetic *g,
                                                double ecef[3]);
npsoff_status npsoff_dis_geocentric_to_geodetic(const npsoff_dis_frame *frame, const double ecef[3],
                                                npsoff_dis_geodetic *g);

/* Heading, pitch and roll (radians, the aviation sense: heading clockwise from north, pitch
 * nose up, roll right wing down) of a body-to-geocentric matrix, relative to the local north,
 * east and down at a geocentric point: what a person reads off an instrument panel. */
void npsoff_dis_heading_pitch_roll(const npsoff_dis_frame *frame, const double ecef[3], const double r[9],
                                   double hpr[3]);

/* ---- dead reckoning (IEEE 1278.1-2012 Annex E) ---- */

typedef enum npsoff_dis_dr {
    NPSOFF_DIS_DR_OTHER = 0,  /* not in the standard: extrapolated as FPW */
    NPSOFF_DIS_DR_STATIC = 1, /* does not move */
    NPSOFF_DIS_DR_FPW = 2,    /* fixed orientation, constant velocity, world axes */
    NPSOFF_DIS_DR_RPW = 3,    /* rotating, constant velocity, world axes */
    NPSOFF_DIS_DR_RVW = 4,    /* rotating, constant acceleration, world axes */
    NPSOFF_DIS_DR_FVW = 5,    /* fixed orientation, constant acceleration, world axes */
    NPSOFF_DIS_DR_FPB = 6,    /* the same four in body axes */
    NPSOFF_DIS_DR_RPB = 7,
    NPSOFF_DIS_DR_RVB = 8,
    NPSOFF_DIS_DR_FVB = 9,
    NPSOFF_DIS_DR_COUNT
} npsoff_dis_dr;

const char *npsoff_dis_dr_name(npsoff_dis_dr algorithm); /* "static", "fpw", ... "fvb"; "other" */
npsoff_status npsoff_dis_dr_parse(const char *name, npsoff_dis_dr *out); /* NOT_FOUND if unknown */

/* What dead reckoning extrapolates from, in geocentric axes. */
typedef struct npsoff_dis_motion {
    double position[3];         /* m */
    double velocity[3];         /* m/s, geocentric */
    double acceleration[3];     /* m/s^2: geocentric (W algorithms) or body (B algorithms) */
    double angular_velocity[3]; /* rad/s, body */
    double orientation[9];      /* body to geocentric, row-major */
} npsoff_dis_motion;

/* The state dt seconds after m by the algorithm (dt may be negative): position, orientation,
 * and the velocity the algorithm implies (geocentric).  The body algorithms move along the
 * body velocity R^T v turning with the body; the R algorithms turn the orientation by
 * angular_velocity dt about its axis; the F ones keep it. */
void npsoff_dis_dr_extrapolate(npsoff_dis_dr algorithm, const npsoff_dis_motion *m, double dt,
                               npsoff_dis_motion *out);

/* The motion an Entity State PDU describes (its floats widened). */
void npsoff_dis_motion_from_pdu(const npsoff_dis_entity_state *es, npsoff_dis_motion *out);

/* The angle (radians, [0, pi]) of the rotation between two orientation matrices. */
double npsoff_dis_rotation_angle(const double a[9], const double b[9]);

/* ---- thresholds and heartbeats (1278.1-2012 Table 25 symbolic names; docs/dis.md) ---- */

typedef struct npsoff_dis_timing {
    double position_threshold;    /* m: DRA_POS_THRSH_DFLT, 1 */
    double orientation_threshold; /* rad: DRA_ORIENT_THRSH_DFLT, 3 degrees */
    double heartbeat;             /* s: 0 = by kind and domain (npsoff_dis_heartbeat) */
    double timeout_multiplier;    /* HBT_TIMEOUT_MPLIER, 2.4: a remote entity not heard for its
                                     heartbeat times this is gone */
} npsoff_dis_timing;

npsoff_dis_timing npsoff_dis_default_timing(void);
/* The Entity State heartbeat of an entity type (HBT_ESPDU_KIND_* and HBT_ESPDU_PLATFORM_*). */
double npsoff_dis_heartbeat(const npsoff_dis_entity_type *type);

/* ---- a published entity ---- */

typedef struct npsoff_dis_local_def {
    npsoff_dis_entity_id id;
    uint8_t exercise;
    uint8_t force;
    npsoff_dis_entity_type type, alternative_type;
    const char *marking; /* its first 11 bytes are sent; NULL = none */
    uint32_t appearance, capabilities;
    uint8_t pdu_status;      /* DIS 7's PDU status record (LVC indicator and so on) */
    npsoff_dis_dr algorithm; /* default RVW */
    npsoff_dis_timing timing;
} npsoff_dis_local_def;

npsoff_dis_local_def npsoff_dis_local_default_def(void);

/* The true state of a published object at a time, geocentric (npsoff_dis_state_from_object
 * reads one from an environment). */
typedef struct npsoff_dis_truth {
    double position[3];         /* m, geocentric */
    double velocity[3];         /* m/s, geocentric */
    double acceleration[3];     /* m/s^2, geocentric */
    double angular_velocity[3]; /* rad/s, body */
    double orientation[9];      /* body to geocentric */
} npsoff_dis_truth;

/* Why a PDU goes out. */
typedef enum npsoff_dis_send {
    NPSOFF_DIS_SEND_NONE = 0,        /* the receivers' extrapolation is still within thresholds */
    NPSOFF_DIS_SEND_FIRST = 1,       /* never sent yet */
    NPSOFF_DIS_SEND_POSITION = 2,    /* it would drift past the position threshold */
    NPSOFF_DIS_SEND_ORIENTATION = 3, /* past the orientation threshold */
    NPSOFF_DIS_SEND_HEARTBEAT = 4,   /* the heartbeat is due */
    NPSOFF_DIS_SEND_FORCED = 5       /* npsoff_dis_local_force_send */
} npsoff_dis_send;

/* What the receivers know of a published entity: the last PDU sent, as they decode it. */
typedef struct npsoff_dis_local {
    npsoff_dis_local_def def;
    char marking[NPSOFF_DIS_MARKING_CHARS + 1];
    bool sent, force;
    double sent_time;        /* the time (as given to update) of the last PDU */
    npsoff_dis_motion model; /* what the receivers extrapolate from */
    uint64_t pdus;           /* sent so far, by reason (index npsoff_dis_send) */
    uint64_t by_reason[6];
} npsoff_dis_local;

/* NPSOFF_ERR_ARGUMENT for an entity ID with a 0 or 65535 field, an algorithm above 9, or
 * thresholds that are negative or NaN. */
npsoff_status npsoff_dis_local_init(npsoff_dis_local *local, const npsoff_dis_local_def *def);
void npsoff_dis_local_force_send(npsoff_dis_local *local);

/* At time t (seconds, increasing), decides whether the receivers' extrapolation of the last PDU
 * would pass a threshold (or the heartbeat is due); if so writes the Entity State PDU of the
 * truth into buf (at least NPSOFF_DIS_ENTITY_STATE_SIZE bytes), *len its size, remembers what
 * the receivers will extrapolate from, and returns the reason; otherwise
 * NPSOFF_DIS_SEND_NONE.  timestamp is the PDU's (npsoff_dis_timestamp of t, or of the wall
 * clock).  The test of the thresholds is the receivers' own arithmetic on the PDU's floats, so
 * a PDU goes out exactly when their extrapolation would pass the threshold. */
npsoff_dis_send npsoff_dis_local_update(npsoff_dis_local *local, double t, uint32_t timestamp,
                                        const npsoff_dis_truth *truth, uint8_t *buf, size_t *len);

/* ---- the remote entities ---- */

/* One remote entity as last heard, and where dead reckoning puts it. */
typedef struct npsoff_dis_remote {
    npsoff_dis_entity_id id;
    npsoff_dis_entity_type type;
    uint8_t force;
    char marking[NPSOFF_DIS_MARKING_CHARS + 1];
    uint32_t appearance;
    npsoff_dis_dr algorithm;
    uint32_t timestamp;       /* of the last PDU applied */
    double received;          /* the receiver's time it arrived */
    double heartbeat;         /* s: its type's, or the timing's */
    npsoff_dis_motion motion; /* the last PDU's */
    uint64_t pdus;            /* applied from it */
    npsoff_object_id ghost;   /* its object in the environment (npsoff_dis_ghosts), or null */
    uint32_t generation;      /* slot reuse: a handle is (index + 1, generation) */
} npsoff_dis_remote;

/* What became of a datagram or PDU offered to the table. */
typedef struct npsoff_dis_counts {
    uint64_t datagrams, pdus;
    uint64_t accepted;                          /* Entity State PDUs applied */
    uint64_t detonations;                       /* Detonation PDUs accepted */
    uint64_t rejected[NPSOFF_DIS_REASON_COUNT]; /* malformed, by reason ([OK] unused) */
    uint64_t other_types;                       /* well-formed PDUs of types the table does not use */
    uint64_t other_exercise;                    /* well-formed, of another exercise */
    uint64_t own;                               /* our own entities, heard back (multicast loopback) */
    uint64_t stale;                             /* older than the last applied from its entity (reordered) */
    uint64_t duplicates;                        /* the same timestamp as the last applied (duplicated) */
    uint64_t full;                              /* new entities turned away: the table was full */
    uint64_t timed_out;                         /* entities removed after their timeout */
    uint64_t rejected_total;
} npsoff_dis_counts;

typedef struct npsoff_dis_table_def {
    size_t capacity;                    /* most remote entities kept (default 16384): the table's
                                           memory is allocated once, for this many */
    uint8_t exercise;                   /* only PDUs of this exercise are applied */
    bool any_exercise;                  /* ... unless this is set */
    uint16_t own_site, own_application; /* PDUs of these IDs are ours: ignored (0 = none) */
    npsoff_dis_timing timing;           /* heartbeat 0: each entity's by its type */
} npsoff_dis_table_def;

npsoff_dis_table_def npsoff_dis_table_default_def(void);

typedef struct npsoff_dis_table npsoff_dis_table;

npsoff_status npsoff_dis_table_create(const npsoff_dis_table_def *def, npsoff_dis_table **out);
void npsoff_dis_table_destroy(npsoff_dis_table *table);

/* Offers a datagram (n bytes) received at time `now` (the receiver's seconds; with absolute
 * timestamps, seconds past the hour must agree with the PDU's).  Every PDU in it is decoded;
 * malformed ones are counted and stop the datagram; Entity State PDUs update or add their
 * entity; Detonation PDUs are passed to on_detonation (may be NULL).  Returns the reason of the
 * first malformed PDU, or OK.  Never allocates. */
typedef void (*npsoff_dis_detonation_fn)(const npsoff_dis_detonation *d, void *user);
npsoff_dis_reason npsoff_dis_table_receive(npsoff_dis_table *table, const void *buf, size_t n, double now,
                                           npsoff_dis_detonation_fn on_detonation, void *user);

/* Removes entities not heard for their heartbeat x the timeout multiplier; calls on_gone (may be
 * NULL) for each before it goes.  Returns how many went. */
typedef void (*npsoff_dis_gone_fn)(const npsoff_dis_remote *r, void *user);
size_t npsoff_dis_table_expire(npsoff_dis_table *table, double now, npsoff_dis_gone_fn on_gone, void *user);

size_t npsoff_dis_table_count(const npsoff_dis_table *table);
/* Iteration: index 0 upwards while npsoff_dis_table_at gives non-NULL; slots may be empty
 * (skip them with npsoff_dis_table_next). */
const npsoff_dis_remote *npsoff_dis_table_next(const npsoff_dis_table *table, size_t *cursor);
const npsoff_dis_remote *npsoff_dis_table_find(const npsoff_dis_table *table, npsoff_dis_entity_id id);
void npsoff_dis_table_counts(const npsoff_dis_table *table, npsoff_dis_counts *out);
/* The entity's state at the receiver's time `now`: position, velocity, orientation (geocentric),
 * by its dead reckoning from the last PDU, timed by its timestamp (absolute) or its arrival
 * (relative). */
void npsoff_dis_remote_at(const npsoff_dis_remote *r, double now, npsoff_dis_motion *out);
/* The seconds a remote's dead reckoning runs at `now` (the time since its PDU). */
double npsoff_dis_remote_age(const npsoff_dis_remote *r, double now);
/* Marks the ghost of a remote (npsoff_dis_ghosts keeps it). */
void npsoff_dis_table_set_ghost(npsoff_dis_table *table, npsoff_dis_entity_id id, npsoff_object_id ghost);

/* ---- ghosts and detonations in an environment ---- */

/* A remote entity's object: kinematic (runtime.h: the step never moves it), named by its
 * marking, placed each sync at its dead-reckoned state.  Its mass properties and bounding
 * sizes come from a model registered for its entity type, else from a stand-in box of the
 * extents below (docs/dis.md). */
typedef struct npsoff_dis_ghost_model {
    npsoff_dis_entity_type type; /* matched on kind, domain, country, category, subcategory
                                    (the last two of type 0 match any) */
    const npsoff_ir *ir;         /* an object whose physics and geometry the ghost takes (not
                                    owned; must outlive the ghosts) or NULL */
    double extent[3];            /* X, Y, Z lengths of the stand-in box when ir is NULL */
} npsoff_dis_ghost_model;

/* The model for an entity type: the one matching it with the most specific subcategory, or NULL. */
const npsoff_dis_ghost_model *npsoff_dis_ghost_model_find(const npsoff_dis_ghost_model *models, size_t n,
                                                          const npsoff_dis_entity_type *type);

/* Syncs env's ghosts with the table at the receiver's time `now`: adds an object for each new
 * remote, moves each to its dead-reckoned state, removes those whose remote has gone.  models
 * (n of them, may be NULL) give shapes by entity type.  Allocates only when a ghost is added. */
npsoff_status npsoff_dis_ghosts_sync(npsoff_dis_table *table, npsoff_env *env, const npsoff_dis_frame *frame,
                                     double now, const npsoff_dis_ghost_model *models, size_t nmodels);
/* Removes the ghost of a remote that went (call from npsoff_dis_table_expire's on_gone). */
void npsoff_dis_ghost_remove(npsoff_env *env, const npsoff_dis_remote *r);

/* The magnitude rule (docs/dis.md, "Detonations"): a blast of W kg of TNT acts in the runtime as
 * an explosion of magnitude K W^(2/3) newtons, K = the Kinney-Graham peak overpressure at the
 * scaled distance 1 m/kg^(1/3) times 1 m^2, so the runtime's inverse-square pressure equals the
 * overpressure of cube-root (Hopkinson-Cranz) scaling at R = W^(1/3) metres. */
double npsoff_dis_blast_magnitude(double tnt_kg);
double npsoff_dis_blast_tnt(double magnitude); /* the inverse */
/* The Kinney-Graham peak incident overpressure (Pa) at scaled distance z (m/kg^(1/3)). */
double npsoff_dis_kinney_graham(double z);

typedef struct npsoff_dis_blast_def {
    double range;        /* m: fire only within this distance of a local object's
                            bounding sphere (default 100) */
    double munition_tnt; /* kg of TNT per round of a munition or expendable descriptor,
                            which says no explosive force (default 1) */
} npsoff_dis_blast_def;

npsoff_dis_blast_def npsoff_dis_blast_default_def(void);

/* Fires the runtime's explosion for a Detonation PDU when its location is within range of an
 * awake, non-kinematic object of env.  *fired says whether it did; report (may be NULL) gets
 * what it did. */
npsoff_status npsoff_dis_detonate(npsoff_env *env, const npsoff_dis_frame *frame,
                                  const npsoff_dis_detonation *d, const npsoff_dis_blast_def *def,
                                  bool *fired, npsoff_explosion_report *report);

/* ---- sockets ---- */

typedef struct npsoff_dis_socket_def {
    const char *address;   /* IPv4: a unicast host, a broadcast address or a multicast
                              group (224.0.0.0/4); also where PDUs are sent */
    uint16_t port;         /* default NPSOFF_DIS_PORT */
    const char *interface; /* the local address multicast uses; NULL = the system's */
    int ttl;               /* multicast time to live (default 1: the local network) */
    bool no_loopback;      /* do not hear our own multicast on this host */
    bool send_only;        /* no bind (a sender that listens to nothing) */
    int receive_buffer;    /* SO_RCVBUF bytes; 0 = 4 MiB (as far as the system allows) */
} npsoff_dis_socket_def;

npsoff_dis_socket_def npsoff_dis_socket_default_def(void);

typedef struct npsoff_dis_socket npsoff_dis_socket;

/* Parses "ADDR:PORT" or "ADDR" (port 3000) into def->address (pointing into buf, cap bytes)
 * and def->port; NPSOFF_ERR_ARGUMENT when it is neither (msg says why). */
npsoff_status npsoff_dis_parse_address(const char *text, char *buf, size_t cap, npsoff_dis_socket_def *def,
                                       char *msg, size_t msg_cap);

/* A non-blocking UDP socket bound to the port (with SO_REUSEADDR, so several programs on one
 * host can listen), joined to the group for a multicast address, broadcast allowed otherwise.
 * NPSOFF_ERR_ARGUMENT for a bad address, NPSOFF_ERR_IO when the system refuses (msg says). */
npsoff_status npsoff_dis_socket_open(const npsoff_dis_socket_def *def, npsoff_dis_socket **out, char *msg,
                                     size_t cap);
void npsoff_dis_socket_close(npsoff_dis_socket *s);
int npsoff_dis_socket_fd(const npsoff_dis_socket *s); /* for poll() */
bool npsoff_dis_socket_multicast(const npsoff_dis_socket *s);

/* Sends one datagram to the socket's address.  NPSOFF_OK, or NPSOFF_ERR_IO (errno kept). */
npsoff_status npsoff_dis_socket_send(npsoff_dis_socket *s, const void *buf, size_t n);
/* Sends to another group or host of the same port (area-of-interest groups). */
npsoff_status npsoff_dis_socket_send_to(npsoff_dis_socket *s, uint32_t address_host_order, const void *buf,
                                        size_t n);
npsoff_status npsoff_dis_socket_join(npsoff_dis_socket *s, uint32_t group_host_order);
npsoff_status npsoff_dis_socket_leave(npsoff_dis_socket *s, uint32_t group_host_order);

/* One received datagram: its bytes (valid until the next receive), its size, where it came
 * from, and when the kernel received it (CLOCK_REALTIME seconds). */
typedef struct npsoff_dis_datagram {
    const uint8_t *bytes;
    size_t size;
    bool truncated;        /* longer than NPSOFF_DIS_MAX_PDU: cut */
    uint32_t from_address; /* host order */
    uint16_t from_port;
    double received;
} npsoff_dis_datagram;

/* Receives what is waiting, up to max datagrams (at most 64), without blocking: *count of them
 * in out.  Buffers are the socket's own, allocated when it opened: no allocation here.
 * NPSOFF_OK (perhaps with 0) or NPSOFF_ERR_IO. */
npsoff_status npsoff_dis_socket_receive(npsoff_dis_socket *s, npsoff_dis_datagram *out, size_t max,
                                        size_t *count);
/* Datagrams the kernel dropped for want of room in the socket's buffer (SO_RXQ_OVFL), so far. */
uint64_t npsoff_dis_socket_kernel_drops(const npsoff_dis_socket *s);

/* NPSNET-style areas of interest: the world's X-Z plane cut into square cells of `cell` metres,
 * each a multicast group from `base` on (base + row * columns + column, rows and columns
 * wrapping at `columns`), so an entity sends to its own cell's group and listens to the cells
 * around it. */
typedef struct npsoff_dis_aoi {
    uint32_t base;    /* first group, host order (e.g. 239.1.0.0) */
    double cell;      /* m */
    uint32_t columns; /* groups per row; rows wrap alike */
} npsoff_dis_aoi;
uint32_t npsoff_dis_aoi_group(const npsoff_dis_aoi *aoi, const double world[3]);
/* The groups of the (2 r + 1)^2 cells around a position, at most cap of them; returns how many. */
size_t npsoff_dis_aoi_groups_near(const npsoff_dis_aoi *aoi, const double world[3], unsigned r,
                                  uint32_t *groups, size_t cap);

/* ---- logging, rate-limited ----
 * A program prints bad packets through a gate so a flood does not flood its log: at most
 * `burst` lines per `period` seconds; the rest are counted and reported with the next line. */
typedef struct npsoff_dis_gate {
    double period;
    unsigned burst;
    double window_start;
    unsigned used;
    uint64_t suppressed; /* since the last line let through */
} npsoff_dis_gate;

void npsoff_dis_gate_init(npsoff_dis_gate *gate, double period, unsigned burst);
/* Whether to print one more at time now; *suppressed gets the count held back before it. */
bool npsoff_dis_gate_pass(npsoff_dis_gate *gate, double now, uint64_t *suppressed);

/* An object's entity type: its IR's dis_entity_type (formats/npsoff.md 7.3); all 0 ("other")
 * for a NULL IR. */
void npsoff_dis_entity_type_of_ir(const npsoff_ir *ir, npsoff_dis_entity_type *out);

/* ---- a session: a socket, a frame, published objects, remote entities and their ghosts ---- */

typedef struct npsoff_dis_def {
    npsoff_dis_socket_def socket;
    npsoff_dis_geodetic origin; /* the world frame's origin (default 0, 0, 0) */
    uint16_t site, application; /* ours (default 1, 1) */
    uint8_t exercise;           /* default 1 */
    bool absolute_time;         /* timestamps from the system clock (UTC), else relative,
                                   from the time given to poll */
    npsoff_dis_timing timing;
    npsoff_dis_dr algorithm; /* of the objects published (default RVW) */
    size_t capacity;         /* most remote entities (npsoff_dis_table_def) */
    bool ghosts;             /* remote entities become kinematic objects (default true) */
    bool detonations;        /* Detonation PDUs fire explosions (default true) */
    npsoff_dis_blast_def blast;
    const npsoff_dis_ghost_model *models;
    size_t nmodels;
    /* Areas of interest (docs/dis.md, "Areas of interest"): with aoi.cell > 0 (the socket's
     * address then a multicast group, aoi.base), each published entity's PDUs go to the group
     * of its cell, and the session hears only the groups within aoi_radius cells of its
     * published entities, or of aoi_center (world X, Z) when it publishes none. */
    npsoff_dis_aoi aoi;
    unsigned aoi_radius;
    double aoi_center[2];
} npsoff_dis_def;

npsoff_dis_def npsoff_dis_default_def(void);

typedef struct npsoff_dis_session npsoff_dis_session;

npsoff_status npsoff_dis_session_create(const npsoff_dis_def *def, npsoff_dis_session **out, char *msg,
                                        size_t cap);
void npsoff_dis_session_destroy(npsoff_dis_session *session); /* its ghosts stay in env */

/* Publishes an object of env: an entity of the session's site and application, number
 * `entity` (0 = the next free one), of the given type and marking (NULL: the object's name).
 * *out (may be NULL) gets its entity ID. */
npsoff_status npsoff_dis_session_publish(npsoff_dis_session *session, npsoff_env *env,
                                         npsoff_object_id object, uint16_t entity,
                                         const npsoff_dis_entity_type *type, const char *marking,
                                         npsoff_dis_entity_id *out);

/* What one poll did. */
typedef struct npsoff_dis_poll_report {
    size_t sent;     /* Entity State PDUs */
    size_t received; /* datagrams */
    size_t rejected;
    size_t detonations, explosions;
    size_t appeared, gone; /* remote entities */
} npsoff_dis_poll_report;

/* At simulated time t: receives what waits (applying it to the table), times remote entities
 * out, fires explosions for nearby detonations, moves the ghosts (when def.ghosts), and sends an
 * Entity State PDU for each published object that needs one.  In real time, t is mapped to the
 * wall clock as the time of the first poll plus t.  on_reject (may be NULL) hears each malformed
 * datagram.  report may be NULL. */
typedef void (*npsoff_dis_reject_fn)(const npsoff_dis_datagram *dg, npsoff_dis_reason why, void *user);
npsoff_status npsoff_dis_session_poll(npsoff_dis_session *session, npsoff_env *env, double t,
                                      npsoff_dis_reject_fn on_reject, void *user,
                                      npsoff_dis_poll_report *report);

/* Sends a Detonation PDU for an explosion of the runtime at a world point (magnitude in the
 * runtime's newtons: the explosion descriptor says npsoff_dis_blast_tnt of it). */
npsoff_status npsoff_dis_session_send_detonation(npsoff_dis_session *session, double t, const double world[3],
                                                 double magnitude);

const npsoff_dis_table *npsoff_dis_session_table(const npsoff_dis_session *session);
const npsoff_dis_frame *npsoff_dis_session_frame(const npsoff_dis_session *session);
npsoff_dis_socket *npsoff_dis_session_socket(npsoff_dis_session *session);
/* The session's published entities, in the order published (NULL past the end). */
const npsoff_dis_local *npsoff_dis_session_local(const npsoff_dis_session *session, size_t i);
/* The most multicast groups a session with areas of interest joins at once: Linux's default
 * limit of memberships per socket (net.ipv4.igmp_max_memberships). */
#define NPSOFF_DIS_AOI_MAX_GROUPS 20
/* The groups the session has joined for its areas of interest (host order), *n of them; and how
 * many groups it wanted but could not join (past NPSOFF_DIS_AOI_MAX_GROUPS, or refused). */
const uint32_t *npsoff_dis_session_aoi_groups(const npsoff_dis_session *session, size_t *n, uint64_t *missed);

/* Published entity i is now `object` (of the environment the next polls are given), of the
 * type and marking given (NULL: as before): for a program that made its environment again (a
 * reset).  Its entity ID stays; its next poll sends a PDU.  NPSOFF_ERR_ARGUMENT past the end. */
npsoff_status npsoff_dis_session_rebind(npsoff_dis_session *session, size_t i, npsoff_object_id object,
                                        const npsoff_dis_entity_type *type, const char *marking);
/* While still, published entity i is sent at rest (no velocity, acceleration or turn) wherever
 * its object is: a program that pauses its simulation says so, or its receivers would dead-
 * reckon it on. */
npsoff_status npsoff_dis_session_set_still(npsoff_dis_session *session, size_t i, bool still);
/* The ghosts' objects are forgotten (their environment is gone): the next poll makes them again
 * in the environment it is given. */
void npsoff_dis_session_forget_ghosts(npsoff_dis_session *session);

/* The receiver's time (CLOCK_REALTIME seconds, or seconds past the hour consistent with the
 * PDUs' timestamps) that simulated time t maps to. */
double npsoff_dis_session_clock(const npsoff_dis_session *session, double t);

#ifdef __cplusplus
}
#endif
#endif
