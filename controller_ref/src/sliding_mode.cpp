// SPDX-License-Identifier: Apache-2.0
#include "hehpa/controller_ref/sliding_mode.h"

#include <algorithm>
#include <cmath>

namespace hehpa::controller_ref::sliding_mode {

double SignedPower(double x, double p) {
  if (x == 0) return 0;
  const double magnitude = std::pow(std::abs(x), p);
  return x > 0 ? magnitude : -magnitude;
}

double Saturate(double x) { return std::clamp(x, -1.0, 1.0); }

FtsmcGains MakeFtsmcGains(double beta1, double eref, int alpha, int gamma, double mu1, double zref, double eps,
                          double mu3, double bl, double emin) {
  FtsmcGains g;
  g.r = static_cast<double>(alpha) / gamma;
  g.beta1 = beta1;
  g.beta2 = beta1 * std::pow(eref, 1 - g.r);  // terminal term equals the linear one at |e| = eref
  g.mu1 = mu1;
  g.mu2 = mu1 * std::pow(zref, 1 - eps);  // power-rate term equals the linear one at |zeta| = zref
  g.eps = eps;
  g.mu3 = mu3;
  g.bl = bl;
  g.emin = emin;
  return g;
}

FtsmcGains WithoutTerminalTerms(FtsmcGains gains) {
  gains.beta2 = 0;
  gains.mu2 = 0;
  return gains;
}

FtsmcResult Ftsmc(const FtsmcGains& g, double e, double ed, double target_accel, double phi) {
  FtsmcResult out;
  double terminal = 0, terminal_rate = 0;  // beta2 sig(e, r) and its rate; none in the conventional SMC
  if (g.beta2 != 0) {
    // One pow for both: |e|^r = |e| |e|^(r-1) wherever the floor emin does not bind (three loops call
    // this every sample; pow is most of the controller's cost).
    const double magnitude = std::abs(e);
    const double floored = std::pow(std::max(magnitude, g.emin), g.r - 1);
    const double power = magnitude >= g.emin ? magnitude * floored : std::pow(magnitude, g.r);
    terminal = g.beta2 * (e > 0 ? power : e < 0 ? -power : 0.0);
    terminal_rate = g.beta2 * g.r * ed * floored;
  }
  out.zeta = ed + g.beta1 * e + terminal;
  const double power_rate = g.mu2 == 0 ? 0.0 : g.mu2 * SignedPower(out.zeta, g.eps);
  out.delta = -g.mu1 * out.zeta - g.beta1 * ed - power_rate + target_accel - phi - g.mu3 * Saturate(out.zeta / g.bl) -
              terminal_rate;
  return out;
}

double IsmcDelta(const IsmcGains& g, double e, double integral, double target_rate, double phi) {
  const double zeta = g.beta_i * integral + e;
  const double signed_root = zeta >= 0 ? std::sqrt(zeta) : -std::sqrt(-zeta);  // sig(zeta, 1/2)
  return -g.mu2 * Saturate(zeta / g.bl) + target_rate - g.beta_i * e - phi - g.mu1 * signed_root;
}

FilterStep FilterStep::For(double w, double T) { return {w, T, std::exp(-w * T)}; }

CommandFilter CommandFilter::Advanced(double target, const FilterStep& step) const {
  // Deviation d = r - r_c obeys [d, r']' = [[0, 1], [-w^2, -2w]] [d, r'], whose matrix exponential for
  // the double pole -w is exp(-wT) [[1 + wT, T], [-w^2 T, 1 - wT]].
  const double w = step.w, T = step.T, decay = step.decay;
  const double d = r - target;
  CommandFilter next;
  next.r = target + decay * ((1 + w * T) * d + T * dr);
  next.dr = decay * (-w * w * T * d + (1 - w * T) * dr);
  return next;
}

}  // namespace hehpa::controller_ref::sliding_mode
