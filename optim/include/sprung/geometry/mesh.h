// Triangle meshes: plain storage, file reading/writing, validity checks.
// All coordinates are in metres. Mesh files carry no units: readers take a
// `scale` (metres per file unit, 1e-3 for the usual mm CAD exports) and
// writers a `scale` (file units per metre, 1e3 to write mm).
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace sprung::geometry {

/// Indexed triangle mesh, coordinates in metres. Faces are counter-clockwise
/// seen from outside (outward normals) for a valid closed mesh.
struct TriMesh {
  std::vector<Eigen::Vector3d> vertices;    ///< m
  std::vector<std::array<int, 3>> faces;    ///< vertex indices
  /// Optional per-vertex part label: index into label_names, or -1 (none).
  /// Empty when the mesh carries no labels.
  std::vector<int> vertex_labels;
  std::vector<std::string> label_names;     ///< e.g. "stator", "cylinder head"

  bool HasLabels() const { return !vertex_labels.empty() && !label_names.empty(); }
  /// Appends `other` (its labels are mapped by name into this mesh's labels).
  void Append(const TriMesh& other);
};

/// Axis-aligned bounding box, m.
struct Box3 {
  Eigen::Vector3d min = Eigen::Vector3d::Constant(1e300);
  Eigen::Vector3d max = Eigen::Vector3d::Constant(-1e300);
};
Box3 BoundingBox(const TriMesh& mesh);

/// Signed enclosed volume, m^3 (positive for a closed, outward-oriented mesh).
double SignedVolume(const TriMesh& mesh);
/// Surface area, m^2.
double SurfaceArea(const TriMesh& mesh);

/// Reads a mesh from .stl (ascii or binary), .off, .obj or .ply (ascii or
/// binary little/big endian); polygons are fan-triangulated, identical STL
/// corner points are merged. PLY files may carry an int vertex property
/// "label" (written by WriteMesh for labelled meshes).
/// @param scale metres per file unit (1e-3 for a file in mm)
/// Throws InputError naming the file and the place for unreadable content.
TriMesh ReadMesh(const std::filesystem::path& path, double scale);

/// ReadMesh with a disk cache of the parsed mesh in `cache_dir`
/// (MeshReadCacheDir(); empty: ReadMesh itself): the file's bytes are read
/// and hashed (a 128-bit hash of the bytes, the extension, the scale and a
/// reader version), and a record of the same key gives the mesh without
/// parsing a number (0.5 ms instead of 5 ms for the household meshes).
/// A record is accepted only when its header (magic, byte order, version,
/// key) and the checksum of its data match and the mesh it holds is one
/// ReadMesh can return (faces, indices in range, finite coordinates, a
/// label per vertex or none); otherwise the file is parsed and the record
/// rewritten. Only meshes that parse are recorded, so the errors are
/// ReadMesh's. The mesh returned is the one ReadMesh returns, bit for bit.
/// `from_cache` (optional): set to whether the record gave it.
TriMesh ReadMeshCached(const std::filesystem::path& path, double scale, const std::filesystem::path& cache_dir,
                       bool* from_cache = nullptr);

/// Folder of the parsed-mesh records: $SPRUNG_CACHE_DIR/meshes
/// (SPRUNG_CACHE_DIR empty or "off": none), else $XDG_CACHE_HOME/sprung/meshes,
/// else $HOME/.cache/sprung/meshes; empty path = no cache.
std::filesystem::path MeshReadCacheDir();

/// Writes a mesh, format by extension: .stl (binary), .off, .obj, .ply
/// (ascii, with "label" property if labelled), .vtk (legacy PolyData ascii).
/// @param scale file units per metre (1e3 writes mm)
/// Atomic (name.tmp then rename). Throws InputError for an unknown extension.
void WriteMesh(const std::filesystem::path& path, const TriMesh& mesh, double scale);

/// Result of CheckMesh. Each problem is one human-readable line.
struct MeshCheck {
  int border_edges = 0;          ///< edges with one face: mesh not closed
  int non_manifold_edges = 0;    ///< edges with more than two faces
  int non_manifold_vertices = 0; ///< vertices whose faces do not form one fan
  int inconsistent_edges = 0;    ///< edges traversed twice in the same direction
  int degenerate_faces = 0;      ///< repeated indices or area < 1e-12 * diag^2
  int bad_indices = 0;           ///< face indices out of range
  int self_intersections = -1;   ///< -1: not checked (mesh not manifold)
  double volume_m3 = 0.0;        ///< signed volume
  bool outward = false;          ///< volume > 0
  std::vector<std::string> problems;
  bool ok() const { return problems.empty(); }
};

/// Checks closedness, manifoldness, consistent and outward orientation,
/// degenerate faces and self-intersections (CGAL, exact predicates).
/// @param name used in the problem lines (usually the file name)
MeshCheck CheckMesh(const TriMesh& mesh, const std::string& name);

/// Throws InputError "mesh '<name>': 12 border edges: not closed; ..." when
/// CheckMesh finds problems. Meshes that are a union of several closed
/// components (see meshgen.h) are checked as a whole: pass
/// `allow_component_overlap` to check self-intersection per connected
/// component only.
/// Validated-mesh cache: a mesh that passes is recorded in
/// MeshCheckCacheDir() under a 128-bit hash of its content (every coordinate and
/// face index, the mode and a check version); the same content passes
/// again without the checks, in this process or a later one. Only passes
/// are recorded: a mesh never checked before (any change of a coordinate)
/// is checked in full and a bad mesh always gets its message.
void RequireValid(const TriMesh& mesh, const std::string& name,
                  bool allow_component_overlap = false);

/// Folder of the validated-mesh records: $SPRUNG_CACHE_DIR/mesh-checks
/// (SPRUNG_CACHE_DIR empty or "off": no cache, every call checks), else
/// $XDG_CACHE_HOME/sprung/mesh-checks, else $HOME/.cache/sprung/mesh-checks;
/// empty path = no cache. Unwritable folders only cost the time.
std::filesystem::path MeshCheckCacheDir();

/// Throws InputError when the pump unit (block frame, reference pose = shell
/// frame) is not inside the shell: names the number of pump vertices outside
/// and the worst one (coordinates in mm), or that the surfaces intersect.
void RequirePumpInsideShell(const TriMesh& pump, const std::string& pump_name,
                            const TriMesh& shell, const std::string& shell_name);

/// Connected components (by shared vertices); returns component id per face.
std::vector<int> FaceComponents(const TriMesh& mesh, int* count);

}  // namespace sprung::geometry
