// Measures a CAN relay (the kernel's cangw, or `airec bridge`) from outside: sends numbered frames on the
// relay's input interface, receives them on its output interface, and prints one machine-readable line:
//   relay_probe: n=... sent=... lost=... reordered=... duplicated=... corrupted=... p50_us=... p99_us=...
//                max_us=... rate_fps=... fd=... probe_drops=... label=...
// Latency of a frame = its kernel receive timestamp on the output interface minus the kernel timestamp of the
// same frame seen by a listener on the input interface (both SO_TIMESTAMPNS, one clock), so the probe's own
// scheduling does not enter the figure.
// Exit status: 0 when lost <= --max-lost, nothing was corrupted and the probe's own sockets dropped nothing
// (a measurement with probe drops says nothing about the relay); 1 otherwise; 2 on bad arguments.
#include <time.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "bridge/can_poller.hpp"
#include "bridge/socketcan_channel.hpp"

namespace {

using airec::hal::CanFrame;
using airec::host::bridge::CanPoller;
using airec::host::bridge::CanReceiveFilter;
using airec::host::bridge::ReceivedCanFrame;
using airec::host::bridge::SocketCanChannel;
using airec::host::bridge::SocketCanOptions;

// Probe frames use the left arm's id block (0x100..0x13F), so that a relay configured for the leader link
// forwards them; the payload's magic and sequence number tell them from anything else on the bus.
constexpr std::uint32_t kProbeIdBase = 0x100;
constexpr std::uint32_t kProbeIdMask = 0x7C0;
constexpr std::uint8_t kMagic[4] = {0xA1, 0x2E, 0xC0, 0x7E};
constexpr int kProbeReceiveBufferBytes = 8 << 20;  // the probe must never be the one that drops

struct Options {
  std::string in = "vcan0";
  std::string out = "vcan1";
  std::uint32_t count = 10000;
  double rate_fps = 0;  // 0: as fast as the input accepts
  bool fd = false;
  long max_lost = 0;  // < 0: any loss is accepted (full-rate figures)
  std::int64_t drain_ns = 500'000'000;
  std::string label = "relay";
};

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

CanFrame probe_frame(std::uint32_t seq, bool fd) {
  CanFrame f;
  f.id = kProbeIdBase | (seq & 0x3F);
  f.fd = fd;
  f.bit_rate_switch = fd;
  f.length_bytes = fd ? 64 : 8;
  std::memcpy(f.data.data(), kMagic, 4);
  std::memcpy(f.data.data() + 4, &seq, 4);
  for (std::size_t i = 8; i < f.length_bytes; ++i) f.data[i] = static_cast<std::uint8_t>(seq + i);
  return f;
}

// The sequence number of a probe frame, or -1 for a frame that is not one.
long probe_sequence(const CanFrame& f) {
  if (f.length_bytes < 8 || std::memcmp(f.data.data(), kMagic, 4) != 0) return -1;
  std::uint32_t seq = 0;
  std::memcpy(&seq, f.data.data() + 4, 4);
  return seq;
}

bool payload_intact(const CanFrame& f, std::uint32_t seq, bool fd) {
  const CanFrame expected = probe_frame(seq, fd);
  return f.fd == expected.fd && f.length_bytes == expected.length_bytes && f.id == expected.id &&
         std::memcmp(f.data.data(), expected.data.data(), f.length_bytes) == 0;
}

bool parse(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--fd") {
      o.fd = true;
    } else if (a == "--in" && has_value) {
      o.in = argv[++i];
    } else if (a == "--out" && has_value) {
      o.out = argv[++i];
    } else if (a == "--count" && has_value) {
      o.count = static_cast<std::uint32_t>(std::strtoul(argv[++i], nullptr, 10));
    } else if (a == "--rate" && has_value) {
      o.rate_fps = std::strtod(argv[++i], nullptr);
    } else if (a == "--max-lost" && has_value) {
      o.max_lost = std::strtol(argv[++i], nullptr, 10);
    } else if (a == "--allow-loss") {
      o.max_lost = -1;
    } else if (a == "--drain-ms" && has_value) {
      o.drain_ns = std::strtoll(argv[++i], nullptr, 10) * 1'000'000;
    } else if (a == "--label" && has_value) {
      o.label = argv[++i];
    } else {
      std::fprintf(stderr,
                   "usage: can_relay_probe [--in IF] [--out IF] [--count N] [--rate FPS|0] [--fd] "
                   "[--max-lost N | --allow-loss] [--drain-ms MS] [--label NAME]\n");
      return false;
    }
  }
  return o.count > 0;
}

double percentile_us(const std::vector<std::int64_t>& sorted_ns, double p) {
  if (sorted_ns.empty()) return -1;
  const auto index = static_cast<std::size_t>(p * static_cast<double>(sorted_ns.size() - 1) + 0.5);
  return static_cast<double>(sorted_ns[std::min(index, sorted_ns.size() - 1)]) / 1000.0;
}

int run(const Options& o) {
  SocketCanOptions tx_options;
  tx_options.fd = o.fd;
  tx_options.error_mask = 0;
  tx_options.filters = {{0x7FF, 0x7FF, false}};  // the sender reads nothing: its queue must not fill up
  SocketCanOptions rx_options;
  rx_options.fd = o.fd;
  rx_options.filters = {{kProbeIdBase, kProbeIdMask, false}};
  rx_options.receive_buffer_bytes = kProbeReceiveBufferBytes;
  auto sender = SocketCanChannel::open(o.in, tx_options);
  auto input_listener = SocketCanChannel::open(o.in, rx_options);
  auto output_listener = SocketCanChannel::open(o.out, rx_options);
  CanPoller poller;
  poller.add(*input_listener);
  poller.add(*output_listener);

  std::vector<std::uint64_t> input_time_ns(o.count, 0);
  std::vector<std::uint64_t> output_time_ns(o.count, 0);
  std::uint64_t received = 0, reordered = 0, duplicated = 0, corrupted = 0, foreign = 0;
  long highest_seen = -1;

  ReceivedCanFrame rx;
  const auto drain = [&]() {
    bool any = false;
    while (input_listener->receive(rx)) {
      const long seq = probe_sequence(rx.frame);
      if (seq >= 0 && seq < static_cast<long>(o.count))
        input_time_ns[static_cast<std::size_t>(seq)] = rx.rx_time_ns;
      any = true;
    }
    while (output_listener->receive(rx)) {
      any = true;
      const long seq = probe_sequence(rx.frame);
      if (seq < 0 || seq >= static_cast<long>(o.count)) {
        ++foreign;
        continue;
      }
      const auto s = static_cast<std::size_t>(seq);
      if (!payload_intact(rx.frame, static_cast<std::uint32_t>(seq), o.fd)) ++corrupted;
      if (output_time_ns[s] != 0) {
        ++duplicated;
        continue;
      }
      output_time_ns[s] = rx.rx_time_ns;
      ++received;
      if (seq < highest_seen) ++reordered;
      highest_seen = std::max(highest_seen, seq);
    }
    return any;
  };

  const std::int64_t period_ns = o.rate_fps > 0 ? static_cast<std::int64_t>(1e9 / o.rate_fps) : 0;
  std::uint32_t sent = 0;
  std::uint64_t send_refusals = 0;
  const std::int64_t first_send_ns = monotonic_ns();
  std::int64_t last_send_ns = first_send_ns;
  std::int64_t next_send_ns = first_send_ns;
  while (sent < o.count) {
    const std::int64_t now = monotonic_ns();
    if (now >= next_send_ns) {
      if (sender->send(probe_frame(sent, o.fd))) {
        ++sent;
        last_send_ns = now;
        next_send_ns += period_ns;
      } else {
        ++send_refusals;  // the input's queue is full: retry the same frame after draining
      }
    }
    drain();
    if (period_ns > 0) {
      const std::int64_t wait_ns = next_send_ns - monotonic_ns();
      if (wait_ns > 0) poller.wait(wait_ns);
    }
  }
  // Frames still in flight through the relay: wait until all arrived or nothing came for drain_ns.
  while (received < sent) {
    if (poller.wait(o.drain_ns) == 0) break;
    drain();
  }
  drain();

  std::vector<std::int64_t> latency_ns;
  latency_ns.reserve(o.count);
  std::uint64_t unmatched = 0;  // seen on the output but not by the input listener: no latency for it
  for (std::size_t i = 0; i < o.count; ++i) {
    if (output_time_ns[i] == 0) continue;
    if (input_time_ns[i] == 0) {
      ++unmatched;
      continue;
    }
    latency_ns.push_back(static_cast<std::int64_t>(output_time_ns[i] - input_time_ns[i]));
  }
  std::sort(latency_ns.begin(), latency_ns.end());
  const std::uint64_t lost = sent - received;
  const double send_span_s = static_cast<double>(last_send_ns - first_send_ns) / 1e9;
  const double rate_fps = send_span_s > 0 ? static_cast<double>(sent - 1) / send_span_s : 0;
  const std::uint64_t probe_drops =
      input_listener->counters().rx_dropped + output_listener->counters().rx_dropped;

  std::printf(
      "relay_probe: n=%u sent=%u lost=%llu reordered=%llu duplicated=%llu corrupted=%llu p50_us=%.1f "
      "p99_us=%.1f max_us=%.1f rate_fps=%.0f fd=%d probe_drops=%llu unmatched=%llu foreign=%llu "
      "send_refusals=%llu label=%s\n",
      o.count, sent, static_cast<unsigned long long>(lost), static_cast<unsigned long long>(reordered),
      static_cast<unsigned long long>(duplicated), static_cast<unsigned long long>(corrupted),
      percentile_us(latency_ns, 0.50), percentile_us(latency_ns, 0.99),
      latency_ns.empty() ? -1.0 : static_cast<double>(latency_ns.back()) / 1000.0, rate_fps, o.fd ? 1 : 0,
      static_cast<unsigned long long>(probe_drops), static_cast<unsigned long long>(unmatched),
      static_cast<unsigned long long>(foreign), static_cast<unsigned long long>(send_refusals),
      o.label.c_str());
  std::fflush(stdout);

  bool ok = true;
  if (o.max_lost >= 0 && lost > static_cast<std::uint64_t>(o.max_lost)) {
    std::fprintf(stderr, "relay_probe: %llu frames lost through %s (at most %ld allowed)\n",
                 static_cast<unsigned long long>(lost), o.label.c_str(), o.max_lost);
    ok = false;
  }
  if (corrupted != 0) {
    std::fprintf(stderr, "relay_probe: %llu frames arrived with a different id, length or payload\n",
                 static_cast<unsigned long long>(corrupted));
    ok = false;
  }
  if (probe_drops != 0) {
    std::fprintf(stderr,
                 "relay_probe: the probe's own sockets dropped %llu frames: the figures are not valid\n",
                 static_cast<unsigned long long>(probe_drops));
    ok = false;
  }
  if (latency_ns.empty()) {
    std::fprintf(stderr, "relay_probe: no frame made it through %s\n", o.label.c_str());
    ok = false;
  }
  return ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  if (!parse(argc, argv, options)) return 2;
  try {
    return run(options);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "relay_probe: %s\n", e.what());
    return 1;
  }
}
