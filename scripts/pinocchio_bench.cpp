// Pinocchio on the URDFs of models/urdf/ (scripts/pinocchio_bench.sh builds and runs it): ABA,
// CRBA and the ABA derivatives, median of 31 batches of ~100 µs each. Prints: robot quantity ns.
#include <pinocchio/parsers/urdf.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/aba-derivatives.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <chrono>
#include <algorithm>
#include <cstdio>
#include <vector>
#include <string>

using namespace pinocchio;

template <class F> double median_ns(F f) {
  std::vector<double> t;
  for (int b = 0; b < 31; ++b) {
    int n = 0;
    auto s = std::chrono::steady_clock::now();
    double el = 0;
    do { f(); ++n; el = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - s).count(); } while (el < 1e5);
    t.push_back(el / n);
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

void bench(const std::string& name, Model model) {
  Data data(model);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nq), v(model.nv), tau(model.nv);
  for (int i = 0; i < model.nv; ++i) { v[i] = 0.5 * std::cos(i); tau[i] = std::sin(0.7 * i); }
  q = randomConfiguration(model, -Eigen::VectorXd::Ones(model.nq), Eigen::VectorXd::Ones(model.nq));
  std::printf("%s aba %.1f\n", name.c_str(), median_ns([&] { aba(model, data, q, v, tau); }));
  std::printf("%s crba %.1f\n", name.c_str(), median_ns([&] { crba(model, data, q); }));
  std::printf("%s aba_derivatives %.1f\n", name.c_str(), median_ns([&] { computeABADerivatives(model, data, q, v, tau); }));
}

int main(int argc, char** argv) {
  std::string root = argv[1];
  // The fingers fixed (as the converter's --weld): the URDF with their joints made fixed.
  Model panda; pinocchio::urdf::buildModel(std::string(argv[2]), panda);
  bench("panda", panda);
  Model solo; pinocchio::urdf::buildModel(root + "/solo12.urdf", JointModelFreeFlyer(), solo);
  bench("solo12", solo);
  Model g1; pinocchio::urdf::buildModel(root + "/g1_29dof.urdf", JointModelFreeFlyer(), g1);
  bench("g1_29dof", g1);
}
