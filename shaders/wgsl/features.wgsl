// What the scene needs (scene::Features), as pipeline-overridable constants: a scene without
// glass compiles its glass branches away.

override HAS_GLOSSY: bool = true;
override HAS_MIRROR: bool = true;
override HAS_GLASS: bool = true;
override HAS_NORMALS: bool = true;
override HAS_DOF: bool = true;
override HAS_MOTION: bool = true;

// Kernel tuning (not scene features; `candela_shaders::TUNING_CONSTANTS`): skip triangles
// already tested by this ray in its last 8 leaves. Off gives the same hits (a re-test of the
// current best can never replace it).
override KD_MAILBOX: bool = false;
