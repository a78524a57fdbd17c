// grpc.health.v1 answers per service name: SERVING for "" and for disktune.v1.PackingService
// while the server runs, NOT_SERVING for both once it drains (SetServingStatus, as disktuned
// calls it on SIGTERM), NOT_FOUND for names it does not serve.
#include <memory>
#include <string>

#include "grpc/health/v1/health.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "grpcpp/health_check_service_interface.h"
#include "gtest/gtest.h"
#include "server/service/packing_service_impl.h"
#include "tests/service/test_server.h"

namespace disktune {
namespace {

using HealthResponse = grpc::health::v1::HealthCheckResponse;

class HealthTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // As disktuned does; the flag is process-wide and only adds a service to later servers.
    grpc::EnableDefaultHealthCheckService(true);
    grpc::ServerBuilder builder;
    builder.RegisterService(&service_);
    server_ = builder.BuildAndStart();
    ASSERT_NE(server_, nullptr);
    stub_ = grpc::health::v1::Health::NewStub(server_->InProcessChannel({}));
  }
  void TearDown() override { server_->Shutdown(); }

  // The status for `name`, or the call's error code (as a negative number) when it failed.
  int Check(const std::string& name) {
    grpc::ClientContext context;
    grpc::health::v1::HealthCheckRequest request;
    request.set_service(name);
    HealthResponse response;
    const grpc::Status status = stub_->Check(&context, request, &response);
    return status.ok() ? response.status() : -status.error_code();
  }

  PackingServiceImpl service_{TestServer::DefaultOptions()};
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<grpc::health::v1::Health::Stub> stub_;
};

TEST_F(HealthTest, ServingForTheServerAndThePackingServiceNotFoundForOthers) {
  SetServingStatus(*server_, true);
  EXPECT_EQ(Check(""), HealthResponse::SERVING);
  EXPECT_EQ(Check("disktune.v1.PackingService"), HealthResponse::SERVING);
  EXPECT_EQ(Check("disktune.v1.NoSuchService"), -grpc::StatusCode::NOT_FOUND);
}

TEST_F(HealthTest, NotServingForBothWhileDraining) {
  SetServingStatus(*server_, true);
  SetServingStatus(*server_, false);
  EXPECT_EQ(Check(""), HealthResponse::NOT_SERVING);
  EXPECT_EQ(Check("disktune.v1.PackingService"), HealthResponse::NOT_SERVING);
}

}  // namespace
}  // namespace disktune
