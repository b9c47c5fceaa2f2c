// Distance between two triangle meshes by dense, deterministic surface sampling: the
// symmetric Hausdorff and RMS distances, relative to the reference's bounding-box diagonal.
#pragma once

#include <cstddef>
#include <vector>

#include "common/mesh.hpp"

namespace meshcast::geometry {

// One direction (from sampled mesh to the other surface) and the symmetric figures.
// hausdorff = max of the two one-sided maxima; rms = max of the two one-sided RMS values
// (the stricter choice, like Hausdorff's max). All are divided by the reference's diagonal.
struct SurfaceDistance {
  double hausdorff = 0;
  double rms = 0;
  double hausdorff_to_reference = 0, hausdorff_from_reference = 0;
  double rms_to_reference = 0, rms_from_reference = 0;
  double diagonal = 0;          // of the reference's bounding box, absolute
  std::size_t samples = 0;      // in both directions together
};

// The faces with a sample farther than `limit` from the other surface, each once per direction,
// with the face of the other mesh nearest to that sample: where two surfaces part.
struct FarFaces {
  double limit = 0;  // relative to the reference's diagonal, as SurfaceDistance's figures
  struct Face {
    Mesh::FaceHandle face;     // of the sampled mesh
    Mesh::FaceHandle nearest;  // of the other mesh, nearest to the (first) far sample
  };
  std::vector<Face> of_mesh, of_reference;
};

// Each face gets k² samples (centroids of its k×k barycentric subdivision, each weighted by
// area/k²), k chosen so a direction totals about `samples_per_direction`; every vertex is
// also sampled for the maximum. 0 means 4 × the larger face count, clamped to [50k, 1M].
// Budget: only when the sampled mesh has more faces than that target, a face whose area share
// of the target e is below 1 is not sampled on its own: in face order, the running sum of those
// shares picks one face (its centroid, weight area / e) each time it crosses an integer.
// Nearest points are exact, from VoxelGrids over the other mesh (a fine one and coarser ones
// for samples known to lie far away); non-finite points are skipped. Vertex samples name no face
// in `far` (a vertex far off lies on a face whose other samples are far off too).
SurfaceDistance surface_distance(const Mesh& mesh, const Mesh& reference, std::size_t samples_per_direction = 0,
                                 FarFaces* far = nullptr);

// Bounding-box diagonal of a mesh's (finite) vertices.
double bounding_diagonal(const Mesh& mesh);

}  // namespace meshcast::geometry
