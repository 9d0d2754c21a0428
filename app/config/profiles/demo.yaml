# Profile "demo": what `tunnelslam run` surveys without --config: about
# 1.3 km of the simulated ring with its doors, LIDAR only (the camera's
# rendering would triple the simulation time).
sim:
  duration_s: 900.0
  camera: {enabled: false}
