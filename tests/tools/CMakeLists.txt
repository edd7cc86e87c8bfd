# mesa_render: the Mesa (OSMesa, llvmpipe/softpipe) reference renderer that the
# conformance tests and bench_render_vs_llvmpipe drive as a subprocess. It lands at
# ${PROJECT_BINARY_DIR}/tests/tools/mesa_render, where those programs look for it.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA IMPORTED_TARGET osmesa)
find_package(PNG)
find_package(CLI11 CONFIG)
if(NOT OSMESA_FOUND OR NOT PNG_FOUND OR NOT CLI11_FOUND)
  message(WARNING "mesa_render not built (needs osmesa, libpng, CLI11): "
                  "the Mesa conformance tests will skip")
  return()
endif()

add_executable(mesa_render mesa_render.cpp shadertoy_wrap.cpp)
target_link_libraries(mesa_render PRIVATE shadetrace_options PkgConfig::OSMESA
  PNG::PNG CLI11::CLI11)
set_target_properties(mesa_render PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

# Building a test binary that drives mesa_render builds mesa_render too.
foreach(consumer compiler_tests runtime_tests apps_tests)
  if(TARGET ${consumer})
    add_dependencies(${consumer} mesa_render)
  endif()
endforeach()
