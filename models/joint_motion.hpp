// The placement of a body in its parent for one joint coordinate (internal to models/):
// specialised for the common joints (revolute about a principal axis, joint frames turned by
// quarter turns) since forward kinematics runs in every control tick.
#pragma once

#include <cmath>

#include "nullspace/models/robot_data.hpp"
#include "nullspace/models/robot_model.hpp"

namespace nullspace::detail {

/// R_WP · X_PJ.R, by permuting columns when X_PJ.R is exactly a signed permutation (no
/// residual).
inline void rotate_joint_frame(const Body& b, const Eigen::Matrix3d& R_WP, Eigen::Matrix3d& A) {
  if (b.R_perm[0] >= 0 && b.R_residuals == 0) {
    for (int c = 0; c < 3; ++c) A.col(c) = b.R_sign[c] * R_WP.col(b.R_perm[c]);
  } else {
    A.noalias() = R_WP * b.X_PJ.R;
  }
}

/// place_body for a revolute joint about principal axis K whose joint frame rotation is a
/// signed permutation (the common case): R_WP · X_PJ.R · Rot(K, q) as two turned columns of
/// R_WP, with compile-time column indices.
template <int K>
[[gnu::always_inline]] inline void place_revolute_permuted(const Body& b, double s, double c,
                                                           const Transform& X_WP, Transform& X_PB,
                                                           Transform& X_WB) {
  constexpr int U = (K + 1) % 3;
  constexpr int W = (K + 2) % 3;
  const double ss = s * b.axis_sign;
  const int pk = b.R_perm[K];
  const int pu = b.R_perm[U];
  const int pw = b.R_perm[W];
  const double sk = b.R_sign[K];
  const double cu = c * b.R_sign[U];
  const double cw = c * b.R_sign[W];
  const double su = ss * b.R_sign[U];
  const double sw = ss * b.R_sign[W];
  X_WB.p.noalias() = X_WP.R * b.X_PJ.p;
  X_WB.p += X_WP.p;
  X_PB.p = b.X_PJ.p;
  if (b.R_residuals == 0) {
    const auto Pu = X_WP.R.col(pu);
    const auto Pw = X_WP.R.col(pw);
    X_WB.R.col(K) = sk * X_WP.R.col(pk);
    X_WB.R.col(U) = cu * Pu + sw * Pw;
    X_WB.R.col(W) = cw * Pw - su * Pu;
    X_PB.R.setZero();
    X_PB.R(pk, K) = sk;
    X_PB.R(pu, U) = cu;
    X_PB.R(pw, U) = sw;
    X_PB.R(pw, W) = cw;
    X_PB.R(pu, W) = -su;
    return;
  }
  // R_WP · P (1 + E): the permuted columns B plus the few residual terms, then the turn.
  Eigen::Matrix3d B, A;
  for (int a = 0; a < 3; ++a) B.col(a) = b.R_sign[a] * X_WP.R.col(b.R_perm[a]);
  A = B;
  for (int t = 0; t < b.R_residuals; ++t)
    A.col(b.R_residual_col[t]) += b.R_residual[t] * B.col(b.R_residual_row[t]);
  X_WB.R.col(K) = A.col(K);
  X_WB.R.col(U) = c * A.col(U) + ss * A.col(W);
  X_WB.R.col(W) = c * A.col(W) - ss * A.col(U);
  const Eigen::Matrix3d& R = b.X_PJ.R;
  X_PB.R.col(K) = R.col(K);
  X_PB.R.col(U) = c * R.col(U) + ss * R.col(W);
  X_PB.R.col(W) = c * R.col(W) - ss * R.col(U);
}

/// place_body for a revolute joint about principal axis K with a general joint frame rotation.
template <int K>
[[gnu::always_inline]] inline void place_revolute(const Body& b, double s, double c, const Transform& X_WP,
                                                  Transform& X_PB, Transform& X_WB) {
  constexpr int U = (K + 1) % 3;
  constexpr int W = (K + 2) % 3;
  const double ss = s * b.axis_sign;
  const Eigen::Matrix3d& R = b.X_PJ.R;
  X_PB.R.col(K) = R.col(K);
  X_PB.R.col(U) = c * R.col(U) + ss * R.col(W);
  X_PB.R.col(W) = c * R.col(W) - ss * R.col(U);
  X_WB.R.noalias() = X_WP.R * X_PB.R;
  X_WB.p.noalias() = X_WP.R * b.X_PJ.p;
  X_WB.p += X_WP.p;
  X_PB.p = b.X_PJ.p;
}

template <int K>
[[gnu::always_inline]] inline void place_revolute_about(const Body& b, double s, double c,
                                                        const Transform& X_WP, Transform& X_PB,
                                                        Transform& X_WB) {
  if (b.R_perm[0] >= 0) {
    place_revolute_permuted<K>(b, s, c, X_WP, X_PB, X_WB);
  } else {
    place_revolute<K>(b, s, c, X_WP, X_PB, X_WB);
  }
}

/// The placement of body b for joint coordinate q (s, c = sin q, cos q): X_PB = X_PJ · motion(q)
/// and X_WB = X_WP · X_PB.
[[gnu::always_inline]] inline void place_body(const Body& b, JointType type, double q, double s, double c,
                                              const Transform& X_WP, Transform& X_PB, Transform& X_WB) {
  if (type == JointType::Prismatic) {
    X_PB.R = b.X_PJ.R;
    X_PB.p.noalias() = b.X_PJ.R * b.axis * q;
    X_PB.p += b.X_PJ.p;
    rotate_joint_frame(b, X_WP.R, X_WB.R);
  } else {
    switch (b.axis_index) {
      case 0:
        return place_revolute_about<0>(b, s, c, X_WP, X_PB, X_WB);
      case 1:
        return place_revolute_about<1>(b, s, c, X_WP, X_PB, X_WB);
      case 2:
        return place_revolute_about<2>(b, s, c, X_WP, X_PB, X_WB);
      default:  // a general axis
        X_PB.p = b.X_PJ.p;
        X_PB.R.noalias() = b.X_PJ.R * axis_angle_rotation(b.axis, q);
        X_WB.R.noalias() = X_WP.R * X_PB.R;
    }
  }
  X_WB.p.noalias() = X_WP.R * X_PB.p;
  X_WB.p += X_WP.p;
}

/// parent += the body-frame spatial inertia `in` expressed in the parent frame
/// (spatial::Inertia::to_parent, dense).
inline void add_inertia_to_parent(const Transform& X_PB, const spatial::Inertia& in,
                                  spatial::Inertia& parent) {
  parent += in.to_parent(X_PB);
}

/// add_inertia_to_parent for a revolute joint about principal axis K whose joint frame is a
/// signed permutation P: X_PB.R = P · Rot_K(q). The congruence with Rot_K turns only one plane,
/// the parallel-axis shift is done in the joint frame (p_J = Pᵀ p) and P scatters the result
/// into the parent's axes: about a third of the dense operations.
template <int K>
inline void add_inertia_to_parent_permuted(const Body& b, double s, double c, const Eigen::Vector3d& p,
                                           const spatial::Inertia& in, spatial::Inertia& parent) {
  constexpr int U = (K + 1) % 3;
  constexpr int W = (K + 2) % 3;
  const double sn = s * b.axis_sign;
  const double m = in.m;
  // Rot_K h and Pᵀ p (joint-frame coordinates).
  double hr[3], pj[3];
  hr[K] = in.h[K];
  hr[U] = c * in.h[U] - sn * in.h[W];
  hr[W] = sn * in.h[U] + c * in.h[W];
  for (int a = 0; a < 3; ++a) pj[a] = b.R_sign[a] * p[b.R_perm[a]];
  // Rot_K I Rot_Kᵀ.
  const double Iuu = in.I(U, U), Iww = in.I(W, W), Iuw = in.I(U, W), Iuk = in.I(U, K), Iwk = in.I(W, K);
  const double cc = c * c, ss = sn * sn, cs = c * sn;
  double M[3][3];
  M[U][U] = cc * Iuu - 2.0 * cs * Iuw + ss * Iww;
  M[W][W] = ss * Iuu + 2.0 * cs * Iuw + cc * Iww;
  M[U][W] = cs * (Iuu - Iww) + (cc - ss) * Iuw;
  M[U][K] = c * Iuk - sn * Iwk;
  M[W][K] = sn * Iuk + c * Iwk;
  M[K][K] = in.I(K, K);
  M[W][U] = M[U][W];
  M[K][U] = M[U][K];
  M[K][W] = M[W][K];
  if (b.R_residuals > 0) {
    // (1 + E) M (1 + E)ᵀ = M + G + Gᵀ + G Eᵀ with G = E M, and (1 + E) Rot_K h.
    double G[3][3] = {};
    double hE[3] = {hr[0], hr[1], hr[2]};
    for (int t = 0; t < b.R_residuals; ++t) {
      const int r = b.R_residual_row[t], col = b.R_residual_col[t];
      const double e = b.R_residual[t];
      for (int a = 0; a < 3; ++a) G[r][a] += e * M[col][a];
      hE[r] += e * hr[col];
    }
    double N[3][3];
    for (int a = 0; a < 3; ++a) {
      for (int bb = 0; bb < 3; ++bb) N[a][bb] = M[a][bb] + G[a][bb] + G[bb][a];
    }
    for (int t = 0; t < b.R_residuals; ++t) {
      const int r = b.R_residual_row[t], col = b.R_residual_col[t];
      for (int a = 0; a < 3; ++a) N[a][r] += G[a][col] * b.R_residual[t];
    }
    for (int a = 0; a < 3; ++a) {
      hr[a] = hE[a];
      for (int bb = 0; bb < 3; ++bb) M[a][bb] = N[a][bb];
    }
  }
  // Minus the shift, then scattered into the parent's axes (symmetric: both triangles).
  const double diag = 2.0 * (hr[0] * pj[0] + hr[1] * pj[1] + hr[2] * pj[2]) +
                      m * (pj[0] * pj[0] + pj[1] * pj[1] + pj[2] * pj[2]);
  auto add = [&](int a, int bb, double v) {
    v -= pj[a] * hr[bb] + hr[a] * pj[bb] + m * pj[a] * pj[bb];
    if (a == bb) v += diag;
    const double w = b.R_sign[a] * b.R_sign[bb] * v;
    parent.I(b.R_perm[a], b.R_perm[bb]) += w;
    if (a != bb) parent.I(b.R_perm[bb], b.R_perm[a]) += w;
  };
  add(U, U, M[U][U]);
  add(W, W, M[W][W]);
  add(K, K, M[K][K]);
  add(U, W, M[U][W]);
  add(U, K, M[U][K]);
  add(W, K, M[W][K]);
  for (int a = 0; a < 3; ++a) parent.h[b.R_perm[a]] += b.R_sign[a] * (hr[a] + m * pj[a]);
  parent.m += m;
}

/// Dispatch: the permuted form where it applies, else the dense one.
inline void accumulate_inertia(const Body& b, JointType type, double s, double c, const Transform& X_PB,
                               const spatial::Inertia& in, spatial::Inertia& parent) {
  if (type != JointType::Prismatic && b.R_perm[0] >= 0) {
    switch (b.axis_index) {
      case 0:
        return add_inertia_to_parent_permuted<0>(b, s, c, X_PB.p, in, parent);
      case 1:
        return add_inertia_to_parent_permuted<1>(b, s, c, X_PB.p, in, parent);
      case 2:
        return add_inertia_to_parent_permuted<2>(b, s, c, X_PB.p, in, parent);
      default:
        break;
    }
  }
  add_inertia_to_parent(X_PB, in, parent);
}

/// The joint's motion subspace in the world frame, about the world origin: [z; p × z] for a
/// revolute joint with world axis z through p, [0; z] for a prismatic one.
inline Vector6d world_motion_subspace(const Body& b, JointType type, const Transform& X_WB) {
  const Eigen::Vector3d z = b.axis_index >= 0 ? Eigen::Vector3d(b.axis_sign * X_WB.R.col(b.axis_index))
                                              : Eigen::Vector3d(X_WB.R * b.axis);
  Vector6d S;
  if (type == JointType::Prismatic) {
    S.head<3>().setZero();
    S.tail<3>() = z;
  } else {
    S.head<3>() = z;
    S.tail<3>() = X_WB.p.cross(z);
  }
  return S;
}

/// S · [n; f] for the body's joint (the joint's component of a body-frame force).
inline double joint_component(const Body& b, JointType type, const Eigen::Vector3d& n,
                              const Eigen::Vector3d& f) {
  const Eigen::Vector3d& v = type == JointType::Prismatic ? f : n;
  return b.axis_index >= 0 ? b.axis_sign * v[b.axis_index] : b.axis.dot(v);
}

/// I · S for the body's joint: the body-frame force [n; f] of unit joint motion.
inline void inertia_times_joint(const Body& b, JointType type, const spatial::Inertia& I, Eigen::Vector3d& n,
                                Eigen::Vector3d& f) {
  if (type == JointType::Prismatic) {  // S = [0; axis]: n = h × axis, f = m axis
    f = I.m * b.axis;
    n = I.h.cross(b.axis);
  } else if (b.axis_index >= 0) {  // S = [±e_k; 0]
    n = b.axis_sign * I.I.col(b.axis_index);
    f = -b.axis_sign * I.h.cross(Eigen::Vector3d::Unit(b.axis_index));
  } else {
    n.noalias() = I.I * b.axis;
    f = -I.h.cross(b.axis);
  }
}

/// Motion subspace S of the body's joint (6-vector, body frame).
inline Vector6d motion_subspace(const Body& b, JointType type) {
  Vector6d S = Vector6d::Zero();
  if (type == JointType::Prismatic) {
    S.tail<3>() = b.axis;
  } else {
    S.head<3>() = b.axis;
  }
  return S;
}

void subtree_moments(const RobotModel& model, RobotData& data);

}  // namespace nullspace::detail
