// Reference timings of Pinocchio's C++ single-arm algorithms, for comparison with
// `closedchain bench --json` (crates/cc-cli). Same URDF, same tip frame, the same random states
// (SplitMix64, same seed, same draw order) and the same timing method (batches timed with a
// steady clock; min and median of the per-batch ns/call).
//
// Build and run with benches/pinocchio/run.sh. Usage:
//   bench_pinocchio URDF TIP [--iterations N] [--seed S] [--check]
//   bench_pinocchio --closed-chain PAIR_FILE [--iterations N]
// prints on stdout
//   {"rnea": {"min_ns": .., "median_ns": ..}, "crba": {..}, "crba_world": {..},
//    "jacobian": {..}, "jdot_qdot": {..}, "fk": {..}}
// `crba` is Pinocchio's default (Convention::LOCAL), `crba_world` is Convention::WORLD; both fill
// the upper triangle of data.M only. `--check` prints, instead, the results at one fixed state
// (q_i = 0.1 (i+1), v_i = 0.2, a_i = 0.3) so they can be compared with closedchain's.
//
// `--closed-chain` times `constraintDynamics` on a two-arm closed chain written by
// `cargo run --release -p cc-benches --example closed_chain_pair -- ARM ARM` (the pair and the
// states of benches/benches/closed_chain.rs, with closedchain's q̈ at each). The chain is built
// as tests/python/test_closed_chain_vs_pinocchio.py builds it: each arm's URDF, off-path joints
// (the Panda's fingers) locked at 0 by buildReducedModel, its base placed in the world, names
// prefixed arm1/ or arm2/, the two joined by appendModel; the object's inertia appended to arm
// 1's tool joint at X_joint1_obj = X_joint1_tool1 · X_tool1_obj; a 6-D loop constraint
// (CONTACT_6D, LOCAL) between the object frames of the two grasps, Baumgarte gains 0, solved
// exactly (ProximalSettings(1e-14, mu = 0, 1 iteration)). It prints
//   {"constraint_dynamics": {"min_ns": .., "median_ns": ..}, "max_qdd_error": ..}
// where max_qdd_error is the largest |q̈_pinocchio − q̈_closedchain| / max(1, |q̈|∞) over the
// states: the check that both solve the same problem.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "pinocchio/algorithm/constrained-dynamics-derivatives.hpp"
#include "pinocchio/algorithm/constrained-dynamics.hpp"
#include "pinocchio/algorithm/crba.hpp"
#include "pinocchio/algorithm/frames.hpp"
#include "pinocchio/algorithm/jacobian.hpp"
#include "pinocchio/algorithm/joint-configuration.hpp"
#include "pinocchio/algorithm/kinematics.hpp"
#include "pinocchio/algorithm/model.hpp"
#include "pinocchio/algorithm/rnea-derivatives.hpp"
#include "pinocchio/algorithm/rnea.hpp"
#include "pinocchio/multibody.hpp"
#include "pinocchio/parsers/urdf.hpp"

namespace pin = pinocchio;

namespace {

// SplitMix64, identical to crates/cc-cli/src/bench.rs.
struct SplitMix64 {
  std::uint64_t state;
  std::uint64_t next() {
    state += 0x9E3779B97F4A7C15ULL;
    std::uint64_t z = state;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }
  double range(double lo, double hi) { return lo + (hi - lo) * uniform(); }
};

struct State {
  Eigen::VectorXd q, v, a;
};

// The same pool as the CLI: per state, q_i ∈ [−π, π), then v_i ∈ [−1, 1), then a_i ∈ [−1, 1).
std::vector<State> random_states(int nv, std::size_t count, std::uint64_t seed) {
  SplitMix64 rng{seed};
  std::vector<State> out(count);
  for (auto & s : out) {
    s.q.resize(nv);
    s.v.resize(nv);
    s.a.resize(nv);
    for (int i = 0; i < nv; ++i) s.q[i] = rng.range(-M_PI, M_PI);
    for (int i = 0; i < nv; ++i) s.v[i] = rng.range(-1.0, 1.0);
    for (int i = 0; i < nv; ++i) s.a[i] = rng.range(-1.0, 1.0);
  }
  return out;
}

template<typename T>
inline void escape(const T & x) {
  asm volatile("" : : "g"(&x) : "memory");
}

struct Stats {
  double min_ns, median_ns;
};

// Times `call(k)` (k = call index) over `iterations` calls split in batches; the same split as
// crates/cc-cli/src/timing.rs.
template<typename F>
Stats time_calls(std::size_t iterations, F && call) {
  const std::size_t batch = std::max<std::size_t>(1, std::min<std::size_t>(1000, iterations / 100));
  const std::size_t batches = std::max<std::size_t>(1, iterations / batch);
  std::size_t k = 0;
  for (std::size_t i = 0; i < std::max<std::size_t>(batch, iterations / 10); ++i) call(k++);
  std::vector<double> per_call;
  per_call.reserve(batches);
  for (std::size_t b = 0; b < batches; ++b) {
    const auto t0 = std::chrono::steady_clock::now();
    for (std::size_t i = 0; i < batch; ++i) call(k++);
    const auto t1 = std::chrono::steady_clock::now();
    per_call.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / double(batch));
  }
  std::sort(per_call.begin(), per_call.end());
  const std::size_t n = per_call.size();
  const double median = n % 2 == 1 ? per_call[n / 2] : 0.5 * (per_call[n / 2 - 1] + per_call[n / 2]);
  return {per_call.front(), median};
}

int usage() {
  std::fprintf(stderr,
               "usage: bench_pinocchio URDF TIP [--iterations N] [--seed S] [--check]\n"
               "       bench_pinocchio --closed-chain PAIR_FILE [--iterations N]\n");
  return 2;
}

// 12 numbers: R row by row, then t.
pin::SE3 read_se3(std::istream & in) {
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) in >> r(i, j);
  for (int i = 0; i < 3; ++i) in >> t[i];
  return pin::SE3(r, t);
}

// One arm as the Python oracle builds it: off-path joints locked at 0, base in the world, every
// joint and frame name prefixed.
pin::Model pinocchio_arm(const std::string & urdf, const std::string & tip, const pin::SE3 & x_w_base,
                         const std::string & prefix) {
  pin::Model full;
  pin::urdf::buildModel(urdf, full);
  const pin::JointIndex tip_joint = full.frames[full.getFrameId(tip, pin::BODY)].parentJoint;
  const std::set<pin::JointIndex> keep(full.supports[tip_joint].begin(), full.supports[tip_joint].end());
  std::vector<pin::JointIndex> lock;
  for (pin::JointIndex j = 1; j < pin::JointIndex(full.njoints); ++j)
    if (!keep.count(j)) lock.push_back(j);
  pin::Model model = lock.empty() ? full : pin::buildReducedModel(full, lock, pin::neutral(full));
  for (pin::JointIndex j = 1; j < pin::JointIndex(model.njoints); ++j)
    if (model.parents[j] == 0) model.jointPlacements[j] = x_w_base * model.jointPlacements[j];
  for (std::size_t k = 1; k < model.frames.size(); ++k) {
    pin::Frame & f = model.frames[k];
    if (f.parentJoint == 0) f.placement = x_w_base * f.placement;
    f.name = prefix + f.name;
  }
  for (pin::JointIndex j = 1; j < pin::JointIndex(model.njoints); ++j) model.names[j] = prefix + model.names[j];
  return model;
}

int closed_chain(const std::string & path, std::size_t iterations) {
  std::ifstream in(path);
  if (!in) {
    std::fprintf(stderr, "cannot read %s\n", path.c_str());
    return 1;
  }
  std::string word, urdf[2], tip[2];
  pin::SE3 base[2], grasp[2];
  for (int i = 0; i < 2; ++i) {
    in >> word >> urdf[i] >> tip[i];
    base[i] = read_se3(in);
    grasp[i] = read_se3(in);
  }
  double mass;
  Eigen::Matrix3d k_body;
  in >> word >> mass;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) in >> k_body(i, j);
  int n;
  in >> word >> n;
  std::vector<std::string> names(n);
  for (int j = 0; j < n; ++j) {
    int arm;
    in >> arm >> names[j];
    names[j] = "arm" + std::to_string(arm + 1) + "/" + names[j];
  }
  std::size_t count;
  in >> word >> count;
  std::vector<Eigen::VectorXd> q(count), v(count), tau(count), qdd_ours(count);
  for (std::size_t s = 0; s < count; ++s)
    for (Eigen::VectorXd * x : {&q[s], &v[s], &tau[s], &qdd_ours[s]}) {
      x->resize(n);
      for (int j = 0; j < n; ++j) in >> (*x)[j];
    }
  if (!in) {
    std::fprintf(stderr, "%s: malformed pair file\n", path.c_str());
    return 1;
  }

  pin::Model model;
  pin::appendModel(pinocchio_arm(urdf[0], tip[0], base[0], "arm1/"), pinocchio_arm(urdf[1], tip[1], base[1], "arm2/"),
                   0, pin::SE3::Identity(), model);
  const pin::FrameIndex tool1 = model.getFrameId("arm1/" + tip[0], pin::BODY);
  const pin::FrameIndex tool2 = model.getFrameId("arm2/" + tip[1], pin::BODY);
  const pin::JointIndex j1 = model.frames[tool1].parentJoint, j2 = model.frames[tool2].parentJoint;
  const pin::SE3 x_j1_obj = model.frames[tool1].placement * grasp[0];
  const pin::SE3 x_j2_obj = model.frames[tool2].placement * grasp[1];
  model.appendBodyToJoint(j1, pin::Inertia(mass, Eigen::Vector3d::Zero(), k_body), x_j1_obj);
  if (model.nv != n) {
    std::fprintf(stderr, "Pinocchio's chain has %d joints, ours %d\n", model.nv, n);
    return 1;
  }
  std::vector<int> iq(n), iv(n);
  for (int j = 0; j < n; ++j) {
    const pin::JointIndex id = model.getJointId(names[j]);
    if (id >= pin::JointIndex(model.njoints) || model.joints[id].nq() != 1) {
      std::fprintf(stderr, "joint %s is missing in Pinocchio's chain\n", names[j].c_str());
      return 1;
    }
    iq[j] = model.joints[id].idx_q();
    iv[j] = model.joints[id].idx_v();
  }
  std::vector<pin::RigidConstraintModel> cmodels;
  cmodels.push_back(pin::RigidConstraintModel(pin::CONTACT_6D, model, j1, x_j1_obj, j2, x_j2_obj, pin::LOCAL));
  cmodels[0].m_baumgarte_parameters.Kp = 0.0;
  cmodels[0].m_baumgarte_parameters.Kd = 0.0;
  std::vector<pin::RigidConstraintData> cdatas;
  cdatas.push_back(cmodels[0].createData());
  pin::Data data(model);
  pin::initConstraintDynamics(model, data, cmodels, cdatas);
  pin::ProximalSettings prox(1e-14, 0.0, 1);

  // Our states in Pinocchio's joint order.
  std::vector<Eigen::VectorXd> qp(count, Eigen::VectorXd(model.nq)), vp(count, Eigen::VectorXd(n)),
    tp(count, Eigen::VectorXd(n));
  double max_err = 0.0;
  for (std::size_t s = 0; s < count; ++s) {
    for (int j = 0; j < n; ++j) {
      qp[s][iq[j]] = q[s][j];
      vp[s][iv[j]] = v[s][j];
      tp[s][iv[j]] = tau[s][j];
    }
    const Eigen::VectorXd & a = pin::constraintDynamics(model, data, qp[s], vp[s], tp[s], cmodels, cdatas, prox);
    double err = 0.0;
    for (int j = 0; j < n; ++j) err = std::max(err, std::abs(a[iv[j]] - qdd_ours[s][j]));
    max_err = std::max(max_err, err / std::max(1.0, a.lpNorm<Eigen::Infinity>()));
  }
  const Stats cd = time_calls(iterations, [&](std::size_t k) {
    const std::size_t s = k % count;
    escape(pin::constraintDynamics(model, data, qp[s], vp[s], tp[s], cmodels, cdatas, prox));
  });
  // The derivatives (issue 15): constraintDynamics, then computeConstraintDynamicsDerivatives
  // at the same state, as its documentation requires.
  const Stats cdd = time_calls(iterations, [&](std::size_t k) {
    const std::size_t s = k % count;
    pin::constraintDynamics(model, data, qp[s], vp[s], tp[s], cmodels, cdatas, prox);
    pin::computeConstraintDynamicsDerivatives(model, data, cmodels, cdatas, prox);
    escape(data.ddq_dq);
  });
  std::printf("{\"constraint_dynamics\": {\"min_ns\": %.1f, \"median_ns\": %.1f}, "
              "\"constraint_dynamics_derivatives\": {\"min_ns\": %.1f, \"median_ns\": %.1f}, "
              "\"max_qdd_error\": %.3g}\n",
              cd.min_ns, cd.median_ns, cdd.min_ns, cdd.median_ns, max_err);
  return 0;
}

}  // namespace

int main(int argc, char ** argv) {
  if (argc < 3) return usage();
  if (!std::strcmp(argv[1], "--closed-chain")) {
    std::size_t iterations = 100000;
    for (int i = 3; i < argc; ++i) {
      if (!std::strcmp(argv[i], "--iterations") && i + 1 < argc) {
        iterations = std::strtoull(argv[++i], nullptr, 10);
      } else {
        return usage();
      }
    }
    if (iterations == 0) return usage();
    try {
      return closed_chain(argv[2], iterations);
    } catch (const std::exception & e) {
      std::fprintf(stderr, "%s: %s\n", argv[2], e.what());
      return 1;
    }
  }
  const std::string urdf = argv[1];
  const std::string tip = argv[2];
  std::size_t iterations = 200000;
  std::uint64_t seed = 0x5EED;
  bool check = false;
  for (int i = 3; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--iterations") && i + 1 < argc) {
      iterations = std::strtoull(argv[++i], nullptr, 10);
    } else if (!std::strcmp(argv[i], "--seed") && i + 1 < argc) {
      seed = std::strtoull(argv[++i], nullptr, 0);
    } else if (!std::strcmp(argv[i], "--check")) {
      check = true;
    } else {
      return usage();
    }
  }
  if (iterations == 0) return usage();

  pin::Model model;
  try {
    pin::urdf::buildModel(urdf, model);
  } catch (const std::exception & e) {
    std::fprintf(stderr, "%s: %s\n", urdf.c_str(), e.what());
    return 1;
  }
  if (!model.existFrame(tip)) {
    std::fprintf(stderr, "%s: tip frame '%s' does not exist\n", urdf.c_str(), tip.c_str());
    return 1;
  }
  const pin::FrameIndex tip_id = model.getFrameId(tip);
  pin::Data data(model);
  const int nv = model.nv;
  Eigen::Matrix<double, 6, Eigen::Dynamic> J = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, nv);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(nv);

  if (check) {
    State s;
    s.q = Eigen::VectorXd::LinSpaced(nv, 0.1, 0.1 * nv);
    s.v = Eigen::VectorXd::Constant(nv, 0.2);
    s.a = Eigen::VectorXd::Constant(nv, 0.3);
    pin::forwardKinematics(model, data, s.q);
    const pin::SE3 & X = pin::updateFramePlacement(model, data, tip_id);
    std::printf("dof %d\ntool_translation %.17g %.17g %.17g\n", nv, X.translation()[0], X.translation()[1],
                X.translation()[2]);
    const Eigen::VectorXd & tau = pin::rnea(model, data, s.q, s.v, s.a);
    std::printf("rnea");
    for (int i = 0; i < nv; ++i) std::printf(" %.17g", tau[i]);
    pin::crba(model, data, s.q, pin::Convention::WORLD);
    std::printf("\ncrba_row0");
    for (int i = 0; i < nv; ++i) std::printf(" %.17g", data.M(0, i));
    pin::computeFrameJacobian(model, data, s.q, tip_id, pin::LOCAL_WORLD_ALIGNED, J);
    std::printf("\njacobian_col_last");
    for (int i = 0; i < 6; ++i) std::printf(" %.17g", J(i, nv - 1));
    pin::forwardKinematics(model, data, s.q, s.v, zero);
    const pin::Motion acc = pin::getFrameClassicalAcceleration(model, data, tip_id, pin::LOCAL_WORLD_ALIGNED);
    std::printf("\njdot_qdot");
    for (int i = 0; i < 6; ++i) std::printf(" %.17g", acc.toVector()[i]);
    std::printf("\n");
    return 0;
  }

  const std::size_t pool = 64;
  const std::vector<State> states = random_states(nv, pool, seed);

  const Stats fk = time_calls(iterations, [&](std::size_t k) {
    const State & s = states[k % pool];
    pin::forwardKinematics(model, data, s.q);
    escape(pin::updateFramePlacement(model, data, tip_id));
  });
  const Stats rnea = time_calls(iterations, [&](std::size_t k) {
    const State & s = states[k % pool];
    escape(pin::rnea(model, data, s.q, s.v, s.a));
  });
  const Stats crba_local = time_calls(iterations, [&](std::size_t k) {
    const State & s = states[k % pool];
    escape(pin::crba(model, data, s.q, pin::Convention::LOCAL));
  });
  const Stats crba_world = time_calls(iterations, [&](std::size_t k) {
    const State & s = states[k % pool];
    escape(pin::crba(model, data, s.q, pin::Convention::WORLD));
  });
  const Stats jac = time_calls(iterations, [&](std::size_t k) {
    const State & s = states[k % pool];
    pin::computeFrameJacobian(model, data, s.q, tip_id, pin::LOCAL_WORLD_ALIGNED, J);
    escape(J);
  });
  const Stats jdqd = time_calls(iterations, [&](std::size_t k) {
    const State & s = states[k % pool];
    pin::forwardKinematics(model, data, s.q, s.v, zero);
    const pin::Motion acc = pin::getFrameClassicalAcceleration(model, data, tip_id, pin::LOCAL_WORLD_ALIGNED);
    escape(acc);
  });

  const Stats rnea_derivatives = time_calls(iterations, [&](std::size_t k) {
    const State & s = states[k % pool];
    pin::computeRNEADerivatives(model, data, s.q, s.v, s.a);
    escape(data.dtau_dq);
  });

  auto entry = [](const char * name, const Stats & s, bool last) {
    std::printf("\"%s\": {\"min_ns\": %.1f, \"median_ns\": %.1f}%s", name, s.min_ns, s.median_ns, last ? "" : ", ");
  };
  std::printf("{");
  entry("rnea", rnea, false);
  entry("crba", crba_local, false);
  entry("crba_world", crba_world, false);
  entry("jacobian", jac, false);
  entry("jdot_qdot", jdqd, false);
  entry("fk", fk, false);
  entry("rnea_derivatives", rnea_derivatives, true);
  std::printf("}\n");
  return 0;
}
