#include "recording/episode_layout.hpp"

#include <algorithm>
#include <cmath>
#include <set>

namespace airec::host::recording {

std::vector<std::string> robot_channel_names() {
  std::vector<std::string> names;
  for (const char* side : {"left", "right"}) {
    for (int j = 1; j <= 8; ++j) names.push_back(std::string(side) + "_joint" + std::to_string(j));
    names.push_back(std::string(side) + "_gripper");
  }
  names.push_back("torso_lift");
  names.push_back("head_pan");
  names.push_back("head_tilt");
  return names;
}

std::string EpisodeLayout::problem() const {
  if (joint_names.empty()) return "the layout has no joint";
  if (joint_names.size() > static_cast<std::size_t>(kMaxChannelCount))
    return std::to_string(joint_names.size()) + " joints, more than " + std::to_string(kMaxChannelCount);
  std::set<std::string> seen;
  for (const auto& n : joint_names) {
    if (n.empty()) return "a joint name is empty";
    if (!seen.insert(n).second) return "joint name '" + n + "' appears twice";
  }
  seen.clear();
  for (const auto& c : cameras) {
    if (c.name.empty() || c.name.find('/') != std::string::npos)
      return "camera name '" + c.name + "' is empty or holds a '/'";
    if (!seen.insert(c.name).second) return "camera name '" + c.name + "' appears twice";
    if (c.height_px <= 0 || c.width_px <= 0 || c.height_px > kMaxImageSide_px ||
        c.width_px > kMaxImageSide_px)
      return "camera '" + c.name + "' has an image size of " + std::to_string(c.height_px) + "x" +
             std::to_string(c.width_px) + " px (1.." + std::to_string(kMaxImageSide_px) + " each)";
  }
  if (leader_channel_count < 0 || leader_channel_count > kMaxChannelCount)
    return "the leader channel count " + std::to_string(leader_channel_count) + " is outside 0.." +
           std::to_string(kMaxChannelCount);
  if (!(rate_Hz > 0.0) || !std::isfinite(rate_Hz))
    return "the recording rate must be a positive number of Hz";
  if (episode_steps < 0) return "--episode-steps must not be negative";
  return {};
}

std::string episode_file_name(int index) {
  return "episode_" + std::to_string(index) + ".hdf5";
}
std::string partial_episode_file_name(int index) {
  return episode_file_name(index) + kPartialSuffix;
}

std::optional<int> parse_episode_index(const std::string& name, bool& is_partial) {
  static const std::string prefix = "episode_";
  static const std::string complete = ".hdf5";
  static const std::string partial = std::string(".hdf5") + kPartialSuffix;
  if (name.rfind(prefix, 0) != 0) return std::nullopt;
  std::string rest = name.substr(prefix.size());
  if (rest.size() > partial.size() &&
      rest.compare(rest.size() - partial.size(), partial.size(), partial) == 0) {
    is_partial = true;
    rest.resize(rest.size() - partial.size());
  } else if (rest.size() > complete.size() &&
             rest.compare(rest.size() - complete.size(), complete.size(), complete) == 0) {
    is_partial = false;
    rest.resize(rest.size() - complete.size());
  } else {
    return std::nullopt;
  }
  // Digits only, no leading zero (episode_01 is not episode_1), at most 9 of them.
  if (rest.empty() || rest.size() > 9 || !std::all_of(rest.begin(), rest.end(), ::isdigit) ||
      (rest.size() > 1 && rest[0] == '0'))
    return std::nullopt;
  return std::stoi(rest);
}

DatasetListing list_dataset(const std::filesystem::path& dir) {
  DatasetListing listing;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    bool is_partial = false;
    const auto index = parse_episode_index(name, is_partial);
    if (!index || !entry.is_regular_file()) {
      listing.others.push_back(entry.path());
      continue;
    }
    (is_partial ? listing.partials : listing.episodes).emplace_back(*index, entry.path());
  }
  std::sort(listing.episodes.begin(), listing.episodes.end());
  std::sort(listing.partials.begin(), listing.partials.end());
  std::sort(listing.others.begin(), listing.others.end());
  return listing;
}

namespace {
bool has_index(const std::vector<std::pair<int, std::filesystem::path>>& v, int i) {
  return std::any_of(v.begin(), v.end(), [i](const auto& e) { return e.first == i; });
}
}  // namespace

int next_recording_index(const DatasetListing& listing) {
  int i = 0;
  while (has_index(listing.episodes, i) || has_index(listing.partials, i)) ++i;
  return i;
}

int next_complete_index(const DatasetListing& listing) {
  int i = 0;
  while (has_index(listing.episodes, i)) ++i;
  return i;
}

}  // namespace airec::host::recording
