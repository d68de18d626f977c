#pragma once
// Deterministic double-precision elementary functions for the trainer.
//
// `probe-train --verify` (DESIGN.md §6) must regenerate the committed tables
// byte for byte on any machine. libm's exp/log/pow/sin are allowed to differ
// in the last bit between implementations (and glibc picks FMA variants at
// run time on some CPUs), and a gradient descent over many epochs can carry
// one such bit into a printed digit. These use only IEEE basic operations
// (+ - * / and exact scaling by powers of two), which every IEEE machine
// rounds identically; the trainer is built with -ffp-contract=off so the
// compiler does not fuse them either. Accuracy ~1e-16 relative, plenty for
// training.
namespace probe_train::det {

double exp(double x);    ///< e^x; 0 below -745, +Inf above 709.78
double log(double x);    ///< ln x for x > 0 (finite); -Inf at 0, NaN below
double pow(double x, double p);  ///< x^p for x > 0 via exp(p log x); 0 at x == 0 (p > 0)
double sin(double x);    ///< for |x| < 1e6 (range reduction by pi/2 in two parts)
double cos(double x);
double tanh(double x);

}  // namespace probe_train::det
