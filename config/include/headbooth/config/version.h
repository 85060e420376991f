#pragma once

namespace headbooth {

/// Semantic version of the project, e.g. "0.1.0".
const char* versionString();
/// Short git revision the binary was built from ("unknown" outside a checkout; "-dirty" suffix
/// when the tree had uncommitted changes).
const char* gitRevision();

}  // namespace headbooth
