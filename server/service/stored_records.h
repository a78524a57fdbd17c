// The byte format of what the durable store keeps of a packing: a record of PackingChanges (a
// revision's change log, or a whole packing as the changes from an empty one: the initial points
// and checkpoints), with a CRC-32, and a digest of a packing's disks that a restored session is
// checked against. The store itself sees only bytes.
#ifndef DISKTUNE_SERVER_SERVICE_STORED_RECORDS_H_
#define DISKTUNE_SERVER_SERVICE_STORED_RECORDS_H_

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "server/engine/packing/packing.h"
#include "server/engine/packing/packing_changes.h"
#include "server/engine/packing/surface_packing.h"

namespace disktune {

// Little-endian: "DTPC", version 1, base size, size, r^2 sum, slot count, then per slot the index
// (bit 31: pinned), x and y (20 bytes), and a CRC-32 of everything before it. `before` is not
// written (replaying needs only `after`).
std::string EncodePackingChanges(const PackingChanges& changes);
// The whole packing as changes from an empty one.
std::string EncodePacking(const Packing& packing);

// Decodes untrusted bytes (a store's record, a fuzzer's input): DATA_LOSS naming what is wrong
// (length, magic, version, checksum, sizes, a slot index or a coordinate out of range), never a
// crash. Whether the changes fit a packing is Packing::ApplyChanges's to check.
absl::StatusOr<PackingChanges> DecodePackingChanges(absl::string_view bytes);

// A digest of the packing's disks (slot, centre bits, pinned flag), order-independent over slots
// so that AdvanceDigest updates it from a slice's changes in O(changes).
uint64_t PackingDigest(const Packing& packing);
uint64_t AdvanceDigest(uint64_t digest, const PackingChanges& changes);

// A surface session's packing (issue 13), always whole (its initial points, a revision or a
// checkpoint): little-endian "DTPC", version 2, the radius, the centre count, then per centre the
// input triangle it lies on (uint32) and x, y, z (28 bytes), and a CRC-32 of everything before it.
// Version 1 records (planar) are untouched: each decoder refuses the other's version by name.
// Variable sizing (packing.radii filled) is written as version 3: the same with each centre's
// radius after its z (36 bytes a centre), the header's radius their smallest; uniform packings
// stay version 2, and both are read.
std::string EncodeSurfacePacking(const SurfacePacking& packing);
// Decodes untrusted bytes as EncodeSurfacePacking wrote them: DATA_LOSS naming what is wrong
// (length, magic, version, checksum, the radius, the count against the bytes that hold the
// centres, which is checked before anything is allocated, a coordinate not finite), never a crash.
// Whether the centres lie on the session's mesh and verify is the restore's to check.
absl::StatusOr<SurfacePacking> DecodeSurfacePacking(absl::string_view bytes);
// A digest of a surface packing: the radius and every centre's index, triangle and coordinate
// bits (and its radius's, when variable).
uint64_t SurfacePackingDigest(const SurfacePacking& packing);

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_STORED_RECORDS_H_
