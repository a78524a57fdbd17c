// The durable store (issue 12): the record format and its decoder on damaged bytes, the SQLite
// store's start-up checks, and sessions that come back bit for bit after the service is rebuilt
// on the same data folder (the fault tests with SIGKILL are tests/blackbox/run_durability.py).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/domain/surface_sizing.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"
#include "server/engine/sampling/surface_mps.h"
#include "server/service/session_recovery.h"
#include "server/service/sqlite_store.h"
#include "server/service/stored_records.h"
#include "tests/engine/surface_test_util.h"
#include "tests/service/test_server.h"

namespace disktune {
namespace {

using ::testing::HasSubstr;

// A fresh folder under the system's temporary one, removed at the end.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            (std::string("disktune-store-test-") + info->name() + "-" + std::to_string(::getpid()));
    std::filesystem::remove_all(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::string path() const { return path_.string(); }

 private:
  std::filesystem::path path_;
};

Packing SmallPacking(uint64_t seed) {
  const Domain domain = *Domain::PeriodicSquare(1.0);
  return *SampleMaximalPoissonDisks(domain, *SizingFunction::Uniform(0.1)->BindTo(domain), seed);
}

TEST(StoredRecordsTest, RoundTripAndEveryDamagedByteIsRefused) {
  const Packing packing = SmallPacking(3);
  const std::string bytes = EncodePacking(packing);
  absl::StatusOr<PackingChanges> decoded = DecodePackingChanges(bytes);
  ASSERT_TRUE(decoded.ok()) << decoded.status();
  Packing rebuilt(packing.domain(), packing.sizing());
  ASSERT_TRUE(rebuilt.ApplyChanges(*decoded).ok());
  ASSERT_EQ(rebuilt.size(), packing.size());
  for (int32_t i = 0; i < packing.size(); ++i) EXPECT_EQ(rebuilt.center(i), packing.center(i));
  EXPECT_EQ(PackingDigest(rebuilt), PackingDigest(packing));
  for (size_t at = 0; at < bytes.size(); ++at) {
    std::string damaged = bytes;
    damaged[at] = static_cast<char>(damaged[at] ^ 0x10);
    const absl::StatusOr<PackingChanges> refused = DecodePackingChanges(damaged);
    ASSERT_FALSE(refused.ok()) << "byte " << at;
    EXPECT_EQ(refused.status().code(), absl::StatusCode::kDataLoss);
  }
  for (size_t size = 0; size < bytes.size(); size += 7) {
    EXPECT_FALSE(DecodePackingChanges(bytes.substr(0, size)).ok()) << size;
  }
  EXPECT_THAT(std::string(DecodePackingChanges("DTPC").status().message()), HasSubstr("shorter"));
}

TEST(StoredRecordsTest, DigestFollowsChanges) {
  Packing packing = SmallPacking(4);
  const uint64_t before = PackingDigest(packing);
  packing.StartTrackingChanges();
  packing.Remove(3);
  packing.Move(1, {0.5, 0.25});
  packing.Add({0.125, 0.75});
  const PackingChanges changes = packing.TakeChanges();
  EXPECT_EQ(AdvanceDigest(before, changes), PackingDigest(packing));
  EXPECT_NE(PackingDigest(packing), before);
}

SurfacePacking SmallSurfacePacking(uint64_t seed) {
  const SurfaceMesh mesh = MakeSurface(TorusMesh(1, 0.4, 24, 12));
  return *SampleSurfaceMaximalPoissonDisks(mesh, 0.1, seed);
}

// Surface records (version 2): bit for bit back, every damaged byte and every cut refused, never
// taken for a planar record nor the other way round.
TEST(StoredRecordsTest, SurfaceRoundTripAndEveryDamagedByteIsRefused) {
  for (const uint64_t seed : {1, 2, 3}) {
    const SurfacePacking packing = SmallSurfacePacking(seed);
    ASSERT_GT(packing.centres.size(), 50u);
    const std::string bytes = EncodeSurfacePacking(packing);
    absl::StatusOr<SurfacePacking> decoded = DecodeSurfacePacking(bytes);
    ASSERT_TRUE(decoded.ok()) << decoded.status();
    EXPECT_EQ(decoded->radius, packing.radius);
    EXPECT_EQ(decoded->centres, packing.centres);
    EXPECT_EQ(decoded->triangles, packing.triangles);
    EXPECT_EQ(SurfacePackingDigest(*decoded), SurfacePackingDigest(packing));
    EXPECT_EQ(EncodeSurfacePacking(*decoded), bytes);
    for (size_t at = 0; at < bytes.size(); ++at) {
      std::string damaged = bytes;
      damaged[at] = static_cast<char>(damaged[at] ^ 0x10);
      const absl::StatusOr<SurfacePacking> refused = DecodeSurfacePacking(damaged);
      ASSERT_FALSE(refused.ok()) << "byte " << at;
      EXPECT_EQ(refused.status().code(), absl::StatusCode::kDataLoss);
    }
    for (size_t size = 0; size < bytes.size(); size += 5) {
      EXPECT_FALSE(DecodeSurfacePacking(bytes.substr(0, size)).ok()) << size;
    }
    EXPECT_THAT(std::string(DecodePackingChanges(bytes).status().message()),
                HasSubstr("surface packing record"));
  }
  EXPECT_THAT(std::string(DecodeSurfacePacking(EncodePacking(SmallPacking(3))).status().message()),
              HasSubstr("planar packing record"));
  // A moved centre changes the digest; so does a different triangle.
  SurfacePacking moved = SmallSurfacePacking(1);
  const uint64_t digest = SurfacePackingDigest(moved);
  moved.centres[7].z = std::nextafter(moved.centres[7].z, 1e300);
  EXPECT_NE(SurfacePackingDigest(moved), digest);
}

// A stored surface session comes back verified, with its initial centres (from revision 1's
// record, also when a later revision is served); a damaged record, a digest that does not match
// and a packing that no longer verifies (a centre dropped, re-encoded with its own digest) are
// each kept as damaged, with the reason.
TEST(StoredRecordsTest, SurfaceSessionRecoveryVerifiesAndRefusesDamage) {
  const RawMesh torus = TorusMesh(1, 0.4, 24, 12);
  v1::CreateSessionRequest request = TorusRequest(1, 0.1, "torus", 5);
  v1::SurfaceMesh* proto = request.mutable_session()->mutable_domain()->mutable_surface_mesh();
  for (const Point3& p : torus.vertices) {
    for (const double c : {p.x, p.y, p.z}) proto->add_vertex_coordinates(c);
  }
  for (const MeshTriangle& t : torus.triangles) {
    for (const int32_t i : t) proto->add_triangle_indices(i);
  }
  const SurfacePacking packing = SmallSurfacePacking(5);
  StoredSession stored;
  stored.id = "torus";
  stored.spec = request.session().SerializeAsString();
  stored.initial = {1, EncodeSurfacePacking(packing), SurfacePackingDigest(packing)};
  {
    const RecoveredSession whole = RecoverSession(stored, RunControl());
    ASSERT_TRUE(whole.entry->damage().empty()) << whole.entry->damage();
    ASSERT_NE(whole.entry->surface(), nullptr);
    EXPECT_EQ(whole.entry->surface()->packing.centres, packing.centres);
    EXPECT_EQ(whole.entry->surface()->packing.triangles, packing.triangles);
    EXPECT_TRUE(whole.entry->surface()->stats.stats.conflict_free);
    EXPECT_TRUE(whole.entry->surface()->stats.stats.maximal);
    EXPECT_EQ(whole.revision, 1);
    // The reference state of GetMesh's comparison: the initial record's centres.
    EXPECT_EQ(whole.entry->surface_initial_centres(), packing.centres);
  }
  StoredSession flipped = stored;
  flipped.initial.bytes[40] = static_cast<char>(flipped.initial.bytes[40] ^ 1);
  EXPECT_THAT(RecoverSession(flipped, RunControl()).entry->damage(), HasSubstr("checksum"));
  StoredSession wrong_digest = stored;
  wrong_digest.initial.digest ^= 1;
  EXPECT_THAT(RecoverSession(wrong_digest, RunControl()).entry->damage(), HasSubstr("digest"));
  SurfacePacking holed = packing;
  holed.centres.erase(holed.centres.begin() + 10);
  holed.triangles.erase(holed.triangles.begin() + 10);
  StoredSession not_maximal = stored;
  not_maximal.initial = {1, EncodeSurfacePacking(holed), SurfacePackingDigest(holed)};
  EXPECT_THAT(RecoverSession(not_maximal, RunControl()).entry->damage(),
              HasSubstr("fails verification"));
  SurfacePacking off_mesh = packing;
  off_mesh.triangles[0] = 1 << 30;
  StoredSession bad_triangle = stored;
  bad_triangle.initial = {1, EncodeSurfacePacking(off_mesh), SurfacePackingDigest(off_mesh)};
  EXPECT_FALSE(RecoverSession(bad_triangle, RunControl()).entry->damage().empty());
  // Revisions are whole packings too: the last one is served; a gap is damage.
  const SurfacePacking next = SmallSurfacePacking(6);
  StoredSession revised = stored;
  revised.revisions.push_back({2, EncodeSurfacePacking(next), SurfacePackingDigest(next)});
  {
    const RecoveredSession later = RecoverSession(revised, RunControl());
    ASSERT_TRUE(later.entry->damage().empty()) << later.entry->damage();
    EXPECT_EQ(later.revision, 2);
    EXPECT_EQ(later.entry->revision(), 2);
    EXPECT_EQ(later.entry->surface()->packing.centres, next.centres);
    // The initial centres still come from revision 1's record.
    EXPECT_EQ(later.entry->surface_initial_centres(), packing.centres);
  }
  // A damaged initial record is damage even when a later revision is whole: the reference
  // state would be lost.
  StoredSession revised_flipped = revised;
  revised_flipped.initial.digest ^= 1;
  EXPECT_THAT(RecoverSession(revised_flipped, RunControl()).entry->damage(),
              HasSubstr("its initial points"));
  StoredSession gap = revised;
  gap.revisions[0].revision = 3;
  EXPECT_THAT(RecoverSession(gap, RunControl()).entry->damage(),
              HasSubstr("revision 2 is missing"));
  StoredSession planar_record = stored;
  planar_record.initial = {1, EncodePacking(SmallPacking(3)), 0};
  EXPECT_THAT(RecoverSession(planar_record, RunControl()).entry->damage(),
              HasSubstr("planar packing record"));
}

// Variable surface sizing (version 3 records): the torus with r = 0.08 + 0.04 (z + 0.4).
std::vector<double> TorusRadii(const RawMesh& torus) {
  std::vector<double> radii;
  for (const Point3& p : torus.vertices) radii.push_back(0.08 + 0.04 * (p.z + 0.4));
  return radii;
}

SurfacePacking VariableSurfacePacking(uint64_t seed) {
  const RawMesh torus = TorusMesh(1, 0.4, 24, 12);
  const SurfaceMesh mesh = MakeSurface(torus);
  return *SampleSurfaceMaximalPoissonDisks(*SurfaceSizing::Create(mesh, TorusRadii(torus)), seed);
}

TEST(StoredRecordsTest, VariableSurfaceRoundTripAndEveryDamagedByteIsRefused) {
  for (const uint64_t seed : {1, 2}) {
    const SurfacePacking packing = VariableSurfacePacking(seed);
    ASSERT_GT(packing.centres.size(), 30u);
    const std::string bytes = EncodeSurfacePacking(packing);
    EXPECT_EQ(bytes.size(), 24 + 36 * packing.centres.size() + 4);
    uint32_t version;
    std::memcpy(&version, bytes.data() + 4, 4);
    EXPECT_EQ(version, 3u);
    absl::StatusOr<SurfacePacking> decoded = DecodeSurfacePacking(bytes);
    ASSERT_TRUE(decoded.ok()) << decoded.status();
    EXPECT_EQ(decoded->radius, packing.radius);
    EXPECT_EQ(decoded->centres, packing.centres);
    EXPECT_EQ(decoded->triangles, packing.triangles);
    EXPECT_EQ(decoded->radii, packing.radii);
    EXPECT_EQ(SurfacePackingDigest(*decoded), SurfacePackingDigest(packing));
    EXPECT_EQ(EncodeSurfacePacking(*decoded), bytes);
    for (size_t at = 0; at < bytes.size(); ++at) {
      std::string damaged = bytes;
      damaged[at] = static_cast<char>(damaged[at] ^ 0x10);
      const absl::StatusOr<SurfacePacking> refused = DecodeSurfacePacking(damaged);
      ASSERT_FALSE(refused.ok()) << "byte " << at;
      EXPECT_EQ(refused.status().code(), absl::StatusCode::kDataLoss);
    }
    for (size_t size = 0; size < bytes.size(); size += 7) {
      EXPECT_FALSE(DecodeSurfacePacking(bytes.substr(0, size)).ok()) << size;
    }
    EXPECT_THAT(std::string(DecodePackingChanges(bytes).status().message()),
                HasSubstr("surface packing record (version 3)"));
  }
  // A changed radius changes the digest; a uniform packing's digest and bytes are version 2's.
  SurfacePacking changed = VariableSurfacePacking(1);
  const uint64_t digest = SurfacePackingDigest(changed);
  changed.radii[3] = std::nextafter(changed.radii[3], 1e300);
  EXPECT_NE(SurfacePackingDigest(changed), digest);
  const std::string uniform = EncodeSurfacePacking(SmallSurfacePacking(1));
  uint32_t version;
  std::memcpy(&version, uniform.data() + 4, 4);
  EXPECT_EQ(version, 2u);
}

TEST(StoredRecordsTest, VariableSurfaceSessionRecoversBitForBitAndRefusesOtherRadii) {
  const RawMesh torus = TorusMesh(1, 0.4, 24, 12);
  v1::CreateSessionRequest request = TorusRequest(1, 0.1, "torus", 5);
  v1::SurfaceMesh* proto = request.mutable_session()->mutable_domain()->mutable_surface_mesh();
  for (const Point3& p : torus.vertices) {
    for (const double c : {p.x, p.y, p.z}) proto->add_vertex_coordinates(c);
  }
  for (const MeshTriangle& t : torus.triangles) {
    for (const int32_t i : t) proto->add_triangle_indices(i);
  }
  v1::Session variable_spec = request.session();
  for (const double r : TorusRadii(torus)) {
    variable_spec.mutable_sizing()->mutable_per_vertex()->add_radii(r);
  }
  const SurfacePacking packing = VariableSurfacePacking(5);
  StoredSession stored;
  stored.id = "torus";
  stored.spec = variable_spec.SerializeAsString();
  stored.initial = {1, EncodeSurfacePacking(packing), SurfacePackingDigest(packing)};
  {
    const RecoveredSession whole = RecoverSession(stored, RunControl());
    ASSERT_TRUE(whole.entry->damage().empty()) << whole.entry->damage();
    ASSERT_NE(whole.entry->surface(), nullptr);
    const SurfacePacking& back = whole.entry->surface()->packing;
    EXPECT_EQ(back.centres, packing.centres);
    EXPECT_EQ(back.triangles, packing.triangles);
    EXPECT_EQ(back.radii, packing.radii);
    EXPECT_EQ(back.radius, packing.radius);
    EXPECT_TRUE(whole.entry->surface()->stats.stats.conflict_free);
    EXPECT_TRUE(whole.entry->surface()->stats.stats.maximal);
  }
  // A radius that is not the sizing's at its centre (re-encoded with its own digest): damaged.
  SurfacePacking other = packing;
  other.radii[4] = std::nextafter(other.radii[4], 0.0);
  other.radius = *std::min_element(other.radii.begin(), other.radii.end());
  StoredSession wrong_radius = stored;
  wrong_radius.initial = {1, EncodeSurfacePacking(other), SurfacePackingDigest(other)};
  EXPECT_THAT(RecoverSession(wrong_radius, RunControl()).entry->damage(),
              HasSubstr("centre 4 has radius"));
  // A uniform record under a per_vertex spec, and the other way round: damaged.
  const SurfacePacking uniform = SmallSurfacePacking(5);
  StoredSession mixed = stored;
  mixed.initial = {1, EncodeSurfacePacking(uniform), SurfacePackingDigest(uniform)};
  EXPECT_THAT(RecoverSession(mixed, RunControl()).entry->damage(), HasSubstr("per vertex"));
  StoredSession mixed_back = stored;
  mixed_back.spec = request.session().SerializeAsString();
  EXPECT_THAT(RecoverSession(mixed_back, RunControl()).entry->damage(),
              HasSubstr("a radius per centre"));
}

TEST(SqliteStoreTest, StoresAndReadsBack) {
  const TempDir dir;
  {
    auto store = SqliteStore::Open(dir.path(), FsyncMode::kNormal);
    ASSERT_TRUE(store.ok()) << store.status();
    StoredSession session{"t1", "a", "spec", 0, {1, "initial", 11}, std::nullopt, {}};
    ASSERT_TRUE((*store)->CreateSession(session).ok());
    EXPECT_EQ((*store)->CreateSession(session).code(), absl::StatusCode::kAlreadyExists);
    ASSERT_TRUE((*store)->AppendRevision("t1", "a", {2, "two", 12}).ok());
    ASSERT_TRUE((*store)->AppendRevision("t1", "a", {3, "three", 13}).ok());
    ASSERT_TRUE((*store)->WriteCheckpoint("t1", "a", {2, "whole", 12}).ok());
    ASSERT_TRUE((*store)->SetTunesStarted("t1", "a", 5).ok());
    // Ids are per tenant: another tenant's "a" is another session.
    session.tenant = "t2";
    session.spec = "other spec";
    ASSERT_TRUE((*store)->CreateSession(session).ok());
    session.tenant = "t1";
    session.id = "b";
    ASSERT_TRUE((*store)->CreateSession(session).ok());
    EXPECT_EQ((*store)->DeleteSession("t2", "b").code(), absl::StatusCode::kNotFound);
    ASSERT_TRUE((*store)->DeleteSession("t1", "b").ok());
    EXPECT_EQ((*store)->DeleteSession("t1", "b").code(), absl::StatusCode::kNotFound);
  }
  auto store = SqliteStore::Open(dir.path(), FsyncMode::kAlways);
  ASSERT_TRUE(store.ok()) << store.status();
  std::vector<StoredSession> read;
  ASSERT_TRUE((*store)
                  ->ForEachSession([&](StoredSession s) {
                    read.push_back(std::move(s));
                    return absl::OkStatus();
                  })
                  .ok());
  ASSERT_EQ(read.size(), 2u);
  EXPECT_EQ(read[0].tenant, "t1");
  EXPECT_EQ(read[0].id, "a");
  EXPECT_EQ(read[0].spec, "spec");
  EXPECT_EQ(read[0].tunes_started, 5);
  EXPECT_EQ(read[0].initial.bytes, "initial");
  ASSERT_TRUE(read[0].checkpoint.has_value());
  EXPECT_EQ(read[0].checkpoint->revision, 2);
  ASSERT_EQ(read[0].revisions.size(), 1u);  // revision 2 went with the checkpoint
  EXPECT_EQ(read[0].revisions[0].revision, 3);
  EXPECT_EQ(read[0].revisions[0].digest, 13u);
  // The other tenant's "a" kept its own records.
  EXPECT_EQ(read[1].tenant, "t2");
  EXPECT_EQ(read[1].id, "a");
  EXPECT_EQ(read[1].spec, "other spec");
  EXPECT_EQ(read[1].tunes_started, 0);
  EXPECT_FALSE(read[1].checkpoint.has_value());
  EXPECT_TRUE(read[1].revisions.empty());
  // One process a folder.
  auto second = SqliteStore::Open(dir.path(), FsyncMode::kNormal);
  EXPECT_EQ(second.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(std::string(second.status().message()), HasSubstr("in use by another disktuned"));
}

TEST(SqliteStoreTest, ForeignAndGarbageFilesAreClearErrors) {
  const TempDir dir;
  std::filesystem::create_directories(dir.path());
  {
    std::ofstream out(dir.path() + "/sessions.db", std::ios::binary);
    out << std::string(8192, 'x');
  }
  auto garbage = SqliteStore::Open(dir.path(), FsyncMode::kNormal);
  EXPECT_EQ(garbage.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(garbage.status().message()), HasSubstr("not a SQLite database"));
  const TempDir not_a_folder;
  { std::ofstream out(not_a_folder.path()); }
  auto file = SqliteStore::Open(not_a_folder.path(), FsyncMode::kNormal);
  EXPECT_EQ(file.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(std::string(file.status().message()), HasSubstr("not a folder"));
}

std::unique_ptr<DurableStore> OpenStore(const TempDir& dir) {
  auto store = SqliteStore::Open(dir.path(), FsyncMode::kNormal);
  EXPECT_TRUE(store.ok()) << store.status();
  return store.ok() ? std::unique_ptr<DurableStore>(*std::move(store)) : nullptr;
}

// Sessions tuned up and down (checkpoints included) come back at the same revision with the same
// points, bit for bit, and go on tuning; deleted ones stay deleted.
TEST(DurableSessionTest, RestartRestoresEverySessionBitForBit) {
  const TempDir dir;
  std::vector<v1::CreateSessionRequest> requests = {TorusRequest(1, 0.02, "uniform", 3),
                                                    TorusRequest(1, 0.03, "gone", 4)};
  v1::CreateSessionRequest radial = TorusRequest(1, 0.02, "radial", 5);
  v1::RadialSizing* r = radial.mutable_session()->mutable_sizing()->mutable_radial();
  r->set_center_x(0.5), r->set_center_y(0.5), r->set_r_center(0.015), r->set_slope(0.05);
  r->set_r_min(0.015), r->set_r_max(0.035);
  requests.push_back(radial);
  v1::CreateSessionRequest conforming =
      WktRequest("POLYGON ((0 0, 1 0, 1 1, 0.5 0.4, 0 1, 0 0))", 0.02);
  conforming.set_session_id("conforming");
  conforming.mutable_session()->set_boundary_conforming(true);
  requests.push_back(conforming);

  std::map<std::string, std::pair<int64_t, std::vector<double>>> before;
  {
    TestServer server(TestServer::DefaultOptions(), 0, OpenStore(dir));
    for (const auto& request : requests) {
      v1::Session created;
      ASSERT_TRUE(server.Create(request, &created).ok());
      EXPECT_EQ(created.storage_state(), v1::STORAGE_STATE_STORED);
      // Up, down and up again: the logs outgrow the packing, so checkpoints are written.
      for (const double target : {0.7, 0.4, 0.75}) {
        std::vector<v1::TuneProgress> messages;
        ASSERT_TRUE(server.Tune(TuneRequestFor(created.name(), target), &messages).ok());
      }
      int64_t revision = 0;
      before[created.name()] = {0, PointsOf(server, created.name(), &revision)};
      before[created.name()].first = revision;
    }
    ASSERT_TRUE(server.Delete("sessions/gone").ok());
    before.erase("sessions/gone");
  }
  TestServer server(TestServer::DefaultOptions(), 0, OpenStore(dir));
  std::ostringstream log;
  ASSERT_TRUE(server.mutable_service().RestoreSessions(log).ok());
  EXPECT_THAT(log.str(), HasSubstr("3 restored"));
  for (const auto& [name, state] : before) {
    v1::Session got;
    ASSERT_TRUE(server.Get(name, &got).ok()) << name;
    EXPECT_EQ(got.storage_state(), v1::STORAGE_STATE_STORED);
    EXPECT_EQ(got.revision(), state.first) << name;
    EXPECT_TRUE(got.stats().conflict_free() && got.stats().maximal()) << name;
    int64_t revision = 0;
    const std::vector<double> xyr = PointsOf(server, name, &revision);
    EXPECT_EQ(revision, state.first);
    ASSERT_EQ(xyr.size(), state.second.size()) << name;
    EXPECT_EQ(std::memcmp(xyr.data(), state.second.data(), xyr.size() * sizeof(double)), 0)
        << name << ": the points differ after the restart";
    std::vector<v1::TuneProgress> messages;
    ASSERT_TRUE(server.Tune(TuneRequestFor(name, 0.6), &messages).ok()) << name;
    EXPECT_GT(messages.back().revision(), state.first);
  }
  v1::Session gone;
  EXPECT_EQ(server.Get("sessions/gone", &gone).error_code(), grpc::StatusCode::NOT_FOUND);
}

// The journal of a surface session on the SQLite store: created at revision 1, a later revision
// stored whole; read back, the last one is served, verified.
TEST(SqliteStoreTest, SurfaceJournalStoresWholePackings) {
  const TempDir dir;
  const RawMesh torus = TorusMesh(1, 0.4, 24, 12);
  v1::CreateSessionRequest request = TorusRequest(1, 0.1, "torus", 5);
  v1::SurfaceMesh* proto = request.mutable_session()->mutable_domain()->mutable_surface_mesh();
  for (const Point3& p : torus.vertices) {
    for (const double c : {p.x, p.y, p.z}) proto->add_vertex_coordinates(c);
  }
  for (const MeshTriangle& t : torus.triangles) {
    for (const int32_t i : t) proto->add_triangle_indices(i);
  }
  const SurfacePacking first = SmallSurfacePacking(5), second = SmallSurfacePacking(7);
  {
    std::unique_ptr<DurableStore> store = OpenStore(dir);
    ASSERT_NE(store, nullptr);
    SessionJournal journal;
    ASSERT_TRUE(
        journal.CreateSurface(*store, "", "torus", request.session().SerializeAsString(), first)
            .ok());
    EXPECT_EQ(journal.digest(), SurfacePackingDigest(first));
    ASSERT_TRUE(journal.CommitSurface(*store, "", "torus", second, 2).ok());
    EXPECT_EQ(journal.digest(), SurfacePackingDigest(second));
  }
  std::unique_ptr<DurableStore> store = OpenStore(dir);
  absl::StatusOr<StoredSession> stored = store->LoadSession("", "torus");
  ASSERT_TRUE(stored.ok()) << stored.status();
  const RecoveredSession recovered = RecoverSession(*stored, RunControl());
  ASSERT_TRUE(recovered.entry->damage().empty()) << recovered.entry->damage();
  EXPECT_EQ(recovered.revision, 2);
  EXPECT_EQ(recovered.entry->surface()->packing.centres, second.centres);
  EXPECT_EQ(recovered.entry->surface()->packing.triangles, second.triangles);
}

// Surface sessions (issue 13) are STORED and come back after a restart verified, with the same
// centres bit for bit; one deleted stays deleted.
// A surface session tuned (non-obtuse, then denser) comes back at its last revision, centres bit
// for bit, each revision having been stored whole before it was served.
TEST(DurableSessionTest, TunedSurfaceSessionsComeBackAtTheirLastRevision) {
  const TempDir dir;
  const RawMesh sphere = IcosphereMesh(1, 3);
  v1::CreateSessionRequest request = TorusRequest(1, 0.08, "tuned", 4);
  v1::SurfaceMesh* proto = request.mutable_session()->mutable_domain()->mutable_surface_mesh();
  for (const Point3& p : sphere.vertices) {
    for (const double c : {p.x, p.y, p.z}) proto->add_vertex_coordinates(c);
  }
  for (const MeshTriangle& t : sphere.triangles) {
    for (const int32_t i : t) proto->add_triangle_indices(i);
  }
  const auto points = [](TestServer& server) {
    std::vector<v1::PointsChunk> chunks;
    EXPECT_TRUE(server.Points("sessions/tuned", &chunks).ok());
    std::vector<double> xyzr;
    for (const v1::PointsChunk& chunk : chunks) {
      for (int i = 0; i < chunk.z_size(); ++i) {
        xyzr.insert(xyzr.end(),
                    {chunk.xyr(3 * i), chunk.xyr(3 * i + 1), chunk.z(i), chunk.xyr(3 * i + 2)});
      }
    }
    return xyzr;
  };
  v1::PackingStats tuned;
  std::vector<double> tuned_points;
  {
    TestServer server(TestServer::DefaultOptions(), 0, OpenStore(dir));
    v1::Session created;
    ASSERT_TRUE(server.Create(request, &created).ok());
    v1::TuneRequest tune;
    tune.set_name("sessions/tuned");
    tune.set_objective(v1::TUNE_OBJECTIVE_NON_OBTUSE);
    std::vector<v1::TuneProgress> messages;
    ASSERT_TRUE(server.Tune(tune, &messages).ok());
    messages.clear();
    ASSERT_TRUE(server.Tune(TuneRequestFor("sessions/tuned", 0.6), &messages).ok());
    ASSERT_TRUE(server.Stats("sessions/tuned", &tuned).ok());
    EXPECT_GT(tuned.revision(), 2);
    tuned_points = points(server);
  }
  TestServer server(TestServer::DefaultOptions(), 0, OpenStore(dir));
  std::ostringstream log;
  ASSERT_TRUE(server.mutable_service().RestoreSessions(log).ok());
  EXPECT_THAT(log.str(), HasSubstr("1 restored"));
  v1::PackingStats stats;
  ASSERT_TRUE(server.Stats("sessions/tuned", &stats).ok());
  EXPECT_EQ(stats.revision(), tuned.revision());
  EXPECT_EQ(stats.disk_count(), tuned.disk_count());
  EXPECT_TRUE(stats.conflict_free() && stats.maximal());
  const std::vector<double> xyzr = points(server);
  ASSERT_EQ(xyzr.size(), tuned_points.size());
  EXPECT_EQ(std::memcmp(xyzr.data(), tuned_points.data(), xyzr.size() * sizeof(double)), 0)
      << "the centres differ after the restart";
}

// A variable surface session (per-vertex radii) comes back after a restart with its centres and
// radii bit for bit, verified; then it tunes (the sizing read back from the stored spec).
TEST(DurableSessionTest, VariableSurfaceSessionsComeBackBitForBit) {
  const TempDir dir;
  const RawMesh torus = TorusMesh(1, 0.4, 24, 12);
  v1::CreateSessionRequest request = TorusRequest(1, 0.1, "variable", 6);
  v1::SurfaceMesh* proto = request.mutable_session()->mutable_domain()->mutable_surface_mesh();
  for (const Point3& p : torus.vertices) {
    for (const double c : {p.x, p.y, p.z}) proto->add_vertex_coordinates(c);
  }
  for (const MeshTriangle& t : torus.triangles) {
    for (const int32_t i : t) proto->add_triangle_indices(i);
  }
  for (const double r : TorusRadii(torus)) {
    request.mutable_session()->mutable_sizing()->mutable_per_vertex()->add_radii(r);
  }
  const auto points = [](TestServer& server) {
    std::vector<v1::PointsChunk> chunks;
    EXPECT_TRUE(server.Points("sessions/variable", &chunks).ok());
    std::vector<double> xyzr;
    for (const v1::PointsChunk& chunk : chunks) {
      for (int i = 0; i < chunk.z_size(); ++i) {
        xyzr.insert(xyzr.end(),
                    {chunk.xyr(3 * i), chunk.xyr(3 * i + 1), chunk.z(i), chunk.xyr(3 * i + 2)});
      }
    }
    return xyzr;
  };
  v1::Session created;
  std::vector<double> before;
  {
    TestServer server(TestServer::DefaultOptions(), 0, OpenStore(dir));
    ASSERT_TRUE(server.Create(request, &created).ok());
    EXPECT_EQ(created.storage_state(), v1::STORAGE_STATE_STORED);
    before = points(server);
  }
  TestServer server(TestServer::DefaultOptions(), 0, OpenStore(dir));
  std::ostringstream log;
  ASSERT_TRUE(server.mutable_service().RestoreSessions(log).ok());
  EXPECT_THAT(log.str(), HasSubstr("1 restored"));
  v1::PackingStats stats;
  ASSERT_TRUE(server.Stats("sessions/variable", &stats).ok());
  EXPECT_EQ(stats.disk_count(), created.stats().disk_count());
  EXPECT_EQ(stats.density(), created.stats().density());
  EXPECT_TRUE(stats.conflict_free() && stats.maximal());
  const std::vector<double> after = points(server);
  ASSERT_EQ(after.size(), before.size());
  EXPECT_EQ(std::memcmp(after.data(), before.data(), after.size() * sizeof(double)), 0)
      << "the centres or radii differ after the restart";
  std::set<double> radii;
  for (size_t k = 3; k < after.size(); k += 4) radii.insert(after[k]);
  EXPECT_GT(radii.size(), after.size() / 8);
  // The restored session tunes with its sizing, read back from the stored spec.
  std::vector<v1::TuneProgress> messages;
  ASSERT_TRUE(server.Tune(TuneRequestFor("sessions/variable", 0.6), &messages).ok());
  v1::PackingStats tuned;
  ASSERT_TRUE(server.Stats("sessions/variable", &tuned).ok());
  EXPECT_GT(tuned.revision(), 1);
  EXPECT_TRUE(tuned.conflict_free() && tuned.maximal());
  EXPECT_GT(tuned.density(), stats.density());
}

TEST(DurableSessionTest, SurfaceSessionsComeBackBitForBit) {
  const TempDir dir;
  const auto surface_request = [](const RawMesh& mesh, double radius, const std::string& id,
                                  uint64_t seed) {
    v1::CreateSessionRequest request = TorusRequest(1, radius, id, seed);
    v1::SurfaceMesh* proto = request.mutable_session()->mutable_domain()->mutable_surface_mesh();
    for (const Point3& p : mesh.vertices) {
      for (const double c : {p.x, p.y, p.z}) proto->add_vertex_coordinates(c);
    }
    for (const MeshTriangle& t : mesh.triangles) {
      for (const int32_t i : t) proto->add_triangle_indices(i);
    }
    return request;
  };
  const auto points = [](TestServer& server, const std::string& name) {
    std::vector<v1::PointsChunk> chunks;
    EXPECT_TRUE(server.Points(name, &chunks).ok());
    std::vector<double> xyzr;
    for (const v1::PointsChunk& chunk : chunks) {
      EXPECT_EQ(3 * chunk.z_size(), chunk.xyr_size());
      for (int i = 0; i < chunk.z_size(); ++i) {
        xyzr.insert(xyzr.end(),
                    {chunk.xyr(3 * i), chunk.xyr(3 * i + 1), chunk.z(i), chunk.xyr(3 * i + 2)});
      }
    }
    return xyzr;
  };
  std::map<std::string, std::pair<v1::PackingStats, std::vector<double>>> before;
  {
    TestServer server(TestServer::DefaultOptions(), 0, OpenStore(dir));
    for (const uint64_t seed : {1, 2}) {
      for (const auto& [id, mesh, r] : {std::tuple{"torus", TorusMesh(1, 0.4, 24, 12), 0.05},
                                        std::tuple{"sphere", IcosphereMesh(1, 3), 0.1},
                                        std::tuple{"patch", SquarePatchMesh(1, 3), 0.05}}) {
        const std::string name = absl::StrCat(id, "-", seed);
        v1::Session created;
        ASSERT_TRUE(server.Create(surface_request(mesh, r, name, seed), &created).ok()) << name;
        EXPECT_EQ(created.storage_state(), v1::STORAGE_STATE_STORED);
        v1::Session got;
        ASSERT_TRUE(server.Get(created.name(), &got).ok());
        EXPECT_EQ(got.storage_state(), v1::STORAGE_STATE_STORED);
        before[created.name()] = {created.stats(), points(server, created.name())};
      }
    }
    ASSERT_TRUE(server.Delete("sessions/patch-2").ok());
    before.erase("sessions/patch-2");
  }
  TestServer server(TestServer::DefaultOptions(), 0, OpenStore(dir));
  std::ostringstream log;
  ASSERT_TRUE(server.mutable_service().RestoreSessions(log).ok());
  EXPECT_THAT(log.str(), HasSubstr("5 restored"));
  EXPECT_THAT(log.str(), HasSubstr("disks on a surface"));
  for (const auto& [name, state] : before) {
    SCOPED_TRACE(name);
    v1::Session got;
    ASSERT_TRUE(server.Get(name, &got).ok());
    EXPECT_EQ(got.storage_state(), v1::STORAGE_STATE_STORED);
    EXPECT_TRUE(got.domain().has_surface_mesh());
    EXPECT_TRUE(got.stats().conflict_free() && got.stats().maximal());
    EXPECT_EQ(got.stats().disk_count(), state.first.disk_count());
    EXPECT_EQ(got.stats().min_distance_ratio(), state.first.min_distance_ratio());
    EXPECT_EQ(got.stats().max_gap_ratio(), state.first.max_gap_ratio());
    const std::vector<double> xyzr = points(server, name);
    ASSERT_EQ(xyzr.size(), state.second.size());
    EXPECT_EQ(std::memcmp(xyzr.data(), state.second.data(), xyzr.size() * sizeof(double)), 0)
        << "the centres differ after the restart";
    std::vector<v1::MeshChunk> chunks;
    if (name.find("sphere") != std::string::npos) {
      EXPECT_TRUE(server.Mesh(name, &chunks).ok());
    }
  }
  v1::Session gone;
  EXPECT_EQ(server.Get("sessions/patch-2", &gone).error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST(DurableSessionTest, InMemoryStoreSaysSo) {
  TestServer server;
  v1::Session created;
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.05), &created).ok());
  EXPECT_EQ(created.storage_state(), v1::STORAGE_STATE_MEMORY);
}

}  // namespace
}  // namespace disktune
