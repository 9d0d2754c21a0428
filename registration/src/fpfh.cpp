#include "tslam/registration/fpfh.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "parallel.hpp"

namespace tslam::registration {

namespace {

constexpr int kBins = kFpfhBinsPerAngle;

int bin(double value, double low, double high) {
  const int b = static_cast<int>(std::floor((value - low) / (high - low) * kBins));
  return std::clamp(b, 0, kBins - 1);
}

bool hasNormal(const PreparedCloud& cloud, std::size_t i) { return cloud.normals()[i].squaredNorm() > 0.0f; }

// Adds the (alpha, phi, theta) of the pair (i, j) to `histogram` with
// `weight`; false (nothing added) for coincident points or a degenerate frame.
bool addPairFeature(const PreparedCloud& cloud, std::size_t i, std::size_t j, float weight, FpfhDescriptor& histogram) {
  Eigen::Vector3d d = (cloud.positions()[j] - cloud.positions()[i]).cast<double>();
  const double length = d.norm();
  if (length == 0.0) return false;
  d /= length;
  Eigen::Vector3d n_s = cloud.normals()[i].cast<double>(), n_t = cloud.normals()[j].cast<double>();
  // The source is the end whose normal makes the smaller angle with the line.
  if (std::abs(n_t.dot(d)) > std::abs(n_s.dot(d))) {
    std::swap(n_s, n_t);
    d = -d;
  }
  const Eigen::Vector3d& u = n_s;
  Eigen::Vector3d v = u.cross(d);
  const double v_norm = v.norm();
  if (v_norm < 1e-9) return false;
  v /= v_norm;
  const Eigen::Vector3d w = u.cross(v);
  histogram[bin(v.dot(n_t), -1.0, 1.0)] += weight;
  histogram[kBins + bin(u.dot(d), -1.0, 1.0)] += weight;
  histogram[2 * kBins + bin(std::atan2(w.dot(n_t), u.dot(n_t)), -M_PI, M_PI)] += weight;
  return true;
}

// Scales each of the three sub-histograms to sum 100; false if one is empty.
bool normaliseBlocks(FpfhDescriptor& h) {
  for (int b = 0; b < 3; ++b) {
    auto block = h.segment<kBins>(b * kBins);
    const float sum = block.sum();
    if (!(sum > 0.0f)) return false;
    block *= 100.0f / sum;
  }
  return true;
}

// Neighbours with normals within the radius, without the point itself.
void orientedNeighbours(const PreparedCloud& cloud, std::size_t i, float radius, std::vector<KdTree::Neighbour>& out) {
  cloud.tree().radius(cloud.positions()[i], radius, out);
  std::erase_if(out, [&](const KdTree::Neighbour& nb) { return nb.index == i || !hasNormal(cloud, nb.index); });
}

FpfhDescriptor simplifiedHistogram(const PreparedCloud& cloud, std::size_t i,
                                   const std::vector<KdTree::Neighbour>& nbs) {
  FpfhDescriptor h = FpfhDescriptor::Zero();
  for (const auto& nb : nbs) addPairFeature(cloud, i, nb.index, 1.0f, h);
  if (!normaliseBlocks(h)) h.setZero();
  return h;
}

}  // namespace

FpfhFeatures computeFpfh(const PreparedCloud& cloud, const std::vector<std::size_t>& indices,
                         const FpfhConfig& config) {
  if (!(config.radius_m > 0.0)) throw std::invalid_argument("FPFH: radius_m must be positive");
  const std::size_t n = cloud.size();
  for (std::size_t i : indices)
    if (i >= n) throw std::invalid_argument("FPFH: index " + std::to_string(i) + " out of range");
  const auto radius = static_cast<float>(config.radius_m);

  // Neighbourhoods of the requested points, and which points need an SPFH.
  std::vector<std::vector<KdTree::Neighbour>> neighbourhoods(indices.size());
  detail::forEachChunk(indices.size(), config.threads, [&](std::size_t, std::size_t begin, std::size_t end) {
    for (std::size_t k = begin; k < end; ++k)
      if (hasNormal(cloud, indices[k])) orientedNeighbours(cloud, indices[k], radius, neighbourhoods[k]);
  });
  const auto min_neighbours = static_cast<std::size_t>(std::max(config.min_neighbours, 1));
  std::vector<std::ptrdiff_t> slot(n, -1);
  std::vector<std::size_t> needed;
  auto need = [&](std::size_t i) {
    if (slot[i] < 0) slot[i] = static_cast<std::ptrdiff_t>(needed.size()), needed.push_back(i);
  };
  for (std::size_t k = 0; k < indices.size(); ++k) {
    if (neighbourhoods[k].size() < min_neighbours) continue;
    need(indices[k]);
    for (const auto& nb : neighbourhoods[k]) need(nb.index);
  }
  std::vector<FpfhDescriptor> spfh(needed.size());
  detail::forEachChunk(needed.size(), config.threads, [&](std::size_t, std::size_t begin, std::size_t end) {
    std::vector<KdTree::Neighbour> nbs;
    for (std::size_t s = begin; s < end; ++s) {
      orientedNeighbours(cloud, needed[s], radius, nbs);
      spfh[s] = simplifiedHistogram(cloud, needed[s], nbs);
    }
  });

  FpfhFeatures out;
  for (std::size_t k = 0; k < indices.size(); ++k) {
    const auto& nbs = neighbourhoods[k];
    if (nbs.size() < min_neighbours) continue;
    FpfhDescriptor weighted = FpfhDescriptor::Zero();
    for (const auto& nb : nbs) weighted += spfh[slot[nb.index]] / std::sqrt(nb.squared_distance);
    FpfhDescriptor h = spfh[slot[indices[k]]] + weighted / static_cast<float>(nbs.size());
    if (!normaliseBlocks(h)) continue;
    out.indices.push_back(indices[k]);
    out.descriptors.push_back(h);
  }
  return out;
}

namespace {

void checkScales(const std::vector<double>& scales) {
  if (scales.size() < 2) throw std::invalid_argument("FPFH persistence: needs at least two scales");
  bool has_one = false;
  for (std::size_t s = 0; s < scales.size(); ++s) {
    if (!(scales[s] > 0.0) || (s > 0 && !(scales[s] > scales[s - 1])))
      throw std::invalid_argument("FPFH persistence: scales must be positive and ascending");
    has_one |= scales[s] == 1.0;
  }
  if (!has_one) throw std::invalid_argument("FPFH persistence: scales must contain 1");
}

// Distinctive at one scale: farther (L1) from the mean descriptor than
// mean + beta * stddev of the distances. Indexed like features.indices.
std::vector<char> distinctive(const FpfhFeatures& features, double beta) {
  const std::size_t m = features.descriptors.size();
  std::vector<char> out(m, 0);
  if (m == 0) return out;
  Eigen::Matrix<double, kFpfhSize, 1> mean = Eigen::Matrix<double, kFpfhSize, 1>::Zero();
  for (const auto& d : features.descriptors) mean += d.cast<double>();
  mean /= static_cast<double>(m);
  std::vector<double> distance(m);
  double sum = 0.0, sum_sq = 0.0;
  for (std::size_t k = 0; k < m; ++k) {
    distance[k] = (features.descriptors[k].cast<double>() - mean).lpNorm<1>();
    sum += distance[k], sum_sq += distance[k] * distance[k];
  }
  const double mu = sum / static_cast<double>(m);
  const double sigma = std::sqrt(std::max(0.0, sum_sq / static_cast<double>(m) - mu * mu));
  for (std::size_t k = 0; k < m; ++k) out[k] = distance[k] > mu + beta * sigma;
  return out;
}

}  // namespace

FpfhFeatures computePersistentFpfh(const PreparedCloud& cloud, const std::vector<std::size_t>& indices,
                                   const FpfhConfig& config, const PersistenceConfig& persistence) {
  if (!persistence.enabled) return computeFpfh(cloud, indices, config);
  checkScales(persistence.scales);
  // Per point: distinctive at the previous scale / persistent so far.
  const std::size_t n = cloud.size();
  std::vector<char> previous(n, 0), persistent(n, 0);
  FpfhFeatures nominal;
  for (std::size_t s = 0; s < persistence.scales.size(); ++s) {
    FpfhConfig scaled = config;
    scaled.radius_m = config.radius_m * persistence.scales[s];
    FpfhFeatures features = computeFpfh(cloud, indices, scaled);
    const std::vector<char> unique = distinctive(features, persistence.beta);
    std::vector<char> current(n, 0);
    for (std::size_t k = 0; k < features.indices.size(); ++k) {
      const std::size_t i = features.indices[k];
      current[i] = unique[k];
      if (unique[k] && previous[i]) persistent[i] = 1;
    }
    previous = std::move(current);
    if (persistence.scales[s] == 1.0) nominal = std::move(features);
  }
  FpfhFeatures out;
  for (std::size_t k = 0; k < nominal.indices.size(); ++k) {
    if (!persistent[nominal.indices[k]]) continue;
    out.indices.push_back(nominal.indices[k]);
    out.descriptors.push_back(nominal.descriptors[k]);
  }
  return out;
}

}  // namespace tslam::registration
