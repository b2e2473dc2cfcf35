// Pinocchio on the URDFs of models/urdf/ and on the biped and chains exported from their YAML
// (scripts/pinocchio_bench.sh builds and runs it): ABA, CRBA, nonlinear effects, the ABA
// derivatives and, for the biped, the contact forward dynamics and the impulse map with the swing
// foot active (both computing J), median of 31 batches of ~100 µs each. Prints: robot quantity ns.
#include <pinocchio/parsers/urdf.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/aba-derivatives.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/contact-dynamics.hpp>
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

void bench(const std::string& name, Model model, bool nle_too = false) {
  Data data(model);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nq), v(model.nv), tau(model.nv);
  for (int i = 0; i < model.nv; ++i) { v[i] = 0.5 * std::cos(i); tau[i] = std::sin(0.7 * i); }
  q = randomConfiguration(model, -Eigen::VectorXd::Ones(model.nq), Eigen::VectorXd::Ones(model.nq));
  if (nle_too)
    std::printf("%s nle %.1f\n", name.c_str(), median_ns([&] { nonLinearEffects(model, data, q, v); }));
  std::printf("%s aba %.1f\n", name.c_str(), median_ns([&] { aba(model, data, q, v, tau); }));
  std::printf("%s crba %.1f\n", name.c_str(), median_ns([&] { crba(model, data, q); }));
  std::printf("%s aba_derivatives %.1f\n", name.c_str(), median_ns([&] { computeABADerivatives(model, data, q, v, tau); }));
}

// The biped's states of benches/dynamics.rs; its plane is URDF's x-z (the export turns gravity
// to -z), so a foot's in-plane rows are x and z.
void bench_biped(const std::string& path) {
  Model model; pinocchio::urdf::buildModel(path, model);
  bench("biped", model, true);
  Data data(model);
  Eigen::VectorXd q(5), v(5), tau(5);
  q << -0.2, 0.3, -0.1, 0.4, -0.6; v << 0.8, -0.5, 0.3, 1.2, -0.7; tau << 0.0, 5.0, -3.0, 8.0, -2.0;
  const FrameIndex foot = model.getFrameId("swing_foot");
  Data::Matrix6x J6(6, model.nv);
  Eigen::MatrixXd J(2, model.nv);
  Eigen::VectorXd gamma(2), zero = Eigen::VectorXd::Zero(model.nv);
  auto jacobian = [&] {
    J6.setZero();
    computeJointJacobians(model, data, q);
    getFrameJacobian(model, data, foot, LOCAL_WORLD_ALIGNED, J6);
    J.row(0) = J6.row(0); J.row(1) = J6.row(2);
  };
  std::printf("biped contact_dynamics %.1f\n", median_ns([&] {
    jacobian();
    forwardKinematics(model, data, q, v, zero);
    auto a = getFrameClassicalAcceleration(model, data, foot, LOCAL_WORLD_ALIGNED).linear();
    gamma << a[0], a[2];
    forwardDynamics(model, data, q, v, tau, J, gamma);
  }));
  std::printf("biped impulse %.1f\n", median_ns([&] {
    jacobian();
    impulseDynamics(model, data, q, v, J, 0.0);
  }));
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
  // Then: the biped's URDF, and chain URDFs as name=path.
  if (argc > 3) bench_biped(argv[3]);
  for (int k = 4; k < argc; ++k) {
    std::string a = argv[k];
    auto eq = a.find('=');
    Model chain; pinocchio::urdf::buildModel(a.substr(eq + 1), chain);
    bench(a.substr(0, eq), chain, true);
  }
}
