// disktuned: the disktune gRPC server. Flags fill ServerOptions here and nowhere else.
#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "CLI/CLI.hpp"
#include "grpcpp/ext/proto_server_reflection_plugin.h"
#include "grpcpp/grpcpp.h"
#include "grpcpp/health_check_service_interface.h"
#include "server/service/authenticator.h"
#include "server/service/durable_store.h"
#include "server/service/packing_service_impl.h"
#include "server/service/reflection_guard.h"
#include "server/service/server_metrics.h"
#include "server/service/server_options.h"
#include "server/service/timed_store.h"
#include "server/service/transport_security.h"

namespace {

// Written to a temporary file and renamed, so a reader never sees a partial port.
bool WritePortFile(const std::string& path, int port) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    out << port << "\n";
    if (!out.good()) return false;
  }
  return std::rename(tmp.c_str(), path.c_str()) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  // Blocked first of all, before flag parsing and before any thread exists: every gRPC thread
  // inherits the mask, and a SIGTERM that comes early stays pending for sigwait below instead of
  // killing the process with the default action (exit status 143).
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  // SIGHUP reloads the token file; blocked likewise, taken by sigwait below.
  sigset_t wait_signals = stop_signals;
  sigaddset(&wait_signals, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &wait_signals, nullptr);

  disktune::ServerOptions options;
  std::string port_file;
  CLI::App app{"disktuned: the disktune packing server (gRPC, disktune.v1.PackingService)"};
  app.add_option("--address", options.address, "HOST:PORT to listen on; port 0 picks a free one")
      ->capture_default_str();
  app.add_option("--max-disks-per-session", options.max_disks_per_session,
                 "refuse packings estimated to hold more disks")
      ->capture_default_str();
  app.add_option("--max-sessions", options.max_sessions,
                 "most sessions held at once, creates in flight included")
      ->capture_default_str();
  app.add_option("--max-message-bytes", options.max_message_bytes,
                 "largest request or response message")
      ->capture_default_str();
  app.add_option("--max-memory-bytes", options.max_memory_bytes,
                 "memory for the sessions held and the calls in flight together (each call "
                 "reserves its estimated peak; over it: RESOURCE_EXHAUSTED before any work); "
                 "default 75% of the cgroup memory limit, else of the physical memory")
      ->capture_default_str();
  app.add_option("--max-boundary-work-per-session", options.max_boundary_work_per_session,
                 "refuse polygon creates whose boundary would cost more edge visits (jagged "
                 "boundaries: about 0.1 to 0.2 us a visit)")
      ->capture_default_str();
  options.data_dir = disktune::DefaultDataDir();
  app.add_option("--data-dir", options.data_dir,
                 "folder of the session store (SQLite, DATA_DIR/sessions.db): sessions survive a "
                 "restart; '' keeps them in memory only")
      ->capture_default_str();
  app.add_option("--fsync", options.fsync,
                 "normal: a stored revision survives a crash of disktuned, a power loss may lose "
                 "the last ones; always: every revision is on disk before any client is told of "
                 "it (an fsync a Tune slice, create and delete)")
      ->check(CLI::IsMember({"normal", "always"}))
      ->capture_default_str();
  app.add_option("--store", options.store,
                 "postgresql://USER@HOST:PORT/DATABASE: a session store that replicas share "
                 "(instead of --data-dir); each session is served by one replica at a time, "
                 "under a lease");
  app.add_option("--lease-seconds", options.lease_seconds,
                 "with --store: how long a replica's lease on a session lasts unrenewed (how long "
                 "a dead replica's sessions wait for another)")
      ->capture_default_str();
  app.add_option("--tune-threads", options.tune_threads,
                 "Tunes that run at once, one thread each (more wait for a turn); 0: no limit, "
                 "tile groups on every hardware thread")
      ->capture_default_str();
  app.add_option("--auth-tokens", options.auth_tokens_file,
                 "token file: one `TOKEN TENANT [max_sessions=N] [max_disks=N] "
                 "[memory_share=F]` a line (# comments); clients send `authorization: Bearer "
                 "TOKEN`, and each tenant sees only its own sessions; SIGHUP reloads it");
  app.add_flag("--allow-unauthenticated", options.allow_unauthenticated,
               "serve a non-loopback --address without a token file (every caller sees every "
               "session)");
  app.add_option("--tenant-max-sessions", options.tenant_quota.max_sessions,
                 "sessions a tenant may hold, for tenants whose token line sets none (0: only "
                 "--max-sessions)")
      ->capture_default_str();
  app.add_option("--tenant-max-disks", options.tenant_quota.max_disks,
                 "disks a tenant's sessions may hold together, by the estimates of creates and "
                 "tunes (0: no limit)")
      ->capture_default_str();
  app.add_option("--tenant-memory-share", options.tenant_quota.memory_share,
                 "the share of --max-memory-bytes one tenant may use, in (0, 1]")
      ->capture_default_str();
  app.add_option("--tls-cert", options.tls_cert_file, "TLS: the server's certificate chain (PEM)");
  app.add_option("--tls-key", options.tls_key_file, "TLS: the certificate's private key (PEM)");
  app.add_option("--tls-client-ca", options.tls_client_ca_file,
                 "mutual TLS: accept only clients with a certificate this CA (PEM) signed");
  app.add_option("--metrics-address", options.metrics_address,
                 "HOST:PORT to serve Prometheus metrics on (HTTP GET /metrics, no "
                 "authentication; port 0 picks a free one); default: no metrics endpoint");
  app.add_option("--drain-seconds", options.drain_seconds,
                 "on SIGTERM, how long calls in flight may take to finish before they are "
                 "stopped (UNAVAILABLE); keep it well under the container's stop timeout")
      ->capture_default_str();
  app.add_option("--port-file", port_file,
                 "write the bound port to FILE (for tests and the container's HEALTHCHECK)");
  std::string metrics_port_file;
  app.add_option("--metrics-port-file", metrics_port_file,
                 "write the metrics endpoint's bound port to FILE (for tests)");
  CLI11_PARSE(app, argc, argv);

  if (const absl::Status status = options.Validate(); !status.ok()) {
    std::cerr << "disktuned: invalid options: " << status.message() << "\n";
    return 2;
  }

  const auto authenticator = std::make_shared<disktune::Authenticator>(options.tenant_quota);
  if (!options.auth_tokens_file.empty()) {
    if (const absl::Status status = authenticator->LoadFile(options.auth_tokens_file);
        !status.ok()) {
      std::cerr << "disktuned: " << status.message() << "\n";
      return 2;
    }
  }
  const absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> credentials =
      disktune::ServerCredentialsFor(options);
  if (!credentials.ok()) {
    std::cerr << "disktuned: " << credentials.status().message() << "\n";
    return 2;
  }

  // The store is opened and every stored session restored and verified before the server
  // listens: nothing is served from a store that is not whole.
  absl::StatusOr<std::unique_ptr<disktune::DurableStore>> store =
      disktune::OpenDurableStore(options);
  if (!store.ok()) {
    std::cerr << "disktuned: " << store.status().message() << "\n";
    return 1;
  }
  std::cout << "disktuned: sessions are kept in " << (*store)->Describe() << std::endl;
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  // Before the store and the server, which count into it, and outliving them (the process ends
  // by _Exit). The endpoint starts serving only once the service exists.
  disktune::PackingServiceImpl* held = nullptr;
  disktune::ServerMetrics metrics([&held] {
    if (held == nullptr) return disktune::HeldFigures{};
    return disktune::HeldFigures{.sessions = held->session_count(),
                                 .disks = held->disk_count(),
                                 .memory_reserved_bytes = held->memory_in_use(),
                                 .memory_budget_bytes = held->memory_budget().limit(),
                                 .tune_changes = held->tune_changes()};
  });
  // Store latency: every operation of a durable store is timed (the in-memory one has none).
  std::unique_ptr<disktune::DurableStore> timed_store = *std::move(store);
  if (timed_store->durable()) {
    timed_store = std::make_unique<disktune::TimedStore>(
        std::move(timed_store), options.store.empty() ? "sqlite" : "postgresql", metrics);
  }
  disktune::PackingServiceImpl service(options, authenticator, std::move(timed_store));
  held = &service;
  if (const absl::Status restored = service.RestoreSessions(std::cout); !restored.ok()) {
    std::cerr << "disktuned: could not restore the stored sessions: " << restored.message() << "\n";
    return 1;
  }
  int metrics_port = 0;
  if (!options.metrics_address.empty()) {
    const absl::StatusOr<int> bound = metrics.Serve(options.metrics_address);
    if (!bound.ok()) {
      std::cerr << "disktuned: " << bound.status().message() << "\n";
      return 1;
    }
    metrics_port = *bound;
  }
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort(options.address, *credentials, &port);
  std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> interceptors;
  interceptors.push_back(metrics.RpcInterceptorFactory());
  interceptors.push_back(std::make_unique<disktune::ReflectionGuardFactory>(authenticator.get()));
  builder.experimental().SetInterceptorCreators(std::move(interceptors));
  builder.SetMaxReceiveMessageSize(options.max_message_bytes);
  builder.SetMaxSendMessageSize(options.max_message_bytes);
  builder.RegisterService(&service);
  const std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (server == nullptr || port == 0) {
    std::cerr << "disktuned: could not listen on " << options.address
              << (options.tls_cert_file.empty()
                      ? " (address in use or malformed?)"
                      : " (address in use or malformed, or the TLS certificate and key do not "
                        "match or parse?)")
              << "\n";
    return 1;
  }
  disktune::SetServingStatus(*server, true);
  const std::string host = options.address.substr(0, options.address.rfind(':'));
  std::cout << "disktuned listening on " << host << ":" << port << " (memory budget "
            << options.max_memory_bytes << " bytes; "
            << (options.tls_client_ca_file.empty()
                    ? (options.tls_cert_file.empty() ? "plaintext" : "TLS")
                    : "mutual TLS")
            << "; "
            << (authenticator->requires_tokens()
                    ? std::to_string(authenticator->token_count()) + " tokens"
                    : "without authentication")
            << ")" << std::endl;
  if (metrics_port != 0) {
    const std::string metrics_host =
        options.metrics_address.substr(0, options.metrics_address.rfind(':'));
    std::cout << "disktuned: metrics on http://" << metrics_host << ":" << metrics_port
              << "/metrics" << std::endl;
  }
  // The gRPC port last: a test that sees it may read the other.
  for (const auto& [path, bound] :
       {std::pair{&metrics_port_file, metrics_port}, std::pair{&port_file, port}}) {
    if (!path->empty() && bound != 0 && !WritePortFile(*path, bound)) {
      std::cerr << "disktuned: could not write the port file " << *path << "\n";
      server->Shutdown();
      return 1;
    }
  }

  int signal_number = 0;
  while (true) {
    if (sigwait(&wait_signals, &signal_number) != 0) continue;
    if (signal_number != SIGHUP) break;
    // A bad file keeps the tokens loaded before it: a typo must not lock every tenant out.
    if (options.auth_tokens_file.empty()) {
      std::cout << "disktuned: SIGHUP ignored (no --auth-tokens file)" << std::endl;
    } else if (const absl::Status status = authenticator->Reload(); !status.ok()) {
      std::cout << "disktuned: SIGHUP: " << status.message() << "; the tokens loaded before stay"
                << std::endl;
    } else {
      std::cout << "disktuned: SIGHUP: token file reloaded, " << authenticator->token_count()
                << " tokens" << std::endl;
    }
  }
  std::cout << "disktuned: signal " << signal_number << ", draining calls (up to "
            << options.drain_seconds << " s; signal again to stop them now)" << std::endl;
  // Probes see NOT_SERVING (for "" and the service) from now on, until the server stops.
  disktune::SetServingStatus(*server, false);
  // In-flight calls get --drain-seconds to finish; then this thread stops them (UNAVAILABLE,
  // within milliseconds: the engine polls) and gRPC cancels what is left, so that the process
  // ends well inside a container runtime's stop timeout (10 s by default) instead of being
  // killed. Shutdown blocks, so it runs beside this thread, which keeps listening for a second
  // signal.
  const auto drain_deadline =
      std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::nanoseconds>(
                                             std::chrono::duration<double>(options.drain_seconds));
  std::atomic<bool> drained{false};
  std::thread drain([&server, &drained, &options] {
    server->Shutdown(std::chrono::system_clock::now() +
                     std::chrono::duration_cast<std::chrono::nanoseconds>(
                         std::chrono::duration<double>(options.drain_seconds)));
    server->Wait();
    drained.store(true);
  });
  const timespec poll_interval{0, 50'000'000};
  bool aborted = false;
  while (!drained.load()) {
    const bool signalled = sigtimedwait(&stop_signals, nullptr, &poll_interval) > 0;
    const bool overdue = std::chrono::steady_clock::now() >= drain_deadline;
    if ((signalled || overdue) && !aborted) {
      std::cout << "disktuned: " << (signalled ? "second signal" : "drain time is up")
                << ", stopping the calls in flight" << std::endl;
      service.AbortCalls();
      aborted = true;
    }
  }
  drain.join();
  // No call is left: with a shared store, the other replicas may take this one's sessions now.
  if (const absl::Status released = service.ReleaseSessions(); !released.ok()) {
    std::cerr << "disktuned: " << released.message()
              << " (other replicas take its sessions when the leases expire)\n";
  }
  std::cout << "disktuned: drained, exiting" << std::endl;
  // Every call is finished and every revision is already stored (or the sessions live in memory
  // only), so there is nothing left to save. Skip the destructors: grpc_shutdown in gRPC 1.51 joins
  // an executor thread that may be parked for up to 10 s in the TCP backup poller after a large
  // StreamPoints, and freeing a multi-million-disk store is wasted work at exit.
  std::cerr.flush();
  std::_Exit(0);
}
