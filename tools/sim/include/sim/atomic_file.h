// Output files that are never torn: a run killed at any moment (SIGKILL, a full disk, a
// cluster's pre-emption) leaves either the previous complete file or the new complete one.
#pragma once

#include <string>

#include "paplan/core/status.h"

namespace paplan::sim {

// Writes `content` to a temporary file beside `path` (same directory, so the rename stays on
// one file system), flushes it to disk, then renames it over `path` (atomic on POSIX). On
// failure the temporary file is removed, `path` is untouched, and the error names the path.
core::Status WriteFileAtomic(const std::string& path, const std::string& content);

}  // namespace paplan::sim
