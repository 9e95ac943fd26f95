/* parallel.c - numbered tasks on a few threads (parallel.h). */
#include "parallel.h"

#include <pthread.h>
#include <stdatomic.h>

typedef struct par_work {
    par_task_fn fn;
    void *user;
    size_t ntasks;
    atomic_size_t next;
} par_work;

static void *par_worker(void *arg) {
    par_work *w = arg;
    for (;;) {
        size_t i = atomic_fetch_add(&w->next, 1);
        if (i >= w->ntasks) break;
        w->fn(w->user, i);
    }
    return NULL;
}

void par_run(size_t ntasks, unsigned threads, par_task_fn fn, void *user) {
    enum { MAX_THREADS = 64 };
    par_work w = {fn, user, ntasks, 0};
    atomic_init(&w.next, 0);
    pthread_t tid[MAX_THREADS];
    size_t started = 0;
    if (threads > MAX_THREADS) threads = MAX_THREADS;
    for (unsigned t = 1; t < threads && t < ntasks; t++)
        if (pthread_create(&tid[started], NULL, par_worker, &w) == 0) started++;
    par_worker(&w);
    for (size_t t = 0; t < started; t++)
        pthread_join(tid[t], NULL);
}
