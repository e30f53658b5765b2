#pragma once
// The spread of a set of figures (one per episode, say): mean, sample standard deviation and the
// 95% confidence interval of the mean from Student's t distribution. What `railsan eval`,
// `railsan experiment` and every summary.json report.
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

namespace railsan::base {

// The 0.975 quantile of Student's t with `df` degrees of freedom: the published table (3 decimals)
// for df 1..30, and beyond it the Cornish-Fisher expansion around the normal quantile, which is
// within 0.0005 of the table from df 31 on. NaN for df < 1.
inline double student_t975(int df) {
  static constexpr double kTable[30] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
                                        2.201,  2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
                                        2.080,  2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
  if (df < 1) return std::numeric_limits<double>::quiet_NaN();
  if (df <= 30) return kTable[df - 1];
  const double z = 1.959963984540054, n = df;
  const double z3 = z * z * z, z5 = z3 * z * z, z7 = z5 * z * z;
  return z + (z3 + z) / (4 * n) + (5 * z5 + 16 * z3 + 3 * z) / (96 * n * n) +
         (3 * z7 + 19 * z5 + 17 * z3 - 15 * z) / (384 * n * n * n);
}

struct Spread {
  std::size_t n = 0;
  double mean = std::numeric_limits<double>::quiet_NaN();  // NaN when there is no figure
  double sd = 0;    // sample standard deviation (n - 1); 0 for one figure
  double ci95 = std::numeric_limits<double>::quiet_NaN();  // half-width of the mean's 95% interval; NaN below 2 figures
  double low() const { return mean - ci95; }
  double high() const { return mean + ci95; }
};

inline Spread spread_of(const std::vector<double>& v) {
  Spread s;
  s.n = v.size();
  if (v.empty()) return s;
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / static_cast<double>(s.n);
  if (s.n < 2) return s;
  double ss = 0;
  for (double x : v) ss += (x - s.mean) * (x - s.mean);
  s.sd = std::sqrt(ss / static_cast<double>(s.n - 1));
  s.ci95 = student_t975(static_cast<int>(s.n - 1)) * s.sd / std::sqrt(static_cast<double>(s.n));
  return s;
}

}  // namespace railsan::base
