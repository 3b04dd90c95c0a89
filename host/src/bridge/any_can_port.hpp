// The bridge's run-time view of a CAN port: a non-owning, non-virtual reference to any hal::CanPort (two
// function pointers and the object's address), so one BridgeLoop, CanPoller or replay serves every backend.
// It adds nothing to the concept's promise (hal/can_port.hpp); what a backend may also offer is forwarded
// when it has it, with a default otherwise:
//   name()        -> "can"                    (the interface name as logs show it)
//   readable_fd() -> -1                       (a descriptor readable while frames wait; -1: poll it)
//   bus_state()   -> CanBusState::kErrorActive
//   counters()    -> zeros; a backend's own counter struct with the fields tx_frames, rx_frames,
//                    tx_dropped and rx_dropped is copied field by field (sim_hal's ports), a
//                    CanChannelCounters as it is.
// The referenced port must outlive every AnyCanPort made from it. Copying one copies the reference.
#pragma once

#include <concepts>
#include <memory>
#include <string>
#include <type_traits>

#include "airec/hal/can_port.hpp"
#include "bridge/can_channel.hpp"

namespace airec::host::bridge {

namespace detail {
template <typename T>
concept NamedPort = requires(const T& t) {
  { t.name() } -> std::convertible_to<const std::string&>;
};
template <typename T>
concept PollablePort = requires(const T& t) {
  { t.readable_fd() } -> std::convertible_to<int>;
};
template <typename T>
concept StatefulPort = requires(const T& t) {
  { t.bus_state() } -> std::convertible_to<CanBusState>;
};
template <typename C>
concept PortCounterFields = requires(const C& c) {
  c.tx_frames;
  c.rx_frames;
  c.tx_dropped;
  c.rx_dropped;
};
template <typename T>
concept CountingPort = requires(const T& t) {
  { t.counters() } -> PortCounterFields;
};
inline const std::string& default_port_name() {
  static const std::string name = "can";
  return name;
}
}  // namespace detail

class AnyCanPort {
 public:
  template <hal::CanPort T>
  requires(!std::same_as<std::remove_cvref_t<T>, AnyCanPort>)
      AnyCanPort(T& port)  // NOLINT(google-explicit-constructor): a reference, made wherever a port is passed
      : port_(std::addressof(port)), ops_(&kOps<T>) {}

  bool send(const hal::CanFrame& frame) const { return ops_->send(port_, frame); }
  bool receive(hal::ReceivedCanFrame& out) const { return ops_->receive(port_, out); }
  const std::string& name() const { return ops_->name(port_); }
  int readable_fd() const { return ops_->readable_fd(port_); }
  CanBusState bus_state() const { return ops_->bus_state(port_); }
  CanChannelCounters counters() const { return ops_->counters(port_); }
  // The port this refers to (two AnyCanPorts of one port compare equal).
  const void* address() const { return port_; }
  friend bool operator==(const AnyCanPort& a, const AnyCanPort& b) { return a.port_ == b.port_; }

 private:
  struct Ops {
    bool (*send)(void*, const hal::CanFrame&);
    bool (*receive)(void*, hal::ReceivedCanFrame&);
    const std::string& (*name)(const void*);
    int (*readable_fd)(const void*);
    CanBusState (*bus_state)(const void*);
    CanChannelCounters (*counters)(const void*);
  };

  template <typename T>
  static constexpr Ops kOps{
      [](void* p, const hal::CanFrame& f) { return static_cast<T*>(p)->send(f); },
      [](void* p, hal::ReceivedCanFrame& r) { return static_cast<T*>(p)->receive(r); },
      [](const void* p) -> const std::string& {
        if constexpr (detail::NamedPort<T>)
          return static_cast<const T*>(p)->name();
        else
          return detail::default_port_name();
      },
      [](const void* p) -> int {
        if constexpr (detail::PollablePort<T>)
          return static_cast<const T*>(p)->readable_fd();
        else
          return -1;
      },
      [](const void* p) -> CanBusState {
        if constexpr (detail::StatefulPort<T>)
          return static_cast<const T*>(p)->bus_state();
        else
          return CanBusState::kErrorActive;
      },
      [](const void* p) -> CanChannelCounters {
        if constexpr (detail::CountingPort<T>) {
          const auto& c = static_cast<const T*>(p)->counters();
          if constexpr (std::same_as<std::remove_cvref_t<decltype(c)>, CanChannelCounters>) {
            return c;
          } else {
            CanChannelCounters out{};
            out.tx_frames = c.tx_frames;
            out.rx_frames = c.rx_frames;
            out.tx_dropped = c.tx_dropped;
            out.rx_dropped = c.rx_dropped;
            return out;
          }
        } else {
          return CanChannelCounters{};
        }
      },
  };

  void* port_;
  const Ops* ops_;
};

}  // namespace airec::host::bridge
static_assert(airec::hal::CanPort<airec::host::bridge::AnyCanPort>);
