/* output_cmd.c -- the reader commands over an output file: info (human and JSON),
 * history and profile as CSV (see output.h). */
#include <ctype.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <hdf5.h>

#include "cw_err.h"
#include "h5io.h"
#include "output_impl.h"
#include "stage.h"

static int exit_status(int rc) { return rc == 0 ? 0 : rc == CW_ERR_INPUT ? 2 : 1; }

/* ---- number and string formatting ------------------------------------------------ */

/* 1 if s is a number in JSON's grammar: -?(0|[1-9][0-9]*)(.[0-9]+)?([eE][+-]?[0-9]+)? */
static int json_number_syntax(const char *s)
{
  if (*s == '-') s++;
  if (*s == '0') s++;
  else if (*s >= '1' && *s <= '9') while (isdigit((unsigned char)*s)) s++;
  else return 0;
  if (*s == '.') {
    s++;
    if (!isdigit((unsigned char)*s)) return 0;
    while (isdigit((unsigned char)*s)) s++;
  }
  if (*s == 'e' || *s == 'E') {
    s++;
    if (*s == '+' || *s == '-') s++;
    if (!isdigit((unsigned char)*s)) return 0;
    while (isdigit((unsigned char)*s)) s++;
  }
  return *s == '\0';
}

/* Length of the valid UTF-8 sequence at p, 0 if p does not start one. */
static size_t utf8_len(const unsigned char *p)
{
  unsigned c = p[0];
  size_t n;
  uint32_t cp, min;
  if (c >= 0xC2 && c <= 0xDF) { n = 2; cp = c & 0x1F; min = 0x80; }
  else if (c >= 0xE0 && c <= 0xEF) { n = 3; cp = c & 0x0F; min = 0x800; }
  else if (c >= 0xF0 && c <= 0xF4) { n = 4; cp = c & 0x07; min = 0x10000; }
  else return 0;
  for (size_t i = 1; i < n; i++) {
    if ((p[i] & 0xC0) != 0x80) return 0;
    cp = (cp << 6) | (p[i] & 0x3F);
  }
  if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
  return n;
}

/* A JSON string: quotes, backslashes and control characters escaped, invalid UTF-8
 * replaced by U+FFFD. */
static void json_str(FILE *o, const char *s)
{
  const unsigned char *p = (const unsigned char *)(s ? s : "");
  fputc('"', o);
  while (*p) {
    unsigned c = *p;
    if (c == '"' || c == '\\') { fputc('\\', o); fputc((int)c, o); p++; }
    else if (c < 0x20) {
      switch (c) {
      case '\b': fputs("\\b", o); break;
      case '\f': fputs("\\f", o); break;
      case '\n': fputs("\\n", o); break;
      case '\r': fputs("\\r", o); break;
      case '\t': fputs("\\t", o); break;
      default: fprintf(o, "\\u%04x", c); break;
      }
      p++;
    } else if (c < 0x80) { fputc((int)c, o); p++; }
    else {
      size_t n = utf8_len(p);
      if (n) { fwrite(p, 1, n, o); p += n; }
      else { fputs("\\ufffd", o); p++; }
    }
  }
  fputc('"', o);
}

/* A JSON number, or null when v is not finite (never for cellwork's own files). */
static void json_num(FILE *o, double v)
{
  char b[32];
  if (isfinite(v)) fputs(cell_out_fmt_g(v, b), o);
  else fputs("null", o);
}

/* A scene value is a JSON number when the whole string is a finite decimal number. */
static int scene_number(const char *s, double *v)
{
  if (!*s) return 0;
  for (const char *p = s; *p; p++)
    if (!strchr("0123456789+-.eE", *p)) return 0;
  char *end = NULL;
  *v = strtod(s, &end);
  return end && *end == '\0' && isfinite(*v);
}

/* ---- the reader commands -------------------------------------------------------------- */

/* A scene entry of /scene: "section.key" = value. */
typedef struct {
  char *section, *key, *value;
} scene_kv;

typedef struct {
  const char *file;
  hid_t g;
  scene_kv *v;
  int n, cap, rc;
} scene_list;

static void scene_list_free(scene_list *l)
{
  for (int i = 0; i < l->n; i++) {
    free(l->v[i].section);
    free(l->v[i].value);
  }
  free(l->v);
  l->v = NULL;
  l->n = l->cap = 0;
}

static herr_t scene_collect(hid_t loc, const char *name, const H5A_info_t *info, void *data)
{
  (void)info;
  scene_list *l = data;
  if (l->n == l->cap) {
    int cap = l->cap ? 2 * l->cap : 64;
    scene_kv *v = realloc(l->v, (size_t)cap * sizeof(*v));
    if (!v) {
      l->rc = CW_ERROR(CW_ERR_MEM, "out of memory (%d scene keys)", cap);
      return -1;
    }
    l->v = v;
    l->cap = cap;
  }
  scene_kv *e = &l->v[l->n];
  char *val = NULL;
  int rc = cell_h5_read_str(l->file, loc, name, &val);
  if (rc < 0) {
    l->rc = rc;
    return -1;
  }
  e->section = strdup(name);
  if (!e->section) {
    free(val);
    l->rc = CW_ERROR(CW_ERR_MEM, "out of memory");
    return -1;
  }
  char *dot = strchr(e->section, '.');
  if (dot) {
    *dot = '\0';
    e->key = dot + 1;
  } else {
    e->key = e->section + strlen(e->section); /* no section: key "" */
  }
  e->value = val;
  l->n++;
  return 0;
}

/* The /scene attributes in creation order (or by name for files without the index). */
static int read_scene(const char *file, hid_t f, scene_list *l)
{
  int rc = 0;
  hid_t g = -1;
  memset(l, 0, sizeof(*l));
  l->file = file;
  if (!cell_h5_has(f, "scene")) return 0;
  TRY(cell_h5_open(file, f, "scene", 1, &g));
  hsize_t idx = 0;
  if (H5Aiterate2(g, H5_INDEX_CRT_ORDER, H5_ITER_INC, &idx, scene_collect, l) < 0) {
    if (l->rc < 0) FAIL(l->rc);
    scene_list_free(l);
    idx = 0;
    if (H5Aiterate2(g, H5_INDEX_NAME, H5_ITER_INC, &idx, scene_collect, l) < 0)
      FAIL(l->rc < 0 ? l->rc : H5ERR(file, f, "scene", "list the attributes of"));
  }
done:
  CLOSE(g);
  if (rc < 0) scene_list_free(l);
  return rc;
}

/* Root attribute name as a string into *s: "" when missing (older files), an error when
 * it is there but not one string. */
static int root_str(const char *file, hid_t f, const char *name, char **s)
{
  *s = NULL;
  if (H5Aexists(f, name) > 0) return cell_h5_read_str(file, f, name, s);
  if (!(*s = strdup(""))) return CW_ERROR(CW_ERR_MEM, "out of memory");
  return 0;
}

static void json_scene(FILE *o, const scene_list *l)
{
  fputs("{", o);
  int first_sec = 1;
  for (int i = 0; i < l->n; i++) {
    int seen = 0;
    for (int j = 0; j < i && !seen; j++) seen = strcmp(l->v[j].section, l->v[i].section) == 0;
    if (seen) continue;
    fputs(first_sec ? "\n    " : ",\n    ", o);
    first_sec = 0;
    json_str(o, l->v[i].section);
    fputs(": {", o);
    int first = 1;
    for (int j = i; j < l->n; j++) {
      if (strcmp(l->v[j].section, l->v[i].section) != 0) continue;
      double v;
      if (!first) fputs(", ", o);
      first = 0;
      json_str(o, l->v[j].key);
      fputs(": ", o);
      if (!scene_number(l->v[j].value, &v)) json_str(o, l->v[j].value);
      else if (json_number_syntax(l->v[j].value)) fputs(l->v[j].value, o); /* as written */
      else json_num(o, v);
    }
    fputs("}", o);
  }
  fputs(first_sec ? "}" : "\n  }", o);
}

static const char *const STAGE_INTS[] = {"increments", "iterations", "cuts", "factorizations",
                                         "symbolic"};
static const char *const STAGE_TIMES[] = {"t_assembly", "t_factor", "t_solve", "t_wall"};

/* One stage of `info`: human (json = 0) or a JSON member value. */
static int info_stage(const char *file, hid_t f, const cell_out_stage *e, int json, FILE *o)
{
  int rc = 0, nframe = 0;
  hid_t g = -1;
  cell_out_table t = {0};
  char *status = NULL, *reason = NULL, *end = NULL, b[32];
  int iv[5] = {0}, cnt[CELL_COUNT_N] = {0}, has_cnt = 0, any = 0;
  double tv[4] = {0}, shares = NAN;
  TRY(cell_out_open_stage(file, f, e->name, &g));
  TRY(cell_h5_read_str(file, g, "status", &status));
  TRY(cell_h5_read_str(file, g, "reason", &reason));
  if (H5Aexists(g, "end") > 0) TRY(cell_h5_read_str(file, g, "end", &end));
  for (int c = 0; c < CELL_COUNT_N; c++) {
    const char *cn = cell_step_count_name((cell_step_count)c);
    if (H5Aexists(g, cn) <= 0) continue;
    TRY(cell_h5_read_int(file, g, cn, &cnt[c]));
    has_cnt = 1;
    any |= cnt[c] != 0;
  }
  /* files written before issue 12 do not say: null */
  if (H5Aexists(g, "crack_tip_shares") > 0)
    TRY(cell_h5_read_double(file, g, "crack_tip_shares", &shares));
  for (int i = 0; i < 5; i++) TRY(cell_h5_read_int(file, g, STAGE_INTS[i], &iv[i]));
  for (int i = 0; i < 4; i++) TRY(cell_h5_read_double(file, g, STAGE_TIMES[i], &tv[i]));
  TRY(cell_out_read_history(file, g, &t));
  if (cell_h5_has(g, "frames")) {
    hid_t fr = H5Gopen2(g, "frames", H5P_DEFAULT);
    H5G_info_t gi;
    if (fr >= 0 && H5Gget_info(fr, &gi) >= 0) nframe = (int)gi.nlinks;
    cell_h5_close(fr);
  }
  const double *last = t.nrow > 0 ? t.v + (size_t)(t.nrow - 1) * (size_t)t.ncol : NULL;
  if (json) {
    fputs("{\"order\": ", o);
    fprintf(o, "%d, \"status\": ", e->order);
    json_str(o, status);
    fputs(", \"reason\": ", o);
    json_str(o, reason);
    fputs(", \"end\": ", o);
    if (end) json_str(o, end);
    else fputs("null", o);
    fputs(", \"counts\": ", o);
    if (!has_cnt) fputs("null", o);
    for (int c = 0; has_cnt && c < CELL_COUNT_N; c++)
      fprintf(o, "%s\"%s\": %d%s", c ? ", " : "{", cell_step_count_name((cell_step_count)c),
              cnt[c], c == CELL_COUNT_N - 1 ? "}" : "");
    fputs(", \"crack_tip_shares\": ", o);
    if (isfinite(shares)) json_num(o, shares);
    else fputs("null", o);
    for (int i = 0; i < 5; i++) fprintf(o, ", \"%s\": %d", STAGE_INTS[i], iv[i]);
    for (int i = 0; i < 4; i++) {
      fprintf(o, ", \"%s\": ", STAGE_TIMES[i]);
      json_num(o, tv[i]);
    }
    fprintf(o, ", \"rows\": %d, \"frames\": %d, \"has_checkpoint\": %s,\n      \"last\": ",
            t.nrow, nframe, cell_h5_has(g, "checkpoint") ? "true" : "false");
    if (!last) fputs("null", o);
    else {
      fputs("{", o);
      for (int c = 0; c < t.ncol; c++) {
        if (c) fputs(", ", o);
        json_str(o, t.names[c]);
        fputs(": ", o);
        json_num(o, last[c]);
      }
      fputs("}", o);
    }
    fputs("}", o);
  } else {
    fprintf(o, "  %d %-17s %-9s  %s\n", e->order, e->name, status, reason);
    fprintf(o, "      %d increments, %d iterations, %d cuts, %d frames%s, %.3g s\n", iv[0],
            iv[1], iv[2], nframe, cell_h5_has(g, "checkpoint") ? ", checkpoint" : "", tv[3]);
    if (any) {
      fputs("      stepper:", o);
      for (int c = 0; c < CELL_COUNT_N; c++)
        fprintf(o, "%s %d %s", c ? "," : "", cnt[c], cell_step_count_name((cell_step_count)c));
      if (cnt[CELL_COUNT_CRACK_TIP] > 0 && isfinite(shares))
        fprintf(o, " (removing %.3g element shares of fracture energy)", shares);
      fputs("\n", o);
    }
    if (last) {
      static const char *const shown[] = {"RD", "Fx", "Fy", "a_top", "a_side"};
      fputs("      last:", o);
      for (size_t i = 0; i < sizeof(shown) / sizeof(shown[0]); i++) {
        int c = cell_out_table_col(&t, shown[i]);
        if (c >= 0) fprintf(o, "  %s %s", shown[i], cell_out_fmt_g(last[c], b));
      }
      fputs("\n", o);
    } else {
      fputs("      (no converged increment)\n", o);
    }
  }
done:
  free(status);
  free(reason);
  free(end);
  cell_out_table_free(&t);
  CLOSE(g);
  return rc;
}

static int info(const char *path, int json, FILE *o)
{
  int rc = 0, ns = 0;
  hid_t f = -1, res = -1;
  cell_out_stage *st = NULL;
  scene_list sl = {0};
  char *version = NULL, *scene = NULL, *kind = NULL, *created = NULL, b[32];
  hsize_t nnode = 0, nelem = 0, n_arc = 0, n_layer = 0;
  TRY(cell_out_open(path, 0, &f));
  TRY(root_str(path, f, "version", &version));
  TRY(root_str(path, f, "scene_path", &scene));
  TRY(root_str(path, f, "kind", &kind));
  TRY(root_str(path, f, "created", &created));
  TRY(cell_out_mesh_dims(path, f, &nnode, &nelem, &n_arc, &n_layer));
  TRY(cell_out_stages(path, f, &st, &ns));
  TRY(read_scene(path, f, &sl));
  if (cell_h5_has(f, "results")) TRY(cell_h5_open(path, f, "results", 1, &res));

  if (json) {
    fputs("{\n  \"program\": \"cellwork\",\n  \"version\": ", o);
    json_str(o, version);
    fputs(",\n  \"scene_path\": ", o);
    json_str(o, scene);
    fputs(",\n  \"kind\": ", o);
    json_str(o, kind);
    fputs(",\n  \"created\": ", o);
    json_str(o, created);
    fprintf(o, ",\n  \"mesh\": {\"nnode\": %llu, \"nelem\": %llu, \"N\": %llu, \"n_arc\": %llu},",
            (unsigned long long)nnode, (unsigned long long)nelem, (unsigned long long)n_layer,
            (unsigned long long)n_arc);
    fputs("\n  \"scene\": ", o);
    json_scene(o, &sl);
    fputs(",\n  \"stages\": {", o);
    for (int i = 0; i < ns; i++) {
      fputs(i ? ",\n    " : "\n    ", o);
      json_str(o, st[i].name);
      fputs(": ", o);
      TRY(info_stage(path, f, &st[i], 1, o));
    }
    fputs(ns ? "\n  },\n  \"results\": {" : "},\n  \"results\": {", o);
    for (int i = 0; i < CELL_NRESULTS; i++) {
      fputs(i ? ",\n    " : "\n    ", o);
      json_str(o, cell_result_field(i)->name);
      fputs(": ", o);
      double v;
      int has;
      TRY(cell_out_read_result(path, res, i, &v, &has));
      if (has) json_num(o, v);
      else fputs("null", o);
    }
    fputs("\n  }\n}\n", o);
  } else {
    fprintf(o, "%s: cellwork %s output\n", path, version);
    fprintf(o, "  scene     %s\n  kind      %s\n  created   %s\n", scene, kind, created);
    fprintf(o, "  mesh      N = %llu layer elements, %llu nodes, %llu elements\n",
            (unsigned long long)n_layer, (unsigned long long)nnode, (unsigned long long)nelem);
    fprintf(o, "stages (%d):\n", ns);
    for (int i = 0; i < ns; i++) TRY(info_stage(path, f, &st[i], 0, o));
    fputs("results:\n", o);
    if (res < 0) fputs("  (none written)\n", o);
    for (int i = 0; res >= 0 && i < CELL_NRESULTS; i++) {
      double v;
      int has;
      TRY(cell_out_read_result(path, res, i, &v, &has));
      if (has) fprintf(o, "  %-26s %s\n", cell_result_field(i)->name, cell_out_fmt_g(v, b));
      else fprintf(o, "  %-26s undefined\n", cell_result_field(i)->name);
    }
  }
done:
  scene_list_free(&sl);
  free(st);
  free(version);
  free(scene);
  free(kind);
  free(created);
  CLOSE(res);
  CLOSE(f);
  return rc;
}

/* Finish a command: flush the stream, map rc to an exit status. */
static int cmd_end(int rc, FILE *o)
{
  if (rc == 0 && (fflush(o) != 0 || ferror(o)))
    rc = CW_ERROR(CW_ERR_IO, "could not write the command's output");
  return exit_status(rc);
}

/* The summary is built in memory and printed only once the whole file has been read: a
 * damaged file gives a message and no output, never half a JSON object. */
int cell_cmd_info(const char *path, int json, FILE *out)
{
  cell_h5_quiet q;
  char *buf = NULL;
  size_t len = 0;
  FILE *mem = NULL;
  int rc;
  cell_h5_quiet_begin(&q);
  if (!path || !out) rc = CW_ERROR(CW_ERR_INPUT, "info: no file given");
  else if (!(mem = open_memstream(&buf, &len))) rc = CW_ERROR(CW_ERR_MEM, "info: out of memory");
  else {
    rc = info(path, json, mem);
    if (fclose(mem) != 0 && rc == 0) rc = CW_ERROR(CW_ERR_MEM, "info: out of memory");
    if (rc == 0 && fwrite(buf, 1, len, out) != len)
      rc = CW_ERROR(CW_ERR_IO, "could not write the command's output");
  }
  free(buf);
  cell_h5_quiet_end(&q);
  return cmd_end(rc, out ? out : stdout);
}

static int history(const char *path, const char *stage, FILE *o)
{
  int rc = 0;
  hid_t f = -1, g = -1;
  cell_out_table t = {0};
  char b[32];
  TRY(cell_out_open(path, 0, &f));
  TRY(cell_out_open_stage(path, f, stage, &g));
  TRY(cell_out_read_history(path, g, &t));
  for (int c = 0; c < t.ncol; c++) fprintf(o, "%s%s", c ? "," : "", t.names[c]);
  fputc('\n', o);
  for (int i = 0; i < t.nrow; i++) {
    for (int c = 0; c < t.ncol; c++)
      fprintf(o, "%s%s", c ? "," : "", cell_out_fmt_g(t.v[(size_t)i * (size_t)t.ncol + c], b));
    fputc('\n', o);
  }
done:
  cell_out_table_free(&t);
  CLOSE(g);
  CLOSE(f);
  return rc;
}

int cell_cmd_history(const char *path, const char *stage, FILE *out)
{
  cell_h5_quiet q;
  cell_h5_quiet_begin(&q);
  int rc = path && stage && out ? history(path, stage, out)
                                : CW_ERROR(CW_ERR_INPUT, "history: a file and a stage are needed");
  cell_h5_quiet_end(&q);
  return cmd_end(rc, out ? out : stdout);
}

typedef struct {
  double s, p;
  int k;
} profile_pt;

static int profile_cmp(const void *a, const void *b)
{
  const profile_pt *x = a, *y = b;
  if (x->s != y->s) return x->s < y->s ? -1 : 1;
  return (x->k > y->k) - (x->k < y->k);
}

static int profile(const char *path, const char *stage, int increment, int side, FILE *o)
{
  int rc = 0;
  hid_t f = -1, g = -1, pg = -1;
  cell_out_table t = {0};
  double *cs = NULL, *ps = NULL;
  profile_pt *pts = NULL;
  char b1[32], b2[32];
  if (side != 0 && side != 1)
    return CW_ERROR(CW_ERR_INPUT, "profile: side must be 0 (top) or 1 (side), not %d", side);
  TRY(cell_out_open(path, 0, &f));
  TRY(cell_out_open_stage(path, f, stage, &g));
  TRY(cell_out_read_history(path, g, &t));
  int ci = cell_out_table_col(&t, cell_hcol_name(CELL_H_INCREMENT)), row = -1;
  if (ci < 0) FAIL(CW_ERROR(CW_ERR_INPUT, "%s: stage %s has no increment column", path, stage));
  for (int i = 0; i < t.nrow && row < 0; i++)
    if (t.v[(size_t)i * (size_t)t.ncol + ci] == (double)increment) row = i;
  if (row < 0)
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: stage %s has no increment %d (%d rows, increments %s to %s)",
                  path, stage, increment, t.nrow,
                  t.nrow ? cell_out_fmt_g(t.v[ci], b1) : "-",
                  t.nrow ? cell_out_fmt_g(t.v[(size_t)(t.nrow - 1) * (size_t)t.ncol + ci], b2) : "-"));
  hsize_t d2[2];
  const char *cn = side ? "side_y" : "top_x", *pn = side ? "side_p" : "top_p";
  TRY(cell_h5_open(path, g, "profiles", 1, &pg));
  TRY(cell_h5_dims(path, pg, cn, 2, d2));
  if (d2[0] != (hsize_t)t.nrow)
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: %s/profiles/%s has %llu rows, the history %d", path, stage,
                  cn, (unsigned long long)d2[0], t.nrow));
  size_t na = (size_t)d2[1], nr = (size_t)d2[0];
  cs = malloc((nr * na + 1) * sizeof(double));
  ps = malloc((nr * na + 1) * sizeof(double));
  pts = malloc((na + 1) * sizeof(*pts));
  if (!cs || !ps || !pts) FAIL(CW_ERROR(CW_ERR_MEM, "out of memory (profiles)"));
  TRY(cell_h5_read(path, pg, cn, H5T_NATIVE_DOUBLE, 2, d2, cs));
  TRY(cell_h5_read(path, pg, pn, H5T_NATIVE_DOUBLE, 2, d2, ps));
  int np = 0;
  for (size_t k = 0; k < na; k++) {
    double p = ps[(size_t)row * na + k];
    if (p != 0.0) pts[np++] = (profile_pt){cs[(size_t)row * na + k], p, (int)k};
  }
  qsort(pts, (size_t)np, sizeof(*pts), profile_cmp);
  fputs(side ? "y,p\n" : "x,p\n", o);
  for (int i = 0; i < np; i++) fprintf(o, "%s,%s\n", cell_out_fmt_g(pts[i].s, b1), cell_out_fmt_g(pts[i].p, b2));
done:
  free(cs);
  free(ps);
  free(pts);
  cell_out_table_free(&t);
  CLOSE(pg);
  CLOSE(g);
  CLOSE(f);
  return rc;
}

int cell_cmd_profile(const char *path, const char *stage, int increment, int side, FILE *out)
{
  cell_h5_quiet q;
  cell_h5_quiet_begin(&q);
  int rc = path && stage && out ? profile(path, stage, increment, side, out)
                                : CW_ERROR(CW_ERR_INPUT, "profile: a file and a stage are needed");
  cell_h5_quiet_end(&q);
  return cmd_end(rc, out ? out : stdout);
}
