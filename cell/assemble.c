/* assemble.c -- the fixed sparsity pattern, the routing of the dofs (impose) and the
 * assembly of the internal force and tangent into that pattern (see model.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cw_err.h"
#include "model_impl.h"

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

int cell_model_build_pattern(cell_model *md)
{
  const cell_mesh *m = md->m;
  const int neq = md->neq;
  /* the temporaries, freed on every way out (an allocation failure included) */
  unsigned char *is_arc = calloc((size_t)m->nnode + 1, 1);
  int *cnt = calloc((size_t)neq + 1, sizeof(int)), *start = calloc((size_t)neq + 1, sizeof(int));
  int *rows = NULL;
  if (!is_arc || !cnt || !start) {
    free(is_arc);
    free(cnt);
    free(start);
    return CW_ERROR(CW_ERR_MEM, "out of memory building the pattern");
  }
  for (int k = 0; k < m->n_arc; k++) is_arc[m->arc[k]] = 1;

  /* Two passes over the elements: count the (column, row) candidates per column with
   * duplicates, fill them, then sort and unique each column. */
  for (int pass = 0; pass < 2; pass++) {
    if (pass == 1) {
      start[0] = 0;
      for (int c = 0; c < neq; c++) start[c + 1] = start[c] + cnt[c];
      rows = malloc((size_t)start[neq] * sizeof(int) + 1);
      if (!rows) {
        free(is_arc);
        free(cnt);
        free(start);
        return CW_ERROR(CW_ERR_MEM, "out of memory building the pattern");
      }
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
  int cap = start[neq] + 3 * neq;
  md->Ap = calloc((size_t)neq + 1, sizeof(int));
  md->Ai = malloc((size_t)cap * sizeof(int));
  if (!md->Ap || !md->Ai) {
    free(is_arc);
    free(cnt);
    free(start);
    free(rows);
    return CW_ERROR(CW_ERR_MEM, "out of memory building the pattern");
  }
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
  CW_CALLOC(md->eK, 64 * m->nelem);
  CW_CALLOC(md->etan, m->nelem);
  CW_CALLOC(md->eref, m->nelem);
  for (int e = 0; e < m->nelem; e++) {
    double X[8];
    for (int I = 0; I < 4; I++)
      for (int c = 0; c < 2; c++) X[2 * I + c] = m->X[2 * m->conn[4 * e + I] + c];
    cell_element_reference(md->kind, X, md->eref + e); /* a broken element: ok = 0 */
  }
  CW_CALLOC(md->ef, 8 * m->nelem);
  CW_CALLOC(md->eupl, 9 * m->nelem);
  CW_CALLOC(md->esf, m->nelem);
  CW_CALLOC(md->erc, m->nelem);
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
      md->ut[d] = L - m->X[d] - md->pend[d]; /* on the plane, or its way still to go */
      md->route[d] = pl->control == BC_FORCE ? ndof + p : -1;
    }
  }
  for (int d = 0; d < ndof; d++) md->x[d] = m->X[d] + md->ut[d];
  md->patch.local = 0; /* a new iterate: every element is assembled again */
}

int cell_model_plane_live(const cell_model *md, int p)
{
  if (md->pl[p].control != BC_FORCE) return 0;
  for (int k = 0; k < md->m->n_arc; k++)
    if (md->ct->tied[p][k]) return 1;
  return 0;
}

/* The element context of an assembly of md (mat, in.damage, in.length and upl are each
 * element's own: elem_ctx_at). */
static cell_elem_ctx elem_ctx(const cell_model *md)
{
  cell_elem_ctx ec = {.kind = md->kind, .fbar = 1, .element_damage = !md->sc->damage_point};
  ec.in.dt = md->dt;
  ec.in.step_deqps = md->sc->step_deqps;
  ec.in.step_dD = md->sc->step_dD;
  return ec;
}

/* The context of element e: ec0 with its material, damage, characteristic length and
 * fracture-process output (if md tracks it). */
static cell_elem_ctx elem_ctx_at(const cell_model *md, const cell_elem_ctx *ec0, int e)
{
  cell_elem_ctx ec = *ec0;
  const int layer = md->m->eset[e] == CELL_SET_LAYER;
  ec.mat = layer ? &md->mat_layer : &md->mat;
  ec.in.damage = layer && md->damage_on;
  ec.upl = md->track_upl && ec.in.damage ? md->eupl + 9 * e : NULL;
  ec.in.length = md->lchar[e];
  return ec;
}

static void elem_disp(const cell_model *md, int e, double ue[8])
{
  const int *cn = md->m->conn + 4 * e;
  for (int I = 0; I < 4; I++)
    for (int c = 0; c < 2; c++) ue[2 * I + c] = md->ut[2 * cn[I] + c];
}

static void elem_dofs(const cell_model *md, int e, int dofs[8])
{
  const int *cn = md->m->conn + 4 * e;
  for (int I = 0; I < 4; I++)
    for (int c = 0; c < 2; c++) dofs[2 * I + c] = 2 * cn[I] + c;
}

/* The tangent's part of the scatter: the pending ties' response, the matrix, the
 * fracture process's gradient, and the unit diagonals of the equations that are not
 * live.  The identity is scaled like the stiffness (E per unit thickness in plane strain,
 * E R in axisymmetry: 1 at R = 1): GMRES preconditioned by the factorization of an
 * earlier tangent, whose tied nodes differ, then sees the same system at any R; with a
 * plain 1 the axisymmetric iterates at R = 1024 differed from R = 1 from the second
 * Newton iteration on (plane strain, whose stiffness does not scale, was bitwise the
 * same). */
static void scatter_tangent(cell_model *md)
{
  const cell_mesh *m = md->m;
  memset(md->Ax, 0, md->nnz * sizeof(double));
  const int pending = md->npend > 0;
  if (pending) memset(md->rpend, 0, md->neq * sizeof(double));
  const int want_upl = md->track_upl && md->damage_on;
  if (md->track_upl) memset(md->gupl, 0, md->neq * sizeof(double));
  for (int e = 0; e < m->nelem; e++) {
    if (md->efailed[e]) continue;
    const double *Ke = md->eK + 64 * e, *upl = md->eupl + 9 * e;
    int dofs[8];
    elem_dofs(md, e, dofs);
    if (want_upl && m->eset[e] == CELL_SET_LAYER)
      for (int i = 0; i < 8; i++) {
        int r = md->route[dofs[i]];
        if (r >= 0) md->gupl[r] += upl[i];
      }
    if (pending)
      for (int j = 0; j < 8; j++) {
        const double pj = md->pend[dofs[j]];
        if (pj == 0) continue;
        for (int i = 0; i < 8; i++) {
          int ri = md->route[dofs[i]];
          if (ri >= 0) md->rpend[ri] += Ke[8 * i + j] * pj;
        }
      }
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
  const double one = md->kind == CW_AXISYMMETRIC ? md->sc->radius : 1;
  for (int d = 0; d < md->ndof; d++)
    if (md->route[d] != d) md->Ax[md->diag[d]] = one;
  /* a dead plane equation: 1 on its diagonal */
  for (int p = 0; p < 2; p++)
    if (!cell_model_plane_live(md, p)) md->Ax[md->diag[md->ndof + p]] = one;
}

/* The start of every element's material path (solver.path), once per committed state:
 * the committed displacements and those one increment before (u - du, for the parabola).
 * An element whose start is inadmissible integrates by the radial return (path_ok 0). */
static void path_starts(cell_model *md)
{
  const cell_elem_ctx ec0 = elem_ctx(md);
  const int nel = md->m->nelem, par = md->sc->path_integration == 2;
#pragma omp parallel for schedule(dynamic, 16)
  for (int e = 0; e < nel; e++) {
    if (md->efailed[e]) continue;
    const int *cn = md->m->conn + 4 * e;
    double u0[8], um[8];
    for (int I = 0; I < 4; I++)
      for (int c = 0; c < 2; c++) {
        const int d = 2 * cn[I] + c;
        u0[2 * I + c] = md->u[d];
        um[2 * I + c] = md->u[d] - md->du[d];
      }
    const cell_elem_ctx ec = elem_ctx_at(md, &ec0, e);
    md->path_ok[e] = cell_element_path_start(&ec, md->eref + e, u0, par ? um : NULL,
                                             md->gp + 4 * e, md->path_start + 4 * e) ==
                     CELL_ELEM_OK;
  }
  md->path_stamp = md->n_commit;
}

/* The elements, each alone (its points' trial states and stresses are its own), on every
 * core: the residual pass (keeping what the tangent needs if keep) or the tangent pass.
 * The element and material work is about 85 % of an assembly (perf, default compaction).
 * Dynamic chunks: on a shared machine one core may be busy with another job, and the
 * other thread then takes more of the elements. */
static void element_pass(cell_model *md, int tangent_pass, int keep, const unsigned char *only)
{
  /* the material path of solver.path (chord or parabola): the parabola where the control
   * knows the last increment (path_r > 0, parabola only), else the chord */
  const int path = md->path_start != NULL;
  if (!tangent_pass && path && md->path_stamp != md->n_commit) path_starts(md);
  const cell_elem_ctx ec0 = elem_ctx(md);
  const int nel = md->m->nelem;
#pragma omp parallel for schedule(dynamic, 16)
  for (int e = 0; e < nel; e++) {
    if (md->efailed[e] || (only && !only[e])) continue;
    double ue[8];
    elem_disp(md, e, ue);
    cell_elem_ctx ec = elem_ctx_at(md, &ec0, e);
    if (tangent_pass) {
      cell_element_tangent(&ec, md->eref + e, ue, md->etan + e, md->eK + 64 * e);
      continue;
    }
    if (path && md->path_ok[e]) {
      ec.path = md->path_start + 4 * e;
      ec.path_r = md->sc->path_integration == 2 ? md->path_r : 0; /* 0: the chord */
      ec.path_chords = md->sc->path_chords;
    }
    memset(md->eupl + 9 * e, 0, 9 * sizeof(double));
    md->erc[e] = cell_element_residual(&ec, md->eref + e, ue, md->gp + 4 * e, md->gpt + 4 * e,
                                       md->ef + 8 * e, (double(*)[4])(md->sigt + 16 * e),
                                       md->esf + e, keep ? md->etan + e : NULL);
  }
}

int cell_model_assemble_mode(cell_model *md, cell_asm_mode mode)
{
  double t0 = cell_clock();
  const cell_mesh *m = md->m;
  memset(md->fint, 0, md->ndof * sizeof(double));
  memset(md->rhs, 0, md->neq * sizeof(double));
  md->step_factor = 1;
  md->upl_sum = 0;
  md->tangent_due = 0;
  if (md->track_upl) memset(md->gupl, 0, md->neq * sizeof(double));
  const int keep = mode != CELL_ASM_RESIDUAL; /* the material's tangent, for K */
  /* Two passes: the elements (element_pass), then the scatter into the global arrays,
   * serially in element order, so that every sum is formed in the same order as by one
   * thread: results do not depend on the number of threads. */
  /* after the predictor's local correction (or its undo) only the patch's elements moved */
  const unsigned char *only = md->patch.local && keep ? md->patch.elem : NULL;
  md->patch.local = 0;
  element_pass(md, 0, keep, only);
  const int nel = m->nelem;
  const int want_upl = md->track_upl;
  int status = 0;
  for (int e = 0; e < nel; e++) {
    if (md->efailed[e]) continue;
    if (md->erc[e] != CELL_ELEM_OK) {
      status = CELL_ASSEMBLY_DOMAIN;
      break;
    }
    const double *fe = md->ef + 8 * e, *upl = md->eupl + 9 * e;
    int dofs[8];
    elem_dofs(md, e, dofs);
    if (md->esf[e] < md->step_factor) md->step_factor = md->esf[e];
    if (want_upl && m->eset[e] == CELL_SET_LAYER && md->damage_on) md->upl_sum += upl[8];
    for (int i = 0; i < 8; i++) {
      md->fint[dofs[i]] += fe[i];
      int r = md->route[dofs[i]];
      if (r >= 0) md->rhs[r] += fe[i];
    }
  }
  /* the equations that are not live have no residual; a live force-controlled plane has
   * its prescribed force (compressive positive: r_p = sum f_int + F) */
  for (int d = 0; d < md->ndof; d++)
    if (md->route[d] != d) md->rhs[d] = 0;
  for (int p = 0; p < 2; p++) {
    int k = md->ndof + p;
    if (cell_model_plane_live(md, p)) md->rhs[k] += md->pl[p].force;
    else md->rhs[k] = 0;
  }
  md->tangent_due = keep && status == 0;
  md->n_assembly++;
  md->t_assembly += cell_clock() - t0;
  /* the tangent at once: the deferred one completed (the same operations) */
  if (mode == CELL_ASM_TANGENT) CW_CALL(cell_model_complete_tangent(md));
  return status;
}

int cell_model_assemble(cell_model *md, int tangent)
{
  return cell_model_assemble_mode(md, tangent ? CELL_ASM_TANGENT : CELL_ASM_RESIDUAL);
}

int cell_model_complete_tangent(cell_model *md)
{
  if (!md->tangent_due) return 0;
  double t0 = cell_clock();
  element_pass(md, 1, 1, NULL);
  scatter_tangent(md);
  md->tangent_due = 0;
  md->t_assembly += cell_clock() - t0;
  return 0;
}

/* ---- newly tied nodes -------------------------------------------------------------------- */

void cell_model_pend_clear(cell_model *md)
{
  if (md->npend) memset(md->pend, 0, md->ndof * sizeof(double));
  md->npend = 0;
}

void cell_model_pend_new_ties(cell_model *md)
{
  const cell_mesh *m = md->m;
  for (int p = 0; p < 2; p++) {
    if (md->pl[p].control == BC_ABSENT) continue;
    const double L = bc_plane_position(&md->pl[p]);
    for (int k = 0; k < m->n_arc; k++)
      if (md->ct->tied[p][k] && !md->tied_was[p][k]) {
        const int d = 2 * m->arc[k] + md->pl[p].comp;
        md->pend[d] = L - m->X[d] - md->ut[d];
        if (md->pend[d] != 0) md->npend++;
      }
  }
}

void cell_model_pend_scale(cell_model *md, double s)
{
  md->npend = 0;
  for (int d = 0; d < md->ndof; d++) {
    md->pend[d] = md->pend_prev[d] * (1 - s);
    if (md->pend[d] != 0) md->npend++;
  }
}

/* ---- products over the live equations ------------------------------------------------ */

double cell_model_live_dot(const cell_model *md, const double *a, const double *b)
{
  double s = 0;
  for (int d = 0; d < md->ndof; d++)
    if (md->route[d] == d) s += a[d] * b[d];
  for (int p = 0; p < 2; p++)
    if (cell_model_plane_live(md, p)) s += a[md->ndof + p] * b[md->ndof + p];
  return s;
}

double cell_model_live_dot_du(const cell_model *md, const double *a)
{
  double s = 0;
  for (int d = 0; d < md->ndof; d++)
    if (md->route[d] == d) s += a[d] * md->du[d];
  for (int p = 0; p < 2; p++)
    if (cell_model_plane_live(md, p)) s += a[md->ndof + p] * md->dW[p];
  return s;
}

void cell_model_live_increment(const cell_model *md, double *dz)
{
  for (int d = 0; d < md->ndof; d++) dz[d] = md->ut[d] - md->u[d];
  for (int p = 0; p < 2; p++) dz[md->ndof + p] = md->pl[p].W - md->W_c[p];
}

/* ---- the predictor's local correction ----------------------------------------------------- */

/* Gaussian elimination with partial pivoting of the n x n row-major system A x = b, x
 * into b; 0 on a zero pivot (A and b are then spoilt). */
static int dense_solve(int n, double *A, double *b)
{
  for (int k = 0; k < n; k++) {
    int piv = k;
    for (int i = k + 1; i < n; i++)
      if (fabs(A[(size_t)i * n + k]) > fabs(A[(size_t)piv * n + k])) piv = i;
    const double akk = A[(size_t)piv * n + k];
    if (!(fabs(akk) > 0) || !isfinite(akk)) return 0;
    if (piv != k) {
      for (int j = k; j < n; j++) {
        const double t = A[(size_t)k * n + j];
        A[(size_t)k * n + j] = A[(size_t)piv * n + j];
        A[(size_t)piv * n + j] = t;
      }
      const double t = b[k];
      b[k] = b[piv];
      b[piv] = t;
    }
    for (int i = k + 1; i < n; i++) {
      const double f = A[(size_t)i * n + k] / akk;
      if (f == 0) continue;
      for (int j = k + 1; j < n; j++) A[(size_t)i * n + j] -= f * A[(size_t)k * n + j];
      b[i] -= f * b[k];
    }
  }
  for (int k = n - 1; k >= 0; k--) {
    double s = b[k];
    for (int j = k + 1; j < n; j++) s -= A[(size_t)k * n + j] * b[j];
    b[k] = s / A[(size_t)k * n + k];
  }
  return 1;
}

/* Does element e have a node marked at least `level` (1: a seed; 2: in the patch)? */
static int elem_marked(const cell_model *md, int e, int level)
{
  const int *cn = md->m->conn + 4 * e, *mark = md->patch.mark;
  for (int a = 0; a < 4; a++)
    if (mark[cn[a]] && mark[cn[a]] <= level) return 1;
  return 0;
}

/* K_pp of the patch's equations from the element tangents of the current iterate (the
 * assembly's or the last patch_residual's), into the dense n x n K; b -= K_pc pend_c (the
 * pending ties' way onto their planes, 0 once they are there). */
static void patch_system(cell_model *md, int n, double *K, double *b)
{
  const cell_mesh *m = md->m;
  const int *eq = md->patch.eq;
  memset(K, 0, (size_t)n * n * sizeof(double));
  const cell_elem_ctx ec0 = elem_ctx(md);
  for (int e = 0; e < m->nelem; e++) {
    if (!md->patch.elem[e]) continue;
    double ue[8], Ke[64];
    int dofs[8];
    elem_disp(md, e, ue);
    elem_dofs(md, e, dofs);
    const cell_elem_ctx ec = elem_ctx_at(md, &ec0, e);
    cell_element_tangent(&ec, md->eref + e, ue, md->etan + e, Ke);
    for (int i = 0; i < 8; i++) {
      const int r = eq[dofs[i]];
      if (r < 0) continue;
      for (int j = 0; j < 8; j++) {
        const int c = eq[dofs[j]];
        if (c >= 0) K[(size_t)r * n + c] += Ke[8 * i + j];
        else b[r] -= Ke[8 * i + j] * md->pend[dofs[j]];
      }
    }
  }
}

/* The patch's residual at the current displacements: its elements again (their trial
 * states and tangents kept), summed into its n equations (every element holding one of
 * their nodes is in the patch, so each sum is whole).  r: the residual; *rmax its largest
 * entry, *r2 its 2-norm.  0, or CELL_ASSEMBLY_DOMAIN if an element is inadmissible. */
static int patch_residual(cell_model *md, int n, double *r, double *rmax, double *r2)
{
  const cell_mesh *m = md->m;
  const int *eq = md->patch.eq;
  element_pass(md, 0, 1, md->patch.elem);
  memset(r, 0, (size_t)n * sizeof(double));
  for (int e = 0; e < m->nelem; e++) {
    if (!md->patch.elem[e]) continue;
    if (md->erc[e] != CELL_ELEM_OK) return CELL_ASSEMBLY_DOMAIN;
    int dofs[8];
    elem_dofs(md, e, dofs);
    for (int i = 0; i < 8; i++)
      if (eq[dofs[i]] >= 0) r[eq[dofs[i]]] += md->ef[8 * e + i];
  }
  double a = 0, q = 0;
  for (int i = 0; i < n; i++) a = fmax(a, fabs(r[i])), q += r[i] * r[i];
  *rmax = a;
  *r2 = sqrt(q);
  return 0;
}

/* The patch's dofs set to z0 + s dz (both over its n equations): every try of the line
 * search starts from the same z0, so a rejected update leaves the patch exactly there. */
static void patch_set(cell_model *md, const double *z0, const double *dz, double s)
{
  const int *eq = md->patch.eq;
  for (int d = 0; d < md->ndof; d++)
    if (eq[d] >= 0) md->ut[d] = z0[eq[d]] + s * dz[eq[d]];
  cell_model_impose(md);
}

/* The local Newton after the linear correction (model_impl.h, cell_patch_newton).  On
 * any failure -- an inadmissible element, a zero pivot or a non-finite update, no
 * decrease after the last halving -- the patch stays at its last accepted iterate. */
static void patch_newton(cell_model *md, int n, const cell_patch_newton *pn)
{
  double *K = md->patch.K, *b = md->patch.b, *r = md->patch.r, *dz = md->patch.dz;
  double *z0 = md->patch.z0;
  const int *eq = md->patch.eq;
  double rmax, r2;
  if (patch_residual(md, n, r, &rmax, &r2)) return;
  for (int it = 0; it < pn->iterations && rmax > pn->tol; it++, md->patch.updates++) {
    for (int i = 0; i < n; i++) b[i] = -r[i];
    patch_system(md, n, K, b);
    if (!dense_solve(n, K, b)) return;
    double dmax = 0;
    for (int i = 0; i < n; i++) {
      if (!isfinite(b[i])) return;
      dmax = fmax(dmax, fabs(b[i]));
    }
    const double cut = dmax > pn->limit ? pn->limit / dmax : 1;
    for (int i = 0; i < n; i++) dz[i] = cut * b[i];
    for (int d = 0; d < md->ndof; d++)
      if (eq[d] >= 0) z0[eq[d]] = md->ut[d];
    const double r2_from = r2;
    double s = 1;
    for (int tries = 0;; tries++) {
      patch_set(md, z0, dz, s);
      double rm, q;
      if (!patch_residual(md, n, r, &rm, &q) && q <= (1 - pn->armijo * s) * r2_from) {
        rmax = rm, r2 = q;
        break;
      }
      if (tries == pn->backtracks) { /* back to the last accepted iterate (the assembly
                                        after the correction evaluates its elements) */
        patch_set(md, z0, dz, 0);
        return;
      }
      s *= 0.5;
    }
  }
}

static int patch_relax(cell_model *md, double rmax, int max_eq, const cell_patch_newton *pn,
                       int *nfree)
{
  const cell_mesh *m = md->m;
  int *mark = md->patch.mark, *eq = md->patch.eq;
  *nfree = 0;
  md->patch.updates = 0;
  if (!md->tangent_due) return CW_ERROR(CW_ERR_INTERNAL, "patch: the iterate kept no tangents");
  memset(mark, 0, md->nnode * sizeof(int));
  int seeds = 0;
  for (int d = 0; d < md->ndof; d++)
    if (((md->route[d] == d && fabs(md->rhs[d]) > rmax) || md->pend[d] != 0) && !mark[d / 2])
      mark[d / 2] = 1, seeds++;
  if (!seeds) return 0;
  for (int e = 0; e < m->nelem; e++)
    if (!md->efailed[e] && elem_marked(md, e, 1))
      for (int a = 0; a < 4; a++)
        if (!mark[m->conn[4 * e + a]]) mark[m->conn[4 * e + a]] = 2;
  for (int e = 0; e < m->nelem; e++) md->patch.elem[e] = !md->efailed[e] && elem_marked(md, e, 2);
  int n = 0;
  for (int d = 0; d < md->ndof; d++) eq[d] = md->route[d] == d && mark[d / 2] ? n++ : -1;
  if (n == 0 || n > max_eq) return 0;
  if (md->patch.cap < max_eq) {
    double **w[5] = {&md->patch.K, &md->patch.b, &md->patch.r, &md->patch.dz, &md->patch.z0};
    for (int k = 0; k < 5; k++) free(*w[k]), *w[k] = NULL;
    md->patch.cap = 0;
    CW_CALLOC(md->patch.K, (size_t)max_eq * max_eq);
    CW_CALLOC(md->patch.b, max_eq);
    CW_CALLOC(md->patch.r, max_eq);
    CW_CALLOC(md->patch.dz, max_eq);
    CW_CALLOC(md->patch.z0, max_eq);
    md->patch.cap = max_eq;
  }
  double *K = md->patch.K, *b = md->patch.b;
  for (int d = 0; d < md->ndof; d++)
    if (eq[d] >= 0) b[eq[d]] = -md->rhs[d];
  patch_system(md, n, K, b);
  if (!dense_solve(n, K, b)) return 0;
  memcpy(md->patch.ut, md->ut, md->ndof * sizeof(double));
  memcpy(md->patch.pend, md->pend, md->ndof * sizeof(double));
  for (int d = 0; d < md->ndof; d++)
    if (eq[d] >= 0) md->ut[d] += b[eq[d]];
  cell_model_pend_clear(md); /* the pending ties are on their planes now */
  cell_model_impose(md);
  if (pn && pn->iterations > 0) patch_newton(md, n, pn);
  md->patch.local = 1;
  *nfree = n;
  return 0;
}

int cell_model_patch_relax(cell_model *md, double rmax, int max_eq, const cell_patch_newton *pn,
                           int *nfree)
{
  const double t0 = cell_clock(); /* the correction's work counts as assembly */
  const int rc = patch_relax(md, rmax, max_eq, pn, nfree);
  md->t_assembly += cell_clock() - t0;
  return rc;
}

void cell_model_patch_undo(cell_model *md)
{
  memcpy(md->ut, md->patch.ut, md->ndof * sizeof(double));
  memcpy(md->pend, md->patch.pend, md->ndof * sizeof(double));
  md->npend = 0;
  for (int d = 0; d < md->ndof; d++) md->npend += md->pend[d] != 0;
  cell_model_impose(md);
  md->patch.local = 1;
}
