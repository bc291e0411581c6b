// The one conversion between a HAL link's CAN frame and the codec's frame, for everything
// that puts protocol frames on a hal::CanLink (the firmware, the Linux tools, the simulator).
#pragma once

#include "psocal/hal/can_link.hpp"
#include "psocal/protocol/codec.hpp"

namespace psocal::protocol {

/// The codec's view of a link frame (a length above 8 is cut to 8; the timestamp is dropped).
inline Frame to_protocol(const hal::CanFrame& frame) {
  Frame out;
  out.id = frame.id;
  out.length = frame.length > 8 ? 8 : frame.length;
  for (int i = 0; i < 8; ++i) out.data[i] = frame.data[i];
  return out;
}

/// The link's view of a codec frame (no timestamp).
inline hal::CanFrame to_hal(const Frame& frame) {
  hal::CanFrame out;
  out.id = frame.id;
  out.length = frame.length;
  for (int i = 0; i < 8; ++i) out.data[i] = frame.data[i];
  return out;
}

}  // namespace psocal::protocol
