/* h5io.c -- HDF5 helpers of the cell module's files (see h5io.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "h5io.h"

/* The caller's HDF5 automatic error handler, saved while a public function runs. */

void cell_h5_quiet_begin(cell_h5_quiet *q)
{
  q->fn = NULL;
  q->data = NULL;
  H5Eget_auto2(H5E_DEFAULT, &q->fn, &q->data);
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
}

void cell_h5_quiet_end(const cell_h5_quiet *q) { H5Eset_auto2(H5E_DEFAULT, q->fn, q->data); }

/* "<path of loc>/<name>" into buf (name may be NULL: the path of loc). */
const char *cell_h5_name(hid_t loc, const char *name, char *buf, size_t n)
{
  char lp[512] = "";
  if (loc >= 0 && H5Iget_name(loc, lp, sizeof(lp)) < 0) lp[0] = '\0';
  if (!name || !*name) snprintf(buf, n, "%s", lp[0] ? lp : "/");
  else if (!lp[0] || strcmp(lp, "/") == 0) snprintf(buf, n, "/%s", name);
  else snprintf(buf, n, "%s/%s", lp, name);
  return buf;
}

/* The logical name of loc/name for messages about values: a stage being written lives
 * in "<name>.partial" until it is complete; the message names its final place. */
const char *cell_h5_lname(hid_t loc, const char *name, char *buf, size_t n)
{
  cell_h5_name(loc, name, buf, n);
  char *p = strstr(buf, ".partial");
  if (p) memmove(p, p + 8, strlen(p + 8) + 1);
  return buf;
}

/* Raise CW_ERR_LIB: "<file>: HDF5 could not <what> <object>". */
int cell_h5_err(const char *src, int line, const char *file, hid_t loc, const char *name,
                 const char *what)
{
  char b[640];
  return cw_error_raise(CW_ERR_LIB, src, line, "%s: HDF5 could not %s %s", file, what,
                        cell_h5_name(loc, name, b, sizeof(b)));
}

/* Inside functions with `int rc` and a `done:` label that closes what is open. */

/* Close any HDF5 identifier (negative: nothing) and mark it closed. */
void cell_h5_close(hid_t id)
{
  if (id < 0) return;
  switch (H5Iget_type(id)) {
  case H5I_FILE: H5Fclose(id); break;
  case H5I_GROUP: H5Gclose(id); break;
  case H5I_DATASET: H5Dclose(id); break;
  case H5I_DATASPACE: H5Sclose(id); break;
  case H5I_DATATYPE: H5Tclose(id); break;
  case H5I_ATTR: H5Aclose(id); break;
  case H5I_GENPROP_LST: H5Pclose(id); break;
  default: break;
  }
}

/* ---- low-level writers ------------------------------------------------------------ */

/* Refuse NaN and Inf: CW_ERR_INTERNAL naming the dataset and the first bad index. */
int cell_h5_finite(const char *file, hid_t loc, const char *name, const double *v,
                        size_t n)
{
  for (size_t i = 0; i < n; i++) {
    if (!isfinite(v[i])) {
      char b[640];
      return CW_ERROR(CW_ERR_INTERNAL,
                      "%s: %s[%zu] = %g: NaN or Inf never reaches the output file", file,
                      cell_h5_lname(loc, name, b, sizeof(b)), i, v[i]);
    }
  }
  return 0;
}

size_t cell_h5_count(int rank, const hsize_t *dims)
{
  size_t n = 1;
  for (int i = 0; i < rank; i++) n *= (size_t)dims[i];
  return n;
}

/* Create dataset loc/name (file type ftype, shape dims) and write buf (memory type
 * mtype) into it; an empty dataset is created and not written. */
int cell_h5_dset(const char *file, hid_t loc, const char *name, hid_t ftype, hid_t mtype,
                   int rank, const hsize_t *dims, const void *buf)
{
  int rc = 0;
  hid_t sp = -1, d = -1;
  if ((sp = H5Screate_simple(rank, dims, NULL)) < 0)
    FAIL(H5ERR(file, loc, name, "create the dataspace of"));
  if ((d = H5Dcreate2(loc, name, ftype, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT)) < 0)
    FAIL(H5ERR(file, loc, name, "create dataset"));
  if (cell_h5_count(rank, dims) > 0 && H5Dwrite(d, mtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0)
    FAIL(H5ERR(file, loc, name, "write dataset"));
done:
  CLOSE(d);
  CLOSE(sp);
  return rc;
}

int cell_h5_doubles(const char *file, hid_t loc, const char *name, int rank,
                      const hsize_t *dims, const double *v)
{
  int rc = cell_h5_finite(file, loc, name, v, cell_h5_count(rank, dims));
  if (rc < 0) return rc;
  return cell_h5_dset(file, loc, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, rank, dims, v);
}

int cell_h5_ints(const char *file, hid_t loc, const char *name, int rank,
                   const hsize_t *dims, const int *v)
{
  return cell_h5_dset(file, loc, name, H5T_STD_I32LE, H5T_NATIVE_INT, rank, dims, v);
}

int cell_h5_u8(const char *file, hid_t loc, const char *name, hsize_t n,
                 const unsigned char *v)
{
  return cell_h5_dset(file, loc, name, H5T_STD_U8LE, H5T_NATIVE_UCHAR, 1, &n, v);
}

/* Attribute loc.name: scalar when n == 0, else [n]. */
int cell_h5_attr(const char *file, hid_t loc, const char *name, hid_t ftype, hid_t mtype,
                   hsize_t n, const void *buf)
{
  int rc = 0;
  hid_t sp = -1, a = -1;
  sp = n ? H5Screate_simple(1, &n, NULL) : H5Screate(H5S_SCALAR);
  if (sp < 0) FAIL(H5ERR(file, loc, name, "create the dataspace of attribute"));
  if ((a = H5Acreate2(loc, name, ftype, sp, H5P_DEFAULT, H5P_DEFAULT)) < 0)
    FAIL(H5ERR(file, loc, name, "create attribute"));
  if (H5Awrite(a, mtype, buf) < 0) FAIL(H5ERR(file, loc, name, "write attribute"));
done:
  CLOSE(a);
  CLOSE(sp);
  return rc;
}

int cell_h5_attr_int(const char *file, hid_t loc, const char *name, int v)
{
  return cell_h5_attr(file, loc, name, H5T_STD_I32LE, H5T_NATIVE_INT, 0, &v);
}

int cell_h5_attr_doubles(const char *file, hid_t loc, const char *name, hsize_t n,
                        const double *v)
{
  for (size_t i = 0; i < (n ? (size_t)n : 1); i++) {
    if (!isfinite(v[i])) {
      char b[640];
      return CW_ERROR(CW_ERR_INTERNAL,
                      "%s: %s.%s[%zu] = %g: NaN or Inf never reaches the output file", file,
                      cell_h5_lname(loc, NULL, b, sizeof(b)), name, i, v[i]);
    }
  }
  return cell_h5_attr(file, loc, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, n, v);
}

int cell_h5_attr_double(const char *file, hid_t loc, const char *name, double v)
{
  return cell_h5_attr_doubles(file, loc, name, 0, &v);
}

/* A variable-length UTF-8 string attribute. */
int cell_h5_attr_str(const char *file, hid_t loc, const char *name, const char *s)
{
  hid_t t = H5Tcopy(H5T_C_S1);
  if (t < 0 || H5Tset_size(t, H5T_VARIABLE) < 0 || H5Tset_cset(t, H5T_CSET_UTF8) < 0) {
    cell_h5_close(t);
    return H5ERR(file, loc, name, "make the string type of attribute");
  }
  const char *p = s ? s : "";
  int rc = cell_h5_attr(file, loc, name, t, t, 0, &p);
  H5Tclose(t);
  return rc;
}

/* Create group loc/name; track_order: remember the creation order of its attributes. */
int cell_h5_group(const char *file, hid_t loc, const char *name, int track_order,
                   hid_t *out)
{
  hid_t pl = H5P_DEFAULT;
  if (track_order) {
    pl = H5Pcreate(H5P_GROUP_CREATE);
    if (pl < 0 ||
        H5Pset_attr_creation_order(pl, H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED) < 0) {
      cell_h5_close(pl);
      return H5ERR(file, loc, name, "make the creation properties of group");
    }
  }
  *out = H5Gcreate2(loc, name, H5P_DEFAULT, pl, H5P_DEFAULT);
  if (track_order) H5Pclose(pl);
  if (*out < 0) return H5ERR(file, loc, name, "create group");
  return 0;
}


int cell_h5_attr_ints(const char *file, hid_t loc, const char *name, hsize_t n, const int *v)
{
  return cell_h5_attr(file, loc, name, H5T_STD_I32LE, H5T_NATIVE_INT, n, v);
}

int cell_h5_replace(const char *file, hid_t loc, const char *partial, const char *name)
{
  if (H5Lexists(loc, name, H5P_DEFAULT) > 0 && H5Ldelete(loc, name, H5P_DEFAULT) < 0)
    return H5ERR(file, loc, name, "replace group");
  if (H5Lmove(loc, partial, loc, name, H5P_DEFAULT, H5P_DEFAULT) < 0)
    return H5ERR(file, loc, partial, "rename group");
  return 0;
}

/* ---- readers ---------------------------------------------------------------------- */

int cell_h5_has(hid_t loc, const char *name) { return H5Lexists(loc, name, H5P_DEFAULT) > 0; }

/* Open group or dataset loc/name; a missing one is CW_ERR_INPUT "<file>: no <what> X". */
int cell_h5_open(const char *file, hid_t loc, const char *name, int group, hid_t *out)
{
  char b[640];
  *out = -1;
  if (!cell_h5_has(loc, name))
    return CW_ERROR(CW_ERR_INPUT, "%s: no %s %s", file, group ? "group" : "dataset",
                    cell_h5_name(loc, name, b, sizeof(b)));
  *out = group ? H5Gopen2(loc, name, H5P_DEFAULT) : H5Dopen2(loc, name, H5P_DEFAULT);
  if (*out < 0) return H5ERR(file, loc, name, group ? "open group" : "open dataset");
  return 0;
}

/* The shape of dataset loc/name, which must have rank `rank`. */
int cell_h5_dims(const char *file, hid_t loc, const char *name, int rank, hsize_t *dims)
{
  int rc = 0;
  hid_t d = -1, sp = -1;
  char b[640];
  TRY(cell_h5_open(file, loc, name, 0, &d));
  if ((sp = H5Dget_space(d)) < 0) FAIL(H5ERR(file, loc, name, "get the dataspace of"));
  int r = H5Sget_simple_extent_ndims(sp);
  if (r != rank)
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: %s has rank %d, expected %d", file,
                  cell_h5_name(loc, name, b, sizeof(b)), r, rank));
  if (H5Sget_simple_extent_dims(sp, dims, NULL) < 0)
    FAIL(H5ERR(file, loc, name, "get the shape of"));
done:
  CLOSE(sp);
  CLOSE(d);
  return rc;
}

/* Read dataset loc/name, whose shape must be dims (rank `rank`), into buf. */
int cell_h5_read(const char *file, hid_t loc, const char *name, hid_t mtype, int rank,
                   const hsize_t *dims, void *buf)
{
  int rc = 0;
  hid_t d = -1;
  hsize_t got[4] = {0, 0, 0, 0};
  char b[640];
  TRY(cell_h5_dims(file, loc, name, rank, got));
  for (int i = 0; i < rank; i++)
    if (got[i] != dims[i])
      FAIL(CW_ERROR(CW_ERR_INPUT, "%s: %s has %llu entries along dimension %d, expected %llu",
                    file, cell_h5_name(loc, name, b, sizeof(b)), (unsigned long long)got[i], i,
                    (unsigned long long)dims[i]));
  TRY(cell_h5_open(file, loc, name, 0, &d));
  if (cell_h5_count(rank, dims) > 0 && H5Dread(d, mtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0)
    FAIL(H5ERR(file, loc, name, "read dataset"));
done:
  CLOSE(d);
  return rc;
}

/* Read numeric attribute loc.name (n values, converted to mtype). */
int cell_h5_read_attr(const char *file, hid_t loc, const char *name, hid_t mtype, size_t n,
                   void *buf)
{
  int rc = 0;
  hid_t a = -1, sp = -1;
  char b[640];
  if (H5Aexists(loc, name) <= 0)
    return CW_ERROR(CW_ERR_INPUT, "%s: %s has no attribute %s", file,
                    cell_h5_name(loc, NULL, b, sizeof(b)), name);
  if ((a = H5Aopen(loc, name, H5P_DEFAULT)) < 0) FAIL(H5ERR(file, loc, name, "open attribute"));
  if ((sp = H5Aget_space(a)) < 0) FAIL(H5ERR(file, loc, name, "get the dataspace of"));
  hssize_t np = H5Sget_simple_extent_npoints(sp);
  if (np != (hssize_t)n)
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: attribute %s of %s has %lld values, expected %zu", file,
                  name, cell_h5_name(loc, NULL, b, sizeof(b)), (long long)np, n));
  if (H5Aread(a, mtype, buf) < 0) FAIL(H5ERR(file, loc, name, "read attribute"));
done:
  CLOSE(sp);
  CLOSE(a);
  return rc;
}

int cell_h5_read_int(const char *file, hid_t loc, const char *name, int *v)
{
  return cell_h5_read_attr(file, loc, name, H5T_NATIVE_INT, 1, v);
}

int cell_h5_read_double(const char *file, hid_t loc, const char *name, double *v)
{
  return cell_h5_read_attr(file, loc, name, H5T_NATIVE_DOUBLE, 1, v);
}

/* Read the string attribute loc.name (variable or fixed length) into *out (malloc'd). */
int cell_h5_read_str(const char *file, hid_t loc, const char *name, char **out)
{
  int rc = 0;
  hid_t a = -1, t = -1, mt = -1;
  char b[640];
  *out = NULL;
  if (H5Aexists(loc, name) <= 0)
    return CW_ERROR(CW_ERR_INPUT, "%s: %s has no attribute %s", file,
                    cell_h5_name(loc, NULL, b, sizeof(b)), name);
  if ((a = H5Aopen(loc, name, H5P_DEFAULT)) < 0) FAIL(H5ERR(file, loc, name, "open attribute"));
  if ((t = H5Aget_type(a)) < 0) FAIL(H5ERR(file, loc, name, "get the type of attribute"));
  if (H5Tget_class(t) != H5T_STRING)
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: attribute %s of %s is not a string", file, name,
                  cell_h5_name(loc, NULL, b, sizeof(b))));
  if ((mt = H5Tcopy(H5T_C_S1)) < 0 || H5Tset_cset(mt, H5Tget_cset(t)) < 0)
    FAIL(H5ERR(file, loc, name, "make a string type for attribute"));
  if (H5Tis_variable_str(t) > 0) {
    char *p = NULL;
    if (H5Tset_size(mt, H5T_VARIABLE) < 0 || H5Aread(a, mt, &p) < 0)
      FAIL(H5ERR(file, loc, name, "read string attribute"));
    *out = strdup(p ? p : "");
    H5free_memory(p);
  } else {
    size_t n = H5Tget_size(t);
    char *p = calloc(n + 2, 1);
    if (!p) FAIL(CW_ERROR(CW_ERR_MEM, "out of memory (%zu bytes)", n + 2));
    if (H5Tset_size(mt, n + 1) < 0 || H5Tset_strpad(mt, H5T_STR_NULLTERM) < 0 ||
        H5Aread(a, mt, p) < 0) {
      free(p);
      FAIL(H5ERR(file, loc, name, "read string attribute"));
    }
    *out = p;
  }
  if (!*out) FAIL(CW_ERROR(CW_ERR_MEM, "out of memory (attribute %s)", name));
done:
  CLOSE(mt);
  CLOSE(t);
  CLOSE(a);
  return rc;
}

/* The names of the links of group loc (by name), malloc'd; free with cell_h5_names_free. */
int cell_h5_links(const char *file, hid_t loc, char ***out, int *n)
{
  H5G_info_t gi;
  *out = NULL;
  *n = 0;
  if (H5Gget_info(loc, &gi) < 0) return H5ERR(file, loc, NULL, "list the links of");
  char **v = calloc(gi.nlinks + 1, sizeof(*v));
  if (!v) return CW_ERROR(CW_ERR_MEM, "out of memory (%llu links)", (unsigned long long)gi.nlinks);
  for (hsize_t i = 0; i < gi.nlinks; i++) {
    char nm[256];
    ssize_t len = H5Lget_name_by_idx(loc, ".", H5_INDEX_NAME, H5_ITER_INC, i, nm, sizeof(nm),
                                     H5P_DEFAULT);
    if (len < 0 || (size_t)len >= sizeof(nm) || !(v[*n] = strdup(nm))) {
      for (int k = 0; k < *n; k++) free(v[k]);
      free(v);
      *n = 0;
      return len < 0 ? H5ERR(file, loc, NULL, "list the links of")
                     : CW_ERROR(CW_ERR_INPUT, "%s: a link name is too long", file);
    }
    (*n)++;
  }
  *out = v;
  return 0;
}

void cell_h5_names_free(char **v, int n)
{
  for (int i = 0; i < n; i++) free(v[i]);
  free(v);
}
