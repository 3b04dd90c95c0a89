#include "bridge/follower_registry.hpp"

#include <array>
#include <stdexcept>

namespace airec::host::bridge {
namespace {

// One line per follower backend.
constexpr std::array kBackends{
    FollowerBackend{"can", FollowerKind::kCan, &make_can_follower},
    FollowerBackend{"dynamixel", FollowerKind::kDynamixel, &make_dynamixel_follower},
    FollowerBackend{"sim", FollowerKind::kSim, &make_sim_follower},
};

}  // namespace

std::span<const FollowerBackend> follower_backends() {
  return kBackends;
}

const FollowerBackend* find_follower_backend(std::string_view kind) {
  for (const FollowerBackend& b : kBackends)
    if (b.kind == kind) return &b;
  return nullptr;
}

std::string follower_kinds_list() {
  std::string list;
  for (std::size_t i = 0; i < kBackends.size(); ++i) {
    if (i > 0) list += i + 1 == kBackends.size() ? " or " : ", ";
    list += "\"" + std::string(kBackends[i].kind) + "\"";
  }
  return list;
}

FollowerSinks make_follower_sinks(std::string_view kind, const FollowerContext& context) {
  const FollowerBackend* b = find_follower_backend(kind);
  if (b == nullptr)
    throw std::invalid_argument("\"" + std::string(kind) + "\" is not a follower kind; use " +
                                follower_kinds_list());
  return b->make(context);
}

FollowerSinks make_follower_sinks(const FollowerContext& context) {
  for (const FollowerBackend& b : kBackends)
    if (b.id == context.config.follower) return b.make(context);
  throw std::invalid_argument("the configured follower kind has no backend; use " + follower_kinds_list());
}

}  // namespace airec::host::bridge
