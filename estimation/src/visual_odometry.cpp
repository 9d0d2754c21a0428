#include "tslam/estimation/visual_odometry.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

namespace tslam::estimation {

namespace {

// Key points of one frame, with the 3D point behind each (camera frame) where
// the aligned depth has a usable return.
struct FrameFeatures {
  hal::Time stamp{};
  cv::Mat gray;  // CV_32F, for the patch tracking of the next frame's matches
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  std::vector<std::optional<Eigen::Vector3d>> points_camera;
};

// Depth at a sub-pixel position, bilinear between the four neighbours; none
// where one is missing or they straddle a depth edge (more than 5 % apart).
std::optional<double> depthAt(const hal::RgbdFrame& f, const cv::Point2f& px) {
  const auto& K = f.intrinsics;
  const int u0 = static_cast<int>(std::floor(px.x)), v0 = static_cast<int>(std::floor(px.y));
  if (u0 < 0 || v0 < 0 || u0 + 1 >= K.width || v0 + 1 >= K.height) return std::nullopt;
  const double a = px.x - u0, b = px.y - v0;
  auto at = [&](int u, int v) {
    return f.depth[static_cast<std::size_t>(v) * static_cast<std::size_t>(K.width) + static_cast<std::size_t>(u)] *
           K.depth_scale_m;
  };
  const double d00 = at(u0, v0), d10 = at(u0 + 1, v0), d01 = at(u0, v0 + 1), d11 = at(u0 + 1, v0 + 1);
  const double lo = std::min({d00, d10, d01, d11}), hi = std::max({d00, d10, d01, d11});
  if (lo <= 0 || hi > 1.05 * lo) return std::nullopt;
  return (1 - a) * (1 - b) * d00 + a * (1 - b) * d10 + (1 - a) * b * d01 + a * b * d11;
}

std::optional<Eigen::Vector3d> backProject(const hal::RgbdFrame& f, const cv::Point2f& px, const VoConfig& c) {
  const auto& K = f.intrinsics;
  const auto z = depthAt(f, px);
  if (!z || *z < c.min_depth_m || *z > c.max_depth_m) return std::nullopt;
  return Eigen::Vector3d((px.x - K.cx) * *z / K.fx, (px.y - K.cy) * *z / K.fy, *z);
}

cv::Matx33d cameraMatrix(const hal::CameraIntrinsics& K) { return {K.fx, 0, K.cx, 0, K.fy, K.cy, 0, 0, 1}; }

Eigen::Isometry3d toIsometry(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat R_cv;
  cv::Rodrigues(rvec, R_cv);
  Eigen::Matrix3d R;
  cv::cv2eigen(R_cv, R);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  return T;
}

// Reprojection residual of a previous-frame point seen in the current frame.
Eigen::Vector2d reprojectionError(const Eigen::Isometry3d& T_cur_prev, const Eigen::Vector3d& p_prev,
                                  const cv::Point2f& px, const hal::CameraIntrinsics& K) {
  const Eigen::Vector3d p = T_cur_prev * p_prev;
  return {K.fx * p.x() / p.z() + K.cx - px.x, K.fy * p.y() / p.z() + K.cy - px.y};
}

// FAST corners sit on the pixel grid of their pyramid level; the corner's
// sub-pixel position is what makes millimetre motions measurable.
void refineSubPixel(const cv::Mat& gray, std::vector<cv::KeyPoint>& keypoints) {
  if (keypoints.empty()) return;
  std::vector<cv::Point2f> points;
  cv::KeyPoint::convert(keypoints, points);
  cv::cornerSubPix(gray, points, cv::Size(3, 3), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 10, 0.01));
  for (std::size_t i = 0; i < points.size(); ++i) {
    // A refinement that wanders off the key point is not a corner: keep the original.
    if (cv::norm(points[i] - keypoints[i].pt) < 1.5) keypoints[i].pt = points[i];
  }
}

// Inverse-compositional Lucas-Kanade (translation only): moves `px_cur` so
// that the patch around it in `cur` matches the patch around `px_prev` in
// `prev`. Independent corner detections in two frames disagree by a fraction
// of a pixel; tracking the previous point's patch does not. False when the
// patch has no texture in two directions or the solution wanders off.
bool trackPatch(const cv::Mat& prev, const cv::Mat& cur, const cv::Point2f& px_prev, cv::Point2f& px_cur, int window_px,
                double max_shift_px) {
  const cv::Size size(window_px, window_px);
  const float half = 0.5f * static_cast<float>(window_px + 2);
  auto inside = [&](const cv::Mat& img, const cv::Point2f& p) {
    return p.x > half && p.y > half && p.x < static_cast<float>(img.cols) - half &&
           p.y < static_cast<float>(img.rows) - half;
  };
  if (!inside(prev, px_prev) || !inside(cur, px_cur)) return false;
  cv::Mat templ, wide, gx, gy;
  cv::getRectSubPix(prev, cv::Size(window_px + 2, window_px + 2), px_prev, wide, CV_32F);
  templ = wide(cv::Rect(1, 1, window_px, window_px)).clone();
  cv::Sobel(wide, gx, CV_32F, 1, 0, 3, 0.125);
  cv::Sobel(wide, gy, CV_32F, 0, 1, 3, 0.125);
  gx = gx(cv::Rect(1, 1, window_px, window_px));
  gy = gy(cv::Rect(1, 1, window_px, window_px));
  const double hxx = gx.dot(gx), hxy = gx.dot(gy), hyy = gy.dot(gy);
  const double det = hxx * hyy - hxy * hxy;
  // Both eigenvalues of the structure tensor well above zero: a corner.
  if (det <= 1e-3 * (hxx + hyy) * (hxx + hyy) || hxx + hyy <= 0) return false;
  const cv::Point2f start = px_cur;
  cv::Mat patch, diff;
  for (int iteration = 0; iteration < 10; ++iteration) {
    if (!inside(cur, px_cur)) return false;
    cv::getRectSubPix(cur, size, px_cur, patch, CV_32F);
    cv::subtract(patch, templ, diff);
    const double bx = gx.dot(diff), by = gy.dot(diff);
    const auto dx = static_cast<float>((hyy * bx - hxy * by) / det),
               dy = static_cast<float>((hxx * by - hxy * bx) / det);
    px_cur -= cv::Point2f(dx, dy);
    if (cv::norm(px_cur - start) > max_shift_px) return false;
    if (dx * dx + dy * dy < 1e-4f) break;
  }
  return true;
}

// Keeps the correspondences whose reprojection error under T_cur_prev is at most max_px.
void keepWithinError(const Eigen::Isometry3d& T_cur_prev, const hal::CameraIntrinsics& K, double max_px,
                     std::vector<cv::Point3d>& object, std::vector<cv::Point2d>& image) {
  std::size_t kept = 0;
  for (std::size_t i = 0; i < object.size(); ++i) {
    const Eigen::Vector3d X(object[i].x, object[i].y, object[i].z);
    const cv::Point2f px(static_cast<float>(image[i].x), static_cast<float>(image[i].y));
    if (reprojectionError(T_cur_prev, X, px, K).norm() <= max_px) {
      object[kept] = object[i];
      image[kept] = image[i];
      ++kept;
    }
  }
  object.resize(kept);
  image.resize(kept);
}

// Gauss-Newton information of the pose (left perturbation of T_cur_prev,
// (translation, rotation)) from the projection Jacobians; sum_sq_px: the
// squared reprojection errors' sum.
Matrix6d projectionInformation(const Eigen::Isometry3d& T_cur_prev, const hal::CameraIntrinsics& K,
                               const std::vector<cv::Point3d>& object, const std::vector<cv::Point2d>& image,
                               double& sum_sq_px) {
  Matrix6d information = Matrix6d::Zero();
  sum_sq_px = 0.0;
  for (std::size_t i = 0; i < object.size(); ++i) {
    const Eigen::Vector3d X(object[i].x, object[i].y, object[i].z);
    const Eigen::Vector3d p = T_cur_prev * X;
    Eigen::Matrix<double, 2, 3> du_dp;
    du_dp << K.fx / p.z(), 0, -K.fx * p.x() / (p.z() * p.z()), 0, K.fy / p.z(), -K.fy * p.y() / (p.z() * p.z());
    Eigen::Matrix<double, 3, 6> dp_dxi;
    dp_dxi << Eigen::Matrix3d::Identity(), -geometry::skew(p);
    const Eigen::Matrix<double, 2, 6> J = du_dp * dp_dxi;
    information += J.transpose() * J;
    const cv::Point2f px(static_cast<float>(image[i].x), static_cast<float>(image[i].y));
    sum_sq_px += reprojectionError(T_cur_prev, X, px, K).squaredNorm();
  }
  return information;
}

}  // namespace

struct VisualOdometry::Impl {
  VoConfig config;
  cv::Ptr<cv::ORB> orb;
  cv::BFMatcher matcher{cv::NORM_HAMMING};
  std::optional<FrameFeatures> previous;

  explicit Impl(VoConfig c) : config(c) {
    orb = cv::ORB::create(config.max_features, 1.2f, config.pyramid_levels, 31, 0, 2, cv::ORB::HARRIS_SCORE, 31,
                          config.fast_threshold);
  }

  FrameFeatures extract(const hal::RgbdFrame& frame) const {
    const auto& K = frame.intrinsics;
    const cv::Mat rgb(K.height, K.width, CV_8UC3, const_cast<std::uint8_t*>(frame.rgb.data()));
    cv::Mat gray;
    cv::cvtColor(rgb, gray, cv::COLOR_RGB2GRAY);
    FrameFeatures f;
    f.stamp = frame.stamp;
    orb->detectAndCompute(gray, cv::noArray(), f.keypoints, f.descriptors);
    refineSubPixel(gray, f.keypoints);
    gray.convertTo(f.gray, CV_32F);
    f.points_camera.reserve(f.keypoints.size());
    for (const auto& kp : f.keypoints) f.points_camera.push_back(backProject(frame, kp.pt, config));
    return f;
  }

  // Matches previous -> current with Lowe's ratio test, keeping those whose
  // previous key point has depth.
  std::vector<std::pair<int, int>> match(const FrameFeatures& prev, const FrameFeatures& cur) {
    std::vector<std::vector<cv::DMatch>> knn;
    matcher.knnMatch(prev.descriptors, cur.descriptors, knn, 2);
    std::vector<std::pair<int, int>> pairs;
    for (const auto& m : knn) {
      if (m.size() < 2 || m[0].distance > config.ratio_test * m[1].distance) continue;
      if (prev.points_camera[static_cast<std::size_t>(m[0].queryIdx)]) pairs.emplace_back(m[0].queryIdx, m[0].trainIdx);
    }
    return pairs;
  }

  VoResult estimate(const FrameFeatures& prev, const FrameFeatures& cur, const hal::CameraIntrinsics& K);
};

VoResult VisualOdometry::Impl::estimate(const FrameFeatures& prev, const FrameFeatures& cur,
                                        const hal::CameraIntrinsics& K) {
  VoResult r;
  r.features = static_cast<int>(cur.keypoints.size());
  const auto min_features = static_cast<std::size_t>(config.min_features);
  if (cur.keypoints.size() < min_features || prev.keypoints.size() < min_features) {
    r.reason = "texture-poor: " + std::to_string(std::min(cur.keypoints.size(), prev.keypoints.size())) +
               " key points, fewer than min_features " + std::to_string(config.min_features);
    return r;
  }
  const auto pairs = match(prev, cur);
  r.matches = static_cast<int>(pairs.size());
  if (r.matches < config.min_inliers) {
    r.reason = "too few matches with depth: " + std::to_string(r.matches);
    return r;
  }
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (const auto& [p, c] : pairs) {
    const Eigen::Vector3d& X = *prev.points_camera[static_cast<std::size_t>(p)];
    object.emplace_back(X.x(), X.y(), X.z());
    cv::Point2f px = cur.keypoints[static_cast<std::size_t>(c)].pt;
    if (config.track_window_px > 0 && !trackPatch(prev.gray, cur.gray, prev.keypoints[static_cast<std::size_t>(p)].pt,
                                                  px, config.track_window_px, config.track_max_shift_px)) {
      px = cur.keypoints[static_cast<std::size_t>(c)].pt;  // keep the detection; RANSAC judges it
    }
    image.emplace_back(px);
  }
  cv::Mat rvec, tvec;
  std::vector<int> ransac_inliers;
  const bool found = cv::solvePnPRansac(object, image, cameraMatrix(K), cv::noArray(), rvec, tvec, false,
                                        config.ransac_iterations, static_cast<float>(config.ransac_reprojection_px),
                                        config.ransac_confidence, ransac_inliers, cv::SOLVEPNP_EPNP);
  if (!found || static_cast<int>(ransac_inliers.size()) < config.min_inliers) {
    r.reason = "RANSAC found " + std::to_string(ransac_inliers.size()) + " inliers, fewer than min_inliers " +
               std::to_string(config.min_inliers);
    return r;
  }
  // Refine on the RANSAC inliers, then the error filter, then refine again.
  std::vector<cv::Point3d> obj_in;
  std::vector<cv::Point2d> img_in;
  for (int i : ransac_inliers) {
    obj_in.push_back(object[static_cast<std::size_t>(i)]);
    img_in.push_back(image[static_cast<std::size_t>(i)]);
  }
  cv::solvePnPRefineLM(obj_in, img_in, cameraMatrix(K), cv::noArray(), rvec, tvec);
  Eigen::Isometry3d T_cur_prev = toIsometry(rvec, tvec);
  std::vector<cv::Point3d> obj_kept = obj_in;
  std::vector<cv::Point2d> img_kept = img_in;
  keepWithinError(T_cur_prev, K, config.error_filter_px, obj_kept, img_kept);
  r.inliers = static_cast<int>(obj_kept.size());
  if (r.inliers < config.min_inliers) {
    r.reason = "error filter left " + std::to_string(r.inliers) + " correspondences, fewer than min_inliers " +
               std::to_string(config.min_inliers);
    return r;
  }
  cv::solvePnPRefineLM(obj_kept, img_kept, cameraMatrix(K), cv::noArray(), rvec, tvec);
  T_cur_prev = toIsometry(rvec, tvec);

  double sum_sq = 0.0;
  const Matrix6d information = projectionInformation(T_cur_prev, K, obj_kept, img_kept, sum_sq);
  const double dof = std::max(1.0, 2.0 * static_cast<double>(obj_kept.size()) - 6.0);
  r.rms_error_px = std::sqrt(sum_sq / static_cast<double>(obj_kept.size()));
  const double sigma2 = std::max(sum_sq / dof, config.pixel_sigma_floor_px * config.pixel_sigma_floor_px);
  const Eigen::FullPivLU<Matrix6d> lu(information);
  if (!lu.isInvertible()) {
    r.reason = "degenerate geometry: the correspondences do not constrain all six degrees of freedom";
    return r;
  }
  // Exp(e) T_cur_prev = (T_prev_cur Exp(-e))^-1: the same covariance serves
  // the right perturbation of T_prev_cur.
  VoIncrement inc;
  inc.stamp_from = prev.stamp;
  inc.stamp = cur.stamp;
  inc.T_from_to_camera = T_cur_prev.inverse();
  inc.covariance = lu.inverse() * sigma2 * config.covariance_inflation;
  inc.covariance = 0.5 * (inc.covariance + inc.covariance.transpose()).eval();
  r.increment = inc;
  return r;
}

VisualOdometry::VisualOdometry(VoConfig config) : impl_(std::make_unique<Impl>(config)) {}
VisualOdometry::~VisualOdometry() = default;
VisualOdometry::VisualOdometry(VisualOdometry&&) noexcept = default;
VisualOdometry& VisualOdometry::operator=(VisualOdometry&&) noexcept = default;

VoResult VisualOdometry::process(const hal::RgbdFrame& frame) {
  const auto& K = frame.intrinsics;
  if (!frame.valid() || K.fx <= 0 || K.fy <= 0 || !(K.depth_scale_m > 0)) {
    impl_->previous.reset();
    VoResult r;
    r.reason = "invalid frame: image/depth sizes do not match the intrinsics, or non-positive focal length/depth scale";
    return r;
  }
  FrameFeatures current = impl_->extract(frame);
  VoResult r;
  if (!impl_->previous) {
    r.features = static_cast<int>(current.keypoints.size());
    r.reason = "first frame: kept as the reference";
  } else if (current.stamp <= impl_->previous->stamp) {
    r.reason = "frame not after the previous one (zero-length interval or time going backwards)";
  } else {
    r = impl_->estimate(*impl_->previous, current, K);
  }
  impl_->previous = std::move(current);
  return r;
}

void VisualOdometry::reset() { impl_->previous.reset(); }

const VoConfig& VisualOdometry::config() const noexcept { return impl_->config; }

}  // namespace tslam::estimation
