/*
 * The candidate causes and their forward selection: which candidate the
 * data can show at all, each fitted on top of the current model, the one
 * that lowers the BIC most and predicts held-out tests better named, round
 * after round while the residuals stay systematic.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "diag.h"

const char *diag_skip_reason(const diag *d, int e)
{
  const fit_data *fd = d->fd;
  switch (e) {
  case TUBEDEM_EXT_VISCOELASTIC:
    return diag_n_rates(fd) < 2 ? "needs tests at two or more rates: at one rate it is kb" : NULL;
  case TUBEDEM_EXT_PLASTIC_HINGE:
    return diag_any_unload(fd) ? NULL : "needs unloading: a permanent set shows only there";
  case TUBEDEM_EXT_SUPPORT_FRICTION:
    return "unidentifiable with the contact law's friction: Werner-Haff friction is viscous at "
           "a bending test's slip speeds (mu = 0 and 0.4 change the peak by less than 0.01%); "
           "it needs a static friction law";
  case TUBEDEM_EXT_FRACTURE:
    for (size_t i = 0; i < fd->n_tests; i++)
      if (d->feat[i].drop)
        return NULL;
    return "no test shows a sudden force drop while loading";
  case TUBEDEM_EXT_SPECIMEN_VARIABILITY:
    return diag_replicates(fd) >= 2 ? NULL
                                    : "needs replicates: two or more tests at one span and rate";
  default: return NULL;
  }
}

static int any_systematic(const diag *d, const diag_fit *f, phase_stat (*ps)[PH_COUNT])
{
  const fit_data *fd = d->fd;
  int *ph = cli_malloc(fd->n_total * sizeof *ph), any = 0;
  for (size_t i = 0, off = 0; i < fd->n_tests; off += fd->tests[i].t->n, i++) {
    diag_phases_of(fd, i, ph + off);
    diag_phase_stats(fd, f->resid + off, ph + off, fd->tests[i].t->n, ps[i]);
    for (int p = 0; p < PH_COUNT; p++)
      any |= ps[i][p].systematic;
  }
  free(ph);
  return any;
}

void diag_outcome_free(const diag *d, diag_outcome *o)
{
  (void)d;
  diag_fit_free(&o->baseline);
  diag_fit_free(&o->final);
  free(o->pb);
  free(o->pf);
  memset(o, 0, sizeof *o);
}

int diag_run(diag *d, unsigned allowed, int max_causes, diag_outcome *out)
{
  fit_data *fd = d->fd;
  const size_t nt = fd->n_tests;
  memset(out, 0, sizeof *out);
  out->pb = cli_calloc(nt, sizeof *out->pb);
  out->pf = cli_calloc(nt, sizeof *out->pf);
  diag_fit_init(d, &out->baseline);
  diag_fit_init(d, &out->final);
  for (int e = 0; e < TUBEDEM_EXT_COUNT; e++) {
    out->cand[e].ext = e;
    out->cand[e].skipped =
        (allowed & (1u << e)) ? diag_skip_reason(d, e) : "not asked for (--only)";
    out->cand[e].dbic = out->cand[e].rmse = out->cand[e].heldout_rmse = out->cand[e].z = NAN;
  }
  if (diag_baseline(d, &out->baseline))
    return -1;
  int systematic = any_systematic(d, &out->baseline, out->pb);
  if (systematic)
    diag_heldout(d, &out->baseline, "baseline");
  diag_fit_copy(d, &out->final, &out->baseline);
  diag_fit cur, trial[TUBEDEM_EXT_COUNT];
  diag_fit_init(d, &cur);
  diag_fit_copy(d, &cur, &out->baseline);
  for (int e = 0; e < TUBEDEM_EXT_COUNT; e++)
    diag_fit_init(d, &trial[e]);
  for (int round = 1; round <= max_causes && systematic; round++) {
    out->rounds = round;
    /* screening: each candidate on top of the current model with a third
     * of the budget and half the Levenberg-Marquardt steps; the three that lower
     * the BIC most get the rest */
    const int full = d->ext_evals, full_lm = d->lm_iters;
    d->ext_evals = full / 3 > 12 ? full / 3 : 12;
    d->lm_iters = full_lm / 2 > 1 ? full_lm / 2 : 1;
    int tried[TUBEDEM_EXT_COUNT], nt_ = 0;
    for (int e = 0; e < TUBEDEM_EXT_COUNT; e++) {
      diag_candidate *c = &out->cand[e];
      if (c->skipped || (out->named & (1u << e)))
        continue;
      /* a candidate that did not lower the BIC at all on top of a model
       * that lacked one cause will not on top of the model that has it:
       * after the first round only those that helped somewhat are tried
       * again (a third of the work of a later round on the real files) */
      if (round > 1 && !(c->dbic < 0))
        continue;
      /* a fracture is a drop the model does not make; where its own
       * buckle snaps through at every drop the data show, a fracture could
       * only rescale what follows, and stood in for a plastic hinge's lower
       * post-buckling force on synthetic files */
      if (e == TUBEDEM_EXT_FRACTURE && cur.resid && diag_drops_modelled(fd, d->feat, cur.resid)) {
        c->skipped = "the model's own buckle snaps through at every force drop the data show: a "
                     "fracture would only rescale what follows";
        continue;
      }
      cli_progress("tubedem diagnose: round %d, candidate %s\n", round, tubedem_extension_name(e));
      int var = e == TUBEDEM_EXT_SPECIMEN_VARIABILITY;
      if (diag_fit_form(d, &cur, var ? 0 : 1u << e, var, &trial[e], tubedem_extension_name(e)))
        trial[e].bic = INFINITY;
      c->round = round;
      c->dbic = trial[e].bic - cur.bic;
      c->rmse = sqrt(trial[e].rss / (double)fd->n_total);
      c->passed = 0;
      tried[nt_++] = e;
    }
    d->ext_evals = full;
    d->lm_iters = full_lm;
    for (int a = 1; a < nt_; a++)
      for (int b = a; b > 0 && out->cand[tried[b]].dbic < out->cand[tried[b - 1]].dbic; b--) {
        int t = tried[b];
        tried[b] = tried[b - 1];
        tried[b - 1] = t;
      }
    int best = -1;
    for (int q = 0; q < nt_ && q < 3; q++) {
      int e = tried[q];
      diag_candidate *c = &out->cand[e];
      if (!(c->dbic < 0))
        break;
      cli_progress("tubedem diagnose: round %d, refining %s\n", round, tubedem_extension_name(e));
      diag_fit refined;
      diag_fit_init(d, &refined);
      int var = e == TUBEDEM_EXT_SPECIMEN_VARIABILITY;
      if (diag_fit_form(d, &trial[e], 0, var, &refined, tubedem_extension_name(e)) == 0 &&
          refined.bic < trial[e].bic)
        diag_fit_copy(d, &trial[e], &refined);
      diag_fit_free(&refined);
      c->dbic = trial[e].bic - cur.bic;
      c->rmse = sqrt(trial[e].rss / (double)fd->n_total);
      if (!(c->dbic < -10))
        continue;
      /* a candidate must predict what it was not fitted to better than the
       * current model does, beyond chance; with no groups to hold out (one
       * test) or per-test factors (a held-out specimen's own are unknown)
       * the BIC alone decides */
      int ok = 1;
      if (d->n_groups >= 2 && !var && cur.heldout) {
        diag_heldout(d, &trial[e], tubedem_extension_name(e));
        c->heldout_rmse = trial[e].heldout_rmse;
        ok = diag_heldout_better(d, &cur, &trial[e], &c->z);
      }
      /* a candidate whose own parameter ends on a far bound of its range
       * is not named: it stands in for another effect (seating at its 100
       * N took up what an unconverged hinge left; on real data seating at
       * its bound took a toe that was not one) */
      c->stand_in = e != TUBEDEM_EXT_SPECIMEN_VARIABILITY && diag_stands_in(&trial[e].model, e);
      if (c->stand_in)
        ok = 0;
      c->passed = ok;
      c->model = trial[e].model;
      if (ok && (best < 0 || trial[e].bic < trial[best].bic))
        best = e;
    }
    if (best < 0)
      break;
    out->cand[best].named = 1;
    out->named |= 1u << best;
    out->order[out->n_named++] = best;
    diag_fit_copy(d, &cur, &trial[best]);
    phase_stat(*tmp)[PH_COUNT] = cli_calloc(nt, sizeof *tmp);
    systematic = any_systematic(d, &cur, tmp);
    free(tmp);
    if (systematic && round < max_causes && d->n_groups >= 2 && !cur.variability && !cur.heldout)
      diag_heldout(d, &cur, "current");
  }
  diag_fit_copy(d, &out->final, &cur);
  out->unexplained = any_systematic(d, &out->final, out->pf);
  diag_fit_free(&cur);
  for (int e = 0; e < TUBEDEM_EXT_COUNT; e++)
    diag_fit_free(&trial[e]);
  return 0;
}
