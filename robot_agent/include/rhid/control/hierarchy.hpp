#pragma once
// The dynamically consistent hierarchy, eqs. (11)-(13) / (35)-(36):
//   Q_i = J_i A^-1,  Qbar_i = Q_i N_{i-1},  Qbar_i^#A = A Qbar_i^T (Qbar_i A Qbar_i^T)^+,
//   tau_i = Qbar_i^#A (u_i - Q_i sum_{k<i} tau_k - mu_i),  mu_i = -Q_i b + Jdot_i qd  (8),
//   N_i = N_{i-1} - Qbar_i^#A Qbar_i,  N_0 = I,  tau = sum_i tau_i.
// (36) writes mu-tilde_i = Q_i h - Jdot_i qd, the negative of (8)'s mu, with alpha_i =
// Q_i sum tau_k - mu-tilde_i; both give the same tau_i, which is what is implemented.
//
// How it is computed (the same quantities, fewer flops). The recursion carries the symmetric
// matrix S_i = A^-1 N_i instead of N_i (S_0 = A^-1; A^-1 N_i is symmetric for every i, which
// (13) preserves). Then
//   Qbar_i = J_i A^-1 N_{i-1} = J_i S_{i-1}                       (one product instead of two)
//   tau_i = A Qbar_i^T X r_i,  r_i = u_i - Q_i sum tau_k - mu_i      (X: the inverse below)
//   S_i = S_{i-1} - Qbar_i^T X Qbar_i                               ((13) times A^-1)
// Qbar_i A Qbar_i^T is formed as that symmetric product. (By (17) it equals Qbar_i J_i^T,
// which is cheaper, but that form leans on S A S = S, which rounding breaks by ~eps cond(A):
// the projector identities (14)-(19) then hold ten times less accurately.)
// N_i = A S_i and Qbar_i^#A are formed only when asked for (nullspace(), qbarSharp()). Rows
// with a single entry +-1 (joint limits, the posture level) are read off A^-1 and S, not
// multiplied. The last level needs no S update.
//
// Rank: a lower level loses the directions higher levels took. (Qbar A Qbar^T) is factored
// by an LDLT with symmetric pivoting that stops at pivots below
//   rank_threshold * max_k (J_i A^-1 J_i^T)_kk
// (the unprojected task's own scale), and the inverse is the generalized inverse on the kept
// pivots. Whatever X is used, tau_i stays in the range of A N_{i-1}^T, so higher levels'
// accelerations are untouched (no damping, hence no leak); the directions dropped are counted
// as the level's lost rank (a conflict with a higher level, or a singularity). With the
// factor P M P^T = L D L^T on the kept pivots, Qbar^T X Qbar = Z D^-1 Z^T, Z = Qbar^T P^T L^-T:
// the update of S is a sum of symmetric rank-1 terms.
//
// Conflict test: a row that is not exactly but *nearly* in the span of the rows higher levels
// kept passes that threshold, and its exact inverse then asks for huge accelerations (the
// youBot's case: with the end-effector orientation held and the wrist's obstacle row active,
// the end effector's motion along that row is left only to the 2-4 mm lever of arm joint 5,
// and the position level's pivot there falls to 3e-8 of its scale). So on a tested level the
// rows are taken one by one, and a row is kept only when, measured in joint space with the
// Euclidean inner product, its part outside everything already held (the higher levels' kept
// rows and the rows of its level kept before it) has
//   squared norm > conflict_threshold * its squared norm   (default 1e-2: sin > 0.1, 5.7 deg)
// This is K's pivot against the row's norm, K = J P J^T (P: the projector off the higher kept
// rows, J P J^T = J J^T - (U^T J^T)^T (U^T J^T) with U an orthonormal basis of them), factored
// beside Qbar A Qbar^T with the same pivots, which are taken in K's order: the row farthest
// from what is held first. So a near-conflict hidden in a combination of rows is found too
// (rows r0 + 0.05 e and r0 + 0.05 e + 0.3 e2 under a level holding r0: one is dropped), and a
// level's own nearly parallel rows count as well (a near-singularity of the task itself). The
// metric is the joint space's, not A's: in the A^-1 metric a row that only the heavy base can
// still serve looks as lost as a singular one (a ratio of 2-5e-2 in Exp. 1's normal
// operation), while in joint space it is not (Exp. 1 is unchanged up to 3e-2; the youBot's
// wrist case is below 1e-3). The test applies to every level with conflict_test set (the
// posture level turns it off: it takes whatever is left), the first one too, where only its
// own rows are already held. The basis grows by the kept rows' parts outside it, which K's
// factor orthogonalizes on the way (a Gram-Schmidt step per kept row from L_K, no projections;
// at thresholds below 1e-3, where that is orthogonal only to ~eps / threshold, by projections).
// A dropped row is given up: it is not protected from lower levels, while every kept row
// still is (to rounding, tests/control/test_hierarchy.cpp). It is a hard switch, with no
// hysteresis: near the threshold a kept row's torque is ~1/sin = 10x the free one's, and
// dropping it is a step in torque (Exp. 2's largest step-to-step change: 2.5 N m).
//
// Inequality levels (joint limits, obstacles) pass rows with activation f < 1; for those the
// desired acceleration is an intermediate value, in one of two forms:
//  - kPaper, (61)/(69): u'_j = f_j u_j + (1 - f_j) Q_j (sum_{k<i} tau_k + tau_[\j]),
//    tau_[\j] being (12) for the level's other rows (70). (The higher-level torque term, which
//    the paper's shorthand omits at level 1, is kept so the formula holds at any level.) At
//    f = 0 the row asks for the acceleration the rows of its own level give it, which is not
//    what the lower levels were doing: a row entering its buffer freezes that direction, and
//    leaving it releases the lower levels at once.
//  - kFull: u'_j = f_j u_j + (1 - f_j) e''_j(free), e''_j(free) = Q_j tau_free + mu_j being the
//    row's acceleration in the hierarchy solved without the rows that are not fully active
//    (lower levels included). At f = 0 the row asks for what happens anyway, so adding or
//    removing it changes nothing: activation is continuous. It costs a second solve on steps
//    where some row has 0 < f < 1, from the first level with such a row down (the levels above
//    are the same in both solves and are kept from the first; each row's Q row, mu and scale
//    are formed once). (This is the intermediate value of Mansard et al. 2009, which (61)
//    abbreviates.)

#include <array>

#include "rhid/control/task.hpp"

namespace rhid {

inline constexpr int kMaxLevels = 8;

using LevelMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxLevelRows, kMaxLevelRows>;
using LevelSharp = Eigen::Matrix<double, kNv, Eigen::Dynamic, 0, kNv, kMaxLevelRows>;

// LDLT with symmetric pivoting of a symmetric positive semi-definite matrix, truncated at the
// first pivot below a threshold. Fixed capacity: never allocates.
//
// Pivot order: the largest remaining diagonal entry; of entries equal to within kPivotTie
// (relative), the first row. On a level that loses rank the kept rows decide the result (the
// generalized inverse satisfies the kept rows and ignores the others), so an exact tie must
// not be broken by rounding noise: the posture level after the end-effector tasks has one
// (base yaw and arm joint 1 give equal pivots), and a strict "largest" there picked a
// different row from one step to the next as rounding went, and the posture torque jumped
// between two solutions.
class TruncatedLdlt {
 public:
  using Storage = Eigen::Matrix<double, kMaxLevelRows, kMaxLevelRows>;
  static constexpr double kPivotTie = 1e-10;

  // Reads the lower triangles of M and, if both given, of projected, with the rows' squared
  // norms (see inputProjected()).
  void compute(const LevelMatrix& M, double threshold, const LevelMatrix* projected = nullptr,
               const double* row_norms = nullptr, double conflict = 0.0);
  // The same on a matrix written in place: fill the lower triangle of input(m)'s top-left
  // m x m block (the upper triangle is neither read nor kept), optionally that of inputFree(),
  // then factor(threshold, conflict).
  Storage& input(int m) {
    m_ = m;
    has_conflict_ = false;
    return W_;
  }
  // The conflict test's input (after input()): the Gram matrix K of the rows with the higher
  // levels' rows projected out, and each row's squared norm. K is factored alongside W with the
  // same pivots, which are then taken in K's order (largest pivot relative to its row's norm
  // first), and a pivot is kept only when K's is also above `conflict` times its row's squared
  // norm: the squared sine of the angle between the row and everything already held (the
  // higher levels' rows and the rows of its level kept before it).
  Storage& inputProjected() {
    has_conflict_ = true;
    return K_;
  }
  std::array<double, kMaxLevelRows>& rowNorms() { return norms_; }
  void factor(double threshold, double conflict = 0.0);

  int rank() const { return rank_; }
  int size() const { return m_; }
  // B <- X B with X the generalized inverse on the kept pivots (entries beyond the rank are 0).
  template <typename Derived>
  void solveInPlace(Eigen::MatrixBase<Derived>& B) const;

  // The factor P M P^T = L D L^T on the first rank() pivots: row k of P M P^T is row perm(k)
  // of M; L is unit lower triangular. Only the lower triangle of M is read.
  int perm(int k) const { return perm_[k]; }
  double d(int k) const { return W_(k, k); }
  double l(int i, int k) const { return W_(i, k); }  // i > k
  // With the conflict test, the factor of K on the same pivots: P K P^T = L_K D_K L_K^T.
  double conflictL(int i, int k) const { return K_(i, k); }  // i > k

 private:
  Storage W_, K_;
  std::array<double, kMaxLevelRows> norms_{};
  std::array<int, kMaxLevelRows> perm_{};
  int m_ = 0, rank_ = 0;
  bool has_conflict_ = false;
};

struct LevelReport {
  int rows = 0;       // m_i
  int rank = 0;       // kept pivots
  int lost_rank = 0;  // rows - rank: directions this level could not control
};

enum class IntermediateValue { kPaper, kFull };

class Hierarchy {
 public:
  explicit Hierarchy(double rank_threshold = 1e-8, IntermediateValue mode = IntermediateValue::kPaper,
                     double conflict_threshold = 1e-2)
      : rank_threshold_(rank_threshold), conflict_threshold_(conflict_threshold), mode_(mode) {}

  // Solves levels[0] (highest) .. levels[count-1]. A, A^-1 and b from the controller's model;
  // A^-1 is taken as exactly symmetric (its rows are read as its columns), as the controller's
  // inverse is. An inverse with rounding asymmetry gives results that differ by that rounding.
  // Returns false (tau = 0) when any input or the result is not finite; the introspection below
  // then reads as empty (no rows, zero torques, rank 0, a NaN null space), not as an earlier
  // solve's.
  bool solve(const MatN& A, const MatN& Ainv, const VecN& b, const LevelRows* levels, int count, VecN& tau);

  const LevelReport& report(int level) const { return reports_[level]; }
  // Introspection for tests of (14)-(19), from the last solve: Qbar_i, Qbar_i^#A, the projector
  // N a level was solved in (I for the first level), tau_i. Qbar^#A and N are formed on demand.
  LevelJacobian qbar(int level) const { return qbar_t_[level].leftCols(reports_[level].rows).transpose(); }
  LevelSharp qbarSharp(int level) const;
  MatN nullspace(int level) const { return A_ * S_[level]; }
  const VecN& levelTorque(int level) const { return tau_[level]; }
  // The factor of the level's Qbar A Qbar^T: which of the rows passed to it were kept
  // (perm(k) for k < rank(), in the order of the rows with f > 0 the level was given).
  const TruncatedLdlt& levelFactor(int level) const { return ldlt_[level]; }
  double rankThreshold() const { return rank_threshold_; }
  double conflictThreshold() const { return conflict_threshold_; }
  IntermediateValue intermediateValue() const { return mode_; }

 private:
  // Which rows a pass of the recursion takes, and what they ask for:
  //  kBlend: every row; rows with f < 1 get the paper's intermediate value (61)/(69);
  //  kFree:  only the rows that are fully active (f >= 1 or not an inequality level);
  //  kFinal: every row; rows with f < 1 ask for f u + (1 - f) e''(free) (kFull).
  enum class Pass { kBlend, kFree, kFinal };
  // Solves levels start.. of a pass; start > 0 resumes the kFinal pass where the kFree pass left
  // the levels above (resume_level_: the first level with a partially active row).
  bool solveLevels(const MatN& A, const MatN& Ainv, const VecN& b, const LevelRows* levels, int count, VecN& tau,
                   Pass pass, int start);
  // A refused solve: tau = 0, the introspection cleared; returns false.
  bool refuse(VecN& tau);
  // Per level, by row index in its LevelRows: what a row contributes that does not depend on
  // the pass (its Q row, mu, scale, whether it is a unit row), formed once per solve.
  struct RowCache {
    Eigen::Matrix<double, kNv, kMaxLevelRows> Qt;
    std::array<int, kMaxLevelRows> unit{};
    std::array<double, kMaxLevelRows> sign{}, mu{}, scale{};
    std::array<bool, kMaxLevelRows> have{};
  };
  std::array<RowCache, kMaxLevels> cache_;
  VecN Ainv_b_ = VecN::Zero();
  MatN U_ = MatN::Zero(), U_resume_ = MatN::Zero();  // the conflict test's basis; where kFinal resumes
  int n_kept_resume_ = 0;
  int resume_level_ = 0;
  double rank_threshold_;
  double conflict_threshold_;
  IntermediateValue mode_;
  std::array<LevelReport, kMaxLevels> reports_{};
  std::array<Eigen::Matrix<double, kNv, kMaxLevelRows>, kMaxLevels> qbar_t_;  // Qbar_i^T, its first rows() columns
  std::array<TruncatedLdlt, kMaxLevels> ldlt_;  // of Qbar_i A Qbar_i^T
  MatN A_ = MatN::Identity();
  std::array<MatN, kMaxLevels> S_;  // S_[i] = A^-1 N_{i-1}: what level i is solved in
  std::array<VecN, kMaxLevels> tau_;
  VecN qdd_free_minus_ = VecN::Zero();  // A^-1 (tau_free - b), for kFinal
};

template <typename Derived>
void TruncatedLdlt::solveInPlace(Eigen::MatrixBase<Derived>& B) const {
  const int cols = static_cast<int>(B.cols());
  for (int c = 0; c < cols; ++c) {
    std::array<double, kMaxLevelRows> y{};
    for (int k = 0; k < m_; ++k) y[k] = B(perm_[k], c);
    // L11 y = Pb (unit lower), y /= D, L11^T x = y; trailing entries are 0.
    for (int k = 0; k < rank_; ++k)
      for (int j = 0; j < k; ++j) y[k] -= W_(k, j) * y[j];
    for (int k = 0; k < rank_; ++k) y[k] /= W_(k, k);
    for (int k = rank_ - 1; k >= 0; --k)
      for (int j = k + 1; j < rank_; ++j) y[k] -= W_(j, k) * y[j];
    for (int k = rank_; k < m_; ++k) y[k] = 0.0;
    for (int k = 0; k < m_; ++k) B(perm_[k], c) = y[k];
  }
}

}  // namespace rhid
