// A PackingService behind a real grpc::Server, called through the in-process channel, and the
// request builders the service tests share.
#ifndef DISKTUNE_TESTS_SERVICE_TEST_SERVER_H_
#define DISKTUNE_TESTS_SERVICE_TEST_SERVER_H_

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "gmock/gmock.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "server/service/durable_store.h"
#include "server/service/packing_service_impl.h"
#include "server/service/server_options.h"

namespace disktune {

class TestServer {
 public:
  // `client_max_message_bytes` (0: the server's limit) lets a test send more than the server
  // accepts.
  // `durable` keeps the sessions (null: in memory only).
  explicit TestServer(ServerOptions options = DefaultOptions(), int client_max_message_bytes = 0,
                      std::unique_ptr<DurableStore> durable = nullptr)
      : service_(options, /*authenticator=*/nullptr, std::move(durable)) {
    grpc::ServerBuilder builder;
    builder.SetMaxReceiveMessageSize(options.max_message_bytes);
    builder.SetMaxSendMessageSize(options.max_message_bytes);
    builder.RegisterService(&service_);
    server_ = builder.BuildAndStart();
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(options.max_message_bytes);
    args.SetMaxSendMessageSize(client_max_message_bytes > 0 ? client_max_message_bytes
                                                            : options.max_message_bytes);
    stub_ = v1::PackingService::NewStub(server_->InProcessChannel(args));
  }
  ~TestServer() { server_->Shutdown(); }

  static ServerOptions DefaultOptions() {
    ServerOptions options;
    options.max_sessions = 16;
    options.max_disks_per_session = 400'000;
    return options;
  }

  v1::PackingService::Stub& stub() { return *stub_; }
  const PackingServiceImpl& service() const { return service_; }
  PackingServiceImpl& mutable_service() { return service_; }

  // Shuts the server down, waiting for every handler to return (a handler that ignored
  // cancellation would hold this until its work was done); returns the seconds that took.
  double ShutdownSeconds() {
    const auto start = std::chrono::steady_clock::now();
    server_->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(120));
    server_->Wait();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  grpc::Status Create(const v1::CreateSessionRequest& request, v1::Session* out,
                      std::chrono::milliseconds timeout = std::chrono::seconds(60)) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + timeout);
    return stub_->CreateSession(&context, request, out);
  }
  grpc::Status Get(const std::string& name, v1::Session* out) {
    grpc::ClientContext context;
    v1::GetSessionRequest request;
    request.set_name(name);
    return stub_->GetSession(&context, request, out);
  }
  grpc::Status Stats(const std::string& name, v1::PackingStats* out) {
    grpc::ClientContext context;
    v1::GetStatsRequest request;
    request.set_name(name);
    return stub_->GetStats(&context, request, out);
  }
  grpc::Status Delete(const std::string& name) {
    grpc::ClientContext context;
    v1::DeleteSessionRequest request;
    request.set_name(name);
    google::protobuf::Empty empty;
    return stub_->DeleteSession(&context, request, &empty);
  }
  grpc::Status List(int page_size, const std::string& token, v1::ListSessionsResponse* out) {
    grpc::ClientContext context;
    v1::ListSessionsRequest request;
    request.set_page_size(page_size);
    request.set_page_token(token);
    return stub_->ListSessions(&context, request, out);
  }
  // Runs a Tune to its end, collecting every message.
  grpc::Status Tune(const v1::TuneRequest& request, std::vector<v1::TuneProgress>* messages,
                    std::chrono::milliseconds timeout = std::chrono::seconds(120)) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + timeout);
    auto reader = stub_->Tune(&context, request);
    v1::TuneProgress message;
    while (reader->Read(&message)) messages->push_back(message);
    return reader->Finish();
  }
  // GetMesh's chunks (a 60 s deadline) and its status.
  grpc::Status Mesh(const std::string& name, std::vector<v1::MeshChunk>* chunks) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
    v1::GetMeshRequest request;
    request.set_name(name);
    auto reader = stub_->GetMesh(&context, request);
    v1::MeshChunk chunk;
    while (reader->Read(&chunk)) chunks->push_back(chunk);
    return reader->Finish();
  }
  grpc::Status Points(const std::string& name, std::vector<v1::PointsChunk>* chunks) {
    grpc::ClientContext context;
    v1::StreamPointsRequest request;
    request.set_name(name);
    auto reader = stub_->StreamPoints(&context, request);
    v1::PointsChunk chunk;
    while (reader->Read(&chunk)) chunks->push_back(chunk);
    return reader->Finish();
  }

 private:
  PackingServiceImpl service_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<v1::PackingService::Stub> stub_;
};

inline v1::CreateSessionRequest TorusRequest(double side, double radius, const std::string& id = "",
                                             uint64_t seed = 7) {
  v1::CreateSessionRequest request;
  request.set_session_id(id);
  request.mutable_session()->mutable_domain()->mutable_periodic_square()->set_side(side);
  request.mutable_session()->mutable_sizing()->mutable_uniform()->set_radius(radius);
  request.mutable_session()->set_seed(seed);
  return request;
}

inline v1::TuneRequest TuneRequestFor(const std::string& name, double target,
                                      v1::TunePhase phase = v1::TUNE_PHASE_UNSPECIFIED) {
  v1::TuneRequest request;
  request.set_name(name);
  request.set_target_density(target);
  request.set_phase(phase);
  return request;
}

inline v1::CreateSessionRequest WktRequest(const std::string& wkt, double radius) {
  v1::CreateSessionRequest request = TorusRequest(1, radius);
  request.mutable_session()->mutable_domain()->mutable_polygon()->set_wkt(wkt);
  return request;
}

// The points StreamPoints sends for `name` (x, y, r, ...), and the revision they are of.
inline std::vector<double> PointsOf(TestServer& server, const std::string& name,
                                    int64_t* revision) {
  std::vector<v1::PointsChunk> chunks;
  EXPECT_TRUE(server.Points(name, &chunks).ok());
  std::vector<double> xyr;
  for (const v1::PointsChunk& chunk : chunks) {
    *revision = chunk.revision();
    xyr.insert(xyr.end(), chunk.xyr().begin(), chunk.xyr().end());
  }
  return xyr;
}

#define EXPECT_STATUS(status, code, substring)                        \
  do {                                                                \
    const grpc::Status s_ = (status);                                 \
    EXPECT_EQ(s_.error_code(), (code)) << s_.error_message();         \
    EXPECT_THAT(s_.error_message(), ::testing::HasSubstr(substring)); \
  } while (0)

}  // namespace disktune

#endif  // DISKTUNE_TESTS_SERVICE_TEST_SERVER_H_
