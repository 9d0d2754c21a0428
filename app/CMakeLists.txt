# app/: the paper's method as a library (pipeline/) and the shells around it,
# one library per job (docs/architecture.md draws them). Each library's
# headers stay under include/tslam/app/ so an include names the concept, not
# the folder.
add_subdirectory(evaluation)  # trajectory metrics and files: tslam::evaluation
add_subdirectory(pipeline)    # the 14 steps: tslam::pipeline (Eigen + the four modules only)
add_subdirectory(config)      # YAML schema -> plain config structs: tslam::config
add_subdirectory(export)      # maps, plots, the report: tslam::export
add_subdirectory(survey)      # survey drivers, field log, resume: tslam::survey
add_subdirectory(service)     # the onboard service (systemd watchdog): tslam::service
add_subdirectory(calibration) # sensor motions for hand-eye calibration: tslam::calibration

# Everything but main(), for the test suites.
add_library(tslam_app INTERFACE)
target_link_libraries(tslam_app INTERFACE tslam::pipeline tslam::evaluation tslam::config tslam::export
                                          tslam::survey tslam::service tslam::calibration)
add_library(tslam::app ALIAS tslam_app)

add_subdirectory(cli)         # the tunnelslam executable (thin: parse, call, print)
