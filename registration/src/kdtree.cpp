#include "tslam/registration/kdtree.hpp"

#include <nanoflann.hpp>

namespace tslam::registration {

namespace {

// nanoflann's dataset adaptor over the tree's own points.
struct PointsAdaptor {
  const std::vector<Eigen::Vector3f>* points;
  std::size_t kdtree_get_point_count() const { return points->size(); }
  float kdtree_get_pt(std::size_t i, std::size_t dim) const { return (*points)[i][static_cast<Eigen::Index>(dim)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

using Index = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, PointsAdaptor>, PointsAdaptor, 3,
                                                  std::size_t>;

// Keeps the single nearest point, pruning the search at the distance bound
// from the start (cheaper than a k=1 search followed by a distance check).
class NearestWithinResult {
 public:
  explicit NearestWithinResult(float max_squared_distance) : worst_(max_squared_distance) {}
  bool full() const { return found_; }
  float worstDist() const { return worst_; }
  bool addPoint(float dist, std::size_t index) {
    if (dist < worst_) {
      worst_ = dist;
      index_ = index;
      found_ = true;
    }
    return true;
  }
  bool found() const { return found_; }
  std::size_t index() const { return index_; }

 private:
  float worst_;
  std::size_t index_ = 0;
  bool found_ = false;
};

}  // namespace

struct KdTree::Impl {
  Impl(std::vector<Eigen::Vector3f> pts, std::size_t leaf_size)
      : points(std::move(pts)),
        adaptor{&points},
        index(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(leaf_size)) {}
  std::vector<Eigen::Vector3f> points;
  PointsAdaptor adaptor;
  Index index;
};

KdTree::KdTree(std::vector<Eigen::Vector3f> points, std::size_t leaf_size)
    : impl_(std::make_unique<Impl>(std::move(points), leaf_size)) {}
KdTree::~KdTree() = default;
KdTree::KdTree(KdTree&&) noexcept = default;
KdTree& KdTree::operator=(KdTree&&) noexcept = default;

std::size_t KdTree::size() const noexcept { return impl_->points.size(); }
const std::vector<Eigen::Vector3f>& KdTree::points() const noexcept { return impl_->points; }

bool KdTree::nearestWithin(const Eigen::Vector3f& query, float max_squared_distance, Neighbour& out) const {
  if (impl_->points.empty()) return false;
  NearestWithinResult result(max_squared_distance);
  impl_->index.findNeighbors(result, query.data(), nanoflann::SearchParams());
  if (!result.found()) return false;
  out = {result.index(), result.worstDist()};
  return true;
}

std::size_t KdTree::knn(const Eigen::Vector3f& query, std::size_t k, std::vector<Neighbour>& out) const {
  out.clear();
  if (impl_->points.empty() || k == 0) return 0;
  std::size_t indices[64];
  float dists[64];
  std::vector<std::size_t> big_indices;
  std::vector<float> big_dists;
  std::size_t* idx = indices;
  float* dst = dists;
  if (k > 64) {
    big_indices.resize(k);
    big_dists.resize(k);
    idx = big_indices.data();
    dst = big_dists.data();
  }
  const std::size_t found = impl_->index.knnSearch(query.data(), k, idx, dst);
  out.reserve(found);
  for (std::size_t i = 0; i < found; ++i) out.push_back({idx[i], dst[i]});
  return found;
}

std::size_t KdTree::radius(const Eigen::Vector3f& query, float radius, std::vector<Neighbour>& out) const {
  out.clear();
  if (impl_->points.empty()) return 0;
  std::vector<std::pair<std::size_t, float>> matches;
  nanoflann::SearchParams params;
  params.sorted = true;
  impl_->index.radiusSearch(query.data(), radius * radius, matches, params);
  out.reserve(matches.size());
  for (const auto& [index, dist] : matches) out.push_back({index, dist});
  return out.size();
}

}  // namespace tslam::registration
