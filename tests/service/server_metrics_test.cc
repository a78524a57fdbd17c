// ServerMetrics without a server: the held figures are read at each scrape, the tune-changes
// counter follows the service's count, and the store family appears once a store reports.
#include "server/service/server_metrics.h"

#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "server/service/rpc_metrics.h"
#include "server/service/timed_store.h"

namespace disktune {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

TEST(ServerMetricsTest, ScrapeReadsTheFiguresOfItsMoment) {
  HeldFigures figures{.sessions = 2,
                      .disks = 3000,
                      .memory_reserved_bytes = 5 << 20,
                      .memory_budget_bytes = 64 << 20,
                      .tune_changes = 40};
  const ServerMetrics metrics([&figures] { return figures; });
  std::string text = metrics.Scrape();
  EXPECT_THAT(text, HasSubstr("\ndisktune_sessions 2\n"));
  EXPECT_THAT(text, HasSubstr("\ndisktune_disks 3000\n"));
  EXPECT_THAT(text, HasSubstr("\ndisktune_memory_reserved_bytes 5242880\n"));
  EXPECT_THAT(text, HasSubstr("\ndisktune_memory_budget_bytes 67108864\n"));
  EXPECT_THAT(text, HasSubstr("\ndisktune_tune_changes_total 40\n"));
  figures.sessions = 1;
  figures.tune_changes = 100;
  text = metrics.Scrape();
  EXPECT_THAT(text, HasSubstr("\ndisktune_sessions 1\n"));
  EXPECT_THAT(text, HasSubstr("\ndisktune_tune_changes_total 100\n"));
}

TEST(ServerMetricsTest, StoreLatencyAppearsOnceAStoreReports) {
  ServerMetrics metrics([] { return HeldFigures{}; });
  EXPECT_THAT(metrics.Scrape(), Not(HasSubstr("disktune_store_operation_duration_seconds")));
  metrics.StoreLatency("sqlite", "commit").Observe(0.002);
  metrics.StoreLatency("sqlite", "commit").Observe(0.2);
  const std::string text = metrics.Scrape();
  EXPECT_THAT(text, HasSubstr("disktune_store_operation_duration_seconds_count{operation=\"commit\""
                              ",store=\"sqlite\"} 2\n"));
  EXPECT_THAT(text, HasSubstr("disktune_store_operation_duration_seconds_bucket{operation=\""
                              "commit\",store=\"sqlite\",le=\"0.0025\"} 1\n"));
}

// The store latency disktuned reports: every operation of the wrapped store, by name, its result
// passed through unchanged.
TEST(ServerMetricsTest, TimedStoreObservesEveryOperationOfItsStore) {
  ServerMetrics metrics([] { return HeldFigures{}; });
  TimedStore store(std::make_unique<VolatileStore>(), "sqlite", metrics);
  EXPECT_FALSE(store.durable());
  StoredSession session;
  session.id = "s1";
  EXPECT_TRUE(store.CreateSession(session).ok());
  StoredRecord record;
  for (const int64_t revision : {2, 3}) {
    record.revision = revision;
    EXPECT_TRUE(store.AppendRevision("", "s1", record).ok());
  }
  EXPECT_TRUE(store.DeleteSession("", "s1").ok());
  EXPECT_EQ(store.LoadSession("", "s1").status().code(),
            VolatileStore().LoadSession("", "s1").status().code());
  const std::string text = metrics.Scrape();
  const auto count = [](const char* operation, int n) {
    return absl::StrCat("disktune_store_operation_duration_seconds_count{operation=\"", operation,
                        "\",store=\"sqlite\"} ", n, "\n");
  };
  EXPECT_THAT(text, HasSubstr(count("create", 1)));
  EXPECT_THAT(text, HasSubstr(count("commit", 2)));
  EXPECT_THAT(text, HasSubstr(count("delete", 1)));
  EXPECT_THAT(text, HasSubstr(count("load", 1)));
  EXPECT_THAT(text, Not(HasSubstr("operation=\"checkpoint\"")));
}

TEST(RpcMetricsTest, LabelsAreOnlyThoseOfImplementedMethods) {
  using Labels = std::pair<std::string, std::string>;
  EXPECT_EQ(RpcMetricsFactory::Labels("/disktune.v1.PackingService/Tune"),
            Labels("disktune.v1.PackingService", "Tune"));
  EXPECT_EQ(RpcMetricsFactory::Labels("/grpc.health.v1.Health/Check"),
            Labels("grpc.health.v1.Health", "Check"));
  for (const char* other : {"/disktune.v1.PackingService/NoSuch", "/made.up.Service/Call", "", "/",
                            "//", "/disktune.v1.PackingService/", "Tune"}) {
    EXPECT_EQ(RpcMetricsFactory::Labels(other), Labels("unknown", "unknown")) << other;
  }
}

}  // namespace
}  // namespace disktune
