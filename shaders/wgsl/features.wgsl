// What the scene needs (scene::Features), as pipeline-overridable constants: a scene without
// glass compiles its glass branches away.

override HAS_GLOSSY: bool = true;
override HAS_MIRROR: bool = true;
override HAS_GLASS: bool = true;
override HAS_NORMALS: bool = true;
override HAS_DOF: bool = true;
override HAS_MOTION: bool = true;
