/* alloc.c - the allocator hook that every library allocates through. */
#define _DEFAULT_SOURCE /* madvise's MADV_HUGEPAGE, which the strict POSIX mode we build in hides */
#include "alloc.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "npsoff/npsoff.h"

#if defined(__linux__)
#include <sys/mman.h>
#endif

static void *libc_malloc(size_t size, void *user) {
    (void)user;
    return malloc(size);
}
static void *libc_realloc(void *p, size_t size, void *user) {
    (void)user;
    return realloc(p, size);
}
static void libc_free(void *p, void *user) {
    (void)user;
    free(p);
}

static const npsoff_allocator libc_allocator = {libc_malloc, libc_realloc, libc_free, NULL};
static npsoff_allocator current = {libc_malloc, libc_realloc, libc_free, NULL};

void npsoff_set_allocator(const npsoff_allocator *allocator) {
    current = allocator ? *allocator : libc_allocator;
}

void *common_malloc(size_t size) { return current.malloc_fn(size ? size : 1, current.user); }

void *common_realloc(void *ptr, size_t size) {
    return current.realloc_fn(ptr, size ? size : 1, current.user);
}

void common_free(void *ptr) {
    if (ptr) current.free_fn(ptr, current.user);
}

void *common_calloc(size_t n, size_t size) {
    if (size != 0 && n > SIZE_MAX / size) return NULL;
    void *p = common_malloc(common_huge_size(n * size));
    if (p) {
        common_advise_huge(p, n * size); /* before the clearing faults the pages in */
        memset(p, 0, n * size);
    }
    return p;
}

/* A large block asked of malloc in a size that makes its mapping a whole number of huge pages:
 * glibc maps a large request with 16 bytes of header, to a page boundary, and Linux places
 * a mapping of a whole number of 2 MB at a 2 MB boundary, so every page of the block can be
 * huge.  Any other size leaves up to 2 MB at each end in 4 kB pages, which this machine's
 * kernel fills at a few ms per MB.  Sizes below 4 MB are left as they are. */
size_t common_huge_size(size_t size) {
    const size_t huge = (size_t)2 << 20, header = 32;
    if (size < 2 * huge || size > SIZE_MAX - 2 * huge) return size;
    return ((size + header + huge - 1) & ~(huge - 1)) - header;
}

/* The pages wholly inside [p, p + size) of a block about to be freed go back to the kernel now,
 * so the memory a copy of the block is growing into can take them: the block's peak and the
 * copy's do not add up.  Only for the C library's allocator, whose blocks are private
 * anonymous memory; another allocator's blocks are left alone. */
void common_release_pages(void *p, size_t size) {
#if defined(__linux__) && defined(MADV_DONTNEED)
    if (current.malloc_fn != libc_malloc) return;
    const uintptr_t page = 4096;
    uintptr_t start = ((uintptr_t)p + page - 1) & ~(page - 1);
    uintptr_t end = ((uintptr_t)p + size) & ~(page - 1);
    if (end > start) (void)madvise((void *)start, end - start, MADV_DONTNEED);
#else
    (void)p;
    (void)size;
#endif
}

/* Page faults were a third of lint's time on a 130 MB file on a virtual machine: the kernel
 * clears and maps every fresh 4 kB page.  Huge pages cut that 512-fold where granted. */
void common_advise_huge(void *p, size_t size) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    const uintptr_t huge = (uintptr_t)2 << 20;
    if (size < 2 * huge) return;
    uintptr_t start = ((uintptr_t)p + huge - 1) & ~(huge - 1);
    uintptr_t end = ((uintptr_t)p + size) & ~(huge - 1);
    if (end > start) (void)madvise((void *)start, end - start, MADV_HUGEPAGE);
#else
    (void)p;
    (void)size;
#endif
}

int common_grow(void **buf, size_t *cap, size_t need, size_t size) {
    if (need <= *cap) return 0;
    size_t ncap = *cap ? *cap : 16;
    while (ncap < need) {
        if (ncap > SIZE_MAX / 2) return -1;
        ncap *= 2;
    }
    if (size != 0 && ncap > SIZE_MAX / size) return -1;
    if (size != 0) ncap = common_huge_size(ncap * size) / size; /* never fewer: it only rounds up */
    void *p = common_realloc(*buf, ncap * size);
    if (!p) return -1;
    common_advise_huge(p, ncap * size);
    *buf = p;
    *cap = ncap;
    return 0;
}
