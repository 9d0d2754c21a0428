tslam_add_module(graph
  SOURCES
    src/block_system.cpp
    src/g2o_io.cpp
    src/initialisation.cpp
    src/lm_solver.cpp
    src/neighbour_search.cpp
    src/pose_graph.cpp
    src/residuals.cpp
    src/robust_kernel.cpp
    src/sesync.cpp
  DEPENDS Eigen3::Eigen nanoflann::nanoflann)
