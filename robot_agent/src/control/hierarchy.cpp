#include "rhid/control/hierarchy.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace rhid {

void TruncatedLdlt::compute(const LevelMatrix& M, double threshold, const LevelMatrix* projected,
                            const double* row_norms, double conflict) {
  const int m = static_cast<int>(M.rows());
  input(m).topLeftCorner(m, m).triangularView<Eigen::Lower>() = M.triangularView<Eigen::Lower>();
  if (projected && row_norms) {
    inputProjected().topLeftCorner(m, m).triangularView<Eigen::Lower>() = projected->triangularView<Eigen::Lower>();
    for (int i = 0; i < m; ++i) rowNorms()[i] = row_norms[i];
  }
  factor(threshold, conflict);
}

namespace {

// The smallest conflict threshold for which the basis grows from K's factor (see solveLevels).
constexpr double kFactorBasisMinConflict = 1e-3;

// The two kernels below are forced inline into factor(): g++ 12 keeps them as calls otherwise,
// and inlined the step is ~2 % faster (10 interleaved bench_control runs, results bit-identical).
//
// Symmetric swap of rows and columns k < p of a lower triangle: the rows of L already formed
// (columns < k), the two pivots, and the trailing entries of columns k and p.
[[gnu::always_inline]] inline void swapLower(TruncatedLdlt::Storage& W, int m, int k, int p) {
  for (int j = 0; j < k; ++j) std::swap(W(k, j), W(p, j));
  std::swap(W(k, k), W(p, p));
  for (int i = k + 1; i < p; ++i) std::swap(W(i, k), W(p, i));
  for (int i = p + 1; i < m; ++i) std::swap(W(i, k), W(i, p));
}

// One elimination step on pivot k: W_ij -= W_ik W_jk / d on the trailing lower triangle, then
// column k of L = W_ik / d.
[[gnu::always_inline]] inline void eliminate(TruncatedLdlt::Storage& W, int m, int k) {
  const double inv_d = 1.0 / W(k, k);
  for (int j = k + 1; j < m; ++j) {
    const double l_j = W(j, k) * inv_d;
    for (int i = j; i < m; ++i) W(i, j) -= W(i, k) * l_j;
  }
  for (int i = k + 1; i < m; ++i) W(i, k) *= inv_d;
}

}  // namespace

void TruncatedLdlt::factor(double threshold, double conflict) {
  for (int k = 0; k < m_; ++k) perm_[k] = k;
  rank_ = 0;
  const bool with_conflict = has_conflict_ && conflict > 0.0;
  // A pivot may be kept when it is above the threshold and, with the conflict test, when the
  // row's part outside the higher levels' rows and the rows kept before it (K's pivot) is above
  // `conflict` times the row's squared norm (see the header).
  const auto keepable = [&](int i) {
    return W_(i, i) > threshold && (!with_conflict || K_(i, i) > conflict * norms_[perm_[i]]);
  };
  // The pivot order: the largest W pivot; with the conflict test, the largest K pivot relative
  // to its row's norm (the row farthest from what is already held). Of those equal to the
  // largest within kPivotTie (relative), the first row.
  const auto score = [&](int i) { return with_conflict ? K_(i, i) / norms_[perm_[i]] : W_(i, i); };
  for (int k = 0; k < m_; ++k) {
    int p = -1;
    double largest = 0.0;
    for (int i = k; i < m_; ++i)
      if (keepable(i) && (p < 0 || score(i) > largest)) {
        largest = score(i);
        p = i;
      }
    if (p < 0) break;
    p = k;
    while (!keepable(p) || score(p) < largest - kPivotTie * std::abs(largest)) ++p;
    if (p != k) {
      swapLower(W_, m_, k, p);
      if (with_conflict) swapLower(K_, m_, k, p);
      std::swap(perm_[k], perm_[p]);
    }
    eliminate(W_, m_, k);
    if (with_conflict) eliminate(K_, m_, k);  // K_kk > conflict * norm > 0 here
    rank_ = k + 1;
  }
}

namespace {

// The column of a row's only nonzero entry when that entry is +-1 (joint limits, posture), else -1.
template <typename Row>
int unitColumn(const Row& row, double& sign) {
  int c = -1;
  for (int j = 0; j < kNv; ++j) {
    const double v = row[j];
    if (v == 0.0) continue;
    if (c >= 0 || (v != 1.0 && v != -1.0)) return -1;
    c = j;
    sign = v;
  }
  return c;
}

}  // namespace

bool Hierarchy::solve(const MatN& A, const MatN& Ainv, const VecN& b, const LevelRows* levels, int count, VecN& tau) {
  count = std::min(count, kMaxLevels);
  tau.setZero();
  A_ = A;
  for (int i = 0; i < count; ++i) cache_[i].have.fill(false);
  if (!A.allFinite() || !Ainv.allFinite() || !b.allFinite()) return refuse(tau);
  Ainv_b_.noalias() = Ainv.lazyProduct(b);
  int first_partial = count;  // the highest level with a row not fully active
  for (int i = 0; i < count && first_partial == count; ++i)
    if (levels[i].blend)
      for (int k = 0; k < levels[i].m; ++k)
        if (!(levels[i].f[k] >= 1.0)) first_partial = i;  // NaN too: the kFree pass leaves it out
  resume_level_ = count;
  if (mode_ == IntermediateValue::kPaper || first_partial == count)
    return solveLevels(A, Ainv, b, levels, count, tau, Pass::kBlend, 0) || refuse(tau);
  // kFull: solve without the partially active rows, then ask each of them for f u + (1 - f)
  // e''(free). The levels above the first one with such a row are the same in both passes: the
  // second pass starts there.
  resume_level_ = first_partial;
  VecN tau_free;
  if (!solveLevels(A, Ainv, b, levels, count, tau_free, Pass::kFree, 0)) return refuse(tau);
  qdd_free_minus_.noalias() = Ainv.lazyProduct(tau_free - b);  // J qdd_free = Q tau_free - Q b
  return solveLevels(A, Ainv, b, levels, count, tau, Pass::kFinal, first_partial) || refuse(tau);
}

bool Hierarchy::refuse(VecN& tau) {
  // Nothing of a refused (or an earlier) solve stays readable as if it were this one's.
  tau.setZero();
  for (int i = 0; i < kMaxLevels; ++i) {
    reports_[i] = LevelReport{};
    tau_[i].setZero();
    ldlt_[i].input(0);
    ldlt_[i].factor(0.0);
    S_[i].setConstant(std::numeric_limits<double>::quiet_NaN());
  }
  return false;
}

bool Hierarchy::solveLevels(const MatN& A, const MatN& Ainv, const VecN& b, const LevelRows* levels, int count,
                            VecN& tau, Pass pass, int start) {
  tau.setZero();
  // One column per row of the level: J_i^T, Q_i^T = (J_i A^-1)^T, Qbar_i^T = (J_i S_{i-1})^T.
  using Columns = Eigen::Matrix<double, kNv, kMaxLevelRows>;
  Columns Jt, Qt, Z;
  std::array<int, kMaxLevelRows> row{}, unit{};
  std::array<double, kMaxLevelRows> sign{}, mu{}, qtau{}, u{};
  // For rows with a single entry +-1 (row u of A^-1 is Q): Q b and Q sum tau_k are entries of
  // A^-1 b (formed once per solve) and A^-1 sum tau_k, one product per level instead of a dot
  // per row.
  const VecN& Ainv_b = Ainv_b_;
  VecN Ainv_tau = VecN::Zero();
  // For the conflict test: an orthonormal (Euclidean) basis U of the rows the levels so far
  // kept, its first n_kept columns, the others 0 (so that fixed-size products can be used);
  // P = I - U U^T projects off them.
  MatN& U = U_;
  int n_kept = 0;
  VecN tau_sum = VecN::Zero();
  bool S_is_Ainv = true;  // S_i = A^-1 until a level keeps a pivot; while it is, Qbar_i = Q_i
  if (start == 0) {
    S_[0] = Ainv;  // S_0 = A^-1 N_0
    U.setZero();
  } else {
    // Resuming a solve at a level: what the levels above left (the same sums, in the same order).
    U = U_resume_;
    n_kept = n_kept_resume_;
    for (int i = 0; i < start; ++i) {
      tau_sum += tau_[i];
      S_is_Ainv = S_is_Ainv && reports_[i].rank == 0;
    }
  }
  // G = U^T J^T for the level's rows (rows n_kept.. are 0).
  Eigen::Matrix<double, kNv, kMaxLevelRows> G;
  int last_tested = -1;  // the lowest level the conflict test applies to
  if (conflict_threshold_ > 0.0)
    for (int i = 0; i < count; ++i)
      if (levels[i].conflict_test && levels[i].m > 0) last_tested = i;
  for (int i = start; i < count; ++i) {
    if (i == resume_level_ && pass == Pass::kFree) {
      U_resume_ = U;
      n_kept_resume_ = n_kept;
    }
    const LevelRows& L = levels[i];
    LevelReport& rep = reports_[i];
    // Qbar_i^T, one column per row, formed where qbar() reads it (no copy for the introspection).
    Columns& Bt = qbar_t_[i];
    rep = LevelReport{};
    tau_[i].setZero();
    const MatN& S = S_[i];
    const bool last = i + 1 == count;
    int m = 0;
    for (int k = 0; k < L.m; ++k)
      if (pass != Pass::kFree || !L.blend || L.f[k] >= 1.0) row[m++] = k;
    TruncatedLdlt& ldlt = ldlt_[i];
    if (m == 0) {
      ldlt.input(0);
      ldlt.factor(0.0);
      if (!last) S_[i + 1] = S;
      continue;
    }
    double scale = 0.0;
    bool ainv_tau_formed = i == 0;  // tau_sum = 0 before the first level
    RowCache& rc = cache_[i];
    for (int a = 0; a < m; ++a) {
      const int k = row[a];
      if (!rc.have[k]) {
        // What does not depend on the pass: the row, Q's row, mu (8), the row's scale.
        if (!L.J.row(k).allFinite() || !std::isfinite(L.Jdot_qd[k]) || !std::isfinite(L.u[k]) ||
            !std::isfinite(L.f[k]))
          return false;
        rc.unit[k] = unitColumn(L.J.row(k), rc.sign[k]);
        if (rc.unit[k] >= 0) {
          const int c = rc.unit[k];
          rc.Qt.col(k) = rc.sign[k] * Ainv.col(c);
          rc.scale[k] = Ainv(c, c);
          rc.mu[k] = -rc.sign[k] * Ainv_b[c] + L.Jdot_qd[k];
        } else {
          // A^-1 is exactly symmetric, so J A^-1 = (A^-1 J^T)^T: a column operation, which
          // vectorizes without horizontal sums.
          rc.Qt.col(k).noalias() = Ainv.lazyProduct(L.J.row(k).transpose());  // Q_i = J_i A^-1
          rc.scale[k] = rc.Qt.col(k).dot(L.J.row(k).transpose());
          rc.mu[k] = -rc.Qt.col(k).dot(b) + L.Jdot_qd[k];  // (8)
        }
        rc.have[k] = true;
      }
      Jt.col(a) = L.J.row(k).transpose();
      unit[a] = rc.unit[k];
      sign[a] = rc.sign[k];
      Qt.col(a) = rc.Qt.col(k);
      mu[a] = rc.mu[k];
      scale = std::max(scale, rc.scale[k]);
      // S is exactly symmetric too (see the S update below): J S = (S J^T)^T.
      if (unit[a] >= 0) {
        const int c = unit[a];
        Bt.col(a) = sign[a] * S.col(c);
        if (!ainv_tau_formed) {
          Ainv_tau.noalias() = Ainv.lazyProduct(tau_sum);
          ainv_tau_formed = true;
        }
        qtau[a] = sign[a] * Ainv_tau[c];
      } else {
        if (S_is_Ainv)
          Bt.col(a) = Qt.col(a);
        else
          Bt.col(a).noalias() = S.lazyProduct(Jt.col(a));  // Qbar_i = J_i A^-1 N_{i-1} = J_i S_{i-1}
        qtau[a] = Qt.col(a).dot(tau_sum);  // Q_i sum_{k<i} tau_k
      }
      u[a] = L.u[k];
      if (pass == Pass::kFinal && L.blend && L.f[k] < 1.0) {
        const double free = L.J.row(k).dot(qdd_free_minus_) + L.Jdot_qd[k];
        u[a] = L.f[k] * L.u[k] + (1.0 - L.f[k]) * free;
      }
    }
    const double threshold = rank_threshold_ * scale;
    // Qbar_i A Qbar_i^T, symmetric: its lower triangle, which is all the factor reads.
    TruncatedLdlt::Storage& M = ldlt.input(m);
    for (int c = 0; c < m; ++c) {
      const VecN ABt_c = A.lazyProduct(Bt.col(c));
      for (int a = c; a < m; ++a) M(a, c) = Bt.col(a).dot(ABt_c);
    }
    // The conflict test (hierarchy.hpp, "Conflict test"): the Gram matrix of the rows with the
    // higher levels' kept rows projected out, K = J P J^T = J J^T - G^T G (J J^T above the first
    // level that keeps a row), and the rows' squared norms. Unit rows read U's rows.
    const bool test_conflict = conflict_threshold_ > 0.0 && L.conflict_test;
    const bool update_basis = conflict_threshold_ > 0.0 && i < last_tested;  // a level below tests
    if (n_kept > 0 && (test_conflict || update_basis))
      for (int a = 0; a < m; ++a) {
        if (unit[a] >= 0)
          G.col(a) = sign[a] * U.row(unit[a]).transpose();
        else
          G.col(a).noalias() = U.transpose().lazyProduct(Jt.col(a));
      }
    TruncatedLdlt::Storage* K = nullptr;
    double* norms = nullptr;
    if (test_conflict) {
      K = &ldlt.inputProjected();
      norms = ldlt.rowNorms().data();
      for (int c = 0; c < m; ++c)
        for (int a = c; a < m; ++a) {
          double f;  // J_a J_c^T
          if (unit[a] >= 0 && unit[c] >= 0)
            f = unit[a] == unit[c] ? sign[a] * sign[c] : 0.0;
          else if (unit[c] >= 0)
            f = sign[c] * Jt(unit[c], a);
          else if (unit[a] >= 0)
            f = sign[a] * Jt(unit[a], c);
          else
            f = Jt.col(c).dot(Jt.col(a));
          if (a == c) norms[a] = f;
          (*K)(a, c) = n_kept > 0 ? f - G.col(a).dot(G.col(c)) : f;
        }
    }

    if (pass == Pass::kBlend && L.blend) {
      // Intermediate values (61)/(69) for the rows not fully active.
      for (int j = 0; j < m; ++j) {
        const int kj = row[j];
        if (L.f[kj] >= 1.0) continue;
        double others = 0.0;  // Q_j tau_[\j]
        if (m > 1) {
          LevelMatrix Ms(m - 1, m - 1), Ks(m - 1, m - 1);
          std::array<double, kMaxLevelRows> norms_s{};
          LevelVector rs(m - 1);
          std::array<int, kMaxLevelRows> idx{};
          for (int a = 0, n = 0; a < m; ++a)
            if (a != j) idx[n++] = a;
          for (int a = 0; a < m - 1; ++a) {
            rs[a] = L.u[row[idx[a]]] - qtau[idx[a]] - mu[idx[a]];
            for (int c = 0; c <= a; ++c) {
              Ms(a, c) = M(idx[a], idx[c]);  // idx ascends: lower to lower
              if (test_conflict) Ks(a, c) = (*K)(idx[a], idx[c]);
            }
          }
          TruncatedLdlt sub_ldlt;
          if (test_conflict)
            for (int a = 0; a < m - 1; ++a) norms_s[a] = norms[idx[a]];
          sub_ldlt.compute(Ms, threshold, test_conflict ? &Ks : nullptr, test_conflict ? norms_s.data() : nullptr,
                           conflict_threshold_);
          sub_ldlt.solveInPlace(rs);
          VecN v_sub = VecN::Zero();
          for (int a = 0; a < m - 1; ++a) v_sub += Bt.col(idx[a]) * rs[a];
          const VecN tau_sub = A.lazyProduct(v_sub);  // (12) for the other rows: A Qbar^T X r
          others = Qt.col(j).dot(tau_sub);
        }
        u[j] = L.f[kj] * L.u[kj] + (1.0 - L.f[kj]) * (qtau[j] + others);
      }
    }

    ldlt.factor(threshold, conflict_threshold_);
    const int rank = ldlt.rank();
    // Z = Qbar^T P^T L^-T and w = L^-1 P (u - alpha) on the kept pivots, so that
    // Qbar^T X (u - alpha) = Z D^-1 w and Qbar^T X Qbar = Z D^-1 Z^T.
    std::array<double, kMaxLevelRows> w{};
    VecN v = VecN::Zero();  // A^-1 tau_i
    for (int k = 0; k < rank; ++k) {
      const int p = ldlt.perm(k);
      Z.col(k) = Bt.col(p);
      w[k] = u[p] - qtau[p] - mu[p];
      for (int j = 0; j < k; ++j) {
        Z.col(k) -= ldlt.l(k, j) * Z.col(j);
        w[k] -= ldlt.l(k, j) * w[j];
      }
      v += Z.col(k) * (w[k] / ldlt.d(k));
    }
    if (update_basis) {
      const int n_before = n_kept;
      if (test_conflict && conflict_threshold_ >= kFactorBasisMinConflict) {
        // The kept rows' parts outside the basis, X = P J^T (P = I - U U^T), have the Gram
        // matrix K, whose factor on the kept pivots, P K P^T = L D L^T, orthogonalizes them:
        // Y = X P^T L^-T has orthogonal columns (|y_k|^2 = D_k). So y_k = x_p(k) - sum_{j<k}
        // L_kj y_j, normalized, is appended: a Gram-Schmidt step per kept row without the
        // projections. (K's kept pivots are >= conflict_threshold |row|^2, so the columns stay
        // orthogonal to ~eps / conflict_threshold, and lower levels' K entries move by about
        // eps / conflict_threshold^2 relative: 1e-14 and ~1e-12 at the default 1e-2, measured.
        // Below kFactorBasisMinConflict the projections below are used.)
        Eigen::Matrix<double, kNv, kMaxLevelRows> Y;
        for (int k = 0; k < rank && n_kept < kNv; ++k) {
          const int p = ldlt.perm(k);
          VecN y = Jt.col(p);
          if (n_before > 0) y.noalias() -= U.lazyProduct(G.col(p));  // U's new columns are still 0 in G
          for (int j = 0; j < k; ++j) y -= ldlt.conflictL(k, j) * Y.col(j);
          Y.col(k) = y;
          U.col(n_kept++) = y / y.norm();
        }
      } else {
        // Gram-Schmidt: each kept row, projected off the basis (the higher levels' part through
        // G, then this level's new columns), normalized, appended. A second pass when the first
        // removed most of the row (rounding).
        for (int k = 0; k < rank && n_kept < kNv; ++k) {
          const int p = ldlt.perm(k);
          const double norm_row = Jt.col(p).norm();
          VecN x = Jt.col(p);
          if (n_before > 0) x.noalias() -= U.lazyProduct(G.col(p));
          for (int j = n_before; j < n_kept; ++j) x -= U.col(j).dot(x) * U.col(j);
          if (x.norm() < 0.5 * norm_row && n_kept > 0) {
            const VecN y = U.transpose().lazyProduct(x);
            x.noalias() -= U.lazyProduct(y);
          }
          const double nx = x.norm();
          if (!(nx > 1e-12 * std::max(1.0, norm_row))) continue;
          U.col(n_kept++) = x / nx;
        }
      }
    }
    tau_[i].noalias() = A.lazyProduct(v);  // (36) tau_i = Qbar_i^#A (u_i - alpha_i) = A Qbar_i^T X (u_i - alpha_i)
    if (!last) {
      // (13) N_i = N_{i-1} - Qbar^#A Qbar, times A^-1: S_i = S_{i-1} - Qbar^T X Qbar.
      MatN& S_next = S_[i + 1];
      S_is_Ainv = S_is_Ainv && rank == 0;
      // As y y^T with y = Z_k / sqrt(D_k): entry (i, j) and (j, i) are the same products, so S
      // stays exactly symmetric (S_0 = A^-1 is). The first term is taken off on the way from S
      // (one pass over the matrix instead of a copy and a pass).
      if (rank == 0) S_next = S;
      for (int k = 0; k < rank; ++k) {
        const VecN y = Z.col(k) / std::sqrt(ldlt.d(k));
        if (k == 0)
          for (int c = 0; c < kNv; ++c) S_next.col(c) = S.col(c) - y * y[c];
        else
          S_next.noalias() -= y * y.transpose();
      }
    }
    tau_sum += tau_[i];
    rep.rows = m;
    rep.rank = rank;
    rep.lost_rank = m - rank;
  }
  for (int i = count; i < kMaxLevels; ++i) reports_[i] = LevelReport{};
  if (!tau_sum.allFinite()) return false;
  tau = tau_sum;
  return true;
}

LevelSharp Hierarchy::qbarSharp(int level) const {
  // Qbar^#A = A Qbar^T X = A (X Qbar)^T with X the (symmetric) generalized inverse.
  Eigen::Matrix<double, Eigen::Dynamic, kNv, Eigen::RowMajor, kMaxLevelRows, kNv> Y = qbar(level);
  ldlt_[level].solveInPlace(Y);
  return A_ * Y.transpose();
}

}  // namespace rhid
