// Umbrella header of dsp::core.
#pragma once

#include "dsp/cost_model.hpp"
#include "dsp/geometry.hpp"
#include "dsp/grid.hpp"
#include "dsp/planner.hpp"
#include "dsp/smooth.hpp"
#include "dsp/status.hpp"
