#include "psocal/sim/backends/sim_storage.hpp"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace psocal::sim {

SimStorage::SimStorage(std::size_t slot_size) : slot_size_(slot_size) {
  if (slot_size == 0) throw std::invalid_argument("slot size must be > 0");
  for (std::vector<std::uint8_t>& s : slots_) s.assign(slot_size, 0xFF);
}

SimStorage::SimStorage(std::string path, std::size_t slot_size) : SimStorage(slot_size) {
  path_ = std::move(path);
  std::ifstream in(path_, std::ios::binary);
  if (!in) return;  // no file yet: a blank part, written on the first write
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)),
                                std::istreambuf_iterator<char>());
  if (bytes.size() != hal::kStorageSlots * slot_size) {
    throw std::runtime_error(path_ + ": not a storage image of two " + std::to_string(slot_size) +
                             "-byte slots");
  }
  for (std::size_t s = 0; s < hal::kStorageSlots; ++s) {
    std::memcpy(slots_[s].data(), bytes.data() + s * slot_size, slot_size);
  }
}

hal::Result SimStorage::read(std::size_t slot, std::uint8_t* data, std::size_t length) {
  const hal::Result result = faults_.plan_read(slot, length, slot_size_);
  if (result == hal::Result::kOk) std::memcpy(data, slots_[slot].data(), length);
  return result;
}

hal::Result SimStorage::write_now(std::size_t slot, const std::uint8_t* data, std::size_t length) {
  const hal::StorageWritePlan plan = faults_.plan_write(slot, length, slot_size_);
  if (plan.result == hal::Result::kInvalidArgument) return plan.result;
  if (plan.landed == 0 && plan.result != hal::Result::kOk) return plan.result;  // nothing landed
  std::memcpy(slots_[slot].data(), data, plan.landed);
  // A torn state is what the part holds after the power returns: saved too.
  const bool saved = save();
  return plan.result == hal::Result::kOk && !saved ? hal::Result::kIoError : plan.result;
}

bool SimStorage::save() {
  if (path_.empty()) return true;
  // Not an exception: the firmware calling write() is built without them.
  std::ofstream out(path_, std::ios::binary | std::ios::trunc);
  for (const std::vector<std::uint8_t>& s : slots_) {
    out.write(reinterpret_cast<const char*>(s.data()), static_cast<std::streamsize>(s.size()));
  }
  return static_cast<bool>(out);
}

}  // namespace psocal::sim
