/*
 * VTK XML PolyData output (vtk.h), written by hand: a frame is small enough
 * in ASCII, and ParaView reads it without any VTK library on our side.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/check.h"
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

#define G "%.12g"

static void write_scalars(FILE *o, const char *name, const double *tube_vals, size_t nt, size_t nc)
{
  fprintf(o, "        <DataArray type=\"Float64\" Name=\"%s\" format=\"ascii\">\n", name);
  for (size_t i = 0; i < nt; i++)
    fprintf(o, G "\n", tube_vals[i]);
  for (size_t i = 0; i < nc; i++)
    fputs("0\n", o);
  fputs("        </DataArray>\n", o);
}

/* A contact's body in the body_a / body_b arrays: a segment's index, or
 * -1 - the slot of an element (vtk.h). */
static long vtk_body(const tubedem_body_ref *r)
{
  return r->kind == TUBEDEM_BODY_ELEMENT ? -1 - (long)r->index : (long)r->index;
}
static int write_frame_file(const frame *f, FILE *o)
{
  const size_t np = f->n_tube_pts + f->n_contacts;
  fputs("<?xml version=\"1.0\"?>\n"
        "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" "
        "header_type=\"UInt64\">\n  <PolyData>\n",
        o);
  fprintf(o,
          "    <Piece NumberOfPoints=\"%zu\" NumberOfVerts=\"%zu\" NumberOfLines=\"%zu\" "
          "NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n",
          np, f->n_contacts, f->n_tubes);
  fputs("      <Points>\n        <DataArray type=\"Float64\" NumberOfComponents=\"3\" "
        "format=\"ascii\">\n",
        o);
  for (size_t i = 0; i < f->n_tube_pts; i++)
    fprintf(o, G " " G " " G "\n", f->pts[3 * i], f->pts[3 * i + 1], f->pts[3 * i + 2]);
  for (size_t i = 0; i < f->n_contacts; i++) {
    const double *p = f->contacts[i].point;
    fprintf(o, G " " G " " G "\n", p[0], p[1], p[2]);
  }
  fputs("        </DataArray>\n      </Points>\n", o);

  fputs("      <PointData Scalars=\"radius\" Vectors=\"force\">\n", o);
  write_scalars(o, "radius", f->radius, f->n_tube_pts, f->n_contacts);
  write_scalars(o, "xi", f->xi, f->n_tube_pts, f->n_contacts);
  write_scalars(o, "delta", f->delta, f->n_tube_pts, f->n_contacts);
  fputs("        <DataArray type=\"Float64\" Name=\"force\" NumberOfComponents=\"3\" "
        "format=\"ascii\">\n",
        o);
  for (size_t i = 0; i < f->n_tube_pts; i++)
    fputs("0 0 0\n", o);
  for (size_t i = 0; i < f->n_contacts; i++) {
    const double *q = f->contacts[i].force;
    fprintf(o, G " " G " " G "\n", q[0], q[1], q[2]);
  }
  fputs("        </DataArray>\n      </PointData>\n", o);

  /* cell data: vertices first, then lines */
  fputs("      <CellData>\n        <DataArray type=\"Int64\" Name=\"tube\" format=\"ascii\">\n", o);
  for (size_t i = 0; i < f->n_contacts; i++)
    fputs("-1\n", o);
  for (size_t i = 0; i < f->n_tubes; i++)
    fprintf(o, "%zu\n", i);
  fputs("        </DataArray>\n        <DataArray type=\"Int64\" Name=\"body_a\" format=\"ascii\">\n",
        o);
  for (size_t i = 0; i < f->n_contacts; i++)
    fprintf(o, "%ld\n", vtk_body(&f->contacts[i].a));
  for (size_t i = 0; i < f->n_tubes; i++)
    fputs("-1\n", o);
  fputs("        </DataArray>\n        <DataArray type=\"Int64\" Name=\"body_b\" format=\"ascii\">\n",
        o);
  for (size_t i = 0; i < f->n_contacts; i++)
    fprintf(o, "%ld\n", vtk_body(&f->contacts[i].b));
  for (size_t i = 0; i < f->n_tubes; i++)
    fputs("-1\n", o);
  fputs("        </DataArray>\n      </CellData>\n", o);

  fputs("      <Verts>\n        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n",
        o);
  for (size_t i = 0; i < f->n_contacts; i++)
    fprintf(o, "%zu\n", f->n_tube_pts + i);
  fputs("        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n",
        o);
  for (size_t i = 0; i < f->n_contacts; i++)
    fprintf(o, "%zu\n", i + 1);
  fputs("        </DataArray>\n      </Verts>\n", o);

  fputs("      <Lines>\n        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n",
        o);
  for (size_t t = 0; t < f->n_tubes; t++) {
    for (size_t p = f->first[t]; p < f->first[t + 1]; p++)
      fprintf(o, "%zu ", p);
    fputc('\n', o);
  }
  fputs("        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n",
        o);
  for (size_t t = 0; t < f->n_tubes; t++)
    fprintf(o, "%zu\n", f->first[t + 1]);
  fputs("        </DataArray>\n      </Lines>\n    </Piece>\n  </PolyData>\n</VTKFile>\n", o);
  return ferror(o) == 0;
}

tubedem_status tubedem_vtk_write_frame(const tubedem_world *w, const char *path, tubedem_error *err)
{
  TD_TRY(td_check_null(err, "world", w));
  TD_TRY(td_check_null(err, "path", path));
  frame f;
  tubedem_status s = frame_gather(w, &f);
  if (s != TUBEDEM_OK) {
    frame_free(&f);
    return tubedem_error_set(err, s, "vtk '%s': reading the world: %s", path,
                             tubedem_status_string(s));
  }
  FILE *o = fopen(path, "w");
  if (!o) {
    frame_free(&f);
    return tubedem_error_set(err, TUBEDEM_E_IO, "vtk '%s': cannot create", path);
  }
  int ok = write_frame_file(&f, o);
  ok &= fclose(o) == 0;
  frame_free(&f);
  if (!ok) {
    remove(path);
    return tubedem_error_set(err, TUBEDEM_E_IO, "vtk '%s': write failed", path);
  }
  tubedem_error_clear(err);
  return TUBEDEM_OK;
}

/* ------------------------------------------------------------------------ */

struct tubedem_vtk_series {
  char *pvd;    /* the collection's path */
  char *stem;   /* pvd without ".pvd" */
  const char *base; /* stem's file name, for references relative to the .pvd */
  double *times;
  size_t n, cap;
};

tubedem_status tubedem_vtk_series_open(const char *pvd_path, tubedem_vtk_series **out,
                                       tubedem_error *err)
{
  TD_TRY(td_check_null(err, "pvd_path", pvd_path));
  TD_TRY(td_check_null(err, "out", out));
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
  FILE *o = fopen(s->pvd, "w");
  if (!o)
    return tubedem_error_set(err, TUBEDEM_E_IO, "vtk series '%s': cannot create", s->pvd);
  fputs("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" "
        "byte_order=\"LittleEndian\">\n  <Collection>\n",
        o);
  for (size_t i = 0; i < s->n; i++)
    fprintf(o, "    <DataSet timestep=\"%.12g\" part=\"0\" file=\"%s_%06zu.vtp\"/>\n", s->times[i],
            s->base, i);
  fputs("  </Collection>\n</VTKFile>\n", o);
  int ok = ferror(o) == 0;
  ok &= fclose(o) == 0;
  if (!ok)
    return tubedem_error_set(err, TUBEDEM_E_IO, "vtk series '%s': write failed", s->pvd);
  return TUBEDEM_OK;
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
  tubedem_status st = tubedem_vtk_write_frame(w, path, err);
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
