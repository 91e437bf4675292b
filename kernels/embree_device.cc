#include "paplan/kernels/embree_device.h"

#include <cstdio>
#include <cstdlib>

namespace paplan::kernels {

namespace {

void OnEmbreeError(void*, RTCError code, const char* message) {
  std::fprintf(stderr, "paplan: embree error %d: %s\n", static_cast<int>(code), message ? message : "");
}

struct DeviceHolder {
  DeviceHolder() : device(rtcNewDevice(nullptr)) {
    if (device == nullptr) {
      std::fprintf(stderr, "paplan: cannot create the Embree device (error %d)\n",
                   static_cast<int>(rtcGetDeviceError(nullptr)));
      std::abort();
    }
    rtcSetDeviceErrorFunction(device, OnEmbreeError, nullptr);
  }
  ~DeviceHolder() { rtcReleaseDevice(device); }
  RTCDevice device;
};

}  // namespace

RTCDevice SharedEmbreeDevice() {
  static DeviceHolder holder;
  return holder.device;
}

}  // namespace paplan::kernels
