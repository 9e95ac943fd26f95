/* drive_dis.h - the test drive in a DIS exercise (`offc mover --dis`, docs/mover.md "In a DIS
 * exercise"): the driven object published as an entity with dead reckoning, the remote
 * entities heard added to the drive's environment as ghosts (libnpsoffdis's session) and listed
 * for the state frames.  The server's loop calls mover_dis_poll from its drive timer. */
#ifndef MOVER_DRIVE_DIS_H
#define MOVER_DRIVE_DIS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "app.h"
#include "npsoff/dis.h"

/* A line for the program's log (without "offc: " or a newline). */
typedef void (*mover_dis_log_fn)(void *user, bool error, const char *line);

/* How often the loop polls the DIS socket at least (ns): 50 times a second. */
#define MOVER_DIS_POLL_NS 20000000LL

/* Opens the session (def: its socket, site, application, exercise, origin, timing; the drive
 * always runs in real time, so its timestamps are absolute) and keeps it in app->dis.
 * now_ns: the server's monotonic clock, the session's t = 0.  False with why[] when the socket
 * cannot be opened. */
bool mover_dis_start(mover_app *app, const npsoff_dis_def *def, int64_t now_ns, mover_dis_log_fn log,
                     void *user, char *why, size_t nwhy);
/* Receives what waits, moves the ghosts, publishes the driven object when its receivers need a
 * PDU, and lists the ghosts in the drive for its state frames; never blocks. */
void mover_dis_poll(mover_app *app, int64_t now_ns);
/* Logs what was sent and heard, and closes the session (nothing without one). */
void mover_dis_stop(mover_app *app);
/* The session (NULL without --dis): for the tests. */
npsoff_dis_session *mover_dis_session(const mover_app *app);

#endif
