// libFuzzer target: the durable store's record decoder, what a restart does with the bytes it
// finds in sessions.db (a damaged or hostile file) before anything is served. The first byte
// picks how the rest is used:
//   bit 0: the rest as is (set: the fuzzer's CRC-32 is replaced by the right one, so that the
//          checks past the checksum are reached too);
//   bit 1: what a decoded record is applied to: an empty packing, or one of four disks;
//   bit 2: the rest decoded as a surface packing (DecodeSurfacePacking, version 2 or 3) instead.
// Every failure must be a status (DATA_LOSS). A record that decodes must encode to the same bytes,
// and Packing::ApplyChanges must take it or refuse it with a status, leaving the packing as the
// record says when it takes it.
#include <zlib.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/packing/packing.h"
#include "server/engine/packing/packing_changes.h"
#include "server/service/stored_records.h"

namespace {

constexpr size_t kTrailerBytes = 4;  // the record's CRC-32 (stored_records.cc)

disktune::Packing BasePacking(bool with_disks) {
  const disktune::Domain domain = *disktune::Domain::PeriodicSquare(1.0);
  disktune::Packing packing(domain, *disktune::SizingFunction::Uniform(0.05)->BindTo(domain));
  if (with_disks) {
    for (const disktune::Point2 p :
         {disktune::Point2{0.125, 0.125}, {0.625, 0.125}, {0.125, 0.625}, {0.625, 0.625}}) {
      packing.Add(p);
    }
  }
  return packing;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const uint8_t mode = data[0];
  std::string bytes(reinterpret_cast<const char*>(data + 1), size - 1);
  if ((mode & 1) != 0 && bytes.size() >= kTrailerBytes) {
    const auto crc = static_cast<uint32_t>(crc32_z(crc32_z(0, nullptr, 0),
                                                   reinterpret_cast<const Bytef*>(bytes.data()),
                                                   bytes.size() - kTrailerBytes));
    std::memcpy(bytes.data() + bytes.size() - kTrailerBytes, &crc, sizeof crc);  // little-endian
  }
  if ((mode & 4) != 0) {
    const absl::StatusOr<disktune::SurfacePacking> surface = disktune::DecodeSurfacePacking(bytes);
    if (!surface.ok()) {
      if (surface.status().code() != absl::StatusCode::kDataLoss) __builtin_trap();
      return 0;
    }
    if (surface->centres.size() != surface->triangles.size()) __builtin_trap();
    if (disktune::EncodeSurfacePacking(*surface) != bytes) __builtin_trap();
    (void)disktune::SurfacePackingDigest(*surface);
    return 0;
  }
  const absl::StatusOr<disktune::PackingChanges> changes = disktune::DecodePackingChanges(bytes);
  if (!changes.ok()) {
    if (changes.status().code() != absl::StatusCode::kDataLoss) __builtin_trap();
    return 0;
  }
  if (disktune::EncodePackingChanges(*changes) != bytes) __builtin_trap();
  // Built once (a domain, a bound sizing and a grid each), copied for each input.
  static const disktune::Packing kEmpty = BasePacking(false);
  static const disktune::Packing kFour = BasePacking(true);
  disktune::Packing packing = (mode & 2) != 0 ? kFour : kEmpty;
  if (packing.ApplyChanges(*changes).ok() && packing.size() != changes->size) __builtin_trap();
  return 0;
}
