/* cw_err.h -- the one error convention of cellwork (shared by cell/, bc/, material/).
 *
 * Every fallible function returns int: 0 success, negative a fatal error, positive an
 * outcome the caller must act on (for example a diverged Newton iteration: the stepping
 * driver cuts the step).  A fatal error is raised once, where it happens, with CW_ERROR,
 * which prints file, line and message to stderr; every caller propagates it with CW_CALL,
 * which adds one traceback line.  There is no global error state (PETSc's PetscCall /
 * PetscCheck, without the global stack). */
#ifndef CW_ERR_H
#define CW_ERR_H

#include <stdarg.h>
#include <stdio.h>

enum {
  CW_OK = 0,
  CW_ERR_INPUT = -2,    /* bad scene or command line: exit status 2 */
  CW_ERR_MEM = -3,      /* allocation failed */
  CW_ERR_IO = -4,       /* file could not be read or written */
  CW_ERR_LIB = -5,      /* a library (gmsh, HDF5, SuiteSparse, GSL) reported failure */
  CW_ERR_INTERNAL = -6, /* an invariant of cellwork itself was violated: a bug */
  CW_ERR_STOP = -7      /* a run stopped (no convergence at minimum step, signal) */
};

/* Print "cellwork: error: <file>:<line>: <message>" and return code.  A debugger can break
 * on cw_error_raise.  Not static state: the message goes straight to stderr. */
#if defined(__GNUC__)
__attribute__((format(printf, 4, 5)))
#endif
static inline int cw_error_raise(int code, const char *file, int line, const char *fmt, ...)
{
  va_list ap;
  fprintf(stderr, "cellwork: error: %s:%d: ", file, line);
  va_start(ap, fmt);
  vfprintf(stderr, fmt, ap);
  va_end(ap);
  fputc('\n', stderr);
  return code;
}

#define CW_ERROR(code, ...) cw_error_raise((code), __FILE__, __LINE__, __VA_ARGS__)

/* Propagate a fatal error (negative code); positive outcomes pass through to the caller
 * unchanged as the value of the expression so that it can test them. */
#define CW_CALL(expr)                                                              \
  do {                                                                             \
    int cw_rc_ = (expr);                                                           \
    if (cw_rc_ < 0) {                                                              \
      fprintf(stderr, "cellwork:   from %s:%d: %s\n", __FILE__, __LINE__, #expr);  \
      return cw_rc_;                                                               \
    }                                                                              \
  } while (0)

/* Check a condition; raise code with a message when it fails. */
#define CW_CHECK(cond, code, ...)                                                  \
  do {                                                                             \
    if (!(cond)) return CW_ERROR((code), __VA_ARGS__);                             \
  } while (0)

/* Allocate n objects of *p, zeroed; raise CW_ERR_MEM on failure. */
#define CW_CALLOC(p, n)                                                            \
  do {                                                                             \
    size_t cw_n_ = (size_t)(n);                                                    \
    (p) = calloc(cw_n_ ? cw_n_ : 1, sizeof(*(p)));                                 \
    if (!(p)) return CW_ERROR(CW_ERR_MEM, "out of memory (%zu x %zu bytes)",       \
                              cw_n_, sizeof(*(p)));                                \
  } while (0)

#endif
