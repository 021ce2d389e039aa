/*
 * VTK XML PolyData output (vtk.h), written by hand so that ParaView reads it
 * without any VTK library on our side: a frame's arrays in ASCII or as
 * appended raw or base64 blocks, and the .pvd collection of a series.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/check.h"
#include "tubedem/file.h"
#include "tubedem/host.h"
#include "tubedem/vtk.h"

/* What a frame shows, gathered from the world's public read-back. */
typedef struct frame {
  size_t n_tubes, n_tube_pts, n_contacts;
  tubedem_tube_id *ids;
  double *pts;    /* 3 per tube point */
  double *radius; /* per tube point */
  double *xi, *delta;
  size_t *first;  /* first point of each tube, n_tubes + 1 entries */
  tubedem_contact_record *contacts;
} frame;

static void frame_free(frame *f)
{
  free(f->ids);
  free(f->pts);
  free(f->radius);
  free(f->xi);
  free(f->delta);
  free(f->first);
  free(f->contacts);
}

static tubedem_status frame_gather(const tubedem_world *w, frame *f)
{
  memset(f, 0, sizeof *f);
  size_t n = 0;
  TD_TRY(tubedem_world_get_tubes(w, NULL, 0, &n));
  f->n_tubes = n;
  f->ids = malloc((n ? n : 1) * sizeof *f->ids);
  f->first = malloc((n + 1) * sizeof *f->first);
  if (!f->ids || !f->first)
    return TUBEDEM_E_NOMEM;
  TD_TRY(tubedem_world_get_tubes(w, f->ids, n, &n));
  size_t total = 0, max_seg = 0;
  for (size_t i = 0; i < n; i++) {
    tubedem_tube_info info;
    TD_TRY(tubedem_tube_get_info(w, f->ids[i], &info));
    f->first[i] = total;
    total += (size_t)info.n_segments + 1;
    if ((size_t)info.n_segments > max_seg)
      max_seg = (size_t)info.n_segments;
  }
  f->first[n] = total;
  f->n_tube_pts = total;
  f->pts = malloc((total ? total : 1) * 3 * sizeof(double));
  f->radius = malloc((total ? total : 1) * sizeof(double));
  f->xi = calloc(total ? total : 1, sizeof(double));
  f->delta = calloc(total ? total : 1, sizeof(double));
  tubedem_body_state *seg = malloc((max_seg ? max_seg : 1) * sizeof *seg);
  tubedem_joint_output *jo = malloc((max_seg ? max_seg : 1) * sizeof *jo);
  tubedem_status s = TUBEDEM_OK;
  if (!f->pts || !f->radius || !f->xi || !f->delta || !seg || !jo)
    s = TUBEDEM_E_NOMEM;
  for (size_t i = 0; i < n && s == TUBEDEM_OK; i++) {
    tubedem_tube_info info;
    s = tubedem_tube_get_info(w, f->ids[i], &info);
    size_t ns = (size_t)info.n_segments, nj = (size_t)info.n_joints;
    if (s == TUBEDEM_OK)
      s = tubedem_tube_get_segments(w, f->ids[i], seg, ns);
    if (s == TUBEDEM_OK && nj > 0)
      s = tubedem_tube_get_joints(w, f->ids[i], jo, nj);
    if (s != TUBEDEM_OK)
      break;
    size_t p = f->first[i];
    double half = 0.5 * info.segment_length;
    double prev_end[3];
    for (size_t k = 0; k < ns; k++) {
      double p0[3], p1[3];
      tubedem_body_segment_ends(&seg[k], half, p0, p1);
      double *q = &f->pts[3 * (p + k)];
      if (k == 0) {
        memcpy(q, p0, sizeof p0);
      } else {
        /* joint k-1: midway between the disk of segment k-1 and that of k */
        for (int c = 0; c < 3; c++)
          q[c] = 0.5 * (prev_end[c] + p0[c]);
        f->xi[p + k] = jo[k - 1].xi;
        f->delta[p + k] = jo[k - 1].delta;
      }
      memcpy(prev_end, p1, sizeof p1);
    }
    memcpy(&f->pts[3 * (p + ns)], prev_end, sizeof prev_end);
    for (size_t k = 0; k <= ns; k++)
      f->radius[p + k] = info.outer_radius;
  }
  free(seg);
  free(jo);
  if (s != TUBEDEM_OK)
    return s;
  f->n_contacts = tubedem_world_get_contact_count(w);
  f->contacts = malloc((f->n_contacts ? f->n_contacts : 1) * sizeof *f->contacts);
  if (!f->contacts)
    return TUBEDEM_E_NOMEM;
  return tubedem_world_get_contacts(w, f->contacts, f->n_contacts);
}

/* Text into the file; a failure is kept by the file and reported by its
 * commit (file.h). */
static void put(tubedem_file *o, const char *text) { tubedem_file_write(o, text, strlen(text)); }

/* One data array of the frame: doubles or 64-bit integers, n tuples of
 * ncomp components, in the section it belongs to. */
enum { S_POINTS, S_POINTDATA, S_CELLDATA, S_VERTS, S_LINES, S_COUNT };
static const char *const section_tag[S_COUNT] = {"Points", "PointData", "CellData", "Verts",
                                                 "Lines"};
typedef struct varr {
  int section;
  const char *name; /* NULL for the points */
  int ncomp;
  size_t n;
  const double *d;  /* Float64, or */
  const int64_t *i; /* Int64 */
} varr;

/* The frame as the file's arrays (the buffers are freed by frame_arrays_free). */
typedef struct frame_arrays {
  varr a[13];
  int count;
  double *points, *radius, *xi, *delta, *force;
  int64_t *tube, *body_a, *body_b, *vconn, *voff, *lconn, *loff;
} frame_arrays;

static void frame_arrays_free(frame_arrays *fa)
{
  free(fa->points);
  free(fa->radius);
  free(fa->xi);
  free(fa->delta);
  free(fa->force);
  free(fa->tube);
  free(fa->body_a);
  free(fa->body_b);
  free(fa->vconn);
  free(fa->voff);
  free(fa->lconn);
  free(fa->loff);
}

/* A contact's body in the body_a / body_b arrays: a segment's index, or
 * -1 - the slot of an element (vtk.h). */
static int64_t vtk_body(const tubedem_body_ref *r)
{
  return r->kind == TUBEDEM_BODY_ELEMENT ? -1 - (int64_t)r->index : (int64_t)r->index;
}

static void add(frame_arrays *fa, int section, const char *name, int ncomp, size_t n,
                const double *d, const int64_t *i)
{
  varr v = {section, name, ncomp, n, d, i};
  fa->a[fa->count++] = v;
}

static void *zalloc(size_t n, size_t size) { return calloc(n > 0 ? n : 1, size); }

static tubedem_status frame_arrays_make(const frame *f, frame_arrays *fa)
{
  memset(fa, 0, sizeof *fa);
  const size_t nt = f->n_tube_pts, nc = f->n_contacts, np = nt + nc, ncell = nc + f->n_tubes;
#define ALLOC(p, n) ((p) = zalloc((n), sizeof *(p)))
  if (!ALLOC(fa->points, 3 * np) || !ALLOC(fa->radius, np) || !ALLOC(fa->xi, np) ||
      !ALLOC(fa->delta, np) || !ALLOC(fa->force, 3 * np) || !ALLOC(fa->tube, ncell) ||
      !ALLOC(fa->body_a, ncell) || !ALLOC(fa->body_b, ncell) || !ALLOC(fa->vconn, nc) ||
      !ALLOC(fa->voff, nc) || !ALLOC(fa->lconn, nt) || !ALLOC(fa->loff, f->n_tubes))
    return TUBEDEM_E_NOMEM;
#undef ALLOC
  memcpy(fa->points, f->pts, 3 * nt * sizeof(double));
  memcpy(fa->radius, f->radius, nt * sizeof(double));
  memcpy(fa->xi, f->xi, nt * sizeof(double));
  memcpy(fa->delta, f->delta, nt * sizeof(double));
  for (size_t i = 0; i < nc; i++) {
    memcpy(&fa->points[3 * (nt + i)], f->contacts[i].point, 3 * sizeof(double));
    memcpy(&fa->force[3 * (nt + i)], f->contacts[i].force, 3 * sizeof(double));
    /* cells: the contact vertices first, then the tube lines */
    fa->tube[i] = -1;
    fa->body_a[i] = vtk_body(&f->contacts[i].a);
    fa->body_b[i] = vtk_body(&f->contacts[i].b);
    fa->vconn[i] = (int64_t)(nt + i);
    fa->voff[i] = (int64_t)(i + 1);
  }
  for (size_t t = 0; t < f->n_tubes; t++) {
    fa->tube[nc + t] = (int64_t)t;
    fa->body_a[nc + t] = fa->body_b[nc + t] = -1;
    fa->loff[t] = (int64_t)f->first[t + 1];
  }
  for (size_t p = 0; p < nt; p++)
    fa->lconn[p] = (int64_t)p;
  add(fa, S_POINTS, NULL, 3, np, fa->points, NULL);
  add(fa, S_POINTDATA, "radius", 1, np, fa->radius, NULL);
  add(fa, S_POINTDATA, "xi", 1, np, fa->xi, NULL);
  add(fa, S_POINTDATA, "delta", 1, np, fa->delta, NULL);
  add(fa, S_POINTDATA, "force", 3, np, fa->force, NULL);
  add(fa, S_CELLDATA, "tube", 1, ncell, NULL, fa->tube);
  add(fa, S_CELLDATA, "body_a", 1, ncell, NULL, fa->body_a);
  add(fa, S_CELLDATA, "body_b", 1, ncell, NULL, fa->body_b);
  add(fa, S_VERTS, "connectivity", 1, nc, NULL, fa->vconn);
  add(fa, S_VERTS, "offsets", 1, nc, NULL, fa->voff);
  add(fa, S_LINES, "connectivity", 1, nt, NULL, fa->lconn);
  add(fa, S_LINES, "offsets", 1, f->n_tubes, NULL, fa->loff);
  return TUBEDEM_OK;
}

static size_t varr_bytes(const varr *v) { return v->n * (size_t)v->ncomp * 8; }

/* Base64 (RFC 4648) of n bytes: 4 characters per 3 bytes, '=' padded. */
static size_t b64_len(size_t n) { return 4 * ((n + 2) / 3); }

static void b64_put(tubedem_file *o, const unsigned char *p, size_t n)
{
  static const char abc[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  char out[4096];
  size_t k = 0;
  for (size_t i = 0; i < n; i += 3) {
    unsigned v = (unsigned)p[i] << 16;
    if (i + 1 < n)
      v |= (unsigned)p[i + 1] << 8;
    if (i + 2 < n)
      v |= p[i + 2];
    out[k++] = abc[(v >> 18) & 63];
    out[k++] = abc[(v >> 12) & 63];
    out[k++] = i + 1 < n ? abc[(v >> 6) & 63] : '=';
    out[k++] = i + 2 < n ? abc[v & 63] : '=';
    if (k + 4 > sizeof out) {
      tubedem_file_write(o, out, k);
      k = 0;
    }
  }
  tubedem_file_write(o, out, k);
}

/* Base64 of the 8-byte count followed by the data, as one run. */
static void b64_block(tubedem_file *o, uint64_t bytes, const void *data)
{
  /* the first 9 bytes (count + 1 data byte) then the rest, with no padding
   * between: 9 is a multiple of 3 */
  unsigned char head[9] = {0};
  memcpy(head, &bytes, 8);
  const unsigned char *d = data;
  size_t first = bytes >= 1 ? 1 : 0;
  if (first)
    head[8] = d[0];
  b64_put(o, head, 8 + first);
  if (bytes > first)
    b64_put(o, d + first, (size_t)bytes - first);
}

/* The bytes of an appended block: the UInt64 byte count (header_type), the
 * values in the machine's order (the file says which). */
static void block_put(tubedem_file *o, const varr *v, int base64)
{
  const uint64_t bytes = varr_bytes(v);
  const void *data = v->d ? (const void *)v->d : (const void *)v->i;
  if (base64) {
    /* the count and the data as one base64 run (VTK's reader decodes an
     * uncompressed block so; encoded apart, the data read a byte off) */
    b64_block(o, bytes, data);
  } else {
    tubedem_file_write(o, &bytes, sizeof bytes);
    tubedem_file_write(o, data, (size_t)bytes);
  }
}

static void ascii_put(tubedem_file *o, const varr *v)
{
  for (size_t t = 0; t < v->n; t++) {
    for (int c = 0; c < v->ncomp; c++) {
      size_t k = t * (size_t)v->ncomp + (size_t)c;
      if (v->d)
        tubedem_file_printf(o, c ? " %.12g" : "%.12g", v->d[k]);
      else
        tubedem_file_printf(o, c ? " %lld" : "%lld", (long long)v->i[k]);
    }
    put(o, "\n");
  }
}

static int little_endian(void)
{
  const uint16_t one = 1;
  unsigned char b;
  memcpy(&b, &one, 1);
  return b == 1;
}

static void write_frame_file(const frame *f, const frame_arrays *fa, int format, tubedem_file *o)
{
  const int appended = format != TUBEDEM_VTK_ASCII, base64 = format == TUBEDEM_VTK_BASE64;
  tubedem_file_printf(o,
                      "<?xml version=\"1.0\"?>\n"
                      "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"%s\" "
                      "header_type=\"UInt64\">\n  <PolyData>\n",
                      little_endian() ? "LittleEndian" : "BigEndian");
  tubedem_file_printf(o,
                      "    <Piece NumberOfPoints=\"%zu\" NumberOfVerts=\"%zu\" "
                      "NumberOfLines=\"%zu\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n",
                      f->n_tube_pts + f->n_contacts, f->n_contacts, f->n_tubes);
  size_t offset = 0; /* into the appended data: bytes, or base64 characters */
  for (int k = 0; k < fa->count; k++) {
    const varr *v = &fa->a[k];
    if (k == 0 || fa->a[k - 1].section != v->section)
      tubedem_file_printf(o, "      <%s%s>\n", section_tag[v->section],
                          v->section == S_POINTDATA ? " Scalars=\"radius\" Vectors=\"force\"" : "");
    tubedem_file_printf(o, "        <DataArray type=\"%s\"", v->d ? "Float64" : "Int64");
    if (v->name)
      tubedem_file_printf(o, " Name=\"%s\"", v->name);
    if (v->ncomp > 1)
      tubedem_file_printf(o, " NumberOfComponents=\"%d\"", v->ncomp);
    if (appended) {
      tubedem_file_printf(o, " format=\"appended\" offset=\"%zu\"/>\n", offset);
      offset += base64 ? b64_len(8 + varr_bytes(v)) : 8 + varr_bytes(v);
    } else {
      put(o, " format=\"ascii\">\n");
      ascii_put(o, v);
      put(o, "        </DataArray>\n");
    }
    if (k + 1 == fa->count || fa->a[k + 1].section != v->section)
      tubedem_file_printf(o, "      </%s>\n", section_tag[v->section]);
  }
  put(o, "    </Piece>\n  </PolyData>\n");
  if (appended) {
    tubedem_file_printf(o, "  <AppendedData encoding=\"%s\">\n   _", base64 ? "base64" : "raw");
    for (int k = 0; k < fa->count; k++)
      block_put(o, &fa->a[k], base64);
    put(o, "\n  </AppendedData>\n");
  }
  put(o, "</VTKFile>\n");
}

tubedem_status tubedem_vtk_def_init(tubedem_vtk_def *def, size_t struct_size)
{
  if (!def || struct_size < sizeof *def)
    return TUBEDEM_E_INVALID;
  memset(def, 0, sizeof *def);
  def->struct_size = sizeof *def;
  def->format = TUBEDEM_VTK_ASCII;
  return TUBEDEM_OK;
}

static tubedem_status check_def(const tubedem_vtk_def *def, tubedem_error *err)
{
  if (!def)
    return TUBEDEM_OK;
  if (def->struct_size < sizeof *def)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "vtk def struct_size = %zu: expected >= %zu (call tubedem_vtk_def_init)",
                             def->struct_size, sizeof *def);
  if (def->format < TUBEDEM_VTK_ASCII || def->format > TUBEDEM_VTK_BASE64)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "vtk def format = %d: expected TUBEDEM_VTK_ASCII (0), _BINARY (1) or "
                             "_BASE64 (2)",
                             def->format);
  return TUBEDEM_OK;
}

static tubedem_status write_frame(const tubedem_world *w, const char *path, int format,
                                  tubedem_error *err)
{
  frame f;
  frame_arrays fa;
  memset(&fa, 0, sizeof fa);
  tubedem_status s = frame_gather(w, &f);
  if (s == TUBEDEM_OK)
    s = frame_arrays_make(&f, &fa);
  if (s != TUBEDEM_OK) {
    frame_free(&f);
    frame_arrays_free(&fa);
    return tubedem_error_set(err, s, "vtk '%s': reading the world: %s", path,
                             tubedem_status_string(s));
  }
  tubedem_file *o;
  s = tubedem_file_open(path, &o, err);
  if (s == TUBEDEM_OK) {
    write_frame_file(&f, &fa, format, o);
    s = tubedem_file_commit(o, err);
  }
  frame_free(&f);
  frame_arrays_free(&fa);
  return s;
}

tubedem_status tubedem_vtk_write_frame_with(const tubedem_world *w, const char *path,
                                            const tubedem_vtk_def *def, tubedem_error *err)
{
  TD_TRY(td_check_null(err, "world", w));
  TD_TRY(td_check_null(err, "path", path));
  TD_TRY(check_def(def, err));
  return write_frame(w, path, def ? def->format : TUBEDEM_VTK_ASCII, err);
}

tubedem_status tubedem_vtk_write_frame(const tubedem_world *w, const char *path, tubedem_error *err)
{
  return tubedem_vtk_write_frame_with(w, path, NULL, err);
}

/* ------------------------------------------------------------------------ */

struct tubedem_vtk_series {
  int format;   /* of the frames */
  char *pvd;    /* the collection's path */
  char *stem;   /* pvd without ".pvd" */
  const char *base; /* stem's file name, for references relative to the .pvd */
  double *times;
  size_t n, cap;
};

tubedem_status tubedem_vtk_series_open(const char *pvd_path, tubedem_vtk_series **out,
                                       tubedem_error *err)
{
  return tubedem_vtk_series_open_with(pvd_path, NULL, out, err);
}

tubedem_status tubedem_vtk_series_open_with(const char *pvd_path, const tubedem_vtk_def *def,
                                            tubedem_vtk_series **out, tubedem_error *err)
{
  TD_TRY(td_check_null(err, "pvd_path", pvd_path));
  TD_TRY(td_check_null(err, "out", out));
  TD_TRY(check_def(def, err));
  size_t n = strlen(pvd_path);
  if (n < 5 || strcmp(pvd_path + n - 4, ".pvd") != 0)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "vtk series '%s': expected a path ending in .pvd",
                             pvd_path);
  tubedem_vtk_series *s = calloc(1, sizeof *s);
  if (s) {
    s->pvd = malloc(n + 1);
    s->stem = malloc(n - 3);
  }
  if (!s || !s->pvd || !s->stem) {
    if (s) {
      free(s->pvd);
      free(s->stem);
    }
    free(s);
    return tubedem_error_set(err, TUBEDEM_E_NOMEM, "vtk series: out of memory");
  }
  s->format = def ? def->format : TUBEDEM_VTK_ASCII;
  memcpy(s->pvd, pvd_path, n + 1);
  memcpy(s->stem, pvd_path, n - 4);
  s->stem[n - 4] = 0;
  const char *slash = strrchr(s->stem, '/');
  s->base = slash ? slash + 1 : s->stem;
  *out = s;
  tubedem_error_clear(err);
  return TUBEDEM_OK;
}

static tubedem_status write_pvd(const tubedem_vtk_series *s, tubedem_error *err)
{
  tubedem_file *o;
  TD_TRY(tubedem_file_open(s->pvd, &o, err));
  tubedem_file_printf(o, "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" "
                         "byte_order=\"%s\">\n  <Collection>\n",
                      little_endian() ? "LittleEndian" : "BigEndian");
  for (size_t i = 0; i < s->n; i++)
    tubedem_file_printf(o, "    <DataSet timestep=\"%.12g\" part=\"0\" file=\"%s_%06zu.vtp\"/>\n",
                        s->times[i], s->base, i);
  put(o, "  </Collection>\n</VTKFile>\n");
  return tubedem_file_commit(o, err);
}

tubedem_status tubedem_vtk_series_write(tubedem_vtk_series *s, const tubedem_world *w,
                                        tubedem_error *err)
{
  TD_TRY(td_check_null(err, "series", s));
  TD_TRY(td_check_null(err, "world", w));
  if (s->n == s->cap) {
    size_t nc = s->cap ? 2 * s->cap : 64;
    double *t = realloc(s->times, nc * sizeof *t);
    if (!t)
      return tubedem_error_set(err, TUBEDEM_E_NOMEM, "vtk series: out of memory");
    s->times = t;
    s->cap = nc;
  }
  size_t len = strlen(s->stem) + 32;
  char *path = malloc(len);
  if (!path)
    return tubedem_error_set(err, TUBEDEM_E_NOMEM, "vtk series: out of memory");
  snprintf(path, len, "%s_%06zu.vtp", s->stem, s->n);
  tubedem_status st = write_frame(w, path, s->format, err);
  free(path);
  if (st != TUBEDEM_OK)
    return st;
  s->times[s->n++] = tubedem_world_get_time(w);
  st = write_pvd(s, err);
  if (st != TUBEDEM_OK) {
    s->n--; /* the frame stays on disk but is not listed */
    return st;
  }
  tubedem_error_clear(err);
  return TUBEDEM_OK;
}

size_t tubedem_vtk_series_get_count(const tubedem_vtk_series *s) { return s ? s->n : 0; }

void tubedem_vtk_series_close(tubedem_vtk_series *s)
{
  if (!s)
    return;
  free(s->pvd);
  free(s->stem);
  free(s->times);
  free(s);
}
