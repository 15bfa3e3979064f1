# talus::openmp: talus with its stages threaded by OpenMP (g++'s libgomp, found by FindOpenMP).
# An INTERFACE target beside talus::talus, so that a program chooses: talus::talus alone compiles
# the same code as the one-thread case. The results are bit for bit the same either way.
option(TALUS_WITH_OPENMP "Provide talus::openmp, the threaded stages (needs OpenMP)" ON)
set(talus_has_openmp OFF)
if(TALUS_WITH_OPENMP)
  find_package(OpenMP COMPONENTS CXX)
  if(OpenMP_CXX_FOUND)
    add_library(talus_openmp INTERFACE)
    add_library(talus::openmp ALIAS talus_openmp)
    set_target_properties(talus_openmp PROPERTIES EXPORT_NAME openmp)
    target_link_libraries(talus_openmp INTERFACE talus OpenMP::OpenMP_CXX)
    install(TARGETS talus_openmp EXPORT talusTargets)
    set(talus_has_openmp ON)
  else()
    message(STATUS "talus: OpenMP not found: talus::openmp is not provided; programs run on one thread")
  endif()
endif()

# The project's own programs: threaded when OpenMP is there, and the same code without it.
function(talus_link_threads target)
  if(TARGET talus::openmp)
    target_link_libraries(${target} PRIVATE talus::openmp)
  else()
    target_link_libraries(${target} PRIVATE talus::talus)
  endif()
endfunction()
