# Profile "planar": a 2D scanner on a ground robot with wheel odometry and no
# IMU (CARMEN logs, `tunnelslam run --carmen`). Applied over the built-in
# defaults, under the user's --config. The laser's extrinsic comes from the
# log itself, not from here.
pipeline:
  cloud_source: lidar
  deskew: false          # CARMEN scans carry no per-point times
  accumulate_scans: 1    # a 2D scan is dense along its line: one scan per keyframe
  keyframes: {distance_m: 0.5, angle_deg: 10.0, interval_s: 0.0}
  doors: {enabled: false}
  fault_tolerance:
    near_m: 0.05
    far_m: 50.0
    max_ekf_disagreement_m: 0.5
    max_ekf_disagreement_deg: 10.0
    # The relative gate off (a chi-square nothing reaches): these robots'
    # odometry is worse than its per-metre sigmas say, and the gate then
    # threw good matches away; the absolute limits above stay.
    max_ekf_disagreement_chi2: 1.0e12
    edge_sigma_floor_m: 0.02
  degeneracy:            # wheel odometry: a few percent of the distance, degrees per metre in yaw
    odom_sigma_per_m: 0.05
    odom_sigma_deg_per_m: 2.0
  gravity_prior: true
  gravity_prior_sigma_floor_deg: 0.1
registration:
  method: icp
  sampling: {voxel_m: 0.05, remove_floor: false}
  normals: {planar: true, k_neighbours: 10, radius_m: 0.5, min_neighbours: 4}
  icp:
    metric: point_to_plane
    # No normal-angle check: it is for 3D views that overlap in part, and a
    # 2D scan sees each wall from one side.
    max_normal_angle_deg: 180.0
    max_correspondence_distance_m: 0.3
    kernel_scale_m: 0.05
    residual_sigma_m: 0.02
graph:
  neighbours: {k: 5, radius_m: 5.0}
# No IMU: the EKF runs on the odometry poses alone; the start is level and the
# planar odometry keeps it so (its out-of-plane doubt is tiny).
estimation:
  ekf: {initial_attitude_sigma_rad: 1.0e-4}
  odometry_pose: {out_of_plane_sigma_m: 1.0e-4, out_of_plane_sigma_rad: 1.0e-5}
