/* parallel.h - runs numbered tasks on a few threads.  What a task computes must not depend on
 * which thread runs it or when: callers give each task its own output slot and combine the
 * slots in task order afterwards, so the result is the same bytes on one thread or many.
 *
 * The threads are the process's pool of compiler workers (docs/compiler.md, "The worker
 * threads"): started when a call first needs them, never more than it asks for, kept parked
 * between calls, and joined by par_shutdown (npsoff_shutdown, and at exit).  Each call takes
 * idle workers for itself alone and gives them back when its tasks are done, so two callers
 * on two threads of a process never share a worker or wait for each other's tasks. */
#ifndef OFFC_PARALLEL_H
#define OFFC_PARALLEL_H

#include <stdbool.h>
#include <stddef.h>

/* The most threads one call runs on (the caller's one of them), as npsoff_lint_options and
 * `offc lint -j` allow; also the most workers the process keeps. */
enum { PAR_MAX_THREADS = 64 };

typedef void (*par_task_fn)(void *user, size_t task);

/* Runs fn(user, i) for every i in [0, ntasks) on up to threads threads, the caller's one of
 * them, and returns when all are done.  With threads <= 1, or no worker to be had (all busy
 * with other callers' tasks, or a thread the system refuses to start), the caller runs the
 * rest itself: the tasks always all run. */
void par_run(size_t ntasks, unsigned threads, par_task_fn fn, void *user);

/* One task run beside the caller's own work, on a worker of its own: fn(user, 0).  The
 * fields are par_start's and par_wait's. */
typedef struct par_async {
    par_task_fn fn;
    void *user;
    bool started; /* a worker took it */
    bool done;    /* it has returned (under the pool's lock) */
} par_async;

/* Starts fn(user, 0) on a worker; false when none is to be had, and then nothing runs: the
 * caller calls fn itself when it needs the result. */
bool par_start(par_async *a, par_task_fn fn, void *user);
/* Returns once a started task has returned (at once when par_start said false). */
void par_wait(par_async *a);

/* Joins every idle worker (npsoff_shutdown; at exit too).  Workers busy with a call's tasks
 * are left to it and park again when it is done, so another thread's compile is never cut
 * short; the pool starts new workers when next asked. */
void par_shutdown(void);

/* ---- for tests ---- */

/* At most this many workers alive at once: a thread the pool would start beyond it is treated
 * as one the system refused (pthread_create failing).  PAR_NO_LIMIT, the default, leaves only
 * PAR_MAX_THREADS. */
#define PAR_NO_LIMIT ((unsigned)-1)
void par_set_thread_limit(unsigned max_alive);

/* Workers alive now, and threads the pool has started since the process began. */
typedef struct par_stats {
    unsigned alive, idle;
    unsigned long started;
} par_stats;
par_stats par_get_stats(void);

#endif
