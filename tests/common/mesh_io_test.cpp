// Guards mesh file IO: malformed input is one clear error (truncation, bad indices, NaN,
// non-manifold, empty), clean-up is counted, and every write format reads back.
#include <gtest/gtest.h>

#include "../temp_dir.hpp"
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "common/mesh_io.hpp"

namespace {

namespace fs = std::filesystem;
using meshcast::geometry::Mesh;
using meshcast::geometry::MeshFormat;

class MeshIo : public meshcast::testing::TempDirTest {};

const char* kSquare = "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n3 1 3 2\n";

TEST_F(MeshIo, ReadsAValidOff) {
  const auto load = meshcast::geometry::read_mesh(write("square.off", kSquare));
  ASSERT_TRUE(load.ok()) << load.error;
  EXPECT_EQ(load.mesh.n_vertices(), 4u);
  EXPECT_EQ(load.mesh.n_faces(), 2u);
  EXPECT_EQ(load.dropped_isolated, 0u);
  EXPECT_EQ(load.dropped_degenerate, 0u);
}

// CGAL's OFF writer puts a commented block before the header and comments between the
// blocks, which OpenMesh's reader cannot skip: such files read as any other, in memory (a
// daemon may have no writable temporary directory).
TEST_F(MeshIo, ReadsOffWithComments) {
  ASSERT_EQ(::setenv("TMPDIR", (dir_ / "missing").c_str(), 1), 0);
  const auto load = meshcast::geometry::read_mesh(
      write("cgal.off",
            "# Output of a CGAL tool\n#CBP\n# polyhedral_surface 0\n# ENDCBP\n\nOFF\n4 2 0\n\n# 4 vertices\n"
            "# ------------------------------------------\n\n0 0 0\n1 0 0 # a comment\n0 1 0\n1 1 0\n\n"
            "# 2 facets\n# ------------------------------------------\n3 0 1 2\n3 1 3 2\n\n# End of OFF #\n"));
  ::unsetenv("TMPDIR");
  ASSERT_TRUE(load.ok()) << load.error;
  EXPECT_EQ(load.mesh.n_vertices(), 4u);
  EXPECT_EQ(load.mesh.n_faces(), 2u);
  EXPECT_EQ(load.mesh.point(Mesh::VertexHandle(1)), meshcast::geometry::Point(1, 0, 0));
  // A coloured OFF with comments after the colours.
  const auto coloured = meshcast::geometry::read_mesh(
      write("coff.off", "# colours\nCOFF\n3 1 0\n0 0 0 0.9 0 0 #red\n1 0 0 0 0.9 0 #green\n0 1 0 0 0 0.9\n3 0 1 2\n"));
  ASSERT_TRUE(coloured.ok()) << coloured.error;
  EXPECT_EQ(coloured.mesh.n_faces(), 1u);
}

// libcgal-demo's quint_tris.off gives each face a colour after its indices under a plain OFF
// header; OpenMesh's reader took the colour for the next face and read 1 face of 20. Values
// after a vertex's coordinates (NOFF's normals) are skipped the same way.
TEST_F(MeshIo, ReadsValuesAfterTheIndicesAndCoordinates) {
  const auto load = meshcast::geometry::read_mesh(
      write("colours.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2 .7 0 0\n3 1 3 2 0 .7 0\n"));
  ASSERT_TRUE(load.ok()) << load.error;
  EXPECT_EQ(load.mesh.n_faces(), 2u);
  const auto normals = meshcast::geometry::read_mesh(
      write("normals.off", "NOFF\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n"));
  ASSERT_TRUE(normals.ok()) << normals.error;
  EXPECT_EQ(normals.mesh.point(Mesh::VertexHandle(2)), meshcast::geometry::Point(0, 1, 0));
}

// A face that names a vertex twice is no triangle: dropped and counted, the rest read.
TEST_F(MeshIo, DropsFacesWithARepeatedVertex) {
  const auto load = meshcast::geometry::read_mesh(
      write("repeat.off", "OFF\n4 3 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n3 1 3 2\n3 1 1 2\n"));
  ASSERT_TRUE(load.ok()) << load.error;
  EXPECT_EQ(load.mesh.n_faces(), 2u);
  EXPECT_EQ(load.dropped_degenerate, 1u);
}

TEST_F(MeshIo, TriangulatesPolygons) {
  const auto load =
      meshcast::geometry::read_mesh(write("quad.off", "OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n"));
  ASSERT_TRUE(load.ok()) << load.error;
  EXPECT_EQ(load.mesh.n_faces(), 2u);
}

TEST_F(MeshIo, RejectsTruncatedOff) {
  for (const std::string& text :
       {std::string("OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n3 1 3"),
        std::string("OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n"), std::string("OFF\n4 2 0\n0 0 0\n1 0")}) {
    const auto load = meshcast::geometry::read_mesh(write("truncated.off", text));
    EXPECT_FALSE(load.ok());
    EXPECT_NE(load.error.find("truncated"), std::string::npos) << load.error;
    EXPECT_EQ(load.error.find('\n'), std::string::npos);
  }
}

TEST_F(MeshIo, RejectsOutOfRangeIndex) {
  const auto load = meshcast::geometry::read_mesh(
      write("range.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n3 1 3 7\n"));
  EXPECT_FALSE(load.ok());
  EXPECT_NE(load.error.find(": face 1 references vertex 7 but the file has 4 vertices"), std::string::npos)
      << load.error;
}

// Each file's own numbers: OFF and PLY count vertices and faces from 0, OBJ from 1 (it said
// "face 1 references vertex 8" of the second face's 9 before), and back from -1.
TEST_F(MeshIo, NamesVerticesAndFacesAsTheFileNumbersThem) {
  const std::string vertices = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  const auto past = meshcast::geometry::read_mesh(write("past.obj", vertices + "f 1 2 3\nf 1 2 9\n"));
  EXPECT_EQ(past.error, (dir_ / "past.obj").string() + ": face 2 references vertex 9 but the file has 3 vertices");
  const auto before = meshcast::geometry::read_mesh(write("before.obj", vertices + "f 1 2 3\nf -4 1 2\n"));
  EXPECT_EQ(before.error,
            (dir_ / "before.obj").string() + ": line 5: face references vertex -4 but only 3 vertices come before it");
  const auto nan = meshcast::geometry::read_mesh(write("nan.obj", "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n"));
  EXPECT_EQ(nan.error, (dir_ / "nan.obj").string() + ": vertex 2 has a non-finite coordinate");
  const auto ply = meshcast::geometry::read_mesh(
      write("range.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                         "property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n"
                         "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 3\n"));
  EXPECT_EQ(ply.error, (dir_ / "range.ply").string() + ": face 1 references vertex 3 but the file has 3 vertices");
}

TEST_F(MeshIo, RejectsNonFiniteCoordinates) {
  for (const char* bad : {"nan", "inf", "-inf"}) {
    const auto load = meshcast::geometry::read_mesh(write(
        "nan.off", std::string("OFF\n4 2 0\n0 0 0\n1 ") + bad + " 0\n0 1 0\n1 1 0\n3 0 1 2\n3 1 3 2\n"));
    EXPECT_FALSE(load.ok());
    EXPECT_NE(load.error.find("non-finite"), std::string::npos) << load.error;
  }
  // OBJ goes through OpenMesh's own parser: the check after reading catches it too.
  const auto obj = meshcast::geometry::read_mesh(write("nan.obj", "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n"));
  EXPECT_FALSE(obj.ok());
}

// A real number beyond float's range reads as strtof reads it, as OpenMesh did: 1e-50 is 0,
// and 1e39 is inf, so non-finite. Both were once "vertex 1 is not three numbers".
TEST_F(MeshIo, CoordinatesBeyondFloatReadAsStrtofReadsThem) {
  const auto tiny = meshcast::geometry::read_mesh(write("tiny.off", "OFF\n3 1 0\n0 0 1e-50\n1 0 0\n0 1 0\n3 0 1 2\n"));
  ASSERT_TRUE(tiny.ok()) << tiny.error;
  EXPECT_EQ(tiny.mesh.point(tiny.mesh.vertex_handle(0))[2], 0.0);
  for (const char* name : {"huge.off", "huge.obj"}) {
    const std::string text = std::string(name).ends_with(".off") ? "OFF\n3 1 0\n0 0 0\n1 1e39 0\n0 1 0\n3 0 1 2\n"
                                                                   : "v 0 0 0\nv 1 1e39 0\nv 0 1 0\nf 1 2 3\n";
    const auto huge = meshcast::geometry::read_mesh(write(name, text));
    EXPECT_NE(huge.error.find("has a non-finite coordinate"), std::string::npos) << name << ": " << huge.error;
  }
}

// An editor's UTF-8 byte order mark first: OBJ read its first vertex line as an unknown record,
// and each face then named the next vertex (silently, with a spare one at the end).
TEST_F(MeshIo, SkipsAByteOrderMarkBeforeText) {
  const std::string bom = "\xEF\xBB\xBF";
  for (const auto& [name, text] :
       {std::pair<std::string, std::string>{"bom.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 5 5\nf 1 2 3\n"},
        {"bom.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"},
        {"bom.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                    "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                    "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"},
        {"bom.stl", "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\n"
                    "endfacet\nendsolid t\n"}}) {
    const auto load = meshcast::geometry::read_mesh(write(name, bom + text));
    ASSERT_TRUE(load.ok()) << name << ": " << load.error;
    EXPECT_EQ(load.mesh.point(load.mesh.vertex_handle(0)), meshcast::geometry::Point(0, 0, 0)) << name;
    EXPECT_EQ(load.mesh.n_faces(), 1u) << name;
  }
}

TEST_F(MeshIo, RejectsNonManifoldFaces) {
  // Three triangles on the edge (0, 1).
  const auto load = meshcast::geometry::read_mesh(
      write("fin.off", "OFF\n5 3 0\n0 0 0\n1 0 0\n0 1 0\n0 -1 0\n0 0 1\n3 0 1 2\n3 1 0 3\n3 0 1 4\n"));
  EXPECT_FALSE(load.ok());
  // The reader refuses the file: it used to say it "had to drop them", as if it went on without.
  EXPECT_EQ(load.error, (dir_ / "fin.off").string() +
                            ": 1 face is non-manifold (an edge with more than two faces, inconsistent "
                            "orientation, or a vertex where two surfaces touch), so the mesh is refused");
  // Two closed tetrahedra that share one vertex only: no edge is to blame, the vertex is.
  const auto bowtie = meshcast::geometry::read_mesh(
      write("bowtie.off", "OFF\n7 8 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n-1 0 0\n0 -1 0\n0 0 -1\n"
                          "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n3 0 5 4\n3 0 4 6\n3 0 6 5\n3 4 5 6\n"));
  EXPECT_NE(bowtie.error.find("non-manifold (an edge with more than two faces, inconsistent orientation, or a "
                              "vertex where two surfaces touch)"),
            std::string::npos)
      << bowtie.error;
}

TEST_F(MeshIo, RejectsEmptyAndUnknown) {
  EXPECT_FALSE(meshcast::geometry::read_mesh(write("empty.off", "")).ok());
  EXPECT_FALSE(meshcast::geometry::read_mesh(write("nofaces.off", "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n")).ok());
  EXPECT_FALSE(meshcast::geometry::read_mesh(write("mesh.xyz", kSquare)).ok());
  EXPECT_FALSE(meshcast::geometry::read_mesh((dir_ / "missing.off").string()).ok());
  EXPECT_FALSE(meshcast::geometry::read_mesh(write("garbage.off", "hello world\n")).ok());
  std::filesystem::create_directories(dir_ / "folder.off");
  EXPECT_EQ(meshcast::geometry::read_mesh((dir_ / "folder.off").string()).error,
            (dir_ / "folder.off").string() + ": a folder, not a file");
  EXPECT_EQ(meshcast::geometry::read_mesh((dir_ / "missing.off").string()).error,
            (dir_ / "missing.off").string() + ": no such file");
}

TEST_F(MeshIo, DropsIsolatedVerticesAndZeroAreaFaces) {
  // Vertex 4 is unused; face (1, 4', 5) is a needle of zero area (5 lies on the line 1-6).
  const auto load = meshcast::geometry::read_mesh(write(
      "dirty.off", "OFF\n7 3 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n9 9 9\n2 0 0\n3 0 0\n3 0 1 2\n3 1 3 2\n3 1 5 6\n"));
  ASSERT_TRUE(load.ok()) << load.error;
  EXPECT_EQ(load.dropped_degenerate, 1u);
  EXPECT_EQ(load.dropped_isolated, 3u);  // 4 never used; 5 and 6 only by the dropped face
  EXPECT_EQ(load.mesh.n_vertices(), 4u);
  EXPECT_EQ(load.mesh.n_faces(), 2u);
}

TEST_F(MeshIo, FormatNames) {
  EXPECT_EQ(meshcast::geometry::parse_mesh_format("ply"), MeshFormat::ply);
  EXPECT_EQ(meshcast::geometry::parse_mesh_format(".OBJ"), MeshFormat::obj);
  EXPECT_EQ(meshcast::geometry::parse_mesh_format("off"), MeshFormat::off);
  EXPECT_EQ(meshcast::geometry::parse_mesh_format("stl"), MeshFormat::stl);
  EXPECT_FALSE(meshcast::geometry::parse_mesh_format("vrml"));
  EXPECT_EQ(meshcast::geometry::mesh_format_of("out/a.b/Model.PLY"), MeshFormat::ply);
  EXPECT_FALSE(meshcast::geometry::mesh_format_of("out.d/model"));
  EXPECT_STREQ(meshcast::geometry::extension(MeshFormat::ply), "ply");
}

TEST_F(MeshIo, EveryFormatRoundTrips) {
  const auto model = meshcast::geometry::read_mesh(std::string(MESHCAST_TEST_DATA) + "/elephant.off");
  ASSERT_TRUE(model.ok()) << model.error;
  for (auto format : {MeshFormat::ply, MeshFormat::obj, MeshFormat::off, MeshFormat::stl}) {
    // Written under a temporary name, as a snapshot writer would, then renamed.
    const auto temp = (dir_ / "snapshot.tmp").string();
    const auto path = (dir_ / (std::string("snapshot.") + meshcast::geometry::extension(format))).string();
    std::string error;
    ASSERT_TRUE(meshcast::geometry::write_mesh(model.mesh, temp, format, &error)) << error;
    fs::rename(temp, path);
    const auto back = meshcast::geometry::read_mesh(path);
    ASSERT_TRUE(back.ok()) << back.error;
    EXPECT_EQ(back.mesh.n_vertices(), model.mesh.n_vertices()) << path;
    EXPECT_EQ(back.mesh.n_faces(), model.mesh.n_faces()) << path;
    if (format != MeshFormat::stl) {  // STL merges vertices by position and may reorder them
      for (auto v : model.mesh.vertices())
        EXPECT_LT((model.mesh.point(v) - back.mesh.point(v)).norm(), 1e-6) << path;
    }
  }
  // A mesh with deleted elements (as after collapses) is written without them.
  Mesh collapsed = model.mesh;
  collapsed.delete_face(*collapsed.faces().begin(), true);
  std::string error;
  const auto partial = (dir_ / "partial.off").string();
  ASSERT_TRUE(meshcast::geometry::write_mesh(collapsed, partial, MeshFormat::off, &error)) << error;
  const auto back = meshcast::geometry::read_mesh(partial);
  ASSERT_TRUE(back.ok()) << back.error;
  EXPECT_EQ(back.mesh.n_faces(), model.mesh.n_faces() - 1);
  // A failure says why: a snapshot that fails again and again must name its cause in the log.
  const auto nowhere = (dir_ / "no/such/dir/x.ply").string();
  EXPECT_FALSE(meshcast::geometry::write_mesh(model.mesh, nowhere, MeshFormat::ply, &error));
  EXPECT_EQ(error, nowhere + ": cannot open for writing: No such file or directory");
  // /dev/full: every write fails as on a full disk.
  EXPECT_FALSE(meshcast::geometry::write_mesh(model.mesh, "/dev/full", MeshFormat::ply, &error));
  EXPECT_EQ(error, "/dev/full: writing the ply file failed: No space left on device");
}

// OpenMesh's writers announce each file on its log stream ("[OBJWriter] : write file"), which
// would put a bare line on a daemon's stderr at every snapshot.
TEST_F(MeshIo, WritingPrintsNothing) {
  const auto model = meshcast::geometry::read_mesh(std::string(MESHCAST_TEST_DATA) + "/fandisk.off");
  ASSERT_TRUE(model.ok()) << model.error;
  for (auto format : {MeshFormat::ply, MeshFormat::obj, MeshFormat::off, MeshFormat::stl}) {
    const auto path = (dir_ / (std::string("quiet.") + meshcast::geometry::extension(format))).string();
    std::string error;
    ::testing::internal::CaptureStderr();
    ::testing::internal::CaptureStdout();
    const bool written = meshcast::geometry::write_mesh(model.mesh, path, format, &error);
    std::clog.flush();
    const std::string out = ::testing::internal::GetCapturedStdout(), err = ::testing::internal::GetCapturedStderr();
    EXPECT_TRUE(written) << error;
    EXPECT_EQ(out + err, "") << path;
  }
}

}  // namespace
