#pragma once
// The sparse Cholesky behind the LM step. Both take the matrix already
// permuted by our block AMD ordering and read its upper triangle only:
// Eigen's simplicial LDL^T, and for SE(3) graphs, when SuiteSparse was found
// at build time, CHOLMOD's supernodal LL^T through Eigen's CholmodSupport
// (dense kernels over supernodes of 6x6 blocks, where the factorisation's
// work is; on SE(2) graphs the blocks are small and its per-call overhead
// outweighs that, so they stay simplicial).
#include <Eigen/SparseCholesky>

#ifdef TSLAM_HAVE_CHOLMOD
#include <Eigen/CholmodSupport>
#endif

namespace tslam::graph::detail {

class SparseCholesky {
 public:
#ifdef TSLAM_HAVE_CHOLMOD
  SparseCholesky() {
    supernodal_.cholmod().nmethods = 1;
    supernodal_.cholmod().method[0].ordering = CHOLMOD_NATURAL;  // already ordered
  }
#endif
  // block_size: the vertex DoF (3 or 6).
  void analyzePattern(const Eigen::SparseMatrix<double>& H, int block_size) {
#ifdef TSLAM_HAVE_CHOLMOD
    use_supernodal_ = block_size >= 6;
    if (use_supernodal_) return supernodal_.analyzePattern(H);
#endif
    (void)block_size;
    simplicial_.analyzePattern(H);
  }
  // False if the matrix is not positive definite.
  bool factorize(const Eigen::SparseMatrix<double>& H) {
#ifdef TSLAM_HAVE_CHOLMOD
    if (use_supernodal_) {  // CHOLMOD's LL^T fails on a non-positive pivot
      supernodal_.factorize(H);
      return supernodal_.info() == Eigen::Success;
    }
#endif
    simplicial_.factorize(H);
    return simplicial_.info() == Eigen::Success && (simplicial_.vectorD().array() > 0).all();
  }
  template <class Rhs>
  Eigen::MatrixXd solve(const Rhs& b) const {
#ifdef TSLAM_HAVE_CHOLMOD
    if (use_supernodal_) return supernodal_.solve(b);
#endif
    return simplicial_.solve(b);
  }

 private:
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Upper, Eigen::NaturalOrdering<int>> simplicial_;
#ifdef TSLAM_HAVE_CHOLMOD
  bool use_supernodal_ = false;
  Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>, Eigen::Upper> supernodal_;
#endif
};

}  // namespace tslam::graph::detail
