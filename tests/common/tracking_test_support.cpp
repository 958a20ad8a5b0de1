#include "tracking_test_support.hpp"

#include <Eigen/Eigenvalues>

namespace piconet::tracking::test {

std::vector<std::complex<double>> sorted_eigenvalues(const Eigen::Matrix3d& m) {
  const Eigen::EigenSolver<Eigen::Matrix3d> solver(m);
  std::vector<std::complex<double>> v;
  for (int i = 0; i < 3; ++i) v.push_back(solver.eigenvalues()(i));
  return sorted(v);
}

}  // namespace piconet::tracking::test
