// SPDX-License-Identifier: Apache-2.0
#pragma once
// Building blocks of the paper's controller, as docs/model.md section 2 reads them. Each is a
// pure function of its arguments.

namespace hehpa::controller_ref::sliding_mode {

/// sig(x, p) = sgn(x) |x|^p (exact sign; no regularisation).
double SignedPower(double x, double p);

/// sat(x) = clamp(x, -1, 1): the boundary-layer version of sgn.
double Saturate(double x);

/// Gains of the FTSMC law (Lemma 1, eq. 12-17). The conventional SMC is the same law with the
/// terminal term (beta2) and the power-rate term (mu2) removed: set both to 0.
struct FtsmcGains {
  double beta1 = 0;  ///< surface slope
  double beta2 = 0;  ///< terminal term, beta1 eref^(1 - r)
  double r = 1;      ///< alpha / gamma
  double mu1 = 0;    ///< linear reaching gain
  double mu2 = 0;    ///< power-rate gain, mu1 zref^(1 - eps)
  double eps = 0.5;  ///< power-rate exponent
  double mu3 = 0;    ///< switching gain (the only sgn, as sat(zeta / bl))
  double bl = 1;     ///< switching boundary layer
  double emin = 0;   ///< floor on |e| in |e|^(r - 1)
};

/// Builds FTSMC gains from the parameter-file form (beta1, eref, alpha/gamma, mu1, zref, eps, ...).
FtsmcGains MakeFtsmcGains(double beta1, double eref, int alpha, int gamma, double mu1, double zref, double eps,
                          double mu3, double bl, double emin);

/// The same gains with the terminal and power-rate terms removed (conventional SMC).
FtsmcGains WithoutTerminalTerms(FtsmcGains gains);

struct FtsmcResult {
  double zeta;   ///< sliding variable
  double delta;  ///< Delta: the commanded x'' before division by theta
};

/// For x'' = phi + theta tau, with e = x - r, ed = x' - r' and the target's second derivative:
///   zeta = ed + beta1 e + beta2 sig(e, r)
///   Delta = -mu1 zeta - beta1 ed - mu2 sig(zeta, eps) + target_accel - phi - mu3 sat(zeta / bl)
///           - beta2 r ed max(|e|, emin)^(r - 1)
/// and tau = Delta / theta.
FtsmcResult Ftsmc(const FtsmcGains& g, double e, double ed, double target_accel, double phi);

/// Gains of the ISMC law (Lemma 4, eq. 33-36).
struct IsmcGains {
  double beta_i = 0;  ///< integral coefficient
  double mu1 = 0;     ///< |zeta|^1/2 gain
  double mu2 = 0;     ///< switching gain (as sat(zeta / bl))
  double bl = 1;      ///< boundary layer
};

/// For x' = phi + theta tau tracking r, with e = x - r and the integral I of e:
///   zeta = beta_i I + e
///   Delta = -mu2 sat(zeta / bl) + dr/dt - beta_i e - phi - mu1 sig(zeta, 1/2)
/// and tau = Delta / theta. (With I = 0 and mu1 = 0 it is the conventional SMC of the baseline.)
double IsmcDelta(const IsmcGains& g, double e, double integral, double target_rate, double phi);

/// The command filter's step for one bandwidth w and period T: exp(-w T) computed once per design,
/// not at every sample.
struct FilterStep {
  double w = 0;
  double T = 0;
  double decay = 1;  ///< exp(-w T)
  static FilterStep For(double w, double T);
};

/// Second-order command filter r'' = w^2 (r_c - r) - 2 w r' (damping 1), supplying a target's first
/// and second derivatives to the loop inside it.
struct CommandFilter {
  double r = 0;   ///< filtered target
  double dr = 0;  ///< its rate

  /// r'' for the current target r_c.
  double Acceleration(double target, double w) const { return w * w * (target - r) - 2 * w * dr; }
  /// The state one period T later with r_c held: the exact (zero-order-hold) discretisation.
  CommandFilter Advanced(double target, const FilterStep& step) const;
  CommandFilter Advanced(double target, double w, double T) const { return Advanced(target, FilterStep::For(w, T)); }
};

}  // namespace hehpa::controller_ref::sliding_mode
