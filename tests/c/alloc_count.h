/* tests/c/alloc_count.h — count the program's heap allocations (libedl,
 * plugins, SUNDIALS, KLU: everything in the process) by defining malloc and
 * its relatives over glibc's __libc_* entries.  Include it in exactly one
 * file of a program; set alloc_armed around the code to watch and read
 * alloc_count.  Under AddressSanitizer (which owns malloc) ALLOC_COUNTING is
 * 0 and nothing is defined.  Used by tests/c/test_sim_fixed_refresh.c and
 * bench/bench_run.c. */
#ifndef EDL_ALLOC_COUNT_H
#define EDL_ALLOC_COUNT_H
#include <stddef.h>

#if defined(__SANITIZE_ADDRESS__)
#define ALLOC_COUNTING 0
#else
#define ALLOC_COUNTING 1
extern void *__libc_malloc(size_t);
extern void *__libc_calloc(size_t, size_t);
extern void *__libc_realloc(void *, size_t);
extern void __libc_free(void *);
extern void *__libc_memalign(size_t, size_t);
static volatile int alloc_armed;
static long alloc_count;
void *malloc(size_t n) { if (alloc_armed) alloc_count++; return __libc_malloc(n); }
void *calloc(size_t a, size_t b) { if (alloc_armed) alloc_count++; return __libc_calloc(a, b); }
void *realloc(void *p, size_t n) { if (alloc_armed) alloc_count++; return __libc_realloc(p, n); }
void free(void *p) { __libc_free(p); }
int posix_memalign(void **p, size_t al, size_t n) {
    if (alloc_armed) alloc_count++;
    *p = __libc_memalign(al, n);
    return *p ? 0 : 12; /* ENOMEM */
}
void *aligned_alloc(size_t al, size_t n) { if (alloc_armed) alloc_count++; return __libc_memalign(al, n); }
void *memalign(size_t al, size_t n) { if (alloc_armed) alloc_count++; return __libc_memalign(al, n); }
#endif
#endif
