#pragma once
// The DAD-KF's 18-state forms, kept as the reference the tests hold the
// probe's per-axis filter against (fusion/README.md "DAD-KF (dadkf.hpp)"):
// the dense textbook predict/update, the same from the blocks of F in
// place, and the per-axis form (dad::axis_predict, dad::axis_update, what
// DadKf::update() runs) on an 18-state x and P.
#include <Eigen/Core>

#include "fusion/dadkf.hpp"

namespace fusion::dadkf_ref {

using StateVec = DadKf::StateVec;
using StateMat = DadKf::StateMat;
using MeasVec = Eigen::Matrix<float, dad::kMeas, 1>;
using MeasMat = Eigen::Matrix<float, dad::kMeas, dad::kMeas>;
using HMat = Eigen::Matrix<float, dad::kMeas, dad::kStates>;
static_assert(sizeof(MeasMat) == dad::kMeas * dad::kMeas * sizeof(float), "fixed-size, no heap");

/// Process noise for per-axis acceleration variances of A and B (m/s^2)^2
/// and the independent dp variance (m^2), with the structure of
/// fusion/README.md "DAD-KF (dadkf.hpp)" (Q_dd = Q_A + Q_B, Q_Ad = Q_A, Q_Bd = -Q_B).
StateMat process_noise(const Vec3f& accel_var_a, const Vec3f& accel_var_b, float rigid_var_m2, float dt_s);
/// x <- F x + G u, P <- F P F^T + Q; dense matrices (eq 5.1.25).
void predict_dense(StateVec& x, StateMat& P, const Vec3f& accel_a, const Vec3f& accel_b, float dt_s,
                   const StateMat& Q);
/// The same from the blocks of F, in place (equal up to rounding).
void predict_blocks(StateVec& x, StateMat& P, const Vec3f& accel_a, const Vec3f& accel_b, float dt_s,
                    const StateMat& Q);
/// predict_blocks with Q added from its nonzeros: equals
/// predict_blocks(..., process_noise(var_a, var_b, rigid_var, dt)).
void predict_sparse(StateVec& x, StateMat& P, const Vec3f& accel_a, const Vec3f& accel_b, float dt,
                    const Vec3f& var_a, const Vec3f& var_b, float rigid_var_m2);
/// Eq 5.1.26-5.1.28 with the explicit H and R = diag(r): dense. False if S
/// is not positive definite (nothing changed).
bool update_dense(StateVec& x, StateMat& P, const MeasVec& z, const MeasVec& r_diag);
/// The same as nine scalar updates (H a selection, R diagonal), in place.
bool update_blocks(StateVec& x, StateMat& P, const MeasVec& z, const MeasVec& r_diag);
HMat measurement_matrix();
/// predict_sparse / update_blocks in the per-axis form (what DadKf::update()
/// runs): the axis blocks of x and P are filtered on their own and the
/// cross-axis terms of P are set to zero. Equal to the 18-state forms when
/// P has no cross-axis covariance, which the filter never creates.
void predict_axes(StateVec& x, StateMat& P, const Vec3f& accel_a, const Vec3f& accel_b, float dt,
                  const Vec3f& var_a, const Vec3f& var_b, float rigid_var_m2);
bool update_axes(StateVec& x, StateMat& P, const MeasVec& z, const MeasVec& r_diag);

}  // namespace fusion::dadkf_ref
