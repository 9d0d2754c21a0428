# Sensor-to-robot calibration's sensor side: scan-matched sensor motions
# paired with the reference's (the solvers are estimation/calibration's).
tslam_add_module(calibration
  DEPENDS tslam::estimation tslam::registration tslam::hal)
