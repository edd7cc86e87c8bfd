# nn depends on the standard library only (Eigen allowed for GEMM) and knows nothing of shaders.
find_package(Eigen3 REQUIRED NO_MODULE)
file(GLOB SHADETRACE_NN_SOURCES CONFIGURE_DEPENDS *.cpp)
add_library(shadetrace_nn STATIC ${SHADETRACE_NN_SOURCES})
target_link_libraries(shadetrace_nn PUBLIC shadetrace_options Threads::Threads PRIVATE Eigen3::Eigen)
# The generic kernels want `acc += w * x` fused where the target has FMA (see the file's header);
# this comes after shadetrace_options' -ffp-contract=off on the command line. GCC's tuning for
# AMD Zen (-march=native there) splits chains of FMAs into multiplies and adds, up to 128 bits
# on Zen 1 (the scalar tail) and 256 on Zen 2 and 3 (every AVX2 tile): avoid-fma-max-bits=0
# keeps every one fused, so the generic forward gives the same bits on every CPU with FMA.
set_source_files_properties(conv_kernel_generic.cpp PROPERTIES COMPILE_OPTIONS
  "-ffp-contract=fast;$<$<CXX_COMPILER_ID:GNU>:--param=avoid-fma-max-bits=0>")
