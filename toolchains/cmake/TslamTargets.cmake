# Helpers shared by every module's CMakeLists.txt.

# Warnings for our own targets only (never for third-party headers).
function(tslam_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  if(TSLAM_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# tslam_add_module(<name> SOURCES ... DEPENDS ...)
# Defines library tslam_<name> with alias tslam::<name>, public headers in
# <name>/include (as tslam/<name>/...).
function(tslam_add_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPENDS;PRIVATE_DEPENDS" ${ARGN})
  if(NOT ARG_SOURCES)  # header-only so far
    add_library(tslam_${name} INTERFACE)
    target_include_directories(tslam_${name} INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
    target_link_libraries(tslam_${name} INTERFACE ${ARG_DEPENDS})
    add_library(tslam::${name} ALIAS tslam_${name})
    return()
  endif()
  add_library(tslam_${name} ${ARG_SOURCES})
  add_library(tslam::${name} ALIAS tslam_${name})
  target_include_directories(tslam_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(tslam_${name} PUBLIC ${ARG_DEPENDS} PRIVATE ${ARG_PRIVATE_DEPENDS})
  tslam_set_warnings(tslam_${name})
endfunction()
