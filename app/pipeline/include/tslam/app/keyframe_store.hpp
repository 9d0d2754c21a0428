#pragma once
// Keyframe clouds on disk with a bounded in-memory cache, so memory does not
// grow with the survey's length. Each keyframe's sampled cloud (robot frame)
// is written once as binary PLY (also a run output); a cache miss reads it
// back and rebuilds normals and the k-d tree. With no folder (an empty path)
// every cloud stays in memory and nothing is written: for short runs and
// tests of the pipeline alone.
#include <cstdint>
#include <filesystem>
#include <list>
#include <memory>
#include <unordered_map>

#include "tslam/registration/prepared_cloud.hpp"

namespace tslam::app {

class KeyframeStore {
 public:
  KeyframeStore(std::filesystem::path folder, std::size_t capacity, registration::NormalConfig normals);

  // Writes the keyframe's cloud to disk and keeps it in the cache.
  void add(std::int64_t id, std::shared_ptr<const registration::PreparedCloud> cloud);
  // The keyframe's prepared cloud (from the cache, or rebuilt from disk).
  std::shared_ptr<const registration::PreparedCloud> get(std::int64_t id);
  std::filesystem::path pathOf(std::int64_t id) const;
  std::uint64_t misses() const noexcept { return misses_; }
  const std::filesystem::path& folder() const noexcept { return folder_; }

 private:
  void touch(std::int64_t id, std::shared_ptr<const registration::PreparedCloud> cloud);

  std::filesystem::path folder_;
  std::size_t capacity_;
  registration::NormalConfig normals_;
  std::list<std::int64_t> recency_;  // most recent first
  struct Entry {
    std::shared_ptr<const registration::PreparedCloud> cloud;
    std::list<std::int64_t>::iterator position;
  };
  std::unordered_map<std::int64_t, Entry> cache_;
  std::uint64_t misses_ = 0;
};

}  // namespace tslam::app
