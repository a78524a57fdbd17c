// The durable store (issue 12): the record format and its decoder on damaged bytes, the SQLite
// store's start-up checks, and sessions that come back bit for bit after the service is rebuilt
// on the same data folder (the fault tests with SIGKILL are tests/blackbox/run_durability.py).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"
#include "server/service/sqlite_store.h"
#include "server/service/stored_records.h"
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

TEST(DurableSessionTest, InMemoryStoreSaysSo) {
  TestServer server;
  v1::Session created;
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.05), &created).ok());
  EXPECT_EQ(created.storage_state(), v1::STORAGE_STATE_MEMORY);
}

}  // namespace
}  // namespace disktune
