#pragma once
// The block-sparse pattern of the normal equations H dx = -g: square blocks
// of one size (the vertex DoF), upper triangle only (block row <= block
// column, diagonal blocks stored whole), column-major as Eigen's
// SparseMatrix so the Cholesky factorisation reads it without a copy.
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <utility>
#include <vector>

namespace tslam::graph::detail {

// Where one block lives in the value array, and whether the stored block is
// the transpose of the one asked for (lower-triangle request).
struct BlockSlot {
  int offset = -1;  // -1: not stored (a fixed vertex is involved)
  int stride = 0;
  bool transposed = false;
};

class BlockSystem {
 public:
  // pairs: (row block, column block) positions of every nonzero
  // off-diagonal block, any order, duplicates allowed; every diagonal block
  // is added.
  void build(int dof, int blocks, std::vector<std::pair<int, int>> pairs);

  BlockSlot slot(int row_block, int col_block) const;
  int dof() const noexcept { return dof_; }
  int blocks() const noexcept { return blocks_; }
  Eigen::SparseMatrix<double>& matrix() noexcept { return H_; }
  const Eigen::SparseMatrix<double>& matrix() const noexcept { return H_; }
  // Index in the value array of each scalar diagonal entry.
  const std::vector<int>& diagonalIndices() const noexcept { return diagonal_; }

  template <int D>
  static Eigen::Map<Eigen::Matrix<double, D, D>, 0, Eigen::OuterStride<>> block(double* values, const BlockSlot& s) {
    return Eigen::Map<Eigen::Matrix<double, D, D>, 0, Eigen::OuterStride<>>(values + s.offset,
                                                                            Eigen::OuterStride<>(s.stride));
  }

 private:
  int dof_ = 0;
  int blocks_ = 0;
  std::vector<std::vector<int>> rows_of_column_;  // sorted block rows per block column
  Eigen::SparseMatrix<double> H_;
  std::vector<int> diagonal_;
};

}  // namespace tslam::graph::detail
