#include "server/engine/nonobtuse/non_obtuse_tuner.h"

#include <algorithm>
#include <exception>
#include <new>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "server/engine/base/status_macros.h"
#include "server/engine/geometry/obtuse.h"
#include "server/engine/mesh/delaunay_mesh.h"
#include "server/engine/nonobtuse/live_triangulation.h"
#include "server/engine/nonobtuse/non_obtuse_passes.h"
#include "server/engine/nonobtuse/obtuse_repair.h"
#include "server/engine/phases/tuning_random.h"

namespace disktune {
namespace {

// Attempts between looks at the clock and the control.
constexpr int kCheckEvery = 16;

// A vertex at an obtuse angle, as found at a pass's start; stale once the disk has moved.
struct Target {
  int32_t vertex = -1;
  Point2 position;
};

MeshQualityOptions QualityOptions(const Packing& packing) {
  MeshQualityOptions options;
  options.edge_length_unit = packing.max_radius();  // as GetMesh: MPS edges in [1, 2]
  return options;
}

absl::StatusOr<MeshQuality> QualityOf(const Packing& packing, const RunControl& control,
                                      TriangleMesh* mesh_out = nullptr) {
  ASSIGN_OR_RETURN(TriangleMesh mesh, DelaunayMesh(packing, control));
  ASSIGN_OR_RETURN(MeshQuality quality, ComputeMeshQuality(mesh, QualityOptions(packing)));
  if (mesh_out != nullptr) *mesh_out = std::move(mesh);
  return quality;
}

bool IsPolygonVertex(const Domain& domain, Point2 p) {
  for (const Polygon& polygon : domain.polygons()) {
    for (const Ring& ring : polygon.rings) {
      for (const Point2& v : ring) {
        if (v == p) return true;
      }
    }
  }
  return false;
}

// Why the triangles left could not be repaired, for the stop reason.
std::string ExplainLeft(const Packing& packing, const std::vector<ObtuseTriangle>& left,
                        const std::vector<SharpCorner>& sharp,
                        const std::vector<ForcedSubsegment>& long_subsegments, int64_t total,
                        double max_angle) {
  int64_t at_sharp = 0, beside_long = 0, pinned_only = 0, at_pinned = 0, resisted = 0;
  const ForcedSubsegment* longest = nullptr;
  const SharpCorner* sharpest = nullptr;
  std::vector<bool> corner_met(sharp.size(), false);
  const ObtuseTriangle* pinned_example = nullptr;
  const ObtuseTriangle* corner_example = nullptr;
  const ObtuseTriangle* resisted_example = nullptr;
  bool pinned_at_corner = false;
  for (const ObtuseTriangle& t : left) {
    int obtuse = 0;
    double largest = -1;
    for (int k = 0; k < 3; ++k) {
      const double a = CornerAngleDeg(t.corner[k], t.corner[(k + 1) % 3], t.corner[(k + 2) % 3]);
      if (a > largest) largest = a, obtuse = k;
    }
    const auto corner = std::find_if(sharp.begin(), sharp.end(), [&](const SharpCorner& c) {
      return c.at == t.corner[0] || c.at == t.corner[1] || c.at == t.corner[2];
    });
    const bool all_pinned =
        packing.pinned(t.vertex[0]) && packing.pinned(t.vertex[1]) && packing.pinned(t.vertex[2]);
    // The sub-segment facing the obtuse angle.
    const int32_t ea = t.vertex[(obtuse + 1) % 3], eb = t.vertex[(obtuse + 2) % 3];
    const auto subsegment = std::find_if(
        long_subsegments.begin(), long_subsegments.end(),
        [&](const auto& s) { return (s.a == ea && s.b == eb) || (s.a == eb && s.b == ea); });
    if (corner != sharp.end()) {
      ++at_sharp;
      corner_met[static_cast<size_t>(corner - sharp.begin())] = true;
      if (sharpest == nullptr || corner->angle_deg < sharpest->angle_deg) sharpest = &*corner;
    } else if (subsegment != long_subsegments.end()) {
      ++beside_long;
      if (longest == nullptr || subsegment->length_radii > longest->length_radii) {
        longest = &*subsegment;
      }
    } else if (all_pinned) {
      ++pinned_only;
      if (pinned_example == nullptr || t.max_angle_deg > pinned_example->max_angle_deg) {
        pinned_example = &t;
        pinned_at_corner = IsPolygonVertex(packing.domain(), packing.center(t.vertex[obtuse]));
      }
    } else if (packing.pinned(t.vertex[obtuse])) {
      ++at_pinned;
      if (corner_example == nullptr) corner_example = &t;
    } else {
      ++resisted;
      if (resisted_example == nullptr) resisted_example = &t;
    }
  }
  const auto where = [](const ObtuseTriangle& t) {
    return absl::StrFormat("(%.6g, %.6g), (%.6g, %.6g), (%.6g, %.6g), %.2f degrees", t.corner[0].x,
                           t.corner[0].y, t.corner[1].x, t.corner[1].y, t.corner[2].x,
                           t.corner[2].y, t.max_angle_deg);
  };
  std::string reason = absl::StrFormat("%d obtuse triangle%s left (largest angle %.2f degrees)",
                                       total, total == 1 ? " is" : "s are", max_angle);
  if (static_cast<int64_t>(left.size()) < total) {
    absl::StrAppend(&reason, "; of the first ", left.size(), ":");
  } else {
    absl::StrAppend(&reason, ":");
  }
  std::string sep = " ";
  const auto verb = [](int64_t n, const char* one, const char* many) {
    return n == 1 ? one : many;
  };
  if (at_sharp > 0) {
    const auto corners_met = std::count(corner_met.begin(), corner_met.end(), true);
    absl::StrAppend(
        &reason, sep, at_sharp, verb(at_sharp, " is at ", " are at "), corners_met,
        " polygon corner", corners_met == 1 ? "" : "s",
        absl::StrFormat(" sharper than any non-obtuse mesh allows (%.2f degrees at (%.6g, %.6g), "
                        "under the bound of %.2f degrees: in a conflict-free, maximal packing a "
                        "non-obtuse triangle's angles are at least asin(r_min / (2 r_max)), so "
                        "every valid packing keeps an obtuse triangle there)",
                        sharpest->angle_deg, sharpest->at.x, sharpest->at.y, sharpest->bound_deg));
    sep = "; ";
  }
  if (beside_long > 0) {
    const Point2 a = packing.center(longest->a), b = packing.center(longest->b);
    absl::StrAppend(
        &reason, sep, beside_long,
        beside_long == 1 ? " faces a boundary sub-segment" : " face boundary sub-segments",
        " longer than any disk spans",
        absl::StrFormat(
            " (%.2f r_max from (%.6g, %.6g) to (%.6g, %.6g), where the boundary across covers "
            "its middle): near the middle of the half circle on it as diameter, at (%.6g, %.6g), "
            "is a point that no pinned disk covers and that only a disk centred inside that "
            "circle can reach, which then sees the sub-segment under more than 90 degrees, so "
            "every valid packing with these pinned disks keeps an obtuse triangle there",
            longest->length_radii, a.x, a.y, b.x, b.y, longest->witness.x, longest->witness.y));
    sep = "; ";
  }
  if (pinned_only > 0) {
    absl::StrAppend(&reason, sep, pinned_only, verb(pinned_only, " has", " have"),
                    " only pinned boundary disks as vertices, which tuning may not move (",
                    pinned_at_corner ? "a polygon corner too sharp for the sub-segments beside it"
                                     : "boundary sub-segments close together",
                    "), e.g. ", where(*pinned_example));
    sep = "; ";
  }
  if (at_pinned > 0) {
    absl::StrAppend(&reason, sep, at_pinned, verb(at_pinned, " has its", " have their"),
                    " obtuse angle at a pinned boundary disk, with no room for a disk that would "
                    "split it, e.g. ",
                    where(*corner_example));
    sep = "; ";
  }
  if (resisted > 0) {
    absl::StrAppend(&reason, sep, resisted, " resisted relocation, ejection and injection of ",
                    verb(resisted, "its", "their"), " vertices, e.g. ", where(*resisted_example));
  }
  return reason;
}

}  // namespace

std::string_view NonObtuseStopName(NonObtuseStop stop) {
  switch (stop) {
    case NonObtuseStop::kNonObtuse:
      return "non_obtuse";
    case NonObtuseStop::kObtuseLeft:
      return "obtuse_left";
    case NonObtuseStop::kBudgetExhausted:
      return "budget";
    case NonObtuseStop::kCancelled:
      return "cancelled";
    case NonObtuseStop::kDeadlineExceeded:
      return "deadline";
  }
  return "unknown";
}

struct NonObtuseTuner::State {
  NonObtuseOptions options;
  LiveTriangulation mesh;
  ObtuseRepair repair;
  TuningRng rng;
  MeshQuality initial_quality;
  std::vector<Target> targets;
  size_t next = 0;
  int64_t pass_repairs = 0;
  int idle_passes = 0;  // passes in a row that repaired nothing
  bool started = false;
  RunControl::Clock::time_point start;
  bool scanned = false;  // the whole mesh, at the first pass
  // The Lloyd passes after the repairs (targets then hold every disk), and the stop they end in.
  bool relaxing = false;
  int relax_passes = 0;
  NonObtuseStop relaxed_stop = NonObtuseStop::kNonObtuse;
  // The sub-segments certified forced (forced_subsegments.h), by their pinned ends' positions
  // (pinned disks never move; their indices may): no repair can mend the triangle facing one,
  // and the work spent on it could only move its neighbours about.
  std::vector<std::pair<Point2, Point2>> forced;
  bool Forced(const MeshFace& face, int obtuse) const {
    const Point2 a = face.corner[(obtuse + 1) % 3], b = face.corner[(obtuse + 2) % 3];
    return std::any_of(forced.begin(), forced.end(), [&](const auto& s) {
      return (s.first == a && s.second == b) || (s.first == b && s.second == a);
    });
  }
};

NonObtuseTuner::NonObtuseTuner(std::unique_ptr<State> state) : state_(std::move(state)) {}
NonObtuseTuner::NonObtuseTuner(NonObtuseTuner&&) noexcept = default;
NonObtuseTuner& NonObtuseTuner::operator=(NonObtuseTuner&&) noexcept = default;
NonObtuseTuner::~NonObtuseTuner() = default;

absl::StatusOr<NonObtuseTuner> NonObtuseTuner::Create(const Packing& packing,
                                                      const NonObtuseOptions& options,
                                                      const RunControl& control) {
  RETURN_IF_ERROR(CheckNonObtuseOptions(options));
  if (options.relax_passes < 0) return absl::InvalidArgumentError("relax_passes must be >= 0");
  if (packing.size() < 3) {
    return absl::FailedPreconditionError("the packing has too few disks for a mesh to tune");
  }
  ASSIGN_OR_RETURN(ObtuseRepair repair, ObtuseRepair::Create(packing));
  ASSIGN_OR_RETURN(LiveTriangulation mesh, LiveTriangulation::Build(packing, control));
  ASSIGN_OR_RETURN(MeshQuality initial, QualityOf(packing, control));
  auto state = std::unique_ptr<State>(new State{
      options, std::move(mesh), std::move(repair), TuningRng(options.seed), std::move(initial),
      /*targets=*/{}, /*next=*/0, /*pass_repairs=*/0,
      /*idle_passes=*/0, /*started=*/false, /*start=*/{}});
  for (const ForcedSubsegment& f : SubsegmentsForcingObtuse(packing)) {
    state->forced.emplace_back(packing.center(f.a), packing.center(f.b));
  }
  NonObtuseTuner tuner(std::move(state));
  tuner.progress_.disk_count = packing.size();
  tuner.progress_.density = packing.density();
  tuner.progress_.obtuse_count = tuner.state_->initial_quality.obtuse_count;
  tuner.progress_.max_angle_deg = tuner.state_->initial_quality.max_angle_deg;
  return tuner;
}

bool NonObtuseTuner::StartPass(const Packing& packing) {
  State& s = *state_;
  s.next = 0;
  s.pass_repairs = 0;
  double max_angle = 0;
  const auto consider = [&](const MeshFace& face) {
    double largest;
    const int k = ObtuseCorner(face, &largest);
    max_angle = std::max(max_angle, largest);
    if (k >= 0) s.targets.push_back({face.vertex[k], packing.center(face.vertex[k])});
  };
  // After the first pass, the obtuse faces are the ones known at this pass's start that no kept
  // change touched (around its targets) and new ones (around the touched centres): scanning only
  // there finds the same faces as a scan of the whole mesh, whose cost, times a pass count that
  // grows with N, made a 10^6-disk tuning superlinear. The whole mesh is scanned when none is
  // found, for the max angle.
  std::vector<int32_t> vertices = s.mesh.TakeTouched();
  if (s.scanned) {
    for (const Target& t : s.targets) {
      packing.ForEachWithin(t.position, 0, [&](int32_t j, Vector2) { vertices.push_back(j); });
    }
    std::sort(vertices.begin(), vertices.end());
    vertices.erase(std::unique(vertices.begin(), vertices.end()), vertices.end());
    s.targets.clear();
    s.mesh.ForEachFaceAround(packing, vertices, consider);
  }
  if (!s.scanned || s.targets.empty()) {
    s.scanned = true;
    s.targets.clear();
    max_angle = 0;
    s.mesh.ForEachFace(packing, consider);
  }
  progress_.obtuse_count = static_cast<int64_t>(s.targets.size());
  progress_.max_angle_deg = max_angle;
  return BeginPass(&s.targets, s.rng, &progress_);
}

bool NonObtuseTuner::StartRelaxPass(const Packing& packing, NonObtuseStop stop) {
  State& s = *state_;
  if (!packing.domain().periodic() || s.relax_passes >= s.options.relax_passes) return false;
  ++s.relax_passes;
  s.relaxing = true;
  s.relaxed_stop = stop;
  s.next = 0;
  // In Z order of cells of side r: each step works where the last one did (a shuffled order
  // missed the cache on every step of a 10^6-disk mesh and took twice as long a step).
  const double inverse_side = 1 / packing.max_radius();
  const auto z_key = [&](Point2 p) {
    const auto cx = static_cast<uint32_t>(std::max(0.0, p.x * inverse_side));
    const auto cy = static_cast<uint32_t>(std::max(0.0, p.y * inverse_side));
    uint64_t key = 0;
    for (int b = 0; b < 32; ++b) {
      key |= static_cast<uint64_t>((cx >> b) & 1) << (2 * b);
      key |= static_cast<uint64_t>((cy >> b) & 1) << (2 * b + 1);
    }
    return key;
  };
  std::vector<std::pair<uint64_t, int32_t>> order;
  order.reserve(packing.size());
  for (int32_t i = 0; i < packing.size(); ++i) order.emplace_back(z_key(packing.center(i)), i);
  std::sort(order.begin(), order.end());
  s.targets.clear();
  for (const auto& [key, i] : order) s.targets.push_back({i, packing.center(i)});
  return true;
}

absl::StatusOr<NonObtuseResult> NonObtuseTuner::Finish(const Packing& packing, NonObtuseStop stop,
                                                       const RunControl& control) {
  State& s = *state_;
  NonObtuseResult result;
  SetRunFigures(packing.size(), packing.density(), s.start, RunControl::Clock::now(), &progress_);
  result.initial_quality = s.initial_quality;
  if (EndsWithoutMesh(stop)) {
    result.stop = stop;
    result.progress = progress_;
    return result;
  }
  // The figures of the mesh GetMesh would build, not of the live one: they are what is reported.
  TriangleMesh mesh;
  ASSIGN_OR_RETURN(result.final_quality, QualityOf(packing, RunControl(), &mesh));
  for (int64_t t = 0; t < mesh.triangle_count(); ++t) {
    const Point2 a = mesh.corner(t, 0), b = mesh.corner(t, 1), c = mesh.corner(t, 2);
    if (!IsObtuseTriangle(a, b, c)) continue;
    if (result.obtuse_left.size() >= kMaxTrianglesReported) break;
    result.obtuse_left.push_back(
        {mesh.triangles[t],
         {a, b, c},
         std::max({CornerAngleDeg(a, b, c), CornerAngleDeg(b, c, a), CornerAngleDeg(c, a, b)})});
  }
  result.sharp_corners = CornersForcingObtuse(packing);
  result.forced_subsegments = SubsegmentsForcingObtuse(packing);
  stop = StopForFinalMesh(stop, result.final_quality, &progress_);
  if (const int64_t left = result.final_quality.obtuse_count; left > 0) {
    result.reason = ExplainLeft(packing, result.obtuse_left, result.sharp_corners,
                                result.forced_subsegments, left, progress_.max_angle_deg);
  }
  result.stop = stop;
  result.progress = progress_;
  return result;
}

absl::StatusOr<std::optional<NonObtuseResult>> NonObtuseTuner::Run(
    Packing& packing, const RunControl& control, RunControl::Clock::time_point slice_end) {
  State& s = *state_;
  const auto now = RunControl::Clock::now;
  try {
    if (!s.started) {
      s.started = true;
      s.start = now();
      if (!StartPass(packing) && !StartRelaxPass(packing, NonObtuseStop::kNonObtuse)) {
        return Finish(packing, NonObtuseStop::kNonObtuse, control);
      }
    }
    const NonObtuseOptions& o = s.options;
    std::vector<int32_t> one(1);
    int since_check = 0;
    for (int64_t k = 0;; ++k) {
      RunControl::Clock::time_point t;
      const RunCheck check = CheckBeforeAttempt(o, progress_, control, s.start, slice_end, k,
                                                /*look_at_clock=*/since_check == 0, &t);
      if (since_check == 0) since_check = kCheckEvery;
      if (check == RunCheck::kSliceEnded) {
        return EndSlice(packing.size(), packing.density(), s.start, t, &progress_);
      }
      if (check != RunCheck::kGoOn) return Finish(packing, StopFor<NonObtuseStop>(check), control);
      if (s.next >= s.targets.size()) {
        if (s.relaxing) {
          if (StartRelaxPass(packing, s.relaxed_stop)) continue;
          return Finish(packing, s.relaxed_stop, control);
        }
        NonObtuseStop stop = NonObtuseStop::kObtuseLeft;
        if (MayPassAgain(o, s.pass_repairs, progress_.passes, &s.idle_passes)) {
          if (StartPass(packing)) continue;
          stop = NonObtuseStop::kNonObtuse;
        }
        if (StartRelaxPass(packing, stop)) continue;
        return Finish(packing, stop, control);
      }
      const Target target = s.targets[s.next++];
      if (target.vertex >= packing.size() || !(packing.center(target.vertex) == target.position)) {
        continue;  // moved or gone since the pass began
      }
      if (s.relaxing) {
        --since_check;
        RepairOutcome outcome;
        if (s.repair.Relax(packing, s.mesh, target.vertex, &outcome)) {
          progress_ += outcome.attempt;
          progress_.obtuse_count += outcome.obtuse_change;
          ++progress_.relaxations;
        }
        continue;
      }
      // Its obtuse face now, preferring one where it is the obtuse corner.
      one[0] = target.vertex;
      MeshFace face;
      int corner = -1;
      s.mesh.ForEachFaceAround(packing, one, [&](const MeshFace& f) {
        const int c = ObtuseCorner(f);
        if (c < 0 || (corner >= 0 && face.vertex[corner] == target.vertex)) return;
        face = f;
        corner = c;
      });
      if (corner < 0 || s.Forced(face, corner)) continue;
      --since_check;
      const RepairOutcome outcome =
          s.repair.Repair(packing, s.mesh, face, corner, RepairEffort(progress_.passes), s.rng);
      progress_ += outcome.attempt;
      progress_.obtuse_count += outcome.obtuse_change;
      CountRepair(outcome.kind, &progress_);
      if (outcome.attempt.applied) ++s.pass_repairs;
    }
  } catch (const std::bad_alloc&) {
    return absl::ResourceExhaustedError("out of memory while tuning the mesh");
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("CGAL failed while tuning the mesh: ", e.what()));
  }
}

absl::StatusOr<NonObtuseResult> NonObtuseTuner::RunToStop(Packing& packing,
                                                          const RunControl& control) {
  return RunSlicesToStop<NonObtuseResult>(
      [&](RunControl::Clock::time_point end) { return Run(packing, control, end); });
}

}  // namespace disktune
