#include "tslam/app/keyframe_store.hpp"

#include <cstdio>

#include "tslam/registration/cloud_io.hpp"

namespace tslam::app {

KeyframeStore::KeyframeStore(std::filesystem::path folder, std::size_t capacity, registration::NormalConfig normals)
    : folder_(std::move(folder)), capacity_(std::max<std::size_t>(capacity, 2)), normals_(normals) {
  if (!folder_.empty()) std::filesystem::create_directories(folder_);
}

std::filesystem::path KeyframeStore::pathOf(std::int64_t id) const {
  char name[32];
  std::snprintf(name, sizeof name, "kf_%06lld.ply", static_cast<long long>(id));
  return folder_ / name;
}

void KeyframeStore::add(std::int64_t id, std::shared_ptr<const registration::PreparedCloud> cloud) {
  if (!folder_.empty()) {
    registration::PointCloud stored;
    stored.positions = cloud->cloud().positions;
    stored.intensities = cloud->cloud().intensities;
    registration::writeCloud(pathOf(id), stored, registration::CloudFormat::PlyBinary);
  }
  touch(id, std::move(cloud));
}

std::shared_ptr<const registration::PreparedCloud> KeyframeStore::get(std::int64_t id) {
  if (auto it = cache_.find(id); it != cache_.end()) {
    auto cloud = it->second.cloud;
    touch(id, cloud);
    return cloud;
  }
  ++misses_;
  auto file = registration::readCloud(pathOf(id));
  auto cloud = std::make_shared<const registration::PreparedCloud>(
      registration::PreparedCloud::build(std::move(file.cloud), normals_));
  touch(id, cloud);
  return cloud;
}

void KeyframeStore::touch(std::int64_t id, std::shared_ptr<const registration::PreparedCloud> cloud) {
  if (auto it = cache_.find(id); it != cache_.end()) recency_.erase(it->second.position);
  recency_.push_front(id);
  cache_[id] = Entry{std::move(cloud), recency_.begin()};
  while (!folder_.empty() && cache_.size() > capacity_) {
    cache_.erase(recency_.back());
    recency_.pop_back();
  }
}

}  // namespace tslam::app
