#include "block_system.hpp"

#include <algorithm>
#include <stdexcept>

namespace tslam::graph::detail {

void BlockSystem::build(int dof, int blocks, std::vector<std::pair<int, int>> pairs) {
  dof_ = dof;
  blocks_ = blocks;
  rows_of_column_.assign(blocks, {});
  for (int b = 0; b < blocks; ++b) rows_of_column_[b].push_back(b);
  for (auto [r, c] : pairs) {
    if (r > c) std::swap(r, c);
    if (r != c) rows_of_column_[c].push_back(r);
  }
  std::size_t nnz = 0;
  for (auto& rows : rows_of_column_) {
    std::sort(rows.begin(), rows.end());
    rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
    nnz += rows.size() * dof * dof;
  }
  const int n = blocks * dof;
  H_.resize(n, n);
  H_.resizeNonZeros(static_cast<Eigen::Index>(nnz));
  int* outer = H_.outerIndexPtr();
  int* inner = H_.innerIndexPtr();
  diagonal_.resize(n);
  int k = 0;
  for (int c = 0; c < blocks; ++c) {
    const auto& rows = rows_of_column_[c];
    const int diag_slot = static_cast<int>(std::lower_bound(rows.begin(), rows.end(), c) - rows.begin());
    for (int j = 0; j < dof; ++j) {
      outer[c * dof + j] = k;
      diagonal_[c * dof + j] = k + diag_slot * dof + j;
      for (int r : rows)
        for (int i = 0; i < dof; ++i) inner[k++] = r * dof + i;
    }
  }
  outer[n] = k;
  std::fill(H_.valuePtr(), H_.valuePtr() + nnz, 0.0);
}

BlockSlot BlockSystem::slot(int row_block, int col_block) const {
  BlockSlot s;
  if (row_block < 0 || col_block < 0) return s;
  s.transposed = row_block > col_block;
  if (s.transposed) std::swap(row_block, col_block);
  const auto& rows = rows_of_column_[col_block];
  const auto it = std::lower_bound(rows.begin(), rows.end(), row_block);
  if (it == rows.end() || *it != row_block) throw std::logic_error("graph: block not in the sparsity pattern");
  s.stride = static_cast<int>(rows.size()) * dof_;
  s.offset = H_.outerIndexPtr()[col_block * dof_] + static_cast<int>(it - rows.begin()) * dof_;
  return s;
}

}  // namespace tslam::graph::detail
