#include "server/service/session_store.h"

#include <cmath>
#include <memory>
#include <set>
#include <string>

#include "absl/strings/str_replace.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "server/service/server_options.h"

namespace disktune {
namespace {

using ::testing::HasSubstr;
using ::testing::MatchesRegex;
using ::testing::Not;

// The tenant of an open server.
const Tenant kAnonymous;

std::shared_ptr<SessionEntry> MakeEntry() {
  const Domain domain = Domain::PeriodicSquare(1).value();
  SizingFunction sizing = SizingFunction::Uniform(0.1).value().BindTo(domain).value();
  return std::make_shared<SessionEntry>("", "spec", Packing(domain, std::move(sizing)));
}

TEST(SessionStoreTest, RequestedIdSyntaxIsAip122) {
  for (const std::string& good :
       {std::string("a"), std::string("abc-1"), std::string("z0"), std::string(63, 'a')}) {
    EXPECT_TRUE(SessionStore::ValidateRequestedId(good).ok()) << good;
  }
  for (const std::string& bad :
       {std::string(""), std::string("1abc"), std::string("-a"), std::string("Abc"),
        std::string("a_b"), std::string("a/b"), std::string("a b"), std::string(64, 'a')}) {
    const absl::Status s = SessionStore::ValidateRequestedId(bad);
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << bad;
    EXPECT_THAT(s.message(), HasSubstr("session_id must match [a-z][a-z0-9-]{0,62}"));
  }
}

TEST(SessionStoreTest, GeneratedIdsAreSixteenHexDigitsAndDistinct) {
  SessionStore store(100);
  std::set<std::string> ids;
  for (int i = 0; i < 50; ++i) {
    const absl::StatusOr<std::string> id = store.Insert(kAnonymous, "", MakeEntry());
    ASSERT_TRUE(id.ok()) << id.status();
    EXPECT_THAT(*id, MatchesRegex("[0-9a-f]{16}"));
    EXPECT_TRUE(SessionStore::IsWellFormedId(*id));
    ids.insert(*id);
  }
  EXPECT_EQ(ids.size(), 50u);
  EXPECT_EQ(store.size(), 50);
}

TEST(SessionStoreTest, DuplicateMalformedAndFull) {
  SessionStore store(2);
  ASSERT_TRUE(store.Insert(kAnonymous, "one", MakeEntry()).ok());
  absl::StatusOr<std::string> dup = store.Insert(kAnonymous, "one", MakeEntry());
  EXPECT_EQ(dup.status().code(), absl::StatusCode::kAlreadyExists);
  EXPECT_THAT(dup.status().message(), HasSubstr("\"sessions/one\" already exists"));
  EXPECT_EQ(store.Insert(kAnonymous, "Bad", MakeEntry()).status().code(),
            absl::StatusCode::kInvalidArgument);
  ASSERT_TRUE(store.Insert(kAnonymous, "", MakeEntry()).ok());
  const absl::StatusOr<std::string> full = store.Insert(kAnonymous, "three", MakeEntry());
  EXPECT_EQ(full.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(full.status().message(), HasSubstr("already holds 2 sessions"));
  EXPECT_EQ(store.CheckInsertable(kAnonymous, "three").code(),
            absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(store.size(), 2);
}

TEST(SessionStoreTest, GetAndEraseUnknownAreNotFound) {
  SessionStore store(4);
  const std::shared_ptr<SessionEntry> entry = MakeEntry();
  ASSERT_TRUE(store.Insert(kAnonymous, "keep", entry).ok());
  EXPECT_EQ(store.Get("", "keep").value(), entry);
  EXPECT_EQ(store.Get("", "nope").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(store.Erase("", "nope").code(), absl::StatusCode::kNotFound);
  EXPECT_TRUE(store.Erase("", "keep").ok());
  EXPECT_EQ(store.Get("", "keep").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(entry->spec(), "spec");  // a holder keeps its entry alive after Erase
}

TEST(SessionStoreTest, ListPagesInIdOrderAndRejectsForeignTokens) {
  SessionStore store(10);
  for (const char* id : {"g", "c", "a", "e", "b", "f", "d"}) {
    ASSERT_TRUE(store.Insert(kAnonymous, id, MakeEntry()).ok());
  }
  std::string token;
  std::string seen;
  int pages = 0;
  do {
    const absl::StatusOr<SessionStore::Page> page = store.List("", 3, token);
    ASSERT_TRUE(page.ok()) << page.status();
    EXPECT_LE(page->entries.size(), 3u);
    for (const auto& [id, entry] : page->entries) seen += id;
    token = page->next_page_token;
    ++pages;
  } while (!token.empty());
  EXPECT_EQ(seen, "abcdefg");
  EXPECT_EQ(pages, 3);
  for (const char* bad : {"garbage!", "YWZ0ZXI6", "bm9wZQ"}) {  // not base64; "after:"; "nope"
    const absl::StatusOr<SessionStore::Page> page = store.List("", 3, bad);
    EXPECT_EQ(page.status().code(), absl::StatusCode::kInvalidArgument) << bad;
    EXPECT_THAT(page.status().message(), HasSubstr("page_token"));
  }
}

TEST(ServerOptionsTest, DefaultsAreValidAndBadFieldsAreNamed) {
  EXPECT_TRUE(ServerOptions{}.Validate().ok());
  ServerOptions o;
  o.address = "localhost";
  EXPECT_THAT(o.Validate().message(), HasSubstr("address must be HOST:PORT"));
  o = {};
  o.max_disks_per_session = 0;
  EXPECT_THAT(o.Validate().message(), HasSubstr("max_disks_per_session must be > 0"));
  o = {};
  o.max_sessions = -1;
  EXPECT_THAT(o.Validate().message(), HasSubstr("max_sessions must be > 0, got -1"));
  o = {};
  o.max_message_bytes = 1000;
  EXPECT_EQ(o.Validate().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(o.Validate().message(), HasSubstr("max_message_bytes must be >="));
}

}  // namespace
}  // namespace disktune

namespace disktune {
namespace {

TEST(SessionEntryTest, KeepsTheInitialCentresWhileThePackingChanges) {
  const Domain domain = Domain::PeriodicSquare(1).value();
  SizingFunction sizing = SizingFunction::Uniform(0.1).value().BindTo(domain).value();
  Packing packing(domain, std::move(sizing));
  packing.Add({0.25, 0.5});
  packing.Add({0.75, 0.5});
  SessionEntry entry("", "spec", std::move(packing));
  entry.mutable_packing().Move(0, {0.3, 0.4});
  entry.mutable_packing().Remove(1);
  ASSERT_EQ(entry.initial_centers().size(), 2u);
  EXPECT_EQ(entry.initial_centers()[0].x, 0.25);
  EXPECT_EQ(entry.initial_centers()[0].y, 0.5);
  EXPECT_EQ(entry.initial_centers()[1].x, 0.75);
  EXPECT_EQ(entry.packing().size(), 1);
  EXPECT_EQ(entry.packing().center(0).x, 0.3);
}

}  // namespace
}  // namespace disktune

namespace disktune {
namespace {

TEST(SessionStoreTest, CreateSlotsCountAgainstTheLimitUntilInsertedOrDropped) {
  SessionStore store(2);
  absl::StatusOr<SessionStore::CreateSlot> a = store.StartCreate(kAnonymous, "a");
  ASSERT_TRUE(a.ok());
  {
    absl::StatusOr<SessionStore::CreateSlot> b = store.StartCreate(kAnonymous, "");
    ASSERT_TRUE(b.ok());
    EXPECT_EQ(store.pending_creates(), 2);
    const absl::StatusOr<SessionStore::CreateSlot> c = store.StartCreate(kAnonymous, "c");
    EXPECT_EQ(c.status().code(), absl::StatusCode::kResourceExhausted);
    EXPECT_THAT(c.status().message(), HasSubstr("holds 0 sessions and is creating 2"));
    EXPECT_EQ(store.CheckInsertable(kAnonymous, "").code(), absl::StatusCode::kResourceExhausted);
  }  // b given up: its place is free again
  EXPECT_EQ(store.pending_creates(), 1);
  // The requested id is taken while its create is in flight.
  const absl::StatusOr<SessionStore::CreateSlot> again = store.StartCreate(kAnonymous, "a");
  EXPECT_EQ(again.status().code(), absl::StatusCode::kAlreadyExists);
  EXPECT_THAT(again.status().message(), HasSubstr("is being created by another call"));

  const absl::StatusOr<std::string> id = store.Insert(*std::move(a), MakeEntry());
  ASSERT_TRUE(id.ok()) << id.status();
  EXPECT_EQ(*id, "a");
  EXPECT_EQ(store.pending_creates(), 0);
  EXPECT_EQ(store.size(), 1);
  EXPECT_EQ(store.StartCreate(kAnonymous, "a").status().code(), absl::StatusCode::kAlreadyExists);
  absl::StatusOr<SessionStore::CreateSlot> d = store.StartCreate(kAnonymous, "");
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(store.StartCreate(kAnonymous, "").status().code(),
            absl::StatusCode::kResourceExhausted);
  ASSERT_TRUE(store.Insert(*std::move(d), MakeEntry()).ok());
  EXPECT_EQ(store.size(), 2);
  EXPECT_EQ(store.pending_creates(), 0);
}

TEST(SessionStoreTest, EntryMemoryIsReleasedWithTheLastHolder) {
  MemoryBudget budget(int64_t{1} << 30);
  SessionStore store(4);
  std::shared_ptr<SessionEntry> entry = MakeEntry();
  EXPECT_GT(entry->MemoryBytes(), 0);
  absl::StatusOr<MemoryBudget::Reservation> memory = budget.Reserve(1e6, "a create");
  ASSERT_TRUE(memory.ok());
  memory->Resize(entry->MemoryBytes());
  entry->set_memory(*std::move(memory));
  EXPECT_EQ(budget.in_use(), entry->MemoryBytes());
  ASSERT_TRUE(store.Insert(kAnonymous, "kept", entry).ok());
  ASSERT_TRUE(store.Erase("", "kept").ok());
  EXPECT_EQ(budget.in_use(), entry->MemoryBytes());  // a reader still holds it
  entry.reset();
  EXPECT_EQ(budget.in_use(), 0);
}

}  // namespace
}  // namespace disktune

namespace disktune {
namespace {

TEST(SessionStoreTenantTest, EachTenantHasItsOwnIdsAndListsOnlyItsOwn) {
  SessionStore store(10);
  const Tenant alice{"alice", {}};
  const Tenant bob{"bob", {}};
  const std::shared_ptr<SessionEntry> mine = MakeEntry();
  ASSERT_TRUE(store.Insert(alice, "demo", mine).ok());
  // The same id is free for bob: a taken id would tell him that alice's exists.
  ASSERT_TRUE(store.Insert(bob, "demo", MakeEntry()).ok());
  ASSERT_TRUE(store.Insert(bob, "other", MakeEntry()).ok());
  EXPECT_EQ(store.Get("alice", "demo").value(), mine);
  EXPECT_NE(store.Get("bob", "demo").value(), mine);
  // Another tenant's session reads exactly as an unknown one.
  const absl::Status theirs = store.Get("alice", "other").status();
  const absl::Status unknown = store.Get("alice", "nope").status();
  EXPECT_EQ(theirs.code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(std::string(theirs.message()),
            absl::StrReplaceAll(unknown.message(), {{"nope", "other"}}));
  EXPECT_EQ(store.Erase("alice", "other").code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(store.Erase("", "demo").code(), absl::StatusCode::kNotFound);

  const SessionStore::Page first = store.List("bob", 1, "").value();
  ASSERT_EQ(first.entries.size(), 1u);
  EXPECT_EQ(first.entries[0].first, "demo");
  const SessionStore::Page second = store.List("bob", 1, first.next_page_token).value();
  ASSERT_EQ(second.entries.size(), 1u);
  EXPECT_EQ(second.entries[0].first, "other");
  EXPECT_EQ(second.next_page_token, "");
  // bob's page token leads alice nowhere past her own sessions.
  const SessionStore::Page alices = store.List("alice", 10, first.next_page_token).value();
  EXPECT_TRUE(alices.entries.empty());
  EXPECT_EQ(store.List("alice", 10, "").value().entries.size(), 1u);
  EXPECT_EQ(store.List("carol", 10, "").value().entries.size(), 0u);
  EXPECT_TRUE(store.Erase("bob", "demo").ok());
  EXPECT_EQ(store.Get("alice", "demo").value(), mine);
}

TEST(SessionStoreTenantTest, MaxSessionsPerTenantCountsCreatesInFlight) {
  SessionStore store(10);
  const Tenant alice{"alice", {.max_sessions = 2}};
  const Tenant bob{"bob", {}};
  ASSERT_TRUE(store.Insert(alice, "a", MakeEntry()).ok());
  absl::StatusOr<SessionStore::CreateSlot> slot = store.StartCreate(alice, "");
  ASSERT_TRUE(slot.ok());
  const absl::Status full = store.StartCreate(alice, "").status();
  EXPECT_EQ(full.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(full.message(), HasSubstr("tenant alice already holds 1 sessions and is creating 1"));
  EXPECT_THAT(full.message(), HasSubstr("max_sessions 2"));
  EXPECT_TRUE(store.StartCreate(bob, "").ok());  // another tenant's quota is its own
  slot = absl::CancelledError("dropped");        // the create gave up: its place is free again
  EXPECT_TRUE(store.StartCreate(alice, "").ok());
}

TEST(SessionStoreTenantTest, RestoredSessionsAreTheTenantsAndCountAgainstItsQuota) {
  SessionStore store(10);
  const Tenant alice{"alice", {.max_sessions = 2}};
  const Tenant bob{"bob", {}};
  // Restored past the quota if need be (a stored session is never dropped)...
  for (const char* id : {"a", "b", "c"}) ASSERT_TRUE(store.Restore("alice", id, MakeEntry()).ok());
  EXPECT_EQ(store.Restore("alice", "a", MakeEntry()).code(), absl::StatusCode::kAlreadyExists);
  EXPECT_EQ(store.Restore("alice", "Not-an-id", MakeEntry()).code(),
            absl::StatusCode::kInvalidArgument);
  ASSERT_TRUE(store.Restore("bob", "a", MakeEntry()).ok());
  // ...and then counted: alice may create nothing, bob may; each sees only its own.
  EXPECT_EQ(store.StartCreate(alice, "").status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_TRUE(store.StartCreate(bob, "").ok());
  EXPECT_TRUE(store.Get("alice", "b").ok());
  EXPECT_EQ(store.Get("bob", "b").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(store.List("bob", 10, "")->entries.size(), 1u);
  // Erase's `before` (the durable store's delete) keeps the entry when it fails.
  EXPECT_EQ(store.Erase("alice", "a", [] { return absl::UnavailableError("read-only"); }).code(),
            absl::StatusCode::kUnavailable);
  EXPECT_TRUE(store.Get("alice", "a").ok());
  ASSERT_TRUE(store.Erase("alice", "a", [] { return absl::OkStatus(); }).ok());
  EXPECT_TRUE(store.Get("bob", "a").ok());
}

TEST(SessionStoreTenantTest, ServerChosenIdsAreTakenAtStartCreateInTheTenantsNamespace) {
  SessionStore store(10);
  const Tenant alice{"alice", {}};
  absl::StatusOr<SessionStore::CreateSlot> slot = store.StartCreate(alice, "");
  ASSERT_TRUE(slot.ok());
  const std::string id = slot->id();
  EXPECT_THAT(id, MatchesRegex("[0-9a-f]{16}"));
  absl::StatusOr<SessionStore::CreateSlot> named = store.StartCreate(alice, "named");
  ASSERT_TRUE(named.ok());
  EXPECT_EQ(named->id(), "named");
  const absl::StatusOr<std::string> inserted = store.Insert(*std::move(slot), MakeEntry());
  ASSERT_TRUE(inserted.ok()) << inserted.status();
  EXPECT_EQ(*inserted, id);  // the id the durable store was given before the insert
  EXPECT_TRUE(store.Get("alice", id).ok());
  EXPECT_EQ(store.Get("", id).status().code(), absl::StatusCode::kNotFound);
}

TEST(SessionStoreTenantTest, ServerLimitDoesNotTellATenantOthersCounts) {
  SessionStore store(1);
  ASSERT_TRUE(store.Insert(Tenant{"bob", {}}, "b", MakeEntry()).ok());
  const absl::Status full = store.StartCreate(Tenant{"alice", {}}, "").status();
  EXPECT_EQ(full.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(full.message(), HasSubstr("holds its maximum of 1 sessions"));
  EXPECT_THAT(full.message(), Not(HasSubstr("already holds")));
}

TEST(SessionStoreTenantTest, MaxDisksCountsHeldDisksAndClaimsInFlight) {
  SessionStore store(10);
  const Tenant alice{"alice", {.max_disks = 1000}};
  absl::StatusOr<SessionStore::CreateSlot> a = store.StartCreate(alice, "");
  ASSERT_TRUE(a.ok());
  ASSERT_TRUE(store.ClaimDisks(*a, alice, 600).ok());
  absl::StatusOr<SessionStore::CreateSlot> b = store.StartCreate(alice, "");
  ASSERT_TRUE(b.ok());
  const absl::Status over = store.ClaimDisks(*b, alice, 500);
  EXPECT_EQ(over.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(over.message(), HasSubstr("max_disks 1000"));
  EXPECT_TRUE(store.ClaimDisks(*b, alice, 400).ok());
  EXPECT_EQ(store.ClaimDisks(*b, alice, std::nan("")).code(), absl::StatusCode::kResourceExhausted);
  a = absl::CancelledError("dropped");  // its claim goes with it
  EXPECT_TRUE(store.ClaimDisks(*b, alice, 500).ok());
  // No quota: no limit.
  absl::StatusOr<SessionStore::CreateSlot> c = store.StartCreate(Tenant{"bob", {}}, "");
  EXPECT_TRUE(store.ClaimDisks(*c, Tenant{"bob", {}}, 1e12).ok());
  EXPECT_EQ(store.TenantDisks("alice"), 0);
}

}  // namespace
}  // namespace disktune
