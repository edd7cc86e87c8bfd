# nn depends on the standard library only (Eigen allowed for GEMM) and knows nothing of shaders.
find_package(Eigen3 REQUIRED NO_MODULE)
file(GLOB SHADETRACE_NN_SOURCES CONFIGURE_DEPENDS *.cpp)
add_library(shadetrace_nn STATIC ${SHADETRACE_NN_SOURCES})
target_link_libraries(shadetrace_nn PUBLIC shadetrace_options Threads::Threads PRIVATE Eigen3::Eigen)
# The generic kernels want `acc += w * x` fused where the target has FMA (see the file's header);
# this comes after shadetrace_options' -ffp-contract=off on the command line.
set_source_files_properties(conv_kernel_generic.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=fast)
