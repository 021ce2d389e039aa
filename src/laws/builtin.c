/*
 * The built-in joint laws as a set: looked up by name, and the creation of
 * law objects (joint_law.h's tubedem_joint_law_create), which registers a
 * built-in law's fused kernel with each object made of it. Every other
 * law is made without one and runs the generic path of joint/joint.c.
 */
#include <string.h>

#include "joint/joint_internal.h"
#include "laws/section.h"

static const td_section_law *const builtin[] = {&tubedem_i_law_linear, &tubedem_i_law_ovalisation,
                                                &tubedem_i_law_buckling, &tubedem_i_law_combined};
enum { TD_N_BUILTIN = sizeof builtin / sizeof builtin[0] };

const tubedem_joint_law_type *tubedem_joint_law_type_find(const char *name)
{
  if (!name)
    return NULL;
  for (size_t i = 0; i < TD_N_BUILTIN; i++)
    if (strcmp(builtin[i]->type.name, name) == 0)
      return &builtin[i]->type;
  return NULL;
}

tubedem_status tubedem_joint_law_create(const tubedem_joint_law_type *type, const void *params,
                                        const tubedem_allocator *alloc, tubedem_joint_law **out,
                                        tubedem_error *err)
{
  const td_joint_law_impl *impl = NULL;
  for (size_t i = 0; i < TD_N_BUILTIN && type; i++)
    if (type == &builtin[i]->type)
      impl = &builtin[i]->impl;
  return tubedem_i_joint_law_create(type, impl, params, alloc, out, err);
}
