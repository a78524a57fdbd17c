// The CGAL types more than one engine source builds: the one kernel (Epick) and the periodic
// Delaunay triangulation of the flat torus with an index per vertex. Internal: included only by the
// .cc files allowed to pay for CGAL's headers (tests/engine/engine_layering_test.py), never by a
// public engine header.
#ifndef DISKTUNE_SERVER_ENGINE_GEOMETRY_CGAL_TRIANGULATIONS_H_
#define DISKTUNE_SERVER_ENGINE_GEOMETRY_CGAL_TRIANGULATIONS_H_

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Periodic_2_Delaunay_triangulation_2.h>
#include <CGAL/Periodic_2_Delaunay_triangulation_traits_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <cstdint>

namespace disktune::cgal {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;

// Vertex info: the disk's index in the packing.
using PeriodicTraits = CGAL::Periodic_2_Delaunay_triangulation_traits_2<Kernel>;
using PeriodicVb = CGAL::Triangulation_vertex_base_with_info_2<
    int32_t, PeriodicTraits, CGAL::Periodic_2_triangulation_vertex_base_2<PeriodicTraits>>;
using PeriodicTds = CGAL::Triangulation_data_structure_2<
    PeriodicVb, CGAL::Periodic_2_triangulation_face_base_2<PeriodicTraits>>;
using PeriodicDelaunay = CGAL::Periodic_2_Delaunay_triangulation_2<PeriodicTraits, PeriodicTds>;

}  // namespace disktune::cgal

#endif  // DISKTUNE_SERVER_ENGINE_GEOMETRY_CGAL_TRIANGULATIONS_H_
