// disktuned as a process: signals, draining, prompt exit, reflection.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "disktune/v1/packing_service.pb.h"
#include "gmock/gmock.h"
#include "google/protobuf/util/json_util.h"
#include "grpcpp/generic/generic_stub.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "tests/integration/integration_test_util.h"

namespace disktune::integration {
namespace {

TEST(DisktunedSignalTest, SigtermDrainsAndExitsZero) {
  const TempDir dir;
  Server server(dir.path());
  ASSERT_GT(server.port(), 0);
  EXPECT_THAT(server.log(),
              HasSubstr("disktuned listening on 127.0.0.1:" + std::to_string(server.port())));
  EXPECT_EQ(server.Terminate(), 0);
  EXPECT_THAT(server.log(), HasSubstr("disktuned: drained, exiting"));
}

// Linux: no thread but the one in sigwait may take SIGTERM or SIGINT, or the default action
// would kill the process (exit status 143) instead of draining.
TEST(DisktunedSignalTest, NoServerThreadCanTakeTheStopSignals) {
  const TempDir dir;
  Server server(dir.path());
  ASSERT_GT(server.port(), 0);
  // Touch the server so the call threads exist too.
  ASSERT_EQ(RunClient(dir.path(), server.address(), {"list"}).exit_code, 0);
  const uint64_t stop_bits = (uint64_t{1} << (SIGTERM - 1)) | (uint64_t{1} << (SIGINT - 1));
  int threads = 0;
  for (const auto& task :
       fs::directory_iterator(fs::path("/proc") / std::to_string(server.pid()) / "task")) {
    // The main thread sits in sigwait, which unblocks the set while it waits.
    if (task.path().filename() == std::to_string(server.pid())) continue;
    const std::string status = ReadText(task.path() / "status");
    std::smatch m;
    ASSERT_TRUE(std::regex_search(status, m, std::regex("SigBlk:\\s*([0-9a-f]+)")));
    const uint64_t blocked = std::stoull(m[1].str(), nullptr, 16);
    EXPECT_EQ(blocked & stop_bits, stop_bits)
        << "thread " << task.path().filename() << " " << ReadText(task.path() / "comm");
    ++threads;
  }
  EXPECT_GE(threads, 3);  // gRPC's pollers, executors and call threads
  EXPECT_EQ(server.Terminate(), 0);
}

TEST(DisktunedSignalTest, SigtermDuringALargeCreateLetsItFinishAndExitsZero) {
  const TempDir dir;
  Server server(dir.path());
  ASSERT_GT(server.port(), 0);
  // About 600,000 disks: a couple of seconds of sampling and verification.
  RunResult create;
  std::thread client([&] {
    create = RunClient(dir.path(), server.address(),
                       {"create", "--domain", "torus", "--side", "1", "--radius", "0.00107",
                        "--seed", "5", "--id", "inflight"});
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  const auto start = std::chrono::steady_clock::now();
  const int exit_code = server.Terminate();
  const double drain_seconds = SecondsSince(start);
  client.join();
  EXPECT_EQ(exit_code, 0);
  EXPECT_THAT(server.log(), HasSubstr("draining calls"));
  EXPECT_THAT(server.log(), HasSubstr("drained, exiting"));
  // The call in flight either finished (within the 5 s drain) or got a clean status.
  if (create.exit_code == 0) {
    EXPECT_EQ(create.out, "sessions/inflight\n");
    EXPECT_THAT(create.err, HasSubstr("conflict-free, maximal"));
  } else {
    EXPECT_EQ(create.exit_code, 1);
    EXPECT_THAT(create.err, ::testing::AnyOf(HasSubstr("error: CANCELLED: "),
                                             HasSubstr("error: UNAVAILABLE: ")));
  }
  std::printf("in-flight create: exit %d; server drained in %.2f s\n", create.exit_code,
              drain_seconds);
}

TEST(DisktunedSignalTest, SecondSigtermStopsTheCallsInFlight) {
  const TempDir dir;
  Server server(dir.path());
  ASSERT_GT(server.port(), 0);
  // About 2.8 M disks: some 10 s of work, more than we wait.
  RunResult create;
  std::thread client([&] {
    create = RunClient(
        dir.path(), server.address(),
        {"create", "--domain", "torus", "--side", "1", "--radius", "0.0005", "--id", "stopped"});
  });
  // Long enough for the client to start and send its call even on a loaded machine.
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  kill(server.pid(), SIGTERM);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const auto start = std::chrono::steady_clock::now();
  const int exit_code = server.Terminate();  // the second SIGTERM
  const double seconds = SecondsSince(start);
  client.join();
  EXPECT_EQ(exit_code, 0);
  EXPECT_LT(seconds, 2.0);
  EXPECT_THAT(server.log(), HasSubstr("second signal, stopping the calls in flight"));
  EXPECT_EQ(create.exit_code, 1);
  EXPECT_THAT(create.err, HasSubstr("error: UNAVAILABLE: "));
}

// gRPC 1.51's TCP backup poller parks an executor thread for up to 10 s after a large write; the
// server must not wait for it at exit.
TEST(DisktunedSignalTest, ExitIsPromptAfterStreamingALargeSession) {
  const TempDir dir;
  Server server(dir.path());
  ASSERT_GT(server.port(), 0);
  const RunResult create = RunClient(
      dir.path(), server.address(),
      {"create", "--domain", "torus", "--side", "1", "--radius", "0.00107", "--id", "big"});
  ASSERT_EQ(create.exit_code, 0) << create.err;
  for (int k = 0; k < 2; ++k) {
    const RunResult points =
        RunClient(dir.path(), server.address(), {"points", "big", "--out", "/dev/null"});
    ASSERT_EQ(points.exit_code, 0) << points.err;
  }
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(server.Terminate(), 0);
  EXPECT_LT(SecondsSince(start), 2.0);
}

// Server reflection, called as a tool such as grpcurl would: a raw ServerReflectionInfo stream
// with a hand-encoded list_services request (field 7, the empty string).
TEST(DisktunedReflectionTest, ListsThePackingAndHealthServices) {
  const TempDir dir;
  Server server(dir.path());
  ASSERT_GT(server.port(), 0);
  // An idle C++ channel answers the server's graceful-shutdown PING only from its backup poller,
  // every 5 s by default, which would hold Terminate below that long. Read at grpc_init, and this
  // is the only test that runs gRPC in this process.
  setenv("GRPC_CLIENT_CHANNEL_BACKUP_POLL_INTERVAL_MS", "50", 1);
  grpc::GenericStub stub(grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials()));
  grpc::CompletionQueue cq;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  // Each step is one tag on the queue; a step that fails ends the exchange.
  auto await = [&cq](intptr_t tag) {
    void* got = nullptr;
    bool ok = false;
    return cq.Next(&got, &ok) && got == reinterpret_cast<void*>(tag) && ok;
  };
  std::unique_ptr<grpc::GenericClientAsyncReaderWriter> call = stub.PrepareCall(
      &context, "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", &cq);
  call->StartCall(reinterpret_cast<void*>(1));
  ASSERT_TRUE(await(1));
  const char kListServices[] = {0x3a, 0x00};  // tag (7 << 3) | 2, length 0
  grpc::Slice slice(kListServices, sizeof kListServices);
  call->Write(grpc::ByteBuffer(&slice, 1), reinterpret_cast<void*>(2));
  ASSERT_TRUE(await(2));
  call->WritesDone(reinterpret_cast<void*>(3));
  ASSERT_TRUE(await(3));
  grpc::ByteBuffer response;
  call->Read(&response, reinterpret_cast<void*>(4));
  ASSERT_TRUE(await(4));
  grpc::Status status;
  call->Finish(&status, reinterpret_cast<void*>(5));
  ASSERT_TRUE(await(5));
  std::vector<grpc::Slice> slices;
  ASSERT_TRUE(response.Dump(&slices).ok());
  std::string bytes;
  for (const grpc::Slice& s : slices)
    bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
  EXPECT_THAT(bytes, HasSubstr("disktune.v1.PackingService"));
  EXPECT_THAT(bytes, HasSubstr("grpc.health.v1.Health"));
  EXPECT_THAT(bytes, HasSubstr("grpc.reflection.v1alpha.ServerReflection"));
  EXPECT_TRUE(status.ok()) << status.error_message();
  cq.Shutdown();
  void* tag = nullptr;
  bool ok = false;
  while (cq.Next(&tag, &ok)) {
  }
  EXPECT_EQ(server.Terminate(), 0);
}

}  // namespace
}  // namespace disktune::integration
