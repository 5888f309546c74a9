/* mesh.h -- the quarter-disk mesh of the unit cell (SPEC section 2), built with gmsh.
 *
 * Part of the cell module (prefix cell_).  The quarter disk x >= 0, y >= 0,
 * x^2 + y^2 <= R^2 (in axisymmetry read x = r, y = z): a structured surface layer of
 * thickness t with N four-node elements along the arc and one through the thickness,
 * and an all-quad core graded from the layer's element size near the arc to coarse at the
 * centre.  The same mesh serves plane strain and axisymmetry.
 */
#ifndef CELL_MESH_H
#define CELL_MESH_H

#include "scene.h"

typedef enum { CELL_SET_CORE = 0, CELL_SET_LAYER = 1 } cell_elem_set;

typedef struct {
  int nnode, nelem;
  double *X;       /* [2*nnode] reference coordinates (x, y) */
  int *conn;       /* [4*nelem] node numbers (0-based), counter-clockwise */
  int *eset;       /* [nelem] CELL_SET_CORE or CELL_SET_LAYER */

  /* Node sets, each sorted as stated. */
  int n_arc;  int *arc;     /* outer arc nodes, from (R,0) (theta = 0) to (0,R) */
  int n_axis_x; int *axis_x; /* nodes on y = 0 ("axis_x"), by increasing x */
  int n_axis_y; int *axis_y; /* nodes on x = 0 ("axis_y"), by increasing y */

  /* The layer elements in arc order: layer[k] is the layer element between arc[k] and
   * arc[k+1]; n_layer = n_arc - 1 = N. */
  int n_layer; int *layer;

  double radius, thickness; /* R, t */
} cell_mesh;

/* What the mesher honours, found by meshing at the edges (scene.c takes these as the
 * admissible ranges, so that a scene that loads meshes):
 *  - core_growth above 0.3 fails for some N: a steep core leaves triangles that Blossom
 *    and our pairing cannot match, or quads below the quality floor (0.4 at N = 6 with
 *    core_size 0.55; 1 at N = 200; 1.5 at N = 48; 5 at N = 120; 16 wherever N >= 48);
 *    0.3 meshed at N = 4 to 14 with core_size 0.3 to 1, and on a grid of N = 16 to 360,
 *    core_size 0.01 to 1, t/R 1e-4 to 0.5;
 *  - a core of more than 40000 elements (cell_mesh_core_estimate) takes minutes (a
 *    uniform core, g = 0, at N = 240: 21.5k elements in 45 s on a loaded machine; N =
 *    1080 and the defaults: 8 s), and N = 1e6, which the scene used to accept, hours;
 *  - hoop_elements up to 4000 (N = 4000 with the defaults: a core of about 27k);
 *  - layer_thickness t in (0, R) and core_size in (0, 1] mesh at their edges (t/R from
 *    1e-12 to 0.99999999, core_size from 1e-6 to 1, at N = 4 and 120).
 * A random sweep inside (N = 4 to 2000, g = 0 to 0.5, t/R = 1e-4 to 0.9, core_size 1e-3
 * to 1, core estimate <= 40000): 133 scenes, the one failure at g = 0.5 (N = 6). */
#define CELL_MESH_MAX_N 4000
#define CELL_MESH_MAX_GROWTH 0.3
#define CELL_MESH_MAX_CORE 40000.0
#define CELL_MESH_MAX_CORE_TEXT "40000"

/* The number of core elements scene s would need, estimated from the size law (an
 * integral of 1 / size^2 over the core, within a factor 2 of the mesh gmsh makes). */
double cell_mesh_core_estimate(const cell_scene *s);

/* Build the mesh of scene s (geometry section) with gmsh's C API.  gmsh is initialized
 * and finalized inside (it keeps global state: calls must not overlap).  On success *out
 * owns every array; free with cell_mesh_destroy.  The same scene always gives the same
 * mesh.  Errors: CW_ERR_INPUT (geometry out of range, or a mesh of millions of
 * elements), CW_ERR_LIB (gmsh failed, or no acceptable all-quad core was found);
 * *out is then NULL.  How the core is made all-quad: the comment at the top of mesh.c. */
int cell_mesh_create(const cell_scene *s, cell_mesh **out);

/* Build the mesh and write it to `path` in gmsh's .msh format (4.1), with the physical
 * groups core, layer, arc, axis_x, axis_y, for the gmsh GUI.  It is the mesh that
 * cell_mesh_create returns: node tag = node index + 1, element tag = element index + 1
 * (then the line elements of the 1D groups).  Errors as cell_mesh_create, and
 * CW_ERR_IO when the file cannot be written. */
int cell_mesh_write_msh(const cell_scene *s, const char *path);

/* Free the mesh and set *m to NULL. */
void cell_mesh_destroy(cell_mesh **m);

/* Invariant checker (not on the hot path): positive Jacobians at the four Gauss points of
 * every element, every element node referenced, sets consistent with the geometry to
 * tol * R.  Returns 0 or CW_ERR_INTERNAL with a message. */
int cell_mesh_check(const cell_mesh *m, double tol);

/* Element quality of one set (CELL_SET_CORE, CELL_SET_LAYER, or -1 for all elements):
 * the minimum over elements and corners of the scaled Jacobian (sine of the corner
 * angle: cross(e1, e2) / (|e1| |e2|), 1 for a rectangle, <= 0 for a non-convex corner),
 * the maximum aspect ratio (longest over shortest edge of an element) and the range of
 * element sizes (square root of the area).  Not on the hot path. */
typedef struct {
  int nelem;
  double min_scaled_jacobian, max_aspect_ratio;
  double min_size, max_size;
} cell_mesh_quality_info;

int cell_mesh_quality(const cell_mesh *m, int set, cell_mesh_quality_info *q);

#endif
