// The seed paper's Table 2 sensor in the twelve schedule poses, noise free: mean counts
// N_j = Ka u_j + Da (pulses per second) for u_j in twelve_position_schedule(), in its order,
// rounded to float. Shared by the image (which holds them in flash) and by its host
// reference; the reference checks them against table2_truth() before it compares anything.
#pragma once

#include <cstddef>

namespace psocal::mcu {

constexpr std::size_t kTable2PoseCount = 12;

constexpr float kTable2Poses[kTable2PoseCount][3] = {
    {-3776.05005f, 11455.2803f, 573805.5f},   {560836.812f, 11434.0498f, 6438.08008f},
    {-2390.3501f, 11990.7197f, -561774.5f},   {-2847.44995f, -555257.0f, 6463.31982f},
    {-567003.188f, 12011.9502f, 5592.91992f}, {-3318.94995f, 578703.0f, 5567.68018f},
    {395501.75f, 412434.094f, 5997.65283f},   {-402001.562f, 412842.719f, 5400.03418f},
    {395178.531f, 11329.375f, 407802.469f},   {-402324.781f, 11738.0117f, 407204.844f},
    {-3739.81934f, 412449.094f, 407187.0f},   {-3406.41846f, -389381.719f, 407820.312f},
};

/// The PRNG seed of the swarm, the same on the MCU and in the host reference.
constexpr unsigned kTable2Seed = 1u;

}  // namespace psocal::mcu
