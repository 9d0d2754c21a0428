# The paper's method and nothing else: no YAML, CLI, OpenCV, JSON, systemd or
# export code may be linked here (the pipeline is used and tested alone).
tslam_add_module(pipeline
  SOURCES
    src/pipeline.cpp
    src/pipeline_clouds.cpp
    src/pipeline_matching.cpp
    src/continuous_odometry.cpp
    src/door_anchoring.cpp
    src/door_detector.cpp
    src/fault_tolerance.cpp
    src/feature_fallback.cpp
    src/keyframe_selector.cpp
    src/keyframe_store.cpp
    src/loop_closure.cpp
    src/scan_to_cloud.cpp
    src/trajectory_smoothing.cpp
  DEPENDS tslam::hal tslam::estimation tslam::registration tslam::graph tslam::evaluation)
