#include "server/service/session_store.h"

#include <memory>
#include <set>
#include <string>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "server/service/server_options.h"

namespace disktune {
namespace {

using ::testing::HasSubstr;
using ::testing::MatchesRegex;

std::shared_ptr<SessionEntry> MakeEntry() {
  const Domain domain = Domain::PeriodicSquare(1).value();
  SizingFunction sizing = SizingFunction::Uniform(0.1).value().BindTo(domain).value();
  return std::make_shared<SessionEntry>("spec", Packing(domain, std::move(sizing)));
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
    const absl::StatusOr<std::string> id = store.Insert("", MakeEntry());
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
  ASSERT_TRUE(store.Insert("one", MakeEntry()).ok());
  absl::StatusOr<std::string> dup = store.Insert("one", MakeEntry());
  EXPECT_EQ(dup.status().code(), absl::StatusCode::kAlreadyExists);
  EXPECT_THAT(dup.status().message(), HasSubstr("\"sessions/one\" already exists"));
  EXPECT_EQ(store.Insert("Bad", MakeEntry()).status().code(), absl::StatusCode::kInvalidArgument);
  ASSERT_TRUE(store.Insert("", MakeEntry()).ok());
  const absl::StatusOr<std::string> full = store.Insert("three", MakeEntry());
  EXPECT_EQ(full.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(full.status().message(), HasSubstr("already holds 2 sessions"));
  EXPECT_EQ(store.CheckInsertable("three").code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(store.size(), 2);
}

TEST(SessionStoreTest, GetAndEraseUnknownAreNotFound) {
  SessionStore store(4);
  const std::shared_ptr<SessionEntry> entry = MakeEntry();
  ASSERT_TRUE(store.Insert("keep", entry).ok());
  EXPECT_EQ(store.Get("keep").value(), entry);
  EXPECT_EQ(store.Get("nope").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(store.Erase("nope").code(), absl::StatusCode::kNotFound);
  EXPECT_TRUE(store.Erase("keep").ok());
  EXPECT_EQ(store.Get("keep").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(entry->spec(), "spec");  // a holder keeps its entry alive after Erase
}

TEST(SessionStoreTest, ListPagesInIdOrderAndRejectsForeignTokens) {
  SessionStore store(10);
  for (const char* id : {"g", "c", "a", "e", "b", "f", "d"}) {
    ASSERT_TRUE(store.Insert(id, MakeEntry()).ok());
  }
  std::string token;
  std::string seen;
  int pages = 0;
  do {
    const absl::StatusOr<SessionStore::Page> page = store.List(3, token);
    ASSERT_TRUE(page.ok()) << page.status();
    EXPECT_LE(page->entries.size(), 3u);
    for (const auto& [id, entry] : page->entries) seen += id;
    token = page->next_page_token;
    ++pages;
  } while (!token.empty());
  EXPECT_EQ(seen, "abcdefg");
  EXPECT_EQ(pages, 3);
  for (const char* bad : {"garbage!", "YWZ0ZXI6", "bm9wZQ"}) {  // not base64; "after:"; "nope"
    const absl::StatusOr<SessionStore::Page> page = store.List(3, bad);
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
  SessionEntry entry("spec", std::move(packing));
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
  absl::StatusOr<SessionStore::CreateSlot> a = store.StartCreate("a");
  ASSERT_TRUE(a.ok());
  {
    absl::StatusOr<SessionStore::CreateSlot> b = store.StartCreate("");
    ASSERT_TRUE(b.ok());
    EXPECT_EQ(store.pending_creates(), 2);
    const absl::StatusOr<SessionStore::CreateSlot> c = store.StartCreate("c");
    EXPECT_EQ(c.status().code(), absl::StatusCode::kResourceExhausted);
    EXPECT_THAT(c.status().message(), HasSubstr("holds 0 sessions and is creating 2"));
    EXPECT_EQ(store.CheckInsertable("").code(), absl::StatusCode::kResourceExhausted);
  }  // b given up: its place is free again
  EXPECT_EQ(store.pending_creates(), 1);
  // The requested id is taken while its create is in flight.
  const absl::StatusOr<SessionStore::CreateSlot> again = store.StartCreate("a");
  EXPECT_EQ(again.status().code(), absl::StatusCode::kAlreadyExists);
  EXPECT_THAT(again.status().message(), HasSubstr("is being created by another call"));

  const absl::StatusOr<std::string> id = store.Insert(*std::move(a), MakeEntry());
  ASSERT_TRUE(id.ok()) << id.status();
  EXPECT_EQ(*id, "a");
  EXPECT_EQ(store.pending_creates(), 0);
  EXPECT_EQ(store.size(), 1);
  EXPECT_EQ(store.StartCreate("a").status().code(), absl::StatusCode::kAlreadyExists);
  absl::StatusOr<SessionStore::CreateSlot> d = store.StartCreate("");
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(store.StartCreate("").status().code(), absl::StatusCode::kResourceExhausted);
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
  ASSERT_TRUE(store.Insert("kept", entry).ok());
  ASSERT_TRUE(store.Erase("kept").ok());
  EXPECT_EQ(budget.in_use(), entry->MemoryBytes());  // a reader still holds it
  entry.reset();
  EXPECT_EQ(budget.in_use(), 0);
}

}  // namespace
}  // namespace disktune
