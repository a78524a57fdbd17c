// The shared PostgreSQL store (issue 15) against a real server that the test starts in a temporary
// folder (initdb, pg_ctl, a free loopback port; as `nobody` when run as root, since initdb refuses
// root): the contract both stores keep (run over SQLite and PostgreSQL alike), the lease between
// two store objects standing for two replicas (exclusive, taken over after expiry, stale writes
// fenced), and two services on one database handing a session over bit for bit.
#include "server/service/pg_store.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"
#include "server/service/session_journal.h"
#include "server/service/sqlite_store.h"
#include "server/service/stored_records.h"
#include "tests/engine/surface_test_util.h"
#include "tests/service/test_server.h"

namespace disktune {
namespace {

using ::testing::HasSubstr;

constexpr const char* kPgBin = "/usr/lib/postgresql/15/bin";

int FreeLoopbackPort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t size = sizeof(address);
  int port = 0;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &size) == 0) {
    port = ntohs(address.sin_port);
  }
  ::close(fd);
  return port;
}

int Run(const std::string& command) { return std::system(command.c_str()); }

// One PostgreSQL server for the whole binary, in a temporary folder, stopped (immediately) and
// removed at the end. Each test takes a database of its own (NewDatabase).
class TestPostgres {
 public:
  // Started by the first test that asks for it.
  static TestPostgres& Get() {
    if (instance_ == nullptr) instance_ = new TestPostgres();
    return *instance_;
  }
  // At the end of the binary's tests: stopped if it was started.
  static void StopIfStarted() {
    if (instance_ != nullptr) instance_->Stop();
  }
  // Empty when PostgreSQL could not be started here: why.
  const std::string& skip_reason() const { return skip_reason_; }

  // A fresh database's URL.
  std::string NewDatabase() {
    const std::string name = "test" + std::to_string(++databases_);
    const std::string sql = "CREATE DATABASE " + name;
    if (Run(Psql("postgres", sql)) != 0) ADD_FAILURE() << "could not create database " << name;
    return Url(name);
  }
  std::string Url(const std::string& database) const {
    return "postgresql://disktune@127.0.0.1:" + std::to_string(port_) + "/" + database;
  }
  // Runs SQL in `database` (from a URL's last part).
  int Sql(const std::string& url, const std::string& sql) const {
    return Run(Psql(url.substr(url.rfind('/') + 1), sql));
  }

  void Stop() {
    if (started_) {
      Run(as_ + kPgBin + "/pg_ctl -D " + dir_ + "/data -m immediate stop >/dev/null 2>&1");
    }
    started_ = false;
    if (!dir_.empty() && !failed_) std::filesystem::remove_all(dir_);
  }

 private:
  TestPostgres() {
    if (!std::filesystem::exists(std::string(kPgBin) + "/initdb")) {
      skip_reason_ = "PostgreSQL 15 is not installed (deploy/install-deps.sh)";
      return;
    }
    char pattern[] = "/tmp/disktune-pg-XXXXXX";
    if (::mkdtemp(pattern) == nullptr) {
      skip_reason_ = "no temporary folder";
      return;
    }
    dir_ = pattern;
    // initdb refuses to run as root: the server then runs as nobody, in a folder it owns.
    if (::geteuid() == 0) {
      if (!std::filesystem::exists("/usr/sbin/runuser") &&
          !std::filesystem::exists("/sbin/runuser")) {
        skip_reason_ = "running as root without runuser, and initdb refuses root";
        return;
      }
      as_ = "runuser -u nobody -- ";
      Run("chown nobody " + dir_);
    }
    port_ = FreeLoopbackPort();
    const std::string quiet = " >>" + dir_ + "/setup.log 2>&1";
    if (Run(as_ + kPgBin + "/initdb -D " + dir_ + "/data -U disktune --auth=trust -E UTF8 " +
            "--no-sync" + quiet) != 0 ||
        Run(as_ + kPgBin + "/pg_ctl -D " + dir_ + "/data -l " + dir_ + "/server.log -w -o \"-p " +
            std::to_string(port_) + " -k " + dir_ +
            " -c listen_addresses=127.0.0.1 -c fsync=off\" start" + quiet) != 0) {
      skip_reason_.clear();
      ADD_FAILURE() << "PostgreSQL did not start; see " << dir_ << "/setup.log";
      failed_ = true;
      return;
    }
    started_ = true;
  }
  std::string Psql(const std::string& database, const std::string& sql) const {
    return "psql -q -v ON_ERROR_STOP=1 \"" + Url(database) + "\" -c \"" + sql + "\" >/dev/null";
  }

  static inline TestPostgres* instance_ = nullptr;
  std::string dir_;
  std::string as_;
  std::string skip_reason_;
  int port_ = 0;
  int databases_ = 0;
  bool started_ = false;
  bool failed_ = false;
};

class PostgresEnvironment : public ::testing::Environment {
 public:
  void TearDown() override { TestPostgres::StopIfStarted(); }
};
// Registered before main runs (gtest takes ownership).
[[maybe_unused]] const auto* const kEnvironment =
    ::testing::AddGlobalTestEnvironment(new PostgresEnvironment);

#define SKIP_WITHOUT_POSTGRES()                        \
  if (!TestPostgres::Get().skip_reason().empty()) {    \
    GTEST_SKIP() << TestPostgres::Get().skip_reason(); \
  }

std::unique_ptr<PgStore> OpenPg(const std::string& url, double lease_seconds = 10,
                                const std::string& owner = "") {
  auto store = PgStore::Open({url, lease_seconds, owner});
  EXPECT_TRUE(store.ok()) << store.status();
  return store.ok() ? *std::move(store) : nullptr;
}

// ---- The contract both stores keep ----

class StoreContractTest : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    if (GetParam() == "postgresql") {
      SKIP_WITHOUT_POSTGRES();
      url_ = TestPostgres::Get().NewDatabase();
    } else {
      dir_ = "disktune-contract-" + std::to_string(::getpid()) + "-" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name();
      std::replace(dir_.begin(), dir_.end(), '/', '-');
      dir_ = (std::filesystem::temp_directory_path() / dir_).string();
      std::filesystem::remove_all(dir_);
    }
  }
  void TearDown() override {
    if (!dir_.empty()) std::filesystem::remove_all(dir_);
  }
  // A store object on the same data each call (the previous one must be gone for SQLite).
  std::unique_ptr<DurableStore> Open() {
    if (GetParam() == "postgresql") return OpenPg(url_);
    auto store = SqliteStore::Open(dir_, FsyncMode::kNormal);
    EXPECT_TRUE(store.ok()) << store.status();
    return store.ok() ? std::unique_ptr<DurableStore>(*std::move(store)) : nullptr;
  }

  std::string url_;
  std::string dir_;
};

TEST_P(StoreContractTest, StoresAndReadsBackPerTenant) {
  const std::string binary("\0\x01\xff\x7f spec", 9);  // bytes, not text
  {
    std::unique_ptr<DurableStore> store = Open();
    ASSERT_NE(store, nullptr);
    StoredSession session{"t1", "a", binary, 0, {1, "initial", 11}, std::nullopt, {}};
    ASSERT_TRUE(store->CreateSession(session).ok());
    EXPECT_EQ(store->CreateSession(session).code(), absl::StatusCode::kAlreadyExists);
    const absl::StatusOr<int64_t> lease = store->AcquireLease("t1", "a");
    ASSERT_TRUE(lease.ok()) << lease.status();
    ASSERT_TRUE(store->AppendRevision("t1", "a", {2, "two", 12, *lease}).ok());
    ASSERT_TRUE(store->AppendRevision("t1", "a", {3, "three", 13, *lease}).ok());
    ASSERT_TRUE(store->WriteCheckpoint("t1", "a", {2, "whole", 12, *lease}).ok());
    ASSERT_TRUE(store->SetTunesStarted("t1", "a", 5).ok());
    // Ids are per tenant: another tenant's "a" is another session.
    session.tenant = "t2";
    session.spec = "other spec";
    ASSERT_TRUE(store->CreateSession(session).ok());
    session.tenant = "t1";
    session.id = "b";
    ASSERT_TRUE(store->CreateSession(session).ok());
    EXPECT_EQ(store->DeleteSession("t2", "b").code(), absl::StatusCode::kNotFound);
    ASSERT_TRUE(store->DeleteSession("t1", "b").ok());
    EXPECT_EQ(store->DeleteSession("t1", "b").code(), absl::StatusCode::kNotFound);
    EXPECT_EQ(store->LoadSession("t1", "b").status().code(), absl::StatusCode::kNotFound);
  }
  std::unique_ptr<DurableStore> store = Open();
  ASSERT_NE(store, nullptr);
  std::vector<StoredSession> read;
  ASSERT_TRUE(store
                  ->ForEachSession([&](StoredSession s) {
                    read.push_back(std::move(s));
                    return absl::OkStatus();
                  })
                  .ok());
  ASSERT_EQ(read.size(), 2u);
  const absl::StatusOr<StoredSession> loaded = store->LoadSession("t1", "a");
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  for (const StoredSession& a : {read[0], *loaded}) {
    EXPECT_EQ(a.tenant, "t1");
    EXPECT_EQ(a.id, "a");
    EXPECT_EQ(a.spec, binary);
    EXPECT_EQ(a.tunes_started, 5);
    EXPECT_EQ(a.initial.revision, 1);
    EXPECT_EQ(a.initial.bytes, "initial");
    EXPECT_EQ(a.initial.digest, 11u);
    ASSERT_TRUE(a.checkpoint.has_value());
    EXPECT_EQ(a.checkpoint->revision, 2);
    EXPECT_EQ(a.checkpoint->bytes, "whole");
    ASSERT_EQ(a.revisions.size(), 1u);  // revision 2 went with the checkpoint
    EXPECT_EQ(a.revisions[0].revision, 3);
    EXPECT_EQ(a.revisions[0].bytes, "three");
    EXPECT_EQ(a.revisions[0].digest, 13u);
  }
  EXPECT_EQ(read[1].tenant, "t2");
  EXPECT_EQ(read[1].spec, "other spec");
  EXPECT_EQ(read[1].tunes_started, 0);
  EXPECT_FALSE(read[1].checkpoint.has_value());
  EXPECT_TRUE(read[1].revisions.empty());
}

TEST_P(StoreContractTest, AWriteThatFailsChangesNothing) {
  std::unique_ptr<DurableStore> store = Open();
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(
      store->CreateSession({"", "a", "spec", 0, {1, "initial", 11}, std::nullopt, {}}).ok());
  const absl::StatusOr<int64_t> lease = store->AcquireLease("", "a");
  ASSERT_TRUE(lease.ok()) << lease.status();
  ASSERT_TRUE(store->AppendRevision("", "a", {2, "two", 12, *lease}).ok());
  // The same revision twice: refused, and the first stays.
  EXPECT_FALSE(store->AppendRevision("", "a", {2, "again", 99, *lease}).ok());
  const absl::StatusOr<StoredSession> loaded = store->LoadSession("", "a");
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  ASSERT_EQ(loaded->revisions.size(), 1u);
  EXPECT_EQ(loaded->revisions[0].bytes, "two");
  // And the store goes on.
  EXPECT_TRUE(store->AppendRevision("", "a", {3, "three", 13, *lease}).ok());
}

TEST_P(StoreContractTest, ARevisionMustFollowTheLastStored) {
  std::unique_ptr<DurableStore> store = Open();
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(
      store->CreateSession({"", "a", "spec", 0, {1, "initial", 11}, std::nullopt, {}}).ok());
  const absl::StatusOr<int64_t> lease = store->AcquireLease("", "a");
  ASSERT_TRUE(lease.ok()) << lease.status();
  // A gap after the initial state, then after a change log, then after a checkpoint.
  EXPECT_EQ(store->AppendRevision("", "a", {3, "three", 13, *lease}).code(),
            absl::StatusCode::kFailedPrecondition);
  ASSERT_TRUE(store->AppendRevision("", "a", {2, "two", 12, *lease}).ok());
  const absl::Status gap = store->AppendRevision("", "a", {4, "four", 14, *lease});
  EXPECT_EQ(gap.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(gap.message()), HasSubstr("does not follow the last one stored, 2"));
  ASSERT_TRUE(store->WriteCheckpoint("", "a", {2, "whole", 12, *lease}).ok());
  EXPECT_EQ(store->AppendRevision("", "a", {2, "again", 99, *lease}).code(),
            absl::StatusCode::kFailedPrecondition);
  ASSERT_TRUE(store->AppendRevision("", "a", {3, "three", 13, *lease}).ok());
  // Nothing refused was written.
  const absl::StatusOr<StoredSession> loaded = store->LoadSession("", "a");
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  ASSERT_EQ(loaded->revisions.size(), 1u);
  EXPECT_EQ(loaded->revisions[0].revision, 3);
  EXPECT_EQ(loaded->revisions[0].bytes, "three");
  ASSERT_TRUE(loaded->checkpoint.has_value());
  EXPECT_EQ(loaded->checkpoint->bytes, "whole");
}

INSTANTIATE_TEST_SUITE_P(BothStores, StoreContractTest, ::testing::Values("sqlite", "postgresql"),
                         [](const auto& info) { return info.param; });

// ---- PostgreSQL: errors, leases, fencing ----

TEST(PgStoreTest, UnreachableAndReadOnlyDatabasesAreUnavailable) {
  SKIP_WITHOUT_POSTGRES();
  const std::string closed =
      "postgresql://disktune@127.0.0.1:" + std::to_string(FreeLoopbackPort()) + "/postgres";
  const auto unreachable = PgStore::Open({closed, 10, ""});
  EXPECT_EQ(unreachable.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(std::string(unreachable.status().message()), HasSubstr("cannot be reached"));

  const std::string url = TestPostgres::Get().NewDatabase();
  std::unique_ptr<PgStore> store = OpenPg(url);
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(
      store->CreateSession({"", "a", "spec", 0, {1, "initial", 11}, std::nullopt, {}}).ok());
  const std::string name = url.substr(url.rfind('/') + 1);
  ASSERT_EQ(TestPostgres::Get().Sql(
                url, "ALTER DATABASE " + name + " SET default_transaction_read_only = on"),
            0);
  // New connections are read-only: a replica cannot start on it.
  const auto read_only = PgStore::Open({url, 10, ""});
  EXPECT_EQ(read_only.status().code(), absl::StatusCode::kUnavailable) << read_only.status();
  EXPECT_THAT(std::string(read_only.status().message()), HasSubstr("cannot be written"));
}

// Two store objects on one fresh database, standing for two replicas.
struct TwoReplicas {
  explicit TwoReplicas(double lease_seconds)
      : url(TestPostgres::Get().NewDatabase()),
        a(OpenPg(url, lease_seconds, "replica-a")),
        b(OpenPg(url, lease_seconds, "replica-b")) {}
  bool ok() const { return a != nullptr && b != nullptr; }
  const std::string url;
  const std::unique_ptr<PgStore> a;
  const std::unique_ptr<PgStore> b;
};

TEST(PgStoreTest, SecondReplicaCannotWriteWhileTheFirstHoldsTheLease) {
  SKIP_WITHOUT_POSTGRES();
  const TwoReplicas replicas(10);
  ASSERT_TRUE(replicas.ok());
  const std::unique_ptr<PgStore>& a = replicas.a;
  const std::unique_ptr<PgStore>& b = replicas.b;
  ASSERT_TRUE(a->CreateSession({"", "s", "spec", 0, {1, "initial", 11}, std::nullopt, {}}).ok());
  const absl::StatusOr<int64_t> held = a->AcquireLease("", "s");
  ASSERT_TRUE(held.ok()) << held.status();
  EXPECT_EQ(*a->AcquireLease("", "s"), *held);  // renewing keeps the epoch

  const absl::StatusOr<int64_t> refused = b->AcquireLease("", "s");
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(std::string(refused.status().message()), HasSubstr("replica-a"));
  // Whatever epoch it claims, b writes nothing.
  for (const int64_t epoch : {int64_t{0}, *held, *held + 1}) {
    EXPECT_EQ(b->AppendRevision("", "s", {2, "b's", 12, epoch}).code(), absl::StatusCode::kAborted);
  }
  EXPECT_EQ(b->SetTunesStarted("", "s", 7).code(), absl::StatusCode::kAborted);
  EXPECT_EQ(b->DeleteSession("", "s").code(), absl::StatusCode::kAborted);
  ASSERT_TRUE(a->AppendRevision("", "s", {2, "a's", 12, *held}).ok());
  const absl::StatusOr<StoredSession> stored = b->LoadSession("", "s");  // reads are free
  ASSERT_TRUE(stored.ok()) << stored.status();
  ASSERT_EQ(stored->revisions.size(), 1u);
  EXPECT_EQ(stored->revisions[0].bytes, "a's");
  EXPECT_EQ(stored->tunes_started, 0);
  EXPECT_EQ(b->AcquireLease("", "missing").status().code(), absl::StatusCode::kNotFound);
}

TEST(PgStoreTest, LeaseIsTakenOverAfterExpiryAndTheStaleWriteIsFenced) {
  SKIP_WITHOUT_POSTGRES();
  const TwoReplicas replicas(0.5);
  ASSERT_TRUE(replicas.ok());
  const std::unique_ptr<PgStore>& a = replicas.a;
  const std::unique_ptr<PgStore>& b = replicas.b;
  ASSERT_TRUE(a->CreateSession({"t", "s", "spec", 0, {1, "initial", 11}, std::nullopt, {}}).ok());
  const int64_t first = *a->AcquireLease("t", "s");
  ASSERT_TRUE(a->AppendRevision("t", "s", {2, "a2", 12, first}).ok());

  // Unrenewed past its expiry (a replica that stalled, or died): b takes it, in a new epoch.
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  const absl::StatusOr<int64_t> second = b->AcquireLease("t", "s");
  ASSERT_TRUE(second.ok()) << second.status();
  EXPECT_NE(*second, first);
  // a's write from before the take-over is refused in its own transaction: nothing stored.
  const absl::Status stale = a->AppendRevision("t", "s", {3, "a3", 13, first});
  EXPECT_EQ(stale.code(), absl::StatusCode::kAborted);
  EXPECT_THAT(std::string(stale.message()), HasSubstr("no longer holds the lease"));
  EXPECT_EQ(a->WriteCheckpoint("t", "s", {2, "a-whole", 12, first}).code(),
            absl::StatusCode::kAborted);
  EXPECT_EQ(a->AcquireLease("t", "s").status().code(), absl::StatusCode::kUnavailable);
  ASSERT_TRUE(b->AppendRevision("t", "s", {3, "b3", 13, *second}).ok());
  const absl::StatusOr<StoredSession> stored = a->LoadSession("t", "s");
  ASSERT_TRUE(stored.ok()) << stored.status();
  ASSERT_EQ(stored->revisions.size(), 2u);
  EXPECT_EQ(stored->revisions[0].bytes, "a2");  // the last revision a committed stays
  EXPECT_EQ(stored->revisions[1].bytes, "b3");
  EXPECT_FALSE(stored->checkpoint.has_value());

  // Expired with nobody taking it: the holder renews in the same epoch (nothing changed hands).
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  EXPECT_EQ(*b->AcquireLease("t", "s"), *second);
  // A replica that stops lets go: the other takes the session at once, in a new epoch.
  ASSERT_TRUE(b->ReleaseLeases().ok());
  const absl::StatusOr<int64_t> third = a->AcquireLease("t", "s");
  ASSERT_TRUE(third.ok()) << third.status();
  EXPECT_NE(*third, *second);
  EXPECT_EQ(b->AppendRevision("t", "s", {4, "b4", 14, *second}).code(), absl::StatusCode::kAborted);
  ASSERT_TRUE(a->DeleteSession("t", "s").ok());
  EXPECT_EQ(b->AcquireLease("t", "s").status().code(), absl::StatusCode::kNotFound);
}

// The journal of a replica whose lease was taken over (it stalled past the expiry) stops: its
// next slice is refused and undone, so the packing it serves stays the last one it stored.
TEST(PgStoreTest, AJournalWhoseLeaseWasTakenOverStopsAndUndoesItsSlice) {
  SKIP_WITHOUT_POSTGRES();
  const TwoReplicas replicas(0.5);
  ASSERT_TRUE(replicas.ok());
  const std::unique_ptr<PgStore>& a = replicas.a;
  const std::unique_ptr<PgStore>& b = replicas.b;
  const Domain domain = *Domain::PeriodicSquare(1.0);
  Packing packing =
      *SampleMaximalPoissonDisks(domain, *SizingFunction::Uniform(0.1)->BindTo(domain), 7);
  SessionJournal journal;
  ASSERT_TRUE(journal.Create(*a, "", "s", "spec", packing).ok());
  EXPECT_GT(journal.lease_epoch(), 0);
  packing.StartTrackingChanges();
  packing.Remove(2);
  ASSERT_TRUE(journal.Commit(*a, "", "s", packing, 2, true).ok());
  const uint64_t stored = PackingDigest(packing);

  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  ASSERT_TRUE(b->AcquireLease("", "s").ok());
  packing.Move(1, {0.5, 0.5});
  const absl::StatusOr<bool> refused = journal.Commit(*a, "", "s", packing, 3, true);
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kAborted) << refused.status();
  EXPECT_THAT(std::string(refused.status().message()), HasSubstr("stays at revision 2"));
  EXPECT_EQ(PackingDigest(packing), stored);  // the slice is undone
  // A slice that changed nothing finds the lease gone too.
  EXPECT_FALSE(journal.Commit(*a, "", "s", packing, 3, false).ok());
  const absl::StatusOr<StoredSession> session = b->LoadSession("", "s");
  ASSERT_TRUE(session.ok()) << session.status();
  ASSERT_EQ(session->revisions.size(), 1u);
  EXPECT_EQ(session->revisions[0].digest, stored);
}

// ---- Two services (replicas) on one database ----

TEST(PgStoreTest, ASessionMovesToAnotherReplicaBitForBitOnceTheLeaseExpires) {
  SKIP_WITHOUT_POSTGRES();
  const std::string url = TestPostgres::Get().NewDatabase();
  TestServer a(TestServer::DefaultOptions(), 0, OpenPg(url, 2.0, "replica-a"));
  TestServer b(TestServer::DefaultOptions(), 0, OpenPg(url, 2.0, "replica-b"));
  std::ostringstream log;
  ASSERT_TRUE(b.mutable_service().RestoreSessions(log).ok());
  EXPECT_THAT(log.str(), HasSubstr("loaded when asked for"));

  v1::Session created;
  ASSERT_TRUE(a.Create(TorusRequest(1, 0.02, "moving", 3), &created).ok());
  EXPECT_EQ(created.storage_state(), v1::STORAGE_STATE_STORED);
  std::vector<v1::TuneProgress> messages;
  ASSERT_TRUE(a.Tune(TuneRequestFor(created.name(), 0.7), &messages).ok());
  ASSERT_TRUE(a.Tune(TuneRequestFor(created.name(), 0.45), &messages).ok());
  int64_t revision = 0;
  const std::vector<double> before = PointsOf(a, created.name(), &revision);

  v1::Session got;
  const grpc::Status held = b.Get(created.name(), &got);
  EXPECT_EQ(held.error_code(), grpc::StatusCode::UNAVAILABLE) << held.error_message();
  EXPECT_EQ(b.Tune(TuneRequestFor(created.name(), 0.6), &messages).error_code(),
            grpc::StatusCode::UNAVAILABLE);

  std::this_thread::sleep_for(std::chrono::milliseconds(2500));
  ASSERT_TRUE(b.Get(created.name(), &got).ok());
  EXPECT_EQ(got.revision(), revision);
  EXPECT_TRUE(got.stats().conflict_free() && got.stats().maximal());
  int64_t moved_revision = 0;
  const std::vector<double> moved = PointsOf(b, created.name(), &moved_revision);
  EXPECT_EQ(moved_revision, revision);
  ASSERT_EQ(moved.size(), before.size());
  EXPECT_EQ(std::memcmp(moved.data(), before.data(), moved.size() * sizeof(double)), 0);
  // b holds it now: it tunes on, and a (its copy stale) is refused until b lets it go.
  ASSERT_TRUE(b.Tune(TuneRequestFor(created.name(), 0.6), &messages).ok());
  const int64_t after = messages.back().revision();
  EXPECT_GT(after, revision);
  EXPECT_EQ(a.Tune(TuneRequestFor(created.name(), 0.5), &messages).error_code(),
            grpc::StatusCode::UNAVAILABLE);
  // Once b's lease expires, a loads b's revision rather than serving its stale copy.
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));
  ASSERT_TRUE(a.Get(created.name(), &got).ok());
  EXPECT_EQ(got.revision(), after);
  EXPECT_TRUE(got.stats().conflict_free() && got.stats().maximal());
  // Deleted on a: gone on b too.
  ASSERT_TRUE(a.Delete(created.name()).ok());
  EXPECT_EQ(b.Get(created.name(), &got).error_code(), grpc::StatusCode::NOT_FOUND);
}

// A surface session (issue 13) on the shared store: stored, then served by the other replica
// once the lease expires, verified, with the same centres bit for bit.
TEST(PgStoreTest, ASurfaceSessionMovesToAnotherReplicaBitForBit) {
  SKIP_WITHOUT_POSTGRES();
  const std::string url = TestPostgres::Get().NewDatabase();
  TestServer a(TestServer::DefaultOptions(), 0, OpenPg(url, 1.0, "replica-a"));
  TestServer b(TestServer::DefaultOptions(), 0, OpenPg(url, 1.0, "replica-b"));
  const RawMesh torus = TorusMesh(1, 0.4, 24, 12);
  v1::CreateSessionRequest request = TorusRequest(1, 0.05, "torus", 7);
  v1::SurfaceMesh* proto = request.mutable_session()->mutable_domain()->mutable_surface_mesh();
  for (const Point3& p : torus.vertices) {
    for (const double c : {p.x, p.y, p.z}) proto->add_vertex_coordinates(c);
  }
  for (const MeshTriangle& t : torus.triangles) {
    for (const int32_t i : t) proto->add_triangle_indices(i);
  }
  v1::Session created;
  ASSERT_TRUE(a.Create(request, &created).ok());
  EXPECT_EQ(created.storage_state(), v1::STORAGE_STATE_STORED);
  const auto points = [](TestServer& server, const std::string& name) {
    std::vector<v1::PointsChunk> chunks;
    EXPECT_TRUE(server.Points(name, &chunks).ok());
    std::vector<double> xyz;
    for (const v1::PointsChunk& chunk : chunks) {
      for (int i = 0; i < chunk.z_size(); ++i) {
        xyz.insert(xyz.end(), {chunk.xyr(3 * i), chunk.xyr(3 * i + 1), chunk.z(i)});
      }
    }
    return xyz;
  };
  const std::vector<double> before = points(a, created.name());
  ASSERT_FALSE(before.empty());
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  v1::Session got;
  ASSERT_TRUE(b.Get(created.name(), &got).ok());
  EXPECT_EQ(got.storage_state(), v1::STORAGE_STATE_STORED);
  EXPECT_TRUE(got.stats().conflict_free() && got.stats().maximal());
  EXPECT_EQ(got.stats().disk_count(), created.stats().disk_count());
  const std::vector<double> moved = points(b, created.name());
  ASSERT_EQ(moved.size(), before.size());
  EXPECT_EQ(std::memcmp(moved.data(), before.data(), moved.size() * sizeof(double)), 0);
  ASSERT_TRUE(b.Delete(created.name()).ok());
}

}  // namespace
}  // namespace disktune
