#pragma once
// Cross-sections from CAD: the subset of DXF (AutoCAD's Drawing Exchange Format, ASCII) a section drawing
// uses — LINE, ARC, LWPOLYLINE with bulges, SPLINE — read into the edges a Profile is made of. Debian has no
// maintained C++ DXF library (libdxflib is unpackaged since Debian 10; LibreCAD and QCAD carry their own), so
// this is a small reader of that subset, fuzzed like the other readers. Units: the drawing's ($INSUNITS) or
// the caller's; mm out.
//
// A DXF file is a sequence of (group code, value) line pairs; the ENTITIES section holds one entity per
// "0 / TYPE" pair. Codes read: 8 layer, 62 colour (ACI), 10/20 (11/21) points, 40 radius (ARC) or knots
// (SPLINE), 41 weights, 42 bulge, 50/51 angles (degrees, counter-clockwise), 70 flags, 71 degree.
// Everything else (3-D coordinates, other entities, other sections) is skipped; a point off the z = 0 plane or
// an entity with a non-default extrusion direction is an error (the section must be drawn in plan).
#include <istream>
#include <map>
#include <string>
#include <vector>

#include "mesh/geometry.hpp"

namespace diaphragm::mesh {

struct DxfEdge {
  Edge edge;            // a straight segment or an arc (radius > 0: counter-clockwise about its centre)
  std::string layer;    // as in the drawing
  int colour = 256;     // ACI number; 256 = by layer
  std::string entity;   // "LINE at line 120", for messages
};

struct DxfDrawing {
  std::vector<DxfEdge> edges;  // every LINE, ARC, polyline segment and flattened SPLINE chord, in file order
  int insunits = 0;            // $INSUNITS (0: not given; 1 inch, 4 mm, 5 cm, 6 m)
};

// Throws ConfigError "SOURCE:LINE: ENTITY: problem" for malformed group codes or values, an unsupported
// spline, points off the plane, an empty ENTITIES section. `spline_tolerance_mm` bounds the flattened
// spline's chord error (in the drawing's units).
DxfDrawing read_dxf(std::istream& in, const std::string& source, double spline_tolerance = 1e-3);

struct DxfProfileOptions {
  std::string layer;                                   // only this layer ("": all)
  double scale = 1;                                    // drawing units to mm
  std::map<std::string, RoleSet> tags_by_layer;        // else a layer named "wetted+contact" gives those roles
  std::map<int, RoleSet> tags_by_colour;               // checked before the layer's
};

// The closed chain of the selected edges, ordered end to start (each edge reversed where needed, as drawn
// in either direction), tagged, scaled to mm. Throws ConfigError naming the source and the entity for an
// edge without roles, a chain that does not close or branches (an end shared by three edges), edges left over
// (a second loop).
Profile profile_from_dxf(const DxfDrawing& d, const DxfProfileOptions& o, const std::string& source);

// The section as a DXF of LINE and ARC entities, each edge on a layer named by its roles ("wetted+contact"),
// in mm ($INSUNITS 4): what a test or a user hands to a CAD program.
std::string write_dxf(const Profile& p);

}  // namespace diaphragm::mesh
