/* test_model.c -- the assembled cell: the global tangent (contact rows and the plane
 * equation included) against central differences, the contact invariants, and the
 * plane-strain flow stress of a homogeneous block between frictionless planes, and the
 * choice of the crack-tip remedy. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "model.h"
#include "model_impl.h"
#include "newton.h"
#include "stage.h"

/* Tighter than a scene's: the tests compare with analytic values. */
static cell_newton_opts opts(const cell_scene *s)
{
  cell_newton_opts o = cell_newton_opts_default(s);
  o.tol_force = 1e-10;
  o.tol_disp = 1e-12;
  o.max_iterations = 30;
  o.krylov_rtol = 1e-12;
  o.krylov_maxit = 0;
  return o;
}

/* One increment under position control of the planes to W; its outcome. */
static cell_newton_reason solve(cell_model *md, const double W[2], double dt, double extrap,
                                const cell_newton_opts *o)
{
  cell_constraint c = {.kind = CELL_CON_POSITION, .dt = dt, .W_target = {W[0], W[1]},
                       .extrap = extrap};
  cell_newton_result res;
  assert_int_equal(cell_newton_solve(md, &c, o, &res), 0);
  return res.reason;
}

static void small_scene(cell_scene *s, cw_kind kind, double sigma_y)
{
  cell_scene_defaults(s);
  s->hoop_elements = 10;
  s->layer_thickness = 0.1;
  s->core_size = 0.3;
  s->kind = kind;
  s->sigma_y = sigma_y;
}

/* Compact the cell by the top plane to W_top = w in n increments (side fixed). */
static void compact(cell_model *md, double w, int n)
{
  cell_newton_opts o = opts(md->sc);
  md->pl[BC_TOP].control = BC_POSITION;
  md->pl[BC_SIDE].control = BC_POSITION;
  for (int i = 1; i <= n; i++) {
    double W[2] = {w * i / n, 0};
    cell_newton_reason st = solve(md, W, 1.0 / n, i > 1 ? 1 : 0, &o);
    if (st != CELL_NEWTON_CONVERGED) {
      print_error("compaction increment %d: %s\n", i, cell_newton_reason_names[st]);
      fail();
    }
    cell_model_commit(md, 1.0 / n);
  }
}

/* The cell of small_scene (kept in *s: the model borrows it), compacted by the top plane
 * to W_top = w in n increments. */
static void compacted(cell_scene *s, cw_kind kind, double sigma_y, double w, int n,
                      cell_mesh **m, cell_model **md)
{
  small_scene(s, kind, sigma_y);
  assert_int_equal(cell_mesh_create(s, m), 0);
  assert_int_equal(cell_model_create(s, *m, md), 0);
  compact(*md, w, n);
}

/* Column k of the reduced tangent by central differences of the reduced residual, with
 * the routing and the contact set frozen. */
static void fd_column(cell_model *md, int k, double h, double *col)
{
  double *rp = malloc(md->neq * sizeof(double));
  double save_u = k < md->ndof ? md->ut[k] : 0, save_W = 0;
  int p = k - md->ndof;
  for (int sgn = 1; sgn >= -1; sgn -= 2) {
    if (k < md->ndof) md->ut[k] = save_u + sgn * h;
    else {
      save_W = md->pl[p].W;
      md->pl[p].W = save_W + sgn * h;
    }
    cell_model_impose(md);
    assert_int_equal(cell_model_assemble(md, 0), 0);
    if (sgn == 1) memcpy(rp, md->rhs, md->neq * sizeof(double));
    else
      for (int i = 0; i < md->neq; i++) col[i] = (rp[i] - md->rhs[i]) / (2 * h);
    if (k < md->ndof) md->ut[k] = save_u;
    else md->pl[p].W = save_W;
  }
  cell_model_impose(md);
  free(rp);
}

static void global_tangent(cw_kind kind, double sigma_y)
{
  cell_scene s;
  cell_mesh *m;
  cell_model *md;
  compacted(&s, kind, sigma_y, -0.06, 6, &m, &md);
  /* the top plane under force control, 3 % above its current reaction: its equation is
   * live and the tied nodes are routed to it.  The tangent is checked at the solution of
   * that (uncommitted) increment: its plastic points are loading, away from the kink of
   * the return map that the committed state sits on. */
  assert_int_equal(cell_model_assemble(md, 0), 0);
  md->pl[BC_TOP].force = 1.03 * cell_model_reaction(md, BC_TOP);
  md->pl[BC_TOP].control = BC_FORCE;
  {
    cell_newton_opts o = opts(md->sc);
    double W[2] = {md->W_c[0], md->W_c[1]};
    assert_int_equal(solve(md, W, 0.01, 0, &o), CELL_NEWTON_CONVERGED);
  }
  int ntied;
  cell_model_contact_length(md, BC_TOP, &ntied);
  assert_true(ntied >= 2);
  assert_int_equal(cell_model_assemble(md, 1), 0);
  double *K = malloc((size_t)md->nnz * sizeof(double));
  memcpy(K, md->Ax, md->nnz * sizeof(double));
  double *col = malloc(md->neq * sizeof(double));
  double err = 0, nrm = 0;
  int plane_checked = 0;
  for (int k = 0; k < md->neq; k++) {
    int live = k < md->ndof ? md->route[k] == k : md->pl[k - md->ndof].control == BC_FORCE;
    if (!live) continue;
    if (k >= md->ndof) plane_checked = 1;
    fd_column(md, k, 1e-7, col);
    for (int q = md->Ap[k]; q < md->Ap[k + 1]; q++) {
      int i = md->Ai[q];
      int live_i = i < md->ndof ? md->route[i] == i : md->pl[i - md->ndof].control == BC_FORCE;
      if (!live_i) continue;
      if (fabs(K[q] - col[i]) > err && getenv("CW_TEST_VERBOSE"))
        fprintf(stderr, "  row %d col %d: K %.10g fd %.10g (node %d/%d)\n", i, k, K[q], col[i], i / 2, k / 2);
      err = fmax(err, fabs(K[q] - col[i]));
      nrm = fmax(nrm, fabs(K[q]));
      col[i] = 0;
    }
    /* nothing outside the pattern */
    for (int i = 0; i < md->neq; i++) {
      int live_i = i < md->ndof ? md->route[i] == i : md->pl[i - md->ndof].control == BC_FORCE;
      if (live_i) err = fmax(err, fabs(col[i]));
    }
  }
  assert_true(plane_checked);
  if (!(err <= 1e-6 * nrm)) {
    print_error("kind %d sigma_y %g: global tangent error %.3g, |K| %.3g, tolerance 1e-6 relative\n",
                kind, sigma_y, err, nrm);
    fail();
  }
  free(K);
  free(col);
  cell_model_destroy(&md);
  cell_mesh_destroy(&m);
}

static void test_global_tangent_fd(void **state)
{
  (void)state;
  global_tangent(CW_PLANE_STRAIN, 0);
  global_tangent(CW_PLANE_STRAIN, 1);
  global_tangent(CW_AXISYMMETRIC, 1);
}

/* The assembly's element loop runs on OpenMP's threads, the scatter in element order: the
 * tangent, the residual and the trial states are bitwise the same for 1, 2 and 3 threads
 * (a plastic, compacted cell with tied nodes and a force-controlled plane). */
static void test_assembly_threads(void **state)
{
  (void)state;
#ifdef _OPENMP
  cell_scene s;
  small_scene(&s, CW_PLANE_STRAIN, 1);
  s.hoop_elements = 20; /* (24, 30, 40 make gmsh 4.8 leak in its quad recombination) */
  cell_mesh *m;
  cell_model *md;
  assert_int_equal(cell_mesh_create(&s, &m), 0);
  assert_int_equal(cell_model_create(&s, m, &md), 0);
  assert_true(m->nelem >= 3 * 16); /* several of the loop's chunks of 16 elements */
  compact(md, -0.06, 6);
  md->pl[BC_TOP].force = 1.03 * cell_model_reaction(md, BC_TOP);
  md->pl[BC_TOP].control = BC_FORCE;
  for (int d = 0; d < md->ndof; d++) md->ut[d] = 1.002 * md->u[d]; /* off the solution */
  cell_model_impose(md);
  const int saved = omp_get_max_threads();
  double *K1 = malloc(md->nnz * sizeof(double)), *r1 = malloc(md->neq * sizeof(double));
  mat_state *g1 = malloc(md->ngp * sizeof(mat_state));
  assert_true(K1 && r1 && g1);
  for (int t = 1; t <= 3; t++) {
    omp_set_num_threads(t);
    assert_int_equal(cell_model_assemble(md, 1), 0);
    if (t == 1) {
      memcpy(K1, md->Ax, md->nnz * sizeof(double));
      memcpy(r1, md->rhs, md->neq * sizeof(double));
      memcpy(g1, md->gpt, md->ngp * sizeof(mat_state));
      continue;
    }
    assert_memory_equal(K1, md->Ax, md->nnz * sizeof(double));
    assert_memory_equal(r1, md->rhs, md->neq * sizeof(double));
    assert_memory_equal(g1, md->gpt, md->ngp * sizeof(mat_state));
  }
  omp_set_num_threads(saved);
  free(K1), free(r1), free(g1);
  cell_model_destroy(&md);
  cell_mesh_destroy(&m);
#else
  skip();
#endif
}

/* The tangent Newton defers (CELL_ASM_DEFER, then cell_model_complete_tangent) is the
 * one formed at once to the bit: matrix, residual, trial states, the pending ties'
 * response and the fracture process's gradient, with the tangent's arrays cleared in
 * between (the residual pass forms none of them, and the completion forms all), in a
 * compacted cell whose layer damages (damage initiated everywhere, so that the element
 * damage couples the points), with a force-controlled plane and pending ties.  That the
 * tangent is the derivative is test_global_tangent_fd's and test_element's. */
static void test_deferred_tangent(void **state)
{
  (void)state;
  cell_scene s;
  cell_mesh *m;
  cell_model *md;
  compacted(&s, CW_PLANE_STRAIN, 1, -0.06, 6, &m, &md);
  for (int e = 0; e < m->nelem; e++)
    if (m->eset[e] == CELL_SET_LAYER)
      for (int g = 0; g < 4; g++) md->gp[4 * e + g].omega = 1.5;
  md->damage_on = 1;
  md->track_upl = 1;
  md->pl[BC_TOP].force = 1.03 * cell_model_reaction(md, BC_TOP);
  md->pl[BC_TOP].control = BC_FORCE;
  for (int d = 0; d < md->ndof; d++) md->ut[d] = 1.01 * md->u[d]; /* further, off the solution */
  cell_model_impose(md);
  /* two tied dofs still on their way to the plane */
  md->npend = 0;
  for (int d = 0; d < md->ndof && md->npend < 2; d++)
    if (md->route[d] != d && !md->mirror[d] && !md->held[d / 2]) {
      md->pend[d] = 1e-4;
      md->npend++;
    }
  assert_int_equal(md->npend, 2);
  const size_t nK = md->nnz * sizeof(double), nr = md->neq * sizeof(double);
  double *K1 = malloc(nK), *r1 = malloc(nr), *g1 = malloc(nr), *p1 = malloc(nr);
  mat_state *s1 = malloc(md->ngp * sizeof(mat_state));
  assert_true(K1 && r1 && g1 && p1 && s1);
  assert_int_equal(cell_model_assemble_mode(md, CELL_ASM_TANGENT), 0);
  memcpy(K1, md->Ax, nK), memcpy(r1, md->rhs, nr), memcpy(g1, md->gupl, nr);
  memcpy(p1, md->rpend, nr), memcpy(s1, md->gpt, md->ngp * sizeof(mat_state));
  const double u1 = md->upl_sum;
  /* the damage path is exercised: coupled elements and a fracture-process gradient */
  int coupled = 0;
  double gmax = 0;
  for (int e = 0; e < m->nelem; e++) coupled += md->etan[e].coupled;
  for (int k = 0; k < md->neq; k++) gmax = fmax(gmax, fabs(md->gupl[k]));
  assert_true(coupled > 0 && gmax > 0 && u1 > 0);
  memset(md->Ax, 0, nK), memset(md->rpend, 0, nr), memset(md->gupl, 0, nr);
  assert_int_equal(cell_model_assemble_mode(md, CELL_ASM_DEFER), 0);
  assert_int_equal(md->tangent_due, 1);
  assert_memory_equal(r1, md->rhs, nr);
  assert_memory_equal(s1, md->gpt, md->ngp * sizeof(mat_state));
  assert_true(md->upl_sum == u1);
  assert_int_equal(cell_model_complete_tangent(md), 0);
  assert_int_equal(md->tangent_due, 0);
  assert_memory_equal(K1, md->Ax, nK);
  assert_memory_equal(g1, md->gupl, nr);
  assert_memory_equal(p1, md->rpend, nr);
  free(K1), free(r1), free(g1), free(p1), free(s1);
  cell_model_destroy(&md);
  cell_mesh_destroy(&m);
}

/* Node n: a free node (both dofs live, not held) off the arc? */
static int free_interior(const cell_model *md, int n)
{
  for (int k = 0; k < md->m->n_arc; k++)
    if (md->m->arc[k] == n) return 0;
  return !md->held[n] && md->route[2 * n] == 2 * n && md->route[2 * n + 1] == 2 * n + 1;
}

/* The iterate u (copied into md->ut), routed and assembled with its tangents kept; its
 * largest live residual. */
static double assemble_at(cell_model *md, const double *u)
{
  if (u != md->ut) memcpy(md->ut, u, md->ndof * sizeof(double));
  cell_model_impose(md);
  assert_int_equal(cell_model_assemble_mode(md, CELL_ASM_DEFER), 0);
  double r = 0;
  for (int d = 0; d < md->ndof; d++)
    if (md->route[d] == d) r = fmax(r, fabs(md->rhs[d]));
  return r;
}

/* The predictor's local correction (cell_model_patch_relax) solves the linearized
 * equations of its patch exactly.  A compacted elastic cell with one interior node moved
 * by eps: the patch around it takes the node back to the equilibrium, to O(eps^2), and
 * its equations are balanced after it; the assembly after it, which recomputes only the
 * patch's elements, is the full one bit for bit; the undo restores the moved iterate.
 * A tied node still eps from its plane (pend): the correction puts it on the plane and
 * leaves the body, already in equilibrium with it there, where it is. */
static void test_patch_correction(void **state)
{
  (void)state;
  cell_scene s;
  cell_mesh *m;
  cell_model *md;
  compacted(&s, CW_PLANE_STRAIN, 0, -0.02, 3, &m, &md);
  const size_t nu = md->ndof * sizeof(double);
  double *moved = malloc(nu);
  assert_non_null(moved);
  /* an interior node of the core, free in both directions */
  int n0 = -1;
  for (int n = 0; n < md->nnode && n0 < 0; n++)
    if (free_interior(md, n)) n0 = n;
  assert_true(n0 >= 0);
  const double eps = 1e-6 * s.radius;
  md->ut[2 * n0] += eps;
  md->ut[2 * n0 + 1] -= 0.5 * eps;
  cell_model_impose(md);
  memcpy(moved, md->ut, nu);
  const double r0 = assemble_at(md, md->ut);
  int neq = 0;
  assert_int_equal(cell_model_patch_relax(md, 0.5 * r0, 400, NULL, &neq), 0);
  assert_true(neq >= 2 && neq < md->ndof / 4);
  double back = 0;
  for (int d = 0; d < md->ndof; d++) back = fmax(back, fabs(md->ut[d] - md->u[d]));
  assert_true(back < 1e-4 * eps);
  /* the next assembly recomputes the patch's elements only: the same as all of them */
  const size_t nr = md->neq * sizeof(double), ns = md->ngp * sizeof(mat_state);
  double *r_local = malloc(nr);
  mat_state *s_local = malloc(ns);
  assert_true(r_local && s_local);
  assert_int_equal(md->patch.local, 1);
  assert_int_equal(cell_model_assemble_mode(md, CELL_ASM_DEFER), 0);
  assert_int_equal(md->patch.local, 0);
  memcpy(r_local, md->rhs, nr), memcpy(s_local, md->gpt, ns);
  assert_int_equal(cell_model_assemble_mode(md, CELL_ASM_DEFER), 0);
  assert_memory_equal(r_local, md->rhs, nr);
  assert_memory_equal(s_local, md->gpt, ns);
  free(r_local), free(s_local);
  assert_int_equal(cell_model_assemble_mode(md, CELL_ASM_RESIDUAL), 0);
  double rp = 0;
  for (int d = 0; d < md->ndof; d++)
    if (md->patch.eq[d] >= 0) rp = fmax(rp, fabs(md->rhs[d]));
  assert_true(rp < 1e-4 * r0);
  cell_model_patch_undo(md);
  assert_memory_equal(moved, md->ut, nu);

  /* a tied node of the top plane with its way still to go: eps off the plane, the body
   * around it where the node on the plane holds it.  The linearized patch equations are
   * then balanced by the node's way alone (K_pc pend_c against the residual of the node's
   * offset): the correction leaves the body where it is and puts the node on the plane;
   * with the pending term of the wrong sign or missing, it would move the body by O(eps) */
  memcpy(md->ut, md->u, nu);
  int d0 = -1;
  for (int k = m->n_arc / 2; k < m->n_arc && d0 < 0; k++)
    if (md->ct->tied[BC_TOP][k]) d0 = 2 * m->arc[k] + 1;
  assert_true(d0 >= 0);
  md->pend[d0] = eps;
  md->npend = 1;
  cell_model_impose(md);
  assert_true(fabs(md->ut[d0] - md->u[d0] + eps) < 1e-3 * eps);
  const double r1 = assemble_at(md, md->ut);
  assert_true(r1 > 0.01 * r0); /* the offset of one node by eps, as r0 */
  assert_int_equal(cell_model_patch_relax(md, INFINITY, 400, NULL, &neq), 0);
  assert_true(neq > 0);
  assert_int_equal(md->npend, 0);
  assert_true(md->ut[d0] == bc_plane_position(&md->pl[BC_TOP]) - m->X[d0]);
  back = 0;
  for (int d = 0; d < md->ndof; d++) back = fmax(back, fabs(md->ut[d] - md->u[d]));
  assert_true(back < 1e-4 * eps);
  assert_int_equal(cell_model_assemble_mode(md, CELL_ASM_RESIDUAL), 0);
  rp = 0;
  for (int d = 0; d < md->ndof; d++)
    if (md->patch.eq[d] >= 0) rp = fmax(rp, fabs(md->rhs[d]));
  assert_true(rp < 1e-4 * r1);
  free(moved);
  cell_model_destroy(&md);
  cell_mesh_destroy(&m);
}

/* The largest residual over the patch's equations, from a full assembly. */
static double patch_rows_residual(cell_model *md)
{
  assert_int_equal(cell_model_assemble_mode(md, CELL_ASM_RESIDUAL), 0);
  double rp = 0;
  for (int d = 0; d < md->ndof; d++)
    if (md->patch.eq[d] >= 0) rp = fmax(rp, fabs(md->rhs[d]));
  return rp;
}

/* The correction's local Newton (cell_patch_newton) solves the patch's nonlinear
 * equations with every other dof held.  A compacted plastic cell with an interior node
 * of the layer moved by 4 % of an element: the linear correction alone leaves its
 * patch out of balance; the local Newton balances it to its tolerance, which the full
 * assembly after it confirms (the patch's own residual is the whole one on its rows); the
 * undo restores the iterate before the correction; with a decrease no update can give,
 * every update is rejected and the patch stays exactly at the linear correction; and an
 * update limit holds every dof of the patch within it, the update still taken. */
static void test_patch_newton(void **state)
{
  (void)state;
  cell_scene s;
  cell_mesh *m;
  cell_model *md;
  compacted(&s, CW_PLANE_STRAIN, 1, -0.06, 6, &m, &md);
  const size_t nu = md->ndof * sizeof(double);
  double *moved = malloc(nu), *lin = malloc(nu);
  assert_true(moved && lin);
  /* the free inner node of the layer under the top plane's contact */
  int n0 = -1;
  double best = -1;
  for (int e = 0; e < m->nelem; e++) {
    if (m->eset[e] != CELL_SET_LAYER) continue;
    for (int a = 0; a < 4; a++) {
      const int n = m->conn[4 * e + a];
      if (free_interior(md, n) && m->X[2 * n + 1] > best) best = m->X[2 * n + 1], n0 = n;
    }
  }
  assert_true(n0 >= 0);
  const double h = 2 * cell_model_half_element(md);
  md->ut[2 * n0] += 0.04 * h;
  md->ut[2 * n0 + 1] -= 0.02 * h;
  cell_model_impose(md);
  memcpy(moved, md->ut, nu);
  const double r0 = assemble_at(md, md->ut);
  /* the linear correction alone */
  int neq = 0;
  assert_int_equal(cell_model_patch_relax(md, 0.5 * r0, 400, NULL, &neq), 0);
  assert_true(neq > 0);
  memcpy(lin, md->ut, nu);
  const double r_lin = patch_rows_residual(md);
  assert_true(r_lin > 1e-4 * r0); /* the plastic points: not linear */
  /* with the local Newton, from the same iterate */
  cell_patch_newton pn = {.iterations = 10, .tol = 1e-9 * r0, .limit = h, .backtracks = 4,
                          .armijo = 1e-4};
  assemble_at(md, moved);
  int neq2 = 0;
  assert_int_equal(cell_model_patch_relax(md, 0.5 * r0, 400, &pn, &neq2), 0);
  assert_int_equal(neq2, neq);
  const double r_nl = patch_rows_residual(md);
  assert_true(r_nl < pn.tol);
  cell_model_patch_undo(md); /* back to the moved iterate, after the Newton steps too */
  assert_memory_equal(moved, md->ut, nu);
  /* a decrease no update can give: every update is rejected, and the patch is left
   * exactly at the linear correction */
  pn = (cell_patch_newton){.iterations = 3, .tol = 0, .limit = h, .backtracks = 2,
                           .armijo = 1e6};
  assert_int_equal(cell_model_assemble_mode(md, CELL_ASM_DEFER), 0);
  assert_int_equal(cell_model_patch_relax(md, 0.5 * r0, 400, &pn, &neq2), 0);
  assert_memory_equal(lin, md->ut, nu);
  /* one update within a limit of a thousandth of the linear correction's largest move */
  double dlin = 0;
  for (int d = 0; d < md->ndof; d++) dlin = fmax(dlin, fabs(lin[d] - moved[d]));
  pn = (cell_patch_newton){.iterations = 1, .tol = 0, .limit = 1e-3 * dlin, .backtracks = 4,
                           .armijo = 1e-4};
  assemble_at(md, moved);
  assert_int_equal(cell_model_patch_relax(md, 0.5 * r0, 400, &pn, &neq2), 0);
  double dl = 0;
  for (int d = 0; d < md->ndof; d++) dl = fmax(dl, fabs(md->ut[d] - lin[d]));
  assert_true(dl <= pn.limit * (1 + 1e-12));
  assert_true(dl >= 0.5 * pn.limit); /* the update was taken, shortened to the limit */
  assert_true(patch_rows_residual(md) <= r_lin * (1 + 1e-12));
  print_message("patch Newton: %d equations, residual %.2e of the first (the linear "
                "correction alone %.2e)\n", neq, r_nl / r0, r_lin / r0);
  free(moved), free(lin);
  cell_model_destroy(&md);
  cell_mesh_destroy(&m);
}

/* Contact invariants after every increment of a compaction against both planes: tied
 * nodes lie on their plane to round-off, no free node penetrates, the reaction of each
 * plane is the sum of its nodal contact forces and balances the internal forces, and a
 * force-controlled plane carries exactly its prescribed force. */
static void test_contact_invariants(void **state)
{
  (void)state;
  cell_scene s;
  small_scene(&s, CW_PLANE_STRAIN, 1);
  s.hoop_elements = 24;
  s.layer_thickness = 1.0 / 30;
  cell_mesh *m;
  cell_model *md;
  assert_int_equal(cell_mesh_create(&s, &m), 0);
  assert_int_equal(cell_model_create(&s, m, &md), 0);
  const double R = s.radius;
  cell_newton_opts o = opts(&s);
  md->pl[BC_TOP].control = BC_POSITION;
  md->pl[BC_SIDE].control = BC_POSITION;
  int max_tied_side = 0;
  for (int i = 1; i <= 40; i++) {
    double W[2] = {-0.003 * i, 0};
    cell_newton_reason st = solve(md, W, 0.003, i > 1, &o);
    if (st != CELL_NEWTON_CONVERGED) {
      print_error("increment %d: %s\n", i, cell_newton_reason_names[st]);
      fail();
    }
    cell_model_commit(md, 0.003);
    for (int p = 0; p < 2; p++) {
      double L = bc_plane_position(&md->pl[p]), sum = 0;
      int c = md->pl[p].comp, nt = 0;
      for (int k = 0; k < m->n_arc; k++) {
        double gap = L - md->x[2 * m->arc[k] + c];
        if (md->ct->tied[p][k]) {
          nt++;
          assert_true(fabs(gap) <= 1e-12 * R);
          sum += -md->fint[2 * m->arc[k] + c];
        } else {
          assert_true(gap >= -1e-10 * R);
        }
      }
      double F = cell_model_reaction(md, p);
      assert_true(fabs(F - sum) <= 1e-14 * fmax(1, fabs(F)));
      if (p == BC_SIDE && nt > max_tied_side) max_tied_side = nt;
    }
    /* global balance: the sum of the internal forces in y over all nodes vanishes except
     * for the reactions of the top plane and of the mirror plane y = 0 */
  }
  assert_true(max_tied_side > 0); /* the side plane was touched */

  /* force control: hold the top at its current reaction plus 5 %, the side fixed */
  double F0 = cell_model_reaction(md, BC_TOP);
  md->pl[BC_TOP].control = BC_FORCE;
  md->pl[BC_TOP].force = 1.05 * F0;
  double W[2] = {md->W_c[0], md->W_c[1]};
  assert_int_equal(solve(md, W, 0.01, 0, &o), CELL_NEWTON_CONVERGED);
  double F1 = cell_model_reaction(md, BC_TOP);
  if (!(fabs(F1 - 1.05 * F0) <= 1e-8 * F0)) {
    print_error("force-controlled plane: reaction %.17g, prescribed %.17g\n", F1, 1.05 * F0);
    fail();
  }
  assert_true(md->pl[BC_TOP].W < md->W_c[0]); /* more force, further down */
  cell_model_destroy(&md);
  cell_mesh_destroy(&m);
}

/* A structured block [0, 1] x [0, h] of nx x ny quads as a cell mesh: the mirror planes
 * x = 0 and y = 0, the top face as the contact candidates of the top plane. */
static cell_mesh *block_mesh(int nx, int ny, double h)
{
  cell_mesh *m = calloc(1, sizeof *m);
  m->nnode = (nx + 1) * (ny + 1);
  m->nelem = nx * ny;
  m->X = calloc(2 * m->nnode, sizeof(double));
  m->conn = calloc(4 * m->nelem, sizeof(int));
  m->eset = calloc(m->nelem, sizeof(int));
  for (int j = 0; j <= ny; j++)
    for (int i = 0; i <= nx; i++) {
      int n = j * (nx + 1) + i;
      /* a slightly distorted grid: homogeneous fields must not care */
      double dx = (i > 0 && i < nx && j > 0 && j < ny) ? 0.2 * sin(1.7 * i + j) / nx : 0;
      m->X[2 * n] = (double)i / nx + dx;
      m->X[2 * n + 1] = h * j / ny;
    }
  for (int j = 0; j < ny; j++)
    for (int i = 0; i < nx; i++) {
      int e = j * nx + i, n0 = j * (nx + 1) + i;
      m->conn[4 * e] = n0;
      m->conn[4 * e + 1] = n0 + 1;
      m->conn[4 * e + 2] = n0 + nx + 2;
      m->conn[4 * e + 3] = n0 + nx + 1;
    }
  /* contact candidates: the top face, ordered from the far end (x = 1) to the axis
   * x = 0, as the arc of the quarter disk is */
  m->n_arc = nx + 1;
  m->arc = calloc(m->n_arc, sizeof(int));
  for (int i = 0; i <= nx; i++) m->arc[i] = ny * (nx + 1) + (nx - i);
  m->n_axis_x = nx + 1;
  m->axis_x = calloc(nx + 1, sizeof(int));
  for (int i = 0; i <= nx; i++) m->axis_x[i] = i;
  m->n_axis_y = ny + 1;
  m->axis_y = calloc(ny + 1, sizeof(int));
  for (int j = 0; j <= ny; j++) m->axis_y[j] = j * (nx + 1);
  m->n_layer = 0;
  m->radius = h;
  m->thickness = 0.1;
  return m;
}

static void free_block(cell_mesh *m)
{
  free(m->X);
  free(m->conn);
  free(m->eset);
  free(m->arc);
  free(m->axis_x);
  free(m->axis_y);
  free(m);
}

/* Plane-strain compression of a homogeneous block between frictionless planes: once the
 * strain exceeds 0.2 the Cauchy stress is the plane-strain flow stress 2 sigma_y/sqrt(3),
 * to 1e-6 (SPEC 4; issue 3). */
static void test_block_flow_stress(void **state)
{
  (void)state;
  cell_scene s;
  cell_scene_defaults(&s);
  s.radius = 1; /* the top plane starts at y = R = block height */
  s.hoop_elements = 4;
  s.side_wall = 0;
  cell_mesh *m = block_mesh(4, 4, 1.0);
  cell_model *md;
  assert_int_equal(cell_model_create(&s, m, &md), 0);
  cell_newton_opts o = opts(&s);
  md->pl[BC_TOP].control = BC_POSITION;
  md->pl[BC_SIDE].control = BC_ABSENT;
  /* tie the whole top face from the start: homogeneous compression */
  for (int k = 0; k < m->n_arc; k++) md->ct->tied[BC_TOP][k] = md->tied_c[BC_TOP][k] = 1;
  md->pl[BC_TOP].unilateral = 0;
  const int n = 30;
  double worst = 0;
  for (int i = 1; i <= n; i++) {
    double W[2] = {-0.3 * i / n, 0};
    assert_int_equal(solve(md, W, 0.01, i > 1, &o), CELL_NEWTON_CONVERGED);
    cell_model_commit(md, 0.01);
    double eps = -log(1 + W[0]); /* logarithmic compressive strain */
    if (eps < 0.2) continue;
    /* the current width: the top face spans [0, x of the far node] */
    double width = md->x[2 * m->arc[0]];
    double sigma = cell_model_reaction(md, BC_TOP) / width;
    worst = fmax(worst, fabs(sigma - 2 / sqrt(3.0)));
    /* every Gauss point carries the same Cauchy stress */
    for (int g = 0; g < md->ngp; g++)
      if (!(fabs(-md->sig[4 * g + 1] - 2 / sqrt(3.0)) <= 1e-6)) {
        print_error("point %d: -s22 = %.15g, expected %.15g (eps %.3f)\n", g, -md->sig[4 * g + 1],
                    2 / sqrt(3.0), eps);
        fail();
      }
  }
  if (!(worst <= 1e-6)) {
    print_error("plane-strain flow stress: worst |F/w - 2/sqrt(3)| = %.3g, tolerance 1e-6\n", worst);
    fail();
  }
  cell_model_destroy(&md);
  free_block(m);
}

/* The step control's two measures of an increment's flow (cell_model_trial_deqps): the
 * volume mean, and the mean over the flowing volume only.  On the 4 x 4 block (areas
 * V_e, total V) with the points of three elements flowing by 1e-3, 2e-3 and 3e-3 (the
 * last at two of its points only) and one failed element that flowed by 1 (out of
 * both): volume mean (V_2 1 + V_5 2 + V_9 1.5) e-3 / V, flowing mean the same integral
 * over V_2 + V_5 + V_9. */
static void test_flow_means(void **state)
{
  (void)state;
  cell_scene s;
  cell_scene_defaults(&s);
  s.radius = 1;
  s.hoop_elements = 4;
  cell_mesh *m = block_mesh(4, 4, 1.0);
  cell_model *md;
  assert_int_equal(cell_model_create(&s, m, &md), 0);
  double zone = -1;
  assert_true(cell_model_trial_deqps(md, &zone) == 0 && zone == 0); /* nothing flows */
  for (int g = 0; g < 4; g++) {
    md->gpt[4 * 2 + g].eqps = md->gp[4 * 2 + g].eqps + 1e-3;
    md->gpt[4 * 5 + g].eqps = md->gp[4 * 5 + g].eqps + 2e-3;
    md->gpt[4 * 9 + g].eqps = md->gp[4 * 9 + g].eqps + (g < 2 ? 3e-3 : 0);
    md->gpt[4 * 11 + g].eqps = md->gp[4 * 11 + g].eqps + 1;
  }
  md->efailed[11] = 1;
  const double *V = md->evol;
  const double sum = V[2] * 1e-3 + V[5] * 2e-3 + V[9] * 1.5e-3;
  const double vol = cell_model_trial_deqps(md, &zone);
  assert_true(fabs(V[0] - 1.0 / 16) <= 0.02); /* the distorted grid's elements */
  assert_true(fabs(vol - sum / md->vol0) <= 1e-15);
  assert_true(fabs(zone - sum / (V[2] + V[5] + V[9])) <= 1e-15);
  assert_true(zone > 2.5 * vol); /* the small zone flows much faster than the mean */
  assert_true(cell_model_trial_deqps(md, NULL) == vol);
  cell_model_destroy(&md);
  free_block(m);
}

/* Set Dv at the four points of element e. */
static void set_damage(cell_model *md, int e, double D)
{
  for (int g = 0; g < 4; g++) md->gp[4 * e + g].Dv = D;
}

/* The layer elements holding arc node n: e[0..1] (an arc node has two, one at the ends
 * of the arc).  Returns how many. */
static int arc_elements(const cell_mesh *m, int n, int e[2])
{
  int c = 0;
  for (int k = 0; k < m->nelem; k++)
    for (int I = 0; I < 4; I++)
      if (m->conn[4 * k + I] == n) {
        assert_int_equal(m->eset[k], CELL_SET_LAYER);
        assert_true(c < 2);
        e[c++] = k;
      }
  return c;
}

/* The crack-tip remedy (cell_model_fail_crack_tip): it fails only elements at arc nodes
 * held by nothing but damaged layer elements (D >= 0.5), the most damaged one, at the
 * node asked for (or anywhere on the arc); a node left without live elements is held and
 * its candidate blocked; a failed element's state survives the next commit. */
static void test_crack_tip_failure(void **state)
{
  (void)state;
  cell_scene s;
  small_scene(&s, CW_PLANE_STRAIN, 1);
  cell_mesh *m;
  assert_int_equal(cell_mesh_create(&s, &m), 0);
  cell_model *md;
  assert_int_equal(cell_model_create(&s, m, &md), 0);
  const int ka = 3, kb = 7, na = m->arc[ka], nb = m->arc[kb];
  int ea[2], eb[2];
  assert_int_equal(arc_elements(m, na, ea), 2);
  assert_int_equal(arc_elements(m, nb, eb), 2);
  double Df = -1;
  /* node a: one element at D = 0.8, the other at 0.4 -- still firmly held */
  set_damage(md, ea[0], 0.8);
  set_damage(md, ea[1], 0.4);
  assert_int_equal(cell_model_fail_crack_tip(md, na, 0.5, &Df), 0);
  assert_int_equal(cell_model_fail_crack_tip(md, -1, 0.5, &Df), 0);
  /* now both at or above 0.5: the 0.8 one fails */
  set_damage(md, ea[1], 0.6);
  /* node b: both at 0.9, more damaged, but not the node asked for */
  set_damage(md, eb[0], 0.9);
  set_damage(md, eb[1], 0.95);
  assert_int_equal(cell_model_fail_crack_tip(md, na, 0.5, &Df), 1);
  assert_true(Df == 0.8);
  assert_true(md->efailed[ea[0]] && !md->efailed[ea[1]]);
  assert_int_equal(cell_model_failed_layer(md), 1);
  /* anywhere on the arc: the most damaged element of the unheld nodes, at node b */
  assert_int_equal(cell_model_fail_crack_tip(md, -1, 0.5, &Df), 1);
  assert_true(Df == 0.95);
  assert_true(md->efailed[eb[1]] && !md->efailed[eb[0]]);
  assert_false(md->held[na]);
  /* the last element at node a fails: the node is held, its candidate blocked */
  assert_int_equal(cell_model_fail_crack_tip(md, na, 0.5, &Df), 1);
  assert_true(Df == 0.6);
  assert_true(md->held[na] && md->ct->blocked[ka]);
  assert_false(md->ct->tied[0][ka] || md->ct->tied[1][ka]);
  assert_int_equal(cell_model_fail_crack_tip(md, na, 0.5, &Df), 0);
  /* a failed element keeps its state through the next commit (it is out of the
   * assembly, so nothing writes its trial state: the commit must not bring back the
   * trial of the increment it failed in) */
  assert_int_equal(cell_model_assemble(md, 0) < 0, 0);
  assert_true(cell_model_commit(md, 0) >= 0);
  for (int g = 0; g < 4; g++) {
    assert_true(md->gp[4 * ea[0] + g].failed && md->gp[4 * eb[1] + g].failed);
    assert_true(md->gp[4 * ea[0] + g].Dv == 0.8 && md->gp[4 * eb[1] + g].Dv == 0.95);
  }
  cell_model_destroy(&md);
  cell_mesh_destroy(&m);
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_global_tangent_fd),
      cmocka_unit_test(test_assembly_threads),
      cmocka_unit_test(test_deferred_tangent),
      cmocka_unit_test(test_patch_correction),
      cmocka_unit_test(test_patch_newton),
      cmocka_unit_test(test_contact_invariants),
      cmocka_unit_test(test_block_flow_stress),
      cmocka_unit_test(test_flow_means),
      cmocka_unit_test(test_crack_tip_failure),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
