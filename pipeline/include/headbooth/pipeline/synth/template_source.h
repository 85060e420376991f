#pragma once
// Builds the generator's TemplateSource from the built-in generic head template
// (pipeline/model), so synth depends on the template module in this one place.

#include "headbooth/pipeline/synth/person.h"
#include "headbooth/result.h"

namespace headbooth::pipeline::synth {

/// The built-in template (model::HeadTemplate) as a TemplateSource. Errors name the missing
/// annotation (a landmark the generator needs, a feature weight of the wrong size).
Result<TemplateSource> builtinTemplateSource();

}  // namespace headbooth::pipeline::synth
