/* mesh.c -- the quarter-disk mesh of the unit cell (SPEC section 2), built with gmsh.
 *
 * Geometry (gmsh built-in kernel), Ri = R - t:
 *
 *     y ^
 *       P4 (0,R)
 *       |   \        A_out: outer arc, N elements (transfinite)
 *       P2 (0,Ri)\
 *       |  \A_in  |  layer: the band Ri <= r <= R, one transfinite recombined
 *  axis |   \     |         surface, N x 1 quads
 *  segs | core|   |  core:  the quarter disk r <= Ri, a plane surface meshed by
 *       P0----P1--P3 -> x   Frontal-Delaunay (algorithm 6) and Blossom recombination
 *         axis  (Ri,0) (R,0)
 *         segs
 *
 * Core size field: a gmsh size callback (its void *data carries the parameters: no
 * global state) with the exact distance d = Ri - r to the inner arc,
 *     size(d) = min(h + g d, Hc),  h = (pi/2) Ri / N,  g = core_growth,
 *     Hc = max(core_size * R, h),
 * the arc's element size growing linearly into the core, capped at Hc.  Sizes from
 * points, curvature and boundaries are switched off: the callback is the whole field.
 *
 * All-quad, for every N >= 4:
 *  1. Parity.  The core's straight edges are chains of 2-node transfinite segments
 *     whose nodes we place ourselves, by equidistribution of
 *     phi(d) = integral_0^d dd'/size(d') (a geometric progression of ratio 1 + g away
 *     from the arc, then uniform at Hc), with round(phi(Ri)) segments on the x axis and
 *     one more on the y axis when N is odd.  The core's boundary edge count B is then
 *     even, and a triangulation of it has 2 I + B - 2 triangles (I interior nodes): an
 *     even number, the condition for a perfect matching.
 *  2. Blossom (gmsh) pairs the triangles into quads.  For some triangulations its
 *     graph has no perfect matching (seen for N = 4..8, 28, 51, ... with gmsh 4.8.4);
 *     gmsh then leaves two triangles next to the inner arc.  We pair leftover
 *     triangles ourselves, as a matching is augmented: a breadth-first search through
 *     the quads from one triangle to another, each quad on the path split along a
 *     diagonal and the halves re-paired along the path (k quads and 2 triangles become
 *     k + 1 quads; no node is added or moved, the boundary is untouched).  The search
 *     runs over (quad, entry edge, diagonal) states, so that every new quad is known
 *     when the search steps, and skips steps that would give a new quad a corner below
 *     half the quality floor at a boundary node (which smoothing cannot move).
 *  3. Smoothing.  gmsh's Laplacian smoothing (Mesh.Smoothing = 10), then ours on the
 *     interior core nodes, constrained: a node moves towards the mean of its edge
 *     neighbours only if the worst incident quad improves (SMOOTH_SWEEPS passes).
 *  4. Gate.  The core must reach a minimum scaled Jacobian of QUALITY_FLOOR.  When
 *     the pairing finds no acceptable path or the gate fails, the core is re-meshed:
 *     the interior sizes scaled by a few percent (the scale fades in over one arc
 *     element, so arc and axes keep their nodes and the parity), then gmsh's Delaunay
 *     and MeshAdapt algorithms (ATTEMPTS, bounded); after the last, an error.  In
 *     sweeps of 981 scenes (N = 4..1100, t = R/30..R/4, R = 0.3..2.5, core_size
 *     0.05..0.2, core_growth 0.1..0.3) 57 needed the pairing, 7 a re-mesh, none more
 *     than 4 attempts; the worst core had a minimum scaled Jacobian of 0.51.
 *
 * Scale.  gmsh meshes the cell at unit radius (lengths over R: t / R, core_size, the size
 * law) and the nodes are scaled by R afterwards, so that the mesh of any R is the mesh of
 * R = 1 scaled (to rounding), and gmsh never sees R itself: its geometric tolerances are
 * absolute, and with R = 9.2e18 or 1e20 (1e14 was fine) meshing never returned.
 *
 * After meshing: nodes renumbered 0..n-1 in gmsh's node order (only nodes used by an
 * element), the outer and inner arc nodes snapped to the exact radius at the exact
 * angle k pi / (2N), the axis nodes to y = 0 / x = 0, every element counter-clockwise.
 * The .msh file is written from these arrays (a discrete gmsh model: node tag = index
 * + 1, element tag = index + 1), so it is the mesh that cell_mesh_create returns.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#ifdef _OPENMP
#include <omp.h>
#endif
#include <gmshc.h>

#include "cw_err.h"
#include "mesh.h"

/* pi (M_PI is not in strict C11 / POSIX). */
static const double CELL_PI = 3.14159265358979323846;

/* The core's minimum scaled Jacobian below which the mesh is re-made (sine of the
 * smallest corner angle: 0.3 is 17.5 degrees). */
static const double QUALITY_FLOOR = 0.3;

/* Sweeps of our constrained smoothing. */
static const int SMOOTH_SWEEPS = 20;

/* ---- gmsh error checking ---------------------------------------------------------- */

/* Raise CW_ERR_LIB for a failed gmsh call, with gmsh's last error message if any. */
static int gmsh_fail(int ierr, const char *what, const char *file, int line)
{
  char *msg = NULL;
  int ierr2 = 0;
  gmshLoggerGetLastError(&msg, &ierr2);
  int have = ierr2 == 0 && msg && *msg;
  int rc = cw_error_raise(CW_ERR_LIB, file, line, "gmsh: %s failed (ierr %d)%s%s", what,
                          ierr, have ? ": " : "", have ? msg : "");
  if (msg) gmshFree(msg);
  return rc;
}

/* GM(call, what): `call` sets `ierr`; on failure raise and return CW_ERR_LIB.  Only in
 * functions that own no resource at the call (others test ierr themselves). */
#define GM(call, what)                                                             \
  do {                                                                             \
    ierr = 0;                                                                      \
    call;                                                                          \
    if (ierr) return gmsh_fail(ierr, (what), __FILE__, __LINE__);                  \
  } while (0)

/* ---- the size law ------------------------------------------------------------------ */

typedef struct {
  double Ri;    /* inner radius of the layer */
  double h;     /* element size along the inner arc */
  double g;     /* growth rate d size / d distance */
  double Hc;    /* coarsest size */
  double scale; /* factor on the size away from the arc (re-meshing attempts) */
} size_law;

/* The size law of the cell at unit radius (the mesh is made there: see mesh_model). */
static void law_init(size_law *L, const cell_scene *s)
{
  L->Ri = 1.0 - s->layer_thickness / s->radius;
  L->h = 0.5 * CELL_PI * L->Ri / s->hoop_elements;
  L->g = s->core_growth;
  L->Hc = s->core_size > L->h ? s->core_size : L->h;
  L->scale = 1.0;
}

static double law_size(const size_law *L, double d)
{
  if (d < 0) d = 0;
  double s = L->h + L->g * d;
  return s < L->Hc ? s : L->Hc;
}

/* phi(d) = integral_0^d dd / size(dd): the number of elements up to distance d. */
static double law_phi(const size_law *L, double d)
{
  if (L->g <= 0) return d / L->h;
  double dstar = (L->Hc - L->h) / L->g; /* the size reaches Hc */
  if (d <= dstar) return log1p(L->g * d / L->h) / L->g;
  return log(L->Hc / L->h) / L->g + (d - dstar) / L->Hc;
}

/* The inverse of law_phi. */
static double law_phi_inv(const size_law *L, double p)
{
  if (L->g <= 0) return p * L->h;
  double dstar = (L->Hc - L->h) / L->g;
  double pstar = log(L->Hc / L->h) / L->g;
  if (p <= pstar) return L->h * expm1(L->g * p) / L->g;
  return dstar + (p - pstar) * L->Hc;
}

/* gmsh size callback: the size law at the exact distance to the inner arc.  The scale
 * of a re-meshing attempt fades in over one arc element so the arc is unchanged. */
static double size_callback(int dim, int tag, double x, double y, double z, void *data)
{
  (void)dim;
  (void)tag;
  (void)z;
  const size_law *L = data;
  double d = L->Ri - hypot(x, y);
  double w = d <= 0 ? 0 : d >= L->h ? 1 : d / L->h;
  return law_size(L, d) * (1 + w * (L->scale - 1));
}

/* ---- the gmsh model ------------------------------------------------------------------ */

typedef struct {
  int N;                /* elements along the arc */
  double R, t, Ri;      /* radius, layer thickness, R - t: of the scene, for the snapping
                           of the nodes once scaled (gmsh's model is at unit radius) */
  int arc_out, arc_in;  /* curve tags */
  int s_core, s_layer;  /* surface tags */
  int nx, ny;           /* segments on the core's x and y axis edges */
  int *cx, *cy;         /* [nx + 1], [ny + 1]: the core's axis segments, then the
                           layer's axis curve: every curve on y = 0 (x = 0) */
} model_tags;

static void tags_free(model_tags *T)
{
  free(T->cx);
  free(T->cy);
  T->cx = T->cy = NULL;
}

/* Options: silent, algorithm 6, Blossom, sizes from our callback only. */
static int set_options(void)
{
  int ierr = 0;
  static const struct {
    const char *name;
    double value;
  } opt[] = {
    {"General.Terminal", 0},
    {"General.Verbosity", 0},
    {"Mesh.Algorithm", 6},              /* Frontal-Delaunay (8 crashes in 4.8.4) */
    {"Mesh.RecombinationAlgorithm", 1}, /* Blossom */
    {"Mesh.RecombineAll", 0},           /* per surface */
    {"Mesh.RecombineOptimizeTopology", 5},
    {"Mesh.Smoothing", 10},
    {"Mesh.MeshSizeFromPoints", 0},
    {"Mesh.MeshSizeFromCurvature", 0},
    {"Mesh.MeshSizeExtendFromBoundary", 0},
    {"Mesh.ElementOrder", 1},
    {"Mesh.MshFileVersion", 4.1},
    {"Mesh.Binary", 0},
    {"Mesh.SaveAll", 0},
  };
  for (size_t i = 0; i < sizeof opt / sizeof opt[0]; i++)
    GM(gmshOptionSetNumber(opt[i].name, opt[i].value, &ierr), opt[i].name);
  return CW_OK;
}

/* Node positions on a core axis edge: distances from the inner arc d_0 = 0 < ... <
 * d_n = Ri equidistributing phi; pos[j] = Ri - d_j is the coordinate along the axis,
 * pos[0] = Ri and pos[n] = 0 exactly. */
static void axis_positions(const size_law *L, int n, double *pos)
{
  double total = law_phi(L, L->Ri);
  pos[0] = L->Ri;
  for (int j = 1; j < n; j++) pos[j] = L->Ri - law_phi_inv(L, total * j / n);
  pos[n] = 0.0;
}

/* The axis segments of the core on one axis (0: x, 1: y), from the arc end `pa` to
 * the centre `p0`, stored in the core loop's direction. */
static int add_axis(const size_law *L, int axis, int na, int pa, int p0, int *ct)
{
  int ierr = 0, rc = CW_OK;
  double *pos = malloc(sizeof(double) * (size_t)(na + 1));
  int *pts = malloc(sizeof(int) * (size_t)(na + 1));
  if (!pos || !pts) {
    free(pos);
    free(pts);
    return CW_ERROR(CW_ERR_MEM, "out of memory (%d axis points)", na + 1);
  }
  axis_positions(L, na, pos);
  pts[0] = pa;
  pts[na] = p0;
  for (int j = 1; j < na && rc == CW_OK; j++) {
    pts[j] = axis == 0 ? gmshModelGeoAddPoint(pos[j], 0, 0, 0, -1, &ierr)
                       : gmshModelGeoAddPoint(0, pos[j], 0, 0, -1, &ierr);
    if (ierr) rc = gmsh_fail(ierr, "geo/addPoint", __FILE__, __LINE__);
  }
  /* Core loop direction: x axis from P0 to P1, y axis from P2 to P0. */
  for (int j = 0; j < na && rc == CW_OK; j++) {
    ct[j] = axis == 0 ? gmshModelGeoAddLine(pts[na - j], pts[na - j - 1], -1, &ierr)
                      : gmshModelGeoAddLine(pts[j], pts[j + 1], -1, &ierr);
    if (!ierr) gmshModelGeoMeshSetTransfiniteCurve(ct[j], 2, "Progression", 1.0, &ierr);
    if (ierr) rc = gmsh_fail(ierr, "geo/addLine (axis)", __FILE__, __LINE__);
  }
  free(pos);
  free(pts);
  return rc;
}

/* Build the geometry of the cell at unit radius and its meshing constraints.  T->cx,
 * T->cy are allocated here. */
static int build_geometry(const cell_scene *s, size_law *L, model_tags *T)
{
  int ierr = 0;
  const double R = 1.0; /* the unit of length */
  const int N = s->hoop_elements;

  law_init(L, s);
  const double Ri = L->Ri;
  T->N = N;
  T->R = s->radius;
  T->t = s->layer_thickness;
  T->Ri = s->radius - s->layer_thickness;
  int n = (int)floor(law_phi(L, Ri) + 0.5);
  if (n < 1) n = 1;
  T->nx = n;
  T->ny = (N + 2 * n) % 2 ? n + 1 : n; /* the core's boundary edge count is even */
  CW_CALLOC(T->cx, T->nx + 1);
  CW_CALLOC(T->cy, T->ny + 1);

  GM(gmshModelAdd("cellwork_quarter_disk", &ierr), "model/add");
  int p0, p1, p2, p3, p4;
  GM(p0 = gmshModelGeoAddPoint(0, 0, 0, 0, -1, &ierr), "geo/addPoint");
  GM(p1 = gmshModelGeoAddPoint(Ri, 0, 0, 0, -1, &ierr), "geo/addPoint");
  GM(p2 = gmshModelGeoAddPoint(0, Ri, 0, 0, -1, &ierr), "geo/addPoint");
  GM(p3 = gmshModelGeoAddPoint(R, 0, 0, 0, -1, &ierr), "geo/addPoint");
  GM(p4 = gmshModelGeoAddPoint(0, R, 0, 0, -1, &ierr), "geo/addPoint");
  CW_CALL(add_axis(L, 0, T->nx, p1, p0, T->cx));
  CW_CALL(add_axis(L, 1, T->ny, p2, p0, T->cy));
  int lx, ly;
  GM(lx = gmshModelGeoAddLine(p1, p3, -1, &ierr), "geo/addLine");
  GM(ly = gmshModelGeoAddLine(p4, p2, -1, &ierr), "geo/addLine");
  T->cx[T->nx] = lx;
  T->cy[T->ny] = ly;
  GM(T->arc_in = gmshModelGeoAddCircleArc(p1, p0, p2, -1, 0, 0, 1, &ierr),
     "geo/addCircleArc");
  GM(T->arc_out = gmshModelGeoAddCircleArc(p3, p0, p4, -1, 0, 0, 1, &ierr),
     "geo/addCircleArc");

  /* Core loop: x axis segments P0 -> P1, inner arc P1 -> P2, y axis segments P2 -> P0. */
  int ncl = T->nx + 1 + T->ny;
  int *cl = malloc(sizeof(int) * (size_t)ncl);
  if (!cl) return CW_ERROR(CW_ERR_MEM, "out of memory (%d curves)", ncl);
  memcpy(cl, T->cx, sizeof(int) * (size_t)T->nx);
  cl[T->nx] = T->arc_in;
  memcpy(cl + T->nx + 1, T->cy, sizeof(int) * (size_t)T->ny);
  int loop_core = gmshModelGeoAddCurveLoop(cl, (size_t)ncl, -1, 0, &ierr);
  free(cl);
  if (ierr) return gmsh_fail(ierr, "geo/addCurveLoop (core)", __FILE__, __LINE__);
  GM(T->s_core = gmshModelGeoAddPlaneSurface(&loop_core, 1, -1, &ierr),
     "geo/addPlaneSurface");

  int ll[4] = {lx, T->arc_out, ly, -T->arc_in};
  int loop_layer;
  GM(loop_layer = gmshModelGeoAddCurveLoop(ll, 4, -1, 0, &ierr), "geo/addCurveLoop (layer)");
  GM(T->s_layer = gmshModelGeoAddPlaneSurface(&loop_layer, 1, -1, &ierr),
     "geo/addPlaneSurface");

  /* Meshing constraints. */
  const int tc[4] = {T->arc_out, T->arc_in, lx, ly}, tn[4] = {N + 1, N + 1, 2, 2};
  for (int i = 0; i < 4; i++)
    GM(gmshModelGeoMeshSetTransfiniteCurve(tc[i], tn[i], "Progression", 1.0, &ierr),
       "geo/mesh/setTransfiniteCurve");
  int corners[4] = {p1, p3, p4, p2};
  GM(gmshModelGeoMeshSetTransfiniteSurface(T->s_layer, "Left", corners, 4, &ierr),
     "geo/mesh/setTransfiniteSurface");
  GM(gmshModelGeoMeshSetRecombine(2, T->s_layer, 45.0, &ierr), "geo/mesh/setRecombine");
  GM(gmshModelGeoMeshSetRecombine(2, T->s_core, 45.0, &ierr), "geo/mesh/setRecombine");
  GM(gmshModelGeoMeshSetAlgorithm(2, T->s_core, 6, &ierr), "geo/mesh/setAlgorithm");
  GM(gmshModelGeoSynchronize(&ierr), "geo/synchronize");
  GM(gmshModelMeshSetSizeCallback(size_callback, L, &ierr), "mesh/setSizeCallback");
  return CW_OK;
}

/* ---- the raw mesh: gmsh's nodes and elements, before compaction --------------------- */

typedef struct {
  size_t n;              /* gmsh nodes */
  size_t *tag;           /* [n] their tags (gmsh array) */
  double *xyz;           /* [3n] their coordinates (gmsh array) */
  double *x;             /* [2n] working coordinates */
  unsigned char *inner;  /* [n] 1: interior node of the core (may move) */
  int *index;            /* [maxtag + 1] raw index of a tag, -1 if none */
  size_t maxtag;
  int ne;                /* elements: the core's first, then the layer's */
  int ncore;             /* elements in the core */
  int ntri;              /* triangles among them */
  int *c;                /* [4 ne] raw node indices, c[4e + 3] = -1 for a triangle */
} raw_mesh;

static void raw_free(raw_mesh *r)
{
  if (r->tag) gmshFree(r->tag);
  if (r->xyz) gmshFree(r->xyz);
  free(r->x);
  free(r->inner);
  free(r->index);
  free(r->c);
  memset(r, 0, sizeof *r);
}

/* Elements of type `type` on surface `stag`, appended to r->c as raw indices. */
static int raw_add_elements(raw_mesh *r, int stag, int type)
{
  int ierr = 0;
  size_t *et = NULL, *en = NULL, ne = 0, nn = 0;
  GM(gmshModelMeshGetElementsByType(type, &et, &ne, &en, &nn, stag, 0, 1, &ierr),
     "mesh/getElementsByType");
  int nv = type == 3 ? 4 : 3, rc = CW_OK;
  int *c = NULL;
  if (nn != (size_t)nv * ne)
    rc = CW_ERROR(CW_ERR_LIB, "gmsh returned %zu elements with %zu nodes", ne, nn);
  if (rc == CW_OK && ne > 0) {
    c = realloc(r->c, sizeof(int) * 4 * ((size_t)r->ne + ne));
    if (!c) rc = CW_ERROR(CW_ERR_MEM, "out of memory (%zu elements)", ne);
    else r->c = c;
  }
  for (size_t e = 0; e < ne && rc == CW_OK; e++) {
    int *ce = r->c + 4 * (size_t)r->ne;
    ce[3] = -1;
    for (int a = 0; a < nv; a++) {
      size_t tg = en[(size_t)nv * e + (size_t)a];
      int k = tg <= r->maxtag ? r->index[tg] : -1;
      if (k < 0) {
        rc = CW_ERROR(CW_ERR_LIB, "element node %zu is not a mesh node", tg);
        break;
      }
      ce[a] = k;
    }
    r->ne++;
  }
  if (et) gmshFree(et);
  if (en) gmshFree(en);
  return rc;
}

/* Read gmsh's mesh: all nodes, the core's quads and triangles, the layer's quads. */
static int raw_read(const model_tags *T, raw_mesh *r)
{
  int ierr = 0;
  double *par = NULL;
  size_t nxyz = 0, npar = 0;
  GM(gmshModelMeshGetNodes(&r->tag, &r->n, &r->xyz, &nxyz, &par, &npar, -1, -1, 0, 0, &ierr),
     "mesh/getNodes");
  if (par) gmshFree(par);
  par = NULL;
  CW_CHECK(nxyz == 3 * r->n && r->n > 0, CW_ERR_LIB, "gmsh returned %zu nodes, %zu coordinates",
           r->n, nxyz);
  for (size_t i = 0; i < r->n; i++)
    if (r->tag[i] > r->maxtag) r->maxtag = r->tag[i];
  CW_CALLOC(r->index, r->maxtag + 1);
  CW_CALLOC(r->x, 2 * r->n);
  CW_CALLOC(r->inner, r->n);
  for (size_t i = 0; i <= r->maxtag; i++) r->index[i] = -1;
  for (size_t i = 0; i < r->n; i++) {
    CW_CHECK(r->index[r->tag[i]] < 0, CW_ERR_LIB, "gmsh node tag %zu twice", r->tag[i]);
    r->index[r->tag[i]] = (int)i;
    r->x[2 * i] = r->xyz[3 * i];
    r->x[2 * i + 1] = r->xyz[3 * i + 1];
  }

  /* Only quads and triangles. */
  const int surf[2] = {T->s_core, T->s_layer};
  for (int s = 0; s < 2; s++) {
    int *types = NULL;
    size_t ntypes = 0;
    GM(gmshModelMeshGetElementTypes(&types, &ntypes, 2, surf[s], &ierr),
       "mesh/getElementTypes");
    int bad = -1;
    for (size_t i = 0; i < ntypes; i++)
      if (types[i] != 3 && (s == 1 || types[i] != 2)) bad = types[i];
    if (types) gmshFree(types);
    CW_CHECK(bad < 0, CW_ERR_LIB, "gmsh made elements of type %d in the %s", bad,
             s == 0 ? "core" : "layer");
  }
  CW_CALL(raw_add_elements(r, T->s_core, 3));
  int nq = r->ne;
  CW_CALL(raw_add_elements(r, T->s_core, 2));
  r->ncore = r->ne;
  r->ntri = r->ne - nq;
  CW_CALL(raw_add_elements(r, T->s_layer, 3));
  CW_CHECK(r->ne - r->ncore == T->N, CW_ERR_LIB, "the layer has %d elements, expected N = %d",
           r->ne - r->ncore, T->N);

  /* Interior nodes of the core: the ones gmsh classifies on the core surface itself. */
  size_t *tags = NULL, ntags = 0;
  double *xyz = NULL;
  GM(gmshModelMeshGetNodes(&tags, &ntags, &xyz, &nxyz, &par, &npar, 2, T->s_core, 0, 0,
                           &ierr), "mesh/getNodes(core)");
  for (size_t i = 0; i < ntags; i++)
    if (tags[i] <= r->maxtag && r->index[tags[i]] >= 0) r->inner[r->index[tags[i]]] = 1;
  if (tags) gmshFree(tags);
  if (xyz) gmshFree(xyz);
  if (par) gmshFree(par);
  return CW_OK;
}

static int elem_nv(const int *c) { return c[3] < 0 ? 3 : 4; }

/* Twice the signed area of element c. */
static double elem_area2(const double *X, const int *c)
{
  int nv = elem_nv(c);
  double a2 = 0;
  for (int a = 0; a < nv; a++) {
    const double *p = X + 2 * c[a], *q = X + 2 * c[(a + 1) % nv];
    a2 += p[0] * q[1] - p[1] * q[0];
  }
  return a2;
}

/* Make every element counter-clockwise. */
static void orient_ccw(const double *X, int *conn, int ne)
{
  for (int e = 0; e < ne; e++) {
    int *c = conn + 4 * e;
    if (elem_area2(X, c) < 0) {
      int nv = elem_nv(c), tmp = c[1];
      c[1] = c[nv - 1];
      c[nv - 1] = tmp;
    }
  }
}

/* Scaled Jacobian at corner a of quad c (counter-clockwise). */
static double corner_sj(const double *X, const int *c, int a)
{
  const double *p = X + 2 * c[a], *n = X + 2 * c[(a + 1) % 4], *v = X + 2 * c[(a + 3) % 4];
  double e1x = n[0] - p[0], e1y = n[1] - p[1], e2x = v[0] - p[0], e2y = v[1] - p[1];
  double l = hypot(e1x, e1y) * hypot(e2x, e2y);
  return l > 0 ? (e1x * e2y - e1y * e2x) / l : -1;
}

/* Quality of a quad: min over corners of the scaled Jacobian (sine of the corner angle
 * for a counter-clockwise quad; <= 0 at a reflex or inverted corner). */
static double quad_quality(const double *X, const int *c)
{
  double q = INFINITY;
  for (int a = 0; a < 4; a++) {
    double sj = corner_sj(X, c, a);
    q = sj < q ? sj : q;
  }
  return q;
}

/* ---- pairing the triangles Blossom left ------------------------------------------- */

typedef struct {
  int a, b;  /* edge nodes, a < b */
  int e, j;  /* element and local edge */
} edge_rec;

static int edge_cmp(const void *p, const void *q)
{
  const edge_rec *x = p, *y = q;
  if (x->a != y->a) return (x->a > y->a) - (x->a < y->a);
  if (x->b != y->b) return (x->b > y->b) - (x->b < y->b);
  return (x->e > y->e) - (x->e < y->e);
}

/* nb[4e + j]: the core element across local edge j of core element e, or -1 (dead
 * elements, dead[e] != 0, are left out). */
static int core_adjacency(const raw_mesh *r, const unsigned char *dead, int *nb)
{
  size_t n = 0;
  edge_rec *er = malloc(sizeof(edge_rec) * 4 * (size_t)(r->ncore ? r->ncore : 1));
  if (!er) return CW_ERROR(CW_ERR_MEM, "out of memory (%d elements)", r->ncore);
  for (int e = 0; e < r->ncore; e++) {
    const int *c = r->c + 4 * e;
    int nv = elem_nv(c);
    for (int j = 0; j < 4; j++) nb[4 * e + j] = -1;
    if (dead[e]) continue;
    for (int j = 0; j < nv; j++) {
      int p = c[j], q = c[(j + 1) % nv];
      er[n].a = p < q ? p : q;
      er[n].b = p < q ? q : p;
      er[n].e = e;
      er[n].j = j;
      n++;
    }
  }
  qsort(er, n, sizeof(edge_rec), edge_cmp);
  int rc = CW_OK;
  for (size_t i = 0; i < n;) {
    size_t k = i + 1;
    while (k < n && er[k].a == er[i].a && er[k].b == er[i].b) k++;
    if (k - i > 2) {
      rc = CW_ERROR(CW_ERR_LIB, "gmsh mesh: edge (%d, %d) in %zu elements", er[i].a, er[i].b,
                    k - i);
      break;
    }
    if (k - i == 2) {
      nb[4 * er[i].e + er[i].j] = er[i + 1].e;
      nb[4 * er[i + 1].e + er[i + 1].j] = er[i].e;
    }
    i = k;
  }
  free(er);
  return rc;
}

/* The quad made of two counter-clockwise triangles A and B sharing the edge (p, q). */
static void merge_triangles(const int *A, const int *B, int p, int q, int *out)
{
  int i = 0;
  while (i < 3 && !((A[i] == p && A[(i + 1) % 3] == q) || (A[i] == q && A[(i + 1) % 3] == p)))
    i++;
  int a = A[i], b = A[(i + 1) % 3], c = A[(i + 2) % 3], d = B[0];
  for (int k = 0; k < 3; k++)
    if (B[k] != p && B[k] != q) d = B[k];
  out[0] = a;
  out[1] = d;
  out[2] = b;
  out[3] = c;
}

/* Split quad q (counter-clockwise) along diagonal d (0: q0-q2, 1: q1-q3) into two
 * counter-clockwise triangles; hin gets the half holding local edge j.  *mask gets the
 * local edges of the other half as bits. */
static void split_quad(const int *q, int d, int j, int *hin, int *hout, int *mask)
{
  int h0[3], h1[3], e0; /* e0: the edges of h0 as bits */
  if (d == 0) {
    h0[0] = q[0], h0[1] = q[1], h0[2] = q[2];
    h1[0] = q[0], h1[1] = q[2], h1[2] = q[3];
    e0 = 0x3; /* edges 0, 1 */
  } else {
    h0[0] = q[1], h0[1] = q[2], h0[2] = q[3];
    h1[0] = q[1], h1[1] = q[3], h1[2] = q[0];
    e0 = 0x6; /* edges 1, 2 */
  }
  int in0 = (e0 >> j) & 1;
  memcpy(hin, in0 ? h0 : h1, 3 * sizeof(int));
  memcpy(hout, in0 ? h1 : h0, 3 * sizeof(int));
  *mask = in0 ? (~e0 & 0xf) : e0;
}

/* The worst corner of quad `quad` at a node that cannot move (a boundary node, which
 * smoothing cannot repair), +inf if it has none. */
static double fixed_corner_quality(const raw_mesh *r, const int *quad)
{
  double q = INFINITY;
  for (int k = 0; k < 4; k++)
    if (!r->inner[quad[k]]) {
      double sj = corner_sj(r->x, quad, k);
      q = sj < q ? sj : q;
    }
  return q;
}

/* The halves of the element of search state st (see pair_triangles). */
static void state_halves(const raw_mesh *r, int st, int t0, int *hin, int *hout, int *mask)
{
  int e = st / 8, j = (st / 2) % 4, d = st % 2;
  const int *c = r->c + 4 * e;
  if (e == t0) { /* the first triangle: all its edges lead on */
    memcpy(hin, c, 3 * sizeof(int));
    memcpy(hout, c, 3 * sizeof(int));
    *mask = 0x7;
    return;
  }
  split_quad(c, d, j, hin, hout, mask);
}

/* Pair every triangle of the core with another one along a path of quads: an
 * augmenting path of the matching.  Breadth-first over the states 8 e + 2 j + d
 * (quad e entered through its local edge j and split along diagonal d; 8 t + 0 starts
 * at triangle t), the halves of a state being fixed, each new quad (the out-half of one
 * path element and the in-half of the next) is known when the search steps, and a step
 * is skipped when that quad has a corner below qfloor at a boundary node.  k quads and
 * two triangles become k + 1 quads; the elements stay counter-clockwise.  Returns 1 (an
 * outcome, not an error) when a triangle has no acceptable path: the caller re-meshes. */
static int pair_triangles(raw_mesh *r)
{
  if (r->ntri == 0) return CW_OK;
  CW_CHECK(r->ntri % 2 == 0, CW_ERR_LIB, "the core has an odd number (%d) of triangles",
           r->ntri);
  const double qfloor = 0.5 * QUALITY_FLOOR;
  int nc = r->ncore;
  size_t ns = 8 * (size_t)nc;
  int *nb = malloc(sizeof(int) * 4 * (size_t)nc), *parent = malloc(sizeof(int) * ns);
  int *queue = malloc(sizeof(int) * ns), *path = malloc(sizeof(int) * (size_t)(nc + 1));
  unsigned char *dead = calloc((size_t)nc, 1), *onpath = calloc((size_t)nc, 1);
  int rc = (nb && parent && queue && path && dead && onpath)
             ? CW_OK : CW_ERROR(CW_ERR_MEM, "out of memory (triangle pairing)");
  while (rc == CW_OK) {
    rc = core_adjacency(r, dead, nb);
    if (rc) break;
    int t0 = -1;
    for (int e = 0; e < nc && t0 < 0; e++)
      if (!dead[e] && r->c[4 * e + 3] < 0) t0 = e;
    if (t0 < 0) break;

    for (size_t k = 0; k < ns; k++) parent[k] = -2;
    int head = 0, tail = 0, found = -1, t1 = -1, fp = -1, fq = -1;
    parent[8 * t0] = -1;
    queue[tail++] = 8 * t0;
    while (head < tail && found < 0) {
      int st = queue[head++], e = st / 8;
      int hin[3], hout[3], mask;
      state_halves(r, st, t0, hin, hout, &mask);
      int np = 0; /* the elements on the path so far: keep it simple */
      for (int s2 = st; s2 >= 0; s2 = parent[s2]) path[np++] = s2 / 8;
      for (int k = 0; k < np; k++) onpath[path[k]] = 1;
      const int *ce = r->c + 4 * e;
      int nve = elem_nv(ce);
      for (int jout = 0; jout < nve && found < 0; jout++) {
        int f = nb[4 * e + jout];
        if (!((mask >> jout) & 1) || f < 0 || dead[f] || onpath[f]) continue;
        int p = ce[jout], q = ce[(jout + 1) % nve], quad[4];
        if (r->c[4 * f + 3] < 0) { /* another triangle: the path ends */
          merge_triangles(hout, r->c + 4 * f, p, q, quad);
          if (fixed_corner_quality(r, quad) < qfloor) continue;
          found = st;
          t1 = f;
          fp = p;
          fq = q;
          break;
        }
        const int *cf = r->c + 4 * f;
        int jf = 0;
        for (int k = 0; k < 4; k++)
          if ((cf[k] == p && cf[(k + 1) % 4] == q) || (cf[k] == q && cf[(k + 1) % 4] == p))
            jf = k;
        for (int d = 0; d < 2; d++) {
          int s3 = 8 * f + 2 * jf + d, fin[3], fout[3], fmask;
          if (parent[s3] != -2) continue;
          split_quad(r->c + 4 * f, d, jf, fin, fout, &fmask);
          merge_triangles(hout, fin, p, q, quad);
          if (fixed_corner_quality(r, quad) < qfloor) continue;
          parent[s3] = st;
          queue[tail++] = s3;
        }
      }
      for (int k = 0; k < np; k++) onpath[path[k]] = 0;
    }
    if (found < 0) {
      rc = 1; /* no acceptable path: re-mesh */
      break;
    }
    /* The new quads, from the end of the path back to t0: each joins the out-half of a
     * state's element with the in-half of the next one (t1 for the last). */
    int *newq = queue; /* free now: 4 x (path length) <= ns ints */
    int nq = 0, next_in[3], hin[3], hout[3], mask;
    memcpy(next_in, r->c + 4 * t1, sizeof next_in);
    for (int st = found; st >= 0; st = parent[st]) {
      int e = st / 8, jin = (st / 2) % 4;
      state_halves(r, st, t0, hin, hout, &mask);
      merge_triangles(hout, next_in, fp, fq, newq + 4 * nq);
      path[nq++] = e; /* the new quad takes e's slot */
      memcpy(next_in, hin, sizeof next_in);
      fp = r->c[4 * e + jin]; /* e's entry edge (unused for t0) */
      fq = r->c[4 * e + (jin + 1) % 4];
    }
    for (int i = 0; i < nq; i++) memcpy(r->c + 4 * path[i], newq + 4 * i, 4 * sizeof(int));
    dead[t1] = 1;
    r->ntri -= 2;
  }
  /* Drop the dead slots. */
  if (rc == CW_OK) {
    int w = 0;
    for (int e = 0; e < r->ne; e++) {
      if (e < nc && dead[e]) continue;
      memmove(r->c + 4 * w, r->c + 4 * e, 4 * sizeof(int));
      w++;
    }
    r->ncore -= r->ne - w;
    r->ne = w;
  }
  free(nb);
  free(parent);
  free(queue);
  free(path);
  free(dead);
  free(onpath);
  return rc;
}

/* ---- constrained smoothing of the core's interior nodes --------------------------- */

/* Move each interior core node towards the mean of its edge neighbours when that
 * raises the quality of its worst incident quad; `sweeps` passes. */
static int smooth_core(raw_mesh *r, int sweeps)
{
  size_t n = r->n;
  int nc = r->ncore;
  int *start = calloc(n + 1, sizeof(int)), *inc = malloc(sizeof(int) * 4 * (size_t)nc);
  if (!start || !inc) {
    free(start);
    free(inc);
    return CW_ERROR(CW_ERR_MEM, "out of memory (smoothing)");
  }
  for (int e = 0; e < nc; e++)
    for (int a = 0; a < 4; a++) start[r->c[4 * e + a] + 1]++;
  for (size_t i = 0; i < n; i++) start[i + 1] += start[i];
  int *fill = malloc(sizeof(int) * (n ? n : 1));
  if (!fill) {
    free(start);
    free(inc);
    return CW_ERROR(CW_ERR_MEM, "out of memory (smoothing)");
  }
  memcpy(fill, start, sizeof(int) * n);
  for (int e = 0; e < nc; e++)
    for (int a = 0; a < 4; a++) inc[fill[r->c[4 * e + a]]++] = e;
  free(fill);

  for (int sw = 0; sw < sweeps; sw++) {
    int moved = 0;
    for (size_t i = 0; i < n; i++) {
      if (!r->inner[i] || start[i + 1] == start[i]) continue;
      double sx = 0, sy = 0, qold = INFINITY;
      int cnt = 0;
      for (int k = start[i]; k < start[i + 1]; k++) {
        const int *c = r->c + 4 * inc[k];
        int a = 0;
        while (c[a] != (int)i) a++;
        int u = c[(a + 1) % 4], v = c[(a + 3) % 4];
        sx += r->x[2 * u] + r->x[2 * v];
        sy += r->x[2 * u + 1] + r->x[2 * v + 1];
        cnt += 2;
        double q = quad_quality(r->x, c);
        if (q < qold) qold = q;
      }
      double x0 = r->x[2 * i], y0 = r->x[2 * i + 1];
      double tx = sx / cnt, ty = sy / cnt;
      for (double w = 1.0; w >= 0.25; w *= 0.5) {
        r->x[2 * i] = x0 + w * (tx - x0);
        r->x[2 * i + 1] = y0 + w * (ty - y0);
        double qnew = INFINITY;
        for (int k = start[i]; k < start[i + 1]; k++) {
          double q = quad_quality(r->x, r->c + 4 * inc[k]);
          if (q < qnew) qnew = q;
        }
        if (qnew > qold) {
          moved++;
          break;
        }
        r->x[2 * i] = x0;
        r->x[2 * i + 1] = y0;
      }
    }
    if (!moved) break;
  }
  free(start);
  free(inc);
  return CW_OK;
}

/* The worst quad quality in the core (triangles count as 0). */
static double core_quality(const raw_mesh *r)
{
  double qmin = INFINITY;
  for (int e = 0; e < r->ncore; e++) {
    const int *c = r->c + 4 * e;
    double q = c[3] < 0 ? 0 : quad_quality(r->x, c);
    if (q < qmin) qmin = q;
  }
  return qmin;
}

/* ---- compaction, snapping, sets ------------------------------------------------------ */

/* Compact indices (into m) of the nodes of curve `ctag`, boundary included, appended
 * to *out (realloc'd; *nout updated). */
static int curve_nodes(const raw_mesh *r, const int *cidx, int ctag, int **out, int *nout)
{
  int ierr = 0;
  size_t *tags = NULL, ntags = 0, nxyz = 0, npar = 0;
  double *xyz = NULL, *par = NULL;
  GM(gmshModelMeshGetNodes(&tags, &ntags, &xyz, &nxyz, &par, &npar, 1, ctag, 1, 0, &ierr),
     "mesh/getNodes(curve)");
  if (xyz) gmshFree(xyz);
  if (par) gmshFree(par);
  int rc = CW_OK;
  int *idx = realloc(*out, sizeof(int) * ((size_t)*nout + ntags + 1));
  if (!idx) rc = CW_ERROR(CW_ERR_MEM, "out of memory (%zu curve nodes)", ntags);
  else *out = idx;
  for (size_t i = 0; i < ntags && rc == CW_OK; i++) {
    int k = tags[i] <= r->maxtag ? r->index[tags[i]] : -1;
    k = k >= 0 ? cidx[k] : -1;
    if (k < 0) rc = CW_ERROR(CW_ERR_LIB, "node %zu of curve %d is in no element", tags[i], ctag);
    else idx[(*nout)++] = k;
  }
  if (tags) gmshFree(tags);
  return rc;
}

typedef struct {
  double key;
  int node;
} keyed;

static int keyed_cmp(const void *a, const void *b)
{
  const keyed *p = a, *q = b;
  if (p->key != q->key) return (p->key > q->key) - (p->key < q->key);
  return (p->node > q->node) - (p->node < q->node);
}

/* Sort idx[0..n) by key (0: angle, 1: x, 2: y) and drop repeated nodes (a node on two
 * curves is listed twice; its copies have the same key and sort side by side). */
static int sort_nodes(const cell_mesh *m, int *idx, int *n, int by)
{
  keyed *k = malloc(sizeof(keyed) * (size_t)(*n ? *n : 1));
  if (!k) return CW_ERROR(CW_ERR_MEM, "out of memory (%d nodes)", *n);
  for (int i = 0; i < *n; i++) {
    const double *x = m->X + 2 * idx[i];
    k[i].key = by == 0 ? atan2(x[1], x[0]) : x[by - 1];
    k[i].node = idx[i];
  }
  qsort(k, (size_t)*n, sizeof(keyed), keyed_cmp);
  int w = 0;
  for (int i = 0; i < *n; i++)
    if (i == 0 || k[i].node != k[i - 1].node) idx[w++] = k[i].node;
  *n = w;
  free(k);
  return CW_OK;
}

/* Snap the (sorted) nodes of an arc of radius rad to the exact uniform angles. */
static int snap_arc(cell_mesh *m, const int *idx, int n, int N, double rad, const char *name)
{
  CW_CHECK(n == N + 1, CW_ERR_LIB, "the %s has %d nodes, expected N + 1 = %d", name, n, N + 1);
  const double dth = 0.5 * CELL_PI / N;
  for (int k = 0; k <= N; k++) {
    double *x = m->X + 2 * idx[k];
    double th = atan2(x[1], x[0]), r = hypot(x[0], x[1]);
    /* gmsh's transfinite arc is uniform in angle to about 1e-6 of a step */
    CW_CHECK(fabs(th - k * dth) <= 1e-4 * dth && fabs(r - rad) <= 1e-8 * rad, CW_ERR_LIB,
             "%s node %d at (%.17g, %.17g): angle %.17g, radius %.17g; expected angle "
             "%.17g, radius %.17g", name, k, x[0], x[1], th, r, k * dth, rad);
    if (k == 0) {
      x[0] = rad;
      x[1] = 0.0;
    } else if (k == N) {
      x[0] = 0.0;
      x[1] = rad;
    } else if (2 * k == N) {
      x[0] = x[1] = rad * sqrt(0.5);
    } else {
      x[0] = rad * cos(k * dth);
      x[1] = rad * sin(k * dth);
    }
  }
  return CW_OK;
}

/* The nodes of the curves ctags[0..nc) on one axis (0: y = 0, by x; 1: x = 0, by y),
 * snapped onto the axis and sorted. */
static int axis_set(const raw_mesh *r, const int *cidx, cell_mesh *m, const int *ctags,
                    int nc, int axis, int **out, int *nout)
{
  *out = NULL;
  *nout = 0;
  for (int c = 0; c < nc; c++) CW_CALL(curve_nodes(r, cidx, ctags[c], out, nout));
  for (int i = 0; i < *nout; i++) {
    double *x = m->X + 2 * (*out)[i];
    CW_CHECK(fabs(x[1 - axis]) <= 1e-10 * m->radius, CW_ERR_LIB,
             "axis node (%.17g, %.17g) is off its axis", x[0], x[1]);
    x[1 - axis] = 0.0;
  }
  CW_CALL(sort_nodes(m, *out, nout, axis == 0 ? 1 : 2));
  return CW_OK;
}

/* From the raw mesh (all quads) to *m: compact nodes, snap, sets, layer order. */
static int finish(const model_tags *T, const raw_mesh *r, cell_mesh *m)
{
  m->radius = T->R;
  m->thickness = T->t;

  int *cidx = malloc(sizeof(int) * r->n);
  CW_CHECK(cidx, CW_ERR_MEM, "out of memory (%zu nodes)", r->n);
  for (size_t i = 0; i < r->n; i++) cidx[i] = -1;
  for (int e = 0; e < r->ne; e++)
    for (int a = 0; a < 4; a++) cidx[r->c[4 * e + a]] = 0;
  int k = 0;
  for (size_t i = 0; i < r->n; i++)
    if (cidx[i] == 0) cidx[i] = k++;
  m->nnode = k;
  m->nelem = r->ne;
  m->X = malloc(sizeof(double) * 2 * (size_t)(k ? k : 1));
  m->conn = malloc(sizeof(int) * 4 * (size_t)r->ne);
  m->eset = malloc(sizeof(int) * (size_t)r->ne);
  int rc = (m->X && m->conn && m->eset) ? CW_OK : CW_ERROR(CW_ERR_MEM, "out of memory (mesh)");
  if (rc == CW_OK) {
    /* the unit-radius mesh scaled to R; the arcs and axes are snapped at R below */
    for (size_t i = 0; i < r->n; i++)
      if (cidx[i] >= 0) {
        m->X[2 * cidx[i]] = T->R * r->x[2 * i];
        m->X[2 * cidx[i] + 1] = T->R * r->x[2 * i + 1];
      }
    for (int e = 0; e < r->ne; e++) {
      for (int a = 0; a < 4; a++) m->conn[4 * e + a] = cidx[r->c[4 * e + a]];
      m->eset[e] = e < r->ncore ? CELL_SET_CORE : CELL_SET_LAYER;
    }
  }

  /* Arcs (snapped; the outer one kept), axes. */
  int *inner = NULL, n_inner = 0;
  if (rc == CW_OK) rc = curve_nodes(r, cidx, T->arc_out, &m->arc, &m->n_arc);
  if (rc == CW_OK) rc = sort_nodes(m, m->arc, &m->n_arc, 0);
  if (rc == CW_OK) rc = snap_arc(m, m->arc, m->n_arc, T->N, T->R, "outer arc");
  if (rc == CW_OK) rc = curve_nodes(r, cidx, T->arc_in, &inner, &n_inner);
  if (rc == CW_OK) rc = sort_nodes(m, inner, &n_inner, 0);
  if (rc == CW_OK) rc = snap_arc(m, inner, n_inner, T->N, T->Ri, "inner arc");
  free(inner);
  if (rc == CW_OK) rc = axis_set(r, cidx, m, T->cx, T->nx + 1, 0, &m->axis_x, &m->n_axis_x);
  if (rc == CW_OK) rc = axis_set(r, cidx, m, T->cy, T->ny + 1, 1, &m->axis_y, &m->n_axis_y);
  free(cidx);
  if (rc) return rc;
  orient_ccw(m->X, m->conn, m->nelem);

  /* layer[k]: the layer element holding arc[k] and arc[k+1]. */
  m->n_layer = m->n_arc - 1;
  CW_CALLOC(m->layer, m->n_layer);
  int *on_arc = malloc(sizeof(int) * (size_t)m->nnode);
  CW_CHECK(on_arc, CW_ERR_MEM, "out of memory (%d nodes)", m->nnode);
  for (int i = 0; i < m->nnode; i++) on_arc[i] = -1;
  for (int j = 0; j < m->n_arc; j++) on_arc[m->arc[j]] = j;
  for (int j = 0; j < m->n_layer; j++) m->layer[j] = -1;
  for (int e = 0; e < m->nelem && rc == CW_OK; e++) {
    if (m->eset[e] != CELL_SET_LAYER) continue;
    int kmin = m->n_arc, kmax = -1, cnt = 0;
    for (int a = 0; a < 4; a++) {
      int j = on_arc[m->conn[4 * e + a]];
      if (j < 0) continue;
      cnt++;
      kmin = j < kmin ? j : kmin;
      kmax = j > kmax ? j : kmax;
    }
    if (cnt != 2 || kmax != kmin + 1 || m->layer[kmin] >= 0)
      rc = CW_ERROR(CW_ERR_LIB, "layer element %d does not sit on one arc segment", e);
    else
      m->layer[kmin] = e;
  }
  free(on_arc);
  for (int j = 0; j < m->n_layer && rc == CW_OK; j++)
    if (m->layer[j] < 0) rc = CW_ERROR(CW_ERR_LIB, "no layer element on arc segment %d", j);
  return rc;
}

/* ---- .msh export ----------------------------------------------------------------------- */

/* Line elements along a sorted node set, added to the discrete curve `ctag`. */
static int add_lines(int ctag, const int *set, int n, size_t *next_tag)
{
  int ierr = 0;
  size_t *et = malloc(sizeof(size_t) * (size_t)(n > 1 ? n - 1 : 1));
  size_t *en = malloc(sizeof(size_t) * 2 * (size_t)(n > 1 ? n - 1 : 1));
  if (!et || !en) {
    free(et);
    free(en);
    return CW_ERROR(CW_ERR_MEM, "out of memory (%d lines)", n);
  }
  for (int k = 0; k + 1 < n; k++) {
    et[k] = (*next_tag)++;
    en[2 * k] = (size_t)set[k] + 1;
    en[2 * k + 1] = (size_t)set[k + 1] + 1;
  }
  gmshModelMeshAddElementsByType(ctag, 1, et, (size_t)(n - 1), en, 2 * (size_t)(n - 1), &ierr);
  free(et);
  free(en);
  if (ierr) return gmsh_fail(ierr, "mesh/addElementsByType (lines)", __FILE__, __LINE__);
  return CW_OK;
}

/* Write m to `path` as a discrete gmsh model: surfaces 1 core, 2 layer; curves 1 arc,
 * 2 axis_x, 3 axis_y; physical groups of the same names.  Node tag = index + 1,
 * element tag = index + 1 (then the line elements). */
static int write_msh(const cell_mesh *m, const char *path)
{
  int ierr = 0;
  GM(gmshModelAdd("cellwork_mesh", &ierr), "model/add");
  for (int s = 1; s <= 2; s++) GM(gmshModelAddDiscreteEntity(2, s, NULL, 0, &ierr), "addDiscreteEntity");
  for (int c = 1; c <= 3; c++) GM(gmshModelAddDiscreteEntity(1, c, NULL, 0, &ierr), "addDiscreteEntity");

  /* Nodes: on the core if a core element uses them, else on the layer. */
  size_t nn = (size_t)m->nnode, ne = (size_t)m->nelem;
  unsigned char *in_core = calloc(nn, 1);
  size_t *nt = malloc(sizeof(size_t) * nn), *et = malloc(sizeof(size_t) * ne);
  size_t *en = malloc(sizeof(size_t) * 4 * ne);
  double *xyz = malloc(sizeof(double) * 3 * nn);
  int rc = (in_core && nt && et && en && xyz) ? CW_OK : CW_ERROR(CW_ERR_MEM, "out of memory");
  for (size_t e = 0; e < ne && rc == CW_OK; e++)
    if (m->eset[e] == CELL_SET_CORE)
      for (int a = 0; a < 4; a++) in_core[m->conn[4 * e + a]] = 1;
  for (int s = 1; s <= 2 && rc == CW_OK; s++) {
    size_t k = 0;
    for (size_t i = 0; i < nn; i++)
      if (in_core[i] == (s == 1)) {
        nt[k] = i + 1;
        xyz[3 * k] = m->X[2 * i];
        xyz[3 * k + 1] = m->X[2 * i + 1];
        xyz[3 * k + 2] = 0.0;
        k++;
      }
    ierr = 0;
    gmshModelMeshAddNodes(2, s, nt, k, xyz, 3 * k, NULL, 0, &ierr);
    if (ierr) rc = gmsh_fail(ierr, "mesh/addNodes", __FILE__, __LINE__);
    k = 0;
    for (size_t e = 0; e < ne && rc == CW_OK; e++)
      if (m->eset[e] == (s == 1 ? CELL_SET_CORE : CELL_SET_LAYER)) {
        et[k] = e + 1;
        for (int a = 0; a < 4; a++) en[4 * k + a] = (size_t)m->conn[4 * e + a] + 1;
        k++;
      }
    if (rc == CW_OK) {
      gmshModelMeshAddElementsByType(s, 3, et, k, en, 4 * k, &ierr);
      if (ierr) rc = gmsh_fail(ierr, "mesh/addElementsByType (quads)", __FILE__, __LINE__);
    }
  }
  free(in_core);
  free(nt);
  free(et);
  free(en);
  free(xyz);
  if (rc) return rc;

  size_t next = ne + 1;
  CW_CALL(add_lines(1, m->arc, m->n_arc, &next));
  CW_CALL(add_lines(2, m->axis_x, m->n_axis_x, &next));
  CW_CALL(add_lines(3, m->axis_y, m->n_axis_y, &next));

  static const struct {
    int dim, tag;
    const char *name;
  } groups[] = {{2, 1, "core"}, {2, 2, "layer"}, {1, 1, "arc"}, {1, 2, "axis_x"},
                {1, 3, "axis_y"}};
  for (size_t g = 0; g < sizeof groups / sizeof groups[0]; g++) {
    int ent = groups[g].tag, ptag;
    GM(ptag = gmshModelAddPhysicalGroup(groups[g].dim, &ent, 1, -1, &ierr),
       "model/addPhysicalGroup");
    GM(gmshModelSetPhysicalName(groups[g].dim, ptag, groups[g].name, &ierr),
       "model/setPhysicalName");
  }

  FILE *f = fopen(path, "w"); /* gmsh's own message for this is vague: test first */
  if (!f) return CW_ERROR(CW_ERR_IO, "cannot write %s", path);
  fclose(f);
  ierr = 0;
  gmshWrite(path, &ierr);
  if (ierr) {
    gmsh_fail(ierr, "write", __FILE__, __LINE__);
    return CW_ERROR(CW_ERR_IO, "could not write the mesh to %s", path);
  }
  return CW_OK;
}

/* ---- the public functions ------------------------------------------------------------ */

double cell_mesh_core_estimate(const cell_scene *s)
{
  /* The core has about (pi/2) Ri * integral_0^Ri dd / size(d)^2 elements (unit radius),
   * which grows like N / g: within a factor 2 of what gmsh makes (N = 1080 and the
   * defaults: 7146 against 8.4k; N = 240, g = 0: 36669 against 21.5k). */
  size_law L;
  law_init(&L, s);
  double J;
  if (L.g > 0) {
    double dstar = (L.Hc - L.h) / L.g, d1 = dstar < L.Ri ? dstar : L.Ri;
    J = (1 / L.h - 1 / law_size(&L, d1)) / L.g + (L.Ri - d1) / (L.Hc * L.Hc);
  } else {
    J = L.Ri / (L.h * L.h);
  }
  return 0.5 * CELL_PI * L.Ri * J;
}

/* The scene's geometry within what the mesher honours (the scene's own ranges, scene.c,
 * for a scene built in code). */
static int check_scene(const cell_scene *s)
{
  CW_CHECK(s, CW_ERR_INPUT, "mesh: no scene");
  CW_CHECK(isfinite(s->radius) && s->radius > 0, CW_ERR_INPUT,
           "mesh: radius must be > 0 (got %g)", s->radius);
  CW_CHECK(isfinite(s->layer_thickness) && s->layer_thickness > 0 &&
               s->layer_thickness < s->radius, CW_ERR_INPUT,
           "mesh: layer_thickness must be in (0, R) (got %g, R = %g)", s->layer_thickness,
           s->radius);
  CW_CHECK(s->hoop_elements >= 4 && s->hoop_elements <= CELL_MESH_MAX_N, CW_ERR_INPUT,
           "mesh: hoop_elements must be in [4, %d] (got %d)", CELL_MESH_MAX_N,
           s->hoop_elements);
  CW_CHECK(isfinite(s->core_size) && s->core_size > 0 && s->core_size <= 1, CW_ERR_INPUT,
           "mesh: core_size must be in (0, 1] (got %g)", s->core_size);
  CW_CHECK(s->core_growth >= 0 && s->core_growth <= CELL_MESH_MAX_GROWTH, CW_ERR_INPUT,
           "mesh: core_growth must be in [0, %g] (got %g)", CELL_MESH_MAX_GROWTH,
           s->core_growth);
  double est = cell_mesh_core_estimate(s);
  CW_CHECK(est <= CELL_MESH_MAX_CORE, CW_ERR_INPUT,
           "mesh: core_growth %g, core_size %g with %d arc elements would need about %.3g "
           "core elements (at most %s)", s->core_growth, s->core_size, s->hoop_elements, est,
           CELL_MESH_MAX_CORE_TEXT);
  return CW_OK;
}

/* The meshing attempts, in order: gmsh's 2D algorithm for the core and the scale of the
 * interior sizes.  The first is the mesh; the others are only tried when the triangles
 * Blossom left cannot be paired acceptably or the core misses the quality floor. */
static const struct {
  int algorithm;
  double scale;
} ATTEMPTS[] = {{6, 1.0}, {6, 0.97}, {6, 1.03}, {6, 0.94}, {6, 1.06}, {6, 0.91},
                {6, 1.09}, {5, 1.0},  {5, 0.95}, {5, 1.05}, {1, 1.0},  {1, 0.95}};

/* Mesh (with the bounded re-meshing of the gate) and fill m. */
static int mesh_model(const cell_scene *s, cell_mesh *m)
{
  const int natt = (int)(sizeof ATTEMPTS / sizeof ATTEMPTS[0]);
  int ierr = 0, rc = CW_OK;
  size_law L;
  model_tags T;
  raw_mesh r;
  memset(&T, 0, sizeof T);
  memset(&r, 0, sizeof r);
  rc = build_geometry(s, &L, &T);
  double best = -INFINITY;
  for (int attempt = 0; attempt < natt && rc == CW_OK; attempt++) {
    L.scale = ATTEMPTS[attempt].scale;
    raw_free(&r);
    if (attempt > 0) {
      gmshModelMeshClear(NULL, 0, &ierr);
      if (!ierr) gmshModelMeshSetAlgorithm(2, T.s_core, ATTEMPTS[attempt].algorithm, &ierr);
      if (ierr) rc = gmsh_fail(ierr, "mesh/clear, setAlgorithm", __FILE__, __LINE__);
    }
    if (rc == CW_OK) {
      gmshModelMeshGenerate(2, &ierr);
      if (ierr) rc = gmsh_fail(ierr, "mesh/generate", __FILE__, __LINE__);
    }
    if (rc == CW_OK) rc = raw_read(&T, &r);
    int paired = CW_OK;
    if (rc == CW_OK) {
      orient_ccw(r.x, r.c, r.ne);
      paired = rc = pair_triangles(&r);
      if (paired > 0) rc = CW_OK; /* no acceptable pairing: re-mesh */
    }
    if (rc == CW_OK && paired == CW_OK) rc = smooth_core(&r, SMOOTH_SWEEPS);
    if (rc) break;
    double q = paired == CW_OK ? core_quality(&r) : -INFINITY;
    if (q >= QUALITY_FLOOR) {
      rc = finish(&T, &r, m);
      break;
    }
    best = q > best ? q : best;
    if (attempt == natt - 1)
      rc = CW_ERROR(CW_ERR_LIB,
                    "mesh: no all-quad core with a minimum scaled Jacobian >= %g in %d "
                    "attempts (%s %.3g; N = %d, t = %g, core_size %g, core_growth %g)",
                    QUALITY_FLOOR, natt,
                    isfinite(best) ? "best" : "triangles left unpaired every time, best",
                    isfinite(best) ? best : 0.0, s->hoop_elements, s->layer_thickness,
                    s->core_size, s->core_growth);
  }
  raw_free(&r);
  tags_free(&T);
  /* gmsh keeps the callback (and &L, about to go) until finalize: unregister it */
  ierr = 0;
  gmshModelMeshRemoveSizeCallback(&ierr);
  if (ierr && rc == CW_OK) rc = gmsh_fail(ierr, "mesh/removeSizeCallback", __FILE__, __LINE__);
  return rc;
}

/* One gmsh session: mesh into *out (if out), write `path` (if path). */
static int mesh_session(const cell_scene *s, cell_mesh **out, const char *path)
{
  CW_CALL(check_scene(s));
  cell_mesh *m = calloc(1, sizeof *m);
  CW_CHECK(m, CW_ERR_MEM, "out of memory (mesh)");
  int ierr = 0;
#ifdef _OPENMP
  /* gmsh sets OpenMP's thread count to its General.NumThreads (1) for the whole process;
   * the assembly's element loop (assemble.c) wants the count OpenMP chose */
  const int threads = omp_get_max_threads();
#endif
  gmshInitialize(0, NULL, 0, &ierr);
  int rc = ierr ? gmsh_fail(ierr, "initialize", __FILE__, __LINE__) : CW_OK;
  if (rc == CW_OK) rc = set_options();
  if (rc == CW_OK) rc = mesh_model(s, m);
  if (rc == CW_OK && path) rc = write_msh(m, path);
  if (!ierr) { /* finalize only what was initialized */
    gmshFinalize(&ierr);
    if (ierr && rc == CW_OK) rc = gmsh_fail(ierr, "finalize", __FILE__, __LINE__);
  }
#ifdef _OPENMP
  omp_set_num_threads(threads);
#endif
  if (rc == CW_OK && out) {
    *out = m;
    return CW_OK;
  }
  cell_mesh_destroy(&m);
  return rc;
}

int cell_mesh_create(const cell_scene *s, cell_mesh **out)
{
  CW_CHECK(out, CW_ERR_INPUT, "mesh: no output pointer");
  *out = NULL;
  CW_CALL(mesh_session(s, out, NULL));
  return CW_OK;
}

int cell_mesh_write_msh(const cell_scene *s, const char *path)
{
  CW_CHECK(path && *path, CW_ERR_INPUT, "mesh: no output path");
  CW_CALL(mesh_session(s, NULL, path));
  return CW_OK;
}

void cell_mesh_destroy(cell_mesh **m)
{
  if (!m || !*m) return;
  free((*m)->X);
  free((*m)->conn);
  free((*m)->eset);
  free((*m)->arc);
  free((*m)->axis_x);
  free((*m)->axis_y);
  free((*m)->layer);
  free(*m);
  *m = NULL;
}

/* ---- invariants and quality ------------------------------------------------------------ */

/* det J of the bilinear map of quad c at (xi, eta). */
static double quad_detj(const double *X, const int *c, double xi, double eta)
{
  static const double sx[4] = {-1, 1, 1, -1}, sy[4] = {-1, -1, 1, 1};
  double J[4] = {0, 0, 0, 0};
  for (int a = 0; a < 4; a++) {
    double dxi = 0.25 * sx[a] * (1 + sy[a] * eta), deta = 0.25 * sy[a] * (1 + sx[a] * xi);
    const double *p = X + 2 * c[a];
    J[0] += p[0] * dxi;
    J[1] += p[0] * deta;
    J[2] += p[1] * dxi;
    J[3] += p[1] * deta;
  }
  return J[0] * J[3] - J[1] * J[2];
}

/* The elements and node sets (mesh check, first part). */
static int check_elements(const cell_mesh *m, int *nlayer)
{
  int *used = calloc((size_t)m->nnode, sizeof(int));
  CW_CHECK(used, CW_ERR_MEM, "out of memory (%d nodes)", m->nnode);
  int rc = CW_OK;
  const double g = 1.0 / sqrt(3.0);
  *nlayer = 0;
  for (int e = 0; e < m->nelem && rc == CW_OK; e++) {
    const int *c = m->conn + 4 * e;
    for (int a = 0; a < 4 && rc == CW_OK; a++) {
      if (c[a] < 0 || c[a] >= m->nnode)
        rc = CW_ERROR(CW_ERR_INTERNAL, "mesh check: element %d node %d out of range", e, c[a]);
      else
        used[c[a]] = 1;
    }
    if (rc == CW_OK && m->eset[e] != CELL_SET_CORE && m->eset[e] != CELL_SET_LAYER)
      rc = CW_ERROR(CW_ERR_INTERNAL, "mesh check: element %d in set %d", e, m->eset[e]);
    if (rc) break;
    *nlayer += m->eset[e] == CELL_SET_LAYER;
    for (int q = 0; q < 4; q++) {
      double xi = (q & 1) ? g : -g, eta = (q & 2) ? g : -g;
      double dj = quad_detj(m->X, c, xi, eta);
      if (!(dj > 0)) {
        rc = CW_ERROR(CW_ERR_INTERNAL,
                      "mesh check: element %d: det J = %.3g <= 0 at Gauss point (%g, %g)", e,
                      dj, xi, eta);
        break;
      }
    }
  }
  for (int i = 0; i < m->nnode && rc == CW_OK; i++)
    if (!used[i]) rc = CW_ERROR(CW_ERR_INTERNAL, "mesh check: node %d is in no element", i);
  free(used);
  return rc;
}

int cell_mesh_check(const cell_mesh *m, double tol)
{
  CW_CHECK(m, CW_ERR_INTERNAL, "mesh check: no mesh");
  CW_CHECK(tol > 0, CW_ERR_INTERNAL, "mesh check: tolerance %g must be > 0", tol);
  CW_CHECK(m->nnode > 0 && m->nelem > 0 && m->X && m->conn && m->eset, CW_ERR_INTERNAL,
           "mesh check: empty mesh (%d nodes, %d elements)", m->nnode, m->nelem);
  const double R = m->radius, ht = tol * R;
  CW_CHECK(R > 0 && m->thickness > 0 && m->thickness < R, CW_ERR_INTERNAL,
           "mesh check: R = %g, t = %g", R, m->thickness);
  int nlayer = 0;
  CW_CALL(check_elements(m, &nlayer));
  for (int i = 0; i < m->nnode; i++) {
    const double *x = m->X + 2 * i;
    CW_CHECK(isfinite(x[0]) && isfinite(x[1]) && x[0] >= -ht && x[1] >= -ht &&
                 hypot(x[0], x[1]) <= R + ht, CW_ERR_INTERNAL,
             "mesh check: node %d at (%g, %g) is outside the quarter disk", i, x[0], x[1]);
  }

  /* The arc: on radius R, by increasing angle, from (R,0) to (0,R). */
  CW_CHECK(m->arc && m->n_arc >= 2, CW_ERR_INTERNAL, "mesh check: arc has %d nodes", m->n_arc);
  double prev = -INFINITY;
  for (int k = 0; k < m->n_arc; k++) {
    int i = m->arc[k];
    CW_CHECK(i >= 0 && i < m->nnode, CW_ERR_INTERNAL, "mesh check: arc[%d] = %d", k, i);
    const double *x = m->X + 2 * i;
    double r = hypot(x[0], x[1]), th = atan2(x[1], x[0]);
    CW_CHECK(fabs(r - R) <= ht, CW_ERR_INTERNAL,
             "mesh check: arc[%d] at radius %.17g, expected %.17g (tol %g)", k, r, R, ht);
    CW_CHECK(th > prev, CW_ERR_INTERNAL, "mesh check: arc not sorted by angle at %d", k);
    prev = th;
  }
  const double *a0 = m->X + 2 * m->arc[0], *a1 = m->X + 2 * m->arc[m->n_arc - 1];
  CW_CHECK(fabs(a0[0] - R) <= ht && fabs(a0[1]) <= ht && fabs(a1[0]) <= ht &&
               fabs(a1[1] - R) <= ht, CW_ERR_INTERNAL,
           "mesh check: arc runs from (%g, %g) to (%g, %g), expected (R,0) to (0,R)", a0[0],
           a0[1], a1[0], a1[1]);

  /* The axes: on their line, increasing, from the centre to the arc's end. */
  for (int axis = 0; axis < 2; axis++) {
    const int *set = axis == 0 ? m->axis_x : m->axis_y;
    int n = axis == 0 ? m->n_axis_x : m->n_axis_y;
    const char *name = axis == 0 ? "axis_x" : "axis_y";
    CW_CHECK(set && n >= 3, CW_ERR_INTERNAL, "mesh check: %s has %d nodes", name, n);
    prev = -INFINITY;
    for (int k = 0; k < n; k++) {
      CW_CHECK(set[k] >= 0 && set[k] < m->nnode, CW_ERR_INTERNAL, "mesh check: %s[%d] = %d",
               name, k, set[k]);
      const double *x = m->X + 2 * set[k];
      CW_CHECK(fabs(x[1 - axis]) <= ht, CW_ERR_INTERNAL,
               "mesh check: %s[%d] at (%.17g, %.17g) is off its line (tol %g)", name, k, x[0],
               x[1], ht);
      CW_CHECK(x[axis] > prev, CW_ERR_INTERNAL, "mesh check: %s not sorted at %d", name, k);
      prev = x[axis];
    }
    const double *b0 = m->X + 2 * set[0], *b1 = m->X + 2 * set[n - 1];
    CW_CHECK(fabs(b0[axis]) <= ht && fabs(b1[axis] - R) <= ht, CW_ERR_INTERNAL,
             "mesh check: %s runs from %g to %g, expected 0 to R = %g", name, b0[axis],
             b1[axis], R);
    CW_CHECK(set[n - 1] == (axis == 0 ? m->arc[0] : m->arc[m->n_arc - 1]), CW_ERR_INTERNAL,
             "mesh check: %s does not end at the arc's end node", name);
  }
  CW_CHECK(m->axis_x[0] == m->axis_y[0], CW_ERR_INTERNAL,
           "mesh check: axis_x and axis_y do not start at the same centre node");

  /* The layer: layer[k] holds arc[k] and arc[k+1], its nodes at radius R or R - t. */
  CW_CHECK(m->layer && m->n_layer == m->n_arc - 1 && m->n_layer == nlayer, CW_ERR_INTERNAL,
           "mesh check: n_layer = %d, n_arc = %d, %d elements in the layer set", m->n_layer,
           m->n_arc, nlayer);
  for (int k = 0; k < m->n_layer; k++) {
    int e = m->layer[k];
    CW_CHECK(e >= 0 && e < m->nelem && m->eset[e] == CELL_SET_LAYER, CW_ERR_INTERNAL,
             "mesh check: layer[%d] = %d is not a layer element", k, e);
    int has0 = 0, has1 = 0;
    for (int a = 0; a < 4; a++) {
      has0 |= m->conn[4 * e + a] == m->arc[k];
      has1 |= m->conn[4 * e + a] == m->arc[k + 1];
    }
    CW_CHECK(has0 && has1, CW_ERR_INTERNAL,
             "mesh check: layer[%d] = %d does not hold arc[%d] and arc[%d]", k, e, k, k + 1);
    for (int a = 0; a < 4; a++) {
      const double *x = m->X + 2 * m->conn[4 * e + a];
      double r = hypot(x[0], x[1]);
      CW_CHECK(fabs(r - R) <= ht || fabs(r - (R - m->thickness)) <= ht, CW_ERR_INTERNAL,
               "mesh check: layer element %d has a node at radius %.17g, neither R nor R - t",
               e, r);
    }
  }
  return CW_OK;
}

int cell_mesh_quality(const cell_mesh *m, int set, cell_mesh_quality_info *q)
{
  CW_CHECK(m && q, CW_ERR_INPUT, "mesh quality: no mesh or no output");
  q->nelem = 0;
  q->min_scaled_jacobian = INFINITY;
  q->max_aspect_ratio = 0;
  q->min_size = INFINITY;
  q->max_size = 0;
  for (int e = 0; e < m->nelem; e++) {
    if (set >= 0 && m->eset[e] != set) continue;
    const int *c = m->conn + 4 * e;
    double sj = quad_quality(m->X, c), lmin = INFINITY, lmax = 0;
    for (int a = 0; a < 4; a++) {
      const double *p = m->X + 2 * c[a], *r = m->X + 2 * c[(a + 1) % 4];
      double l = hypot(r[0] - p[0], r[1] - p[1]);
      lmin = l < lmin ? l : lmin;
      lmax = l > lmax ? l : lmax;
    }
    double size = sqrt(0.5 * fabs(elem_area2(m->X, c)));
    if (sj < q->min_scaled_jacobian) q->min_scaled_jacobian = sj;
    if (lmax / lmin > q->max_aspect_ratio) q->max_aspect_ratio = lmax / lmin;
    if (size < q->min_size) q->min_size = size;
    if (size > q->max_size) q->max_size = size;
    q->nelem++;
  }
  return CW_OK;
}
