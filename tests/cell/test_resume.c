/* test_resume.c -- a running stage saved at a clean point (between two increments) and
 * continued on a fresh model from that checkpoint ends exactly where the uninterrupted
 * stage ends: every history value, every profile, every value of the final state equal
 * to the bit (issue 13, "the same results as an uninterrupted run").  Exactly, not to a
 * tolerance: the step control reacts to Newton's iteration counts, so a continuation
 * that is only close takes other steps, and its results differ by the step error.
 * Checked on whole lives of the default cell (N = 24) with the damaging layer of three
 * cohesion levels -- the probes past their peak on the arc, crack jumps, crack-tip
 * failures -- from checkpoints taken at several increments of every stage, and from the
 * checkpoint a stage stopped by a signal mid-increment leaves. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

/* gmsh 4.8.4 leaks a few kB in its quad recombination once per mesh (not ours). */
const char *__lsan_default_suppressions(void);
const char *__lsan_default_suppressions(void) { return "leak:recombineIntoQuads\n"; }

#include "cw_err.h"
#include "model.h"
#include "stage.h"

/* ---- deep copies of what a checkpoint hands over ---------------------------------------- */

static void copy_record(cell_stage_record *d, const cell_stage_record *s, int nnode, int ngp)
{
  assert_int_equal(cell_record_init(d, s->id, s->n_arc), 0);
  const size_t na = (size_t)s->n_arc;
  for (int i = 0; i < s->nrow; i++)
    assert_int_equal(cell_record_add_row(d, s->rows + (size_t)i * CELL_H_NCOL,
                                         s->top_x + i * na, s->top_p + i * na,
                                         s->side_y + i * na, s->side_p + i * na), 0);
  for (int k = 0; k < s->nframe; k++) {
    /* a frame holds the point fields only; enough for the comparison */
    mat_state *gp = calloc((size_t)ngp, sizeof *gp);
    assert_non_null(gp);
    for (int g = 0; g < ngp; g++)
      for (int f = 0; f < CELL_FRAME_NGP; f++)
        memcpy((char *)&gp[g] + cell_frame_gp_field((cell_frame_gp)f)->state,
               &s->frames[k].gp[f][g], sizeof(double));
    assert_int_equal(cell_record_add_frame(d, s->frames[k].row, nnode, ngp, s->frames[k].u,
                                           s->frames[k].sig, gp), 0);
    free(gp);
  }
  assert_int_equal(cell_checkpoint_copy(&d->ck, &s->ck), 0);
  d->has_checkpoint = s->has_checkpoint;
  memcpy(d->counts, s->counts, sizeof d->counts);
  d->tip_shares = s->tip_shares;
  d->increments = s->increments;
  d->iterations = s->iterations;
  d->cuts = s->cuts;
  d->factorizations = s->factorizations;
  d->symbolic = s->symbolic;
}

static double *dup(const double *v, int n)
{
  if (!v) return NULL;
  double *c = malloc((size_t)n * sizeof *c);
  assert_non_null(c);
  memcpy(c, v, (size_t)n * sizeof *c);
  return c;
}

static void copy_resume(cell_resume *d, const cell_resume *s)
{
  *d = *s;
  d->values = dup(s->values, s->nfield);
  d->du = dup(s->du, s->ndof);
  d->factor_values = dup(s->factor_values, s->nnz);
  d->symbolic_values = dup(s->symbolic_values, s->nnz);
}

/* ---- the run that is checkpointed ------------------------------------------------------- */

enum { MAX_SAVE = 8 };

typedef struct {
  const int *at;          /* clean points (counted from 0 in the stage) to save at */
  int n_at, seen;
  int interrupt_iter;     /* > 0: a signal at this Newton iterate of the stage */
  int iters;
  int nsave;
  cell_stage_record rec[MAX_SAVE];
  cell_resume rs[MAX_SAVE];
  int nnode, ngp;
} saver;

static int due(void *ctx)
{
  saver *v = ctx;
  int k = v->seen++;
  for (int i = 0; i < v->n_at; i++)
    if (v->at[i] == k) return 1;
  return 0;
}

static int take(void *ctx, const cell_stage_record *r, const cell_resume *rs)
{
  saver *v = ctx;
  assert_true(v->nsave < MAX_SAVE);
  assert_true(r->has_checkpoint);
  copy_record(&v->rec[v->nsave], r, v->nnode, v->ngp);
  copy_resume(&v->rs[v->nsave], rs);
  v->nsave++;
  return 0;
}

static void newton_seen(void *ctx, cell_stage_id stage, int inc, const cell_newton_iterate *it)
{
  (void)stage, (void)inc, (void)it;
  ((saver *)ctx)->iters++;
}

static int signal_at(void *ctx)
{
  saver *v = ctx;
  return v->interrupt_iter > 0 && v->iters >= v->interrupt_iter;
}

/* ---- comparison ----------------------------------------------------------------------- */

static void same_doubles(const char *what, const double *a, const double *b, size_t n)
{
  for (size_t i = 0; i < n; i++)
    if (memcmp(&a[i], &b[i], sizeof(double)) != 0) {
      print_error("%s[%zu]: %.17g uninterrupted, %.17g resumed\n", what, i, a[i], b[i]);
      fail();
    }
}

static void same_record(const cell_stage_record *a, const cell_stage_record *b)
{
  if (a->nrow != b->nrow || a->increments != b->increments || a->iterations != b->iterations ||
      a->cuts != b->cuts || a->end != b->end) {
    print_error("%s: %d rows, %d increments, %d iterations, %d cuts, end %d uninterrupted; "
                "%d, %d, %d, %d, %d resumed\n", cell_stage_name(a->id), a->nrow, a->increments,
                a->iterations, a->cuts, a->end, b->nrow, b->increments, b->iterations, b->cuts,
                b->end);
    fail();
  }
  assert_memory_equal(a->counts, b->counts, sizeof a->counts);
  assert_string_equal(a->reason, b->reason);
  for (int i = 0; i < a->nrow; i++)
    for (int c = 0; c < CELL_H_NCOL; c++) {
      if (c == CELL_H_WALL) continue;
      char what[64];
      snprintf(what, sizeof what, "row %d %s", i, cell_hcol_name((cell_hcol)c));
      same_doubles(what, &a->rows[(size_t)i * CELL_H_NCOL + c], &b->rows[(size_t)i * CELL_H_NCOL + c], 1);
    }
  const size_t np = (size_t)a->nrow * (size_t)a->n_arc;
  same_doubles("top_p", a->top_p, b->top_p, np);
  same_doubles("side_p", a->side_p, b->side_p, np);
  same_doubles("top_x", a->top_x, b->top_x, np);
  const cell_checkpoint *x = &a->ck, *y = &b->ck;
  same_doubles("u", x->u, y->u, 2 * (size_t)x->nnode);
  same_doubles("sig", x->sig, y->sig, 4 * (size_t)x->ngp);
  assert_memory_equal(x->gp, y->gp, (size_t)x->ngp * sizeof(mat_state));
  assert_memory_equal(x->efailed, y->efailed, (size_t)x->nelem);
  assert_memory_equal(x->tied[0], y->tied[0], (size_t)x->n_arc);
  assert_memory_equal(x->tied[1], y->tied[1], (size_t)x->n_arc);
  same_doubles("W", x->W, y->W, 2);
  if (a->tip_shares != b->tip_shares) fail_msg("tip shares differ");
}

/* Resume each checkpoint of v on a fresh model of mesh m and compare with the
 * uninterrupted stage r; returns how many. */
static int resume_all(const cell_scene *s, const cell_mesh *m, const cell_stage_def *d,
                      const cell_stage_record *r, saver *v)
{
  for (int k = 0; k < v->nsave; k++) {
    cell_model *mb;
    assert_int_equal(cell_model_create(s, m, &mb), 0);
    cell_stage_record *rb = &v->rec[k];
    const cell_stage_hooks none = {0};
    assert_int_equal(cell_stage_resume(mb, d, &none, rb, &v->rs[k]), 0);
    same_record(r, rb);
    cell_record_free(rb);
    cell_resume_free(&v->rs[k]);
    cell_model_destroy(&mb);
  }
  return v->nsave;
}

/* One life of scene s; every stage checkpointed at the clean points `at`, each checkpoint
 * resumed on a fresh model of the same mesh and compared with the uninterrupted stage.
 * With interrupt_iter > 0, every stage also runs again from its start on a fresh model,
 * stopped by a signal at that Newton iterate, and the checkpoint it hands over is resumed
 * likewise.  Returns the number of checkpoints resumed. */
static int life(const cell_scene *s, const int *at, int n_at, int interrupt_iter)
{
  cell_mesh *m;
  cell_model *md;
  assert_int_equal(cell_mesh_create(s, &m), 0);
  assert_int_equal(cell_model_create(s, m, &md), 0);
  const cell_stage_id ids[] = {CELL_STAGE_COMPACTION, CELL_STAGE_UNLOADING, CELL_STAGE_EJECTION,
                               CELL_STAGE_PROBE_NORMAL, CELL_STAGE_PROBE_TRANSVERSE};
  cell_checkpoint ejected, start;
  memset(&ejected, 0, sizeof ejected);
  int resumed = 0;
  for (size_t i = 0; i < sizeof ids / sizeof ids[0]; i++) {
    if (ids[i] == CELL_STAGE_PROBE_TRANSVERSE) assert_int_equal(cell_model_load(md, &ejected), 0);
    memset(&start, 0, sizeof start);
    assert_int_equal(cell_model_save(md, &start), 0);
    cell_stage_def d;
    assert_int_equal(cell_stage_define(s, ids[i], &d), 0);
    cell_stage_record r;
    assert_int_equal(cell_record_init(&r, ids[i], m->n_arc), 0);
    saver v = {.at = at, .n_at = n_at, .nnode = m->nnode, .ngp = 4 * m->nelem};
    const cell_stage_hooks hk = {.checkpoint_due = due, .checkpoint = take, .cctx = &v};
    assert_int_equal(cell_stage_run(md, &d, &hk, &r), 0);
    if (ids[i] == CELL_STAGE_EJECTION) assert_int_equal(cell_checkpoint_copy(&ejected, &r.ck), 0);
    if (getenv("CW_TEST_VERBOSE"))
      fprintf(stderr, "G %g %-16s %4d increments, %3d clean points, %d checkpoints; jumps %d, "
              "tips %d, to arc %d\n", s->G_over, cell_stage_name(ids[i]), r.increments, v.seen,
              v.nsave, r.counts[CELL_COUNT_CRACK_JUMP], r.counts[CELL_COUNT_CRACK_TIP],
              r.counts[CELL_COUNT_TO_ARC]);
    resumed += resume_all(s, m, &d, &r, &v);

    if (interrupt_iter > 0 && r.iterations > interrupt_iter) {
      /* the uninterrupted stage on a fresh model (the interrupted one starts on one) */
      cell_model *ma, *mi;
      cell_stage_record ra, ri;
      assert_int_equal(cell_model_create(s, m, &ma), 0);
      assert_int_equal(cell_model_load(ma, &start), 0);
      assert_int_equal(cell_record_init(&ra, ids[i], m->n_arc), 0);
      assert_int_equal(cell_stage_run(ma, &d, NULL, &ra), 0);
      assert_int_equal(cell_model_create(s, m, &mi), 0);
      assert_int_equal(cell_model_load(mi, &start), 0);
      assert_int_equal(cell_record_init(&ri, ids[i], m->n_arc), 0);
      saver w = {.n_at = 0, .interrupt_iter = interrupt_iter, .nnode = m->nnode,
                 .ngp = 4 * m->nelem};
      const cell_stage_hooks hi = {.checkpoint_due = due, .checkpoint = take, .cctx = &w,
                                   .interrupted = signal_at, .ictx = &w,
                                   .newton = newton_seen, .nctx = &w};
      assert_int_equal(cell_stage_run(mi, &d, &hi, &ri), 0);
      assert_int_equal(ri.end, CELL_REASON_INTERRUPTED);
      /* nothing committed since the last clean point: it is handed over (a remedy's
       * commit in between would keep the checkpoint written before, none here) */
      assert_int_equal(w.nsave, 1);
      assert_true(w.rec[0].nrow < ra.nrow);
      resumed += resume_all(s, m, &d, &ra, &w);
      cell_record_free(&ra);
      cell_record_free(&ri);
      cell_model_destroy(&ma);
      cell_model_destroy(&mi);
    }
    cell_checkpoint_free(&start);
    cell_record_free(&r);
  }
  cell_checkpoint_free(&ejected);
  cell_model_destroy(&md);
  cell_mesh_destroy(&m);
  return resumed;
}

static void scene_of(cell_scene *s, double G, int crack_jumps)
{
  cell_scene_defaults(s);
  s->hoop_elements = 24;
  s->G_over = G;
  s->crack_jumps = crack_jumps;
}

/* The default cohesion (G = 0.0006): the probes switch to the arc past their peak. */
static void test_default_life(void **state)
{
  (void)state;
  cell_scene s;
  scene_of(&s, 0.0006, 200);
  const int at[] = {0, 5, 30};
  int n = life(&s, at, 3, 37);
  assert_true(n >= 12);
}

/* Crack jumps (G = 0.006) and crack-tip failures (G = 0.002 without jumps): the
 * remedies' commits between two clean points. */
static void test_remedies(void **state)
{
  (void)state;
  cell_scene s;
  const int at[] = {3, 12, 60, 150};
  scene_of(&s, 0.006, 200);
  s.rd = 0.85;
  int n = life(&s, at, 4, 0);
  scene_of(&s, 0.002, 0);
  s.rd = 0.85;
  n += life(&s, at, 4, 0);
  assert_true(n >= 15);
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_default_life),
      cmocka_unit_test(test_remedies),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
