#include "server/engine/packing/packing.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "absl/strings/str_cat.h"

namespace disktune {
namespace {

// Enough cells for O(1) queries, few enough that empty cells do not dominate the memory.
int64_t GridBudget(const Domain& domain, const SizingFunction& sizing) {
  const double per_cell = sizing.max_radius() * sizing.max_radius();
  const double cells = domain.bounding_box().width() * domain.bounding_box().height() / per_cell;
  return static_cast<int64_t>(std::min(cells + 1, 64.0 * 1024 * 1024));
}

}  // namespace

Packing::Packing(Domain domain, SizingFunction sizing)
    : domain_(std::move(domain)),
      sizing_(std::move(sizing)),
      uniform_radius_(sizing_.uniform() ? sizing_.max_radius() : 0),
      grid_(domain_.bounding_box(), sizing_.max_radius(), domain_.periodic(),
            GridBudget(domain_, sizing_)) {}

int32_t Packing::Add(Point2 p) {
  p = domain_.Wrap(p);
  const auto id = static_cast<int32_t>(centers_.size());
  Touch(id);
  centers_.push_back(p);
  double r = uniform_radius_;
  if (!sizing_.uniform()) {
    r = sizing_.Radius(p);
    radii_.push_back(r);
  }
  radius_square_sum_ += r * r;
  grid_.Insert(id, p);
  if (!pinned_.empty()) pinned_.push_back(0);
  return id;
}

int32_t Packing::AddPinned(Point2 p) {
  const int32_t id = Add(p);
  // The first pinned disk brings the flags of every disk before it.
  if (pinned_.empty()) pinned_.assign(centers_.size(), 0);
  pinned_[id] = 1;
  ++pinned_count_;
  return id;
}

void Packing::Remove(int32_t i) {
  const int32_t last = static_cast<int32_t>(centers_.size()) - 1;
  Touch(i);
  Touch(last);
  const double r = radius(i);
  radius_square_sum_ -= r * r;
  grid_.Erase(i, centers_[i]);
  if (!pinned_.empty()) pinned_count_ -= pinned_[i];
  if (i != last) {
    grid_.Erase(last, centers_[last]);
    centers_[i] = centers_[last];
    if (!radii_.empty()) radii_[i] = radii_[last];
    if (!pinned_.empty()) pinned_[i] = pinned_[last];
    grid_.Insert(i, centers_[i]);
  }
  centers_.pop_back();
  if (!radii_.empty()) radii_.pop_back();
  if (!pinned_.empty()) pinned_.pop_back();
  if (centers_.empty()) radius_square_sum_ = 0;  // no drift carried into a new packing
}

void Packing::Move(int32_t i, Point2 p) {
  p = domain_.Wrap(p);
  Touch(i);
  grid_.Erase(i, centers_[i]);
  centers_[i] = p;
  if (!radii_.empty()) {
    const double r = sizing_.Radius(p);
    radius_square_sum_ += r * r - radii_[i] * radii_[i];
    radii_[i] = r;
  }
  grid_.Insert(i, p);
}

void Packing::Clear() {
  for (int32_t i = 0; i < size(); ++i) Touch(i);
  for (const Point2& p : centers_) grid_.ClearCellOf(p);
  centers_.clear();
  radii_.clear();
  pinned_.clear();
  pinned_count_ = 0;
  radius_square_sum_ = 0;
}

void Packing::Reserve(size_t n) {
  centers_.reserve(n);
  if (!sizing_.uniform()) radii_.reserve(n);
  if (!pinned_.empty()) pinned_.reserve(n);
  grid_.Reserve(n);
}

PackingChanges Packing::TakeChanges() {
  if (!tracker_.on()) {
    PackingChanges none;
    none.base_size = none.size = size();
    none.radius_square_sum = none.base_radius_square_sum = radius_square_sum_;
    return none;
  }
  return tracker_.Take(*this);
}

absl::Status Packing::ApplyChanges(const PackingChanges& changes) {
  const int64_t n = size();
  const int64_t m = changes.size;
  if (changes.base_size != n) {
    return absl::InvalidArgumentError(absl::StrCat("changes to a packing of ", changes.base_size,
                                                   " disks cannot apply to one of ", n));
  }
  if (m < 0 || m > std::numeric_limits<int32_t>::max()) {
    return absl::InvalidArgumentError(absl::StrCat("changes to ", m, " disks are out of range"));
  }
  if (!std::isfinite(changes.radius_square_sum) || changes.radius_square_sum < 0) {
    return absl::InvalidArgumentError("changes with a radius sum not finite or negative");
  }
  // Checked whole before anything changes: each slot once, below the new size, every new slot
  // given, every centre finite and near D (the verifier judges the rest).
  // Every new slot needs an entry: checked first, so that a size from a damaged record costs no
  // allocation of that size.
  if (m - n > static_cast<int64_t>(changes.after.size())) {
    return absl::InvalidArgumentError(absl::StrCat("changes from ", n, " to ", m, " disks give ",
                                                   changes.after.size(), " slots"));
  }
  const Box2& box = domain_.bounding_box();
  const double slack = max_radius();
  std::vector<bool> given(static_cast<size_t>(m), false);
  int64_t new_slots = 0;
  for (const DiskSlot& s : changes.after) {
    if (s.index < 0 || s.index >= m || given[static_cast<size_t>(s.index)]) {
      return absl::InvalidArgumentError(
          absl::StrCat("changes name slot ", s.index, " twice or outside [0, ", m, ")"));
    }
    given[static_cast<size_t>(s.index)] = true;
    if (s.index >= n) ++new_slots;
    const Point2 p = s.center;
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || p.x < box.lo.x - slack ||
        p.x > box.hi.x + slack || p.y < box.lo.y - slack || p.y > box.hi.y + slack) {
      return absl::InvalidArgumentError(
          absl::StrCat("changes put slot ", s.index, " outside the domain"));
    }
  }
  if (new_slots != std::max<int64_t>(0, m - n)) {
    return absl::InvalidArgumentError(absl::StrCat("changes from ", n, " to ", m, " disks give ",
                                                   new_slots, " of the new slots"));
  }
  given = {};
  // Slots in place, then the vacated ones from the top, then the new ones in order: the same
  // disks in the same slots as the packing the changes were taken from.
  std::vector<const DiskSlot*> appended(static_cast<size_t>(std::max<int64_t>(0, m - n)));
  for (const DiskSlot& s : changes.after) {
    if (s.index >= n) {
      appended[static_cast<size_t>(s.index - n)] = &s;
      continue;
    }
    const int32_t i = s.index;
    grid_.Erase(i, centers_[i]);
    centers_[i] = domain_.Wrap(s.center);
    if (!radii_.empty()) radii_[i] = sizing_.Radius(centers_[i]);
    SetPinned(i, s.pinned);
    grid_.Insert(i, centers_[i]);
  }
  for (int64_t i = n - 1; i >= m; --i) {
    const auto last = static_cast<int32_t>(i);
    grid_.Erase(last, centers_[last]);
    if (!pinned_.empty()) pinned_count_ -= pinned_[last];
    centers_.pop_back();
    if (!radii_.empty()) radii_.pop_back();
    if (!pinned_.empty()) pinned_.pop_back();
  }
  for (const DiskSlot* s : appended) {
    const int32_t id = Add(s->center);
    SetPinned(id, s->pinned);
  }
  radius_square_sum_ = changes.radius_square_sum;
  if (tracker_.on()) tracker_.Start(size(), radius_square_sum_);
  return absl::OkStatus();
}

void Packing::SetPinned(int32_t i, bool pinned) {
  if (pinned_.empty() && !pinned) return;
  if (pinned_.empty()) pinned_.assign(centers_.size(), 0);
  pinned_count_ += static_cast<int>(pinned) - pinned_[i];
  pinned_[i] = pinned ? 1 : 0;
}

bool Packing::Covers(Point2 x) const {
  bool covered = false;
  // Every disk that covers x has its centre within r_max (1 + eps) of x.
  const double reach = max_radius() * (1 + kEps);
  grid_.ForEachCandidate(x, reach, [&](int32_t j) {
    if (covered) return;
    const double r = radius(j) * (1 + kEps);
    covered = domain_.SquaredDistance(x, centers_[j]) <= r * r;
  });
  return covered;
}

bool Packing::AcceptsCenter(Point2 x, int32_t ignore) const {
  bool accepted = true;
  grid_.ForEachCandidate(x, max_radius(), [&](int32_t j) {
    if (!accepted || j == ignore) return;
    const double r = radius(j) * (1 - kEps);
    accepted = domain_.SquaredDistance(x, centers_[j]) >= r * r;
  });
  return accepted;
}

double Packing::density() const {
  const double sum = sizing_.uniform()
                         ? static_cast<double>(centers_.size()) * uniform_radius_ * uniform_radius_
                         : radius_square_sum_;
  return std::numbers::pi * sum / 4 / domain_.area();
}

size_t Packing::MemoryBytes() const {
  return centers_.capacity() * sizeof(Point2) + radii_.capacity() * sizeof(double) +
         pinned_.capacity() * sizeof(uint8_t) + grid_.MemoryBytes() + tracker_.MemoryBytes();
}

}  // namespace disktune
