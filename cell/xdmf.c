/* xdmf.c -- the XDMF companion of an output file, for ParaView (see output.h; the
 * layout in output_file.c). */
#include <stdlib.h>
#include <string.h>

#include <hdf5.h>

#include "cw_err.h"
#include "h5io.h"
#include "output_impl.h"

/* Text escaped for XML (element text or a double-quoted attribute value). */
static void xml_str(FILE *o, const char *s)
{
  for (; *s; s++) {
    switch (*s) {
    case '&': fputs("&amp;", o); break;
    case '<': fputs("&lt;", o); break;
    case '>': fputs("&gt;", o); break;
    case '"': fputs("&quot;", o); break;
    case '\'': fputs("&apos;", o); break;
    default: fputc(*s, o); break;
    }
  }
}

/* ---- XDMF ----------------------------------------------------------------------------- */

int cell_output_xdmf_path(const char *path, char *buf, size_t n)
{
  static const char *const ext[] = {".h5", ".hdf5", ".hdf"};
  size_t len = strlen(path), keep = len;
  for (size_t i = 0; i < sizeof(ext) / sizeof(ext[0]); i++) {
    size_t el = strlen(ext[i]);
    if (len > el && strcmp(path + len - el, ext[i]) == 0) {
      keep = len - el;
      break;
    }
  }
  int w = snprintf(buf, n, "%.*s.xdmf", (int)keep, path);
  if (w < 0 || (size_t)w >= n)
    return CW_ERROR(CW_ERR_INPUT, "%s: path too long for its XDMF companion", path);
  return 0;
}

/* One HDF DataItem. */
static void xdmf_item(FILE *o, const char *ind, const char *base, const char *dims,
                      int is_int, const char *h5path)
{
  fprintf(o, "%s<DataItem Dimensions=\"%s\" NumberType=\"%s\" Precision=\"%d\" Format=\"HDF\">",
          ind, dims, is_int ? "Int" : "Float", is_int ? 4 : 8);
  xml_str(o, base);
  fputc(':', o);
  xml_str(o, h5path);
  fputs("</DataItem>\n", o);
}

/* Topology, geometry and the element sets of one grid. */
static void xdmf_mesh(FILE *o, const char *base, hsize_t nnode, hsize_t nelem)
{
  char d[64];
  fprintf(o, "        <Topology TopologyType=\"Quadrilateral\" NumberOfElements=\"%llu\">\n",
          (unsigned long long)nelem);
  snprintf(d, sizeof(d), "%llu 4", (unsigned long long)nelem);
  xdmf_item(o, "          ", base, d, 1, "/mesh/elements");
  fputs("        </Topology>\n        <Geometry GeometryType=\"XY\">\n", o);
  snprintf(d, sizeof(d), "%llu 2", (unsigned long long)nnode);
  xdmf_item(o, "          ", base, d, 0, "/mesh/nodes");
  fputs("        </Geometry>\n", o);
  fputs("        <Attribute Name=\"element_set\" AttributeType=\"Scalar\" Center=\"Cell\">\n", o);
  snprintf(d, sizeof(d), "%llu", (unsigned long long)nelem);
  xdmf_item(o, "          ", base, d, 1, "/mesh/element_set");
  fputs("        </Attribute>\n", o);
}

static int frame_cmp(const void *a, const void *b)
{
  long x = *(const long *)a, y = *(const long *)b;
  return (x > y) - (x < y);
}

/* The grids of the frames of stage group g; *count is the running frame index. */
static int xdmf_stage(FILE *o, const char *file, const char *base, hid_t g, const char *stage,
                      hsize_t nnode, hsize_t nelem, long *count)
{
  int rc = 0, nl = 0, nd = 0;
  char **names = NULL, **dnames = NULL;
  long *ks = NULL;
  hid_t fr = -1, fk = -1;
  if (!cell_h5_has(g, "frames")) return 0;
  TRY(cell_h5_open(file, g, "frames", 1, &fr));
  TRY(cell_h5_links(file, fr, &names, &nl));
  if (!(ks = calloc((size_t)nl + 1, sizeof(*ks)))) FAIL(CW_ERROR(CW_ERR_MEM, "out of memory"));
  int nk = 0;
  for (int i = 0; i < nl; i++) {
    char *end = NULL;
    long k = strtol(names[i], &end, 10);
    if (end != names[i] && *end == '\0' && k >= 0) ks[nk++] = k;
  }
  qsort(ks, (size_t)nk, sizeof(*ks), frame_cmp);
  for (int i = 0; i < nk; i++) {
    char kn[32], p[CELL_OUT_NAME_MAX + 64], d[64];
    snprintf(kn, sizeof(kn), "%ld", ks[i]);
    TRY(cell_h5_open(file, fr, kn, 1, &fk));
    int inc = 0;
    double tm = 0;
    int has_inc = H5Aexists(fk, "increment") > 0, has_t = H5Aexists(fk, "time") > 0;
    if (has_inc) TRY(cell_h5_read_int(file, fk, "increment", &inc));
    if (has_t) TRY(cell_h5_read_double(file, fk, "time", &tm));
    fprintf(o, "      <Grid Name=\"");
    xml_str(o, stage);
    fprintf(o, "/%ld\" GridType=\"Uniform\">\n", ks[i]);
    fputs("        <Information Name=\"stage\" Value=\"", o);
    xml_str(o, stage);
    fputs("\"/>\n", o);
    if (has_inc) fprintf(o, "        <Information Name=\"increment\" Value=\"%d\"/>\n", inc);
    if (has_t) {
      char tb[32];
      fprintf(o, "        <Information Name=\"pseudo_time\" Value=\"%s\"/>\n", cell_out_fmt_g(tm, tb));
    }
    fprintf(o, "        <Time Value=\"%ld\"/>\n", (*count)++);
    xdmf_mesh(o, base, nnode, nelem);
    if (cell_h5_has(fk, "displacement")) {
      fputs("        <Attribute Name=\"displacement\" AttributeType=\"Vector\" "
            "Center=\"Node\">\n", o);
      snprintf(d, sizeof(d), "%llu 3", (unsigned long long)nnode);
      snprintf(p, sizeof(p), "/stages/%s/frames/%s/displacement", stage, kn);
      xdmf_item(o, "          ", base, d, 0, p);
      fputs("        </Attribute>\n", o);
    }
    TRY(cell_h5_links(file, fk, &dnames, &nd));
    for (int j = 0; j < nd; j++) {
      hsize_t n = 0;
      if (strncmp(dnames[j], "cell_", 5) != 0) continue;
      if (cell_h5_dims(file, fk, dnames[j], 1, &n) < 0 || n != nelem) continue;
      fputs("        <Attribute Name=\"", o);
      xml_str(o, dnames[j]);
      fputs("\" AttributeType=\"Scalar\" Center=\"Cell\">\n", o);
      snprintf(d, sizeof(d), "%llu", (unsigned long long)nelem);
      snprintf(p, sizeof(p), "/stages/%s/frames/%s/%s", stage, kn, dnames[j]);
      xdmf_item(o, "          ", base, d, 0, p);
      fputs("        </Attribute>\n", o);
    }
    cell_h5_names_free(dnames, nd);
    dnames = NULL;
    nd = 0;
    fputs("      </Grid>\n", o);
    CLOSE(fk);
  }
done:
  CLOSE(fk);
  CLOSE(fr);
  cell_h5_names_free(names, nl);
  cell_h5_names_free(dnames, nd);
  free(ks);
  return rc;
}

/* Write the XDMF of the open file f (path `path`) to its companion path. */
int cell_out_write_xdmf(const char *path, hid_t f)
{
  int rc = 0, ns = 0;
  cell_out_stage *st = NULL;
  hid_t g = -1;
  FILE *o = NULL;
  char xpath[4096], tmp[4200];
  hsize_t nd[2] = {0, 0}, ed[2] = {0, 0};
  long count = 0;
  TRY(cell_output_xdmf_path(path, xpath, sizeof(xpath)));
  snprintf(tmp, sizeof(tmp), "%s.tmp", xpath);
  const char *base = strrchr(path, '/');
  base = base ? base + 1 : path;
  hid_t mesh = -1;
  TRY(cell_h5_open(path, f, "mesh", 1, &mesh));
  rc = cell_h5_dims(path, mesh, "nodes", 2, nd);
  if (rc == 0) rc = cell_h5_dims(path, mesh, "elements", 2, ed);
  CLOSE(mesh);
  if (rc < 0) goto done;
  TRY(cell_out_stages(path, f, &st, &ns));
  if (!(o = fopen(tmp, "w"))) FAIL(CW_ERROR(CW_ERR_IO, "%s: cannot write", tmp));
  fputs("<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
        "<!-- written by cellwork from ", o);
  xml_str(o, base);
  fputs(" (see the layout in README.md); open with ParaView (XDMF3 reader) -->\n"
        "<Xdmf Version=\"3.0\">\n  <Domain>\n", o);
  int nframes = 0;
  for (int i = 0; i < ns; i++) {
    char p[CELL_OUT_NAME_MAX + 16];
    snprintf(p, sizeof(p), "stages/%s/frames", st[i].name);
    if (cell_h5_has(f, "stages") && cell_h5_has(f, p) == 1) {
      hid_t fr = H5Gopen2(f, p, H5P_DEFAULT);
      H5G_info_t gi;
      if (fr >= 0 && H5Gget_info(fr, &gi) >= 0) nframes += (int)gi.nlinks;
      cell_h5_close(fr);
    }
  }
  if (nframes == 0) {
    fputs("    <Grid Name=\"mesh\" GridType=\"Uniform\">\n", o);
    xdmf_mesh(o, base, nd[0], ed[0]);
    fputs("    </Grid>\n", o);
  } else {
    fputs("    <Grid Name=\"cellwork\" GridType=\"Collection\" CollectionType=\"Temporal\">\n",
          o);
    for (int i = 0; i < ns; i++) {
      char p[CELL_OUT_NAME_MAX + 16];
      snprintf(p, sizeof(p), "stages/%s", st[i].name);
      if ((g = H5Gopen2(f, p, H5P_DEFAULT)) < 0) FAIL(H5ERR(path, f, p, "open group"));
      TRY(xdmf_stage(o, path, base, g, st[i].name, nd[0], ed[0], &count));
      CLOSE(g);
    }
    fputs("    </Grid>\n", o);
  }
  fputs("  </Domain>\n</Xdmf>\n", o);
  int bad = ferror(o);
  bad |= fclose(o) != 0;
  o = NULL;
  if (bad) FAIL(CW_ERROR(CW_ERR_IO, "%s: write failed", tmp));
  if (rename(tmp, xpath) != 0) FAIL(CW_ERROR(CW_ERR_IO, "cannot rename %s to %s", tmp, xpath));
done:
  if (o) {
    fclose(o);
    remove(tmp);
  } else if (rc < 0) {
    remove(tmp);
  }
  CLOSE(g);
  free(st);
  return rc;
}

int cell_output_write_xdmf(const char *path)
{
  cell_h5_quiet q;
  hid_t f = -1;
  cell_h5_quiet_begin(&q);
  int rc = cell_out_open(path, 0, &f);
  if (rc == 0) rc = cell_out_write_xdmf(path, f);
  CLOSE(f);
  cell_h5_quiet_end(&q);
  return rc;
}
