// The Dynamixel follower on the host's serial ports: one bus per enabled arm, each brought up at once.
#include "bridge/dynamixel_follower.hpp"

#include <memory>
#include <stdexcept>

#include "bridge/follower_registry.hpp"
#include "dxl/serial_port.hpp"

namespace airec::host::bridge {
namespace {

// The serial port and the follower on it, owned together (the follower holds the port by reference).
class SerialDynamixelFollower final : public FollowerSink {
 public:
  SerialDynamixelFollower(std::unique_ptr<SerialPort> port, const ArmBridgeConfig& arm,
                          const std::string& name)
      : port_(std::move(port)), follower_(*port_, clock_, arm.arm, arm, name) {}
  void open() { follower_.open(); }

  const std::string& name() const override { return follower_.name(); }
  bool send(const FollowerOutput& output, const hal::CanFrame& frame) override {
    return follower_.send(output, frame);
  }
  bool receive(ReceivedCanFrame& out) override { return follower_.receive(out); }
  int readable_fd() const override { return follower_.readable_fd(); }
  CanBusState bus_state() const override { return follower_.bus_state(); }
  CanChannelCounters counters() const override { return follower_.counters(); }

 private:
  std::unique_ptr<SerialPort> port_;
  HostClock clock_;
  DynamixelFollower<SerialPort, HostClock> follower_;
};

}  // namespace

FollowerSinks make_dynamixel_follower(const FollowerContext& context) {
  FollowerSinks sinks;
  for (const ArmBridgeConfig& arm : context.config.arms) {
    if (!arm.enabled) continue;
    auto port = std::make_unique<SerialPort>();
    if (!port->open(arm.dynamixel.device, static_cast<std::uint32_t>(arm.dynamixel.baud)))
      throw std::runtime_error(port->error());
    auto follower = std::make_unique<SerialDynamixelFollower>(std::move(port), arm, context.name);
    follower->open();
    sinks.push_back(std::move(follower));
  }
  return sinks;
}

}  // namespace airec::host::bridge
