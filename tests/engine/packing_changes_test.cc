#include "server/engine/packing/packing_changes.h"

#include <gtest/gtest.h>

#include <bit>
#include <limits>
#include <random>
#include <string>

#include "server/engine/packing/packing.h"
#include "tests/engine/packing_test_util.h"

namespace disktune {
namespace {

// Slot for slot, bit for bit: centres, radii, pinned flags, and the density's running sum.
void ExpectSameSlots(const Packing& a, const Packing& b, const std::string& where) {
  ASSERT_EQ(a.size(), b.size()) << where;
  for (int32_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(std::bit_cast<uint64_t>(a.center(i).x), std::bit_cast<uint64_t>(b.center(i).x))
        << where << " slot " << i;
    ASSERT_EQ(std::bit_cast<uint64_t>(a.center(i).y), std::bit_cast<uint64_t>(b.center(i).y))
        << where << " slot " << i;
    ASSERT_EQ(std::bit_cast<uint64_t>(a.radius(i)), std::bit_cast<uint64_t>(b.radius(i)))
        << where << " slot " << i;
    ASSERT_EQ(a.pinned(i), b.pinned(i)) << where << " slot " << i;
  }
  EXPECT_EQ(a.pinned_count(), b.pinned_count()) << where;
  EXPECT_EQ(std::bit_cast<uint64_t>(a.radius_square_sum()),
            std::bit_cast<uint64_t>(b.radius_square_sum()))
      << where;
  EXPECT_EQ(std::bit_cast<uint64_t>(a.density()), std::bit_cast<uint64_t>(b.density())) << where;
}

// Random adds, removes and moves (some undone, as failed tuning attempts are), with the changes
// taken every few steps and applied to a replica: the replica equals the original after each
// take, and the inverse of each take restores the state before it.
void ReplayRandomEdits(Packing original, uint64_t seed, const std::string& name) {
  std::mt19937_64 rng(seed);
  const Box2 box = original.domain().bounding_box();
  std::uniform_real_distribution<double> ux(box.lo.x, box.hi.x), uy(box.lo.y, box.hi.y);
  const auto random_point = [&] {
    for (;;) {
      const Point2 p{ux(rng), uy(rng)};
      if (original.domain().Contains(p)) return p;
    }
  };
  Packing replica = original;  // a copy does not track
  EXPECT_FALSE(replica.tracking_changes());
  original.StartTrackingChanges();
  for (int take = 0; take < 60; ++take) {
    const Packing before = original;
    const int steps = static_cast<int>(rng() % 40);
    for (int s = 0; s < steps; ++s) {
      const int32_t n = static_cast<int32_t>(original.size());
      const uint64_t kind = rng() % 5;
      const auto any = [&] { return static_cast<int32_t>(rng() % static_cast<uint64_t>(n)); };
      if (kind == 0 || n < 4) {
        original.Add(random_point());
      } else if (kind == 1) {
        original.Remove(any());
      } else if (kind == 2) {
        const int32_t i = any();
        original.Move(i, random_point());
      } else if (kind == 3) {
        // A move undone: no change.
        const int32_t i = any();
        const Point2 old = original.center(i);
        original.Move(i, random_point());
        original.Move(i, old);
      } else {
        original.AddPinned(random_point());
      }
    }
    const PackingChanges changes = original.TakeChanges();
    const std::string where = name + " take " + std::to_string(take);
    ASSERT_TRUE(replica.ApplyChanges(changes).ok()) << where;
    ExpectSameSlots(original, replica, where);
    Packing undone = original;
    ASSERT_TRUE(undone.ApplyChanges(Inverse(changes)).ok()) << where;
    ExpectSameSlots(before, undone, where + " undone");
  }
}

TEST(PackingChangesTest, ReplayEqualsOriginalBitForBit) {
  for (const uint64_t seed : {1, 2, 3}) {
    ReplayRandomEdits(Mps(Torus(), 0.05, seed), seed, "torus");
    ReplayRandomEdits(RadialTorusMps(seed), seed, "radial torus");
    ReplayRandomEdits(Mps(FromWktFile("l_shape_holes.wkt"), 0.05, seed), seed, "L with holes");
  }
}

TEST(PackingChangesTest, WholePackingFromEmpty) {
  const Packing mps = RadialTorusMps(7);
  Packing empty(mps.domain(), mps.sizing());
  empty.StartTrackingChanges();
  Packing copy = mps;
  PackingChanges all;
  all.size = mps.size();
  all.radius_square_sum = mps.radius_square_sum();
  for (int32_t i = 0; i < mps.size(); ++i) all.after.push_back({i, mps.center(i), mps.pinned(i)});
  ASSERT_TRUE(empty.ApplyChanges(all).ok());
  ExpectSameSlots(mps, empty, "from empty");
  // Tracking starts anew from the applied state.
  EXPECT_TRUE(empty.TakeChanges().empty());
}

TEST(PackingChangesTest, MisfitChangesAreRefusedAndChangeNothing) {
  const Packing mps = Mps(Torus(), 0.05, 4);
  const int32_t n = static_cast<int32_t>(mps.size());
  const auto refused = [&](PackingChanges changes, const std::string& what) {
    Packing target = mps;
    EXPECT_FALSE(target.ApplyChanges(changes).ok()) << what;
    ExpectSameSlots(mps, target, what);
  };
  PackingChanges base;
  base.base_size = n;
  base.size = n;
  base.radius_square_sum = mps.radius_square_sum();
  PackingChanges wrong_base = base;
  wrong_base.base_size = n + 1;
  refused(wrong_base, "another base size");
  PackingChanges out_of_range = base;
  out_of_range.after.push_back({n, {0.5, 0.5}, false});
  refused(out_of_range, "a slot past the size");
  PackingChanges twice = base;
  twice.after = {{1, {0.5, 0.5}, false}, {1, {0.25, 0.5}, false}};
  refused(twice, "a slot twice");
  PackingChanges missing = base;
  missing.size = n + 2;
  missing.after = {{n, {0.5, 0.5}, false}};
  refused(missing, "a new slot missing");
  // A size from a damaged record (store_decoder_fuzzer): refused before anything of that size is
  // allocated.
  PackingChanges huge = base;
  huge.size = std::numeric_limits<int32_t>::max();
  huge.after = {{n, {0.5, 0.5}, false}};
  refused(huge, "a size far past the slots given");
  PackingChanges far = base;
  far.after = {{0, {7.0, 0.5}, false}};
  refused(far, "a centre far outside D");
  PackingChanges nan = base;
  nan.after = {{0, {std::nan(""), 0.5}, false}};
  refused(nan, "a centre not finite");
  PackingChanges bad_sum = base;
  bad_sum.radius_square_sum = -1;
  refused(bad_sum, "a negative radius sum");
}

}  // namespace
}  // namespace disktune
