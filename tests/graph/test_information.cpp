// Information matrices that are not positive semi-definite: each policy's
// repair, and a graph file full of them that loads and converges.
#include <Eigen/Eigenvalues>
#include <catch2/catch.hpp>
#include <sstream>

#include "graph_test_util.hpp"
#include "tslam/graph/g2o_io.hpp"
#include "tslam/graph/information.hpp"

using namespace tslam::graph;

namespace {

// Q diag(100, 100, 100, 50, 50, -30) Q^T: one direction of negative weight.
Matrix6d indefiniteInformation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Matrix6d A;
  for (int k = 0; k < 36; ++k) A.data()[k] = n(rng);
  const Eigen::HouseholderQR<Matrix6d> qr(A);
  const Matrix6d Q = qr.householderQ();
  Vector6d eigenvalues;
  eigenvalues << 100, 100, 100, 50, 50, -30;
  const Matrix6d M = Q * eigenvalues.asDiagonal() * Q.transpose();
  return 0.5 * (M + M.transpose());
}

// The noisy ring as g2o text, every third edge's information replaced by
// an indefinite one; the vertices start perturbed off the truth.
std::string ringWithIndefiniteEdges(std::size_t& replaced, test::RingGraph& ring) {
  std::mt19937 rng(11);
  ring = test::ringGraph(40, Dimension::kSE3, rng, 0.002, 0.001);
  for (const Vertex& v : ring.graph.vertices())
    if (v.id != 0) ring.graph.setEstimate(v.id, v.T_world_vertex * test::perturbation(rng, 0.3, 0.05));
  ring.graph.setFixed(0, true);
  std::stringstream text;
  writeG2o(text, ring.graph);
  std::string out, line;
  replaced = 0;
  for (std::size_t edge = 0; std::getline(text, line);) {
    if (line.rfind("EDGE_SE3:QUAT", 0) == 0 && edge++ % 3 == 0) {
      std::istringstream fields(line);
      std::string field, head;
      for (int k = 0; k < 10 && fields >> field; ++k) head += field + ' ';
      const Matrix6d info = indefiniteInformation(rng);
      std::ostringstream rewritten;
      rewritten.precision(17);
      rewritten << head;
      for (int r = 0; r < 6; ++r)
        for (int c = r; c < 6; ++c) rewritten << ' ' << info(r, c);
      line = rewritten.str();
      ++replaced;
    }
    out += line + '\n';
  }
  return out;
}

double minEigenvalue(const Matrix6d& M) { return Eigen::SelfAdjointEigenSolver<Matrix6d>(M).eigenvalues().minCoeff(); }

}  // namespace

TEST_CASE("nearest-psd sets the negative eigenvalues to zero and keeps the rest") {
  std::mt19937 rng(3);
  const Matrix6d bad = indefiniteInformation(rng);
  REQUIRE(informationDefect(bad, 6) == "is not positive semi-definite");
  const Matrix6d fixed = repairedInformation(bad, 6, InformationPolicy::kNearestPsd);
  CHECK(informationDefect(fixed, 6).empty());
  Vector6d eigenvalues = Eigen::SelfAdjointEigenSolver<Matrix6d>(fixed).eigenvalues();
  CHECK(eigenvalues(0) == Approx(0.0).margin(1e-9));
  CHECK(eigenvalues(1) == Approx(50.0));
  CHECK(eigenvalues(5) == Approx(100.0));
  // The nearest in the Frobenius norm: the distance is the dropped eigenvalue.
  CHECK((fixed - bad).norm() == Approx(30.0));
  // A PSD matrix is its own projection.
  CHECK(repairedInformation(fixed, 6, InformationPolicy::kNearestPsd).isApprox(fixed, 1e-12));
}

TEST_CASE("isotropic replaces each block by its mean eigenvalue, SE(2) blocks are (x, y | theta)") {
  std::mt19937 rng(5);
  const Matrix6d iso = repairedInformation(indefiniteInformation(rng), 6, InformationPolicy::kIsotropic);
  CHECK(informationDefect(iso, 6).empty());
  CHECK(iso(0, 0) == Approx(iso(2, 2)));
  CHECK(iso(3, 3) == Approx(iso(5, 5)));
  CHECK((iso - Matrix6d(iso.diagonal().asDiagonal())).norm() == 0.0);
  CHECK(minEigenvalue(iso) >= 0.0);

  Matrix6d planar = Matrix6d::Identity();
  planar.topLeftCorner<3, 3>() << 4, 0, 0, 0, -2, 0, 0, 0, 9;
  const Matrix6d p = repairedInformation(planar, 3, InformationPolicy::kIsotropic);
  CHECK(p(0, 0) == Approx(2.0));  // (4 + 0) / 2
  CHECK(p(1, 1) == Approx(2.0));
  CHECK(p(2, 2) == Approx(9.0));
  CHECK(informationPolicyFromName("nearest-psd") == InformationPolicy::kNearestPsd);
  CHECK_THROWS_WITH(informationPolicyFromName("clip"), Catch::Contains("reject, nearest-psd, isotropic"));
}

TEST_CASE("a graph with indefinite information loads (counted, noted) and converges, reject names the line") {
  std::size_t replaced = 0;
  test::RingGraph ring;
  const std::string text = ringWithIndefiniteEdges(replaced, ring);
  REQUIRE(replaced > 10);

  std::istringstream in(text);
  G2oFile file = readG2o(in, "indefinite.g2o");  // default: nearest-psd
  CHECK(file.repaired_information == replaced);
  REQUIRE(file.notes.size() == 1);
  CHECK_THAT(file.notes[0], Catch::Contains(std::to_string(replaced) + " of ") &&
                                Catch::Contains("not positive semi-definite") && Catch::Contains("nearest-psd"));
  for (const Edge& e : file.graph.edges()) CHECK(informationDefect(e.information, 6).empty());
  const double start_error = test::maxTranslationError(file.graph, ring.truth);
  const OptimizeSummary s = file.graph.optimize();
  CHECK(s.termination != Termination::kNoProgress);
  CHECK(s.termination != Termination::kLinearSolverFailed);
  CHECK(s.chi2_final < 1e-2 * s.chi2_initial);
  CHECK(test::maxTranslationError(file.graph, ring.truth) < 0.1);
  CHECK(start_error > 0.3);

  std::istringstream iso_in(text);
  G2oFile iso = readG2o(iso_in, "indefinite.g2o", {InformationPolicy::kIsotropic});
  CHECK(iso.repaired_information == replaced);
  iso.graph.optimize();
  CHECK(test::maxTranslationError(iso.graph, ring.truth) < 0.1);

  std::istringstream reject_in(text);
  // The first edge line follows the 40 vertex lines.
  CHECK_THROWS_WITH(readG2o(reject_in, "indefinite.g2o", {InformationPolicy::kReject}),
                    Catch::Contains("indefinite.g2o:41:") && Catch::Contains("not positive semi-definite"));
}
