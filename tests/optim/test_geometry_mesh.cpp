// Mesh IO, checks, distance and the mesh generator.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <functional>
#include <unistd.h>

#include "sprung/errors.h"
#include "sprung/geometry/distance.h"
#include "sprung/geometry/gap.h"
#include "sprung/geometry/mesh.h"
#include "sprung/geometry/meshgen.h"

namespace sg = sprung::geometry;
using Eigen::Vector3d;

namespace {

std::filesystem::path TmpDir() {
  auto d = std::filesystem::temp_directory_path() / ("sprung_geometry_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  return d;
}

sg::TriMesh UnitBox() { return sg::MakeBox(Vector3d(0, 0, 0), Vector3d(0.1, 0.2, 0.3), 0.05); }

std::string ThrownMessage(const std::function<void()>& f) {
  try {
    f();
  } catch (const sprung::InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(GeometryMesh, BoxIsValidWithExactVolume) {
  sg::TriMesh box = UnitBox();
  sg::MeshCheck c = sg::CheckMesh(box, "box");
  EXPECT_TRUE(c.ok()) << (c.problems.empty() ? "" : c.problems[0]);
  EXPECT_EQ(c.self_intersections, 0);
  EXPECT_NEAR(c.volume_m3, 0.1 * 0.2 * 0.3, 1e-15);
  EXPECT_NEAR(sg::SurfaceArea(box), 2 * (0.02 + 0.03 + 0.06), 1e-14);
}

TEST(GeometryMesh, RoundTripAllFormatsInMillimetres) {
  const sg::TriMesh box = UnitBox();
  const auto dir = TmpDir();
  for (const char* ext : {".off", ".stl", ".obj", ".ply"}) {
    const auto path = dir / (std::string("box") + ext);
    sg::WriteMesh(path, box, 1e3);
    sg::TriMesh back = sg::ReadMesh(path, 1e-3);
    EXPECT_EQ(back.faces.size(), box.faces.size()) << ext;
    EXPECT_EQ(back.vertices.size(), box.vertices.size()) << ext;  // STL corners merged
    EXPECT_NEAR(sg::SignedVolume(back), 6e-3, 1e-9) << ext;        // float STL: ~1e-7 rel
    EXPECT_TRUE(sg::CheckMesh(back, ext).ok()) << ext;
  }
}

TEST(GeometryMesh, ReadsBinaryPlyBigEndianAndAsciiStl) {
  const auto dir = TmpDir();
  // Tetrahedron, binary big endian, float coordinates (mm), uchar/int list.
  const float pts[4][3] = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {0, 0, 10}};
  const int tris[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  std::string data = "ply\nformat binary_big_endian 1.0\nelement vertex 4\nproperty float x\n"
                     "property float y\nproperty float z\nelement face 4\n"
                     "property list uchar int vertex_indices\nend_header\n";
  auto put_be = [&](const void* p, int n) {
    const char* c = static_cast<const char*>(p);
    for (int i = n - 1; i >= 0; --i) data.push_back(c[i]);
  };
  for (auto& p : pts) for (float v : p) put_be(&v, 4);
  for (auto& t : tris) {
    data.push_back(3);
    for (int v : t) put_be(&v, 4);
  }
  { std::ofstream(dir / "tet.ply", std::ios::binary) << data; }
  sg::TriMesh tet = sg::ReadMesh(dir / "tet.ply", 1e-3);
  ASSERT_EQ(tet.vertices.size(), 4u);
  EXPECT_NEAR(sg::SignedVolume(tet), 1e-6 / 6.0, 1e-18);
  EXPECT_TRUE(sg::CheckMesh(tet, "tet").ok());
  {
    std::ofstream os(dir / "tri.stl");
    os << "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
          "endloop\nendfacet\nendsolid t\n";
  }
  sg::TriMesh tri = sg::ReadMesh(dir / "tri.stl", 1.0);
  EXPECT_EQ(tri.faces.size(), 1u);
  EXPECT_EQ(sg::CheckMesh(tri, "tri").border_edges, 3);
}

// OFF and ascii PLY are read with std::from_chars (mesh_io.cpp): the same
// numbers and messages as the istream reading they replace: comments,
// blank lines, CRLF, counts on the magic line, '+' signs and exponents;
// "nan" and truncated lines rejected with their line.
TEST(GeometryMesh, AsciiReadersAcceptCommentsSignsExponentsAndCrlf) {
  const auto dir = TmpDir();
  {
    std::ofstream(dir / "tet.off", std::ios::binary)
        << "# a tetrahedron\nOFF 4 4 0\r\n+0 0 0 # origin\r\n1e1 0 0\n\n0 10.0 -0\n0 0 +1E+1\n"
           "3 0 2 1\n3 0 1 3\r\n3 0 3 2\n3 1 2 3\n";
  }
  const sg::TriMesh tet = sg::ReadMesh(dir / "tet.off", 1e-3);
  ASSERT_EQ(tet.vertices.size(), 4u);
  ASSERT_EQ(tet.faces.size(), 4u);
  EXPECT_EQ(tet.vertices[1], Eigen::Vector3d(1e-2, 0, 0));
  EXPECT_EQ(tet.vertices[3], Eigen::Vector3d(0, 0, 1e-2));
  EXPECT_NEAR(sg::SignedVolume(tet), 1e-6 / 6.0, 1e-20);
  EXPECT_TRUE(sg::CheckMesh(tet, "tet").ok());
  const auto message = [&](const std::string& name, const std::string& text) {
    { std::ofstream(dir / name, std::ios::binary) << text; }
    return ThrownMessage([&] { sg::ReadMesh(dir / name, 1.0); });
  };
  std::string msg = message("short.off", "OFF\n3 1 0\n0 0 0\n1 0\n0 1 0\n3 0 1 2\n");
  EXPECT_NE(msg.find("line 4: expected 3 vertex coordinates"), std::string::npos) << msg;
  msg = message("nan.off", "OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n");
  EXPECT_NE(msg.find("line 4: expected 3 vertex coordinates"), std::string::npos) << msg;
  msg = message("face.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1\n");
  EXPECT_NE(msg.find("line 6: face has fewer than 3 indices"), std::string::npos) << msg;
  // An absurd count is a message, not an allocation failure.
  msg = message("counts.off", "OFF\n999999999999 999999999999 0\n0 0 0\n");
  EXPECT_NE(msg.find("file ends after 1 of 999999999999 vertices"), std::string::npos) << msg;
  // Ascii PLY with labels: the same numbers, and a non-number named.
  const std::string header =
      "ply\nformat ascii 1.0\ncomment label 0 body\nelement vertex 4\nproperty double x\n"
      "property double y\nproperty double z\nproperty int label\nelement face 4\n"
      "property list uchar int vertex_indices\nend_header\n";
  {
    std::ofstream(dir / "tet.ply", std::ios::binary)
        << header << "0 0 0 0\n1e1 0 0 0\r\n0 +10 0 0\n0 0 10.000 0\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  }
  const sg::TriMesh ply = sg::ReadMesh(dir / "tet.ply", 1e-3);
  EXPECT_EQ(ply.vertices, tet.vertices);
  EXPECT_EQ(ply.faces, tet.faces);
  ASSERT_EQ(ply.label_names.size(), 1u);
  EXPECT_EQ(ply.label_names[0], "body");
  EXPECT_EQ(ply.vertex_labels, std::vector<int>(4, 0));
  msg = message("bad.ply", header + "0 0 0 0\n1 0 0 0\n0 x 0 0\n");
  EXPECT_NE(msg.find("ascii PLY data ends early or has a non-number"), std::string::npos) << msg;
  // The shipped household pump unit: its OFF and its labelled PLY are the
  // same mesh.
  const auto meshes = std::filesystem::path(SPRUNG_SOURCE_DIR) / "cases/household-r600a/meshes";
  const sg::TriMesh off = sg::ReadMesh(meshes / "pump_unit.off", 1e-3);
  const sg::TriMesh labelled = sg::ReadMesh(meshes / "pump_unit.ply", 1e-3);
  EXPECT_EQ(off.vertices.size(), 8478u);
  EXPECT_EQ(off.faces.size(), 16904u);
  EXPECT_EQ(off.vertices, labelled.vertices);
  EXPECT_EQ(off.faces, labelled.faces);
}

TEST(GeometryMesh, ReadErrorsNameTheFileAndProblem) {
  const auto dir = TmpDir();
  EXPECT_NE(ThrownMessage([&] { sg::ReadMesh(dir / "missing.off", 1e-3); }).find("missing.off': file does not exist"),
            std::string::npos);
  { std::ofstream(dir / "bad.off") << "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n"; }
  std::string msg = ThrownMessage([&] { sg::ReadMesh(dir / "bad.off", 1e-3); });
  EXPECT_NE(msg.find("bad.off"), std::string::npos) << msg;
  EXPECT_NE(msg.find("line 6: vertex index 7 out of range"), std::string::npos) << msg;
  { std::ofstream(dir / "x.xyz") << "1 2 3\n"; }
  EXPECT_NE(ThrownMessage([&] { sg::ReadMesh(dir / "x.xyz", 1.0); }).find("unknown mesh format"), std::string::npos);
  EXPECT_NE(ThrownMessage([&] { sg::ReadMesh(dir / "bad.off", -1.0); }).find("scale"), std::string::npos);
}

// ReadMeshCached: the parsed mesh from its record is ReadMesh's, bit for
// bit; a damaged record, a changed file or another scale is parsed again;
// errors are ReadMesh's.
TEST(GeometryMesh, ParsedMeshCacheGivesReadMeshsMesh) {
  const auto cache = TmpDir() / "parsed-cache";
  std::filesystem::remove_all(cache);
  const auto meshes = std::filesystem::path(SPRUNG_SOURCE_DIR) / "cases/household-r600a/meshes";
  const auto same = [](const sg::TriMesh& a, const sg::TriMesh& b) {
    ASSERT_EQ(a.vertices.size(), b.vertices.size());
    EXPECT_EQ(0, std::memcmp(a.vertices.data(), b.vertices.data(), a.vertices.size() * sizeof(a.vertices[0])));
    EXPECT_EQ(a.faces, b.faces);
    EXPECT_EQ(a.vertex_labels, b.vertex_labels);
    EXPECT_EQ(a.label_names, b.label_names);
  };
  for (const char* name : {"pump_unit.ply", "shell.off"}) {
    const sg::TriMesh ref = sg::ReadMesh(meshes / name, 1e-3);
    bool hit = true;
    same(sg::ReadMeshCached(meshes / name, 1e-3, cache, &hit), ref);
    EXPECT_FALSE(hit);  // parsed, recorded
    same(sg::ReadMeshCached(meshes / name, 1e-3, cache, &hit), ref);
    EXPECT_TRUE(hit);
    same(sg::ReadMeshCached(meshes / name, 1e-3, std::filesystem::path(), &hit), ref);  // no cache
    EXPECT_FALSE(hit);
    const sg::TriMesh metres = sg::ReadMesh(meshes / name, 1.0);
    same(sg::ReadMeshCached(meshes / name, 1.0, cache, &hit), metres);  // another scale: another record
    EXPECT_FALSE(hit);
  }
  EXPECT_TRUE(sg::ReadMeshCached(meshes / "pump_unit.ply", 1e-3, cache).HasLabels());
  // One byte of every record's data changed: refused (checksum), parsed
  // again, rewritten.
  int records = 0;
  for (const auto& e : std::filesystem::directory_iterator(cache)) {
    ++records;
    std::fstream f(e.path(), std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(-9, std::ios::end);
    const char byte = static_cast<char>(f.get() ^ 0x01);
    f.seekp(-9, std::ios::end);
    f.put(byte);
  }
  EXPECT_EQ(records, 4);
  bool hit = true;
  same(sg::ReadMeshCached(meshes / "shell.off", 1e-3, cache, &hit), sg::ReadMesh(meshes / "shell.off", 1e-3));
  EXPECT_FALSE(hit);
  sg::ReadMeshCached(meshes / "shell.off", 1e-3, cache, &hit);
  EXPECT_TRUE(hit);
  // A file changed in one digit: another key, parsed.
  const auto dir = TmpDir();
  const std::string off = "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  { std::ofstream(dir / "tet.off") << off; }
  const sg::TriMesh tet = sg::ReadMeshCached(dir / "tet.off", 1e-3, cache, &hit);
  EXPECT_FALSE(hit);
  { std::ofstream(dir / "tet.off") << std::string(off).replace(off.find("0 0 1"), 5, "0 0 2"); }
  const sg::TriMesh taller = sg::ReadMeshCached(dir / "tet.off", 1e-3, cache, &hit);
  EXPECT_FALSE(hit);
  EXPECT_EQ(taller.vertices[3].z(), 2e-3);
  EXPECT_EQ(tet.vertices[3].z(), 1e-3);
  // Errors: ReadMesh's, and a bad file is never recorded.
  { std::ofstream(dir / "bad.off") << "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n"; }
  for (int pass = 0; pass < 2; ++pass)
    EXPECT_NE(ThrownMessage([&] { sg::ReadMeshCached(dir / "bad.off", 1e-3, cache); }).find("line 6: vertex index 7 out of range"),
              std::string::npos);
  EXPECT_NE(ThrownMessage([&] { sg::ReadMeshCached(dir / "missing.off", 1e-3, cache); }).find("file does not exist"),
            std::string::npos);
  std::filesystem::remove_all(cache);
}

// RequireValid's validated-mesh cache: only meshes that passed are recorded,
// under their exact content and mode; anything else gets the full checks.
TEST(GeometryMesh, ValidatedMeshCacheSkipsOnlyIdenticalMeshesThatPassed) {
  const char* old_env = std::getenv("SPRUNG_CACHE_DIR");
  const std::string saved = old_env ? old_env : "";
  const auto cache = TmpDir() / "cache";
  std::filesystem::remove_all(cache);
  ::setenv("SPRUNG_CACHE_DIR", cache.c_str(), 1);
  const auto dir = sg::MeshCheckCacheDir();
  EXPECT_EQ(dir, cache / "mesh-checks");
  EXPECT_EQ(sg::GapCacheDir(), cache / "gap-context");  // the gap context's cache beside it
  EXPECT_EQ(sg::MeshReadCacheDir(), cache / "meshes");   // and the parsed meshes'
  auto first_line = [](const std::filesystem::path& f) {
    std::ifstream in(f);
    std::string l;
    std::getline(in, l);
    return l;
  };
  auto records = [&] {
    int n = 0;
    if (std::filesystem::exists(dir))
      for (const auto& e : std::filesystem::directory_iterator(dir)) n += e.path().extension() == ".ok";
    return n;
  };
  const sg::TriMesh box = UnitBox();
  EXPECT_NO_THROW(sg::RequireValid(box, "box"));
  ASSERT_EQ(records(), 1);
  EXPECT_NO_THROW(sg::RequireValid(box, "box"));  // from the record
  EXPECT_EQ(records(), 1);
  const auto record = std::filesystem::directory_iterator(dir)->path();
  std::string line = first_line(record);
  EXPECT_EQ(line.rfind("sprung mesh check 1: passed, " + std::to_string(box.vertices.size()) +
                           " vertices, " + std::to_string(box.faces.size()) + " faces,",
                       0),
            0u)
      << line;

  // A changed mesh is a new content: checked in full, its problem reported.
  sg::TriMesh flipped = box;
  std::swap(flipped.faces[5][1], flipped.faces[5][2]);
  for (int pass = 0; pass < 2; ++pass)
    EXPECT_NE(ThrownMessage([&] { sg::RequireValid(flipped, "flipped"); }).find("flipped faces"),
              std::string::npos);
  sg::TriMesh moved = box;
  moved.vertices[0].x() += 1e-12;  // one coordinate by 1e-12 m: not the recorded content
  EXPECT_NO_THROW(sg::RequireValid(moved, "moved"));
  EXPECT_EQ(records(), 2);

  // The mode is part of the content: a pass with component overlap allowed
  // does not let the same mesh pass without it.
  sg::TriMesh two = box;
  two.Append(sg::MakeBox(Vector3d(0.05, 0.05, 0.05), Vector3d(0.2, 0.3, 0.4), 0.05));
  EXPECT_NO_THROW(sg::RequireValid(two, "two", /*allow_component_overlap=*/true));
  EXPECT_EQ(records(), 3);
  for (int pass = 0; pass < 2; ++pass)
    EXPECT_NE(ThrownMessage([&] { sg::RequireValid(two, "two"); }).find("self-intersecting"),
              std::string::npos);
  EXPECT_EQ(records(), 3);

  // A damaged record is not trusted: the mesh is checked again and the
  // record rewritten.
  { std::ofstream(record) << "garbage\n"; }
  EXPECT_NO_THROW(sg::RequireValid(box, "box"));
  line = first_line(record);
  EXPECT_EQ(line.rfind("sprung mesh check 1: passed", 0), 0u) << line;

  ::setenv("SPRUNG_CACHE_DIR", "off", 1);
  EXPECT_TRUE(sg::MeshCheckCacheDir().empty());
  EXPECT_TRUE(sg::GapCacheDir().empty());
  EXPECT_TRUE(sg::MeshReadCacheDir().empty());
  if (old_env)
    ::setenv("SPRUNG_CACHE_DIR", saved.c_str(), 1);
  else
    ::unsetenv("SPRUNG_CACHE_DIR");
  std::filesystem::remove_all(cache);
}

TEST(GeometryMesh, ChecksCatchOpenFlippedSelfIntersectingNonManifold) {
  sg::TriMesh open = UnitBox();
  open.faces.pop_back();
  sg::MeshCheck c = sg::CheckMesh(open, "open.stl");
  EXPECT_EQ(c.border_edges, 3);
  EXPECT_FALSE(c.ok());
  EXPECT_EQ(ThrownMessage([&] { sg::RequireValid(open, "open.stl"); }), "mesh 'open.stl': 3 border edges: not closed");

  sg::TriMesh flipped = UnitBox();
  std::swap(flipped.faces[5][1], flipped.faces[5][2]);
  c = sg::CheckMesh(flipped, "flipped");
  EXPECT_EQ(c.inconsistent_edges, 3);
  EXPECT_NE(ThrownMessage([&] { sg::RequireValid(flipped, "flipped"); }).find("flipped faces"), std::string::npos);

  sg::TriMesh inward = UnitBox();
  for (auto& f : inward.faces) std::swap(f[1], f[2]);
  c = sg::CheckMesh(inward, "inward");
  EXPECT_FALSE(c.outward);
  EXPECT_NE(ThrownMessage([&] { sg::RequireValid(inward, "inward"); }).find("oriented inward"), std::string::npos);

  sg::TriMesh two = UnitBox();
  two.Append(sg::MakeBox(Vector3d(0.05, 0.05, 0.05), Vector3d(0.2, 0.3, 0.4), 0.05));
  c = sg::CheckMesh(two, "two");
  EXPECT_GT(c.self_intersections, 0);
  EXPECT_NE(ThrownMessage([&] { sg::RequireValid(two, "two"); }).find("self-intersecting"), std::string::npos);
  EXPECT_NO_THROW(sg::RequireValid(two, "two", /*allow_component_overlap=*/true));

  // Two tetrahedra sharing one vertex: non-manifold vertex.
  sg::TriMesh bow;
  bow.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {-1, 0, 0}, {0, -1, 0}, {0, 0, -1}};
  bow.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}, {0, 5, 4}, {0, 4, 6}, {0, 6, 5}, {4, 5, 6}};
  c = sg::CheckMesh(bow, "bow");
  EXPECT_EQ(c.non_manifold_vertices, 1);
  EXPECT_EQ(c.border_edges, 0);

  sg::TriMesh degenerate = UnitBox();
  degenerate.faces.push_back({0, 0, 1});
  EXPECT_GE(sg::CheckMesh(degenerate, "deg").degenerate_faces, 1);
}

TEST(GeometryMesh, PumpOutsideShellIsReported) {
  const sg::TriMesh shell = sg::MakeIcosphere(Vector3d::Zero(), 0.1, 3);
  const sg::TriMesh inside = sg::MakeBox(Vector3d(-0.03, -0.03, -0.03), Vector3d(0.03, 0.03, 0.03), 0.01);
  EXPECT_NO_THROW(sg::RequirePumpInsideShell(inside, "pump.off", shell, "shell.off"));
  const sg::TriMesh outside = sg::MakeBox(Vector3d(0.05, -0.03, -0.03), Vector3d(0.12, 0.03, 0.03), 0.01);
  std::string msg = ThrownMessage([&] { sg::RequirePumpInsideShell(outside, "pump.off", shell, "shell.off"); });
  EXPECT_NE(msg.find("pump unit 'pump.off' is not inside shell 'shell.off'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("vertices outside"), std::string::npos) << msg;
  // A non-convex shell (two overlapping boxes unioned) with a pump whose
  // vertices are all inside but whose faces cross the re-entrant corner.
  sg::TriMesh l_shell;
  ASSERT_TRUE(sg::MeshUnion(sg::MakeBox(Vector3d(0, 0, 0), Vector3d(0.2, 0.1, 0.1), 0.2),
                            sg::MakeBox(Vector3d(-0.01, -0.01, -0.01), Vector3d(0.1, 0.2, 0.11), 0.2),
                            &l_shell));
  ASSERT_TRUE(sg::CheckMesh(l_shell, "l").ok());
  sg::TriMesh bar;  // tetrahedron spanning from one arm to the other
  bar.vertices = {{0.18, 0.05, 0.05}, {0.05, 0.18, 0.05}, {0.02, 0.02, 0.02}, {0.03, 0.03, 0.08}};
  bar.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  if (sg::SignedVolume(bar) < 0) for (auto& f : bar.faces) std::swap(f[1], f[2]);
  msg = ThrownMessage([&] { sg::RequirePumpInsideShell(bar, "bar", l_shell, "l"); });
  EXPECT_NE(msg.find("surfaces intersect"), std::string::npos) << msg;
  // The check from a gap context (what a study runs): the same message for
  // each case, word for word.
  auto from_context = [](const sg::TriMesh& pump, const std::string& pn, const sg::TriMesh& shell,
                         const std::string& sn) {
    return ThrownMessage([&] {
      sg::RequirePumpInsideShell(sg::GapContext(pump, shell, /*shell_side=*/false), pn, sn);
    });
  };
  EXPECT_EQ(from_context(inside, "pump.off", shell, "shell.off"), "");
  EXPECT_EQ(from_context(outside, "pump.off", shell, "shell.off"),
            ThrownMessage([&] { sg::RequirePumpInsideShell(outside, "pump.off", shell, "shell.off"); }));
  EXPECT_EQ(from_context(bar, "bar", l_shell, "l"), msg);
  // Large faces 10 mm from the walls of the re-entrant shell: neither the
  // vertex gaps nor the centroid query certify them (edges of 0.18 m), so
  // CGAL's exact test decides: clear.
  const sg::TriMesh near_wall = sg::MakeBox(Vector3d(0.01, 0.01, 0.01), Vector3d(0.19, 0.09, 0.09), 0.5);
  EXPECT_NO_THROW(sg::RequirePumpInsideShell(near_wall, "w", l_shell, "l"));
  EXPECT_EQ(from_context(near_wall, "w", l_shell, "l"), "");
  // The tetrahedron moved 5 mm up: its vertices still inside, its faces
  // still across the re-entrant corner.
  sg::TriMesh crossing = bar;
  for (auto& v : crossing.vertices) v += Vector3d(0.0, 0.0, 0.005);
  EXPECT_EQ(from_context(crossing, "c", l_shell, "l"),
            ThrownMessage([&] { sg::RequirePumpInsideShell(crossing, "c", l_shell, "l"); }));
}

TEST(GeometryDistance, ExactOnBoxAndFacetedSphere) {
  const sg::TriMesh box = sg::MakeBox(Vector3d(0, 0, 0), Vector3d(1, 1, 1), 0.3);
  sg::MeshDistance d(box);
  EXPECT_NEAR(d.Signed(Vector3d(2, 0.5, 0.5)).distance, 1.0, 1e-15);
  EXPECT_NEAR(d.Signed(Vector3d(2, 2, 0.5)).distance, std::sqrt(2.0), 1e-15);  // edge region
  EXPECT_NEAR(d.Signed(Vector3d(2, 2, 2)).distance, std::sqrt(3.0), 1e-15);    // vertex region
  EXPECT_NEAR(d.Signed(Vector3d(0.5, 0.5, 0.2)).distance, -0.2, 1e-15);
  EXPECT_NEAR(d.Signed(Vector3d(0.9, 0.95, 0.5)).distance, -0.05, 1e-15);
  EXPECT_EQ(d.UnsignedWithin(Vector3d(2, 0.5, 0.5), 0.5).face, -1);
  EXPECT_NEAR(d.UnsignedWithin(Vector3d(2, 0.5, 0.5), 1.5).distance, 1.0, 1e-15);
  // Faceted sphere: inside distance = min over face planes (convex polyhedron).
  const sg::TriMesh ico = sg::MakeIcosphere(Vector3d(0.01, 0, 0), 0.1, 3);
  sg::MeshDistance ds(ico);
  for (const Vector3d& p : {Vector3d(0.01, 0, 0), Vector3d(0.05, 0.02, -0.03), Vector3d(-0.06, 0.05, 0.02)}) {
    double planes = 1e9;
    for (const auto& f : ico.faces) {
      Vector3d n = (ico.vertices[f[1]] - ico.vertices[f[0]]).cross(ico.vertices[f[2]] - ico.vertices[f[0]]).normalized();
      planes = std::min(planes, n.dot(ico.vertices[f[0]] - p));
    }
    EXPECT_NEAR(ds.Signed(p).distance, -planes, 1e-15);
  }
}

// The hierarchy's nearest-face search (leaves of up to 8 triangles, each
// skipped when its plane is already farther than the best face) against a
// scan of every face: the same distance bit for bit, on the generated shell
// for points near it (on faces, on vertices, just off the surface) and
// far from it inside and outside, with and without a hint and a cutoff.
TEST(GeometryDistance, NearestEqualsAScanOfEveryFace) {
  const sg::TriMesh shell = sg::GenerateShell(sg::ShellParams{});
  const sg::MeshDistance d(shell);
  const sg::Box3 box = sg::BoundingBox(shell);
  std::srand(7);
  auto uniform = [] { return static_cast<double>(std::rand()) / RAND_MAX; };
  std::vector<Vector3d> points;
  for (int i = 0; i < 150; ++i) {
    const Vector3d u(uniform(), uniform(), uniform());
    points.push_back(box.min - Vector3d::Constant(0.02) +
                     u.cwiseProduct(box.max - box.min + Vector3d::Constant(0.04)));
  }
  for (int i = 0; i < 100; ++i) {
    const auto& f = shell.faces[(i * 977) % shell.faces.size()];
    const Vector3d& a = shell.vertices[f[0]];
    const Vector3d& b = shell.vertices[f[1]];
    const Vector3d& c = shell.vertices[f[2]];
    const Vector3d n = (b - a).cross(c - a).normalized();
    const Vector3d on = (a + b + c) / 3.0;
    points.push_back(on);                      // on the face
    points.push_back(a);                       // on a vertex
    points.push_back(on + 1e-9 * n);           // just outside
    points.push_back(on - 3e-3 * n);           // 3 mm inside
    points.push_back(0.5 * (a + b) - 1e-6 * n);  // near an edge
  }
  for (const Vector3d& p : points) {
    double scan = std::numeric_limits<double>::infinity();
    for (std::size_t f = 0; f < shell.faces.size(); ++f)
      scan = std::min(scan, d.DistanceToFace(p, static_cast<int>(f)).distance);
    const sg::ClosestPoint s = d.Signed(p);
    ASSERT_EQ(std::abs(s.distance), scan);
    EXPECT_EQ(d.DistanceToFace(p, s.face).distance, scan);
    EXPECT_EQ(std::abs(d.SignedHint(p, 123).distance), scan);
    EXPECT_EQ(d.UnsignedWithinHint(p, 1.0, 5).distance, scan);
    const sg::ClosestPoint w = d.UnsignedWithin(p, 0.5 * scan);
    EXPECT_EQ(w.face, -1);  // nothing within half the distance
    EXPECT_EQ(w.distance, 0.5 * scan);
  }
}

TEST(GeometryDistance, RestoredHierarchyGivesIdenticalQueries) {
  // Serialize / Restore (the gap context's disk cache of the hierarchies):
  // the restored structure answers every query with the same bits as the
  // one built (value, face, point, the sign from the pseudo-normals, the
  // faces within a radius); bytes of another mesh, of a damaged tree, box or
  // pseudo-normal, or cut short are refused.
  sg::PumpUnitParams pp;
  pp.resolution_m = 0.01;
  for (const sg::TriMesh& mesh : {sg::GenerateShell(sg::ShellParams{}), sg::GeneratePumpUnit(pp)}) {
    const sg::MeshDistance built(mesh);
    const std::string bytes = built.Serialize();
    // Copied (no backing) and read in place from bytes kept alive by the
    // restored structure (as the gap context's mapped records).
    const auto copied = sg::MeshDistance::Restore(mesh, bytes);
    ASSERT_TRUE(copied.has_value());
    EXPECT_EQ(copied->Serialize(), bytes);
    std::optional<sg::MeshDistance> restored;
    {
      auto kept = std::make_shared<const std::string>(bytes);
      restored = sg::MeshDistance::Restore(mesh, *kept, kept);
    }  // the bytes now live only in the restored structure
    ASSERT_TRUE(restored.has_value());
    EXPECT_EQ(restored->Serialize(), bytes);
    const sg::Box3 box = sg::BoundingBox(mesh);
    std::srand(11);
    auto uniform = [] { return static_cast<double>(std::rand()) / RAND_MAX; };
    std::vector<sg::FaceDistance> a, b;
    int inside = 0;
    for (int i = 0; i < 600; ++i) {
      const Vector3d u(uniform(), uniform(), uniform());
      Vector3d p = box.min - Vector3d::Constant(0.01) + u.cwiseProduct(box.max - box.min + Vector3d::Constant(0.02));
      if (i % 3 == 0) p = mesh.vertices[(i * 131) % mesh.vertices.size()] + 1e-4 * (u - Vector3d::Constant(0.5));
      const sg::ClosestPoint s0 = built.Signed(p), s1 = restored->Signed(p), s2 = copied->Signed(p);
      ASSERT_EQ(s0.distance, s2.distance);
      ASSERT_EQ(s0.face, s2.face);
      ASSERT_EQ(s0.distance, s1.distance);
      ASSERT_EQ(s0.face, s1.face);
      ASSERT_EQ(s0.point, s1.point);
      inside += s0.distance < 0.0;
      const sg::ClosestPoint h0 = built.SignedHint(p, i % 97), h1 = restored->SignedHint(p, i % 97);
      ASSERT_EQ(h0.distance, h1.distance);
      ASSERT_EQ(h0.face, h1.face);
      const sg::ClosestPoint w0 = built.UnsignedWithin(p, 5e-3), w1 = restored->UnsignedWithin(p, 5e-3);
      ASSERT_EQ(w0.distance, w1.distance);
      ASSERT_EQ(w0.face, w1.face);
      built.FacesWithin(p, 8e-3, &a);
      restored->FacesWithin(p, 8e-3, &b);
      ASSERT_EQ(a.size(), b.size());
      for (std::size_t k = 0; k < a.size(); ++k) {
        ASSERT_EQ(a[k].face, b[k].face);
        ASSERT_EQ(a[k].distance, b[k].distance);
      }
    }
    EXPECT_GT(inside, 20);  // both signs were compared
    // Damaged bytes (layout: 4 words of header, the nodes, the face order
    // padded to 8 bytes, the vertex and the edge pseudo-normals, ..., and a
    // 16-byte digest of the pseudo-normals at the end).
    const std::size_t nf = mesh.faces.size(), nv = mesh.vertices.size();
    std::uint64_t nn = 0;
    std::memcpy(&nn, bytes.data() + 24, sizeof nn);
    constexpr std::size_t kNode = 56, kHead = 32;
    // Refused copied and read in place (with a backing: the nodes and
    // normals not copied) alike.
    const auto refused = [&](std::size_t at, const auto& change) {
      auto d = std::make_shared<std::string>(bytes);
      change(d->data() + at);
      return !sg::MeshDistance::Restore(mesh, *d).has_value() && !sg::MeshDistance::Restore(mesh, *d, d).has_value();
    };
    const auto next_double = [](char* at) {
      double v;
      std::memcpy(&v, at, sizeof v);
      v = std::nextafter(v, 1e300);
      std::memcpy(at, &v, sizeof v);
    };
    EXPECT_TRUE(refused(kHead, next_double));  // the root box's lo.x one ulp up
    EXPECT_TRUE(refused(kHead + kNode * (nn - 1) + 24, next_double));  // the last node's hi.x
    EXPECT_TRUE(refused(kHead + 48, [](char* at) { std::memset(at, 0, 4); }));  // root's child: itself
    EXPECT_TRUE(refused(kHead + kNode * nn, [&](char* at) {  // two faces of different leaves swapped
      std::swap_ranges(at, at + 4, at + 4 * (nf - 1));
    }));
    const std::size_t normals = kHead + kNode * nn + 4 * (nf + nf % 2);
    EXPECT_TRUE(refused(normals, next_double));            // vertex 0's pseudo-normal (checked)
    EXPECT_TRUE(refused(normals + 24 * nv, next_double));  // face 0's first edge pseudo-normal (checked)
    // Since session 12 every pseudo-normal (their digest), not only the 8 + 8
    // recomputed: the record is read without the header's checksum.
    EXPECT_TRUE(refused(normals + 24 * (nv / 3) + 16, next_double));          // a vertex's z, not recomputed
    EXPECT_TRUE(refused(normals + 24 * nv + 72 * (nf / 5) + 40, next_double));  // an edge's, not recomputed
    EXPECT_TRUE(refused(bytes.size() - 3, [](char* at) { *at ^= 1; }));       // the digest itself
    // Then the face normals, the triangles and the face -> triangle index
    // (each checked against the mesh, bit for bit).
    const std::size_t face_normals = normals + 24 * nv + 72 * nf, tris = face_normals + 24 * nf;
    const std::size_t index = bytes.size() - 16 - 4 * (nf + nf % 2), tri = (index - tris) / nf;
    ASSERT_EQ(tri * nf, index - tris);
    EXPECT_TRUE(refused(tris + tri * (nf / 2) + 76, [](char* at) { *at = 1; }));  // a triangle's padding
    EXPECT_TRUE(refused(face_normals + 24 * (nf / 2) + 8, next_double));  // a face normal's y
    EXPECT_TRUE(refused(tris + tri * (nf / 3), next_double));             // a triangle's corner a.x
    EXPECT_TRUE(refused(tris + tri * (nf - 1) + tri - 8, next_double));   // the last one's plane offset
    EXPECT_TRUE(refused(index + 4, [](char* at) { std::memset(at, 0, 4); }));  // face 1 -> triangle 0
    EXPECT_FALSE(sg::MeshDistance::Restore(mesh, std::string_view(bytes).substr(0, bytes.size() - 8)));
    EXPECT_FALSE(sg::MeshDistance::Restore(mesh, bytes + "x"));
    sg::TriMesh more = mesh;
    more.vertices.push_back(Vector3d::Zero());  // another vertex count
    EXPECT_FALSE(sg::MeshDistance::Restore(more, bytes));
    sg::TriMesh fewer = mesh;
    fewer.faces.pop_back();
    EXPECT_FALSE(sg::MeshDistance::Restore(fewer, bytes));
  }
}

TEST(GeometryMeshgen, HouseholdMeshesAreValidWithTypicalGaps) {
  sg::PumpUnitParams pp;
  const sg::TriMesh pump = sg::GeneratePumpUnit(pp);
  const sg::TriMesh shell = sg::GenerateShell(sg::ShellParams{});
  // Overlapping closed parts: valid per component, 13 parts.
  EXPECT_NO_THROW(sg::RequireValid(pump, "pump", /*allow_component_overlap=*/true));
  int parts = 0;
  sg::FaceComponents(pump, &parts);
  EXPECT_EQ(parts, 13);
  sg::MeshCheck pc = sg::CheckMesh(pump, "pump");
  EXPECT_EQ(pc.border_edges, 0);
  EXPECT_EQ(pc.inconsistent_edges, 0);
  EXPECT_TRUE(pc.outward);
  EXPECT_TRUE(sg::CheckMesh(shell, "shell").ok());
  EXPECT_NO_THROW(sg::RequirePumpInsideShell(pump, "pump", shell, "shell"));
  EXPECT_TRUE(pump.HasLabels());
  EXPECT_EQ(pump.vertex_labels.size(), pump.vertices.size());
  EXPECT_GT(pump.faces.size(), 5000u);
  EXPECT_LT(pump.faces.size(), 40000u);
  EXPECT_GT(shell.faces.size(), 5000u);
  const sg::Box3 b = sg::BoundingBox(pump);
  EXPECT_NEAR((b.max.x() - b.min.x()) * 1e3, 145.0, 1e-6);
  EXPECT_NEAR((b.max.z() - b.min.z()) * 1e3, 130.0, 1e-6);
  // Gaps in the reference configuration: radial 6..10 mm, top 15..25 mm.
  sg::MeshDistance sd(shell);
  double radial = 1e9, top = 1e9;
  for (const auto& v : pump.vertices) {
    const double g = -sd.Signed(v).distance;
    if (v.z() > 0.030) top = std::min(top, g);
    else radial = std::min(radial, g);
  }
  EXPECT_GE(radial * 1e3, 6.0);
  EXPECT_LE(radial * 1e3, 10.0);
  EXPECT_GE(top * 1e3, 15.0);
  EXPECT_LE(top * 1e3, 25.0);
}
