#include "server/engine/packing/packing.h"

#include <cmath>
#include <numbers>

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
         pinned_.capacity() * sizeof(uint8_t) + grid_.MemoryBytes();
}

}  // namespace disktune
