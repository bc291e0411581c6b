// Common base of HAL interfaces: not copyable, not deletable through the interface.
#pragma once

namespace psocal::hal {

class Interface {
 public:
  Interface(const Interface&) = delete;
  Interface& operator=(const Interface&) = delete;

 protected:
  Interface() = default;
  ~Interface() = default;
};

}  // namespace psocal::hal
