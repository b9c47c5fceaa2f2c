// While alive, OpenMesh's error and log streams are off. It reports each face add_face refuses
// on omerr() ("PolyMeshT::add_face: complex edge": a hostile base blob made 2M lines) and each
// file it writes on omlog() ("[OBJWriter] : write file"); the callers count and say what went
// wrong in one clear line instead. Not thread-safe: the streams are OpenMesh's globals.
#pragma once

#include <OpenMesh/Core/System/omstream.hh>

namespace meshcast::geometry {

class OpenMeshQuiet {
 public:
  OpenMeshQuiet() : errors_were_on_(omerr().is_enabled()), log_was_on_(omlog().is_enabled()) {
    omerr().flush();
    omlog().flush();
    omerr().disable();
    omlog().disable();
  }
  ~OpenMeshQuiet() {
    if (errors_were_on_) omerr().enable();
    if (log_was_on_) omlog().enable();
  }
  OpenMeshQuiet(const OpenMeshQuiet&) = delete;
  OpenMeshQuiet& operator=(const OpenMeshQuiet&) = delete;

 private:
  bool errors_were_on_, log_was_on_;
};

}  // namespace meshcast::geometry
