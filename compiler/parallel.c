/* parallel.c - numbered tasks on a few threads (parallel.h): the process's pool of workers.
 *
 * The pool is static memory (PAR_MAX_THREADS slots), so it never allocates and cannot run out
 * of memory; one mutex guards every slot.  A slot is free (no thread), idle (its thread parked
 * on the slot's condition variable), busy (given a job or an async task) or leaving (told to
 * quit, not yet joined).  A call takes idle slots, starts threads in free ones when there are
 * too few idle (up to what it asked for), hands each its job, runs tasks itself, and waits on
 * the pool's `done` condition until every worker it took has finished and parked again.  The
 * job lives on the caller's stack: a worker never touches it after it has counted itself off
 * under the lock, and the caller returns only after seeing the count at zero under the lock. */
#include "parallel.h"

#include <pthread.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

typedef struct par_job {
    par_task_fn fn;
    void *user;
    size_t ntasks;
    atomic_size_t next;
    unsigned pending; /* workers still on it (under the lock) */
} par_job;

enum slot_state { SLOT_FREE, SLOT_IDLE, SLOT_BUSY, SLOT_LEAVING };

typedef struct par_slot {
    pthread_t thread;
    pthread_cond_t wake;
    enum slot_state state;
    par_job *job;     /* busy with numbered tasks */
    par_async *async; /* or with one task beside the caller */
} par_slot;

static struct {
    pthread_mutex_t lock;
    pthread_cond_t done; /* a worker finished a job's share or an async task */
    par_slot slot[PAR_MAX_THREADS];
    unsigned alive; /* slots not free */
    unsigned idle;
    unsigned limit; /* par_set_thread_limit */
    unsigned long started;
} pool = {.lock = PTHREAD_MUTEX_INITIALIZER, .done = PTHREAD_COND_INITIALIZER, .limit = PAR_NO_LIMIT};

static pthread_once_t pool_once = PTHREAD_ONCE_INIT;

static void run_tasks(par_job *job) {
    for (;;) {
        size_t i = atomic_fetch_add(&job->next, 1);
        if (i >= job->ntasks) break;
        job->fn(job->user, i);
    }
}

static void *worker_main(void *arg) {
    par_slot *s = arg;
    pthread_mutex_lock(&pool.lock);
    for (;;) {
        while (s->state != SLOT_LEAVING && !s->job && !s->async)
            pthread_cond_wait(&s->wake, &pool.lock);
        if (s->job) {
            par_job *job = s->job;
            pthread_mutex_unlock(&pool.lock);
            run_tasks(job);
            pthread_mutex_lock(&pool.lock);
            s->job = NULL;
            job->pending--;
        } else if (s->async) {
            par_async *a = s->async;
            pthread_mutex_unlock(&pool.lock);
            a->fn(a->user, 0);
            pthread_mutex_lock(&pool.lock);
            s->async = NULL;
            a->done = true;
        } else {
            break; /* leaving: par_shutdown joins it */
        }
        s->state = SLOT_IDLE;
        pool.idle++;
        pthread_cond_broadcast(&pool.done);
    }
    pthread_mutex_unlock(&pool.lock);
    return NULL;
}

/* In a child of fork() only the forking thread exists: the workers are forgotten (their slots
 * free, their stacks lost with the parent's threads), and the conditions, which a parent's
 * thread may have waited on, are made new. */
static void pool_prepare(void) { pthread_mutex_lock(&pool.lock); }
static void pool_parent(void) { pthread_mutex_unlock(&pool.lock); }
static void pool_child(void) {
    pthread_mutex_unlock(&pool.lock); /* this thread took it in pool_prepare */
    pthread_cond_init(&pool.done, NULL);
    for (unsigned i = 0; i < PAR_MAX_THREADS; i++) {
        /* Not destroyed: a parent's worker may have been waiting on it. */
        memset(&pool.slot[i], 0, sizeof pool.slot[i]);
        pool.slot[i].state = SLOT_FREE;
    }
    pool.alive = pool.idle = 0;
}

static void at_exit(void) { par_shutdown(); }

static void pool_init(void) {
    (void)pthread_atfork(pool_prepare, pool_parent, pool_child);
    (void)atexit(at_exit);
}

/* A new worker in a free slot, already given its work (under the lock).  Its signals are
 * blocked, but those a fault raises: a worker serves any caller, so it must not take a signal
 * meant for one of the program's threads. */
static par_slot *start_worker(par_job *job, par_async *async) {
    if (pool.alive >= pool.limit || pool.alive >= PAR_MAX_THREADS) return NULL;
    par_slot *s = NULL;
    for (unsigned i = 0; i < PAR_MAX_THREADS && !s; i++)
        if (pool.slot[i].state == SLOT_FREE) s = &pool.slot[i];
    if (!s || pthread_cond_init(&s->wake, NULL) != 0) return NULL;
    s->state = SLOT_BUSY;
    s->job = job;
    s->async = async;
    sigset_t all, old;
    sigfillset(&all);
    static const int faults[] = {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGTRAP, SIGABRT, SIGSYS};
    for (size_t k = 0; k < sizeof faults / sizeof faults[0]; k++)
        sigdelset(&all, faults[k]);
    pthread_sigmask(SIG_SETMASK, &all, &old);
    int e = pthread_create(&s->thread, NULL, worker_main, s);
    pthread_sigmask(SIG_SETMASK, &old, NULL);
    if (e != 0) {
        pthread_cond_destroy(&s->wake);
        s->state = SLOT_FREE;
        s->job = NULL;
        s->async = NULL;
        return NULL;
    }
    pool.alive++;
    pool.started++;
    return s;
}

/* Gives the work to an idle worker, or to a new one; false when there is none (under the lock). */
static bool hand_out(par_job *job, par_async *async) {
    if (pool.idle) {
        for (unsigned i = 0; i < PAR_MAX_THREADS; i++) {
            par_slot *s = &pool.slot[i];
            if (s->state != SLOT_IDLE) continue;
            s->state = SLOT_BUSY;
            s->job = job;
            s->async = async;
            pool.idle--;
            pthread_cond_signal(&s->wake);
            return true;
        }
    }
    return start_worker(job, async) != NULL;
}

void par_run(size_t ntasks, unsigned threads, par_task_fn fn, void *user) {
    if (threads > PAR_MAX_THREADS) threads = PAR_MAX_THREADS;
    size_t want = threads > 1 && ntasks > 1 ? (ntasks - 1 < threads - 1 ? ntasks - 1 : threads - 1) : 0;
    par_job job = {fn, user, ntasks, 0, 0};
    atomic_init(&job.next, 0);
    if (want) {
        pthread_once(&pool_once, pool_init);
        pthread_mutex_lock(&pool.lock);
        while (job.pending < want && hand_out(&job, NULL))
            job.pending++;
        pthread_mutex_unlock(&pool.lock);
    }
    run_tasks(&job);
    if (want) {
        pthread_mutex_lock(&pool.lock);
        while (job.pending)
            pthread_cond_wait(&pool.done, &pool.lock);
        pthread_mutex_unlock(&pool.lock);
    }
}

bool par_start(par_async *a, par_task_fn fn, void *user) {
    a->fn = fn;
    a->user = user;
    a->done = false;
    pthread_once(&pool_once, pool_init);
    pthread_mutex_lock(&pool.lock);
    a->started = hand_out(NULL, a);
    pthread_mutex_unlock(&pool.lock);
    return a->started;
}

void par_wait(par_async *a) {
    if (!a->started) return;
    pthread_mutex_lock(&pool.lock);
    while (!a->done)
        pthread_cond_wait(&pool.done, &pool.lock);
    pthread_mutex_unlock(&pool.lock);
    a->started = false;
}

void par_shutdown(void) {
    pthread_t leaving[PAR_MAX_THREADS];
    unsigned idx[PAR_MAX_THREADS], n = 0;
    pthread_mutex_lock(&pool.lock);
    for (unsigned i = 0; i < PAR_MAX_THREADS; i++) {
        par_slot *s = &pool.slot[i];
        if (s->state != SLOT_IDLE) continue;
        s->state = SLOT_LEAVING;
        pool.idle--;
        pthread_cond_signal(&s->wake);
        leaving[n] = s->thread;
        idx[n++] = i;
    }
    pthread_mutex_unlock(&pool.lock);
    for (unsigned k = 0; k < n; k++)
        pthread_join(leaving[k], NULL);
    pthread_mutex_lock(&pool.lock);
    for (unsigned k = 0; k < n; k++) {
        par_slot *s = &pool.slot[idx[k]];
        pthread_cond_destroy(&s->wake);
        s->state = SLOT_FREE;
        pool.alive--;
    }
    pthread_mutex_unlock(&pool.lock);
}

void par_set_thread_limit(unsigned max_alive) {
    pthread_mutex_lock(&pool.lock);
    pool.limit = max_alive;
    pthread_mutex_unlock(&pool.lock);
}

par_stats par_get_stats(void) {
    pthread_mutex_lock(&pool.lock);
    par_stats st = {pool.alive, pool.idle, pool.started};
    pthread_mutex_unlock(&pool.lock);
    return st;
}
