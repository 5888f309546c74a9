/* main.c -- bin/cellwork: the command line over the cell library.
 *
 *   cellwork run SCENE -o OUT.h5 [--set section.key=value ...] [--from FILE.h5:STAGE] [--quiet]
 *                [--monitor[=newton]]
 *   cellwork run --resume OUT.h5    continue a killed or interrupted run from its checkpoint
 *   cellwork mesh SCENE -o CELL.msh [--set ...]
 *   cellwork info OUT.h5 [--json]
 *   cellwork history OUT.h5 STAGE --csv
 *   cellwork profile OUT.h5 STAGE INCREMENT --plane top|side --csv
 *   cellwork point [options]        one material point (see `cellwork point --help`)
 *   cellwork keys                   the scene keys with defaults, as a Markdown table
 *   cellwork version
 */
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <hdf5.h>

#include "cell.h"
#include "mat_driver.h"
#include "validate.h"

/* gmsh 4.8.4 leaks a few kB in its quad recombination (recombineIntoQuads) once per
 * mesh; a sanitizer build reports only our own leaks.  No effect without ASan. */
const char *__lsan_default_suppressions(void);
const char *__lsan_default_suppressions(void) { return "leak:recombineIntoQuads\n"; }

static int usage(FILE *f)
{
  fprintf(f,
          "usage:\n"
          "  cellwork run SCENE -o OUT.h5 [--set section.key=value ...] [--from FILE.h5:STAGE] [--quiet]\n"
          "               [--monitor[=newton]]\n"
          "  cellwork run --resume OUT.h5 [--quiet] [--monitor[=newton]]\n"
          "  cellwork mesh SCENE -o CELL.msh [--set section.key=value ...]\n"
          "  cellwork info OUT.h5 [--json]\n"
          "  cellwork history OUT.h5 STAGE --csv\n"
          "  cellwork profile OUT.h5 STAGE INCREMENT --plane top|side --csv\n"
          "  cellwork point [--help | options]\n"
          "  cellwork bench [--only hertz|compaction|pipeline|fine] [--spread K] [--set s.k=v ...]\n"
          "  cellwork uniformity OUT.h5 [STAGE]\n"
          "  cellwork report FILE.h5 ...\n"
          "  cellwork keys\n"
          "  cellwork version\n");
  return CELL_EXIT_INPUT;
}

/* Options shared by run and mesh. */
typedef struct {
  const char *scene, *out, *from, *resume;
  char **sets;
  int nsets, quiet, monitor;
} cli_opts;

static int parse_run_opts(int argc, char **argv, cli_opts *c)
{
  memset(c, 0, sizeof *c);
  c->sets = calloc(argc > 0 ? argc : 1, sizeof(char *));
  if (!c->sets) return fprintf(stderr, "cellwork: out of memory\n"), -2;
  for (int i = 0; i < argc; i++) {
    const char *a = argv[i];
    if (!strcmp(a, "-o") && i + 1 < argc) c->out = argv[++i];
    else if (!strcmp(a, "--set") && i + 1 < argc) c->sets[c->nsets++] = argv[++i];
    else if (!strncmp(a, "--set=", 6)) c->sets[c->nsets++] = (char *)a + 6;
    else if (!strcmp(a, "--from") && i + 1 < argc) c->from = argv[++i];
    else if (!strcmp(a, "--resume") && i + 1 < argc) c->resume = argv[++i];
    else if (!strcmp(a, "--quiet") || !strcmp(a, "-q")) c->quiet = 1;
    else if (!strcmp(a, "--monitor")) c->monitor = 1;
    else if (!strcmp(a, "--monitor=newton")) c->monitor = 2; /* and every Newton iterate */
    else if (a[0] == '-' && a[1]) {
      fprintf(stderr, "cellwork: unknown option '%s'\n", a);
      return -1;
    } else if (!c->scene) c->scene = a;
    else {
      fprintf(stderr, "cellwork: unexpected argument '%s'\n", a);
      return -1;
    }
  }
  if (c->resume) {
    /* the run goes on as it was: its scene, overrides and output are the file's */
    if (c->scene || c->out || c->nsets || c->from) {
      fprintf(stderr, "cellwork: --resume %s takes no scene, -o, --set or --from: the run "
              "continues with the file's own\n", c->resume);
      return -1;
    }
    c->out = c->resume;
    return 0;
  }
  if (!c->scene) {
    fprintf(stderr, "cellwork: no scene file given\n");
    return -1;
  }
  if (!c->out) {
    fprintf(stderr, "cellwork: no output file given (-o)\n");
    return -1;
  }
  return 0;
}

/* parse_run_opts: -1 bad arguments (message given), -2 out of memory */
static int cmd_run(int argc, char **argv)
{
  cli_opts c;
  int e = parse_run_opts(argc, argv, &c);
  if (e == -2) return CELL_EXIT_ERROR;
  if (e) {
    free(c.sets);
    return usage(stderr);
  }
  cell_run_opts o = {.scene_path = c.scene, .nsets = c.nsets, .sets = c.sets, .out = c.out,
                     .quiet = c.quiet, .monitor = c.monitor, .resume = c.resume != NULL};
  char from_file[4096];
  if (c.from) {
    /* FILE.h5:STAGE -- the stage is after the last colon */
    const char *colon = strrchr(c.from, ':');
    if (!colon || colon == c.from || !colon[1] || (size_t)(colon - c.from) >= sizeof from_file) {
      fprintf(stderr, "cellwork: --from %s: expected FILE.h5:STAGE\n", c.from);
      free(c.sets);
      return CELL_EXIT_INPUT;
    }
    memcpy(from_file, c.from, colon - c.from);
    from_file[colon - c.from] = 0;
    o.from_file = from_file;
    o.from_stage = colon + 1;
  }
  int rc = cell_run(&o);
  free(c.sets);
  return rc;
}

static int cmd_mesh(int argc, char **argv)
{
  cli_opts c;
  int e = parse_run_opts(argc, argv, &c);
  if (e == -2) return CELL_EXIT_ERROR;
  if (!e && c.resume) e = -1, fprintf(stderr, "cellwork: mesh: no --resume\n");
  if (e) {
    free(c.sets);
    return usage(stderr);
  }
  cell_scene sc;
  int rc = cell_scene_load(&sc, c.scene, c.nsets, c.sets);
  free(c.sets);
  if (rc) return CELL_EXIT_INPUT;
  return cell_mesh_write_msh(&sc, c.out) ? CELL_EXIT_ERROR : CELL_EXIT_OK;
}

int main(int argc, char **argv)
{
  /* HDF5's exit-time cleanup retries the flush of a file whose close failed (a full
   * disk), loops and crashed (issue 13, defect 1); every file is closed or thrown away
   * by the code that opened it (output_txn.c), so the cleanup has nothing to do */
  H5dont_atexit();
  if (argc < 2) return usage(stderr);
  const char *cmd = argv[1];
  if (!strcmp(cmd, "run")) return cmd_run(argc - 2, argv + 2);
  if (!strcmp(cmd, "mesh")) return cmd_mesh(argc - 2, argv + 2);
  if (!strcmp(cmd, "info")) {
    if (argc < 3 || argc > 4 || (argc == 4 && strcmp(argv[3], "--json"))) return usage(stderr);
    return cell_cmd_info(argv[2], argc == 4, stdout);
  }
  if (!strcmp(cmd, "history")) {
    /* CSV is the one format; --csv is accepted (and documented) for scripts */
    if (argc < 4 || argc > 5 || (argc == 5 && strcmp(argv[4], "--csv"))) return usage(stderr);
    return cell_cmd_history(argv[2], argv[3], stdout);
  }
  if (!strcmp(cmd, "profile")) {
    if (argc < 5) return usage(stderr);
    int side = -1;
    for (int i = 5; i < argc; i++)
      if (!strcmp(argv[i], "--plane") && i + 1 < argc) {
        const char *pl = argv[++i];
        side = !strcmp(pl, "top") ? 0 : !strcmp(pl, "side") ? 1 : -2;
      }
    if (side < 0) {
      fprintf(stderr, "cellwork: profile: --plane top|side is required\n");
      return CELL_EXIT_INPUT;
    }
    char *end;
    errno = 0;
    long inc = strtol(argv[4], &end, 10);
    if (*end || end == argv[4] || errno || inc < INT_MIN || inc > INT_MAX) {
      fprintf(stderr, "cellwork: profile: INCREMENT must be an integer, not '%s'\n", argv[4]);
      return CELL_EXIT_INPUT;
    }
    return cell_cmd_profile(argv[2], argv[3], (int)inc, side, stdout);
  }
  if (!strcmp(cmd, "compare")) return cell_cmd_compare(argc - 2, argv + 2, stdout);
  if (!strcmp(cmd, "point")) return mat_point_cli(argc - 2, argv + 2, stdout);
  if (!strcmp(cmd, "bench")) return cell_bench_main(argc - 2, argv + 2);
  if (!strcmp(cmd, "report")) return cell_cmd_report(argc - 2, argv + 2, stdout);
  if (!strcmp(cmd, "uniformity")) {
    if (argc < 3 || argc > 4) return usage(stderr);
    return cell_cmd_uniformity(argv[2], argc == 4 ? argv[3] : "compaction", stdout);
  }
  if (!strcmp(cmd, "keys")) {
    cell_scene_print_keys(stdout);
    return 0;
  }
  if (!strcmp(cmd, "version") || !strcmp(cmd, "--version")) {
    printf("cellwork %s (commit %s)\n", CELLWORK_VERSION, cell_commit());
    return 0;
  }
  if (!strcmp(cmd, "help") || !strcmp(cmd, "--help") || !strcmp(cmd, "-h")) {
    usage(stdout);
    return 0;
  }
  fprintf(stderr, "cellwork: unknown command '%s'\n", cmd);
  return usage(stderr);
}
