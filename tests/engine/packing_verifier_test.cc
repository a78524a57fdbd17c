#include "server/engine/packing/packing_verifier.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <numbers>
#include <random>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/packing/packing.h"

namespace disktune {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Builds a packing, or skips the test while a dependency is still unimplemented.
#define ASSIGN_OR_SKIP(lhs, rexpr)                                                       \
  auto PV_CONCAT_(skip_, __LINE__) = (rexpr);                                            \
  if (absl::IsUnimplemented(PV_CONCAT_(skip_, __LINE__).status())) {                     \
    GTEST_SKIP() << PV_CONCAT_(skip_, __LINE__).status();                                \
  }                                                                                      \
  ASSERT_TRUE(PV_CONCAT_(skip_, __LINE__).ok()) << PV_CONCAT_(skip_, __LINE__).status(); \
  lhs = *std::move(PV_CONCAT_(skip_, __LINE__))
#define PV_CONCAT_INNER_(a, b) a##b
#define PV_CONCAT_(a, b) PV_CONCAT_INNER_(a, b)

absl::StatusOr<std::unique_ptr<Packing>> MakePacking(absl::StatusOr<Domain> domain,
                                                     absl::StatusOr<SizingFunction> sizing) {
  if (!domain.ok()) return domain.status();
  if (!sizing.ok()) return sizing.status();
  absl::StatusOr<SizingFunction> bound = sizing->BindTo(*domain);
  if (!bound.ok()) return bound.status();
  return std::make_unique<Packing>(*std::move(domain), *std::move(bound));
}

std::unique_ptr<Packing> TorusPacking(double side, double r) {
  auto p = MakePacking(Domain::PeriodicSquare(side), SizingFunction::Uniform(r));
  EXPECT_TRUE(p.ok()) << p.status();
  return p.ok() ? *std::move(p) : nullptr;
}

PackingStats VerifyOrDie(const Packing& packing) {
  absl::StatusOr<PackingStats> stats = VerifyPacking(packing);
  EXPECT_TRUE(stats.ok()) << stats.status();
  return stats.ok() ? *stats : PackingStats{};
}

// The minimum-image distance on a torus of side L.
double TorusDistance(Point2 a, Point2 b, double side) {
  double dx = std::fabs(a.x - b.x), dy = std::fabs(a.y - b.y);
  dx = std::min(dx, side - dx), dy = std::min(dy, side - dy);
  return std::hypot(dx, dy);
}

// A triangular lattice on the unit torus: n columns of spacing a = 1/n, m (even) rows of
// spacing h = 1/m, odd rows shifted by a/2, all shifted by `offset`. With n/m close to
// sqrt(3)/2 it is nearly equilateral; every triangle has base a and height h.
struct Lattice {
  int n, m;
  double a() const { return 1.0 / n; }
  double h() const { return 1.0 / m; }
  // The side of the slanted edges and the circumradius of every triangle.
  double slant() const { return std::hypot(a() / 2, h()); }
  double circumradius() const { return slant() * slant() / (2 * h()); }
  // The nearest-neighbour distance.
  double nn() const { return std::min(a(), slant()); }
  Point2 At(int i, int j, Point2 offset) const {
    return {(i + 0.5 * (j % 2)) * a() + offset.x, j * h() + offset.y};
  }
  void Fill(Packing* packing, Point2 offset) const {
    packing->Reserve(static_cast<size_t>(n) * m);
    for (int j = 0; j < m; ++j) {
      for (int i = 0; i < n; ++i) packing->Add(At(i, j, offset));
    }
  }
};

// An independent reference: the same candidates as the guide (power-diagram vertices in D,
// crossings of power bisectors with the boundary, vertices of D) found by brute force over all
// triples and pairs of disks (and their 3x3 copies on the torus), each kept only if no other disk
// has a smaller power there; the figures evaluated there exactly.
struct Reference {
  double max_gap_ratio = -kInf;
  Point2 max_gap_point;
  double max_power = -kInf;
  double min_distance_ratio = kInf;
  int64_t conflict_count = 0;
};

Reference BruteForce(const Packing& packing) {
  struct Site {
    Point2 p;
    double r;
  };
  const Domain& domain = packing.domain();
  const double side = domain.side();
  std::vector<Site> sites;
  double r_max = 0;
  for (int32_t i = 0; i < packing.size(); ++i) {
    r_max = std::max(r_max, packing.radius(i));
    for (int sx = -1; sx <= 1; ++sx) {
      for (int sy = -1; sy <= 1; ++sy) {
        if (!domain.periodic() && (sx != 0 || sy != 0)) continue;
        const Point2 c = packing.center(i);
        sites.push_back({{c.x + sx * side, c.y + sy * side}, packing.radius(i)});
      }
    }
  }
  Reference ref;
  for (int32_t i = 0; i < packing.size(); ++i) {
    for (int32_t j = i + 1; j < packing.size(); ++j) {
      const double d = domain.periodic() ? TorusDistance(packing.center(i), packing.center(j), side)
                                         : Distance(packing.center(i), packing.center(j));
      const double r = std::min(packing.radius(i), packing.radius(j));
      ref.min_distance_ratio = std::min(ref.min_distance_ratio, d / r);
      if (d < r * (1 - kEps)) ++ref.conflict_count;
    }
  }
  const double tol = 1e-9 * r_max * r_max;
  const auto power = [](Point2 x, const Site& s) { return SquaredDistance(x, s.p) - s.r * s.r; };
  const auto consider = [&](Point2 x, double expected_power) {
    double p_min = kInf, ratio = kInf;
    for (const Site& s : sites) {
      p_min = std::min(p_min, power(x, s));
      ratio = std::min(ratio, Distance(x, s.p) / s.r);
    }
    if (p_min < expected_power - tol) return;  // not on the power diagram
    ref.max_power = std::max(ref.max_power, p_min);
    if (ratio > ref.max_gap_ratio) ref.max_gap_ratio = ratio, ref.max_gap_point = x;
  };
  const auto in_domain = [&](Point2 x) {
    if (!domain.periodic()) return domain.Contains(x);
    return x.x >= -1e-12 && x.x <= side + 1e-12 && x.y >= -1e-12 && x.y <= side + 1e-12;
  };
  const size_t n = sites.size();
  for (size_t a = 0; a < n; ++a) {
    for (size_t b = a + 1; b < n; ++b) {
      const Vector2 u = sites[b].p - sites[a].p;
      const double cu = power({0, 0}, sites[a]) - power({0, 0}, sites[b]);
      for (size_t c = b + 1; c < n; ++c) {
        // Radical centre: 2 (p_b - p_a) . x = |p_b|^2 - r_b^2 - |p_a|^2 + r_a^2, same for c.
        const Vector2 v = sites[c].p - sites[a].p;
        const double cv = power({0, 0}, sites[a]) - power({0, 0}, sites[c]);
        const double det = 2 * Cross(u, v);
        if (std::fabs(det) < 1e-14) continue;
        const Point2 x{(-cu * v.y + cv * u.y) / det, (-u.x * cv + v.x * cu) / det};
        if (in_domain(x)) consider(x, power(x, sites[a]));
      }
      for (const Segment2& e : domain.boundary()) {
        // power_a - power_b is linear along the edge.
        const double g0 = power(e.a, sites[a]) - power(e.a, sites[b]);
        const double g1 = power(e.b, sites[a]) - power(e.b, sites[b]);
        if (g0 == g1) continue;
        const double t = g0 / (g0 - g1);
        if (t < 0 || t > 1) continue;
        const Point2 x = e.a + t * (e.b - e.a);
        consider(x, power(x, sites[a]));
      }
    }
  }
  for (const Point2& v : domain.vertices()) consider(v, -kInf);
  return ref;
}

void ExpectMatchesReference(const Packing& packing) {
  const PackingStats stats = VerifyOrDie(packing);
  const Reference ref = BruteForce(packing);
  EXPECT_EQ(stats.disk_count, packing.size());
  EXPECT_EQ(stats.conflict_count, ref.conflict_count);
  EXPECT_EQ(stats.conflict_free, ref.conflict_count == 0);
  // The verifier searches pairs within 2 r_max; the reference all pairs.
  if (ref.min_distance_ratio <= 2) {
    EXPECT_NEAR(stats.min_distance_ratio, ref.min_distance_ratio, 1e-12);
  } else {
    EXPECT_GT(stats.min_distance_ratio, 2);
  }
  EXPECT_NEAR(stats.max_gap_ratio, ref.max_gap_ratio, 1e-9 * ref.max_gap_ratio);
  EXPECT_EQ(stats.maximal, ref.max_gap_ratio <= 1 + kEps);
  // Covered iff the power function is <= 0 everywhere.
  if (std::fabs(ref.max_power) > 1e-6 * packing.max_radius() * packing.max_radius()) {
    EXPECT_EQ(stats.maximal, ref.max_power <= 0);
  }
}

// Centres of a g x g grid over `box`, each jittered by up to `jitter` cells, kept if in D.
void AddJitteredGrid(Packing* packing, const Box2& box, int g, double jitter, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  const double cw = box.width() / g, ch = box.height() / g;
  for (int j = 0; j < g; ++j) {
    for (int i = 0; i < g; ++i) {
      const Point2 p{box.lo.x + (i + 0.5 + u(rng)) * cw, box.lo.y + (j + 0.5 + u(rng)) * ch};
      if (packing->domain().Contains(packing->domain().Wrap(p))) packing->Add(p);
    }
  }
}

// The unit square with a square hole, and a non-convex L shape with a sharp notch.
MultiPolygon SquareWithHole() {
  return {Polygon{{Ring{{0, 0}, {1, 0}, {1, 1}, {0, 1}},
                   Ring{{0.35, 0.4}, {0.35, 0.65}, {0.6, 0.65}, {0.6, 0.4}}}}};
}
MultiPolygon NotchedL() {
  return {Polygon{{Ring{{0, 0}, {1, 0}, {1, 0.4}, {0.45, 0.42}, {0.4, 1}, {0, 1}}}}};
}

TEST(PackingVerifierTest, DenseTriangularLatticeIsConflictFreeAndMaximal) {
  const Lattice lattices[] = {{26, 30}, {90, 104}, {194, 224}};
  const Point2 offsets[] = {{0, 0}, {0.3e-3, 0.7e-3}, {1e-5, 0.5 / 30}};
  for (const Lattice& lattice : lattices) {
    for (const Point2 offset : offsets) {
      const double r = lattice.nn();
      auto packing = TorusPacking(1, r);
      lattice.Fill(packing.get(), offset);
      const PackingStats stats = VerifyOrDie(*packing);
      SCOPED_TRACE(testing::Message() << lattice.n << "x" << lattice.m);
      EXPECT_EQ(stats.disk_count, lattice.n * lattice.m);
      EXPECT_NEAR(stats.density, lattice.n * lattice.m * std::numbers::pi * r * r / 4, 1e-12);
      EXPECT_NEAR(stats.density, std::numbers::pi / (2 * std::sqrt(3.0)), 2e-3);
      EXPECT_TRUE(stats.conflict_free);
      EXPECT_EQ(stats.conflict_count, 0);
      EXPECT_NEAR(stats.min_distance_ratio, 1, 1e-9);
      EXPECT_TRUE(stats.maximal);
      EXPECT_NEAR(stats.max_gap_ratio, lattice.circumradius() / r, 1e-9);
    }
  }
}

TEST(PackingVerifierTest, SparseTriangularLatticeIsMaximalWithGapRatioOne) {
  const Lattice lattices[] = {{26, 30}, {90, 104}};
  for (const Lattice& lattice : lattices) {
    // r = the circumradius: every Voronoi vertex is exactly covered (side ~ sqrt(3) r).
    const double r = lattice.circumradius();
    auto packing = TorusPacking(1, r);
    lattice.Fill(packing.get(), {0.2 * lattice.a(), 0.1 * lattice.h()});
    const PackingStats stats = VerifyOrDie(*packing);
    EXPECT_NEAR(stats.density, std::numbers::pi / (6 * std::sqrt(3.0)), 1e-3);
    EXPECT_TRUE(stats.conflict_free);
    EXPECT_NEAR(stats.min_distance_ratio, lattice.nn() / r, 1e-9);
    EXPECT_NEAR(stats.max_gap_ratio, 1, 1e-9);
    EXPECT_TRUE(stats.maximal);
  }
}

TEST(PackingVerifierTest, RemovedDiskLeavesGapAtItsCentre) {
  // h < a sqrt(3)/2: the four slanted neighbours are nearest, and a removed centre is the
  // farthest point of its hole (it lies inside the rectangle of those four).
  const Lattice lattice{90, 104};
  ASSERT_LT(lattice.slant(), lattice.a());
  const struct {
    double r;  // radius
    int i, j;  // lattice position of the removed disk
  } cases[] = {{lattice.circumradius(), 10, 20},
               {lattice.circumradius(), 0, 0},  // on the corner of the square
               {0.9 * lattice.nn(), 45, 51},
               {0.9 * lattice.nn(), 89, 103}};
  for (const auto& c : cases) {
    auto packing = TorusPacking(1, c.r);
    const Point2 offset{0, 0};
    lattice.Fill(packing.get(), offset);
    const Point2 removed = lattice.At(c.i, c.j, offset);
    packing->Remove(c.j * lattice.n + c.i);
    const PackingStats stats = VerifyOrDie(*packing);
    EXPECT_FALSE(stats.maximal);
    EXPECT_NEAR(stats.max_gap_ratio, lattice.slant() / c.r, 1e-9);
    EXPECT_LT(TorusDistance(stats.max_gap_point, removed, 1), 1e-9);
    EXPECT_TRUE(stats.conflict_free);
  }
}

TEST(PackingVerifierTest, DiskMovedNextToNeighbourIsOneConflict) {
  const Lattice lattice{26, 30};
  const double r = lattice.circumradius();
  for (const Point2 dir : {Point2{1, 0}, Point2{0, 1}, Point2{-0.6, 0.8}}) {
    auto packing = TorusPacking(1, r);
    lattice.Fill(packing.get(), {0, 0});
    const int32_t neighbour = 5 * lattice.n + 7;
    const Point2 q = packing->center(neighbour);
    packing->Move(20 * lattice.n + 20, {q.x + 0.5 * r * dir.x, q.y + 0.5 * r * dir.y});
    const PackingStats stats = VerifyOrDie(*packing);
    EXPECT_EQ(stats.conflict_count, 1);
    EXPECT_FALSE(stats.conflict_free);
    EXPECT_NEAR(stats.min_distance_ratio, 0.5, 1e-12);
    EXPECT_FALSE(stats.maximal);  // the moved disk left a hole
  }
}

TEST(PackingVerifierTest, JitteredTorusMatchesBruteForce) {
  for (uint32_t seed = 1; seed <= 12; ++seed) {
    SCOPED_TRACE(testing::Message() << "seed " << seed);
    const int g = 4;
    // Alternate between covered and uncovered cases.
    const double r = (seed % 2 ? 0.9 : 0.6) / g;
    auto packing = TorusPacking(1, r);
    AddJitteredGrid(packing.get(), {{0, 0}, {1, 1}}, g, 0.35, seed);
    ExpectMatchesReference(*packing);
  }
}

TEST(PackingVerifierTest, LargerJitteredTorusMatchesSampledGap) {
  // Too many disks for the exact reference: sample the gap figure on a fine grid instead. The
  // figure is 1/r-Lipschitz, so the sample maximum lies within h/(sqrt(2) r) below the true one.
  for (uint32_t seed = 1; seed <= 3; ++seed) {
    const int g = 30;
    const double r = 0.8 / g;
    auto packing = TorusPacking(1, r);
    AddJitteredGrid(packing.get(), {{0, 0}, {1, 1}}, g, 0.4, seed);
    const PackingStats stats = VerifyOrDie(*packing);
    const int samples = 600;
    const double h = 1.0 / samples;
    double sampled = 0;
    for (int j = 0; j < samples; ++j) {
      for (int i = 0; i < samples; ++i) {
        const Point2 x{(i + 0.5) * h, (j + 0.5) * h};
        double best = kInf;  // every gap of this packing is below 3 r
        packing->ForEachWithin(x, 3 * r,
                               [&](int32_t, Vector2 d) { best = std::min(best, Length(d)); });
        ASSERT_LT(best, kInf);
        sampled = std::max(sampled, best / r);
      }
    }
    EXPECT_GE(stats.max_gap_ratio, sampled - 1e-12);
    EXPECT_LE(stats.max_gap_ratio, sampled + h / (std::sqrt(2.0) * r));
  }
}

// Many disks and many conflicts: the pair figures against all pairs.
void ExpectPairFiguresMatch(const Packing& packing) {
  const PackingStats stats = VerifyOrDie(packing);
  const Domain& domain = packing.domain();
  int64_t conflicts = 0;
  double min_ratio = kInf;
  for (int32_t i = 0; i < packing.size(); ++i) {
    for (int32_t j = i + 1; j < packing.size(); ++j) {
      const double d = domain.periodic()
                           ? TorusDistance(packing.center(i), packing.center(j), domain.side())
                           : Distance(packing.center(i), packing.center(j));
      const double r = std::min(packing.radius(i), packing.radius(j));
      min_ratio = std::min(min_ratio, d / r);
      if (d < r * (1 - kEps)) ++conflicts;
    }
  }
  EXPECT_GT(conflicts, 10);
  EXPECT_EQ(stats.conflict_count, conflicts);
  EXPECT_FALSE(stats.conflict_free);
  EXPECT_NEAR(stats.min_distance_ratio, min_ratio, 1e-12);
}

TEST(PackingVerifierTest, ConflictsMatchAllPairsOnTorus) {
  for (uint32_t seed = 1; seed <= 4; ++seed) {
    const int g = 25;
    auto packing = TorusPacking(1, 1.05 / g);
    AddJitteredGrid(packing.get(), {{0, 0}, {1, 1}}, g, 0.45, seed);
    ExpectPairFiguresMatch(*packing);
  }
}

TEST(PackingVerifierTest, ConflictsMatchAllPairsInPolygon) {
  for (uint32_t seed = 1; seed <= 4; ++seed) {
    const int g = 25;
    ASSIGN_OR_SKIP(auto packing, MakePacking(Domain::Polygonal(SquareWithHole()),
                                             SizingFunction::Uniform(1.05 / g)));
    AddJitteredGrid(packing.get(), {{0, 0}, {1, 1}}, g, 0.45, seed);
    ExpectPairFiguresMatch(*packing);
  }
}

TEST(PackingVerifierTest, HugeGapOnTorusFallsBackToFullCopy) {
  // A small cluster in the middle: its own triangles are small, but the gap across the torus
  // edges is far wider than the ghost band (2.5 r), so the verifier must use the 3x3 copy.
  for (const double spacing : {0.05, 0.07}) {
    auto packing = TorusPacking(1, 0.05);
    for (int j = -1; j <= 1; ++j) {
      for (int i = -1; i <= 1; ++i) packing->Add({0.5 + i * spacing, 0.5 + j * spacing * 0.9});
    }
    ExpectMatchesReference(*packing);
    const PackingStats stats = VerifyOrDie(*packing);
    EXPECT_GT(stats.max_gap_ratio, 2.5 * 2);
    EXPECT_FALSE(stats.maximal);
  }
}

TEST(PackingVerifierTest, EmptyPackingIsNotMaximal) {
  auto packing = TorusPacking(1, 0.1);
  const PackingStats stats = VerifyOrDie(*packing);
  EXPECT_EQ(stats.disk_count, 0);
  EXPECT_FALSE(stats.maximal);
  EXPECT_EQ(stats.max_gap_ratio, kInf);
  EXPECT_TRUE(stats.conflict_free);
  EXPECT_EQ(stats.min_distance_ratio, kInf);
  EXPECT_EQ(stats.density, 0);
}

TEST(PackingVerifierTest, OneDiskOnTorus) {
  // Radii are at most a quarter of the side (SizingFunction::BindTo).
  for (const double r : {0.3, 1.0}) {
    auto packing = TorusPacking(4, r);
    packing->Add({1, 2.4});
    const PackingStats stats = VerifyOrDie(*packing);
    EXPECT_EQ(stats.min_distance_ratio, kInf);
    EXPECT_TRUE(stats.conflict_free);
    // The farthest point is the opposite corner of the disk's square cell, 2 sqrt(2) away.
    EXPECT_NEAR(stats.max_gap_ratio, std::sqrt(8.0) / r, 1e-12);
    EXPECT_FALSE(stats.maximal);
    EXPECT_NEAR(stats.max_gap_point.x, 3, 1e-12);
    EXPECT_NEAR(stats.max_gap_point.y, 0.4, 1e-12);
  }
}

TEST(PackingVerifierTest, TwoDisksOnTorus) {
  auto packing = TorusPacking(1, 0.2);
  packing->Add({0.1, 0.1});
  packing->Add({0.45, 0.2});
  ExpectMatchesReference(*packing);
  const PackingStats stats = VerifyOrDie(*packing);
  EXPECT_NEAR(stats.min_distance_ratio, std::hypot(0.35, 0.1) / 0.2, 1e-12);
}

TEST(PackingVerifierTest, CollinearDisksOnTorus) {
  auto packing = TorusPacking(1, 0.1);
  for (int i = 0; i < 10; ++i) packing->Add({i / 10.0, 0.5});
  const PackingStats stats = VerifyOrDie(*packing);
  EXPECT_TRUE(stats.conflict_free);
  EXPECT_NEAR(stats.min_distance_ratio, 1, 1e-12);
  // Farthest: half-way between two centres, half the torus away across the line.
  EXPECT_NEAR(stats.max_gap_ratio, std::hypot(0.05, 0.5) / 0.1, 1e-9);
  EXPECT_FALSE(stats.maximal);
  ExpectMatchesReference(*packing);
}

TEST(PackingVerifierTest, DuplicateCentresConflict) {
  auto packing = TorusPacking(1, 0.2);
  packing->Add({0.5, 0.5});
  packing->Add({0.5, 0.5});
  packing->Add({0.1, 0.9});
  const PackingStats stats = VerifyOrDie(*packing);
  EXPECT_EQ(stats.conflict_count, 1);
  EXPECT_EQ(stats.min_distance_ratio, 0);
  ExpectMatchesReference(*packing);
}

TEST(PackingVerifierTest, HonoursDeadlineAndCancellation) {
  auto packing = TorusPacking(1, 0.1);
  AddJitteredGrid(packing.get(), {{0, 0}, {1, 1}}, 8, 0.2, 7);
  const RunControl late(RunControl::Clock::now() - std::chrono::seconds(1), nullptr);
  EXPECT_EQ(VerifyPacking(*packing, late).status().code(), absl::StatusCode::kDeadlineExceeded);
  const std::atomic<bool> cancelled{true};
  const RunControl stop(RunControl::Clock::time_point::max(), &cancelled);
  EXPECT_EQ(VerifyPacking(*packing, stop).status().code(), absl::StatusCode::kCancelled);
}

TEST(PackingVerifierTest, PolygonMatchesBruteForce) {
  for (const MultiPolygon& shape : {SquareWithHole(), NotchedL()}) {
    for (uint32_t seed = 1; seed <= 6; ++seed) {
      SCOPED_TRACE(testing::Message() << "seed " << seed);
      const int g = 5;
      const double r = (seed % 2 ? 0.95 : 0.7) / g;
      ASSIGN_OR_SKIP(auto packing,
                     MakePacking(Domain::Polygonal(shape), SizingFunction::Uniform(r)));
      AddJitteredGrid(packing.get(), {{0, 0}, {1, 1}}, g, 0.4, seed);
      ASSERT_GE(packing->size(), 15);
      ExpectMatchesReference(*packing);
    }
  }
}

TEST(PackingVerifierTest, DegeneratePackingsInPolygon) {
  ASSIGN_OR_SKIP(auto packing,
                 MakePacking(Domain::Polygonal(NotchedL()), SizingFunction::Uniform(0.3)));
  packing->Add({0.2, 0.2});  // one disk: the farthest point is a vertex of D
  {
    const PackingStats stats = VerifyOrDie(*packing);
    EXPECT_NEAR(stats.max_gap_ratio, std::hypot(0.8, 0.2) / 0.3, 1e-12);
  }
  ExpectMatchesReference(*packing);
  packing->Add({0.7, 0.2});  // two disks
  ExpectMatchesReference(*packing);
  packing->Add({0.2, 0.7});  // three disks, not collinear
  ExpectMatchesReference(*packing);
  packing->Remove(2);
  packing->Add({0.95, 0.2});  // three collinear disks
  ExpectMatchesReference(*packing);
}

TEST(PackingVerifierTest, VariableRadiusOnTorusMatchesBruteForce) {
  for (uint32_t seed = 1; seed <= 8; ++seed) {
    SCOPED_TRACE(testing::Message() << "seed " << seed);
    const int g = 4;
    const double scale = seed % 2 ? 1.0 : 0.7;
    ASSIGN_OR_SKIP(auto packing, MakePacking(Domain::PeriodicSquare(1),
                                             SizingFunction::Radial({0.5, 0.5}, 0.12 * scale, 0.5,
                                                                    0.12 * scale, 0.24 * scale)));
    AddJitteredGrid(packing.get(), {{0, 0}, {1, 1}}, g, 0.3, seed);
    ExpectMatchesReference(*packing);
  }
}

TEST(PackingVerifierTest, VariableRadiusInPolygonMatchesBruteForce) {
  for (uint32_t seed = 1; seed <= 6; ++seed) {
    SCOPED_TRACE(testing::Message() << "seed " << seed);
    const double scale = seed % 2 ? 1.0 : 0.7;
    ASSIGN_OR_SKIP(auto packing, MakePacking(Domain::Polygonal(SquareWithHole()),
                                             SizingFunction::Radial({0.1, 0.1}, 0.1 * scale, 0.6,
                                                                    0.1 * scale, 0.35 * scale)));
    AddJitteredGrid(packing.get(), {{0, 0}, {1, 1}}, 5, 0.35, seed);
    ASSERT_GE(packing->size(), 20);
    ExpectMatchesReference(*packing);
  }
}

}  // namespace
}  // namespace disktune
