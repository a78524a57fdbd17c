#include "server/engine/geometry/geometry3.h"

namespace disktune {

Point3 ClosestPointOnTriangle(Point3 p, const Triangle3& t) {
  const Vector3 ab = t.b - t.a;
  const Vector3 ac = t.c - t.a;
  const Vector3 ap = p - t.a;
  const double d1 = Dot(ab, ap);
  const double d2 = Dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return t.a;
  const Vector3 bp = p - t.b;
  const double d3 = Dot(ab, bp);
  const double d4 = Dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return t.b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return t.a + (d1 / (d1 - d3)) * ab;
  const Vector3 cp = p - t.c;
  const double d5 = Dot(ab, cp);
  const double d6 = Dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return t.c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return t.a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return t.b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (t.c - t.b);
  }
  const double denom = 1.0 / (va + vb + vc);
  return t.a + (vb * denom) * ab + (vc * denom) * ac;
}

}  // namespace disktune
