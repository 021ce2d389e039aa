/*
 * vtk_frame: write VTK output (vtk.h) of a small scene, and print what the
 * files must contain, for tests/test_vtk.py to compare against.
 *
 *   vtk_frame [DIR]      (default: the current directory)
 *
 * Scene: two tubes crossing on a floor, the upper one thrown down onto the
 * lower and bent past buckling, so that the frame has tube-tube and floor
 * contacts and joints with xi and delta (the frames are taken in the first
 * steps, while both tubes are still pressed together and onto the floor). Writes DIR/frame.vtp (one frame)
 * and DIR/series.pvd with two frames in ASCII, the same frame as appended
 * raw binary (frame_raw.vtp) and base64 (frame_b64.vtp), and the series
 * again in raw binary (series_raw.pvd), and prints one JSON object on stdout:
 * the tubes' radii, point coordinates, xi and delta per joint, and the
 * contacts' points and forces, as the library reports them.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <tubedem/tubedem.h>

static int fail(const char *what, const char *msg)
{
  fprintf(stderr, "vtk_frame: %s: %s\n", what, msg);
  return 1;
}

int main(int argc, char **argv)
{
  const char *dir = argc > 1 ? argv[1] : ".";
  tubedem_error err;
  tubedem_bending_params bp;
  tubedem_bending_params_init(&bp, sizeof bp);
  tubedem_joint_law *law = NULL;
  if (tubedem_joint_law_create(tubedem_joint_law_type_combined(), &bp, NULL, &law, &err))
    return fail("law", err.message);
  tubedem_contact_params cp;
  tubedem_contact_params_init(&cp, sizeof cp);
  cp.k_n = 1e6;
  cp.gamma_t = 0.5;
  tubedem_contact_model *cm = NULL;
  if (tubedem_contact_model_create(tubedem_contact_law_type_linear(), &cp, NULL, &cm, &err))
    return fail("contact model", err.message);
  tubedem_world_def wd;
  tubedem_world_def_init(&wd, sizeof wd);
  wd.tube_contact = cm;
  tubedem_world *w = NULL;
  if (tubedem_world_create(&wd, &w, &err))
    return fail("world", err.message);
  tubedem_element_def ed;
  tubedem_element_def_init(&ed, sizeof ed);
  ed.contact = cm;
  tubedem_world_add_element(w, &ed, NULL);
  tubedem_tube_id ids[2];
  for (int k = 0; k < 2; k++) {
    tubedem_tube_def td;
    tubedem_tube_def_init(&td, sizeof td);
    td.outer_diameter = k ? 0.006 : 0.010;
    td.wall = 0.1 * td.outer_diameter;
    td.length = 0.2;
    td.youngs_modulus = 1e9;
    td.poisson = 0.3;
    td.density = 1000;
    td.law = law;
    td.flags = TUBEDEM_TUBE_KB_FROM_EI | TUBEDEM_TUBE_CB_FROM_RATIO;
    td.damping_ratio = 0.1;
    td.axis[0] = k ? 0 : 1;
    td.axis[1] = k ? 1 : 0;
    td.origin[0] = k ? 0.1 : 0.0;
    td.origin[1] = k ? 0.0 : 0.1;
    td.origin[2] = k ? 0.0129 : 0.00499; /* touching the floor, and the lower tube */
    td.velocity[2] = k ? -0.2 : 0.0;
    if (tubedem_world_add_tube(w, &td, &ids[k]))
      return fail("tube", tubedem_world_last_error(w));
  }
  /* bend the upper tube (along y) about x, segment i by a_i, end to end,
   * past the buckling threshold (theta = 1.7 deg > theta_b = 1.21 deg) */
  {
    tubedem_body_state s[7];
    tubedem_tube_info info;
    tubedem_tube_get_info(w, ids[1], &info);
    tubedem_tube_get_segments(w, ids[1], s, 7);
    const double S = info.segment_length;
    double end[3] = {s[0].pos[0], s[0].pos[1] - 0.5 * S, s[0].pos[2]};
    for (int i = 0; i < 7; i++) {
      double a = 0.06 * (i - 3);
      double q[4] = {cos(0.5 * a), sin(0.5 * a), 0, 0}, r0[4];
      const double *p = s[i].rot;
      /* r0 = q * p (turn about world x) */
      r0[0] = q[0] * p[0] - q[1] * p[1] - q[2] * p[2] - q[3] * p[3];
      r0[1] = q[0] * p[1] + q[1] * p[0] + q[2] * p[3] - q[3] * p[2];
      r0[2] = q[0] * p[2] - q[1] * p[3] + q[2] * p[0] + q[3] * p[1];
      r0[3] = q[0] * p[3] + q[1] * p[2] - q[2] * p[1] + q[3] * p[0];
      memcpy(s[i].rot, r0, sizeof r0);
      double d[3] = {0, cos(a), sin(a)};
      for (int c = 0; c < 3; c++) {
        s[i].pos[c] = end[c] + 0.5 * S * d[c];
        end[c] = s[i].pos[c] + 0.5 * S * d[c];
      }
    }
    /* lower the whole tube so that its middle segment just touches */
    double lift = s[3].pos[2] - 0.0129;
    for (int i = 0; i < 7; i++)
      s[i].pos[2] -= lift;
    tubedem_tube_set_segments(w, ids[1], s, 7);
  }
  double crit;
  tubedem_world_get_critical_dt(w, &crit);
  tubedem_world_set_dt(w, 0.8 * crit);
  char path[1024];
  snprintf(path, sizeof path, "%s/series.pvd", dir);
  tubedem_vtk_series *series = NULL, *raw_series = NULL;
  if (tubedem_vtk_series_open(path, &series, &err))
    return fail("series", err.message);
  tubedem_vtk_def vd;
  tubedem_vtk_def_init(&vd, sizeof vd);
  vd.format = TUBEDEM_VTK_BINARY;
  snprintf(path, sizeof path, "%s/series_raw.pvd", dir);
  if (tubedem_vtk_series_open_with(path, &vd, &raw_series, &err))
    return fail("raw series", err.message);
  if (tubedem_world_step(w, 5) || tubedem_vtk_series_write(series, w, &err) ||
      tubedem_vtk_series_write(raw_series, w, &err))
    return fail("first frame", err.message);
  if (tubedem_world_step(w, 10))
    return fail("step", tubedem_world_last_error(w));
  if (tubedem_vtk_series_write(series, w, &err) || tubedem_vtk_series_write(raw_series, w, &err))
    return fail("second frame", err.message);
  tubedem_vtk_series_close(series);
  tubedem_vtk_series_close(raw_series);
  snprintf(path, sizeof path, "%s/frame.vtp", dir);
  if (tubedem_vtk_write_frame(w, path, &err))
    return fail("frame", err.message);
  snprintf(path, sizeof path, "%s/frame_raw.vtp", dir);
  if (tubedem_vtk_write_frame_with(w, path, &vd, &err))
    return fail("raw frame", err.message);
  vd.format = TUBEDEM_VTK_BASE64;
  snprintf(path, sizeof path, "%s/frame_b64.vtp", dir);
  if (tubedem_vtk_write_frame_with(w, path, &vd, &err))
    return fail("base64 frame", err.message);

  /* what the frame must hold */
  printf("{\"time\": %.17g, \"tubes\": [", tubedem_world_get_time(w));
  for (int k = 0; k < 2; k++) {
    tubedem_tube_info info;
    tubedem_tube_get_info(w, ids[k], &info);
    tubedem_body_state s[7];
    tubedem_joint_output jo[6];
    tubedem_tube_get_segments(w, ids[k], s, 7);
    tubedem_tube_get_joints(w, ids[k], jo, 6);
    double p0[3], p1[3];
    tubedem_body_segment_ends(&s[0], 0.5 * info.segment_length, p0, p1);
    double q0[3], q1[3];
    tubedem_body_segment_ends(&s[6], 0.5 * info.segment_length, q0, q1);
    printf("%s{\"radius\": %.17g, \"n_segments\": %d, \"first\": [%.17g, %.17g, %.17g], "
           "\"last\": [%.17g, %.17g, %.17g], \"xi\": [",
           k ? ", " : "", info.outer_radius, info.n_segments, p0[0], p0[1], p0[2], q1[0], q1[1],
           q1[2]);
    for (int j = 0; j < 6; j++)
      printf("%s%.17g", j ? ", " : "", jo[j].xi);
    printf("], \"delta\": [");
    for (int j = 0; j < 6; j++)
      printf("%s%.17g", j ? ", " : "", jo[j].delta);
    printf("]}");
  }
  size_t nc = tubedem_world_get_contact_count(w);
  tubedem_contact_record *rec = malloc((nc ? nc : 1) * sizeof *rec);
  tubedem_world_get_contacts(w, rec, nc);
  printf("], \"contacts\": [");
  /* "a", "b": the bodies as the frame's body_a, body_b arrays give them
   * (vtk.h): a segment's index, or -1 - an element's slot */
  for (size_t c = 0; c < nc; c++) {
    long a = rec[c].a.kind == TUBEDEM_BODY_ELEMENT ? -1 - (long)rec[c].a.index : (long)rec[c].a.index;
    printf("%s{\"a\": %ld, \"b\": %ld, \"point\": [%.17g, %.17g, %.17g], \"force\": [%.17g, %.17g, "
           "%.17g]}",
           c ? ", " : "", a, (long)rec[c].b.index, rec[c].point[0], rec[c].point[1], rec[c].point[2],
           rec[c].force[0], rec[c].force[1], rec[c].force[2]);
  }
  printf("]}\n");
  free(rec);
  tubedem_world_destroy(w);
  tubedem_contact_model_destroy(cm);
  tubedem_joint_law_destroy(law);
  return 0;
}
