// The real PackingServiceImpl behind a grpc::Server on 127.0.0.1 (port 0: a free one), with a
// client channel over real TCP, for the benchmarks that measure the service end to end.
#ifndef DISKTUNE_TESTS_BENCH_LOOPBACK_SERVER_H_
#define DISKTUNE_TESTS_BENCH_LOOPBACK_SERVER_H_

#include <memory>
#include <string>

#include "grpcpp/grpcpp.h"
#include "server/service/packing_service_impl.h"
#include "server/service/server_options.h"

namespace disktune {

class LoopbackServer {
 public:
  LoopbackServer() {
    ServerOptions options;
    options.address = "127.0.0.1:0";
    service_ = std::make_unique<PackingServiceImpl>(options);
    grpc::ServerBuilder builder;
    int port = 0;
    builder.AddListeningPort(options.address, grpc::InsecureServerCredentials(), &port);
    builder.SetMaxReceiveMessageSize(options.max_message_bytes);
    builder.SetMaxSendMessageSize(options.max_message_bytes);
    builder.RegisterService(service_.get());
    server_ = builder.BuildAndStart();
    if (server_ == nullptr || port == 0) return;
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(options.max_message_bytes);
    channel_ = grpc::CreateCustomChannel("127.0.0.1:" + std::to_string(port),
                                         grpc::InsecureChannelCredentials(), args);
  }
  ~LoopbackServer() {
    if (server_ != nullptr) server_->Shutdown();
  }

  // False when the server could not start on 127.0.0.1.
  bool ok() const { return channel_ != nullptr; }
  const std::shared_ptr<grpc::Channel>& channel() const { return channel_; }

 private:
  std::unique_ptr<PackingServiceImpl> service_;
  std::unique_ptr<grpc::Server> server_;
  std::shared_ptr<grpc::Channel> channel_;
};

}  // namespace disktune

#endif  // DISKTUNE_TESTS_BENCH_LOOPBACK_SERVER_H_
