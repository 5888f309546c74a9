/* record.h -- what a run records, in memory, before it goes to the HDF5 file
 * (part of the cell module; SPEC section 7).
 *
 * A run is a sequence of stage records.  Each holds the history table (one row per
 * converged increment), the contact pressure profiles of every row, field frames at
 * chosen rows and the checkpoint of the stage end.  The writer (output_write.c) turns a
 * record into a group of the output file; the reader commands (info, history, profile)
 * read the file back.  Records are plain data: no pointers into the model.
 */
#ifndef CELL_RECORD_H
#define CELL_RECORD_H

#include <stddef.h>

#include "mat.h"
#include "scene.h"

/* Columns of the history table, in this order; the names are the ones of the output
 * file, of `history --csv` and of `info --json` "last". */
typedef enum {
  CELL_H_INCREMENT = 0, /* increment number within the stage, 0 = the stage's start */
  CELL_H_TIME,          /* pseudo-time: travel of the driven plane / R */
  CELL_H_LX,            /* cell size along x (side plane position) */
  CELL_H_LY,            /* cell size along y (top plane position) */
  CELL_H_RD,            /* relative density: particle area / (Lx Ly) */
  CELL_H_FX,            /* reaction on the side plane, compressive positive */
  CELL_H_FY,            /* reaction on the top plane, compressive positive */
  CELL_H_A_TOP,         /* contact length on the top plane (interpolated edge) */
  CELL_H_A_SIDE,        /* contact length on the side plane */
  CELL_H_TIED_TOP,      /* arc nodes tied to the top plane */
  CELL_H_TIED_SIDE,     /* arc nodes tied to the side plane */
  CELL_H_FAILED,        /* failed layer elements */
  CELL_H_ITERATIONS,    /* Newton iterations of the increment (all attempts) */
  CELL_H_CUTS,          /* step cuts before the increment converged */
  CELL_H_WALL,          /* wall time since the start of the run, s */
  CELL_H_NCOL
} cell_hcol;

/* Column names: "increment", "time", "Lx", "Ly", "RD", "Fx", "Fy", "a_top", "a_side",
 * "tied_top", "tied_side", "failed", "iterations", "cuts", "wall". */
const char *cell_hcol_name(cell_hcol c);

/* What the stepper did in a stage, counted (stage attributes of the output file). */
typedef enum {
  CELL_COUNT_CRACK_JUMP = 0,   /* crack jumps tried (viscous move and relaxation) */
  CELL_COUNT_CRACK_TIP,        /* crack-tip elements failed at stalls */
  CELL_COUNT_TO_ARC,           /* switches to path following (at a stall, past a peak) */
  CELL_COUNT_TO_DISPLACEMENT,  /* returns to displacement control (at an arc stall, stuck) */
  CELL_COUNT_REJECT,           /* converged increments redone shorter: more plastic flow
                                  than solver.step_plastic allows */
  CELL_COUNT_N
} cell_step_count;

/* Their names: "crack_jumps", "crack_tips", "to_arc", "to_displacement", "rejects". */
const char *cell_step_count_name(cell_step_count c);

/* The full state at the end of a stage: enough to restart from it exactly. */
typedef struct {
  int nnode, nelem, ngp;     /* ngp = 4 * nelem */
  double *u;                 /* [2*nnode] displacement */
  double W[2];               /* displacement of the top (0) and side (1) planes */
  double time;               /* pseudo-time at the end of the stage */
  mat_state *gp;             /* [ngp] Gauss-point states */
  double *sig;               /* [4*ngp] Cauchy stress {11, 22, 12, 33} at Gauss points */
  unsigned char *efailed;    /* [nelem] element failed (damage) */
  int n_arc;
  unsigned char *tied[2];    /* [n_arc] arc node tied to the top (0) / side (1) plane */
  int damage_on;             /* decohesion switched on */
  double F_start[2];         /* plane reactions at the start of the stage (for landings) */
} cell_checkpoint;

/* The scalar fields of a frame at the Gauss points, each a member of the points' states:
 * the schema of frames/<k>/<name> [ngp] (output file), one row each in record.c. */
typedef enum {
  CELL_FRAME_EQPS = 0,       /* "eqps": equivalent plastic strain */
  CELL_FRAME_OMEGA,          /* "omega": damage-initiation indicator */
  CELL_FRAME_D,              /* "D": damage (the rate-independent one) */
  CELL_FRAME_NGP
} cell_frame_gp;

typedef struct {
  const char *name;
  size_t state;              /* offsetof(mat_state, ...): a double member */
} cell_frame_gp_info;

const cell_frame_gp_info *cell_frame_gp_field(cell_frame_gp f);

/* The element fields of a frame (frames/<k>/cell_* [nelem], ParaView's cell data): the
 * mean over an element's 4 points of the Mises stress, of the mean stress tr(s)/3
 * (tension positive), or of a point field. */
typedef enum { CELL_AVG_MISES, CELL_AVG_SIGMA_M, CELL_AVG_FIELD } cell_avg_kind;

typedef struct {
  const char *name;          /* "cell_..." */
  cell_avg_kind kind;
  cell_frame_gp field;       /* CELL_AVG_FIELD: which */
} cell_frame_cell_info;

enum { CELL_FRAME_NCELL = 5 };
const cell_frame_cell_info *cell_frame_cell_field(int i);

/* A field frame: the state of every point at one row of the history. */
typedef struct {
  int row;                   /* index into the history table */
  double *u;                 /* [2*nnode] */
  double *sig;               /* [4*ngp] Cauchy stress */
  double *gp[CELL_FRAME_NGP];/* [ngp] each point field */
} cell_frame;

typedef struct {
  cell_stage_id id;
  int status;                /* 0 converged, 1 stopped */
  char reason[256];          /* why it ended: "target RD reached", "no convergence ..." */
  int end;                   /* ... as a cell_stage_reason (stage.h); 0 when unknown (read
                                from a file that does not say) */
  int counts[CELL_COUNT_N];  /* what the stepper did */
  double tip_shares;         /* the fracture energy the crack-tip failures removed, in element
                                shares: the sum of 1 - D over the elements they failed (an
                                element's share is G times its crack area); NAN when unknown
                                (read from a file that does not say) */
  int nrow, cap;
  double *rows;              /* [nrow][CELL_H_NCOL] */
  int n_arc;
  /* Contact pressure profiles, one per history row, one value per arc node (arc order):
   * coordinate along the plane (current x for top, current y for side) and the
   * pressure there (0 where not in contact).  [nrow][n_arc] each. */
  double *top_x, *top_p, *side_y, *side_p;
  int nframe, frame_cap;
  cell_frame *frames;
  int has_checkpoint;
  cell_checkpoint ck;
  /* Counters for the bench: */
  int increments, iterations, cuts, factorizations, symbolic;
  double t_assembly, t_factor, t_solve, t_wall;
} cell_stage_record;

/* A running stage between two increments, beside its record so far (whose checkpoint
 * holds the model's committed state and the stage's starting reactions): what else the
 * stage needs to go on as if it had never stopped (cell_stage_resume, issue 13).  Plain
 * data that owns its arrays; written to /stages/<name>.resume and read back. */
typedef struct {
  int nfield;
  const char *const *names;  /* the stepper's scalars (static names) ... */
  double *values;            /* ... [nfield] and their values (NaN possible) */
  int ndof;
  double *du;                /* [ndof] the last committed increment (the predictor's) */
  double dW[2], inc_deqps;   /* ... of the planes; its plastic flow */
  int control[2], unilateral[2]; /* the planes as the stage holds them now */
  double force[2];
  /* the linear solver: reuse of the factorization, its method, and the values it
   * factorized and UMFPACK analysed ([nnz] each, NULL when none) */
  int have_factor, use_lu, chol_failures, nnz;
  double *factor_values, *symbolic_values;
  double wall;               /* the run's wall time at the checkpoint, s */
} cell_resume;

/* Free the arrays of rs and zero it. */
void cell_resume_free(cell_resume *rs);

/* Results of a run (SPEC section 7); NaN never reaches the file: a quantity that is
 * undefined has its flag cleared and is written as JSON null / absent attribute. */
typedef struct {
  double SN, ST, ST_over_SN; int has_SN, has_ST, has_ratio;
  double springback; int has_springback;           /* top-plane travel in unloading / R */
  double side_load_after_unloading; int has_side_load;
  double Rx, Ry; int has_R;                         /* tied contact ratios after ejection */
  double Rx_unloaded, Ry_unloaded; int has_R_unloaded; /* ... after unloading */
  double Rx_compacted, Ry_compacted; int has_R_compacted; /* ... after compaction */
  int failed_layer_elements;
  double peak_compaction_stress; int has_peak_stress; /* max Fy / (a_top sigma_y) */
} cell_results;

/* The results in the file's order: the schema of /results and of info --json "results".
 * val is the offset of the value (a double, or an int where has < 0: always defined),
 * has the offset of its flag. */
typedef struct {
  const char *name;
  ptrdiff_t val, has;
} cell_result_info;

enum { CELL_NRESULTS = 13 };
const cell_result_info *cell_result_field(int i);

/* Allocation helpers for records (record.c).  A record owns every array it points to
 * (rows and profiles grow by doubling, frames are copies); cell_record_free frees them
 * all, its checkpoint included, and zeroes the record. */

/* An empty record of stage id with profiles of n_arc values per row (0: none). */
int cell_record_init(cell_stage_record *r, cell_stage_id id, int n_arc);
/* Append a history row and its four profiles ([n_arc] each, copied; NULL stores zeros). */
int cell_record_add_row(cell_stage_record *r, const double row[CELL_H_NCOL],
                        const double *top_x, const double *top_p, const double *side_y,
                        const double *side_p);
/* Append a frame at history row `row` (0 <= row < nrow): copies u [2*nnode], sig
 * [4*ngp] and the eqps, omega and D of gp [ngp]. */
int cell_record_add_frame(cell_stage_record *r, int row, int nnode, int ngp,
                          const double *u, const double *sig, const mat_state *gp);
/* The same from the point fields themselves: gp[f] [ngp] for each cell_frame_gp f. */
int cell_record_add_frame_fields(cell_stage_record *r, int row, int nnode, int ngp,
                                 const double *u, const double *sig, const double *const *gp);
/* Allocate the arrays of ck, zeroed, ngp = 4 nelem; ck must not own arrays.  The scalars
 * (W, time, damage_on, F_start) are kept as they are. */
int cell_checkpoint_alloc(cell_checkpoint *ck, int nnode, int nelem, int n_arc);
/* Deep copy; dst must not own arrays. */
int cell_checkpoint_copy(cell_checkpoint *dst, const cell_checkpoint *src);
/* Free the arrays of ck and zero it (a zeroed ck is fine). */
void cell_checkpoint_free(cell_checkpoint *ck);
void cell_record_free(cell_stage_record *r);
/* Free the frames of r (they went to the file), keeping the rest. */
void cell_record_drop_frames(cell_stage_record *r);

#endif
