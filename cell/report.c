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

/* Group obj of file f into *g when it exists (else -1): a missing group is an empty part
 * of the row, one that is there but not a readable group is a damaged file. */
static int open_if(const char *file, hid_t f, const char *obj, hid_t *g)
{
  *g = -1;
  return cell_h5_has(f, obj) ? cell_h5_open(file, f, obj, 1, g) : 0;
}

/* String attribute name of g into buf ("" when absent; an error when it is not one
 * string). */
static int str_attr(const char *file, hid_t g, const char *name, char *buf, size_t n)
{
  char *s = NULL;
  buf[0] = '\0';
  if (g < 0 || H5Aexists(g, name) <= 0) return 0;
  CW_CALL(cell_h5_read_str(file, g, name, &s));
  snprintf(buf, n, "%s", s);
  free(s);
  return 0;
}

/* The row of one file (cell_out_open refuses what is not a cellwork output: a foreign
 * HDF5 file would give an empty row). */
static int report_file(const char *file, FILE *out)
{
  int rc = 0;
  hid_t f = -1, g = -1;
  char buf[256];
  TRY(cell_out_open(file, 0, &f));
  fprintf(out, "%s", file);
  TRY(open_if(file, f, "scene", &g));
  for (int k = 0; k < NKEYS; k++) {
    TRY(str_attr(file, g, KEYS[k], buf, sizeof buf));
    fprintf(out, ",%s", buf);
  }
  CLOSE(g);
  TRY(open_if(file, f, "results", &g));
  for (int k = 0; k < CELL_NRESULTS; k++) {
    double v;
    int has;
    TRY(cell_out_read_result(file, g, k, &v, &has));
    if (has) fprintf(out, ",%.6g", v);
    else fprintf(out, ",");
  }
  CLOSE(g);
  /* the stages in run order, each with its status (both attributes are in every stage) */
  fprintf(out, ",\"");
  int first = 1;
  for (int s = 0; s < CELL_STAGE_COUNT; s++) {
    char obj[64], st[32], why[256];
    snprintf(obj, sizeof obj, "stages/%s", cell_stage_name((cell_stage_id)s));
    if (!cell_h5_has(f, "stages") || !cell_h5_has(f, obj)) continue;
    TRY(cell_h5_open(file, f, obj, 1, &g));
    char *sv = NULL;
    TRY(cell_h5_read_str(file, g, "status", &sv));
    snprintf(st, sizeof st, "%s", sv);
    free(sv);
    TRY(cell_h5_read_str(file, g, "reason", &sv));
    snprintf(why, sizeof why, "%s", sv);
    free(sv);
    CLOSE(g);
    for (char *c = why; *c; c++)
      if (*c == '"') *c = '\'';
    if (strcmp(st, "converged")) fprintf(out, "%s%s: %s (%s)", first ? "" : "; ", obj + 7, st, why);
    else fprintf(out, "%s%s", first ? "" : "; ", obj + 7);
    first = 0;
  }
  fprintf(out, "\"\n");
done:
  CLOSE(g);
  CLOSE(f);
  return rc;
}

/* The table is built in memory and printed only when every file has been read: a
 * damaged or foreign file is named on stderr (every one of them, not only the first),
 * and the command prints nothing and exits 2 rather than a table missing a run. */
int cell_cmd_report(int n, char **files, FILE *out)
{
  cell_h5_quiet q;
  char *buf = NULL;
  size_t len = 0;
  int rc = 0;
  FILE *mem = open_memstream(&buf, &len);
  if (!mem) {
    CW_ERROR(CW_ERR_MEM, "report: out of memory");
    return CELL_EXIT_ERROR;
  }
  cell_h5_quiet_begin(&q);
  fprintf(mem, "file");
  for (int k = 0; k < NKEYS; k++) fprintf(mem, ",%s", KEYS[k]);
  for (int k = 0; k < CELL_NRESULTS; k++) fprintf(mem, ",%s", cell_result_field(k)->name);
  fprintf(mem, ",stages\n");
  for (int i = 0; i < n; i++) {
    int r = report_file(files[i], mem);
    /* bad input outranks any other failure in the exit status: it names what to fix */
    if (r < 0 && (rc == 0 || r == CW_ERR_INPUT)) rc = r;
  }
  cell_h5_quiet_end(&q);
  if (fclose(mem) != 0 && rc == 0) rc = CW_ERROR(CW_ERR_MEM, "report: out of memory");
  if (rc == 0 && (fwrite(buf, 1, len, out) != len || fflush(out) != 0))
    rc = CW_ERROR(CW_ERR_IO, "report: could not write the table");
  free(buf);
  return rc == 0 ? CELL_EXIT_OK : rc == CW_ERR_INPUT ? CELL_EXIT_INPUT : CELL_EXIT_ERROR;
}
