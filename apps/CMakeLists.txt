find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
# lib/: what every app shares; lib/image/: image metrics, plots and generated textures;
# lib/learn/: the learning tasks (data, training, evaluation); lib/sim/: the simulation task
# (boids: trajectories, model, training, evaluation); lib/simplify/: automatic shader
# simplification (graph edits, Ceres fits, the search); shadec/: shadec's commands.
find_package(Ceres REQUIRED)
file(GLOB SHADETRACE_APPS_SOURCES CONFIGURE_DEPENDS lib/*.cpp lib/image/*.cpp lib/learn/*.cpp lib/sim/*.cpp lib/simplify/*.cpp shadec/*.cpp)
add_library(shadetrace_apps STATIC ${SHADETRACE_APPS_SOURCES})
target_link_libraries(shadetrace_apps PUBLIC shadetrace_runtime shadetrace_nn shadetrace_compiler
  CLI11::CLI11 nlohmann_json::nlohmann_json)
target_link_libraries(shadetrace_apps PRIVATE Ceres::ceres)
# MPI is optional: without it train runs as one process (apps/lib/learn/ranks.h).
find_package(MPI COMPONENTS C)
if(MPI_C_FOUND)
  target_link_libraries(shadetrace_apps PUBLIC MPI::MPI_C)
  target_compile_definitions(shadetrace_apps PRIVATE SHADETRACE_HAVE_MPI)
endif()

foreach(app shadec train infer texgen gallery denoise_report)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${app}.cpp)
    add_executable(${app} ${app}.cpp)
    target_link_libraries(${app} PRIVATE shadetrace_apps)
  endif()
endforeach()

# The suite's large textures (shaders/README.md) are made here rather than committed. They
# depend on the generator's source, not on texgen's binary, so relinking texgen after an
# unrelated change does not remake them.
set(SUITE_BUILT_TEXTURES brick_normal.png venice_noise.png venice_material.png venice_light.png)
list(TRANSFORM SUITE_BUILT_TEXTURES PREPEND ${PROJECT_SOURCE_DIR}/shaders/textures/)
add_custom_command(
  OUTPUT ${SUITE_BUILT_TEXTURES}
  COMMAND texgen --only built --out ${PROJECT_SOURCE_DIR}/shaders/textures
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lib/image/texture_gen.cpp ${CMAKE_CURRENT_SOURCE_DIR}/lib/image/texture_gen.h
  COMMENT "Generating the shader suite's large textures (texgen --only built)"
  VERBATIM)
add_custom_target(suite_textures ALL DEPENDS ${SUITE_BUILT_TEXTURES})
add_dependencies(suite_textures texgen)
