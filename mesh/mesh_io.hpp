#pragma once
// Mesh output: VTU (ParaView) with tagged boundary edges and room for solution fields, and a picture of the
// cross-section (SVG or PNG via cairo) with the tags coloured and the rigid parts drawn. Every file is written
// to a temporary name and renamed, so it appears complete or not at all.
#include <filesystem>
#include <string>
#include <string_view>
#include <map>
#include <vector>

#include "mesh/mesh.hpp"
#include "mesh/quality.hpp"
#include "mesh/rigid.hpp"

namespace diaphragm::mesh {

// ASCII VTU of a mesh: triangles as VTK_QUADRATIC_TRIANGLE (22), quadrilaterals as VTK_BIQUADRATIC_QUAD (28),
// then (optionally) the boundary edges as VTK_QUADRATIC_EDGE (21). Cell data always holds "cell_kind"
// (0 triangle, 1 boundary edge, 2 quadrilateral), "tags" (the edge's tag bit set over Mesh::tag_names, 0 on
// domain elements) and one 0/1 array "tag_<name>" per tag. Points are written as (r, z, 0). Cell arrays
// hold one value per domain element (triangles first, then quadrilaterals).
//
//   VtuWriter w(mesh);
//   w.set_points(deformed);                 // optional: coordinates instead of the reference ones
//   w.add_point_vector("displacement", u);  // one value per node
//   w.add_cell_scalar("von_mises", s);      // one value per domain element (edge cells get 0)
//   w.write("out/step_001.vtu");
//
// Keeps a reference to the mesh, which must outlive the writer. The add_* functions throw
// std::invalid_argument for a wrong number of values or a duplicate or empty name.
class VtuWriter {
 public:
  explicit VtuWriter(const Mesh& mesh);

  VtuWriter& set_points(std::vector<Eigen::Vector2d> points);
  VtuWriter& write_edges(bool on);  // default on
  VtuWriter& add_point_scalar(std::string name, std::vector<double> values);
  VtuWriter& add_point_vector(std::string name, const std::vector<Eigen::Vector2d>& values);  // as (r, z, 0)
  // Any number of components per node / per domain element, values interleaved (node-major).
  VtuWriter& add_point_array(std::string name, int components, std::vector<double> values);
  VtuWriter& add_cell_scalar(std::string name, std::vector<double> values);
  VtuWriter& add_cell_array(std::string name, int components, std::vector<double> values);

  // The encoding: ascii (readable, the default), or appended raw binary compressed with zlib (VTK's
  // vtkZLibDataCompressor, 32 KiB blocks, UInt64 headers; fields in single precision, points in double):
  // what ParaView opens fastest, at a fifth of the size.
  enum class Encoding { ascii, zlib };
  VtuWriter& set_encoding(Encoding e) {
    encoding_ = e;
    return *this;
  }

  std::string to_string() const;
  void write(const std::filesystem::path& path) const;  // throws std::runtime_error on I/O failure

 private:
  struct Array {
    std::string name;
    int components;
    std::vector<double> values;
  };
  void check_name(const std::string& name, const std::vector<Array>& arrays) const;

  const Mesh& mesh_;
  std::vector<Eigen::Vector2d> points_;  // empty: the mesh's nodes
  bool edges_ = true;
  Encoding encoding_ = Encoding::ascii;
  std::vector<Array> point_arrays_, cell_arrays_;
  std::string to_zlib_string() const;
};

// The data arrays of a VTU file this writer wrote (ascii or zlib-appended), by name, as doubles: for tests
// and tools that read our fields back. Throws std::runtime_error naming the file and what is wrong.
std::map<std::string, std::vector<double>> read_vtu_arrays(const std::filesystem::path& path);

struct PictureOptions {
  int width = 1600;           // px for PNG, pt for SVG
  bool draw_elements = true;  // element edges (thin grey); off for very fine meshes
  std::string title;          // drawn at the top when not empty
};

// Picture of the cross-section: elements, boundary edges coloured by tag (a second tag dashed on top), rigid
// parts dashed black with their names, a legend and a scale bar. The format follows the extension (.svg or
// .png); throws std::invalid_argument for another extension, std::runtime_error when cairo fails.
void write_picture(const std::filesystem::path& path, const Mesh& mesh, const std::vector<RigidPart>& rigid,
                   const PictureOptions& options = {});

// Everything `diaphragm mesh` writes into dir (created if missing): STEM.vtu, STEM.svg, STEM.png and
// STEM_quality.txt (format_quality). Returns the paths written.
std::vector<std::filesystem::path> write_mesh_outputs(const std::filesystem::path& dir, std::string_view stem,
                                                      const Mesh& mesh, const QualityReport& quality,
                                                      const std::vector<RigidPart>& rigid,
                                                      const PictureOptions& options = {});

}  // namespace diaphragm::mesh
