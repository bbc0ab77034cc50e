//! Scene files: NFF, TOML and the mesh formats (OBJ, PLY, glTF) load into exactly the expected model, and every bad input gets an
//! error naming the file, the line and what was expected.

mod mesh_errors;
mod mesh_formats;
mod mesh_writers;
mod nff;
mod obj_reader;
mod toml_errors;
mod toml_scene;
