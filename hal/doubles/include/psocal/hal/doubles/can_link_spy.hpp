// Test double: records what is sent, delivers what the test queues.
#pragma once

#include "psocal/hal/can_link.hpp"

#include <deque>
#include <vector>

namespace psocal::hal {

class CanLinkSpy final : public CanLink {
 public:
  CanSend send(const CanFrame& frame) override {
    sent.push_back(frame);
    return CanSend::kSent;
  }
  bool receive(CanFrame& out) override {
    if (inbox.empty()) return false;
    out = inbox.front();
    inbox.pop_front();
    return true;
  }
  void flush() override {}
  BusState state() const override { return bus_state; }
  const CanErrors& errors() const override { return counters; }

  std::vector<CanFrame> sent;
  std::deque<CanFrame> inbox;
  BusState bus_state = BusState::kActive;
  CanErrors counters{};
};

}  // namespace psocal::hal
