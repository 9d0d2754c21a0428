// Analytic Jacobians of the g2o-convention errors against central differences
// of the solver's own retraction, and robust kernel weights against rho'.
#include <catch2/catch.hpp>

#include "graph_test_util.hpp"
#include "tslam/graph/residuals.hpp"
#include "tslam/graph/robust_kernel.hpp"

using namespace tslam::graph;

namespace {

template <class Pose, int D, class ErrorFn>
Eigen::Matrix<double, D, D> numericJacobian(const Pose& p, ErrorFn&& error) {
  constexpr double h = 1e-6;
  Eigen::Matrix<double, D, D> J;
  for (int k = 0; k < D; ++k) {
    Eigen::Matrix<double, D, 1> d = Eigen::Matrix<double, D, 1>::Zero();
    d[k] = h;
    J.col(k) = (error(retract(p, d)) - error(retract(p, (-d).eval()))) / (2 * h);
  }
  return J;
}

}  // namespace

TEST_CASE("SE(3) edge Jacobians match numerical differentiation") {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const Se3Pose Ti = toSe3(test::randomPose(rng)), Tj = toSe3(test::randomPose(rng));
    // Measurements near and far from the current relative pose.
    const Eigen::Isometry3d near = fromSe3(Ti).inverse() * fromSe3(Tj) * test::perturbation(rng, 0.1, 0.2);
    const Se3Pose Z = toSe3(trial % 2 ? near : test::randomPose(rng));
    Matrix6d Ji, Jj;
    se3Error(Ti, Tj, Z, &Ji, &Jj);
    const auto Ji_num = numericJacobian<Se3Pose, 6>(Ti, [&](const Se3Pose& p) { return se3Error(p, Tj, Z); });
    const auto Jj_num = numericJacobian<Se3Pose, 6>(Tj, [&](const Se3Pose& p) { return se3Error(Ti, p, Z); });
    INFO("trial " << trial);
    CHECK((Ji - Ji_num).cwiseAbs().maxCoeff() < 1e-6);
    CHECK((Jj - Jj_num).cwiseAbs().maxCoeff() < 1e-6);
  }
}

TEST_CASE("SE(2) edge Jacobians match numerical differentiation") {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int trial = 0; trial < 50; ++trial) {
    const Se2Pose Ti{{u(rng), u(rng)}, u(rng)}, Tj{{u(rng), u(rng)}, u(rng)};
    const Se2Pose Z{{u(rng), u(rng)}, u(rng)};
    Eigen::Matrix3d Ji, Jj;
    se2Error(Ti, Tj, Z, &Ji, &Jj);
    const auto Ji_num = numericJacobian<Se2Pose, 3>(Ti, [&](const Se2Pose& p) { return se2Error(p, Tj, Z); });
    const auto Jj_num = numericJacobian<Se2Pose, 3>(Tj, [&](const Se2Pose& p) { return se2Error(Ti, p, Z); });
    INFO("trial " << trial);
    CHECK((Ji - Ji_num).cwiseAbs().maxCoeff() < 1e-6);
    CHECK((Jj - Jj_num).cwiseAbs().maxCoeff() < 1e-6);
  }
}

TEST_CASE("the SE(3) retraction is the group exponential T Exp(delta)") {
  // Exp of the 4x4 twist matrix by its power series: independent of V(w).
  auto expTwist = [](const Vector6d& d) {
    Eigen::Matrix4d X = Eigen::Matrix4d::Zero();
    X.topLeftCorner<3, 3>() << 0, -d[5], d[4], d[5], 0, -d[3], -d[4], d[3], 0;
    X.topRightCorner<3, 1>() = d.head<3>();
    Eigen::Matrix4d sum = Eigen::Matrix4d::Identity(), term = Eigen::Matrix4d::Identity();
    for (int k = 1; k < 60; ++k) sum += (term = term * X / k);
    return sum;
  };
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const Se3Pose p = toSe3(test::randomPose(rng));
    Vector6d d;
    for (int k = 0; k < 6; ++k) d[k] = (trial < 2 ? 1e-7 : 1.0) * n(rng);  // also the small-angle branch
    const Eigen::Matrix4d expected = fromSe3(p).matrix() * expTwist(d);
    const Se3Pose q = retract(p, d);
    INFO("trial " << trial);
    CHECK((q.t - expected.topRightCorner<3, 1>()).norm() < 1e-9);
    CHECK((q.R - expected.topLeftCorner<3, 3>()).norm() < 1e-9);
    // A one-parameter subgroup: ten steps of delta / 10 land where one step does.
    Se3Pose walked = p;
    for (int k = 0; k < 10; ++k) walked = retract(walked, (d / 10.0).eval());
    CHECK((walked.t - q.t).norm() < 1e-9);
  }
}

TEST_CASE("SE(3) error is g2o's translation in the measurement frame and quaternion vector part") {
  std::mt19937 rng(3);
  const Eigen::Isometry3d Ti = test::randomPose(rng), Tj = test::randomPose(rng), Z = test::randomPose(rng);
  const Vector6d e = se3Error(toSe3(Ti), toSe3(Tj), toSe3(Z));
  const Eigen::Isometry3d E = Z.inverse() * Ti.inverse() * Tj;
  Eigen::Quaterniond q(E.linear());
  if (q.w() < 0) q.coeffs() *= -1;
  CHECK((e.head<3>() - E.translation()).norm() < 1e-12);
  CHECK((e.tail<3>() - q.vec()).norm() < 1e-12);
  CHECK(se3Error(toSe3(Ti), toSe3(Ti * Z), toSe3(Z)).norm() < 1e-12);
}

TEST_CASE("SE(2) error wraps the angle into the half-open interval from -pi to pi") {
  const Se2Pose Ti{{0, 0}, 3.0}, Tj{{0, 0}, -3.0}, Z{{0, 0}, 0.0};
  const Eigen::Vector3d e = se2Error(Ti, Tj, Z);
  CHECK(e.z() == Approx(2 * 3.14159265358979 - 6.0).margin(1e-12));
}

TEST_CASE("robust kernel weights are the derivative of rho which is quadratic near zero") {
  for (KernelType type : {KernelType::kNone, KernelType::kHuber, KernelType::kCauchy, KernelType::kDcs}) {
    const RobustKernel k{type, 1.5};
    INFO(kernelTypeName(type));
    CHECK(k.rho(1e-4) == Approx(1e-4).epsilon(1e-3));
    for (double s : {0.3, 1.0, 2.0, 4.0, 25.0, 400.0}) {
      const double h = 1e-6 * s;
      CHECK(k.weight(s) == Approx((k.rho(s + h) - k.rho(s - h)) / (2 * h)).epsilon(1e-5));
    }
  }
  CHECK(RobustKernel{KernelType::kDcs, 1.0}.weight(100.0) < 0.01);
  CHECK_THROWS_WITH(kernelTypeFromName("tukey"), Catch::Contains("unknown robust kernel 'tukey'"));
}

TEST_CASE("the attitude error's Jacobian matches numerical differentiation, and it ignores heading and position") {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 30; ++trial) {
    const Se3Pose T = toSe3(test::randomPose(rng));
    const Eigen::Vector3d up = (fromSe3(T).linear().transpose() * Eigen::Vector3d::UnitZ() +
                                0.1 * Eigen::Vector3d::Random())
                                   .normalized();
    Eigen::Matrix<double, 2, 6> J;
    attitudeError(T, up, &J);
    Eigen::Matrix<double, 2, 6> J_num;
    for (int k = 0; k < 6; ++k) {
      Vector6d d = Vector6d::Zero();
      d[k] = 1e-6;
      J_num.col(k) = (attitudeError(retract(T, d), up) - attitudeError(retract(T, (-d).eval()), up)) / 2e-6;
    }
    INFO("trial " << trial);
    CHECK((J - J_num).cwiseAbs().maxCoeff() < 1e-6);
    CHECK(J.leftCols<3>().isZero());
  }
  // A heading turn about the world's z changes nothing; a pitch of 0.1 deg
  // reads 0.1 deg.
  Se3Pose T;
  T.R = Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Vector3d up = T.R.transpose() * Eigen::Vector3d::UnitZ();
  Se3Pose turned = T;
  turned.R = Eigen::AngleAxisd(1.3, Eigen::Vector3d::UnitZ()).toRotationMatrix() * T.R;
  turned.t = Eigen::Vector3d(5, -2, 1);
  CHECK(attitudeError(turned, up).norm() < 1e-12);
  Se3Pose pitched = T;
  pitched.R = Eigen::AngleAxisd(0.02 + 0.1 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  CHECK(attitudeError(pitched, up).norm() == Approx(0.1 * M_PI / 180).epsilon(1e-4));
}
