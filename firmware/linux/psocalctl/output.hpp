// psocalctl's output: the unit's frames as JSON documents, and the text forms printed from
// those documents, so that --json and text mode say the same.
#pragma once

#include "psocal/hal/can_link.hpp"
#include "psocal/host/host_client.hpp"
#include "psocal/protocol/messages.hpp"

#include <nlohmann/json.hpp>

namespace psocal::linux_board {

nlohmann::json status_json(const protocol::StatusFrame& s);
/// The 0x60 frame: the reading, the active calibration's range when the unit knows it, and
/// whether the thermal model is applied or set aside.
nlohmann::json temperature_json(const protocol::TemperatureFrame& t);
/// A complete result: parameters with sigmas, residual, verdict and certificate.
nlohmann::json results_json(const host::ResultSet& results);
/// Any frame, decoded when it is a psocal frame (monitor).
nlohmann::json frame_json(const hal::CanFrame& frame);

/// The text of results_json().
void print_results(const nlohmann::json& results);
/// The text of a status (and its temperature when `temperature` is given).
void print_status(std::uint8_t node, const nlohmann::json& j, const protocol::StatusFrame& status,
                  const protocol::TemperatureFrame* temperature, bool temperature_awaited);
/// The progress bar on stderr, redrawn in place.
void draw_progress(const protocol::StatusFrame& s);

}  // namespace psocal::linux_board
