// SPDX-License-Identifier: Apache-2.0
#include "eigen_dense_solver.h"

#include <new>

#include <Eigen/LU>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>  // SUNLS_LUFACT_FAIL

namespace hehpa::emulator::detail {
namespace {

struct MatrixContent {
  PlantJacobian A = PlantJacobian::Zero();
};

MatrixContent& Content(SUNMatrix m) { return *static_cast<MatrixContent*>(m->content); }

SUNMatrix_ID MatrixId(SUNMatrix) { return SUNMATRIX_CUSTOM; }
SUNMatrix MatrixClone(SUNMatrix m) { return NewEigenMatrix(m->sunctx); }
void MatrixDestroy(SUNMatrix m) {
  if (m == nullptr) return;
  delete static_cast<MatrixContent*>(m->content);
  m->content = nullptr;
  SUNMatFreeEmpty(m);
}
int MatrixZero(SUNMatrix m) {
  Content(m).A.setZero();
  return SUNMAT_SUCCESS;
}
int MatrixCopy(SUNMatrix from, SUNMatrix to) {
  Content(to).A = Content(from).A;
  return SUNMAT_SUCCESS;
}
int MatrixScaleAdd(realtype c, SUNMatrix a, SUNMatrix b) {  // A = c A + B
  Content(a).A = c * Content(a).A + Content(b).A;
  return SUNMAT_SUCCESS;
}
int MatrixScaleAddI(realtype c, SUNMatrix a) {  // A = c A + I
  Content(a).A = c * Content(a).A + PlantJacobian::Identity();
  return SUNMAT_SUCCESS;
}
int MatrixMatvec(SUNMatrix a, N_Vector x, N_Vector y) {
  Eigen::Map<PlantState>(N_VGetArrayPointer(y)) = Content(a).A * Eigen::Map<const PlantState>(N_VGetArrayPointer(x));
  return SUNMAT_SUCCESS;
}

struct SolverContent {
  Eigen::PartialPivLU<PlantJacobian> lu{kStateSize};
  sunindextype last_flag = 0;
};

SolverContent& Content(SUNLinearSolver s) { return *static_cast<SolverContent*>(s->content); }

SUNLinearSolver_Type SolverType(SUNLinearSolver) { return SUNLINEARSOLVER_DIRECT; }
SUNLinearSolver_ID SolverId(SUNLinearSolver) { return SUNLINEARSOLVER_CUSTOM; }
int SolverInitialize(SUNLinearSolver s) {
  Content(s).last_flag = SUNLS_SUCCESS;
  return SUNLS_SUCCESS;
}
int SolverSetup(SUNLinearSolver s, SUNMatrix a) {
  SolverContent& c = Content(s);
  c.lu.compute(Content(a).A);
  // A zero pivot means a singular Newton matrix: recoverable, CVODE retries with a smaller step.
  c.last_flag = c.lu.matrixLU().diagonal().cwiseAbs().minCoeff() > 0 ? SUNLS_SUCCESS : SUNLS_LUFACT_FAIL;
  return static_cast<int>(c.last_flag);
}
int SolverSolve(SUNLinearSolver s, SUNMatrix, N_Vector x, N_Vector b, realtype) {
  Eigen::Map<PlantState>(N_VGetArrayPointer(x)) =
      Content(s).lu.solve(Eigen::Map<const PlantState>(N_VGetArrayPointer(b)));
  Content(s).last_flag = SUNLS_SUCCESS;
  return SUNLS_SUCCESS;
}
sunindextype SolverLastFlag(SUNLinearSolver s) { return Content(s).last_flag; }
int SolverFree(SUNLinearSolver s) {
  if (s == nullptr) return SUNLS_SUCCESS;
  delete static_cast<SolverContent*>(s->content);
  s->content = nullptr;
  SUNLinSolFreeEmpty(s);
  return SUNLS_SUCCESS;
}

}  // namespace

SUNMatrix NewEigenMatrix(SUNContext context) {
  SUNMatrix m = SUNMatNewEmpty(context);
  if (m == nullptr) return nullptr;
  m->content = new (std::nothrow) MatrixContent();
  if (m->content == nullptr) {
    SUNMatFreeEmpty(m);
    return nullptr;
  }
  m->ops->getid = MatrixId;
  m->ops->clone = MatrixClone;
  m->ops->destroy = MatrixDestroy;
  m->ops->zero = MatrixZero;
  m->ops->copy = MatrixCopy;
  m->ops->scaleadd = MatrixScaleAdd;
  m->ops->scaleaddi = MatrixScaleAddI;
  m->ops->matvec = MatrixMatvec;
  return m;
}

PlantJacobian& EigenMatrixData(SUNMatrix matrix) { return Content(matrix).A; }

SUNLinearSolver NewEigenLuSolver(SUNContext context) {
  SUNLinearSolver s = SUNLinSolNewEmpty(context);
  if (s == nullptr) return nullptr;
  s->content = new (std::nothrow) SolverContent();
  if (s->content == nullptr) {
    SUNLinSolFreeEmpty(s);
    return nullptr;
  }
  s->ops->gettype = SolverType;
  s->ops->getid = SolverId;
  s->ops->initialize = SolverInitialize;
  s->ops->setup = SolverSetup;
  s->ops->solve = SolverSolve;
  s->ops->lastflag = SolverLastFlag;
  s->ops->free = SolverFree;
  return s;
}

}  // namespace hehpa::emulator::detail
