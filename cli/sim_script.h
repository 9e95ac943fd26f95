/* sim_script.h - `offc sim --script FILE`: a drive script (include/npsoff/script.h,
 * docs/drive-script.md) replayed, as the Mover Tool recorded it: its settings, its objects
 * checked against the files given, its events applied by the library's player, so the run is
 * the drive's, bit for bit. */
#ifndef OFFC_SIM_SCRIPT_H
#define OFFC_SIM_SCRIPT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "input.h"
#include "npsoff/runtime.h"
#include "npsoff/script.h"
#include "sim_names.h"
#include "sim_time.h"

typedef struct sim_script {
    const char *path; /* as given */
    npsoff_script script;
    bool loaded;
    npsoff_player player;
    npsoff_player_object *objects;
    bool bound;
    size_t reported; /* events looked at for explosions to report */
} sim_script;

/* Reads and parses the script; every error is printed as "FILE:LINE: error: MESSAGE".
 * CLI_EXIT_OK, CLI_EXIT_ERRORS (the script has errors) or CLI_EXIT_USAGE (unreadable). */
int sim_script_load(sim_script *s, const char *path);

/* Binds the script to the loaded objects: as many, with the labels it names, each file the one
 * the drive began from (its CRC-32), every event's target there.  Errors as above. */
int sim_script_bind(sim_script *s, npsoff_env *env, const sim_named_object *objects, size_t n,
                    const cli_input *inputs);

/* The events due at `step` (explosions reported on stderr, as --explode does). */
int sim_script_apply(sim_script *s, uint64_t step, const npsoff_clock *clock);

/* One step of the drive: the player's (the events due, the grabs' springs, the environment's
 * step).  CLI_EXIT_OK or CLI_EXIT_USAGE after a message. */
int sim_script_step(sim_script *s, const npsoff_clock *clock, uint64_t k);

/* `,\n"events":[...]` for the JSON document: the events as played. */
void sim_script_json(const sim_script *s, const npsoff_clock *clock);

void sim_script_release(sim_script *s);

#endif
