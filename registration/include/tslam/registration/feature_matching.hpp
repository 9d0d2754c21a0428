#pragma once
// Correspondences between two descriptor sets: nearest neighbours in FPFH
// space (a nanoflann k-d tree over the 33-D histograms, L2), optionally kept
// only when mutual.
#include <cstddef>
#include <memory>
#include <vector>

#include "tslam/registration/fpfh.hpp"

namespace tslam::registration {

// A static k-d tree over descriptors (its own copy).
class DescriptorTree {
 public:
  explicit DescriptorTree(std::vector<FpfhDescriptor> descriptors);
  ~DescriptorTree();
  DescriptorTree(DescriptorTree&&) noexcept;
  DescriptorTree& operator=(DescriptorTree&&) noexcept;
  DescriptorTree(const DescriptorTree&) = delete;
  DescriptorTree& operator=(const DescriptorTree&) = delete;

  std::size_t size() const noexcept;
  // Index of the nearest descriptor and its squared L2 distance; false when
  // the tree is empty.
  bool nearest(const FpfhDescriptor& query, std::size_t& index, float& squared_distance) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct DescriptorMatch {
  std::size_t source = 0;  // index into the source descriptors
  std::size_t target = 0;  // index into the target descriptors
  float squared_distance = 0.0f;
};

// For each source descriptor its nearest target descriptor; with `mutual`,
// only pairs that are each other's nearest. Ordered by source index.
std::vector<DescriptorMatch> matchDescriptors(const std::vector<FpfhDescriptor>& source,
                                              const std::vector<FpfhDescriptor>& target, bool mutual);

}  // namespace tslam::registration
