#include "server/service/stored_records.h"

#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include "absl/strings/str_cat.h"
#include "server/engine/base/random.h"

namespace disktune {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the stored record format is little-endian; add byte swaps for this machine");

constexpr char kMagic[4] = {'D', 'T', 'P', 'C'};
constexpr uint32_t kVersion = 1;         // a planar packing's changes
constexpr uint32_t kSurfaceVersion = 2;  // a whole surface packing
// A whole surface packing with a radius per centre (variable sizing); uniform packings are still
// written as version 2, which every server of issue 13 reads.
constexpr uint32_t kVariableSurfaceVersion = 3;
constexpr size_t kHeaderBytes = 4 + 4 + 8 + 8 + 8 + 8;
constexpr size_t kSlotBytes = 4 + 8 + 8;
constexpr size_t kTrailerBytes = 4;
constexpr uint32_t kPinnedBit = uint32_t{1} << 31;
constexpr size_t kSurfaceHeaderBytes = 4 + 4 + 8 + 8;
constexpr size_t kSurfaceCentreBytes = 4 + 8 + 8 + 8;
constexpr size_t kVariableSurfaceCentreBytes = kSurfaceCentreBytes + 8;

template <typename T>
void Put(char*& out, T value) {
  std::memcpy(out, &value, sizeof(T));
  out += sizeof(T);
}

template <typename T>
T Get(const char*& in) {
  T value;
  std::memcpy(&value, in, sizeof(T));
  in += sizeof(T);
  return value;
}

uint32_t Crc32(const char* data, size_t size) {
  return static_cast<uint32_t>(
      crc32_z(crc32_z(0, nullptr, 0), reinterpret_cast<const Bytef*>(data), size));
}

template <typename SlotFn>
std::string Encode(int64_t base_size, int64_t size, double radius_square_sum, size_t count,
                   SlotFn slot) {
  std::string bytes(kHeaderBytes + count * kSlotBytes + kTrailerBytes, '\0');
  char* out = bytes.data();
  std::memcpy(out, kMagic, 4);
  out += 4;
  Put(out, kVersion);
  Put(out, base_size);
  Put(out, size);
  Put(out, radius_square_sum);
  Put(out, static_cast<uint64_t>(count));
  for (size_t k = 0; k < count; ++k) {
    const DiskSlot s = slot(k);
    Put(out, static_cast<uint32_t>(s.index) | (s.pinned ? kPinnedBit : 0));
    Put(out, s.center.x);
    Put(out, s.center.y);
  }
  Put(out, Crc32(bytes.data(), bytes.size() - kTrailerBytes));
  return bytes;
}

uint64_t SlotHash(int32_t index, Point2 center, bool pinned) {
  uint64_t h = SplitMix64Hash(static_cast<uint64_t>(index) * 2 + (pinned ? 1 : 0));
  h = SplitMix64Hash(h ^ std::bit_cast<uint64_t>(center.x));
  return SplitMix64Hash(h ^ std::bit_cast<uint64_t>(center.y));
}

}  // namespace

std::string EncodePackingChanges(const PackingChanges& changes) {
  return Encode(changes.base_size, changes.size, changes.radius_square_sum, changes.after.size(),
                [&](size_t k) { return changes.after[k]; });
}

std::string EncodePacking(const Packing& packing) {
  return Encode(0, packing.size(), packing.radius_square_sum(), static_cast<size_t>(packing.size()),
                [&](size_t k) {
                  const auto i = static_cast<int32_t>(k);
                  return DiskSlot{i, packing.center(i), packing.pinned(i)};
                });
}

absl::StatusOr<PackingChanges> DecodePackingChanges(absl::string_view bytes) {
  if (bytes.size() < kHeaderBytes + kTrailerBytes) {
    return absl::DataLossError(absl::StrCat("a packing record of ", bytes.size(),
                                            " bytes is shorter than its header (",
                                            kHeaderBytes + kTrailerBytes, ")"));
  }
  const char* in = bytes.data();
  if (std::memcmp(in, kMagic, 4) != 0) {
    return absl::DataLossError("not a packing record (wrong magic bytes)");
  }
  in += 4;
  const auto version = Get<uint32_t>(in);
  if (version == kSurfaceVersion || version == kVariableSurfaceVersion) {
    return absl::DataLossError(absl::StrCat("a surface packing record (version ", version,
                                            ") where a planar packing's changes (version 1) "
                                            "belong"));
  }
  if (version != kVersion) {
    return absl::DataLossError(absl::StrCat("a packing record of version ", version,
                                            "; this server reads versions ", kVersion, ", ",
                                            kSurfaceVersion, " and ", kVariableSurfaceVersion));
  }
  uint32_t stored_crc;
  std::memcpy(&stored_crc, bytes.data() + bytes.size() - kTrailerBytes, sizeof stored_crc);
  if (Crc32(bytes.data(), bytes.size() - kTrailerBytes) != stored_crc) {
    return absl::DataLossError("a packing record fails its checksum (CRC-32)");
  }
  PackingChanges changes;
  changes.base_size = Get<int64_t>(in);
  changes.size = Get<int64_t>(in);
  changes.radius_square_sum = Get<double>(in);
  const auto count = Get<uint64_t>(in);
  constexpr int64_t kMaxSlots = std::numeric_limits<int32_t>::max();
  if (changes.base_size < 0 || changes.base_size > kMaxSlots || changes.size < 0 ||
      changes.size > kMaxSlots) {
    return absl::DataLossError(absl::StrCat("a packing record with sizes ", changes.base_size,
                                            " -> ", changes.size, " out of range"));
  }
  if (!std::isfinite(changes.radius_square_sum) || changes.radius_square_sum < 0) {
    return absl::DataLossError("a packing record with a radius sum not finite or negative");
  }
  const size_t payload = bytes.size() - kHeaderBytes - kTrailerBytes;
  if (count > static_cast<uint64_t>(changes.size) || payload != count * kSlotBytes) {
    return absl::DataLossError(
        absl::StrCat("a packing record of ", count, " slots holds ", payload, " bytes of them"));
  }
  changes.after.resize(count);
  for (DiskSlot& slot : changes.after) {
    const auto word = Get<uint32_t>(in);
    slot.index = static_cast<int32_t>(word & ~kPinnedBit);
    slot.pinned = (word & kPinnedBit) != 0;
    slot.center.x = Get<double>(in);
    slot.center.y = Get<double>(in);
    if (slot.index >= changes.size) {
      return absl::DataLossError(absl::StrCat("a packing record names slot ", slot.index,
                                              " of a packing of ", changes.size, " disks"));
    }
    if (!std::isfinite(slot.center.x) || !std::isfinite(slot.center.y)) {
      return absl::DataLossError(
          absl::StrCat("a packing record has a centre not finite at slot ", slot.index));
    }
  }
  return changes;
}

uint64_t PackingDigest(const Packing& packing) {
  uint64_t digest = 0;
  for (int32_t i = 0; i < packing.size(); ++i) {
    digest += SlotHash(i, packing.center(i), packing.pinned(i));
  }
  return digest;
}

uint64_t AdvanceDigest(uint64_t digest, const PackingChanges& changes) {
  for (const DiskSlot& s : changes.before) digest -= SlotHash(s.index, s.center, s.pinned);
  for (const DiskSlot& s : changes.after) digest += SlotHash(s.index, s.center, s.pinned);
  return digest;
}

std::string EncodeSurfacePacking(const SurfacePacking& packing) {
  const bool variable = packing.variable();
  size_t count = std::min(packing.centres.size(), packing.triangles.size());
  if (variable) count = std::min(count, packing.radii.size());
  const size_t centre_bytes = variable ? kVariableSurfaceCentreBytes : kSurfaceCentreBytes;
  std::string bytes(kSurfaceHeaderBytes + count * centre_bytes + kTrailerBytes, '\0');
  char* out = bytes.data();
  std::memcpy(out, kMagic, 4);
  out += 4;
  Put(out, variable ? kVariableSurfaceVersion : kSurfaceVersion);
  Put(out, packing.radius);
  Put(out, static_cast<uint64_t>(count));
  for (size_t k = 0; k < count; ++k) {
    Put(out, static_cast<uint32_t>(packing.triangles[k]));
    Put(out, packing.centres[k].x);
    Put(out, packing.centres[k].y);
    Put(out, packing.centres[k].z);
    if (variable) Put(out, packing.radii[k]);
  }
  Put(out, Crc32(bytes.data(), bytes.size() - kTrailerBytes));
  return bytes;
}

absl::StatusOr<SurfacePacking> DecodeSurfacePacking(absl::string_view bytes) {
  if (bytes.size() < kSurfaceHeaderBytes + kTrailerBytes) {
    return absl::DataLossError(absl::StrCat("a surface packing record of ", bytes.size(),
                                            " bytes is shorter than its header (",
                                            kSurfaceHeaderBytes + kTrailerBytes, ")"));
  }
  const char* in = bytes.data();
  if (std::memcmp(in, kMagic, 4) != 0) {
    return absl::DataLossError("not a packing record (wrong magic bytes)");
  }
  in += 4;
  const auto version = Get<uint32_t>(in);
  if (version == kVersion) {
    return absl::DataLossError(
        "a planar packing record (version 1) where a surface packing (version 2 or 3) belongs");
  }
  if (version != kSurfaceVersion && version != kVariableSurfaceVersion) {
    return absl::DataLossError(absl::StrCat("a packing record of version ", version,
                                            "; this server reads versions ", kVersion, ", ",
                                            kSurfaceVersion, " and ", kVariableSurfaceVersion));
  }
  const bool variable = version == kVariableSurfaceVersion;
  const size_t centre_bytes = variable ? kVariableSurfaceCentreBytes : kSurfaceCentreBytes;
  uint32_t stored_crc;
  std::memcpy(&stored_crc, bytes.data() + bytes.size() - kTrailerBytes, sizeof stored_crc);
  if (Crc32(bytes.data(), bytes.size() - kTrailerBytes) != stored_crc) {
    return absl::DataLossError("a surface packing record fails its checksum (CRC-32)");
  }
  SurfacePacking packing;
  packing.radius = Get<double>(in);
  if (!std::isfinite(packing.radius) || !(packing.radius > 0)) {
    return absl::DataLossError("a surface packing record with a radius not finite and positive");
  }
  const auto count = Get<uint64_t>(in);
  const size_t payload = bytes.size() - kSurfaceHeaderBytes - kTrailerBytes;
  // Checked before allocating: the count must be what the bytes hold.
  if (count > static_cast<uint64_t>(std::numeric_limits<int32_t>::max()) ||
      payload % centre_bytes != 0 || count != payload / centre_bytes) {
    return absl::DataLossError(absl::StrCat("a surface packing record of ", count,
                                            " centres holds ", payload, " bytes of them"));
  }
  packing.centres.resize(count);
  packing.triangles.resize(count);
  if (variable) packing.radii.resize(count);
  for (size_t k = 0; k < count; ++k) {
    const auto triangle = Get<uint32_t>(in);
    Point3& c = packing.centres[k];
    c.x = Get<double>(in);
    c.y = Get<double>(in);
    c.z = Get<double>(in);
    if (variable) {
      const double r = Get<double>(in);
      if (!std::isfinite(r) || !(r > 0)) {
        return absl::DataLossError(absl::StrCat(
            "a surface packing record has a radius not finite and positive at centre ", k));
      }
      packing.radii[k] = r;
    }
    if (triangle > static_cast<uint32_t>(std::numeric_limits<int32_t>::max())) {
      return absl::DataLossError(
          absl::StrCat("a surface packing record names triangle ", triangle, " at centre ", k));
    }
    packing.triangles[k] = static_cast<int32_t>(triangle);
    if (!std::isfinite(c.x) || !std::isfinite(c.y) || !std::isfinite(c.z)) {
      return absl::DataLossError(
          absl::StrCat("a surface packing record has a centre not finite at ", k));
    }
  }
  if (variable) {
    if (count == 0) {
      return absl::DataLossError("a variable surface packing record without a centre");
    }
    const double smallest = *std::min_element(packing.radii.begin(), packing.radii.end());
    if (smallest != packing.radius) {
      return absl::DataLossError(absl::StrCat("a variable surface packing record whose radius ",
                                              packing.radius, " is not its smallest, ", smallest));
    }
  }
  return packing;
}

uint64_t SurfacePackingDigest(const SurfacePacking& packing) {
  uint64_t digest = SplitMix64Hash(std::bit_cast<uint64_t>(packing.radius));
  const size_t count = std::min(packing.centres.size(), packing.triangles.size());
  for (size_t k = 0; k < count; ++k) {
    const Point3 c = packing.centres[k];
    uint64_t h = SplitMix64Hash(static_cast<uint64_t>(k) * 0x9e3779b97f4a7c15ULL ^
                                static_cast<uint64_t>(static_cast<uint32_t>(packing.triangles[k])));
    h = SplitMix64Hash(h ^ std::bit_cast<uint64_t>(c.x));
    h = SplitMix64Hash(h ^ std::bit_cast<uint64_t>(c.y));
    h = SplitMix64Hash(h ^ std::bit_cast<uint64_t>(c.z));
    // Variable sizing: the radius too (a uniform packing's digest is unchanged).
    if (k < packing.radii.size()) h = SplitMix64Hash(h ^ std::bit_cast<uint64_t>(packing.radii[k]));
    digest += h;
  }
  return digest;
}

}  // namespace disktune
