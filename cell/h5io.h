/* h5io.h -- the HDF5 helpers of the cell module's files (the output file, the
 * validation group, the study report): error messages that name the file and the object,
 * NaN refused before anything is written, creation of datasets, attributes and groups,
 * and their readers.  Private to cell/.
 *
 * Functions return 0 or a negative cellwork error (raised with a message).  The macros
 * FAIL, TRY and CLOSE are for functions with an `int rc` and a `done:` label that closes
 * what is open. */
#ifndef CELL_H5IO_H
#define CELL_H5IO_H

#include <hdf5.h>
#include <stdio.h>

#include "cw_err.h"

/* The caller's HDF5 automatic error handler, saved while a public function runs. */
typedef struct {
  H5E_auto2_t fn;
  void *data;
} cell_h5_quiet;

#define H5ERR(file, loc, name, what) cell_h5_err(__FILE__, __LINE__, (file), (loc), (name), (what))
/* The same for a reader: HDF5 failing on an object of a file being read means the file
 * is damaged -- bad input (CW_ERR_INPUT), not a fault of cellwork or of the library. */
#define H5BAD(file, loc, name, what) cell_h5_bad(__FILE__, __LINE__, (file), (loc), (name), (what))

#define FAIL(expr)                                                                 \
  do {                                                                             \
    rc = (expr);                                                                   \
    goto done;                                                                     \
  } while (0)

#define TRY(expr)                                                                  \
  do {                                                                             \
    rc = (expr);                                                                   \
    if (rc < 0) {                                                                  \
      fprintf(stderr, "cellwork:   from %s:%d: %s\n", __FILE__, __LINE__, #expr);  \
      goto done;                                                                   \
    }                                                                              \
  } while (0)

#define CLOSE(id)                                                                  \
  do {                                                                             \
    cell_h5_close(id);                                                             \
    (id) = -1;                                                                     \
  } while (0)

/* "<path of loc>/<name>" into buf; the logical name (a stage written under
 * "<name>.partial" named by its final place). */
const char *cell_h5_name(hid_t loc, const char *name, char *buf, size_t n);
const char *cell_h5_lname(hid_t loc, const char *name, char *buf, size_t n);
void cell_h5_quiet_begin(cell_h5_quiet *q);
void cell_h5_quiet_end(const cell_h5_quiet *q);
int cell_h5_err(const char *src, int line, const char *file, hid_t loc, const char *name, const char *what);
int cell_h5_bad(const char *src, int line, const char *file, hid_t loc, const char *name, const char *what);
void cell_h5_close(hid_t id);
int cell_h5_finite(const char *file, hid_t loc, const char *name, const double *v, size_t n);
size_t cell_h5_count(int rank, const hsize_t *dims);
int cell_h5_dset(const char *file, hid_t loc, const char *name, hid_t ftype, hid_t mtype, int rank, const hsize_t *dims, const void *buf);
int cell_h5_doubles(const char *file, hid_t loc, const char *name, int rank, const hsize_t *dims, const double *v);
int cell_h5_ints(const char *file, hid_t loc, const char *name, int rank, const hsize_t *dims, const int *v);
int cell_h5_u8(const char *file, hid_t loc, const char *name, hsize_t n, const unsigned char *v);
int cell_h5_attr(const char *file, hid_t loc, const char *name, hid_t ftype, hid_t mtype, hsize_t n, const void *buf);
int cell_h5_attr_int(const char *file, hid_t loc, const char *name, int v);
int cell_h5_attr_doubles(const char *file, hid_t loc, const char *name, hsize_t n, const double *v);
int cell_h5_attr_double(const char *file, hid_t loc, const char *name, double v);
int cell_h5_attr_str(const char *file, hid_t loc, const char *name, const char *s);
int cell_h5_group(const char *file, hid_t loc, const char *name, int track_order, hid_t *out);

/* An int attribute [n] (n > 0). */
int cell_h5_attr_ints(const char *file, hid_t loc, const char *name, hsize_t n, const int *v);

/* The group written under loc/partial becomes loc/name, replacing an older one: a write
 * that fails half way never leaves half a group under the final name. */
int cell_h5_replace(const char *file, hid_t loc, const char *partial, const char *name);

/* ---- readers.  Every file read is untrusted: before anything is read, its object is
 * checked against what the reader expects -- a group or a dataset; the dataspace (rank
 * and extent; an attribute's number of values); the type (its class, an integer or a
 * float no wider than the reader's, every field of a compound, one string of at most
 * CELL_H5_STR_MAX bytes) -- so that no read can overrun the reader's buffer or convert
 * a value into something else.  A missing object or attribute, a mismatch, or an object
 * HDF5 cannot read is CW_ERR_INPUT, with one message naming the file, the object and
 * what was found against what was expected; only a failure of HDF5 to build a memory
 * type is CW_ERR_LIB.  Every read of an output file goes through these helpers. */

enum { CELL_H5_STR_MAX = 65536 }; /* the longest string attribute read, in bytes */

/* Does link loc/name exist? */
int cell_h5_has(hid_t loc, const char *name);
/* Open group (group = 1) or dataset loc/name into *out; another kind of object there is
 * CW_ERR_INPUT. */
int cell_h5_open(const char *file, hid_t loc, const char *name, int group, hid_t *out);
/* The shape of dataset loc/name, which must have rank `rank` (1 to 4). */
int cell_h5_dims(const char *file, hid_t loc, const char *name, int rank, hsize_t *dims);
/* Read dataset loc/name, whose shape must be dims (rank 1 to 4) and whose type must fit
 * mtype, into buf (cell_h5_count(rank, dims) elements of mtype). */
int cell_h5_read(const char *file, hid_t loc, const char *name, hid_t mtype, int rank,
                 const hsize_t *dims, void *buf);
/* Read numeric attribute loc.name holding exactly n values -- n = 1: a scalar (or [1]),
 * else [n] -- of mtype's class (integer or float) and fitting it, into buf[n]; one int,
 * one double. */
int cell_h5_read_attr(const char *file, hid_t loc, const char *name, hid_t mtype, size_t n,
                      void *buf);
int cell_h5_read_int(const char *file, hid_t loc, const char *name, int *v);
int cell_h5_read_double(const char *file, hid_t loc, const char *name, double *v);
/* Read string attribute loc.name -- one string (a scalar or [1]), variable or fixed
 * length, at most CELL_H5_STR_MAX bytes -- into *out (malloc'd; NULL on error). */
int cell_h5_read_str(const char *file, hid_t loc, const char *name, char **out);
/* The names of the links of group loc, by name (malloc'd; cell_h5_names_free). */
int cell_h5_links(const char *file, hid_t loc, char ***out, int *n);
void cell_h5_names_free(char **v, int n);

#endif
