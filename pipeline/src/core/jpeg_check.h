// Internal to pipeline/src/core: the JPEG integrity check of probeImage.
#pragma once

#include <string>

#include "headbooth/result.h"

namespace headbooth::pipeline::core::detail {

/// Decodes the JPEG at `path` (at 1/8 scale, discarding the pixels) and refuses it when libjpeg
/// reports corrupt data on the way. Errors: CorruptImage (damaged data, or undecodable, with the
/// decoder's message), Unreadable.
Result<void> checkJpegData(const std::string& path);

}  // namespace headbooth::pipeline::core::detail
