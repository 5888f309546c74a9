/* report.c -- `cellwork report FILE.h5 ...`: one line per run of a study, as CSV: the
 * scene's varied keys (N, kind, target, cohesion model and level), every result, and the
 * status of each stage (a stopped stage is named with its reason).  Cases of a sweep are
 * independent files; this is where they meet in one table (thesis Table 4.2, Figs.
 * 4.15-4.17).  The files are read with the output file's readers (h5io.h) and its result
 * schema (record.h). */
#include <hdf5.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cell.h"
#include "cw_err.h"
#include "h5io.h"
#include "output_impl.h"

/* The scene keys a study varies: the first columns. */
static const char *const KEYS[] = {"geometry.hoop_elements", "geometry.layer_thickness",
                                   "geometry.kind",          "compaction.rd",
                                   "compaction.contact_radius", "cohesion.model",
                                   "cohesion.G",             "damage.viscosity"};
enum { NKEYS = sizeof KEYS / sizeof KEYS[0] };

/* Object obj of file f, opened when it exists (else -1). */
static hid_t open_if(const char *file, hid_t f, const char *obj)
{
  hid_t g = -1;
  if (H5Lexists(f, obj, H5P_DEFAULT) > 0 && cell_h5_open(file, f, obj, 1, &g) < 0) return -1;
  return g;
}

/* String attribute name of g into buf ("" when absent or unreadable). */
static void str_attr(const char *file, hid_t g, const char *name, char *buf, size_t n)
{
  char *s = NULL;
  buf[0] = '\0';
  if (g >= 0 && H5Aexists(g, name) > 0 && cell_h5_read_str(file, g, name, &s) == 0)
    snprintf(buf, n, "%s", s);
  free(s);
}

static int report_file(const char *file, FILE *out)
{
  hid_t f = H5Fopen(file, H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) {
    fprintf(stderr, "cellwork: report: %s: not an HDF5 file\n", file);
    return 2;
  }
  fprintf(out, "%s", file);
  char buf[256];
  hid_t g = open_if(file, f, "scene");
  for (int k = 0; k < NKEYS; k++) {
    str_attr(file, g, KEYS[k], buf, sizeof buf);
    fprintf(out, ",%s", buf);
  }
  cell_h5_close(g);
  g = open_if(file, f, "results");
  for (int k = 0; k < CELL_NRESULTS; k++) {
    double v;
    int has;
    if (cell_out_read_result(file, g, k, &v, &has) == 0 && has) fprintf(out, ",%.6g", v);
    else fprintf(out, ",");
  }
  cell_h5_close(g);
  /* the stages in run order, each with its status */
  fprintf(out, ",\"");
  int first = 1;
  for (int s = 0; s < CELL_STAGE_COUNT; s++) {
    char obj[64], st[32], why[256];
    snprintf(obj, sizeof obj, "stages/%s", cell_stage_name((cell_stage_id)s));
    if (H5Lexists(f, "stages", H5P_DEFAULT) <= 0 || (g = open_if(file, f, obj)) < 0) continue;
    str_attr(file, g, "status", st, sizeof st);
    str_attr(file, g, "reason", why, sizeof why);
    cell_h5_close(g);
    for (char *c = why; *c; c++)
      if (*c == '"') *c = '\'';
    if (strcmp(st, "converged")) fprintf(out, "%s%s: %s (%s)", first ? "" : "; ", obj + 7, st, why);
    else fprintf(out, "%s%s", first ? "" : "; ", obj + 7);
    first = 0;
  }
  fprintf(out, "\"\n");
  H5Fclose(f);
  return 0;
}

int cell_cmd_report(int n, char **files, FILE *out)
{
  cell_h5_quiet q;
  cell_h5_quiet_begin(&q);
  fprintf(out, "file");
  for (int k = 0; k < NKEYS; k++) fprintf(out, ",%s", KEYS[k]);
  for (int k = 0; k < CELL_NRESULTS; k++) fprintf(out, ",%s", cell_result_field(k)->name);
  fprintf(out, ",stages\n");
  int status = 0;
  for (int i = 0; i < n; i++)
    if (report_file(files[i], out)) status = 2;
  cell_h5_quiet_end(&q);
  return status;
}
