#include "tslam/registration/feature_matching.hpp"

#include <nanoflann.hpp>

namespace tslam::registration {

namespace {

struct DescriptorAdaptor {
  const std::vector<FpfhDescriptor>* descriptors;
  std::size_t kdtree_get_point_count() const { return descriptors->size(); }
  float kdtree_get_pt(std::size_t i, std::size_t dim) const {
    return (*descriptors)[i][static_cast<Eigen::Index>(dim)];
  }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

using Index = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, DescriptorAdaptor>,
                                                  DescriptorAdaptor, kFpfhSize, std::size_t>;

// Nearest target of every source descriptor (index, squared distance).
std::vector<DescriptorMatch> nearestOfEach(const std::vector<FpfhDescriptor>& queries, const DescriptorTree& tree) {
  std::vector<DescriptorMatch> out(queries.size());
  for (std::size_t i = 0; i < queries.size(); ++i) {
    out[i].source = i;
    tree.nearest(queries[i], out[i].target, out[i].squared_distance);
  }
  return out;
}

}  // namespace

struct DescriptorTree::Impl {
  explicit Impl(std::vector<FpfhDescriptor> d)
      : descriptors(std::move(d)), adaptor{&descriptors}, index(kFpfhSize, adaptor, {10}) {}
  std::vector<FpfhDescriptor> descriptors;
  DescriptorAdaptor adaptor;
  Index index;
};

DescriptorTree::DescriptorTree(std::vector<FpfhDescriptor> descriptors)
    : impl_(std::make_unique<Impl>(std::move(descriptors))) {}
DescriptorTree::~DescriptorTree() = default;
DescriptorTree::DescriptorTree(DescriptorTree&&) noexcept = default;
DescriptorTree& DescriptorTree::operator=(DescriptorTree&&) noexcept = default;

std::size_t DescriptorTree::size() const noexcept { return impl_->descriptors.size(); }

bool DescriptorTree::nearest(const FpfhDescriptor& query, std::size_t& index, float& squared_distance) const {
  if (impl_->descriptors.empty()) return false;
  return impl_->index.knnSearch(query.data(), 1, &index, &squared_distance) == 1;
}

std::vector<DescriptorMatch> matchDescriptors(const std::vector<FpfhDescriptor>& source,
                                              const std::vector<FpfhDescriptor>& target, bool mutual) {
  if (source.empty() || target.empty()) return {};
  const DescriptorTree target_tree(target);
  std::vector<DescriptorMatch> forward = nearestOfEach(source, target_tree);
  if (!mutual) return forward;
  const DescriptorTree source_tree(source);
  const std::vector<DescriptorMatch> backward = nearestOfEach(target, source_tree);
  std::vector<DescriptorMatch> out;
  for (const auto& m : forward)
    if (backward[m.target].target == m.source) out.push_back(m);
  return out;
}

}  // namespace tslam::registration
