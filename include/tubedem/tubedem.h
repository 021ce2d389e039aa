/*
 * tubedem/tubedem.h - the umbrella header: include this one.
 *
 * tubedem simulates bendable tubes (copper and PVC pipes, plant stems,
 * straw, fibres) with the discrete element model of Leblicq, Vanmaercke,
 * Ramon and Saeys, "Discrete element modelling of bendable tubes",
 * Int. J. Mech. Sci. (2015). See README.md and docs/model.md.
 */
#ifndef TUBEDEM_TUBEDEM_H
#define TUBEDEM_TUBEDEM_H

#include "tubedem/version.h"
#include "tubedem/base.h"
#include "tubedem/joint_law.h"
#include "tubedem/contact_model.h"
#include "tubedem/world.h"
#include "tubedem/host.h"
#include "tubedem/bend.h"
#include "tubedem/bulk.h"
#include "tubedem/file.h"
#include "tubedem/checkpoint.h"
#include "tubedem/vtk.h"
#include "tubedem/measurement.h"
#include "tubedem/extensions.h"
#include "tubedem/model_file.h"

#endif /* TUBEDEM_TUBEDEM_H */
