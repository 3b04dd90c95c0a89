#include "sim/servo_chain_transport.hpp"

#include <algorithm>

namespace airec::host {

bool ServoChainTransport::send(std::span<const std::uint8_t> request) {
  // A new request: what the last one's answer left unread is gone, as on a real adapter (flushed input).
  answer_.clear();
  taken_ = 0;
  // The chain runs to the arrival of the answer's last byte (ServoChain::exchange).
  chain_.exchange(request, answer_);
  return true;
}

std::size_t ServoChainTransport::receive(std::span<std::uint8_t> buffer, std::uint64_t deadline_ns) {
  const std::size_t n = std::min(buffer.size(), answer_.size() - taken_);
  std::copy_n(answer_.begin() + static_cast<std::ptrdiff_t>(taken_), n, buffer.begin());
  taken_ += n;
  // Fewer bytes than asked: nothing more comes, so the wait lasts until the deadline.
  if (n < buffer.size()) chain_.advance_to(deadline_ns);
  return n;
}

}  // namespace airec::host
