/* parallel.h - runs numbered tasks on a few threads.  What a task computes must not depend on
 * which thread runs it or when: callers give each task its own output slot and combine the
 * slots in task order afterwards, so the result is the same bytes on one thread or many. */
#ifndef OFFC_PARALLEL_H
#define OFFC_PARALLEL_H

#include <stddef.h>

typedef void (*par_task_fn)(void *user, size_t task);

/* Runs fn(user, i) for every i in [0, ntasks) on up to threads threads, the caller's one of
 * them, and returns when all are done.  With threads <= 1, or a thread that cannot be
 * started, the caller runs the rest itself: the tasks always all run. */
void par_run(size_t ntasks, unsigned threads, par_task_fn fn, void *user);

#endif
