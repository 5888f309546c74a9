/* element.h -- the four-node F-bar quadrilateral of cellwork (part of the cell module).
 *
 * Total Lagrangian, large deformation, plane strain or axisymmetric from one code.  The
 * F-bar method (de Souza Neto, Peric, Dutko, Owen, IJSS 33 (1996) 3277) replaces the
 * volumetric part of F at each of the 2x2 Gauss points by the element-centre one,
 *     Fbar = (J0 / J)^(1/d) F,     d = 2 (plane strain, in-plane block), 3 (axisymmetric),
 * which removes volumetric locking under isochoric plastic flow.  We use the variational
 * form: the internal force is the derivative of the stored energy at Fbar,
 *     f_a = int P(Fbar) : dFbar/du_a dV0,
 * so the tangent is the exact second derivative (symmetric whenever dP/dF has major
 * symmetry, i.e. for hyperelastic Hencky), and element tangents are checked against
 * finite differences of f in the tests.
 */
#ifndef CELL_ELEMENT_H
#define CELL_ELEMENT_H

#include "mat.h"
#include "scene.h"

enum { CELL_ELEM_OK = 0, CELL_ELEM_CUT = 1 };

/* Everything an element evaluation needs besides its nodal arrays. */
typedef struct {
  cw_kind kind;        /* plane strain or axisymmetric */
  const mat_props *mat;  /* material of this element */
  mat_input in;          /* damage on/off, characteristic length, dt, tangent wanted */
  int fbar;              /* 1: F-bar (default); 0: standard displacement Q4 (tests) */
  int element_damage;    /* 1: one damage state per element, driven by the mean plastic
                            strain increment of its points; 0: per point */
  double *upl;           /* if not NULL (element damage): receives the increment of the
                            element's plastic displacement after initiation [8] and its
                            derivatives with respect to the 8 dofs [0..7] (with tangent);
                            left untouched by elements without active damage */
  /* The material path of the increment (solver.path, mat_step_path): its start at the
   * element's four points (cell_element_path_start), the ratio r of the last increment's
   * length to this one's (0: the chord) and the chords of the parabola; NULL: the radial
   * return. */
  const mat_path_start *path;
  double path_r;
  int path_chords;
} cell_elem_ctx;

/* Internal force and tangent of one element.
 * X[8] reference coordinates (x1, y1, ..., x4, y4), counter-clockwise; u[8] nodal
 * displacements; old[4] committed states of the Gauss points (read-only).
 * Outputs: trial[4] states, f[8] internal force (per unit thickness in plane strain,
 * over the full circle 2 pi r in axisymmetry), K[64] tangent df/du row-major (only if
 * ec->in.tangent), sig[4][4] Cauchy stress {s11, s22, s12, s33} at the Gauss points
 * (may be NULL), *step_factor the smallest of the points' suggestions.
 * Returns CELL_ELEM_OK, or CELL_ELEM_CUT when a point rejects the deformation (J <= 0,
 * inverted element): the step must be cut.  Points that have failed (damage) carry
 * nothing and contribute nothing. */
int cell_element(const cell_elem_ctx *ec, const double X[8], const double u[8],
                 const mat_state old[4], mat_state trial[4], double f[8], double *K,
                 double sig[4][4], double *step_factor);

/* cell_element in two passes, for a tangent that is formed only when it is used: Newton
 * needs none at an iterate that converges or that its line search rejects (issue 12: in
 * the default probe-normal more than half of all assemblies are such iterates, and the
 * tangent is 55-60 % of an assembly).  The residual pass runs the material with its
 * tangent and keeps in *tan (if not NULL) what the tangent pass needs from it; the
 * tangent pass recomputes the kinematics (from the reference data, below) and forms K[64]
 * from it.  cell_element is the two in a row: the same operations in the same
 * order, so the tangent is the same to the bit either way. */
typedef struct {
  double t[4][4];     /* the points' Kirchhoff stresses, the element damage applied */
  double dt[4][4][5]; /* their derivatives by Fbar */
  double eD[4][5];    /* dV/V dDv/dFbar at the points: the element damage's gradient */
  double eU[4][5];    /* dV/V dupl/dFbar: the fracture process's gradient (if upl) */
  double Dv;          /* the element damage, 0 without */
  int coupled;        /* Dv > 0: the damage couples the points, K -= f_bar (x) dDv/du */
  int upl;            /* eU is set (ec->upl and an element with active damage) */
} cell_elem_tan;

/* What an element's evaluation needs of its reference coordinates (total Lagrangian: the
 * same at every evaluation, formed once per element): at each point, grad_X N_I, N_I / R
 * (0 in plane strain), 1 / R and the volume factor.  ok is 0 where a reference Jacobian
 * is not positive (a broken mesh: every evaluation returns CELL_ELEM_CUT). */
typedef struct {
  double gx[4][4], gy[4][4], g3[4][4], rR[4], dV[4];
  int ok;
} cell_elem_ref;

/* The reference data of the element with reference coordinates X: CELL_ELEM_OK, or
 * CELL_ELEM_CUT for a broken element. */
int cell_element_reference(cw_kind kind, const double X[8], cell_elem_ref *r);

/* Passes 1-3 (the arguments of cell_element, X by its reference data).  ec->in.tangent
 * is ignored: the material's tangent is computed if and only if tan is not NULL.
 * ec->upl, if set, receives the plastic displacement increment [8] and zeros [0..7]. */
int cell_element_residual(const cell_elem_ctx *ec, const cell_elem_ref *ref, const double u[8],
                          const mat_state old[4], mat_state trial[4], double f[8],
                          double sig[4][4], double *step_factor, cell_elem_tan *tan);

/* The start of the path of the element's points (mat_path_start_init) from its
 * displacements u0 at the committed state old and um one increment before (NULL: the
 * chord only).  Returns CELL_ELEM_OK, or CELL_ELEM_CUT if u0 is inadmissible. */
int cell_element_path_start(const cell_elem_ctx *ec, const cell_elem_ref *ref,
                            const double u0[8], const double um[8], const mat_state old[4],
                            mat_path_start ps[4]);

/* Pass 4: K[64] at the u of a residual pass that returned CELL_ELEM_OK and filled tan;
 * ec->upl, if set, receives its gradient [0..7] (added). */
void cell_element_tangent(const cell_elem_ctx *ec, const cell_elem_ref *ref, const double u[8],
                          const cell_elem_tan *tan, double *K);

/* Reference area of the element (in-plane) and its current area. */
double cell_element_area(const double X[8], const double u[8]);

/* The x coordinate (r in axisymmetry) of the area centroid of the quadrilateral X. */
double cell_element_centroid_x(const double X[8]);

#endif
