#include "client/output.h"

#include <cstdarg>
#include <cstdio>
#include <fstream>

#include "client/connection.h"
#include "google/protobuf/util/json_util.h"

namespace disktune::cli {

namespace v1 = disktune::v1;

std::string Format(const char* format, ...) {
  char text[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(text, sizeof text, format, args);
  va_end(args);
  return text;
}

void PrintField(const char* label, const std::string& value) {
  std::printf("%-20s %s\n", (std::string(label) + ":").c_str(), value.c_str());
}

void PrintStats(const v1::PackingStats& s) {
  PrintField("disks", std::to_string(s.disk_count()));
  PrintField("density", Format("%.6f", s.density()));
  if (s.fibre_volume_fraction() > 0) {
    PrintField("fibre Vf", Format("%.6f", s.fibre_volume_fraction()));
  }
  PrintField("conflict-free",
             s.conflict_free()
                 ? Format("yes (min distance ratio %.9g >= 1)", s.min_distance_ratio())
                 : Format("NO: %lld conflicting pairs (min distance ratio %.9g < 1)",
                          static_cast<long long>(s.conflict_count()), s.min_distance_ratio()));
  // Surface sessions place the gap in 3D (max_gap_z, 0 on planar ones).
  const std::string at =
      s.max_gap_z() != 0 ? Format("%.9g, %.9g, %.9g", s.max_gap_x(), s.max_gap_y(), s.max_gap_z())
                         : Format("%.9g, %.9g", s.max_gap_x(), s.max_gap_y());
  PrintField("maximal", Format("%s (max gap ratio %.9g %s 1, at %s)", s.maximal() ? "yes" : "NO",
                               s.max_gap_ratio(), s.maximal() ? "<=" : ">", at.c_str()));
  PrintField("revision", std::to_string(s.revision()));
  PrintField("verified in", Format("%.3f s", s.verify_seconds()));
}

std::string DomainSummary(const v1::Domain& d) {
  switch (d.kind_case()) {
    case v1::Domain::kPeriodicSquare:
      return Format("torus, side %.9g", d.periodic_square().side());
    case v1::Domain::kPolygon:
      return Format("polygon (%zu bytes of WKT)", d.polygon().wkt().size());
    case v1::Domain::kSurfaceMesh:
      return Format("surface (%d vertices, %d triangles)",
                    d.surface_mesh().vertex_coordinates_size() / 3,
                    d.surface_mesh().triangle_indices_size() / 3);
    default:
      return "(none)";
  }
}

std::string ToJson(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  std::string json;
  if (!google::protobuf::util::MessageToJsonString(message, &json, options).ok()) {
    return "{}\n";
  }
  return json;
}

void WriteFile(const std::string& path, const std::function<void(std::ostream&)>& write) {
  std::ofstream file(path, std::ios::binary);
  if (!file) throw UsageError{"cannot write the file \"" + path + "\""};
  write(file);
  file.close();
  if (!file) throw UsageError{"writing \"" + path + "\" failed"};
}

}  // namespace disktune::cli
