/* latency.c - the server's loop asks for a short time slice (sched_setattr's sched_runtime under
 * SCHED_OTHER), so that a request from the page is read when it comes, not when a CPU-bound
 * thread sharing the core (the browser's software rasteriser, on a machine with no GPU) has
 * used up its slice (docs/mover.md, "Input latency", tenth session). */
#define _DEFAULT_SOURCE /* syscall */
#include "latency.h"

#include <string.h>

#if defined(__linux__)
#include <sched.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

#if defined(__linux__) && defined(SYS_sched_setattr) && defined(SYS_sched_getattr)
/* The kernel's struct sched_attr (include/uapi/linux/sched/types.h), version 1; written here
 * because glibc's <sched.h> and the kernel's header both define struct sched_param. */
typedef struct {
    uint32_t size;
    uint32_t policy;
    uint64_t flags;
    int32_t nice;
    uint32_t priority;
    uint64_t runtime;
    uint64_t deadline;
    uint64_t period;
    uint32_t util_min;
    uint32_t util_max;
} kernel_sched_attr;

static bool get_attr(kernel_sched_attr *a) {
    memset(a, 0, sizeof *a);
    return syscall(SYS_sched_getattr, 0, a, (unsigned)sizeof *a, 0u) == 0;
}

bool mover_short_slice(uint64_t ns) {
    kernel_sched_attr a;
    if (!get_attr(&a) || a.policy != SCHED_OTHER) return false; /* a real-time loop keeps its own */
    kernel_sched_attr want;
    memset(&want, 0, sizeof want);
    want.size = (uint32_t)sizeof want;
    want.policy = SCHED_OTHER;
    want.nice = a.nice;
    want.runtime = ns;
    if (syscall(SYS_sched_setattr, 0, &want, 0u) != 0) return false;
    return mover_thread_slice() == ns;
}

uint64_t mover_thread_slice(void) {
    kernel_sched_attr a;
    return get_attr(&a) ? a.runtime : 0;
}
#else
bool mover_short_slice(uint64_t ns) {
    (void)ns;
    return false;
}

uint64_t mover_thread_slice(void) { return 0; }
#endif
