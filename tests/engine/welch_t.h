// Welch's t statistic, shared by the samplers' unbiasedness tests (planar and surface).
#ifndef DISKTUNE_TESTS_ENGINE_WELCH_T_H_
#define DISKTUNE_TESTS_ENGINE_WELCH_T_H_

#include <cmath>
#include <utility>
#include <vector>

namespace disktune {

// Welch's t statistic for the difference of the means of two samples (each of size >= 2).
inline double WelchT(const std::vector<double>& a, const std::vector<double>& b) {
  auto mean_var = [](const std::vector<double>& v) {
    double m = 0, q = 0;
    for (double x : v) m += x;
    m /= static_cast<double>(v.size());
    for (double x : v) q += (x - m) * (x - m);
    return std::pair{m, q / static_cast<double>(v.size() - 1)};
  };
  const auto [ma, va] = mean_var(a);
  const auto [mb, vb] = mean_var(b);
  return (ma - mb) /
         std::sqrt(va / static_cast<double>(a.size()) + vb / static_cast<double>(b.size()));
}

}  // namespace disktune

#endif  // DISKTUNE_TESTS_ENGINE_WELCH_T_H_
