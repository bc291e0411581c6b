// The certificate of a calibration result as its CAN result frame (item 10, function 0x4A).
#pragma once

#include "psocal/calibrator.hpp"
#include "psocal/protocol/messages.hpp"

namespace psocal::firmware {

/// The certificate frame of `result`; without a usable result, a frame saying "none".
template <typename Scalar>
protocol::ResultFrame certificate_frame(const CalibrationResult<Scalar>& result) {
  protocol::ResultFrame r;
  r.item = protocol::ResultItem::kCertificate;
  if (result.status != Status::kOk) return r;
  const Certificate<Scalar>& c = result.certificate;
  r.region_sigma = static_cast<double>(c.region_sigma);
  r.relative_gap = static_cast<double>(c.relative_gap);
  std::uint8_t flags = protocol::kCertificateKnown;
  if (c.certified) flags |= protocol::kCertified;
  if (result.used_swarm) flags |= protocol::kSwarmRan;
  if (result.robust) flags |= protocol::kRobustFit;
  if (result.rejected_poses >> 16) flags |= protocol::kRejectedBeyond16;
  if (result.ambiguous()) flags |= protocol::kAmbiguous;
  r.certificate_flags = flags;
  r.rejected_poses = static_cast<std::uint16_t>(result.rejected_poses & 0xFFFFu);
  return r;
}

}  // namespace psocal::firmware
