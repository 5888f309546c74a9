/* h5io.c -- HDF5 helpers of the cell module's files (see h5io.h). */
#include <limits.h>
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

/* Raise CW_ERR_INPUT: "<file>: HDF5 could not <what> <object>: the file is damaged". */
int cell_h5_bad(const char *src, int line, const char *file, hid_t loc, const char *name,
                const char *what)
{
  char b[640];
  return cw_error_raise(CW_ERR_INPUT, src, line, "%s: HDF5 could not %s %s: the file is damaged",
                        file, what, cell_h5_name(loc, name, b, sizeof(b)));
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

/* Open group or dataset loc/name; a missing one is CW_ERR_INPUT "<file>: no <what> X",
 * and so is an object of the other kind (a dataset where a group is expected would make
 * every later call on it fail as if HDF5 were broken). */
int cell_h5_open(const char *file, hid_t loc, const char *name, int group, hid_t *out)
{
  char b[640];
  const char *what = group ? "group" : "dataset";
  *out = -1;
  if (!cell_h5_has(loc, name))
    return CW_ERROR(CW_ERR_INPUT, "%s: no %s %s", file, what, cell_h5_name(loc, name, b, sizeof(b)));
  hid_t o = H5Oopen(loc, name, H5P_DEFAULT);
  if (o < 0) return H5BAD(file, loc, name, group ? "open group" : "open dataset");
  if (H5Iget_type(o) != (group ? H5I_GROUP : H5I_DATASET)) {
    H5Oclose(o);
    return CW_ERROR(CW_ERR_INPUT, "%s: %s is not a %s", file, cell_h5_name(loc, name, b, sizeof(b)),
                    what);
  }
  *out = o;
  return 0;
}

/* A type class in words, for messages. */
static const char *class_words(H5T_class_t c)
{
  switch (c) {
  case H5T_INTEGER: return "an integer";
  case H5T_FLOAT: return "a floating-point number";
  case H5T_STRING: return "a string";
  case H5T_COMPOUND: return "a compound";
  case H5T_ARRAY: return "an array";
  case H5T_ENUM: return "an enumeration";
  case H5T_VLEN: return "a variable-length sequence";
  case H5T_BITFIELD: return "a bit field";
  case H5T_OPAQUE: return "opaque data";
  case H5T_REFERENCE: return "a reference";
  default: return "of an unknown type";
  }
}

/* Does a value of file type ft read as memory type mt without losing its meaning?  The
 * same class (an integer is not read as a float, nor a float as an integer: the layout
 * says which is which); an integer whose range lies within mt's (HDF5 would clamp one
 * that does not, silently); a float no wider than mt; a compound holding every member of
 * mt, each
 * fitting (HDF5 matches members by name and leaves a missing one unwritten: garbage, not
 * an error); an array of mt's shape.  Strings are checked by cell_h5_read_str.  0 when
 * it fits, else 1 with the mismatch in why ("is ..., expected ..."). */
static int type_misfit(hid_t ft, hid_t mt, char *why, size_t n)
{
  H5T_class_t fc = H5Tget_class(ft), mc = H5Tget_class(mt);
  size_t fs = H5Tget_size(ft), ms = H5Tget_size(mt);
  if (fc != mc) {
    snprintf(why, n, "is %s, expected %s", class_words(fc), class_words(mc));
    return 1;
  }
  if (mc == H5T_INTEGER) {
    int fu = H5Tget_sign(ft) == H5T_SGN_NONE, mu = H5Tget_sign(mt) == H5T_SGN_NONE;
    if (fs > ms || (fu && !mu && fs == ms) || (!fu && mu)) {
      snprintf(why, n, "is a %zu-bit %s integer, expected one that fits a %zu-bit %s integer",
               8 * fs, fu ? "unsigned" : "signed", 8 * ms, mu ? "unsigned" : "signed");
      return 1;
    }
  } else if (mc == H5T_FLOAT) {
    if (fs > ms) {
      snprintf(why, n, "is a %zu-bit float, expected at most %zu bits", 8 * fs, 8 * ms);
      return 1;
    }
  } else if (mc == H5T_COMPOUND) {
    int nm = H5Tget_nmembers(mt);
    for (int i = 0; i < nm; i++) {
      char *name = H5Tget_member_name(mt, (unsigned)i), sub[256];
      int j = name ? H5Tget_member_index(ft, name) : -1, bad = 1;
      if (j < 0) {
        snprintf(why, n, "has no field %s", name ? name : "?");
      } else {
        hid_t fm = H5Tget_member_type(ft, (unsigned)j), mm = H5Tget_member_type(mt, (unsigned)i);
        bad = fm < 0 || mm < 0 || type_misfit(fm, mm, sub, sizeof(sub));
        if (bad) snprintf(why, n, "has a field %s that %s", name, fm < 0 || mm < 0 ? "cannot be read" : sub);
        cell_h5_close(fm);
        cell_h5_close(mm);
      }
      H5free_memory(name);
      if (bad) return 1;
    }
  } else if (mc == H5T_ARRAY) {
    hsize_t fd[8], md[8];
    int fr = H5Tget_array_ndims(ft), mr = H5Tget_array_ndims(mt);
    int same = fr == mr && mr > 0 && mr <= 8 && H5Tget_array_dims2(ft, fd) >= 0 &&
               H5Tget_array_dims2(mt, md) >= 0;
    for (int k = 0; same && k < mr; k++) same = fd[k] == md[k];
    if (!same) {
      snprintf(why, n, "is an array of another shape");
      return 1;
    }
    hid_t fb = H5Tget_super(ft), mb = H5Tget_super(mt);
    int bad = fb < 0 || mb < 0 || type_misfit(fb, mb, why, n);
    cell_h5_close(fb);
    cell_h5_close(mb);
    return bad;
  }
  return 0;
}

/* The shape of dataset d (loc/name), which must have rank `rank`. */
static int dset_dims(const char *file, hid_t loc, const char *name, hid_t d, int rank,
                     hsize_t *dims)
{
  int rc = 0;
  hid_t sp = -1;
  char b[640];
  if ((sp = H5Dget_space(d)) < 0) FAIL(H5BAD(file, loc, name, "get the dataspace of"));
  int r = H5Sget_simple_extent_ndims(sp);
  if (r < 0) FAIL(H5BAD(file, loc, name, "get the rank of"));
  if (r != rank)
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: %s has rank %d, expected %d", file,
                  cell_h5_name(loc, name, b, sizeof(b)), r, rank));
  if (H5Sget_simple_extent_dims(sp, dims, NULL) < 0)
    FAIL(H5BAD(file, loc, name, "get the shape of"));
  /* readers size their buffers and loops with ints: no cellwork file comes near */
  unsigned long long total = 1;
  for (int i = 0; i < rank; i++) {
    total = dims[i] <= INT_MAX ? total * dims[i] : (unsigned long long)INT_MAX + 1;
    if (total > INT_MAX)
      FAIL(CW_ERROR(CW_ERR_INPUT, "%s: %s has more than %d entries, more than any cellwork "
                    "file holds", file, cell_h5_name(loc, name, b, sizeof(b)), INT_MAX));
  }
done:
  CLOSE(sp);
  return rc;
}

/* The shape of dataset loc/name, which must have rank `rank`. */
int cell_h5_dims(const char *file, hid_t loc, const char *name, int rank, hsize_t *dims)
{
  int rc = 0;
  hid_t d = -1;
  CW_CHECK(rank >= 1 && rank <= 4, CW_ERR_INTERNAL, "cell_h5_dims: rank %d", rank);
  TRY(cell_h5_open(file, loc, name, 0, &d));
  TRY(dset_dims(file, loc, name, d, rank, dims));
done:
  CLOSE(d);
  return rc;
}

/* Read dataset loc/name, whose shape must be dims (rank `rank`) and whose type must fit
 * mtype, into buf. */
int cell_h5_read(const char *file, hid_t loc, const char *name, hid_t mtype, int rank,
                   const hsize_t *dims, void *buf)
{
  int rc = 0;
  hid_t d = -1, ft = -1;
  hsize_t got[4] = {0, 0, 0, 0};
  char b[640], why[320];
  CW_CHECK(rank >= 1 && rank <= 4, CW_ERR_INTERNAL, "cell_h5_read: rank %d", rank);
  TRY(cell_h5_open(file, loc, name, 0, &d));
  TRY(dset_dims(file, loc, name, d, rank, got));
  for (int i = 0; i < rank; i++)
    if (got[i] != dims[i])
      FAIL(CW_ERROR(CW_ERR_INPUT, "%s: %s has %llu entries along dimension %d, expected %llu",
                    file, cell_h5_name(loc, name, b, sizeof(b)), (unsigned long long)got[i], i,
                    (unsigned long long)dims[i]));
  if ((ft = H5Dget_type(d)) < 0) FAIL(H5BAD(file, loc, name, "get the type of"));
  if (type_misfit(ft, mtype, why, sizeof(why)))
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: dataset %s %s", file, cell_h5_name(loc, name, b, sizeof(b)),
                  why));
  if (cell_h5_count(rank, dims) > 0 && H5Dread(d, mtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0)
    FAIL(H5BAD(file, loc, name, "read dataset"));
done:
  CLOSE(ft);
  CLOSE(d);
  return rc;
}

/* Open attribute loc.name holding n values: one value is a scalar, as cellwork writes
 * it, or [1]; more are [n].  *a, and its file type in *t; both -1 on error. */
static int attr_open(const char *file, hid_t loc, const char *name, size_t n, hid_t *a,
                     hid_t *t)
{
  int rc = 0;
  hid_t sp = -1;
  char b[640];
  *a = *t = -1;
  if (H5Aexists(loc, name) <= 0)
    return CW_ERROR(CW_ERR_INPUT, "%s: %s has no attribute %s", file,
                    cell_h5_name(loc, NULL, b, sizeof(b)), name);
  if ((*a = H5Aopen(loc, name, H5P_DEFAULT)) < 0) FAIL(H5BAD(file, loc, name, "open attribute"));
  if ((sp = H5Aget_space(*a)) < 0) FAIL(H5BAD(file, loc, name, "get the dataspace of attribute"));
  H5S_class_t cls = H5Sget_simple_extent_type(sp);
  hssize_t np = H5Sget_simple_extent_npoints(sp);
  int r = H5Sget_simple_extent_ndims(sp);
  if (cls == H5S_NO_CLASS || np < 0 || r < 0)
    FAIL(H5BAD(file, loc, name, "get the dataspace of attribute"));
  if (cls == H5S_NULL) np = 0; /* an empty attribute holds no value */
  if ((*t = H5Aget_type(*a)) < 0) FAIL(H5BAD(file, loc, name, "get the type of attribute"));
  if (np != (hssize_t)n)
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: attribute %s of %s has %lld %s, expected %zu", file, name,
                  cell_h5_name(loc, NULL, b, sizeof(b)), (long long)np,
                  H5Tget_class(*t) == H5T_STRING ? "strings" : "values", n));
  if (r > 1)
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: attribute %s of %s has rank %d, expected %s", file, name,
                  cell_h5_name(loc, NULL, b, sizeof(b)), r, n == 1 ? "a scalar" : "1"));
done:
  CLOSE(sp);
  if (rc < 0) {
    CLOSE(*t);
    CLOSE(*a);
  }
  return rc;
}

/* Read numeric attribute loc.name (n values of a type that fits mtype). */
int cell_h5_read_attr(const char *file, hid_t loc, const char *name, hid_t mtype, size_t n,
                   void *buf)
{
  int rc = 0;
  hid_t a = -1, t = -1;
  char b[640], why[320];
  TRY(attr_open(file, loc, name, n, &a, &t));
  if (type_misfit(t, mtype, why, sizeof(why)))
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: attribute %s of %s %s", file, name,
                  cell_h5_name(loc, NULL, b, sizeof(b)), why));
  if (H5Aread(a, mtype, buf) < 0) FAIL(H5BAD(file, loc, name, "read attribute"));
done:
  CLOSE(t);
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

/* Read the string attribute loc.name (one string, variable or fixed length) into *out. */
int cell_h5_read_str(const char *file, hid_t loc, const char *name, char **out)
{
  int rc = 0;
  hid_t a = -1, t = -1, mt = -1;
  char b[640], *vp = NULL;
  *out = NULL;
  TRY(attr_open(file, loc, name, 1, &a, &t));
  if (H5Tget_class(t) != H5T_STRING)
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: attribute %s of %s is %s, expected a string", file, name,
                  cell_h5_name(loc, NULL, b, sizeof(b)), class_words(H5Tget_class(t))));
  if ((mt = H5Tcopy(H5T_C_S1)) < 0 || H5Tset_cset(mt, H5Tget_cset(t)) < 0)
    FAIL(H5ERR(file, loc, name, "make a string type for attribute"));
  htri_t var = H5Tis_variable_str(t);
  size_t len = 0;
  if (var < 0) FAIL(H5BAD(file, loc, name, "get the type of attribute"));
  if (var) {
    /* one pointer: the dataspace holds exactly one string (attr_open) */
    if (H5Tset_size(mt, H5T_VARIABLE) < 0) FAIL(H5ERR(file, loc, name, "make a string type for attribute"));
    if (H5Aread(a, mt, &vp) < 0) FAIL(H5BAD(file, loc, name, "read string attribute"));
    len = vp ? strlen(vp) : 0;
  } else {
    len = H5Tget_size(t);
  }
  if (len > CELL_H5_STR_MAX)
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: attribute %s of %s is a string of %zu bytes, expected at "
                  "most %d", file, name, cell_h5_name(loc, NULL, b, sizeof(b)), len,
                  CELL_H5_STR_MAX));
  if (var) {
    *out = strdup(vp ? vp : "");
  } else {
    /* room for the fixed-length string and the terminator HDF5 writes */
    char *p = calloc(len + 2, 1);
    if (!p) FAIL(CW_ERROR(CW_ERR_MEM, "out of memory (%zu bytes)", len + 2));
    if (H5Tset_size(mt, len + 1) < 0 || H5Tset_strpad(mt, H5T_STR_NULLTERM) < 0) {
      free(p);
      FAIL(H5ERR(file, loc, name, "make a string type for attribute"));
    }
    if (H5Aread(a, mt, p) < 0) {
      free(p);
      FAIL(H5BAD(file, loc, name, "read string attribute"));
    }
    *out = p;
  }
  if (!*out) FAIL(CW_ERROR(CW_ERR_MEM, "out of memory (attribute %s)", name));
done:
  if (vp) H5free_memory(vp);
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
  if (H5Gget_info(loc, &gi) < 0) return H5BAD(file, loc, NULL, "list the links of");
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
      if (len < 0) return H5BAD(file, loc, NULL, "list the links of");
      if ((size_t)len >= sizeof(nm))
        return CW_ERROR(CW_ERR_INPUT, "%s: a link name is too long", file);
      return CW_ERROR(CW_ERR_MEM, "out of memory (a link name)");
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
