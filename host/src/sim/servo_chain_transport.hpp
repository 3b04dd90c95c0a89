// A ServoChain (servo_chain.hpp) as a ServoTransport: the simulated servos answer the same bytes a real
// adapter carries, in the chain's virtual time, which moves only as the transport asks (a request and its
// answer's wire time, a wait, a deadline that passes without the bytes asked for). Faster than real time.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "dxl/servo_transport.hpp"
#include "sim/servo_chain.hpp"

namespace airec::host {

class ServoChainTransport final : public ServoTransport {
 public:
  ServoChainTransport(ServoChain& chain, std::string description)
      : chain_(chain), description_(std::move(description)) {}

  bool send(std::span<const std::uint8_t> request) override;
  std::size_t receive(std::span<std::uint8_t> buffer, std::uint64_t deadline_ns) override;
  std::uint64_t now_ns() override { return chain_.now_ns(); }
  void sleep_ns(std::uint64_t duration_ns) override { chain_.advance_to(chain_.now_ns() + duration_ns); }
  std::uint32_t baud_rate() const override { return chain_.host_baud(); }
  std::string description() const override { return description_; }

 private:
  ServoChain& chain_;
  std::string description_;
  std::vector<std::uint8_t> answer_;  // the last request's answer, handed out by receive()
  std::size_t taken_ = 0;
};

}  // namespace airec::host
