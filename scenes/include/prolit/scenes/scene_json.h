#pragma once
// The prolit JSON scene format (docs/scene-format.md). A scene file lists textures, materials,
// objects (procedural shapes or mesh files), glTF files to merge, lights, the environment and the
// light-field rig. Relative paths resolve against the scene file's folder.
#include <prolit/scenes/scene_desc.h>

#include <string>

namespace prolit {

/// Loads a scene file: `.json` (prolit scene) or `.gltf`/`.glb` (a glTF scene on its own).
/// Throws prolit::Error naming the file and, for JSON, the line/column of a syntax error or the
/// JSON pointer (e.g. /objects/2/material) of a semantic one. Unknown keys are errors.
/// The result is finalized (finalizeScene).
SceneDesc loadScene(const std::string& path);

}  // namespace prolit
