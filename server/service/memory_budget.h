// The server's memory budget: every long call reserves its estimated peak (the engine's
// peak_memory.h) before it starts, and held sessions keep a reservation of what they hold. A
// reservation that would take the total over the limit is refused, so that the server says
// RESOURCE_EXHAUSTED instead of being killed by the kernel with every session in it.
#ifndef DISKTUNE_SERVER_SERVICE_MEMORY_BUDGET_H_
#define DISKTUNE_SERVER_SERVICE_MEMORY_BUDGET_H_

#include <cstdint>
#include <map>
#include <mutex>
#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "server/service/tenant.h"

namespace disktune {

class MemoryBudget {
 public:
  // Bytes reserved until destroyed (or moved from); empty when default-constructed.
  class Reservation {
   public:
    Reservation() = default;
    Reservation(Reservation&& other) noexcept;
    Reservation& operator=(Reservation&& other) noexcept;
    Reservation(const Reservation&) = delete;
    Reservation& operator=(const Reservation&) = delete;
    ~Reservation() { Release(); }

    int64_t bytes() const { return bytes_; }
    // Holds `bytes` from now on, without checking the limit: for memory already allocated (a
    // session's actual size once created or tuned), which refusing would not free.
    void Resize(int64_t bytes);
    void Release();

   private:
    friend class MemoryBudget;
    Reservation(MemoryBudget* budget, std::string tenant, int64_t bytes)
        : budget_(budget), tenant_(std::move(tenant)), bytes_(bytes) {}
    MemoryBudget* budget_ = nullptr;
    std::string tenant_;  // whose share it counts against
    int64_t bytes_ = 0;
  };

  // `limit_bytes` > 0. The budget must outlive its reservations.
  explicit MemoryBudget(int64_t limit_bytes) : limit_(limit_bytes) {}
  MemoryBudget(const MemoryBudget&) = delete;
  MemoryBudget& operator=(const MemoryBudget&) = delete;

  // Reserves `estimated_bytes` (rounded up; NaN or infinite counts as over any limit) for `what`
  // ("a GetMesh of sessions/x"), or RESOURCE_EXHAUSTED with the estimate, the budget and what is
  // in use when it would take the total over the limit. With a `tenant`, its reservations
  // together must also stay within its quota.memory_share of the limit (RESOURCE_EXHAUSTED
  // naming the share; what other tenants use is not told).
  absl::StatusOr<Reservation> Reserve(double estimated_bytes, absl::string_view what,
                                      const Tenant* tenant = nullptr);

  // Holds `bytes` for `tenant` without checking the limit nor its share: for memory already
  // allocated (a session restored at start), which refusing would not free.
  Reservation Hold(int64_t bytes, absl::string_view tenant);

  int64_t limit() const { return limit_; }
  int64_t in_use() const;
  // What `tenant`'s reservations hold now.
  int64_t tenant_in_use(absl::string_view tenant) const;

 private:
  void Add(const std::string& tenant, int64_t delta);

  const int64_t limit_;
  mutable std::mutex mu_;
  int64_t in_use_ = 0;                                         // guarded by mu_
  std::map<std::string, int64_t, std::less<>> tenant_in_use_;  // guarded by mu_; no zeros
};

// Bytes as a short human figure: "1.13 GB" (powers of 1000, as the README and issue quote them).
std::string FormatBytes(double bytes);

// Hands freed pages back to the kernel after a call freed large temporary work (a triangulation,
// a snapshot, a tuner's buffers): glibc would keep them, in as many arenas as calls ran at once,
// and the RSS would drift above what the budget counts.
void ReleaseFreedMemory();

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_MEMORY_BUDGET_H_
