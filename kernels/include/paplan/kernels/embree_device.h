// The one Embree device of the process (issue: collision, "one Embree device per process").
//
// Created on first use (thread-safe static), released at exit. Embree errors are reported
// through the device error callback to stderr; scene-building code must also check
// rtcGetDeviceError after each build. Build scenes outside any cancellable TBB context: Embree
// uses TBB internally, and a cancelled group would abandon the build half-way.
#pragma once

#include <embree3/rtcore.h>

namespace paplan::kernels {

RTCDevice SharedEmbreeDevice();

}  // namespace paplan::kernels
