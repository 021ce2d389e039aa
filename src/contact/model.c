/*
 * Contact model objects (a law type bound to a validated copy of its
 * parameters) and the contact kernel every stepping loop calls. Built the
 * same way as the joint-law objects of core/joint.c, so that a writer of a
 * contact law meets one plug-in discipline, not two.
 */
#include <string.h>

#include "core/alloc.h"
#include "core/check.h"
#include "core/mathx.h"
#include "tubedem/contact_model.h"

struct tubedem_contact_model {
  const tubedem_contact_law_type *type;
  tubedem_allocator alloc;
  void *params; /* params_size bytes, 64-byte aligned; NULL when params_size is 0 */
};

tubedem_status tubedem_contact_params_init(tubedem_contact_params *params, size_t struct_size)
{
  if (!params || struct_size < sizeof *params)
    return TUBEDEM_E_INVALID;
  tubedem_contact_params p;
  memset(&p, 0, sizeof p);
  p.struct_size = sizeof p;
  p.k_n = 1e7;
  p.youngs_modulus = 1e9;
  p.damping_ratio = 0.3;
  p.friction = 0.4;
  p.gamma_t = 200.0;
  p.denting = 1;
  memcpy(params, &p, sizeof p);
  return TUBEDEM_OK;
}

tubedem_status tubedem_contact_model_create(const tubedem_contact_law_type *type,
                                            const void *params, const tubedem_allocator *alloc,
                                            tubedem_contact_model **out, tubedem_error *err)
{
  TD_TRY(td_check_null(err, "type", type));
  TD_TRY(td_check_null(err, "out", out));
  /* Read nothing past struct_size before knowing the table is as long as
   * ours: an older or foreign table is refused, not misread. */
  if (type->struct_size < sizeof(tubedem_contact_law_type) ||
      type->abi_version != TUBEDEM_CONTACT_LAW_ABI)
    return tubedem_error_set(err, TUBEDEM_E_ABI,
                             "contact law type: struct_size = %zu, abi_version = %u: expected "
                             "struct_size >= %zu and abi_version = %u",
                             type->struct_size, (unsigned)type->abi_version,
                             sizeof(tubedem_contact_law_type), (unsigned)TUBEDEM_CONTACT_LAW_ABI);
  if (!type->name || !type->check || !type->evaluate || !type->stiffness_bound)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "contact law type '%s': name, check, evaluate and stiffness_bound "
                             "are required",
                             type->name ? type->name : "(no name)");
  if (type->params_size > 0)
    TD_TRY(td_check_null(err, "params", params));
  tubedem_status s = type->check(params, err);
  if (s != TUBEDEM_OK)
    return s;

  tubedem_allocator a;
  tubedem_i_alloc_init(&a, alloc);
  tubedem_contact_model *model = tubedem_i_alloc(&a, sizeof *model);
  if (!model)
    return tubedem_error_set(err, TUBEDEM_E_NOMEM, "contact model: out of memory");
  model->type = type;
  model->alloc = a;
  if (type->params_size > 0) {
    model->params = tubedem_i_alloc(&a, type->params_size);
    if (!model->params) {
      tubedem_i_free(&a, model, sizeof *model);
      return tubedem_error_set(err, TUBEDEM_E_NOMEM,
                               "contact model parameters (%zu bytes): out of memory",
                               type->params_size);
    }
    memcpy(model->params, params, type->params_size);
  }
  *out = model;
  tubedem_error_clear(err);
  return TUBEDEM_OK;
}

void tubedem_contact_model_destroy(tubedem_contact_model *model)
{
  if (!model)
    return;
  if (model->type->destroy && model->params)
    model->type->destroy(model->params);
  /* Copy the allocator out first: it lives inside the block being freed. */
  tubedem_allocator a = model->alloc;
  tubedem_i_free(&a, model->params, model->type->params_size);
  tubedem_i_free(&a, model, sizeof *model);
}

const tubedem_contact_law_type *tubedem_contact_model_get_type(const tubedem_contact_model *model)
{
  return model ? model->type : NULL;
}

const void *tubedem_contact_model_get_params(const tubedem_contact_model *model)
{
  return model ? model->params : NULL;
}

static int output_finite(const tubedem_contact_output *o)
{
  return v3_finite(o->force) && isfinite(o->normal_force) && isfinite(o->tangential_force) &&
         isfinite(o->dent) && isfinite(o->energy);
}

tubedem_status tubedem_contact_evaluate(const tubedem_contact_model *model, size_t count,
                                        const tubedem_contact_input *in,
                                        tubedem_contact_output *out)
{
  if (!model || (count > 0 && (!in || !out)))
    return TUBEDEM_E_INVALID;
  if (count == 0)
    return TUBEDEM_OK;
  /* Laws add into a zeroed output, so that a law that has nothing to say
   * about a field (a frictionless law, say) leaves it at a defined 0. */
  if (count == 1) {
    /* the world's usual call: stores, not a call to memset */
    static const tubedem_contact_output zero = {{0.0, 0.0, 0.0}, 0.0, 0.0, 0.0, 0.0, 0};
    out[0] = zero;
  } else {
    memset(out, 0, count * sizeof out[0]);
  }
  model->type->evaluate(model->params, count, in, out);
  int finite = 1;
  for (size_t i = 0; i < count; i++)
    finite &= output_finite(&out[i]);
  return finite ? TUBEDEM_OK : TUBEDEM_E_NUMERIC;
}

tubedem_status tubedem_contact_stiffness_bound(const tubedem_contact_model *model,
                                               const tubedem_contact_input *in, double *k,
                                               double *c)
{
  if (!model || !in || !k || !c)
    return TUBEDEM_E_INVALID;
  model->type->stiffness_bound(model->params, in, k, c);
  return (isfinite(*k) && isfinite(*c)) ? TUBEDEM_OK : TUBEDEM_E_NUMERIC;
}

const tubedem_contact_law_type *tubedem_contact_law_type_find(const char *name)
{
  if (!name)
    return NULL;
  const tubedem_contact_law_type *types[] = {tubedem_contact_law_type_linear(),
                                             tubedem_contact_law_type_hertz()};
  for (size_t i = 0; i < sizeof types / sizeof types[0]; i++)
    if (strcmp(types[i]->name, name) == 0)
      return types[i];
  return NULL;
}
