// One line of text built without stdio (newlib's printf would bring in the heap), for the
// images' semihosting reports. Derived supplies the sink and any further formats; the methods
// return Derived& so calls chain across both.
#pragma once

#include <cstddef>
#include <cstdint>

namespace psocal::mcu {

template <typename Derived, std::size_t Capacity>
class TextLine {
 public:
  /// Appends `s`; what does not fit is cut off (the line stays terminated).
  Derived& text(const char* s) {
    while (*s != '\0' && length_ + 1 < Capacity) buffer_[length_++] = *s++;
    buffer_[length_] = '\0';
    return self();
  }
  /// Appends `value` in decimal.
  Derived& unsigned_decimal(std::uint64_t value) {
    char digits[21];
    int n = 0;
    do {
      digits[n++] = static_cast<char>('0' + static_cast<int>(value % 10u));
      value /= 10u;
    } while (value != 0u);
    char out[22];
    for (int i = 0; i < n; ++i) out[i] = digits[n - 1 - i];
    out[n] = '\0';
    return text(out);
  }
  /// Appends " name value": the `key value` pairs the host harnesses read.
  Derived& field(const char* name, std::uint64_t value) {
    return text(" ").text(name).text(" ").unsigned_decimal(value);
  }
  /// The line so far, terminated.
  const char* c_str() const { return buffer_; }
  /// Empties the line.
  void clear() {
    length_ = 0;
    buffer_[0] = '\0';
  }

 private:
  Derived& self() { return static_cast<Derived&>(*this); }
  char buffer_[Capacity] = {};
  std::size_t length_ = 0;
};

}  // namespace psocal::mcu
