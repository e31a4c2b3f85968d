#include "nullspace/reactive/measures.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>

#include "nullspace/models/dynamics.hpp"

namespace nullspace::reactive {
namespace {

// G += c u vᵀ, written out so that no temporary is created.
template <typename M, typename U, typename V>
void add_outer(M&& G, double c, const U& u, const V& v) {
  for (Eigen::Index j = 0; j < G.cols(); ++j) {
    const double cv = c * v[j];
    for (Eigen::Index i = 0; i < G.rows(); ++i) G(i, j) += cv * u[i];
  }
}

}  // namespace

void jacobian_derivative(const Eigen::Ref<const Matrix6Xd>& J, int k, Eigen::Ref<Matrix6Xd> dJ) {
  const int n = static_cast<int>(J.cols());
  const Eigen::Vector3d vk = J.col(k).head<3>();
  const Eigen::Vector3d wk = J.col(k).tail<3>();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d vi = J.col(i).head<3>();
    const Eigen::Vector3d wi = J.col(i).tail<3>();
    if (i >= k) {
      dJ.col(i).head<3>() = wk.cross(vi);
      dJ.col(i).tail<3>() = wk.cross(wi);
    } else {
      dJ.col(i).head<3>() = wi.cross(vk);
      dJ.col(i).tail<3>().setZero();
    }
  }
}

void jacobian_gradient(const Eigen::Ref<const Matrix6Xd>& J, const Eigen::Ref<const Matrix6Xd>& G,
                       Eigen::Ref<Eigen::VectorXd> grad) {
  const int n = static_cast<int>(J.cols());
  // Suffix sums S_k = Σ_{i≥k} (v_i × g_i + ω_i × h_i), visited from the last column.
  Eigen::Vector3d S = Eigen::Vector3d::Zero();
  for (int k = n - 1; k >= 0; --k) {
    S += J.col(k).head<3>().cross(G.col(k).head<3>()) + J.col(k).tail<3>().cross(G.col(k).tail<3>());
    grad[k] = J.col(k).tail<3>().dot(S);
  }
  // Prefix sums P_k = Σ_{i<k} g_i × ω_i.
  Eigen::Vector3d P = Eigen::Vector3d::Zero();
  for (int k = 0; k < n; ++k) {
    grad[k] += J.col(k).head<3>().dot(P);
    P += G.col(k).head<3>().cross(J.col(k).tail<3>());
  }
}

void gravity_torque_derivative(const RobotModel& model, const RobotData& data,
                               Eigen::Ref<Eigen::MatrixXd> dg_dq) {
  const auto& bodies = model.bodies();
  const auto& joints = model.joints();
  const Eigen::Vector3d& gamma = model.gravity();
  const int nb = model.num_bodies();
  for (int i = 1; i < nb; ++i) {
    const bool rev_i = joints[i - 1].type != JointType::Prismatic;
    const Eigen::Vector3d zi = data.X_WB[i].R * bodies[i].axis;
    const Eigen::Vector3d hi = data.subtree_moment[i] - data.subtree_mass[i] * data.X_WB[i].p;
    const double Mi = data.subtree_mass[i];
    for (int k = 1; k < nb; ++k) {
      const bool rev_k = joints[k - 1].type != JointType::Prismatic;
      const Eigen::Vector3d zk = data.X_WB[k].R * bodies[k].axis;
      double d = 0.0;
      if (k != i && model.is_ancestor(k, i)) {
        // Joint k moves the whole subtree of i rigidly: only a rotation changes g_i.
        if (rev_k) d = rev_i ? -gamma.dot(zk.cross(zi.cross(hi))) : -Mi * gamma.dot(zk.cross(zi));
      } else if (model.is_ancestor(i, k) && rev_i) {
        // Joint k (i itself or below it) moves part of i's subtree: the first moment h_i changes.
        if (rev_k) {
          const Eigen::Vector3d hk = data.subtree_moment[k] - data.subtree_mass[k] * data.X_WB[k].p;
          d = -gamma.dot(zi.cross(zk.cross(hk)));
        } else {
          d = -data.subtree_mass[k] * gamma.dot(zi.cross(zk));
        }
      }
      dg_dq(i - 1, k - 1) = d;
    }
  }
}

double joint_limit_measure(const RobotModel& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                           Eigen::Ref<Eigen::VectorXd> grad) {
  const int n = model.dof();
  double H = 0.0;
  for (int i = 0; i < n; ++i) {
    const double lo = model.lower_limits()[i];
    const double hi = model.upper_limits()[i];
    double g = 0.0;
    if (std::isfinite(lo) && std::isfinite(hi) && hi > lo) {
      const double range = hi - lo;
      const double r = (q[i] - 0.5 * (lo + hi)) / range;
      H += r * r / (2.0 * n);
      g = r / (n * range);
    }
    if (grad.size() == n) grad[i] = g;
  }
  return H;
}

double posture_distance(const Eigen::Ref<const Eigen::VectorXd>& q,
                        const Eigen::Ref<const Eigen::VectorXd>& q_pref,
                        const Eigen::Ref<const Eigen::VectorXd>& weights, Eigen::Ref<Eigen::VectorXd> grad) {
  double P = 0.0;
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    const double e = q[i] - q_pref[i];
    P += 0.5 * weights[i] * e * e;
    if (grad.size() == q.size()) grad[i] = weights[i] * e;
  }
  return P;
}

Measures::Measures(const RobotModel& model, int max_task_rows)
    : svd_(max_task_rows, model.dof()),
      J_(Eigen::MatrixXd::Zero(max_task_rows, model.dof())),
      Gt_(Eigen::MatrixXd::Zero(max_task_rows, model.dof())),
      G_(Matrix6Xd::Zero(6, model.dof())),
      dg_(Eigen::MatrixXd::Zero(model.dof(), model.dof())),
      A_(Eigen::MatrixXd::Zero(max_task_rows, max_task_rows)),
      Wg_(Eigen::VectorXd::Zero(model.dof())) {}

double Measures::manipulability(const Eigen::Ref<const Matrix6Xd>& J_W,
                                const Eigen::Ref<const Eigen::MatrixXd>& T,
                                Eigen::Ref<Eigen::VectorXd> grad) {
  const auto m = T.rows();
  const auto n = J_W.cols();
  J_.topLeftCorner(m, n).noalias() = T * J_W;
  svd_.compute(J_.topLeftCorner(m, n));
  return manipulability(svd_, J_W, T, grad);
}

double Measures::manipulability(const JacobiSvd& svd, const Eigen::Ref<const Matrix6Xd>& J_W,
                                const Eigen::Ref<const Eigen::MatrixXd>& T,
                                Eigen::Ref<Eigen::VectorXd> grad) {
  const int m = svd.rows();
  const int n = svd.cols();
  const int k = svd.size();
  const auto s = svd.singular_values();
  double w = 1.0;
  for (int i = 0; i < k; ++i) w *= s[i];
  if (grad.size() == 0) return w;
  // ∂w/∂J = Σ_i c_i u_i v_iᵀ with c_i = Π_{j≠i} σ_j (products without division, so that one
  // zero singular value still gives the right gradient).
  auto Gt = Gt_.topLeftCorner(m, n);
  Gt.setZero();
  for (int i = 0; i < k; ++i) {
    double c = 1.0;
    for (int j = 0; j < k; ++j) {
      if (j != i) c *= s[j];
    }
    add_outer(Gt, c, svd.matrix_u().col(i), svd.matrix_v().col(i));
  }
  G_.leftCols(n).noalias() = T.transpose() * Gt;
  jacobian_gradient(J_W, G_.leftCols(n), grad);
  return w;
}

double Measures::manipulability_cholesky(const Eigen::Ref<const Matrix6Xd>& J_W,
                                         const Eigen::Ref<const Eigen::MatrixXd>& T,
                                         Eigen::Ref<Eigen::VectorXd> grad) {
  const auto m = T.rows();
  const auto n = J_W.cols();
  if (m > n) return manipulability(J_W, T, grad);
  auto J = J_.topLeftCorner(m, n);
  J.noalias() = T * J_W;
  auto A = A_.topLeftCorner(m, m);
  A.noalias() = J * J.transpose();
  Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(A);  // in place: A holds L
  if (llt.info() != Eigen::Success) return manipulability(J_W, T, grad);
  double w = 1.0;
  for (Eigen::Index i = 0; i < m; ++i) w *= A(i, i);  // √det(J Jᵀ) = Π L_ii
  if (!(w > 1e-9)) return manipulability(J_W, T, grad);
  if (grad.size() == 0) return w;
  // G = w (J Jᵀ)⁻¹ J.
  auto Gt = Gt_.topLeftCorner(m, n);
  Gt = J;
  llt.solveInPlace(Gt);
  Gt *= w;
  G_.leftCols(n).noalias() = T.transpose() * Gt;
  jacobian_gradient(J_W, G_.leftCols(n), grad);
  return w;
}

double Measures::condition_number(const Eigen::Ref<const Matrix6Xd>& J_W,
                                  const Eigen::Ref<const Eigen::MatrixXd>& T,
                                  Eigen::Ref<Eigen::VectorXd> grad) {
  const auto m = T.rows();
  const auto n = J_W.cols();
  J_.topLeftCorner(m, n).noalias() = T * J_W;
  svd_.compute(J_.topLeftCorner(m, n));
  return condition_number(svd_, J_W, T, grad);
}

double Measures::condition_number(const JacobiSvd& svd, const Eigen::Ref<const Matrix6Xd>& J_W,
                                  const Eigen::Ref<const Eigen::MatrixXd>& T,
                                  Eigen::Ref<Eigen::VectorXd> grad) {
  const int m = svd.rows();
  const int n = svd.cols();
  const int k = svd.size();
  const auto s = svd.singular_values();
  const double smax = s[0];
  const double smin = s[k - 1];
  if (!(smin > 0.0)) {
    if (grad.size() > 0) grad.setZero();
    return std::numeric_limits<double>::infinity();
  }
  const double kappa = smax / smin;
  if (grad.size() == 0) return kappa;
  auto Gt = Gt_.topLeftCorner(m, n);
  Gt.setZero();
  add_outer(Gt, 1.0 / smin, svd.matrix_u().col(0), svd.matrix_v().col(0));
  add_outer(Gt, -smax / (smin * smin), svd.matrix_u().col(k - 1), svd.matrix_v().col(k - 1));
  G_.leftCols(n).noalias() = T.transpose() * Gt;
  jacobian_gradient(J_W, G_.leftCols(n), grad);
  return kappa;
}

double Measures::gravity_torque_norm(const RobotModel& model, RobotData& data,
                                     const Eigen::Ref<const Eigen::VectorXd>& q,
                                     const Eigen::Ref<const Eigen::MatrixXd>& W,
                                     Eigen::Ref<Eigen::VectorXd> grad) {
  const Eigen::VectorXd& g = gravity_torque(model, data, q);
  Wg_.noalias() = W * g;
  const double p = g.dot(Wg_);
  if (grad.size() > 0) {
    gravity_torque_derivative(model, data, dg_);
    grad.noalias() = 2.0 * dg_.transpose() * Wg_;
  }
  return p;
}

}  // namespace nullspace::reactive
