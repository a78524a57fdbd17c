// ServerMetrics without a server: the held figures are read at each scrape, the tune-changes
// counter follows the service's count, and the store family appears once a store reports.
#include "server/service/server_metrics.h"

#include <string>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "server/service/rpc_metrics.h"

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
