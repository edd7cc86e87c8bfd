# libFuzzer harnesses, built only with -DSHADETRACE_FUZZ=ON and clang (the top-level
# CMakeLists.txt then adds the sanitizers to everything built). fuzz/README.md says how to run.

# The readers are built from their own sources rather than by linking all of
# shadetrace_runtime and shadetrace_apps: none of them calls the executor, the renderer or
# the training code, which are most of the build time with sanitizers on. Of the compiler
# they need only the trace manifest (EXR headers) and the op names and types it prints.
find_package(TBB REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(PNG REQUIRED)
find_package(glm REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
add_library(shadetrace_fuzz_readers STATIC
  ${PROJECT_SOURCE_DIR}/runtime/whitening.cpp
  ${PROJECT_SOURCE_DIR}/runtime/exr_io.cpp
  ${PROJECT_SOURCE_DIR}/runtime/texture.cpp
  ${PROJECT_SOURCE_DIR}/runtime/image_io.cpp
  ${PROJECT_SOURCE_DIR}/runtime/input_file.cpp
  ${PROJECT_SOURCE_DIR}/runtime/temp_file.cpp
  ${PROJECT_SOURCE_DIR}/runtime/camera_sampler.cpp
  ${PROJECT_SOURCE_DIR}/apps/lib/shader_settings.cpp
  ${PROJECT_SOURCE_DIR}/compiler/trace_manifest.cpp
  ${PROJECT_SOURCE_DIR}/compiler/ir.cpp
  ${PROJECT_SOURCE_DIR}/compiler/scalar_ops.cpp)
target_link_libraries(shadetrace_fuzz_readers
  PUBLIC shadetrace_options TBB::tbb glm::glm ${CMAKE_DL_LIBS}
  PRIVATE OpenEXR::OpenEXR PNG::PNG nlohmann_json::nlohmann_json)
# image_io.cpp loads OpenImageIO through runtime/'s module, built here with the sanitizers.
target_compile_definitions(shadetrace_fuzz_readers PRIVATE SHADETRACE_OIIO_MODULE="$<TARGET_FILE:shadetrace_oiio>")
add_dependencies(shadetrace_fuzz_readers shadetrace_oiio)
target_compile_options(shadetrace_fuzz_readers PRIVATE -fno-math-errno -fno-trapping-math)  # as runtime/

# The checkpoint format and what it loads into; not the layers (seed_net.h).
add_library(shadetrace_fuzz_checkpoint STATIC
  ${PROJECT_SOURCE_DIR}/nn/checkpoint.cpp
  ${PROJECT_SOURCE_DIR}/nn/layer.cpp
  ${PROJECT_SOURCE_DIR}/nn/adam.cpp
  ${PROJECT_SOURCE_DIR}/nn/parallel.cpp
  ${PROJECT_SOURCE_DIR}/nn/tensor.cpp
  ${PROJECT_SOURCE_DIR}/nn/block_cache.cpp)
target_link_libraries(shadetrace_fuzz_checkpoint PUBLIC shadetrace_options Threads::Threads)

set(SHADETRACE_FUZZERS
  frontend_fuzzer:shadetrace_compiler
  settings_fuzzer:shadetrace_fuzz_readers
  checkpoint_fuzzer:shadetrace_fuzz_checkpoint
  whitening_fuzzer:shadetrace_fuzz_readers
  exr_fuzzer:shadetrace_fuzz_readers
  texture_fuzzer:shadetrace_fuzz_readers)
foreach(entry ${SHADETRACE_FUZZERS})
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 name)
  list(GET parts 1 library)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${library})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()

# An ordinary program (no libFuzzer main) that writes the seeds only our writers can make.
add_executable(fuzz_make_seeds make_seeds.cpp)
target_link_libraries(fuzz_make_seeds PRIVATE shadetrace_fuzz_readers shadetrace_fuzz_checkpoint)

add_custom_target(fuzzers DEPENDS frontend_fuzzer settings_fuzzer checkpoint_fuzzer whitening_fuzzer exr_fuzzer
  texture_fuzzer fuzz_make_seeds)
