// C++ Pinocchio pipeline of PKM inverse dynamics: the peer of the exported C library in
// bench/bench_c.py. Same method as pkm_dynamics/reference/pinocchio_reference.py, compiled -O3:
// per leg a serial pinocchio::Model from the MDH rows; IK by Newton with forwardKinematics and
// computeJointJacobians (warm start from the previous state); leg joint rates and accelerations
// through the coupling point; rnea per leg; platform Newton-Euler; projection
// tau_s = w_P + sum K_j^T tau_j and tau_a = J^-T tau_s.
//
// stdin: the robot (numbers written by bench_c.py, see read_robot) and the states (19 numbers
// each). stdout: one line of efforts per state (%.17g) of the first pass, then
// "ns_per_state <median> <mean>" over all passes (each call timed on its own).
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <vector>

namespace pin = pinocchio;
using Eigen::Matrix3d;
using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;

struct Leg {
  pin::Model model;
  pin::Data data;
  pin::FrameIndex frame = 0;
  int active = 0;
  Vector3d coupling;
  VectorXd q, q_home;
};

struct Robot {
  int n_legs = 0, nt = 0, dof = 0;
  std::vector<int> cols, trows;
  Vector3d gravity, com;
  double mass = 0;
  Matrix3d inertia;  // about the CoM, frame P
  std::vector<Leg> legs;
};

static Matrix3d read_matrix(std::istream &in) {
  Matrix3d m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) in >> m(i, j);
  return m;
}

static Vector3d read_vector(std::istream &in) {
  Vector3d v;
  in >> v[0] >> v[1] >> v[2];
  return v;
}

static Robot read_robot(std::istream &in) {
  Robot r;
  in >> r.n_legs >> r.nt >> r.dof;
  r.cols.resize(r.dof);
  for (int &c : r.cols) in >> c;
  int n_trows;
  in >> n_trows;
  r.trows.resize(n_trows);
  for (int &c : r.trows) in >> c;
  r.gravity = read_vector(in);
  in >> r.mass;
  r.com = read_vector(in);
  r.inertia = read_matrix(in);
  r.legs.resize(r.n_legs);
  for (Leg &leg : r.legs) {
    in >> leg.active;
    leg.coupling = read_vector(in);
    leg.q_home.resize(r.nt);
    for (int k = 0; k < r.nt; ++k) in >> leg.q_home[k];
    pin::JointIndex parent = 0;
    for (int j = 0; j < r.nt; ++j) {
      int type;
      in >> type;
      Matrix3d rot = read_matrix(in);
      Vector3d pos = read_vector(in);
      double m;
      in >> m;
      Vector3d c = read_vector(in);
      Matrix3d inertia = read_matrix(in);
      pin::JointIndex id = type == 0
          ? leg.model.addJoint(parent, pin::JointModelRZ(), pin::SE3(rot, pos), "q" + std::to_string(j + 1))
          : leg.model.addJoint(parent, pin::JointModelPZ(), pin::SE3(rot, pos), "q" + std::to_string(j + 1));
      leg.model.appendBodyToJoint(id, pin::Inertia(m, c, inertia), pin::SE3::Identity());
      parent = id;
    }
    Matrix3d rot = read_matrix(in);
    Vector3d pos = read_vector(in);
    leg.frame = leg.model.addFrame(pin::Frame("coupling", parent, pin::SE3(rot, pos), pin::OP_FRAME));
    leg.model.gravity = pin::Motion(r.gravity, Vector3d::Zero());
    leg.data = pin::Data(leg.model);
    leg.q = leg.q_home;
  }
  return r;
}

static Matrix3d skew(const Vector3d &v) {
  Matrix3d s;
  s << 0, -v[2], v[1], v[2], 0, -v[0], -v[1], v[0], 0;
  return s;
}

static MatrixXd select_rows(const MatrixXd &m, const std::vector<int> &rows) {
  MatrixXd out(rows.size(), m.cols());
  for (size_t i = 0; i < rows.size(); ++i) out.row(i) = m.row(rows[i]);
  return out;
}

static VectorXd select(const Vector3d &v, const std::vector<int> &rows) {
  VectorXd out(rows.size());
  for (size_t i = 0; i < rows.size(); ++i) out[i] = v[rows[i]];
  return out;
}

// Newton on the coupling point; false if it does not converge (never happens on the bench stream)
static bool leg_ik(const Robot &r, Leg &leg, const Vector3d &target, MatrixXd &jr) {
  MatrixXd jac(6, r.nt);
  for (int it = 0; it < 60; ++it) {
    pin::forwardKinematics(leg.model, leg.data, leg.q);
    pin::updateFramePlacement(leg.model, leg.data, leg.frame);
    const Vector3d e = target - leg.data.oMf[leg.frame].translation();
    const VectorXd err = select(e, r.trows);
    pin::computeJointJacobians(leg.model, leg.data, leg.q);
    jac.setZero();
    pin::getFrameJacobian(leg.model, leg.data, leg.frame, pin::LOCAL_WORLD_ALIGNED, jac);
    jr = select_rows(jac.topRows(3), r.trows);
    if (err.norm() < 1e-12) return true;
    leg.q += jr.partialPivLu().solve(err);
  }
  return false;
}

// tau_a of one state x = [p, quat xyzw, v, w, a, dw]
static bool inverse_dynamics(Robot &r, const double *x, VectorXd &tau_a) {
  const Vector3d p(x[0], x[1], x[2]), v(x[7], x[8], x[9]), w(x[10], x[11], x[12]);
  const Vector3d a(x[13], x[14], x[15]), dw(x[16], x[17], x[18]);
  const Matrix3d rot = Eigen::Quaterniond(x[6], x[3], x[4], x[5]).normalized().toRotationMatrix();
  // platform Newton-Euler: [F; M about the origin of P], frame 0
  const Vector3d rc = rot * r.com;
  const Matrix3d ic = rot * r.inertia * rot.transpose();
  const Vector3d f = r.mass * (a + dw.cross(rc) + w.cross(w.cross(rc)) - r.gravity);
  const Vector3d m = ic * dw + w.cross(ic * w) + rc.cross(f);
  VectorXd six(6);
  six << f, m;
  VectorXd tau_s(r.dof);
  for (int i = 0; i < r.dof; ++i) tau_s[i] = six[r.cols[i]];
  MatrixXd jinv(r.n_legs, r.dof), jr, js6(3, 6), js;
  const VectorXd zero = VectorXd::Zero(r.nt);
  for (int i = 0; i < r.n_legs; ++i) {
    Leg &leg = r.legs[i];
    const Vector3d rr = rot * leg.coupling;
    if (!leg_ik(r, leg, p + rr, jr)) return false;
    js6 << Matrix3d::Identity(), -skew(rr);
    js = MatrixXd(r.trows.size(), r.dof);
    for (size_t k = 0; k < r.trows.size(); ++k)
      for (int c = 0; c < r.dof; ++c) js(k, c) = js6(r.trows[k], r.cols[c]);
    const Eigen::PartialPivLU<MatrixXd> lu(jr);
    const MatrixXd kmat = lu.solve(js);
    const Vector3d vk = v + w.cross(rr), ak = a + dw.cross(rr) + w.cross(w.cross(rr));
    const VectorXd qd = lu.solve(select(vk, r.trows));
    pin::forwardKinematics(leg.model, leg.data, leg.q, qd, zero);
    const Vector3d a0 = pin::getFrameClassicalAcceleration(leg.model, leg.data, leg.frame,
                                                           pin::LOCAL_WORLD_ALIGNED).linear();
    const VectorXd qdd = lu.solve(select(ak - a0, r.trows));
    const VectorXd tau = pin::rnea(leg.model, leg.data, leg.q, qd, qdd);
    tau_s += kmat.transpose() * tau;
    jinv.row(i) = kmat.row(leg.active);
  }
  tau_a = jinv.transpose().partialPivLu().solve(tau_s);
  return true;
}

int main(int argc, char **argv) {
  const int passes = argc > 1 ? std::atoi(argv[1]) : 5;
  Robot robot = read_robot(std::cin);
  int n;
  std::cin >> n;
  std::vector<double> states(19 * static_cast<size_t>(n));
  for (double &s : states) std::cin >> s;
  std::vector<double> times;
  VectorXd tau;
  for (int pass = 0; pass < passes; ++pass) {
    for (Leg &leg : robot.legs) leg.q = leg.q_home;
    for (int s = 0; s < n; ++s) {
      const auto t0 = std::chrono::steady_clock::now();
      const bool ok = inverse_dynamics(robot, &states[19 * static_cast<size_t>(s)], tau);
      const auto t1 = std::chrono::steady_clock::now();
      times.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
      if (pass == 0) {
        if (!ok) { std::printf("error\n"); continue; }
        for (int k = 0; k < tau.size(); ++k) std::printf(k ? " %.17g" : "%.17g", tau[k]);
        std::printf("\n");
      }
    }
  }
  double mean = 0;
  for (double t : times) mean += t / times.size();
  std::nth_element(times.begin(), times.begin() + times.size() / 2, times.end());
  std::printf("ns_per_state %.1f %.1f\n", times[times.size() / 2], mean);
  return 0;
}
