#include "tslam/graph/neighbour_search.hpp"

#include <algorithm>
#include <nanoflann.hpp>

namespace tslam::graph {

struct KeyframeIndex::Tree {
  // nanoflann dataset adaptor over the indexed positions.
  struct Points {
    std::vector<Eigen::Vector3d> p;
    std::size_t kdtree_get_point_count() const { return p.size(); }
    double kdtree_get_pt(std::size_t i, std::size_t d) const { return p[i][static_cast<Eigen::Index>(d)]; }
    template <class Box>
    bool kdtree_get_bbox(Box&) const {
      return false;
    }
  };
  using KdTree =
      nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Points>, Points, 3, std::size_t>;

  Points indexed;  // in the tree
  std::vector<VertexId> indexed_ids;
  std::vector<Eigen::Vector3d> pending;  // added since the last rebuild
  std::vector<VertexId> pending_ids;
  std::unique_ptr<KdTree> kdtree;

  // Candidates (id, squared distance) from the tree, the k_tree nearest or
  // all within radius_sq, plus every pending point.
  std::vector<std::pair<VertexId, double>> candidates(const Eigen::Vector3d& q, std::size_t k_tree,
                                                      double radius_sq) const {
    std::vector<std::pair<VertexId, double>> out;
    if (kdtree && !indexed.p.empty()) {
      if (radius_sq > 0) {
        std::vector<std::pair<std::size_t, double>> hits;
        kdtree->radiusSearch(q.data(), radius_sq, hits, nanoflann::SearchParams());
        for (const auto& [i, d2] : hits) out.emplace_back(indexed_ids[i], d2);
      } else {
        const std::size_t k = std::min(k_tree, indexed.p.size());
        std::vector<std::size_t> idx(k);
        std::vector<double> d2(k);
        const std::size_t found = kdtree->knnSearch(q.data(), k, idx.data(), d2.data());
        for (std::size_t m = 0; m < found; ++m) out.emplace_back(indexed_ids[idx[m]], d2[m]);
      }
    }
    for (std::size_t m = 0; m < pending.size(); ++m) {
      const double d2 = (pending[m] - q).squaredNorm();
      if (radius_sq <= 0 || d2 <= radius_sq) out.emplace_back(pending_ids[m], d2);
    }
    return out;
  }
};

KeyframeIndex::KeyframeIndex() : tree_(std::make_unique<Tree>()) {}
KeyframeIndex::~KeyframeIndex() = default;
KeyframeIndex::KeyframeIndex(KeyframeIndex&&) noexcept = default;
KeyframeIndex& KeyframeIndex::operator=(KeyframeIndex&&) noexcept = default;

void KeyframeIndex::rebuild(const PoseGraph& graph) {
  Tree& t = *tree_;
  t.indexed.p.clear();
  t.indexed_ids.clear();
  t.pending.clear();
  t.pending_ids.clear();
  for (const Vertex& v : graph.vertices()) {
    t.indexed.p.push_back(v.T_world_vertex.translation());
    t.indexed_ids.push_back(v.id);
  }
  t.kdtree = std::make_unique<Tree::KdTree>(3, t.indexed, nanoflann::KDTreeSingleIndexAdaptorParams(10));
}

void KeyframeIndex::add(VertexId id, const Eigen::Vector3d& p_world) {
  tree_->pending.push_back(p_world);
  tree_->pending_ids.push_back(id);
}

std::size_t KeyframeIndex::size() const { return tree_->indexed.p.size() + tree_->pending.size(); }

namespace {

std::vector<Neighbour> bestOf(std::vector<std::pair<VertexId, double>> candidates, std::size_t k,
                              const std::unordered_set<VertexId>& exclude) {
  std::erase_if(candidates, [&](const auto& c) { return exclude.count(c.first) != 0; });
  std::sort(candidates.begin(), candidates.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
  std::vector<Neighbour> out;
  for (std::size_t m = 0; m < std::min(k, candidates.size()); ++m)
    out.push_back({candidates[m].first, std::sqrt(candidates[m].second)});
  return out;
}

}  // namespace

std::vector<Neighbour> KeyframeIndex::nearest(const Eigen::Vector3d& p_world, std::size_t k,
                                              const std::unordered_set<VertexId>& exclude) const {
  // Asking the tree for k + |exclude| guarantees k survivors when they exist.
  return bestOf(tree_->candidates(p_world, k + exclude.size(), 0.0), k, exclude);
}

std::vector<Neighbour> KeyframeIndex::withinRadius(const Eigen::Vector3d& p_world, double radius_m, std::size_t max_k,
                                                   const std::unordered_set<VertexId>& exclude) const {
  if (!(radius_m > 0)) return {};
  return bestOf(tree_->candidates(p_world, 0, radius_m * radius_m), max_k, exclude);
}

}  // namespace tslam::graph
