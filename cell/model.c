/* model.c -- state, fixed-pattern assembly and the Newton solve of one increment
 * (see model.h). */
#include "model.h"

#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <stdio.h>

#include "cw_err.h"

const char *cell_inc_status_name(cell_inc_status s)
{
  switch (s) {
  case CELL_INC_CONVERGED: return "converged";
  case CELL_INC_DIVERGED: return "Newton iteration diverged";
  case CELL_INC_CUT: return "inadmissible deformation (J <= 0)";
  case CELL_INC_SINGULAR: return "singular tangent";
  }
  return "?";
}

const char *cell_model_failure(const cell_model *md, cell_inc_status st)
{
  return st == CELL_INC_DIVERGED && md->why[0] ? md->why : cell_inc_status_name(st);
}

/* Record how Newton failed (md->why). */
static void failed_because(cell_model *md, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));
static void failed_because(cell_model *md, const char *fmt, ...)
{
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(md->why, sizeof md->why, fmt, ap);
  va_end(ap);
}

/* The mechanism's diagnosis (at_mechanism). */
static void failed_at_mechanism(cell_model *md)
{
  failed_because(md, "a crack-tip mechanism (node %d, held by damaged elements only, "
                 "moved over %d half elements %d times in a row)",
                 md->lim_node, CELL_MECHANISM_REACH, md->lim_hits);
}

/* ---- pattern ------------------------------------------------------------------------ */

/* The equations a dof can be routed to (besides prescribed): its own, and the equation
 * of the plane it may be tied to (arc nodes only). */
static int dof_targets(const cell_model *md, const unsigned char *is_arc, int d, int t[2])
{
  int n = 0;
  t[n++] = d;
  int node = d / 2, comp = d % 2;
  if (is_arc[node]) t[n++] = md->ndof + (comp == 1 ? BC_TOP : BC_SIDE);
  return n;
}

static int cmp_int(const void *a, const void *b)
{
  int x = *(const int *)a, y = *(const int *)b;
  return (x > y) - (x < y);
}

/* Position of entry (row, col) in the CSC arrays, -1 if absent. */
static int find_pos(const cell_model *md, int row, int col)
{
  int lo = md->Ap[col], hi = md->Ap[col + 1] - 1;
  while (lo <= hi) {
    int mid = (lo + hi) / 2, r = md->Ai[mid];
    if (r == row) return mid;
    if (r < row) lo = mid + 1;
    else hi = mid - 1;
  }
  return -1;
}

static int build_pattern(cell_model *md)
{
  const cell_mesh *m = md->m;
  const int neq = md->neq;
  unsigned char *is_arc;
  CW_CALLOC(is_arc, m->nnode);
  for (int k = 0; k < m->n_arc; k++) is_arc[m->arc[k]] = 1;

  /* Two passes over the elements: count the (column, row) candidates per column with
   * duplicates, fill them, then sort and unique each column. */
  int *cnt, *start, *rows = NULL;
  CW_CALLOC(cnt, neq + 1);
  CW_CALLOC(start, neq + 1);
  for (int pass = 0; pass < 2; pass++) {
    if (pass == 1) {
      start[0] = 0;
      for (int c = 0; c < neq; c++) start[c + 1] = start[c] + cnt[c];
      rows = malloc((size_t)start[neq] * sizeof(int));
      if (!rows) return CW_ERROR(CW_ERR_MEM, "out of memory building the pattern");
      memset(cnt, 0, (neq + 1) * sizeof(int));
    }
    for (int e = 0; e < m->nelem; e++) {
      int dofs[8];
      for (int I = 0; I < 4; I++) {
        dofs[2 * I] = 2 * m->conn[4 * e + I];
        dofs[2 * I + 1] = 2 * m->conn[4 * e + I] + 1;
      }
      for (int i = 0; i < 8; i++) {
        int ti[2], ni = dof_targets(md, is_arc, dofs[i], ti);
        for (int j = 0; j < 8; j++) {
          int tj[2], nj = dof_targets(md, is_arc, dofs[j], tj);
          for (int a = 0; a < ni; a++)
            for (int b = 0; b < nj; b++) {
              int col = tj[b];
              if (pass == 1) rows[start[col] + cnt[col]] = ti[a];
              cnt[col]++;
            }
        }
      }
    }
  }
  /* every equation has its diagonal; the two planes couple to each other */
  int nnz = 0;
  CW_CALLOC(md->Ap, neq + 1);
  int cap = start[neq] + 3 * neq;
  md->Ai = malloc((size_t)cap * sizeof(int));
  if (!md->Ai) return CW_ERROR(CW_ERR_MEM, "out of memory building the pattern");
  for (int c = 0; c < neq; c++) {
    int *r = rows + start[c], n = cnt[c];
    md->Ap[c] = nnz;
    int base = nnz;
    for (int i = 0; i < n; i++) md->Ai[nnz++] = r[i];
    md->Ai[nnz++] = c;
    if (c >= md->ndof) md->Ai[nnz++] = md->ndof + (c == md->ndof ? 1 : 0);
    qsort(md->Ai + base, nnz - base, sizeof(int), cmp_int);
    int w = base;
    for (int i = base; i < nnz; i++)
      if (i == base || md->Ai[i] != md->Ai[w - 1]) md->Ai[w++] = md->Ai[i];
    nnz = w;
  }
  md->Ap[neq] = nnz;
  md->nnz = nnz;
  free(rows);
  free(cnt);
  free(start);
  free(is_arc);

  CW_CALLOC(md->Ax, nnz);
  CW_CALLOC(md->diag, neq);
  for (int c = 0; c < neq; c++) md->diag[c] = find_pos(md, c, c);
  CW_CALLOC(md->epos, 64 * m->nelem);
  for (int e = 0; e < m->nelem; e++) {
    int dofs[8];
    for (int I = 0; I < 4; I++) {
      dofs[2 * I] = 2 * m->conn[4 * e + I];
      dofs[2 * I + 1] = 2 * m->conn[4 * e + I] + 1;
    }
    for (int i = 0; i < 8; i++)
      for (int j = 0; j < 8; j++) md->epos[64 * e + 8 * i + j] = find_pos(md, dofs[i], dofs[j]);
  }
  return 0;
}

/* ---- creation ------------------------------------------------------------------------ */

int cell_model_create(const cell_scene *sc, const cell_mesh *m, cell_model **out)
{
  cell_model *md;
  CW_CALLOC(md, 1);
  *out = md;
  md->sc = sc;
  md->m = m;
  md->kind = sc->kind;
  md->nnode = m->nnode;
  md->nelem = m->nelem;
  md->ngp = 4 * m->nelem;
  md->ndof = 2 * m->nnode;
  md->neq = md->ndof + 2;

  mat_props *p = &md->mat;
  memset(p, 0, sizeof *p);
  p->E = sc->E;
  p->nu = sc->nu;
  p->sigma_y = sc->sigma_y;
  p->dmax = sc->dmax;
  p->viscosity = 0;
  CW_CALL(mat_props_check(p));
  md->mat_layer = *p;
  mat_props *q = &md->mat_layer;
  q->n_init = sc->n_init;
  memcpy(q->init_eta, sc->init_eta, sizeof q->init_eta);
  memcpy(q->init_eps0, sc->init_eps0, sizeof q->init_eps0);
  /* the cohesion level is G / (sigma_y R); an elastic particle (sigma_y = 0) never
   * yields, so never initiates damage: keep G finite */
  q->G = sc->G_over * (sc->sigma_y > 0 ? sc->sigma_y : 1) * sc->radius;
  q->viscosity = sc->viscosity;
  CW_CALL(mat_props_check(q));

  int nn = m->nnode, ne = m->nelem, ndof = md->ndof;
  CW_CALLOC(md->lchar, ne);
  for (int e = 0; e < ne; e++) {
    double X[8];
    for (int I = 0; I < 4; I++) {
      X[2 * I] = m->X[2 * m->conn[4 * e + I]];
      X[2 * I + 1] = m->X[2 * m->conn[4 * e + I] + 1];
    }
    /* ABAQUS's characteristic length of a 2D continuum element is sqrt(area); the
     * option `thickness` uses the layer thickness, the width of the band */
    md->lchar[e] = sc->length_thickness ? m->thickness : sqrt(cell_element_area(X, NULL));
  }
  CW_CALLOC(md->mirror, ndof);
  for (int k = 0; k < m->n_axis_x; k++) md->mirror[2 * m->axis_x[k] + 1] = 1;
  for (int k = 0; k < m->n_axis_y; k++) md->mirror[2 * m->axis_y[k]] = 1;

  CW_CALLOC(md->u, ndof);
  CW_CALLOC(md->ut, ndof);
  CW_CALLOC(md->du, ndof);
  CW_CALLOC(md->u_prev, ndof);
  CW_CALLOC(md->route_prev, ndof);
  CW_CALLOC(md->fint, ndof);
  CW_CALLOC(md->x, ndof);
  CW_CALLOC(md->route, ndof);
  CW_CALLOC(md->gp, md->ngp);
  CW_CALLOC(md->gpt, md->ngp);
  CW_CALLOC(md->sig, 4 * md->ngp);
  CW_CALLOC(md->sigt, 4 * md->ngp);
  CW_CALLOC(md->efailed, ne);
  CW_CALLOC(md->held, nn);
  for (int g = 0; g < md->ngp; g++) mat_state_init(&md->gp[g]);
  memcpy(md->gpt, md->gp, md->ngp * sizeof(mat_state));
  CW_CALL(bc_contact_create(m->n_arc, m->arc, &md->ct));
  for (int p2 = 0; p2 < 2; p2++) {
    CW_CALLOC(md->tied_c[p2], m->n_arc);
    CW_CALLOC(md->lambda[p2], m->n_arc);
    CW_CALLOC(md->tied_prev[p2], m->n_arc);
  }
  md->pl[BC_TOP] = (bc_plane){.comp = 1, .pos0 = sc->radius, .control = BC_ABSENT, .unilateral = 1};
  md->pl[BC_SIDE] = (bc_plane){.comp = 0, .pos0 = sc->radius, .control = BC_ABSENT, .unilateral = 1};

  CW_CALL(build_pattern(md));
  CW_CALLOC(md->rhs, md->neq);
  CW_CALLOC(md->dz, md->neq);
  CW_CALLOC(md->dz_arc, md->neq);
  CW_CALLOC(md->work_a, md->neq);
  CW_CALLOC(md->work_b, md->neq);
  CW_CALLOC(md->work_c, md->neq);
  CW_CALLOC(md->work_d, md->neq);
  CW_CALLOC(md->gupl, md->neq);

  /* CHOLMOD where the tangent is symmetric: Hencky elasticity without plasticity or
   * damage has a potential, and the F-bar form used is variational; otherwise LU. */
  int symmetric = sc->sigma_y == 0;
  md->ls_kind = sc->linear_solver == 1   ? CELL_LS_UMFPACK
                : sc->linear_solver == 2 ? CELL_LS_CHOLMOD
                : symmetric              ? CELL_LS_CHOLMOD
                                         : CELL_LS_UMFPACK;
  CW_CALL(cell_linsolve_create(md->neq, md->Ap, md->Ai, md->ls_kind, &md->ls));
  cell_model_impose(md);
  return 0;
}

void cell_model_destroy(cell_model **pmd)
{
  cell_model *md = *pmd;
  if (!md) return;
  cell_linsolve_destroy(&md->ls);
  bc_contact_destroy(&md->ct);
  free(md->lchar);
  free(md->mirror);
  free(md->u);
  free(md->ut);
  free(md->du);
  free(md->u_prev);
  free(md->route_prev);
  free(md->fint);
  free(md->x);
  free(md->route);
  free(md->gp);
  free(md->gpt);
  free(md->sig);
  free(md->sigt);
  free(md->efailed);
  free(md->held);
  for (int p = 0; p < 2; p++) {
    free(md->tied_c[p]);
    free(md->lambda[p]);
    free(md->tied_prev[p]);
  }
  free(md->Ap);
  free(md->Ai);
  free(md->Ax);
  free(md->diag);
  free(md->epos);
  free(md->rhs);
  free(md->dz);
  free(md->dz_arc);
  free(md->work_a);
  free(md->work_b);
  free(md->work_c);
  free(md->work_d);
  free(md->gupl);
  free(md);
  *pmd = NULL;
}

/* ---- constraints and assembly ----------------------------------------------------------- */

void cell_model_impose(cell_model *md)
{
  const cell_mesh *m = md->m;
  const int ndof = md->ndof;
  for (int d = 0; d < ndof; d++) {
    md->route[d] = d;
    if (md->mirror[d]) {
      md->ut[d] = 0;
      md->route[d] = -1;
    }
  }
  for (int n = 0; n < md->nnode; n++)
    if (md->held[n])
      for (int c = 0; c < 2; c++) {
        md->ut[2 * n + c] = md->u[2 * n + c];
        md->route[2 * n + c] = -1;
      }
  for (int p = 0; p < 2; p++) {
    const bc_plane *pl = &md->pl[p];
    if (pl->control == BC_ABSENT) continue;
    double L = bc_plane_position(pl);
    for (int k = 0; k < m->n_arc; k++) {
      if (!md->ct->tied[p][k]) continue;
      int d = 2 * m->arc[k] + pl->comp;
      md->ut[d] = L - m->X[d]; /* exactly on the plane */
      md->route[d] = pl->control == BC_FORCE ? ndof + p : -1;
    }
  }
  for (int d = 0; d < ndof; d++) md->x[d] = m->X[d] + md->ut[d];
}

/* The plane equation is live when the plane is force controlled and carries a node. */
static int plane_live(const cell_model *md, int p)
{
  if (md->pl[p].control != BC_FORCE) return 0;
  for (int k = 0; k < md->m->n_arc; k++)
    if (md->ct->tied[p][k]) return 1;
  return 0;
}

int cell_model_assemble(cell_model *md, int tangent)
{
  double t0 = cell_clock();
  const cell_mesh *m = md->m;
  memset(md->fint, 0, md->ndof * sizeof(double));
  memset(md->rhs, 0, md->neq * sizeof(double));
  if (tangent) memset(md->Ax, 0, md->nnz * sizeof(double));
  md->step_factor = 1;
  md->upl_sum = 0;
  if (md->track_upl) memset(md->gupl, 0, md->neq * sizeof(double));
  cell_elem_ctx ec = {.kind = md->kind, .fbar = 1, .element_damage = !md->sc->damage_point};
  ec.in.tangent = tangent;
  ec.in.dt = 0;
  ec.in.step_deqps = md->sc->step_deqps;
  ec.in.step_dD = md->sc->step_dD;
  int status = 0;
  for (int e = 0; e < m->nelem; e++) {
    if (md->efailed[e]) continue;
    const int *cn = m->conn + 4 * e;
    double X[8], ue[8], fe[8], Ke[64], sf;
    int dofs[8];
    for (int I = 0; I < 4; I++)
      for (int c = 0; c < 2; c++) {
        dofs[2 * I + c] = 2 * cn[I] + c;
        X[2 * I + c] = m->X[2 * cn[I] + c];
        ue[2 * I + c] = md->ut[2 * cn[I] + c];
      }
    int layer = m->eset[e] == CELL_SET_LAYER;
    ec.mat = layer ? &md->mat_layer : &md->mat;
    ec.in.damage = layer && md->damage_on;
    double upl[9] = {0};
    ec.upl = md->track_upl && ec.in.damage ? upl : NULL;
    ec.in.length = md->lchar[e];
    ec.in.dt = md->dt;
    int rc = cell_element(&ec, X, ue, md->gp + 4 * e, md->gpt + 4 * e, fe, tangent ? Ke : NULL,
                          (double(*)[4])(md->sigt + 16 * e), &sf);
    if (rc != CELL_ELEM_OK) {
      status = CELL_INC_CUT;
      break;
    }
    if (sf < md->step_factor) md->step_factor = sf;
    if (ec.upl) {
      md->upl_sum += upl[8];
      for (int i = 0; i < 8; i++) {
        int r = md->route[dofs[i]];
        if (r >= 0) md->gupl[r] += upl[i];
      }
    }
    for (int i = 0; i < 8; i++) {
      md->fint[dofs[i]] += fe[i];
      int r = md->route[dofs[i]];
      if (r >= 0) md->rhs[r] += fe[i];
    }
    if (!tangent) continue;
    for (int i = 0; i < 8; i++) {
      int ri = md->route[dofs[i]];
      if (ri < 0) continue;
      for (int j = 0; j < 8; j++) {
        int rj = md->route[dofs[j]];
        if (rj < 0) continue;
        int pos = (ri == dofs[i] && rj == dofs[j]) ? md->epos[64 * e + 8 * i + j]
                                                    : find_pos(md, ri, rj);
        md->Ax[pos] += Ke[8 * i + j];
      }
    }
  }
  /* identity rows of the equations that are not live; the prescribed force of a live
   * force-controlled plane (compressive positive: r_p = sum f_int + F) */
  for (int d = 0; d < md->ndof; d++)
    if (md->route[d] != d) {
      md->rhs[d] = 0;
      if (tangent) md->Ax[md->diag[d]] = 1;
    }
  for (int p = 0; p < 2; p++) {
    int k = md->ndof + p;
    if (plane_live(md, p)) {
      md->rhs[k] += md->pl[p].force;
    } else {
      md->rhs[k] = 0;
      if (tangent) {
        /* a dead plane equation: clear the row and column it might have received and
         * put 1 on the diagonal */
        md->Ax[md->diag[k]] = 1;
      }
    }
  }
  md->n_assembly++;
  md->t_assembly += cell_clock() - t0;
  return status;
}

/* Scale of the nodal forces: the largest internal force, with a floor so that an
 * unloaded state still has a meaningful tolerance. */
static double force_scale(const cell_model *md)
{
  double f = 0;
  for (int d = 0; d < md->ndof; d++) f = fmax(f, fabs(md->fint[d]));
  for (int p = 0; p < 2; p++)
    if (md->pl[p].control == BC_FORCE) f = fmax(f, fabs(md->pl[p].force));
  double s = md->sc->sigma_y > 0 ? md->sc->sigma_y : 1e-3 * md->sc->E;
  double h = md->sc->radius / md->sc->hoop_elements;
  double area = md->kind == CW_AXISYMMETRIC ? 2 * M_PI * md->sc->radius * h : h;
  return fmax(f, 1e-3 * s * area);
}

/* Largest residual over the live equations; the plane equations (a sum over many nodes)
 * are measured against the plane's reaction. */
static double residual_norm(cell_model *md, double fscale)
{
  double r = 0;
  for (int d = 0; d < md->ndof; d++)
    if (md->route[d] == d) r = fmax(r, fabs(md->rhs[d]) / fscale);
  for (int p = 0; p < 2; p++)
    if (plane_live(md, p)) {
      double R = fabs(cell_model_reaction(md, p));
      r = fmax(r, fabs(md->rhs[md->ndof + p]) / fmax(fscale, R));
    }
  return r;
}

/* 2-norm of the live residual over the force scale: the merit of the line search. */
static double merit_norm(cell_model *md, double fscale)
{
  double r = 0;
  for (int d = 0; d < md->ndof; d++)
    if (md->route[d] == d) r += md->rhs[d] * md->rhs[d];
  for (int p = 0; p < 2; p++)
    if (plane_live(md, p)) r += md->rhs[md->ndof + p] * md->rhs[md->ndof + p];
  return sqrt(r) / fscale;
}

/* The tangent predictor of a displacement-controlled increment without a last increment
 * to extrapolate (a stage's first, one after a relaxation): the prescribed motion of the
 * tied nodes is spread into the body by a tangent solve,
 *   K dz = -(r_c + dr/dW . dW),
 * dr/dW . dW by a one-sided difference of the residual and K the tangent at its far
 * point: both on the branch the motion takes (elastic unloading of a plastic point,
 * say).  Without it the first iterate puts the whole plane travel into the layer
 * elements under the contact (one element, R/30, thick): strains of a percent, plastic
 * flow and damage that exist only in that iterate, and a softening tangent that sends
 * Newton far away (unloading at RD 0.979, N = 1080: 25 iterations and cuts per
 * increment without it, 4 with it).  ut and the live plane positions
 * receive the prediction; a singular or failed solve leaves the plain predictor. */
static int tangent_predictor(cell_model *md, const double W_target[2], const cell_newton_opts *o)
{
  const double R = md->sc->radius;
  double dWmax = 0;
  for (int p = 0; p < 2; p++)
    if (md->pl[p].control == BC_POSITION) dWmax = fmax(dWmax, fabs(W_target[p] - md->W_c[p]));
  if (!(dWmax > 0)) return 0;
  const double delta = fmin(1, 1e-7 * R / dWmax);
  double *rc = md->work_a, *b = md->work_b;
  memcpy(md->ut, md->u, md->ndof * sizeof(double));
  for (int p = 0; p < 2; p++) md->pl[p].W = md->W_c[p];
  cell_model_impose(md);
  int e = cell_model_assemble(md, 0);
  if (e < 0) return e;
  int ok = e != CELL_INC_CUT;
  memcpy(rc, md->rhs, md->neq * sizeof(double));
  if (ok) {
    /* the tangent a little way along the motion: the branch each point takes (the
     * committed state's own tangent is the plastic one at every point on the yield
     * surface, also where the motion unloads it) */
    for (int p = 0; p < 2; p++)
      if (md->pl[p].control == BC_POSITION)
        md->pl[p].W = md->W_c[p] + delta * (W_target[p] - md->W_c[p]);
    cell_model_impose(md);
    e = cell_model_assemble(md, 1);
    if (e < 0) return e;
    ok = e != CELL_INC_CUT;
  }
  if (ok) {
    for (int k = 0; k < md->neq; k++) b[k] = -(rc[k] + (md->rhs[k] - rc[k]) / delta);
    e = cell_linsolve_system(md->ls, md->Ax, b, md->dz, o->krylov_rtol, o->krylov_maxit);
    if (e < 0) return e;
    ok = e == CELL_LS_OK;
  }
  for (int p = 0; p < 2; p++) {
    md->pl[p].W = md->W_c[p];
    if (md->pl[p].control == BC_POSITION) md->pl[p].W = W_target[p];
  }
  if (ok) {
    for (int d = 0; d < md->ndof; d++)
      if (md->route[d] == d) md->ut[d] += md->dz[d];
    for (int p = 0; p < 2; p++)
      if (plane_live(md, p)) md->pl[p].W += md->dz[md->ndof + p];
  }
  cell_model_impose(md);
  return 0;
}

/* The iterate an update starts from, for step_back. */
static void remember_point(cell_model *md, double W_prev[2], int live_prev[2])
{
  memcpy(md->u_prev, md->ut, md->ndof * sizeof(double));
  memcpy(md->route_prev, md->route, md->ndof * sizeof(int));
  for (int p = 0; p < 2; p++) {
    W_prev[p] = md->pl[p].W;
    live_prev[p] = plane_live(md, p);
    memcpy(md->tied_prev[p], md->ct->tied[p], md->m->n_arc);
  }
}

/* Backtracking: the iterate the last update started from (u_prev, its routing, W_prev,
 * tied_prev) plus s times that update (dz), its contact set restored. */
static void step_back(cell_model *md, double s, const double W_prev[2], const int live_prev[2])
{
  for (int d = 0; d < md->ndof; d++)
    if (md->route_prev[d] == d) md->ut[d] = md->u_prev[d] + s * md->dz[d];
  for (int p = 0; p < 2; p++) {
    md->pl[p].W = W_prev[p] + (live_prev[p] ? s * md->dz[md->ndof + p] : 0);
    memcpy(md->ct->tied[p], md->tied_prev[p], md->m->n_arc);
  }
  cell_model_impose(md);
}

/* The largest nodal component of the update dz over the free dofs; a node moved by more
 * than CELL_MECHANISM_REACH times dlim is counted in lim_node/lim_hits (consecutive
 * updates moving the same node that far: the signature of a mechanism). */
static double track_update(cell_model *md, double dlim)
{
  double dmax = 0;
  int dm = -1;
  for (int d = 0; d < md->ndof; d++)
    if (md->route[d] == d && fabs(md->dz[d]) > dmax) dmax = fabs(md->dz[d]), dm = d;
  if (dmax > CELL_MECHANISM_REACH * dlim) {
    const int node = dm / 2;
    md->lim_hits = node == md->lim_node ? md->lim_hits + 1 : 1;
    md->lim_node = node;
  } else {
    md->lim_hits = 0;
  }
  return dmax;
}

/* Is node n an arc node held by nothing but damaged layer elements (D >= 0.5, see
 * cell_model_fail_crack_tip)?  Its most damaged element goes to *worst. */
static int held_by_damage(const cell_model *md, int n, int *worst, double *Dworst)
{
  const cell_mesh *m = md->m;
  *worst = -1;
  *Dworst = 0;
  for (int e = 0; e < m->nelem; e++) {
    if (md->efailed[e]) continue;
    int has = 0;
    for (int I = 0; I < 4; I++) has |= m->conn[4 * e + I] == n;
    if (!has) continue;
    double De = 0;
    for (int g = 0; g < 4; g++) De = fmax(De, md->gp[4 * e + g].Dv);
    if (m->eset[e] != CELL_SET_LAYER || De < 0.5) return 0;
    if (*worst < 0 || De > *Dworst) *worst = e, *Dworst = De;
  }
  if (*worst < 0) return 0;
  for (int k = 0; k < m->n_arc; k++)
    if (m->arc[k] == n) return 1;
  return 0;
}

int cell_model_mechanism_node(const cell_model *md)
{
  return md->lim_hits >= CELL_MECHANISM_HITS ? md->lim_node : -1;
}

/* A mechanism at a crack tip: CELL_MECHANISM_HITS consecutive updates have thrown the
 * same node beyond CELL_MECHANISM_REACH half elements, and that node is held only by
 * damaged layer elements.  Newton stops there: more iterations only crawl along the
 * mechanism. */
static int at_mechanism(const cell_model *md)
{
  int e;
  double D;
  const int n = cell_model_mechanism_node(md);
  return md->damage_on && n >= 0 && held_by_damage(md, n, &e, &D);
}

/* Half an element's hoop width at the layer's inner edge: the update limit. */
static double half_element(const cell_model *md)
{
  return 0.5 * M_PI / 2 * (md->sc->radius - md->sc->layer_thickness) / md->sc->hoop_elements;
}

int cell_model_solve(cell_model *md, const double W_target[2], double dt, double extrap,
                     const cell_newton_opts *o, int *iters, cell_inc_status *status)
{
  const double R = md->sc->radius;
  /* a penetration below the displacement tolerance is not acted on (SPEC: |gap| <= 1e-10 R) */
  const double gap_tol = o->tol_disp * R;
  md->dt = dt;
  md->track_upl = md->damage_on; /* the fracture-process increment, for path following */
  bc_contact_new_increment(md->ct);
  for (int p = 0; p < 2; p++) {
    md->pl[p].W = md->W_c[p];
    if (md->pl[p].control == BC_POSITION) md->pl[p].W = W_target[p];
  }
  for (int d = 0; d < md->ndof; d++) md->ut[d] = md->u[d] + extrap * md->du[d];
  for (int p = 0; p < 2; p++)
    if (md->pl[p].control == BC_FORCE) md->pl[p].W = md->W_c[p] + extrap * md->dW[p];
  *iters = 0;
  *status = CELL_INC_DIVERGED;
  md->lim_node = -1, md->lim_hits = 0;
  md->why[0] = '\0';
  int cycled = 0;
  double r0 = -1;
  int plane_live_prev[2] = {0, 0};

  if (extrap == 0) {
    int rc = tangent_predictor(md, W_target, o);
    if (rc < 0) return rc;
  }
  /* Nodes pushed through a plane by the prescribed motion are tied before the first
   * assembly, on the predictor's positions. */
  cell_model_impose(md);
  for (int p = 0; p < 2; p++)
    bc_activate(md->ct, p, &md->pl[p], md->x, gap_tol, o->max_toggles, &cycled);
  cell_model_impose(md);

  /* Newton on the displacements with an active set: after every update, free nodes
   * that penetrate are tied (projected onto the plane, so no node ever penetrates); once
   * an iterate is nearly in equilibrium (relative residual below tol_release), tied
   * nodes of unilateral planes whose contact force is tensile are released.
   * Each change re-routes the dofs and the system is assembled again.  A node that
   * changes state max_toggles times within the increment is frozen tied (bc_release):
   * an active set that would cycle is resolved, not iterated forever. */
  /* Backtracking line search on the Newton direction (merit: the 2-norm of the live
   * residual): a full step that inverts an element, or that increases the merit, is
   * halved, up to max_backtracks times, before the increment is given up.  Contact
   * activations of the rejected step are undone with it. */
  double s = 1, merit_prev = 0, W_prev[2] = {0, 0};
  int have_dir = 0, tries = 0;
  const int max_backtracks = 4;
  for (;;) {
    int rc = cell_model_assemble(md, 1);
    if (rc < 0) return rc;
    double fs = 0, rn = INFINITY, merit = INFINITY;
    if (rc != CELL_INC_CUT) {
      fs = force_scale(md);
      rn = residual_norm(md, fs);
      merit = merit_norm(md, fs);
    }
    if (have_dir && tries < max_backtracks &&
        (rc == CELL_INC_CUT || !isfinite(merit) || merit > (1 - 1e-4 * s) * merit_prev)) {
      s *= 0.5;
      tries++;
      step_back(md, s, W_prev, plane_live_prev);
      continue;
    }
    if (rc == CELL_INC_CUT) {
      *status = CELL_INC_CUT;
      return 0;
    }
    if (!isfinite(rn)) {
      failed_because(md, "a non-finite residual");
      return *status = CELL_INC_DIVERGED, 0;
    }
    have_dir = 0;
    tries = 0;
    /* releases are decided on nearly equilibrated iterates only: the contact forces of
     * an iterate far from equilibrium say little, and acting on them makes the set
     * chatter */
    int released = 0;
    for (int p = 0; p < 2 && rn <= o->tol_release; p++) {
      if (!md->pl[p].unilateral) continue;
      bc_contact_forces(md->ct, p, &md->pl[p], md->fint, md->lambda[p]);
      released += bc_release(md->ct, p, &md->pl[p], md->lambda[p], o->tol_force * fs,
                             o->max_toggles, &cycled);
    }
    if (released) {
      cell_model_impose(md);
      continue;
    }
    if (r0 < 0) r0 = rn;
    if (rn <= o->tol_force) {
      *status = CELL_INC_CONVERGED;
      return 0;
    }
    if (*iters >= o->max_iterations) {
      failed_because(md, "Newton at its iteration limit (%d), the residual %.2g times the "
                     "tolerance", *iters, rn / o->tol_force);
      break;
    }
    if (rn > 1e8 * fmax(r0, o->tol_force)) { /* blowing up */
      failed_because(md, "Newton diverged (the residual grew %.2g-fold in %d iterations)",
                     rn / fmax(r0, o->tol_force), *iters);
      break;
    }

    for (int k = 0; k < md->neq; k++) md->rhs[k] = -md->rhs[k];
    /* inexact Newton: the linear solve need only be accurate relative to the current
     * residual (forcing term 0.1 rn, at most 1e-2): superlinear convergence, and GMRES
     * on an old factorization stays short */
    double eta = fmin(1e-2, fmax(o->krylov_rtol, 0.1 * rn));
    rc = cell_linsolve_system(md->ls, md->Ax, md->rhs, md->dz, eta, o->krylov_maxit);
    if (rc < 0) return rc;
    if (rc == CELL_LS_SINGULAR) return *status = CELL_INC_SINGULAR, 0;
    (*iters)++;
    md->n_iterations++;
    /* remember the point, the routing and the contact set the direction starts from */
    remember_point(md, W_prev, plane_live_prev);
    merit_prev = merit;
    /* a Newton step that moves a node by more than half an element (a node held by
     * nearly failed elements, a contact front) is shortened to that: the tangent says
     * nothing reliable that far away */
    const double dlim = half_element(md), dmax = track_update(md, dlim);
    if (at_mechanism(md)) {
      failed_at_mechanism(md);
      break;
    }
    s = dmax > dlim ? dlim / dmax : 1;
    have_dir = 1;
    for (int d = 0; d < md->ndof; d++)
      if (md->route[d] == d) md->ut[d] += s * md->dz[d];
    for (int p = 0; p < 2; p++)
      if (plane_live_prev[p]) md->pl[p].W += s * md->dz[md->ndof + p];
    cell_model_impose(md);
    int activated = 0;
    for (int p = 0; p < 2; p++)
      activated += bc_activate(md->ct, p, &md->pl[p], md->x, gap_tol, o->max_toggles, &cycled);
    cell_model_impose(md);
    /* a step that changes the contact set changes the problem: its merit is not
     * comparable, accept it unless it inverts an element */
    if (activated) merit_prev = INFINITY;
  }
  *status = CELL_INC_DIVERGED;
  return 0;
}

/* ---- arc-length increment ---------------------------------------------------------- */

/* Dot product and squared norm over the live equations (free dofs and live planes). */
static double live_dot(const cell_model *md, const double *a, const double *b)
{
  double s = 0;
  for (int d = 0; d < md->ndof; d++)
    if (md->route[d] == d) s += a[d] * b[d];
  for (int p = 0; p < 2; p++)
    if (plane_live(md, p)) s += a[md->ndof + p] * b[md->ndof + p];
  return s;
}

/* The increment of the live unknowns from the committed state, z - z_n. */
static void live_increment(const cell_model *md, double *dz)
{
  for (int d = 0; d < md->ndof; d++) dz[d] = md->ut[d] - md->u[d];
  for (int p = 0; p < 2; p++) dz[md->ndof + p] = md->pl[p].W - md->W_c[p];
}

int cell_model_solve_arclength(cell_model *md, int pd, double dl, double dir, double dt,
                               const cell_newton_opts *o, int *iters, cell_inc_status *status)
{
  /* with an active damaging layer, the increment is controlled by the fracture process:
   * the plastic displacement after initiation summed over the layer grows by dl (a
   * linear constraint after linearization), which only the dissipative branch
   * satisfies; otherwise by the cylindrical arc length */
  const int crack = md->damage_on;
  md->track_upl = crack;
  const cell_mesh *m = md->m;
  const double R = md->sc->radius;
  const double gap_tol = o->tol_disp * R;
  const int neq = md->neq, kp = md->ndof + pd;
  double *zF = md->work_a, *zr = md->work_b, *Dz = md->work_c, *eF = md->work_d;
  md->dt = dt;
  bc_contact_new_increment(md->ct);
  for (int p = 0; p < 2; p++) md->pl[p].W = md->W_c[p];
  memcpy(md->ut, md->u, md->ndof * sizeof(double));
  *iters = 0;
  *status = CELL_INC_DIVERGED;
  md->lim_node = -1, md->lim_hits = 0;
  md->why[0] = '\0';
  int cycled = 0;
  const double lambda_n = md->pl[pd].force;
  double dlam = 0;
  cell_model_impose(md);
  if (!plane_live(md, pd)) return *status = CELL_INC_SINGULAR, 0; /* nothing to pull */

  /* dr/d(lambda) = e_p: the load parameter is the prescribed force of the driven plane */
  memset(eF, 0, neq * sizeof(double));
  eF[kp] = -1;
  int first = 1;
  /* the last update, for backtracking: an update that inverts an element (a nearly
   * failed element near the crack tip, pulled far by the linearization) is halved up to
   * four times before the increment is given up */
  double s_bt = 1, dmu_last = 0, lam_prev = 0, W_prev[2] = {0, 0};
  int have_upd = 0, tries = 0, live_prev[2] = {0, 0};
  for (;;) {
    int rc = cell_model_assemble(md, 1);
    if (rc < 0) return rc;
    if (rc == CELL_INC_CUT && have_upd && tries < 4) {
      s_bt *= 0.5;
      tries++;
      dlam = lam_prev - lambda_n + s_bt * dmu_last;
      md->pl[pd].force = lambda_n + dlam;
      step_back(md, s_bt, W_prev, live_prev);
      continue;
    }
    if (rc == CELL_INC_CUT) return *status = CELL_INC_CUT, 0;
    have_upd = 0;
    tries = 0;
    s_bt = 1;
    double fs = force_scale(md);
    double rn = residual_norm(md, fs);
    if (!isfinite(rn)) {
      failed_because(md, "a non-finite residual");
      return *status = CELL_INC_DIVERGED, 0;
    }
    int released = 0;
    for (int p = 0; p < 2 && rn <= o->tol_release && !first; p++) {
      if (!md->pl[p].unilateral) continue;
      bc_contact_forces(md->ct, p, &md->pl[p], md->fint, md->lambda[p]);
      released += bc_release(md->ct, p, &md->pl[p], md->lambda[p], o->tol_force * fs,
                             o->max_toggles, &cycled);
    }
    if (released) {
      cell_model_impose(md);
      if (!plane_live(md, pd)) return *status = CELL_INC_SINGULAR, 0;
      continue;
    }
    if (!first && rn <= o->tol_force) return *status = CELL_INC_CONVERGED, 0;
    if (*iters >= o->max_iterations) {
      failed_because(md, "Newton on the arc at its iteration limit (%d), the residual %.2g "
                     "times the tolerance", *iters, rn / o->tol_force);
      break;
    }

    /* K zF = -e_p and K zr = -r, both on the tangent of this iterate */
    double eta = fmin(1e-2, fmax(o->krylov_rtol, 0.1 * rn));
    rc = cell_linsolve_system(md->ls, md->Ax, eF, zF, o->krylov_rtol, o->krylov_maxit);
    if (rc < 0) return rc;
    if (rc == CELL_LS_SINGULAR) return *status = CELL_INC_SINGULAR, 0;
    double dmu;
    live_increment(md, Dz);
    if (crack && first) {
      /* predictor: the last increment, scaled to the fracture-process increment wanted
       * (at the committed state the process has no one-sided derivative yet: its points
       * sit on the yield surface); without a usable last increment, a small move of the
       * driven plane along the tangent */
      if (md->dW_arc_ok && md->upl_last > 0) {
        double ratio = dl / md->upl_last;
        if (ratio > 2) ratio = 2;
        if (ratio < 0.1) ratio = 0.1;
        for (int k = 0; k < neq; k++) zr[k] = ratio * md->dz_arc[k];
        dmu = ratio * md->dlam_last;
      } else {
        memset(zr, 0, neq * sizeof(double));
        dmu = zF[kp] != 0 ? dir * 1e-4 * R / zF[kp] : 0;
      }
    } else if (crack) {
      const double c = md->upl_sum, *g = md->gupl;
      {
        for (int k = 0; k < neq; k++) md->rhs[k] = -md->rhs[k];
        rc = cell_linsolve_system(md->ls, md->Ax, md->rhs, zr, eta, o->krylov_maxit);
        if (rc < 0) return rc;
        if (rc == CELL_LS_SINGULAR) return *status = CELL_INC_SINGULAR, 0;
      }
      double gF = 0, gr = 0;
      for (int k = 0; k < neq; k++) {
        gF += g[k] * zF[k];
        gr += g[k] * zr[k];
      }
      if (!(fabs(gF) > 0)) {
        md->track_upl = 0;
        return *status = CELL_INC_SINGULAR, 0; /* no element in the fracture process */
      }
      /* c + g (zr + dmu zF) = dl */
      dmu = (dl - c - gr) / gF;
    } else if (first) {
      /* predictor along the tangent, in the direction of the path: the previous
       * increment's (dir), or the stage's direction of the driven plane */
      memset(zr, 0, neq * sizeof(double));
      double nF = sqrt(live_dot(md, zF, zF));
      dmu = dl / nF;
      double along = md->dW_arc_ok ? live_dot(md, zF, md->dz_arc) : zF[kp] * dir;
      if (along < 0) dmu = -dmu;
    } else {
      for (int k = 0; k < neq; k++) md->rhs[k] = -md->rhs[k];
      rc = cell_linsolve_system(md->ls, md->Ax, md->rhs, zr, eta, o->krylov_maxit);
      if (rc < 0) return rc;
      if (rc == CELL_LS_SINGULAR) return *status = CELL_INC_SINGULAR, 0;
      /* |Dz + zr + dmu zF|^2 = dl^2 (cylindrical arc length, Crisfield 1981) */
      for (int k = 0; k < neq; k++) zr[k] += Dz[k];
      double a = live_dot(md, zF, zF), b = 2 * live_dot(md, zr, zF),
             c = live_dot(md, zr, zr) - dl * dl;
      double disc = b * b - 4 * a * c;
      if (disc < 0) { /* the arc misses the path */
        failed_because(md, "the arc misses the path (no real root of the arc equation)");
        return *status = CELL_INC_DIVERGED, 0;
      }
      double q = -0.5 * (b + copysign(sqrt(disc), b));
      double r1 = q / a, r2 = q != 0 ? c / q : -b / a;
      /* the root that keeps the increment closest in direction to the current one */
      double d1 = 0, d2 = 0;
      for (int k = 0; k < neq; k++) {
        d1 += (zr[k] + r1 * zF[k]) * Dz[k];
        d2 += (zr[k] + r2 * zF[k]) * Dz[k];
      }
      dmu = d1 >= d2 ? r1 : r2;
      for (int k = 0; k < neq; k++) zr[k] -= Dz[k];
    }
    (*iters)++;
    md->n_iterations++;
    remember_point(md, W_prev, live_prev);
    lam_prev = md->pl[pd].force;
    dmu_last = dmu;
    for (int k = 0; k < neq; k++) md->dz[k] = zr[k] + dmu * zF[k];
    track_update(md, half_element(md));
    if (at_mechanism(md)) {
      failed_at_mechanism(md);
      break;
    }
    have_upd = 1;
    dlam += dmu;
    md->pl[pd].force = lambda_n + dlam;
    for (int d = 0; d < md->ndof; d++)
      if (md->route[d] == d) md->ut[d] += md->dz[d];
    for (int p = 0; p < 2; p++)
      if (live_prev[p]) md->pl[p].W += md->dz[md->ndof + p];
    cell_model_impose(md);
    for (int p = 0; p < 2; p++)
      bc_activate(md->ct, p, &md->pl[p], md->x, gap_tol, o->max_toggles, &cycled);
    cell_model_impose(md);
    first = 0;
  }
  (void)m;
  *status = CELL_INC_DIVERGED;
  return 0;
}

/* ---- commit / revert ------------------------------------------------------------------------ */

/* Nodes left without live elements are held (else the system is singular); their
 * candidates are untied and blocked. */
static int update_holds(cell_model *md)
{
  const cell_mesh *m = md->m;
  unsigned char *live = calloc(m->nnode, 1);
  if (!live) return CW_ERROR(CW_ERR_MEM, "out of memory");
  for (int e = 0; e < m->nelem; e++)
    if (!md->efailed[e])
      for (int I = 0; I < 4; I++) live[m->conn[4 * e + I]] = 1;
  for (int n = 0; n < m->nnode; n++) md->held[n] = !live[n];
  for (int k = 0; k < m->n_arc; k++) {
    md->ct->blocked[k] = md->held[m->arc[k]];
    if (md->held[m->arc[k]])
      for (int p = 0; p < 2; p++) md->ct->tied[p][k] = md->tied_c[p][k] = 0;
  }
  free(live);
  return 0;
}

int cell_model_fail_crack_tip(cell_model *md, int node, double *D_failed)
{
  const cell_mesh *m = md->m;
  /* per node: held by firm elements (not layer, or D < 0.5)?  its most damaged element */
  unsigned char *firm = calloc(m->nnode, 1);
  int *worst = malloc(m->nnode * sizeof(int));
  double *Dworst = calloc(m->nnode, sizeof(double));
  if (!firm || !worst || !Dworst) {
    free(firm), free(worst), free(Dworst);
    return CW_ERROR(CW_ERR_MEM, "out of memory");
  }
  for (int n = 0; n < m->nnode; n++) worst[n] = -1;
  for (int e = 0; e < m->nelem; e++) {
    if (md->efailed[e]) continue;
    double De = 0;
    for (int g = 0; g < 4; g++) De = fmax(De, md->gp[4 * e + g].Dv);
    for (int I = 0; I < 4; I++) {
      const int n = m->conn[4 * e + I];
      if (m->eset[e] != CELL_SET_LAYER || De < 0.5) firm[n] = 1;
      if (worst[n] < 0 || De > Dworst[n]) worst[n] = e, Dworst[n] = De;
    }
  }
  int best = -1;
  double Dbest = 0;
  for (int k = 0; k < m->n_arc; k++) {
    const int n = m->arc[k];
    if (node >= 0 && n != node) continue;
    if (worst[n] >= 0 && !firm[n] && Dworst[n] > Dbest) Dbest = Dworst[n], best = worst[n];
  }
  free(firm), free(worst), free(Dworst);
  if (best < 0) return 0;
  md->efailed[best] = 1;
  for (int g = 0; g < 4; g++) md->gp[4 * best + g].failed = 1;
  *D_failed = Dbest;
  CW_CALL(update_holds(md));
  cell_model_revert(md);
  return 1;
}

int cell_model_commit(cell_model *md, double dt)
{
  const cell_mesh *m = md->m;
  for (int d = 0; d < md->ndof; d++) md->du[d] = md->ut[d] - md->u[d];
  for (int p = 0; p < 2; p++) md->dW[p] = md->pl[p].W - md->W_c[p];
  live_increment(md, md->dz_arc); /* the direction of the path, for the arc length */
  md->dW_arc_ok = 1;
  md->upl_last = md->track_upl ? md->upl_sum : 0;
  memcpy(md->u, md->ut, md->ndof * sizeof(double));
  memcpy(md->gp, md->gpt, md->ngp * sizeof(mat_state));
  memcpy(md->sig, md->sigt, 4 * md->ngp * sizeof(double));
  for (int p = 0; p < 2; p++) {
    md->W_c[p] = md->pl[p].W;
    memcpy(md->tied_c[p], md->ct->tied[p], m->n_arc);
  }
  md->time += dt;
  /* An element fails once one of its points has (ABAQUS: "at any one integration
   * location"): it leaves the assembly; nodes left without live elements are held. */
  int newly = 0;
  for (int e = 0; e < m->nelem; e++) {
    if (md->efailed[e]) continue;
    for (int g = 0; g < 4; g++)
      if (md->gp[4 * e + g].failed) {
        md->efailed[e] = 1;
        newly++;
        break;
      }
  }
  if (newly) CW_CALL(update_holds(md));
  return newly;
}

void cell_model_revert(cell_model *md)
{
  for (int p = 0; p < 2; p++) {
    md->pl[p].W = md->W_c[p];
    memcpy(md->ct->tied[p], md->tied_c[p], md->m->n_arc);
  }
  memcpy(md->ut, md->u, md->ndof * sizeof(double));
  cell_model_impose(md);
}

/* ---- quantities ----------------------------------------------------------------------------- */

double cell_model_area(const cell_model *md)
{
  const cell_mesh *m = md->m;
  double A = 0;
  for (int e = 0; e < m->nelem; e++) {
    double X[8], ue[8];
    for (int I = 0; I < 4; I++)
      for (int c = 0; c < 2; c++) {
        X[2 * I + c] = m->X[2 * m->conn[4 * e + I] + c];
        ue[2 * I + c] = md->ut[2 * m->conn[4 * e + I] + c];
      }
    A += cell_element_area(X, ue);
  }
  return A;
}

double cell_model_reaction(cell_model *md, int pl)
{
  if (md->pl[pl].control == BC_ABSENT) return 0;
  return bc_contact_forces(md->ct, pl, &md->pl[pl], md->fint, md->lambda[pl]);
}

double cell_model_contact_length(cell_model *md, int pl, int *ntied)
{
  bc_contact_forces(md->ct, pl, &md->pl[pl], md->fint, md->lambda[pl]);
  return bc_contact_length(md->ct, pl, &md->pl[pl], md->x, md->lambda[pl], ntied);
}

double cell_model_cell_size(const cell_model *md, int pl)
{
  if (md->pl[pl].control != BC_ABSENT) return bc_plane_position(&md->pl[pl]);
  /* no plane: the extent of the particle along that axis */
  double L = 0;
  int c = md->pl[pl].comp;
  for (int n = 0; n < md->nnode; n++) L = fmax(L, md->x[2 * n + c]);
  return L;
}

int cell_model_failed_layer(const cell_model *md)
{
  int n = 0;
  for (int e = 0; e < md->nelem; e++) n += md->efailed[e] && md->m->eset[e] == CELL_SET_LAYER;
  return n;
}

void cell_model_profile(cell_model *md, int pl, double *coord, double *p)
{
  bc_contact_forces(md->ct, pl, &md->pl[pl], md->fint, md->lambda[pl]);
  bc_pressure(md->ct, pl, md->x, md->lambda[pl], md->kind, coord, p);
}

/* ---- checkpoints ---------------------------------------------------------------------------- */

int cell_model_save(const cell_model *md, cell_checkpoint *ck)
{
  const cell_mesh *m = md->m;
  if (!ck->u) CW_CALL(cell_checkpoint_alloc(ck, m->nnode, m->nelem, m->n_arc));
  memcpy(ck->u, md->u, md->ndof * sizeof(double));
  memcpy(ck->gp, md->gp, md->ngp * sizeof(mat_state));
  memcpy(ck->sig, md->sig, 4 * md->ngp * sizeof(double));
  memcpy(ck->efailed, md->efailed, m->nelem);
  for (int p = 0; p < 2; p++) {
    ck->W[p] = md->W_c[p];
    memcpy(ck->tied[p], md->tied_c[p], m->n_arc);
  }
  ck->time = md->time;
  ck->damage_on = md->damage_on;
  return 0;
}

int cell_model_load(cell_model *md, const cell_checkpoint *ck)
{
  const cell_mesh *m = md->m;
  CW_CHECK(ck->nnode == m->nnode && ck->nelem == m->nelem && ck->n_arc == m->n_arc,
           CW_ERR_INPUT, "checkpoint does not match the mesh (%d nodes, %d elements; mesh has %d, %d)",
           ck->nnode, ck->nelem, m->nnode, m->nelem);
  memcpy(md->u, ck->u, md->ndof * sizeof(double));
  memcpy(md->gp, ck->gp, md->ngp * sizeof(mat_state));
  memcpy(md->gpt, ck->gp, md->ngp * sizeof(mat_state));
  memcpy(md->sig, ck->sig, 4 * md->ngp * sizeof(double));
  memcpy(md->sigt, ck->sig, 4 * md->ngp * sizeof(double));
  memcpy(md->efailed, ck->efailed, m->nelem);
  for (int p = 0; p < 2; p++) {
    md->W_c[p] = ck->W[p];
    memcpy(md->tied_c[p], ck->tied[p], m->n_arc);
  }
  md->time = ck->time;
  md->damage_on = ck->damage_on;
  /* held, frozen and blocked nodes follow from the failed and damaged elements */
  CW_CALL(update_holds(md));
  cell_model_revert(md);
  return 0;
}
