# Each bench/<name>.cpp is one benchmark binary printing the figures it is judged by.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${bench_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(bench_${name} ${src})
  target_link_libraries(bench_${name} PRIVATE shadetrace_apps)
  target_compile_definitions(bench_${name} PRIVATE SHADETRACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SHADETRACE_BINARY_DIR="${PROJECT_BINARY_DIR}")
endforeach()
