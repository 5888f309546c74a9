/* bench.c -- `cellwork bench`: speed against error, measured (issue 2, 3, 4).
 *
 * Every case is a real run (`cellwork run`, output file in a temporary directory) in a
 * child process, so that its peak memory (getrusage of the child) is its own.  The parent reads
 * the output file back and prints, per case: degrees of freedom, increments, Newton
 * iterations (total and median per increment), cuts, factorizations and symbolic
 * analyses, time in assembly, factorization and solves, wall time, peak memory, and for
 * the Hertz cases the errors in the contact size and in the pressure profile.  The speed
 * unit is one CHOLMOD factorization of the elastic tangent of the case's own mesh, timed
 * in this process before and after the case (cell_model_factor_unit; the mean, and a
 * warning when the two differ by more than 20 %): wall times in that unit
 * ("factorization-equivalents") compare across meshes and across loads of a shared
 * machine, where seconds do not (issue 12).
 * A timing is never a test: this is the place for them.
 */
#define _DEFAULT_SOURCE /* wait4 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "cell.h"
#include "cw_err.h"
#include "linsolve.h"
#include "model.h"
#include "validate.h"

typedef struct {
  const char *name;
  const char *scene;
  const char *sets[12];
} bench_case;

static int cmp_double(const void *a, const void *b)
{
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

/* Run one case in a child; returns the child's exit status, *wall and *maxrss_kb. */
static int run_child(const bench_case *c, const char *out, double *wall, long *maxrss_kb)
{
  double t0 = cell_clock();
  fflush(stdout);
  pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    /* a fresh image of this program (`cellwork run`), not the fork's copy of this process:
     * OpenMP's threads (the assembly) and gmsh's state are not copied by fork, and a
     * forked child's first parallel region would wait for them forever */
    char *argv[6 + 2 * 12 + 1];
    int a = 0;
    argv[a++] = "cellwork";
    argv[a++] = "run";
    argv[a++] = (char *)c->scene;
    argv[a++] = "-o";
    argv[a++] = (char *)out;
    argv[a++] = "--quiet";
    for (int n = 0; n < 12 && c->sets[n]; n++) {
      argv[a++] = "--set";
      argv[a++] = (char *)c->sets[n];
    }
    argv[a] = NULL;
    execv("/proc/self/exe", argv);
    _exit(127);
  }
  int status = 0;
  struct rusage ru;
  if (wait4(pid, &status, 0, &ru) < 0) return -1;
  *wall = cell_clock() - t0;
  *maxrss_kb = ru.ru_maxrss;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

/* The speed unit (issue 12) of case c: one CHOLMOD factorization of the elastic tangent
 * of its mesh, timed now, in this process, on this machine's present load; 0 if the
 * scene or the mesh fails.  *nnode: the mesh's nodes. */
static double case_unit(const bench_case *c, int *nnode)
{
  cell_scene sc;
  int nsets = 0;
  while (nsets < 12 && c->sets[nsets]) nsets++;
  *nnode = 0;
  if (cell_scene_load(&sc, c->scene, nsets, (char **)c->sets)) return 0;
  cell_mesh *m = NULL;
  double unit = 0;
  if (!cell_mesh_create(&sc, &m)) {
    *nnode = m->nnode;
    if (cell_model_factor_unit(&sc, m, 7, &unit)) unit = 0;
  }
  cell_mesh_destroy(&m);
  return unit;
}

/* unit0, unit1: the unit timed before and after the case.  Their mean is the unit; a
 * difference of more than 20 % says the machine's load changed during the case. */
static void print_case(const bench_case *c, const char *out, int rc, double wall, long rss,
                       int hertz, double unit0)
{
  cell_scene sc;
  int nsets = 0;
  while (nsets < 12 && c->sets[nsets]) nsets++;
  if (cell_scene_load(&sc, c->scene, nsets, (char **)c->sets)) return;
  int nnode = 0;
  const double unit1 = case_unit(c, &nnode);
  const double unit = unit0 > 0 && unit1 > 0 ? 0.5 * (unit0 + unit1) : 0;
  printf("\n%s  (exit %d, %d dofs, peak memory %.0f MB)\n", c->name, rc, 2 * nnode,
         rss / 1024.0);
  printf("  wall %.1f s = %.0f factorization-equivalents (one CHOLMOD factorization of the "
         "elastic tangent: %.2f ms; %.2f before the case, %.2f after%s)\n",
         wall, unit > 0 ? wall / unit : NAN, 1e3 * unit, 1e3 * unit0, 1e3 * unit1,
         unit > 0 && fabs(unit1 - unit0) > 0.2 * unit ? ": the load changed" : "");
  printf("  %-17s %6s %7s %6s %5s %5s %4s %8s %8s %8s %8s %7s  %s\n", "stage", "incr", "newton",
         "median", "cuts", "fact", "sym", "assemb s", "factor s", "solve s", "wall s", "f-eq",
         "status");
  for (int i = 0; i < sc.n_stages; i++) {
    cell_stage_record r;
    memset(&r, 0, sizeof r);
    r.id = sc.stages[i];
    if (cell_output_read_stage(out, cell_stage_name(sc.stages[i]), &r)) continue;
    double *it = malloc((r.nrow > 0 ? r.nrow : 1) * sizeof(double));
    int n = 0;
    for (int k = 1; k < r.nrow; k++) it[n++] = r.rows[(size_t)k * CELL_H_NCOL + CELL_H_ITERATIONS];
    qsort(it, n, sizeof(double), cmp_double);
    double med = n ? (n % 2 ? it[n / 2] : 0.5 * (it[n / 2 - 1] + it[n / 2])) : 0;
    free(it);
    printf("  %-17s %6d %7d %6.1f %5d %5d %4d %8.2f %8.2f %8.2f %8.2f %7.0f  %s\n",
           cell_stage_name(r.id), r.increments, r.iterations, med, r.cuts, r.factorizations,
           r.symbolic, r.t_assembly, r.t_factor, r.t_solve, r.t_wall,
           unit > 0 ? r.t_wall / unit : NAN, r.status ? r.reason : "converged");
    if (hertz && r.id == CELL_STAGE_COMPACTION && r.nrow > 0) {
      cell_hertz_cmp h;
      if (!cell_hertz_compare(&sc, &r, r.nrow - 1, &h))
        printf("  Hertz: a = %.5f R, a_Hertz = %.5f R, error in a %+.2f %%, RMS error in p "
               "%.2f %% of p_max (%d contact nodes)\n",
               h.a_fe, h.a_hertz, 100 * h.err_a, 100 * h.rms_p, h.nodes);
    }
    cell_record_free(&r);
  }
}

int cell_bench_main(int argc, char **argv)
{
  const char *only = NULL;
  for (int i = 0; i < argc; i++) {
    if (!strcmp(argv[i], "--only") && i + 1 < argc) only = argv[++i];
    else {
      fprintf(stderr, "usage: cellwork bench [--only hertz|compaction|pipeline|fine]\n");
      return 2;
    }
  }
  char dir[] = "/tmp/cellwork-bench-XXXXXX";
  if (!mkdtemp(dir)) {
    perror("cellwork bench: mkdtemp");
    return 1;
  }
  static const bench_case hertz[] = {
      {"hertz-cylinder N=360", "tests/scenes/hertz-cylinder.ini",
       {"geometry.hoop_elements=360", "geometry.layer_thickness=0.0043633231", NULL}},
      {"hertz-cylinder N=720", "tests/scenes/hertz-cylinder.ini",
       {"geometry.hoop_elements=720", "geometry.layer_thickness=0.0021816616", NULL}},
      {"hertz-cylinder N=1080", "tests/scenes/hertz-cylinder.ini",
       {"geometry.hoop_elements=1080", "geometry.layer_thickness=0.0014544410", NULL}},
      {"hertz-sphere N=360", "tests/scenes/hertz-sphere.ini",
       {"geometry.hoop_elements=360", "geometry.layer_thickness=0.0043633231", NULL}},
      {"hertz-sphere N=720", "tests/scenes/hertz-sphere.ini",
       {"geometry.hoop_elements=720", "geometry.layer_thickness=0.0021816616", NULL}},
      {"hertz-sphere N=1080", "tests/scenes/hertz-sphere.ini",
       {"geometry.hoop_elements=1080", "geometry.layer_thickness=0.0014544410", NULL}},
  };
  static const bench_case compaction[] = {
      {"compaction RD 0.90 N=120", "studies/default.ini",
       {"geometry.hoop_elements=120", "compaction.rd=0.90", "run.stages=compaction", NULL}},
      {"compaction RD 0.90 N=360", "studies/default.ini",
       {"geometry.hoop_elements=360", "compaction.rd=0.90", "run.stages=compaction", NULL}},
      {"compaction RD 0.90 N=1080", "studies/default.ini",
       {"geometry.hoop_elements=1080", "compaction.rd=0.90", "run.stages=compaction", NULL}},
      {"compaction RD 0.98 N=120", "studies/default.ini",
       {"geometry.hoop_elements=120", "compaction.rd=0.98", "run.stages=compaction", NULL}},
      {"compaction RD 0.98 N=360", "studies/default.ini",
       {"geometry.hoop_elements=360", "compaction.rd=0.98", "run.stages=compaction", NULL}},
      {"compaction RD 0.98 N=1080", "studies/default.ini",
       {"geometry.hoop_elements=1080", "compaction.rd=0.98", "run.stages=compaction", NULL}},
  };
  static const bench_case pipeline[] = {
      {"default pipeline (studies/default.ini, N=360)", "studies/default.ini", {NULL}},
  };
  static const bench_case fine[] = {
      {"fine pipeline (N=1080, RD 0.979, both probes)", "studies/default.ini",
       {"geometry.hoop_elements=1080", "compaction.rd=0.979", NULL}},
  };
  struct {
    const char *name;
    const bench_case *cases;
    int n, hertz;
  } groups[] = {
      {"hertz", hertz, (int)(sizeof hertz / sizeof *hertz), 1},
      {"compaction", compaction, (int)(sizeof compaction / sizeof *compaction), 0},
      {"pipeline", pipeline, 1, 0},
      {"fine", fine, 1, 0},
  };
  int threads = 1;
#ifdef _OPENMP
  threads = omp_get_max_threads();
#endif
  printf("cellwork %s bench: every case is a full run; times in seconds; %d assembly "
         "thread%s (OMP_NUM_THREADS), the unit's factorization on one\n",
         CELLWORK_VERSION, threads, threads == 1 ? "" : "s");
  for (size_t g = 0; g < sizeof groups / sizeof *groups; g++) {
    if (only && strcmp(only, groups[g].name)) continue;
    printf("\n== %s ==\n", groups[g].name);
    for (int i = 0; i < groups[g].n; i++) {
      char out[512];
      snprintf(out, sizeof out, "%s/%s-%d.h5", dir, groups[g].name, i);
      double wall = 0;
      long rss = 0;
      int nn;
      const double unit0 = case_unit(&groups[g].cases[i], &nn);
      int rc = run_child(&groups[g].cases[i], out, &wall, &rss);
      print_case(&groups[g].cases[i], out, rc, wall, rss, groups[g].hertz, unit0);
      fflush(stdout);
    }
  }
  printf("\n(output files kept in %s)\n", dir);
  return 0;
}
