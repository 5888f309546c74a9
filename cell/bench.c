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
 * `--set section.key=value` puts a lever on every case (a case's own value of that key gives
 * way); `--spread K` runs every case K times, the Krylov tolerance moved by decades and the
 * plastic step sizing by a percent or two (SPREAD below), and prints the spread of its
 * Newton iterations, factorization-equivalents, SN and ST.  The damaging stages' paths are
 * chaotic (README, "Limits"), and so is the count of compaction at N = 1080: one run's
 * iteration count moves by 5-10 % and SN by about 1 % under such a change, so a lever is
 * judged against the spread, not against one run.
 * The steps group runs the default life with every step scaled (STEP_KEYS: x 4, 2, 1 and
 * 1/2) and prints, after its cases, increments, iterations, factorization-equivalents,
 * SN, ST and compaction's Fy of each against the finest: what a coarser step buys in
 * speed and costs in accuracy.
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
#include "h5io.h"
#include "linsolve.h"
#include "model.h"
#include "output_impl.h"
#include "validate.h"

typedef struct {
  const char *name;
  const char *scene;
  const char *sets[12];
  double steps; /* every step of the run times this (STEP_KEYS; 0: as the scene has them) */
} bench_case;

/* "Every step" (README, "The path of an increment"): the stages' first steps and the step
 * controls that size the later ones.  The steps group scales them together, as the step
 * convergence of SN, ST and Fy was measured. */
enum { N_STEP_KEYS = 8 };
static const char *const STEP_KEYS[N_STEP_KEYS] = {
    "compaction.step",   "unloading.step",           "ejection.step",     "probe.step",
    "solver.step_plastic", "solver.step_plastic_zone", "solver.step_deqps", "solver.step_dD"};

/* One run of a case: its scene and every --set it gets -- the case's own, the user's
 * (`cellwork bench --set`, for every case; a case's own value of the same key gives way)
 * and the spread's perturbation. */
enum {
  BENCH_MAX_USER = 8,
  BENCH_MAX_SPREAD = 5,
  BENCH_MAX_CASES = 8, /* in a group */
  BENCH_MAX_SETS = 12 + BENCH_MAX_USER + N_STEP_KEYS + 2
};
typedef struct {
  const char *scene;
  const char *sets[BENCH_MAX_SETS];
  int n;
  char perturb[64], perturb_step[64]; /* the spread's --set of its copy */
  char step_set[N_STEP_KEYS][64];     /* the steps group's scaled steps */
} bench_run;

/* What one run measured, for the spread's summary. */
typedef struct {
  int ok, iterations, increments;
  double wall, feq;
  double sn, st, fy; /* fy: the top plane's reaction at the end of compaction */
  int has_sn, has_st, has_fy;
} bench_stats;

static size_t key_len(const char *set)
{
  const char *e = strchr(set, '=');
  return e ? (size_t)(e - set) : strlen(set);
}

/* The spread's copies.  Each moves the Krylov tolerance (and the tightest forcing term) by
 * decades and the plastic step sizing (solver.step_plastic) by a percent or two.  Neither
 * changes the discretization: the tolerance moves the damaging stages' paths as any change
 * of round-off does (README, "Damaging paths are chaotic"), and the step sizing moves where
 * the increments end, which the Krylov tolerance leaves alone in compaction (N = 360:
 * 1338 / 1338 / 1339 iterations) while the contact onsets that the steps straddle decide
 * its count (N = 1080 to RD 0.86: 1753 iterations with 5e-4, 1568-1610 with 1-2 % more or
 * less; its step error, first order, moves by 1-2 % of 0.034 %).  Copy 0 is the scene's
 * own values, and sets nothing. */
static const struct {
  const char *rtol;
  double plastic; /* factor on the case's solver.step_plastic */
} SPREAD[BENCH_MAX_SPREAD] = {
    {"1e-10", 1}, {"1e-11", 1.01}, {"1e-9", 0.99}, {"1e-12", 1.02}, {"1e-8", 0.98}};

/* a and b ("section.key=value", or a bare key) name the same key */
static int same_key(const char *a, const char *b)
{
  return key_len(a) == key_len(b) && !strncmp(a, b, key_len(a));
}

/* Drop r's --set of key (the case's or the user's), for a value that replaces it. */
static void drop_key(bench_run *r, const char *key)
{
  int k = 0;
  for (int i = 0; i < r->n; i++)
    if (!same_key(r->sets[i], key)) r->sets[k++] = r->sets[i];
  r->n = k;
}

/* copy: the spread's copy (0: none) */
static void build_run(bench_run *r, const bench_case *c, const char *const *user, int nuser,
                      int copy)
{
  r->scene = c->scene;
  r->n = 0;
  for (int i = 0; i < 12 && c->sets[i]; i++) {
    int overridden = 0;
    for (int u = 0; u < nuser; u++) overridden |= same_key(user[u], c->sets[i]);
    if (!overridden) r->sets[r->n++] = c->sets[i];
  }
  for (int u = 0; u < nuser; u++) r->sets[r->n++] = user[u];
  r->perturb[0] = r->perturb_step[0] = 0;
  cell_scene sc;
  if (c->steps > 0 && !cell_scene_load(&sc, r->scene, r->n, (char **)r->sets)) {
    /* the values the run would have (the case's, the user's or the defaults), scaled;
     * a control that is off (0) stays off */
    const double v[N_STEP_KEYS] = {sc.compaction_step, sc.unloading_step, sc.ejection_step,
                                   sc.probe_step,      sc.step_plastic,   sc.step_plastic_zone,
                                   sc.step_deqps,      sc.step_dD};
    for (int j = 0; j < N_STEP_KEYS; j++) {
      if (!(v[j] > 0)) continue;
      drop_key(r, STEP_KEYS[j]);
      snprintf(r->step_set[j], sizeof r->step_set[j], "%s=%.10g", STEP_KEYS[j],
               c->steps * v[j]);
      r->sets[r->n++] = r->step_set[j];
    }
  }
  if (copy == 0) return;
  snprintf(r->perturb, sizeof r->perturb, "solver.krylov_rtol=%s", SPREAD[copy].rtol);
  /* the step sizing relative to the value the case runs with (its own, the user's or the
   * default), which then gives way; off (0) stays off */
  if (!cell_scene_load(&sc, r->scene, r->n, (char **)r->sets) && sc.step_plastic > 0) {
    drop_key(r, "solver.step_plastic");
    snprintf(r->perturb_step, sizeof r->perturb_step, "solver.step_plastic=%.10g",
             SPREAD[copy].plastic * sc.step_plastic);
    r->sets[r->n++] = r->perturb_step;
  }
  r->sets[r->n++] = r->perturb;
}

static int cmp_double(const void *a, const void *b)
{
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

/* Run one case in a child; returns the child's exit status, *wall and *maxrss_kb. */
static int run_child(const bench_run *c, const char *out, double *wall, long *maxrss_kb)
{
  double t0 = cell_clock();
  fflush(stdout);
  pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    /* a fresh image of this program (`cellwork run`), not the fork's copy of this process:
     * OpenMP's threads (the assembly) and gmsh's state are not copied by fork, and a
     * forked child's first parallel region would wait for them forever */
    char *argv[6 + 2 * BENCH_MAX_SETS + 1];
    int a = 0;
    argv[a++] = "cellwork";
    argv[a++] = "run";
    argv[a++] = (char *)c->scene;
    argv[a++] = "-o";
    argv[a++] = (char *)out;
    argv[a++] = "--quiet";
    for (int n = 0; n < c->n; n++) {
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
static double case_unit(const bench_run *c, int *nnode)
{
  cell_scene sc;
  *nnode = 0;
  if (cell_scene_load(&sc, c->scene, c->n, (char **)c->sets)) return 0;
  cell_mesh *m = NULL;
  double unit = 0;
  if (!cell_mesh_create(&sc, &m)) {
    *nnode = m->nnode;
    if (cell_model_factor_unit(&sc, m, 7, &unit)) unit = 0;
  }
  cell_mesh_destroy(&m);
  return unit;
}

/* SN and ST of output `out`, where it has them. */
static void read_strengths(const char *out, bench_stats *bs)
{
  int rc = 0;
  hid_t f = -1, res = -1;
  TRY(cell_out_open(out, 0, &f));
  if (!cell_h5_has(f, "results")) goto done;
  TRY(cell_h5_open(out, f, "results", 1, &res));
  for (int i = 0; i < CELL_NRESULTS; i++) {
    const char *name = cell_result_field(i)->name;
    if (!strcmp(name, "SN")) TRY(cell_out_read_result(out, res, i, &bs->sn, &bs->has_sn));
    if (!strcmp(name, "ST")) TRY(cell_out_read_result(out, res, i, &bs->st, &bs->has_st));
  }
done:
  CLOSE(res);
  CLOSE(f);
}

/* unit0, unit1: the unit timed before and after the case.  Their mean is the unit; a
 * difference of more than 20 % says the machine's load changed during the case. */
static void print_case(const char *name, const bench_run *c, const char *out, int rc,
                       double wall, long rss, int hertz, double unit0, bench_stats *bs)
{
  cell_scene sc;
  memset(bs, 0, sizeof *bs);
  if (cell_scene_load(&sc, c->scene, c->n, (char **)c->sets)) return;
  int nnode = 0;
  const double unit1 = case_unit(c, &nnode);
  const double unit = unit0 > 0 && unit1 > 0 ? 0.5 * (unit0 + unit1) : 0;
  bs->ok = rc == 0;
  bs->wall = wall;
  bs->feq = unit > 0 ? wall / unit : NAN;
  printf("\n%s%s%s%s%s  (exit %d, %d dofs, peak memory %.0f MB)\n", name,
         c->perturb[0] ? ", " : "", c->perturb, c->perturb_step[0] ? ", " : "", c->perturb_step,
         rc, 2 * nnode, rss / 1024.0);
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
    bs->iterations += r.iterations;
    bs->increments += r.increments;
    if (r.id == CELL_STAGE_COMPACTION && r.nrow > 0) {
      bs->fy = r.rows[(size_t)(r.nrow - 1) * CELL_H_NCOL + CELL_H_FY];
      bs->has_fy = 1;
    }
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
  if (access(out, R_OK) == 0) read_strengths(out, bs); /* a run that failed may leave none */
}

/* The spread of a case's copies: min, mean and max of its Newton iterations and of its
 * wall time in factorization-equivalents, and of SN and ST where the copies have them
 * (their range also relative to the mean).  A lever is judged against this. */
static void print_spread(const bench_stats *b, int k)
{
  double v[BENCH_MAX_SPREAD];
  const char *what[4] = {"newton iterations", "f-eq", "SN", "ST"};
  printf("  spread over %d copies (solver.krylov_rtol", k);
  for (int i = 0; i < k; i++) printf("%s %s", i ? "," : "", SPREAD[i].rtol);
  printf("; solver.step_plastic times");
  for (int i = 0; i < k; i++) printf("%s %g", i ? "," : "", SPREAD[i].plastic);
  printf("):\n");
  for (int q = 0; q < 4; q++) {
    int n = 0;
    for (int i = 0; i < k; i++) {
      if (!b[i].ok) continue;
      if (q == 0) v[n++] = b[i].iterations;
      if (q == 1 && isfinite(b[i].feq)) v[n++] = b[i].feq;
      if (q == 2 && b[i].has_sn) v[n++] = b[i].sn;
      if (q == 3 && b[i].has_st) v[n++] = b[i].st;
    }
    if (!n) continue;
    double lo = v[0], hi = v[0], sum = 0;
    for (int i = 0; i < n; i++) lo = fmin(lo, v[i]), hi = fmax(hi, v[i]), sum += v[i];
    const double mean = sum / n;
    printf("    %-18s min %-12.6g mean %-12.6g max %-12.6g range %.2f %% of the mean (%d of %d "
           "copies)\n", what[q], lo, mean, hi, mean != 0 ? 100 * (hi - lo) / fabs(mean) : 0.0,
           n, k);
  }
}

/* Speed against step error: the cases of the steps group (every step scaled, the
 * coarsest first, the finest last), the mean over each case's copies, and the differences
 * of SN, ST and Fy from the finest case.  One run of SN scatters by about 0.5 % (README,
 * "The path of an increment"): with one copy a case, differences of that size are noise;
 * `--spread K` averages K copies. */
static void print_steps(const bench_case *cases, int n, bench_stats (*bs)[BENCH_MAX_SPREAD],
                        int k)
{
  double m[BENCH_MAX_CASES][6];
  int ok[BENCH_MAX_CASES];
  for (int i = 0; i < n; i++) {
    double s[6] = {0};
    int c[6] = {0};
    ok[i] = 0;
    for (int j = 0; j < k; j++) {
      const bench_stats *b = &bs[i][j];
      if (!b->ok) continue;
      ok[i]++;
      const double v[6] = {b->increments, b->iterations, b->feq, b->sn, b->st, b->fy};
      const int h[6] = {1, 1, isfinite(b->feq), b->has_sn, b->has_st, b->has_fy};
      for (int q = 0; q < 6; q++)
        if (h[q]) s[q] += v[q], c[q]++;
    }
    for (int q = 0; q < 6; q++) m[i][q] = c[q] ? s[q] / c[q] : NAN;
  }
  const int f = n - 1; /* the finest */
  printf("\n  speed against step error (every step of the scene times the factor; the mean of "
         "%d cop%s each; differences from the finest):\n", k, k == 1 ? "y" : "ies");
  printf("  %7s %6s %7s %7s %9s %9s %9s %8s %8s %8s\n", "factor", "incr", "newton", "f-eq",
         "SN", "ST", "Fy", "dSN %", "dST %", "dFy %");
  for (int i = 0; i < n; i++) {
    if (!ok[i]) {
      printf("  %7g  (no copy completed)\n", cases[i].steps);
      continue;
    }
    printf("  %7g %6.0f %7.0f %7.0f %9.5f %9.6f %9.6f %8.3f %8.3f %8.4f\n", cases[i].steps,
           m[i][0], m[i][1], m[i][2], m[i][3], m[i][4], m[i][5],
           100 * (m[i][3] / m[f][3] - 1), 100 * (m[i][4] / m[f][4] - 1),
           100 * (m[i][5] / m[f][5] - 1));
  }
}

int cell_bench_main(int argc, char **argv)
{
  const char *only = NULL, *user[BENCH_MAX_USER];
  int nuser = 0, spread = 1;
  static const char usage[] = "usage: cellwork bench "
                              "[--only hertz|compaction|pipeline|steps|fine] "
                              "[--spread K] [--set section.key=value ...]\n";
  for (int i = 0; i < argc; i++) {
    if (!strcmp(argv[i], "--only") && i + 1 < argc) {
      only = argv[++i];
    } else if (!strcmp(argv[i], "--spread") && i + 1 < argc) {
      char *e;
      long k = strtol(argv[++i], &e, 10);
      if (*e || k < 1 || k > BENCH_MAX_SPREAD) {
        fprintf(stderr, "cellwork bench: --spread %s: a number of copies from 1 to %d\n%s",
                argv[i], BENCH_MAX_SPREAD, usage);
        return 2;
      }
      spread = (int)k;
    } else if (!strcmp(argv[i], "--set") && i + 1 < argc) {
      const char *kv = argv[++i], *eq = strchr(kv, '=');
      if (!eq || eq == kv || nuser >= BENCH_MAX_USER) {
        fprintf(stderr, "cellwork bench: --set %s: %s\n%s", kv,
                nuser >= BENCH_MAX_USER ? "too many (at most 8)" : "not section.key=value", usage);
        return 2;
      }
      user[nuser++] = kv;
    } else {
      fputs(usage, stderr);
      return 2;
    }
  }
  for (int u = 0; u < nuser && spread > 1; u++)
    if (same_key(user[u], "solver.krylov_rtol")) {
      fprintf(stderr, "cellwork bench: --spread perturbs solver.krylov_rtol itself; do not "
                      "--set it\n");
      return 2;
    }
  /* a --set the scene parser refuses (an unknown key, a bad value) is a usage error here,
   * before any case runs: the user's sets alone on the scene of every group asked for (so
   * that the parser's "--set:K" is the user's K-th) */
  char dir[] = "/tmp/cellwork-bench-XXXXXX";
  if (!mkdtemp(dir)) {
    perror("cellwork bench: mkdtemp");
    return 1;
  }
  static const bench_case hertz[] = {
      {"hertz-cylinder N=360", "tests/scenes/hertz-cylinder.ini",
       {"geometry.hoop_elements=360", "geometry.layer_thickness=0.0043633231", NULL}, 0},
      {"hertz-cylinder N=720", "tests/scenes/hertz-cylinder.ini",
       {"geometry.hoop_elements=720", "geometry.layer_thickness=0.0021816616", NULL}, 0},
      {"hertz-cylinder N=1080", "tests/scenes/hertz-cylinder.ini",
       {"geometry.hoop_elements=1080", "geometry.layer_thickness=0.0014544410", NULL}, 0},
      {"hertz-sphere N=360", "tests/scenes/hertz-sphere.ini",
       {"geometry.hoop_elements=360", "geometry.layer_thickness=0.0043633231", NULL}, 0},
      {"hertz-sphere N=720", "tests/scenes/hertz-sphere.ini",
       {"geometry.hoop_elements=720", "geometry.layer_thickness=0.0021816616", NULL}, 0},
      {"hertz-sphere N=1080", "tests/scenes/hertz-sphere.ini",
       {"geometry.hoop_elements=1080", "geometry.layer_thickness=0.0014544410", NULL}, 0},
  };
  static const bench_case compaction[] = {
      {"compaction RD 0.90 N=120", "studies/default.ini",
       {"geometry.hoop_elements=120", "compaction.rd=0.90", "run.stages=compaction", NULL}, 0},
      {"compaction RD 0.90 N=360", "studies/default.ini",
       {"geometry.hoop_elements=360", "compaction.rd=0.90", "run.stages=compaction", NULL}, 0},
      {"compaction RD 0.90 N=1080", "studies/default.ini",
       {"geometry.hoop_elements=1080", "compaction.rd=0.90", "run.stages=compaction", NULL}, 0},
      {"compaction RD 0.98 N=120", "studies/default.ini",
       {"geometry.hoop_elements=120", "compaction.rd=0.98", "run.stages=compaction", NULL}, 0},
      {"compaction RD 0.98 N=360", "studies/default.ini",
       {"geometry.hoop_elements=360", "compaction.rd=0.98", "run.stages=compaction", NULL}, 0},
      {"compaction RD 0.98 N=1080", "studies/default.ini",
       {"geometry.hoop_elements=1080", "compaction.rd=0.98", "run.stages=compaction", NULL}, 0},
  };
  static const bench_case pipeline[] = {
      {"default pipeline (studies/default.ini, N=360)", "studies/default.ini", {NULL}, 0},
  };
  /* the default life with every step scaled: what a coarser step buys and costs
   * (issue 12's step-convergence table, rerun by anyone) */
  static const bench_case steps[] = {
      {"default pipeline, every step x 4", "studies/default.ini", {NULL}, 4},
      {"default pipeline, every step x 2", "studies/default.ini", {NULL}, 2},
      {"default pipeline, every step x 1", "studies/default.ini", {NULL}, 1},
      {"default pipeline, every step x 1/2", "studies/default.ini", {NULL}, 0.5},
  };
  static const bench_case fine[] = {
      {"fine pipeline (N=1080, RD 0.979, both probes)", "studies/default.ini",
       {"geometry.hoop_elements=1080", "compaction.rd=0.979", NULL}, 0},
  };
#define FITS(a) _Static_assert(sizeof a / sizeof *a <= BENCH_MAX_CASES, #a ": too many cases")
  FITS(hertz);
  FITS(compaction);
  FITS(steps);
#undef FITS
  struct {
    const char *name;
    const bench_case *cases;
    int n, hertz;
  } groups[] = {
      {"hertz", hertz, (int)(sizeof hertz / sizeof *hertz), 1},
      {"compaction", compaction, (int)(sizeof compaction / sizeof *compaction), 0},
      {"pipeline", pipeline, 1, 0},
      {"steps", steps, (int)(sizeof steps / sizeof *steps), 0},
      {"fine", fine, 1, 0},
  };
  int threads = 1;
#ifdef _OPENMP
  threads = omp_get_max_threads();
#endif
  int asked = 0;
  for (size_t g = 0; g < sizeof groups / sizeof *groups; g++) {
    if (only && strcmp(only, groups[g].name)) continue;
    asked++;
    cell_scene sc;
    if (cell_scene_load(&sc, groups[g].cases[0].scene, nuser, (char **)user)) { /* it said why */
      rmdir(dir);
      return 2;
    }
  }
  if (!asked) {
    fprintf(stderr, "cellwork bench: --only %s: no such group\n%s", only, usage);
    rmdir(dir);
    return 2;
  }
  printf("cellwork %s bench: every case is a full run; times in seconds; %d assembly "
         "thread%s (OMP_NUM_THREADS), the unit's factorization on one\n",
         CELLWORK_VERSION, threads, threads == 1 ? "" : "s");
  for (int u = 0; u < nuser; u++)
    printf("  --set %s on every case (the case names give the cases' own settings)\n", user[u]);
  for (size_t g = 0; g < sizeof groups / sizeof *groups; g++) {
    if (only && strcmp(only, groups[g].name)) continue;
    printf("\n== %s ==\n", groups[g].name);
    bench_stats all[BENCH_MAX_CASES][BENCH_MAX_SPREAD];
    for (int i = 0; i < groups[g].n; i++) {
      bench_stats *bs = all[i];
      for (int k = 0; k < spread; k++) {
        bench_run r;
        build_run(&r, &groups[g].cases[i], user, nuser, k);
        char out[512];
        if (k) snprintf(out, sizeof out, "%s/%s-%d-copy%d.h5", dir, groups[g].name, i, k);
        else snprintf(out, sizeof out, "%s/%s-%d.h5", dir, groups[g].name, i);
        double wall = 0;
        long rss = 0;
        int nn;
        const double unit0 = case_unit(&r, &nn);
        int rc = run_child(&r, out, &wall, &rss);
        print_case(groups[g].cases[i].name, &r, out, rc, wall, rss, groups[g].hertz, unit0,
                   &bs[k]);
        fflush(stdout);
      }
      if (spread > 1) print_spread(bs, spread);
      fflush(stdout);
    }
    if (groups[g].cases == steps) print_steps(steps, groups[g].n, all, spread);
    fflush(stdout);
  }
  printf("\n(output files kept in %s)\n", dir);
  return 0;
}
