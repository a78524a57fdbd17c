#include "server/engine/domain.h"

#include <cmath>

#include "gtest/gtest.h"

namespace disktune {
namespace {

TEST(DomainTorusTest, ContainsIsHalfOpen) {
  absl::StatusOr<Domain> torus = Domain::PeriodicSquare(2.0);
  ASSERT_TRUE(torus.ok());
  EXPECT_TRUE(torus->periodic());
  EXPECT_EQ(torus->area(), 4.0);
  EXPECT_TRUE(torus->Contains({0, 0}));
  EXPECT_TRUE(torus->Contains({1.999, 1.5}));
  EXPECT_FALSE(torus->Contains({2.0, 1.0}));
  EXPECT_FALSE(torus->Contains({1.0, -1e-300}));
}

TEST(DomainTorusTest, WrapNeverReturnsSide) {
  absl::StatusOr<Domain> torus = Domain::PeriodicSquare(1.0);
  ASSERT_TRUE(torus.ok());
  const Point2 w = torus->Wrap({-1e-18, 3.25});
  EXPECT_GE(w.x, 0.0);
  EXPECT_LT(w.x, 1.0);
  EXPECT_DOUBLE_EQ(w.y, 0.25);
  EXPECT_TRUE(torus->Contains(w));
}

TEST(DomainTorusTest, DisplacementIsMinimumImage) {
  absl::StatusOr<Domain> torus = Domain::PeriodicSquare(1.0);
  ASSERT_TRUE(torus.ok());
  const Vector2 d = torus->Displacement({0.05, 0.9}, {0.95, 0.1});
  EXPECT_NEAR(d.x, -0.1, 1e-15);
  EXPECT_NEAR(d.y, 0.2, 1e-15);
}

TEST(DomainTorusTest, RejectsBadSide) {
  EXPECT_EQ(Domain::PeriodicSquare(0).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(Domain::PeriodicSquare(NAN).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace disktune
