/* run.c -- a run: scene -> mesh -> model -> stages -> output file (see cell.h). */
#define _GNU_SOURCE /* usleep */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "cell.h"
#include "cw_err.h"
#include "model.h"
#include "output.h"
#include "stage.h"

/* ---- signals ---------------------------------------------------------------------------

 * SIGINT and SIGTERM are blocked in every thread of the run (OpenMP's and gmsh's inherit
 * the mask) and taken by one watcher thread with sigwait, so no handler runs in the
 * middle of anything.  The watcher raises `got`; the stepper polls it between increments
 * and Newton at every iteration, and the run then writes the stage so far and exits 130.
 * Where nothing polls -- parsing, meshing in gmsh, a long factorization -- the watcher
 * ends the process itself 0.7 s after the signal (issue 13: exit within a second).  That
 * is safe at any moment: every change of the output is a copy renamed over it
 * (output_txn.c), so the file on disk is always a complete version; the watcher removes
 * the unfinished copy and the writer's lock. */
typedef struct {
  sigset_t set;
  pthread_t th;
  int started;
  atomic_int got;
  atomic_int answered; /* the run has seen `got` and is writing what it has, or ending */
  char part[4096 + 8], lock[4096 + 8], rpart[4096 + 16];
} run_signals;

static void say(const char *s) { (void)!write(2, s, strlen(s)); }

static void *watch(void *arg)
{
  run_signals *rs = arg;
  int sig = 0;
  if (sigwait(&rs->set, &sig) != 0) return NULL;
  atomic_store(&rs->got, sig);
  /* usleep is a cancellation point: the run ends and cancels this thread.  A run that
   * has answered (it writes the interrupted stage) is let finish: that write is what
   * the signal asks for (a review found the stage lost when it took longer than this) */
  for (int i = 0; i < 70 || atomic_load(&rs->answered); i++) usleep(10000);
  say(sig == SIGINT ? "cellwork: interrupted (SIGINT): ending now; the output holds what was "
                      "complete\n"
                    : "cellwork: interrupted (SIGTERM): ending now; the output holds what was "
                      "complete\n");
  if (rs->part[0]) unlink(rs->part);
  if (rs->rpart[0]) unlink(rs->rpart);
  if (rs->lock[0]) unlink(rs->lock);
  _exit(CELL_EXIT_SIGNAL);
}

static int signals_start(run_signals *rs)
{
  sigemptyset(&rs->set);
  sigaddset(&rs->set, SIGINT);
  sigaddset(&rs->set, SIGTERM);
  if (pthread_sigmask(SIG_BLOCK, &rs->set, NULL) != 0) return -1;
  if (pthread_create(&rs->th, NULL, watch, rs) != 0) return -1;
  rs->started = 1;
  return 0;
}

static void signals_stop(run_signals *rs)
{
  if (!rs->started) return;
  atomic_store(&rs->answered, 1); /* the run is over: nothing for the watcher to force */
  pthread_cancel(rs->th);
  pthread_join(rs->th, NULL);
  rs->started = 0;
}

static int poll_signals(void *ctx)
{
  run_signals *rs = ctx;
  if (atomic_load(&rs->got) == 0) return 0;
  atomic_store(&rs->answered, 1);
  return 1;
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
                                    [CELL_ITERATE_RELEASE] = "release",
                                    [CELL_ITERATE_PATCH] = "patch"};
  printf("%-16s %5d  newton     it %2d  |r| %.3e  %-9s", cell_stage_name(stage), inc,
         it->iteration, it->residual, led[it->kind]);
  if (it->kind == CELL_ITERATE_RELEASE) printf("          tied -%-3d", it->released);
  else if (it->kind == CELL_ITERATE_PATCH) printf(" eq %-5d tied +0  ", it->patch_eq);
  else printf(" s %.3f  tied +%-3d", it->step, it->activated);
  printf("  tied %4d  plastic %6d  worst ", it->tied, it->plastic);
  char worst[24] = "plane";
  if (it->node >= 0) snprintf(worst, sizeof worst, "node %d", it->node);
  /* the update's largest nodal move, in half elements, before the limit shortened it */
  if (it->moved >= 0) printf("%-11s  du %9.3g h/2 node %d\n", worst, it->reach, it->moved);
  else if (it->kind == CELL_ITERATE_PATCH) printf("%-11s  local %d\n", worst, it->patch_updates);
  else printf("%s\n", worst);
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
  /* the force unit: R sigma_y per unit thickness in plane strain, R^2 sigma_y for the
   * whole axisymmetric force (README; R alone left the axisymmetric SN, ST and side load
   * growing with R: tests/cell/test_scale.c) */
  const double scale = sc->radius * (sc->kind == CW_AXISYMMETRIC ? sc->radius : 1) *
                       (sc->sigma_y > 0 ? sc->sigma_y : 1);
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
   * the history, so tension is -F), in the force unit */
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

/* A path the run will write: empty, too long, a directory or a device (/dev/null: HDF5
 * then fails at close, issue 13 defect 1), or one of the files the run reads (the scene,
 * the restart source: defect 4, `-o s.ini` turned the scene into an HDF5 file) is refused
 * before any work.  Whether its directory exists and takes files is found by creating the
 * writer's lock there (cell_out_lock). */
static int check_out_path(const cell_run_opts *o, const char *what, const char *p)
{
  struct stat st;
  const char *base = strrchr(p, '/');
  base = base ? base + 1 : p;
  if (!*p) return fprintf(stderr, "cellwork: -o: an empty path\n"), CELL_EXIT_INPUT;
  if (!*base || !strcmp(base, ".") || !strcmp(base, ".."))
    return fprintf(stderr, "cellwork: %s %s: a directory, not a file\n", what, p), CELL_EXIT_INPUT;
  /* the longest name written is the path with ".resume.part" */
  if (strlen(p) + 16 >= PATH_MAX || strlen(base) + 16 > NAME_MAX)
    return fprintf(stderr, "cellwork: %s %s: the path is too long\n", what, p), CELL_EXIT_INPUT;
  if (stat(p, &st) == 0 && !S_ISREG(st.st_mode)) {
    fprintf(stderr, "cellwork: %s %s: %s, not a regular file\n", what, p,
            S_ISDIR(st.st_mode) ? "a directory" : "a device or special file");
    return CELL_EXIT_INPUT;
  }
  if (o->scene_path && same_file(p, o->scene_path)) {
    fprintf(stderr, "cellwork: %s %s: that is the scene this run reads\n", what, p);
    return CELL_EXIT_INPUT;
  }
  if (o->from_file && same_file(p, o->from_file)) {
    fprintf(stderr, "cellwork: %s %s: that is the --from file this run reads: the output "
            "must be another file\n", what, p);
    return CELL_EXIT_INPUT;
  }
  /* the siblings are created or truncated: through a link that would write elsewhere (the
   * output itself is replaced by a rename, which replaces a link, not its target) */
  if (strcmp(what, "-o") && lstat(p, &st) == 0 && S_ISLNK(st.st_mode)) {
    fprintf(stderr, "cellwork: %s %s: a symbolic link, not a file\n", what, p);
    return CELL_EXIT_INPUT;
  }
  return 0;
}

/* Every path the run writes: the output, its XDMF companion, the working copy and the
 * lock beside it. */
static int check_paths(const cell_run_opts *o)
{
  char x[PATH_MAX + 16];
  int st = check_out_path(o, "-o", o->out);
  if (st) return st;
  if (cell_output_xdmf_path(o->out, x, sizeof x))
    return fprintf(stderr, "cellwork: -o %s: the path is too long\n", o->out), CELL_EXIT_INPUT;
  if ((st = check_out_path(o, "-o's XDMF companion", x))) return st;
  char xt[PATH_MAX + 32];
  snprintf(xt, sizeof xt, "%s.tmp", x);
  if ((st = check_out_path(o, "-o's XDMF working copy", xt))) return st;
  snprintf(x, sizeof x, "%s.part", o->out);
  if ((st = check_out_path(o, "-o's working copy", x))) return st;
  snprintf(x, sizeof x, "%s.lock", o->out);
  if ((st = check_out_path(o, "-o's lock", x))) return st;
  snprintf(x, sizeof x, "%s.resume", o->out);
  if ((st = check_out_path(o, "-o's checkpoint", x))) return st;
  snprintf(x, sizeof x, "%s.resume.part", o->out);
  if ((st = check_out_path(o, "-o's checkpoint working copy", x))) return st;
  if (o->from_file) {
    struct stat fs;
    if (stat(o->from_file, &fs) != 0 || !S_ISREG(fs.st_mode)) {
      fprintf(stderr, "cellwork: --from %s: %s\n", o->from_file,
              errno == ENOENT ? "no such file" : "not a regular file");
      return CELL_EXIT_INPUT;
    }
  }
  return 0;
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
  return 0;
}

/* A run in progress: its model, the records of its stages (copied and run), the state
 * the probes start from, the writer's lock and the signal watcher. */
typedef struct {
  const cell_run_opts *o;
  const cell_scene *sc;
  cell_mesh *mesh;
  cell_model *md;
  cell_stage_record recs[2 * CELL_MAX_STAGES];
  int nrec, order;
  cell_checkpoint base;
  int have_base;
  double t0;
  progress_ctx pc;
  cell_out_lock_t lock;
  run_signals sig;
  /* checkpoints of the running stage: the last write of the file (a checkpoint is due
   * run.checkpoint_every seconds after it), a failed one said once */
  double last_write;
  int ckpt_warned;
  char run_id[64];        /* the output's run_id, which its checkpoints carry */
  /* --resume: the checkpoint of the first stage to run, if the file has one */
  cell_stage_record resume_rec;
  cell_resume resume;
  int have_resume;
} run_ctx;

/* ---- checkpoints of the running stage (issue 13) ------------------------------------------

 * Written as /stages/<name>.resume (output.h) at the first clean point -- between two
 * increments -- run.checkpoint_every seconds after the last write of the file, and when
 * a signal stops the stage (its last clean point).  A write copies the whole file
 * (output_txn.c): 17 MB for the default scene's whole life, some 20 ms, so once a minute
 * costs nothing measurable.  A checkpoint that cannot be written (a full disk) leaves the
 * file as it was, with the one before: the run says so once and goes on, since the
 * stage itself may still be written when it ends. */
static void remove_checkpoint(const char *out)
{
  char p[4096 + 16];
  snprintf(p, sizeof p, "%s.resume", out);
  unlink(p);
}

/* A name for this run, which its checkpoints carry: a checkpoint left by another run on the
 * same path is never taken for this one's. */
static void make_run_id(char *buf, size_t n)
{
  struct timespec t;
  clock_gettime(CLOCK_REALTIME, &t);
  snprintf(buf, n, "%lld.%09ld-%d", (long long)t.tv_sec, t.tv_nsec, (int)getpid());
}

static int checkpoint_due(void *ctx)
{
  const run_ctx *c = ctx;
  return cell_clock() - c->last_write >= c->sc->checkpoint_every;
}

static int checkpoint(void *ctx, const cell_stage_record *r, const cell_resume *rs)
{
  run_ctx *c = ctx;
  int rc = cell_output_write_checkpoint(c->o->out, c->run_id, c->mesh, r, rs, c->order);
  c->last_write = cell_clock();
  if (rc == CW_ERR_MEM) return rc;
  if (rc < 0 && !c->ckpt_warned) {
    fprintf(stderr, "cellwork: %s: the checkpoint of %s after increment %d was not written "
            "(above); the run goes on, and --resume would go on from the one before\n",
            c->o->out, cell_stage_name(r->id),
            r->nrow > 0 ? (int)r->rows[(size_t)(r->nrow - 1) * CELL_H_NCOL + CELL_H_INCREMENT] : 0);
    c->ckpt_warned = 1;
  }
  return 0;
}

/* The source run's stages up to the restart point come along, so that the new file (and
 * its results) describe the whole life.  They are read -- and so checked: shapes, finite
 * values -- before the output is created, so that a damaged source leaves nothing.  From
 * path: the source (run --from), or the output that holds their copies (--resume). */
static int read_source(run_ctx *c, const char *path, cell_stage_id from_id)
{
  for (int i = 0; i < CELL_STAGE_COUNT; i++) {
    cell_stage_id id = (cell_stage_id)i;
    if (cell_stage_rank(id) > cell_stage_rank(from_id)) continue;
    cell_stage_record *r = &c->recs[c->nrec];
    r->id = id;
    int rc = cell_output_read_stage(path, cell_stage_name(id), r);
    /* a damaged source is bad input, as for its checkpoint */
    if (rc < 0) return rc == CW_ERR_INPUT ? CELL_EXIT_INPUT : CELL_EXIT_ERROR;
    if (rc > 0) continue;
    c->nrec++;
  }
  return 0;
}

static int copy_source(run_ctx *c)
{
  for (int i = 0; i < c->nrec; i++) {
    if (cell_output_copy_stage(c->o->from_file, c->o->out, cell_stage_name(c->recs[i].id)))
      return CELL_EXIT_ERROR;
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
  cell_stage_record *r = &c->recs[c->nrec];
  const int resumed = c->have_resume;
  if (resumed) {
    /* the stage goes on from its checkpoint, which holds its own state */
    *r = c->resume_rec;
    memset(&c->resume_rec, 0, sizeof c->resume_rec);
    c->have_resume = 0;
  } else {
    /* both probes start from one state: the end of the last stage that is not a probe */
    if (cell_stage_is_probe(d->id) && c->have_base && cell_model_load(c->md, &c->base))
      return *end = 1, CELL_EXIT_ERROR;
    if (cell_record_init(r, d->id, c->mesh->n_arc)) return *end = 1, CELL_EXIT_ERROR;
  }
  c->nrec++;
  c->pc.stage = cell_stage_name(d->id);
  const cell_stage_hooks hk = {.t_run0 = c->t0, .progress = progress, .pctx = &c->pc,
                               .interrupted = poll_signals, .ictx = &c->sig,
                               .monitor = o->monitor ? monitor : NULL,
                               .newton = o->monitor > 1 ? newton_monitor : NULL,
                               .checkpoint_due = checkpoint_due, .checkpoint = checkpoint,
                               .cctx = c};
  int rc = resumed ? cell_stage_resume(c->md, d, &hk, r, &c->resume)
                   : cell_stage_run(c->md, d, &hk, r);
  cell_resume_free(&c->resume);
  if (c->pc.tty) fprintf(stderr, "\n");
  if (rc == CW_ERR_INPUT) {
    /* a checkpoint that does not fit this run (the message above): nothing written */
    fprintf(stderr, "cellwork: %s.resume cannot be continued from; remove it, and --resume "
            "starts %s again from its start\n", o->out, cell_stage_name(d->id));
    return *end = 1, CELL_EXIT_INPUT;
  }
  if (rc < 0 || cell_output_write_stage(o->out, c->mesh, r, c->order++))
    return *end = 1, CELL_EXIT_ERROR;
  c->last_write = cell_clock();
  /* the stage is in the file: its checkpoint is done with, unless a signal stopped it */
  if (r->end != CELL_REASON_INTERRUPTED) remove_checkpoint(o->out);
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

/* The run's setup: everything that is checked or built before the output is written.
 * 0 or an exit status (nothing written). */
static int setup(run_ctx *c, cell_scene *sc, cell_stage_id *from_id, cell_stage_def *defs,
                 int *nrun)
{
  const cell_run_opts *o = c->o;
  if (cell_scene_load(sc, o->scene_path, o->nsets, o->sets)) return CELL_EXIT_INPUT;
  int st = plan(o, sc, from_id, defs, nrun);
  if (!st) st = check_paths(o);
  if (st) return st;
  if (cell_out_lock(o->out, &c->lock)) return CELL_EXIT_INPUT;
  snprintf(c->sig.lock, sizeof c->sig.lock, "%s", c->lock.path);
  if (poll_signals(&c->sig)) return CELL_EXIT_SIGNAL;
  if (cell_mesh_create(sc, &c->mesh) || cell_model_create(sc, c->mesh, &c->md))
    return CELL_EXIT_ERROR;
  if (poll_signals(&c->sig)) return CELL_EXIT_SIGNAL;
  if (o->from_stage) {
    c->have_base = 1;
    int e = cell_output_read_checkpoint(o->from_file, o->from_stage, c->mesh, &c->base);
    if (e) return e == CW_ERR_INPUT ? CELL_EXIT_INPUT : CELL_EXIT_ERROR;
    if (cell_model_load(c->md, &c->base)) return CELL_EXIT_INPUT;
    if ((st = read_source(c, o->from_file, *from_id))) return st;
  }
  if (poll_signals(&c->sig)) return CELL_EXIT_SIGNAL;
  return 0;
}

/* ---- --resume ----------------------------------------------------------------------------

 * The file says how far the run got: its stages, in the scene's order, each either done
 * (written, and not stopped by a signal) or not; the first that is not done runs again --
 * from its checkpoint (OUT.resume, output.h) when there is one, else from its start
 * (the end of the stage before, as a run --from starts) -- and the rest after it.  The
 * stages done are read back as they are, for the results and as the state the next
 * stages start from; the run ends as the uninterrupted run would have (a stage stopped
 * short of its end, not a probe, ends it). */

/* A text list of the stages of recs (",", at most n chars) */
static void done_list(const run_ctx *c, char *buf, size_t n)
{
  buf[0] = '\0';
  for (int i = 0; i < c->nrec; i++) {
    size_t l = strlen(buf);
    snprintf(buf + l, n - l, "%s%s", i ? ", " : "", cell_stage_name(c->recs[i].id));
  }
  if (!c->nrec) snprintf(buf, n, "none");
}

static int setup_resume(run_ctx *c, cell_scene *sc, cell_stage_def *defs, int *nrun, int *status)
{
  const cell_run_opts *o = c->o;
  struct stat st;
  *nrun = 0;
  *status = 0;
  if (stat(o->out, &st) != 0 || !S_ISREG(st.st_mode)) {
    fprintf(stderr, "cellwork: --resume %s: %s\n", o->out,
            errno == ENOENT ? "no such file" : "not a regular file");
    return CELL_EXIT_INPUT;
  }
  /* the paths it writes, as a run's; then the writer's lock: no other run may write the
   * file while this one reads it */
  int e = check_paths(o);
  if (e) return e;
  if (cell_out_lock(o->out, &c->lock)) return CELL_EXIT_INPUT;
  snprintf(c->sig.lock, sizeof c->sig.lock, "%s", c->lock.path);
  char version[64], from[64];
  e = cell_output_read_scene(o->out, sc, version, sizeof version, from, sizeof from, c->run_id,
                             sizeof c->run_id);
  if (e) return e == CW_ERR_INPUT ? CELL_EXIT_INPUT : CELL_EXIT_ERROR; /* (out of memory: 1) */
  if (strcmp(version, CELLWORK_VERSION)) {
    fprintf(stderr, "cellwork: --resume %s: written by cellwork %s, this is %s: a run goes on "
            "only with the program that began it\n", o->out, version, CELLWORK_VERSION);
    return CELL_EXIT_INPUT;
  }
  cell_stage_id from_id = CELL_STAGE_COUNT;
  if (from[0] && cell_stage_by_name(from, &from_id)) {
    fprintf(stderr, "cellwork: --resume %s: restart_from \"%s\" is not a stage\n", o->out, from);
    return CELL_EXIT_INPUT;
  }
  if (poll_signals(&c->sig)) return CELL_EXIT_SIGNAL;
  if (cell_mesh_create(sc, &c->mesh) || cell_model_create(sc, c->mesh, &c->md))
    return CELL_EXIT_ERROR;
  if (poll_signals(&c->sig)) return CELL_EXIT_SIGNAL;
  /* A restart (run --from) began with the source's stages up to its restart stage copied
   * in, and that stage's end as its state: the same again, from the copies, whether or not
   * the scene's stage list names them (a probe alone from an ejected state does not).
   * Before session 20 only the listed stages were read back: such a probe started again
   * from the undeformed cell, and the results lost the copied stages' springback and
   * contact radii. */
  if (from[0]) {
    const int rs = read_source(c, o->out, from_id);
    if (rs) return rs;
    c->order += c->nrec;
    e = cell_output_read_checkpoint(o->out, from, c->mesh, &c->base);
    if (e) return e == CW_ERR_INPUT ? CELL_EXIT_INPUT : CELL_EXIT_ERROR;
    c->have_base = 1;
  }
  double wall = 0; /* the history's wall time where the run stopped */
  int i = 0, ended = 0;
  for (; i < sc->n_stages && !ended; i++) {
    const cell_stage_id id = sc->stages[i];
    const char *name = cell_stage_name(id);
    /* copied from the source of a restart, never run by this run: read above */
    if (from[0] && cell_stage_rank(id) <= cell_stage_rank(from_id)) continue;
    cell_stage_record *r = &c->recs[c->nrec];
    int rc = cell_output_read_stage(o->out, name, r);
    if (rc < 0) return rc == CW_ERR_INPUT ? CELL_EXIT_INPUT : CELL_EXIT_ERROR;
    if (rc > 0 || r->end == CELL_REASON_INTERRUPTED) {
      if (rc == 0) cell_record_free(r);
      break; /* the first stage to run */
    }
    c->nrec++;
    c->order++;
    if (r->nrow > 0) wall = fmax(wall, r->rows[(size_t)(r->nrow - 1) * CELL_H_NCOL + CELL_H_WALL]);
    if (!cell_stage_is_probe(id)) {
      cell_checkpoint_free(&c->base);
      e = cell_output_read_checkpoint(o->out, name, c->mesh, &c->base);
      if (e) return e == CW_ERR_INPUT ? CELL_EXIT_INPUT : CELL_EXIT_ERROR;
      c->have_base = 1;
    }
    if (r->status) {
      /* as run_stage: a stage that stopped ends the run, unless it is a probe */
      *status = CELL_EXIT_STOPPED;
      ended = !cell_stage_is_probe(id);
    }
  }
  if (c->have_base && cell_model_load(c->md, &c->base)) return CELL_EXIT_INPUT;
  char done[256];
  done_list(c, done, sizeof done);
  if (ended || i >= sc->n_stages) {
    fprintf(stderr, "cellwork: --resume %s: the run is complete (stages %s): its results are "
            "written again\n", o->out, done);
    c->t0 = cell_clock() - wall;
    return 0;
  }
  for (int j = i; j < sc->n_stages; j++) {
    if (cell_stage_define(sc, sc->stages[j], &defs[*nrun])) {
      fprintf(stderr, "cellwork: %s: [run] stages: stage '%s' cannot run in this scene\n",
              o->out, cell_stage_name(sc->stages[j]));
      return CELL_EXIT_INPUT;
    }
    (*nrun)++;
  }
  const char *next = cell_stage_name(sc->stages[i]);
  /* (a file written before checkpoints has no run_id, and no checkpoint) */
  int rc = c->run_id[0] ? cell_output_read_resume(o->out, c->run_id, next, c->mesh,
                                                  &c->resume_rec, &c->resume)
                        : 1;
  if (rc == CW_ERR_INPUT)
    fprintf(stderr, "cellwork: --resume %s: its checkpoint %s.resume is damaged (above): not "
            "used\n", o->out, o->out);
  else if (rc < 0)
    return CELL_EXIT_ERROR;
  c->have_resume = rc == 0;
  if (c->have_resume) {
    const cell_stage_record *r = &c->resume_rec;
    wall = c->resume.wall;
    fprintf(stderr, "cellwork: --resume %s: stages done: %s; %s goes on from its checkpoint "
            "after increment %d (%.1f s into the run)\n", o->out, done, next,
            (int)r->rows[(size_t)(r->nrow - 1) * CELL_H_NCOL + CELL_H_INCREMENT], wall);
  } else {
    fprintf(stderr, "cellwork: --resume %s: stages done: %s; %s starts again from its start "
            "(the file has no checkpoint of it)\n", o->out, done, next);
  }
  /* the history's wall column goes on from where the run stopped */
  c->t0 = cell_clock() - wall;
  return 0;
}

int cell_run(const cell_run_opts *o)
{
  run_ctx *c = calloc(1, sizeof *c);
  if (!c) return fprintf(stderr, "cellwork: out of memory\n"), CELL_EXIT_ERROR;
  c->o = o;
  c->lock.fd = -1;
  c->t0 = cell_clock();
  c->pc.tty = !o->quiet && isatty(2);
  /* from here on SIGINT and SIGTERM go to the watcher, never to a handler */
  int exit_status = CELL_EXIT_ERROR;
  if (signals_start(&c->sig)) goto out;
  cell_scene sc;
  cell_stage_id from_id;
  cell_stage_def defs[CELL_MAX_STAGES];
  int nrun = 0, resumed_status = 0;
  c->sc = &sc;
  snprintf(c->sig.rpart, sizeof c->sig.rpart, "%s.resume.part", o->out);
  if (o->resume) {
    if ((exit_status = setup_resume(c, &sc, defs, &nrun, &resumed_status))) goto out;
    snprintf(c->sig.part, sizeof c->sig.part, "%s.part", o->out);
    exit_status = resumed_status;
  } else {
    if ((exit_status = setup(c, &sc, &from_id, defs, &nrun))) goto out;
    snprintf(c->sig.part, sizeof c->sig.part, "%s.part", o->out);
    make_run_id(c->run_id, sizeof c->run_id);
    if (cell_output_create_from(o->out, &sc, c->mesh, CELLWORK_VERSION, o->from_stage,
                                c->run_id)) {
      exit_status = CELL_EXIT_ERROR;
      goto out;
    }
    remove_checkpoint(o->out); /* an earlier run's on this path */
    if (o->from_stage && (exit_status = copy_source(c))) goto out;
  }
  c->last_write = cell_clock();
  for (int i = 0, end = 0; i < nrun && !end; i++) {
    int st = run_stage(c, &defs[i], &end);
    if (st) exit_status = st;
    if (st == CELL_EXIT_ERROR) goto out;
  }
  cell_results res;
  cell_results_compute(&sc, c->recs, c->nrec, &res);
  if (cell_output_write_results(o->out, &res)) exit_status = CELL_EXIT_ERROR;

out:
  signals_stop(&c->sig);
  /* a signal after the last poll (during the last write): the run still says it was
   * interrupted, as the README promises for a signal at any moment */
  if (atomic_load(&c->sig.got) && exit_status != CELL_EXIT_ERROR) exit_status = CELL_EXIT_SIGNAL;
  cell_out_unlock(&c->lock);
  cell_record_free(&c->resume_rec);
  cell_resume_free(&c->resume);
  for (int i = 0; i < c->nrec; i++) cell_record_free(&c->recs[i]);
  cell_checkpoint_free(&c->base);
  cell_model_destroy(&c->md);
  cell_mesh_destroy(&c->mesh);
  free(c);
  return exit_status;
}
