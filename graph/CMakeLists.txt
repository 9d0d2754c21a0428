tslam_add_module(graph
  SOURCES
    src/block_system.cpp
    src/g2o_io.cpp
    src/information.cpp
    src/loop_consistency.cpp
    src/initialisation.cpp
    src/lm_solver.cpp
    src/neighbour_search.cpp
    src/ordering.cpp
    src/pose_graph.cpp
    src/residuals.cpp
    src/robust_kernel.cpp
    src/sesync.cpp
  DEPENDS tslam::geometry Eigen3::Eigen nanoflann::nanoflann)

# Optional: CHOLMOD (SuiteSparse) behind Eigen's CholmodSupport for the LM
# step; without it the solver uses Eigen's SimplicialLDLT.
find_path(TSLAM_CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
find_library(TSLAM_CHOLMOD_LIBRARY cholmod)
if(TSLAM_CHOLMOD_INCLUDE_DIR AND TSLAM_CHOLMOD_LIBRARY)
  target_include_directories(tslam_graph SYSTEM PRIVATE ${TSLAM_CHOLMOD_INCLUDE_DIR})
  target_link_libraries(tslam_graph PRIVATE ${TSLAM_CHOLMOD_LIBRARY})
  target_compile_definitions(tslam_graph PRIVATE TSLAM_HAVE_CHOLMOD)
  message(STATUS "graph: sparse Cholesky = CHOLMOD supernodal (${TSLAM_CHOLMOD_LIBRARY})")
else()
  message(STATUS "graph: sparse Cholesky = Eigen SimplicialLDLT (CHOLMOD not found)")
endif()

# Optional: SuiteSparse's AMD as a second candidate ordering (ordering.hpp).
find_path(TSLAM_AMD_INCLUDE_DIR amd.h PATH_SUFFIXES suitesparse)
find_library(TSLAM_AMD_LIBRARY amd)
if(TSLAM_AMD_INCLUDE_DIR AND TSLAM_AMD_LIBRARY)
  target_include_directories(tslam_graph SYSTEM PRIVATE ${TSLAM_AMD_INCLUDE_DIR})
  target_link_libraries(tslam_graph PRIVATE ${TSLAM_AMD_LIBRARY})
  target_compile_definitions(tslam_graph PRIVATE TSLAM_HAVE_SUITESPARSE_AMD)
endif()
