//! Wavefront OBJ meshes with MTL materials, through tobj.
