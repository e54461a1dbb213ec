// The q-quantile of a sample, linearly interpolated between order statistics (0 for an empty
// sample): the medians and 95th percentiles of the scenario runner and the stress campaign.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace dsp::bench {

inline double quantile(std::vector<double> v, double q) {
  if (v.empty())
    return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(pos);
  const double frac = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1 - frac) + v[i + 1] * frac : v[i];
}

}  // namespace dsp::bench
