// SPDX-License-Identifier: Apache-2.0
#pragma once
// A SUNMatrix and a direct SUNLinearSolver for the plant's fixed 8x8 Newton system, backed by Eigen's
// fixed-size matrix and partial-pivoting LU. Debian's SUNDIALS is built without optimisation: its
// dense module spends ~2000-3500 instructions on each 8x8 copy, scale-add, factorisation and solve
// (callgrind); the Eigen kernels take ~250 per solve and ~2700 per factorisation, and forming
// A = I - gamma J ourselves (CVodeSetLinSysFn) removes the copies.

#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>

#include "hehpa/emulator/plant_model.h"

namespace hehpa::emulator::detail {

/// A new zero 8x8 SUNMatrix (SUNMATRIX_CUSTOM), or null when out of memory.
SUNMatrix NewEigenMatrix(SUNContext context);
/// The matrix of a SUNMatrix made by NewEigenMatrix.
PlantJacobian& EigenMatrixData(SUNMatrix matrix);

/// A direct linear solver (SUNLINEARSOLVER_DIRECT) for matrices made by NewEigenMatrix, or null.
SUNLinearSolver NewEigenLuSolver(SUNContext context);

}  // namespace hehpa::emulator::detail
