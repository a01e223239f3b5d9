// The hierarchy (11)-(13)/(35)-(36): the projector properties (14)-(19) on random states of
// the ideal model, decoupled task dynamics (46), no leak from an infeasible lower task to the
// higher ones, the rank threshold, the conflict test, the full intermediate value (kFull)
// against two plain solves, finite output on bad input, and the truncated LDLT itself. The paper's identities are for levels that keep all their rows; random
// rows often come within the conflict test's angle of higher levels' rows (8 DoF, 7-8 rows), so
// those tests run the hierarchy without it (conflict threshold 0), as the paper writes it.

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <random>

#include "random_state.hpp"
#include "rhid/control/hierarchy.hpp"
#include "rhid/model/algorithms.hpp"

using namespace rhid;

namespace {

class HierarchyTest : public ::testing::Test {
 protected:
  HierarchyTest() : model(loadModel(test::sourcePath("configs/robots/youbot.urdf"), "true")), data(model) {}

  void state() {
    const auto s = test::randomState(model, rng);
    q = s.q;
    qd = s.qd;
    computeAllTerms(model, data, q, qd);
    Ainv = data.A.llt().solve(MatN::Identity());
    Ainv = (0.5 * (Ainv + Ainv.transpose())).eval();  // the hierarchy takes A^-1 as symmetric
  }
  // A level with m random rows.
  LevelRows randomLevel(int m) {
    std::normal_distribution<double> n(0.0, 1.0);
    LevelRows L;
    for (int r = 0; r < m; ++r) {
      Eigen::Matrix<double, 1, kNv> row;
      for (int c = 0; c < kNv; ++c) row[c] = n(rng);
      L.push(row, n(rng), n(rng), 1.0);
    }
    return L;
  }
  // Three random orthonormal rows (Gram-Schmidt on normal samples).
  void orthonormalRows(Eigen::Matrix<double, 1, kNv>& r0, Eigen::Matrix<double, 1, kNv>& e,
                       Eigen::Matrix<double, 1, kNv>& e2) {
    std::normal_distribution<double> n(0.0, 1.0);
    for (int c = 0; c < kNv; ++c) {
      r0[c] = n(rng);
      e[c] = n(rng);
      e2[c] = n(rng);
    }
    r0.normalize();
    e -= e.dot(r0) * r0;
    e.normalize();
    e2 -= e2.dot(r0) * r0 + e2.dot(e) * e;
    e2.normalize();
  }
  // Achieved task acceleration J qdd + Jdot qd with qdd from the ideal model.
  LevelVector achieved(const LevelRows& L, const VecN& tau) {
    const VecN qdd = data.A.llt().solve(tau - data.b);
    return L.J * qdd + L.Jdot_qd;
  }

  Model model;
  Data data;
  VecN q, qd;
  MatN Ainv;
  std::mt19937 rng{2024};
};

TEST_F(HierarchyTest, ProjectorPropertiesHold) {
  // (14)-(19) with N_i the projector after level i, on 200 random states, 4 levels 2/2/2/1 rows.
  // Violations are measured relative to the size of the matrices compared (A's entries reach
  // ~30, A^-1's ~3000 on this robot), with a floor of 1.
  double worst = 0;
  int worst_line = 0;
  auto update = [&](double v, int line) {
    if (v > worst) {
      worst = v;
      worst_line = line;
    }
  };
#define track(M) update((M).cwiseAbs().maxCoeff(), __LINE__)
#define track_rel(M, scale) update((M).cwiseAbs().maxCoeff() / std::max(1.0, (scale)), __LINE__)
  for (int k = 0; k < 200; ++k) {
    state();
    std::array<LevelRows, 4> L = {randomLevel(2), randomLevel(2), randomLevel(2), randomLevel(1)};
    Hierarchy h(1e-10, IntermediateValue::kPaper, 0.0);
    VecN tau;
    ASSERT_TRUE(h.solve(data.A, Ainv, data.b, L.data(), 4, tau));
    std::array<MatN, 5> N;  // N[0] = I, N[i] after level i
    for (int i = 0; i < 4; ++i) N[i] = h.nullspace(i);
    N[4] = N[3] - h.qbarSharp(3) * h.qbar(3);
    for (int i = 1; i <= 4; ++i) {
      const double n_scale = N[i].cwiseAbs().maxCoeff();
      track_rel(N[i] * N[i] - N[i], n_scale * n_scale);                      // idempotent
      track_rel(N[i] * data.A * N[i].transpose() - data.A * N[i].transpose(), data.A.cwiseAbs().maxCoeff());  // (17)
      for (int j = 1; j <= 4; ++j)
        track_rel(N[i] * N[j] - N[std::max(i, j)], n_scale * N[j].cwiseAbs().maxCoeff());  // (14)
    }
    for (int i = 0; i < 4; ++i) {
      const auto Qbar = h.qbar(i);
      const auto sharp = h.qbarSharp(i);
      const auto Q = L[i].J * Ainv;
      for (int j = 0; j <= 4; ++j) {
        // (15) Qbar_i N_j = Qbar_i if i > j else 0 (N_j after level j; levels are 1-based in the paper)
        const double q_scale = Qbar.cwiseAbs().maxCoeff();
        if (i + 1 > j) track_rel(Qbar * N[j] - Qbar, q_scale);
        else track_rel(Qbar * N[j], q_scale);
        // (16) N_j Qbar_i^# = Qbar_i^# if i > j else 0
        const double s_scale = sharp.cwiseAbs().maxCoeff();
        if (i + 1 > j) track_rel(N[j] * sharp - sharp, s_scale);
        else track_rel(N[j] * sharp, s_scale);
      }
      for (int j = 0; j < 4; ++j) {
        const auto QbarSharp_j = h.qbarSharp(j);
        // Products are compared relative to the size of their factors.
        const double sj = QbarSharp_j.cwiseAbs().maxCoeff();
        const LevelMatrix QQ = Qbar * QbarSharp_j;  // (18): I if i = j, 0 otherwise
        if (i == j) track_rel(QQ - LevelMatrix::Identity(QQ.rows(), QQ.cols()), Qbar.cwiseAbs().maxCoeff() * sj);
        else track_rel(QQ, Qbar.cwiseAbs().maxCoeff() * sj);
        if (i <= j) {  // (19): Q_i Qbar_j^# = I (i = j), 0 (i < j)
          const LevelMatrix QS = Q * QbarSharp_j;
          const double qs = Q.cwiseAbs().maxCoeff() * sj;
          if (i == j) track_rel(QS - LevelMatrix::Identity(QS.rows(), QS.cols()), qs);
          else track_rel(QS, qs);
        }
      }
    }
  }
#undef track
#undef track_rel
  EXPECT_LT(worst, 1e-9) << "largest relative violation of (14)-(19) over 200 states (check at line " << worst_line << ")";
  std::printf("largest violation of (14)-(19): %.2e\n", worst);
}

TEST_F(HierarchyTest, FeasibleLevelsGetExactlyTheirAccelerations) {
  // (46): with the ideal model every level's e'' equals its u, 3 + 2 + 2 rows of 8 DoF.
  double worst = 0;
  for (int k = 0; k < 200; ++k) {
    state();
    std::array<LevelRows, 3> L = {randomLevel(3), randomLevel(2), randomLevel(2)};
    Hierarchy h(1e-8, IntermediateValue::kPaper, 0.0);
    VecN tau;
    ASSERT_TRUE(h.solve(data.A, Ainv, data.b, L.data(), 3, tau));
    // Relative to the size of the terms that cancel in J A^-1 (tau - b) (random rows can be
    // ill-conditioned and ask for large torques).
    for (const auto& l : L) {
      const double scale = std::max(1.0, (l.J * Ainv).cwiseAbs().maxCoeff() * (tau - data.b).cwiseAbs().maxCoeff());
      worst = std::max(worst, (achieved(l, tau) - l.u).cwiseAbs().maxCoeff() / scale);
    }
    for (int i = 0; i < 3; ++i) EXPECT_EQ(h.report(i).lost_rank, 0) << "state " << k << " level " << i;
  }
  EXPECT_LT(worst, 1e-12) << "largest relative |e''_i - u_i|";
}

TEST_F(HierarchyTest, InfeasibleLowerTaskDoesNotLeakIntoHigherOnes) {
  double worst = 0;
  for (int k = 0; k < 200; ++k) {
    state();
    std::array<LevelRows, 4> L = {randomLevel(3), randomLevel(3), randomLevel(2), LevelRows{}};
    // Level 4 asks for something level 1 already fixed (a combination of its rows) plus an
    // extra row: 3 rows, at most 1 of them feasible (8 DoF are all taken by 3 + 3 + 2).
    std::normal_distribution<double> n(0.0, 1.0);
    for (int r = 0; r < 3; ++r) {
      const Eigen::Matrix<double, 1, kNv> row = n(rng) * L[0].J.row(0) + n(rng) * L[1].J.row(1) + n(rng) * L[2].J.row(r % 2);
      L[3].push(row, n(rng), 10.0 * n(rng), 1.0);
    }
    Hierarchy with(1e-8, IntermediateValue::kPaper, 0.0), without(1e-8, IntermediateValue::kPaper, 0.0);
    VecN tau_with, tau_without;
    ASSERT_TRUE(with.solve(data.A, Ainv, data.b, L.data(), 4, tau_with));
    ASSERT_TRUE(without.solve(data.A, Ainv, data.b, L.data(), 3, tau_without));
    for (int i = 0; i < 3; ++i)
      worst = std::max(worst, (achieved(L[i], tau_with) - achieved(L[i], tau_without)).cwiseAbs().maxCoeff());
    EXPECT_EQ(with.report(3).lost_rank, 3) << "the infeasible level reports the directions it lost";
  }
  EXPECT_LT(worst, 1e-9) << "higher levels' accelerations with and without the infeasible level";
}

TEST_F(HierarchyTest, WithTheConflictTestKeptRowsDoNotFeelLowerLevels) {
  // The same with the conflict test on (the default): a row it drops is given up, and lower
  // levels may move it; every row a level keeps gets the same acceleration whatever is below.
  double worst = 0;
  int dropped = 0, kept = 0, dropped_by_rank = 0;
  for (int k = 0; k < 200; ++k) {
    state();
    std::array<LevelRows, 4> L = {randomLevel(3), randomLevel(3), randomLevel(2), randomLevel(3)};
    Hierarchy with, without;
    ASSERT_GT(with.conflictThreshold(), 0.0);
    VecN tau_with, tau_without;
    ASSERT_TRUE(with.solve(data.A, Ainv, data.b, L.data(), 4, tau_with));
    ASSERT_TRUE(without.solve(data.A, Ainv, data.b, L.data(), 3, tau_without));
    Hierarchy rank_only(1e-8, IntermediateValue::kPaper, 0.0);
    VecN tau_rank_only;
    ASSERT_TRUE(rank_only.solve(data.A, Ainv, data.b, L.data(), 3, tau_rank_only));
    for (int i = 0; i < 3; ++i) dropped_by_rank += rank_only.report(i).lost_rank;
    for (int i = 0; i < 3; ++i) {
      const TruncatedLdlt& f = with.levelFactor(i);
      ASSERT_EQ(f.rank(), without.levelFactor(i).rank()) << "a level's decisions do not depend on lower levels";
      const LevelVector a_with = achieved(L[i], tau_with), a_without = achieved(L[i], tau_without);
      // Relative to the terms that cancel in J A^-1 (tau - b), as above.
      const double scale =
          std::max(1.0, (L[i].J * Ainv).cwiseAbs().maxCoeff() * (tau_with - data.b).cwiseAbs().maxCoeff());
      for (int r = 0; r < f.rank(); ++r)
        worst = std::max(worst, std::abs(a_with[f.perm(r)] - a_without[f.perm(r)]) / scale);
      kept += f.rank();
      dropped += with.report(i).lost_rank;
    }
  }
  EXPECT_LT(worst, 1e-12) << "kept rows' accelerations with and without the lowest level (relative)";
  EXPECT_GT(dropped, 3 * dropped_by_rank) << "random rows in 8 DoF come within the conflict angle of higher levels";
  std::printf("rows kept %d, dropped %d (by the rank threshold alone %d); largest relative change of a kept row %.2e\n",
              kept, dropped, dropped_by_rank, worst);
}

TEST_F(HierarchyTest, FullIntermediateValueIsTheFreeSolveThenTheBlendedTargets) {
  // kFull (the default): a row with 0 < f < 1 asks for f u + (1 - f) e''(free), e''(free) being
  // its acceleration in the hierarchy solved without such rows. Built here from two plain
  // solves (no partial rows, so one pass each) and compared with the kFull solve, whose second
  // pass starts at the first level with a partial row and reuses the first pass above it. The
  // partial rows sit at the first level, at a middle one, or at two levels, over unit and
  // general rows, with the conflict test on and off.
  std::uniform_real_distribution<double> f01(0.05, 0.95);
  std::normal_distribution<double> n(0.0, 1.0);
  double worst = 0;
  int cases = 0, resumed = 0;
  for (int k = 0; k < 300; ++k) {
    state();
    const int where = k % 3;  // partial rows at level 0; at level 1; at levels 1 and 2
    std::array<LevelRows, 5> L = {randomLevel(1), randomLevel(2), randomLevel(2), randomLevel(2), LevelRows{}};
    // Level 0 as joint-limit rows (a unit row), levels 0-2 inequality levels.
    L[0].J.setZero();
    L[0].J(0, 3 + k % 5) = k % 2 ? 1.0 : -1.0;
    for (int i = 0; i < 3; ++i) L[i].blend = true;
    if (where == 0) L[0].f[0] = f01(rng);
    if (where >= 1) L[1].f[1] = f01(rng);
    if (where == 2) L[2].f[0] = f01(rng);
    for (int c = 0; c < kNv; ++c) {  // the posture level: unit rows, no conflict test
      Eigen::Matrix<double, 1, kNv> row = Eigen::Matrix<double, 1, kNv>::Zero();
      row[c] = 1.0;
      L[4].push(row, 0.0, n(rng), 1.0);
    }
    L[4].conflict_test = false;
    for (const double conflict : {1e-2, 0.0}) {
      Hierarchy full(1e-8, IntermediateValue::kFull, conflict);
      VecN tau;
      ASSERT_TRUE(full.solve(data.A, Ainv, data.b, L.data(), 5, tau));
      // The reference: without the partial rows, then with them as fully active rows.
      std::array<LevelRows, 5> free, blended;
      for (int i = 0; i < 5; ++i) {
        free[i].clear();
        free[i].conflict_test = blended[i].conflict_test = L[i].conflict_test;
        for (int r = 0; r < L[i].m; ++r)
          if (L[i].f[r] >= 1.0) free[i].push(L[i].J.row(r), L[i].Jdot_qd[r], L[i].u[r], 1.0);
      }
      Hierarchy plain(1e-8, IntermediateValue::kFull, conflict);
      VecN tau_free, tau_ref;
      ASSERT_TRUE(plain.solve(data.A, Ainv, data.b, free.data(), 5, tau_free));
      const VecN qdd_free_minus = Ainv * (tau_free - data.b);
      for (int i = 0; i < 5; ++i) {
        blended[i].clear();
        blended[i].conflict_test = L[i].conflict_test;
        for (int r = 0; r < L[i].m; ++r) {
          const double f = L[i].f[r];
          const double e_free = L[i].J.row(r).dot(qdd_free_minus) + L[i].Jdot_qd[r];
          blended[i].push(L[i].J.row(r), L[i].Jdot_qd[r], f >= 1.0 ? L[i].u[r] : f * L[i].u[r] + (1.0 - f) * e_free, 1.0);
        }
      }
      ASSERT_TRUE(plain.solve(data.A, Ainv, data.b, blended.data(), 5, tau_ref));
      worst = std::max(worst, (tau - tau_ref).cwiseAbs().maxCoeff() / std::max(1.0, tau_ref.cwiseAbs().maxCoeff()));
      for (int i = 0; i < 5; ++i) {
        ASSERT_EQ(full.report(i).rank, plain.report(i).rank) << "level " << i << ", case " << k;
        ASSERT_EQ(full.qbar(i).rows(), L[i].m);
      }
      ++cases;
      resumed += where >= 1;
    }
  }
  EXPECT_LT(worst, 1e-12) << "kFull against the two plain solves (relative)";
  EXPECT_GT(resumed, 0);
  std::printf("%d cases (%d with the first partial row below level 0); largest relative difference %.2e\n", cases,
              resumed, worst);
}

TEST_F(HierarchyTest, ConflictTestDropsARowWithinItsAngleOfAHigherLevel) {
  // Level 2's row is cos(a) r0 + sin(a) e with r0 level 1's row (unit) and e a unit vector
  // orthogonal to it: the squared sine of its angle to level 1 is sin^2(a) exactly.
  state();
  Eigen::Matrix<double, 1, kNv> r0, e, e2;
  orthonormalRows(r0, e, e2);
  const double threshold = Hierarchy().conflictThreshold();  // the default, 1e-2
  EXPECT_EQ(threshold, 1e-2);
  for (const double s : {0.09, 0.11}) {  // sin^2 = 0.0081 (dropped), 0.0121 (kept)
    std::array<LevelRows, 2> L;
    L[0].push(r0, 0.0, 1.0, 1.0);
    L[1].push(std::sqrt(1.0 - s * s) * r0 + s * e, 0.0, 2.0, 1.0);
    Hierarchy h;
    VecN tau;
    ASSERT_TRUE(h.solve(data.A, Ainv, data.b, L.data(), 2, tau));
    EXPECT_EQ(h.report(1).lost_rank, s * s < threshold ? 1 : 0) << "sin " << s;
    EXPECT_LT(std::abs(achieved(L[0], tau)[0] - 1.0), 1e-9) << "level 1 exact, sin " << s;
    if (s * s > threshold) {
      EXPECT_LT(std::abs(achieved(L[1], tau)[0] - 2.0), 1e-6) << "kept row exact";
    }
  }
}

TEST_F(HierarchyTest, ConflictTestJudgesALevelsOwnRowsWhateverIsAbove) {
  // Two rows of one level at sin(a) from each other: the second is dropped below the threshold
  // and kept above it, the same when the level is the first with rows and when an unrelated
  // row (orthogonal to both) is held above it.
  state();
  Eigen::Matrix<double, 1, kNv> r, e, other;
  orthonormalRows(r, e, other);
  const double threshold = Hierarchy().conflictThreshold();
  for (const bool held_above : {false, true})
    for (const double s : {0.09, 0.11}) {
      std::array<LevelRows, 2> L;
      if (held_above) L[0].push(other, 0.0, 0.0, 1.0);
      L[1].push(r, 0.0, 1.0, 1.0);
      L[1].push(std::sqrt(1.0 - s * s) * r + s * e, 0.0, 1.0 + s, 1.0);
      Hierarchy h;
      VecN tau;
      ASSERT_TRUE(h.solve(data.A, Ainv, data.b, L.data(), 2, tau));
      EXPECT_EQ(h.report(1).lost_rank, s * s < threshold ? 1 : 0) << "sin " << s << ", row above " << held_above;
    }
}

TEST_F(HierarchyTest, ConflictTestDecidesNearASmallThreshold) {
  // conflict_threshold may be any value in [0, 1). At 1e-8: a level holds r0; the next keeps two
  // rows each at sin^2 = 3e-8 from r0; a probe row on the level below sits at sin^2 = c (1 +-
  // 1e-3) from what those hold. The decision must match the one computed in long double from
  // the rounded rows. (Growing the basis from K's factor, orthogonal only to ~eps / c, got a
  // third of these wrong; so at small thresholds the basis is grown by projections.)
  using LD = long double;
  using Row = Eigen::Matrix<double, 1, kNv>;
  const double c = 1e-8;
  std::normal_distribution<double> n(0.0, 1.0);
  int wrong = 0, cases = 0;
  for (int t = 0; t < 400; ++t) {
    Eigen::Matrix<LD, kNv, 4> E;
    for (int i = 0; i < kNv * 4; ++i) E.data()[i] = n(rng);
    const Eigen::Matrix<LD, kNv, kNv> Q = Eigen::HouseholderQR<Eigen::Matrix<LD, kNv, 4>>(E).householderQ();
    const Row r0 = Q.col(0).cast<double>().transpose();
    const Row r1 = (std::sqrt(1 - 3e-8L) * Q.col(0) + std::sqrt(3e-8L) * Q.col(1)).cast<double>().transpose();
    const Row r1b = (std::sqrt(1 - 3e-8L) * Q.col(0) + std::sqrt(3e-8L) * Q.col(2)).cast<double>().transpose();
    const LD s2 = c * (1 + (t % 2 ? 1e-3L : -1e-3L));
    const Eigen::Matrix<LD, kNv, 1> h = 0.6L * Q.col(0) + 0.64L * Q.col(1) + 0.48L * Q.col(2);
    const Row r2 = (std::sqrt(1 - s2) * h + std::sqrt(s2) * Q.col(3)).cast<double>().transpose();
    // The exact part of the rounded probe outside span(rounded r0, r1, r1b).
    Eigen::Matrix<LD, kNv, 3> H;
    H << r0.transpose().cast<LD>(), r1.transpose().cast<LD>(), r1b.transpose().cast<LD>();
    const Eigen::Matrix<LD, kNv, kNv> Qh = Eigen::HouseholderQR<Eigen::Matrix<LD, kNv, 3>>(H).householderQ();
    const Eigen::Matrix<LD, kNv, 1> x = r2.transpose().cast<LD>();
    LD inside = 0;
    for (int j = 0; j < 3; ++j) inside += Qh.col(j).dot(x) * Qh.col(j).dot(x);
    const bool keep = (x.squaredNorm() - inside) / x.squaredNorm() > c;
    std::array<LevelRows, 3> L;
    L[0].push(r0, 0, 1, 1);
    L[1].push(r1, 0, 1, 1);
    L[1].push(r1b, 0, 1, 1);
    L[2].push(r2, 0, 1, 1);
    Hierarchy h3(1e-14, IntermediateValue::kPaper, c);
    VecN tau;
    ASSERT_TRUE(h3.solve(MatN::Identity(), MatN::Identity(), VecN::Zero(), L.data(), 3, tau));
    ASSERT_EQ(h3.report(1).rank, 2);
    wrong += (h3.report(2).rank == 1) != keep;
    ++cases;
  }
  EXPECT_EQ(wrong, 0) << "of " << cases << " probes at sin^2 = c (1 +- 1e-3), c = 1e-8";
}

TEST_F(HierarchyTest, ConflictTestJudgesALevelsDirectionsNotItsRows) {
  // A near-conflict hidden in a combination of rows. Level 2's rows r_a = r0 + 0.05 e (within
  // sin^2 = 0.0025 of level 1's r0) and r_c = r_a + 0.3 e2 (well away from it) span a direction
  // that level 1 nearly holds: one of the two is dropped, whichever order the rows come in, and
  // the kept one does not drive the near-conflict (its solution stays of the size of the
  // level-1-free one). Then the same with a unit row of sign -1 on joint 3 beside a general row
  // g = -e3 + r0 + 0.05 e: g + (-e3 row) = r0 + 0.05 e again.
  state();
  Eigen::Matrix<double, 1, kNv> r0, e, e2;
  orthonormalRows(r0, e, e2);
  const Eigen::Matrix<double, 1, kNv> r_a = r0 + 0.05 * e, r_c = r_a + 0.3 * e2;
  for (const bool a_first : {true, false}) {
    std::array<LevelRows, 2> L;
    L[0].push(r0, 0.0, 0.0, 1.0);
    if (a_first) L[1].push(r_a, 0.0, 1.0, 1.0);
    L[1].push(r_c, 0.0, 1.0, 1.0);
    if (!a_first) L[1].push(r_a, 0.0, 1.0, 1.0);
    Hierarchy with, without(1e-8, IntermediateValue::kPaper, 0.0);
    VecN tau_with, tau_without;
    ASSERT_TRUE(with.solve(data.A, Ainv, data.b, L.data(), 2, tau_with));
    ASSERT_TRUE(without.solve(data.A, Ainv, data.b, L.data(), 2, tau_without));
    EXPECT_EQ(with.report(1).lost_rank, 1) << "r_a first " << a_first;
    EXPECT_EQ(without.report(1).lost_rank, 0);
    // Without the test both rows are met exactly, which takes the 1/sin = 20x acceleration.
    const VecN qdd_with = data.A.llt().solve(tau_with - data.b), qdd_without = data.A.llt().solve(tau_without - data.b);
    EXPECT_GT(qdd_without.norm(), 5.0 * qdd_with.norm()) << "r_a first " << a_first;
    EXPECT_LT(std::abs(achieved(L[0], tau_with)[0]), 1e-9) << "level 1 exact";
  }
  Eigen::Matrix<double, 1, kNv> e3 = Eigen::Matrix<double, 1, kNv>::Zero();
  e3[3] = 1.0;
  std::array<LevelRows, 2> L;
  L[0].push(r0, 0.0, 0.0, 1.0);
  L[1].push(-e3, 0.0, 1.0, 1.0);
  L[1].push(-e3 + r0 + 0.05 * e, 0.0, 1.0, 1.0);
  Hierarchy h;
  VecN tau;
  ASSERT_TRUE(h.solve(data.A, Ainv, data.b, L.data(), 2, tau));
  EXPECT_EQ(h.report(1).lost_rank, 1) << "a unit row of sign -1 and a general row";
  L[1].clear();
  L[1].push(-e3, 0.0, 1.0, 1.0);
  L[1].push(-e3 + r0 + 0.5 * e, 0.0, 1.0, 1.0);  // sin^2 = 0.2: both kept
  ASSERT_TRUE(h.solve(data.A, Ainv, data.b, L.data(), 2, tau));
  EXPECT_EQ(h.report(1).lost_rank, 0);
}

TEST_F(HierarchyTest, RankThresholdDropsNearlyDependentRows) {
  state();
  // Level 2 repeats level 1's row plus a tiny independent part: its projected pivot is
  // ~epsilon^2 of its scale. Below the threshold it is dropped, above it is kept.
  std::array<LevelRows, 2> L = {randomLevel(1), LevelRows{}};
  Eigen::Matrix<double, 1, kNv> extra = Eigen::Matrix<double, 1, kNv>::Zero();
  extra[6] = 1.0;
  for (double eps : {1e-6, 1e-2}) {
    L[1].clear();
    L[1].push(L[0].J.row(0) + eps * extra, 0.0, 1.0, 1.0);
    Hierarchy h(1e-8, IntermediateValue::kPaper, 0.0);  // the threshold alone
    VecN tau;
    ASSERT_TRUE(h.solve(data.A, Ainv, data.b, L.data(), 2, tau));
    EXPECT_EQ(h.report(1).lost_rank, eps < 1e-4 ? 1 : 0) << "eps " << eps;
    EXPECT_TRUE(tau.allFinite());
  }
}

TEST_F(HierarchyTest, NonFiniteInputGivesZeroAndFalse) {
  state();
  std::array<LevelRows, 1> L = {randomLevel(3)};
  L[0].u[1] = std::nan("");
  Hierarchy h;
  VecN tau = VecN::Constant(7.0);
  EXPECT_FALSE(h.solve(data.A, Ainv, data.b, L.data(), 1, tau));
  EXPECT_EQ(tau, VecN::Zero());
  L[0] = randomLevel(3);
  ASSERT_TRUE(h.solve(data.A, Ainv, data.b, L.data(), 1, tau));
  ASSERT_EQ(h.report(0).rows, 3);
  MatN A_bad = data.A;
  A_bad(2, 3) = INFINITY;
  EXPECT_FALSE(h.solve(A_bad, Ainv, data.b, L.data(), 1, tau));
  EXPECT_EQ(tau, VecN::Zero());
  // Nothing of the good solve before reads as this one's.
  EXPECT_EQ(h.report(0).rows, 0);
  EXPECT_EQ(h.qbar(0).rows(), 0);
  EXPECT_EQ(h.levelTorque(0), VecN::Zero());
  EXPECT_EQ(h.levelFactor(0).rank(), 0);
  EXPECT_FALSE(h.nullspace(0).allFinite());
  // The full intermediate value solves twice, the second time from the first level with a
  // partial row down: a NaN activation above it, or a NaN in a row only the second solve
  // takes, is still refused.
  Hierarchy full(1e-8, IntermediateValue::kFull);
  std::array<LevelRows, 2> B = {randomLevel(2), randomLevel(2)};
  B[0].blend = B[1].blend = true;
  B[1].f[1] = 0.5;
  tau.setConstant(7.0);
  ASSERT_TRUE(full.solve(data.A, Ainv, data.b, B.data(), 2, tau));
  B[0].f[0] = std::nan("");
  EXPECT_FALSE(full.solve(data.A, Ainv, data.b, B.data(), 2, tau)) << "NaN activation above the partial row";
  EXPECT_EQ(tau, VecN::Zero());
  B[0].f[0] = 1.0;
  B[1].u[1] = std::nan("");
  tau.setConstant(7.0);
  EXPECT_FALSE(full.solve(data.A, Ainv, data.b, B.data(), 2, tau)) << "NaN in the partial row";
  EXPECT_EQ(tau, VecN::Zero());
}

TEST_F(HierarchyTest, ZeroAndDuplicateRowsStayFinite) {
  state();
  std::array<LevelRows, 2> L = {randomLevel(2), LevelRows{}};
  L[1].push(Eigen::Matrix<double, 1, kNv>::Zero(), 0.0, 5.0, 1.0);  // a zero row (singular task)
  L[1].push(L[0].J.row(0), 0.0, 5.0, 1.0);                          // a row level 1 owns
  Hierarchy h;
  VecN tau;
  ASSERT_TRUE(h.solve(data.A, Ainv, data.b, L.data(), 2, tau));
  EXPECT_TRUE(tau.allFinite());
  EXPECT_EQ(h.report(1).lost_rank, 2);
  EXPECT_LT((achieved(L[0], tau) - L[0].u).cwiseAbs().maxCoeff(), 1e-9);
}

// P M P^T = L D L^T on the kept pivots, the rank, and X = the generalized inverse on them, for
// random positive semi-definite M of every size and rank, written with only the lower triangle
// (the upper one holds garbage the factor must not read).
TEST(TruncatedLdlt, FactorsEverySizeAndRankFromTheLowerTriangle) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int trial = 0; trial < 400; ++trial) {
    const int m = 1 + trial % kMaxLevelRows;
    const int r = trial / kMaxLevelRows % (m + 1);
    LevelMatrix Z = LevelMatrix::Zero(m, std::max(r, 1));
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < r; ++j) Z(i, j) = n(rng);
    const LevelMatrix M = Z * Z.transpose();
    TruncatedLdlt f;
    TruncatedLdlt::Storage& W = f.input(m);
    W.setConstant(std::nan(""));
    W.topLeftCorner(m, m).triangularView<Eigen::Lower>() = M.triangularView<Eigen::Lower>();
    f.factor(1e-9 * std::max(1.0, M.diagonal().maxCoeff()));
    ASSERT_EQ(f.rank(), r) << "m " << m;
    LevelMatrix PMP(r, r), L = LevelMatrix::Identity(r, r), D = LevelMatrix::Zero(r, r);
    for (int i = 0; i < r; ++i) {
      D(i, i) = f.d(i);
      for (int j = 0; j < r; ++j) PMP(i, j) = M(f.perm(i), f.perm(j));
      for (int j = 0; j < i; ++j) L(i, j) = f.l(i, j);
    }
    const double scale = std::max(1.0, M.cwiseAbs().maxCoeff());
    if (r > 0) {
      EXPECT_LT((L * D * L.transpose() - PMP).cwiseAbs().maxCoeff(), 1e-12 * scale) << "m " << m << " r " << r;
    }
    // X = generalized inverse: M X M = M (the dropped directions carry no mass here).
    LevelMatrix X = LevelMatrix::Identity(m, m);
    f.solveInPlace(X);
    EXPECT_TRUE(X.allFinite());
    const double bound = 1e-10 * scale * (1.0 + scale * X.cwiseAbs().maxCoeff());
    EXPECT_LT((M * X * M - M).cwiseAbs().maxCoeff(), bound) << "m " << m << " r " << r;
  }
}

// Equal pivots: the first row is kept, whatever rounding does to the others.
TEST(TruncatedLdlt, OfEqualPivotsKeepsTheFirstRow) {
  for (int m = 2; m <= kMaxLevelRows; ++m) {
    LevelMatrix M = LevelMatrix::Constant(m, m, 1.0);  // rank 1, every pivot 1
    M(m - 1, m - 1) = 1.0 + 1e-13;                       // a tie within kPivotTie, not the first
    TruncatedLdlt f;
    f.compute(M, 1e-9);
    EXPECT_EQ(f.rank(), 1);
    EXPECT_EQ(f.perm(0), 0) << "m " << m;
  }
}

}  // namespace
