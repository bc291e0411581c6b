// Where each stored object lives on the MPS2 board's NOR flash: one NorFlashStorage per
// area, each area two sectors (one per slot), so a write to one area never touches another.
// On an STM32F405 the same layout is sectors 1-2 (16 KiB each) and 3-4 (16 and 64 KiB: any
// size above the object's works); sector 0 holds the vectors.
#pragma once

#include <cstddef>

namespace psocal::hal::mps2 {

/// The calibration records: sectors 0 and 1.
constexpr std::size_t kRecordFirstSector = 0;
/// The thermal model (firmware::ThermalRecord, 1236 bytes): sectors 2 and 3.
constexpr std::size_t kThermalFirstSector = 2;
/// Sectors the layout needs (EmulatedNorFlashConfig::sectors).
constexpr std::size_t kLayoutSectors = 4;

}  // namespace psocal::hal::mps2
