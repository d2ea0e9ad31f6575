// SPDX-License-Identifier: Apache-2.0
#pragma once
// A SUNDIALS serial N_Vector whose arithmetic runs in this project's optimised code. Debian's
// libsundials 6.4 is compiled without optimisation (-O0: every loop goes through the stack), so its
// vector kernels cost ~200 instructions per 8-element operation; CVODE calls dozens per step. The
// vector keeps the serial layout (N_VGetArrayPointer, the dense solver and CVODE work unchanged) and
// only replaces the operations CVODE uses, including the fused ones; clones inherit them.

#include <nvector/nvector_serial.h>

namespace hehpa::emulator::detail {

/// N_VNew_Serial with the optimised operations installed, or null when out of memory.
N_Vector NewFastSerialVector(sunindextype length, SUNContext context);

}  // namespace hehpa::emulator::detail
