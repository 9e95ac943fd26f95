/* pool.c - the step's worker threads: created once with the environment and parked on a
 * condition variable between steps, so a step pays a wake-up, not a thread creation.  The
 * work is split into fixed parts (part k always covers the same objects), which is one reason
 * the results cannot depend on the number of threads: each object's update reads only its own
 * state, and no part ever reduces across objects. */
#include <pthread.h>
#include <stdbool.h>

#include "../common/alloc.h"
#include "rt_internal.h"

struct rt_pool {
    pthread_mutex_t lock;
    pthread_cond_t start; /* workers wait here for a new generation */
    pthread_cond_t done;  /* the caller waits here for pending == 0 */
    unsigned workers;     /* threads actually started */
    unsigned pending;     /* workers still running the current job */
    uint64_t generation;  /* bumped once per job */
    bool quit;
    void (*fn)(void *ctx, unsigned part, unsigned nparts);
    void *ctx;
    struct rt_worker {
        rt_pool *pool;
        unsigned part;
        pthread_t thread;
    } worker[RT_MAX_THREADS];
};

static void *worker_main(void *arg) {
    struct rt_worker *w = arg;
    rt_pool *p = w->pool;
    uint64_t seen = 0;
    pthread_mutex_lock(&p->lock);
    for (;;) {
        while (!p->quit && p->generation == seen)
            pthread_cond_wait(&p->start, &p->lock);
        if (p->quit) break;
        seen = p->generation;
        void (*fn)(void *, unsigned, unsigned) = p->fn;
        void *ctx = p->ctx;
        unsigned nparts = p->workers + 1;
        pthread_mutex_unlock(&p->lock);
        fn(ctx, w->part, nparts);
        pthread_mutex_lock(&p->lock);
        if (--p->pending == 0) pthread_cond_signal(&p->done);
    }
    pthread_mutex_unlock(&p->lock);
    return NULL;
}

npsoff_status rt_pool_create(unsigned workers, rt_pool **out) {
    *out = NULL;
    if (workers == 0) return NPSOFF_OK;
    if (workers >= RT_MAX_THREADS) workers = RT_MAX_THREADS - 1;
    rt_pool *p = common_calloc(1, sizeof *p);
    if (!p) return NPSOFF_ERR_NOMEM;
    if (pthread_mutex_init(&p->lock, NULL) != 0) {
        common_free(p);
        return NPSOFF_ERR_NOMEM;
    }
    if (pthread_cond_init(&p->start, NULL) != 0) {
        pthread_mutex_destroy(&p->lock);
        common_free(p);
        return NPSOFF_ERR_NOMEM;
    }
    if (pthread_cond_init(&p->done, NULL) != 0) {
        pthread_cond_destroy(&p->start);
        pthread_mutex_destroy(&p->lock);
        common_free(p);
        return NPSOFF_ERR_NOMEM;
    }
    /* A thread the system refuses only means fewer parts: the results do not change with
     * the number of threads, so the pool runs with the ones it got. */
    for (unsigned i = 0; i < workers; i++) {
        p->worker[i].pool = p;
        p->worker[i].part = i + 1;
        if (pthread_create(&p->worker[i].thread, NULL, worker_main, &p->worker[i]) != 0) break;
        p->workers++;
    }
    if (p->workers == 0) {
        rt_pool_destroy(p);
        return NPSOFF_OK;
    }
    *out = p;
    return NPSOFF_OK;
}

void rt_pool_destroy(rt_pool *p) {
    if (!p) return;
    pthread_mutex_lock(&p->lock);
    p->quit = true;
    pthread_cond_broadcast(&p->start);
    pthread_mutex_unlock(&p->lock);
    for (unsigned i = 0; i < p->workers; i++)
        pthread_join(p->worker[i].thread, NULL);
    pthread_cond_destroy(&p->done);
    pthread_cond_destroy(&p->start);
    pthread_mutex_destroy(&p->lock);
    common_free(p);
}

unsigned rt_pool_parts(const rt_pool *p) { return p ? p->workers + 1 : 1; }

void rt_pool_run(rt_pool *p, void (*fn)(void *ctx, unsigned part, unsigned nparts), void *ctx) {
    if (!p) {
        fn(ctx, 0, 1);
        return;
    }
    unsigned nparts = p->workers + 1;
    pthread_mutex_lock(&p->lock);
    p->fn = fn;
    p->ctx = ctx;
    p->pending = p->workers;
    p->generation++;
    pthread_cond_broadcast(&p->start);
    pthread_mutex_unlock(&p->lock);
    fn(ctx, 0, nparts);
    pthread_mutex_lock(&p->lock);
    while (p->pending != 0)
        pthread_cond_wait(&p->done, &p->lock);
    pthread_mutex_unlock(&p->lock);
}
