# The thin gRPC layer over the engine. Only convert.cc, fibre_convert.cc, packing_service_impl.cc
# and session_recovery.cc include generated headers (they compile slowly); the stores, the record
# format and the status mapping do not.
find_package(CLI11 CONFIG REQUIRED)
find_package(prometheus-cpp CONFIG REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
# The shared store (pg_store.cc): Debian's libpqxx 6.4, over libpq.
pkg_check_modules(PQXX REQUIRED IMPORTED_TARGET libpqxx libpq)

add_library(disktune_service STATIC
  authenticator.cc
  convert.cc
  durable_store.cc
  fibre_convert.cc
  memory_budget.cc
  handler_guard.cc
  call_control.cc
  packing_service_impl.cc
  pg_store.cc
  reflection_guard.cc
  rpc_metrics.cc
  server_metrics.cc
  server_options.cc
  session_journal.cc
  session_lease.cc
  session_mutex.cc
  session_recovery.cc
  session_store.cc
  shared_verification.cc
  sqlite_store.cc
  status_util.cc
  stored_records.cc
  tenant.cc
  timed_store.cc
  transport_security.cc
  tune_driver.cc
)
target_include_directories(disktune_service PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(disktune_service PUBLIC disktune_engine disktune_proto gRPC::grpc++
                      absl::status absl::statusor absl::strings absl::str_format Threads::Threads
                      prometheus-cpp::core prometheus-cpp::pull
                      PRIVATE SQLite::SQLite3 ZLIB::ZLIB PkgConfig::PQXX)

add_executable(disktuned main.cc)
target_link_libraries(disktuned PRIVATE disktune_service gRPC::grpc++_reflection CLI11::CLI11)
