tslam_add_test_suite(tslam_graph_tests
  SOURCES
    test_g2o_io.cpp
    test_information.cpp
    test_initialisation.cpp
    test_loop_consistency.cpp
    test_neighbour_search.cpp
    test_ordering.cpp
    test_pose_graph.cpp
    test_residuals.cpp
    test_sesync.cpp
  DEPENDS tslam::graph)
# test_ordering.cpp reads the solver's internal ordering header.
target_include_directories(tslam_graph_tests PRIVATE ${PROJECT_SOURCE_DIR}/graph/src)

# Benchmarks (not run by CTest). Ceres is an optional peer, never a product dependency.
find_package(Ceres QUIET)
tslam_add_benchmark(tslam_graph_bench_solvers SOURCES bench_graph_solvers.cpp DEPENDS tslam::graph)
if(TARGET tslam_graph_bench_solvers AND Ceres_FOUND)
  target_link_libraries(tslam_graph_bench_solvers PRIVATE Ceres::ceres)
  target_compile_definitions(tslam_graph_bench_solvers PRIVATE TSLAM_HAVE_CERES)
endif()
tslam_add_benchmark(tslam_graph_bench_incremental SOURCES bench_graph_incremental.cpp DEPENDS tslam::graph)
