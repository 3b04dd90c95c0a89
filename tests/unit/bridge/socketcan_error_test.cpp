// Error frames -> bus state and counters, and what opening a SocketCAN channel says on this CAN-less host.
#include <gtest/gtest.h>
#include <sys/socket.h>

#include <cerrno>
#include <stdexcept>
#include <string>

#include "bridge/socketcan_channel.hpp"

namespace airec::host::bridge {
namespace {

can_frame error_frame(canid_t error_class, std::uint8_t controller = 0) {
  can_frame f{};
  f.can_id = CAN_ERR_FLAG | error_class;
  f.len = CAN_ERR_DLC;
  f.data[1] = controller;
  return f;
}

TEST(SocketCanErrorFrame, ControllerWarningThenPassiveThenActive) {
  CanBusState state = CanBusState::kErrorActive;
  CanChannelCounters counters;
  apply_error_frame(error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_WARNING), state, counters);
  EXPECT_EQ(state, CanBusState::kErrorWarning);
  apply_error_frame(error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_WARNING), state, counters);
  EXPECT_EQ(state, CanBusState::kErrorWarning);
  apply_error_frame(error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE), state, counters);
  EXPECT_EQ(state, CanBusState::kErrorPassive);
  apply_error_frame(error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_ACTIVE), state, counters);
  EXPECT_EQ(state, CanBusState::kErrorActive);
  EXPECT_EQ(counters.error_frames, 4u);
  EXPECT_EQ(counters.bus_off_events, 0u);
  EXPECT_EQ(counters.rx_dropped, 0u);
}

TEST(SocketCanErrorFrame, PassiveWinsOverWarningInOneFrame) {
  CanBusState state = CanBusState::kErrorActive;
  CanChannelCounters counters;
  apply_error_frame(error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_RX_PASSIVE), state,
                    counters);
  EXPECT_EQ(state, CanBusState::kErrorPassive);
}

TEST(SocketCanErrorFrame, BusOffIsStickyUntilRestarted) {
  CanBusState state = CanBusState::kErrorPassive;
  CanChannelCounters counters;
  apply_error_frame(error_frame(CAN_ERR_BUSOFF), state, counters);
  EXPECT_EQ(state, CanBusState::kBusOff);
  EXPECT_EQ(counters.bus_off_events, 1u);
  // Late warning/passive reports do not take the state out of bus-off.
  apply_error_frame(error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_WARNING), state, counters);
  EXPECT_EQ(state, CanBusState::kBusOff);
  apply_error_frame(error_frame(CAN_ERR_PROT | CAN_ERR_BUSERROR), state, counters);
  EXPECT_EQ(state, CanBusState::kBusOff);
  apply_error_frame(error_frame(CAN_ERR_RESTARTED), state, counters);
  EXPECT_EQ(state, CanBusState::kErrorActive);
  EXPECT_EQ(counters.restarts, 1u);
  EXPECT_EQ(counters.error_frames, 4u);
  apply_error_frame(error_frame(CAN_ERR_BUSOFF), state, counters);
  EXPECT_EQ(counters.bus_off_events, 2u);
}

TEST(SocketCanErrorFrame, AControllerReportOfErrorActiveAlsoEndsBusOff) {
  // Some drivers report the recovery as a state change (CAN_ERR_CRTL_ACTIVE) rather than CAN_ERR_RESTARTED.
  CanBusState state = CanBusState::kBusOff;
  CanChannelCounters counters;
  apply_error_frame(error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_ACTIVE), state, counters);
  EXPECT_EQ(state, CanBusState::kErrorActive);
  EXPECT_EQ(counters.restarts, 0u);
}

TEST(SocketCanErrorFrame, BusErrorsCountButLeaveTheStateAlone) {
  CanBusState state = CanBusState::kErrorWarning;
  CanChannelCounters counters;
  for (int i = 0; i < 3; ++i)
    apply_error_frame(error_frame(CAN_ERR_PROT | CAN_ERR_BUSERROR), state, counters);
  EXPECT_EQ(state, CanBusState::kErrorWarning);
  EXPECT_EQ(counters.error_frames, 3u);
}

TEST(SocketCanErrorFrame, ControllerRxOverflowCountsADroppedFrame) {
  CanBusState state = CanBusState::kErrorActive;
  CanChannelCounters counters;
  apply_error_frame(error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_OVERFLOW), state, counters);
  EXPECT_EQ(counters.rx_dropped, 1u);
  EXPECT_EQ(state, CanBusState::kErrorActive);
  apply_error_frame(error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_OVERFLOW), state, counters);
  EXPECT_EQ(counters.rx_dropped, 1u);
}

TEST(SocketCanErrorFrame, ControllerBitsAreIgnoredWithoutTheCrtlClass) {
  CanBusState state = CanBusState::kErrorActive;
  CanChannelCounters counters;
  apply_error_frame(error_frame(CAN_ERR_PROT, CAN_ERR_CRTL_TX_PASSIVE), state, counters);
  EXPECT_EQ(state, CanBusState::kErrorActive);
}

TEST(SocketCanErrorFrame, DefaultMaskSubscribesToStateChangesAndBusErrors) {
  for (std::uint32_t c : {CAN_ERR_CRTL, CAN_ERR_BUSOFF, CAN_ERR_RESTARTED, CAN_ERR_BUSERROR}) {
    EXPECT_NE(kDefaultCanErrorMask & c, 0u) << c;
  }
  SocketCanOptions options;
  EXPECT_EQ(options.error_mask, kDefaultCanErrorMask);
  EXPECT_FALSE(options.receive_own_messages);
  EXPECT_TRUE(options.filters.empty());
}

// This host's kernel has no CAN (docs/vm-tests.md): opening must say so, naming the interface. The test
// checks the premise first, so that it fails (not passes vacuously) on a machine that does have CAN.
TEST(SocketCanOpen, OnAKernelWithoutCanTheMessageNamesTheInterfaceAndTheCause) {
  const int probe = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  const int probe_errno = errno;
  ASSERT_LT(probe, 0) << "this kernel has CAN: the premise of the test is wrong here (run the VM tests)";
  ASSERT_EQ(probe_errno, EAFNOSUPPORT);
  try {
    SocketCanChannel::open("can7", SocketCanOptions{});
    FAIL() << "open() returned on a kernel without CAN";
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("can7"), std::string::npos) << message;
    EXPECT_NE(message.find("this kernel has no CAN support (AF_CAN)"), std::string::npos) << message;
    EXPECT_NE(message.find("Address family not supported"), std::string::npos) << message;
  }
}

TEST(SocketCanOpen, AnInterfaceNameTooLongIsRefusedBeforeAnySystemCall) {
  try {
    SocketCanChannel::open("a_name_longer_than_ifnamsiz", SocketCanOptions{});
    FAIL() << "open() accepted a 27-character interface name";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("a_name_longer_than_ifnamsiz"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace airec::host::bridge
