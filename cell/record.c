/* record.c -- allocation helpers of the in-memory run records (record.h; SPEC section 7).
 *
 * A record grows by doubling: rows and the four profile tables share one capacity
 * (r->cap rows), frames have their own (r->frame_cap).  Every array is owned by the
 * record and freed by cell_record_free; a checkpoint owns its arrays and is freed by
 * cell_checkpoint_free.  The helpers are not on the hot path (one call per converged
 * increment), so they copy their inputs.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "cw_err.h"
#include "record.h"

const char *cell_hcol_name(cell_hcol c)
{
  static const char *const names[CELL_H_NCOL] = {
      "increment", "time",      "Lx",     "Ly",         "RD",   "Fx",  "Fy",  "a_top",
      "a_side",    "tied_top",  "tied_side", "failed", "iterations", "cuts", "wall"};
  if ((int)c < 0 || c >= CELL_H_NCOL) return NULL;
  return names[c];
}

const char *cell_step_count_name(cell_step_count c)
{
  static const char *const names[CELL_COUNT_N] = {"crack_jumps", "crack_tips", "to_arc",
                                                  "to_displacement", "rejects"};
  if ((int)c < 0 || c >= CELL_COUNT_N) return NULL;
  return names[c];
}

/* Grow the array p (elements of size `size`) from old_n to new_n elements, zeroing the new
 * part; NULL when out of memory (p is then still valid and owned by the caller). */
static void *grown(void *p, size_t size, size_t old_n, size_t new_n)
{
  if (new_n > SIZE_MAX / size) return NULL;
  void *q = realloc(p, new_n * size);
  if (!q) return NULL;
  memset((char *)q + old_n * size, 0, (new_n - old_n) * size);
  return q;
}

/* GROW(ptr, old_n, new_n): grow ptr in place or raise CW_ERR_MEM. */
#define GROW(ptr, old_n, new_n)                                                         \
  do {                                                                                 \
    size_t g_new_ = (new_n);                                                           \
    if (g_new_ > 0) {                                                                  \
      void *g_q_ = grown((ptr), sizeof(*(ptr)), (old_n), g_new_);                      \
      if (!g_q_)                                                                       \
        return CW_ERROR(CW_ERR_MEM, "record: out of memory (%zu x %zu bytes)", g_new_, \
                        sizeof(*(ptr)));                                               \
      (ptr) = g_q_;                                                                    \
    }                                                                                  \
  } while (0)

int cell_record_init(cell_stage_record *r, cell_stage_id id, int n_arc)
{
  CW_CHECK(r, CW_ERR_INTERNAL, "cell_record_init: NULL record");
  CW_CHECK(n_arc >= 0, CW_ERR_INTERNAL, "cell_record_init: n_arc = %d < 0", n_arc);
  memset(r, 0, sizeof(*r));
  r->id = id;
  r->n_arc = n_arc;
  return 0;
}

/* Copy n values of src (or zeros when src is NULL) to dst. */
static void copy_or_zero(double *dst, const double *src, size_t n)
{
  if (n == 0) return;
  if (src) memcpy(dst, src, n * sizeof(double));
  else memset(dst, 0, n * sizeof(double));
}

/* Append one history row and its profiles (each [n_arc]; a NULL profile is stored as
 * zeros). */
int cell_record_add_row(cell_stage_record *r, const double row[CELL_H_NCOL],
                        const double *top_x, const double *top_p, const double *side_y,
                        const double *side_p)
{
  CW_CHECK(r && row, CW_ERR_INTERNAL, "cell_record_add_row: NULL argument");
  if (r->nrow == r->cap) {
    size_t old = (size_t)r->cap, cap = old ? 2 * old : 16;
    size_t na = (size_t)r->n_arc;
    GROW(r->rows, old * CELL_H_NCOL, cap * CELL_H_NCOL);
    GROW(r->top_x, old * na, cap * na);
    GROW(r->top_p, old * na, cap * na);
    GROW(r->side_y, old * na, cap * na);
    GROW(r->side_p, old * na, cap * na);
    r->cap = (int)cap;
  }
  size_t k = (size_t)r->nrow, na = (size_t)r->n_arc;
  memcpy(r->rows + k * CELL_H_NCOL, row, CELL_H_NCOL * sizeof(double));
  if (na) {
    copy_or_zero(r->top_x + k * na, top_x, na);
    copy_or_zero(r->top_p + k * na, top_p, na);
    copy_or_zero(r->side_y + k * na, side_y, na);
    copy_or_zero(r->side_p + k * na, side_p, na);
  }
  r->nrow++;
  return 0;
}

static const cell_frame_gp_info FRAME_GP[CELL_FRAME_NGP] = {
    [CELL_FRAME_EQPS] = {"eqps", offsetof(mat_state, eqps)},
    [CELL_FRAME_OMEGA] = {"omega", offsetof(mat_state, omega)},
    [CELL_FRAME_D] = {"D", offsetof(mat_state, D)},
};

const cell_frame_gp_info *cell_frame_gp_field(cell_frame_gp f)
{
  return (int)f >= 0 && f < CELL_FRAME_NGP ? &FRAME_GP[f] : NULL;
}

static const cell_frame_cell_info FRAME_CELL[] = {
    {"cell_mises", CELL_AVG_MISES, 0},
    {"cell_sigma_m", CELL_AVG_SIGMA_M, 0},
    {"cell_eqps", CELL_AVG_FIELD, CELL_FRAME_EQPS},
    {"cell_omega", CELL_AVG_FIELD, CELL_FRAME_OMEGA},
    {"cell_D", CELL_AVG_FIELD, CELL_FRAME_D},
};

_Static_assert(sizeof FRAME_CELL / sizeof FRAME_CELL[0] == CELL_FRAME_NCELL,
               "CELL_FRAME_NCELL is the number of element fields");

const cell_frame_cell_info *cell_frame_cell_field(int i)
{
  return i >= 0 && i < CELL_FRAME_NCELL ? &FRAME_CELL[i] : NULL;
}

static const cell_result_info RESULTS[] = {
    {"SN", offsetof(cell_results, SN), offsetof(cell_results, has_SN)},
    {"ST", offsetof(cell_results, ST), offsetof(cell_results, has_ST)},
    {"ST_over_SN", offsetof(cell_results, ST_over_SN), offsetof(cell_results, has_ratio)},
    {"springback", offsetof(cell_results, springback), offsetof(cell_results, has_springback)},
    {"side_load_after_unloading", offsetof(cell_results, side_load_after_unloading),
     offsetof(cell_results, has_side_load)},
    {"Rx", offsetof(cell_results, Rx), offsetof(cell_results, has_R)},
    {"Ry", offsetof(cell_results, Ry), offsetof(cell_results, has_R)},
    {"Rx_unloaded", offsetof(cell_results, Rx_unloaded), offsetof(cell_results, has_R_unloaded)},
    {"Ry_unloaded", offsetof(cell_results, Ry_unloaded), offsetof(cell_results, has_R_unloaded)},
    {"Rx_compacted", offsetof(cell_results, Rx_compacted), offsetof(cell_results, has_R_compacted)},
    {"Ry_compacted", offsetof(cell_results, Ry_compacted), offsetof(cell_results, has_R_compacted)},
    {"failed_layer_elements", offsetof(cell_results, failed_layer_elements), -1},
    {"peak_compaction_stress", offsetof(cell_results, peak_compaction_stress),
     offsetof(cell_results, has_peak_stress)},
};

_Static_assert(sizeof RESULTS / sizeof RESULTS[0] == CELL_NRESULTS,
               "CELL_NRESULTS is the number of results");

const cell_result_info *cell_result_field(int i)
{
  return i >= 0 && i < CELL_NRESULTS ? &RESULTS[i] : NULL;
}

static void frame_free(cell_frame *f)
{
  free(f->u);
  free(f->sig);
  for (int k = 0; k < CELL_FRAME_NGP; k++) free(f->gp[k]);
  memset(f, 0, sizeof(*f));
}

/* Append a field frame at history row `row`: copies u [2*nnode], sig [4*ngp] and the point
 * fields (FRAME_GP), of the states gp [ngp] or (gp NULL) from gpf[f] [ngp]. */
static int add_frame(cell_stage_record *r, int row, int nnode, int ngp, const double *u,
                     const double *sig, const mat_state *gp, const double *const *gpf)
{
  CW_CHECK(r && u && sig && (gp || gpf), CW_ERR_INTERNAL, "cell_record_add_frame: NULL argument");
  CW_CHECK(nnode > 0 && ngp > 0, CW_ERR_INTERNAL,
           "cell_record_add_frame: nnode = %d, ngp = %d", nnode, ngp);
  CW_CHECK(row >= 0 && row < r->nrow, CW_ERR_INTERNAL,
           "cell_record_add_frame: row %d outside the history (%d rows)", row, r->nrow);
  if (r->nframe == r->frame_cap) {
    size_t old = (size_t)r->frame_cap, cap = old ? 2 * old : 4;
    GROW(r->frames, old, cap);
    r->frame_cap = (int)cap;
  }
  cell_frame f = {.row = row};
  f.u = malloc(2 * (size_t)nnode * sizeof(double));
  f.sig = malloc(4 * (size_t)ngp * sizeof(double));
  int ok = f.u && f.sig;
  for (int k = 0; k < CELL_FRAME_NGP; k++) ok &= (f.gp[k] = malloc((size_t)ngp * sizeof(double))) != NULL;
  if (!ok) {
    frame_free(&f);
    return CW_ERROR(CW_ERR_MEM, "cell_record_add_frame: out of memory (%d nodes, %d points)",
                    nnode, ngp);
  }
  memcpy(f.u, u, 2 * (size_t)nnode * sizeof(double));
  memcpy(f.sig, sig, 4 * (size_t)ngp * sizeof(double));
  for (int k = 0; k < CELL_FRAME_NGP; k++)
    for (int i = 0; i < ngp; i++)
      if (gp) memcpy(&f.gp[k][i], (const char *)&gp[i] + FRAME_GP[k].state, sizeof(double));
      else f.gp[k][i] = gpf[k][i];
  r->frames[r->nframe++] = f;
  return 0;
}

int cell_record_add_frame(cell_stage_record *r, int row, int nnode, int ngp,
                          const double *u, const double *sig, const mat_state *gp)
{
  return add_frame(r, row, nnode, ngp, u, sig, gp, NULL);
}

int cell_record_add_frame_fields(cell_stage_record *r, int row, int nnode, int ngp,
                                 const double *u, const double *sig, const double *const *gp)
{
  return add_frame(r, row, nnode, ngp, u, sig, NULL, gp);
}

/* Allocate every array of a checkpoint, zeroed (ngp = 4 nelem); the caller fills them.
 * ck must not own arrays (zeroed or freed): the pointers are overwritten.  The scalars
 * (W, time, damage_on, F_start) are left as they are, so that a caller may set them
 * before the arrays are allocated. */
int cell_checkpoint_alloc(cell_checkpoint *ck, int nnode, int nelem, int n_arc)
{
  CW_CHECK(ck, CW_ERR_INTERNAL, "cell_checkpoint_alloc: NULL checkpoint");
  CW_CHECK(nnode >= 0 && nelem >= 0 && n_arc >= 0, CW_ERR_INTERNAL,
           "cell_checkpoint_alloc: nnode = %d, nelem = %d, n_arc = %d", nnode, nelem, n_arc);
  ck->nnode = nnode;
  ck->nelem = nelem;
  ck->ngp = 4 * nelem;
  ck->n_arc = n_arc;
  size_t ngp = (size_t)ck->ngp;
  ck->u = calloc(2 * (size_t)nnode + 1, sizeof(double));
  ck->gp = calloc(ngp + 1, sizeof(mat_state));
  ck->sig = calloc(4 * ngp + 1, sizeof(double));
  ck->efailed = calloc((size_t)nelem + 1, 1);
  ck->tied[0] = calloc((size_t)n_arc + 1, 1);
  ck->tied[1] = calloc((size_t)n_arc + 1, 1);
  if (!ck->u || !ck->gp || !ck->sig || !ck->efailed || !ck->tied[0] || !ck->tied[1]) {
    free(ck->u);
    free(ck->gp);
    free(ck->sig);
    free(ck->efailed);
    free(ck->tied[0]);
    free(ck->tied[1]);
    ck->u = ck->sig = NULL;
    ck->gp = NULL;
    ck->efailed = ck->tied[0] = ck->tied[1] = NULL;
    return CW_ERROR(CW_ERR_MEM, "cell_checkpoint_alloc: out of memory (%d nodes, %d elements)",
                    nnode, nelem);
  }
  return 0;
}

/* Deep copy; dst must not own arrays (it is allocated here). */
int cell_checkpoint_copy(cell_checkpoint *dst, const cell_checkpoint *src)
{
  CW_CHECK(dst && src, CW_ERR_INTERNAL, "cell_checkpoint_copy: NULL argument");
  CW_CHECK(src->ngp == 4 * src->nelem, CW_ERR_INTERNAL,
           "cell_checkpoint_copy: ngp = %d, nelem = %d", src->ngp, src->nelem);
  CW_CALL(cell_checkpoint_alloc(dst, src->nnode, src->nelem, src->n_arc));
  size_t nn = (size_t)src->nnode, ng = (size_t)src->ngp, na = (size_t)src->n_arc;
  if (nn) memcpy(dst->u, src->u, 2 * nn * sizeof(double));
  if (ng) {
    memcpy(dst->gp, src->gp, ng * sizeof(mat_state));
    memcpy(dst->sig, src->sig, 4 * ng * sizeof(double));
  }
  if (src->nelem) memcpy(dst->efailed, src->efailed, (size_t)src->nelem);
  if (na) {
    memcpy(dst->tied[0], src->tied[0], na);
    memcpy(dst->tied[1], src->tied[1], na);
  }
  dst->W[0] = src->W[0];
  dst->W[1] = src->W[1];
  dst->time = src->time;
  dst->damage_on = src->damage_on;
  dst->F_start[0] = src->F_start[0];
  dst->F_start[1] = src->F_start[1];
  return 0;
}

void cell_checkpoint_free(cell_checkpoint *ck)
{
  if (!ck) return;
  free(ck->u);
  free(ck->gp);
  free(ck->sig);
  free(ck->efailed);
  free(ck->tied[0]);
  free(ck->tied[1]);
  memset(ck, 0, sizeof(*ck));
}

void cell_record_drop_frames(cell_stage_record *r)
{
  for (int i = 0; i < r->nframe; i++) frame_free(&r->frames[i]);
  r->nframe = 0;
}

void cell_record_free(cell_stage_record *r)
{
  if (!r) return;
  free(r->rows);
  free(r->top_x);
  free(r->top_p);
  free(r->side_y);
  free(r->side_p);
  for (int i = 0; i < r->nframe; i++) frame_free(&r->frames[i]);
  free(r->frames);
  cell_checkpoint_free(&r->ck);
  memset(r, 0, sizeof(*r));
}

void cell_resume_free(cell_resume *rs)
{
  if (!rs) return;
  free(rs->values);
  free(rs->du);
  free(rs->factor_values);
  free(rs->symbolic_values);
  memset(rs, 0, sizeof(*rs));
}
