#pragma once
// Internal: constructors of the concrete surfaces (surface.cpp picks one by name).

#include <memory>

#include "headbooth/display/surface.h"

namespace headbooth::display::detail {

Result<std::unique_ptr<Surface>> createHeadlessSurface(const SurfaceOptions& options);
/// Defined in kms_surface.cpp when built with HEADBOOTH_WITH_KMS.
Result<std::unique_ptr<Surface>> createKmsSurface(const SurfaceOptions& options);

}  // namespace headbooth::display::detail
