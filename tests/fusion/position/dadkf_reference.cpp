// The DAD-KF's 18-state reference forms (thesis §5.1.2): the dense
// textbook predict and update (eq 5.1.25-5.1.28), their in-place block forms,
// and the 18-state wrappers of the per-axis form DadKf::update() runs
// (dad::axis_predict, dad::axis_update). test_dadkf.cpp holds each against
// the others; the probe runs only the per-axis form (fusion/dadkf.cpp).
#include "dadkf_reference.hpp"

#include <Eigen/Cholesky>

namespace fusion::dadkf_ref {

namespace {

using Block6 = Eigen::Matrix<float, dad::kBlock, dad::kBlock>;

}  // namespace

HMat measurement_matrix() {
  HMat H = HMat::Zero();
  for (int i = 0; i < dad::kMeas; ++i) H(i, dad::kMeasState[i]) = 1.0f;
  return H;
}

namespace {

void add_process_noise(StateMat& P, const Vec3f& var_a, const Vec3f& var_b, float rigid_var, float dt) {
  // Only the nonzeros of Q: per axis the 2x2 blocks of A, B, their
  // differences and the cross terms (both triangles, the same value).
  const float va[3] = {var_a.x, var_a.y, var_a.z}, vb[3] = {var_b.x, var_b.y, var_b.z};
  const float g_p = 0.5f * dt * dt, g_v = dt;  // G = [dt^2/2; dt] per axis (eq 5.1.16)
  for (int j = 0; j < 3; ++j) {
    const int pa = dad::kPaN + j, vA = dad::kVaN + j, pb = dad::kPbN + j, vB = dad::kVbN + j;
    const int dp = dad::kDpN + j, dv = dad::kDvN + j;
    const float qa[2][2] = {{va[j] * g_p * g_p, va[j] * g_p * g_v}, {va[j] * g_v * g_p, va[j] * g_v * g_v}};
    const float qb[2][2] = {{vb[j] * g_p * g_p, vb[j] * g_p * g_v}, {vb[j] * g_v * g_p, vb[j] * g_v * g_v}};
    const int ia[2] = {pa, vA}, ib[2] = {pb, vB}, id[2] = {dp, dv};
    for (int r = 0; r < 2; ++r) {
      for (int c = 0; c < 2; ++c) {
        P(ia[r], ia[c]) += qa[r][c];
        P(ib[r], ib[c]) += qb[r][c];
        P(ia[r], id[c]) += qa[r][c];    // cov(w_A, w_A - w_B) = Q_A
        P(id[c], ia[r]) += qa[r][c];
        P(ib[r], id[c]) -= qb[r][c];    // cov(w_B, w_A - w_B) = -Q_B
        P(id[c], ib[r]) -= qb[r][c];
        P(id[r], id[c]) += qa[r][c] + qb[r][c];
      }
    }
    P(dp, dp) += rigid_var;
    P(dv, dv) += rigid_var / (dt * dt);
  }
}

}  // namespace

StateMat process_noise(const Vec3f& var_a, const Vec3f& var_b, float rigid_var, float dt) {
  StateMat Q = StateMat::Zero();
  add_process_noise(Q, var_a, var_b, rigid_var, dt);
  return Q;
}

void predict_dense(StateVec& x, StateMat& P, const Vec3f& aa, const Vec3f& ab, float dt, const StateMat& Q) {
  Block6 F1 = Block6::Identity();
  F1.topRightCorner<3, 3>() = dt * Eigen::Matrix3f::Identity();
  StateMat F = StateMat::Zero();
  F.block<6, 6>(dad::kBlockA, dad::kBlockA) = F1;
  F.block<6, 6>(dad::kBlockB, dad::kBlockB) = F1;
  F.block<6, 6>(dad::kBlockD, dad::kBlockA) = F1;   // eq 5.1.18 third block row, same-tick form
  F.block<6, 6>(dad::kBlockD, dad::kBlockB) = -F1;
  Eigen::Matrix<float, dad::kBlock, 3> G1 = Eigen::Matrix<float, dad::kBlock, 3>::Zero();
  G1.topRows<3>() = (0.5f * dt * dt) * Eigen::Matrix3f::Identity();
  G1.bottomRows<3>() = dt * Eigen::Matrix3f::Identity();
  Eigen::Matrix<float, dad::kStates, 6> G = Eigen::Matrix<float, dad::kStates, 6>::Zero();
  G.block<6, 3>(dad::kBlockA, 0) = G1;
  G.block<6, 3>(dad::kBlockB, 3) = G1;
  G.block<6, 3>(dad::kBlockD, 0) = G1;
  G.block<6, 3>(dad::kBlockD, 3) = -G1;
  Eigen::Matrix<float, 6, 1> u;
  u(0) = aa.x;
  u(1) = aa.y;
  u(2) = aa.z;
  u(3) = ab.x;
  u(4) = ab.y;
  u(5) = ab.z;
  const StateVec xn = F.lazyProduct(x) + G.lazyProduct(u);
  x = xn;
  const StateMat FP = F.lazyProduct(P);
  const StateMat Pn = FP.lazyProduct(F.transpose()) + Q;
  P = 0.5f * (Pn + Pn.transpose());  // through a temporary (STYLE §7)
}

namespace {

// x <- F x + G u and P <- F P F^T (lower triangle current), no Q.
void predict_moments(StateVec& x, StateMat& P, const Vec3f& aa, const Vec3f& ab, float dt) {
  using dad::kBlockA;
  using dad::kBlockB;
  using dad::kBlockD;
  const float h = 0.5f * dt * dt;
  const float a[2][3] = {{aa.x, aa.y, aa.z}, {ab.x, ab.y, ab.z}};
  const int base[2] = {kBlockA, kBlockB};
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 3; ++j) {
      const int p = base[i] + j, v = base[i] + 3 + j;
      x(p) += x(v) * dt + a[i][j] * h;
      x(v) += a[i][j] * dt;
    }
  }
  for (int k = 0; k < dad::kBlock; ++k) x(kBlockD + k) = x(kBlockA + k) - x(kBlockB + k);

  // F P F^T in place. On the A/B part F is blockdiag(F^1, F^1) with F^1 =
  // [I dt I; 0 I]: add dt x the velocity rows to the position rows, then the
  // same on the columns (the velocity rows/columns are unchanged by F). The
  // D rows [F^1, -F^1, 0] do not read the old D states: the new D rows are
  // the new A rows minus the new B rows, and likewise the D-D block.
  constexpr int kAB = 2 * dad::kBlock;
  constexpr int kPos[6] = {dad::kPaN, dad::kPaE, dad::kPaD, dad::kPbN, dad::kPbE, dad::kPbD};
  for (int p : kPos) {
    for (int c = 0; c < kAB; ++c) P(p, c) += dt * P(p + 3, c);
  }
  for (int p : kPos) {
    for (int r = 0; r < kAB; ++r) P(r, p) += dt * P(r, p + 3);
  }
  for (int k = 0; k < dad::kBlock; ++k) {
    for (int c = 0; c < kAB; ++c) {
      const float d = P(kBlockA + k, c) - P(kBlockB + k, c);
      P(kBlockD + k, c) = d;
      P(c, kBlockD + k) = d;
    }
  }
  for (int k = 0; k < dad::kBlock; ++k) {
    for (int l = 0; l < dad::kBlock; ++l) {
      P(kBlockD + k, kBlockD + l) = P(kBlockD + k, kBlockA + l) - P(kBlockD + k, kBlockB + l);
    }
  }
}

// Exactly symmetric from the lower triangle (STYLE §7: P stays symmetric).
void mirror_lower(StateMat& P) {
  for (int b = 0; b < dad::kStates; ++b) {
    for (int a = b + 1; a < dad::kStates; ++a) P(b, a) = P(a, b);
  }
}
}  // namespace

void predict_blocks(StateVec& x, StateMat& P, const Vec3f& aa, const Vec3f& ab, float dt, const StateMat& Q) {
  predict_moments(x, P, aa, ab, dt);
  P += Q;
  mirror_lower(P);
}

void predict_sparse(StateVec& x, StateMat& P, const Vec3f& aa, const Vec3f& ab, float dt, const Vec3f& var_a,
                    const Vec3f& var_b, float rigid_var) {
  predict_moments(x, P, aa, ab, dt);
  add_process_noise(P, var_a, var_b, rigid_var, dt);
  mirror_lower(P);
}

namespace {

// K^T = S^-1 (H P), column by column.
bool solve_gain_t(const MeasMat& S, const Eigen::Matrix<float, dad::kMeas, dad::kStates>& HP,
                  Eigen::Matrix<float, dad::kMeas, dad::kStates>& Kt) {
  const Eigen::LDLT<MeasMat> ldlt(S);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return false;
  const MeasVec d = ldlt.vectorD();
  for (int i = 0; i < dad::kMeas; ++i) {
    if (!(d(i) > 0.0f) || !finite(d(i))) return false;
  }
  for (int c = 0; c < dad::kStates; ++c) {
    const MeasVec rhs = HP.col(c);
    MeasVec sol = rhs;
    ldlt.solveInPlace(sol);  // into a plain vector: solving into a Block takes a malloc path
    Kt.col(c) = sol;
  }
  return Kt.allFinite();
}

}  // namespace

bool update_dense(StateVec& x, StateMat& P, const MeasVec& z, const MeasVec& r) {
  const HMat H = measurement_matrix();
  const Eigen::Matrix<float, dad::kMeas, dad::kStates> HP = H.lazyProduct(P);
  const MeasMat S = HP.lazyProduct(H.transpose()) + MeasMat(r.asDiagonal());
  Eigen::Matrix<float, dad::kMeas, dad::kStates> Kt;
  if (!solve_gain_t(S, HP, Kt)) return false;
  const Eigen::Matrix<float, dad::kStates, dad::kMeas> K = Kt.transpose();
  const MeasVec nu = z - H.lazyProduct(x);
  const StateVec xn = x + K.lazyProduct(nu);
  x = xn;
  const StateMat IKH = StateMat::Identity() - K.lazyProduct(H);
  const StateMat Pn = IKH.lazyProduct(P);  // eq 5.1.28
  P = 0.5f * (Pn + Pn.transpose());
  return true;
}

bool update_blocks(StateVec& x, StateMat& P, const MeasVec& z, const MeasVec& r) {
  // H is a selection and R is diagonal, so the batch update of eq
  // 5.1.26-5.1.28 equals nine scalar updates in turn (the measurements are
  // independent given the state): for measurement i on state s,
  //   S = P(s,s) + r_i,  k = P(:,s) / S,  x += k (z_i - x_s),  P -= k P(s,:).
  // No factorisation and no 18x9 gain: 9 x 171 multiply-adds on the lower
  // triangle, mirrored once, against ~5k for the batch form (LDLT of S, 18
  // solves, K (H P)); the probe's per-axis form takes the same scalar updates.
  // Each scalar update is a complete update by itself, so if a later S is
  // not positive (P not positive semi-definite) the filter stops there with
  // the measurements taken so far and returns false; a first S that fails
  // (or a non-finite r) leaves x and P unchanged.
  for (int i = 0; i < dad::kMeas; ++i) {
    if (!(r(i) > 0.0f) || !finite(r(i))) return false;
  }
  float c[dad::kStates];
  bool ok = true;
  for (int i = 0; i < dad::kMeas && ok; ++i) {
    const int s = dad::kMeasState[i];
    const float S = P(s, s) + r(i);  // H P H^T + R for this measurement
    if (!(S > 0.0f) || !finite(S)) {
      ok = false;
      break;
    }
    const float inv_s = 1.0f / S;
    const float nu = z(i) - x(s);
    // Column s of the symmetric P from its lower triangle (the half kept current).
    for (int a = 0; a < dad::kStates; ++a) c[a] = a >= s ? P(a, s) : P(s, a);
    for (int a = 0; a < dad::kStates; ++a) x(a) += c[a] * inv_s * nu;
    for (int b = 0; b < dad::kStates; ++b) {
      const float kb = c[b] * inv_s;
      for (int a = b; a < dad::kStates; ++a) P(a, b) -= c[a] * kb;  // lower triangle (column-major)
    }
  }
  mirror_lower(P);
  return ok;
}

void predict_axes(StateVec& x, StateMat& P, const Vec3f& aa, const Vec3f& ab, float dt, const Vec3f& var_a,
                  const Vec3f& var_b, float rigid_var) {
  dad::AxisKf axes[dad::kAxes];
  const float ua[3] = {aa.x, aa.y, aa.z}, ub[3] = {ab.x, ab.y, ab.z};
  const float qa[3] = {var_a.x, var_a.y, var_a.z}, qb[3] = {var_b.x, var_b.y, var_b.z};
  for (int j = 0; j < dad::kAxes; ++j) {
    axes[j] = dad::axis_of(x, P, j);
    dad::axis_predict(axes[j], ua[j], ub[j], dt, qa[j], qb[j], rigid_var);
  }
  dad::put_axes(axes, x, P);
}

bool update_axes(StateVec& x, StateMat& P, const MeasVec& z, const MeasVec& r) {
  for (int i = 0; i < dad::kMeas; ++i) {
    if (!(r(i) > 0.0f) || !finite(r(i))) return false;
  }
  dad::AxisKf axes[dad::kAxes];
  bool ok = true;
  for (int j = 0; j < dad::kAxes; ++j) {
    axes[j] = dad::axis_of(x, P, j);
    const float zj[3] = {z(dad::kZaN + j), z(dad::kZbN + j), z(dad::kZdN + j)};
    const float rj[3] = {r(dad::kZaN + j), r(dad::kZbN + j), r(dad::kZdN + j)};
    if (!dad::axis_update(axes[j], zj, rj)) ok = false;
  }
  dad::put_axes(axes, x, P);
  return ok;
}

}  // namespace fusion::dadkf_ref
