/* wrap.c -- allocation-failure injection (issue 13; `make allocfail`), CHOLMOD's Tcov
 * habit: the program is linked with -Wl,--wrap=malloc,... so that every allocation of
 * cellwork's own code (not of HDF5, gmsh or SuiteSparse, which are shared libraries)
 * goes through these counters.  CW_FAIL_ALLOC=k makes the k-th allocation fail (NULL,
 * errno ENOMEM), and every one after it too when CW_FAIL_ALLOC_ALL is set; with
 * CW_ALLOC_COUNT=FILE the number of allocations is written to FILE at exit. */
#define _GNU_SOURCE
#include <errno.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void *__real_malloc(size_t n);
void *__real_calloc(size_t m, size_t n);
void *__real_realloc(void *p, size_t n);
char *__real_strdup(const char *s);
void *__wrap_malloc(size_t n);
void *__wrap_calloc(size_t m, size_t n);
void *__wrap_realloc(void *p, size_t n);
char *__wrap_strdup(const char *s);

static atomic_long count;
static long fail_at = -1;
static int fail_all, ready;

static void report(void)
{
  const char *f = getenv("CW_ALLOC_COUNT");
  FILE *o = f ? fopen(f, "w") : NULL;
  if (o) fprintf(o, "%ld\n", (long)atomic_load(&count)), fclose(o);
}

static int fail_now(void)
{
  if (!ready) {
    ready = 1;
    const char *k = getenv("CW_FAIL_ALLOC");
    fail_at = k ? atol(k) : -1;
    fail_all = getenv("CW_FAIL_ALLOC_ALL") != NULL;
    atexit(report);
  }
  long c = atomic_fetch_add(&count, 1) + 1;
  if (fail_at > 0 && (c == fail_at || (fail_all && c > fail_at))) {
    errno = ENOMEM;
    return 1;
  }
  return 0;
}

void *__wrap_malloc(size_t n) { return fail_now() ? NULL : __real_malloc(n); }
void *__wrap_calloc(size_t m, size_t n) { return fail_now() ? NULL : __real_calloc(m, n); }
void *__wrap_realloc(void *p, size_t n) { return fail_now() ? NULL : __real_realloc(p, n); }
char *__wrap_strdup(const char *s) { return fail_now() ? NULL : __real_strdup(s); }
