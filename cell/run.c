/* run.c -- a run: scene -> mesh -> model -> stages -> output file (see cell.h). */
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cell.h"
#include "cw_err.h"
#include "model.h"
#include "stage.h"

/* Interruption without global state: SIGINT and SIGTERM are blocked for the run and
 * polled between increments with sigpending, so the run can finish the increment, write
 * what it has and exit cleanly. */
static int poll_signals(void *ctx)
{
  (void)ctx;
  sigset_t pend;
  if (sigpending(&pend)) return 0;
  return sigismember(&pend, SIGINT) || sigismember(&pend, SIGTERM);
}

typedef struct {
  int tty;
  const char *stage;
} progress_ctx;

static void progress(void *ctx, const cell_stage_record *r, const double *row)
{
  progress_ctx *pc = ctx;
  if (!pc->tty) return;
  fprintf(stderr, "\r%-17s RD %.6f  a/R %.4f  inc %5d  newton %3d  %7.1f s ", pc->stage,
          row[CELL_H_RD], row[CELL_H_A_TOP], (int)row[CELL_H_INCREMENT],
          (int)row[CELL_H_ITERATIONS], row[CELL_H_WALL]);
  (void)r;
}

/* --monitor: one line per step decision (PETSc's -ts_adapt_monitor), on stdout. */
static void monitor(void *ctx, const cell_step_event *ev)
{
  (void)ctx;
  printf("%-16s %5d  %-9s", cell_stage_name(ev->stage), ev->inc, cell_event_name(ev->kind));
  if (ev->kind != CELL_EVENT_REMEDY && ev->kind != CELL_EVENT_END)
    printf("  %s %.4e R  next %.4e R  %2d iterations", ev->arc ? "arc " : "step", ev->size,
           ev->next, ev->iterations);
  if (ev->what) printf("  %s", ev->what);
  putchar('\n');
  fflush(stdout);
}

/* --monitor newton: also one line per Newton iterate (PETSc's -snes_monitor): what the
 * iterate's assembly shows, and what led to it. */
static void newton_monitor(void *ctx, cell_stage_id stage, int inc, const cell_newton_iterate *it)
{
  (void)ctx;
  static const char *const led[] = {[CELL_ITERATE_UPDATE] = "update",
                                    [CELL_ITERATE_BACKTRACK] = "backtrack",
                                    [CELL_ITERATE_RELEASE] = "release"};
  printf("%-16s %5d  newton     it %2d  |r| %.3e  %-9s", cell_stage_name(stage), inc,
         it->iteration, it->residual, led[it->kind]);
  if (it->kind == CELL_ITERATE_RELEASE) printf("          tied -%-3d", it->released);
  else printf(" s %.3f  tied +%-3d", it->step, it->activated);
  printf("  tied %4d  plastic %6d  worst ", it->tied, it->plastic);
  if (it->node >= 0) printf("node %d\n", it->node);
  else printf("plane\n");
  fflush(stdout);
}

/* The record of stage id, if the stage ended as intended (a stopped unloading has no
 * springback, a stopped ejection no residual contact ratios). */
static const cell_stage_record *find_rec(const cell_stage_record *recs, int n, cell_stage_id id)
{
  for (int i = 0; i < n; i++)
    if (recs[i].id == id && recs[i].nrow > 0 && recs[i].status == 0) return &recs[i];
  return NULL;
}

/* A probe gives a strength if it ended as intended, or if it stopped after its force had
 * clearly passed its peak (dropped by 5 % from it): the peak is then known. */
static const cell_stage_record *find_probe(const cell_stage_record *recs, int n,
                                           cell_stage_id id, int col)
{
  for (int i = 0; i < n; i++) {
    const cell_stage_record *r = &recs[i];
    if (r->id != id || r->nrow == 0) continue;
    if (r->status == 0) return r;
    double peak = 0, last = -r->rows[(size_t)(r->nrow - 1) * CELL_H_NCOL + col];
    for (int k = 0; k < r->nrow; k++) peak = fmax(peak, -r->rows[(size_t)k * CELL_H_NCOL + col]);
    if (peak > 0 && last < 0.95 * peak) return r;
  }
  return NULL;
}

static const double *last_row(const cell_stage_record *r)
{
  return r->rows + (size_t)(r->nrow - 1) * CELL_H_NCOL;
}

void cell_results_compute(const cell_scene *sc, const cell_stage_record *recs, int n,
                          cell_results *res)
{
  memset(res, 0, sizeof *res);
  const double scale = sc->radius * (sc->sigma_y > 0 ? sc->sigma_y : 1);
  const cell_stage_record *c = find_rec(recs, n, CELL_STAGE_COMPACTION);
  const cell_stage_record *u = find_rec(recs, n, CELL_STAGE_UNLOADING);
  const cell_stage_record *e = find_rec(recs, n, CELL_STAGE_EJECTION);
  const cell_stage_record *pn = find_probe(recs, n, CELL_STAGE_PROBE_NORMAL, CELL_H_FY);
  const cell_stage_record *pt = find_probe(recs, n, CELL_STAGE_PROBE_TRANSVERSE, CELL_H_FX);
  if (c) {
    const double *l = last_row(c);
    res->Rx_compacted = l[CELL_H_A_TOP] / l[CELL_H_LX];
    res->Ry_compacted = l[CELL_H_A_SIDE] / l[CELL_H_LY];
    res->has_R_compacted = 1;
    /* peak mean contact stress of the top contact: F / (a sigma_y) in plane strain
     * (quarter reaction over the half width), F / (pi a^2 sigma_y) in axisymmetry */
    double peak = 0;
    for (int i = 0; i < c->nrow; i++) {
      const double *rw = c->rows + (size_t)i * CELL_H_NCOL;
      double a = rw[CELL_H_A_TOP];
      if (a <= 0) continue;
      double area = sc->kind == CW_AXISYMMETRIC ? M_PI * a * a : a;
      peak = fmax(peak, rw[CELL_H_FY] / (area * (sc->sigma_y > 0 ? sc->sigma_y : 1)));
    }
    res->peak_compaction_stress = peak;
    res->has_peak_stress = peak > 0;
  }
  if (u) {
    const double *f = u->rows, *l = last_row(u);
    res->springback = (l[CELL_H_LY] - f[CELL_H_LY]) / sc->radius;
    res->has_springback = 1;
    res->side_load_after_unloading = l[CELL_H_FX] / scale;
    res->has_side_load = 1;
    res->Rx_unloaded = l[CELL_H_A_TOP] / l[CELL_H_LX];
    res->Ry_unloaded = l[CELL_H_A_SIDE] / l[CELL_H_LY];
    res->has_R_unloaded = 1;
  }
  if (e) {
    const double *l = last_row(e);
    res->Rx = l[CELL_H_A_TOP] / l[CELL_H_LX];
    res->Ry = l[CELL_H_A_SIDE] / l[CELL_H_LY];
    res->has_R = 1;
  }
  /* strengths: the peak tensile reaction of the driven plane (compressive positive in
   * the history, so tension is -F), per unit thickness over R sigma_y */
  if (pn) {
    double peak = 0;
    for (int i = 0; i < pn->nrow; i++) peak = fmax(peak, -pn->rows[(size_t)i * CELL_H_NCOL + CELL_H_FY]);
    res->SN = peak / scale;
    res->has_SN = 1;
  }
  if (pt) {
    double peak = 0;
    for (int i = 0; i < pt->nrow; i++) peak = fmax(peak, -pt->rows[(size_t)i * CELL_H_NCOL + CELL_H_FX]);
    res->ST = peak / scale;
    res->has_ST = 1;
  }
  /* a compact without tensile strength has no anisotropy ratio: null, never NaN */
  /* (a compact whose probes carry no more than round-off -- 1e-8 R sigma_y -- has no
   * tensile strength) */
  if (res->has_SN && res->has_ST && res->SN > 1e-8) {
    res->ST_over_SN = res->ST / res->SN;
    res->has_ratio = 1;
  }
  int failed = 0;
  for (int i = 0; i < n; i++)
    if (recs[i].nrow > 0) failed = (int)last_row(&recs[i])[CELL_H_FAILED];
  res->failed_layer_elements = failed;
}

/* Do two paths name the same file (the output must never truncate the restart source)? */
static int same_file(const char *a, const char *b)
{
  struct stat sa, sb;
  if (!strcmp(a, b)) return 1;
  if (stat(a, &sa) || stat(b, &sb)) return 0;
  return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

/* The stages this run runs (those after the restart point), defined for scene sc; 0 or
 * an exit status after a message. */
static int plan(const cell_run_opts *o, const cell_scene *sc, cell_stage_id *from_id,
                cell_stage_def *defs, int *nrun)
{
  *from_id = CELL_STAGE_COUNT;
  *nrun = 0;
  if (o->from_stage && cell_stage_by_name(o->from_stage, from_id)) {
    fprintf(stderr, "cellwork: --from %s:%s: unknown stage '%s'\n", o->from_file, o->from_stage,
            o->from_stage);
    return CELL_EXIT_INPUT;
  }
  if (o->from_stage && cell_stage_is_probe(*from_id)) {
    fprintf(stderr, "cellwork: --from %s:%s: a probe's end starts nothing; restart from the "
            "stage before the probes\n", o->from_file, o->from_stage);
    return CELL_EXIT_INPUT;
  }
  for (int i = 0; i < sc->n_stages; i++) {
    /* done in the source run */
    if (o->from_stage && cell_stage_rank(sc->stages[i]) <= cell_stage_rank(*from_id)) continue;
    if (cell_stage_define(sc, sc->stages[i], &defs[*nrun])) {
      fprintf(stderr, "cellwork: %s: [run] stages: stage '%s' cannot run in this scene\n",
              sc->path, cell_stage_name(sc->stages[i]));
      return CELL_EXIT_INPUT;
    }
    (*nrun)++;
  }
  if (o->from_file && same_file(o->from_file, o->out)) {
    fprintf(stderr, "cellwork: --from %s: the output must be another file\n", o->from_file);
    return CELL_EXIT_INPUT;
  }
  return 0;
}

/* A run in progress: its model, the records of its stages (copied and run), the state
 * the probes start from. */
typedef struct {
  const cell_run_opts *o;
  cell_mesh *mesh;
  cell_model *md;
  cell_stage_record recs[2 * CELL_MAX_STAGES];
  int nrec, order;
  cell_checkpoint base;
  int have_base;
  double t0;
  progress_ctx pc;
} run_ctx;

/* The source run's stages up to the restart point come along, so that the new file (and
 * its results) describe the whole life. */
static int copy_source(run_ctx *c, cell_stage_id from_id)
{
  const cell_run_opts *o = c->o;
  for (int i = 0; i < CELL_STAGE_COUNT; i++) {
    cell_stage_id id = (cell_stage_id)i;
    if (cell_stage_rank(id) > cell_stage_rank(from_id)) continue;
    cell_stage_record *r = &c->recs[c->nrec];
    r->id = id;
    int rc = cell_output_read_stage(o->from_file, cell_stage_name(id), r);
    /* a damaged source is bad input, as for its checkpoint */
    if (rc < 0) return rc == CW_ERR_INPUT ? CELL_EXIT_INPUT : CELL_EXIT_ERROR;
    if (rc > 0) continue;
    if (cell_output_copy_stage(o->from_file, o->out, cell_stage_name(id))) return CELL_EXIT_ERROR;
    c->nrec++;
    c->order++;
  }
  return 0;
}

/* Run stage d, write it, and keep the state the probes start from.  0, or an exit status
 * (CELL_EXIT_STOPPED, _SIGNAL: the record says why); *end: the run ends here. */
static int run_stage(run_ctx *c, const cell_stage_def *d, int *end)
{
  const cell_run_opts *o = c->o;
  *end = 0;
  /* both probes start from one state: the end of the last stage that is not a probe */
  if (cell_stage_is_probe(d->id) && c->have_base && cell_model_load(c->md, &c->base))
    return *end = 1, CELL_EXIT_ERROR;
  cell_stage_record *r = &c->recs[c->nrec];
  if (cell_record_init(r, d->id, c->mesh->n_arc)) return *end = 1, CELL_EXIT_ERROR;
  c->nrec++;
  c->pc.stage = cell_stage_name(d->id);
  const cell_stage_hooks hk = {.t_run0 = c->t0, .progress = progress, .pctx = &c->pc,
                               .interrupted = poll_signals,
                               .monitor = o->monitor ? monitor : NULL,
                               .newton = o->monitor > 1 ? newton_monitor : NULL};
  int rc = cell_stage_run(c->md, d, &hk, r);
  if (c->pc.tty) fprintf(stderr, "\n");
  if (rc < 0 || cell_output_write_stage(o->out, c->mesh, r, c->order++))
    return *end = 1, CELL_EXIT_ERROR;
  if (!o->quiet)
    fprintf(stderr, "cellwork: %s: %s (%s), %d increments, %d Newton iterations, %.1f s\n",
            cell_stage_name(d->id), r->status ? "stopped" : "converged", r->reason,
            r->increments, r->iterations, r->t_wall);
  if (!cell_stage_is_probe(d->id)) {
    cell_checkpoint_free(&c->base);
    if (cell_checkpoint_copy(&c->base, &r->ck)) return *end = 1, CELL_EXIT_ERROR;
    c->have_base = 1;
  }
  /* the fields went to the file; keep the history for the results */
  cell_record_drop_frames(r);
  if (!r->status) return 0;
  const int st = r->end == CELL_REASON_INTERRUPTED ? CELL_EXIT_SIGNAL : CELL_EXIT_STOPPED;
  /* a probe that stops leaves the other one its own start (the same ejected state): it
   * still runs; any other stage that stops ends the run */
  *end = st == CELL_EXIT_SIGNAL || !cell_stage_is_probe(d->id);
  return st;
}

int cell_run(const cell_run_opts *o)
{
  /* from here on SIGINT and SIGTERM are polled, never fatal: nothing is half written */
  sigset_t block;
  sigemptyset(&block);
  sigaddset(&block, SIGINT);
  sigaddset(&block, SIGTERM);
  sigprocmask(SIG_BLOCK, &block, NULL);
  cell_scene sc;
  if (cell_scene_load(&sc, o->scene_path, o->nsets, o->sets)) return CELL_EXIT_INPUT;
  cell_stage_id from_id;
  cell_stage_def defs[CELL_MAX_STAGES];
  int nrun;
  int exit_status = plan(o, &sc, &from_id, defs, &nrun);
  if (exit_status) return exit_status;

  run_ctx *c = calloc(1, sizeof *c);
  if (!c) return CELL_EXIT_ERROR;
  c->o = o;
  c->t0 = cell_clock();
  c->pc.tty = !o->quiet && isatty(2);
  if (cell_mesh_create(&sc, &c->mesh) || cell_model_create(&sc, c->mesh, &c->md)) {
    exit_status = CELL_EXIT_ERROR;
    goto out;
  }
  if (o->from_stage) {
    c->have_base = 1;
    if (cell_output_read_checkpoint(o->from_file, o->from_stage, c->mesh, &c->base) ||
        cell_model_load(c->md, &c->base)) {
      exit_status = CELL_EXIT_INPUT;
      goto out;
    }
  }
  if (poll_signals(NULL)) {
    exit_status = CELL_EXIT_SIGNAL;
    goto out;
  }
  if (cell_output_create(o->out, &sc, c->mesh, CELLWORK_VERSION)) {
    exit_status = CELL_EXIT_ERROR;
    goto out;
  }
  if (o->from_stage && (exit_status = copy_source(c, from_id))) goto out;
  for (int i = 0, end = 0; i < nrun && !end; i++) {
    int st = run_stage(c, &defs[i], &end);
    if (st) exit_status = st;
    if (st == CELL_EXIT_ERROR) goto out;
  }
  cell_results res;
  cell_results_compute(&sc, c->recs, c->nrec, &res);
  if (cell_output_write_results(o->out, &res)) exit_status = CELL_EXIT_ERROR;

out:
  for (int i = 0; i < c->nrec; i++) cell_record_free(&c->recs[i]);
  cell_checkpoint_free(&c->base);
  cell_model_destroy(&c->md);
  cell_mesh_destroy(&c->mesh);
  free(c);
  return exit_status;
}
