// The one reader of StreamPoints in the client (`points`, `mesh --out`, `render`): it checks that
// the chunks make one whole, consistent stream before anything uses them.
#ifndef DISKTUNE_CLIENT_POINTS_STREAM_H_
#define DISKTUNE_CLIENT_POINTS_STREAM_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "client/connection.h"
#include "disktune/v1/packing_service.pb.h"
#include "grpcpp/grpcpp.h"

namespace disktune::cli {

// The checks on one stream's chunks, apart from the call so that they are testable alone.
class PointsStreamCheck {
 public:
  // False when `chunk` does not continue the stream: its offset is not the count of disks so far,
  // its total or revision differs from an earlier chunk's, or it holds part of a disk (a z list,
  // which surface sessions send, of another length than the disks).
  bool Accept(const disktune::v1::PointsChunk& chunk);

  // After the last chunk: false when the disks received are not the total announced.
  bool Complete() const { return total_ < 0 || disks_ == total_; }

  int64_t disks() const { return disks_; }
  // The stream's revision; -1 before the first chunk.
  int64_t revision() const { return revision_; }

 private:
  int64_t disks_ = 0;
  int64_t total_ = -1;
  int64_t revision_ = -1;
};

// Streams the session's disks, handing each checked chunk to `on_chunk`. DATA_LOSS when the
// stream is inconsistent (the call is cancelled) or ends early; else the call's status.
// `revision`, when given, receives the stream's revision (-1 when no chunk came).
grpc::Status StreamPoints(Client& client, const std::string& name,
                          const std::function<void(const disktune::v1::PointsChunk&)>& on_chunk,
                          int64_t* revision = nullptr);

// The session's centres (x, y, 2 a disk), optionally their radii and their z (surface sessions;
// left empty for planar ones), and their revision.
grpc::Status FetchCenters(Client& client, const std::string& name, std::vector<double>* xy,
                          int64_t* revision, std::vector<double>* radii = nullptr,
                          std::vector<double>* z = nullptr);

}  // namespace disktune::cli

#endif  // DISKTUNE_CLIENT_POINTS_STREAM_H_
