// SPDX-License-Identifier: Apache-2.0
#include "fast_serial_vector.h"

#include <algorithm>
#include <cmath>

namespace hehpa::emulator::detail {
namespace {

// Element access for the serial content layout.
inline sunindextype Length(N_Vector v) { return NV_LENGTH_S(v); }
inline realtype* Data(N_Vector v) { return NV_DATA_S(v); }

void LinearSum(realtype a, N_Vector x, realtype b, N_Vector y, N_Vector z) {
  const realtype *xd = Data(x), *yd = Data(y);
  realtype* zd = Data(z);
  for (sunindextype i = 0, n = Length(x); i < n; ++i) zd[i] = a * xd[i] + b * yd[i];
}
void Const(realtype c, N_Vector z) { std::fill_n(Data(z), Length(z), c); }
void Prod(N_Vector x, N_Vector y, N_Vector z) {
  for (sunindextype i = 0, n = Length(x); i < n; ++i) Data(z)[i] = Data(x)[i] * Data(y)[i];
}
void Div(N_Vector x, N_Vector y, N_Vector z) {
  for (sunindextype i = 0, n = Length(x); i < n; ++i) Data(z)[i] = Data(x)[i] / Data(y)[i];
}
void Scale(realtype c, N_Vector x, N_Vector z) {
  for (sunindextype i = 0, n = Length(x); i < n; ++i) Data(z)[i] = c * Data(x)[i];
}
void Abs(N_Vector x, N_Vector z) {
  for (sunindextype i = 0, n = Length(x); i < n; ++i) Data(z)[i] = std::abs(Data(x)[i]);
}
void Inv(N_Vector x, N_Vector z) {
  for (sunindextype i = 0, n = Length(x); i < n; ++i) Data(z)[i] = 1.0 / Data(x)[i];
}
void AddConst(N_Vector x, realtype b, N_Vector z) {
  for (sunindextype i = 0, n = Length(x); i < n; ++i) Data(z)[i] = Data(x)[i] + b;
}
realtype DotProd(N_Vector x, N_Vector y) {
  realtype sum = 0;
  for (sunindextype i = 0, n = Length(x); i < n; ++i) sum += Data(x)[i] * Data(y)[i];
  return sum;
}
realtype MaxNorm(N_Vector x) {
  realtype max = 0;
  for (sunindextype i = 0, n = Length(x); i < n; ++i) max = std::max(max, std::abs(Data(x)[i]));
  return max;
}
realtype WrmsNorm(N_Vector x, N_Vector w) {
  realtype sum = 0;
  for (sunindextype i = 0, n = Length(x); i < n; ++i) {
    const realtype p = Data(x)[i] * Data(w)[i];
    sum += p * p;
  }
  return std::sqrt(sum / static_cast<realtype>(Length(x)));
}
realtype WrmsNormMask(N_Vector x, N_Vector w, N_Vector id) {
  realtype sum = 0;
  for (sunindextype i = 0, n = Length(x); i < n; ++i) {
    if (Data(id)[i] > 0) {
      const realtype p = Data(x)[i] * Data(w)[i];
      sum += p * p;
    }
  }
  return std::sqrt(sum / static_cast<realtype>(Length(x)));
}
realtype Min(N_Vector x) {
  realtype min = Data(x)[0];
  for (sunindextype i = 1, n = Length(x); i < n; ++i) min = std::min(min, Data(x)[i]);
  return min;
}
void Compare(realtype c, N_Vector x, N_Vector z) {
  for (sunindextype i = 0, n = Length(x); i < n; ++i) Data(z)[i] = std::abs(Data(x)[i]) >= c ? 1.0 : 0.0;
}
booleantype InvTest(N_Vector x, N_Vector z) {
  booleantype no_zero = SUNTRUE;
  for (sunindextype i = 0, n = Length(x); i < n; ++i) {
    if (Data(x)[i] == 0) {
      no_zero = SUNFALSE;
    } else {
      Data(z)[i] = 1.0 / Data(x)[i];
    }
  }
  return no_zero;
}

// Fused operations. Each element depends only on the same element of the inputs, so z may alias
// any input: every element is read before it is written.
int LinearCombination(int nvec, realtype* c, N_Vector* X, N_Vector z) {
  for (sunindextype i = 0, n = Length(z); i < n; ++i) {
    realtype sum = 0;
    for (int k = 0; k < nvec; ++k) sum += c[k] * Data(X[k])[i];
    Data(z)[i] = sum;
  }
  return 0;
}
int ScaleAddMulti(int nvec, realtype* a, N_Vector x, N_Vector* Y, N_Vector* Z) {
  for (int k = 0; k < nvec; ++k) {
    for (sunindextype i = 0, n = Length(x); i < n; ++i) Data(Z[k])[i] = a[k] * Data(x)[i] + Data(Y[k])[i];
  }
  return 0;
}
int DotProdMulti(int nvec, N_Vector x, N_Vector* Y, realtype* dotprods) {
  for (int k = 0; k < nvec; ++k) dotprods[k] = DotProd(x, Y[k]);
  return 0;
}
int LinearSumVectorArray(int nvec, realtype a, N_Vector* X, realtype b, N_Vector* Y, N_Vector* Z) {
  for (int k = 0; k < nvec; ++k) LinearSum(a, X[k], b, Y[k], Z[k]);
  return 0;
}
int ScaleVectorArray(int nvec, realtype* c, N_Vector* X, N_Vector* Z) {
  for (int k = 0; k < nvec; ++k) Scale(c[k], X[k], Z[k]);
  return 0;
}
int ConstVectorArray(int nvec, realtype c, N_Vector* Z) {
  for (int k = 0; k < nvec; ++k) Const(c, Z[k]);
  return 0;
}
int WrmsNormVectorArray(int nvec, N_Vector* X, N_Vector* W, realtype* norms) {
  for (int k = 0; k < nvec; ++k) norms[k] = WrmsNorm(X[k], W[k]);
  return 0;
}
int WrmsNormMaskVectorArray(int nvec, N_Vector* X, N_Vector* W, N_Vector id, realtype* norms) {
  for (int k = 0; k < nvec; ++k) norms[k] = WrmsNormMask(X[k], W[k], id);
  return 0;
}
int ScaleAddMultiVectorArray(int nvec, int nsum, realtype* a, N_Vector* X, N_Vector** Y, N_Vector** Z) {
  for (int j = 0; j < nsum; ++j) {
    for (int k = 0; k < nvec; ++k) {
      for (sunindextype i = 0, n = Length(X[k]); i < n; ++i) Data(Z[j][k])[i] = a[j] * Data(X[k])[i] + Data(Y[j][k])[i];
    }
  }
  return 0;
}
int LinearCombinationVectorArray(int nvec, int nsum, realtype* c, N_Vector** X, N_Vector* Z) {
  for (int k = 0; k < nvec; ++k) {
    for (sunindextype i = 0, n = Length(Z[k]); i < n; ++i) {
      realtype sum = 0;
      for (int j = 0; j < nsum; ++j) sum += c[j] * Data(X[j][k])[i];
      Data(Z[k])[i] = sum;
    }
  }
  return 0;
}

}  // namespace

N_Vector NewFastSerialVector(sunindextype length, SUNContext context) {
  N_Vector v = N_VNew_Serial(length, context);
  if (v == nullptr) return nullptr;
  N_Vector_Ops ops = v->ops;
  ops->nvlinearsum = LinearSum;
  ops->nvconst = Const;
  ops->nvprod = Prod;
  ops->nvdiv = Div;
  ops->nvscale = Scale;
  ops->nvabs = Abs;
  ops->nvinv = Inv;
  ops->nvaddconst = AddConst;
  ops->nvdotprod = DotProd;
  ops->nvmaxnorm = MaxNorm;
  ops->nvwrmsnorm = WrmsNorm;
  ops->nvwrmsnormmask = WrmsNormMask;
  ops->nvmin = Min;
  ops->nvcompare = Compare;
  ops->nvinvtest = InvTest;
  ops->nvlinearcombination = LinearCombination;
  ops->nvscaleaddmulti = ScaleAddMulti;
  ops->nvdotprodmulti = DotProdMulti;
  ops->nvlinearsumvectorarray = LinearSumVectorArray;
  ops->nvscalevectorarray = ScaleVectorArray;
  ops->nvconstvectorarray = ConstVectorArray;
  ops->nvwrmsnormvectorarray = WrmsNormVectorArray;
  ops->nvwrmsnormmaskvectorarray = WrmsNormMaskVectorArray;
  ops->nvscaleaddmultivectorarray = ScaleAddMultiVectorArray;
  ops->nvlinearcombinationvectorarray = LinearCombinationVectorArray;
  return v;
}

}  // namespace hehpa::emulator::detail
