// SPDX-License-Identifier: MIT
// Which kernels nn runs, chosen once at run time from the CPU (not from the build's -march):
// the AVX-512 kernels where the CPU has AVX-512 F/VL/BW/DQ, the generic ones (GCC vector
// extensions, compiled for the build's target ISA) elsewhere. SHADETRACE_SIMD=generic in the
// environment forces the generic kernels, so both paths can be run and compared on one machine.
#pragma once

namespace st::kernel {

enum class Isa { Generic, Avx512 };

/// Whether this CPU can run the AVX-512 kernels.
bool cpu_has_avx512();

/// The kernels in use: set_isa's choice, else SHADETRACE_SIMD, else the best the CPU has.
Isa active_isa();

/// Forces a path (tests, benches). Throws std::invalid_argument for Avx512 on a CPU without it.
void set_isa(Isa isa);

const char* isa_name(Isa isa);

}  // namespace st::kernel
