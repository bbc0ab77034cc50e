//! Scene files: NFF, TOML and the mesh formats (OBJ, PLY, glTF) load into exactly the expected
//! model, and every bad input gets an error naming the file, the line (or element) and what was
//! expected; limits on sizes and coordinates, and overflow named as such.

mod damaged;
mod instances;
mod limits_errors;
mod mesh_errors;
mod mesh_formats;
mod mesh_writers;
mod motion_keys;
mod nff;
mod obj_reader;
mod overflow;
mod toml_errors;
mod toml_scene;
