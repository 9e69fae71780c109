// screwdq bench harness: generated C vs Pinocchio C++, one process, one run.
// Built by `screwdq bench` (verify/bench.py); rows are enabled by the SDQ_HAVE_* macros.
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/parsers/urdf.hpp>
#include <pinocchio/spatial/explog.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

extern "C" {
#include "sdq_baxter_right.h"
#include "sdq_baxter_dual.h"
#ifdef SDQ_HAVE_DYNAMICS
#include SDQ_DYNAMICS_HEADER
#endif
}

static volatile double g_sink = 0.0;

struct Stats { double median, min, max; };

template <class F>
static Stats time_it(F&& f, int inner, int repeats) {
  std::vector<double> t;
  for (int i = 0; i < inner / 4 + 1; ++i) f(i);  // warm-up
  for (int r = 0; r < repeats; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < inner; ++i) f(i);
    auto t1 = std::chrono::steady_clock::now();
    t.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / inner);
  }
  std::sort(t.begin(), t.end());
  return {t[t.size() / 2], t.front(), t.back()};
}

static void row(const char* name, Stats ours, Stats pin) {
  std::printf("ROW %s %.3f %.3f %.3f %.3f %.3f %.3f\n", name, ours.median, ours.min, ours.max,
              pin.median, pin.min, pin.max);
}

// One casadi-convention call with caller-owned work arrays.
struct Call {
  std::vector<const double*> arg;
  std::vector<double*> res;
  std::vector<int> iw;
  std::vector<double> w;
  Call(int (*work)(int*, int*, int*, int*)) {
    int a, r, i, ww;
    work(&a, &r, &i, &ww);
    arg.resize(a > 0 ? a : 1);
    res.resize(r > 0 ? r : 1);
    iw.resize(i > 0 ? i : 1);
    w.resize(ww > 0 ? ww : 1);
  }
};

static pinocchio::Model arm_model(const pinocchio::Model& full, const std::string& prefix) {
  std::vector<pinocchio::JointIndex> lock;
  for (pinocchio::JointIndex j = 1; j < (pinocchio::JointIndex)full.njoints; ++j)
    if (full.names[j].rfind(prefix, 0) != 0 || full.names[j].find("gripper") != std::string::npos)
      lock.push_back(j);
  return pinocchio::buildReducedModel(full, lock, pinocchio::neutral(full));
}

int main(int argc, char** argv) {
  if (argc < 4) { std::fprintf(stderr, "usage: harness URDF inner repeats\n"); return 2; }
  const int inner = std::atoi(argv[2]), repeats = std::atoi(argv[3]);
  pinocchio::Model full;
  pinocchio::urdf::buildModel(argv[1], full);
  pinocchio::Model mr = arm_model(full, "right_"), ml = arm_model(full, "left_");
  if (mr.nq != 7 || ml.nq != 7) { std::fprintf(stderr, "arm models must have 7 joints\n"); return 1; }
  if (!mr.existFrame("right_hand_link") || !ml.existFrame("left_hand_link")) {
    std::fprintf(stderr, "hand frames missing\n"); return 1;
  }
  const auto fr = mr.getFrameId("right_hand_link"), fl = ml.getFrameId("left_hand_link");
  pinocchio::Data dr(mr), dl(ml);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(7), v = Eigen::VectorXd::Zero(7), a = Eigen::VectorXd::Zero(7);
  for (int i = 0; i < 7; ++i) { q[i] = 0.1 * (i + 1); v[i] = 0.2 - 0.05 * i; a[i] = 0.3 * std::sin(i); }
  Eigen::VectorXd ql = -q;
  double qa[7], dqa[7], ta[7], x[8], J[42], Jd[42], xq[14];
  auto sync = [&](int i) { q[i % 7] += (i & 1) ? 1e-9 : -1e-9; for (int k = 0; k < 7; ++k) qa[k] = q[k]; };
  for (int k = 0; k < 7; ++k) { dqa[k] = v[k]; ta[k] = a[k]; }
  pinocchio::Data::Matrix6x Jp(6, 7), Jdp(6, 7), Jl(6, 7);

  // ---- flop rate and sin/cos cost (for the arithmetic floor) ------------------------
  {
    double acc[8] = {1, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7};
    const double b = 0.999999, c = 1e-7;
    Stats s = time_it([&](int) {
      for (int k = 0; k < 64; ++k)
        for (int j = 0; j < 8; ++j) acc[j] = acc[j] * b + c;
      g_sink += acc[0];
    }, inner, repeats);
    std::printf("FLOPS %.6f\n", 2.0 * 64 * 8 / s.median);  // flops per ns
    double th = 0.1;
    Stats t = time_it([&](int i) { th += 1e-9 * (i & 3); g_sink += std::sin(th) + std::cos(th); }, inner, repeats);
    std::printf("SINCOS %.3f\n", t.median);
  }

  // ---- FK ----------------------------------------------------------------------------
  {
    Call c(sdq_baxter_right_fk_work);
    c.arg[0] = qa; c.res[0] = x;
    Stats ours = time_it([&](int i) { sync(i); sdq_baxter_right_fk(c.arg.data(), c.res.data(), c.iw.data(), c.w.data(), 0); g_sink += x[0]; }, inner, repeats);
    Stats pin = time_it([&](int i) { sync(i); pinocchio::forwardKinematics(mr, dr, q); pinocchio::updateFramePlacement(mr, dr, fr); g_sink += dr.oMf[fr].translation()[0]; }, inner, repeats);
    row("fk", ours, pin);
  }
  // ---- FK + screw Jacobian vs joint Jacobians + frame Jacobian ------------------------
  {
    Call c(sdq_baxter_right_fk_jacobian_work);
    c.arg[0] = qa; c.res[0] = x; c.res[1] = J;
    Stats ours = time_it([&](int i) { sync(i); sdq_baxter_right_fk_jacobian(c.arg.data(), c.res.data(), c.iw.data(), c.w.data(), 0); g_sink += J[41] + x[0]; }, inner, repeats);
    Stats pin = time_it([&](int i) {
      sync(i); pinocchio::computeJointJacobians(mr, dr, q); pinocchio::updateFramePlacement(mr, dr, fr);
      Jp.setZero(); pinocchio::getFrameJacobian(mr, dr, fr, pinocchio::WORLD, Jp); g_sink += Jp(5, 6);
    }, inner, repeats);
    row("fk_jacobian", ours, pin);
  }
  // ---- Jdot --------------------------------------------------------------------------
  {
    Call c(sdq_baxter_right_jacobian_dot_work);
    c.arg[0] = qa; c.arg[1] = dqa; c.res[0] = Jd;
    Stats ours = time_it([&](int i) { sync(i); sdq_baxter_right_jacobian_dot(c.arg.data(), c.res.data(), c.iw.data(), c.w.data(), 0); g_sink += Jd[41]; }, inner, repeats);
    Stats pin = time_it([&](int i) {
      sync(i); pinocchio::computeJointJacobiansTimeVariation(mr, dr, q, v);
      Jdp.setZero(); pinocchio::getFrameJacobianTimeVariation(mr, dr, fr, pinocchio::WORLD, Jdp); g_sink += Jdp(5, 6);
    }, inner, repeats);
    row("jacobian_dot", ours, pin);
  }
#ifdef SDQ_HAVE_DYNAMICS
  {
    double tau[7];
    Call c(SDQ_RNEA_WORK);
    c.arg[0] = qa; c.arg[1] = dqa; c.arg[2] = ta; c.res[0] = tau;
    Stats ours = time_it([&](int i) { sync(i); SDQ_RNEA(c.arg.data(), c.res.data(), c.iw.data(), c.w.data(), 0); g_sink += tau[0]; }, inner, repeats);
    Stats pin = time_it([&](int i) { sync(i); pinocchio::rnea(mr, dr, q, v, a); g_sink += dr.tau[0]; }, inner, repeats);
    row("rnea", ours, pin);
    double H[49];
    Call h(SDQ_MASS_WORK);
    h.arg[0] = qa; h.res[0] = H;
    Stats ours_h = time_it([&](int i) { sync(i); SDQ_MASS(h.arg.data(), h.res.data(), h.iw.data(), h.w.data(), 0); g_sink += H[0]; }, inner, repeats);
    Stats pin_h = time_it([&](int i) { sync(i); pinocchio::crba(mr, dr, q); g_sink += dr.M(0, 0); }, inner, repeats);
    row("mass_matrix", ours_h, pin_h);
  }
#endif
  // ---- whole CTS control step ----------------------------------------------------------
  {
    double stick_r[8] = {1, 0, 0, 0, 0, 0, 0, 0.075}, stick_t[8] = {1, 0, 0, 0, 0, 0, 0, 0.075};
    double xad[8], xrd[8] = {1, 0, 0, 0, 0, 0, 0, 0}, gains[4] = {250, 250, 250, 250};
    double Jt[168], xi[12], xa[8], xr[8];
    for (int k = 0; k < 14; ++k) xq[k] = k < 7 ? q[k] : ql[k - 7];
    {  // desired absolute pose: the current one, 1 cm higher
      Call c0(sdq_baxter_dual_absolute_pose_work);
      c0.arg[0] = xq; c0.arg[1] = stick_r; c0.arg[2] = stick_t; c0.res[0] = xad;
      sdq_baxter_dual_absolute_pose(c0.arg.data(), c0.res.data(), c0.iw.data(), c0.w.data(), 0);
      xad[7] += 0.005;
    }
    Call c(sdq_baxter_dual_cts_step_dq_work);
    c.arg[0] = xq; c.arg[1] = stick_r; c.arg[2] = stick_t; c.arg[3] = xad; c.arg[4] = xrd; c.arg[5] = gains;
    c.res[0] = Jt; c.res[1] = xi; c.res[2] = xa; c.res[3] = xr;
    auto syncd = [&](int i) { xq[i % 14] += (i & 1) ? 1e-9 : -1e-9; };
    Stats ours = time_it([&](int i) { syncd(i); sdq_baxter_dual_cts_step_dq(c.arg.data(), c.res.data(), c.iw.data(), c.w.data(), 0); g_sink += Jt[167] + xi[0]; }, inner, repeats);
    // The same work with Pinocchio: both arms' FK and WORLD Jacobians, stick tips, relative pose
    // and Jacobian (adjoint to the reference tip), thesis absolute pose and (2.33), log6 errors.
    const pinocchio::SE3 Sr(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 0.15));
    const pinocchio::SE3 St = Sr;
    pinocchio::SE3 Mad;
    { Eigen::Map<Eigen::VectorXd> qr(xq, 7), qlm(xq + 7, 7);
      pinocchio::framesForwardKinematics(mr, dr, qr); pinocchio::framesForwardKinematics(ml, dl, qlm);
      pinocchio::SE3 Tr = dr.oMf[fr] * Sr, Tt = dl.oMf[fl] * St;
      Mad = pinocchio::SE3(Tr.rotation(), 0.5 * (Tr.translation() + Tt.translation()) + Eigen::Vector3d(0, 0, 0.01)); }
    const pinocchio::SE3 Mrd = pinocchio::SE3::Identity();
    Eigen::Matrix<double, 12, 14> Jtask;
    Eigen::Matrix<double, 12, 1> xip;
    Stats pin = time_it([&](int i) {
      syncd(i);
      Eigen::Map<Eigen::VectorXd> qr(xq, 7), qlm(xq + 7, 7);
      pinocchio::computeJointJacobians(mr, dr, qr); pinocchio::updateFramePlacement(mr, dr, fr);
      pinocchio::computeJointJacobians(ml, dl, qlm); pinocchio::updateFramePlacement(ml, dl, fl);
      Jp.setZero(); Jl.setZero();
      pinocchio::getFrameJacobian(mr, dr, fr, pinocchio::WORLD, Jp);
      pinocchio::getFrameJacobian(ml, dl, fl, pinocchio::WORLD, Jl);
      const pinocchio::SE3 Tr = dr.oMf[fr] * Sr, Tt = dl.oMf[fl] * St;
      const pinocchio::SE3 Trel = Tr.actInv(Tt);
      const Eigen::Matrix<double, 6, 6> Ad = Tr.toActionMatrixInverse();
      Jtask.bottomRows<6>().leftCols<7>() = -Ad * Jp;
      Jtask.bottomRows<6>().rightCols<7>() = Ad * Jl;
      const Eigen::Vector3d pr = Tr.translation(), pt = Tt.translation(), pm = 0.5 * (pr + pt);
      const Eigen::Matrix3d Rabs = Tr.rotation() * pinocchio::exp3(0.5 * pinocchio::log3(Trel.rotation()));
      const pinocchio::SE3 Mabs(Rabs, pm);
      Eigen::Matrix3d Srt = pinocchio::skew(Eigen::Vector3d(pr - pt));
      Jtask.topRows<3>().leftCols<7>() = 0.5 * Jp.bottomRows<3>();
      Jtask.topRows<3>().rightCols<7>() = 0.5 * Jl.bottomRows<3>();
      Jtask.block<3, 7>(3, 0) = 0.5 * Jp.topRows<3>() - 0.25 * Srt * Jp.bottomRows<3>();
      Jtask.block<3, 7>(3, 7) = 0.5 * Jl.topRows<3>() + 0.25 * Srt * Jl.bottomRows<3>();
      const pinocchio::Motion ea = pinocchio::log6(Mad * Mabs.inverse());
      const pinocchio::Motion er = pinocchio::log6(Mrd * Trel.inverse());
      xip << 250 * ea.angular(), 250 * ea.linear(), 250 * er.angular(), 250 * er.linear();
      g_sink += Jtask(11, 13) + xip[0];
    }, inner, repeats);
    row("cts_step", ours, pin);
  }
#ifdef SDQ_HAVE_RAC
  // ---- whole resolved-acceleration step (FK, J, Jdot, law (4.39), pseudo-inverse, torques) -----
  {
    double xd[8], xid[6] = {0, 0, 0.1, 0, 0, 0}, xidd[6] = {0, 0, 0, 0, 0, 0};
    double gains[5] = {190, 6, 1e-3, 10, 5}, qrest[7], tau[7], ddq[7], acmd[6], e[6], we[6];
    {
      Call c0(sdq_baxter_right_fk_work);
      c0.arg[0] = qa; c0.res[0] = xd;
      for (int k = 0; k < 7; ++k) { qa[k] = q[k]; qrest[k] = q[k]; }
      sdq_baxter_right_fk(c0.arg.data(), c0.res.data(), c0.iw.data(), c0.w.data(), 0);
      xd[7] += 0.005;
    }
    Call c(sdq_baxter_right_rac_dq_step_work);
    c.arg[0] = qa; c.arg[1] = dqa; c.arg[2] = xd; c.arg[3] = xid; c.arg[4] = xidd; c.arg[5] = gains; c.arg[6] = qrest;
    c.res[0] = tau; c.res[1] = ddq; c.res[2] = acmd; c.res[3] = e; c.res[4] = we;
    Stats ours = time_it([&](int i) { sync(i); sdq_baxter_right_rac_dq_step(c.arg.data(), c.res.data(), c.iw.data(), c.w.data(), 0); g_sink += tau[0]; }, inner, repeats);
    pinocchio::forwardKinematics(mr, dr, q);
    pinocchio::updateFramePlacement(mr, dr, fr);
    const pinocchio::SE3 Md = dr.oMf[fr] * pinocchio::SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 0.01));
    Eigen::Matrix<double, 6, 1> xi_d; xi_d << 0, 0, 0, 0, 0, 0.1;   // [v; w], Pinocchio order
    Eigen::VectorXd qr = q, ddqp(7);
    Stats pin = time_it([&](int i) {
      sync(i);
      pinocchio::computeJointJacobians(mr, dr, q); pinocchio::updateFramePlacement(mr, dr, fr);
      Jp.setZero(); pinocchio::getFrameJacobian(mr, dr, fr, pinocchio::WORLD, Jp);
      pinocchio::computeJointJacobiansTimeVariation(mr, dr, q, v);
      Jdp.setZero(); pinocchio::getFrameJacobianTimeVariation(mr, dr, fr, pinocchio::WORLD, Jdp);
      const pinocchio::Motion err = pinocchio::log6(Md * dr.oMf[fr].inverse());
      const Eigen::Matrix<double, 6, 1> xi_c = Jp * v;
      const Eigen::Matrix<double, 6, 1> acc = 190.0 * err.toVector() + 6.0 * (xi_d - xi_c) - Jdp * v;
      const Eigen::Matrix<double, 6, 6> A = Jp * Jp.transpose() + 1e-6 * Eigen::Matrix<double, 6, 6>::Identity();
      const Eigen::Matrix<double, 7, 1> d0 = 10.0 * (qr - q) - 5.0 * v;
      const Eigen::Matrix<double, 7, 1> x = Jp.transpose() * A.ldlt().solve(acc - Jp * d0) + d0;
      ddqp = x;
      pinocchio::rnea(mr, dr, q, v, ddqp);
      g_sink += dr.tau[0];
    }, inner, repeats);
    row("rac_step", ours, pin);
  }
#endif
  std::printf("SINK %g\n", (double)g_sink);
  return 0;
}
